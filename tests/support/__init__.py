"""What the tests share: servers, waiting, the in-process CLI, reference data."""

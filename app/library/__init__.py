"""The public Python API, re-exported by the package top (app/flipflow/)."""

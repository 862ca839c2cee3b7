"""What every front end shares: request models, errors, the result views, the solve cache, the store."""

"""The HTTP layer: routers per area (``routes/``), dependencies, errors and middleware."""

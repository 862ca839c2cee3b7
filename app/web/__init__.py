"""The HTTP app: the ASGI application, uvicorn, the routes, the schema document, NDJSON streams."""

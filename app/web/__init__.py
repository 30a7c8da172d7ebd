"""The HTTP API: FastAPI app, request models, the server that runs it all."""

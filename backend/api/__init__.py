"""HTTP layer: ASGI middleware, dependencies and routes."""

"""The baseline of bench_service.py: a bare FastAPI app that echoes a JSON body (POST /echo) or
answers a constant (GET /echo), served with the same uvicorn settings as ``execplain serve``."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI


def create_echo_app() -> FastAPI:
    """No middleware, no dependencies, no database: what FastAPI and uvicorn cost alone."""
    app = FastAPI()

    @app.post("/echo")
    async def echo(body: dict[str, Any]) -> dict[str, Any]:
        return body

    @app.get("/echo")
    async def constant() -> dict[str, str]:
        return {"status": "ok"}

    return app

"""Health checks (no key): liveness and database readiness."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy import text
from sqlalchemy.exc import SQLAlchemyError

from backend.api.deps import Sessions
from backend.errors import error_response

router = APIRouter(tags=["health checks"])


@router.get("/healthz", summary="The process is running")
def healthz() -> dict[str, str]:
    return {"status": "ok"}


@router.get(
    "/readyz",
    summary="The database answers",
    responses={503: {"description": "database unreachable"}},
)
def readyz(factory: Sessions) -> JSONResponse:
    try:
        with factory() as session:
            session.execute(text("SELECT 1"))
    except SQLAlchemyError as exc:
        return error_response(503, f"database unreachable: {type(exc).__name__}")
    return JSONResponse({"status": "ready"})

"""One JSON error shape for every error the API returns.

``{"error": {"status": 422, "code": "validation_error", "message": "...",
"details": [{"field": "samples", "message": "..."}]}}``
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

log = logging.getLogger("axlewatch.backend")

CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    409: "conflict",
    410: "gone",
    413: "payload_too_large",
    415: "unsupported_media_type",
    422: "validation_error",
    503: "not_ready",
    500: "internal_error",
}


class ApiError(Exception):
    """An error answered to the client with ``status`` and a message naming the problem."""

    def __init__(
        self, status: int, message: str, details: Sequence[dict[str, str]] = (), **headers: str
    ) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.details = list(details)
        self.headers = headers


def not_found(what: str, ident: object) -> ApiError:
    """404 for an unknown ``what`` with id ``ident``."""
    return ApiError(404, f"unknown {what} {ident!r}")


def invalid(field: str, message: str) -> ApiError:
    """422 naming the offending ``field``."""
    return ApiError(422, f"{field}: {message}", [{"field": field, "message": message}])


def error_body(status: int, message: str, details: Sequence[dict[str, str]] = ()) -> dict[str, Any]:
    """The JSON body of an error response."""
    return {
        "error": {
            "status": status,
            "code": CODES.get(status, "error"),
            "message": message,
            "details": list(details),
        }
    }


def error_response(
    status: int, message: str, details: Sequence[dict[str, str]] = (), headers: Any = None
) -> JSONResponse:
    """An error response in the common shape."""
    return JSONResponse(error_body(status, message, details), status_code=status, headers=headers)


def validation_details(errors: Sequence[Any]) -> list[dict[str, str]]:
    """FastAPI/pydantic validation errors as ``{"field": "a.b", "message": ...}``."""
    details = []
    for error in errors:
        field = ".".join(str(part) for part in error.get("loc", ())) or "body"
        details.append({"field": field, "message": str(error.get("msg", ""))})
    return details


def install_error_handlers(app: FastAPI) -> None:
    """Map every exception the app can raise to the common error shape."""

    @app.exception_handler(ApiError)
    async def _api_error(_request: Request, exc: ApiError) -> JSONResponse:
        return error_response(exc.status, exc.message, exc.details, exc.headers or None)

    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, exc: RequestValidationError) -> JSONResponse:
        details = validation_details(exc.errors())
        message = "; ".join(f"{d['field']}: {d['message']}" for d in details) or "invalid request"
        return error_response(422, message, details)

    @app.exception_handler(StarletteHTTPException)
    async def _http(_request: Request, exc: StarletteHTTPException) -> JSONResponse:
        return error_response(exc.status_code, str(exc.detail), headers=exc.headers)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.exception("unexpected error on %s %s", request.method, request.url.path)
        return error_response(500, "internal error; see the server log")

"""Dependencies shared by the routes: session factory, settings, roles."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Query, Request
from sqlalchemy.orm import Session, sessionmaker

from axlewatch.settings import Settings
from backend.schemas.assets import ID_PATTERN
from backend.security import require
from backend.services.health import HealthPolicy
from backend.services.stream import WindowStream


async def sessions(request: Request) -> sessionmaker[Session]:
    """The app's session factory (one transaction per ``with transaction(...)``)."""
    return request.app.state.sessions


async def settings(request: Request) -> Settings:
    return request.app.state.settings


async def health_policy(request: Request) -> HealthPolicy:
    return request.app.state.health_policy


async def stream(request: Request) -> WindowStream | None:
    """The Redis Stream of queued windows (queue mode), else None."""
    return request.app.state.stream


READ = Depends(require("read"))
ADMIN = Depends(require("admin"))
INGEST = Depends(require("ingest"))
CREATE_ASSETS = Depends(require("ingest", "admin"))

Sessions = Annotated[sessionmaker[Session], Depends(sessions)]
Policy = Annotated[HealthPolicy, Depends(health_policy)]
AppSettings = Annotated[Settings, Depends(settings)]
Stream = Annotated[WindowStream | None, Depends(stream)]
AssetPath = Annotated[str, Path(pattern=ID_PATTERN)]
AssetQuery = Annotated[str | None, Query(pattern=ID_PATTERN, description="asset id")]

"""ORM models of the backend (SQLAlchemy 2 typed mappings); importing this registers them all."""

from backend.models.assets import Axlebox, BearingInstallation, Bogie, Car, Fleet, Train, Wheelset
from backend.models.base import Base, utc_now
from backend.models.health import Alarm, AxleboxHealth
from backend.models.keys import ApiKey
from backend.models.queue import QueuedWindow
from backend.models.windows import DiagnosisRecord, Window

__all__ = [
    "Alarm",
    "ApiKey",
    "Axlebox",
    "AxleboxHealth",
    "Base",
    "BearingInstallation",
    "Bogie",
    "Car",
    "DiagnosisRecord",
    "Fleet",
    "QueuedWindow",
    "Train",
    "Wheelset",
    "Window",
    "utc_now",
]

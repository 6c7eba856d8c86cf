"""Detection engine: features, envelope analysis and BPFO/BPFI fault indicators.

A pure numpy/scipy library (no web or database imports). Entry point: :func:`diagnose`.
"""

from backend.detection.config import DetectionConfig
from backend.detection.diagnosis import Diagnosis, Spectrum, diagnose
from backend.detection.errors import DetectionError
from backend.detection.indicators import HarmonicPeak, Indicator
from backend.detection.kinematics import (
    BEARINGS,
    BearingGeometry,
    FaultOrders,
    get_bearing,
    shaft_rate_hz,
)
from backend.detection.windows import RecordingDiagnosis, diagnose_recording

__all__ = [
    "BEARINGS",
    "BearingGeometry",
    "DetectionConfig",
    "DetectionError",
    "Diagnosis",
    "FaultOrders",
    "HarmonicPeak",
    "Indicator",
    "RecordingDiagnosis",
    "Spectrum",
    "diagnose",
    "diagnose_recording",
    "get_bearing",
    "shaft_rate_hz",
]

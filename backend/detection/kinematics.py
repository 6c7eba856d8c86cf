"""Rolling-bearing kinematics: defect frequencies as orders of the shaft rate, and a catalogue.

For a bearing with ``Z`` rolling elements per row, element diameter ``d``, pitch diameter
``D`` and contact angle ``alpha``, with a stationary outer ring and the inner ring turning
at the shaft rate ``fr`` (Harris, *Rolling Bearing Analysis*, ch. 8; Randall & Antoni,
MSSP 25 (2011) 485-520, eqs. 1-4), with ``r = (d / D) cos(alpha)``::

    FTF  = fr / 2 * (1 - r)            cage (fundamental train) frequency
    BPFO = Z * fr / 2 * (1 - r)        ball pass frequency, outer race
    BPFI = Z * fr / 2 * (1 + r)        ball pass frequency, inner race
    BSF  = D * fr / (2 d) * (1 - r^2)  ball (roller) spin frequency

The number of rows does not change the frequencies (each row has the same kinematics).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from backend.detection.errors import DetectionError

INCH_M = 0.0254


@dataclass(frozen=True)
class FaultOrders:
    """Defect frequencies as multiples of the shaft rate (dimensionless orders)."""

    bpfo: float
    bpfi: float
    ftf: float
    bsf: float

    def __post_init__(self) -> None:
        for name in ("bpfo", "bpfi", "ftf", "bsf"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise DetectionError(f"fault order {name} must be a positive number, got {value!r}")

    def orders(self) -> FaultOrders:
        """The orders themselves (so a geometry and a set of orders can be used alike)."""
        return self

    def frequencies_hz(self, shaft_hz: float) -> dict[str, float]:
        """Shaft rate and defect frequencies in Hz for a shaft turning at ``shaft_hz``."""
        return {
            "shaft": shaft_hz,
            "ftf": self.ftf * shaft_hz,
            "bsf": self.bsf * shaft_hz,
            "bpfo": self.bpfo * shaft_hz,
            "bpfi": self.bpfi * shaft_hz,
        }


@dataclass(frozen=True)
class BearingGeometry:
    """Geometry of a rolling bearing (SI units: metres, radians)."""

    n_elements: int
    n_rows: int
    element_diameter_m: float
    pitch_diameter_m: float
    contact_angle_rad: float
    source: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.n_elements, int) and self.n_elements >= 3):
            raise DetectionError(f"n_elements must be an integer >= 3, got {self.n_elements!r}")
        if not (isinstance(self.n_rows, int) and self.n_rows >= 1):
            raise DetectionError(f"n_rows must be an integer >= 1, got {self.n_rows!r}")
        if not (0 < self.element_diameter_m < self.pitch_diameter_m):
            raise DetectionError(
                "need 0 < element_diameter_m < pitch_diameter_m, got "
                f"{self.element_diameter_m!r} and {self.pitch_diameter_m!r}"
            )
        if not (0 <= self.contact_angle_rad < math.pi / 2):
            raise DetectionError(
                f"contact_angle_rad must be in [0, pi/2), got {self.contact_angle_rad!r}"
            )

    def orders(self) -> FaultOrders:
        """FTF, BSF, BPFO and BPFI as orders of the shaft rate (equations in the module doc)."""
        return _geometry_orders(self)

    def frequencies_hz(self, shaft_hz: float) -> dict[str, float]:
        """Shaft rate and defect frequencies in Hz for a shaft turning at ``shaft_hz``."""
        return self.orders().frequencies_hz(shaft_hz)


@functools.lru_cache(maxsize=64)
def _geometry_orders(g: BearingGeometry) -> FaultOrders:
    """``BearingGeometry.orders``, cached (every window of a bearing asks for them)."""
    r = g.element_diameter_m / g.pitch_diameter_m * math.cos(g.contact_angle_rad)
    z = g.n_elements
    return FaultOrders(
        bpfo=z / 2 * (1 - r),
        bpfi=z / 2 * (1 + r),
        ftf=(1 - r) / 2,
        bsf=g.pitch_diameter_m / (2 * g.element_diameter_m) * (1 - r * r),
    )


def shaft_rate_hz(speed_kmh: float, wheel_radius_m: float) -> float:
    """Axle rotation rate fr = v / (2 pi R) in Hz, from train speed (km/h) and wheel radius (m)."""
    if not (math.isfinite(speed_kmh) and speed_kmh > 0):
        raise DetectionError(f"train speed must be a positive number of km/h, got {speed_kmh!r}")
    if not (math.isfinite(wheel_radius_m) and wheel_radius_m > 0):
        raise DetectionError(f"wheel radius must be a positive number of m, got {wheel_radius_m!r}")
    return speed_kmh / 3.6 / (2 * math.pi * wheel_radius_m)


BEARINGS: dict[str, BearingGeometry | FaultOrders] = {
    "axlebox-trb-130x240": BearingGeometry(
        n_elements=21,
        n_rows=2,
        element_diameter_m=0.024,
        pitch_diameter_m=0.185,
        contact_angle_rad=math.radians(10.5),
        source="double-row tapered roller axlebox bearing 130x240x160 mm of the simulator "
        "(../shared/design/simulator.md, section 5; d and dm approximate)",
    ),
    "skf-6205-2rs-jem": BearingGeometry(
        n_elements=9,
        n_rows=1,
        element_diameter_m=0.3126 * INCH_M,
        pitch_diameter_m=1.537 * INCH_M,
        contact_angle_rad=0.0,
        source="CWRU Bearing Data Center, bearing information page (drive end); "
        "contact angle 0 assumed for this deep groove ball bearing",
    ),
    "skf-6203-2rs-jem": BearingGeometry(
        n_elements=8,
        n_rows=1,
        element_diameter_m=0.2656 * INCH_M,
        pitch_diameter_m=1.122 * INCH_M,
        contact_angle_rad=0.0,
        source="CWRU Bearing Data Center, bearing information page (fan end); "
        "contact angle 0 assumed",
    ),
    "mfpt-nice": BearingGeometry(
        n_elements=8,
        n_rows=1,
        element_diameter_m=0.235 * INCH_M,
        pitch_diameter_m=1.245 * INCH_M,
        contact_angle_rad=0.0,
        source="MFPT Society fault data set (E. Bechhoefer, 2013): NICE bearing, "
        "8 rollers of 0.235 in on a 1.245 in pitch diameter, 0 deg",
    ),
}


def _key(name: str) -> str:
    return "-".join(name.strip().lower().replace("_", " ").split())


def get_bearing(name: str) -> BearingGeometry | FaultOrders:
    """The catalogue bearing called ``name`` (case, spaces and '-' are not significant)."""
    key = _key(name)
    for known, bearing in BEARINGS.items():
        if _key(known) == key:
            return bearing
    raise DetectionError(f"unknown bearing {name!r}; known bearings: {', '.join(sorted(BEARINGS))}")

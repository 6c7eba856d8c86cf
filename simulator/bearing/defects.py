"""Localized raceway defects of the axlebox bearing and their packed table.

A defect is a rectangular spall across one row's raceway: circumferential width b,
depth h. On the outer race it stays at a fixed azimuth; on the inner race it turns with
the axle, ψd(t) = ψd0 + shaft angle. Azimuth ψ is measured from +z (up, the centre of
the load zone of an axlebox carrying the car's weight) positively about +y, the
wheelset's rolling direction.

Packed table ``pack_defects``: float64[n, 5], one row per defect, columns
``RACE`` (0 outer, 1 inner), ``ROW`` (bearing row 0 or 1), ``ANGLE_RAD`` (ψd, or ψd0 for
the inner race), ``WIDTH_M`` (b), ``DEPTH_M`` (h). An empty (0, 5) table is a healthy
bearing.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

RACE, ROW, ANGLE_RAD, WIDTH_M, DEPTH_M = range(5)
N_COLUMNS = 5

MAX_DEFECTS_PER_AXLEBOX = 4  # room in the car model's table, so defects can change mid-run
MIN_WIDTH_M = 0.1e-3
MAX_WIDTH_M = 2.0e-3


class Race(enum.IntEnum):
    """Which raceway carries the defect."""

    OUTER = 0
    INNER = 1


@dataclass(frozen=True)
class RacewayDefect:
    """One localized raceway defect, SI units (width 0.1–2 mm, depth > 0).

    The default angle 0 puts an outer-race defect at the centre of the load zone.
    """

    race: Race
    width_m: float
    depth_m: float = 1.0e-3
    angle_rad: float = 0.0
    row: int = 0

    def __post_init__(self) -> None:
        if not MIN_WIDTH_M <= self.width_m <= MAX_WIDTH_M:
            raise ValueError(
                f"defect width must be within {MIN_WIDTH_M * 1e3}–{MAX_WIDTH_M * 1e3} mm, "
                f"got {self.width_m * 1e3} mm"
            )
        if not self.depth_m > 0:
            raise ValueError(f"defect depth must be positive, got {self.depth_m} m")
        if self.row not in (0, 1):
            raise ValueError(f"defect row must be 0 or 1, got {self.row}")
        Race(self.race)


def pack_defects(defects: Sequence[RacewayDefect]) -> np.ndarray:
    """The float64[n, 5] table read by ``tapered_roller.bearing_force``."""
    table = np.zeros((len(defects), N_COLUMNS))
    for i, defect in enumerate(defects):
        table[i, RACE] = int(defect.race)
        table[i, ROW] = defect.row
        table[i, ANGLE_RAD] = defect.angle_rad
        table[i, WIDTH_M] = defect.width_m
        table[i, DEPTH_M] = defect.depth_m
    return table

"""The running surface of each wheel: true rolling radius, out-of-roundness and flats.

Per wheel (named like its axlebox, ``W1-L`` … ``W4-R``):

- the true rolling radius r (0.46 m new down to 0.43 m worn, design §4); the two wheels of
  an axle may differ by at most ``MAX_AXLE_DIAMETER_DIFFERENCE_M`` (1 mm) in diameter;
- out-of-roundness as a sum of harmonics of the wheel angle θ,
      Δr(θ) = Σ_n a_n·cos(n·θ + φ_n)  (order n, amplitude a_n in m, phase φ_n),
  e.g. the 18th–24th-order polygons of Chinese high-speed wheels;
- wheel flats of length L (10–80 mm) at angle θ_f, of two shapes:
  *fresh*: the chord of length L, Δr(φ) = r·cos φ0 / cos φ − r for |φ| < φ0 = asin(L/2r),
  sharp edges, depth d = r(1 − cos φ0) ≈ L²/(8r);
  *rounded*: a haversine of length L, Δr(s) = −(d/2)(1 + cos(2πs/L)), |s| < L/2
  (s = r·(θ − θ_f) along the tread), depth d = L²/(16r): a fresh flat of length L/√2 worn
  round keeps its depth and grows √2 longer (Zhai, Vehicle–Track Coupled Dynamics, 2020;
  Wu & Thompson, J. Sound Vib. 251, 2002).

The contact reads Δr at the wheel's current spin angle from a table of ``N_ANGLES`` samples
per turn (0.35 mm of tread at r = 0.46 m), with the periodic Catmull–Rom interpolation of
``wheel_profile_m``: Δr > 0 raises the wheel's centre above the rail, a flat lowers it. The
window metadata sent onwards keep the *nominal* radius (what an on-board unit is configured
with); the true values are in ``Window.wheels`` (the truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from simulator.step_kernel import step_kernel

N_ANGLES = 8192
MAX_AXLE_DIAMETER_DIFFERENCE_M = 1.0e-3
RADIUS_RANGE_M = (0.40, 0.50)


@dataclass(frozen=True)
class WheelFlat:
    length_m: float = 0.04
    shape: Literal["fresh", "rounded"] = "rounded"
    angle_rad: float = math.pi  # wheel angle of its centre (the run starts at angle 0)

    def __post_init__(self) -> None:
        if not 0.005 <= self.length_m <= 0.12:
            raise ValueError(f"wheel flat length must lie in 5-120 mm, got {self.length_m} m")
        if self.shape not in ("fresh", "rounded"):
            raise ValueError(f"wheel flat shape must be 'fresh' or 'rounded', got {self.shape!r}")

    def depth_m(self, radius_m: float) -> float:
        """Fresh: r(1 − cos φ0), φ0 = asin(L/2r); rounded: L²/(16r)."""
        if self.shape == "fresh":
            return radius_m * (1 - math.cos(math.asin(self.length_m / (2 * radius_m))))
        return self.length_m**2 / (16 * radius_m)


@dataclass(frozen=True)
class WheelCondition:
    """One wheel: true radius (None: the nominal one), harmonics ((order, amplitude m, phase
    rad), …) and flats."""

    radius_m: float | None = None
    harmonics: tuple[tuple[float, float, float], ...] = ()
    flats: tuple[WheelFlat, ...] = ()

    def __post_init__(self) -> None:
        if self.radius_m is not None and not (
            RADIUS_RANGE_M[0] <= self.radius_m <= RADIUS_RANGE_M[1]
        ):
            raise ValueError(
                f"wheel radius must lie in {RADIUS_RANGE_M[0]}-{RADIUS_RANGE_M[1]} m, "
                f"got {self.radius_m}"
            )
        for h in self.harmonics:
            if len(h) != 3:
                raise ValueError(f"a harmonic is (order, amplitude_m, phase_rad), got {h!r}")
            order, amplitude, _ = h
            if order != int(order) or not 1 <= order <= 200:
                raise ValueError(f"harmonic order must be an integer 1-200, got {order}")
            if not 0 <= amplitude <= 1e-3:
                raise ValueError(f"harmonic amplitude must lie in 0-1 mm, got {amplitude} m")


def true_radii_m(
    wheels: dict[str, WheelCondition], names: tuple[str, ...], nominal_m: float
) -> np.ndarray:
    """(8,) true rolling radius of each wheel; raises if an axle's two wheels differ by more
    than 1 mm in diameter."""
    radii = np.array(
        [
            nominal_m if wheels.get(n, WheelCondition()).radius_m is None else wheels[n].radius_m
            for n in names
        ],
        dtype=float,
    )
    for w in range(len(names) // 2):
        diff = 2 * abs(radii[2 * w] - radii[2 * w + 1])
        if diff > MAX_AXLE_DIAMETER_DIFFERENCE_M + 1e-12:
            raise ValueError(
                f"wheels {names[2 * w]} and {names[2 * w + 1]} differ by {diff * 1e3:.2f} mm in "
                f"diameter; at most {MAX_AXLE_DIAMETER_DIFFERENCE_M * 1e3:.0f} mm on one axle"
            )
    return radii


def radius_deviation_m(condition: WheelCondition, radius_m: float, theta: np.ndarray) -> np.ndarray:
    """Δr(θ) of one wheel at angles θ (rad), m."""
    out = np.zeros_like(theta, dtype=float)
    for order, amplitude, phase in condition.harmonics:
        out += amplitude * np.cos(order * theta + phase)
    for flat in condition.flats:
        phi = np.angle(np.exp(1j * (theta - flat.angle_rad)))  # wrapped to (−π, π]
        if flat.shape == "fresh":
            phi0 = math.asin(flat.length_m / (2 * radius_m))
            inside = np.abs(phi) < phi0
            drop = radius_m * math.cos(phi0) / np.cos(np.where(inside, phi, 0.0)) - radius_m
            out += np.where(inside, drop, 0.0)
        else:
            s = radius_m * phi
            inside = np.abs(s) < 0.5 * flat.length_m
            depth = flat.depth_m(radius_m)
            out -= np.where(
                inside, 0.5 * depth * (1 + np.cos(2 * math.pi * s / flat.length_m)), 0.0
            )
    return out


def wheel_profile_table(
    wheels: dict[str, WheelCondition], names: tuple[str, ...], radii_m: np.ndarray
) -> np.ndarray:
    """(8, N_ANGLES + 3): row k holds Δr of wheel k at θ_j = (j − 1)·2π/N (j = 0 … N + 2), the
    padding wrapping round, for ``wheel_profile_m``."""
    theta = (np.arange(N_ANGLES + 3) - 1) * (2 * math.pi / N_ANGLES)
    table = np.zeros((len(names), N_ANGLES + 3))
    for k, name in enumerate(names):
        condition = wheels.get(name)
        if condition is not None:
            table[k] = radius_deviation_m(condition, float(radii_m[k]), theta)
    return table


@step_kernel()
def wheel_profile_m(table, row, theta):
    """Δr of wheel ``row`` at spin angle θ (rad): periodic Catmull–Rom lookup in ``table``."""
    n = table.shape[1] - 3
    u = theta * (n / (2.0 * math.pi))
    u -= n * math.floor(u / n)
    i = int(u)
    if i >= n:
        i = n - 1
    t = u - i
    p0 = table[row, i]
    p1 = table[row, i + 1]
    p2 = table[row, i + 2]
    p3 = table[row, i + 3]
    a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3
    b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3
    c = -0.5 * p0 + 0.5 * p2
    return ((a * t + b) * t + c) * t + p1


def wheels_truth(
    wheels: dict[str, WheelCondition], names: tuple[str, ...], radii_m: np.ndarray
) -> dict[str, dict]:
    """Per wheel, its true radius, harmonics and flats (with depth) as plain data."""
    out = {}
    for k, name in enumerate(names):
        c = wheels.get(name, WheelCondition())
        r = float(radii_m[k])
        out[name] = {
            "radius_m": r,
            "harmonics": [list(map(float, h)) for h in c.harmonics],
            "flats": [
                {
                    "length_m": f.length_m,
                    "shape": f.shape,
                    "angle_rad": f.angle_rad,
                    "depth_m": f.depth_m(r),
                }
                for f in c.flats
            ],
        }
    return out

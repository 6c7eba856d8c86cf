"""Backend asset ids of the simulated axleboxes, and the registration request bodies.

The simulator's car has wheelsets W1..W4 (W1, W2 in bogie 1; W3, W4 in bogie 2) and a
left and right axlebox on each ("W3-R"). In the backend an axlebox is
``{train}-C{car}-B{bogie}-A{axle}-{side}``: W1 → B1-A1, W2 → B1-A2, W3 → B2-A1, W4 → B2-A2.
"""

from __future__ import annotations

import re
from typing import Any

from simulator.worker.fleet import BEARING_CATALOGUE, Fleet, TrainSpec

SIMULATOR_AXLEBOX = re.compile(r"W([1-4])-([LR])")


def axlebox_in_car(simulator_name: str) -> str:
    """``"W3-R"`` → ``"B2-A1-R"``: bogie = (w − 1)//2 + 1, axle = (w − 1)%2 + 1."""
    match = SIMULATOR_AXLEBOX.fullmatch(simulator_name)
    if not match:
        raise ValueError(f"not a simulator axlebox name (W1-L..W4-R): {simulator_name!r}")
    wheelset, side = int(match.group(1)), match.group(2)
    return f"B{(wheelset - 1) // 2 + 1}-A{(wheelset - 1) % 2 + 1}-{side}"


def simulator_axlebox(in_car: str) -> str:
    """``"B2-A1-R"`` → ``"W3-R"``, the inverse of ``axlebox_in_car``."""
    match = re.fullmatch(r"B([12])-A([12])-([LR])", in_car)
    if not match:
        raise ValueError(f"not an axlebox within a car (B1-A1-L..B2-A2-R): {in_car!r}")
    return f"W{2 * (int(match.group(1)) - 1) + int(match.group(2))}-{match.group(3)}"


def backend_axlebox_id(train_id: str, car: int, simulator_name: str) -> str:
    """The backend id of axlebox ``simulator_name`` of car ``car``: ``T01-C1-B2-A1-R``."""
    return f"{train_id}-C{car}-{axlebox_in_car(simulator_name)}"


def fleet_body(fleet: Fleet) -> dict[str, Any]:
    """Body of ``POST /api/v1/fleets``."""
    return {"id": fleet.name, "name": fleet.name}


def train_body(fleet: Fleet, train: TrainSpec) -> dict[str, Any]:
    """Body of ``POST /api/v1/trains`` (create-if-missing; 409 if a different one exists)."""
    return {
        "id": train.id,
        "fleet_id": fleet.name,
        "name": train.name,
        "cars": train.cars,
        "bearing": {"catalogue": BEARING_CATALOGUE},
        "wheel_radius_m": train.wheel_radius_m,
    }

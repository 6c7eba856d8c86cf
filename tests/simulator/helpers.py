"""Scenario builders shared by the simulator tests."""

from __future__ import annotations

import dataclasses

from simulator import Scenario, load_scenario
from simulator.parameters import IrregularityParameters, SpeedProfile


def smooth(speed_kmh: float = 300.0, **changes: object) -> Scenario:
    """Perfectly smooth track at constant speed."""
    return dataclasses.replace(
        load_scenario("smooth-300kmh"), speed=SpeedProfile.constant(speed_kmh), **changes
    )


def fra(fra_class: int, speed_kmh: float, **changes: object) -> Scenario:
    """FRA class irregularity at constant speed."""
    return dataclasses.replace(
        load_scenario("healthy-300kmh-fra6"),
        irregularity=IrregularityParameters(kind="fra", fra_class=fra_class),
        speed=SpeedProfile.constant(speed_kmh),
        **changes,
    )

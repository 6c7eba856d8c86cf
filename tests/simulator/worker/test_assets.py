"""Simulator axlebox names map one-to-one onto the backend's axlebox ids."""

from __future__ import annotations

import pytest

from simulator.worker.assets import axlebox_in_car, backend_axlebox_id, simulator_axlebox

SIMULATOR_NAMES = [f"W{w}-{s}" for w in range(1, 5) for s in "LR"]


def test_wheelsets_map_to_bogie_and_axle() -> None:
    assert backend_axlebox_id("T01", 1, "W1-L") == "T01-C1-B1-A1-L"
    assert backend_axlebox_id("T01", 2, "W2-R") == "T01-C2-B1-A2-R"
    assert backend_axlebox_id("T01", 1, "W3-R") == "T01-C1-B2-A1-R"
    assert backend_axlebox_id("T01", 3, "W4-L") == "T01-C3-B2-A2-L"


def test_mapping_is_a_bijection_over_the_eight_axleboxes() -> None:
    in_car = [axlebox_in_car(n) for n in SIMULATOR_NAMES]
    assert len(set(in_car)) == 8
    assert [simulator_axlebox(b) for b in in_car] == SIMULATOR_NAMES


@pytest.mark.parametrize("name", ["W5-L", "W1-X", "w1-l", "B1-A1-L"])
def test_bad_names_are_refused(name: str) -> None:
    with pytest.raises(ValueError, match="W1-L"):
        axlebox_in_car(name)

"""Scenarios: TOML/JSON round trips, the named examples, clear errors on bad input."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from simulator import Scenario, list_scenarios, load_scenario, save_scenario
from simulator.bearing.defects import Race, RacewayDefect
from simulator.parameters import IrregularityParameters, SpeedPoint, SpeedProfile


def rich_scenario() -> Scenario:
    return Scenario(
        name="rich",
        irregularity=IrregularityParameters(kind="chinese-ballastless", harmonics=500),
        speed=SpeedProfile((SpeedPoint(0.0, 100.0), SpeedPoint(5.0, 0.0))),
        duration_s=3.0,
        seed=9,
        defects={"W2-R": (RacewayDefect(Race.INNER, width_m=0.6e-3, depth_m=1e-3),)},
    )


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_round_trip(tmp_path: Path, suffix: str) -> None:
    scenario = rich_scenario()
    path = tmp_path / f"s{suffix}"
    save_scenario(scenario, path)
    assert load_scenario(path) == scenario


def test_named_scenarios_ship_and_load() -> None:
    names = list_scenarios()
    assert "healthy-300kmh-fra6" in names
    for name in names:
        scenario = load_scenario(name)
        assert scenario.name == name
    fra6 = load_scenario("healthy-300kmh-fra6")
    assert fra6.irregularity.fra_class == 6
    assert fra6.speed.points[0].speed_kmh == 300.0


def test_partial_file_takes_defaults(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text('name = "p"\n[track.fastening]\nstiffness_vertical_n_m = 29e6\n')
    scenario = load_scenario(path)
    assert scenario.track.fastening.stiffness_vertical_n_m == 29e6
    assert scenario.track.fastening.spacing_m == 0.63
    assert scenario.vehicle == Scenario().vehicle


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[track]\nslabz = 3\n", "unknown keys"),
        ("[speed]\npoints = [[1.0, 100.0]]\n", "starts at time 0"),
        ("[speed]\npoints = [[0.0, 100.0], [0.0, 50.0]]\n", "increase strictly"),
        ("[speed]\npoints = 3\n", "points"),
        ('[[defects]]\naxlebox = "W9-L"\nrace = "outer"\nwidth_m = 5e-4\n', "W1-L"),
        ('[[defects]]\naxlebox = "W1-L"\nrace = "middle"\nwidth_m = 5e-4\n', "race"),
        ('[[defects]]\naxlebox = "W1-L"\nrace = "outer"\nwidth_m = 5e-2\n', "width"),
        ("duration_s = -1\n", "duration_s"),
    ],
)
def test_bad_scenarios_are_rejected_clearly(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_scenario(path)


def test_unknown_source_names_the_examples() -> None:
    with pytest.raises(ValueError, match="healthy-300kmh-fra6"):
        load_scenario("no-such-scenario")


def test_scenario_is_immutable() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        Scenario().seed = 3  # type: ignore[misc]

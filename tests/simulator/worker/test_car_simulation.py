"""How a car of the fleet becomes a simulator scenario, and when its model is rebuilt."""

from __future__ import annotations

import pytest

from simulator.bearing.defects import Race
from simulator.worker.car_simulation import CarSimulation, car_defects, car_seed, scenario_for
from simulator.worker.fleet import parse_fleet
from simulator.worker.schedule import PlannedWindow

FLEET = parse_fleet(
    {
        "name": "F",
        "duration_s": 1000,
        "track": {"irregularity_class": 4},
        "sensor": {"sample_rate_hz": 20480},
        "route": [{"accelerate_to_kmh": 300}],
        "trains": [
            {
                "id": "T1",
                "cars": 2,
                "wheel_radius_m": 0.43,
                "defects": [
                    {"axlebox": "C2-B2-A1-R", "race": "inner", "width_mm": 0.6},
                    {
                        "axlebox": "C1-B1-A2-L",
                        "race": "outer",
                        "width_mm": [0.2, 1.2],
                        "start_s": 100,
                        "end_s": 600,
                    },
                ],
            },
            {"id": "T2"},
        ],
    }
)
TRAIN = FLEET.trains[0]


def test_defects_land_on_the_simulator_axlebox_of_their_car() -> None:
    assert list(car_defects(TRAIN, 1)) == ["W2-L"]
    assert list(car_defects(TRAIN, 2)) == ["W3-R"]
    assert car_defects(FLEET.trains[1], 1) == {}


def test_every_car_of_every_train_and_every_rebuild_has_its_own_seed() -> None:
    seeds = {
        car_seed(t, c, b) for t in FLEET.trains for c in range(1, t.cars + 1) for b in range(50)
    }
    assert len(seeds) == 3 * 50


def test_scenario_carries_track_sensor_wheels_speed_and_defect_widths() -> None:
    scenario = scenario_for(FLEET, TRAIN, 2, 80.0, {"W3-R": 0.6e-3})
    assert scenario.irregularity.kind == "fra" and scenario.irregularity.fra_class == 4
    assert scenario.sensor.sample_rate_hz == 20480
    assert scenario.vehicle.wheelset.wheel_radius_m == 0.43
    assert scenario.speed.points[0].speed_kmh == pytest.approx(288.0)
    assert scenario.seed == car_seed(TRAIN, 2)
    (defect,) = scenario.defects["W3-R"]
    assert defect.race == Race.INNER and defect.width_m == pytest.approx(0.6e-3)
    assert set(scenario.defects) == {"W3-R"}


def test_model_is_rebuilt_only_when_the_speed_or_a_defect_step_changes() -> None:
    car = CarSimulation(FLEET, TRAIN, 1)  # builds nothing until the first window
    cruising = car.model_state(PlannedWindow(9, 90.0, 83.3))
    assert cruising == (83.3, (None,))  # the defect appears at 100 s
    car.state = cruising
    assert not car._needs_new_model(car.model_state(PlannedWindow(9, 95.0, 83.4)))
    assert car._needs_new_model(car.model_state(PlannedWindow(10, 95.0, 80.0)))  # braking
    car.state = car.model_state(PlannedWindow(10, 100.0, 83.3))
    assert car.state[1][0] == pytest.approx(0.2e-3)
    # 0.2 → 1.2 mm over 500 s: the next 0.1 mm step (0.3 mm, rounded) from 125 s
    assert not car._needs_new_model(car.model_state(PlannedWindow(12, 120.0, 83.3)))
    assert car._needs_new_model(car.model_state(PlannedWindow(13, 130.0, 83.3)))

"""Bearing kinematics against published defect orders and the simulator's design figures."""

from __future__ import annotations

import math

import pytest

from backend.detection import (
    BEARINGS,
    BearingGeometry,
    DetectionError,
    FaultOrders,
    get_bearing,
    shaft_rate_hz,
)


@pytest.mark.parametrize(
    ("name", "bpfo", "bpfi", "ftf", "bsf"),
    [
        # CWRU bearing information page (BSF = half its "rolling element" column)
        ("SKF 6205-2RS JEM", 3.5848, 5.4152, 0.39828, 2.35675),
        ("skf-6203-2rs-jem", 3.0530, 4.9469, 0.3817, 1.9937),
        # MFPT data set documentation: BPFO 3.245 x, BPFI 4.755 x
        ("MFPT NICE", 3.245, 4.755, 0.4056, 2.5546),
    ],
)
def test_catalogue_reproduces_published_orders(
    name: str, bpfo: float, bpfi: float, ftf: float, bsf: float
) -> None:
    orders = get_bearing(name).orders()
    assert orders.bpfo == pytest.approx(bpfo, abs=6e-4)
    assert orders.bpfi == pytest.approx(bpfi, abs=6e-4)
    assert orders.ftf == pytest.approx(ftf, abs=6e-4)
    assert orders.bsf == pytest.approx(bsf, abs=6e-4)


def test_axlebox_bearing_matches_the_design_document_at_300_kmh() -> None:
    fr = shaft_rate_hz(300.0, 0.46)
    freqs = get_bearing("axlebox-trb-130x240").frequencies_hz(fr)
    assert fr == pytest.approx(28.8, abs=0.05)
    assert freqs["bpfo"] == pytest.approx(264, rel=0.01)
    assert freqs["bpfi"] == pytest.approx(341, rel=0.01)


def test_every_geometry_obeys_the_kinematic_identities() -> None:
    for bearing in BEARINGS.values():
        assert isinstance(bearing, BearingGeometry) and bearing.source
        o = bearing.orders()
        assert o.bpfo + o.bpfi == pytest.approx(bearing.n_elements)
        assert o.bpfo == pytest.approx(bearing.n_elements * o.ftf)


def test_unknown_bearing_lists_the_known_names() -> None:
    with pytest.raises(DetectionError, match="axlebox-trb-130x240"):
        get_bearing("no such bearing")


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(n_elements=2, n_rows=1, element_diameter_m=0.01, pitch_diameter_m=0.05),
        dict(n_elements=9, n_rows=0, element_diameter_m=0.01, pitch_diameter_m=0.05),
        dict(n_elements=9, n_rows=1, element_diameter_m=0.06, pitch_diameter_m=0.05),
    ],
)
def test_impossible_geometry_is_refused(kwargs: dict) -> None:
    with pytest.raises(DetectionError):
        BearingGeometry(contact_angle_rad=0.0, **kwargs)


def test_orders_must_be_positive_and_speed_too() -> None:
    with pytest.raises(DetectionError, match="bpfi"):
        FaultOrders(bpfo=3.0, bpfi=-1.0, ftf=0.4, bsf=2.0)
    with pytest.raises(DetectionError):
        shaft_rate_hz(0.0, 0.46)
    assert shaft_rate_hz(100.0, 0.46) == pytest.approx(100 / 3.6 / (2 * math.pi * 0.46))

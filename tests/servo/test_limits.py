"""Tests of dostudy.servo.limits: the stability limit of the conventional DO and the baseline rules."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dostudy.do import conventional_do
from dostudy.errors import InvalidParameterError
from dostudy.models import hdd_models
from dostudy.servo import (
    STRUCTURES,
    baseline_bandwidth,
    conventional_do_stability_limit,
    outer_loop,
    servo_loop,
)


@pytest.fixture(scope="module")
def hdd():
    return hdd_models()


@pytest.fixture(scope="module")
def outer(hdd):
    return outer_loop(hdd.P_n, hdd.P_id)


def test_baseline_bandwidth_rules():
    assert baseline_bandwidth() == 1000.0
    assert baseline_bandwidth("outer_crossover", outer_crossover_hz=960.0) == 960.0
    assert baseline_bandwidth("half_stability_limit", stability_limit_hz=2000.0) == 1000.0
    with pytest.raises(InvalidParameterError, match="needs stability_limit_hz"):
        baseline_bandwidth("half_stability_limit")
    with pytest.raises(InvalidParameterError, match="unknown baseline rule"):
        baseline_bandwidth("guess")


@pytest.mark.parametrize("structure", STRUCTURES)
def test_stability_limit_bracketed(hdd, outer, structure):
    lim = conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, structure=structure, rtol=1e-3)
    assert lim.stable_hz < lim.limit_hz < lim.unstable_hz
    assert lim.unstable_hz / lim.stable_hz - 1 <= 1e-3
    for bw, stable in ((lim.stable_hz, True), (lim.unstable_hz, False)):
        do = conventional_do(hdd.P_n, bandwidth_hz=bw)
        assert servo_loop(hdd.P_id, outer.C, do, structure=structure).stable is stable
    # the limit lies between the outer crossover and the resonance (5.93 kHz)
    assert 960.0 < lim.limit_hz < 5930.0
    assert lim.spectral_abscissa[0] < 0 <= lim.spectral_abscissa[1]


def test_stability_limit_bad_range(hdd, outer):
    with pytest.raises(InvalidParameterError, match="stays stable"):
        conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, f_lo_hz=1.0, f_hi_hz=100.0)
    with pytest.raises(InvalidParameterError, match="already unstable"):
        conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, f_lo_hz=1e4, f_hi_hz=1e5)


@given(bw=st.floats(min_value=50.0, max_value=2000.0))
def test_conventional_do_stable_below_limit_property(hdd, outer, bw):
    # below the measured limit (about 2.55 kHz) every bandwidth tried is stable
    do = conventional_do(hdd.P_n, bandwidth_hz=bw)
    assert servo_loop(hdd.P_id, outer.C, do).stable

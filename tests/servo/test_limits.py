"""Tests of dostudy.servo.limits: the stability limit of the conventional DO and the baseline rules."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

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
from tests.scopes import MODULE


@pytest.fixture(scope=MODULE)
def hdd():
    return hdd_models()


@pytest.fixture(scope=MODULE)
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


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_stability_limit_without_bisection_and_with_an_iteration_cap(hdd, outer):
    # rtol larger than the scan step: no bisection, the bracket is the scan's own transition
    lim = conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, rtol=10.0)
    assert lim.iterations == 0
    grid = np.geomspace(10.0, 1e5, 41)
    k = int(np.searchsorted(grid, lim.unstable_hz))
    assert_allclose([lim.stable_hz, lim.unstable_hz], grid[[k - 1, k]], rtol=1e-12)
    assert isinstance(lim.spectral_abscissa[0], float) and lim.spectral_abscissa[0] < 0
    assert lim.spectral_abscissa[1] >= 0
    assert_allclose(lim.limit_hz, math.sqrt(lim.stable_hz * lim.unstable_hz), rtol=1e-12)
    # an iteration cap stops the bisection after exactly max_iter halvings (in log frequency)
    capped = conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, rtol=1e-12, max_iter=3)
    assert capped.iterations == 3
    assert_allclose(math.log(capped.unstable_hz / capped.stable_hz),
                    math.log(lim.unstable_hz / lim.stable_hz) / 8, rtol=1e-9)
    assert lim.stable_hz <= capped.stable_hz < capped.unstable_hz <= lim.unstable_hz


def test_stability_limit_range_checks(hdd, outer):
    for kw in (dict(f_lo_hz=100.0, f_hi_hz=100.0), dict(f_lo_hz=200.0, f_hi_hz=100.0), dict(n_scan=1)):
        with pytest.raises(InvalidParameterError, match="need f_lo_hz < f_hi_hz and n_scan >= 2"):
            conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, **kw)
    with pytest.raises(InvalidParameterError, match="f_hi_hz"):
        conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, f_hi_hz=-1.0)
    with pytest.raises(InvalidParameterError, match="^outer_crossover_hz "):
        baseline_bandwidth("outer_crossover", outer_crossover_hz=-1.0)

"""Tests of dostudy.loops: outer loop (eq. 28), conventional DO, interconnection, stability limit."""

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy import loops
from dostudy.errors import InvalidParameterError, ModelError, NotSISOError
from dostudy.models import hdd_models


@pytest.fixture(scope="module")
def hdd():
    return hdd_models()


@pytest.fixture(scope="module")
def outer(hdd):
    return loops.outer_loop(hdd.P_n, hdd.P_id)


# ---------------------------------------------------------------- outer loop
def test_outer_loop_crossover_960_hz(outer, hdd):
    assert abs(outer.crossover_hz - 960.0) <= 0.01 * 960.0
    # independent check with python-control's margin (its wcp is the gain crossover [rad/s])
    gm, pm, wcg, wcp = control.margin(hdd.P_id * control.tf(outer.C))
    assert_allclose(wcp / (2 * math.pi), outer.crossover_hz, rtol=1e-5, atol=1e-6)
    assert_allclose(pm, outer.pm_deg, rtol=1e-5, atol=1e-6)
    assert_allclose(20 * math.log10(gm), outer.gm_db, rtol=1e-5, atol=1e-6)


def test_outer_loop_margins_reasonable_and_stable(outer):
    assert outer.gm_db > 6.0
    assert 30.0 < outer.pm_deg < 70.0
    assert np.all(outer.poles.real < 0)
    assert outer.poles.size == 6  # P_id (4: P_n and P_r) + estimator-based controller (2)


def test_outer_controller_is_eq28(outer):
    # C = ss(A - B K - L C_n, L, K, 0) in the realization of eq. (27)
    A, B, Cn = outer.plant.A, outer.plant.B, outer.plant.C
    assert_allclose(outer.C.A, A - B @ outer.K - outer.L @ Cn, rtol=1e-12, atol=1e-9)
    assert_allclose(outer.C.B, outer.L, rtol=1e-12, atol=0)
    assert_allclose(outer.C.C, outer.K, rtol=1e-12, atol=0)
    # regulator and estimator poles where the design put them
    wr = 2 * math.pi * outer.regulator_wn_hz
    reg = np.linalg.eigvals(A - B @ outer.K)
    est = np.linalg.eigvals(A - outer.L @ Cn)
    assert_allclose(np.sort(np.abs(reg)), [wr, wr], rtol=1e-8, atol=0)
    assert_allclose(np.sort(np.abs(est)), [3 * wr, 3 * wr], rtol=1e-8, atol=0)
    assert_allclose(-reg.real / np.abs(reg), [0.7, 0.7], rtol=1e-8, atol=1e-12)


def test_physical_realization_matches_pn(hdd):
    sys = loops.physical_realization(hdd.P_n)
    f = np.logspace(0, 5, 50)
    assert_allclose(loops.freqresp(sys, f), loops.freqresp(hdd.P_n, f), rtol=1e-10, atol=0)
    # states [y, dy/dt]: C = [1, 0]
    assert_allclose(sys.C, [[1.0, 0.0]], rtol=0, atol=0)


@pytest.mark.parametrize("target", [500.0, 1500.0])
def test_outer_loop_other_targets(hdd, target):
    o = loops.outer_loop(hdd.P_n, hdd.P_id, crossover_hz=target)
    assert abs(o.crossover_hz - target) <= 1e-3 * target


def test_outer_loop_bad_input(hdd):
    with pytest.raises(InvalidParameterError, match="method"):
        loops.outer_loop(hdd.P_n, hdd.P_id, method="lqg")
    with pytest.raises(InvalidParameterError, match="crossover_hz"):
        loops.outer_loop(hdd.P_n, hdd.P_id, crossover_hz=float("nan"))
    with pytest.raises(InvalidParameterError, match="estimator_ratio"):
        loops.outer_loop(hdd.P_n, hdd.P_id, estimator_ratio=0.5)
    with pytest.raises(InvalidParameterError, match="no regulator frequency"):
        loops.outer_loop(hdd.P_n, hdd.P_id, crossover_hz=1e7)
    with pytest.raises(ModelError, match="strictly proper"):
        loops.physical_realization(control.tf([1, 1], [1, 2]))


# ---------------------------------------------------------------- margins
def test_margins_analytic_integrator():
    # L = k/s: crossover at k/(2 pi) Hz, PM = 90 deg, no phase crossover
    k = 2 * math.pi * 100.0
    m = loops.stability_margins(control.tf([k], [1, 0]))
    assert_allclose(m.crossover_hz, 100.0, rtol=1e-9, atol=0)
    assert_allclose(m.pm_deg, 90.0, rtol=1e-9, atol=1e-9)
    assert m.gm_db == math.inf


def test_margins_analytic_triple_pole():
    # L = k/(s+1)^3: phase -180 at w = sqrt(3), |L| = k/8 there -> GM = 8/k
    k = 4.0
    m = loops.stability_margins(control.tf([k], [1, 3, 3, 1]), f_min_hz=1e-3, f_max_hz=10)
    assert_allclose(m.gm_hz * 2 * math.pi, math.sqrt(3), rtol=1e-8, atol=0)
    assert_allclose(m.gm_db, 20 * math.log10(8 / k), rtol=1e-8, atol=1e-9)


# ---------------------------------------------------------------- conventional DO
@pytest.mark.parametrize("family", ["butterworth", "binomial"])
def test_lowpass_q_unit_dc_and_bandwidth(family):
    Q = loops.lowpass_q(1000.0, 3, family=family)
    assert_allclose(loops.freqresp(Q, np.array([0.0])), [1.0], rtol=1e-12, atol=1e-12)
    mag = abs(loops.freqresp(Q, np.array([1000.0]))[0])
    expected = 1 / math.sqrt(2) if family == "butterworth" else 2 ** (-1.5)
    assert_allclose(mag, expected, rtol=1e-9, atol=0)


def test_conventional_do_equals_formula(hdd):
    do = loops.conventional_do(hdd.P_n, bandwidth_hz=800.0)
    Q = do.Q
    f = np.logspace(0, 5, 60)
    q = loops.freqresp(Q, f)
    pn = loops.freqresp(hdd.P_n, f)
    expected = q / (1 - q) / pn  # eq. (14)
    assert_allclose(loops.freqresp(do.C_DO, f), expected, rtol=1e-8, atol=0)
    Cu = control.ss(do.block.A, do.block.B[:, 1:], do.block.C, do.block.D[:, 1:])
    assert_allclose(loops.freqresp(Cu, f), -q / (1 - q), rtol=1e-8, atol=0)
    assert do.q_order == 2 and do.order == 2  # Q of the relative degree of P_n


def test_conventional_do_bad_input(hdd):
    with pytest.raises(ModelError, match="improper"):
        loops.conventional_do(hdd.P_n, bandwidth_hz=100.0, order=1)
    with pytest.raises(InvalidParameterError, match="bandwidth_hz"):
        loops.conventional_do(hdd.P_n, bandwidth_hz=-1.0)
    with pytest.raises(ModelError, match="non-minimum phase"):
        loops.conventional_do(control.tf([-1, 1], [1, 2, 1]), bandwidth_hz=10.0)
    with pytest.raises(InvalidParameterError, match="family"):
        loops.lowpass_q(10.0, 2, family="chebyshev")
    with pytest.raises(InvalidParameterError, match="damping"):
        loops.lowpass_q(10.0, 3, damping=0.5)


def test_baseline_bandwidth_rules():
    assert loops.baseline_bandwidth() == 1000.0
    assert loops.baseline_bandwidth("outer_crossover", outer_crossover_hz=960.0) == 960.0
    assert loops.baseline_bandwidth("half_stability_limit", stability_limit_hz=2000.0) == 1000.0
    with pytest.raises(InvalidParameterError, match="needs stability_limit_hz"):
        loops.baseline_bandwidth("half_stability_limit")
    with pytest.raises(InvalidParameterError, match="unknown baseline rule"):
        loops.baseline_bandwidth("guess")


# ---------------------------------------------------------------- interconnection
def test_closed_loop_no_do_matches_feedback(hdd, outer):
    cl = loops.closed_loop(hdd.P_id, outer.C)
    assert cl.stable
    f = np.logspace(0, 5, 80)
    L = loops.freqresp(hdd.P_id, f) * loops.freqresp(outer.C, f)
    assert_allclose(loops.freqresp(cl.transfer("u_Pin"), f), 1 / (1 + L), rtol=1e-8, atol=1e-12)
    assert_allclose(
        loops.freqresp(cl.transfer("y"), f), loops.freqresp(hdd.P_id, f) / (1 + L), rtol=1e-8, atol=1e-16
    )
    assert_allclose(np.sort_complex(cl.poles), np.sort_complex(outer.poles), rtol=1e-8, atol=1e-6)


@pytest.mark.parametrize("structure", loops.STRUCTURES)
def test_closed_loop_with_conventional_do(hdd, outer, structure):
    do = loops.conventional_do(hdd.P_n, bandwidth_hz=1000.0)
    cl = loops.closed_loop(hdd.P_id, outer.C, do, structure=structure)
    assert cl.stable
    assert cl.poles.size == 4 + 2 + do.order  # every state of the interconnection
    f = np.logspace(0, 5, 80)
    p = loops.freqresp(hdd.P_id, f)
    c = loops.freqresp(outer.C, f)
    q = loops.freqresp(do.Q, f)
    pn = loops.freqresp(hdd.P_n, f)
    if structure == "parallel":
        ctot = c + q / (1 - q) / pn
    else:
        ctot = (1 + q / (1 - q)) * c + q / (1 - q) / pn
    assert_allclose(loops.freqresp(cl.L_total, f), p * ctot, rtol=1e-7, atol=0)
    assert_allclose(loops.freqresp(cl.transfer("u_Pin"), f), 1 / (1 + p * ctot), rtol=1e-7, atol=1e-12)
    # y = P_id u_Pin always: y/d and u_Pin/d have the same ratio between designs
    assert_allclose(
        loops.freqresp(cl.transfer("y"), f),
        p * loops.freqresp(cl.transfer("u_Pin"), f),
        rtol=1e-7,
        atol=1e-16,
    )


def test_closed_loop_detects_instability(hdd, outer):
    do = loops.conventional_do(hdd.P_n, bandwidth_hz=5000.0)
    cl = loops.closed_loop(hdd.P_id, outer.C, do)
    assert not cl.stable
    assert cl.spectral_abscissa > 0


def test_closed_loop_bad_input(hdd, outer):
    with pytest.raises(InvalidParameterError, match="structure"):
        loops.closed_loop(hdd.P_id, outer.C, structure="series")
    with pytest.raises(NotSISOError):
        loops.closed_loop(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))), outer.C)
    cl = loops.closed_loop(hdd.P_id, outer.C)
    with pytest.raises(InvalidParameterError, match="unknown output"):
        cl.transfer("z")


# ---------------------------------------------------------------- stability limit
@pytest.mark.parametrize("structure", loops.STRUCTURES)
def test_stability_limit_bracketed(hdd, outer, structure):
    lim = loops.conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, structure=structure, rtol=1e-3)
    assert lim.stable_hz < lim.limit_hz < lim.unstable_hz
    assert lim.unstable_hz / lim.stable_hz - 1 <= 1e-3
    for bw, stable in ((lim.stable_hz, True), (lim.unstable_hz, False)):
        do = loops.conventional_do(hdd.P_n, bandwidth_hz=bw)
        assert loops.closed_loop(hdd.P_id, outer.C, do, structure=structure).stable is stable
    # the limit lies between the outer crossover and the resonance (5.93 kHz)
    assert 960.0 < lim.limit_hz < 5930.0


def test_stability_limit_bad_range(hdd, outer):
    with pytest.raises(InvalidParameterError, match="stays stable"):
        loops.conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, f_lo_hz=1.0, f_hi_hz=100.0)
    with pytest.raises(InvalidParameterError, match="already unstable"):
        loops.conventional_do_stability_limit(hdd.P_n, hdd.P_id, outer.C, f_lo_hz=1e4, f_hi_hz=1e5)


@given(bw=st.floats(min_value=50.0, max_value=2000.0))
def test_conventional_do_stable_below_limit_property(hdd, outer, bw):
    # below the measured limit (about 2.55 kHz) every bandwidth tried is stable
    do = loops.conventional_do(hdd.P_n, bandwidth_hz=bw)
    assert loops.closed_loop(hdd.P_id, outer.C, do).stable

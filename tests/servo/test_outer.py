"""Tests of dostudy.servo.outer: the estimator-based state feedback of eq. (28)."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ModelError
from dostudy.lti import LoopMargins, loop_margins
from dostudy.servo import outer_loop, physical_realization
from tests.servo.helpers import fhz


def test_outer_loop_crossover_960_hz(outer, hdd):
    assert abs(outer.crossover_hz - 960.0) <= 0.01 * 960.0
    # independent check with python-control's margin (its wcp is the gain crossover [rad/s])
    gm, pm, wcg, wcp = control.margin(hdd.P_id * control.tf(outer.C))
    assert_allclose(wcp / (2 * math.pi), outer.crossover_hz, rtol=1e-5, atol=1e-6)
    assert_allclose(pm, outer.pm_deg, rtol=1e-5, atol=1e-6)
    assert_allclose(20 * math.log10(gm), outer.gm_db, rtol=1e-5, atol=1e-6)
    assert_allclose(wcg / (2 * math.pi), outer.gm_hz, rtol=1e-5, atol=1e-6)


def test_outer_loop_margins_are_those_of_the_margin_engine(outer, hdd):
    # OuterLoop.margins is the LoopMargins of P_id C [rad/s]; the Hz properties read it
    assert isinstance(outer.margins, LoopMargins)
    ref = loop_margins(hdd.P_id * control.tf(outer.C))
    assert_allclose(outer.margins.crossover_w, ref.crossover_w, rtol=1e-12, atol=0)
    assert_allclose(outer.crossover_hz, outer.margins.crossover_w / (2 * math.pi), rtol=1e-15, atol=0)
    assert_allclose(outer.gm_hz, outer.margins.w_gm / (2 * math.pi), rtol=1e-15, atol=0)
    assert outer.gm_db == outer.margins.gm_db and outer.pm_deg == outer.margins.pm_deg
    assert outer.margins.closed_loop_stable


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
    sys = physical_realization(hdd.P_n)
    f = np.logspace(0, 5, 50)
    assert_allclose(fhz(sys, f), fhz(hdd.P_n, f), rtol=1e-10, atol=0)
    # states [y, dy/dt]: C = [1, 0]
    assert_allclose(sys.C, [[1.0, 0.0]], rtol=0, atol=0)


@pytest.mark.parametrize("target", [500.0, 1500.0])
def test_outer_loop_other_targets(hdd, target):
    o = outer_loop(hdd.P_n, hdd.P_id, crossover_hz=target)
    assert abs(o.crossover_hz - target) <= 1e-3 * target


def test_outer_loop_bad_input(hdd):
    with pytest.raises(InvalidParameterError, match="method"):
        outer_loop(hdd.P_n, hdd.P_id, method="lqg")
    with pytest.raises(InvalidParameterError, match="crossover_hz"):
        outer_loop(hdd.P_n, hdd.P_id, crossover_hz=float("nan"))
    with pytest.raises(InvalidParameterError, match="estimator_ratio"):
        outer_loop(hdd.P_n, hdd.P_id, estimator_ratio=0.5)
    with pytest.raises(InvalidParameterError, match="no regulator frequency"):
        outer_loop(hdd.P_n, hdd.P_id, crossover_hz=1e7)
    with pytest.raises(ModelError, match="strictly proper"):
        physical_realization(control.tf([1, 1], [1, 2]))


def test_outer_loop_pinned(outer):
    # pinned values of the study's outer loop (960 Hz target, regulator zeta 0.7, estimator 3x
    # faster with zeta 0.7), as printed by notebook 01; an estimator damping x 0.8 (GM 10.19 ->
    # 9.10 dB, crossover still 960 Hz) must fail here
    assert_allclose(outer.K, [[1548.2049810, 0.39185596473]], rtol=1e-6)
    assert_allclose(outer.L.ravel(), [2.1553197285e4, 2.3710906996e8], rtol=1e-6)
    assert_allclose(outer.crossover_hz, 960.0, rtol=1e-4)
    assert_allclose(outer.gm_db, 10.194544, rtol=1e-5)
    assert_allclose(outer.pm_deg, 42.624818, rtol=1e-5)
    assert_allclose(outer.gm_hz, 2855.4638, rtol=1e-5)
    assert_allclose(outer.regulator_wn_hz, 833.40397, rtol=1e-5)


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


@pytest.mark.parametrize("zeta, zeta_e", [(0.7, 0.7), (0.5, 1.2), (1.3, 0.9)])
def test_separation_principle_places_every_pole(hdd, zeta, zeta_e):
    # P_n C has the regulator and the estimator poles as closed-loop poles (separation), the
    # pairs w (-zeta +- j sqrt(1 - zeta^2)), or w (-zeta +- sqrt(zeta^2 - 1)) when zeta >= 1
    o = outer_loop(hdd.P_n, hdd.P_id, regulator_zeta=zeta, estimator_zeta=zeta_e, estimator_ratio=4.0)
    wr = 2 * math.pi * o.regulator_wn_hz

    def pair(w, z):
        if z < 1:
            return [w * complex(-z, math.sqrt(1 - z * z)), w * complex(-z, -math.sqrt(1 - z * z))]
        r = math.sqrt(z * z - 1)
        return [w * (-z + r), w * (-z - r)]

    expected = np.sort_complex(np.array(pair(wr, zeta) + pair(4.0 * wr, zeta_e)))
    A, B, Cn = o.plant.A, o.plant.B, o.plant.C
    reg = np.linalg.eigvals(A - B @ o.K)
    assert_allclose(np.sort_complex(reg), np.sort_complex(pair(wr, zeta)), rtol=1e-8)
    assert_allclose(np.sort_complex(np.linalg.eigvals(A - o.L @ Cn)), np.sort_complex(pair(4.0 * wr, zeta_e)),
                    rtol=1e-8)
    cl = control.feedback(control.ss(hdd.P_n) * o.C, 1)
    assert_allclose(np.sort_complex(np.linalg.eigvals(cl.A)), expected, rtol=1e-7)


def test_physical_realization_odd_order_and_zeros():
    # 6e6 / (s (s + 100)(s + 3000)): states [y, y', y''], C = [1, 0, 0], B = [0, 0, b0]
    P = control.tf([6e6], [1.0, 3100.0, 3e5, 0.0])
    sys = physical_realization(P)
    assert_allclose(sys.C, [[1.0, 0.0, 0.0]], atol=0)
    assert_allclose(sys.B, [[0.0], [0.0], [6e6]], atol=0)
    assert_allclose(sys.A, [[0, 1, 0], [0, 0, 1], [0, -3e5, -3100.0]], atol=0)
    f = np.logspace(0, 4, 30)
    assert_allclose(fhz(sys, f), fhz(P, f), rtol=1e-10)
    # with zeros: the observable canonical form, same transfer function, C = [1, 0, 0]
    Pz = control.tf([2.0, 5.0, 8.0], [2.0, 6.0, 10.0, 4.0])  # non-monic, relative degree 1
    sz = physical_realization(Pz)
    assert sz.nstates == 3 and np.all(np.asarray(sz.D) == 0)
    assert_allclose(sz.C, [[1.0, 0.0, 0.0]], atol=0)
    assert_allclose(sz.A[:, 0], [-3.0, -5.0, -2.0], rtol=1e-15)
    assert_allclose(sz.A[:, 1:], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]], atol=0)
    assert_allclose(sz.B.ravel(), [1.0, 2.5, 4.0], rtol=1e-15)
    assert_allclose(fhz(sz, f), fhz(Pz, f), rtol=1e-10)
    # relative degree 1 without zeros is allowed (strictly proper), bi-proper is not
    assert physical_realization(control.tf([3.0], [1.0, 2.0])).nstates == 1
    with pytest.raises(ModelError, match="needs a strictly proper P_n"):
        physical_realization(control.tf([1.0, 0.0], [1.0, 2.0]))


def test_outer_loop_parameter_checks(hdd):
    with pytest.raises(InvalidParameterError, match="estimator_zeta must lie in"):
        outer_loop(hdd.P_n, hdd.P_id, estimator_zeta=1.6)
    with pytest.raises(InvalidParameterError, match="regulator_zeta must lie in"):
        outer_loop(hdd.P_n, hdd.P_id, regulator_zeta=2.0)
    with pytest.raises(InvalidParameterError, match="estimator_ratio"):
        outer_loop(hdd.P_n, hdd.P_id, estimator_ratio=-1.0)
    tail = "Hz crossover of P_id C; change the damping ratios or the estimator ratio$"
    with pytest.raises(InvalidParameterError, match=tail):
        outer_loop(hdd.P_n, hdd.P_id, crossover_hz=1e7)


def test_odd_order_plant_gets_a_real_pole_at_minus_wn():
    # 1e4 / (s (s + 10)(s + 20)): n = 3, one pair w (-zeta +- j sqrt(1 - zeta^2)) and one real pole -w
    P = control.tf([1e4], [1.0, 30.0, 200.0, 0.0])
    o = outer_loop(P, P, crossover_hz=5.0)
    assert abs(o.crossover_hz - 5.0) <= 1e-3 * 5.0
    wr = 2 * math.pi * o.regulator_wn_hz
    z = math.sqrt(1 - 0.49)
    reg = np.linalg.eigvals(o.plant.A - o.plant.B @ o.K)
    est = np.linalg.eigvals(o.plant.A - o.L @ o.plant.C)
    unit = np.array([-1.0, -0.7 + 1j * z, -0.7 - 1j * z])
    assert_allclose(np.sort_complex(reg), np.sort_complex(wr * unit), rtol=1e-8)
    assert_allclose(np.sort_complex(est), np.sort_complex(3 * wr * unit), rtol=1e-8)

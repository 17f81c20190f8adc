"""Tests of dostudy.servo.loop: the servo interconnection of Figure 1 with a DO in either wiring."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.do import CompensatorSpec, allpass_inverse, conventional_do, do_controller
from dostudy.errors import InvalidParameterError, NotSISOError
from dostudy.models import ModelType, classify, sp_weight
from dostudy.servo import STRUCTURES, ServoLoop, servo_loop
from dostudy.synthesis import design_q
from tests.scopes import MODULE
from tests.servo.helpers import fhz


def test_closed_loop_no_do_matches_feedback(hdd, outer):
    cl = servo_loop(hdd.P_id, outer.C)
    assert isinstance(cl, ServoLoop) and cl.stable and cl.L_do is None
    f = np.logspace(0, 5, 80)
    L = fhz(hdd.P_id, f) * fhz(outer.C, f)
    assert_allclose(fhz(cl.transfer("u_Pin"), f), 1 / (1 + L), rtol=1e-8, atol=1e-12)
    assert_allclose(fhz(cl.transfer("y"), f), fhz(hdd.P_id, f) / (1 + L), rtol=1e-8, atol=1e-16)
    assert_allclose(np.sort_complex(cl.poles), np.sort_complex(outer.poles), rtol=1e-8, atol=1e-6)
    assert_allclose(fhz(cl.L_outer, f), L, rtol=1e-8, atol=0)
    assert_allclose(fhz(cl.transfer("d_hat"), f), 0.0, rtol=0, atol=0)


@pytest.mark.parametrize("structure", STRUCTURES)
def test_closed_loop_with_conventional_do(hdd, outer, structure):
    do = conventional_do(hdd.P_n, bandwidth_hz=1000.0)
    cl = servo_loop(hdd.P_id, outer.C, do, structure=structure)
    assert cl.stable and cl.structure == structure
    assert cl.poles.size == 4 + 2 + do.order  # every state of the interconnection
    f = np.logspace(0, 5, 80)
    p = fhz(hdd.P_id, f)
    c = fhz(outer.C, f)
    q = fhz(do.Q, f)
    pn = fhz(hdd.P_n, f)
    if structure == "parallel":
        ctot = c + q / (1 - q) / pn
    else:
        ctot = (1 + q / (1 - q)) * c + q / (1 - q) / pn
    assert_allclose(fhz(cl.L_total, f), p * ctot, rtol=1e-7, atol=0)
    assert_allclose(fhz(cl.L_do, f), p * q / (1 - q) / pn, rtol=1e-7, atol=0)
    assert_allclose(fhz(cl.transfer("u_Pin"), f), 1 / (1 + p * ctot), rtol=1e-7, atol=1e-12)
    # y = P_id u_Pin always: y/d and u_Pin/d have the same ratio between designs
    assert_allclose(
        fhz(cl.transfer("y"), f),
        p * fhz(cl.transfer("u_Pin"), f),
        rtol=1e-7,
        atol=1e-16,
    )


def test_closed_loop_detects_instability(hdd, outer):
    do = conventional_do(hdd.P_n, bandwidth_hz=5000.0)
    cl = servo_loop(hdd.P_id, outer.C, do)
    assert not cl.stable
    assert cl.spectral_abscissa > 0


def test_closed_loop_bad_input(hdd, outer):
    with pytest.raises(InvalidParameterError, match="structure"):
        servo_loop(hdd.P_id, outer.C, structure="series")
    mimo = control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(NotSISOError, match="^P_id must be SISO"):
        servo_loop(mimo, outer.C)
    with pytest.raises(NotSISOError, match="^C must be SISO"):
        servo_loop(hdd.P_id, mimo)
    cl = servo_loop(hdd.P_id, outer.C)
    with pytest.raises(InvalidParameterError, match="unknown output"):
        cl.transfer("z")


# ---------------------------------------------------------------- Figure-1 wiring, non-minimum phase
#
# P_n = 3 (4 - s) / ((s + 1)(s + 6)) has the RHP zero s = 4 (B_us = s - 4, B_bar = -(s + 4),
# all-pass a = B_us/B_bar, a(0) = 1).  With d_hat = C_DO y - C_U u_C, C_DO = S inverse,
# C_U = S a, S = Q/(1-Q) F, and the nominal plant y = P_n (u_C - d_hat + d):
#
#     inverse y - a u_C = a (u_C - d_hat + d) - a u_C = a (d - d_hat)         (inverse P_n = a)
#     d_hat = S a (d - d_hat)   =>   d_hat / d = a Q F / (1 - Q + Q F a)
#
# i.e. the all-pass times the Q-loop map Q F / (1 - Q + Q P_eff) with P_eff = F a (the
# realized fictitious plant): independent of the outer controller C, and stable iff the
# Q-loop is.  The plant then sees u_C + (d - d_hat), so y/d = P_n (1 - d_hat/d) / (1 + P_n C).


@pytest.fixture(scope=MODULE)
def nmp_case():
    s = control.tf("s")
    P_n = 3 * (4 - s) / ((s + 1) * (s + 6))
    wr = 2 * math.pi * 50.0
    P_id = P_n * wr**2 / (s**2 + 2 * 0.05 * wr * s + wr**2)
    W1 = sp_weight(0.0, -20.0, 0.05, 1)  # disturbance rejection below about 0.05 Hz
    W2 = sp_weight(-20.0, 0.0, 5.0, 1)
    qd = design_q(P_id, P_n, W1, W2, inverse_model="allpass")
    spec = CompensatorSpec(real_poles=(2 * math.pi * 20.0,))
    do = do_controller(qd, P_n, compensator=spec)
    C = control.tf([0.3], [1.0])  # a static outer controller that stabilizes P_n and P_id
    return P_n, P_id, qd, spec, do, C


def test_figure1_wiring_with_a_non_minimum_phase_model_builds(nmp_case):
    P_n, P_id, qd, spec, do, C = nmp_case
    assert do.model_type is ModelType.NMP_STRICTLY_PROPER and classify(P_n).relative_degree == 1
    assert qd.theorem1.stable
    for plant in (P_id, P_n):
        cl = servo_loop(plant, C, do, structure="conventional")
        assert cl.structure == "conventional" and cl.stable
        assert cl.poles.size == classify(plant).order + 0 + do.block.nstates  # C is static
        # total controller of the Figure-1 wiring: u = -((1 + C_U) C + C_DO) y
        f = np.logspace(-2, 2, 100)
        c = fhz(C, f)
        ctot = (1 + fhz(do.C_U, f)) * c + fhz(do.C_DO, f)
        assert_allclose(fhz(cl.L_total, f), fhz(plant, f) * ctot, rtol=1e-6, atol=0)


def test_figure1_wiring_estimate_on_the_nominal_plant(nmp_case):
    P_n, _, qd, spec, do, C = nmp_case
    inv = allpass_inverse(P_n)
    f = np.logspace(-3, 2, 200)
    w = 2 * math.pi * f
    q = fhz(qd.Q, f)
    F = spec.frequency_response(w)
    a = fhz(inv.allpass, f)
    assert_allclose(np.abs(a), 1.0, rtol=1e-12, atol=0)
    # the C_U channel: Q/(1-Q) F B_us/B_bar
    assert_allclose(fhz(do.C_U, f), q / (1 - q) * F * a, rtol=1e-6, atol=0)
    expected = a * q * F / (1 - q + q * F * a)
    for gain in (0.3, 0.05):
        cl = servo_loop(P_n, control.tf([gain], [1.0]), do, structure="conventional")
        assert cl.stable
        assert_allclose(fhz(cl.transfer("d_hat"), f), expected, rtol=1e-6, atol=1e-10)
        # the rest of the loop is the outer loop around P_n alone: y/d = P_n (1 - d_hat/d) / (1 + P_n C)
        pn = fhz(P_n, f)
        assert_allclose(fhz(cl.transfer("y"), f), pn * (1 - expected) / (1 + gain * pn), rtol=1e-6,
                        atol=1e-10)


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_stability_tol_demands_a_relative_margin():
    # 1/(s + 1) with C = 2: one closed-loop pole at -3
    P, C = control.tf([1.0], [1.0, 1.0]), control.tf([2.0], [1.0])
    assert_allclose(servo_loop(P, C).poles, [-3.0], rtol=1e-12)
    assert servo_loop(P, C, stability_tol=0.5).stable  # -3 < -0.5 * 3
    assert not servo_loop(P, C, stability_tol=1.0).stable  # -3 < -1 * 3 is false
    assert not servo_loop(P, C, stability_tol=2.0).stable
    # |p| < 1: the margin is stability_tol itself; a pole at -0.5 (1/(s + 0.25) with C = 0.25)
    slow = servo_loop(control.tf([1.0], [1.0, 0.25]), control.tf([0.25], [1.0]))
    assert_allclose(slow.poles, [-0.5], rtol=1e-12)
    assert slow.stable and servo_loop(control.tf([1.0], [1.0, 0.25]), control.tf([0.25], [1.0]),
                                      stability_tol=0.4).stable
    assert not servo_loop(control.tf([1.0], [1.0, 0.25]), control.tf([0.25], [1.0]), stability_tol=0.6).stable
    with pytest.raises(InvalidParameterError, match="stability_tol"):
        servo_loop(P, C, stability_tol=math.nan)

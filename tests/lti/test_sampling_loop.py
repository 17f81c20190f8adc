"""Tests of dostudy.lti.sampling.zoh_closed_loop_response: the sampled-data truth of a discrete loop.

The references do not use the code under test: the discrete loop ``control.feedback`` of
:func:`zoh_with_delay` and the controller, run by a plain state recursion (at the samples), and
the open-loop discrete model with the delay lengthened by ``dt - s``, whose sample ``k + 1`` is
the plant output at ``k dt + s`` (between the samples).
"""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import (
    IllPosedError,
    ImproperModelError,
    InvalidParameterError,
    ModelError,
    NotSISOError,
    SimulationError,
    TimeBaseError,
)
from dostudy.lti.sampling import ClosedLoopSampledResponse, zoh_closed_loop_response, zoh_with_delay
from dostudy.models import hdd_models

DT_HDD = 1.0 / 26_400  # [s], PES sampling of the paper's HDD
DT_2 = 0.05  # [s], for the second-order plants


def run(G, u):
    """Plain state recursion of a discrete SISO model from zero state."""
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (G.A, G.B, G.C, G.D))
    x = np.zeros(A.shape[0])
    y = np.empty(len(u))
    for k, uk in enumerate(u):
        y[k] = (C @ x + D[:, 0] * uk)[0]
        x = A @ x + B[:, 0] * uk
    return y


def tustin_lead(plant, dt, w_zero, w_pole, w_cross):
    """Lead ``g (s/w_zero + 1) / (s/w_pole + 1)`` [rad/s] with ``|P C| = 1`` at ``w_cross``, by Tustin."""
    lead = control.tf([1.0 / w_zero, 1.0], [1.0 / w_pole, 1.0])
    gain = 1.0 / abs(control.evalfr(plant * lead, 1j * w_cross))
    return control.sample_system(control.ss(gain * lead), dt, "tustin")


P_2 = control.tf([3.0], [1.0, 0.4, 4.0])  # lightly damped, strictly proper
K_2 = tustin_lead(P_2, DT_2, 1.5, 15.0, 4.0)
P_BI = control.tf([0.5, 1.0, 3.0], [1.0, 0.4, 4.0])  # bi-proper: D = 0.5, an algebraic loop at delay 0
K_BI = control.sample_system(control.ss(control.tf([1.0, 2.0], [1.0, 0.0])), DT_2, "tustin")  # PI, Dc ~ 1
P_HDD = hdd_models().P_id  # 4th order, resonance at 5.9 kHz
K_HDD = tustin_lead(P_HDD, DT_HDD, 2 * math.pi * 300.0, 2 * math.pi * 3000.0, 2 * math.pi * 1000.0)

LOOPS = {
    "second order": (P_2, K_2, DT_2),
    "bi-proper": (P_BI, K_BI, DT_2),
    "HDD P_id": (P_HDD, K_HDD, DT_HDD),
}


def discrete_loop(plant, controller, dt, delay, d, r=None):
    """Samples ``y``, ``u`` of ``feedback(zoh_with_delay(plant), controller)`` by a plain recursion."""
    Pd = zoh_with_delay(plant, dt, delay)
    y = run(control.feedback(Pd, controller), d if r is None else d + run(controller, r))
    u = -run(controller, y) if r is None else run(controller, np.asarray(r) - y)
    return y, u


def disturbance(n, seed=11):
    return np.random.default_rng(seed).standard_normal(n)


def residual(truth, ref):
    """``max |truth - ref| / max |ref|``."""
    return float(np.max(np.abs(truth - ref)) / np.max(np.abs(ref)))


@pytest.mark.parametrize("name", list(LOOPS))
@pytest.mark.parametrize("rho", (0.0, 0.5, 1.0, 0.264, 2.7))
def test_samples_equal_the_discrete_loop(name, rho):
    plant, K, dt = LOOPS[name]
    delay = rho * dt
    Pd = zoh_with_delay(plant, dt, delay)
    radius = np.max(np.abs(control.poles(control.feedback(Pd, K))))
    assert radius < 0.99  # the loop is stable, so the comparison is over a bounded response
    d = disturbance(800)
    r = zoh_closed_loop_response(plant, K, dt, delay, disturbance=d, oversample=4)
    y_ref, u_ref = discrete_loop(plant, K, dt, delay, d)
    assert isinstance(r, ClosedLoopSampledResponse)
    assert r.y.shape == r.u.shape == (800,) and r.y_fine.shape == (3200,)
    assert_allclose(r.t, dt * np.arange(800), rtol=1e-14, atol=0)
    assert_allclose(r.y_fine[::4], r.y, rtol=0, atol=0)
    assert residual(r.y, y_ref) <= 1e-9
    assert residual(r.u, u_ref) <= 1e-9


def test_reference_enters_through_the_controller():
    t = DT_HDD * np.arange(600)
    ref = np.where(t >= 20 * DT_HDD, 1.0, 0.0)  # a step of the track reference [rad]
    d = 0.1 * disturbance(600)
    r = zoh_closed_loop_response(P_HDD, K_HDD, DT_HDD, 0.5 * DT_HDD, disturbance=d, reference=ref)
    y_ref, u_ref = discrete_loop(P_HDD, K_HDD, DT_HDD, 0.5 * DT_HDD, d, ref)
    assert residual(r.y, y_ref) <= 1e-9 and residual(r.u, u_ref) <= 1e-9
    # and it matters: without the reference the output is another one
    r0 = zoh_closed_loop_response(P_HDD, K_HDD, DT_HDD, 0.5 * DT_HDD, disturbance=d)
    assert residual(r0.y, y_ref) > 0.5


@pytest.mark.parametrize("rho", (0.0, 0.5, 1.0))
def test_intersample_output_is_the_continuous_plant_and_not_an_interpolation(rho):
    M, n = 16, 600
    delay = rho * DT_HDD
    f_res = np.max(np.abs(np.imag(control.poles(P_HDD)))) / (2 * math.pi)  # [Hz], 5.9 kHz
    d = np.sin(2 * math.pi * f_res * DT_HDD * np.arange(n))  # 4.5 samples per period
    r = zoh_closed_loop_response(P_HDD, K_HDD, DT_HDD, delay, disturbance=d, oversample=M)
    held = r.u + d
    # y(k dt + s) is sample k + 1 of the open-loop model with the delay lengthened by dt - s
    for j in range(M):
        s = j * DT_HDD / M
        y_s = run(zoh_with_delay(P_HDD, DT_HDD, delay + DT_HDD - s), np.append(held, 0.0))[1:]
        assert residual(r.y_fine[j::M], y_s) <= 1e-9
    # at the resonance the samples do not show what the plant does between them: in steady state
    # (from sample 300) a linear interpolation misses by more than half the output amplitude
    miss = np.abs(r.y_fine - np.interp(r.t_fine, r.t, r.y))[M * 300 :]
    assert np.max(miss) > 0.5 * np.max(np.abs(r.y_fine[M * 300 :]))


def test_unstable_loop_grows_and_then_raises_instead_of_nan():
    K = 30.0 * K_HDD  # 29.5 dB more gain: far past the 7.6-11.5 dB gain margins of K_HDD
    Pd = zoh_with_delay(P_HDD, DT_HDD, 0.5 * DT_HDD)
    radius = np.max(np.abs(control.poles(control.feedback(Pd, K))))
    assert radius > 1.01
    d = 1e-6 * disturbance(300)
    r = zoh_closed_loop_response(P_HDD, K, DT_HDD, 0.5 * DT_HDD, disturbance=d, oversample=2)
    assert np.all(np.isfinite(r.y_fine)) and np.all(np.isfinite(r.u))
    assert np.max(np.abs(r.y[-50:])) > 1e6 * np.max(np.abs(r.y[:50]))
    assert residual(r.y, discrete_loop(P_HDD, K, DT_HDD, 0.5 * DT_HDD, d)[0]) <= 1e-9  # the true growth
    n_overflow = int(320 * math.log(10.0) / math.log(radius)) + 200  # past 1e308 from 1e0
    with pytest.raises(SimulationError, match="diverged"):
        zoh_closed_loop_response(P_HDD, K, DT_HDD, 0.5 * DT_HDD, disturbance=disturbance(n_overflow))


@pytest.mark.parametrize("name", ["second order", "HDD P_id"])
def test_the_check_fails_with_a_wrong_delay(name):
    plant, K, dt = LOOPS[name]
    d = disturbance(800)
    truth = zoh_closed_loop_response(plant, K, dt, 0.5 * dt, disturbance=d).y
    for wrong in (0.45, 0.55, 0.0, 1.0):  # [samples]
        assert residual(truth, discrete_loop(plant, K, dt, wrong * dt, d)[0]) > 1e-4


def test_bad_input_raises_typed_errors():
    d = np.ones(10)
    with pytest.raises(NotSISOError, match="plant"):
        zoh_closed_loop_response(control.ss(-np.eye(2), np.eye(2), np.eye(2), 0), K_2, DT_2, disturbance=d)
    with pytest.raises(NotSISOError, match="controller"):
        zoh_closed_loop_response(P_2, control.ss(0.5 * np.eye(2), np.eye(2), np.eye(2), 0, DT_2), DT_2,
                                 disturbance=d)
    with pytest.raises(ModelError, match="continuous-time"):
        zoh_closed_loop_response(control.sample_system(P_2, DT_2), K_2, DT_2, disturbance=d)
    with pytest.raises(ModelError, match="StateSpace or TransferFunction"):
        zoh_closed_loop_response(P_2, 2.0, DT_2, disturbance=d)
    for K, what in (
        (control.tf([1.0], [1.0, 2.0]), "dt = 0"),
        (control.tf([1.0], [1.0, 0.5], True), "dt=True"),
        (control.tf([1.0], [1.0, 0.5], 2 * DT_2), "dt = 0.1"),
    ):
        with pytest.raises(TimeBaseError, match=what):
            zoh_closed_loop_response(P_2, K, DT_2, disturbance=d)
    with pytest.raises(ImproperModelError, match="controller is improper"):
        zoh_closed_loop_response(P_2, control.tf([1.0, 0.0, 0.0], [1.0, 0.5], DT_2), DT_2, disturbance=d)
    with pytest.raises(InvalidParameterError, match="disturbance"):
        zoh_closed_loop_response(P_2, K_2, DT_2, disturbance=[1.0, math.nan])
    with pytest.raises(InvalidParameterError, match="disturbance"):
        zoh_closed_loop_response(P_2, K_2, DT_2, disturbance=[])
    with pytest.raises(InvalidParameterError, match="reference has 3 samples"):
        zoh_closed_loop_response(P_2, K_2, DT_2, disturbance=d, reference=[0.0, 1.0, 1.0])
    with pytest.raises(InvalidParameterError, match="oversample"):
        zoh_closed_loop_response(P_2, K_2, DT_2, disturbance=d, oversample=0)
    with pytest.raises(InvalidParameterError, match="delay"):
        zoh_closed_loop_response(P_2, K_2, DT_2, -0.1, disturbance=d)
    # 1 + D Dc = 0 at delay 0: no solution; with a delay the same loop is fine
    P_d1 = control.tf([1.0, 1.0], [1.0, 2.0])  # D = 1
    K_m1 = control.ss([], [], [], [[-1.0]], DT_2)  # Dc = -1
    with pytest.raises(IllPosedError, match="not well posed"):
        zoh_closed_loop_response(P_d1, K_m1, DT_2, disturbance=d)
    assert np.all(np.isfinite(zoh_closed_loop_response(P_d1, K_m1, DT_2, 0.3 * DT_2, disturbance=d).y))

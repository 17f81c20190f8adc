"""Tests of dostudy.studies.nss.loop: the lifted multi-rate loop of SimTrackFollowing.mdl (sec. 5).

Oracles: a sample-by-sample simulation of the Simulink wiring at Tu (each block with its own
state, no lifting); the slow-rate open loop from the fast-rate frequency responses by the
decimation (aliasing) formula; python-control's discrete stability margins; eigenvalues.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ModelError, SimulationError, TimeBaseError
from dostudy.lti.sampling import zoh_with_delay
from dostudy.studies.nss.loop import (
    ModalResponse,
    StateSpaceArrays,
    build_case_loop,
    simulate_multirate_direct,
    simulate_pes,
)
from dostudy.studies.nss.margins import discrete_margins
from tests.studies.nss.conftest import make_case

N_WIRING = 400


def ss_response(sys, z):
    """``C (z I - A)^-1 B + D`` by one linear solve per point (python-control's own evaluation of
    the stiff 15-state sampled plant is accurate to only ~1e-6 here)."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    return np.array([(C @ np.linalg.solve(zk * np.eye(A.shape[0]) - A, B) + D)[0, 0] for zk in z])


@pytest.mark.parametrize(("version", "model", "gain"), [(2, 1, 1.0), (2, 14, 1.1), (1, 9, 0.9)])
def test_lifted_simulation_equals_the_direct_multirate_loop(version, model, gain, request, controllers,
                                                            full_disturbances):
    plants = request.getfixturevalue(f"plants_v{version}")
    p = plants.params
    _, d_out, force = full_disturbances
    d, f = d_out[:N_WIRING], force[: 2 * N_WIRING]
    case = make_case(plants, model, gain, controllers)
    lifted = simulate_pes(case, d, f)
    direct = simulate_multirate_direct(plants.P_pert[model - 1], sample_time=p.sample_time,
                                       input_sample_time=p.input_sample_time, input_delay=plants.input_delay,
                                       loop_gain=gain, slow_controller=controllers[0],
                                       fast_controller=controllers[1], output_disturbance=d, force=f)
    assert_allclose(lifted, direct, rtol=0, atol=1e-10 * np.max(np.abs(direct)))
    # the comparison can fail: the force outside the loop gain (a wiring defect) changes the PES
    wrong = simulate_multirate_direct(plants.P_pert[model - 1], sample_time=p.sample_time,
                                      input_sample_time=p.input_sample_time, input_delay=plants.input_delay,
                                      loop_gain=gain, slow_controller=controllers[0],
                                      fast_controller=controllers[1], output_disturbance=d, force=f / gain)
    if gain != 1.0:
        assert np.max(np.abs(wrong - lifted)) > 1e-6 * np.max(np.abs(direct))


def test_both_outputs_and_the_command(nominal_case, full_disturbances):
    _, d_out, force = full_disturbances
    both = simulate_pes(nominal_case, d_out[:300], force[:600], outputs="both")
    assert_allclose(both[0], simulate_pes(nominal_case, d_out[:300], force[:600]), rtol=1e-13, atol=1e-16)
    # u_s = PID(-PES), checked with python-control's own simulation of the PID
    pid = control.tf([72, -141.95, 70], [1665, -1665, 0], nominal_case.sample_time)
    u_ref = control.forced_response(pid, U=-both[0]).outputs
    assert_allclose(both[1], u_ref, rtol=0, atol=1e-12 * np.max(np.abs(u_ref)))


@pytest.mark.parametrize(("model", "gain"), [(1, 1.0), (16, 1.1), (7, 0.9)])
def test_lifted_open_loop_equals_the_aliasing_formula(model, gain, plants_v2, controllers):
    p = plants_v2.params
    case = make_case(plants_v2, model, gain, controllers)
    ks, kf = controllers
    pd = zoh_with_delay(plants_v2.P_pert[model - 1], p.input_sample_time, plants_v2.input_delay)
    f_hz = np.concatenate([np.geomspace(1.0, 1000.0, 50), np.linspace(1000.0, 13199.0, 400)])
    z = np.exp(2j * math.pi * f_hz * p.sample_time)
    M = 2
    ref = np.zeros(z.shape, dtype=complex)
    for m in range(M):
        w = np.sqrt(z) * np.exp(-2j * math.pi * m / M)
        hold = sum(w ** (-i) for i in range(M))
        ref += gain * ss_response(pd, w) * ss_response(kf, w) * hold / M
    ref *= ks(z)
    got = case.open_loop(z)
    assert_allclose(got, ref, rtol=1e-9)


def test_margins_agree_with_python_control(nominal_case):
    lifted = nominal_case.lifted
    G = control.ss(lifted.A, lifted.B[:, :1], lifted.C, lifted.D[:, :1], nominal_case.sample_time)
    pid = control.tf([72, -141.95, 70], [1665, -1665, 0], nominal_case.sample_time)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.series(pid, G), returnall=True)
    m = discrete_margins(nominal_case)
    # python-control's polynomial root finding also returns spurious near-double roots of |L| = 1
    # (e.g. at 94 Hz, where |L| = 14.7): compare at the crossover it shares with ours
    i = int(np.argmin(np.abs(wgc / (2 * math.pi) - m.crossover_hz)))
    assert_allclose(m.crossover_hz, wgc[i] / (2 * math.pi), rtol=1e-6)
    assert_allclose(m.phase_margin_deg, pm[i], rtol=1e-6)
    # python-control can also list a spurious phase crossing at w = 0 (gm ~ 1e-10, where the phase
    # of this loop is not -180 deg): compare the gain margins at real crossings only
    real = (wpc > 2 * math.pi * 1.0) & (gm > 1e-6)
    assert_allclose(m.gain_margin_db, 20 * math.log10(np.min(gm[real])), rtol=1e-6)
    assert_allclose(m.sensitivity_peak_db, -20 * math.log10(sm[0]), rtol=1e-6)


def test_margins_on_an_independent_dense_grid(plants_v1, controllers):
    # v1 model 9 at gain 1.1: several gain crossovers near lightly damped resonances
    case = make_case(plants_v1, 9, 1.1, controllers)
    m = discrete_margins(case)
    f = np.linspace(1.0, 13200.0, 400_001)
    L = case.open_loop(np.exp(2j * math.pi * f * case.sample_time))
    cross = np.nonzero(np.diff(np.sign(np.abs(L) - 1.0)))[0]
    pm_grid = 180.0 - np.abs(np.degrees(np.angle(L[cross])))
    assert_allclose(m.phase_margin_deg, pm_grid.min(), atol=0.5)
    assert_allclose(m.crossover_hz, f[cross[0]], atol=0.05)
    assert_allclose(m.sensitivity_peak_db, np.max(-20 * np.log10(np.abs(1 + L))), atol=0.01)


def test_stability_includes_hidden_modes(nominal_case, plants_v2, controllers):
    p = plants_v2.params
    assert nominal_case.stable and nominal_case.spectral_radius < 1
    ks, kf = controllers
    # the notch chain in series with an unstable, unobservable mode: same transfer function
    hidden = control.ss([[1.2, 0.0], [0.0, 0.5]], [[1.0], [1.0]], [[0.0, 0.0]], [[1.0]], p.input_sample_time)
    case = build_case_loop(plants_v2.P_f, sample_time=p.sample_time, input_sample_time=p.input_sample_time,
                           input_delay=plants_v2.input_delay, loop_gain=1.0, slow_controller=ks,
                           fast_controller=control.series(hidden, kf))
    z = np.exp(1j * np.linspace(0.01, 3.1, 50))
    assert_allclose(case.open_loop(z), nominal_case.open_loop(z), rtol=1e-9)
    assert not case.stable
    assert_allclose(case.spectral_radius, 1.2**2, rtol=1e-9)  # lifted over two fast steps
    with pytest.raises(SimulationError, match="unstable"):
        simulate_pes(case, np.zeros(10), np.zeros(20))


def test_high_gain_destabilizes(plants_v2, controllers):
    case = make_case(plants_v2, 1, 3.0, controllers)
    m_nom = discrete_margins(make_case(plants_v2, 1, 1.0, controllers))
    # a gain beyond the gain margin is unstable, one below it is stable
    assert not case.stable
    assert make_case(plants_v2, 1, 0.98 * 10 ** (m_nom.gain_margin_db / 20), controllers).stable
    assert not make_case(plants_v2, 1, 1.02 * 10 ** (m_nom.gain_margin_db / 20), controllers).stable


def test_bad_controllers_and_arguments(plants_v2, controllers):
    p = plants_v2.params
    ks, kf = controllers
    kw = dict(sample_time=p.sample_time, input_sample_time=p.input_sample_time,
              input_delay=plants_v2.input_delay, loop_gain=1.0)
    with pytest.raises(TimeBaseError, match="slow_controller"):
        build_case_loop(plants_v2.P_f, slow_controller=kf, fast_controller=kf, **kw)
    with pytest.raises(TimeBaseError, match="fast_controller"):
        build_case_loop(plants_v2.P_f, slow_controller=ks, fast_controller=control.tf([1], [1, 0.5]), **kw)
    with pytest.raises(ModelError, match="SISO"):
        build_case_loop(plants_v2.P_f, slow_controller=control.append(ks, ks), fast_controller=kf, **kw)
    with pytest.raises(InvalidParameterError, match="loop_gain"):
        build_case_loop(plants_v2.P_f, slow_controller=ks, fast_controller=kf, **{**kw, "loop_gain": -1.0})
    with pytest.raises(InvalidParameterError, match="integer"):
        build_case_loop(plants_v2.P_f, slow_controller=ks, fast_controller=kf,
                        **{**kw, "input_sample_time": p.sample_time / 2.5})
    case = make_case(plants_v2, 1, 1.0, controllers)
    with pytest.raises(InvalidParameterError, match="force"):
        simulate_pes(case, np.zeros(10), np.zeros(10))


def test_modal_response_equals_the_linear_solve_and_falls_back_when_defective(nominal_case):
    z = np.exp(1j * np.linspace(1e-3, math.pi, 300))
    fast = ModalResponse(nominal_case.lifted, 0)
    assert fast.modal
    assert_allclose(fast(z), nominal_case.lifted.response(z, 0), rtol=1e-9)
    # a Jordan block has no eigenvector basis: the modal form fails its check and is not used
    jordan = StateSpaceArrays(np.array([[0.5, 1.0], [0.0, 0.5]]), np.array([[0.0], [1.0]]),
                              np.array([[1.0, 0.0]]), np.zeros((1, 1)), 1.0)
    slow = ModalResponse(jordan, 0)
    assert not slow.modal
    assert_allclose(slow(z), 1.0 / (z - 0.5) ** 2, rtol=1e-12)


def _integrator_case(a: float, ts: float = 1e-4):
    """``L(z) = a / (z - 1)`` at ``Ts``: plant ``1/s`` lifted over two fast steps, slow gain ``a / Ts``."""
    return build_case_loop(control.tf([1.0], [1.0, 0.0]), sample_time=ts, input_sample_time=ts / 2,
                           input_delay=0.0, loop_gain=1.0, slow_controller=control.tf([a / ts], [1.0], ts),
                           fast_controller=control.tf([1.0], [1.0], ts / 2))


@pytest.mark.parametrize("a", [0.3, 1.2])
def test_margins_of_a_sampled_integrator_in_closed_form(a):
    # L = a/(z - 1): |L| = 1 at theta = 2 asin(a/2), phase margin 90 - theta/2 [deg]; the only phase
    # crossover is the Nyquist frequency, L(-1) = -a/2 (upper gain margin 20 log10(2/a)); the peak of
    # |S| = |z - 1| / |z - 1 + a| is 2/(2 - a) there
    ts = 1e-4
    m = discrete_margins(_integrator_case(a, ts))
    theta = 2.0 * math.asin(a / 2.0)
    assert_allclose(m.crossover_hz, theta / (2 * math.pi * ts), rtol=1e-9)
    assert_allclose(m.phase_margin_deg, 90.0 - math.degrees(theta) / 2.0, rtol=1e-9)
    assert_allclose(m.gain_margin_db, 20 * math.log10(2.0 / a), rtol=1e-9)
    assert_allclose(m.gain_margin_hz, 0.5 / ts, rtol=1e-12)
    assert m.lower_gain_margin_db == -math.inf
    assert_allclose(m.sensitivity_peak_db, 20 * math.log10(2.0 / (2.0 - a)), rtol=1e-6)
    assert_allclose(m.sensitivity_peak_hz, 0.5 / ts, rtol=1e-6)


def test_an_unstable_case_still_has_its_sensitivity_peak_on_the_circle(plants_v2, controllers):
    # beyond the gain margin the H-infinity norm of S is infinite, the peak of |S| on the circle is not
    case = make_case(plants_v2, 1, 3.0, controllers)
    assert not case.stable
    m = discrete_margins(case)
    f = np.linspace(1.0, 0.5 / case.sample_time, 400_001)
    L = case.open_loop(np.exp(2j * math.pi * f * case.sample_time))
    assert_allclose(m.sensitivity_peak_db, np.max(-20 * np.log10(np.abs(1 + L))), atol=0.01)
    # |L| > 1 at the phase crossover: the gain reduction that re-stabilizes lands on the nominal
    # loop's upper gain margin (both are the gain where that crossing passes through -1)
    m_nom = discrete_margins(make_case(plants_v2, 1, 1.0, controllers))
    assert m.lower_gain_margin_db < 0 < m.gain_margin_db
    assert_allclose(3.0 * 10 ** (m.lower_gain_margin_db / 20), 10 ** (m_nom.gain_margin_db / 20), rtol=1e-9)


def test_a_defective_closed_loop_is_simulated_by_the_plain_recursion():
    """A closed loop with a Jordan block has no eigenvector basis: the modal form fails its check and
    the plain recursion runs instead (the PES equals scipy's dlsim of the same loop)."""
    from scipy import signal

    from dostudy.studies.nss.loop import CaseLoop

    A = np.array([[0.5, 1.0], [0.0, 0.5]])
    B = np.array([[0.0, 0.0], [1.0, 0.3]])           # inputs [d, f_0]
    C = np.array([[1.0, 0.0], [0.0, 1.0]])           # outputs [PES, u_s]
    D = np.zeros((2, 2))
    cl = StateSpaceArrays(A, B, C, D, 1.0)
    one = StateSpaceArrays(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2)), 1.0)
    case = CaseLoop(1.0, 1, 1.0, one, one, cl)
    assert not ModalResponse(StateSpaceArrays(A, B[:, :1], C[:1], D[:1, :1], 1.0)).modal
    rng = np.random.default_rng(0)
    d, f = rng.normal(size=300), rng.normal(size=300)
    pes = simulate_pes(case, d, f)
    _, ref, _ = signal.dlsim((A, B, C[:1], D[:1], 1.0), np.column_stack([d, f]))
    assert_allclose(pes, ref[:, 0], rtol=1e-12, atol=1e-12)

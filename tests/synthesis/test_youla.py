"""The add-on parametrization around a fixed outer controller (dostudy.synthesis.youla)."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import ModelError, NotStabilizableError, TimeBaseError
from dostudy.synthesis.youla import addon_parametrization, frequency_points

DT = 1e-4
F_HZ = np.geomspace(1.0, 0.49 / DT, 300)


def _plant(gain=1.0, pole_hz=100.0, dt=DT):
    w1 = 2 * np.pi * pole_hz
    P = control.tf([gain * w1], [1, w1, 0])  # integrator and a pole: not stable
    return control.ss(control.c2d(P, dt, "zoh")) if dt else control.ss(P)


def _outer(dt=DT):
    """A lead (one state: the realization's own C and B enter every map)."""
    if dt:
        return control.ss(control.tf([300.0, -300.0 * 0.98], [1.0, -0.9], dt))
    return control.ss(control.tf([300.0 * 1e-3, 300.0], [1e-4, 1.0]))


def _resp(sys, x):
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if A.shape[0] == 0:
        return np.full(x.shape, D[0, 0], dtype=complex)
    return np.array([(C @ np.linalg.solve(xi * np.eye(A.shape[0]) - A, B) + D)[0, 0] for xi in x])


def _random_stable_q(rng, dt=DT):
    taps = rng.normal(size=6) * 0.5
    fir = control.ss(np.eye(5, k=-1), np.eye(5, 1), taps[1:].reshape(1, 5), [[taps[0]]], dt)
    p = rng.uniform(0.1, 0.95)
    return control.ss(control.parallel(fir, control.tf([rng.normal()], [1, -p], dt)))


def _poles(K, G):
    return np.linalg.eigvals(np.asarray(control.ss(control.feedback(control.series(K, G), 1)).A))


def test_q_zero_gives_exactly_the_outer_loop():
    par = addon_parametrization(_plant(), _outer())
    z = frequency_points(F_HZ, DT)
    K = par.controller(control.ss([], [], [], [[0.0]], DT))
    assert_allclose(_resp(K, z), _resp(_outer(), z), rtol=1e-10, atol=1e-12)
    assert_allclose(_resp(par.add_on(control.ss([], [], [], [[0.0]], DT)), z), 0.0, atol=1e-9)
    # and the nominal map is S0
    S0 = 1 / (1 + _resp(_outer(), z) * _resp(_plant(), z))
    assert_allclose(par.nominal_sensitivity(z, 0.0), S0, rtol=1e-12)


def test_coprime_factors_are_stable_and_factor_the_plant():
    par = addon_parametrization(_plant(), _outer())
    M, N = par.coprime_factors()
    assert np.all(np.abs(np.linalg.eigvals(np.asarray(M.A))) < 1)
    z = frequency_points(F_HZ, DT)
    m, n = par.factor_responses(z)
    assert_allclose(m * _resp(_plant(), z), n, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_random_stable_q_keeps_the_nominal_loop_stable(seed):
    par = addon_parametrization(_plant(), _outer())
    Q = _random_stable_q(np.random.default_rng(seed))
    lam = _poles(par.controller(Q), _plant())
    assert np.max(np.abs(lam)) < 1.0


@pytest.mark.parametrize("seed", range(4))
def test_affine_maps_agree_with_the_rebuilt_loop(seed):
    par = addon_parametrization(_plant(), _outer())
    Q = _random_stable_q(np.random.default_rng(seed))
    z = frequency_points(F_HZ, DT)
    q = _resp(Q, z)
    K = par.controller(Q)
    rebuilt = 1 / (1 + _resp(K, z) * _resp(_plant(), z))
    assert_allclose(par.nominal_sensitivity(z, q), rebuilt, rtol=1e-8, atol=1e-12)
    # a perturbed plant: S (1 + Q N) / (1 - Q H)
    Gp = _plant(gain=1.6, pole_hz=70.0)
    rebuilt_p = 1 / (1 + _resp(K, z) * _resp(Gp, z))
    assert_allclose(par.perturbed_sensitivity(z, q, _resp(Gp, z)), rebuilt_p, rtol=1e-8, atol=1e-12)
    # the add-on in parallel with K0 is the same controller
    assert_allclose(_resp(par.add_on(Q), z) + _resp(_outer(), z), _resp(K, z), rtol=1e-8, atol=1e-10)


def test_a_continuous_parametrization_has_the_same_properties():
    par = addon_parametrization(_plant(dt=0), _outer(dt=0))
    s = frequency_points(F_HZ, 0.0)
    Q = control.ss(control.tf([2.0], [1e-3, 1.0]))
    K = par.controller(Q)
    assert np.all(_poles(K, _plant(dt=0)).real < 0)
    rebuilt = 1 / (1 + _resp(K, s) * _resp(_plant(dt=0), s))
    assert_allclose(par.nominal_sensitivity(s, _resp(Q, s)), rebuilt, rtol=1e-8, atol=1e-12)


def test_bad_inputs_are_rejected_with_typed_errors():
    par = addon_parametrization(_plant(), _outer())
    with pytest.raises(ModelError, match="stable"):
        par.controller(control.ss(control.tf([1.0], [1.0, -1.2], DT)))
    with pytest.raises(TimeBaseError):
        par.controller(control.ss(control.tf([1.0], [1.0, 1.0])))
    with pytest.raises(NotStabilizableError, match="does not stabilize"):
        addon_parametrization(_plant(), -_outer())
    with pytest.raises(TimeBaseError):
        addon_parametrization(_plant(), _outer(dt=0))

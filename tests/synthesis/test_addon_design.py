"""Multi-model design and certificate of the add-on Q (dostudy.synthesis.addon_design)."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, TimeBaseError
from dostudy.lti.variance import white_noise_variance
from dostudy.synthesis.addon_design import (
    AddOnOptions,
    FIRBasis,
    LaguerreBasis,
    certify_addon,
    design_addon,
    design_case,
    reduced_q,
    unit_circle_grid,
)
from dostudy.synthesis.youla import addon_parametrization

DT = 1e-4
NOISE = 0.02
RESONANCE_HZ, RESONANCE_ZETA, RESONANCE_AMP = 30.0, 0.05, 1.0
# both bind: the unconstrained design reaches Re(Q H) 0.23 and a sensitivity peak of 1.5 dB
MARGIN, PEAK_DB = 0.85, 1.2


def _plant(gain=1.0, pole_hz=100.0):
    w1 = 2 * np.pi * pole_hz
    return control.ss(control.c2d(control.tf([gain * w1], [1, w1, 0]), DT, "zoh"))


OUTER = control.ss(control.tf([300.0, -300.0 * 0.98], [1.0, -0.9], DT))
PLANTS = [_plant(), _plant(0.7, 140.0), _plant(1.4, 70.0), _plant(1.2, 120.0)]
W = 2 * np.pi * RESONANCE_HZ
RESONANCE = control.ss(
    control.c2d(control.tf([2 * RESONANCE_ZETA * W * W], [1, 2 * RESONANCE_ZETA * W, W * W]), DT, "zoh")
)


def _resp(sys, x):
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if A.shape[0] == 0:
        return np.full(x.shape, D[0, 0], dtype=complex)
    sol = np.linalg.solve(
        x[:, None, None] * np.eye(A.shape[0]) - A, np.broadcast_to(B[:, 0], (x.size, A.shape[0]))[..., None]
    )
    return (C[0] @ sol)[..., 0] + D[0, 0]


@pytest.fixture(scope="module")
def problem():
    par = addon_parametrization(PLANTS[0], OUTER, noise_std=NOISE)
    # 8192 points: the 30 Hz resonance (pole radius 0.99906) has decayed to 2e-7 at the aliasing lag
    theta, weights = unit_circle_grid(8192)
    z = np.exp(1j * theta)
    phi = NOISE**2 + RESONANCE_AMP**2 * np.abs(_resp(RESONANCE, z)) ** 2
    cases = [design_case(par, z, _resp(P, z), phi, f"plant {i}") for i, P in enumerate(PLANTS)]
    return par, cases, theta, weights


@pytest.fixture(scope="module")
def design(problem):
    par, cases, theta, weights = problem
    return design_addon(
        par,
        cases,
        theta,
        weights,
        AddOnOptions(
            taps=16,
            nominal_weight=0.5,
            certificate_margin=MARGIN,
            certificate_stride=2,
            sensitivity_peak_db=PEAK_DB,
            iterations=3,
        ),
    )


def _loop_variance(K, P) -> float:
    """PES variance of the rebuilt loop (Lyapunov; independent of the design's grid)."""
    S = control.feedback(control.ss([], [], [], [[1.0]], DT), control.series(K, P))
    return NOISE**2 * white_noise_variance(control.ss(S)) + RESONANCE_AMP**2 * white_noise_variance(
        control.ss(control.series(RESONANCE, S))
    )


def test_fir_basis_realization_matches_its_matrix():
    b = FIRBasis(5, DT)
    c = np.array([0.3, -1.0, 0.5, 0.2, -0.1])
    theta = np.linspace(0, np.pi, 50)
    assert_allclose(_resp(b.realize(c), np.exp(1j * theta)), b.matrix(theta) @ c, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("pole", [-0.4, 0.3, 0.8])
def test_laguerre_basis_realization_matches_its_matrix_and_is_orthonormal(pole):
    b = LaguerreBasis(7, DT, pole)
    c = np.random.default_rng(7).normal(size=7)
    theta = np.linspace(0.01, np.pi, 60)
    assert_allclose(_resp(b.realize(c), np.exp(1j * theta)), b.matrix(theta) @ c, rtol=1e-12, atol=1e-12)
    # orthonormal on the circle (the functions after the constant): the Gram matrix is the identity
    # (real functions: the full circle's inner product is the real part of the half circle's)
    th, w = unit_circle_grid(4096)
    E = b.matrix(th)[:, 1:]
    assert_allclose(((E.conj().T * w) @ E).real, np.eye(6), atol=1e-10)
    assert np.all(np.abs(np.linalg.eigvals(b.realize(c).A)) < 1)


def test_laguerre_pole_zero_is_the_fir():
    theta = np.linspace(0.0, np.pi, 33)
    assert_allclose(LaguerreBasis(6, DT, 0.0).matrix(theta), FIRBasis(6, DT).matrix(theta), atol=1e-14)
    c = np.arange(1.0, 7.0)
    lag, fir = LaguerreBasis(6, DT).realize(c), FIRBasis(6, DT).realize(c)
    assert_allclose(lag.A, fir.A) and assert_allclose(lag.B, fir.B)
    with pytest.raises(InvalidParameterError, match="pole"):
        LaguerreBasis(6, DT, 1.0)
    with pytest.raises(InvalidParameterError, match="basis_pole"):
        AddOnOptions(basis_pole=-1.0)


def test_the_design_lowers_every_case_and_its_numbers_are_those_of_the_rebuilt_loops(design, problem):
    par, cases, theta, weights = problem
    for i, P in enumerate(PLANTS):
        before = _loop_variance(OUTER, P)
        after = _loop_variance(design.controller, P)
        assert after < 0.95 * before
        assert_allclose(math.sqrt(after), design.rms[i], rtol=1e-6)


def test_every_case_is_certified_and_stable(design, problem):
    par, *_ = problem
    theta, _ = unit_circle_grid(32768)
    z = np.exp(1j * theta)
    cert = certify_addon(par, design.Q, [_resp(P, z) for P in PLANTS], z)
    assert cert.certified
    assert cert.certificate_value.max() < 1.0 - MARGIN + 0.01  # the margin, on a 16x finer grid
    assert cert.sensitivity_peak_db.max() < PEAK_DB + 0.01
    for P in PLANTS:
        lam = np.linalg.eigvals(
            np.asarray(control.ss(control.feedback(control.series(design.controller, P), 1)).A)
        )
        assert np.max(np.abs(lam)) < 1.0


def test_the_certificate_fails_when_q_is_scaled_past_it(design, problem):
    par, *_ = problem
    theta, _ = unit_circle_grid(32768)
    z = np.exp(1j * theta)
    G = [_resp(P, z) for P in PLANTS]
    value = certify_addon(par, design.Q, G, z).certificate_value.max()
    past = 1.02 / value
    assert not certify_addon(par, design.Q * past, G, z).certified
    # below the limit every scaled Q is certified, and every realized loop is stable
    for scale in (0.5, 0.98 / value):
        assert certify_addon(par, design.Q * scale, G, z).certified
        K = par.controller(design.Q * scale)
        for P in PLANTS:
            lam = np.linalg.eigvals(np.asarray(control.ss(control.feedback(control.series(K, P), 1)).A))
            assert np.max(np.abs(lam)) < 1.0


def test_hinf_objective_flattens_the_weighted_nominal_sensitivity(problem):
    par, cases, theta, weights = problem
    des = design_addon(
        par,
        cases,
        theta,
        weights,
        AddOnOptions(taps=16, objective="hinf", certificate_stride=2, iterations=2),
    )
    z = np.exp(1j * theta)
    h2 = design_addon(
        par,
        cases,
        theta,
        weights,
        AddOnOptions(taps=16, nominal_weight=1.0, certificate_stride=2, iterations=2),
    )
    peak = {}
    for name, c in (("hinf", des.coefficients), ("h2", h2.coefficients), ("none", np.zeros(16))):
        q = FIRBasis(16, DT).matrix(theta) @ c
        peak[name] = float(np.max(np.sqrt(cases[0].spectrum) * np.abs(par.nominal_sensitivity(z, q))))
    assert peak["hinf"] < 0.9 * peak["none"]
    assert peak["hinf"] < peak["h2"]
    assert des.rms[0] > h2.rms[0]  # and the H2 design has the lower variance


def test_bad_options_and_inputs_are_rejected():
    with pytest.raises(InvalidParameterError, match="objective"):
        AddOnOptions(objective="h3")
    with pytest.raises(InvalidParameterError, match="certificate_margin"):
        AddOnOptions(certificate_margin=1.0)
    with pytest.raises(InvalidParameterError, match="nominal_weight"):
        AddOnOptions(nominal_weight=2.0)
    par = addon_parametrization(PLANTS[0], OUTER)
    theta, _ = unit_circle_grid(64)
    z = np.exp(1j * theta)
    with pytest.raises(InvalidParameterError, match="spectrum"):
        design_case(par, z, _resp(PLANTS[0], z), -np.ones(z.size), "bad")
    cont = addon_parametrization(
        control.ss(control.tf([1.0], [1.0, 1.0])), control.ss(control.tf([1.0], [1.0]))
    )
    with pytest.raises(TimeBaseError):
        design_addon(cont, [], theta, np.ones(theta.size))


def test_a_reduced_q_keeps_its_bound_and_the_certificate(design, problem):
    par, *_ = problem
    Qr, bound = reduced_q(design.Q, 1e-3)
    assert Qr.nstates < design.Q.nstates
    theta, _ = unit_circle_grid(8192)
    z = np.exp(1j * theta)
    err = np.max(np.abs(_resp(Qr, z) - _resp(design.Q, z)))
    assert err <= bound * (1 + 1e-9) + 1e-12
    assert certify_addon(par, Qr, [_resp(P, z) for P in PLANTS], z).certified

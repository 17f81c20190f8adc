"""Tests of dostudy.lti.hinfnorm against analytic norms and dense frequency sweeps."""

import math

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ModelError
from dostudy.lti.hinfnorm import hinf_norm, hinf_norm_details, is_hurwitz, sigma_max, spectral_abscissa


@pytest.mark.parametrize("a", [1e-3, 0.5, 3.0, 2e4])
def test_first_order_lowpass(a):
    # ||1/(s+a)||_inf = 1/a, attained at w = 0
    g, w = hinf_norm(control.tf([1.0], [1.0, a]), return_frequency=True)
    assert_allclose(g, 1.0 / a, rtol=3e-6, atol=0.0)
    assert_allclose(w, 0.0, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("zeta", [0.3, 0.1, 0.02, 1e-3])
@pytest.mark.parametrize("wn", [1.0, 2 * math.pi * 5930.0])
def test_second_order_resonance(zeta, wn):
    # peak 1/(2 z sqrt(1 - z^2)) at wn sqrt(1 - 2 z^2)  (z < 1/sqrt 2)
    g, w = hinf_norm(control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]), return_frequency=True)
    assert_allclose(g, 1.0 / (2 * zeta * math.sqrt(1 - zeta**2)), rtol=3e-6, atol=0.0)
    # the peak is flat: frequency error ~ sqrt(rtol) * zeta
    assert_allclose(w, wn * math.sqrt(1 - 2 * zeta**2), rtol=max(3e-3 * zeta, 1e-9), atol=0.0)


def test_allpass_has_unit_norm():
    sys = control.tf([1.0, -2.0], [1.0, 2.0]) * control.tf([1.0, -3.0, 40.0], [1.0, 3.0, 40.0])
    assert_allclose(hinf_norm(sys), 1.0, rtol=3e-6, atol=0.0)


def test_static_gain_only():
    D = np.array([[1.0, 2.0], [0.0, -3.0], [0.5, 0.5]])
    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((3, 0)), D)
    assert_allclose(hinf_norm(sys), np.linalg.norm(D, 2), rtol=1e-12, atol=0.0)


def test_mimo_diagonal_is_max_of_channels():
    g1 = control.ss(control.tf([2.0], [1.0, 1.0]))  # norm 2 at w = 0
    g2 = control.ss(control.tf([100.0], [1.0, 0.2, 100.0]))  # zeta = 0.01, wn = 10
    sys = control.append(g1, g2)
    zeta = 0.01
    expect = 1.0 / (2 * zeta * math.sqrt(1 - zeta**2))
    g, w = hinf_norm(sys, return_frequency=True)
    assert_allclose(g, expect, rtol=3e-6, atol=0.0)
    assert_allclose(w, 10.0 * math.sqrt(1 - 2 * zeta**2), rtol=1e-3, atol=0.0)


def test_feedthrough_dominated_peak_at_infinity():
    # (s + 1)/(s + 10) rises monotonically to its supremum 1 as w -> inf
    sys = control.tf([1.0, 1.0], [1.0, 10.0])  # 0.1 at w = 0, 1 at w = inf
    g, w = hinf_norm(sys, return_frequency=True)
    assert_allclose(g, 1.0, rtol=3e-6, atol=0.0)
    assert w > 1e3


def test_unstable_returns_inf():
    g, w = hinf_norm(control.tf([1.0], [1.0, -1.0]), return_frequency=True)
    assert g == math.inf and math.isnan(w)
    # a pole on the imaginary axis counts as unstable
    assert hinf_norm(control.tf([1.0], [1.0, 0.0, 4.0])) == math.inf


def test_bad_input():
    with pytest.raises(InvalidParameterError, match="NaN"):
        hinf_norm(control.ss([[-1.0]], [[np.nan]], [[1.0]], [[0.0]]))
    # a discrete-time system is no longer an error: it goes to the discrete routine (1/(1-0.5))
    assert math.isclose(hinf_norm(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1)), 2.0, rel_tol=1e-9)
    with pytest.raises(ModelError):
        hinf_norm(np.eye(2))
    with pytest.raises(InvalidParameterError):
        hinf_norm(control.tf([1.0], [1.0, 1.0]), rtol=0.0)


def test_spectral_abscissa_and_hurwitz():
    A = np.array([[-1.0, 5.0], [0.0, -0.25]])
    assert_allclose(spectral_abscissa(A), -0.25, rtol=1e-12, atol=1e-14)
    assert is_hurwitz(A)
    assert is_hurwitz(A, margin=0.2)
    assert not is_hurwitz(A, margin=0.3)
    assert not is_hurwitz(np.array([[0.0]]))
    assert is_hurwitz(np.zeros((0, 0)))
    with pytest.raises(InvalidParameterError):
        is_hurwitz(A, margin=-1.0)


def _random_stable(seed, n, p, m):
    rng = np.random.default_rng(seed)
    # poles spread over three decades, some lightly damped
    blocks = []
    k = 0
    while k < n:
        wn = 10 ** rng.uniform(-1, 2)
        if n - k >= 2 and rng.random() < 0.6:
            z = 10 ** rng.uniform(-2.5, -0.1)
            wd = wn * math.sqrt(1 - z * z)
            blocks.append(np.array([[-z * wn, wd], [-wd, -z * wn]]))
            k += 2
        else:
            blocks.append(np.array([[-wn]]))
            k += 1
    A = scipy.linalg.block_diag(*blocks)
    T = rng.normal(size=(n, n)) + 3 * np.eye(n)
    A = np.linalg.solve(T, A @ T)
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(p, n))
    D = rng.normal(size=(p, m)) * rng.choice([0.0, 0.3])
    return control.ss(A, B, C, D)


@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 8),
    p=st.integers(1, 3),
    m=st.integers(1, 3),
)
def test_matches_dense_sweep(seed, n, p, m):
    sys = _random_stable(seed, n, p, m)
    res = hinf_norm_details(sys, rtol=1e-7)
    assert math.isfinite(res.norm)
    # the reported value is attained at the reported frequency
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    assert_allclose(sigma_max(A, B, C, D, [res.frequency])[0], res.norm, rtol=1e-9, atol=1e-12)
    # a dense sweep never exceeds it (up to the accuracy), and gets close to it
    poles = np.linalg.eigvals(A)
    w = np.concatenate([[0.0], np.geomspace(1e-3, 1e4, 20000), np.abs(poles), np.abs(poles.imag)])
    sweep = sigma_max(A, B, C, D, w).max()
    assert sweep <= res.norm * (1 + 3e-7) + 1e-12
    # refine the sweep around its best point: must reach the level-set value
    k = np.argmax(sigma_max(A, B, C, D, w))
    wf = np.linspace(w[k] * (1 - 1e-3), w[k] * (1 + 1e-3), 4001) if w[k] > 0 else np.linspace(0, 1e-3, 11)
    fine = max(sweep, sigma_max(A, B, C, D, wf).max())
    assert_allclose(fine, res.norm, rtol=1e-4, atol=1e-12)


# --- mutation-testing survivors (data/benchmarks/mutation.md): messages, options, peak frequency ---


def test_option_checks_name_the_option():
    G = control.tf([1.0], [1.0, 1.0])
    for kw, msg in (
        (dict(rtol=0.1), "rtol must be in"),
        (dict(rtol=-1e-6), "rtol must be in"),
        (dict(imag_tol=0.0), "imag_tol must be in"),
        (dict(imag_tol=1e-2), "imag_tol must be in"),
        (dict(max_iter=0), "max_iter must be >= 1"),
        (dict(n_grid=-1), "n_grid >= 0"),
    ):
        with pytest.raises(InvalidParameterError, match=msg):
            hinf_norm(G, **kw)
    # the edges that are allowed
    assert hinf_norm(G, max_iter=1, n_grid=0) == pytest.approx(1.0, rel=1e-6)
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(InvalidParameterError, match="margin must be finite and >= 0"):
            is_hurwitz(np.array([[-1.0]]), margin=bad)
    assert is_hurwitz(np.array([[-1.0]]), margin=0.0)
    assert not is_hurwitz(np.array([[-1.0]]), margin=1.0)  # strict: -1 < -1 is false
    with pytest.raises(InvalidParameterError, match="NaN or inf"):
        spectral_abscissa(np.array([[math.inf]]))
    assert spectral_abscissa(np.zeros((0, 0))) == -math.inf


def test_peak_frequency_is_in_rad_per_s_after_the_frequency_scaling():
    # a resonance at 3e4 rad/s, zeta 0.01: peak at wn sqrt(1 - 2 zeta^2), norm 1 / (2 zeta sqrt(1 - zeta^2))
    wn, z = 3e4, 0.01
    G = control.tf([wn**2], [1.0, 2 * z * wn, wn**2])
    res = hinf_norm_details(G, rtol=1e-9)
    assert_allclose(res.norm, 1.0 / (2 * z * math.sqrt(1 - z * z)), rtol=1e-8)
    assert_allclose(res.frequency, wn * math.sqrt(1 - 2 * z * z), rtol=1e-6)
    assert res.iterations >= 1
    g, w = hinf_norm(G, rtol=1e-9, return_frequency=True)
    assert (g, w) == (res.norm, res.frequency)
    # dc peak (a low-pass): frequency 0; peak at infinity (a high-pass): frequency inf
    lp = hinf_norm_details(control.tf([2.0], [1.0, 1e3]))
    assert_allclose(lp.norm, 2e-3, rtol=1e-9)
    assert lp.frequency == 0.0
    hp = hinf_norm_details(control.tf([3.0, 0.0], [1.0, 1e3]))
    assert_allclose(hp.norm, 3.0, rtol=1e-9)
    assert hp.frequency == math.inf
    # an unstable system: inf at nan
    un = hinf_norm_details(control.tf([1.0], [1.0, -1.0]))
    assert un.norm == math.inf and math.isnan(un.frequency) and un.iterations == 0
    # the zero system: 0 at w = 0
    zero = hinf_norm_details(control.ss([[-1.0]], [[1.0]], [[0.0]], [[0.0]]))
    assert (zero.norm, zero.frequency) == (0.0, 0.0)
    # marginally stable (a pole at 0): inf
    assert hinf_norm(control.tf([1.0], [1.0, 0.0])) == math.inf

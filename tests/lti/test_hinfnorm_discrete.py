"""Tests of the discrete-time H-infinity norm (dostudy.lti.hinfnorm in z) against analytic cases.

Every reference is independent of the code under test: closed forms, or dense unit-circle
grids of SVDs refined by a golden-section search; the two routes of the code ("cayley" and
"pencil") are also checked against each other.
"""

import math

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ModelError
from dostudy.lti import hinf_norm, hinf_norm_details
from dostudy.lti.discrete import (
    cayley_to_continuous,
    is_schur,
    sample_time,
    sigma_max_unit_circle,
    spectral_radius,
)
from dostudy.lti.hinfnorm import (
    DiscreteHinfNormResult,
    _unit_circle_angles,
    hinf_norm_discrete,
    hinf_norm_discrete_details,
)

METHODS = ("auto", "cayley", "pencil")


def _abcd(sys):
    s = control.ss(sys)
    return tuple(np.asarray(x, dtype=float) for x in (s.A, s.B, s.C, s.D))


def _grid_peak(sys, n=20001, extra=()):
    """Dense grid on [0, pi] (plus ``extra`` points), then a bounded search around the best point."""
    A, B, C, D = _abcd(sys)
    th = np.concatenate([np.linspace(0.0, math.pi, n), np.asarray(extra, dtype=float)])
    v = sigma_max_unit_circle(A, B, C, D, th)
    k = int(np.argmax(v))
    h = math.pi / (n - 1)
    lo, hi = max(0.0, th[k] - h), min(math.pi, th[k] + h)
    res = scipy.optimize.minimize_scalar(
        lambda t: -sigma_max_unit_circle(A, B, C, D, [t])[0],
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return max(float(v[k]), float(-res.fun)), float(v[k]), (float(res.x) if -res.fun > v[k] else float(th[k]))


def _resonance(r, th0, dt=True):
    """``1 / ((z - p)(z - conj p))``, ``p = r e^{j th0}``."""
    p = r * np.exp(1j * th0)
    return control.tf([1.0], np.real(np.poly([p, np.conj(p)])), dt)


# --- analytic cases ---------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("a", [0.9, 0.5, 1e-3, -0.5, -0.9, 0.999999, -0.999999])
@pytest.mark.parametrize("b", [0.5, -3.0])
def test_first_order(a, b, method):
    # |b / (e^{j th} - a)| peaks at th = 0 (a > 0) or th = pi (a < 0) with |b| / (1 - |a|)
    dt = 0.01
    res = hinf_norm_discrete_details(control.tf([b], [1.0, -a], dt), method=method)
    assert_allclose(res.norm, abs(b) / (1 - abs(a)), rtol=2e-6 if abs(a) < 0.99 else 1e-5)
    theta = 0.0 if a > 0 else math.pi
    assert res.theta == theta and res.frequency == theta / dt and res.dt == dt
    assert res.norm <= abs(b) / (1 - abs(a)) * (1 + 1e-12)  # an attained value: a lower bound


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("r, th0", [(0.9, 0.3), (0.999, 2.0), (1 - 1e-4, 1.234567), (1 - 1e-6, 3.0)])
def test_lightly_damped_resonance_against_refined_grid(r, th0, method):
    sys = _resonance(r, th0)
    res = hinf_norm_discrete_details(sys, method=method)
    # the reference: a grid that contains the pole angle (so that it sees the peak), refined
    ref, _, th_ref = _grid_peak(sys, extra=np.linspace(th0 - 5 * (1 - r), th0 + 5 * (1 - r), 2001))
    assert_allclose(res.norm, ref, rtol=1e-6)
    assert res.norm <= ref * (1 + 1e-9)  # never above the supremum
    assert abs(res.theta - th_ref) <= 3 * (1 - r)  # the peak is where the pole is


def test_naive_grid_misses_the_narrow_peak():
    # r = 1 - 1e-6: the resonance is 1e-6 rad wide; on a 4096-point grid (spacing 7.7e-4),
    # a peak between two grid points is seen at a fraction of its height
    r, th0 = 1 - 1e-6, 1303.5 * math.pi / 4095
    sys = _resonance(r, th0)
    A, B, C, D = _abcd(sys)
    naive = sigma_max_unit_circle(A, B, C, D, np.linspace(0, math.pi, 4096)).max()
    g, w = hinf_norm(sys, return_frequency=True)
    # peak of |1/((z-p)(z-conj p))| at th ~ th0: 1/((1-r) |e^{j th0} - r e^{-j th0}|) to first order
    approx = 1.0 / ((1 - r) * abs(np.exp(1j * th0) - r * np.exp(-1j * th0)))
    assert_allclose(g, approx, rtol=1e-5)
    assert naive < 1e-2 * g
    assert abs(w - th0) < 1e-5


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", [1, 2, 5, 12])
def test_pure_delay_has_unit_norm(k, method):
    # z^-k: a nilpotent A (all poles at 0) and |G| = 1 on the whole circle
    sys = control.tf([1.0], [1.0] + [0.0] * k, 0.001)
    res = hinf_norm_discrete_details(sys, method=method)
    assert_allclose(res.norm, 1.0, rtol=1e-12)
    # and a gain times a delay
    assert_allclose(hinf_norm_discrete(2.5 * sys, method=method), 2.5, rtol=1e-12)


def _random_stable_discrete(seed, n, p, m, dt=1e-3, r_lo=0.3, r_hi=0.995):
    rng = np.random.default_rng(seed)
    blocks, k = [], 0
    while k < n:
        r = rng.uniform(r_lo, r_hi)
        if n - k >= 2 and rng.random() < 0.7:
            th = rng.uniform(0.05, math.pi - 0.05)
            c, s = r * math.cos(th), r * math.sin(th)
            blocks.append(np.array([[c, s], [-s, c]]))
            k += 2
        else:
            blocks.append(np.array([[r * rng.choice([-1.0, 1.0])]]))
            k += 1
    A = scipy.linalg.block_diag(*blocks)
    T = rng.normal(size=(n, n)) + 3 * np.eye(n)
    A = np.linalg.solve(T, A @ T)
    return control.ss(A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m)), dt)


@pytest.mark.parametrize("seed", range(8))
def test_mimo_static_plus_dynamic_against_grid_of_svds(seed):
    rng = np.random.default_rng(100 + seed)
    n, p, m = int(rng.integers(2, 9)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    sys = _random_stable_discrete(seed, n, p, m)
    A, B, C, D = _abcd(sys)
    res = hinf_norm_discrete_details(sys, rtol=1e-8)
    # attained at the reported frequency
    assert_allclose(sigma_max_unit_circle(A, B, C, D, [res.theta])[0], res.norm, rtol=1e-12)
    assert_allclose(res.frequency, res.theta / 1e-3, rtol=1e-15)
    # against a dense grid of SVDs of D + C (zI - A)^-1 B (not via our evaluator)
    th = np.concatenate([np.linspace(0, math.pi, 20001), np.abs(np.angle(np.linalg.eigvals(A)))])
    z = np.exp(1j * th)
    G = np.array([D + C @ np.linalg.solve(zi * np.eye(n) - A, B) for zi in z])
    grid = np.linalg.svd(G, compute_uv=False)[:, 0]
    assert grid.max() <= res.norm * (1 + 1e-8)
    ref, _, _ = _grid_peak(sys, extra=th)
    assert_allclose(res.norm, ref, rtol=1e-7)
    # the two independent routes agree
    for method in ("cayley", "pencil"):
        assert_allclose(hinf_norm_discrete(sys, method=method, rtol=1e-8), res.norm, rtol=1e-7)


def test_mimo_diagonal_is_max_of_channels():
    g1 = control.ss(control.tf([0.2], [1.0, -0.8], 0.5))  # 1 at th = 0
    g2 = control.ss(_resonance(0.999, 2.5, 0.5))
    sys = control.append(g1, g2)
    assert_allclose(
        hinf_norm(sys),
        max(1.0, _grid_peak(_resonance(0.999, 2.5, 0.5), extra=np.linspace(2.49, 2.51, 4001))[0]),
        rtol=1e-6,
    )


@pytest.mark.parametrize("seed", range(4))
def test_pencil_eigenvalues_are_the_level_crossings(seed):
    # the unit-circle eigenvalues of the pencil at level gamma are the angles where a singular
    # value of G(e^{j theta}) equals gamma (MIMO, with feedthrough): checked against a dense grid
    sys = _random_stable_discrete(seed, 5, 2, 3, r_hi=0.95)
    A, B, C, D = _abcd(sys)
    th = np.linspace(0, math.pi, 40001)

    def svals(t):  # batched, directly from D + C (zI - A)^-1 B
        M = np.exp(1j * np.asarray(t))[:, None, None] * np.eye(5) - A
        return np.linalg.svd(D + C @ np.linalg.solve(M, np.broadcast_to(B, (len(t), 5, 3))), compute_uv=False)

    sv = svals(th)
    for q in (0.3, 0.6, 0.9):
        gamma = float(np.quantile(sv[:, 0], q))
        ang = _unit_circle_angles(A, B, C, D, gamma, 1e-5)
        # every grid crossing of sigma_max through gamma is next to a pencil angle
        cross = th[np.flatnonzero(np.diff(np.sign(sv[:, 0] - gamma)))]
        assert cross.size >= 1
        assert all(np.min(np.abs(ang - c)) < 2e-4 for c in cross)
        # and at every pencil angle some singular value equals gamma
        s_at = svals(ang)
        assert_allclose(np.min(np.abs(s_at - gamma), axis=1), 0.0, atol=1e-7 * gamma)


# --- the edge case: an eigenvalue of A at or near -1 (and +1) ---------------------------------


def test_eigenvalue_exactly_at_minus_one_is_unstable():
    # a pole on the unit circle: the continuous convention (inf at nan), even if uncontrollable
    for sys in (
        control.tf([1.0], [1.0, 1.0], 0.1),
        control.ss(np.diag([-1.0, 0.5]), [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]], 0.1),
    ):
        for method in METHODS:
            res = hinf_norm_discrete_details(sys, method=method)
            assert res.norm == math.inf and math.isnan(res.theta) and math.isnan(res.frequency)
            assert res.route == "unstable"
    with pytest.raises(ModelError, match="eigenvalue at -1"):
        cayley_to_continuous(np.array([[-1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))
    with pytest.raises(ModelError, match=r"eigenvalue at \+1"):
        cayley_to_continuous(
            np.array([[1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), infinity=1
        )


@pytest.mark.parametrize("delta", [1e-4, 1e-8, 1e-12])
def test_eigenvalue_near_minus_one(delta):
    # a mode at -1 + delta (residue 0.5 delta: 0.5 at th = pi) beside a resonance (0.7765 at 0.7)
    p = 0.999 * np.exp(0.7j)
    res_part = control.tf([1e-3], np.real(np.poly([p, np.conj(p)])), 1)
    sys = control.tf([0.5 * delta], [1.0, 1.0 - delta], 1) + res_part
    A, B, C, D = _abcd(sys)
    ref, _, _ = _grid_peak(sys, extra=np.linspace(0.69, 0.71, 4001))
    res = hinf_norm_discrete_details(sys)
    assert res.route == "cayley(+1)+pencil"  # +1 sent to infinity, away from the pole at -1
    assert_allclose(res.norm, ref, rtol=1e-6)
    assert_allclose(hinf_norm_discrete(sys, method="pencil"), ref, rtol=1e-6)
    assert_allclose(hinf_norm_discrete(sys, method="cayley"), ref, rtol=1e-6)
    if delta == 1e-12:
        # the map that sends the near-pole to infinity loses the answer to round-off: this is
        # why the map is chosen (the measured error is 8e-2; 1e-3 leaves room for other BLAS)
        Ac, Bc, Cc, Dc = cayley_to_continuous(A, B, C, D, infinity=-1)
        bad = hinf_norm(control.ss(Ac, Bc, Cc, Dc))
        assert abs(bad - ref) > 1e-3 * ref


def test_eigenvalues_near_both_plus_and_minus_one_use_the_pencil():
    # poles at 1 - 1e-7 and -1 + 1e-5: no bilinear map is well conditioned; "auto" uses the pencil
    e1, e2 = 1e-7, 1e-5
    sys = control.tf([1.0], [1.0, -(1 - e1)], 1) + control.tf([2.0 * e2 * 1e7], [1.0, 1 - e2], 1)
    # at th = 0: 1/e1 + 2e2*1e7/(2 - e2); at th = pi: 1/(2 - e1) + 2e2*1e7/e2 = 2e7 + 0.5
    expect = max(1 / e1 + 2 * e2 * 1e7 / (2 - e2), 1 / (2 - e1) + 2e7)
    res = hinf_norm_discrete_details(sys)
    assert res.route == "pencil"
    assert_allclose(res.norm, expect, rtol=1e-6)
    assert res.theta == math.pi


# --- consistency and invariance ---------------------------------------------------------------


def test_zoh_sampling_converges_to_the_continuous_norm():
    zeta, wn = 0.05, 10.0
    Gc = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    gc, wc = hinf_norm(Gc, return_frequency=True)
    errs = []
    for dt in (1e-1, 1e-2, 1e-3):
        Gd = control.sample_system(control.ss(Gc), dt, method="zoh")
        g, w = hinf_norm(Gd, return_frequency=True)
        errs.append(abs(g - gc) / gc)
        assert_allclose(w, wc, rtol=20 * dt * wn)  # the peak frequency in rad/s (theta / dt)
    assert errs[2] < 1e-3 and errs[2] < errs[1] < errs[0]


@pytest.mark.parametrize("seed", range(3))
def test_invariant_under_state_transformation(seed):
    sys = _random_stable_discrete(seed, 6, 2, 2, dt=0.2)
    A, B, C, D = _abcd(sys)
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(6, 6)) + 2 * np.eye(6)
    sysT = control.ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, D, 0.2)
    for method in METHODS:
        assert_allclose(
            hinf_norm_discrete(sysT, method=method, rtol=1e-8),
            hinf_norm_discrete(sys, method=method, rtol=1e-8),
            rtol=1e-7,
        )


# --- API ----------------------------------------------------------------------------------------


def test_hinf_norm_dispatches_on_dt():
    sys = _resonance(0.99, 1.0, 0.25)
    res = hinf_norm_details(sys)
    assert isinstance(res, DiscreteHinfNormResult)
    assert res == hinf_norm_discrete_details(sys)
    g, w = hinf_norm(sys, return_frequency=True)
    assert (g, w) == (res.norm, res.theta / 0.25)
    # dt=True: unspecified sample time, taken as 1 (rad/s == rad/sample)
    r1 = hinf_norm_details(_resonance(0.99, 1.0, True))
    assert r1.dt == 1.0 and r1.frequency == r1.theta
    assert_allclose(r1.norm, res.norm, rtol=1e-12)
    # a state-space discrete model as well as a transfer function
    assert_allclose(hinf_norm(control.ss(sys)), g, rtol=1e-9)
    # continuous time is untouched
    assert hinf_norm_details(control.tf([1.0], [1.0, 1.0])).__class__.__name__ == "HinfNormResult"


def test_static_and_degenerate_systems():
    D = np.array([[1.0, 2.0], [0.0, -3.0]])
    static = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D, 0.1)
    assert_allclose(hinf_norm(static), np.linalg.norm(D, 2), rtol=1e-12)
    zero = control.ss([[0.5]], [[1.0]], [[0.0]], [[0.0]], 0.1)
    assert hinf_norm_discrete_details(zero).norm == 0.0
    assert hinf_norm(control.tf([1.0], [1.0, -1.5], 0.1)) == math.inf
    assert hinf_norm(control.tf([1.0], [1.0, -1.0], 0.1)) == math.inf  # an integrator


def test_bad_input():
    good = control.tf([1.0], [1.0, -0.5], 0.1)
    with pytest.raises(InvalidParameterError, match="NaN"):
        hinf_norm(control.ss([[0.5]], [[np.nan]], [[1.0]], [[0.0]], 0.1))
    with pytest.raises(InvalidParameterError, match="method must be one of"):
        hinf_norm_discrete(good, method="grid")
    with pytest.raises(InvalidParameterError, match="rtol must be in"):
        hinf_norm(good, rtol=0.0)
    with pytest.raises(ModelError, match="discrete-time"):
        hinf_norm_discrete(control.tf([1.0], [1.0, 1.0]))
    with pytest.raises(ModelError):
        sample_time(np.eye(2))
    assert sample_time(good) == 0.1 and sample_time(control.tf([1.0], [1.0, 0.5], True)) == 1.0


def test_spectral_radius_and_is_schur():
    A = np.array([[0.5, 10.0], [0.0, -0.9]])
    assert_allclose(spectral_radius(A), 0.9, rtol=1e-14)
    assert is_schur(A) and is_schur(A, margin=0.09) and not is_schur(A, margin=0.1)
    # a complex pair of modulus 0.99: Schur, but not with a margin of 0.02
    c, s = 0.99 * math.cos(2.0), 0.99 * math.sin(2.0)
    assert is_schur([[c, s], [-s, c]]) and not is_schur([[c, s], [-s, c]], margin=0.02)
    assert not is_schur([[1.0]])  # on the circle: not Schur (strict)
    assert not is_schur([[-1.0]])
    assert not is_schur([[0.0, 1.0], [-1.0, 0.0]])  # poles at +-j
    # Hurwitz is not Schur: eigenvalue -2 is continuous-stable, discrete-unstable
    assert not is_schur([[-2.0]])
    assert is_schur(np.zeros((0, 0))) and spectral_radius(np.zeros((0, 0))) == 0.0
    assert is_schur(np.zeros((3, 3)))  # a delay line
    for bad in (-0.1, 1.0, math.nan):
        with pytest.raises(InvalidParameterError, match="margin must be in"):
            is_schur(A, margin=bad)
    with pytest.raises(InvalidParameterError, match="NaN or inf"):
        spectral_radius([[math.inf]])

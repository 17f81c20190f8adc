"""Tests of dostudy.synthesis.hinfsyn: one certified entry point with a ``method``.

The certificates here do not rely on the one :func:`hinfsyn` itself uses (``GeneralizedPlant.lft``
+ ``hinf_norm``) where an independent one exists: the loop of eq. (11) is closed by hand and the
weighted peak of eq. (12) found on a grid (``tests/certificates.py``), stability is also checked on
python-control's own ``StateSpace.lft``.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import (
    InvalidParameterError,
    ModelError,
    OptionalDependencyError,
    RiccatiTimeoutError,
    SynthesisError,
    VerificationError,
)
from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz
from dostudy.models import ModelType, hdd_models, random_plant, sp_weight, table2_weights
from dostudy.models.weights import sensor_noise_weight
from dostudy.synthesis import GeneralizedPlant, fictitious_plant, generalized_plant, hinfsyn, hinfsyn_lmi
from dostudy.synthesis.lmi import HinfSynResult
from tests.certificates import q_loop_poles, response, weighted_peak
from tests.scopes import MODULE

H = importlib.import_module("dostudy.synthesis.hinfsyn")  # the module (the package attribute is the function)

HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None
needs_slycot = pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")

#: the best known HDD level: the verified Riccati reference at eps = 1e-5 (data/benchmarks/synthesis.md)
BEST_KNOWN_HDD = 3.0858
#: the independent grid peak resolves the norm to better than this (tests/certificates.py)
UPPER_RTOL = 3e-6


@pytest.fixture(scope=MODULE)
def hdd():
    m = hdd_models()
    W1, W2 = table2_weights()
    P = fictitious_plant(m.P_id, m.P_n)
    return m, W1, W2, P, generalized_plant(P, W1, W2)


@pytest.fixture(scope=MODULE)
def hdd_auto(hdd):
    return hinfsyn(hdd[4])


@pytest.fixture(scope=MODULE)
def noise_plant(hdd):
    _m, W1, W2, P, _G = hdd
    return generalized_plant(P, W1, W2, Wn=sensor_noise_weight(1e-2, 2e4, 100))


def _p_of(P_id, P_n):
    return lambda w: response(P_id, w) / response(P_n, w)


def _independent_checks(G: GeneralizedPlant, r) -> None:
    """Stability on python-control's own lft, the norm recomputed, the certificate inequality."""
    cl = G.sys.lft(r.K)  # python-control's interconnection, not GeneralizedPlant.lft
    assert is_hurwitz(np.asarray(cl.A))
    assert_allclose(hinf_norm(cl), r.verified_gamma, rtol=1e-5, atol=0)
    assert r.stable and r.verified_gamma <= r.gamma * (1 + H.CERT_RTOL)
    assert r.verified_gamma > 0 and math.isfinite(r.verified_gamma)


# --------------------------------------------------------------------------------------
# the paper's HDD problem (singular: D21 = 0)
# --------------------------------------------------------------------------------------
@pytest.mark.riccati
@needs_slycot
class TestHDD:
    def test_auto_takes_the_regularized_riccati_route(self, hdd, hdd_auto):
        r = hdd_auto
        assert r.route == "riccati_regularized" and r.method == "auto" and not r.regular
        assert r.epsilon == 1e-5  # the first level of the sweep certified: no other level tried
        # ... on the plant as given and on its balanced working realization
        assert [c.eps for c in r.candidates] == [1e-5, 1e-5]
        # the LMI estimate of the optimum is within AUTO_GAP_RTOL: no further search
        assert r.lower_bound > 0 and r.gap <= H.AUTO_GAP_RTOL
        assert [route for route, _ in r.times] == ["riccati_regularized"]
        assert math.isnan(r.time_of("lmi")) and r.time_of("riccati_regularized") > 0

    @pytest.mark.lmi_accuracy
    def test_auto_gap_within_0p1_percent(self, hdd, hdd_auto):
        # the bound is an interior-point answer on the working realization: -0.025 % with the
        # Gramian factors of the solved Lyapunov equations, -0.124 % with Hammarling's (the same
        # Hankel values; the balanced basis differs at rounding), so this is a measurement
        assert abs(hdd_auto.gap) <= 1e-3

    def test_auto_within_0p1_percent_of_the_best_known(self, hdd, hdd_auto):
        # measured: 3.085938 (+0.005 % of 3.0858); the LMI gives 3.08898 (+0.10 %)
        r = hdd_auto
        assert abs(r.verified_gamma / BEST_KNOWN_HDD - 1) <= 1e-3
        _independent_checks(hdd[4], r)

    def test_auto_certified_independently(self, hdd, hdd_auto):
        # Theorem 1 on the loop of eq. (11) closed by hand, and the bound of eq. (12) on a grid
        # with P evaluated from P_id / P_n: nothing of the library's interconnection or norm
        m, W1, W2, _P, _G = hdd
        r = hdd_auto
        poles = q_loop_poles(m.P_r, r.K)
        assert np.max(poles.real) < 0
        peak, _ = weighted_peak(_p_of(m.P_id, m.P_n), r.K, W1, W2, 2 * np.pi * 1.0, 2 * np.pi * 1e6)
        assert peak <= r.verified_gamma * (1 + UPPER_RTOL)
        assert peak >= r.verified_gamma * (1 - 1e-5)

    def test_auto_says_why_the_other_routes_were_not_used(self, hdd_auto):
        r = hdd_auto
        routes = [route for route, _ in r.skipped]
        assert sorted(routes) == ["lmi", "riccati"]
        assert "singular" in r.reason("riccati") and "D21 rank 0" in r.reason("riccati")
        assert r.reason("lmi").startswith("not needed")
        assert r.reason("riccati_regularized") is None  # the route that produced the result

    def test_lmi_reproduces_hinfsyn_lmi(self, hdd):
        G = hdd[4]
        r = hinfsyn(G, method="lmi")
        ref = hinfsyn_lmi(G)
        assert r.route == "lmi" and isinstance(r.detail, HinfSynResult)
        assert_allclose(r.verified_gamma, ref.gamma, rtol=1e-9, atol=0)
        assert_allclose(r.gamma, ref.gamma_solver, rtol=1e-9, atol=0)
        assert_allclose(r.detail.gamma_opt, ref.gamma_opt, rtol=1e-9, atol=0)
        assert "method='lmi'" in r.reason("riccati_regularized")
        assert [route for route, _ in r.times] == ["lmi"]
        _independent_checks(G, r)

    def test_riccati_regularizes_and_verifies_on_the_original_plant(self, hdd):
        R = importlib.import_module("dostudy.synthesis.riccati")
        G = hdd[4]
        r = hinfsyn(G, method="riccati")
        assert r.route == "riccati_regularized" and r.epsilon == 1e-5
        # the route's gamma is its norm on the regularized plant, verified_gamma the original's
        Preg = R.regularize(G, r.epsilon)
        assert_allclose(r.gamma, hinf_norm(Preg.lft(r.K)), rtol=1e-5, atol=0)
        assert r.verified_gamma == hinf_norm(G.lft(r.K))
        assert "method='riccati'" in r.reason("lmi")
        _independent_checks(G, r)

    def test_verification_on_the_regularized_plant_would_be_caught(self, hdd, monkeypatch):
        # a wrong "regularization" that also halves z: its controllers look twice as good on the
        # plant they were designed for as they are on the real one
        R = importlib.import_module("dostudy.synthesis.riccati")
        G = hdd[4]
        real = R.regularize

        def halving(P, eps, *a, **kw):
            Pr = real(P, eps, *a, **kw)
            s = Pr.sys
            C, D = np.array(s.C), np.array(s.D)
            C[: Pr.nz] *= 0.5
            D[: Pr.nz] *= 0.5
            return GeneralizedPlant(control.ss(s.A, s.B, C, D), Pr.nw, Pr.nu, Pr.nz, Pr.ny)

        # the case: regularized norm below, true norm above
        bad = halving(G, 1e-5)
        rr = R.riccati_hinfsyn(bad)
        true = hinf_norm(G.lft(rr.K))
        assert rr.gamma < 1.6 < 3.0 < true
        # a verification on the regularized plant would accept it; hinfsyn's certificate must not
        assert H.certify(bad, rr.K).verified_gamma <= rr.gamma * (1 + H.CERT_RTOL)
        monkeypatch.setattr(R, "regularize", halving)
        with pytest.raises(VerificationError, match="certificate failed"):
            hinfsyn(G, method="riccati", eps_values=(1e-5, 1e-4))
        r = hinfsyn(G)  # auto: the Riccati candidates fail the certificate, the LMI takes over
        assert r.route == "lmi"
        assert "certificate failed" in r.reason("riccati_regularized")
        assert all(not c.certified for c in r.candidates if c.route == "riccati_regularized")
        _independent_checks(G, r)

    def test_requested_gamma(self, hdd, hdd_auto):
        r = hinfsyn(hdd[4], gamma=3.2)
        assert r.route == "riccati_regularized" and r.level == 3.2
        assert r.verified_gamma <= 3.2 * (1 + H.CERT_RTOL)
        # the central controller above the optimum is better conditioned than the optimal one
        assert r.fastest_controller_pole < 1e-2 * hdd_auto.fastest_controller_pole
        _independent_checks(hdd[4], r)

    def test_unreachable_level_falls_back_to_lmi(self, hdd):
        # eps = 0.1 regularizes far too much (regularized optimum 9.95): the level 3.3 is out of the
        # Riccati route's reach, the LMI (fixed gamma) reaches it
        r = hinfsyn(hdd[4], gamma=3.3, eps_values=(0.1,))
        assert r.route == "lmi" and r.verified_gamma <= 3.3 * (1 + H.CERT_RTOL)
        assert "requested level 3.3" in r.reason("riccati_regularized")
        assert [route for route, _ in r.times] == ["riccati_regularized", "lmi"]
        _independent_checks(hdd[4], r)

    def test_level_below_the_optimum_raises_with_advice(self, hdd):
        with pytest.raises(VerificationError, match="try: a larger gamma") as info:
            hinfsyn(hdd[4], gamma=3.0, eps_values=(1e-5,))
        assert "riccati_regularized" in str(info.value) and "lmi" in str(info.value)

    def test_suboptimality_gives_a_better_conditioned_central_controller(self, hdd, hdd_auto):
        r = hinfsyn(hdd[4], suboptimality=0.05)
        best = hdd_auto.verified_gamma
        assert r.route == "riccati_regularized"
        assert_allclose(r.level, best * 1.05, rtol=1e-4)
        assert r.verified_gamma <= r.level * (1 + H.CERT_RTOL)
        assert r.fastest_controller_pole < 1e-2 * hdd_auto.fastest_controller_pole
        assert [c.level is None for c in r.candidates] == [True, True, False]
        _independent_checks(hdd[4], r)

    def test_a_central_controller_above_its_level_steps_the_level(self, hdd, hdd_auto, monkeypatch):
        # as on one BLAS kernel for page 03's singular example: the central controller at
        # best (1 + s) fails its check; the level steps to best (1 + 2 s), which is reported
        real = H._riccati_call
        s = 0.05

        def failing_first_level(G, eps, fs, level, opts, route, work=None):
            c = real(G, eps, fs, level, opts, route, work)
            if level is not None and level < hdd_auto.verified_gamma * (1 + 1.5 * s):
                return dataclasses.replace(c, certified=False, error="norm a rounding above the level")
            return c

        monkeypatch.setattr(H, "_riccati_call", failing_first_level)
        r = hinfsyn(hdd[4], method="riccati", suboptimality=s)
        assert_allclose(r.level, hdd_auto.verified_gamma * (1 + 2 * s), rtol=1e-4)
        assert r.verified_gamma <= r.level * (1 + H.CERT_RTOL)
        _independent_checks(hdd[4], r)

    def test_sweep_all_keeps_the_least_verified_gamma(self, hdd):
        r = hinfsyn(hdd[4], method="riccati", sweep="all", eps_values=(1e-4, 1e-5))
        good = [c for c in r.candidates if c.certified]
        assert {c.eps for c in good} == {1e-4, 1e-5}
        assert r.verified_gamma == min(c.verified_gamma for c in good) and r.epsilon == 1e-5


# --------------------------------------------------------------------------------------
# the noise-aware plant (regular: D21 = [0, Wn(inf)])
# --------------------------------------------------------------------------------------
@pytest.mark.riccati
@needs_slycot
def test_noise_aware_plant_auto_uses_plain_riccati(hdd, noise_plant):
    R = importlib.import_module("dostudy.synthesis.riccati")
    m, W1, W2, P, _G = hdd
    r = hinfsyn(noise_plant)
    assert r.route == "riccati" and r.regular and r.epsilon is None
    assert "regular problem" in r.reason("riccati_regularized")
    assert r.reason("lmi").startswith("not needed")
    # the optimum, to the bisection's rtol (1e-4), against a fine verified bisection
    ref = R.riccati_hinfsyn(noise_plant, rtol=1e-7)
    assert ref.gamma <= r.verified_gamma <= ref.gamma * (1 + 2e-4)
    _independent_checks(noise_plant, r)
    # eq. (12) is the w column of the noise-aware map: its weighted peak is below the level
    assert np.max(q_loop_poles(P, r.K).real) < 0
    peak, _ = weighted_peak(_p_of(m.P_id, m.P_n), r.K, W1, W2, 2 * np.pi * 1.0, 2 * np.pi * 1e6)
    assert peak <= r.verified_gamma * (1 + UPPER_RTOL)


# --------------------------------------------------------------------------------------
# random stabilizable plants
# --------------------------------------------------------------------------------------
def _weights_for(lo=0.5, hi=50.0):
    wb = np.sqrt(lo * hi) / (2 * np.pi)
    return sp_weight(0.0, -20.0, wb / 3, 1), sp_weight(-20.0, 0.0, 3 * wb, 1)


def _random_eq12(seed: int, noise: bool):
    """Eq. (12) for a random P_n of each Table 3 type (stable or not) and P_id = P_n P_r, with
    10 % gain / 5 % pole mismatch on odd seeds; with ``noise`` the regular noise-aware version."""
    rng = np.random.default_rng(seed)
    mt = list(ModelType)[seed % 4]
    P_n = random_plant(rng, mt, stable=bool(seed % 3))
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True, order=2)
    if seed % 2:
        num, den = control.tfdata(P_n)
        P_id = control.tf(1.1 * np.asarray(num[0][0]), np.poly(np.roots(den[0][0]) * 1.05)) * P_r
    else:
        P_id = P_n * P_r
    W1, W2 = _weights_for()
    P = fictitious_plant(P_id, P_n)
    Wn = sensor_noise_weight(1e-2, 10.0, 10.0) if noise else None
    return P_id, P_n, P, W1, W2, generalized_plant(P, W1, W2, Wn=Wn)


@pytest.mark.riccati
@needs_slycot
@pytest.mark.parametrize("noise", [False, True], ids=["singular", "regular"])
@pytest.mark.parametrize("seed", range(8))
def test_random_plants_auto_is_certified(seed, noise):
    P_id, P_n, P, W1, W2, G = _random_eq12(seed, noise)
    r = hinfsyn(G)
    _independent_checks(G, r)
    assert r.route in H.ROUTES and r.skipped
    if noise:
        assert r.route in ("riccati", "lmi") and r.reason("riccati_regularized").startswith("regular")
    else:
        assert r.route in ("riccati_regularized", "lmi") and r.reason("riccati").startswith("singular")
    # Theorem 1 and the bound, independently of the library
    assert np.max(q_loop_poles(P, r.K).real) < 0
    peak, _ = weighted_peak(_p_of(P_id, P_n), r.K, W1, W2, 1e-3, 1e4, n=3000)
    assert peak <= r.verified_gamma * (1 + UPPER_RTOL)
    if not noise:  # eq. (12) itself: the peak is the norm
        assert peak >= r.verified_gamma * (1 - 1e-4)


@pytest.mark.riccati
@needs_slycot
def test_an_unresolved_certificate_is_rejected():
    # seed 3: an unstable P with a nearly cancelling pole/zero pair (0.81 / 0.77 rad/s), gamma ~ 153;
    # at eps = 1e-5 the Riccati controller has a pole at 1.6e10 rad/s and its closed loop cannot be
    # evaluated to 1e-6 in double precision: the certificate must refuse it (auto then moves to a
    # larger eps, see test_random_plants_auto_is_certified)
    P_id, P_n, _P, W1, W2, G = _random_eq12(3, False)
    with pytest.raises(VerificationError, match="not numerically resolved"):
        hinfsyn(G, method="riccati", eps_values=(1e-5,))
    loose = hinfsyn(G, method="riccati", eps_values=(1e-5,), resolution_rtol=0.1)
    assert loose.resolution > 1e-4
    # and rightly so: an independent evaluation of the same loop disagrees with the norm by more
    # than the certificate's tolerance
    peak, _ = weighted_peak(_p_of(P_id, P_n), loose.K, W1, W2, 1e-3, 1e4, n=3000)
    assert abs(peak / loose.verified_gamma - 1) > 1e-4
    r = hinfsyn(G)
    assert r.resolution <= H.RESOLUTION_RTOL and r.epsilon > 1e-5


@pytest.mark.riccati
@needs_slycot
@pytest.mark.filterwarnings("ignore:connect:FutureWarning")  # inside control.augw
@pytest.mark.parametrize("seed", range(3))
def test_random_mimo_mixed_sensitivity_auto_is_certified(seed):
    # S/KS of a random stable 2x2 plant (regular: D12 = [0; 0.1 I], D21 = I), from python-control
    rng = np.random.default_rng(100 + seed)
    n = 4
    A = np.diag(-10 ** rng.uniform(-1, 1, n))
    Qm, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Gp = control.ss(Qm.T @ A @ Qm, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), np.zeros((2, 2)))
    s = control.tf([1, 0], [1])
    w1 = control.ss((s / 2 + 0.05) / (s + 5e-4))
    Pg = control.augw(Gp, control.append(w1, w1), control.ss([], [], [], 0.1 * np.eye(2)))
    r = hinfsyn(Pg, 2, 2)
    assert r.route == "riccati" and r.regular
    _independent_checks(GeneralizedPlant.from_ss(Pg, 2, 2), r)


# --------------------------------------------------------------------------------------
# failures of a route: certificates, missing slycot, timeouts
# --------------------------------------------------------------------------------------
def _unstable_regular_plant():
    # x' = x + w + u, z = [x; u], y = x + w / 2: open-loop unstable, regular (G21 = (s + 1)/(2 (s - 1)))
    return control.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [0.5, 0.0]])


@pytest.mark.riccati
@needs_slycot
def test_a_destabilizing_controller_is_rejected(monkeypatch):
    R = importlib.import_module("dostudy.synthesis.riccati")
    real = R.riccati_hinfsyn

    def zero_controller(P, *a, **kw):  # a route that returns K = 0 and claims its optimum
        r = real(P, *a, **kw)
        return dataclasses.replace(r, K=control.ss([], [], [], [[0.0]]))

    monkeypatch.setattr(R, "riccati_hinfsyn", zero_controller)
    Pu = _unstable_regular_plant()
    with pytest.raises(VerificationError, match="not Hurwitz"):
        hinfsyn(Pu, 1, 1, method="riccati")
    r = hinfsyn(Pu, 1, 1)
    assert r.route == "lmi" and "not Hurwitz" in r.reason("riccati")
    _independent_checks(GeneralizedPlant.from_ss(Pu, 1, 1), r)


def test_without_slycot_auto_uses_the_lmi(monkeypatch):
    R = importlib.import_module("dostudy.synthesis.riccati")

    def missing():
        raise OptionalDependencyError("the Riccati route needs slycot (test)")

    monkeypatch.setattr(R, "require_slycot", missing)
    Pu = _unstable_regular_plant()
    r = hinfsyn(Pu, 1, 1)
    assert r.route == "lmi" and "slycot" in r.reason("riccati")
    assert len([c for c in r.candidates if c.route == "riccati"]) == 1  # not retried per realization
    with pytest.raises(OptionalDependencyError, match="slycot"):
        hinfsyn(Pu, 1, 1, method="riccati")


@pytest.mark.riccati
@needs_slycot
def test_timeouts_are_passed_through(hdd, monkeypatch):
    R = importlib.import_module("dostudy.synthesis.riccati")
    real = R.riccati_hinfsyn
    seen = []

    def spy(P, *a, **kw):
        seen.append(kw.get("timeout"))
        return real(P, *a, **kw)

    monkeypatch.setattr(R, "riccati_hinfsyn", spy)
    hinfsyn(hdd[4], timeout=7.5)
    # one call per realization tried (the plant as given and its balanced working realization)
    assert seen and set(seen) == {7.5}


@pytest.mark.riccati
def test_a_riccati_timeout_ends_the_route(hdd, monkeypatch):
    R = importlib.import_module("dostudy.synthesis.riccati")

    def hangs(P, *a, **kw):
        raise RiccatiTimeoutError(f"slycot sb10ad did not return within {kw['timeout']:g} s (test)")

    monkeypatch.setattr(R, "riccati_hinfsyn", hangs)
    r = hinfsyn(hdd[4])
    assert r.route == "lmi" and "did not return within" in r.reason("riccati_regularized")
    assert len([c for c in r.candidates if c.route == "riccati_regularized"]) == 1


def test_the_lmi_call_is_time_bounded(hdd):
    # the guard's message says it ended the call (its wall time: benchmarks/wallclock_bench.py)
    with pytest.raises(SynthesisError, match="did not return within 0.01 s"):
        hinfsyn(hdd[4], method="lmi", timeout=0.01)


def test_lmi_errors_keep_their_type(hdd):
    # a forced route that returns no controller raises its own error (here: the LMI at a level
    # far below the optimum), with the list of attempts
    from dostudy.errors import InfeasibleError, SolverInaccurateError

    with pytest.raises((InfeasibleError, SolverInaccurateError), match="method='lmi'"):
        hinfsyn(hdd[4], method="lmi", gamma=1.0)


# --------------------------------------------------------------------------------------
# arguments
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    (dict(method="fast"), "method must be one of"),
    (dict(method="LMI"), "method must be one of"),
    (dict(gamma=3.2, suboptimality=0.01), "not both"),
    (dict(gamma=-1.0), "gamma"),
    (dict(gamma=float("nan")), "gamma"),
    (dict(suboptimality=0.0), "suboptimality"),
    (dict(timeout=0.0), "timeout"),
    (dict(timeout=float("inf")), "timeout"),
    (dict(sweep="best"), "sweep must be one of"),
    (dict(eps_values=()), "eps_values"),
    (dict(eps_values=(1e-5, 0.0)), "eps_values"),
    (dict(freq_scales=()), "freq_scales"),
    (dict(rtol=0.7), "rtol"),
    (dict(resolution_rtol=0.0), "resolution_rtol"),
    (dict(lmi_options="fast"), "LmiOptions"),
    (dict(nmeas=2), "nmeas=2 disagrees"),
])
def test_bad_arguments(hdd, kw, match):
    with pytest.raises(InvalidParameterError, match=match):
        hinfsyn(hdd[4], **kw)


def test_bad_plants():
    with pytest.raises(InvalidParameterError, match="nmeas and ncon"):
        hinfsyn(_unstable_regular_plant())
    with pytest.raises(ModelError):
        hinfsyn(np.eye(2), 1, 1)

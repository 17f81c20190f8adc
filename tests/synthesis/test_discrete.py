"""Discrete-time synthesis: the plant of eq. (12) in z, the sb10dd route, the entry point.

The discrete HDD problem is the one of ``benchmarks/synthesis_bench.py`` (:func:`hdd_discrete`): ``P``
by ZOH at 26.4 kHz (37.88 us) and 50 kHz, the Table 2 weights by Tustin prewarped at their omega_B*
(W1 1 kHz, W2 7 kHz), the sensor-noise weight at its 20 kHz corner when that is below Nyquist (plain
Tustin at 26.4 kHz).  The certificates here do not rely on the library's own where an independent
one exists: closed loops by python-control's ``StateSpace.lft`` and by hand
(``tests/certificates.q_loop_poles``), the weighted peak evaluated pointwise on the unit circle, and
the optimum compared with the same problem mapped to continuous time by the exact bilinear map and
solved by the continuous route (``sb10ad`` and the Hamiltonian norm).
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math

import control
import numpy as np
import pytest
import scipy.optimize
from numpy.testing import assert_allclose

from dostudy.errors import (
    InvalidParameterError,
    ModelError,
    NotStabilizableError,
    OptionalDependencyError,
    RiccatiError,
    RiccatiTimeoutError,
    RiccatiVerificationError,
    VerificationError,
)
from dostudy.lti.discrete import cayley_to_continuous, is_schur, spectral_radius
from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz
from dostudy.models import ModelType, random_plant, sp_weight
from dostudy.models.weights import sensor_noise_weight
from dostudy.synthesis import GeneralizedPlant, fictitious_plant, generalized_plant, hinfsyn, theorem1_check
from dostudy.synthesis.lmi import hinfsyn_lmi
from dostudy.synthesis.plant import check_stabilizable
from tests.certificates import q_loop_poles, weighted_maps
from tests.scopes import MODULE

H = importlib.import_module("dostudy.synthesis.hinfsyn")
R = importlib.import_module("dostudy.synthesis.riccati")
RD = importlib.import_module("dostudy.synthesis.riccati_discrete")

HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None
needs_slycot = pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")

TS_26K4 = 37.88e-6  # the NSS HDD benchmark's sample time (26.4 kHz)
TS_50K = 20e-6
#: the continuous HDD optimum (tests/synthesis/test_hinfsyn.py)
BEST_KNOWN_HDD = 3.0858
RATES = [pytest.param(TS_26K4, id="26k4"), pytest.param(TS_50K, id="50k")]
NOISE = [pytest.param(False, id="eq12"), pytest.param(True, id="noise")]


def _bench():
    return importlib.import_module("benchmarks.synthesis_bench")


@pytest.fixture(scope=MODULE)
def problems():
    """``{(dt, noise): (G, Pd, W1d, W2d, Wnd)}`` of the discrete HDD problem."""
    build = _bench().hdd_discrete
    return {(dt, noise): build(dt, noise) for dt in (TS_26K4, TS_50K) for noise in (False, True)}


@pytest.fixture(scope=MODULE)
def auto(problems):
    """``hinfsyn(G)`` of each discrete HDD problem."""
    return {key: hinfsyn(p[0]) for key, p in problems.items()} if HAVE_SLYCOT else {}


# --------------------------------------------------------------------------------------
# independent evaluations on the unit circle
# --------------------------------------------------------------------------------------
def _zresp(sys, z: np.ndarray) -> np.ndarray:
    """``sys(z)`` for a SISO model: numpy polynomials (transfer function) or dense solves (state space)."""
    z = np.asarray(z, dtype=complex)
    if isinstance(sys, control.TransferFunction):
        num, den = (np.asarray(x[0][0], float) for x in control.tfdata(sys))
        return np.polyval(num, z) / np.polyval(den, z)
    n = sys.nstates
    A, B = np.asarray(sys.A, float).reshape(n, n), np.asarray(sys.B, float).reshape(n, 1)
    C, D = np.asarray(sys.C, float).reshape(1, n), np.asarray(sys.D, float).reshape(1, 1)
    out = np.full(z.shape, D[0, 0], dtype=complex)
    for k, zk in enumerate(z):
        if n:
            out[k] += (C @ np.linalg.solve(zk * np.eye(n) - A, B))[0, 0]
    return out


def _unit_circle_peak(Pd, Q, W1d, W2d, n: int = 4000) -> float:
    """``max_theta sqrt(|W1 E|^2 + |W2 U|^2)`` of eq. (12) on ``z = e^{j theta}``: a log grid, then a
    bounded local maximization around the five largest grid maxima."""
    def f(th):
        z = np.exp(1j * np.atleast_1d(th))
        e, u = weighted_maps(_zresp(Pd, z), _zresp(Q, z))
        return np.sqrt(np.abs(_zresp(W1d, z) * e) ** 2 + np.abs(_zresp(W2d, z) * u) ** 2)

    th = np.geomspace(1e-6, math.pi, n)
    v = f(th)
    peaks = [i for i in range(1, n - 1) if v[i] >= v[i - 1] and v[i] >= v[i + 1]] + [n - 1]
    best = float(np.max(v))
    for i in sorted(peaks, key=lambda i: -v[i])[:5]:
        lo, hi = th[max(i - 1, 0)], th[min(i + 1, n - 1)]
        r = scipy.optimize.minimize_scalar(lambda t: -float(f(t)[0]), bounds=(lo, hi), method="bounded",
                                           options={"xatol": 1e-12})
        best = max(best, -float(r.fun))
    return best


def _independent_checks(G: GeneralizedPlant, r) -> None:
    """Schur on python-control's own lft, the discrete norm recomputed, the certificate inequality."""
    cl = G.sys.lft(r.K)  # python-control's interconnection, not GeneralizedPlant.lft
    assert cl.dt == G.dt and r.K.dt == G.dt
    A = np.asarray(cl.A, dtype=float)
    assert is_schur(A)
    # the largest |z| is the double pole of W1 (eq. 2, n = 2): two realizations split it by sqrt(eps)
    assert_allclose(spectral_radius(A), r.spectral_radius, rtol=1e-6)
    assert_allclose(hinf_norm(cl), r.verified_gamma, rtol=1e-5, atol=0)
    assert r.stable and r.verified_gamma <= r.gamma * (1 + H.CERT_RTOL)
    assert r.resolution <= H.RESOLUTION_RTOL and r.dt == G.sample_time


def _cayley_optimum(G: GeneralizedPlant) -> float:
    """The optimum of the same problem mapped to continuous time (``z = (1 + s)/(1 - s)`` on ``G(-z)``:
    norm and stability preserved on every channel, so the LFT commutes with it), by sb10ad to 1e-7."""
    Ac, Bc, Cc, Dc = cayley_to_continuous(G.A, G.B, G.C, G.D, infinity=1)
    return R.riccati_hinfsyn(control.ss(Ac, Bc, Cc, Dc), G.ny, G.nu, rtol=1e-7).gamma


# --------------------------------------------------------------------------------------
# the plant of eq. (12) in discrete time
# --------------------------------------------------------------------------------------
class TestPlant:
    def test_records_dt_and_lft_keeps_it(self, problems):
        G, Pd, W1d, W2d, _ = problems[(TS_26K4, False)]
        assert G.dt == TS_26K4 and G.is_discrete and G.sample_time == TS_26K4
        assert G.sys.input_labels == ["w", "u_Q"] and G.n == 6
        assert_allclose(G.D21, 0.0)  # ZOH of a strictly proper P: D_p = 0, a singular problem
        K = control.ss([[0.5]], [[1.0]], [[0.1]], [[0.0]], TS_26K4)
        cl = G.lft(K)
        assert cl.dt == TS_26K4
        # eq. (12) in z: [z1; z2; y] = [[W1, -W1], [0, -W2], [P, 1 - P]] [w; u], evaluated independently
        z = np.exp(1j * np.array([1e-3, 0.3, 2.5]))
        for zk in z:
            Gz = np.asarray(G.sys(zk)).reshape(3, 2)
            p, w1, w2 = (_zresp(m, np.array([zk]))[0] for m in (Pd, W1d, W2d))
            assert_allclose(Gz, [[w1, -w1], [0, -w2], [p, 1 - p]], rtol=1e-9, atol=1e-12)

    def test_noise_weight_makes_it_regular(self, problems):
        G, _Pd, _W1, _W2, Wnd = problems[(TS_50K, True)]
        assert G.nw == 2 and G.dt == TS_50K
        assert_allclose(G.D21, [[0.0, _zresp(Wnd, np.array([1e300]))[0].real]], rtol=1e-9, atol=1e-12)
        assert abs(G.D21[0, 1]) > 1e-3

    def test_continuous_plants_stay_continuous(self):
        P = control.tf([1.0], [1.0, 1.0])
        G = generalized_plant(P, sp_weight(0, -20, 1.0, 1), 2.0)
        assert G.dt == 0 and not G.is_discrete and G.sample_time == 0.0
        assert G.lft(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])).dt == 0

    def test_static_weights_fit_any_time_base(self):
        Pd = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1)
        G = generalized_plant(Pd, 2.0, control.tf([3.0], [1.0]))
        assert G.dt == 0.1 and G.n == 1
        assert_allclose(G.D12, [[-2.0], [-3.0]])

    def test_mismatched_time_bases_are_typed_errors(self):
        P26 = control.sample_system(control.tf([1.0], [1.0, 1.0]), TS_26K4)
        W = sp_weight(0, -20, 1.0, 1)
        with pytest.raises(InvalidParameterError, match=r"P has dt=3\.788e-05 but W1 has dt=2e-05"):
            generalized_plant(P26, control.sample_system(W, TS_50K, method="tustin"), 1.0)
        with pytest.raises(InvalidParameterError, match=r"P has dt=3\.788e-05 but W2 has dt=0"):
            generalized_plant(P26, 1.0, W)
        with pytest.raises(InvalidParameterError, match=r"W1 has dt=0.*Wn has dt=3\.788e-05"):
            generalized_plant(control.tf([1.0], [1.0]), W, 1.0, Wn=control.sample_system(W, TS_26K4))
        with pytest.raises(InvalidParameterError, match="dt=True"):
            generalized_plant(control.tf([1.0], [1.0, -0.5], True), control.tf([1.0], [1.0, -0.2], 0.1), 1.0)

    def test_lft_refuses_a_controller_on_another_time_base(self, problems):
        G = problems[(TS_26K4, False)][0]
        with pytest.raises(InvalidParameterError, match="time base"):
            G.lft(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))  # continuous
        with pytest.raises(InvalidParameterError, match="time base"):
            G.lft(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], TS_50K))
        assert G.lft(control.ss([], [], [], [[0.1]])).dt == TS_26K4  # a static K fits

    def test_pbh_in_the_unit_circle(self):
        # uncontrollable modes: z = 0.5 (Re > 0, inside the circle: fine in discrete time), z = -1.5
        # (Re < 0, outside: not stabilizable), z = 1 (on the circle: not stabilizable)
        B = np.array([[0.0], [1.0]])
        check_stabilizable(np.diag([0.5, 0.3]), B, discrete=True)
        with pytest.raises(NotStabilizableError):
            check_stabilizable(np.diag([0.5, 0.3]), B)  # the continuous test would refuse it
        for bad in (-1.5, 1.0):
            with pytest.raises(NotStabilizableError, match=r"\|z\| >= 1"):
                check_stabilizable(np.diag([bad, 0.3]), B, discrete=True)
        check_stabilizable(np.diag([-1.5, 0.3]), np.array([[1.0], [0.0]]), discrete=True)
        # and the plant uses the discrete test
        Bwu = np.hstack([np.ones((2, 1)), B])
        sys = control.ss(np.diag([-1.5, 0.3]), Bwu, np.ones((2, 2)), np.zeros((2, 2)), 0.1)
        G = GeneralizedPlant(sys, 1, 1, 1, 1)
        with pytest.raises(NotStabilizableError, match=r"\|z\| >= 1"):
            G.check_assumptions()

    def test_bad_sample_time(self):
        sys = control.ss([[0.5]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)), 0.1)
        sys.dt = -0.1  # python-control's constructor refuses it, the attribute does not
        with pytest.raises(ModelError, match="sample time"):
            GeneralizedPlant(sys, 1, 1, 1, 1)


# --------------------------------------------------------------------------------------
# the discrete HDD problem through the entry point
# --------------------------------------------------------------------------------------
@pytest.mark.riccati
@needs_slycot
class TestHDD:
    @pytest.mark.parametrize("noise", NOISE)
    @pytest.mark.parametrize("dt", RATES)
    def test_auto_is_certified(self, problems, auto, dt, noise):
        G = problems[(dt, noise)][0]
        r = auto[(dt, noise)]
        if noise:
            assert r.route == "riccati" and r.regular and r.epsilon is None
        else:
            assert r.route == "riccati_regularized" and not r.regular and r.epsilon == 1e-5
            assert "D21 rank 0" in r.reason("riccati")
        assert r.reason("lmi").startswith("not needed: the " + r.route)  # the LMI is the fallback
        assert [route for route, _ in r.times] == [r.route]
        assert all(c.freq_scale is None for c in r.candidates)  # no time scaling in discrete time
        _independent_checks(G, r)
        # the equivalent continuous numbers
        assert_allclose(r.spectral_abscissa, math.log(r.spectral_radius) / dt, rtol=1e-12)
        kp = np.linalg.eigvals(np.asarray(r.K.A, dtype=float)).astype(complex)
        k = int(np.argmax(np.abs(np.log(kp)) / dt))
        assert_allclose([r.fastest_controller_pole, r.fastest_controller_pole_z],
                        [abs(np.log(kp[k])) / dt, abs(kp[k])], rtol=1e-12)

    def test_the_certified_loops_are_not_hurwitz(self, problems, auto):
        # a certificate that checked Hurwitz would refuse every one of these (the W1 poles sit at
        # z = exp(-2 pi 100 Hz dt) ~ 0.98, Re > 0): the Schur test is the one that accepts them
        for key, r in auto.items():
            cl = problems[key][0].lft(r.K)
            assert not is_hurwitz(np.asarray(cl.A)) and is_schur(np.asarray(cl.A))

    @pytest.mark.parametrize("noise", NOISE)
    @pytest.mark.parametrize("dt", RATES)
    def test_gamma_is_the_optimum_of_the_bilinear_map(self, problems, auto, dt, noise):
        # measured (rtol 1e-4 bisection; eq. 12 regularized at eps = 1e-5): +4e-5 .. +5e-5 above the
        # optimum of the same problem mapped to continuous time and solved by sb10ad (regular there:
        # D21_c = G21(z = 1) != 0), an independent route
        g_ref = _cayley_optimum(problems[(dt, noise)][0])
        g = auto[(dt, noise)].verified_gamma
        assert g_ref * (1 - 1e-6) <= g <= g_ref * (1 + 2e-4)

    def test_gamma_against_the_continuous_optimum(self, auto):
        # what is true: not a monotone approach to the continuous 3.0858. At 50 kHz the sampled
        # problem is 2.1 % harder (3.15057: the ZOH delay); at 26.4 kHz it is 3.3 % easier (2.98540: the
        # Tustin weights are warped, and the ZOH plant does not vanish at Nyquist, P_d(-1) != 0, so
        # the discrete problem is less singular than the continuous one)
        g26, g50 = auto[(TS_26K4, False)].verified_gamma, auto[(TS_50K, False)].verified_gamma
        assert 0.015 < g50 / BEST_KNOWN_HDD - 1 < 0.03
        assert -0.04 < g26 / BEST_KNOWN_HDD - 1 < -0.025

    @pytest.mark.parametrize("noise", NOISE)
    @pytest.mark.parametrize("dt", RATES)
    def test_theorem1_in_the_unit_circle(self, problems, auto, dt, noise):
        G, Pd, W1d, W2d, _ = problems[(dt, noise)]
        r = auto[(dt, noise)]
        th = theorem1_check(Pd, r.K)
        assert th.stable and th.dt == dt and th.spectral_radius < 1
        assert th.poles.size == Pd.nstates + r.K.nstates
        # the loop of eq. (11) closed by hand
        poles = q_loop_poles(Pd, r.K)
        assert np.max(np.abs(poles)) < 1
        assert_allclose(np.sort_complex(th.poles), np.sort_complex(poles), rtol=1e-8, atol=1e-10)
        assert_allclose(th.spectral_radius, np.max(np.abs(poles)), rtol=1e-9)
        # the bound of eq. (12), evaluated pointwise on the unit circle from P_d, Q and the weights
        peak = _unit_circle_peak(Pd, r.K, W1d, W2d)
        assert peak <= r.verified_gamma * (1 + 1e-5)
        if not noise:  # eq. (12) itself: the peak is the norm
            assert peak >= r.verified_gamma * (1 - 1e-4)

    def test_requested_level_and_suboptimality(self, problems, auto):
        G = problems[(TS_26K4, False)][0]
        best = auto[(TS_26K4, False)].verified_gamma
        r = hinfsyn(G, gamma=3.1)
        assert r.level == 3.1 and r.verified_gamma <= 3.1 * (1 + H.CERT_RTOL)
        _independent_checks(G, r)
        s = hinfsyn(G, suboptimality=0.05)
        assert_allclose(s.level, best * 1.05, rtol=1e-4)
        assert s.verified_gamma <= s.level * (1 + H.CERT_RTOL)
        _independent_checks(G, s)

    def test_lmi_forced_runs_the_discrete_lmi_route(self, problems, auto):
        # method="lmi" on a discrete plant: hinfsyn_lmi_discrete in the guarded child; the continuous
        # hinfsyn_lmi refuses the plant. Its accuracy is test_lmi_forced_is_near_the_riccati_route
        G = problems[(TS_26K4, False)][0]
        r = hinfsyn(G, method="lmi")
        assert r.route == "lmi" and r.K.dt == TS_26K4 and "method='lmi'" in r.reason("riccati_regularized")
        _independent_checks(G, r)
        ric = auto[(TS_26K4, False)].verified_gamma
        assert r.verified_gamma >= ric * (1 - 1e-4)  # no route beats the optimum
        with pytest.raises(ModelError, match="hinfsyn_lmi_discrete"):
            hinfsyn_lmi(G)

    @pytest.mark.lmi_accuracy
    def test_lmi_forced_is_near_the_riccati_route(self, problems, auto):
        # measured: verified 2.98746 (+0.07 % of the Riccati route's 2.98540) on the CPU the outputs
        # were made on, 2.98940 (+0.13 %) on an AMD EPYC with the same wheels: the singular optimum's
        # interior-point answer
        G = problems[(TS_26K4, False)][0]
        ric = auto[(TS_26K4, False)].verified_gamma
        assert hinfsyn(G, method="lmi").verified_gamma <= ric * (1 + 1e-3)

    def test_riccati_forced(self, problems, auto):
        G = problems[(TS_50K, True)][0]
        r = hinfsyn(G, method="riccati")
        assert r.route == "riccati" and "method='riccati'" in r.reason("lmi")
        assert_allclose(r.verified_gamma, auto[(TS_50K, True)].verified_gamma, rtol=1e-12)


# --------------------------------------------------------------------------------------
# wrong certificates would be caught
# --------------------------------------------------------------------------------------
def _small_discrete_plant(dt=0.1):
    # x+ = 0.5 x + w + u, z = [x; u], y = x + w (regular)
    return control.ss([[0.5]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], dt)


@pytest.mark.riccati
@needs_slycot
class TestWrongCertificates:
    def test_hurwitz_instead_of_schur(self, monkeypatch):
        # K = -2: x+ = (0.5 - 2) x + ... = -1.5 x: Hurwitz (Re < 0) but not Schur (|z| > 1)
        Gs = _small_discrete_plant()
        G = GeneralizedPlant.from_ss(Gs, 1, 1)
        K = control.ss([], [], [], [[-2.0]])
        cl = G.lft(K)
        A, B, C, D = (np.asarray(M, dtype=float) for M in (cl.A, cl.B, cl.C, cl.D))
        assert is_hurwitz(A) and not is_schur(A)
        misread = float(hinf_norm(control.ss(A, B, C, D)))  # the continuous norm of the same matrices
        assert math.isfinite(misread)  # a Hurwitz + continuous-norm certificate would accept K at it
        cert = H.certify(G, K)
        assert not cert.stable and cert.verified_gamma == math.inf and cert.spectral_radius == 1.5
        real = RD.riccati_hinfsyn_discrete

        def claims_k(P, *a, **kw):  # a route that returns K = -2 and claims the misread norm
            return dataclasses.replace(real(P, *a, **kw), K=K, gamma=misread)

        monkeypatch.setattr(RD, "riccati_hinfsyn_discrete", claims_k)
        with pytest.raises(VerificationError, match="not Schur"):
            hinfsyn(Gs, 1, 1, method="riccati")
        r = hinfsyn(Gs, 1, 1)  # auto: the discrete LMI route is the fallback
        assert r.route == "lmi" and "not Schur" in r.reason("riccati")
        assert is_schur(np.asarray(G.lft(r.K).A)) and r.verified_gamma <= r.gamma * (1 + H.CERT_RTOL)

    def test_a_hurwitz_certificate_would_fail_the_hdd_tests(self, problems, monkeypatch):
        # the mutation of certify's stability test to the continuous one: no controller is certified
        monkeypatch.setattr(H, "is_schur", lambda A: bool(is_hurwitz(A)))
        with pytest.raises(VerificationError, match="not Schur"):
            hinfsyn(problems[(TS_26K4, False)][0])

    def test_verification_on_the_regularized_plant_would_be_caught(self, problems, monkeypatch):
        # a wrong "regularization" that also halves z: its controllers look twice as good on the
        # plant they were designed for as they are on the real one
        G = problems[(TS_26K4, False)][0]
        real = R.regularize

        def halving(P, eps, *a, **kw):
            Pr = real(P, eps, *a, **kw)
            s = Pr.sys
            C, D = np.array(s.C), np.array(s.D)
            C[: Pr.nz] *= 0.5
            D[: Pr.nz] *= 0.5
            return GeneralizedPlant(control.ss(s.A, s.B, C, D, s.dt), Pr.nw, Pr.nu, Pr.nz, Pr.ny)

        bad = halving(G, 1e-5)
        rr = RD.riccati_hinfsyn_discrete(bad, rtol=1e-4)
        true = hinf_norm(G.lft(rr.K))
        assert rr.gamma < 1.6 < 2.9 < true
        # a verification on the regularized plant would accept it; hinfsyn's certificate must not
        assert H.certify(bad, rr.K).verified_gamma <= rr.gamma * (1 + H.CERT_RTOL)
        monkeypatch.setattr(R, "regularize", halving)
        with pytest.raises(VerificationError, match="certificate failed"):
            hinfsyn(G, method="riccati", eps_values=(1e-5, 1e-4))

    def test_sb10dd_returns_destabilizing_controllers_below_the_optimum(self, problems):
        # why every level is verified: at gamma = 2.3 (the optimum is 2.985) sb10dd raises nothing and
        # returns a controller whose closed loop has spectral radius 1.88
        from slycot import sb10dd

        Greg = R.regularize(problems[(TS_26K4, False)][0], 1e-5)
        A, B, C, D = Greg.A, Greg.B, Greg.C, Greg.D
        out = sb10dd(A.shape[0], B.shape[1], C.shape[0], 1, 1, 2.3, A, B, C, D)
        K = control.ss(out[1], out[2], out[3], out[4], TS_26K4)
        assert spectral_radius(np.asarray(Greg.lft(K).A)) > 1.5
        with pytest.raises(RiccatiVerificationError, match="spectral radius"):
            RD.riccati_hinfsyn_discrete(Greg, gamma=2.3)


# --------------------------------------------------------------------------------------
# the discrete Riccati route itself
# --------------------------------------------------------------------------------------
@pytest.mark.riccati
@needs_slycot
class TestRiccatiDiscrete:
    def test_loop_shift_or_not_gives_the_same_controller_quality(self, problems):
        G = problems[(TS_50K, True)][0]
        a = RD.riccati_hinfsyn_discrete(G, rtol=1e-4)
        b = RD.riccati_hinfsyn_discrete(G, rtol=1e-4, loop_shift=False)
        assert a.loop_shifted and not b.loop_shifted
        assert_allclose(a.gamma, b.gamma, rtol=1e-6)
        assert a.K.dt == TS_50K and a.spectral_radius < 1 and len(a.rcond) == 8

    def test_regularize_keeps_dt(self, problems):
        Greg = R.regularize(problems[(TS_26K4, False)][0], 1e-3)
        assert Greg.dt == TS_26K4 and Greg.nw == 2
        assert_allclose(Greg.D21, [[0.0, 1e-3]], rtol=1e-12, atol=0)

    def test_time_bases_and_arguments(self, problems):
        G = problems[(TS_26K4, True)][0]
        Gc = control.ss(G.A, G.B, G.C, G.D)
        with pytest.raises(ModelError, match="riccati_hinfsyn_discrete"):
            R.riccati_hinfsyn(G)
        with pytest.raises(ModelError, match="discrete-time plant"):
            RD.riccati_hinfsyn_discrete(Gc, 1, 1)
        with pytest.raises(InvalidParameterError, match="gamma"):
            RD.riccati_hinfsyn_discrete(G, gamma=-1.0)
        with pytest.raises(InvalidParameterError, match="timeout"):
            RD.riccati_hinfsyn_discrete(G, timeout=0.0)
        with pytest.raises(RiccatiError, match="rank 0"):
            RD.riccati_hinfsyn_discrete(problems[(TS_26K4, False)][0])  # singular: refused at once

    def test_timeout(self, problems):
        with pytest.raises(RiccatiTimeoutError, match="sb10dd did not return within"):
            RD.riccati_hinfsyn_discrete(problems[(TS_26K4, True)][0], timeout=1e-3)

    def test_without_slycot(self, monkeypatch):
        def missing():
            raise OptionalDependencyError("the Riccati route needs slycot (test)")

        monkeypatch.setattr(R, "require_slycot", missing)
        with pytest.raises(OptionalDependencyError, match="slycot"):
            hinfsyn(_small_discrete_plant(), 1, 1, method="riccati")
        r = hinfsyn(_small_discrete_plant(), 1, 1)  # auto: the discrete LMI route needs no slycot
        assert r.route == "lmi" and "slycot" in r.reason("riccati")


# --------------------------------------------------------------------------------------
# Theorem 1 in the unit circle, and random discrete plants of the four model types
# --------------------------------------------------------------------------------------
def test_theorem1_check_uses_the_unit_circle():
    dt = 0.1
    P = control.tf([-1.0], [1.0, -0.5], dt)  # P = -1/(z - 0.5); with a static Q = q the loop pole
    # of eq. (11) is z = 0.5 - q b/(1 - q), b = -1
    th = theorem1_check(P, control.ss([], [], [], [[2.0]]))  # z = -1.5: Re < 0 but outside the circle
    assert not th.stable
    assert_allclose(th.poles, [-1.5], rtol=1e-12)
    assert_allclose([th.spectral_radius, th.spectral_abscissa], [1.5, math.log(1.5) / dt], rtol=1e-12)
    q = 0.3 / 1.3  # z = 0.8: Re > 0 but inside the circle
    th = theorem1_check(P, control.ss([], [], [], [[q]]))
    assert th.stable and th.dt == dt
    assert_allclose(th.poles, [0.8], rtol=1e-12)
    with pytest.raises(InvalidParameterError, match="time base"):
        theorem1_check(P, control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))  # a continuous Q


def test_equivalent_abscissa():
    from dostudy.lti.discrete import equivalent_abscissa

    assert_allclose(equivalent_abscissa(0.5, 0.1), math.log(0.5) / 0.1, rtol=1e-15)
    assert equivalent_abscissa(0.0, 0.1) == -math.inf and equivalent_abscissa(1.0, 0.1) == 0.0
    for rho, dt in ((-0.1, 0.1), (0.5, 0.0), (math.nan, 0.1)):
        with pytest.raises(InvalidParameterError):
            equivalent_abscissa(rho, dt)


def test_package_exports_the_discrete_route():
    import dostudy.synthesis as S

    assert S.riccati_hinfsyn_discrete is RD.riccati_hinfsyn_discrete and S.riccati_discrete is RD


DT_RANDOM = 0.02  # [s]: Nyquist 157 rad/s, above the random models' 0.5 .. 50 rad/s


def _tustin(W, f_hz):
    return control.sample_system(W, DT_RANDOM, method="tustin", prewarp_frequency=2 * math.pi * f_hz)


def _random_discrete_eq12(seed: int, noise: bool):
    """Discrete eq. (12) for a random P_n of each Table 3 type (stable or not), P_id = P_n P_r (10 % gain /
    5 % pole mismatch on odd seeds), P = P_id P_n^-1 by ZOH, the weights by Tustin prewarped at their
    omega_B*; with ``noise`` the noise-aware (regular) version."""
    rng = np.random.default_rng(seed)
    mt = list(ModelType)[seed % 4]
    P_n = random_plant(rng, mt, stable=bool(seed % 3))
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True, order=2)
    if seed % 2:
        num, den = control.tfdata(P_n)
        P_id = control.tf(1.1 * np.asarray(num[0][0]), np.poly(np.roots(den[0][0]) * 1.05)) * P_r
    else:
        P_id = P_n * P_r
    wb = math.sqrt(0.5 * 50.0) / (2 * math.pi)
    W1 = _tustin(sp_weight(0.0, -20.0, wb / 3, 1), wb / 3)
    W2 = _tustin(sp_weight(-20.0, 0.0, 3 * wb, 1), 3 * wb)
    Pd = control.sample_system(fictitious_plant(P_id, P_n), DT_RANDOM, method="zoh")
    Wn = _tustin(sensor_noise_weight(1e-2, 10.0, 10.0), 10.0) if noise else None
    return mt, Pd, W1, W2, generalized_plant(Pd, W1, W2, Wn=Wn)


@pytest.mark.riccati
@needs_slycot
@pytest.mark.parametrize("noise", NOISE)
@pytest.mark.parametrize("seed", range(8))
def test_random_discrete_plants_are_certified(seed, noise):
    mt, Pd, W1, W2, G = _random_discrete_eq12(seed, noise)
    assert G.dt == DT_RANDOM and mt == list(ModelType)[seed % 4]
    r = hinfsyn(G)
    _independent_checks(G, r)
    assert r.route == ("riccati" if noise else "riccati_regularized")
    # Theorem 1 in the unit circle, by hand and by the library, and the bound of eq. (12)
    poles = q_loop_poles(Pd, r.K)
    assert np.max(np.abs(poles)) < 1
    th = theorem1_check(Pd, r.K)
    assert th.stable
    assert_allclose(th.spectral_radius, np.max(np.abs(poles)), rtol=1e-9)
    peak = _unit_circle_peak(Pd, r.K, W1, W2, n=2000)
    assert peak <= r.verified_gamma * (1 + 1e-5)
    if not noise:
        assert peak >= r.verified_gamma * (1 - 1e-4)

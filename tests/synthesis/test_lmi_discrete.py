"""The discrete-time LMI route: :func:`dostudy.synthesis.lmi.hinfsyn_lmi_discrete`.

References that do not come from the route itself: an optimum computed by hand (a plant the control
cannot act on), the same problem mapped to continuous time by the exact bilinear map
(:func:`dostudy.lti.discrete.cayley_to_continuous` on ``G(-z)``, which keeps the norm and stability
of every channel, so the LFT commutes with it) and solved by the *continuous* LMI route (other
LMIs) or by SLICOT ``sb10ad``, and the discrete Riccati route ``sb10dd``. Closed loops are rebuilt
with python-control's own ``StateSpace.lft``.

The discrete HDD problem is the one of ``tests/synthesis/test_discrete.py`` (ZOH plant, Tustin
weights, ``benchmarks.synthesis_bench.hdd_discrete``). Measured (this machine, one BLAS thread):
gamma_opt 2.98530 at 26.4 kHz (+0.0007 % of the bilinear optimum 2.98528) and 3.15048 at 50 kHz
(+0.001 %); verified controllers 2.98746 and 3.15260 (+0.07 % / +0.06 % of the Riccati route).
"""

from __future__ import annotations

import cmath
import importlib
import importlib.util
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import InfeasibleError, ModelError, VerificationError
from dostudy.lti.discrete import cayley_to_continuous, is_schur, spectral_radius
from dostudy.lti.hinfnorm import hinf_norm
from dostudy.models import ModelType, sp_weight
from dostudy.synthesis import GeneralizedPlant, generalized_plant, hinfsyn, theorem1_check
from dostudy.synthesis.lmi import LmiOptions, hinfsyn_lmi, hinfsyn_lmi_discrete
from dostudy.synthesis.lmi import discrete as D
from dostudy.synthesis.lmi.stages import minimize_gamma, partition
from dostudy.synthesis.loop_shift import unshift_controller
from tests.certificates import q_loop_poles
from tests.scopes import MODULE

H = importlib.import_module("dostudy.synthesis.hinfsyn")
HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None
needs_slycot = pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")

TS_26K4 = 37.88e-6
TS_50K = 20e-6
RATES = [pytest.param(TS_26K4, id="26k4"), pytest.param(TS_50K, id="50k")]


def _cayley_plant(G: GeneralizedPlant) -> control.StateSpace:
    """The continuous plant of the exact bilinear map of ``G(-z)`` (``z = +1`` sent to infinity)."""
    return control.ss(*cayley_to_continuous(G.A, G.B, G.C, G.D, infinity=1))


def _bilinear_optimum(G: GeneralizedPlant) -> float:
    """The optimum of the bilinear-mapped problem: sb10ad to 1e-7 if slycot is there, else the
    continuous LMI route's gamma minimization (the continuous projected LMIs)."""
    Pc = _cayley_plant(G)
    if HAVE_SLYCOT:
        R = importlib.import_module("dostudy.synthesis.riccati")
        return R.riccati_hinfsyn(Pc, G.ny, G.nu, rtol=1e-7).gamma
    return hinfsyn_lmi(Pc, G.ny, G.nu).gamma_opt


def _certify(G: GeneralizedPlant, r) -> None:
    """Schur on python-control's lft, the norm recomputed, the bound, the recorded numbers."""
    cl = G.sys.lft(r.K)
    A = np.asarray(cl.A, dtype=float)
    assert r.K.dt == G.dt and cl.dt == G.dt and r.dt == G.sample_time
    assert is_schur(A)
    assert_allclose(r.closed_loop_spectral_radius, spectral_radius(A), rtol=1e-6)
    assert_allclose(r.closed_loop_spectral_abscissa, math.log(spectral_radius(A)) / G.sample_time, rtol=1e-6)
    g = hinf_norm(cl)
    assert_allclose(g, r.gamma, rtol=1e-5)
    assert g <= r.gamma_solver * (1 + 1e-6) and r.gamma <= r.gamma_solver * (1 + 1e-6)
    kp = np.linalg.eigvals(np.asarray(r.K.A, dtype=float)).astype(complex) if r.K.nstates else np.zeros(0)
    if kp.size:
        speeds = np.abs(np.log(kp)) / G.sample_time
        k = int(np.argmax(speeds))
        assert_allclose([r.fastest_controller_pole, r.fastest_controller_pole_z], [speeds[k], abs(kp[k])],
                        rtol=1e-9)
        assert r.diagnostics.controller_stable == bool(np.max(np.abs(kp)) < 1)


@pytest.fixture(scope=MODULE)
def hdd():
    """``{dt: (G, hinfsyn_lmi_discrete(G))}`` of the discrete HDD problem (eq. 12, singular)."""
    build = importlib.import_module("benchmarks.synthesis_bench").hdd_discrete
    out = {}
    for dt in (TS_26K4, TS_50K):
        G = build(dt)[0]
        out[dt] = (G, hinfsyn_lmi_discrete(G))
    return out


# --------------------------------------------------------------------------------------
# analytic and independent references
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("a", [0.5, -0.6, 0.9])
def test_a_plant_the_control_cannot_act_on(a):
    # x+ = a x + w, z = x, y = x; u enters nowhere (B2 = 0, D12 = 0: rank deficient, D21 = 0): every
    # stabilizing K gives the open loop 1/(z - a), whose peak on the unit circle is 1/(1 - |a|)
    # (at z = sign(a)), so gamma_opt = 1/(1 - |a|)
    G = control.ss([[a]], [[1.0, 0.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]], 0.1)
    r = hinfsyn_lmi_discrete(G, 1, 1)
    assert_allclose(r.gamma_opt, 1.0 / (1.0 - abs(a)), rtol=1e-6)
    assert_allclose(r.gamma, 1.0 / (1.0 - abs(a)), rtol=1e-6)
    _certify(GeneralizedPlant.from_ss(G, 1, 1), r)


def _scalar_plants():
    # x+ = a x + w + u, z = [x; r u], y = x + d w (d = 0: singular, D21 = 0)
    for a, rho, d in ((0.5, 1.0, 1.0), (1.5, 0.5, 1.0), (-1.2, 1.0, 0.0), (0.9, 0.3, 0.0)):
        yield control.ss([[a]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
                         [[0.0, 0.0], [0.0, rho], [d, 0.0]], 0.05)


@pytest.mark.parametrize("k", range(4))
def test_scalar_plants_against_the_bilinear_map(k):
    Gs = list(_scalar_plants())[k]
    G = GeneralizedPlant.from_ss(Gs, 1, 1)
    r = hinfsyn_lmi_discrete(G)
    ref = hinfsyn_lmi(_cayley_plant(G), 1, 1).gamma_opt  # continuous LMIs on the mapped plant
    assert_allclose(r.gamma_opt, ref, rtol=1e-4)
    assert ref * (1 - 1e-5) <= r.gamma <= ref * (1 + 2e-3)
    _certify(G, r)


@pytest.mark.riccati
@needs_slycot
@pytest.mark.parametrize("k", [0, 1])
def test_regular_plants_against_sb10dd(k):
    RD = importlib.import_module("dostudy.synthesis.riccati_discrete")
    Gs = list(_scalar_plants())[k]  # the regular ones (d = 1)
    g_dd = RD.riccati_hinfsyn_discrete(Gs, 1, 1, rtol=1e-7).gamma  # a verified upper bound
    r = hinfsyn_lmi_discrete(Gs, 1, 1)
    assert g_dd * (1 - 1e-4) <= r.gamma_opt <= g_dd * (1 + 1e-6)  # measured: 0 and -1.4e-5
    assert r.gamma <= g_dd * (1 + 1e-4)  # regular: designed 1e-5 above the optimum


@pytest.mark.riccati
@needs_slycot
def test_the_regular_hdd_gamma_minimization_against_sb10dd():
    # eq. (12) with the sensor-noise weight at 50 kHz: regular, so sb10dd solves it unregularized.
    # Only the gamma minimization: its design solves fail in Clarabel up to 0.5 % above gamma_opt
    # (D12 = -50.7 next to D21 = 0.013; measured: the whole ladder takes 66 s and verifies at 1 %)
    RD = importlib.import_module("dostudy.synthesis.riccati_discrete")
    G = importlib.import_module("benchmarks.synthesis_bench").hdd_discrete(TS_50K, True)[0]
    g_dd = RD.riccati_hinfsyn_discrete(G, rtol=1e-6).gamma  # a verified upper bound
    opts = LmiOptions().resolve(G)
    gm = minimize_gamma(D.scale_discrete(G, opts), opts, solve=D.solve_projected_min_gamma_discrete)
    # measured: +7.5e-6 (the minimizing solves end "optimal_inaccurate", a hair above the optimum)
    assert g_dd * (1 - 1e-4) <= gm.gamma_opt <= g_dd * (1 + 3e-5)


# --------------------------------------------------------------------------------------
# the discrete HDD problem (singular: D21 = 0)
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("dt", RATES)
def test_hdd_against_the_bilinear_map(hdd, dt):
    G, r = hdd[dt]
    ref = _bilinear_optimum(G)  # 2.98528 at 26.4 kHz, 3.15046 at 50 kHz
    assert abs(r.gamma_opt / ref - 1) < 2e-3  # measured: +7.6e-6, +8.8e-6
    # the verified controller within 1 % on every kernel; the 0.2 % target: the lmi_accuracy test below
    assert ref * (1 - 1e-5) <= r.gamma <= ref * (1 + 1e-2)
    assert not r.diagnostics.regular and r.diagnostics.suboptimality == 1e-3


@pytest.mark.lmi_accuracy
@pytest.mark.parametrize("dt", RATES)
def test_hdd_verified_gamma_within_0p2_percent_of_the_bilinear_map(hdd, dt):
    # measured: +7e-4, +7e-4 on the default kernel; at 50 kHz +5.5e-3 under Sandybridge (the ladder
    # past its first levels): the LMI route's accuracy target, not a CI gate
    G, r = hdd[dt]
    ref = _bilinear_optimum(G)
    assert ref * (1 - 1e-5) <= r.gamma <= ref * (1 + 2e-3)


@pytest.mark.parametrize("dt", RATES)
def test_hdd_controllers_are_certified(hdd, dt):
    G, r = hdd[dt]
    _certify(G, r)
    # no frequency scaling in discrete time: recorded as such
    assert r.diagnostics.w0 == 1.0 and r.conditioning.w0 == 1.0
    assert r.diagnostics.options.frequency_scaling is None
    assert r.K_shifted.dt == dt
    # the loop shift: K = Ks (I + D22 Ks)^-1 on the discrete time base (D22 = 1 for eq. 12)
    assert_allclose(G.D22, [[1.0]])
    z = np.exp(1j * np.array([1e-3, 0.5, 3.0]))
    for zk in z:
        ks = complex(np.asarray(r.K_shifted(zk)).reshape(()))
        assert_allclose(complex(np.asarray(r.K(zk)).reshape(())), ks / (1 + ks), rtol=1e-8)


def test_theorem1_on_the_hdd_problem(hdd):
    build = importlib.import_module("benchmarks.synthesis_bench").hdd_discrete
    for dt in (TS_26K4, TS_50K):
        Pd = build(dt)[1]
        th = theorem1_check(Pd, hdd[dt][1].K)
        assert th.stable and th.dt == dt and th.spectral_radius < 1
        assert np.max(np.abs(q_loop_poles(Pd, hdd[dt][1].K))) < 1


def test_the_entry_point_runs_it_in_the_guarded_child(hdd):
    G, r = hdd[TS_50K]
    s = hinfsyn(G, method="lmi")
    assert s.route == "lmi" and s.dt == TS_50K and s.K.dt == TS_50K
    assert s.stable and s.verified_gamma <= s.gamma * (1 + H.CERT_RTOL)
    assert_allclose(s.verified_gamma, r.gamma, rtol=1e-6)  # the same deterministic solves in the child
    assert s.detail.dt == TS_50K and s.detail.closed_loop_spectral_radius < 1


# --------------------------------------------------------------------------------------
# options and errors
# --------------------------------------------------------------------------------------
def _small():
    return control.ss([[0.5]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], 0.1)


def test_optimal_mode_minimizes_gamma_in_the_design_lmi():
    # mode "optimal" (gamma a variable of the design LMI itself) on a regular scalar plant: the
    # verified controller sits at the optimum the gamma minimization of the suboptimal mode finds
    G = _small()
    ref = hinfsyn_lmi_discrete(G, 1, 1)
    r = hinfsyn_lmi_discrete(G, 1, 1, mode="optimal")
    assert r.diagnostics.mode == "optimal"
    assert_allclose(r.gamma_opt, ref.gamma_opt, rtol=1e-4)
    assert_allclose(r.gamma, ref.gamma_opt, rtol=1e-3)
    _certify(GeneralizedPlant.from_ss(G, 1, 1), r)


def test_time_bases_are_checked():
    Gd = _small()
    Gc = control.ss(Gd.A, Gd.B, Gd.C, Gd.D)
    with pytest.raises(ModelError, match="discrete-time plants only"):
        hinfsyn_lmi_discrete(Gc, 1, 1)
    with pytest.raises(ModelError, match="hinfsyn_lmi_discrete"):
        hinfsyn_lmi(Gd, 1, 1)
    assert partition(Gd, 1, 1, discrete=True).is_discrete
    assert not partition(Gc, 1, 1).is_discrete


def test_fixed_gamma_and_its_infeasibility():
    r = hinfsyn_lmi_discrete(_small(), 1, 1, gamma=1.0)
    assert r.diagnostics.mode == "fixed" and r.gamma <= 1.0 * (1 + 1e-6) and math.isnan(r.gamma_opt)
    with pytest.raises(InfeasibleError, match="infeasible at gamma = 0.5"):
        hinfsyn_lmi_discrete(_small(), 1, 1, gamma=0.5)  # below gamma_opt = 0.894


def test_pole_limits_in_discrete_time(hdd):
    G, r = hdd[TS_26K4]
    # the equivalent continuous speed |ln z|/dt [rad/s] is what max_controller_pole limits
    fast = r.fastest_controller_pole
    for limit, passed in ((fast * 1.01, True), (fast * 0.99, False)):
        opts = LmiOptions(max_controller_pole=limit).resolve(G)
        ver = D.verify_discrete(G, r.K, r.gamma_solver, opts, raise_on_failure=False)
        assert ver.passed == passed
        assert passed or "exceeds max_controller_pole" in ver.failure
    # require_stable_controller: every controller pole at |z| < 1
    s = hinfsyn_lmi_discrete(_small(), 1, 1, require_stable_controller=True)
    kp = np.linalg.eigvals(np.asarray(s.K.A, dtype=float)) if s.K.nstates else np.zeros(0)
    assert s.diagnostics.controller_stable and (kp.size == 0 or np.max(np.abs(kp)) < 1)


def test_frequency_scaling_is_ignored():
    a = hinfsyn_lmi_discrete(_small(), 1, 1, frequency_scaling=1e3)
    b = hinfsyn_lmi_discrete(_small(), 1, 1, frequency_scaling=None)
    assert a.diagnostics.w0 == b.diagnostics.w0 == 1.0
    assert_allclose(a.gamma_opt, b.gamma_opt, rtol=1e-9)


def test_the_discrete_verification_refuses_a_hurwitz_only_loop():
    # K = -2 on x+ = 0.5 x + ...: closed loop -1.5, Hurwitz but outside the unit circle
    G = GeneralizedPlant.from_ss(_small(), 1, 1)
    opts = LmiOptions().resolve(G)
    ver = D.verify_discrete(G, control.ss([], [], [], [[-2.0]], 0.1), 10.0, opts, raise_on_failure=False)
    assert not ver.passed and "not Schur" in ver.failure and ver.spectral_radius == 1.5
    with pytest.raises(VerificationError, match="not Schur"):
        ver.check()


def test_unshift_keeps_the_time_base():
    Ks = control.ss([[0.5]], [[1.0]], [[0.2]], [[0.1]], 0.01)
    K = unshift_controller(Ks, np.array([[1.0]]))
    assert K.dt == 0.01
    z = cmath.exp(0.3j)
    ks = complex(np.asarray(Ks(z)).reshape(()))
    assert_allclose(complex(np.asarray(K(z)).reshape(())), ks / (1 + ks), rtol=1e-12)


# --------------------------------------------------------------------------------------
# Theorem 1 in discrete time, by both routes, for random plants of every type
# --------------------------------------------------------------------------------------
DT_RANDOM = 0.02  # [s]


def _roots(rng, k: int, lo: float, hi: float) -> list[complex]:
    """``k`` roots with ``|r|`` uniform in ``[lo, hi]``, real (either sign) or complex pairs."""
    out: list[complex] = []
    while len(out) < k:
        m = rng.uniform(lo, hi)
        if k - len(out) >= 2 and rng.random() < 0.5:
            th = rng.uniform(0.2, 2.5)
            out += [m * cmath.exp(1j * th), m * cmath.exp(-1j * th)]
        else:
            out.append(complex(m if rng.random() < 0.7 else -m, 0.0))
    return out


def _z_plant(rng, mt: ModelType, stable: bool) -> control.TransferFunction:
    """A random SISO discrete plant of Table 3 type ``mt`` in the unit-circle sense: minimum phase =
    every zero inside the circle (else one zero at ``1.6 <= |z| <= 3``), stable = every pole inside
    (else one pole at ``1.05 <= |z| <= 1.4``), bi-proper = as many zeros as poles (else 1 or 2 fewer)."""
    nmp = not mt.minimum_phase
    order = int(rng.integers(2 if (nmp and not mt.biproper) else 1, 4))
    nz = order if mt.biproper else order - int(rng.integers(1, min(2, order - (1 if nmp else 0)) + 1))
    poles = _roots(rng, 1, 0.2, 0.9) if stable else _roots(rng, 1, 1.05, 1.4)
    poles += _roots(rng, order - 1, 0.2, 0.9)
    zeros = _roots(rng, nz, 0.0, 0.8) if not nmp else _roots(rng, 1, 1.6, 3.0) + _roots(rng, nz - 1, 0.0, 0.8)
    num = np.atleast_1d(np.real(np.poly(zeros)))
    den = np.real(np.poly(poles))
    k = rng.uniform(0.5, 2.0) * abs(np.polyval(den, 1.0) / np.polyval(num, 1.0))
    return control.tf(k * num, den, DT_RANDOM)


def _tustin(W, f_hz):
    return control.sample_system(W, DT_RANDOM, method="tustin", prewarp_frequency=2 * math.pi * f_hz)


_WB = math.sqrt(0.5 * 50.0) / (2 * math.pi)  # [Hz], as in tests/synthesis/test_discrete.py


# no shrinking: a failure is reported with the first failing example (each example is a few LMI solves)
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(seed=st.integers(0, 2**31 - 1), mt=st.sampled_from(list(ModelType)), stable=st.booleans())
@example(seed=0, mt=ModelType.MP_STRICTLY_PROPER, stable=False)
@example(seed=1, mt=ModelType.NMP_STRICTLY_PROPER, stable=False)
@example(seed=2, mt=ModelType.NMP_BIPROPER, stable=True)
@example(seed=3, mt=ModelType.MP_BIPROPER, stable=True)
def test_theorem1_in_discrete_time_by_both_routes(seed, mt, stable):
    # the fictitious plant P = P_id P_n^-1 is drawn directly in z, of the given type (a P_n of the type
    # times an exactly cancelled factor would give the same P); eq. (12) with Tustin weights
    rng = np.random.default_rng(seed)
    P = _z_plant(rng, mt, stable)
    num, den = (np.asarray(c[0][0], dtype=float) for c in control.tfdata(P))
    zeros, poles = np.roots(num), np.roots(den)
    assert (np.max(np.abs(poles)) < 1) == stable
    assert (zeros.size == 0 or np.max(np.abs(zeros)) < 1) == mt.minimum_phase
    assert (zeros.size == poles.size) == mt.biproper
    W1 = _tustin(sp_weight(0.0, -20.0, _WB / 3, 1), _WB / 3)
    W2 = _tustin(sp_weight(-20.0, 0.0, 3 * _WB, 1), 3 * _WB)
    G = generalized_plant(P, W1, W2)
    routes = ["lmi", "riccati"] if HAVE_SLYCOT else ["lmi"]
    results = {}
    for method in routes:
        r = hinfsyn(G, method=method)
        assert r.stable and r.verified_gamma <= r.gamma * (1 + H.CERT_RTOL) and r.K.dt == DT_RANDOM
        th = theorem1_check(P, r.K)  # Theorem 1: Q stabilizes the fictitious plant, in the unit circle
        assert th.stable and th.dt == DT_RANDOM and th.spectral_radius < 1
        poles_cl = q_loop_poles(P, r.K)  # the loop of eq. (11) closed by hand
        assert np.max(np.abs(poles_cl)) < 1
        assert_allclose(th.spectral_radius, np.max(np.abs(poles_cl)), rtol=1e-8)
        results[method] = r
    if len(results) == 2:
        # the LMI's minimized bound is the optimum the Riccati route's verified bisection approaches
        g_ric, g_opt = results["riccati"].verified_gamma, results["lmi"].detail.gamma_opt
        assert g_ric * (1 - 1e-3) <= g_opt <= g_ric * (1 + 1e-4)

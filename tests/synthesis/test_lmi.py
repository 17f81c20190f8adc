"""Tests of dostudy.synthesis.lmi: verified LMI H-infinity synthesis."""

import dataclasses
import math

import control
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, NotStabilizableError, SynthesisError, VerificationError
from dostudy.lti.hinfnorm import hinf_norm
from dostudy.models import table2_weights
from dostudy.synthesis.examples import random_mixed_sensitivity
from dostudy.synthesis.lmi import (
    OPTION_NAMES,
    REGULAR_SUBOPTIMALITY,
    SINGULAR_SUBOPTIMALITY,
    LmiOptions,
    hinfsyn_lmi,
    make_options,
)
from dostudy.synthesis.lmi.ladder import design_schedule
from dostudy.synthesis.lmi.stages import design_solve, minimize_gamma, partition, reconstruct, scale, verify
from dostudy.synthesis.loop_shift import shift_controller, unshift_controller
from dostudy.synthesis.plant import GeneralizedPlant, generalized_plant
from tests.scopes import MODULE

# the closed loop u = K y of the original plant (the lmi module's closed_loop is now GeneralizedPlant.lft)
closed_loop = GeneralizedPlant.lft

#: two hinf_norm values of the same system (different realizations) agree to 2 x 2 rtol (rtol = 1e-6)
HINF_RTOL = 5e-6


@pytest.fixture(scope=MODULE)
def hdd_result(hdd_plant):
    return hinfsyn_lmi(hdd_plant)


def _hdd_plant_with_w1_cutoff(wb_hz: float) -> GeneralizedPlant:
    """Eq. (12) for the HDD plant with the Table 2 weights, W1's cutoff moved to ``wb_hz``."""
    from dostudy.models import hdd_models, load_weight_specs, sp_weight
    from dostudy.synthesis.fictitious import fictitious_plant

    m = hdd_models()
    s1, s2 = load_weight_specs()
    W1 = sp_weight(s1.M_db, s1.A_db, wb_hz, s1.n)
    W2 = sp_weight(s2.M_db, s2.A_db, s2.wb_hz, s2.n)
    return generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2)


def test_hdd_verified_and_consistent(hdd_plant, hdd_result):
    r = hdd_result
    # the reported gamma is the norm of lft(P, K) of the ORIGINAL plant, recomputed independently
    cl = hdd_plant.sys.lft(r.K, 1, 1)
    assert_allclose(hinf_norm(cl), r.gamma, rtol=HINF_RTOL, atol=0.0)
    assert r.gamma <= r.gamma_solver * (1 + 1e-6)
    assert r.gamma_opt <= r.gamma_solver
    assert r.closed_loop_spectral_abscissa < 0
    assert np.all(np.linalg.eigvals(np.asarray(cl.A)).real < 0)
    assert r.K.nstates == 6  # O(Q) = O(W1) + O(W2) + O(P_r)
    assert r.status in ("optimal", "optimal_inaccurate")
    assert math.isfinite(r.fastest_controller_pole) and r.fastest_controller_pole > 0
    assert r.conditioning["w0"] > 0


def test_hdd_gamma_pinned(hdd_result):
    # source: the optimum of the singular HDD problem, 3.0858, from the verified Riccati sweep
    # (eps -> 0, every controller verified on the original plant;
    # data/benchmarks/synthesis.md: 3.08510 at eps = 1e-6, 3.0858 at 1e-5).  Needs neither
    # slycot nor dkpy: a sign error in eq. (12) (gamma 89.4) or a 1 % weight change fails here.
    assert 3.0858 * (1 - 2e-3) <= hdd_result.gamma_opt <= 3.0858 * (1 + 2e-3)
    assert_allclose(hdd_result.gamma_opt, 3.08591, rtol=1e-4)  # 3.08591 default, 3.08599 Sandybridge
    # the verified controller: within 1 % on every kernel (a sign error gives 89.4)
    assert 3.0858 * (1 - 2e-3) <= hdd_result.gamma <= 3.0858 * (1 + 1e-2)


@pytest.mark.lmi_accuracy
def test_hdd_verified_gamma_within_0p2_percent(hdd_result):
    # the accuracy target of the LMI ladder near the singular optimum: met on the
    # default kernel (3.09193, +0.20 %), missed under Sandybridge (3.09215, +0.21 %: the design solve
    # at 0.1 % above gamma_opt ends in solver_error and the ladder takes the next level)
    assert 3.0858 * (1 - 2e-3) <= hdd_result.gamma <= 3.0858 * (1 + 2e-3)


@pytest.mark.riccati
@pytest.mark.parametrize("wb_hz", [1000.0, 1010.0])
def test_hdd_close_to_verified_riccati_reference(wb_hz):
    # The raw SLICOT search (control.hinfsyn, sb10ad job 3) on the unscaled realization is not a
    # reference: with W1's cutoff at 1010 Hz it reports gamma = 1.004 with a singular X-Riccati
    # solution (rcond 0) and returns a controller of verified norm 7.55.  The reference is the
    # verified sweep (every eps and realization scaling verified on the original plant).
    riccati = pytest.importorskip("dostudy.synthesis.riccati")
    pytest.importorskip("slycot")
    G = _hdd_plant_with_w1_cutoff(wb_hz)
    ref = riccati.riccati_reference(G, eps_values=(1e-3, 1e-4, 1e-5), timeout=30)
    lmi = hinfsyn_lmi(G)
    assert ref.gamma < 3.2  # the verified sweep is not fooled (the raw search gives 7.55)
    assert ref.monotone
    # the LMI bound minimization agrees with the verified reference on both plants
    assert abs(lmi.gamma_opt / ref.gamma - 1) <= 2e-3
    # the design sits on its ladder above gamma_opt, verified
    assert lmi.gamma <= lmi.gamma_solver * (1 + 1e-6)
    assert lmi.gamma_solver <= lmi.gamma_opt * (1 + 0.1)


@pytest.mark.riccati
@pytest.mark.lmi_accuracy
@pytest.mark.xfail(strict=False, reason=(
    "known miss on the default kernel (synthesis issue): at W1 cutoff 1010 Hz Clarabel fails the design "
    "solves at 0.1 % and 0.2 % above gamma_opt (solver_error), the ladder lands 0.36 % above the verified "
    "Riccati reference; under Sandybridge the solves succeed and it passes"))
def test_lmi_design_within_0p2_percent_on_perturbed_weights():
    riccati = pytest.importorskip("dostudy.synthesis.riccati")
    G = _hdd_plant_with_w1_cutoff(1010.0)
    ref = riccati.riccati_reference(G, eps_values=(1e-3, 1e-4, 1e-5), timeout=30)
    assert hinfsyn_lmi(G).gamma <= ref.gamma * (1 + 2e-3)


def test_loop_shift_round_trip():
    K = control.ss([[-2.0, 1.0], [0.0, -3.0]], [[1.0], [1.0]], [[1.0, 0.5]], [[0.3]])
    D22 = np.array([[0.7]])
    Ks = shift_controller(K, D22)
    back = unshift_controller(Ks, D22)
    w = np.geomspace(1e-2, 1e3, 30)
    for wk in w:
        k = complex(K(1j * wk))
        assert_allclose(complex(Ks(1j * wk)), k / (1 - 0.7 * k), rtol=1e-10, atol=1e-12)
        assert_allclose(complex(back(1j * wk)), k, rtol=1e-10, atol=1e-12)


def _random_regular_plant(seed, n=4, nw=2, nu=1, nz=2, ny=1, d22=0.0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 2.5 * np.eye(n)
    B = rng.normal(size=(n, nw + nu))
    C = rng.normal(size=(nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[:nz, nw:] = rng.normal(size=(nz, nu)) + np.vstack([np.eye(nu), np.zeros((nz - nu, nu))])
    D[nz:, :nw] = rng.normal(size=(ny, nw)) + np.hstack([np.eye(ny), np.zeros((ny, nw - ny))])
    D[nz:, nw:] = d22
    return GeneralizedPlant(control.ss(A, B, C, D), nw=nw, nu=nu, nz=nz, ny=ny)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_regular_problem_matches_riccati(seed):
    G = _random_regular_plant(seed)
    r = hinfsyn_lmi(G)
    # Riccati controller of the same (regular) problem, norm recomputed
    Kr, _, _, _ = control.hinfsyn(G.sys, 1, 1)
    g_ric = hinf_norm(closed_loop(G, Kr))
    assert r.gamma_opt <= g_ric * (1 + 1e-3)
    assert_allclose(r.gamma, g_ric, rtol=5e-3, atol=0.0)


def test_d22_nonzero_mimo():
    G = _random_regular_plant(5, n=5, nw=3, nu=2, nz=3, ny=2, d22=0.4)
    r = hinfsyn_lmi(G)
    cl = G.sys.lft(r.K, 2, 2)
    assert_allclose(hinf_norm(cl), r.gamma, rtol=HINF_RTOL, atol=0.0)
    assert r.gamma <= r.gamma_solver * (1 + 1e-6)


def test_singular_d12_and_d21():
    # D12 = 0 and D21 = 0: no rank assumption is needed
    A = np.array([[-1.0, 1.0], [0.0, -2.0]])
    B = np.array([[1.0, 0.0], [0.0, 1.0]])  # [B1 B2]
    C = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])  # [C1 (2); C2]
    D = np.zeros((3, 2))
    G = GeneralizedPlant(control.ss(A, B, C, D), nw=1, nu=1, nz=2, ny=1)
    r = hinfsyn_lmi(G)
    assert_allclose(hinf_norm(closed_loop(G, r.K)), r.gamma, rtol=HINF_RTOL, atol=0.0)
    assert r.closed_loop_spectral_abscissa < 0


def test_fixed_gamma_mode(hdd_plant, hdd_result):
    g = 1.05 * hdd_result.gamma_opt
    r = hinfsyn_lmi(hdd_plant, gamma=g)
    assert r.gamma_solver == g
    assert r.gamma <= g * (1 + 1e-6)
    with pytest.raises(SynthesisError):
        hinfsyn_lmi(hdd_plant, gamma=0.9 * hdd_result.gamma_opt)


def test_max_controller_pole_trades_gamma(hdd_plant, hdd_result):
    r = hinfsyn_lmi(hdd_plant, max_controller_pole=1e8)
    assert r.fastest_controller_pole <= 1e8
    assert r.gamma >= hdd_result.gamma * (1 - 1e-6)


def test_bad_input(hdd_plant):
    with pytest.raises(InvalidParameterError):
        hinfsyn_lmi(hdd_plant.sys)  # nmeas / ncon missing
    with pytest.raises(InvalidParameterError):
        hinfsyn_lmi(hdd_plant, suboptimality=-1.0)
    with pytest.raises(InvalidParameterError):
        hinfsyn_lmi(hdd_plant, gamma=float("nan"))
    with pytest.raises(InvalidParameterError):
        hinfsyn_lmi(hdd_plant, frequency_scaling="fast")
    # an unstable mode invisible from y
    A = np.diag([1.0, -1.0])
    sys = control.ss(A, [[1.0, 1.0], [1.0, 1.0]], [[1.0, 1.0], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(NotStabilizableError, match="detectable"):
        hinfsyn_lmi(sys, 1, 1)


def test_no_worse_than_dkpy(hdd_plant, hdd_result):
    dkpy = pytest.importorskip("dkpy")
    try:
        K, _, _, _ = dkpy.HinfSynLmi().synthesize(hdd_plant.sys, 1, 1)
    except Exception:  # noqa: BLE001 - a failing peer means we are not worse
        return
    if K is None:
        return
    g_dk = hinf_norm(closed_loop(hdd_plant, K))
    assert hdd_result.gamma <= g_dk * (1 + 1e-6)


def _modal_hdd_plant(n_modes: int, seed: int = 0):
    """A multi-resonance actuator (n_modes lightly damped modes, 2-30 kHz) in modal form."""
    rng = np.random.default_rng(seed)
    blocks, Bs, Cs = [], [], []
    for w in 2 * np.pi * np.geomspace(2e3, 3e4, n_modes):
        z = rng.uniform(0.02, 0.06)
        blocks.append(np.array([[0.0, w], [-w, -2 * z * w]]))
        Bs.append([[0.0], [w]])
        Cs.append([[2.0 * rng.uniform(0.3, 1.0) / n_modes, 0.0]])
    return control.ss(scipy.linalg.block_diag(*blocks), np.vstack(Bs), np.hstack(Cs), [[0.0]])


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="known miss of the issue's growth target (48 states < 60 s): Clarabel's per-iteration cost grows "
    "like n^6 (about 7 s per iteration at 48 states); SCS was tried and returned inaccurate gammas",
)
def test_48_state_plant():
    W1, W2 = table2_weights()
    G = generalized_plant(_modal_hdd_plant(22), W1, W2)
    assert G.n == 48
    r = hinfsyn_lmi(G)
    assert_allclose(hinf_norm(closed_loop(G, r.K)), r.gamma, rtol=HINF_RTOL, atol=0.0)
    assert r.closed_loop_spectral_abscissa < 0
    # its time (target 60 s) is measured by benchmarks/wallclock_bench.py, not asserted here


def test_require_stable_controller(hdd_plant, hdd_result):
    r = hinfsyn_lmi(hdd_plant, require_stable_controller=True)
    assert np.all(np.linalg.eigvals(np.asarray(r.K.A)).real < 0)
    assert r.info["controller_stable"]
    assert hdd_result.gamma_opt <= r.gamma <= r.gamma_solver * (1 + 1e-6)


def test_24_state_regular_plant_matches_riccati():
    # a regular mixed-sensitivity plant of the synthesis benchmark (24 states): large-problem defaults
    G = random_mixed_sensitivity(24)
    assert G.n == 24
    r = hinfsyn_lmi(G)
    assert r.info["large_problem"] and r.info["regular"]
    assert r.info["suboptimality"] == 1e-5
    assert r.closed_loop_spectral_abscissa < 0
    assert_allclose(hinf_norm(closed_loop(G, r.K)), r.gamma, rtol=HINF_RTOL, atol=0.0)
    assert r.gamma <= r.gamma_solver * (1 + 1e-6)
    Kr, _, _, _ = control.hinfsyn(G.sys, G.ny, G.nu)
    g_ric = hinf_norm(closed_loop(G, Kr))
    # the LMI bound is a lower bound of every achievable norm, the design sits 1e-5 above it
    assert r.gamma_opt <= g_ric * (1 + 1e-5)
    assert_allclose(r.gamma, g_ric, rtol=1e-4, atol=0.0)
    # its time is measured by benchmarks/wallclock_bench.py


def test_regular_and_singular_default_suboptimality(hdd_result):
    assert hdd_result.info["regular"] is False
    assert hdd_result.info["suboptimality"] == 1e-3
    G = _random_regular_plant(0)
    r = hinfsyn_lmi(G)
    assert r.info["regular"] is True and r.info["suboptimality"] == 1e-5
    assert r.gamma <= r.gamma_opt * (1 + 1e-5) * (1 + 1e-6)


# --------------------------------------------------------------------------------------
# options, immutable diagnostics, stages on their own
# --------------------------------------------------------------------------------------
def _tiny_plant() -> GeneralizedPlant:
    """x' = -x + w + u, z = [x; u], y = x + w: one state, regular (gamma_opt = 1/sqrt(2))."""
    sys_ = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    return GeneralizedPlant(sys_, nw=1, nu=1, nz=2, ny=1)


def test_options_frozen_and_validated():
    o = LmiOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.suboptimality = 1e-2
    # the messages of the former keyword interface
    for kw, msg in [({"suboptimality": -1.0}, "suboptimality must be finite and >= 0.0"),
                    ({"mode": "best"}, "mode must be one of"),
                    ({"mode": "fixed"}, "mode 'fixed' needs a finite gamma > 0"),
                    ({"gamma": float("nan")}, "mode 'fixed' needs a finite gamma > 0"),
                    ({"mode": "optimal", "gamma": 3.0}, "gamma is only used with mode='fixed'"),
                    ({"solver_tol": 0.1}, r"solver_tol must be in \(0, 1e-2\)"),
                    ({"rebalance_iterations": -1}, "rebalance_iterations must be >= 0"),
                    ({"direct_solve_method": "mkl"}, "direct_solve_method must be 'auto', 'faer' or 'qdldl'"),
                    ({"solver_threads": 0}, "solver_threads must be >= 1"),
                    ({"large_problem_states": 2.5}, "large_problem_states must be an integer >= 0"),
                    ({"frequency_scaling": "fast"}, "frequency_scaling must be 'auto', a float or None"),
                    ({"frequency_scaling": -1.0}, "frequency_scaling must be > 0"),
                    ({"max_controller_pole": float("nan")}, "max_controller_pole must be > 0")]:
        with pytest.raises(InvalidParameterError, match=msg):
            LmiOptions(**kw)
    # dataclasses.replace re-validates
    with pytest.raises(InvalidParameterError, match="suboptimality"):
        dataclasses.replace(o, suboptimality=-1.0)
    # unknown override: named, and the valid names listed (one definition of every option)
    valid = r"'sub_optimality'.*valid options: mode, gamma, suboptimality"
    with pytest.raises(InvalidParameterError, match=valid):
        hinfsyn_lmi(_tiny_plant(), sub_optimality=1e-3)
    with pytest.raises(InvalidParameterError, match="options must be an LmiOptions"):
        hinfsyn_lmi(_tiny_plant(), options={"suboptimality": 1e-3})
    assert set(OPTION_NAMES) == {f.name for f in dataclasses.fields(LmiOptions)}
    assert make_options(LmiOptions(suboptimality=1e-3), gamma=2.0).effective_mode == "fixed"


def test_options_resolve_size_and_regularity_defaults(hdd_plant):
    r = LmiOptions().resolve(hdd_plant)  # 6 states, singular (D21 = 0)
    assert (r.mode, r.suboptimality, r.rebalance_iterations, r.solver_tol, r.gamma_solver_tol,
            r.direct_solve_method, r.regular, r.large_problem) == (
        "suboptimal", SINGULAR_SUBOPTIMALITY, 2, 1e-9, 1e-10, "qdldl", False, False)
    assert r.backend == "clarabel"  # "auto": the reference route up to large_problem_states
    big = LmiOptions(large_problem_states=0).resolve(_tiny_plant())  # 1 state > 0: large-problem defaults
    assert (big.suboptimality, big.rebalance_iterations, big.solver_tol, big.gamma_solver_tol,
            big.direct_solve_method, big.regular, big.large_problem) == (
        REGULAR_SUBOPTIMALITY, 0, 1e-8, 1e-8, "faer", True, True)
    assert big.backend == "structured"
    assert LmiOptions(large_problem_states=0, mode="optimal").resolve(_tiny_plant()).backend == "clarabel"
    # explicit values are kept; the Clarabel options carry every tolerance explicitly
    keep = LmiOptions(gamma=2.0, solver_tol=1e-7, direct_solve_method="faer").resolve(hdd_plant)
    assert keep.mode == "fixed" and keep.solver_tol == 1e-7 and keep.direct_solve_method == "faer"
    assert dict(keep.design_solver_options) == dict(tol_gap_abs=1e-7, tol_gap_rel=1e-7, tol_feas=1e-7,
                                                    max_iter=400, direct_solve_method="faer", max_threads=1,
                                                    time_limit=300.0)
    assert keep.gamma_solver_options["static_regularization_constant"] == 1e-12


def test_options_object_and_keywords_agree():
    G = _tiny_plant()
    a = hinfsyn_lmi(G, suboptimality=1e-3, coupling_margin=1e-2)
    b = hinfsyn_lmi(G, options=LmiOptions(suboptimality=1e-3, coupling_margin=1e-2))
    c = hinfsyn_lmi(G, options=LmiOptions(suboptimality=1e-3), coupling_margin=1e-2)  # override on top
    for r in (b, c):
        assert (r.gamma, r.gamma_solver, r.gamma_opt) == (a.gamma, a.gamma_solver, a.gamma_opt)
    assert c.diagnostics.options.coupling_margin == 1e-2


def test_result_and_diagnostics_are_immutable(hdd_result):
    r = hdd_result
    # the keys read by tests and notebooks stay readable
    for key in ("attempts", "controller_stable", "regular", "suboptimality", "large_problem", "w0",
                "gamma_minimization", "z_scaling", "controller_poles", "design_options", "gamma_options"):
        assert key in r.info
    assert r.info.get("stable_q_fallback", False) is False and len(r.info["attempts"]) >= 1
    assert r.info["attempts"][-1]["gamma_verified"] == r.gamma
    assert r.conditioning["w0"] == r.info["w0"] > 0
    with pytest.raises(TypeError):
        r.info["stable_q_fallback"] = True
    with pytest.raises(TypeError):
        r.info["attempts"][0]["status"] = "optimal"
    with pytest.raises(TypeError):
        r.conditioning["w0"] = 1.0
    with pytest.raises(TypeError):
        r.info["design_options"]["max_iter"] = 1
    with pytest.raises(TypeError):
        r.info["gamma_minimization"][0]["options"]["tol_feas"] = 1.0
    with pytest.raises(AttributeError):
        r.info["attempts"].append(None)  # a tuple
    with pytest.raises(ValueError, match="read-only"):
        r.info["controller_poles"][0] = 0.0
    for obj, name in ((r, "gamma"), (r.diagnostics, "attempts"), (r.diagnostics.attempts[0], "error"),
                      (r.conditioning, "w0"), (r.diagnostics.options, "suboptimality")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, None)
    # a flagged copy is a new result; the original is unchanged
    flagged = r.replace_diagnostics(stable_q_fallback=True)
    assert flagged.info["stable_q_fallback"] is True and r.info["stable_q_fallback"] is False
    assert flagged.K is r.K and flagged.diagnostics.attempts is r.diagnostics.attempts


def test_stages_one_by_one_on_a_tiny_plant():
    G0 = _tiny_plant()
    G = partition(G0.sys, 1, 1)  # a StateSpace is partitioned (and PBH-checked)
    assert (G.n, G.nw, G.nu, G.nz, G.ny) == (1, 1, 1, 2, 1)
    with pytest.raises(InvalidParameterError, match="nmeas and ncon"):
        partition(G0.sys)
    opts = LmiOptions().resolve(G)
    S = scale(G, opts)
    assert S.w0 == 1.0 and S.z_scaling == 1.0  # |eig(A)| = 1 rad/s
    gm = minimize_gamma(S, opts)
    assert_allclose(gm.gamma_opt, 1 / math.sqrt(2), rtol=1e-6)
    assert len(gm.steps) == opts.rebalance_iterations + 1
    (gd, mu), *rest = design_schedule(gm.gamma_opt, opts)
    assert gd == gm.gamma_opt * (1 + opts.suboptimality) and mu == opts.coupling_margin and rest
    sol = design_solve(gm.plant, gd, mu, opts)
    assert sol.solved and sol.gamma == gd and sol.outcome.status in ("optimal", "optimal_inaccurate")
    with pytest.raises(ValueError, match="read-only"):
        sol.X[0, 0] = 0.0
    rec = reconstruct(gm.plant, sol, G)
    ver = verify(G, rec.K, sol.gamma, opts)
    assert ver.passed and ver.spectral_abscissa < 0 and ver.gamma <= gd * (1 + 1e-6)
    # the stages are the driver: same numbers
    r = hinfsyn_lmi(G)
    assert (r.gamma, r.gamma_solver, r.gamma_opt) == (ver.gamma, sol.gamma, gm.gamma_opt)
    assert_allclose(np.asarray(r.K.D), np.asarray(rec.K.D), rtol=0, atol=0)
    # below the optimum the design LMI is infeasible: the stage raises (or reports, on request)
    low = design_solve(gm.plant, 0.5 * gm.gamma_opt, mu, opts, raise_on_failure=False)
    assert not low.solved
    with pytest.raises(SynthesisError):
        low.check()


def test_verify_rejects_a_perturbed_controller(hdd_plant, hdd_result):
    r, opts = hdd_result, hdd_result.diagnostics.options
    assert verify(hdd_plant, r.K, r.gamma_solver, opts).gamma == r.gamma  # the accepted controller passes
    K = r.K
    # a feedthrough scaled until the rebuilt loop is unstable, found by its eigenvalues (which
    # factor does it depends on the design point, not fixed across machines)
    for factor in (10.0, -10.0, 100.0, -100.0, 1e3, -1e3):
        bad = control.ss(K.A, K.B, K.C, factor * np.asarray(K.D))
        if np.max(np.linalg.eigvals(np.asarray(hdd_plant.sys.lft(bad).A)).real) > 0:
            break
    else:
        pytest.fail("no scaled feedthrough destabilizes the loop")
    with pytest.raises(VerificationError, match="not Hurwitz"):
        verify(hdd_plant, bad, r.gamma_solver, opts)
    rep = verify(hdd_plant, bad, r.gamma_solver, opts, raise_on_failure=False)
    assert not rep.passed and rep.spectral_abscissa > 0 and rep.gamma is None
    # the norm check and the controller-pole checks are independent of the design solve too
    with pytest.raises(VerificationError, match="exceeds the solver bound"):
        verify(hdd_plant, K, 0.9 * r.gamma, opts)
    if not r.info["controller_stable"]:
        with pytest.raises(VerificationError, match="unstable"):
            verify(hdd_plant, K, r.gamma_solver, dataclasses.replace(opts, require_stable_controller=True))
    with pytest.raises(VerificationError, match="max_controller_pole"):
        verify(hdd_plant, K, r.gamma_solver, dataclasses.replace(opts, max_controller_pole=1.0))


def test_stable_q_fallback_recorded_immutably(hdd_plant, monkeypatch):
    calls = []

    def no_stable_q(G, *, options=None, **overrides):
        calls.append(dict(overrides))
        if overrides.get("require_stable_controller"):
            raise VerificationError("no stable controller on the ladder (simulated)")
        return hinfsyn_lmi(G, options=options, **overrides)

    from dostudy.synthesis import design  # the stable-Q policy of design_q (owner of _synthesize_q)

    monkeypatch.setattr(design, "hinfsyn_lmi", no_stable_q)
    res = design._synthesize_q(hdd_plant, "prefer", {"options": LmiOptions(suboptimality=2e-3),
                                                      "max_suboptimality": 0.05})
    assert res.info["stable_q_fallback"] is True and res.diagnostics.stable_q_fallback
    assert res.diagnostics.options.suboptimality == 2e-3 and res.diagnostics.options.max_suboptimality == 0.05
    assert calls == [{"require_stable_controller": True}, {}]
    with pytest.raises(VerificationError):
        design._synthesize_q(hdd_plant, "require", {})
    # an unknown synthesis keyword of design_q is rejected before any solve
    calls.clear()
    with pytest.raises(InvalidParameterError, match="'suboptimal'"):
        design._synthesize_q(hdd_plant, "prefer", {"suboptimal": 1e-3})
    assert calls == []

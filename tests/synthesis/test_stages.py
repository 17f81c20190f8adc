"""Tests of dostudy.synthesis.lmi.stages/lmis/options: error paths of the staged LMI synthesis.

Unit tests of what the end-to-end syntheses rarely reach: the typed errors of an unsolved design
LMI and of infeasible gamma LMIs, the order of the Clarabel fallbacks, the check of resolved options.
"""

import math

import pytest

from dostudy.errors import InfeasibleError, InvalidParameterError, SolverInaccurateError
from dostudy.synthesis.lmi import hinfsyn_lmi
from dostudy.synthesis.lmi import stages as stages_module
from dostudy.synthesis.lmi.lmis import SolveOutcome, clarabel_fallbacks
from dostudy.synthesis.lmi.options import LmiOptions, ResolvedLmiOptions
from dostudy.synthesis.lmi.stages import DesignSolution


def test_an_unsolved_design_raises_the_error_of_its_status():
    for status in ("infeasible", "infeasible_inaccurate"):
        with pytest.raises(InfeasibleError, match="the design LMI is infeasible at gamma = 1.25"):
            DesignSolution(1.25, SolveOutcome(status, 0.1)).check()
    for status in ("solver_error", "optimal_inaccurate", "unbounded"):
        with pytest.raises(SolverInaccurateError, match=f"failed \\(status {status}\\)"):
            DesignSolution(1.25, SolveOutcome(status, 0.1)).check()


def test_infeasible_gamma_lmis_raise_infeasible_error(hdd_plant, monkeypatch):
    calls = []

    def infeasible(S, gamma, opts):
        calls.append(gamma)
        return SolveOutcome("infeasible", 0.01), math.nan, None, None

    monkeypatch.setattr(stages_module, "solve_projected_min_gamma", infeasible)
    with pytest.raises(InfeasibleError, match="the H-infinity LMIs are infeasible for every gamma"):
        hinfsyn_lmi(hdd_plant)
    assert len(calls) == 1  # the first infeasible solve ends the minimization


def test_clarabel_fallbacks_order():
    base = dict(tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9, static_regularization_constant=1e-12,
                direct_solve_method="qdldl")
    out = clarabel_fallbacks(base)
    assert out[0] == base
    assert [o["static_regularization_constant"] for o in out[1:2]] == [1e-8]
    # the other direct solver after the regularizations, then looser tolerances
    assert out[2] == {**base, "direct_solve_method": "faer"}
    loose = dict(tol_gap_abs=1e-7, tol_gap_rel=1e-7, tol_feas=1e-7)
    assert out[3] == {**base, "static_regularization_constant": 1e-8, **loose}
    assert len(out) == 4
    faer = clarabel_fallbacks({**base, "direct_solve_method": "faer"})
    assert {**base, "direct_solve_method": "qdldl"} in faer
    # without an explicit method, qdldl is assumed: faer is the fallback
    no_method = {k: v for k, v in base.items() if k != "direct_solve_method"}
    assert {**no_method, "direct_solve_method": "faer"} in clarabel_fallbacks(no_method)


def test_resolved_options_name_what_is_unresolved():
    with pytest.raises(InvalidParameterError, match="got None/'auto' for mode, suboptimality"):
        ResolvedLmiOptions()
    concrete = dict(mode="suboptimal", suboptimality=0.01, rebalance_iterations=1, solver_tol=1e-9,
                    gamma_solver_tol=1e-9)
    with pytest.raises(InvalidParameterError,
                       match=r"got None/'auto' for direct_solve_method, backend; build them"):
        ResolvedLmiOptions(**concrete)
    with pytest.raises(InvalidParameterError, match=r"got None/'auto' for backend; build them"):
        ResolvedLmiOptions(**concrete, direct_solve_method="qdldl")
    done = ResolvedLmiOptions(**concrete, direct_solve_method="qdldl", backend="clarabel")
    assert done.direct_solve_method == "qdldl" and done.backend == "clarabel"
    assert isinstance(done, LmiOptions)


def test_verify_a_static_and_a_fast_controller():
    import control

    from dostudy.errors import VerificationError
    from dostudy.synthesis.lmi.stages import verify
    from dostudy.synthesis.plant import GeneralizedPlant

    # x' = -x + w + u, z = y = x: u = -y gives x' = -2 x + w, ||z/w|| = 1/2
    G = GeneralizedPlant(control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]]),
                         nw=1, nu=1, nz=1, ny=1)
    opts = LmiOptions().resolve(G)
    ver = verify(G, control.ss([], [], [], [[-1.0]]), 0.5 * (1 + 1e-9), opts)
    assert ver.passed and ver.controller_poles.size == 0 and ver.fastest_controller_pole == 0.0
    assert ver.gamma == pytest.approx(0.5, rel=1e-6)
    assert ver.spectral_abscissa == pytest.approx(-2.0, rel=1e-12)
    # a controller pole at -1e3 rad/s: over max_controller_pole = 100
    K = control.ss([[-1e3]], [[1.0]], [[-1e3]], [[0.0]])  # -1e3/(s + 1e3): about -1 below 1e3 rad/s
    fine = verify(G, K, 10.0, LmiOptions().resolve(G))
    assert fine.passed and fine.fastest_controller_pole == pytest.approx(1e3, rel=1e-12)
    msg = "fastest controller pole 1e\\+03 rad/s exceeds max_controller_pole 100"
    with pytest.raises(VerificationError, match=msg):
        verify(G, K, 10.0, LmiOptions(max_controller_pole=100.0).resolve(G))

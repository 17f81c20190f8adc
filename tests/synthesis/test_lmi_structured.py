"""The structure-exploiting LMI backend (:mod:`dostudy.synthesis.lmi.ipm`, :mod:`.structured`).

Cross-checked against Clarabel through cvxpy (the reference route) on the same problems: a
generic SDP, the projected gamma minimization of the paper's HDD problem and of random plants,
and the whole synthesis; the Schur complement against the operator it stands for.
"""

import cvxpy as cp
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ReconstructionError
from dostudy.lti.hinfnorm import hinf_norm, spectral_abscissa
from dostudy.synthesis.examples import random_mixed_sensitivity
from dostudy.synthesis.lmi import LmiOptions, hinfsyn_lmi
from dostudy.synthesis.lmi.ipm import (
    IpmOptions,
    LmiBlock,
    LmiProblem,
    MatrixVariable,
    ScalarTerm,
    Term,
    _adjoint,
    _apply,
    _Layout,
    _schur,
    solve_lmi_problem,
)
from dostudy.synthesis.lmi.lmis import solve_projected_min_gamma
from dostudy.synthesis.lmi.stages import minimize_gamma, scale
from dostudy.synthesis.lmi.structured import gramian_balanced, structured_min_gamma


def _sym(a):
    return (a + a.T) / 2


def _random_problem(rng, n=3, k=5):
    """Two blocks, a symmetric, a rectangular and a second symmetric variable, one scalar."""
    return LmiProblem(
        (MatrixVariable("X", (n, n), True), MatrixVariable("V", (2, n)), MatrixVariable("Y", (n, n), True)),
        ("t",),
        (LmiBlock("b", _sym(rng.normal(size=(k, k))),
                  (Term("X", rng.normal(size=(n, k)), rng.normal(size=(n, k))),
                   Term("V", rng.normal(size=(2, k)), rng.normal(size=(n, k))),
                   Term("Y", rng.normal(size=(n, k)), rng.normal(size=(n, k)))),
                  (ScalarTerm("t", _sym(rng.normal(size=(k, k)))),)),
         LmiBlock("c", _sym(rng.normal(size=(4, 4))),
                  (Term("X", rng.normal(size=(n, 4)), rng.normal(size=(n, 4))),
                   Term("Y", rng.normal(size=(n, 4)), rng.normal(size=(n, 4)))))),
    )


def test_adjoint_and_schur_complement_match_the_operator():
    rng = np.random.default_rng(0)
    prob = _random_problem(rng)
    lay = _Layout(prob)
    x = rng.normal(size=lay.m)
    H = [_sym(rng.normal(size=(b.k, b.k))) for b in prob.blocks]
    # <A(x), H> = <x, A*(H)>
    lhs = sum(float(np.sum(a * h)) for a, h in zip(_apply(prob, lay, x), H, strict=True))
    assert_allclose(lhs, x @ _adjoint(prob, lay, H), rtol=1e-12)
    Ws = []
    for b in prob.blocks:
        w = rng.normal(size=(b.k, b.k))
        Ws.append(w @ w.T + np.eye(b.k))
    M = _schur(prob, lay, Ws)
    d = rng.normal(size=lay.m)
    direct = _adjoint(prob, lay, [W @ a @ W for W, a in zip(Ws, _apply(prob, lay, d), strict=True)])
    assert_allclose(M @ d, direct, rtol=1e-10, atol=1e-10 * np.abs(direct).max())
    assert_allclose(M, M.T, atol=1e-10 * np.abs(M).max())


def test_generic_sdp_matches_clarabel():
    # minimize t subject to t I - (F0 + X-terms) >= 0 and X >= I: a random but bounded problem
    rng = np.random.default_rng(3)
    n, k = 3, 4
    F0 = _sym(rng.normal(size=(k, k)))
    L, R = rng.normal(size=(n, k)), rng.normal(size=(n, k))
    prob = LmiProblem(
        (MatrixVariable("X", (n, n), True),), ("t",),
        (LmiBlock("upper", -F0, (Term("X", -L, R),), (ScalarTerm("t", np.eye(k)),)),
         LmiBlock("lower", -np.eye(n), (Term("X", np.eye(n), np.eye(n) / 2),)),
         LmiBlock("box", 10 * np.eye(n), (Term("X", -np.eye(n), np.eye(n) / 2),))),
        {"t": 1.0})
    r = solve_lmi_problem(prob)
    X, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    F = F0 + L.T @ X @ R + R.T @ X @ L
    cons = [t * np.eye(k) - _sym(F) >> 0, X >> np.eye(n), X << 10 * np.eye(n)]
    cp.Problem(cp.Minimize(t), cons).solve(solver="CLARABEL")
    assert r.status == "optimal"
    assert_allclose(r.objective, t.value, rtol=1e-6)
    # the returned point satisfies the constraints (rebuilt from x, not the solver's slacks)
    assert min(r.min_eig.values()) > -1e-7


def test_options_are_validated():
    with pytest.raises(InvalidParameterError, match="tol_gap"):
        IpmOptions(tol_gap=0.0)
    with pytest.raises(InvalidParameterError, match="max_iter"):
        IpmOptions(max_iter=0)
    with pytest.raises(InvalidParameterError, match="backend"):
        LmiOptions(backend="mosek")
    with pytest.raises(InvalidParameterError, match="optimal"):
        LmiOptions(backend="structured", mode="optimal")
    with pytest.raises(InvalidParameterError, match="L must be"):
        LmiProblem((MatrixVariable("X", (2, 2), True),), (),
                   (LmiBlock("b", np.eye(3), (Term("X", np.eye(2), np.eye(2)),)),))


def _plant(n):
    return random_mixed_sensitivity(n)


@pytest.mark.parametrize("n", [6, 12])
def test_projected_gamma_minimization_matches_clarabel(n):
    G = _plant(n)
    opts = LmiOptions().resolve(G)
    S = scale(G, opts)
    out_c, g_c, _, _ = solve_projected_min_gamma(S, 0.0, opts.gamma_solver_options)
    out_s, g_s, X, Y = structured_min_gamma(gramian_balanced(S), 0.0, opts.gamma_solver_options)
    assert out_c.solved and out_s.solved
    # both are upper bounds of the same optimum, solved to different accuracies
    assert_allclose(g_s, g_c, rtol=5e-5)
    assert np.all(np.linalg.eigvalsh(X) > 0) and np.all(np.linalg.eigvalsh(Y) > 0)


@pytest.mark.lmi_accuracy
def test_gamma_minimization_of_the_hdd_problem(hdd_plant):
    # the singular HDD problem (D21 = 0): the stage's re-balancing re-solves reach the optimum
    # (3.0858, the regularized Riccati reference) from above
    opts = LmiOptions(backend="structured").resolve(hdd_plant)
    gmin = minimize_gamma(scale(hdd_plant, opts), opts)
    assert 3.0858 * (1 - 2e-4) < gmin.gamma_opt < 3.0858 * (1 + 1e-3)


@pytest.mark.xfail(strict=True, raises=ReconstructionError,
                   reason="known limit: on the singular HDD problem X grows without bound near the optimum, "
                          "the absolute coupling margin mu does not separate X from Y^-1 and I - XY is "
                          "singular at every level of the ladder; the default backend there is Clarabel")
def test_structured_design_of_the_hdd_problem(hdd_plant):
    hinfsyn_lmi(hdd_plant, backend="structured")


@pytest.mark.parametrize("n", [6, 12])
@pytest.mark.lmi_accuracy
def test_structured_synthesis_is_verified_and_matches_clarabel(n):
    G = _plant(n)
    r_s = hinfsyn_lmi(G, backend="structured")
    r_c = hinfsyn_lmi(G, backend="clarabel")
    assert r_s.diagnostics.options.backend == "structured"
    assert (r_s.diagnostics.solver, r_c.diagnostics.solver) == ("STRUCTURED_IPM", "CLARABEL")
    # the result's gamma is our own norm of the rebuilt closed loop: check it once more here
    cl = G.lft(r_s.K)
    assert spectral_abscissa(np.asarray(cl.A)) < 0
    assert_allclose(hinf_norm(cl), r_s.gamma, rtol=1e-6)
    assert r_s.gamma <= r_s.gamma_solver * (1 + 1e-6)
    # the same optimum to the accuracy of the two solvers, the structured one never the worse
    # (random6: 0.517647 against Clarabel's 0.517660; the Riccati optimum is 0.517647)
    assert_allclose(r_s.gamma, r_c.gamma, rtol=1e-4)
    assert r_s.gamma <= r_c.gamma * (1 + 2e-5)

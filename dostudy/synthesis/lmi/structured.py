"""The LMIs of the synthesis for the structure-exploiting solver :mod:`.ipm` (``backend="structured"``).

The same two problems as :mod:`.lmis` (the Clarabel reference), built as congruence terms
``L' V R + R' V' L`` so that :func:`~.ipm.solve_lmi_problem` forms their Schur complement by
Kronecker products:

* :func:`structured_min_gamma` -- the projected LMIs of Gahinet & Apkarian (1994, Thm. 4.3) in
  ``(X, Y, gamma)``, minimizing gamma (same signature and return as
  :func:`~.lmis.solve_projected_min_gamma`);
* :func:`structured_design` -- the design at a fixed ``gamma`` (same signature and return as
  :func:`~.lmis.solve_change_of_variables`), in two solves instead of one:

  1. ``(X, Y)`` from the gamma minimization of the projected LMIs with the coupling margin
     ``[[X - mu I, I], [I, Y]] >= 0`` (well separated ``X`` and ``Y^-1``), stopped on the central
     path at a relative gap of :data:`DESIGN_GAP`; it must reach a level below ``gamma``;
  2. the controller variables ``Theta = [[Ahat, Bhat], [Chat, Dhat]]`` of the
     change-of-variables LMI of Scherer, Gahinet & Chilali (1997) with ``X, Y`` fixed: the LMI is
     ``Psi(X, Y) + P' Theta Q + Q' Theta' P <= tau I`` and ``tau`` is minimized. By the
     elimination lemma (Gahinet & Apkarian 1994, Lemma 3.1) it is feasible with ``tau < 0``
     exactly when ``X, Y`` satisfy the projected LMIs strictly, which step 1 guarantees.

  Eliminating the ``n^2 + (n_u + n_y) n + n_u n_y`` controller variables from the first solve
  halves its size: both solves have about ``n^2`` coordinates, where the joint change-of-variables
  LMI has about ``2 n^2`` (8 times the Cholesky work).

The returned values are in the coordinates of the scaled plant, exactly as those of
:mod:`.lmis`, and go through the same :func:`~.stages.reconstruct` and :func:`~.stages.verify`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType

import numpy as np
import scipy.linalg

from .ipm import IpmOptions, LmiBlock, LmiProblem, MatrixVariable, ScalarTerm, Term, solve_lmi_problem
from .lmis import ScaledPlant, SolveOutcome, balancing_transform

__all__ = [
    "gramian_balanced",
    "ipm_options",
    "projected_problem",
    "controller_problem",
    "structured_min_gamma",
    "structured_design",
]

#: Relative gap at which the two design solves stop (the conditioning objective needs no more).
DESIGN_GAP = 1e-6
_STATUS = {"optimal": "optimal", "optimal_inaccurate": "optimal_inaccurate"}


def gramian_balanced(S: ScaledPlant, cond_limit: float = 1e8) -> ScaledPlant:
    """``S`` in the coordinates balancing its gramians (``A`` Hurwitz), else ``S`` unchanged.

    The gramians of ``(A, [B1, B2], [C1; C2])`` are balanced by the transform of
    :func:`~.lmis.balancing_transform` (``T' Wo T = T^-1 Wc T^-T``); a transform with condition
    number above ``cond_limit`` is not used. A state similarity leaves the H-infinity problem
    unchanged. Measured on the random 48-state benchmark plant: the gamma minimization stalled at
    a relative gap of 0.4 without it and reached 5e-3 with it.
    """
    if S.n == 0 or not np.all(np.linalg.eigvals(S.A).real < 0):
        return S
    B = np.hstack([S.B1, S.B2])
    C = np.vstack([S.C1, S.C2])
    try:
        Wc = scipy.linalg.solve_continuous_lyapunov(S.A, -B @ B.T)
        Wo = scipy.linalg.solve_continuous_lyapunov(S.A.T, -C.T @ C)
    except (np.linalg.LinAlgError, ValueError):
        return S
    T = balancing_transform((Wo + Wo.T) / 2, (Wc + Wc.T) / 2)
    if T is None or not np.linalg.cond(T) < cond_limit:
        return S
    return S.transform(T)


def ipm_options(opts: Mapping) -> IpmOptions:
    """The :class:`~.ipm.IpmOptions` of a Clarabel option mapping (the same tolerances and limits).

    ``tol_gap_rel`` and ``tol_feas`` carry over; ``max_iter`` too; ``time_limit`` [s] when given.
    """
    # the floor: below 1e-9 the gap of these problems is roundoff (measured on the benchmark plants)
    return IpmOptions(
        tol_gap=max(float(opts.get("tol_gap_rel", 1e-8)), 1e-9),
        tol_feas=max(float(opts.get("tol_feas", 1e-8)), 1e-9),
        max_iter=int(opts.get("max_iter", 100)), time_limit=float(opts.get("time_limit", 600.0)),
    )


def _outcome(res, opts: Mapping) -> SolveOutcome:
    status = _STATUS.get(res.status, "solver_error")
    failed = () if status != "solver_error" else (f"structured ipm: {res.status}",)
    return SolveOutcome(status, res.solve_time, res.iterations, MappingProxyType(dict(opts)), failed)


def _selector(sizes, i):
    """``E_i``: the rows of block ``i`` of a vector partitioned as ``sizes``."""
    E = np.zeros((sizes[i], sum(sizes)))
    o = sum(sizes[:i])
    E[:, o:o + sizes[i]] = np.eye(sizes[i])
    return E


def projected_problem(S: ScaledPlant, strict: float, *, gamma: float | None = None,
                      coupling_margin: float = 0.0) -> LmiProblem:
    """The projected LMIs as an :class:`~.ipm.LmiProblem`.

    With ``gamma=None``: variables ``X, Y, gamma``, minimize gamma, coupling ``[[X, I], [I, Y]]
    >= 0``. With a fixed ``gamma``: variables ``X, Y, t``, minimize ``t`` subject to ``X, Y <= t
    I`` and the coupling margin ``[[X - mu I, I], [I, Y]] >= 0``.
    """
    n = S.n
    nw, nz = S.B1.shape[1], S.C1.shape[0]
    NX = scipy.linalg.null_space(np.hstack([S.C2, S.D21]))
    NY = scipy.linalg.null_space(np.hstack([S.B2.T, S.D12.T]))
    I = np.eye(n)
    fixed = gamma is not None
    blocks = []
    # X-inequality: TX' [[A'X + XA, X B1, C1'], [B1'X, -g I, D11'], [C1, D11, -g I]] TX <= -strict I
    if NX.shape[1] > 0:
        TX = scipy.linalg.block_diag(NX, np.eye(nz))
        k = TX.shape[1]
        Lf = np.hstack([I, np.zeros((n, nw + nz))]) @ TX
        Rf = np.hstack([S.A, S.B1, np.zeros((n, nz))]) @ TX
        Cf = np.block([[np.zeros((n, n + nw)), S.C1.T],
                       [np.zeros((nw, n + nw)), S.D11.T],
                       [S.C1, S.D11, np.zeros((nz, nz))]])
        Gf = TX.T @ scipy.linalg.block_diag(np.zeros((n, n)), np.eye(nw), np.eye(nz)) @ TX
        const = -TX.T @ Cf @ TX - strict * np.eye(k)
        if fixed:
            blocks.append(LmiBlock("projected_X", const + gamma * Gf, (Term("X", -Lf, Rf),)))
        else:
            blocks.append(LmiBlock("projected_X", const, (Term("X", -Lf, Rf),), (ScalarTerm("gamma", Gf),)))
    # Y-inequality: TY' [[AY + YA', Y C1', B1], [C1 Y, -g I, D11], [B1', D11', -g I]] TY <= -strict I
    if NY.shape[1] > 0:
        TY = scipy.linalg.block_diag(NY, np.eye(nw))
        k = TY.shape[1]
        Lf = np.hstack([I, np.zeros((n, nz + nw))]) @ TY
        Rf = np.hstack([S.A.T, S.C1.T, np.zeros((n, nw))]) @ TY
        Cf = np.block([[np.zeros((n, n + nz)), S.B1],
                       [np.zeros((nz, n + nz)), S.D11],
                       [S.B1.T, S.D11.T, np.zeros((nw, nw))]])
        Gf = TY.T @ scipy.linalg.block_diag(np.zeros((n, n)), np.eye(nz), np.eye(nw)) @ TY
        const = -TY.T @ Cf @ TY - strict * np.eye(k)
        if fixed:
            blocks.append(LmiBlock("projected_Y", const + gamma * Gf, (Term("Y", -Lf, Rf),)))
        else:
            blocks.append(LmiBlock("projected_Y", const, (Term("Y", -Lf, Rf),), (ScalarTerm("gamma", Gf),)))
    # coupling [[X - mu I, I], [I, Y]] >= 0
    E1, E2 = np.hstack([I, np.zeros((n, n))]), np.hstack([np.zeros((n, n)), I])
    coup = np.block([[-coupling_margin * I, I], [I, np.zeros((n, n))]])
    blocks.append(LmiBlock("coupling", coup, (Term("X", E1, E1 / 2), Term("Y", E2, E2 / 2))))
    mats = (MatrixVariable("X", (n, n), symmetric=True), MatrixVariable("Y", (n, n), symmetric=True))
    if not fixed:
        return LmiProblem(mats, ("gamma",), tuple(blocks), {"gamma": 1.0})
    # t I - X >= 0, t I - Y >= 0
    blocks.append(LmiBlock("bound_X", np.zeros((n, n)), (Term("X", -I, I / 2),), (ScalarTerm("t", I),)))
    blocks.append(LmiBlock("bound_Y", np.zeros((n, n)), (Term("Y", -I, I / 2),), (ScalarTerm("t", I),)))
    return LmiProblem(mats, ("t",), tuple(blocks), {"t": 1.0})


def controller_problem(S: ScaledPlant, X: np.ndarray, Y: np.ndarray, gamma: float) -> LmiProblem:
    """The change-of-variables LMI of Scherer et al. (1997) in ``Theta`` with ``X, Y`` fixed.

    ``tau I - (Psi + P' Theta Q + Q' Theta' P) >= 0``, minimize ``tau``; block order of the LMI
    ``(x_Y, x_X, w, z)`` as in :func:`~.lmis.solve_change_of_variables`, with
    ``Theta = [[Ahat, Bhat], [Chat, Dhat]]``, ``P = [E2; B2' E1 + D12' E4]`` and
    ``Q = [E1; C2 E2 + D21 E3]``.
    """
    n = S.n
    nw, nu = S.B1.shape[1], S.B2.shape[1]
    nz, ny = S.C1.shape[0], S.C2.shape[0]
    A, B1, B2, C1, C2, D11, D12, D21 = S.A, S.B1, S.B2, S.C1, S.C2, S.D11, S.D12, S.D21
    sizes = (n, n, nw, nz)
    E1, E2, E3, E4 = (_selector(sizes, i) for i in range(4))
    P = np.vstack([E2, B2.T @ E1 + D12.T @ E4])
    Q = np.vstack([E1, C2 @ E2 + D21 @ E3])
    Psi = np.block([
        [A @ Y + Y @ A.T, A, B1, (C1 @ Y).T],
        [A.T, X @ A + A.T @ X, X @ B1, C1.T],
        [B1.T, (X @ B1).T, -gamma * np.eye(nw), D11.T],
        [C1 @ Y, C1, D11, -gamma * np.eye(nz)],
    ])
    Psi = (Psi + Psi.T) / 2
    k = Psi.shape[0]
    block = LmiBlock("design", -Psi, (Term("Theta", -P, Q),), (ScalarTerm("tau", np.eye(k)),))
    return LmiProblem((MatrixVariable("Theta", (n + nu, n + ny)),), ("tau",), (block,), {"tau": 1.0})


#: Acceptance of a gamma minimization that stopped short of its tolerances (stalled on roundoff):
#: the relative primal residual, duality gap and dual residual of the best iterate must be below
#: these. The level it gives only starts the design ladder; the controller is verified on its own.
MIN_GAMMA_ACCEPT = {"primal_residual": 1e-6, "gap": 1e-4, "dual_residual": 1e-3}
#: The last gamma minimizations, by plant fingerprint and coupling margin: the design solves of the
#: ladder start from the same (X, Y) as the minimization with the same margin (a few entries).
_MIN_CACHE: dict = {}
_MIN_CACHE_SIZE = 4


def _fingerprint(S: ScaledPlant, strict: float, mu: float) -> tuple:
    arrays = (S.A, S.B1, S.B2, S.C1, S.C2, S.D11, S.D12, S.D21)
    return (tuple(np.ascontiguousarray(a).tobytes() for a in arrays), S.z_scaling, float(strict), float(mu))


def structured_min_gamma(S: ScaledPlant, strict: float, opts: Mapping, *, coupling_margin: float = 0.0):
    """:func:`~.lmis.solve_projected_min_gamma` by :func:`~.ipm.solve_lmi_problem`.

    With ``coupling_margin = mu > 0`` the coupling is ``[[X - mu I, I], [I, Y]] >= 0``: the least
    level with well separated ``X`` and ``Y^-1``, whose ``(X, Y)`` the design solves reuse. A
    solve that stalled (roundoff) is accepted by :data:`MIN_GAMMA_ACCEPT` as ``"optimal_inaccurate"``.

    Returns
    -------
    outcome : SolveOutcome
    gamma : float
        ``nan`` unless solved.
    X, Y : numpy.ndarray or None
    """
    key = _fingerprint(S, strict, coupling_margin)
    if key in _MIN_CACHE:
        return _MIN_CACHE[key]
    res = solve_lmi_problem(projected_problem(S, strict, coupling_margin=coupling_margin), ipm_options(opts))
    out = _outcome(res, opts)
    acc = MIN_GAMMA_ACCEPT
    if (not out.solved and res.primal_residual < acc["primal_residual"] and res.gap < acc["gap"]
            and res.dual_residual < acc["dual_residual"]):
        out = SolveOutcome("optimal_inaccurate", res.solve_time, res.iterations, out.options,
                           (f"structured ipm {res.status} at relative gap {res.gap:.2g}, primal residual "
                            f"{res.primal_residual:.2g}, dual residual {res.dual_residual:.2g}",))
    ans = (out, math.nan, None, None) if not out.solved else (
        out, float(res.values["gamma"]), res.values["X"], res.values["Y"])
    while len(_MIN_CACHE) >= _MIN_CACHE_SIZE:
        _MIN_CACHE.pop(next(iter(_MIN_CACHE)))
    _MIN_CACHE[key] = ans
    return ans


def structured_design(S: ScaledPlant, gamma, mu: float, strict: float, opts: Mapping):
    """:func:`~.lmis.solve_change_of_variables` at a fixed ``gamma``, in the two solves above.

    Returns
    -------
    outcome : SolveOutcome
        Status of the failed solve, or of the controller solve (iterations and times of both).
    values : dict or None
        ``X, Y, Ah, Bh, Ch, Dh, gamma`` as :func:`~.lmis.solve_change_of_variables` returns them,
        and ``tau`` (the LMI margin, negative); ``None`` unless both solves succeeded with
        ``tau < 0``.
    """
    io = ipm_options(opts)
    # step 1: (X, Y) from the gamma minimization with the coupling margin mu (well separated X and
    # Y^-1, hence an invertible I - XY); the structured solver converges on it as on the plain
    # minimization, where the fixed-gamma conditioning objective (min t) took 40+ poorly
    # centred iterations and ended outside the cone by roundoff. An interior point of the central
    # path satisfies the projected LMIs strictly at every level above its gamma, so the
    # controller LMI has a margin tau < 0. The same minimization serves every level of the ladder
    # (cached), and the driver's own minimization when it used the same margin.
    o1, g_mu, X, Y = structured_min_gamma(S, strict, opts, coupling_margin=mu)
    if not o1.solved:
        return o1, None
    if not g_mu < float(gamma):
        return SolveOutcome("infeasible_inaccurate", 0.0, 0, o1.options,
                            (f"with the coupling margin mu = {mu:g} the least level is {g_mu:.6g} >= "
                             f"gamma = {float(gamma):.6g}",)), None
    io2 = replace(io, tol_gap=max(io.tol_gap, DESIGN_GAP))
    r2 = solve_lmi_problem(controller_problem(S, X, Y, float(gamma)), io2)
    o2 = _outcome(r2, opts)
    total = SolveOutcome(o2.status, r2.solve_time, r2.iterations, o2.options,
                         o1.failed_tries + o2.failed_tries)
    tau = float(r2.values["tau"])
    if not o2.solved or not tau < 0:
        if o2.solved:  # solved, but no strictly feasible controller: the level is too tight
            total = SolveOutcome("infeasible_inaccurate", total.solve_time, total.iterations, total.options,
                                 total.failed_tries + (f"controller LMI margin tau = {tau:.3g} >= 0",))
        return total, None
    n = S.n
    Th = r2.values["Theta"]
    vals = dict(X=X, Y=Y, Ah=Th[:n, :n], Bh=Th[:n, n:], Ch=Th[n:, :n], Dh=Th[n:, n:], gamma=float(gamma),
                tau=tau)
    return total, vals

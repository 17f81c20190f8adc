"""The conic problems of the LMI synthesis (cvxpy + Clarabel) and the data they are built from.

* :class:`ScaledPlant` -- the loop-shifted (``D22 = 0``), frequency-scaled, balanced plant;
* :func:`solve_projected_min_gamma` -- gamma minimization by the projected LMIs of P. Gahinet and
  P. Apkarian, "A linear matrix inequality approach to H-infinity control", Int. J. Robust
  Nonlinear Control 4 (1994) 421-448 (Thm. 4.3), in ``(X, Y, gamma)``;
* :func:`solve_change_of_variables` -- the change-of-variables LMI of C. Scherer, P. Gahinet and
  M. Chilali, "Multiobjective output-feedback control via LMI optimization", IEEE TAC 42 (1997)
  896-911, in ``(X, Y, Ahat, Bhat, Chat, Dhat)``;
* :func:`solve_clarabel` -- one Clarabel solve with the fallback options of :func:`clarabel_fallbacks`.

Every variable is named, every block matrix is a ``cp.bmat`` and every Clarabel tolerance is
explicit in the options passed in (:class:`~.options.ResolvedLmiOptions`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

import cvxpy as cp
import numpy as np
import scipy.linalg

__all__ = [
    "ScaledPlant",
    "SolveOutcome",
    "sym",
    "balancing_transform",
    "clarabel_fallbacks",
    "solve_clarabel",
    "solve_projected_min_gamma",
    "solve_change_of_variables",
]

#: cvxpy statuses with a usable answer (a solution, or a certificate of infeasibility).
_DECIDED = ("optimal", "optimal_inaccurate", "infeasible", "infeasible_inaccurate")
_SOLVED = ("optimal", "optimal_inaccurate")


def sym(M):
    """Symmetric part ``(M + M') / 2`` (of an array or a cvxpy expression)."""
    return (M + M.T) / 2


@dataclass(frozen=True)
class ScaledPlant:
    """Loop-shifted (``D22 = 0``), frequency-scaled, balanced plant data.

    Time is in units of ``1 / w0`` [s * rad/s] (``A`` and ``B`` are divided by ``w0``); the
    performance outputs are divided by ``z_scaling``, so every closed-loop norm of this plant is
    the norm of the original one divided by ``z_scaling``.

    Attributes
    ----------
    A, B1, B2, C1, C2, D11, D12, D21 : numpy.ndarray
        The partitioned realization.
    w0 : float
        Frequency scaling [rad/s].
    z_scaling : float
        Divisor ``k`` of the performance outputs ``z -> z / k``.
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    w0: float = 1.0
    z_scaling: float = 1.0

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def transform(self, T: np.ndarray) -> ScaledPlant:
        """The plant in the state coordinates ``x = T x_new`` (same input-output map)."""
        Ti = np.linalg.inv(T)
        return replace(self, A=Ti @ self.A @ T, B1=Ti @ self.B1, B2=Ti @ self.B2, C1=self.C1 @ T,
                       C2=self.C2 @ T)

    def scale_z(self, k: float) -> ScaledPlant:
        """Performance outputs divided by ``k``: every closed-loop norm is divided by ``k``."""
        return replace(self, C1=self.C1 / k, D11=self.D11 / k, D12=self.D12 / k,
                       z_scaling=self.z_scaling * k)


def balancing_transform(X: np.ndarray, Y: np.ndarray) -> np.ndarray | None:
    """``T`` with ``T' X T = T^-1 Y T^-T = diag(sigma)`` (None if X, Y are not positive definite)."""
    try:
        L = np.linalg.cholesky(sym(Y))
        ew, U = np.linalg.eigh(sym(L.T @ X @ L))
    except np.linalg.LinAlgError:
        return None
    if not np.all(ew > 0) or not np.all(np.isfinite(ew)):
        return None
    T = L @ U @ np.diag(ew ** -0.25)
    if not np.all(np.isfinite(T)) or np.linalg.cond(T) > 1e14:
        return None
    return T


# --------------------------------------------------------------------------------------
# Clarabel
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SolveOutcome:
    """How one conic problem was solved.

    Attributes
    ----------
    status : str
        cvxpy status of the accepted try, or ``"solver_error"`` when every try failed.
    solve_time : float
        Solver time of all tries [s].
    iterations : int, optional
        Interior-point iterations of the accepted try.
    options : Mapping, optional
        Clarabel options of the accepted try (read-only).
    failed_tries : tuple of str
        What went wrong in the tries before (solver exception text or status).
    """

    status: str
    solve_time: float
    iterations: int | None = None
    options: Mapping | None = None
    failed_tries: tuple[str, ...] = ()

    @property
    def solved(self) -> bool:
        """The accepted try returned a (possibly inaccurate) optimum."""
        return self.status in _SOLVED


def clarabel_fallbacks(opts: Mapping) -> list[dict]:
    """Solver options to try in turn: the requested ones, then other KKT regularizations
    (Clarabel's default 1e-8 and 1e-12) and the other direct solver, then looser tolerances."""
    opts = dict(opts)
    out = [opts]
    for reg in (1e-8, 1e-12):
        o = {**opts, "static_regularization_constant": reg}
        if o not in out:
            out.append(o)
    other = "faer" if opts.get("direct_solve_method", "qdldl") == "qdldl" else "qdldl"
    out.append({**opts, "direct_solve_method": other})
    loose = {**opts, "static_regularization_constant": 1e-8}
    for k in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        loose[k] = max(opts[k], 1e-7)
    if loose not in out:
        out.append(loose)
    return out


def solve_clarabel(prob: cp.Problem, opts: Mapping, *, fallbacks: bool = True) -> SolveOutcome:
    """Solve with Clarabel, retrying with the fallback options on a solver failure.

    A try counts when it decides the problem (optimal or infeasible, possibly inaccurate); a
    solver exception or another status moves on to the next fallback. ``fallbacks=False``: the
    requested options only (one try).
    """
    total = 0.0
    tried = []
    for o in (clarabel_fallbacks(opts) if fallbacks else [dict(opts)]):
        with warnings.catch_warnings():
            # cvxpy warns on every inaccurate solve; the status is recorded instead
            warnings.simplefilter("ignore")
            try:
                prob.solve(solver="CLARABEL", **o)
            except cp.error.SolverError as exc:
                tried.append(str(exc)[:80])
                continue
        st = prob.solver_stats
        total += float(st.solve_time or 0.0)
        if prob.status in _DECIDED:
            return SolveOutcome(prob.status, total, st.num_iters, MappingProxyType(o), tuple(tried))
        tried.append(prob.status)
    return SolveOutcome("solver_error", total, failed_tries=tuple(tried))


# --------------------------------------------------------------------------------------
# the LMIs
# --------------------------------------------------------------------------------------
def solve_projected_min_gamma(S: ScaledPlant, strict: float, opts: Mapping):
    """Minimize gamma subject to the projected LMIs (Gahinet & Apkarian 1994, Thm. 4.3).

    With the null spaces ``NX`` of ``[C2, D21]`` and ``NY`` of ``[B2', D12']`` (no rank
    assumption), ``X, Y`` must satisfy the two projected Riccati inequalities and the coupling
    ``[[X, I], [I, Y]] >= 0``.

    Parameters
    ----------
    S : ScaledPlant
        Plant data.
    strict : float
        Margin of the projected LMIs (``<= -strict I``), scaled units.
    opts : Mapping
        Clarabel options.

    Returns
    -------
    outcome : SolveOutcome
    gamma : float
        Minimized bound of ``S`` (``nan`` unless solved).
    X, Y : numpy.ndarray or None
        The Lyapunov matrices (``None`` unless solved).
    """
    n = S.A.shape[0]
    nw, nz = S.B1.shape[1], S.C1.shape[0]
    NX = scipy.linalg.null_space(np.hstack([S.C2, S.D21]))
    NY = scipy.linalg.null_space(np.hstack([S.B2.T, S.D12.T]))
    X = cp.Variable((n, n), symmetric=True, name="X")
    Y = cp.Variable((n, n), symmetric=True, name="Y")
    g = cp.Variable(name="gamma")
    I = np.eye(n)
    cons = []
    if NX.shape[1] > 0:
        LX = cp.bmat([
            [S.A.T @ X + X @ S.A, X @ S.B1, S.C1.T],
            [S.B1.T @ X, -g * np.eye(nw), S.D11.T],
            [S.C1, S.D11, -g * np.eye(nz)],
        ])
        TX = scipy.linalg.block_diag(NX, np.eye(nz))
        EX = TX.T @ LX @ TX
        cons.append(sym(EX) << -strict * np.eye(EX.shape[0]))
    if NY.shape[1] > 0:
        LY = cp.bmat([
            [S.A @ Y + Y @ S.A.T, Y @ S.C1.T, S.B1],
            [S.C1 @ Y, -g * np.eye(nz), S.D11],
            [S.B1.T, S.D11.T, -g * np.eye(nw)],
        ])
        TY = scipy.linalg.block_diag(NY, np.eye(nw))
        EY = TY.T @ LY @ TY
        cons.append(sym(EY) << -strict * np.eye(EY.shape[0]))
    XY = cp.bmat([[X, I], [I, Y]])
    cons.append(sym(XY) >> 0)
    cons.append(g >= 0)
    prob = cp.Problem(cp.Minimize(g), cons)
    outcome = solve_clarabel(prob, opts)
    if outcome.solved and g.value is not None:
        return outcome, float(g.value), X.value, Y.value
    return outcome, math.nan, None, None


def solve_change_of_variables(S: ScaledPlant, gamma, mu: float, strict: float, opts: Mapping,
                              minimize_gamma: bool = False, *, objective: str = "conditioning",
                              bound: float = 1e6):
    """The change-of-variables LMI (Scherer, Gahinet & Chilali 1997) at fixed gamma, or minimizing it.

    At fixed ``gamma`` the objective ``"conditioning"`` minimizes ``t`` with ``X, Y <= t I`` and the
    coupling margin ``[[X - mu I, I], [I, Y]] >= 0``: bounded, well-separated ``X`` and ``Y^-1`` keep
    ``I - X Y`` invertible and the controller poles finite. Its optimum lies on the boundary of the
    main LMI (``L <= -strict I`` active); when ``X`` and ``Y`` must be large there (a problem whose
    optimum is set by the coupling, with lightly damped modes, as the NSS HDD plant), the slack of
    ``L`` spans ``strict .. t`` and the interior-point solve stalls. The objective ``"margin"``
    instead maximizes one margin ``e`` of both LMIs, ``L <= -e I`` and
    ``[[X - (mu + e) I, I], [I, Y]] >= 0``, with ``X, Y <= bound I``: always feasible (``e`` may be
    negative), bounded, and its solution central; the level is certified only if ``e >= strict``.
    With ``minimize_gamma`` the objective is gamma itself (with the coupling ``>= strict I``).

    Parameters
    ----------
    S : ScaledPlant
        Plant data.
    gamma : float or None
        Design level of ``S`` (ignored with ``minimize_gamma``).
    mu : float
        Coupling margin (scaled units; fixed-gamma objective only).
    strict : float
        Margin of the strict LMIs, scaled units.
    opts : Mapping
        Clarabel options.
    minimize_gamma : bool
        Minimize gamma instead of the fixed-gamma objective.
    objective : {"conditioning", "margin"}
        The fixed-gamma objective (see above).
    bound : float
        ``X, Y <= bound I`` of the objective ``"margin"`` (scaled units).

    Returns
    -------
    outcome : SolveOutcome
    values : dict or None
        ``X, Y, Ah, Bh, Ch, Dh`` (the LMI variables), ``gamma`` (level of ``S``) and ``margin``
        (the maximized ``e`` of the objective ``"margin"``, else ``strict``); ``None`` unless solved.
    """
    if objective not in ("conditioning", "margin"):
        raise ValueError(f"objective must be 'conditioning' or 'margin', got {objective!r}")
    n = S.A.shape[0]
    nw, nu = S.B1.shape[1], S.B2.shape[1]
    nz, ny = S.C1.shape[0], S.C2.shape[0]
    X = cp.Variable((n, n), symmetric=True, name="X")
    Y = cp.Variable((n, n), symmetric=True, name="Y")
    Ah = cp.Variable((n, n), name="Ahat")
    Bh = cp.Variable((n, ny), name="Bhat")
    Ch = cp.Variable((nu, n), name="Chat")
    Dh = cp.Variable((nu, ny), name="Dhat")
    g = cp.Variable(name="gamma") if minimize_gamma else float(gamma)
    A, B1, B2, C1, C2, D11, D12, D21 = S.A, S.B1, S.B2, S.C1, S.C2, S.D11, S.D12, S.D21
    M11 = A @ Y + Y @ A.T + B2 @ Ch + (B2 @ Ch).T
    M21 = Ah + (A + B2 @ Dh @ C2).T
    M22 = X @ A + A.T @ X + Bh @ C2 + (Bh @ C2).T
    M31 = (B1 + B2 @ Dh @ D21).T
    M32 = (X @ B1 + Bh @ D21).T
    M41 = C1 @ Y + D12 @ Ch
    M42 = C1 + D12 @ Dh @ C2
    M43 = D11 + D12 @ Dh @ D21
    L = cp.bmat([
        [M11, M21.T, M31.T, M41.T],
        [M21, M22, M32.T, M42.T],
        [M31, M32, -g * np.eye(nw), M43.T],
        [M41, M42, M43, -g * np.eye(nz)],
    ])
    I = np.eye(n)
    e = None
    if objective == "margin" and not minimize_gamma:
        e = cp.Variable(name="margin")
        cons = [sym(L) << -e * np.eye(L.shape[0]),
                sym(cp.bmat([[X - mu * I - e * I, I], [I, Y]])) >> 0,
                X << bound * I, Y << bound * I, e <= 1.0]
        obj = cp.Maximize(e)
    elif minimize_gamma:
        cons = [sym(L) << -strict * np.eye(L.shape[0]),
                sym(cp.bmat([[X, I], [I, Y]])) >> strict * np.eye(2 * n)]
        obj = cp.Minimize(g)
    else:
        cons = [sym(L) << -strict * np.eye(L.shape[0])]
        t = cp.Variable(name="t")
        cons += [sym(cp.bmat([[X - mu * I, I], [I, Y]])) >> 0, X << t * I, Y << t * I]
        obj = cp.Minimize(t)
    prob = cp.Problem(obj, cons)
    outcome = solve_clarabel(prob, opts)
    if not outcome.solved or X.value is None:
        return outcome, None
    vals = dict(X=X.value, Y=Y.value, Ah=Ah.value, Bh=Bh.value, Ch=Ch.value, Dh=Dh.value,
                gamma=float(g.value) if minimize_gamma else float(gamma),
                margin=float(e.value) if e is not None else float(strict))
    return outcome, vals

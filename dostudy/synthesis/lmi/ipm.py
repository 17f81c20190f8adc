"""A structure-exploiting primal-dual interior-point method for the LMIs of H-infinity synthesis.

Why a solver of our own: a generic conic solver (Clarabel through cvxpy) sees an LMI in the
``n x n`` unknowns ``X`` as a dense map from ``n (n + 1) / 2`` variables to a PSD cone and forms
Hessian blocks of dimension ``k (k + 1) / 2`` for every ``k x k`` cone: one iteration costs about
``n^6``, minutes per solve at 48 states on this project's machine. The LMIs of synthesis have a
structure it does not use: every unknown matrix ``V`` enters a block only through *congruence
terms* ``L' V R + R' V' L`` with small dense ``L``, ``R``. For those the Schur complement of the
Newton system is a sum of Kronecker products (Vandenberghe, Balakrishnan, Wallin, Hansson and
Roh, "Interior-point algorithms for semidefinite programming problems derived from the KYP
lemma", in *Positive Polynomials in Control*, Springer 2005, make the same observation for KYP
LMIs): the block of the pair ``(V, U)`` in a cone with NT scaling ``W`` is::

    U  ->  2 L_V W^-1 (L_U' U R_U + R_U' U' L_U) W^-1 R_V'

that is ``kron(B1', A1) + kron(B2', A2) P`` with ``A1 = L_V W^-1 L_U'``, ``B1 = R_U W^-1 R_V'``,
``A2 = L_V W^-1 R_U'``, ``B2 = L_U W^-1 R_V'`` (``P`` the commutation of ``vec``), built in
``O(n^4)``; the dense Cholesky of the ``m x m`` Schur complement (``m ~ n^2``) then dominates at
``m^3 / 3 ~ n^6 / 3`` flops done by LAPACK, a few hundred milliseconds at 48 states.

The method: the primal-dual path-following algorithm with the Nesterov-Todd scaling and
Mehrotra's predictor-corrector, infeasible start (the formulation of L. Vandenberghe, "The
CVXOPT linear and quadratic cone program solvers", 2010, for the cone ``S_+``; our own code).
Problem (:class:`LmiProblem`)::

    minimize  c' x   subject to   S_j(x) = C_j + sum of terms of block j  >= 0  (PSD),  j = 1..J

with ``x`` the stacked coordinates of the matrix variables (a symmetric ``p x p`` variable has
its upper triangle as coordinates, a rectangular one its column-major ``vec``) and of the scalar
variables. Every iteration is bounded (``max_iter``) and the whole solve by ``time_limit`` [s].

This module is longer than 600 lines because the problem description, the Kronecker assembly of
the Schur complement and the iteration that uses it are one algorithm with one set of index
conventions (the coordinates of symmetric and rectangular variables); split, each part would have
to restate them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ...errors import InvalidParameterError

__all__ = [
    "MatrixVariable",
    "Term",
    "ScalarTerm",
    "LmiBlock",
    "LmiProblem",
    "IpmOptions",
    "IpmResult",
    "solve_lmi_problem",
]


@dataclass(frozen=True)
class MatrixVariable:
    """An unknown matrix of shape ``shape`` (symmetric: ``p x p`` with ``V = V'``)."""

    name: str
    shape: tuple[int, int]
    symmetric: bool = False

    @property
    def size(self) -> int:
        """Number of coordinates."""
        p, q = self.shape
        return p * (p + 1) // 2 if self.symmetric else p * q


@dataclass(frozen=True)
class Term:
    """The contribution ``L' V R + R' V' L`` of the matrix variable ``var`` to a ``k x k`` block.

    ``L`` is ``p x k`` and ``R`` is ``q x k`` for a ``p x q`` variable.
    """

    var: str
    L: np.ndarray
    R: np.ndarray


@dataclass(frozen=True)
class ScalarTerm:
    """The contribution ``s G`` of the scalar variable ``var`` (``G`` symmetric ``k x k``)."""

    var: str
    G: np.ndarray


@dataclass(frozen=True)
class LmiBlock:
    """One constraint ``constant + terms + scalar_terms >= 0`` (positive semidefinite)."""

    name: str
    constant: np.ndarray
    terms: tuple[Term, ...] = ()
    scalar_terms: tuple[ScalarTerm, ...] = ()

    @property
    def k(self) -> int:
        return self.constant.shape[0]


@dataclass(frozen=True)
class LmiProblem:
    """``minimize sum(objective[s] * s)`` over the scalar variables, subject to the blocks."""

    matrix_variables: tuple[MatrixVariable, ...]
    scalar_variables: tuple[str, ...]
    blocks: tuple[LmiBlock, ...]
    objective: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [v.name for v in self.matrix_variables] + list(self.scalar_variables)
        if len(set(names)) != len(names):
            raise InvalidParameterError(f"variable names must be unique, got {names}")
        mats = {v.name: v for v in self.matrix_variables}
        for b in self.blocks:
            k = b.k
            if b.constant.shape != (k, k):
                raise InvalidParameterError(f"block {b.name!r}: the constant must be square")
            for t in b.terms:
                if t.var not in mats:
                    raise InvalidParameterError(f"block {b.name!r}: unknown matrix variable {t.var!r}")
                p, q = mats[t.var].shape
                if t.L.shape != (p, k) or t.R.shape != (q, k):
                    raise InvalidParameterError(
                        f"block {b.name!r}, variable {t.var!r}: L must be {p}x{k} and R {q}x{k}, got "
                        f"{t.L.shape} and {t.R.shape}")
            for st in b.scalar_terms:
                if st.var not in self.scalar_variables:
                    raise InvalidParameterError(f"block {b.name!r}: unknown scalar variable {st.var!r}")
                if st.G.shape != (k, k):
                    raise InvalidParameterError(f"block {b.name!r}: G of {st.var!r} must be {k}x{k}")
        for s in self.objective:
            if s not in self.scalar_variables:
                raise InvalidParameterError(f"the objective may use scalar variables only, got {s!r}")


@dataclass(frozen=True)
class IpmOptions:
    """Tolerances and limits of :func:`solve_lmi_problem`.

    Parameters
    ----------
    tol_gap : float
        Stop when the duality gap ``sum <S_j, Z_j>`` is below ``tol_gap (1 + |c' x|)``.
    tol_feas : float
        ... and the primal residual, relative to ``1 +`` the largest norm of a constant, below it.
    tol_dual : float
        ... and the dual residual ``|A^*(Z) - c|`` relative to ``1 + |c|`` below it. Looser by
        default: a dual residual only weakens the optimality certificate of the bound; the primal
        point (the Lyapunov matrices) is what the synthesis uses, and it is verified on its own.
    max_iter : int
        Iteration limit.
    time_limit : float
        Wall-time limit of the solve [s].
    step_fraction : float
        Fraction of the step to the boundary of the cone that is taken.
    refinement_steps : int
        Iterative-refinement steps of every Newton solve (against the operator, not the
        explicit Schur complement).
    stall_iterations : int
        Stop (status ``"stalled"``, the best iterate returned) when the largest ratio of gap and
        residuals to their tolerances has not halved for this many iterations.
    initial_slack, initial_dual : float
        Infeasible start ``x = 0``, ``S_j = initial_slack (1 + max |C_j|) I``, ``Z_j = initial_dual I``:
        a slack far inside the cone (the unknowns of synthesis LMIs are often large) took half
        the iterations of ``S = Z = I`` on the random benchmark plants.
    """

    tol_gap: float = 1e-8
    tol_feas: float = 1e-8
    tol_dual: float = 1e-6
    max_iter: int = 100
    time_limit: float = 600.0
    step_fraction: float = 0.99
    initial_slack: float = 1e3
    initial_dual: float = 0.1
    refinement_steps: int = 1
    stall_iterations: int = 8

    def __post_init__(self) -> None:
        for nm in ("tol_gap", "tol_feas", "tol_dual"):
            v = getattr(self, nm)
            if not (0 < v < 1e-1):
                raise InvalidParameterError(f"{nm} must be in (0, 0.1), got {v!r}")
        if int(self.max_iter) != self.max_iter or self.max_iter < 1:
            raise InvalidParameterError(f"max_iter must be an integer >= 1, got {self.max_iter!r}")
        if not (self.time_limit > 0):
            raise InvalidParameterError(f"time_limit must be > 0 [s], got {self.time_limit!r}")
        for nm in ("initial_slack", "initial_dual"):
            v = getattr(self, nm)
            if not (math.isfinite(v) and v > 0):
                raise InvalidParameterError(f"{nm} must be finite and > 0, got {v!r}")
        if not (0.5 <= self.step_fraction < 1):
            raise InvalidParameterError(f"step_fraction must be in [0.5, 1), got {self.step_fraction!r}")


@dataclass(frozen=True)
class IpmResult:
    """Outcome of :func:`solve_lmi_problem`.

    Attributes
    ----------
    status : str
        ``"optimal"`` (tolerances met), ``"optimal_inaccurate"`` (the best iterate has its gap and
        residuals within ``1e3`` times the tolerances), else why it stopped: ``"max_iter"``,
        ``"time_limit"``, ``"numerical_error"`` or ``"stalled"`` (roundoff took over).
    values : dict
        Variable name -> value (matrices as arrays, scalars as floats) at the best iterate.
    objective : float
    iterations : int
    solve_time : float
        [s]
    gap, primal_residual, dual_residual : float
        At the returned point (relative, as in the stopping rule).
    min_eig : dict
        Block name -> smallest eigenvalue of ``S_j(x)`` at the returned ``x`` (rebuilt from ``x``).
    history : tuple of tuple
        ``(gap, primal_residual, dual_residual, sigma, step)`` of every iteration.
    message : str
        Why a ``"numerical_error"`` stopped the solve (empty otherwise).
    """

    status: str
    values: dict
    objective: float
    iterations: int
    solve_time: float
    gap: float
    primal_residual: float
    dual_residual: float
    min_eig: dict
    history: tuple = ()
    message: str = ""

    @property
    def solved(self) -> bool:
        return self.status in ("optimal", "optimal_inaccurate")


# --------------------------------------------------------------------------------------
# coordinates
# --------------------------------------------------------------------------------------
class _Layout:
    """Where each variable's coordinates sit in ``x`` and how they map to ``vec(V)``."""

    def __init__(self, prob: LmiProblem):
        self.mats = {v.name: v for v in prob.matrix_variables}
        self.offset = {}
        off = 0
        self.sym_index = {}
        for v in prob.matrix_variables:
            self.offset[v.name] = off
            off += v.size
            if v.symmetric:
                p = v.shape[0]
                a, b = np.triu_indices(p)
                # column-major vec index of (a, b) and (b, a); weight 1/2 on the diagonal so that
                # D e_c = sum_p w_p e_{i_p} (duplication matrix) for every coordinate c
                i1, i2 = a + p * b, b + p * a
                w = np.where(a == b, 0.5, 1.0)
                self.sym_index[v.name] = (a, b, i1, i2, w)
        self.scalar_offset = {}
        for s in prob.scalar_variables:
            self.scalar_offset[s] = off
            off += 1
        self.m = off

    def matrix(self, name: str, x: np.ndarray) -> np.ndarray:
        v = self.mats[name]
        o = self.offset[name]
        c = x[o:o + v.size]
        if v.symmetric:
            p = v.shape[0]
            a, b, *_ = self.sym_index[name]
            M = np.zeros((p, p))
            M[a, b] = c
            M[b, a] = c
            return M
        return c.reshape(v.shape, order="F")

    def coords_of_grad(self, name: str, G: np.ndarray) -> np.ndarray:
        """``D' vec(G)``: the coordinates of a gradient ``G`` of the full matrix ``V``."""
        v = self.mats[name]
        if v.symmetric:
            a, b, _, _, w = self.sym_index[name]
            return (G[a, b] + G[b, a]) * w
        return G.reshape(-1, order="F")

    def reduce(self, name_v: str, name_u: str, K: np.ndarray) -> np.ndarray:
        """``D_V' K D_U`` for a block ``K`` of the map ``vec(U) -> vec(grad V)``."""
        if name_v in self.sym_index:
            _, _, i1, i2, w = self.sym_index[name_v]
            K = w[:, None] * (K[i1] + K[i2])
        if name_u in self.sym_index:
            _, _, i1, i2, w = self.sym_index[name_u]
            K = (K[:, i1] + K[:, i2]) * w[None, :]
        return K


def _commutation_index(r: int, s: int) -> np.ndarray:
    """``idx`` with ``(M P)[:, j] = M[:, idx[j]]`` for ``P vec(U) = vec(U')``, ``U`` of shape ``r x s``."""
    j = np.arange(r * s)
    a, b = j % r, j // r
    return b + s * a


# --------------------------------------------------------------------------------------
# the linear map and its adjoint
# --------------------------------------------------------------------------------------
def _apply(prob: LmiProblem, lay: _Layout, x: np.ndarray) -> list[np.ndarray]:
    """``A_j(x)`` (without the constants) for every block."""
    mats = {v.name: lay.matrix(v.name, x) for v in prob.matrix_variables}
    out = []
    for b in prob.blocks:
        S = np.zeros((b.k, b.k))
        for t in b.terms:
            T = t.L.T @ mats[t.var] @ t.R
            S += T + T.T
        for st in b.scalar_terms:
            S += x[lay.scalar_offset[st.var]] * st.G
        out.append(S)
    return out


def _adjoint(prob: LmiProblem, lay: _Layout, H: list[np.ndarray]) -> np.ndarray:
    """``sum_j A_j^*(H_j)`` in coordinates."""
    g = np.zeros(lay.m)
    for b, Hj in zip(prob.blocks, H, strict=True):
        for t in b.terms:
            G = 2.0 * t.L @ Hj @ t.R.T
            o = lay.offset[t.var]
            g[o:o + lay.mats[t.var].size] += lay.coords_of_grad(t.var, G)
        for st in b.scalar_terms:
            g[lay.scalar_offset[st.var]] += float(np.sum(st.G * Hj))
    return g


def _kron(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``numpy.kron`` of two matrices by one broadcast product into a C-ordered buffer (the reshape
    is then a view; numpy.kron and a plain broadcast copy the result once more)."""
    out = np.empty((P.shape[0], Q.shape[0], P.shape[1], Q.shape[1]))
    np.multiply(P[:, None, :, None], Q[None, :, None, :], out=out)
    return out.reshape(P.shape[0] * Q.shape[0], P.shape[1] * Q.shape[1])


def _schur(prob: LmiProblem, lay: _Layout, Winv: list[np.ndarray]) -> np.ndarray:
    """The Schur complement ``M = sum_j A_j^* (W_j^-1 A_j(.) W_j^-1)``, by Kronecker products.

    The ``vec``-level blocks of a pair of matrix variables are summed over the cones first and
    reduced to coordinates once; only the pairs ``(V, U)`` with ``U`` not before ``V`` are formed
    (``M`` is symmetric).
    """
    m = lay.m
    M = np.zeros((m, m))
    order = {v.name: i for i, v in enumerate(prob.matrix_variables)}
    full: dict = {}
    for b, Wi in zip(prob.blocks, Winv, strict=True):
        for tv in b.terms:
            v = lay.mats[tv.var]
            ov = lay.offset[tv.var]
            LvW, RvW = tv.L @ Wi, tv.R @ Wi
            for tu in b.terms:
                if order[tu.var] < order[tv.var]:
                    continue
                u = lay.mats[tu.var]
                # U -> L_v W^-1 (L_u' U R_u + R_u' U' L_u) W^-1 R_v' (the factor 2 is applied below)
                K = _kron((tu.R @ RvW.T).T, LvW @ tu.L.T)
                K2 = _kron((tu.L @ RvW.T).T, LvW @ tu.R.T)
                K += K2 if u.symmetric else K2[:, _commutation_index(*u.shape)]
                key = (tv.var, tu.var)
                if key in full:
                    full[key] += K
                else:
                    full[key] = K
            # matrix-scalar pairs
            for st in b.scalar_terms:
                os_ = lay.scalar_offset[st.var]
                col = lay.coords_of_grad(tv.var, 2.0 * tv.L @ (Wi @ st.G @ Wi) @ tv.R.T)
                M[ov:ov + v.size, os_] += col
                M[os_, ov:ov + v.size] += col
        for st in b.scalar_terms:
            WGW = Wi @ st.G @ Wi
            for st2 in b.scalar_terms:
                M[lay.scalar_offset[st.var], lay.scalar_offset[st2.var]] += float(np.sum(WGW * st2.G))
    for (nv, nu_), K in full.items():
        ov, ou = lay.offset[nv], lay.offset[nu_]
        sv, su = lay.mats[nv].size, lay.mats[nu_].size
        blk = 2.0 * lay.reduce(nv, nu_, K)
        M[ov:ov + sv, ou:ou + su] += blk
        if nv != nu_:
            M[ou:ou + su, ov:ov + sv] += blk.T
    return M


# --------------------------------------------------------------------------------------
# NT scaling
# --------------------------------------------------------------------------------------
def _max_step(lam: np.ndarray, D: np.ndarray) -> float:
    """Largest ``a`` with ``diag(lam) + a D >= 0`` (``inf`` if every ``a >= 0`` is)."""
    s = 1.0 / np.sqrt(lam)
    e = np.linalg.eigvalsh((s[:, None] * D) * s[None, :])
    return math.inf if e[0] >= 0 else -1.0 / e[0]


def _lyap_diag(lam: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``X`` with ``(diag(lam) X + X diag(lam)) / 2 = H``."""
    return 2.0 * H / (lam[:, None] + lam[None, :])


class _SchurFactor:
    """Cholesky factor of the Jacobi-equilibrated ``D M D`` (``D = diag(M)^-1/2``).

    ``M`` is positive definite in exact arithmetic, but its diagonal spans many decades near the
    optimum (the coordinates of ``X`` and ``Y`` scale with them); equilibrating first keeps the
    unpivoted Cholesky from breaking down on roundoff. A breakdown all the same falls back to LU
    with partial pivoting.
    """

    def __init__(self, M: np.ndarray):
        d = np.diag(M).copy()
        if not np.all(np.isfinite(d)) or np.any(d <= 0):
            raise np.linalg.LinAlgError("the Schur complement has a non-positive diagonal")
        self.scale = 1.0 / np.sqrt(d)
        Ms = M * self.scale[:, None] * self.scale[None, :]
        self.lu = None
        try:
            self.factor = scipy.linalg.cho_factor(Ms, lower=True, check_finite=False, overwrite_a=False)
        except np.linalg.LinAlgError:
            # lost to roundoff: LU with partial pivoting (twice the work) still gives a direction,
            # which the iterative refinement against the operator then corrects
            self.lu = scipy.linalg.lu_factor(Ms, check_finite=False)

    def solve(self, r: np.ndarray) -> np.ndarray:
        if self.lu is not None:
            return self.scale * scipy.linalg.lu_solve(self.lu, self.scale * r, check_finite=False)
        return self.scale * scipy.linalg.cho_solve(self.factor, self.scale * r, check_finite=False)


@dataclass(frozen=True)
class _Newton:
    """The data of one iteration's Newton system (shared by the predictor and the corrector)."""

    prob: LmiProblem
    lay: _Layout
    factor: _SchurFactor
    base: np.ndarray
    scal: list
    Winv: list
    rp: list
    refinement_steps: int


def _direction(nw: _Newton, targets):
    """``(dx, scaled dS, scaled dZ)`` for the complementarity targets ``T_j`` (``ds + dz = T``)."""
    prob, lay = nw.prob, nw.lay
    lifted = [Ri.T @ T @ Ri for (_, Ri, _), T in zip(nw.scal, targets, strict=True)]
    rhs = nw.base + _adjoint(prob, lay, lifted)
    dx = nw.factor.solve(rhs)
    Adx = _apply(prob, lay, dx)
    for _ in range(nw.refinement_steps):
        # iterative refinement against the operator itself (the explicit Schur complement
        # loses accuracy as mu -> 0, and its error shows up as a dual residual)
        res = rhs - _adjoint(prob, lay, [Wi @ a @ Wi for Wi, a in zip(nw.Winv, Adx, strict=True)])
        dx = dx + nw.factor.solve(res)
        Adx = _apply(prob, lay, dx)
    ds_s = [Ri @ (a - r) @ Ri.T for (_, Ri, _), a, r in zip(nw.scal, Adx, nw.rp, strict=True)]
    ds_s = [(d + d.T) / 2 for d in ds_s]
    dz_s = [T - d for T, d in zip(targets, ds_s, strict=True)]
    return dx, ds_s, dz_s


def _step_length(scal, ds_s, dz_s) -> float:
    """Largest step keeping every scaled ``Lambda + a ds`` and ``Lambda + a dz`` semidefinite."""
    a = math.inf
    for (_, _, lam), d1, d2 in zip(scal, ds_s, dz_s, strict=True):
        a = min(a, _max_step(lam, d1), _max_step(lam, d2))
    return a


# --------------------------------------------------------------------------------------
# the solver
# --------------------------------------------------------------------------------------
def solve_lmi_problem(prob: LmiProblem, options: IpmOptions | None = None) -> IpmResult:
    """Solve an :class:`LmiProblem` by the structure-exploiting NT predictor-corrector method.

    Parameters
    ----------
    prob : LmiProblem
    options : IpmOptions, optional

    Returns
    -------
    IpmResult
        ``values`` hold the last iterate whatever the status; use it only when ``solved``.

    Raises
    ------
    InvalidParameterError
        ``options`` is not an :class:`IpmOptions`.

    Examples
    --------
    >>> import numpy as np
    >>> # minimize t subject to t I - X >= 0 and X - diag(1, 2) >= 0: t = 2
    >>> I2 = np.eye(2)
    >>> prob = LmiProblem(
    ...     (MatrixVariable("X", (2, 2), symmetric=True),), ("t",),
    ...     (LmiBlock("upper", np.zeros((2, 2)), (Term("X", -I2, I2 / 2),), (ScalarTerm("t", I2),)),
    ...      LmiBlock("lower", -np.diag([1.0, 2.0]), (Term("X", I2, I2 / 2),))),
    ...     {"t": 1.0})
    >>> r = solve_lmi_problem(prob)
    >>> r.status, round(r.objective, 6)
    ('optimal', 2.0)
    """
    if options is None:
        options = IpmOptions()
    if not isinstance(options, IpmOptions):
        raise InvalidParameterError(f"options must be an IpmOptions, got {type(options).__name__}")
    t0 = time.perf_counter()
    lay = _Layout(prob)
    m = lay.m
    c = np.zeros(m)
    for s, coef in prob.objective.items():
        c[lay.scalar_offset[s]] = float(coef)
    Cs = [b.constant for b in prob.blocks]
    ks = [b.k for b in prob.blocks]
    nu_total = float(sum(ks))
    data_norm = 1.0 + max(float(np.linalg.norm(C)) for C in Cs)
    c_norm = 1.0 + float(np.linalg.norm(c))

    x = np.zeros(m)
    # the iterates are kept as their NT scaling (R, Lambda): S = R Lambda R', Z = R^-T Lambda R^-1,
    # updated in the scaled space every step (forming S and Z and re-factoring them loses the
    # small eigenvalues near the optimum)
    s0, z0 = options.initial_slack * data_norm, options.initial_dual
    rho = (s0 / z0) ** 0.25
    scal = [(rho * np.eye(k), np.eye(k) / rho, np.full(k, math.sqrt(s0 * z0))) for k in ks]
    status = "max_iter"
    it = 0
    gap = pres = dres = math.inf
    history = []
    reason = ""
    best = (math.inf, x.copy(), gap, pres, dres)
    best_recent, since = math.inf, 0
    for it in range(1, int(options.max_iter) + 1):  # noqa: B007 - it is reported
        if time.perf_counter() - t0 > options.time_limit:
            status = "time_limit"
            break
        S = [(R * lam[None, :]) @ R.T for R, _, lam in scal]
        Z = [(Ri.T * lam[None, :]) @ Ri for _, Ri, lam in scal]
        Ax = _apply(prob, lay, x)
        rp = [Sj - Axj - Cj for Sj, Axj, Cj in zip(S, Ax, Cs, strict=True)]
        rd = _adjoint(prob, lay, Z) - c
        mu = sum(float(lam @ lam) for _, _, lam in scal) / nu_total
        pobj = float(c @ x)
        gap = mu * nu_total / (1.0 + abs(pobj))
        pres = max(float(np.linalg.norm(r)) for r in rp) / data_norm
        dres = float(np.linalg.norm(rd)) / c_norm
        merit = max(gap / options.tol_gap, pres / options.tol_feas, dres / options.tol_dual)
        if merit < best[0]:
            best = (merit, x.copy(), gap, pres, dres)
        if merit < 1.0:
            status = "optimal"
            break
        if merit < 0.5 * best_recent:
            best_recent, since = merit, 0
        else:
            since += 1
        if since >= options.stall_iterations or (merit > 1e3 * best[0] and best[0] < 1e3):
            # no halving of the merit for stall_iterations iterations, or the residuals grow again
            # after the solve got within reach of the tolerances: roundoff dominates from here on;
            # the best iterate is returned
            status = "stalled"
            break
        Winv = [Ri.T @ Ri for _, Ri, _ in scal]
        try:
            Mfac = _SchurFactor(_schur(prob, lay, Winv))
        except (np.linalg.LinAlgError, ValueError):
            status = "numerical_error"
            reason = "the Schur complement could not be factored"
            break
        # the part of the right-hand side that does not depend on the complementarity target
        base = _adjoint(prob, lay, [Wi @ r @ Wi for Wi, r in zip(Winv, rp, strict=True)]) + rd
        newton = _Newton(prob, lay, Mfac, base, scal, Winv, rp, options.refinement_steps)

        lams = [lam for _, _, lam in scal]
        # predictor (affine scaling): Lambda o (ds + dz) = -Lambda^2, i.e. T = -Lambda
        try:
            _, ds_a, dz_a = _direction(newton, [-np.diag(lam) for lam in lams])
        except (np.linalg.LinAlgError, ValueError):
            status = "numerical_error"
            reason = "the predictor direction failed"
            break
        a_aff = min(1.0, _step_length(scal, ds_a, dz_a))
        mu_aff = sum(float(np.sum((np.diag(lam) + a_aff * d1) * (np.diag(lam) + a_aff * d2)))
                     for lam, d1, d2 in zip(lams, ds_a, dz_a, strict=True)) / nu_total
        sigma = min(1.0, max(0.0, (mu_aff / mu) ** 3)) if mu > 0 else 0.0
        # corrector: Lambda o (ds + dz) = sigma mu I - Lambda^2 - (ds_a o dz_a)
        T_cc = []
        for lam, d1, d2 in zip(lams, ds_a, dz_a, strict=True):
            corr = (d1 @ d2 + d2 @ d1) / 2.0
            T_cc.append(_lyap_diag(lam, sigma * mu * np.eye(lam.size) - np.diag(lam ** 2) - corr))
        try:
            dx, ds_s, dz_s = _direction(newton, T_cc)
        except (np.linalg.LinAlgError, ValueError):
            status = "numerical_error"
            reason = "the corrector direction failed"
            break
        a = min(1.0, options.step_fraction * _step_length(scal, ds_s, dz_s))
        if not np.all(np.isfinite(dx)) or not a > 0:
            status = "numerical_error"
            reason = "no finite positive step"
            break
        # the new scaling from the scaled iterates Lambda + a ds, Lambda + a dz
        try:
            new = []
            for (R, Ri, lam), d1, d2 in zip(scal, ds_s, dz_s, strict=True):
                # Lambda + a D = Lambda^1/2 (I + a Lambda^-1/2 D Lambda^-1/2) Lambda^1/2: the inner
                # factor has eigenvalues >= 1 - step_fraction, so its Cholesky is well conditioned
                # even when Lambda spans many decades
                h = np.sqrt(lam)
                L1 = h[:, None] * np.linalg.cholesky(np.eye(lam.size) + a * (d1 / h[:, None]) / h[None, :])
                L2 = h[:, None] * np.linalg.cholesky(np.eye(lam.size) + a * (d2 / h[:, None]) / h[None, :])
                _, lam_new, Vt = np.linalg.svd(L2.T @ L1)
                L1inv = scipy.linalg.solve_triangular(L1, np.eye(lam.size), lower=True)
                new.append((R @ L1 @ Vt.T / np.sqrt(lam_new)[None, :],
                            (np.sqrt(lam_new)[:, None] * Vt) @ L1inv @ Ri, lam_new))
        except np.linalg.LinAlgError:
            status = "numerical_error"
            reason = "the scaling update lost definiteness"
            break
        history.append((gap, pres, dres, sigma, a))
        x = x + a * dx
        scal = new
    else:
        it = int(options.max_iter)
    if status != "optimal":
        # the best iterate seen (by the largest ratio of gap and residuals to their tolerances)
        merit, x, gap, pres, dres = best
        if merit < 1e3:
            status = "optimal_inaccurate"
    values = {v.name: lay.matrix(v.name, x) for v in prob.matrix_variables}
    for s in prob.scalar_variables:
        values[s] = float(x[lay.scalar_offset[s]])
    Ax = _apply(prob, lay, x)
    min_eig = {b.name: float(np.linalg.eigvalsh((A + b.constant + (A + b.constant).T) / 2)[0])
               for b, A in zip(prob.blocks, Ax, strict=True)}
    return IpmResult(status, values, float(c @ x), it, time.perf_counter() - t0, gap, pres, dres, min_eig,
                     tuple(history), reason)

"""The stages of the LMI synthesis, each callable on its own.

:func:`~dostudy.synthesis.lmi.hinfsyn_lmi` runs, in order:

1. :func:`partition` -- the plant as a :class:`~dostudy.synthesis.plant.GeneralizedPlant`, checked
   stabilizable and detectable;
2. :func:`scale` -- frequency scaling ``s -> s / w0`` and diagonal balancing (loop shifting is
   implicit: the LMIs use ``D22 = 0`` and :func:`reconstruct` un-shifts the controller);
3. :func:`minimize_gamma` -- the projected-LMI gamma minimization with re-balancing re-solves;
4. for each level of the ladder (:mod:`.ladder`): :func:`design_solve` (change-of-variables
   LMI) -> :func:`reconstruct` (controller) -> :func:`verify` (closed loop of the *original*
   plant rebuilt and measured), until one passes.

The stages take :class:`~.options.ResolvedLmiOptions` (from :meth:`LmiOptions.resolve
<.options.LmiOptions.resolve>`) and return frozen records. The backend option picks who solves the
conic problems of stages 3 and 4 (Clarabel, :mod:`.lmis`; or the structured solver, :mod:`.structured`).

This module is longer than 600 lines because each stage keeps its record type, its checks and
its typed errors next to it, and the stages are shared by the continuous and discrete routes
(:mod:`.discrete` calls ``partition``, ``minimize_gamma`` and ``reconstruct``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control
import numpy as np

from ...errors import (
    InfeasibleError,
    InvalidParameterError,
    ModelError,
    ReconstructionError,
    SolverInaccurateError,
    VerificationError,
)
from ...lti.balance import osborne_balance
from ...lti.hinfnorm import hinf_norm, spectral_abscissa
from ..loop_shift import unshift_controller
from ..plant import GeneralizedPlant
from .lmis import (
    ScaledPlant,
    SolveOutcome,
    balancing_transform,
    solve_change_of_variables,
    solve_projected_min_gamma,
    sym,
)
from .options import MARGIN_OBJECTIVE_XY, MARGIN_SUBOPTIMALITY, LmiOptions, ResolvedLmiOptions
from .result import Conditioning, GammaStep, readonly_array, readonly_mapping
from .structured import gramian_balanced, structured_design, structured_min_gamma

__all__ = [
    "partition",
    "scale",
    "minimize_gamma",
    "choose_design_objective",
    "design_solve",
    "reconstruct",
    "verify",
    "GammaMinimization",
    "DesignSolution",
    "Reconstruction",
    "Verification",
]

#: Output scalings ``z -> z / k`` tried in turn when the gamma minimization fails (very large gamma).
_Z_SCALINGS = (1.0, 1e2, 1e4)
#: Clip of the automatic frequency scaling [rad/s].
_W0_RANGE = (1e-6, 1e9)


# --------------------------------------------------------------------------------------
# 1. partition and checks
# --------------------------------------------------------------------------------------
def partition(P, nmeas: int | None = None, ncon: int | None = None,
              options: LmiOptions | None = None, *, discrete: bool = False) -> GeneralizedPlant:
    """The partitioned plant, checked (PBH) stabilizable and detectable.

    The continuous route (:func:`~dostudy.synthesis.lmi.hinfsyn_lmi`) calls it with
    ``discrete=False`` and accepts continuous plants only; the discrete route
    (:func:`~dostudy.synthesis.lmi.hinfsyn_lmi_discrete`) calls it with ``discrete=True`` and
    accepts discrete plants only (the PBH test then uses the unit circle).

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        Generalized plant; a StateSpace needs ``nmeas`` and ``ncon`` (last outputs /
        inputs are ``y`` / ``u``, as in ``control.hinfsyn``).
    nmeas, ncon : int, optional
        Numbers of measurements and controls (ignored for a GeneralizedPlant).
    options : LmiOptions, optional
        Only ``check_assumptions`` is used (default: check).
    discrete : bool
        Which time base the calling route handles (keyword only; default continuous).

    Raises
    ------
    InvalidParameterError
        A StateSpace without ``nmeas`` / ``ncon``.
    ModelError
        ``P`` is neither, or its time base is not the route's (a discrete plant given to the
        continuous route, or a continuous one to the discrete route).
    NotStabilizableError
        ``(A, B2)`` not stabilizable or ``(C2, A)`` not detectable.
    """
    if isinstance(P, GeneralizedPlant):
        G = P
    elif isinstance(P, control.StateSpace):
        if nmeas is None or ncon is None:
            raise InvalidParameterError("give nmeas and ncon for a control.StateSpace plant")
        G = GeneralizedPlant.from_ss(P, nmeas=nmeas, ncon=ncon)
    else:
        raise ModelError(f"P must be a GeneralizedPlant or control.StateSpace, got {type(P).__name__}")
    if G.is_discrete and not discrete:
        raise ModelError(
            f"hinfsyn_lmi handles continuous-time plants only (dt=0), got dt={G.dt!r}: use "
            "dostudy.synthesis.lmi.hinfsyn_lmi_discrete, or dostudy.synthesis.hinfsyn (either time base)"
        )
    if discrete and not G.is_discrete:
        raise ModelError(
            "hinfsyn_lmi_discrete handles discrete-time plants only (dt > 0 or True), got dt=0: use "
            "dostudy.synthesis.lmi.hinfsyn_lmi, or dostudy.synthesis.hinfsyn (either time base)"
        )
    if options is None or options.check_assumptions:
        G.check_assumptions()
    return G


# --------------------------------------------------------------------------------------
# 2. scaling
# --------------------------------------------------------------------------------------
def scale(G: GeneralizedPlant, options: ResolvedLmiOptions) -> ScaledPlant:
    """Frequency-scaled (``s -> s / w0``), balanced LMI data of ``G`` with ``D22`` dropped.

    State similarities and frequency scaling leave the H-infinity problem invariant; they only
    improve the numerics of the conic solves. Dropping ``D22`` is the exact loop shift, undone in
    :func:`reconstruct`.

    Parameters
    ----------
    G : GeneralizedPlant
    options : ResolvedLmiOptions
        ``frequency_scaling`` and ``balance`` are used.

    Returns
    -------
    ScaledPlant
        With ``w0`` [rad/s] and ``z_scaling = 1``.
    """
    n = G.n
    fs = options.frequency_scaling
    if fs is None or fs is False:
        w0 = 1.0
    elif isinstance(fs, str):  # "auto" (validated by LmiOptions)
        ev = np.abs(np.linalg.eigvals(G.A)) if n else np.array([])
        nz_ev = ev[ev > 1e-12 * max(1.0, float(np.max(ev)) if ev.size else 1.0)]
        w0 = float(np.exp(np.mean(np.log(nz_ev)))) if nz_ev.size else 1.0
        w0 = min(max(w0, _W0_RANGE[0]), _W0_RANGE[1])
    else:
        w0 = float(fs)
    A = G.A / w0
    B = np.hstack([G.B1, G.B2]) / w0
    C = np.vstack([G.C1, G.C2])
    if options.balance and n:
        A, B, C, _ = osborne_balance(A, B, C)
    return ScaledPlant(A, B[:, : G.nw], B[:, G.nw :], C[: G.nz], C[G.nz :], G.D11, G.D12, G.D21, w0=w0)


# --------------------------------------------------------------------------------------
# 3. gamma minimization
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GammaMinimization:
    """Outcome of :func:`minimize_gamma`.

    Attributes
    ----------
    gamma_opt : float
        Minimized bound (units of the original plant; ``nan`` outside mode ``"suboptimal"``).
    plant : ScaledPlant
        The coordinates and output scaling of the best solve: the design solves use them.
    steps : tuple of GammaStep or None
        Every solve (``None`` when no minimization ran).
    solve_time : float
        Solver time of all steps [s].
    max_eig_XY : float
        Largest real part of ``eig(X Y)`` of the best solve (``nan`` when none ran): large when
        the LMI solutions near the optimum are large (see :func:`choose_design_objective`).
    """

    gamma_opt: float
    plant: ScaledPlant
    steps: tuple[GammaStep, ...] | None
    solve_time: float
    max_eig_XY: float = math.nan


def minimize_gamma(S: ScaledPlant, options: ResolvedLmiOptions, *, solve=None) -> GammaMinimization:
    """Minimize the H-infinity bound over ``(X, Y)`` by the projected LMIs, with re-balancing.

    After each solve the coordinates are changed to balance ``(X, Y)`` (``T' X T = T^-1 Y T^-T``)
    and the minimization re-solved ``rebalance_iterations`` times; the best bound is kept. When a
    solve fails numerically (very large gamma), the performance outputs are divided by ``1e2``,
    then ``1e4``. Outside mode ``"suboptimal"`` nothing is solved.

    Parameters
    ----------
    S : ScaledPlant
        From :func:`scale`.
    options : ResolvedLmiOptions
    solve : callable, optional
        The projected-LMI solve ``solve(S, strict, clarabel_options) -> (outcome, gamma, X, Y)``
        (keyword only): the continuous one (looked up when called) by default; the discrete route passes
        :func:`~dostudy.synthesis.lmi.discrete.solve_projected_min_gamma_discrete`.

    Returns
    -------
    GammaMinimization

    Raises
    ------
    InfeasibleError
        The LMIs are infeasible for every gamma.
    SolverInaccurateError
        No output scaling gave a finite bound.
    """
    if options.mode != "suboptimal":
        return GammaMinimization(math.nan, S, None, 0.0)
    # the structured backend serves the continuous route (a discrete route passes its own solve)
    structured = options.backend == "structured" and solve is None
    if solve is None:
        solve = structured_min_gamma if structured else solve_projected_min_gamma
    gopts = options.gamma_solver_options
    if structured:
        # the structured solver's Schur complement is only as well conditioned as X and Y: start
        # from coordinates balancing the plant's gramians (stable A), the proxy of the balanced
        # (X, Y) that the re-solves below would find
        S = gramian_balanced(S)
    solve_time = 0.0
    hist: list[GammaStep] = []
    best = math.inf
    best_xy = math.nan
    for k in _Z_SCALINGS:
        Sk = S.scale_z(k)
        best_S = cur = Sk
        for it in range(options.rebalance_iterations + 1):
            if structured:
                # with the design's coupling margin and strictness: the design solves then reuse
                # this (X, Y) (gamma_opt is the least level with that margin, an upper bound)
                out, g, Xv, Yv = solve(cur, options.strictness, gopts,
                                       coupling_margin=options.coupling_margin)
            else:
                out, g, Xv, Yv = solve(cur, 0.0, gopts)
            st = out.solve_time
            solve_time += st if math.isfinite(st) else 0.0
            hist.append(GammaStep(out.status, g * k, k, out.iterations, readonly_mapping(out.options),
                                  out.failed_tries, st))
            if out.status in ("infeasible", "infeasible_inaccurate"):
                raise InfeasibleError(
                    "the H-infinity LMIs are infeasible for every gamma: check that the plant is "
                    "stabilizable/detectable and the weights are stable"
                )
            if not math.isfinite(g):
                break
            if g * k < best:
                best, best_S = g * k, cur
                best_xy = float(np.max(np.linalg.eigvals(Xv @ Yv).real)) if Xv is not None else math.nan
            if it < options.rebalance_iterations:
                T = balancing_transform(Xv, Yv)
                if T is None:
                    break
                cur = cur.transform(T)
        if math.isfinite(best):
            return GammaMinimization(best, best_S, tuple(hist), solve_time, best_xy)
    raise SolverInaccurateError(
        f"the gamma minimization failed (status {hist[-1].status}); try frequency_scaling='auto', "
        "balance=True, or a looser gamma_solver_tol"
    )


def choose_design_objective(gmin: GammaMinimization, options: ResolvedLmiOptions) -> ResolvedLmiOptions:
    """The options with ``design_objective = "auto"`` resolved after the gamma minimization.

    ``"auto"`` becomes ``"margin"`` for a regular problem whose gamma minimization ended with
    ``max eig(X Y) >`` :data:`~.options.MARGIN_OBJECTIVE_XY`, else ``"conditioning"``. The
    conditioning objective puts the solution on the boundary of the main LMI; when ``X`` and ``Y``
    must be large there (eigenvalues ``1e4 .. 1e5`` in scaled units on the NSS HDD problem at
    ``1e-3`` above ``gamma_opt``, against the strictness ``1e-9``), Clarabel stalls
    (``InsufficientProgress``) whatever its KKT options. With ``"margin"`` and no suboptimality
    given, the ladder starts at :data:`~.options.MARGIN_SUBOPTIMALITY`.

    Parameters
    ----------
    gmin : GammaMinimization
    options : ResolvedLmiOptions

    Returns
    -------
    ResolvedLmiOptions
        With a concrete ``design_objective`` (and ``suboptimality`` for ``"margin"``); always
        ``"conditioning"`` (unused) for the structured backend.
    """
    obj = options.design_objective
    if options.backend == "structured":
        # the structured backend designs in its own two solves (structured_design): the Clarabel
        # objectives do not apply, and neither does the margin objective's ladder start
        return replace(options, design_objective="conditioning")
    if obj == "auto":
        big = math.isfinite(gmin.max_eig_XY) and gmin.max_eig_XY > MARGIN_OBJECTIVE_XY
        obj = "margin" if (options.regular and big) else "conditioning"
    changes = {"design_objective": obj}
    if obj == "margin" and not options.suboptimality_given and options.mode == "suboptimal":
        changes["suboptimality"] = max(options.suboptimality, MARGIN_SUBOPTIMALITY)
    return replace(options, **changes)


# --------------------------------------------------------------------------------------
# 4. design solve
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignSolution:
    """Outcome of :func:`design_solve`.

    Attributes
    ----------
    gamma_requested : float
        The requested design level (original units; ``nan`` in mode ``"optimal"``).
    outcome : SolveOutcome
        Solver status and statistics.
    gamma : float or None
        Level certified by the LMI, in the units of the original plant (``None`` unless solved).
    X, Y, Ahat, Bhat, Chat, Dhat : numpy.ndarray or None
        The LMI variables, in the coordinates of the scaled plant (read-only; ``None`` unless solved).
    margin : float or None
        The maximized LMI margin ``e`` of the objective ``"margin"`` (scaled units; ``None`` for
        the other objectives). Below ``strictness`` the level is not certified.
    strictness : float
        The required margin (``options.strictness``).
    """

    gamma_requested: float
    outcome: SolveOutcome
    gamma: float | None = None
    X: np.ndarray | None = None
    Y: np.ndarray | None = None
    Ahat: np.ndarray | None = None
    Bhat: np.ndarray | None = None
    Chat: np.ndarray | None = None
    Dhat: np.ndarray | None = None
    margin: float | None = None
    strictness: float = 0.0

    @property
    def solved(self) -> bool:
        """The LMI returned a solution that certifies the level (margin at least the strictness)."""
        return self.X is not None and (self.margin is None or self.margin >= self.strictness)

    def check(self) -> None:
        """Raise the error of an unsolved design LMI.

        Raises
        ------
        InfeasibleError
            The solver proved the LMI infeasible at this level.
        SolverInaccurateError
            The solver failed.
        """
        if self.solved:
            return
        gd, status = self.gamma_requested, self.outcome.status
        if self.X is not None:  # objective "margin": decided, but the margin is too small
            raise InfeasibleError(
                f"the design LMI at gamma = {gd:.6g} has no strictly feasible point with X, Y <= "
                f"margin_bound I: its largest margin is {self.margin:.3g} < strictness "
                f"{self.strictness:.3g}; raise the suboptimality or margin_bound")
        if status in ("infeasible", "infeasible_inaccurate"):
            raise InfeasibleError(
                f"the design LMI is infeasible at gamma = {gd:.6g}; raise gamma / suboptimality"
            )
        raise SolverInaccurateError(
            f"the design solve at gamma = {gd:.6g} failed (status {status}); raise the suboptimality"
        )

    def _checked(self, raise_on_failure: bool) -> DesignSolution:
        if raise_on_failure:
            self.check()
        return self


def design_solve(S: ScaledPlant, gamma_design: float, coupling_margin: float, options: ResolvedLmiOptions,
                 *, raise_on_failure: bool = True) -> DesignSolution:
    """Solve the change-of-variables LMI at ``gamma_design`` (mode ``"optimal"``: minimizing gamma).

    Parameters
    ----------
    S : ScaledPlant
        Usually :attr:`GammaMinimization.plant` (its coordinates and output scaling).
    gamma_design : float
        Design level in the units of the original plant (ignored in mode ``"optimal"``).
    coupling_margin : float
        ``mu`` of the conditioning objective (scaled units). Mode ``"optimal"`` uses
        ``options.coupling_margin``.
    options : ResolvedLmiOptions
    raise_on_failure : bool
        Raise when unsolved (else return the unsolved record; :meth:`DesignSolution.check` raises).

    Returns
    -------
    DesignSolution

    Raises
    ------
    InfeasibleError, SolverInaccurateError
        Unsolved, with ``raise_on_failure``.
    """
    k = S.z_scaling
    if options.mode == "optimal":
        out, v = solve_change_of_variables(S, None, options.coupling_margin, options.strictness,
                                           options.gamma_solver_options, minimize_gamma=True)
    elif options.backend == "structured":
        out, v = structured_design(S, gamma_design / k, coupling_margin, options.strictness,
                                   options.design_solver_options)
    else:
        objective = "conditioning" if options.design_objective == "auto" else options.design_objective
        out, v = solve_change_of_variables(S, gamma_design / k, coupling_margin, options.strictness,
                                           options.design_solver_options, objective=objective,
                                           bound=options.margin_bound)
        if v is not None and objective == "margin":
            return DesignSolution(gamma_design, out, v["gamma"] * k,
                                  *(readonly_array(v[nm]) for nm in ("X", "Y", "Ah", "Bh", "Ch", "Dh")),
                                  margin=v["margin"], strictness=options.strictness)._checked(
                                      raise_on_failure)
    if v is None:
        sol = DesignSolution(gamma_design, out)
        if raise_on_failure:
            sol.check()
        return sol
    return DesignSolution(gamma_design, out, v["gamma"] * k, *(readonly_array(v[nm]) for nm in
                                                              ("X", "Y", "Ah", "Bh", "Ch", "Dh")))


# --------------------------------------------------------------------------------------
# 5. reconstruction
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reconstruction:
    """Outcome of :func:`reconstruct`.

    Attributes
    ----------
    K_shifted : control.StateSpace
        Controller of the loop-shifted plant (``D22 = 0``), in [rad/s].
    K : control.StateSpace
        Controller of the original plant, ``K = Ks (I + D22 Ks)^-1``.
    conditioning : Conditioning
        Of ``X``, ``Y`` and ``I - X Y``.
    """

    K_shifted: control.StateSpace
    K: control.StateSpace
    conditioning: Conditioning


def reconstruct(S: ScaledPlant, solution: DesignSolution, G: GeneralizedPlant) -> Reconstruction:
    """The controller from the design LMI by the exact inverse change of variables.

    ``I - X Y = U V'`` (by an SVD, split evenly), then ``D_K = Dhat``,
    ``C_K = (Chat - D_K C2 Y) V^-T``, ``B_K = U^-1 (Bhat - X B2 D_K)`` and
    ``A_K = U^-1 (Ahat - X (A + B2 D_K C2) Y - U B_K C2 Y - X B2 C_K V') V^-T``
    (Scherer et al. 1997); the time scale is restored (``A_K, B_K`` times ``w0``) and the loop
    shift undone with ``D22`` of ``G``. The inverse change of variables is the same in discrete
    time (the discrete route has ``w0 = 1``); the controller gets the sample time of ``G``.

    Parameters
    ----------
    S : ScaledPlant
        The plant of the design solve.
    solution : DesignSolution
        A solved design LMI.
    G : GeneralizedPlant
        The original plant (for ``D22``).

    Raises
    ------
    ReconstructionError
        ``I - X Y`` is singular, a controller matrix is not finite, or the loop shift is singular.
    """
    solution.check()
    X, Y = sym(solution.X), sym(solution.Y)
    n = X.shape[0]
    M = np.eye(n) - X @ Y
    Uu, sv, Vt = np.linalg.svd(M)
    if sv.size and (sv[-1] <= 1e-14 * max(sv[0], 1.0) or not np.all(np.isfinite(sv))):
        raise ReconstructionError(
            "I - XY is singular: the LMI solution sits on the coupling boundary; raise the suboptimality "
            "or the coupling margin"
        )
    U = Uu * np.sqrt(sv)
    V = Vt.T * np.sqrt(sv)
    Dk = np.array(solution.Dhat)  # a writable copy: it becomes the feedthrough of the controller
    Ck = np.linalg.solve(V, (solution.Chat - Dk @ S.C2 @ Y).T).T
    Bk = np.linalg.solve(U, solution.Bhat - X @ S.B2 @ Dk)
    inner = solution.Ahat - X @ (S.A + S.B2 @ Dk @ S.C2) @ Y - U @ Bk @ S.C2 @ Y - X @ S.B2 @ Ck @ V.T
    Ak = np.linalg.solve(U, np.linalg.solve(V, inner.T).T)
    for nm, m in (("A_K", Ak), ("B_K", Bk), ("C_K", Ck), ("D_K", Dk)):
        if not np.all(np.isfinite(m)):
            raise ReconstructionError(f"controller matrix {nm} is not finite; raise the suboptimality")
    exy = np.linalg.eigvals(X @ Y).real
    cond = Conditioning(
        cond_X=float(np.linalg.cond(X)),
        cond_Y=float(np.linalg.cond(Y)),
        cond_I_minus_XY=float(sv[0] / sv[-1]) if sv.size else 1.0,
        max_eig_XY=float(np.max(exy)) if exy.size else 0.0,
        w0=S.w0,
    )
    w0 = S.w0
    Ks = control.ss(Ak * w0, Bk * w0, Ck, Dk, G.dt)
    K = unshift_controller(Ks, G.D22)
    return Reconstruction(Ks, K, cond)


# --------------------------------------------------------------------------------------
# 6. verification
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Verification:
    """Outcome of :func:`verify`: what was measured, up to the first failed check.

    Attributes
    ----------
    spectral_abscissa : float
        Largest real part of the closed-loop poles [rad/s].
    gamma : float or None
        Recomputed H-infinity norm of the closed loop (``None`` if not Hurwitz).
    controller_poles : numpy.ndarray or None
        Poles of ``K`` [rad/s] (read-only; ``None`` if a check before failed).
    fastest_controller_pole : float or None
        Largest ``|pole|`` of ``K`` [rad/s] (``0`` for a static controller).
    failure : str or None
        Message of the failed check (``None``: verified).
    """

    spectral_abscissa: float
    gamma: float | None = None
    controller_poles: np.ndarray | None = None
    fastest_controller_pole: float | None = None
    failure: str | None = None

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return self.failure is None

    @property
    def controller_stable(self) -> bool:
        """All controller poles in the open left half plane (``False`` if not measured)."""
        kp = self.controller_poles
        return kp is not None and bool(kp.size == 0 or np.max(kp.real) < 0)

    def check(self) -> None:
        """Raise :class:`~dostudy.errors.VerificationError` with the failure message, if any."""
        if self.failure is not None:
            raise VerificationError(self.failure)


def verify(G: GeneralizedPlant, K: control.StateSpace, gamma_design: float, options: ResolvedLmiOptions,
           *, raise_on_failure: bool = True) -> Verification:
    """Independent check of ``K`` on the *original* plant: rebuild, Hurwitz test, norm, poles.

    The closed loop ``G.lft(K)`` is rebuilt (``D22`` included), checked Hurwitz, its H-infinity
    norm recomputed by :func:`~dostudy.lti.hinfnorm.hinf_norm` and compared with the design bound;
    then the controller poles are checked against ``require_stable_controller`` and
    ``max_controller_pole``. The checks run in this order and stop at the first failure.

    Parameters
    ----------
    G : GeneralizedPlant
        The original plant.
    K : control.StateSpace
        Controller (``u = K y``).
    gamma_design : float
        Bound the norm must not exceed (times ``1 + verify_rtol``).
    options : ResolvedLmiOptions
    raise_on_failure : bool
        Raise on a failed check (else return the record; :meth:`Verification.check` raises).

    Returns
    -------
    Verification

    Raises
    ------
    VerificationError
        The loop is not well posed, or (with ``raise_on_failure``) a check failed.
    """
    def done(**kw) -> Verification:
        ver = Verification(**kw)
        if raise_on_failure:
            ver.check()
        return ver

    cl = G.lft(K)
    sa = spectral_abscissa(np.asarray(cl.A))
    if not sa < 0:
        return done(spectral_abscissa=sa, failure=(
            f"the rebuilt closed loop is not Hurwitz (spectral abscissa {sa:.3g} rad/s) at "
            f"gamma = {gamma_design:.6g}; raise the suboptimality or the coupling margin"))
    g_ver = hinf_norm(cl)
    if not g_ver <= gamma_design * (1.0 + options.verify_rtol):
        return done(spectral_abscissa=sa, gamma=g_ver, failure=(
            f"verified closed-loop norm {g_ver:.6g} exceeds the solver bound {gamma_design:.6g}; raise the "
            "suboptimality or tighten solver_tol"))
    kp = np.linalg.eigvals(np.asarray(K.A)) if K.nstates else np.array([])
    fastest = float(np.max(np.abs(kp))) if kp.size else 0.0
    measured = dict(spectral_abscissa=sa, gamma=g_ver, controller_poles=readonly_array(kp),
                    fastest_controller_pole=fastest)
    if options.require_stable_controller and kp.size and np.max(kp.real) >= 0:
        return done(**measured, failure=(
            f"the controller has a pole at {kp[np.argmax(kp.real)]:.3g} rad/s (unstable) and "
            "require_stable_controller is set; raise max_suboptimality"))
    mcp = options.max_controller_pole
    if mcp is not None and fastest > mcp:
        return done(**measured, failure=(
            f"fastest controller pole {fastest:.3g} rad/s exceeds max_controller_pole "
            f"{mcp:.3g}; raise max_suboptimality"))
    return done(**measured)

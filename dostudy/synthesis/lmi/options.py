"""Options of :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`: one frozen, validated definition of each.

:class:`LmiOptions` holds every option as the user gives it; ``None`` (and ``"auto"`` for the KKT
solver) mean "the default for this plant". :meth:`LmiOptions.resolve` turns it into a
:class:`ResolvedLmiOptions` for one plant: concrete values chosen by the plant's size
(``large_problem_states``) and regularity (rank of ``D12`` and ``D21``), plus the Clarabel option
dictionaries of the two kinds of conic solves. :func:`make_options` applies keyword overrides to an
options object (the ``**overrides`` of :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from types import MappingProxyType

import numpy as np

from ...errors import InvalidParameterError
from ..plant import GeneralizedPlant

__all__ = [
    "LARGE_PROBLEM_STATES",
    "BACKENDS",
    "SINGULAR_SUBOPTIMALITY",
    "REGULAR_SUBOPTIMALITY",
    "MARGIN_SUBOPTIMALITY",
    "MARGIN_OBJECTIVE_XY",
    "MODES",
    "DESIGN_OBJECTIVES",
    "LmiOptions",
    "ResolvedLmiOptions",
    "OPTION_NAMES",
    "make_options",
    "is_regular",
]

#: State count above which :func:`~dostudy.synthesis.lmi.hinfsyn_lmi` switches to its large-problem
#: defaults.
LARGE_PROBLEM_STATES = 16
#: Default suboptimality of a singular problem (rank-deficient ``D12`` or ``D21``).
SINGULAR_SUBOPTIMALITY = 1e-3
#: Default suboptimality of a regular problem.
REGULAR_SUBOPTIMALITY = 1e-5
#: Default suboptimality of the design objective ``"margin"`` (the objective of a regular problem
#: whose LMI solutions near the optimum are large, e.g. the NSS HDD problem: there no design
#: LMI with bounded ``X, Y`` is strictly feasible much closer to ``gamma_opt``; measured on the
#: NSS problem: largest margin ``e < 0`` at ``1e-4`` and ``3e-4``, ``e = 1.6e-4`` at ``1e-3``).
MARGIN_SUBOPTIMALITY = 1e-3
#: ``"auto"`` picks the design objective ``"margin"`` for a regular problem whose gamma
#: minimization ends with ``max eig(X Y)`` above this value (measured: 6 .. 3e6 on random regular
#: plants of 4 and 24 states, 1.3e11 on the NSS HDD problem). Below it, ``"conditioning"``.
MARGIN_OBJECTIVE_XY = 1e8
#: The synthesis modes.
MODES = ("suboptimal", "fixed", "optimal")
#: The objectives of the fixed-gamma design solve (``"auto"``: chosen after the gamma minimization).
DESIGN_OBJECTIVES = ("auto", "conditioning", "margin")
_DIRECT_SOLVE_METHODS = ("auto", "faer", "qdldl")
#: The conic solvers of the LMIs.
BACKENDS = ("auto", "clarabel", "structured")
#: Clarabel iteration limit of every conic solve (the HDD solves take 30-60 iterations).
_MAX_ITER = 400


def is_regular(G: GeneralizedPlant, rtol: float = 1e-9) -> bool:
    """``D12`` has full column rank and ``D21`` full row rank (a regular H-infinity problem).

    Parameters
    ----------
    G : GeneralizedPlant
        The partitioned plant.
    rtol : float
        A singular value below ``rtol * max(1, sigma_max)`` counts as zero (dimensionless).
    """

    def full(M, k):
        if k == 0:
            return True
        if min(M.shape) < k:
            return False
        sv = np.linalg.svd(M, compute_uv=False)
        return bool(sv[-1] > rtol * max(1.0, sv[0]))

    return full(G.D12, G.nu) and full(G.D21, G.ny)


@dataclass(frozen=True)
class LmiOptions:
    """Options of the LMI synthesis (frozen; validated on construction and on ``dataclasses.replace``).

    Parameters
    ----------
    mode : {"suboptimal", "fixed", "optimal"}, optional
        ``"suboptimal"`` (default without ``gamma``): minimize gamma, then design at
        ``gamma_opt (1 + suboptimality)`` with the conditioning objective;
        ``"fixed"`` (default with ``gamma``): design at the given ``gamma``;
        ``"optimal"``: return the controller of the gamma-minimizing change-of-variables
        LMI itself (ill-conditioned on singular problems; for study only).
    gamma : float, optional
        Design level of the fixed mode (closed-loop H-infinity norm, in the units of ``w -> z``).
    suboptimality : float, optional
        Relative distance of the design level above ``gamma_opt`` (dimensionless). Default
        (``None``): :data:`SINGULAR_SUBOPTIMALITY` (``1e-3``) for a *singular* problem (``D12``
        without full column rank or ``D21`` without full row rank, e.g. the HDD problem, whose
        optimum is only approached with controller poles -> infinity) and
        :data:`REGULAR_SUBOPTIMALITY` (``1e-5``) for a *regular* one (its optimum is attained by
        a well-conditioned controller, so the design can sit much closer to it).
    design_objective : {"auto", "conditioning", "margin"}
        Objective of the fixed-gamma design solve. ``"conditioning"``: minimize ``t`` with
        ``X, Y <= t I`` and the coupling margin ``mu`` (its optimum sits on the boundary of the
        main LMI, at the strictness ``eps``). ``"margin"``: maximize one margin ``e`` of the main
        LMI and of the coupling with ``X, Y <= margin_bound I`` (a central, bounded solution; the
        level counts as infeasible when ``e < strictness``). ``"auto"`` (default): ``"margin"``
        for a regular problem whose gamma minimization ended with ``max eig(X Y) >``
        :data:`MARGIN_OBJECTIVE_XY` (the conditioning solve then stalls: on the NSS HDD problem
        Clarabel stops with ``InsufficientProgress`` at every level up to ``2.6e-3``), else
        ``"conditioning"``. With ``"margin"`` and no ``suboptimality`` given, the ladder starts at
        :data:`MARGIN_SUBOPTIMALITY`.
    margin_bound : float
        ``X, Y <= margin_bound I`` of the objective ``"margin"`` (scaled units).
    stall_levels : int, optional
        End the ladder with a typed :class:`~dostudy.errors.SolverInaccurateError` (saying what
        to change) once the design solves of this many consecutive levels all failed numerically.
        Default ``None``: climb the whole ladder. Not on by default because the premise "a solve
        that stalls at several levels stalls at the next ones too" is false on a case of notebook
        03 (the all-pass Q for the slow nominal model recovers after more than four failed levels);
        on the NSS HDD problem the objective ``"margin"`` removes the failing levels instead.
    max_suboptimality : float
        Upper end of the ladder ``suboptimality * 2^k`` tried when a design attempt fails
        (solver, reconstruction, verification or ``max_controller_pole``).
    frequency_scaling : "auto", float or None
        ``w0`` [rad/s] of ``s -> s / w0``; ``"auto"``: geometric mean of the nonzero
        ``|eig(A)|`` (clipped to ``[1e-6, 1e9]`` rad/s); ``None``: no scaling.
    balance : bool
        Diagonal balancing of the scaled realization.
    rebalance_iterations : int, optional
        Re-solves of the gamma minimization in coordinates balancing the previous
        ``(X, Y)`` (0 disables). Default: 2, or 0 for plants with more than
        ``large_problem_states`` states (each re-solve costs as much as the first).
    coupling_margin : float
        ``mu`` of ``[[X - mu I, I], [I, Y]] >= 0`` in the design solve (scaled units).
    solver_tol : float, optional
        Clarabel ``tol_gap_abs = tol_gap_rel = tol_feas`` of the design solve. Default:
        ``1e-9``, or ``1e-8`` above ``large_problem_states`` states.
    gamma_solver_tol : float, optional
        The same tolerances for the gamma minimization. Default: ``1e-10``, or ``1e-8``
        above ``large_problem_states`` states.
    kkt_regularization : float
        Clarabel ``static_regularization_constant`` of the gamma minimization (the
        solver-internal KKT regularization, not a change of the problem; the default
        ``1e-8`` of Clarabel stalls 0.3 % above the optimum on the HDD problem).
    strictness : float
        Margin ``eps`` of the strict LMIs (``L <= -eps I``), in scaled units.
    verify_rtol : float
        Allowed relative excess of the verified norm over the solver bound (dimensionless).
    max_controller_pole : float, optional
        Largest acceptable ``|pole|`` of ``K`` [rad/s]; a faster design counts as a
        failed attempt. With a limit, each design level is tried with the coupling
        margins ``mu``, ``10 mu``, ``100 mu`` (larger margin, slower poles) before
        the ladder raises gamma.
    require_stable_controller : bool
        Count a controller with a pole in the closed right half plane as a failed
        attempt (the ladder then raises gamma). Off by default: Theorem 1 needs only
        the closed loop to be stable, and near the optimum of the singular HDD problem
        the controller may have one very fast real pole of either sign.
    check_assumptions : bool
        PBH-check stabilizability of ``(A, B2)`` and detectability of ``(C2, A)``.
    direct_solve_method : {"auto", "qdldl", "faer"}
        Clarabel KKT solver: ``"qdldl"``, ``"faer"`` (supernodal: faster on large plants,
        but on the HDD problem its first design attempt fails more often), or ``"auto"``
        (default): ``"qdldl"`` up to ``large_problem_states`` states, ``"faer"`` above.
    solver_threads : int
        Clarabel ``max_threads`` (for ``"faer"``).
    backend : {"auto", "clarabel", "structured"}
        Who solves the LMIs. ``"clarabel"``: Clarabel through cvxpy (the reference route; the
        paper's HDD results are computed with it). ``"structured"``: this project's
        structure-exploiting interior-point method (:mod:`.ipm`, :mod:`.structured`), which forms
        the Newton system from Kronecker products of the congruence terms instead of treating
        the LMIs as dense conic constraints, and designs in two solves (``X, Y``, then the
        controller variables); not with mode ``"optimal"``. ``"auto"`` (default): ``"clarabel"``
        up to ``large_problem_states`` states, ``"structured"`` above.
    time_limit : float
        Wall-time limit of one conic solve [s] (Clarabel's ``time_limit`` setting, or the
        structured solver's), besides the iteration limit; the guarded child of
        :func:`~dostudy.synthesis.hinfsyn` bounds the whole run.
    large_problem_states : int
        State count above which the size-dependent defaults above switch to their
        large-problem values (default :data:`LARGE_PROBLEM_STATES`). The cost of one
        interior-point iteration grows like ``n^6`` (Clarabel factors the dense Hessian
        block of each PSD cone, of dimension ``k (k + 1) / 2`` for a ``k x k`` LMI).

    Raises
    ------
    InvalidParameterError
        A value is out of range, or ``mode`` and ``gamma`` do not fit together.
    """

    mode: str | None = None
    gamma: float | None = None
    suboptimality: float | None = None
    design_objective: str = "auto"
    margin_bound: float = 1e6
    stall_levels: int | None = None
    max_suboptimality: float = 0.1
    frequency_scaling: str | float | None = "auto"
    balance: bool = True
    rebalance_iterations: int | None = None
    coupling_margin: float = 1e-3
    solver_tol: float | None = None
    gamma_solver_tol: float | None = None
    kkt_regularization: float = 1e-12
    strictness: float = 1e-9
    verify_rtol: float = 1e-6
    max_controller_pole: float | None = None
    require_stable_controller: bool = False
    check_assumptions: bool = True
    direct_solve_method: str = "auto"
    solver_threads: int = 1
    backend: str = "auto"
    time_limit: float = 300.0
    large_problem_states: int = LARGE_PROBLEM_STATES

    def __post_init__(self) -> None:
        # every check that does not need the plant; the messages are those of the former
        # keyword interface of hinfsyn_lmi
        mode = self.effective_mode
        if mode not in MODES:
            raise InvalidParameterError(f"mode must be one of {MODES}, got {mode!r}")
        if mode == "fixed":
            if self.gamma is None or not (math.isfinite(self.gamma) and self.gamma > 0):
                raise InvalidParameterError(f"mode 'fixed' needs a finite gamma > 0, got {self.gamma!r}")
        elif self.gamma is not None:
            raise InvalidParameterError(f"gamma is only used with mode='fixed' (mode={mode!r})")
        lps = self.large_problem_states
        if int(lps) != lps or lps < 0:
            raise InvalidParameterError(f"large_problem_states must be an integer >= 0, got {lps!r}")
        for nm, lo in (("suboptimality", 0.0), ("max_suboptimality", 0.0), ("coupling_margin", 0.0),
                       ("strictness", 0.0), ("verify_rtol", 0.0)):
            v = getattr(self, nm)
            if v is not None and not (math.isfinite(v) and v >= lo):
                raise InvalidParameterError(f"{nm} must be finite and >= {lo}, got {v!r}")
        if mode == "suboptimal" and self.suboptimality is not None and self.suboptimality <= 0:
            raise InvalidParameterError("suboptimality must be > 0 in mode 'suboptimal' (use mode='optimal')")
        for nm in ("solver_tol", "gamma_solver_tol", "kkt_regularization"):
            v = getattr(self, nm)
            if v is not None and not (0 < v < 1e-2):
                raise InvalidParameterError(f"{nm} must be in (0, 1e-2), got {v!r}")
        ri = self.rebalance_iterations
        if ri is not None:
            if int(ri) != ri:
                raise InvalidParameterError(f"rebalance_iterations must be an integer, got {ri!r}")
            if ri < 0:
                raise InvalidParameterError("rebalance_iterations must be >= 0")
        if self.design_objective not in DESIGN_OBJECTIVES:
            raise InvalidParameterError(
                f"design_objective must be one of {DESIGN_OBJECTIVES}, got {self.design_objective!r}")
        sl = self.stall_levels
        if sl is not None and (int(sl) != sl or sl < 1):
            raise InvalidParameterError(f"stall_levels must be an integer >= 1 or None, got {sl!r}")
        mb = self.margin_bound
        if not (isinstance(mb, (int, float)) and math.isfinite(mb) and mb > 1.0):
            raise InvalidParameterError(
                f"margin_bound must be a finite number > 1 (scaled units), got {mb!r}")
        if self.direct_solve_method not in _DIRECT_SOLVE_METHODS:
            raise InvalidParameterError(
                f"direct_solve_method must be 'auto', 'faer' or 'qdldl', got {self.direct_solve_method!r}"
            )
        if self.backend not in BACKENDS:
            raise InvalidParameterError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        if self.backend == "structured" and mode == "optimal":
            raise InvalidParameterError("mode 'optimal' needs backend 'clarabel' (the structured backend "
                                        "designs in two solves and has no joint gamma minimization)")
        if not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise InvalidParameterError(f"time_limit must be finite and > 0 [s], got {self.time_limit!r}")
        if int(self.solver_threads) < 1:
            raise InvalidParameterError(f"solver_threads must be >= 1, got {self.solver_threads!r}")
        fs = self.frequency_scaling
        if isinstance(fs, str):
            if fs != "auto":
                raise InvalidParameterError(f"frequency_scaling must be 'auto', a float or None, got {fs!r}")
        elif fs is not None and fs is not False:
            try:
                w0 = float(fs)
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    f"frequency_scaling must be 'auto', a float or None, got {fs!r}"
                ) from None
            if not (math.isfinite(w0) and w0 > 0):
                raise InvalidParameterError(f"frequency_scaling must be > 0 [rad/s], got {fs!r}")
        mcp = self.max_controller_pole
        if mcp is not None and not mcp > 0:  # NaN would silently disable the limit
            raise InvalidParameterError(f"max_controller_pole must be > 0 [rad/s] or None, got {mcp!r}")

    @property
    def effective_mode(self) -> str:
        """``mode``, or the mode implied by ``gamma`` when ``mode`` is ``None``."""
        if self.mode is None:
            return "fixed" if self.gamma is not None else "suboptimal"
        return self.mode

    def resolve(self, G: GeneralizedPlant) -> ResolvedLmiOptions:
        """Concrete options for the plant ``G``: the size- and regularity-dependent defaults filled in.

        Parameters
        ----------
        G : GeneralizedPlant
            The plant the synthesis runs on.

        Returns
        -------
        ResolvedLmiOptions
            Every ``None`` / ``"auto"`` replaced by its value for ``G``. Values given explicitly
            are kept, so resolving a :class:`ResolvedLmiOptions` again keeps its values.
        """
        large = G.n > self.large_problem_states
        regular = is_regular(G)
        given = {f.name: getattr(self, f.name) for f in fields(LmiOptions)}
        pick = {
            "mode": self.effective_mode,
            "suboptimality": REGULAR_SUBOPTIMALITY if regular else SINGULAR_SUBOPTIMALITY,
            "rebalance_iterations": 0 if large else 2,
            "solver_tol": 1e-8 if large else 1e-9,
            "gamma_solver_tol": 1e-8 if large else 1e-10,
        }
        for nm, default in pick.items():
            if nm == "mode" or given[nm] is None:
                given[nm] = default
        if given["direct_solve_method"] == "auto":
            given["direct_solve_method"] = "faer" if large else "qdldl"
        if given["backend"] == "auto":
            given["backend"] = "structured" if large and given["mode"] != "optimal" else "clarabel"
        given["solver_threads"] = int(given["solver_threads"])
        return ResolvedLmiOptions(**given, regular=regular, large_problem=large,
                                  suboptimality_given=self.suboptimality is not None)


#: The option names (the keywords accepted by :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`).
OPTION_NAMES = tuple(f.name for f in fields(LmiOptions))


@dataclass(frozen=True)
class ResolvedLmiOptions(LmiOptions):
    """:class:`LmiOptions` with concrete values for one plant (see :meth:`LmiOptions.resolve`).

    Attributes
    ----------
    regular : bool
        ``D12`` has full column rank and ``D21`` full row rank (:func:`is_regular`).
    large_problem : bool
        The plant has more than ``large_problem_states`` states.
    suboptimality_given : bool
        ``suboptimality`` was given (not a default): the objective ``"margin"`` keeps it.
    """

    regular: bool = False
    large_problem: bool = False
    suboptimality_given: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        unresolved = [nm for nm in ("mode", "suboptimality", "rebalance_iterations", "solver_tol",
                                    "gamma_solver_tol") if getattr(self, nm) is None]
        if self.direct_solve_method == "auto":
            unresolved.append("direct_solve_method")
        if self.backend == "auto":
            unresolved.append("backend")
        if unresolved:
            raise InvalidParameterError(
                f"resolved options need concrete values, got None/'auto' for {', '.join(unresolved)}; "
                "build them with LmiOptions.resolve(G)"
            )

    @property
    def gamma_solver_options(self) -> MappingProxyType:
        """Clarabel options of the gamma minimizations (read-only; explicit tolerances)."""
        return MappingProxyType(dict(
            tol_gap_abs=self.gamma_solver_tol, tol_gap_rel=self.gamma_solver_tol,
            tol_feas=self.gamma_solver_tol, max_iter=_MAX_ITER,
            static_regularization_constant=self.kkt_regularization,
            direct_solve_method=self.direct_solve_method, max_threads=self.solver_threads,
            time_limit=self.time_limit,
        ))

    @property
    def design_solver_options(self) -> MappingProxyType:
        """Clarabel options of the fixed-gamma design solves (read-only; Clarabel's own KKT
        regularization, which the design solve does not need changed)."""
        return MappingProxyType(dict(
            tol_gap_abs=self.solver_tol, tol_gap_rel=self.solver_tol, tol_feas=self.solver_tol,
            max_iter=_MAX_ITER, direct_solve_method=self.direct_solve_method,
            max_threads=self.solver_threads, time_limit=self.time_limit,
        ))


def make_options(options: LmiOptions | None = None, /, **overrides) -> LmiOptions:
    """An options object with keyword overrides applied (``dataclasses.replace``, re-validated).

    Parameters
    ----------
    options : LmiOptions, optional
        Base options (default ``LmiOptions()``).
    **overrides
        Field names of :class:`LmiOptions` and their values.

    Returns
    -------
    LmiOptions

    Raises
    ------
    InvalidParameterError
        ``options`` is not an :class:`LmiOptions`, a keyword is not an option name (the message
        names it and lists the valid ones), or a value is invalid.
    """
    if options is None:
        options = LmiOptions()
    elif not isinstance(options, LmiOptions):
        raise InvalidParameterError(f"options must be an LmiOptions, got {type(options).__name__}")
    unknown = sorted(set(overrides) - set(OPTION_NAMES))
    if unknown:
        raise InvalidParameterError(
            f"unknown LMI synthesis option(s) {', '.join(map(repr, unknown))}; "
            f"valid options: {', '.join(OPTION_NAMES)}"
        )
    return replace(options, **overrides) if overrides else options

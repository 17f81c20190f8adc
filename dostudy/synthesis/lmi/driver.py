"""The driver :func:`hinfsyn_lmi`: the stages of :mod:`.stages` in order, and the result."""

from __future__ import annotations

import math
import time
from dataclasses import replace

from ...errors import SynthesisError
from ..plant import GeneralizedPlant
from .ladder import AttemptOutcome, design_attempt, design_schedule, ladder_exhausted, stalled
from .options import LmiOptions, ResolvedLmiOptions, make_options
from .result import Attempt, HinfSynResult, SynthesisDiagnostics
from .stages import GammaMinimization, choose_design_objective, minimize_gamma, partition, scale

__all__ = ["hinfsyn_lmi", "run_ladder", "conditioning_fallback"]


def hinfsyn_lmi(P, nmeas: int | None = None, ncon: int | None = None, *,
                options: LmiOptions | None = None, **overrides) -> HinfSynResult:
    """H-infinity output-feedback controller of a continuous-time generalized plant, by LMIs.

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        Generalized plant; a StateSpace needs ``nmeas`` and ``ncon`` (last outputs /
        inputs are ``y`` / ``u``, as in ``control.hinfsyn``).
    nmeas, ncon : int, optional
        Numbers of measurements and controls (ignored for a GeneralizedPlant).
    options : LmiOptions, optional
        The synthesis options (default ``LmiOptions()``); every option is documented there.
    **overrides
        Field names of :class:`~.options.LmiOptions` (``gamma``, ``suboptimality``,
        ``require_stable_controller``, ...), applied to ``options`` with ``dataclasses.replace``.

    Returns
    -------
    HinfSynResult
        Verified: ``gamma`` is the recomputed norm of ``G.lft(K)`` of the original plant and
        ``gamma <= gamma_solver (1 + verify_rtol)``.

    Raises
    ------
    InvalidParameterError
        An unknown option name (the message lists the valid ones) or an invalid value.
    NotStabilizableError
        ``(A, B2)`` not stabilizable or ``(C2, A)`` not detectable.
    InfeasibleError
        The LMIs are infeasible (at the fixed ``gamma``: raise it).
    SolverInaccurateError
        The gamma minimization failed numerically (try ``frequency_scaling``, ``balance``).
        Also when the design solve failed numerically at ``STALLED_LEVELS`` (4) consecutive levels
        (the message says what to change, e.g. ``design_objective='margin'``).
    ReconstructionError, VerificationError
        No design attempt produced a verified controller (raise ``suboptimality`` /
        ``max_suboptimality`` or the fixed ``gamma``).

    Examples
    --------
    >>> import control
    >>> from dostudy.synthesis.lmi import hinfsyn_lmi
    >>> # x' = -x + w + u, z = [x; u], y = x + w (regular: D12 = [0; 1], D21 = 1)
    >>> G = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    >>> r = hinfsyn_lmi(G, 1, 1, suboptimality=1e-3)
    >>> round(r.gamma_opt, 4), bool(r.gamma <= r.gamma_solver * (1 + 1e-6))
    (0.7071, True)
    """
    t_start = time.perf_counter()
    requested = make_options(options, **overrides)
    G = partition(P, nmeas, ncon, requested)
    opts = requested.resolve(G)
    S = scale(G, opts)
    gmin = minimize_gamma(S, opts)
    chosen = choose_design_objective(gmin, opts)
    return run_ladder(G, chosen, gmin, design_attempt, t_start, fallback=conditioning_fallback(opts, chosen))


def conditioning_fallback(resolved: ResolvedLmiOptions,
                          chosen: ResolvedLmiOptions) -> ResolvedLmiOptions | None:
    """The options of the conditioning ladder that replaces an automatically chosen ``"margin"``
    ladder whose first level has no bounded strictly feasible point (``None`` when the objective was
    not chosen automatically or is not ``"margin"``).

    ``max eig(X Y)`` of the gamma minimization is large for two kinds of regular problem: those whose
    near-optimal ``X, Y`` are large but bounded (the NSS HDD problem: the margin objective solves at
    its first level) and those whose ``X, Y`` are large *because* the level is close to the optimum
    (slow weight poles: the MIT example of RobustAndOptimalControl.jl, the quadruple tank). For the
    second kind the margin LMI is infeasible with ``X, Y <= margin_bound I`` at ``1e-3`` above
    ``gamma_opt`` and the margin ladder climbs to ``1e-2`` (measured: verified gamma +0.28 % / +0.52 %
    over the best known), while the conditioning ladder from the regular suboptimality solves close
    to the optimum (+0.011 % / +0.13 %). The fallback keeps the first kind on its margin ladder.
    """
    if resolved.design_objective != "auto" or chosen.design_objective != "margin":
        return None
    return replace(chosen, design_objective="conditioning", suboptimality=resolved.suboptimality)


def run_ladder(G: GeneralizedPlant, opts: ResolvedLmiOptions, gmin: GammaMinimization, attempt,
               t_start: float, *, w0: float | None = None, recorded_options: ResolvedLmiOptions | None = None,
               extra_fields=None, fallback: ResolvedLmiOptions | None = None) -> HinfSynResult:
    """The design ladder of both routes: ``attempt`` at each ``(gamma, mu)`` until one passes.

    Parameters
    ----------
    attempt : callable
        ``attempt(G, S, gamma_design, mu, opts) -> AttemptOutcome`` (:func:`~.ladder.design_attempt`,
        or the discrete route's).
    w0, recorded_options, extra_fields :
        What the result records: the frequency scaling (default that of ``gmin.plant``), the
        options that ran (default ``opts``), and ``extra_fields(verification) -> dict`` of further
        :class:`HinfSynResult` fields (the discrete route's ``dt`` and unit-circle measures).
    fallback : ResolvedLmiOptions, optional
        The ladder that replaces this one when its first attempt is an infeasible ``"margin"`` solve
        (:func:`conditioning_fallback`); the result records the options that produced it.

    Raises
    ------
    SynthesisError
        The last attempt's error (outside mode ``"suboptimal"`` the first), the early stop of
        ``stall_levels``, or :func:`~.ladder.ladder_exhausted`.
    """
    attempts: list[Attempt] = []
    last_error: SynthesisError | None = None
    schedule = list(design_schedule(gmin.gamma_opt, opts))
    while schedule:
        gamma_design, mu = schedule.pop(0)
        outcome = attempt(G, gmin.plant, gamma_design, mu, opts)
        attempts.append(outcome.attempt)
        if outcome.succeeded:
            return _result(G, opts, gmin, attempts, outcome, t_start, w0=w0,
                           recorded_options=recorded_options, extra_fields=extra_fields)
        last_error = outcome.error
        if fallback is not None and len(attempts) == 1 and _margin_infeasible(outcome):
            # the automatically chosen margin objective has no bounded solution at its first level:
            # the conditioning ladder from the regular start instead (conditioning_fallback)
            opts, fallback = fallback, None
            schedule = list(design_schedule(gmin.gamma_opt, opts))
            continue
        if opts.mode != "suboptimal":  # only the ladder of the suboptimal mode has a next level
            raise last_error
        stop = stalled(attempts, opts)
        if stop is not None:
            raise stop
    assert last_error is not None
    raise ladder_exhausted(last_error, gmin.gamma_opt, opts)


def _margin_infeasible(outcome) -> bool:
    """The attempt's margin solve was decided, but without a strictly feasible bounded point."""
    sol = outcome.solution
    return sol is not None and sol.margin is not None and sol.X is not None and not sol.solved


def _result(G: GeneralizedPlant, opts: ResolvedLmiOptions, gmin: GammaMinimization, attempts: list[Attempt],
            outcome: AttemptOutcome, t_start: float, *, w0: float | None = None,
            recorded_options: ResolvedLmiOptions | None = None, extra_fields=None) -> HinfSynResult:
    """The result of the successful attempt ``outcome`` and the diagnostics of the whole run."""
    sol, recon, ver = outcome.solution, outcome.reconstruction, outcome.verification
    # accumulated in the order of the solves (gamma minimization first), as the solver ran them
    solve_time = gmin.solve_time
    for a in attempts:
        st = a.solve_time if a.solve_time is not None else 0.0
        solve_time += st if math.isfinite(st) else 0.0
    diagnostics = SynthesisDiagnostics(
        n=G.n, nw=G.nw, nu=G.nu, nz=G.nz, ny=G.ny, mode=opts.mode, attempts=tuple(attempts),
        suboptimality=opts.suboptimality, regular=opts.regular, large_problem=opts.large_problem,
        rebalance_iterations=opts.rebalance_iterations, w0=gmin.plant.w0 if w0 is None else w0,
        gamma_minimization=gmin.steps, z_scaling=gmin.plant.z_scaling,
        controller_poles=ver.controller_poles, controller_stable=ver.controller_stable,
        solver="STRUCTURED_IPM" if opts.backend == "structured" else "CLARABEL",
        design_options=opts.design_solver_options, gamma_options=opts.gamma_solver_options,
        options=opts if recorded_options is None else recorded_options,
    )
    return HinfSynResult(
        K=recon.K,
        K_shifted=recon.K_shifted,
        gamma=float(ver.gamma),
        gamma_solver=float(sol.gamma),
        # mode "optimal" minimizes gamma in the design LMI itself
        gamma_opt=float(gmin.gamma_opt) if opts.mode != "optimal" else float(sol.gamma),
        status=sol.outcome.status,
        solve_time=float(solve_time),
        total_time=time.perf_counter() - t_start,
        closed_loop_spectral_abscissa=float(ver.spectral_abscissa),
        fastest_controller_pole=ver.fastest_controller_pole,
        conditioning=recon.conditioning,
        diagnostics=diagnostics,
        **({} if extra_fields is None else extra_fields(ver)),
    )

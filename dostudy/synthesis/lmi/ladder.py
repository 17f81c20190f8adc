"""The design ladder: which ``(gamma, mu)`` the design attempts try, and one attempt.

In mode ``"suboptimal"`` a failed attempt (solver, reconstruction, verification or a pole limit)
moves on to the next level; a controller is never returned unverified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import SolverInaccurateError, SynthesisError
from ..plant import GeneralizedPlant
from .lmis import ScaledPlant
from .options import ResolvedLmiOptions
from .result import Attempt, readonly_mapping
from .stages import DesignSolution, Reconstruction, Verification, design_solve, reconstruct, verify

__all__ = ["design_schedule", "design_attempt", "ladder_exhausted", "stalled", "AttemptOutcome",
           "STALLED_LEVELS"]

#: Consecutive design levels whose solve failed with every Clarabel option set (status
#: ``"solver_error"``) after which the ladder stops: the next level is bound to fail the same way.
#: Measured: the HDD problem with W1 at 1010 Hz recovers after 2 such levels (0.1 %, 0.2 %; the
#: third, 0.4 %, passes); the NSS problem with the conditioning objective failed 8 levels in a row.
STALLED_LEVELS = 4


def design_schedule(gamma_opt: float, options: ResolvedLmiOptions) -> tuple[tuple[float, float], ...]:
    """The ``(gamma_design, coupling_margin)`` pairs the design attempts try, in order.

    Mode ``"fixed"``: the given ``gamma``; ``"optimal"``: ``nan`` (gamma is minimized); mode
    ``"suboptimal"``: the ladder ``gamma_opt (1 + s)``, ``s = suboptimality * 2^k <=
    max_suboptimality``. With a pole limit (``max_controller_pole`` or
    ``require_stable_controller``) each level is tried with the margins ``mu``, ``10 mu``,
    ``100 mu``: a larger margin gives slower controller poles at the same gamma. The design
    objective ``"margin"`` maximizes its own coupling margin: one solve per level, ``mu = 0``.
    """
    if options.mode == "fixed":
        levels = [float(options.gamma)]
    elif options.mode == "optimal":
        levels = [math.nan]
    else:
        levels = []
        s = options.suboptimality
        while s <= options.max_suboptimality * (1 + 1e-12):
            levels.append(gamma_opt * (1.0 + s))
            s *= 2.0
        if not levels:
            levels = [gamma_opt * (1.0 + options.suboptimality)]
    if options.design_objective == "margin":
        # the maximized margin e is the coupling margin as well: no fixed mu, one solve per level
        return tuple((g, 0.0) for g in levels)
    limited = options.max_controller_pole is not None or options.require_stable_controller
    mu0 = options.coupling_margin
    mus = [mu0 * 10.0**k for k in range(3)] if limited else [mu0]
    return tuple((g, m) for g in levels for m in mus)


@dataclass(frozen=True)
class AttemptOutcome:
    """Outcome of :func:`design_attempt`.

    Attributes
    ----------
    attempt : Attempt
        The diagnostics record.
    solution, reconstruction, verification : optional
        The stage records (all set when the attempt succeeded).
    error : SynthesisError or None
        Why the attempt failed.
    """

    attempt: Attempt
    solution: DesignSolution | None = None
    reconstruction: Reconstruction | None = None
    verification: Verification | None = None
    error: SynthesisError | None = None

    @property
    def succeeded(self) -> bool:
        """A verified controller came out."""
        return self.error is None


def design_attempt(G: GeneralizedPlant, S: ScaledPlant, gamma_design: float, coupling_margin: float,
                   options: ResolvedLmiOptions) -> AttemptOutcome:
    """:func:`design_solve` -> :func:`reconstruct` -> :func:`verify` at one ``(gamma, mu)``.

    A :class:`~dostudy.errors.SynthesisError` of any stage ends the attempt (returned, not
    raised); the :class:`Attempt` record holds what was reached.
    """
    rec: dict = {"gamma_design": gamma_design, "coupling_margin": coupling_margin}
    sol = recon = ver = None
    try:
        sol = design_solve(S, gamma_design, coupling_margin, options, raise_on_failure=False)
        out = sol.outcome
        rec.update(status=out.status, iterations=out.iterations, options=readonly_mapping(out.options),
                   failed_tries=out.failed_tries, solve_time=out.solve_time,
                   objective=options.design_objective, margin=sol.margin)
        sol.check()
        rec["gamma_design"] = sol.gamma
        recon = reconstruct(S, sol, G)
        ver = verify(G, recon.K, sol.gamma, options, raise_on_failure=False)
        rec.update(gamma_verified=ver.gamma, fastest_controller_pole=ver.fastest_controller_pole)
        ver.check()
    except SynthesisError as exc:
        rec["error"] = f"{type(exc).__name__}: {exc}"
        return AttemptOutcome(Attempt(**rec), sol, recon, ver, exc)
    return AttemptOutcome(Attempt(**rec), sol, recon, ver)


def ladder_exhausted(last_error: SynthesisError, gamma_opt: float,
                     options: ResolvedLmiOptions) -> SynthesisError:
    """The error to raise when no attempt of the ladder passed (same type as the last failure)."""
    msg = (
        f"no verified controller for suboptimality {options.suboptimality:g} .. "
        f"{options.max_suboptimality:g} above gamma_opt = {gamma_opt:.6g}; last attempt: {last_error}"
    )
    return type(last_error)(msg)


def stalled(attempts, options: ResolvedLmiOptions) -> SolverInaccurateError | None:
    """The error that ends the ladder when every design solve of the last ``options.stall_levels``
    levels failed numerically (every Clarabel option set, status ``"solver_error"``), else ``None``
    (never with ``stall_levels=None``, the default; :data:`STALLED_LEVELS` is the value measured on
    the NSS problem).

    A solve that stalls at several levels in a row stalls at the next ones too (on the NSS HDD
    problem the conditioning objective failed at eight levels from ``1e-5`` to ``1.3e-3`` before
    one inaccurate solve at ``2.6e-3``): the message says what to change instead of climbing further.
    """
    # the trailing run of numerically failed attempts, by design level (a level may be tried with
    # several coupling margins)
    run: list[float] = []
    for a in reversed(attempts):
        if a.status != "solver_error":
            break
        if not run or a.gamma_design != run[-1]:
            run.append(a.gamma_design)
    limit = options.stall_levels
    if limit is None or len(run) < limit:
        return None
    levels = ", ".join(f"{g:.6g}" for g in reversed(run[:limit]))
    hint = ("try design_objective='margin' (a bounded, central design LMI) or a larger suboptimality"
            if options.design_objective != "margin" else
            "try a larger suboptimality, margin_bound or solver_tol")
    return SolverInaccurateError(
        f"the design solve failed numerically at {limit} consecutive levels (gamma = {levels}; "
        f"objective {options.design_objective!r}, every Clarabel option set): higher levels are bound to "
        f"fail the same way; {hint}")

"""The design ladder: which ``(gamma, mu)`` the design attempts try, and one attempt.

In mode ``"suboptimal"`` a failed attempt (solver, reconstruction, verification or a pole limit)
moves on to the next level; a controller is never returned unverified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import SynthesisError
from ..plant import GeneralizedPlant
from .lmis import ScaledPlant
from .options import ResolvedLmiOptions
from .result import Attempt, readonly_mapping
from .stages import DesignSolution, Reconstruction, Verification, design_solve, reconstruct, verify

__all__ = ["design_schedule", "design_attempt", "ladder_exhausted", "AttemptOutcome"]


def design_schedule(gamma_opt: float, options: ResolvedLmiOptions) -> tuple[tuple[float, float], ...]:
    """The ``(gamma_design, coupling_margin)`` pairs the design attempts try, in order.

    Mode ``"fixed"``: the given ``gamma``; ``"optimal"``: ``nan`` (gamma is minimized); mode
    ``"suboptimal"``: the ladder ``gamma_opt (1 + s)``, ``s = suboptimality * 2^k <=
    max_suboptimality``. With a pole limit (``max_controller_pole`` or
    ``require_stable_controller``) each level is tried with the margins ``mu``, ``10 mu``,
    ``100 mu``: a larger margin gives slower controller poles at the same gamma.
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
                   failed_tries=out.failed_tries, solve_time=out.solve_time)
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

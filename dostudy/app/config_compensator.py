"""The ``[compensator]`` section of a design configuration (eqs. 19-20, 23).

Private helper of :mod:`dostudy.app.config` (split off to keep that module short).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .tables import Table

__all__ = ["COMPENSATOR_MODES", "CompensatorConfig", "compensator_section"]

COMPENSATOR_MODES = ("auto", "search", "fixed", "none")


@dataclass(frozen=True)
class CompensatorConfig:
    """The optional ``[compensator]`` section (eqs. 19-20, 23).

    Attributes
    ----------
    mode : {"auto", "search", "fixed", "none"}
        ``"auto"``: the eq. (23) search when the Table 3 row needs a compensator (a strictly
        proper ``P_n`` in continuous time), none otherwise (in ``z`` a delay makes the DO causal).
    alpha, tau_bounds_hz, zeta_bounds, n_tau, n_zeta, n_starts, local_maxfev, metric_loop
        The search (:func:`~dostudy.do.metric.optimize_compensator`); ``tau_bounds_hz`` [Hz];
        ``metric_loop`` ``"total"`` (the outer controller and the DO with the plant) or ``"do"``.
    real_poles_hz, complex_poles
        ``mode = "fixed"``: first-order poles [Hz] and ``(frequency [Hz], damping)`` pairs.
    """

    mode: str = "auto"
    alpha: float = 0.5
    tau_bounds_hz: tuple[float, float] = (1.0e3, 2.0e5)
    zeta_bounds: tuple[float, float] = (0.05, 1.0)
    n_tau: int = 12
    n_zeta: int = 6
    n_starts: int = 2
    local_maxfev: int = 60
    metric_loop: str = "total"
    real_poles_hz: tuple[float, ...] = ()
    complex_poles: tuple[tuple[float, float], ...] = ()


def compensator_section(t: Table) -> CompensatorConfig:
    mode = t.choice("mode", COMPENSATOR_MODES, "auto")
    search = ("alpha", "tau_bounds_hz", "zeta_bounds", "n_tau", "n_zeta", "n_starts", "local_maxfev",
              "metric_loop")
    if mode == "fixed":
        t.only(("mode", "real_poles_hz", "complex_poles"), "mode = 'fixed'")
        reals = t.numbers("real_poles_hz", [], nonempty=False)
        for i, r in enumerate(reals):
            if r <= 0:
                t.fail(f"{t.field('real_poles_hz')}[{i}] must be > 0 Hz, got {r:g}")
        raw = t.raw.get("complex_poles", [])
        pairs = []
        if not isinstance(raw, list):
            t.fail(f"{t.field('complex_poles')} must be a list of [frequency_hz, damping] pairs, got {raw!r}")
        for j, p in enumerate(raw):
            ok = isinstance(p, list) and len(p) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0
                for x in p)
            if not ok:
                t.fail(f"{t.field('complex_poles')}[{j}] must be [frequency_hz > 0, damping > 0], got {p!r}")
            pairs.append((float(p[0]), float(p[1])))
        if not reals and not pairs:
            t.fail(f"[{t.section}] mode = 'fixed' needs real_poles_hz or complex_poles")
        return CompensatorConfig(mode=mode, real_poles_hz=reals, complex_poles=tuple(pairs))
    if mode == "none":
        t.only(("mode",), "mode = 'none'")
        return CompensatorConfig(mode=mode)
    t.only(("mode", *search), f"mode = {mode!r}")
    alpha = t.number("alpha", 0.5)
    if not 0.0 <= alpha <= 1.0:
        t.fail(f"{t.field('alpha')} must lie in [0, 1] (eq. 22), got {alpha:g}")
    return CompensatorConfig(
        mode=mode, alpha=alpha, tau_bounds_hz=t.pair("tau_bounds_hz", (1.0e3, 2.0e5)),
        zeta_bounds=t.pair("zeta_bounds", (0.05, 1.0)), n_tau=t.integer("n_tau", 12),
        n_zeta=t.integer("n_zeta", 6), n_starts=t.integer("n_starts", 2),
        local_maxfev=t.integer("local_maxfev", 60),
        metric_loop=t.choice("metric_loop", ("total", "do"), "total"),
    )

"""Trial and error made explicit: the conventional DO's stability limit and the baseline Q bandwidth rules."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..do.conventional import conventional_do
from ..errors import InvalidParameterError
from ..validation import check_positive
from .loop import servo_loop

__all__ = ["BASELINE_RULES", "baseline_bandwidth", "StabilityLimit", "conventional_do_stability_limit"]


#: Rules for the baseline Q bandwidth (interpretation (c)).
BASELINE_RULES = ("w1_cutoff", "outer_crossover", "half_stability_limit")


def baseline_bandwidth(
    rule: str = "w1_cutoff",
    *,
    w1_cutoff_hz: float = 1000.0,
    outer_crossover_hz: float = 960.0,
    stability_limit_hz: float | None = None,
) -> float:
    """Bandwidth [Hz] of the baseline conventional Q by a stated rule.

    Rules
    -----
    ``"w1_cutoff"`` (default)
        The cutoff of ``W1^-1`` (1 kHz, Table 2): the conventional DO then aims at the same
        disturbance-rejection band as the proposed design, which makes the comparison fair.
    ``"outer_crossover"``
        The outer-loop crossover (960 Hz).
    ``"half_stability_limit"``
        Half of the bandwidth at which the real loop becomes unstable (a factor-2 safety
        margin, the typical outcome of trial-and-error tuning); needs ``stability_limit_hz``.
    """
    if rule == "w1_cutoff":
        return check_positive("w1_cutoff_hz", w1_cutoff_hz)
    if rule == "outer_crossover":
        return check_positive("outer_crossover_hz", outer_crossover_hz)
    if rule == "half_stability_limit":
        if stability_limit_hz is None:
            raise InvalidParameterError("rule 'half_stability_limit' needs stability_limit_hz")
        return 0.5 * check_positive("stability_limit_hz", stability_limit_hz)
    raise InvalidParameterError(f"unknown baseline rule {rule!r}; use one of {BASELINE_RULES}")


@dataclass(frozen=True)
class StabilityLimit:
    """Bandwidth of the conventional Q above which the real loop is unstable.

    Attributes
    ----------
    limit_hz : float
        Best estimate (midpoint of the bracket) [Hz].
    stable_hz, unstable_hz : float
        Bracket: the loop is stable at ``stable_hz`` and unstable at ``unstable_hz`` [Hz].
    spectral_abscissa : tuple of float
        ``max Re(pole)`` [rad/s] at the two ends of the bracket.
    iterations : int
    """

    limit_hz: float
    stable_hz: float
    unstable_hz: float
    spectral_abscissa: tuple
    iterations: int


def conventional_do_stability_limit(
    P_n,
    P_id,
    C,
    *,
    order: int | None = None,
    family: str = "butterworth",
    damping: float | None = None,
    structure: str = "parallel",
    f_lo_hz: float = 10.0,
    f_hi_hz: float = 1.0e5,
    n_scan: int = 41,
    rtol: float = 1e-4,
    max_iter: int = 100,
) -> StabilityLimit:
    """Find by bisection the Q bandwidth where the loop with ``P_id`` first becomes unstable.

    A logarithmic scan of ``n_scan`` bandwidths in ``[f_lo_hz, f_hi_hz]`` finds the first
    stable-to-unstable transition; bisection (in log frequency) then narrows the bracket to
    ``rtol``.  Stability is that of the full interconnection (:func:`dostudy.servo.loop.servo_loop`).

    Raises
    ------
    InvalidParameterError
        Bad range, or the loop is already unstable at ``f_lo_hz``, or stays stable up to
        ``f_hi_hz`` (then widen the range).

    Examples
    --------
    The HDD loop with the 960 Hz outer controller of Section 4:

    >>> from dostudy.models import hdd_models
    >>> from dostudy.servo.limits import conventional_do_stability_limit
    >>> from dostudy.servo.outer import outer_loop
    >>> m = hdd_models()
    >>> C = outer_loop(m.P_n, m.P_id, crossover_hz=960.0).C
    >>> lim = conventional_do_stability_limit(m.P_n, m.P_id, C)
    >>> round(lim.limit_hz, -1), bool(lim.stable_hz < lim.limit_hz < lim.unstable_hz)
    (2550.0, True)
    """
    lo = check_positive("f_lo_hz", f_lo_hz)
    hi = check_positive("f_hi_hz", f_hi_hz)
    rtol = check_positive("rtol", rtol)
    if not hi > lo or n_scan < 2:
        raise InvalidParameterError(f"need f_lo_hz < f_hi_hz and n_scan >= 2, got {lo}, {hi}, {n_scan}")

    def absc(bw: float) -> float:
        do = conventional_do(P_n, bandwidth_hz=bw, order=order, family=family, damping=damping)
        return servo_loop(P_id, C, do, structure=structure).spectral_abscissa

    grid = np.geomspace(lo, hi, int(n_scan))
    a_prev = absc(grid[0])
    if a_prev >= 0:
        raise InvalidParameterError(f"the loop is already unstable at bandwidth {lo} Hz; lower f_lo_hz")
    for k in range(1, len(grid)):
        a = absc(grid[k])
        if a >= 0:
            s_hz, u_hz, a_s, a_u = grid[k - 1], grid[k], a_prev, a
            break
        a_prev = a
    else:
        raise InvalidParameterError(f"the loop stays stable up to {hi} Hz; raise f_hi_hz")
    it = 0
    while u_hz / s_hz - 1.0 > rtol and it < max_iter:
        mid = math.sqrt(s_hz * u_hz)
        a = absc(mid)
        if a < 0:
            s_hz, a_s = mid, a
        else:
            u_hz, a_u = mid, a
        it += 1
    return StabilityLimit(math.sqrt(s_hz * u_hz), float(s_hz), float(u_hz), (a_s, a_u), it)

"""The servo around the DO: the outer loop (eq. 28), the interconnection (Figure 1), the stability limit.

* :mod:`.outer` -- estimator-based state feedback designed for a target crossover;
* :mod:`.loop` -- :func:`servo_loop`: plant, outer controller and a DO in either wiring;
* :mod:`.limits` -- the Q bandwidth where the conventional DO destabilizes, baseline rules.

Imports :mod:`dostudy.lti` and :mod:`dostudy.do`.
"""

from .limits import BASELINE_RULES, StabilityLimit, baseline_bandwidth, conventional_do_stability_limit
from .loop import STRUCTURES, ServoLoop, servo_loop
from .outer import OuterLoop, outer_loop, physical_realization

__all__ = [
    "BASELINE_RULES",
    "StabilityLimit",
    "baseline_bandwidth",
    "conventional_do_stability_limit",
    "STRUCTURES",
    "ServoLoop",
    "servo_loop",
    "OuterLoop",
    "outer_loop",
    "physical_realization",
]

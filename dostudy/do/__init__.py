"""The disturbance observer: inverse models, compensators, one DO type, the metric M and its optimizer.

* :mod:`.inverse` -- the all-pass based inverse (eqs. 15-18);
* :mod:`.compensator` -- ``C_comp1`` (eqs. 19-20), phase loss (Propositions 1-2);
* :mod:`.observer` -- :class:`DisturbanceObserver` and :func:`do_controller` (eq. 21, Table 3,
  both wirings); a new DO variant is a new constructor here returning that type;
* :mod:`.conventional` -- the low-pass-Q DO of Section 2.1;
* :mod:`.metric` -- ``r1``, ``r2``, ``M`` (eq. 22) and the search of eq. (23);
* :mod:`.orders` -- the order count of Section 5.2.

Imports :mod:`dostudy.lti`, :mod:`dostudy.models` and :mod:`dostudy.synthesis`.
"""

from .compensator import (
    CompensatorSpec,
    compensator_structure,
    equal_bandwidth_complex_tau,
    equal_bandwidth_real_tau,
    lowpass_compensator,
    phase_loss,
)
from .conventional import Q_FAMILIES, conventional_do, lowpass_q
from .inverse import AllpassInverse, allpass_inverse, inverse_row_polynomials
from .metric import (
    NO_CROSSOVER_RULES,
    R2_RULES,
    CompensatorOptimum,
    NyquistMetrics,
    nyquist_metrics,
    optimize_compensator,
    proposition_table,
    unified_metric,
)
from .observer import TABLE3, DisturbanceObserver, DOParts, do_controller, realized_fictitious_plant
from .orders import OrderCount, model_order, order_formula

__all__ = [
    "CompensatorSpec",
    "compensator_structure",
    "equal_bandwidth_complex_tau",
    "equal_bandwidth_real_tau",
    "lowpass_compensator",
    "phase_loss",
    "Q_FAMILIES",
    "conventional_do",
    "lowpass_q",
    "AllpassInverse",
    "allpass_inverse",
    "inverse_row_polynomials",
    "NO_CROSSOVER_RULES",
    "R2_RULES",
    "CompensatorOptimum",
    "NyquistMetrics",
    "nyquist_metrics",
    "optimize_compensator",
    "proposition_table",
    "unified_metric",
    "TABLE3",
    "DisturbanceObserver",
    "DOParts",
    "do_controller",
    "realized_fictitious_plant",
    "OrderCount",
    "model_order",
    "order_formula",
]

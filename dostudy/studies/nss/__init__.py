"""The public NSS / IEEJ HDD benchmark (track following), ``data/nss_hdd_benchmark.md``.

"Benchmark sec. N" / "sec. N" in this package are the sections of that page.

* :mod:`.disturbances` -- the four disturbances (force, sensor noise, flutter, RRO), sec. 4;
* :mod:`.loop` -- the loop as wired in ``SimTrackFollowing.mdl`` (sec. 5), lifted to one
  single-rate closed loop at ``Ts`` per case; stability and PES simulation;
* :mod:`.margins` -- crossover, gain and phase margins, sensitivity peak on the unit circle;
* :mod:`.evaluation` -- the benchmark's PES metrics (RPEpp, NRPE 3 sigma, TPEpp, spectrum),
  sec. 6, and their exact counterparts (stationary variance, periodic RRO response);
* :mod:`.reference` -- the benchmark's PID + notch design (sec. 7) and :func:`evaluate_cases`;
* :mod:`.config` -- every choice of the DO designs on top of the reference (:data:`NSS_DO_CONFIG`);
* :mod:`.designs` -- the DO designs (conventional at equal ``r1``, proposed on ``P_n`` / ``P_f``);
* :mod:`.robust` -- the robust DO: measured multiplicative uncertainty, its weight, the cover
  check and the small-gain certificate;
* :mod:`.comparison` -- :func:`design_comparison`, every design on every case as the benchmark
  reports it, and the answer;
* :mod:`.claims` -- the benchmark's headline tables for the book's claims page
  (``data/results/nss_*.csv``).
"""

from .comparison import DesignComparison, design_comparison, design_set, disturbance_breakdown
from .config import NSS_DO_CONFIG, NSSDOConfig
from .designs import (
    NSSDesign,
    conventional_design,
    do_plant,
    equal_r1_conventional,
    nominal_do_model,
    proposed_design,
    recheck_q,
    reference_design,
)
from .disturbances import Disturbances, generate_disturbances, load_disturbance_parameters
from .evaluation import PESMetrics, evaluate_pes, stationary_nrpe_3sigma
from .loop import CaseLoop, build_case_loop, simulate_pes
from .margins import DiscreteMargins, discrete_margins
from .reference import CaseResults, evaluate_cases, reference_notch_chain, reference_pid
from .robust import (
    cover_check,
    failing_cases,
    multiplicative_uncertainty,
    robust_design,
    small_gain_certificate,
    uncertainty_weight,
)

__all__ = [
    "Disturbances",
    "generate_disturbances",
    "load_disturbance_parameters",
    "PESMetrics",
    "evaluate_pes",
    "stationary_nrpe_3sigma",
    "CaseLoop",
    "build_case_loop",
    "simulate_pes",
    "DiscreteMargins",
    "discrete_margins",
    "CaseResults",
    "evaluate_cases",
    "reference_notch_chain",
    "reference_pid",
    "NSSDOConfig",
    "NSS_DO_CONFIG",
    "NSSDesign",
    "DesignComparison",
    "do_plant",
    "nominal_do_model",
    "reference_design",
    "proposed_design",
    "conventional_design",
    "equal_r1_conventional",
    "recheck_q",
    "design_set",
    "disturbance_breakdown",
    "design_comparison",
    "robust_design",
    "multiplicative_uncertainty",
    "uncertainty_weight",
    "cover_check",
    "small_gain_certificate",
    "failing_cases",
]

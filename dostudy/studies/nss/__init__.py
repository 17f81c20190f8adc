"""The public NSS / IEEJ HDD benchmark (track following), facts sheet ``nss-hdd-benchmark.md``.

* :mod:`.disturbances` -- the four disturbances (force, sensor noise, flutter, RRO), sec. 4;
* :mod:`.loop` -- the loop as wired in ``SimTrackFollowing.mdl`` (sec. 5), lifted to one
  single-rate closed loop at ``Ts`` per case; stability and PES simulation;
* :mod:`.margins` -- crossover, gain and phase margins, sensitivity peak on the unit circle;
* :mod:`.evaluation` -- the benchmark's PES metrics (RPEpp, NRPE 3 sigma, TPEpp, spectrum),
  sec. 6, and their exact counterparts (stationary variance, periodic RRO response);
* :mod:`.reference` -- the benchmark's PID + notch design (sec. 7) and :func:`evaluate_cases`.
"""

from .disturbances import Disturbances, generate_disturbances, load_disturbance_parameters
from .evaluation import PESMetrics, evaluate_pes, stationary_nrpe_3sigma
from .loop import CaseLoop, build_case_loop, simulate_pes
from .margins import DiscreteMargins, discrete_margins
from .reference import CaseResults, evaluate_cases, reference_notch_chain, reference_pid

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
]

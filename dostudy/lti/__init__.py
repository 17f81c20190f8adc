"""Linear time-invariant numerics: the bottom layer of dostudy.

One home per concept, in [rad/s] (the unit of the formulas):

* :mod:`.convert` -- validated SISO transfer functions and state-space models;
* :mod:`.balance` -- the diagonal balancing (exact powers-of-two similarities, Osborne rows/columns);
* :mod:`.realize` -- well-scaled realizations (cascade, companion, row) and minimal realizations;
* :mod:`.freqresp` -- the one frequency-response evaluator and the continuous phase;
* :mod:`.margins` -- the one margin engine (crossovers, gain/phase and modulus margins);
* :mod:`.hinfnorm` -- the H-infinity norm in s and z (Hamiltonian level sets; in z the bilinear
  map and a unit-circle pencil) and the Hurwitz test;
* :mod:`.discrete` -- the unit circle: sample time, Schur stability, ``sigma_max(G(e^{j theta}))``,
  the exact bilinear map;
* :mod:`.sampling` -- the exact ZOH model with a (fractional) input delay and the exact
  sampled-data response of a continuous plant behind a ZOH, on and between the samples;
* :mod:`.variance` -- the stationary variance of a discrete model under white noise (the discrete
  H2 norm; the HDD PES variance and the NSS benchmark's exact NRPE);
* :mod:`.sections` -- second-order sections of a discrete model (simulation's ``"sos"`` form and
  the filter export).

This layer imports nothing of dostudy but :mod:`dostudy.errors` and :mod:`dostudy.validation`.
"""

from .balance import diagonal_balance, osborne_balance
from .convert import as_siso_tf, as_ss, relative_degree, ss_matrices, tf_coefficients
from .discrete import cayley_to_continuous, is_schur, sample_time, sigma_max_unit_circle, spectral_radius
from .freqresp import FrequencyEvaluator, freqresp, phase_deg
from .hinfnorm import (
    DiscreteHinfNormResult,
    HinfNormResult,
    hinf_norm,
    hinf_norm_details,
    hinf_norm_discrete,
    hinf_norm_discrete_details,
    is_hurwitz,
    sigma_max,
    spectral_abscissa,
)
from .margins import LoopMargins, OpenLoop, closed_loop_poles, loop_margins, nyquist_curve
from .realize import (
    cascade_realization,
    companion_realization,
    minimal_if_exact,
    realize,
    row_realization,
    ss_relative_degree,
)
from .sampling import (
    ClosedLoopSampledResponse,
    SampleDelay,
    SampledResponse,
    delay_in_samples,
    hold_exponentials,
    zoh_closed_loop_response,
    zoh_sampled_response,
    zoh_with_delay,
)

__all__ = [
    "as_siso_tf",
    "as_ss",
    "relative_degree",
    "ss_matrices",
    "tf_coefficients",
    "FrequencyEvaluator",
    "freqresp",
    "phase_deg",
    "HinfNormResult",
    "hinf_norm",
    "hinf_norm_details",
    "is_hurwitz",
    "sigma_max",
    "spectral_abscissa",
    "DiscreteHinfNormResult",
    "cayley_to_continuous",
    "hinf_norm_discrete",
    "hinf_norm_discrete_details",
    "is_schur",
    "sample_time",
    "sigma_max_unit_circle",
    "spectral_radius",
    "LoopMargins",
    "OpenLoop",
    "closed_loop_poles",
    "loop_margins",
    "nyquist_curve",
    "cascade_realization",
    "companion_realization",
    "diagonal_balance",
    "minimal_if_exact",
    "osborne_balance",
    "realize",
    "row_realization",
    "ss_relative_degree",
    "SampleDelay",
    "SampledResponse",
    "ClosedLoopSampledResponse",
    "delay_in_samples",
    "hold_exponentials",
    "zoh_sampled_response",
    "zoh_closed_loop_response",
    "zoh_with_delay",
]

"""The HDD study of Kim & Suh (2020), Section 4: config, interpretations, pipeline, analyses, claims.

* :mod:`.config` -- :class:`StudyConfig`, every number the study chooses ([Hz] at this level);
* :mod:`.interpretation` -- the paper's open points as named options with their meanings;
* :mod:`.pipeline` -- :func:`build_study`: the three designs and their servo loops;
* :mod:`.measures` -- margins, responses and bands in [Hz], the stationary PES variance;
* :mod:`.analyses` -- Figures 5, 7-11, the PES comparison and the headline numbers;
* :mod:`.design_level` -- the realizability rule that picks the study's Q;
* :mod:`.level_scan` -- every design level against that rule, and the metric's degeneracy;
* :mod:`.baseline` -- the conventional DO at equal robustness, its trade-off and the paper-match search;
* :mod:`.robustness` -- every design on perturbed plants (resonance and damping maps);
* :mod:`.fronts` -- families of designs on the plant map: PES reduction against nominal and
  worst-case ``r1`` (Pareto fronts), refined at operating points;
* :mod:`.front_readings` -- the fronts read at the study's operating points, and the verdicts;
* :mod:`.claims` -- every quantitative claim against its reproduction;
* :mod:`.claim_rules` -- the rules that grade it;
* :mod:`.sampled` -- the DO on a sampled servo: the continuous design discretized against the
  direct discrete design, at a DSP's rate and delay.
"""

from . import baseline, claims, design_level, front_readings, fronts, robustness, sampled
from .analyses import (
    PESResult,
    accumulated_pes,
    fig9_time_responses,
    frequency_responses,
    headline_figures,
    interpretation_sweep,
    loop_metrics,
    pes_comparison,
    welch_psd,
)
from .config import CONFIG, StudyConfig
from .interpretation import INTERPRETATION_OPTIONS, Interpretation
from .level_scan import design_level_table, metric_degeneracy
from .measures import MarginsHz, band_covering, frequency_grid, improvement_bands, margins_hz, response_hz
from .pipeline import Study, build_study, realizable_level

__all__ = [
    "claims",
    "baseline",
    "design_level",
    "robustness",
    "fronts",
    "front_readings",
    "sampled",
    "design_level_table",
    "metric_degeneracy",
    "realizable_level",
    "MarginsHz",
    "margins_hz",
    "PESResult",
    "accumulated_pes",
    "band_covering",
    "fig9_time_responses",
    "frequency_grid",
    "frequency_responses",
    "headline_figures",
    "improvement_bands",
    "interpretation_sweep",
    "loop_metrics",
    "pes_comparison",
    "response_hz",
    "welch_psd",
    "CONFIG",
    "StudyConfig",
    "INTERPRETATION_OPTIONS",
    "Interpretation",
    "Study",
    "build_study",
]

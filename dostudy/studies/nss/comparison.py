"""Every design of the NSS study on every benchmark case, and the answer to "does the DO help".

:func:`design_set` builds the five designs (:data:`DESIGN_NAMES`: the reference, the conventional DO
at equal ``r1``, the proposed DO on ``P_n`` and on ``P_f``, the robust DO of :mod:`.robust`);
:func:`design_comparison` evaluates them as the benchmark does (simulated PES of every case, sec. 6)
and exactly (:func:`disturbance_breakdown`: the stationary contribution of each disturbance), and
states the answer. It sits above :mod:`.designs` and :mod:`.robust`, which build on each other in
that order only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...errors import InvalidParameterError
from .config import NSS_DO_CONFIG, NSSDOConfig
from .designs import (
    NSSDesign,
    benchmark_plants,
    design_cases,
    equal_r1_conventional,
    proposed_design,
    reference_design,
)
from .disturbances import generate_disturbances, load_disturbance_parameters, rro_revolution
from .evaluation import periodic_rro_response, stationary_pes_variance
from .reference import evaluate_cases
from .robust import robust_design

__all__ = ["DESIGN_NAMES", "design_set", "disturbance_breakdown", "DesignComparison", "design_comparison"]


# --------------------------------------------------------------------------------------
# the comparison on every case
# --------------------------------------------------------------------------------------
DESIGN_NAMES = ("reference", "conventional", "proposed", "proposed_pf", "robust")


@functools.lru_cache(maxsize=4)
def design_set(version: int = 2, config: NSSDOConfig = NSS_DO_CONFIG) -> dict:
    """The five designs of :data:`DESIGN_NAMES` on ``version`` (cached), plus the robust design's data.

    The conventional DO's bandwidth is set by :func:`equal_r1_conventional` to the proposed DO's
    total-loop ``r1`` on ``P_f``.  The robust DO's cover and certificate are under ``"robust_data"``.
    """
    prop = proposed_design(version, config=config)
    rob, data = robust_design(version, config)
    return {"reference": reference_design(version), "conventional": equal_r1_conventional(
        version, prop.info["r1"], config=config), "proposed": prop,
        "proposed_pf": proposed_design(version, model="P_f", config=config), "robust": rob,
        "robust_data": data}


def disturbance_breakdown(version: int, designs: dict) -> pd.DataFrame:
    """Exact PES contributions per disturbance, per design and case (no simulation).

    Columns: ``design``, ``model``, ``loop_gain``, ``stable``, ``var_force``, ``var_sensor_noise``,
    ``var_flutter``, ``var_random`` (their sum) [track^2] (:func:`~.evaluation.stationary_pes_variance`),
    ``nrpe_3sigma_exact`` [%TP] (``300 sqrt(var_random)``), ``rro_rpe_pp_exact`` [%TP] (peak-to-peak
    of the periodic RRO response, :func:`~.evaluation.periodic_rro_response`, RRO of seed 4),
    ``sigma_force``, ``sigma_sensor_noise``, ``sigma_flutter``, ``sigma_rro`` [%TP] (1 sigma of each part).
    """
    pl = benchmark_plants(version)
    params = load_disturbance_parameters()
    rev, _ = rro_revolution(params, pl.params.sample_time)
    rows = []
    for name, _, g, model, case in design_cases(pl, designs):
        row = {"design": name, "model": model, "loop_gain": g, "stable": case.stable}
        if case.stable:
            v = stationary_pes_variance(case, params)
            r = periodic_rro_response(case, rev)
            row.update(var_force=v.force, var_sensor_noise=v.sensor_noise, var_flutter=v.flutter,
                       var_random=v.total, nrpe_3sigma_exact=v.nrpe_3sigma,
                       rro_rpe_pp_exact=100.0 * float(r.max() - r.min()),
                       sigma_force=100 * math.sqrt(v.force),
                       sigma_sensor_noise=100 * math.sqrt(v.sensor_noise),
                       sigma_flutter=100 * math.sqrt(v.flutter), sigma_rro=100 * float(np.std(r)))
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True, eq=False)
class DesignComparison:
    """:func:`design_comparison`'s result.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per design and case: ``design``, ``do_model``, ``model``, ``loop_gain``, ``stable``,
        ``nrpe_3sigma``, ``rpe_pp`` [%TP] (simulated), ``crossover_hz``, ``gain_margin_db``,
        ``phase_margin_deg``, ``sensitivity_peak_db``, ``spectral_radius``.
    summary : pandas.DataFrame
        Per design: stable cases, mean and worst NRPE 3 sigma and RPEpp [%TP], margin ranges,
        cases improved over the reference (NRPE, RPEpp), mean change vs reference [%], and the
        mean 1-sigma per disturbance from :attr:`breakdown` [%TP].
    breakdown : pandas.DataFrame
        :func:`disturbance_breakdown`.
    answer : dict
        Does :attr:`answer_design` improve the reference?  Computed from ``summary``.
    version, revolutions : int
    answer_design : str
        The design the answer is about (``"proposed"``: the paper's DO).
    """

    table: pd.DataFrame
    summary: pd.DataFrame
    breakdown: pd.DataFrame
    answer: dict
    version: int
    revolutions: int
    answer_design: str = "proposed"


def design_comparison(version: int = 2, *, revolutions: int = 1000, designs: dict | None = None,
                      config: NSSDOConfig = NSS_DO_CONFIG,
                      answer_design: str = "proposed") -> DesignComparison:
    """Every design on every case of ``version`` as the benchmark reports it (``evperf.m``).

    One disturbance realization (default seeds, ``revolutions`` revolutions) is shared by every
    design; margins on the unit circle (:func:`~.margins.discrete_margins`); the breakdown per
    disturbance is exact (stationary variances, periodic RRO response).  ``answer_design`` names
    the design whose answer ("does it improve the reference?") the result carries.

    Returns
    -------
    DesignComparison

    Raises
    ------
    InvalidParameterError
        ``designs`` holds no ``"reference"`` or no ``answer_design``.
    """
    pl = benchmark_plants(version)
    ds = designs if designs is not None else design_set(version, config)
    missing = [n for n in ("reference", answer_design) if not isinstance(ds.get(n), NSSDesign)]
    if missing:
        raise InvalidParameterError(
            f"designs must hold an NSSDesign named {missing[0]!r} (the answer compares "
            f"{answer_design!r} with 'reference'); it holds {sorted(ds)}")
    dist = generate_disturbances(timing=pl.params, revolutions=revolutions)
    parts = []
    for name, d in ds.items():
        if not isinstance(d, NSSDesign):
            continue
        t = evaluate_cases(version, slow_controller=d.slow_controller, disturbances=dist).table
        t.insert(0, "do_model", d.model)
        t.insert(0, "design", name)
        parts.append(t)
    table = pd.concat(parts, ignore_index=True)
    breakdown = disturbance_breakdown(version, ds)
    summary = _comparison_summary(table, breakdown)
    return DesignComparison(table, summary, breakdown, _answer(summary, answer_design), version,
                            dist.n_samples // pl.params.sectors, answer_design)


def _comparison_summary(table: pd.DataFrame, breakdown: pd.DataFrame) -> pd.DataFrame:
    ref = table[table.design == "reference"].set_index(["model", "loop_gain"])
    rows = []
    for name, t in table.groupby("design", sort=False):
        s = t[t.stable]
        tt = t.set_index(["model", "loop_gain"])
        b = breakdown[(breakdown.design == name) & breakdown.stable]
        row = {"design": name, "n_cases": len(t), "n_stable": int(t.stable.sum()),
               "nrpe_mean": s.nrpe_3sigma.mean(), "nrpe_worst": s.nrpe_3sigma.max(),
               "rpe_pp_mean": s.rpe_pp.mean(), "rpe_pp_worst": s.rpe_pp.max(),
               "crossover_min_hz": s.crossover_hz.min(), "crossover_max_hz": s.crossover_hz.max(),
               "gm_min_db": s.gain_margin_db.min(), "gm_max_db": s.gain_margin_db.max(),
               "pm_min_deg": s.phase_margin_deg.min(), "pm_max_deg": s.phase_margin_deg.max(),
               "s_peak_max_db": s.sensitivity_peak_db.max(),
               "n_nrpe_improved": int((tt.nrpe_3sigma < ref.nrpe_3sigma).sum()),
               "n_rpe_pp_improved": int((tt.rpe_pp < ref.rpe_pp).sum()),
               "nrpe_change_pct": 100 * float((tt.nrpe_3sigma / ref.nrpe_3sigma - 1).mean()),
               "rpe_pp_change_pct": 100 * float((tt.rpe_pp / ref.rpe_pp - 1).mean())}
        for ch in ("force", "sensor_noise", "flutter", "rro"):
            row[f"sigma_{ch}"] = b[f"sigma_{ch}"].mean()
        row["nrpe_exact_mean"] = b.nrpe_3sigma_exact.mean()
        row["rro_rpe_pp_exact_mean"] = b.rro_rpe_pp_exact.mean()
        rows.append(row)
    out = pd.DataFrame(rows).set_index("design")
    for ch in ("force", "sensor_noise", "flutter", "rro"):
        out[f"sigma_{ch}_change_pct"] = 100 * (out[f"sigma_{ch}"] / out.loc["reference", f"sigma_{ch}"] - 1)
    return out


def _answer(summary: pd.DataFrame, design: str = "proposed") -> dict:
    """Plain answer for ``design`` against the reference, from ``summary``."""
    p, r = summary.loc[design], summary.loc["reference"]
    amplified = [ch for ch in ("force", "sensor_noise", "flutter", "rro") if p[f"sigma_{ch}_change_pct"] > 0]
    rejected = [ch for ch in ("force", "sensor_noise", "flutter", "rro") if p[f"sigma_{ch}_change_pct"] < 0]
    return {
        "stable_cases": f"{int(p.n_stable)}/{int(p.n_cases)}",
        "nrpe_improved_cases": int(p.n_nrpe_improved), "rpe_pp_improved_cases": int(p.n_rpe_pp_improved),
        "nrpe_mean_change_pct": float(p.nrpe_change_pct),
        "rpe_pp_mean_change_pct": float(p.rpe_pp_change_pct),
        "gm_min_db": (float(r.gm_min_db), float(p.gm_min_db)),
        "pm_min_deg": (float(r.pm_min_deg), float(p.pm_min_deg)),
        "s_peak_max_db": (float(r.s_peak_max_db), float(p.s_peak_max_db)),
        "rejects": rejected, "amplifies": amplified,
        # means over stable cases only compare when every case is stable
        "improves_reference": bool(p.n_stable == p.n_cases and p.nrpe_mean < r.nrpe_mean
                                   and p.rpe_pp_mean < r.rpe_pp_mean),
    }

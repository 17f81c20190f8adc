"""The study's design levels side by side: the realizability rule of :mod:`.design_level` applied to
every level (:func:`design_level_table`) and the compensator metric against the suboptimality
(:func:`metric_degeneracy`).

Both build the study's designs, so they sit above the pipeline, which itself uses the rule.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...do.metric import nyquist_metrics
from ...servo.loop import servo_loop
from .config import CONFIG
from .design_level import sensor_noise_response
from .measures import band_covering, frequency_grid, improvement_bands, margins_hz, stationary_variance
from .pipeline import build_study, design_level_check, q_design_at, realizable_level, realize_proposed

__all__ = ["design_level_table", "metric_degeneracy"]


def design_level_table(gains=None):
    """Every design level against the realizability rule and what it changes downstream.

    For each sensor-noise level (0: the paper's eq. 12) the Q, its DO (compensator of eq. 23 on
    the total loop, parallel wiring) and the servo loop on ``P_id``: the rule's quantities
    (:class:`~.design_level.Realizability`), the paper's objective ``gamma``, the total-loop
    margins, the sensor-noise response (:func:`~.design_level.sensor_noise_response`) and the
    exact accumulated-PES improvement and ``u_Pin/d`` improvement band against no DO.

    Parameters
    ----------
    gains : sequence of float, optional
        Levels (default: 0 and every level of ``CONFIG.noise_weight_gains``).
    """
    if gains is None:
        gains = (0.0, *CONFIG.noise_weight_gains)
    base = build_study(design_level="paper")
    m, C = base.models, base.outer.C
    none = base.loops["none"]
    f = frequency_grid(*CONFIG.band_grid_hz)
    v_none = stationary_variance(none.transfer("y"), CONFIG.fs_hz)
    noise_none = sensor_noise_response(none, m.P_id)
    chosen = realizable_level()
    rows = []
    for g in gains:
        r = design_level_check(float(g))
        _, do = realize_proposed(q_design_at(float(g)))
        loop = servo_loop(m.P_id, C, do)
        mg = margins_hz(loop.L_total)
        nm = nyquist_metrics(loop.L_total)
        nz = sensor_noise_response(loop, m.P_id)
        band = band_covering(improvement_bands(none.transfer("u_Pin"), loop.transfer("u_Pin"), f),
                             *CONFIG.paper_S_band_hz)
        v = stationary_variance(loop.transfer("y"), CONFIG.fs_hz)
        rows.append({
            "noise_gain": float(g),
            "chosen": float(g) == chosen,
            "passes_rule": r.passes,
            "objective_gamma": r.objective_gamma,
            "gamma_cost_pct": 0.0,
            "q_order": r.q_order,
            "q_inf": r.q_inf,
            "q_fastest_pole_hz": r.q_fastest_pole_hz,
            "q_hf_gain_db": r.q_hf_gain_db,
            "cdo_gain_100khz_db": r.cdo_gain_100khz_db,
            "cdo_gain_1mhz_db": r.cdo_gain_1mhz_db,
            "cdo_excess_db": r.cdo_excess_db,
            "r1": nm.r1,
            "gm_db": mg.gm_db,
            "pm_deg": mg.pm_deg,
            "stable": loop.stable,
            "band_lo_hz": band[0] if band else 0.0,
            "band_hi_hz": band[1] if band else 0.0,
            "pes_improvement_pct": 100.0 * (1.0 - v / v_none),
            "noise_position_rms_ratio": nz.position_rms / noise_none.position_rms,
            "noise_current_peak_db": nz.current_peak_db,
            "noise_current_peak_hz": nz.current_peak_hz,
        })
    out = pd.DataFrame(rows)
    g0 = out.loc[out["noise_gain"] == 0.0, "objective_gamma"]
    ref = float(g0.iloc[0]) if len(g0) else float(base.q_design.gamma)
    out["gamma_cost_pct"] = 100.0 * (out["objective_gamma"] / ref - 1.0)
    return out


def metric_degeneracy(suboptimalities=(2e-3, 1e-2, 5e-2)):
    """The unified metric ``M`` of eq. (22) against the design suboptimality, on both loop readings.

    For each relative suboptimality of the paper-level Q (``gamma = gamma_opt (1 + s)``) the
    compensator of eq. (23) is optimized on the DO loop ``P_id C_DO`` and on the total loop
    ``P_id C_tot``; the table gives ``M``, the optimum ``(tau*, zeta*)``, whether ``zeta*`` sits
    on the search box, and the total-loop margins of the result.
    """
    base = build_study(design_level="paper")
    m, C = base.models, base.outer.C
    lo_z, hi_z = CONFIG.zeta_bounds
    rows = []
    for s_rel in suboptimalities:
        qd = q_design_at(0.0, suboptimality=float(s_rel))
        for reading in ("do", "total"):
            opt, do = realize_proposed(qd, reading, "parallel")
            tau, zeta = opt.spec.complex_poles[0]
            loop = servo_loop(m.P_id, C, do)
            mg = margins_hz(loop.L_total)
            rows.append({
                "suboptimality_pct": 100.0 * float(s_rel),
                "gamma": float(qd.gamma),
                "q_fastest_pole_hz": float(np.max(np.abs(qd.Q.poles()))) / (2 * math.pi),
                "metric_loop": reading,
                "M": opt.M,
                "tau_hz": tau / (2 * math.pi),
                "zeta": zeta,
                "zeta_on_box": bool(min(abs(zeta - lo_z), abs(zeta - hi_z)) <= 1e-3 * hi_z),
                "total_r1": nyquist_metrics(loop.L_total).r1,
                "total_gm_db": mg.gm_db,
                "total_pm_deg": mg.pm_deg,
            })
    return pd.DataFrame(rows)

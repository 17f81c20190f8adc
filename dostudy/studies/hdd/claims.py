"""The claims table: every quantitative statement of Section 4 against its reproduction.

One row per claim with columns ``claim, paper_value, reproduced_value, status, note``;
``status`` is one of :data:`STATUSES`.  Values are strings with fixed rounding, so that the
table is stable text (checked by nbval in the book).  Nothing is NaN: a quantity that cannot
be computed is reported as such in ``reproduced_value`` with the reason in ``note``.

Status rules (named constants below):

* a level [dB]: reproduced within :data:`DB_TOL` dB, partly within :data:`DB_TOL_PARTLY`;
* a frequency [Hz] or a percentage: reproduced within a relative :data:`REL_TOL`, partly
  within :data:`REL_TOL_PARTLY` (percentages: same sign counts as partly);
* a band [Hz]: reproduced when each edge is within a factor :data:`BAND_FACTOR` of the
  paper's, partly when the bands overlap;
* an integer (an order): exact.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import analyses as analysis
from .analyses import response_hz
from .config import CONFIG

__all__ = [
    "STATUSES",
    "COLUMNS",
    "DB_TOL",
    "DB_TOL_PARTLY",
    "REL_TOL",
    "REL_TOL_PARTLY",
    "BAND_FACTOR",
    "claims_table",
    "write_claims",
]

STATUSES = ("reproduced", "partly", "not reproduced")
COLUMNS = ("claim", "paper_value", "reproduced_value", "status", "note")
#: Tolerances of the status rules.
DB_TOL, DB_TOL_PARTLY = 1.0, 3.0
REL_TOL, REL_TOL_PARTLY = 0.05, 0.25
BAND_FACTOR = 1.25


def _status_db(value: float, target: float) -> str:
    e = abs(value - target)
    return STATUSES[0] if e <= DB_TOL else STATUSES[1] if e <= DB_TOL_PARTLY else STATUSES[2]


def _status_rel(value: float, target: float) -> str:
    e = abs(value - target) / abs(target)
    return STATUSES[0] if e <= REL_TOL else STATUSES[1] if e <= REL_TOL_PARTLY else STATUSES[2]


def _status_band(band, target) -> str:
    if band is None:
        return STATUSES[2]
    lo, hi = band
    tlo, thi = target
    if max(lo / tlo, tlo / lo) <= BAND_FACTOR and max(hi / thi, thi / hi) <= BAND_FACTOR:
        return STATUSES[0]
    if min(hi, thi) > max(lo, tlo):
        return STATUSES[1]
    return STATUSES[2]


def _hz(f: float) -> str:
    return f"{f / 1000:.2f} kHz" if f >= 1000 else f"{f:.0f} Hz"


def _band(b) -> str:
    return "none" if b is None else f"{_hz(b[0])} - {_hz(b[1])}"


def _db_at(sys, f_hz: float) -> float:
    return float(20 * np.log10(abs(response_hz(sys, np.array([f_hz]))[0])))


def _cutoff_hz(sys, level_db: float, f_lo: float, f_hi: float) -> float:
    """Frequency [Hz] where ``|sys|`` crosses ``level_db`` (one crossing expected in range)."""
    f = np.logspace(math.log10(f_lo), math.log10(f_hi), 2000)
    g = 20 * np.log10(np.abs(response_hz(sys, f))) - level_db
    idx = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    if idx.size == 0:
        return math.inf
    i = idx[0]
    # log-linear interpolation between the bracketing grid points
    t = g[i] / (g[i] - g[i + 1])
    return float(10 ** (math.log10(f[i]) + t * (math.log10(f[i + 1]) - math.log10(f[i]))))


def _riccati_gamma(q_design) -> tuple[str, str]:
    try:
        from ...synthesis import riccati

        P = riccati.regularize(q_design.plant, 1e-4)
        r = riccati.riccati_hinfsyn(P, 1, 1, timeout=30)
        return f"{r.gamma:.3f}", "Riccati (slycot sb10ad) on the eq. (12) plant regularized with eps = 1e-4"
    except Exception as exc:  # noqa: BLE001 - optional reference: report why it is missing
        return "not computed", f"Riccati reference unavailable: {type(exc).__name__}: {exc}"


def claims_table(*, pes_duration_s: float = CONFIG.pes_duration_s, **interpretation) -> pd.DataFrame:
    """Every quantitative claim of Section 4 and its reproduction under one interpretation.

    Parameters
    ----------
    pes_duration_s : float
        Length of the random-disturbance simulation [s] for the accumulated PES.
    **interpretation
        Options of :class:`dostudy.studies.hdd.interpretation.Interpretation` (defaults documented there).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, one row per claim, string values, no NaN.
    """
    h = analysis.headline_figures(pes_duration_s=pes_duration_s, **interpretation)
    study = analysis.build_study(**interpretation)
    it = study.interpretation
    ref_txt = (
        "no DO (outer loop alone)"
        if it.reference == "no_do"
        else (
            f"the conventional DO (Butterworth Q, {_hz(study.baseline_bandwidth_hz)}, "
            f"rule {it.baseline_rule})"
        )
    )
    tag = f"[{it.label()}]"
    W1inv = 1 / study.W1
    W2inv = 1 / study.W2
    rows = []

    def add(claim, paper, value, status, note):
        rows.append(dict(claim=claim, paper_value=paper, reproduced_value=value, status=status, note=note))

    v = _db_at(W1inv, 10.0)
    add("|W1^-1| at 10 Hz", "-40 dB", f"{v:.2f} dB", _status_db(v, -40.0), "eq. (2) with Table 2")
    c = _cutoff_hz(W1inv, -3.0, 10.0, 1e5)
    add(
        "|W1^-1| cutoff (-3 dB)",
        "1 kHz",
        _hz(c),
        _status_rel(c, 1000.0),
        "cutoff read as the -3 dB point below the 0 dB high-frequency level",
    )
    c = _cutoff_hz(W2inv, -3.0, 10.0, 1e5)
    add(
        "|W2^-1| cutoff (-3 dB)",
        "approx. 500 Hz",
        _hz(c),
        _status_rel(c, 500.0),
        "cutoff read as the -3 dB point below the 0 dB low-frequency level; omega_B* = 7 kHz in Table 2",
    )
    v = _db_at(W2inv, 1.0e5)
    add(
        "|W2^-1| at 100 kHz",
        "-40 dB",
        f"{v:.2f} dB",
        _status_db(v, -40.0),
        "the asymptote M = -40 dB is only approached at 100 kHz",
    )
    add(
        "outer-loop crossover of P_id C",
        "960 Hz",
        f"{h['crossover_hz']:.1f} Hz",
        _status_rel(h["crossover_hz"], 960.0),
        f"design choice (K, L not given): pole placement, regulator zeta {study.outer.regulator_zeta:g} at "
        f"{study.outer.regulator_wn_hz:.1f} Hz, estimator {study.outer.estimator_ratio:g}x faster; "
        f"GM {h['gm_db']:.2f} dB, "
        f"PM {h['pm_deg']:.2f} deg",
    )
    add(
        "order of Q",
        "6",
        str(h["q_order"]),
        STATUSES[0] if h["q_order"] == 6 else STATUSES[2],
        "O(Q) = O(W1) + O(W2) + O(P_r) = 2 + 2 + 2",
    )
    add(
        "order of the DO",
        "8",
        str(h["do_order"]),
        STATUSES[0] if h["do_order"] == 8 else STATUSES[2],
        "O(DO) = O(Q) + O(P_n); states of the realized C_DO (eq. 21)",
    )
    add(
        "gamma (LMI)",
        "1 (text: 'in general')",
        f"{h['gamma']:.3f}",
        STATUSES[0] if abs(h["gamma"] - 1.0) <= REL_TOL else STATUSES[2],
        "verified H-infinity norm of the weighted closed loop; with gamma > 1 the guaranteed residual "
        "is gamma/|W1|, not 1/|W1|",
    )
    g_r, n_r = _riccati_gamma(study.q_design)
    if g_r == "not computed":
        st_r = STATUSES[2]
    else:
        st_r = _status_rel(float(g_r), h["gamma"])
    add(
        "gamma: LMI confirmed by Riccati",
        f"LMI gamma (here {h['gamma']:.3f})",
        g_r,
        st_r,
        n_r + "; the paper gives no Riccati value, the row checks the LMI optimum independently",
    )
    # residual disturbance at 10 Hz: |w - u_Q| / |w| of the Q loop (Section 2.3)
    from ...synthesis.design import closed_loop_maps

    E, _ = closed_loop_maps(study.q_design.fictitious_plant, study.q_design.Q)
    res = 10 ** (_db_at(E, 10.0) / 20)
    add(
        "|d - d~| / |d| at 10 Hz",
        "0.01",
        f"{res:.4f}",
        _status_rel(res, 0.01),
        "map w -> w - u_Q = (1-Q)/(1-Q+QP) of the designed Q at 10 Hz",
    )
    add(
        "all loops internally stable",
        "yes (Theorem 1)",
        "yes" if h["stable"] else "no",
        STATUSES[0] if h["stable"] else STATUSES[2],
        f"poles of the full interconnections (no DO, conventional, proposed) {tag}",
    )
    add(
        "conventional DO can destabilize the real loop (Section 2.1)",
        "yes (trial and error, no guarantee)",
        f"yes, above a Q bandwidth of {h['stability_limit_hz']:.0f} Hz",
        STATUSES[0],
        "bisection on the Butterworth Q bandwidth with P_id and the outer controller C (bracket 0.01 %)",
    )
    add(
        "u_Pin/d improved",
        "500 Hz - 3 kHz",
        _band(h["S_band_hz"]),
        _status_band(h["S_band_hz"], CONFIG.paper_S_band_hz),
        f"|u_Pin/d| of the proposed DO below that of {ref_txt}; all bands: "
        f"{'; '.join(_band(b) for b in h['S_bands_hz']) or 'none'} {tag}",
    )
    add(
        "y/d improved",
        "430 Hz - 3 kHz",
        _band(h["T_band_hz"]),
        _status_band(h["T_band_hz"], CONFIG.paper_T_band_hz),
        f"against {ref_txt}; y = P_id u_Pin, so the ratio of y/d between two designs equals that of u_Pin/d "
        "and the two bands cannot differ (the paper's 500 Hz vs 430 Hz edges are mutually inconsistent) "
        f"{tag}",
    )
    worse = h["T_worse_below_hz"]
    deg = h["T_max_degradation_db"]
    add(
        "y/d slightly worse below 430 Hz",
        "yes (small)",
        f"yes, up to {deg:.2f} dB" if worse else "no",
        (STATUSES[0] if deg <= 3.0 else STATUSES[1]) if worse else STATUSES[2],
        f"largest |y/d| ratio (proposed / {it.reference}) below the low band edge {tag}",
    )
    p = h["pes_improvement_pct"]
    st = _status_rel(p, 10.8)
    if st == STATUSES[2] and p > 0:
        st = STATUSES[1]
    add(
        "accumulated PES improvement",
        "10.8 %",
        f"{p:.1f} %",
        st,
        f"{it.disturbance} disturbance, accumulation = {it.accumulation}, against {ref_txt}; "
        f"exact frequency-domain value {h['pes_improvement_analytic_pct']:.1f} % {tag}",
    )
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return df


def write_claims(path: str | Path, **kw) -> Path:
    """Write :func:`claims_table` to the CSV file ``path`` (the book reads ``data/results/claims.csv``).

    Returns the path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    claims_table(**kw).to_csv(path, index=False)
    return path

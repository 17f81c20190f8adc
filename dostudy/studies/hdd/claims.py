"""The claims table: every quantitative statement of the paper against its reproduction, graded by rules.

Two kinds of rows (column ``kind``):

* ``"claim"`` -- a statement of Kim & Suh (2020) (column ``source``: section, figure or
  equation), graded with :data:`.claim_rules.STATUSES` by the rule named in column ``rule``;
* ``"check"`` -- an internal check or a design target the study meets by construction (the
  960 Hz crossover is chosen, the Riccati cross-check is ours), graded with
  :data:`.claim_rules.CHECK_STATUSES`.  Checks are never counted as reproduced claims.

Every status comes from a rule function of :mod:`.claim_rules`, none is set by hand; the rules
are defined there and on the claims page.

Rows whose paper value is *derived* (the paper states a formula, the study evaluates it with
the paper's own data) say so in ``paper_value``.

Values are strings with fixed rounding (stable text for nbval); nothing is NaN.  Column
``where`` is the book page and section that shows the computation (a path relative to the book
root, rendered as a link on the claims page).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from ...do.metric import nyquist_metrics, proposition_table
from ...do.observer import do_controller
from . import analyses as analysis
from . import claim_rules as rules
from .config import CONFIG
from .interpretation import Interpretation
from .measures import response_hz
from .pipeline import design_level_check, noise_gain_of

__all__ = ["KINDS", "COLUMNS", "claims_table", "summary", "write_claims"]

KINDS = ("claim", "check")
COLUMNS = (
    "id",
    "kind",
    "source",
    "claim",
    "paper_value",
    "reproduced_value",
    "rule",
    "status",
    "note",
    "where",
)

_P05 = "notebooks/05_hdd_application.html"
_P02 = "notebooks/02_framework.html"
_P04 = "notebooks/04_compensator_metric.html"
_P01 = "notebooks/01_conventional_do.html"


def _check(ok: bool) -> str:
    return rules.CHECK_STATUSES[0] if ok else rules.CHECK_STATUSES[1]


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


def _riccati_gamma(q_design) -> tuple[float | None, str]:
    try:
        from ...synthesis import riccati

        ref = riccati.riccati_reference(q_design.plant, eps_values=(1e-3, 1e-4, 1e-5), timeout=30)
        return ref.gamma, (
            f"verified Riccati sweep (slycot sb10ad, eps -> 0, every controller verified on the "
            f"original plant): best at eps = {ref.eps:.0e}"
        )
    except Exception as exc:  # noqa: BLE001 - optional reference: report why it is missing
        return None, f"Riccati reference unavailable: {type(exc).__name__}: {exc}"


def _fig9_rms(study) -> dict[str, float]:
    tr = analysis.fig9_time_responses(study)
    keep = tr["t_s"].to_numpy() >= 0.05
    return {k: float(np.sqrt(np.mean(tr[f"u_Pin_{k}"].to_numpy()[keep] ** 2))) for k in study.loops}


def _propositions(study) -> tuple[bool, bool, int, int, str]:
    """Propositions 1 and 2 measured on the DO loop at its own crossover."""
    m, qd = study.models, study.q_design

    def do_loop(C):
        return do_controller(qd, m.P_n, compensator=C).open_loop(m.P_id)

    w_c = nyquist_metrics(study.proposed.open_loop(m.P_id)).margins.crossover_w
    t = proposition_table(do_loop, w_c=w_c)
    p1 = t[(t["group"] == "P1 distance") & (t["filter"] == "two real poles")].sort_values("tau_rad_s")
    p1_ok = bool(np.all(np.diff(p1["pm_deg"].to_numpy()) > 0))
    txt = (
        f"P1: PM {', '.join(f'{v:.1f}' for v in p1['pm_deg'])} deg for tau = "
        f"{', '.join(f'{v / w_c:.0f}' for v in p1['tau_rad_s'])} x w_c"
    )
    p2 = {}
    for reading in ("same -3 dB", "same tau"):
        g = t[t["group"] == f"P2 {reading}"]
        real_pm = float(g[g["filter"] == "two real poles"]["pm_deg"].iloc[0])
        complex_pm = g[g["filter"] != "two real poles"]["pm_deg"].to_numpy()
        p2[reading] = (int(np.sum(complex_pm > real_pm)), len(complex_pm))
        txt += (f"; P2 ({reading}): PM {', '.join(f'{v:.1f}' for v in complex_pm)} deg (complex) vs "
                f"{real_pm:.1f} deg (real)")
    return p1_ok, p2, txt


def claims_table(*, pes_duration_s: float = CONFIG.pes_duration_s, **interpretation) -> pd.DataFrame:
    """Every claim of the paper and every check of the study, graded by the rules of the module.

    Parameters
    ----------
    pes_duration_s : float
        Length of the random-disturbance simulation [s] for the accumulated PES.
    **interpretation
        Options of :class:`dostudy.studies.hdd.interpretation.Interpretation` (defaults there).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, one row per claim or check, string values, no NaN.
    """
    h = analysis.headline_figures(pes_duration_s=pes_duration_s, **interpretation)
    study = analysis.build_study(**interpretation)
    it = study.interpretation
    # the rows about the paper's own design (gamma, orders, Theorem 1) grade the paper-level Q;
    # the study's default Q is the realizable one (its cost is a row of its own)
    paper = analysis.build_study(**{**asdict(it), "design_level": "paper"})
    pq = paper.q_design
    level_txt = (
        "the paper-level Q (eq. 12 at 0.1 % suboptimality)"
        if it.design_level == "paper"
        else f"the paper-level Q (eq. 12 at 0.1 % suboptimality); the study's realizable Q has "
        f"objective gamma {study.q_design.objective_gamma:.3f}, Q order {study.proposed.q_order}, "
        f"DO order {study.proposed.order}"
    )
    ref = "none" if it.reference == "no_do" else "conventional"
    ref_txt = (
        "no DO (outer loop alone)"
        if it.reference == "no_do"
        else f"the conventional DO ({it.baseline_family} Q, {_hz(study.baseline_bandwidth_hz)}, "
        f"rule {it.baseline_rule})"
    )
    # the claims page states the default interpretation once; a note names it only when it differs
    tag = "" if it == Interpretation() else f" [{it.label()}]"
    W1inv = 1 / study.W1
    W2inv = 1 / study.W2
    rows = []

    def add(kind, source, claim, paper, value, rule, status, note, where):
        rows.append(
            dict(
                id=f"{'C' if kind == 'claim' else 'K'}{sum(r['kind'] == kind for r in rows) + 1}",
                kind=kind,
                source=source,
                claim=claim,
                paper_value=paper,
                reproduced_value=value,
                rule=rule,
                status=status,
                note=note,
                where=where,
            )
        )

    # ---- the weights (Figure 6)
    v = _db_at(W1inv, 10.0)
    add(
        "claim",
        "Sec. 4, Fig. 6",
        "|W1^-1| at 10 Hz",
        "-40 dB",
        f"{v:.2f} dB",
        rules.RULES["db"],
        rules.status_db(v, -40.0),
        "eq. (2) with Table 2",
        f"{_P02}#the-weights-eq-2-table-2-figure-6",
    )
    c = _cutoff_hz(W1inv, -3.0, 10.0, 1e5)
    add(
        "claim",
        "Sec. 4, Fig. 6",
        "|W1^-1| cutoff (-3 dB)",
        "1 kHz",
        _hz(c),
        rules.RULES["rel"],
        rules.status_rel(c, 1000.0),
        "read as the -3 dB point below the 0 dB high-frequency level; the paper's 1 kHz is omega_B* of "
        "Table 2 (the other reading)",
        f"{_P02}#the-weights-eq-2-table-2-figure-6",
    )
    c = _cutoff_hz(W2inv, -3.0, 10.0, 1e5)
    add(
        "claim",
        "Sec. 4, Fig. 6",
        "|W2^-1| cutoff (-3 dB)",
        "approx. 500 Hz",
        _hz(c),
        rules.RULES["rel"],
        rules.status_rel(c, 500.0),
        "read as the -3 dB point below the 0 dB low-frequency level; omega_B* = 7 kHz",
        f"{_P02}#the-weights-eq-2-table-2-figure-6",
    )
    v = _db_at(W2inv, 1.0e5)
    add(
        "claim",
        "Sec. 4, Fig. 6",
        "|W2^-1| at 100 kHz",
        "-40 dB",
        f"{v:.2f} dB",
        rules.RULES["db"],
        rules.status_db(v, -40.0),
        "the asymptote M = -40 dB is only approached at 100 kHz",
        f"{_P02}#the-weights-eq-2-table-2-figure-6",
    )
    # ---- the Q filter
    add(
        "claim",
        "Sec. 4 (text after Fig. 6)",
        "gamma of the LMI design",
        "not reported ('in general, gamma = 1')",
        f"{pq.gamma:.3f}",
        rules.RULES["rel"],
        rules.status_rel(pq.gamma, 1.0),
        "the paper reports no achieved gamma, only that it is 1 in general; graded against 1. Verified "
        "H-infinity norm of the weighted closed loop of eq. (12); with gamma > 1 the guaranteed "
        f"residual is gamma/|W1|, not 1/|W1| (so C6 is this row's gamma read at 10 Hz); {level_txt}",
        f"{_P02}#lmi-synthesis-of-q-eq-13",
    )
    from ...synthesis.design import closed_loop_maps

    E, _ = closed_loop_maps(pq.fictitious_plant, pq.Q)
    res = 10 ** (_db_at(E, 10.0) / 20)
    add(
        "claim",
        "Sec. 4 (text after Fig. 6)",
        "|d - d~| / |d| at 10 Hz",
        "0.01",
        f"{res:.4f}",
        rules.RULES["rel"],
        rules.status_rel(res, 0.01),
        "map w -> w - u_Q = (1-Q)/(1-Q+QP) of the designed Q at 10 Hz",
        f"{_P02}#what-the-norm-guarantees-gamma-w-1-not-1-w-1",
    )
    add(
        "claim",
        "Sec. 5.2",
        "order of Q",
        "6 (derived: the paper states O(W1) + O(W2) + O(P_r))",
        str(paper.proposed.q_order),
        rules.RULES["exact"],
        rules.status_exact(paper.proposed.q_order, 6),
        f"O(Q) = O(W1) + O(W2) + O(P_r) = 2 + 2 + 2 for the paper-level Q (the noise weight of the "
        f"realizable Q adds one state: {study.proposed.q_order})",
        f"{_P02}#lmi-synthesis-of-q-eq-13",
    )
    add(
        "claim",
        "Sec. 5.2",
        "order of the DO",
        "8 (derived: the paper states O(Q) + O(P_n))",
        str(paper.proposed.order),
        rules.RULES["exact"],
        rules.status_exact(paper.proposed.order, 8),
        f"O(DO) = O(Q) + O(P_n); states of the realized C_DO (eq. 21), paper-level Q "
        f"(realizable Q: {study.proposed.order})",
        f"{_P05}#the-design",
    )
    # ---- stability: Theorem 1 and its scope, the conventional DO
    th = pq.theorem1
    th_r = study.q_design.theorem1
    add(
        "claim",
        "Theorem 1, Sec. 2.3",
        "Q stabilizes the fictitious plant (the Q loop)",
        "yes",
        "yes" if th.stable else "no",
        rules.RULES["yes/no"],
        rules.status_yes_no(th.stable, True),
        f"closed-loop spectral abscissa of the loop of eq. (11) {th.spectral_abscissa:.1f} rad/s "
        f"(paper-level Q); realizable Q: {th_r.spectral_abscissa:.1f} rad/s",
        f"{_P02}#theorem-1-q-stabilizes-the-fictitious-plant",
    )
    grid = study.compensator.landscape
    grid = grid[grid["stage"] == "grid"]
    n_bad = int((~grid["stable"].astype(bool)).sum())
    add(
        "claim",
        "Abstract, Sec. 3",
        "the stability guarantee covers the realized DO loop (every compensator)",
        "yes (a stability-guaranteed design)",
        f"no: {n_bad} of {len(grid)} grid compensators destabilize it",
        rules.RULES["yes/no"],
        rules.status_yes_no(n_bad == 0, True),
        f"Theorem 1 covers the loop of Q and P = P_id/P_n; the realized DO adds the compensator of eq. (20), "
        f"whose stability the eq. (23) search checks candidate by candidate "
        f"(the {it.metric_loop} loop){tag}",
        f"{_P04}#the-m-landscape-over-tau-zeta",
    )
    lim = h["stability_limit_hz"]
    add(
        "claim",
        "Sec. 2.1, Abstract",
        "a conventional DO does not guarantee stability",
        "yes",
        f"yes, unstable above a Q bandwidth of {lim:.0f} Hz" if math.isfinite(lim) else "no",
        rules.RULES["yes/no"],
        rules.status_yes_no(math.isfinite(lim), True),
        "bisection on the Butterworth Q bandwidth with P_id and the outer controller C (bracket 0.01 %)",
        f"{_P01}#trial-and-error-raising-the-q-bandwidth-destabilizes-the-real-loop",
    )
    p1_ok, p2, p_txt = _propositions(study)
    add(
        "claim",
        "Proposition 1, Sec. 3.2",
        "compensator poles farther from the origin: a more stable DO",
        "yes",
        "yes" if p1_ok else "no",
        rules.RULES["yes/no"],
        rules.status_yes_no(p1_ok, True),
        f"phase margin of the DO loop, two real poles at tau = k w_c; {p_txt}",
        f"{_P04}#propositions-1-and-2-on-the-hdd-do-loop",
    )
    add(
        "claim",
        "Proposition 2, Sec. 3.2",
        "complex poles lose less margin than real poles",
        "yes",
        "; ".join(f"{reading}: {k} of {n} complex pairs lose less" for reading, (k, n) in p2.items()),
        rules.RULES["readings"],
        rules.status_readings(k == n for k, n in p2.values()),
        "'the same filter' read at the same -3 dB frequency and at the same tau; " + p_txt,
        f"{_P04}#propositions-1-and-2-on-the-hdd-do-loop",
    )
    # ---- the headline comparison (Figures 8-11)
    add(
        "claim",
        "Sec. 4, Fig. 8",
        "u_Pin/d improved",
        "500 Hz - 3 kHz",
        _band(h["S_band_hz"]),
        rules.RULES["band"],
        rules.status_band(h["S_band_hz"], CONFIG.paper_S_band_hz),
        f"|u_Pin/d| of the proposed DO below that of {ref_txt}; all bands: "
        f"{'; '.join(_band(b) for b in h['S_bands_hz']) or 'none'}{tag}",
        f"{_P05}#sensitivity-u-p-in-d-figure-8",
    )
    add(
        "claim",
        "Sec. 4, Fig. 10",
        "y/d improved",
        "430 Hz - 3 kHz",
        _band(h["T_band_hz"]),
        rules.RULES["band"],
        rules.status_band(h["T_band_hz"], CONFIG.paper_T_band_hz),
        f"against {ref_txt}; y = P_id u_Pin, so the ratio of y/d between two designs equals that of u_Pin/d "
        f"and the two bands cannot differ (the paper's 500 Hz and 430 Hz edges are mutually "
        f"inconsistent){tag}",
        f"{_P05}#torque-transfer-y-d-figure-10",
    )
    worse, deg, up_to = h["T_worse_below_hz"], h["T_max_degradation_db"], h["T_worse_up_to_hz"]
    edge = CONFIG.paper_T_band_hz[0]  # the paper's "below the band": below its 430 Hz edge
    add(
        "claim",
        "Sec. 4, Fig. 10",
        "y/d slightly worse below the band",
        "yes (small)",
        f"yes, by up to {deg:.2f} dB, below {up_to:.3g} Hz (paper's edge {_hz(edge)})" if worse else "no",
        rules.RULES["range"],
        rules.status_range(up_to if worse else 0.0, edge),
        f"largest |y/d| ratio (proposed / {it.reference}) below the low edge of the improved band, and "
        f"the highest frequency where it exceeds 0 dB, against the paper's edge{tag}",
        f"{_P05}#torque-transfer-y-d-figure-10",
    )
    rms = _fig9_rms(study)
    ratio = rms["proposed"] / rms[ref]
    add(
        "claim",
        "Sec. 4, Fig. 9",
        "the disturbance is clearly reduced in the time response",
        "yes",
        f"u_Pin RMS {rms['proposed']:.4f} A vs {rms[ref]:.4f} A ({100 * (ratio - 1):+.1f} %)",
        rules.RULES["yes/no"],
        rules.status_yes_no(ratio < 1.0, True),
        f"RMS of u_Pin over t >= 50 ms for d(t) of eq. (29), first-order-hold simulation, against {ref_txt}",
        f"{_P05}#time-response-to-d-t-figure-9",
    )
    p = h["pes_improvement_pct"]
    add(
        "claim",
        "Abstract, Sec. 4, Fig. 11",
        "accumulated PES improvement",
        f"{CONFIG.paper_pes_improvement_pct:g} %",
        f"{p:.1f} %",
        rules.RULES["rel"],
        rules.status_rel(p, CONFIG.paper_pes_improvement_pct),
        f"{it.disturbance} simulated disturbance, accumulation = {it.accumulation}, against {ref_txt}; exact "
        f"value {h['pes_improvement_analytic_pct']:.1f} %. The paper's Figure 11 is a measured PSD (an HDD "
        f"with its real disturbances); this one is simulated with a stated spectrum{tag}",
        f"{_P05}#random-disturbances-pes-spectrum-and-accumulated-pes-figure-11",
    )
    # ---- checks: design targets met by construction, internal cross-checks
    add(
        "check",
        "Sec. 4, Fig. 5 (design target)",
        "outer-loop crossover of P_id C",
        "960 Hz",
        f"{h['crossover_hz']:.1f} Hz",
        "check: 0.1 %",
        _check(abs(h["crossover_hz"] / 960.0 - 1) <= 1e-3),
        f"chosen by the study (K, L not given): pole placement, regulator zeta "
        f"{study.outer.regulator_zeta:g} at "
        f"{study.outer.regulator_wn_hz:.1f} Hz, estimator {study.outer.estimator_ratio:g}x faster; "
        f"GM {h['gm_db']:.2f} dB, PM {h['pm_deg']:.2f} deg",
        f"{_P01}#the-outer-loop-eq-28-figure-5",
    )
    g_r, n_r = _riccati_gamma(pq)
    add(
        "check",
        "ours (not in the paper)",
        "gamma: the LMI design against the Riccati reference",
        "LMI gamma within 0.25 % above the verified optimum",
        "not computed"
        if g_r is None
        else f"{pq.gamma:.4f} vs {g_r:.4f} ({100 * (pq.gamma / g_r - 1):+.2f} %)",
        "check: 0 to +0.25 %",
        _check(g_r is not None and -1e-4 <= pq.gamma / g_r - 1 <= 2.5e-3),
        n_r,
        f"{_P02}#lmi-against-riccati",
    )
    rz = design_level_check(noise_gain_of(it.design_level))
    add(
        "check",
        "ours (not in the paper)",
        "the study's Q is realizable by the stated rule",
        "Q stable, |Q| <= -20 dB above 1 MHz, C_DO <= C + 60 dB on 0.1-1 MHz",
        f"noise level {rz.noise_gain:g}: |Q| {rz.q_hf_gain_db:.1f} dB, C_DO - C {rz.cdo_excess_db:.1f} dB; "
        f"objective gamma {rz.objective_gamma:.3f} vs {pq.gamma:.3f} "
        f"({100 * (rz.objective_gamma / pq.gamma - 1):+.1f} %)",
        "check: the rule of design_level",
        _check(rz.passes),
        f"design level {it.design_level}; " + ("; ".join(rz.reasons) or "every part of the rule holds"),
        f"{_P05}#a-realizable-q-the-design-level",
    )
    add(
        "check",
        "ours",
        "every servo loop internally stable (no DO, conventional, proposed; full interconnection)",
        "yes",
        "yes" if h["stable"] else "no",
        "check: Re(poles) < 0",
        _check(h["stable"]),
        f"poles of the three servo loops, hidden modes included{tag}",
        f"{_P05}#internal-stability-of-every-loop",
    )
    q0 = float(np.real(response_hz(pq.Q, [0.0])[0]))
    e0 = abs(float(np.real(response_hz(E, [0.0])[0])))
    w1inv0 = abs(float(np.real(response_hz(W1inv, [0.0])[0])))
    add(
        "check",
        "eq. (12) at DC",
        "Q(0) and the residual bound at DC",
        "|1 - Q| small at DC: |E(0)| <= gamma |W1^-1(0)|",
        f"Q(0) = {q0:.4f}, |E(0)| = {e0:.4f} <= {pq.gamma * w1inv0:.4f} (paper-level Q)",
        "check: eq. (12) bound",
        _check(e0 <= pq.gamma * w1inv0 * (1 + 1e-6)),
        "the H-infinity Q has no unit DC gain: it rejects a constant disturbance only to the depth "
        "W1 asks for",
        f"{_P05}#sensitivity-u-p-in-d-figure-8",
    )
    return pd.DataFrame(rows, columns=list(COLUMNS))


def summary(table: pd.DataFrame) -> str:
    """One line: the counts of claims by status and of checks by status."""
    claims = table[table["kind"] == "claim"]
    checks = table[table["kind"] == "check"]
    c = ", ".join(f"{s} {int((claims['status'] == s).sum())}" for s in rules.STATUSES)
    k = ", ".join(f"{s} {int((checks['status'] == s).sum())}" for s in rules.CHECK_STATUSES)
    return f"{len(claims)} claims of the paper: {c}; {len(checks)} checks of the study: {k}"


def write_claims(path: str | Path, **kw) -> Path:
    """Write :func:`claims_table` to the CSV file ``path`` (the book reads ``data/results/claims.csv``).

    Returns the path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    claims_table(**kw).to_csv(path, index=False)
    return path

"""The NSS benchmark's headline tables for the book's claims page (``data/results/nss_*.csv``).

:func:`benchmark_table` turns the summaries of :func:`~.comparison.design_comparison` into one row
per parameter version and design, as display strings (fixed rounding, ``"–"`` where a value does
not apply, nothing NaN); :func:`answer_table` states the answer to "does the paper's DO improve
the benchmark's reference design?" from each comparison's ``answer``; :func:`verdict` is the same
answer as one sentence; :func:`write_benchmark_results` writes both tables as CSV.  The claims
page renders the files with ``csv-table``, so no number on it is typed by hand.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ...errors import InvalidParameterError

__all__ = [
    "DESIGN_LABELS",
    "BENCHMARK_COLUMNS",
    "benchmark_table",
    "answer_table",
    "verdict",
    "write_benchmark_results",
]

#: Display names of the designs of :func:`~.comparison.design_comparison` (unknown names are kept).
DESIGN_LABELS = {
    "reference": "reference (PID + notch)",
    "conventional": "conventional DO, equal r1",
    "proposed": "proposed DO (P_n)",
    "proposed_pf": "proposed DO (P_f)",
    "robust": "robust DO",
    "proposed_realized": "proposed DO, realized plant",
    "certified_do": "certified add-on DO (H2, notebook 09)",
}

#: How the answer table names the design it is about (``"the proposed DO"``).
ANSWER_SUBJECTS = {"proposed": "the proposed DO", "certified_do": "the certified add-on DO"}

BENCHMARK_COLUMNS = (
    "version",
    "design",
    "revolutions",
    "stable cases",
    "NRPE 3σ mean [%TP]",
    "NRPE 3σ worst [%TP]",
    "RPEpp mean [%TP]",
    "RPEpp worst [%TP]",
    "better than reference (NRPE / RPEpp)",
    "mean change vs reference (NRPE / RPEpp) [%]",
    "min GM [dB]",
    "min PM [deg]",
    "max |S| [dB]",
)

_CHANNELS = {"force": "force", "sensor_noise": "sensor noise", "flutter": "flutter", "rro": "RRO"}


def _fmt(x, spec: str) -> str:
    """``format(x, spec)``, or ``"–"`` for a missing or non-finite value."""
    if x is None:
        return "–"
    x = float(x)
    return format(x, spec) if math.isfinite(x) else "–"


def _check(comparisons) -> None:
    if not comparisons:
        raise InvalidParameterError("give at least one DesignComparison")
    for c in comparisons:
        if not hasattr(c, "summary") or "reference" not in c.summary.index:
            raise InvalidParameterError("each comparison must be a DesignComparison with a 'reference' row")


def benchmark_table(*comparisons) -> pd.DataFrame:
    """One row per version and design: the benchmark's numbers as display strings.

    Means, worst cases, margins and the mean change are over the stable cases of each design;
    "better than reference" counts the cases where the design's metric is lower than the
    reference's (an unstable case is never better).
    """
    _check(comparisons)
    rows = []
    for c in comparisons:
        for name, s in c.summary.iterrows():
            ref = name == "reference"
            rows.append({
                "version": f"v{c.version}",
                "design": DESIGN_LABELS.get(name, name),
                "revolutions": str(int(c.revolutions)),
                "stable cases": f"{int(s.n_stable)}/{int(s.n_cases)}",
                "NRPE 3σ mean [%TP]": _fmt(s.nrpe_mean, ".2f"),
                "NRPE 3σ worst [%TP]": _fmt(s.nrpe_worst, ".2f"),
                "RPEpp mean [%TP]": _fmt(s.rpe_pp_mean, ".2f"),
                "RPEpp worst [%TP]": _fmt(s.rpe_pp_worst, ".2f"),
                "better than reference (NRPE / RPEpp)":
                    "–" if ref else f"{int(s.n_nrpe_improved)} / {int(s.n_rpe_pp_improved)}",
                "mean change vs reference (NRPE / RPEpp) [%]":
                    "–" if ref else f"{_fmt(s.nrpe_change_pct, '+.1f')} / "
                                    f"{_fmt(s.rpe_pp_change_pct, '+.1f')}",
                "min GM [dB]": _fmt(s.gm_min_db, ".2f"),
                "min PM [deg]": _fmt(s.pm_min_deg, ".1f"),
                "max |S| [dB]": _fmt(s.s_peak_max_db, ".1f"),
            })
    return pd.DataFrame(rows, columns=list(BENCHMARK_COLUMNS))


def _answer_column(c) -> dict:
    a = c.answer
    design = getattr(c, "answer_design", "proposed")
    who = ANSWER_SUBJECTS.get(design, design)
    short = "proposed" if design == "proposed" else who.removeprefix("the ")
    n = int(c.summary.loc[design, "n_cases"])
    (gr, gp), (pr, pp), (sr, sp) = a["gm_min_db"], a["pm_min_deg"], a["s_peak_max_db"]
    return {
        f"does {who} improve the reference design?": "yes" if a["improves_reference"] else "no",
        f"stable cases with {who}": a["stable_cases"],
        "cases with a lower NRPE 3σ / RPEpp":
            f"{a['nrpe_improved_cases']} / {a['rpe_pp_improved_cases']} of {n}",
        "mean change of NRPE 3σ / RPEpp (stable cases)":
            f"{_fmt(a['nrpe_mean_change_pct'], '+.1f')} % / {_fmt(a['rpe_pp_mean_change_pct'], '+.1f')} %",
        f"worst gain margin, reference → {short}": f"{_fmt(gr, '.2f')} → {_fmt(gp, '.2f')} dB",
        f"worst phase margin, reference → {short}": f"{_fmt(pr, '.1f')} → {_fmt(pp, '.1f')} deg",
        f"largest sensitivity peak, reference → {short}": f"{_fmt(sr, '.1f')} → {_fmt(sp, '.1f')} dB",
        "disturbances it rejects (mean 1σ contribution down)":
            ", ".join(_CHANNELS[ch] for ch in a["rejects"]) or "none",
        "disturbances it amplifies (mean 1σ contribution up)":
            ", ".join(_CHANNELS[ch] for ch in a["amplifies"]) or "none",
    }


def answer_table(*comparisons) -> pd.DataFrame:
    """The answer of each comparison, one row per question and one column per version.

    The columns are named ``"v2 (1000 revolutions)"`` (version and simulated revolutions).
    """
    _check(comparisons)
    designs = {getattr(c, "answer_design", "proposed") for c in comparisons}
    if len(designs) > 1:
        raise InvalidParameterError(
            f"the comparisons answer for different designs {sorted(designs)}: give one table per design")
    cols = {f"v{c.version} ({int(c.revolutions)} revolutions)": _answer_column(c) for c in comparisons}
    questions = list(next(iter(cols.values())))
    out = pd.DataFrame({"question": questions, **{k: [v[q] for q in questions] for k, v in cols.items()}})
    return out


def verdict(comparison) -> str:
    """The answer of one comparison as one sentence (numbers with the rounding of :func:`answer_table`)."""
    _check((comparison,))
    a = _answer_column(comparison)
    q = list(a)
    who = ANSWER_SUBJECTS.get(getattr(comparison, "answer_design", "proposed"), "the DO")
    who = "the paper's DO" if who == "the proposed DO" else who
    return (f"v{comparison.version}: does {who} improve the reference design? {a[q[0]]}. "
            f"Stable on {a[q[1]]} cases; lower NRPE 3σ / RPEpp on {a[q[2]]} cases; mean change "
            f"{a[q[3]]}; worst gain margin {a[q[4]]}, worst phase margin {a[q[5]]}, largest "
            f"sensitivity peak {a[q[6]]}; it rejects {a[q[7]]} and amplifies {a[q[8]]}.")


def write_benchmark_results(directory, *comparisons, stem: str = "nss") -> dict[str, Path]:
    """Write ``{stem}_benchmark.csv`` (:func:`benchmark_table`) and ``{stem}_answer.csv``.

    Notebook 08 writes ``nss_*`` (the paper's DO), notebook 09 ``nss_improved_*`` (the certified
    add-on DO).

    Returns
    -------
    dict
        ``{"benchmark": path, "answer": path}``.
    """
    if not stem or not stem.replace("_", "").isalnum():
        raise InvalidParameterError(
            f"stem must be a plain file-name stem (letters, digits, '_'), got {stem!r}")
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    out = {"benchmark": d / f"{stem}_benchmark.csv", "answer": d / f"{stem}_answer.csv"}
    benchmark_table(*comparisons).to_csv(out["benchmark"], index=False)
    answer_table(*comparisons).to_csv(out["answer"], index=False)
    return out

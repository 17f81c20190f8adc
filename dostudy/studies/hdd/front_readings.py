"""Reading the Pareto fronts of :mod:`.fronts`: operating points and the verdicts they give.

A front is read at a stated operating point: among the designs of each curve that meet a
robustness constraint (e.g. worst-case ``r1`` over the plant map at least that of a given
design, and stable on every plant), the one with the largest PES reduction
(:func:`read_front`).  :func:`operating_points` fixes the study's three points,
:func:`front_verdicts` grades the questions asked of them by a stated rule.  Tables only: the
fronts are computed by :func:`.fronts.evaluate_fronts`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...errors import InvalidParameterError

__all__ = [
    "HEADLINE_DESIGN",
    "ROBUST_DESIGN",
    "VERDICT_COLUMNS",
    "read_front",
    "operating_points",
    "front_verdicts",
]


def read_front(
    designs: pd.DataFrame, *, value: str, constraint: str, at_least: float, require_stable: bool = False
) -> pd.DataFrame:
    """The best design of every group subject to ``constraint >= at_least``.

    The reading of a front at an operating point: among the designs of a group (a curve, or
    one proposed DO) that meet the constraint (e.g. ``worst_r1 >= 0.40``; with
    ``require_stable`` also stable on every grid point), the one with the largest ``value``
    (e.g. ``worst_pes_pct``).  A group with no such design is left out.

    Returns
    -------
    pandas.DataFrame
        One row per group, best first.
    """
    for col in (value, constraint):
        if col not in designs.columns:
            raise InvalidParameterError(f"unknown column {col!r}; columns: {list(designs.columns)}")
    if not np.isfinite(at_least):
        raise InvalidParameterError(f"at_least must be a finite number, got {at_least!r}")
    ok = designs[designs[constraint] >= at_least]
    if require_stable:
        ok = ok[ok.stable]
    ok = ok[np.isfinite(ok[value])]
    best = ok.loc[ok.groupby("group")[value].idxmax()] if not ok.empty else ok
    return best.sort_values(value, ascending=False).reset_index(drop=True)


#: The study's default design and its robust reading (the same Q, M read on the DO loop).
HEADLINE_DESIGN = "proposed DO (M on total loop, realizable Q)"
ROBUST_DESIGN = "proposed DO (M on DO loop, realizable Q)"


def operating_points(
    designs: pd.DataFrame,
    *,
    headline: str = HEADLINE_DESIGN,
    robust: str = ROBUST_DESIGN,
    gm_db: float = 6.0,
    pm_deg: float = 30.0,
) -> dict[str, pd.DataFrame]:
    """The fronts read at the study's three stated operating points (:func:`read_front`).

    1. ``"equal nominal r1"``: nominal ``r1`` at least the ``headline`` design's (page 05's rule),
       value the nominal PES reduction;
    2. ``"equal worst-case r1"``: worst-case ``r1`` at least the ``robust`` design's and stable on
       every plant, value the worst-case PES reduction;
    3. ``"classical margins"``: nominal GM >= ``gm_db`` [dB] and PM >= ``pm_deg`` [deg], stable on
       every plant, value the nominal PES reduction.

    Returns
    -------
    dict
        Name -> the best design of every group there (best first); each frame has the
        attributes ``value`` (the column ranked) and ``constraint`` (text) in ``.attrs``.
    """
    rows = designs.set_index("design")
    missing = [n for n in (headline, robust) if n not in rows.index]
    if missing:
        raise InvalidParameterError(f"designs {missing} are not on the fronts; designs: {sorted(rows.index)}")
    t_nom, t_worst = float(rows.at[headline, "nominal_r1"]), float(rows.at[robust, "worst_r1"])
    out = {
        "equal nominal r1": (
            read_front(designs, value="nominal_pes_pct", constraint="nominal_r1", at_least=t_nom),
            "nominal_pes_pct",
            f"nominal r1 >= {t_nom:.3f} ({headline})",
        ),
        "equal worst-case r1": (
            read_front(
                designs, value="worst_pes_pct", constraint="worst_r1", at_least=t_worst, require_stable=True
            ),
            "worst_pes_pct",
            f"worst-case r1 >= {t_worst:.3f} ({robust}), stable on every plant",
        ),
        "classical margins": (
            read_front(
                designs[designs.nominal_pm_deg >= pm_deg],
                value="nominal_pes_pct",
                constraint="nominal_gm_db",
                at_least=gm_db,
                require_stable=True,
            ),
            "nominal_pes_pct",
            f"nominal GM >= {gm_db:g} dB, PM >= {pm_deg:g} deg, stable on every plant",
        ),
    }
    for frame, value, text in out.values():
        frame.attrs.update(value=value, constraint=text)
    return {k: v[0] for k, v in out.items()}


def _best_of(frame: pd.DataFrame, kind: str):
    r = frame[(frame.kind == kind) & (frame.design_level != "paper")]  # realizable designs only
    return r.iloc[0] if len(r) else None


#: Columns of :func:`front_verdicts`.
VERDICT_COLUMNS = ("id", "question", "rule", "measured", "verdict")


def front_verdicts(
    designs: pd.DataFrame,
    readings: dict[str, pd.DataFrame],
    *,
    headline: str = HEADLINE_DESIGN,
    robust: str = ROBUST_DESIGN,
    lead_points: float = 1.0,
) -> pd.DataFrame:
    """The HDD study's answers read off the fronts, each by a stated rule (strings, no NaN).

    Rows: the headline design's robustness over the map; at each operating point of
    :func:`operating_points`, does the proposed DO beat the best conventional DO, and does it
    beat re-tuning the outer loop alone (the practitioner's question)?  "yes" needs the best
    proposed design at the point to lead by more than ``lead_points`` percentage points of PES
    reduction; "no" otherwise (including when no proposed design meets the point).
    """
    rows = designs.set_index("design")
    h = rows.loc[headline]
    out = [
        dict(
            id="V1",
            question=f"is the study's default DO ({headline}) stable on every plant of the map?",
            rule="yes when internally stable on every plant of the 9 x 7 map",
            measured=f"stable on {h.n_stable}/{h.n_points}; {robust}: {rows.at[robust, 'n_stable']}/"
            f"{rows.at[robust, 'n_points']}, worst-case r1 {rows.at[robust, 'worst_r1']:.3f}",
            verdict="yes" if bool(h.stable) else "no",
        )
    ]
    for name, frame in readings.items():
        value = frame.attrs["value"]
        p = _best_of(frame, "proposed")
        for kind, alt in (
            ("conventional", "the best conventional DO"),
            ("outer_retuned", "re-tuning the outer loop"),
        ):
            a = _best_of(frame, kind)
            if p is None:
                lead = -math.inf
            else:
                lead = math.inf if a is None else float(p[value] - a[value])
            mine = "no proposed design meets it" if p is None else f"{p.design} {p[value]:.1f} %"
            theirs = f"no {kind} design meets it" if a is None else f"{a.design} {a[value]:.1f} %"
            measured = f"{mine}; {theirs}" + (f" (lead {lead:+.1f} points)" if math.isfinite(lead) else "")
            out.append(
                dict(
                    id=f"V{len(out) + 1}",
                    question=f"{name}: does the proposed DO beat {alt}?",
                    rule=f"{frame.attrs['constraint']}; yes when the proposed DO's {value} leads "
                    f"by more than {lead_points:g} points",
                    measured=measured,
                    verdict="yes" if lead > lead_points else "no",
                )
            )
    return pd.DataFrame(out, columns=list(VERDICT_COLUMNS))

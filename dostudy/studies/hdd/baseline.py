"""A fair conventional baseline: the conventional DO at equal robustness, trade-off and paper match.

The paper (Section 4) compares the proposed DO with a conventional DO whose Q filter it does
not specify.  A fair reference is a conventional DO of the *same robustness*: the same
modulus margin ``r1 = min_w |1 + L_total(j w)|`` of the total loop ``L_total = P_id C_tot``
(``u = -C_tot y``, the whole controller; :attr:`dostudy.servo.loop.ServoLoop.L_total`).

* :func:`equal_r1_bandwidth` -- the low-pass Q bandwidth at which the conventional DO's total
  loop has a given ``r1`` (bracketing on a log scan of the stable branch, then Brent's method
  in log bandwidth);
* :func:`conventional_tradeoff` -- one tidy row per (family, order, bandwidth): stability,
  ``r1``, GM, PM, the analytic PES variance and, with the conventional DO as the *reference*,
  the improvement bands of ``u_Pin/d`` and ``y/d`` and the PES improvement of a given proposed
  loop;
* :func:`paper_match_search` / :func:`match_table` -- does any conventional baseline reproduce
  the paper's 500 Hz, 430 Hz and 10.8 % together, under the stated rule of :func:`match_table`?

Every function takes the plants, the outer controller and the proposed loop as arguments
(nothing is read from the default study), frequencies in [Hz].

The module is longer than 600 lines because the three steps share one table format and its
sentinels (below); split, each would repeat the column conventions.

Sentinels (no NaN anywhere)
---------------------------
Rows whose closed loop is unstable have ``stable=False``, and every metric column holds
the value in :data:`UNSTABLE_SENTINELS`: ``r1``, ``gm_db``, ``pm_deg``, ``pes_var`` and the
PES percentages as the study's one convention :data:`.measures.UNSTABLE_METRICS` (``r1 = 0``,
margins ``-inf``, variance ``inf``, PES change ``-inf``: never a value a stable loop could
have); band edges and ``T_max_degradation_db`` ``0.0``; band counts ``0``; flags ``False``.
A stable row without an improvement band overlapping the paper's band has that band's edges
``0.0`` and ``*_has_band=False`` (the convention of :func:`~.analyses.interpretation_sweep`);
without a T band, or with one that starts at the grid's lower end, ``T_worse_below=False``
and ``T_max_degradation_db=0.0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize

from ...do.conventional import Q_FAMILIES, conventional_do
from ...do.metric import nyquist_metrics
from ...errors import InvalidParameterError, OptimizationError
from ...servo.limits import conventional_do_stability_limit
from ...servo.loop import STRUCTURES, ServoLoop, servo_loop
from ...validation import check_positive
from .config import CONFIG
from .measures import (
    UNSTABLE_METRICS,
    analytic_variance,
    band_covering,
    frequency_grid,
    improvement_bands,
    response_hz,
    stationary_variance,
)

# .analyses (bands, the PES variance) is imported inside the functions that need it: it
# imports .pipeline, which may import this module for an equal-r1 baseline rule.

__all__ = [
    "EqualR1Result",
    "equal_r1_bandwidth",
    "UNSTABLE_SENTINELS",
    "TRADEOFF_COLUMNS",
    "conventional_tradeoff",
    "PaperMatch",
    "match_table",
    "paper_match_search",
]

#: The paper's numbers (Section 4) the search tries to reproduce.
PAPER_S_LOW_HZ = CONFIG.paper_S_band_hz[0]
PAPER_T_LOW_HZ = CONFIG.paper_T_band_hz[0]
PAPER_PES_PCT = CONFIG.paper_pes_improvement_pct
#: Tolerances of the match: the claims rules ``band`` (one-third octave) and ``rel`` (5 %),
#: :data:`.claim_rules.BAND_FACTOR` and :data:`.claim_rules.REL_TOL` (not imported: see above).
EDGE_FACTOR = 2.0 ** (1.0 / 3.0)
PES_RTOL = 0.05

#: Columns of :func:`conventional_tradeoff` (the last group only with ``proposed_loop``).
TRADEOFF_COLUMNS = (
    "family",
    "order",
    "bandwidth_hz",
    "stable",
    "r1",
    "gm_db",
    "pm_deg",
    "pes_var",
    "pes_change_vs_none_pct",
)
_COMPARISON_COLUMNS = (
    "S_has_band",
    "S_band_lo_hz",
    "S_band_hi_hz",
    "S_n_bands",
    "T_has_band",
    "T_band_lo_hz",
    "T_band_hi_hz",
    "T_n_bands",
    "T_worse_below",
    "T_max_degradation_db",
    "pes_improvement_pct",
)

#: Values of the metric columns of an unstable row (see the module docstring).
UNSTABLE_SENTINELS = {
    "r1": UNSTABLE_METRICS["r1"],
    "gm_db": UNSTABLE_METRICS["gm_db"],
    "pm_deg": UNSTABLE_METRICS["pm_deg"],
    "pes_var": UNSTABLE_METRICS["pes_variance"],
    "pes_change_vs_none_pct": UNSTABLE_METRICS["pes_improvement_pct"],
    "S_has_band": False,
    "S_band_lo_hz": 0.0,
    "S_band_hi_hz": 0.0,
    "S_n_bands": 0,
    "T_has_band": False,
    "T_band_lo_hz": 0.0,
    "T_band_hi_hz": 0.0,
    "T_n_bands": 0,
    "T_worse_below": False,
    "T_max_degradation_db": 0.0,
    "pes_improvement_pct": UNSTABLE_METRICS["pes_improvement_pct"],
}


def _check_structure(structure: str) -> None:
    if structure not in STRUCTURES:
        raise InvalidParameterError(f"unknown structure {structure!r}; use one of {STRUCTURES}")


def _conv_loop(P_n, P_id, C, bw, *, family, order, structure) -> ServoLoop:
    do = conventional_do(P_n, bandwidth_hz=float(bw), order=order, family=family)
    return servo_loop(P_id, C, do, structure=structure)


def _r1(loop: ServoLoop) -> float:
    return float(nyquist_metrics(loop.L_total).r1)


# --------------------------------------------------------------------------------------
# 1. the conventional Q bandwidth of equal robustness
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EqualR1Result:
    """The conventional DO whose total loop has the target ``r1`` (:func:`equal_r1_bandwidth`).

    Attributes
    ----------
    bandwidth_hz : float
        Q bandwidth [Hz] (pole radius, :func:`dostudy.do.conventional.lowpass_q`).
    r1 : float
        ``min_w |1 + L_total(j w)|`` achieved there [-].
    target_r1 : float
    gm_db, pm_deg : float
        Gain margin [dB] and phase margin [deg] of the same total loop.
    iterations : int
        Brent iterations after the bracketing scan.
    family : str
    order : int
        Order of Q actually used.
    structure : str
    stability_limit_hz : float
        Lower end of the bracket of the stability limit (the top of the stable branch) [Hz].
    r1_no_do : float
        ``r1`` of the loop without DO (the supremum of attainable targets).
    monotone : bool
        ``r1`` is non-increasing over the whole scan of the stable branch.
    n_crossings : int
        Sign changes of ``r1 - target_r1`` on the scan (1: the crossing is unique there).
    scan_hz, scan_r1 : tuple of float
        The bracketing scan.
    """

    bandwidth_hz: float
    r1: float
    target_r1: float
    gm_db: float
    pm_deg: float
    iterations: int
    family: str
    order: int
    structure: str
    stability_limit_hz: float
    r1_no_do: float
    monotone: bool
    n_crossings: int
    scan_hz: tuple
    scan_r1: tuple


def equal_r1_bandwidth(
    P_n,
    P_id,
    C,
    target_r1: float,
    *,
    family: str = "butterworth",
    order: int | None = None,
    structure: str = "parallel",
    bracket_hz: tuple[float, float] = (10.0, 1.0e5),
    n_scan: int = 40,
    rtol: float = 1e-10,
    monotone_tol: float = 1e-9,
) -> EqualR1Result:
    """Bandwidth [Hz] of the conventional low-pass Q at which the total loop's ``r1`` equals ``target_r1``.

    The stable branch is ``[bracket_hz[0], f_lim]`` with ``f_lim`` the stability limit of
    this family and order (:func:`dostudy.servo.limits.conventional_do_stability_limit`,
    searched in ``bracket_hz``).  ``r1`` is evaluated on ``n_scan`` log-spaced bandwidths of
    that branch; the first interval where ``r1 - target_r1`` changes sign is refined by
    Brent's method in ``log(bandwidth)`` to the relative tolerance ``rtol``.  ``r1`` falls as
    the bandwidth rises (checked: :attr:`EqualR1Result.monotone`); should it not, the
    *first* crossing is returned (the widest Q whose whole lower branch keeps ``r1 >=
    target``).

    Parameters
    ----------
    P_n, P_id : LTI
        Nominal and identified plant.
    C : LTI
        Outer controller (``u_C = -C y``).
    target_r1 : float
        Required modulus margin, e.g. ``nyquist_metrics(proposed_loop.L_total).r1``.
    family, order
        Of the low-pass Q (:func:`dostudy.do.conventional.conventional_do`; ``order=None``:
        the relative degree of ``P_n``).
    structure : {"parallel", "conventional"}
    bracket_hz : (float, float)
        Lowest bandwidth of the branch, and the upper end of the stability-limit search [Hz].
    n_scan : int
        Points of the bracketing scan (>= 3).
    rtol : float
        Relative tolerance of the bandwidth.
    monotone_tol : float
        Rise of ``r1`` between scan points tolerated as "non-increasing".

    Returns
    -------
    EqualR1Result

    Raises
    ------
    InvalidParameterError
        Bad arguments (``target_r1 <= 0``, bad bracket, unknown family/structure).
    OptimizationError
        The target is not attainable: at or above ``r1`` of the loop without DO, above ``r1``
        at the lowest bandwidth of the bracket, or no crossing on the stable branch.
    """
    target = check_positive("target_r1", target_r1)
    rtol = check_positive("rtol", rtol)
    _check_structure(structure)
    if family not in Q_FAMILIES:
        raise InvalidParameterError(f"unknown Q family {family!r}; use one of {Q_FAMILIES}")
    try:
        lo, hi = (check_positive("bracket_hz", b) for b in bracket_hz)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(
            f"bracket_hz must be a (lo, hi) pair of positive [Hz], got {bracket_hz!r}"
        ) from exc
    if not lo < hi or int(n_scan) < 3:
        raise InvalidParameterError(
            f"need bracket_hz[0] < bracket_hz[1] and n_scan >= 3, got {bracket_hz}, {n_scan}"
        )

    r1_none = _r1(servo_loop(P_id, C))
    if target >= r1_none:
        raise OptimizationError(
            f"target r1 = {target:.6g} is not attainable: the loop without DO has r1 = {r1_none:.6g} "
            f"and a conventional DO only lowers it (r1 falls as the Q bandwidth rises); use a target "
            f"below {r1_none:.6g}"
        )
    lim = conventional_do_stability_limit(
        P_n, P_id, C, order=order, family=family, structure=structure, f_lo_hz=lo, f_hi_hz=hi
    )
    top = lim.stable_hz

    def loop(bw):
        return _conv_loop(P_n, P_id, C, bw, family=family, order=order, structure=structure)

    grid = np.geomspace(lo, top, int(n_scan))
    r1s = np.array([_r1(loop(b)) for b in grid])
    monotone = bool(np.all(np.diff(r1s) <= monotone_tol))
    if r1s[0] < target:
        raise OptimizationError(
            f"target r1 = {target:.6g} is not attainable on the bracket: already r1 = {r1s[0]:.6g} at "
            f"the lowest bandwidth {lo:.6g} Hz ({family}, order {order}); lower bracket_hz[0]"
        )
    below = np.nonzero(r1s < target)[0]
    if below.size == 0:
        raise OptimizationError(
            f"no crossing of r1 = {target:.6g} on the stable branch {lo:.6g} .. {top:.6g} Hz "
            f"({family}, order {order}): the smallest r1 there is {r1s.min():.6g}"
        )
    k = int(below[0])
    a, b = math.log(grid[k - 1]), math.log(grid[k])
    root, info = optimize.brentq(
        lambda lb: _r1(loop(math.exp(lb))) - target,
        a,
        b,
        xtol=rtol,
        rtol=4 * np.finfo(float).eps,
        full_output=True,
    )
    bw = math.exp(root)
    cl = loop(bw)
    nm = nyquist_metrics(cl.L_total)
    do_order = conventional_do(P_n, bandwidth_hz=bw, order=order, family=family).q_order
    return EqualR1Result(
        bandwidth_hz=float(bw),
        r1=float(nm.r1),
        target_r1=float(target),
        gm_db=float(nm.gm_db),
        pm_deg=float(nm.pm),
        iterations=int(info.iterations),
        family=family,
        order=int(do_order),
        structure=structure,
        stability_limit_hz=float(top),
        r1_no_do=float(r1_none),
        monotone=monotone,
        n_crossings=int(np.count_nonzero(np.diff(np.sign(r1s - target)))),
        scan_hz=tuple(float(x) for x in grid),
        scan_r1=tuple(float(x) for x in r1s),
    )


# --------------------------------------------------------------------------------------
# 2. the trade-off table
# --------------------------------------------------------------------------------------
def _pes_variance(sys, fs_hz: float, disturbance: str) -> float:
    """Stationary variance of the output of ``sys`` for a unit-variance, zero-order-held disturbance.

    The quantity of :func:`~.analyses.pes_comparison` (``improvement_analytic_pct``),
    ``int_0^{fs/2} |H_zoh(e^{j 2 pi f/fs})|^2 (2/fs) shape(f) df``.  For white noise it is, by
    Parseval, ``sum_k h_k^2 = C_d P C_d^T + D_d D_d^T`` with ``P`` the discrete Lyapunov
    solution of the same discretization (some 500 times faster than the 200 000-point
    quadrature, equal to it within 1e-12 relative; tested); other spectra use the quadrature.
    """

    if disturbance != "white":
        return analytic_variance(sys, fs_hz, disturbance)
    return stationary_variance(sys, fs_hz)


def _pes_pct(v_new: float, v_ref: float, accumulation: str) -> float:
    """``100 (1 - A_new / A_ref)``, ``A`` the variance or the RMS (:func:`~.analyses.pes_comparison`)."""
    ratio = v_new / v_ref
    return 100.0 * (1.0 - (ratio if accumulation == "variance" else math.sqrt(ratio)))


def _comparison(ref: ServoLoop, new: ServoLoop, f, S_band_hz, T_band_hz) -> dict:
    """Bands where ``new`` improves on ``ref`` (``u_Pin/d``, ``y/d``), as in ``headline_figures``."""

    out = {}
    for nm, sig, paper in (("S", "u_Pin", S_band_hz), ("T", "y", T_band_hz)):
        bands = improvement_bands(ref.transfer(sig), new.transfer(sig), f)
        band = band_covering(bands, *paper)
        out[f"{nm}_has_band"] = band is not None
        out[f"{nm}_band_lo_hz"] = float(band[0]) if band else 0.0
        out[f"{nm}_band_hi_hz"] = float(band[1]) if band else 0.0
        out[f"{nm}_n_bands"] = len(bands)
    worse_db = 0.0  # sentinel: no T band, or the band starts at the grid's lower end
    worse = False
    if out["T_has_band"]:
        fl = f[f < out["T_band_lo_hz"]]
        if fl.size:
            r = np.abs(response_hz(new.transfer("y"), fl)) / np.abs(response_hz(ref.transfer("y"), fl))
            worse_db = float(np.max(20 * np.log10(r)))
            worse = worse_db > 0
    out["T_worse_below"] = bool(worse)
    out["T_max_degradation_db"] = worse_db
    return out


def conventional_tradeoff(
    P_n,
    P_id,
    C,
    bandwidths_hz,
    *,
    families: tuple[str, ...] = ("butterworth", "binomial"),
    orders: tuple[int, ...] = (2, 3),
    structure: str = "parallel",
    proposed_loop: ServoLoop | None = None,
    band_grid_hz: tuple[float, float, int] = CONFIG.band_grid_hz,
    paper_S_band_hz: tuple[float, float] = CONFIG.paper_S_band_hz,
    paper_T_band_hz: tuple[float, float] = CONFIG.paper_T_band_hz,
    fs_hz: float = CONFIG.fs_hz,
    disturbance: str = "white",
    accumulation: str = "variance",
) -> pd.DataFrame:
    """The conventional DO's robustness/performance trade-off, one row per (family, order, bandwidth).

    Parameters
    ----------
    P_n, P_id, C : LTI
        Nominal plant, identified plant, outer controller.
    bandwidths_hz : array_like
        Q bandwidths [Hz] (the same for every family and order).
    families, orders
        Low-pass Q families (:data:`dostudy.do.conventional.Q_FAMILIES`) and orders.
    structure : {"parallel", "conventional"}
    proposed_loop : ServoLoop, optional
        The loop compared *against* each conventional DO (the conventional DO is the
        reference); without it the comparison columns are omitted.
    band_grid_hz : (f_min, f_max, n)
        Grid of the improvement-band search.
    paper_S_band_hz, paper_T_band_hz : (float, float)
        The paper's bands; the improvement band overlapping each most is reported
        (:func:`~.measures.band_covering`).
    fs_hz, disturbance
        The accumulated PES is the stationary variance of ``y`` for a unit-variance
        disturbance of that spectrum, zero-order held at ``fs_hz`` -- the exact value of
        :func:`~.analyses.pes_comparison` (``improvement_analytic_pct``).
    accumulation : {"variance", "rms"}
        The percentages compare variances or RMS values (as the interpretation option (e)).

    Returns
    -------
    pandas.DataFrame
        :data:`TRADEOFF_COLUMNS`: ``family, order, bandwidth_hz, stable, r1, gm_db [dB],
        pm_deg [deg], pes_var`` (variance of ``y`` [rad^2 per unit disturbance variance]),
        ``pes_change_vs_none_pct`` (``100 (1 - A_conv / A_none)``: positive when the
        conventional DO lowers the PES); with ``proposed_loop`` also ``S_has_band,
        S_band_lo_hz, S_band_hi_hz, S_n_bands`` (``u_Pin/d``), the same for ``T`` (``y/d``),
        ``T_worse_below`` (``y/d`` of the proposed loop worse somewhere below the T band),
        ``T_max_degradation_db`` (the largest such degradation [dB]) and
        ``pes_improvement_pct`` (``100 (1 - A_proposed / A_conv)``).  Unstable rows and missing
        bands: see :data:`UNSTABLE_SENTINELS` and the module docstring.
    """
    _check_structure(structure)
    if accumulation not in ("variance", "rms"):
        raise InvalidParameterError(f"accumulation must be 'variance' or 'rms', got {accumulation!r}")
    bws = np.atleast_1d(np.asarray(bandwidths_hz, dtype=float))
    if bws.ndim != 1 or bws.size == 0 or not np.all(np.isfinite(bws)) or np.any(bws <= 0):
        raise InvalidParameterError("bandwidths_hz must be a non-empty 1-D array of positive [Hz]")
    for fam in families:
        if fam not in Q_FAMILIES:
            raise InvalidParameterError(f"unknown Q family {fam!r}; use one of {Q_FAMILIES}")

    f = frequency_grid(*band_grid_hz)
    v_none = _pes_variance(servo_loop(P_id, C).transfer("y"), fs_hz, disturbance)
    v_prop = None
    if proposed_loop is not None:
        if not proposed_loop.stable:
            raise InvalidParameterError("proposed_loop is unstable: there is nothing to compare")
        v_prop = _pes_variance(proposed_loop.transfer("y"), fs_hz, disturbance)
    cols = TRADEOFF_COLUMNS + (_COMPARISON_COLUMNS if proposed_loop is not None else ())
    rows = []
    for fam in families:
        for order in orders:
            for bw in bws:
                cl = _conv_loop(P_n, P_id, C, bw, family=fam, order=int(order), structure=structure)
                row = {
                    "family": fam,
                    "order": int(order),
                    "bandwidth_hz": float(bw),
                    "stable": bool(cl.stable),
                }
                if not cl.stable:
                    row.update({k: UNSTABLE_SENTINELS[k] for k in cols[4:]})
                    rows.append(row)
                    continue
                nm = nyquist_metrics(cl.L_total)
                v = _pes_variance(cl.transfer("y"), fs_hz, disturbance)
                row.update(
                    r1=float(nm.r1),
                    gm_db=float(nm.gm_db),
                    pm_deg=float(nm.pm),
                    pes_var=float(v),
                    pes_change_vs_none_pct=_pes_pct(v, v_none, accumulation),
                )
                if proposed_loop is not None:
                    row.update(_comparison(cl, proposed_loop, f, paper_S_band_hz, paper_T_band_hz))
                    row["pes_improvement_pct"] = _pes_pct(v_prop, v, accumulation)
                rows.append(row)
    return pd.DataFrame(rows, columns=list(cols))


# --------------------------------------------------------------------------------------
# 3. does any conventional baseline reproduce the paper's numbers?
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PaperMatch:
    """Answer of :func:`match_table` / :func:`paper_match_search`.

    Attributes
    ----------
    table : pandas.DataFrame
        The trade-off rows with ``S_match, T_match, pes_match, match_all`` (bool) and
        ``distance`` (see :func:`match_table`; ``inf`` for unstable rows).
    best : dict
        The stable row of smallest ``distance`` (the nearest candidate).
    any_match : bool
        Some stable row matches all three criteria.
    any_S_match, any_T_match, any_pes_match : bool
    n_candidates : int
        Stable rows.
    n_S_match, n_T_match, n_pes_match, n_match_all, n_S_and_T_match : int
        Stable rows meeting each criterion, all three, and both band edges.
    rule : str
        The matching rule in words.
    """

    table: pd.DataFrame
    best: dict
    any_match: bool
    any_S_match: bool
    any_T_match: bool
    any_pes_match: bool
    n_candidates: int
    n_S_match: int
    n_T_match: int
    n_pes_match: int
    n_match_all: int
    n_S_and_T_match: int
    rule: str


def match_table(
    table: pd.DataFrame,
    *,
    S_low_hz: float = PAPER_S_LOW_HZ,
    T_low_hz: float = PAPER_T_LOW_HZ,
    pes_pct: float = PAPER_PES_PCT,
    edge_factor: float = EDGE_FACTOR,
    pes_rtol: float = PES_RTOL,
    missing_edge_log2: float | None = None,
) -> PaperMatch:
    """Judge a trade-off table (:func:`conventional_tradeoff` with a proposed loop) by the match rule.

    Rule (stable rows only):

    * ``S_match``: an improvement band of ``u_Pin/d`` overlaps the paper's band and its low
      edge lies within a factor ``edge_factor`` (one-third octave, the claims rule ``band``)
      of ``S_low_hz`` (500 Hz);
    * ``T_match``: the same for ``y/d`` and ``T_low_hz`` (430 Hz);
    * ``pes_match``: ``|pes_improvement_pct / pes_pct - 1| <= pes_rtol`` (5 %, the claims
      rule ``rel``);
    * ``match_all``: the three together.

    Nearest candidate: smallest ``distance = log2(S_lo/S_low)^2 + log2(T_lo/T_low)^2 +
    (pes/pes_pct - 1)^2``; a missing band counts as ``missing_edge_log2`` octaves off
    (default: the span of the band grid, 1 Hz .. 100 kHz = 16.6 octaves, worse than any edge
    on the grid).  Unstable rows get ``distance = inf`` and never match.

    Raises
    ------
    InvalidParameterError
        Missing columns, no stable row, or bad tolerances.
    """
    need = {"stable", "S_has_band", "S_band_lo_hz", "T_has_band", "T_band_lo_hz", "pes_improvement_pct"}
    miss = need - set(table.columns)
    if miss:
        raise InvalidParameterError(f"table lacks columns {sorted(miss)}; build it with a proposed_loop")
    fac = check_positive("edge_factor", edge_factor)
    if fac < 1.0:
        raise InvalidParameterError(f"edge_factor must be >= 1, got {fac}")
    tol = check_positive("pes_rtol", pes_rtol)
    S0, T0, P0 = (
        check_positive(n, v)
        for n, v in (("S_low_hz", S_low_hz), ("T_low_hz", T_low_hz), ("pes_pct", pes_pct))
    )
    pen = (
        math.log2(CONFIG.band_grid_hz[1] / CONFIG.band_grid_hz[0])
        if missing_edge_log2 is None
        else missing_edge_log2
    )
    pen = check_positive("missing_edge_log2", pen)

    t = table.copy().reset_index(drop=True)
    stable = t["stable"].to_numpy(dtype=bool)
    if not stable.any():
        raise InvalidParameterError("no stable row in the table: no candidate baseline")

    def edge_err(has, lo, target):
        has = has.to_numpy(dtype=bool) & stable
        lo = lo.to_numpy(dtype=float)
        e = np.full(lo.shape, pen)
        e[has] = np.abs(np.log2(lo[has] / target))
        return has, e

    hS, eS = edge_err(t["S_has_band"], t["S_band_lo_hz"], S0)
    hT, eT = edge_err(t["T_has_band"], t["T_band_lo_hz"], T0)
    eP = np.abs(t["pes_improvement_pct"].to_numpy(dtype=float) / P0 - 1.0)
    slack = 1e-12
    t["S_match"] = hS & (eS <= math.log2(fac) + slack)
    t["T_match"] = hT & (eT <= math.log2(fac) + slack)
    t["pes_match"] = stable & (eP <= tol + slack)
    t["match_all"] = t["S_match"] & t["T_match"] & t["pes_match"]
    t["distance"] = np.where(stable, eS**2 + eT**2 + eP**2, math.inf)
    best = t.loc[int(np.argmin(t["distance"].to_numpy()))].to_dict()
    rule = (
        f"stable rows; band low edge within a factor {fac:.4g} of {S0:g} Hz (u_Pin/d) and of "
        f"{T0:g} Hz (y/d); PES improvement within {100 * tol:g} % (relative) of {P0:g} %; distance = "
        f"sum of squared log2 edge ratios + squared relative PES error, a missing band = {pen:.3g} "
        f"octaves"
    )
    n = lambda c: int(t[c].sum())  # noqa: E731
    return PaperMatch(
        table=t,
        best=best,
        any_match=bool(t["match_all"].any()),
        any_S_match=bool(t["S_match"].any()),
        any_T_match=bool(t["T_match"].any()),
        any_pes_match=bool(t["pes_match"].any()),
        n_candidates=int(stable.sum()),
        n_S_match=n("S_match"),
        n_T_match=n("T_match"),
        n_pes_match=n("pes_match"),
        n_match_all=n("match_all"),
        n_S_and_T_match=int((t["S_match"] & t["T_match"]).sum()),
        rule=rule,
    )


def paper_match_search(
    P_n,
    P_id,
    C,
    proposed_loop: ServoLoop,
    *,
    families: tuple[str, ...] = ("butterworth", "binomial"),
    orders: tuple[int, ...] = (2, 3),
    structure: str = "parallel",
    f_min_hz: float = 100.0,
    n_bandwidths: int = 60,
    stability_search_hz: tuple[float, float] = (10.0, 1.0e5),
    band_grid_hz: tuple[float, float, int] = CONFIG.band_grid_hz,
    paper_S_band_hz: tuple[float, float] = CONFIG.paper_S_band_hz,
    paper_T_band_hz: tuple[float, float] = CONFIG.paper_T_band_hz,
    paper_pes_pct: float = PAPER_PES_PCT,
    edge_factor: float = EDGE_FACTOR,
    pes_rtol: float = PES_RTOL,
    fs_hz: float = CONFIG.fs_hz,
    disturbance: str = "white",
    accumulation: str = "variance",
) -> PaperMatch:
    """Search every conventional baseline for one that reproduces the paper's 500 Hz / 430 Hz / 10.8 %.

    For each (family, order), ``n_bandwidths`` log-spaced bandwidths from ``f_min_hz`` up to
    the top of the stable branch (the stable end of the bracket of
    :func:`dostudy.servo.limits.conventional_do_stability_limit`, searched in
    ``stability_search_hz``) are tabulated by :func:`conventional_tradeoff` with the
    conventional DO as the reference of ``proposed_loop``, and the table is judged by
    :func:`match_table`: band low edges against ``paper_S_band_hz[0]`` and
    ``paper_T_band_hz[0]`` within ``edge_factor``, the PES improvement against
    ``paper_pes_pct`` within ``pes_rtol`` (relative); a missing band counts as the span of
    ``band_grid_hz`` in octaves.  The other arguments are those of
    :func:`conventional_tradeoff`.

    Returns
    -------
    PaperMatch

    Raises
    ------
    InvalidParameterError
        Bad arguments, a stability limit below ``f_min_hz``, an unstable ``proposed_loop``.
    """
    f_min = check_positive("f_min_hz", f_min_hz)
    if int(n_bandwidths) < 2:
        raise InvalidParameterError(f"n_bandwidths must be >= 2, got {n_bandwidths}")
    tables = []
    for fam in families:
        for order in orders:
            lim = conventional_do_stability_limit(
                P_n,
                P_id,
                C,
                order=int(order),
                family=fam,
                structure=structure,
                f_lo_hz=stability_search_hz[0],
                f_hi_hz=stability_search_hz[1],
            )
            if not lim.stable_hz > f_min:
                raise InvalidParameterError(
                    f"{fam} order {order}: the stability limit {lim.stable_hz:.6g} Hz is below "
                    f"f_min_hz = {f_min}"
                )
            bws = np.geomspace(f_min, lim.stable_hz, int(n_bandwidths))
            tables.append(
                conventional_tradeoff(
                    P_n,
                    P_id,
                    C,
                    bws,
                    families=(fam,),
                    orders=(int(order),),
                    structure=structure,
                    proposed_loop=proposed_loop,
                    band_grid_hz=band_grid_hz,
                    paper_S_band_hz=paper_S_band_hz,
                    paper_T_band_hz=paper_T_band_hz,
                    fs_hz=fs_hz,
                    disturbance=disturbance,
                    accumulation=accumulation,
                )
            )
    return match_table(
        pd.concat(tables, ignore_index=True),
        S_low_hz=paper_S_band_hz[0],
        T_low_hz=paper_T_band_hz[0],
        pes_pct=paper_pes_pct,
        edge_factor=edge_factor,
        pes_rtol=pes_rtol,
        missing_edge_log2=math.log2(band_grid_hz[1] / band_grid_hz[0]),
    )

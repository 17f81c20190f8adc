"""The analyses of Section 4 of Kim & Suh (2020) on the HDD study: Figures 5, 7-11 and the headline numbers.

Frequencies in [Hz] at this level (:func:`~.measures.response_hz` converts for :mod:`dostudy.lti`);
the measures themselves (margins, bands, variances) are in :mod:`.measures`, below the pipeline.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from scipy import integrate, signal

from ... import simulation
from ...do.metric import nyquist_metrics
from ...errors import InvalidParameterError
from ..sweep import sweep
from .config import CONFIG
from .interpretation import INTERPRETATION_OPTIONS
from .measures import (
    analytic_variance,
    band_covering,
    frequency_grid,
    improvement_bands,
    response_hz,
)
from .pipeline import Study, build_study

__all__ = [
    "frequency_responses",
    "loop_metrics",
    "welch_psd",
    "accumulated_pes",
    "PESResult",
    "pes_comparison",
    "fig9_time_responses",
    "headline_figures",
    "interpretation_sweep",
]


def frequency_responses(study: Study, f_hz: np.ndarray | None = None) -> pd.DataFrame:
    """Magnitudes [dB] of Figures 5, 7, 8 and 10 on a grid.

    Columns: ``f_hz``; ``S_<design>_db`` = ``|u_Pin/d|`` (Figure 8), ``T_<design>_db`` =
    ``|y/d|`` (Figure 10) for designs ``none``, ``conventional``, ``proposed``;
    ``L_outer_db`` = ``|P_id C|`` (Figure 5); ``L_total_<design>_db`` and ``L_do_<design>_db``
    (Figure 7).
    """
    f = frequency_grid() if f_hz is None else np.asarray(f_hz, dtype=float)
    out = {"f_hz": f}

    def db(sys):
        return 20 * np.log10(np.abs(response_hz(sys, f)))

    for name, cl in study.loops.items():
        out[f"S_{name}_db"] = db(cl.transfer("u_Pin"))
        out[f"T_{name}_db"] = db(cl.transfer("y"))
        out[f"L_total_{name}_db"] = db(cl.L_total)
        if cl.L_do is not None:
            out[f"L_do_{name}_db"] = db(cl.L_do)
    out["L_outer_db"] = db(study.loops["none"].L_outer)
    return pd.DataFrame(out)


def loop_metrics(study: Study) -> pd.DataFrame:
    """Margins and ``r1``, ``r2``, ``M`` (eq. 22, ``alpha`` of the config) of every open loop.

    One margin engine (:func:`dostudy.do.metric.nyquist_metrics` on
    :func:`dostudy.lti.margins.loop_margins`) gives every column.  Rows: ``outer``
    (``P_id C``), ``total_<design>`` and ``do_<design>``.  Columns:
    ``loop, stable, crossover_hz, gm_db, pm_deg, r1, r2, M``.
    """
    rows = []

    def add(name, L, stable=None):
        nm = nyquist_metrics(L, alpha=CONFIG.alpha)
        rows.append(
            dict(
                loop=name,
                stable=bool(nm.closed_loop_stable if stable is None else stable),
                crossover_hz=nm.margins.crossover_w / (2 * math.pi),
                gm_db=nm.gm_db,
                pm_deg=nm.pm,
                r1=nm.r1,
                r2=nm.r2,
                M=nm.M,
            )
        )

    add("outer", study.loops["none"].L_outer, study.loops["none"].stable)
    for name in ("conventional", "proposed"):
        cl = study.loops[name]
        add(f"total_{name}", cl.L_total, cl.stable)
        add(f"do_{name}", cl.L_do)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# random disturbances: PSD and accumulated PES (Figure 11)
# --------------------------------------------------------------------------------------
def welch_psd(x: np.ndarray, fs_hz: float, *, nperseg: int = 2**14) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD by Welch's method (Hann window, 50 % overlap).

    Returns ``(f [Hz], PSD [unit^2/Hz])``; white noise of variance ``s^2`` gives
    ``2 s^2 / fs_hz``.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 16:
        raise InvalidParameterError("x must be a 1-D signal of at least 16 samples")
    nper = int(min(nperseg, x.size))
    return signal.welch(
        x, fs=fs_hz, window="hann", nperseg=nper, noverlap=nper // 2, detrend=False, scaling="density"
    )


def accumulated_pes(f_hz: np.ndarray, psd: np.ndarray, *, accumulation: str = "variance") -> np.ndarray:
    """Accumulated PES: ``int_0^f S(f') df'`` (``"variance"``) or its square root (``"rms"``)."""
    if accumulation not in INTERPRETATION_OPTIONS["accumulation"]:
        raise InvalidParameterError(
            f"unknown accumulation {accumulation!r}; use one of {INTERPRETATION_OPTIONS['accumulation']}"
        )
    cum = integrate.cumulative_trapezoid(psd, f_hz, initial=0.0)
    return cum if accumulation == "variance" else np.sqrt(cum)


@dataclass(frozen=True)
class PESResult:
    """PES spectra and accumulated PES of the three designs under a random disturbance.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Welch frequencies [Hz].
    psd : dict
        Design -> PES (= ``y``) PSD [rad^2/Hz] (Welch).
    accumulated : dict
        Design -> accumulated PES (variance [rad^2] or RMS [rad]).
    improvement_pct : float
        ``100 (1 - A_proposed / A_reference)`` at the Nyquist frequency (simulation).
    improvement_analytic_pct : float
        The same from ``int |H(e^{j w T})|^2 S_d`` (exact discrete response, no estimation
        noise): a cross-check.
    reference : str
    kind, accumulation : str
    fs_hz, duration_s : float
    seed : int
    """

    f_hz: np.ndarray
    psd: dict
    accumulated: dict
    improvement_pct: float
    improvement_analytic_pct: float
    reference: str
    kind: str
    accumulation: str
    fs_hz: float
    duration_s: float
    seed: int


def pes_comparison(
    study: Study,
    *,
    fs_hz: float = CONFIG.fs_hz,
    duration_s: float = CONFIG.pes_duration_s,
    seed: int = CONFIG.seed,
    nperseg: int = CONFIG.welch_nperseg,
) -> PESResult:
    """Simulate the PES ``y`` of each design for the same seeded random disturbance (Figure 11).

    The disturbance spectrum, the accumulation and the reference design are those of
    ``study.interpretation``.
    """
    it = study.interpretation
    # every option that changes a design or the disturbance (not the accumulation/reference)
    design_key = tuple(
        (k, v) for k, v in asdict(it).items() if k not in ("accumulation", "reference")
    )
    f, psd, analytic = _pes_spectra(
        design_key, float(fs_hz), float(duration_s), int(seed), int(nperseg)
    )
    acc = {k: accumulated_pes(f, p, accumulation=it.accumulation) for k, p in psd.items()}
    ref = "none" if it.reference == "no_do" else "conventional"
    imp = 100.0 * (1.0 - acc["proposed"][-1] / acc[ref][-1])
    if it.accumulation == "variance":
        imp_a = 100.0 * (1.0 - analytic["proposed"] / analytic[ref])
    else:
        imp_a = 100.0 * (1.0 - math.sqrt(analytic["proposed"] / analytic[ref]))
    return PESResult(
        f,
        psd,
        acc,
        float(imp),
        float(imp_a),
        it.reference,
        it.disturbance,
        it.accumulation,
        float(fs_hz),
        float(duration_s),
        int(seed),
    )


@functools.lru_cache(maxsize=32)
def _pes_spectra(design_key, fs_hz, duration_s, seed, nperseg):
    """Welch PSDs and exact variances of ``y`` for the three designs (cached per design set)."""
    opts = dict(design_key)
    study = build_study(**opts)
    disturbance = opts["disturbance"]
    n = simulation.time_vector(duration_s, fs_hz).size
    d = simulation.random_disturbance(n, fs_hz, kind=disturbance, seed=seed)
    psd, analytic = {}, {}
    f = None
    for name, cl in study.loops.items():
        y = simulation.simulate(cl.sys, d, fs_hz, outputs=["y"])["y"]
        f, psd[name] = welch_psd(y, fs_hz, nperseg=nperseg)
        analytic[name] = analytic_variance(cl.transfer("y"), fs_hz, disturbance)
    return f, psd, analytic


def fig9_time_responses(
    study: Study,
    *,
    fs_hz: float = CONFIG.fs_hz,
    duration_s: float = CONFIG.fig9_duration_s,
    hold: str = CONFIG.fig9_hold,
) -> pd.DataFrame:
    """Responses to ``d(t) = sin(2 pi 50 t) + 0.5 sin(2 pi 500 t) + 0.3 sin(2 pi 1000 t)`` (Figure 9).

    Parameters
    ----------
    study : Study
    fs_hz : float
        Sampling rate [Hz].
    duration_s : float
        Length [s].
    hold : {"foh", "zoh"}
        Input hold between samples (see :class:`~.config.StudyConfig`, ``fig9_hold``).

    Returns
    -------
    pandas.DataFrame
        Columns ``t_s`` [s], ``d``, ``u_Pin_<design>`` (plant input, the "time response of the
        sensitivity function") and ``y_<design>`` [rad] for every design.
    """
    t = simulation.time_vector(duration_s, fs_hz)
    d = simulation.fig9_disturbance(t)
    out = {"t_s": t, "d": d}
    for name, cl in study.loops.items():
        r = simulation.simulate(cl.sys, d, fs_hz, outputs=["u_Pin", "y"], hold=hold)
        out[f"u_Pin_{name}"] = r["u_Pin"]
        out[f"y_{name}"] = r["y"]
    return pd.DataFrame(out)


# --------------------------------------------------------------------------------------
# headline numbers
# --------------------------------------------------------------------------------------
def headline_figures(*, pes_duration_s: float = CONFIG.pes_duration_s, **interpretation) -> dict:
    """The quantitative results of Section 4 under one interpretation.

    Returns
    -------
    dict
        ``interpretation`` (label), ``stable`` (all three loops internally stable),
        ``crossover_hz``, ``gm_db``, ``pm_deg`` (outer loop), ``gamma``, ``q_order``,
        ``do_order``, ``baseline_bandwidth_hz``, ``stability_limit_hz``,
        ``S_bands_hz`` / ``T_bands_hz`` (every band where the proposed DO improves ``u_Pin/d`` /
        ``y/d`` against the reference [Hz]), ``S_band_hz`` / ``T_band_hz`` (the band
        overlapping the paper's 500 Hz-3 kHz / 430 Hz-3 kHz most, or None),
        ``T_worse_below_hz`` (True if ``y/d`` is worse somewhere below the low edge of
        ``T_band_hz``), ``T_max_degradation_db`` (largest degradation below that edge [dB]),
        ``T_worse_up_to_hz`` (the highest grid frequency below that edge where ``y/d`` is worse,
        0 if nowhere [Hz]),
        ``pes_improvement_pct`` (simulation), ``pes_improvement_analytic_pct``,
        ``compensator_tau_hz``, ``compensator_zeta``, ``M``.
    """
    study = build_study(**interpretation)
    it = study.interpretation
    ref = "none" if it.reference == "no_do" else "conventional"
    f = frequency_grid(*CONFIG.band_grid_hz)
    S = {k: cl.transfer("u_Pin") for k, cl in study.loops.items()}
    T = {k: cl.transfer("y") for k, cl in study.loops.items()}
    S_bands = improvement_bands(S[ref], S["proposed"], f)
    T_bands = improvement_bands(T[ref], T["proposed"], f)
    S_band = band_covering(S_bands, *CONFIG.paper_S_band_hz)
    T_band = band_covering(T_bands, *CONFIG.paper_T_band_hz)
    worse_db, worse_up_to = -math.inf, 0.0
    if T_band is not None:
        fl = f[f < T_band[0]]
        if fl.size:
            r = 20 * np.log10(np.abs(response_hz(T["proposed"], fl)) / np.abs(response_hz(T[ref], fl)))
            worse_db = float(np.max(r))
            worse_up_to = float(fl[r > 0].max()) if np.any(r > 0) else 0.0
    pes = pes_comparison(study, duration_s=pes_duration_s)
    spec = study.compensator.spec
    tau, zeta = spec.complex_poles[0] if spec.complex_poles else (math.nan, math.nan)
    return {
        "interpretation": it.label(),
        **asdict(it),
        "stable": all(cl.stable for cl in study.loops.values()),
        "crossover_hz": study.outer.crossover_hz,
        "gm_db": study.outer.gm_db,
        "pm_deg": study.outer.pm_deg,
        "gamma": float(getattr(study.q_design, "gamma", math.nan)),
        "q_order": study.proposed.q_order,
        "do_order": study.proposed.order,
        "baseline_bandwidth_hz": study.baseline_bandwidth_hz,
        "stability_limit_hz": study.stability_limit.limit_hz,
        "S_bands_hz": S_bands,
        "T_bands_hz": T_bands,
        "S_band_hz": S_band,
        "T_band_hz": T_band,
        "T_worse_below_hz": bool(worse_db > 0),
        "T_max_degradation_db": worse_db,
        "T_worse_up_to_hz": worse_up_to,
        "pes_improvement_pct": pes.improvement_pct,
        "pes_improvement_analytic_pct": pes.improvement_analytic_pct,
        "compensator_tau_hz": tau / (2 * math.pi),
        "compensator_zeta": zeta,
        "M": study.compensator.M,
    }


def _interpretation_row(*, pes_duration_s: float, **interpretation) -> dict:
    """One row of :func:`interpretation_sweep`: the headline numbers of one option combination."""
    h = headline_figures(pes_duration_s=pes_duration_s, **interpretation)
    row = {k: h[k] for k in INTERPRETATION_OPTIONS}
    for nm in ("S", "T"):
        b = h[f"{nm}_band_hz"]
        row[f"{nm}_band_lo_hz"] = b[0] if b else 0.0
        row[f"{nm}_band_hi_hz"] = b[1] if b else 0.0
        row[f"{nm}_n_bands"] = len(h[f"{nm}_bands_hz"])
    for k in (
        "stable",
        "T_worse_below_hz",
        "T_max_degradation_db",
        "pes_improvement_pct",
        "pes_improvement_analytic_pct",
        "baseline_bandwidth_hz",
        "compensator_tau_hz",
        "compensator_zeta",
    ):
        row[k] = h[k]
    return row


def interpretation_sweep(
    options: dict | None = None,
    *,
    pes_duration_s: float = 1.0,
    executor: str = "serial",
    max_workers: int | None = None,
    scheduler_address: str | None = None,
) -> pd.DataFrame:
    """Headline numbers for every combination of interpretation options.

    Parameters
    ----------
    options : dict, optional
        Option name -> tuple of values to sweep (default every value of
        :data:`INTERPRETATION_OPTIONS`).  Options not given keep their default.
    pes_duration_s : float
        Length of each random-disturbance simulation [s].
    executor : {"serial", "process", "dask"}
        Where the combinations run (:func:`dostudy.studies.sweep.sweep`).  Default
        ``"serial"``: in this process, where the study's caches are shared between
        combinations (cheapest for small sweeps); ``"process"`` or ``"dask"`` pay a fresh
        interpreter and cold caches per worker and pay off for the full sweep.  The frame does
        not depend on the executor.
    max_workers : int, optional
        Worker processes (``"process"`` and a local dask cluster).
    scheduler_address : str, optional
        A running dask scheduler (``executor="dask"``).

    Returns
    -------
    pandas.DataFrame
        One row per combination, in :func:`itertools.product` order of ``options``; band
        columns as ``S_band_lo_hz``, ``S_band_hi_hz``, ``T_band_lo_hz``, ``T_band_hi_hz``
        (NaN-free: 0 when no band).
    """
    opts = dict(INTERPRETATION_OPTIONS if options is None else options)
    for k in opts:
        if k not in INTERPRETATION_OPTIONS:
            raise InvalidParameterError(f"unknown option {k!r}; known: {sorted(INTERPRETATION_OPTIONS)}")
    keys = list(opts)
    cases = [
        {"pes_duration_s": pes_duration_s, **dict(zip(keys, combo, strict=True))}
        for combo in itertools.product(*(opts[k] for k in keys))
    ]
    return sweep(
        _interpretation_row,
        cases,
        executor=executor,
        max_workers=max_workers,
        scheduler_address=scheduler_address,
        as_frame=True,
    )

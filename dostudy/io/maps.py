"""Robustness maps: one metric of each design over the perturbed resonance of ``P_r``.

Draws the tidy frame of :func:`dostudy.studies.hdd.robustness.robustness_map` (columns
``design``, ``resonance_hz`` [Hz], ``damping_ratio`` [-], ``resonance_scale``,
``damping_scale``, ``stable`` and the metric columns); it computes nothing.  Like
:mod:`.plotting`, figures are :class:`matplotlib.figure.Figure` objects built without
``pyplot``.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..errors import InvalidParameterError, OptionalDependencyError
from .style import DESIGN_COLOURS, VARIANT_SHADES, design_of, shade

try:
    from matplotlib import colors as mcolors
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle
    from matplotlib.ticker import FormatStrFormatter
except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
    Figure = None
    _MPL_IMPORT_ERROR: ImportError | None = exc
else:
    _MPL_IMPORT_ERROR = None

__all__ = [
    "DESIGN_COLOURS",
    "MAP_METRICS",
    "design_colour",
    "robustness_map_figure",
    "tradeoff_figure",
    "compensator_stability_figure",
    "FRONT_AXES",
    "front_figure",
]


#: Metric column -> (colour-bar label (mathtext), colour map; ``viridis``: bright = better).
MAP_METRICS = {
    "r1": (r"$r_1 = \min_\omega\,|1 + L_{\mathrm{total}}|$ [-]", "viridis"),
    "gm_db": (r"gain margin of $L_{\mathrm{total}}$ [dB]", "viridis"),
    "pm_deg": (r"phase margin of $L_{\mathrm{total}}$ [deg]", "viridis"),
    "pes_variance": (r"PES variance $\sigma_y^2$ [rad$^2$]", "viridis_r"),
    "pes_improvement_pct": (
        r"PES improvement $1 - \sigma_y^2/\sigma_{y,\mathrm{ref}}^2$ [%]",
        "RdBu",
    ),
}

_REQUIRED = ("design", "resonance_hz", "damping_ratio", "resonance_scale", "damping_scale", "stable")
_UNSTABLE_HATCH = "xxx"
_NONFINITE_HATCH = "..."


def _require_mpl() -> None:
    if _MPL_IMPORT_ERROR is not None:
        raise OptionalDependencyError(
            f"dostudy.io.maps needs matplotlib (pip install 'matplotlib==3.11.2'): {_MPL_IMPORT_ERROR}"
        )


def design_colour(name: str) -> str:
    """The colour of a design (:data:`dostudy.io.style.DESIGN_COLOURS`, read by :func:`~.style.design_of`)."""
    d = design_of(name)
    return DESIGN_COLOURS[d] if d is not None else "black"


def _edges(x: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around sorted centres (geometric midpoints on a log axis)."""
    if x.size == 1:
        return x * np.array([0.95, 1.05])
    t = np.log(x) if log else x
    mid = 0.5 * (t[1:] + t[:-1])
    e = np.concatenate([[t[0] - (mid[0] - t[0])], mid, [t[-1] + (t[-1] - mid[-1])]])
    return np.exp(e) if log else e


def robustness_map_figure(
    frame: pd.DataFrame,
    metric: str = "r1",
    designs: Sequence[str] | None = None,
    *,
    layout: str = "row",
    title: str | None = None,
    panel_size: tuple[float, float] = (3.2, 2.8),
) -> Figure:
    """One heat map of ``metric`` per design over resonance frequency and damping ratio.

    All panels share one colour scale (over the stable, finite cells of every drawn
    design).  Cells whose loop is not internally stable are hatched ``xxx`` on grey, cells
    with a non-finite value on a stable loop (e.g. ``gm_db = inf``: no phase crossover)
    hatched ``...``; the legend says so.  The nominal plant (both scale factors 1) is marked
    with a white star.

    Parameters
    ----------
    frame : pandas.DataFrame
        :attr:`dostudy.studies.hdd.robustness.RobustnessMap.frame`.
    metric : str
        A column of :data:`MAP_METRICS`: ``"r1"`` [-], ``"gm_db"`` [dB], ``"pm_deg"`` [deg],
        ``"pes_variance"`` [rad^2], ``"pes_improvement_pct"`` [%].
    designs : sequence of str, optional
        Designs to draw, in order (default: every design of the frame, in frame order).
    layout : {"row", "column", "grid"}
        Panels side by side, stacked, or in rows of at most three.
    title : str, optional
    panel_size : (float, float)
        Width and height of one panel [inch].

    Returns
    -------
    matplotlib.figure.Figure
        Axes: one per panel, then the colour bar.

    Raises
    ------
    InvalidParameterError
        Missing columns, unknown metric, layout or design, or a grid with duplicate points.

    Examples
    --------
    >>> from dostudy.studies.hdd import build_study
    >>> from dostudy.studies.hdd.robustness import robustness_map
    >>> rm = robustness_map(build_study(), n_resonance=3, n_damping=3)  # doctest: +SKIP
    >>> fig = robustness_map_figure(rm.frame, "pm_deg")  # doctest: +SKIP
    >>> len(fig.axes)  # doctest: +SKIP
    4
    """
    _require_mpl()
    if not isinstance(frame, pd.DataFrame) or frame.empty:
        raise InvalidParameterError("frame must be a non-empty DataFrame (RobustnessMap.frame)")
    missing = [c for c in _REQUIRED if c not in frame.columns]
    if missing:
        raise InvalidParameterError(f"frame lacks column(s) {missing}; give RobustnessMap.frame")
    if metric not in MAP_METRICS:
        raise InvalidParameterError(f"unknown metric {metric!r}; choose one of {sorted(MAP_METRICS)}")
    if metric not in frame.columns:
        raise InvalidParameterError(
            f"frame has no column {metric!r} (pes_improvement_pct needs a reference design)"
        )
    if layout not in ("row", "column", "grid"):
        raise InvalidParameterError(f"layout must be 'row', 'column' or 'grid', got {layout!r}")
    present = list(dict.fromkeys(frame["design"]))
    names = present if designs is None else list(designs)
    unknown = [d for d in names if d not in present]
    if unknown or not names:
        raise InvalidParameterError(f"designs {unknown or names!r} not in the frame; it holds {present}")
    label, cmap_name = MAP_METRICS[metric]

    f_c = np.sort(frame["resonance_hz"].unique())
    z_c = np.sort(frame["damping_ratio"].unique())
    grids = {}
    for d in names:
        sub = frame[frame["design"] == d]
        if sub.duplicated(["resonance_hz", "damping_ratio"]).any():
            raise InvalidParameterError(f"design {d!r} has duplicate grid points: one row per point expected")
        V = np.full((z_c.size, f_c.size), np.nan)  # nan only marks cells without data (drawn blank)
        S = np.zeros_like(V, dtype=bool)
        i = np.searchsorted(z_c, sub["damping_ratio"].to_numpy())
        j = np.searchsorted(f_c, sub["resonance_hz"].to_numpy())
        V[i, j] = sub[metric].to_numpy(dtype=float)
        S[i, j] = sub["stable"].to_numpy(dtype=bool)
        has = np.zeros_like(S)
        has[i, j] = True
        grids[d] = (V, S, has)
    vals = np.concatenate([V[S & np.isfinite(V)] for V, S, _ in grids.values()])
    vmin, vmax = (float(vals.min()), float(vals.max())) if vals.size else (0.0, 1.0)
    if vmin == vmax:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    if metric == "pes_improvement_pct" and vmin < 0.0 < vmax:
        norm = mcolors.TwoSlopeNorm(vcenter=0.0, vmin=vmin, vmax=vmax)
    else:
        norm = mcolors.Normalize(vmin=vmin, vmax=vmax)

    n = len(names)
    w, h = panel_size
    if layout == "grid":  # at most three panels a row, so that five designs stay readable
        cols = min(3, n)
        rows = -(-n // cols)
    else:
        rows, cols = (1, n) if layout == "row" else (n, 1)
    fig = Figure(figsize=(w * cols + 1.2, h * rows + (0.5 if title else 0.2)), layout="constrained")
    all_axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel())
    for ax in all_axes[n:]:
        fig.delaxes(ax)
    axes = all_axes[:n]
    fe, ze = _edges(f_c, log=False), _edges(z_c, log=True)
    nom = frame.iloc[0]
    f_nom = float(nom["resonance_hz"] / nom["resonance_scale"])
    z_nom = float(nom["damping_ratio"] / nom["damping_scale"])
    mesh = None
    any_unstable = any_nonfinite = False
    for ax, d in zip(axes, names, strict=True):
        V, S, has = grids[d]
        show = np.ma.masked_where(~(S & np.isfinite(V)), V)
        mesh = ax.pcolormesh(fe, ze, show, cmap=cmap_name, norm=norm, shading="flat")
        for (i, j), stable in np.ndenumerate(S):
            if not has[i, j]:
                continue
            bad_value = stable and not np.isfinite(V[i, j])
            if stable and not bad_value:
                continue
            any_unstable |= not stable
            any_nonfinite |= bad_value
            ax.add_patch(
                Rectangle(
                    (fe[j], ze[i]),
                    fe[j + 1] - fe[j],
                    ze[i + 1] - ze[i],
                    facecolor="0.85" if not stable else "white",
                    edgecolor="0.3",
                    linewidth=0.0,
                    hatch=_UNSTABLE_HATCH if not stable else _NONFINITE_HATCH,
                )
            )
        ax.plot(
            [f_nom],
            [z_nom],
            marker="*",
            markersize=11,
            color="white",
            markeredgecolor="black",
            linestyle="none",
        )
        ax.set_yscale("log")
        ax.set_xlim(fe[0], fe[-1])
        ax.set_ylim(ze[0], ze[-1])
        ax.set_title(textwrap.fill(d, 28), color=design_colour(d), fontsize="medium")
        ax.set_xlabel("resonance frequency [Hz]")
        ax.set_ylabel("damping ratio [-]")
        ax.ticklabel_format(axis="x", style="plain", useOffset=False)
        ax.yaxis.set_major_formatter(FormatStrFormatter("%.3g"))
        ax.yaxis.set_minor_formatter(FormatStrFormatter("%.3g"))
    for k, ax in enumerate(axes):
        # label the outer panels; with an incomplete last row, the panels above the gap keep
        # their x labels
        last_in_column = k + cols >= n
        if not last_in_column:
            ax.set_xlabel("")
            ax.tick_params(labelbottom=False)
        else:  # shared x axes hide the labels of every row but the last: show them here
            ax.tick_params(labelbottom=True)
        if k % cols:
            ax.set_ylabel("")
            ax.tick_params(labelleft=False)
    cbar = fig.colorbar(mesh, ax=list(axes), label=label, shrink=0.95)
    cbar.ax.tick_params(labelsize="small")
    handles = [
        Line2D(
            [],
            [],
            marker="*",
            markersize=10,
            color="white",
            markeredgecolor="black",
            linestyle="none",
            label=rf"nominal ($f_n$ = {f_nom:.0f} Hz, $\zeta_n$ = {z_nom:.3g})",
        )
    ]
    if any_unstable:
        handles.append(Patch(facecolor="0.85", edgecolor="0.3", hatch=_UNSTABLE_HATCH, label="unstable"))
    if any_nonfinite:
        handles.append(
            Patch(
                facecolor="white",
                edgecolor="0.3",
                hatch=_NONFINITE_HATCH,
                label="stable, value not finite (e.g. no phase crossover)",
            )
        )
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=len(handles) if layout != "column" else 1,
        fontsize="small",
        frameon=False,
    )
    if title:
        fig.suptitle(title)
    return fig


def tradeoff_figure(table: pd.DataFrame, proposed: dict, *, title: str | None = None,
                    pes_range_pct: tuple[float, float] = (-50.0, 80.0)) -> Figure:
    """The conventional DO's robustness against its PES reduction, with the proposed DO as a point.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of :func:`dostudy.studies.hdd.baseline.conventional_tradeoff` (columns ``family``,
        ``order``, ``bandwidth_hz`` [Hz], ``stable``, ``r1``, ``gm_db`` [dB],
        ``pes_change_vs_none_pct`` [%]); unstable rows are left out of the curves.
    proposed : dict
        ``{"r1": ..., "gm_db": ..., "pes_change_vs_none_pct": ...}`` of the proposed DO's loop.
    title : str, optional
    pes_range_pct : (float, float)
        The x range drawn [%]: near its stability limit a conventional DO amplifies the PES
        without bound (reductions of -800 %), which would squeeze every useful curve into a
        corner; the lower limit is widened to include the proposed point if needed.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: ``r1`` and the gain margin [dB] against the PES reduction relative to no
        DO [%]; one curve per (family, order), swept over the Q bandwidth.
    """
    _require_mpl()
    need = ("family", "order", "bandwidth_hz", "stable", "r1", "gm_db", "pes_change_vs_none_pct")
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise InvalidParameterError(f"tradeoff_figure: table lacks columns {missing}")
    for k in ("r1", "gm_db", "pes_change_vs_none_pct"):
        if k not in proposed or not np.isfinite(proposed[k]):
            raise InvalidParameterError(f"tradeoff_figure: proposed[{k!r}] must be a finite number")
    fig = Figure(figsize=(7.6, 3.4), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    ok = table[table["stable"].astype(bool)]
    styles = {"butterworth": "-", "binomial": "--"}
    shades = ("#1f77b4", "#6baed6", "#08519c", "#9ecae1")
    groups = list(ok.groupby(["family", "order"], sort=True))
    for ax, key, label in ((axes[0], "r1", r"$r_1$ of the total loop [-]"),
                           (axes[1], "gm_db", "gain margin of the total loop [dB]")):
        for k, ((fam, order), g) in enumerate(groups):
            g = g.sort_values("bandwidth_hz")
            ax.plot(g["pes_change_vs_none_pct"], g[key], linestyle=styles.get(fam, "-"),
                    color=shades[k % len(shades)], label=f"conventional, {fam} {order}")
        ax.plot([proposed["pes_change_vs_none_pct"]], [proposed[key]], marker="*", markersize=13,
                linestyle="none", color=DESIGN_COLOURS["proposed"], label="proposed DO")
        ax.set_xlabel("PES variance reduction vs no DO [%]")
        ax.set_ylabel(label)
        lo = min(pes_range_pct[0], proposed["pes_change_vs_none_pct"] - 5.0)
        hi = max(pes_range_pct[1], proposed["pes_change_vs_none_pct"] + 5.0)
        ax.set_xlim(lo, hi)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(loc="lower left", fontsize="small", frameon=True)
    if title:
        fig.suptitle(title)
    return fig


def compensator_stability_figure(landscapes: dict, *, title: str | None = None) -> Figure:
    """Which compensators of the eq. (23) grid give a stable realized loop, one panel per search.

    Parameters
    ----------
    landscapes : dict
        ``{panel title: landscape}``, each the ``landscape`` frame of
        :class:`dostudy.do.metric.CompensatorOptimum` (columns ``stage``, ``tau_c1`` [rad/s],
        ``zeta_c1`` [-], ``stable``); only the ``"grid"`` stage is drawn.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        ``tau / 2 pi`` [Hz] (log) against ``zeta``: stable candidates as dots, unstable ones as
        crosses, with the count in each panel's title.
    """
    _require_mpl()
    if not landscapes:
        raise InvalidParameterError("compensator_stability_figure: give at least one landscape")
    fig = Figure(figsize=(3.3 * len(landscapes) + 0.6, 3.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(landscapes), sharey=True))
    for ax, (name, lan) in zip(axes, landscapes.items(), strict=True):
        missing = [c for c in ("stage", "tau_c1", "zeta_c1", "stable") if c not in lan.columns]
        if missing:
            raise InvalidParameterError(f"landscape {name!r} lacks columns {missing}")
        g = lan[lan["stage"] == "grid"]
        st = g["stable"].astype(bool).to_numpy()
        f = g["tau_c1"].to_numpy() / (2 * np.pi)
        z = g["zeta_c1"].to_numpy()
        ax.scatter(f[st], z[st], s=14, color="#2b8cbe", label="stable")
        ax.scatter(f[~st], z[~st], s=30, marker="x", color=DESIGN_COLOURS["proposed"], label="unstable")
        ax.set_xscale("log")
        ax.set_xlabel(r"compensator $\tau / 2\pi$ [Hz]")
        ax.set_title(f"{name}\n{int((~st).sum())} of {st.size} unstable", fontsize="medium")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel(r"compensator $\zeta$ [-]")
    axes[0].legend(loc="upper left", fontsize="small", frameon=True)
    if title:
        fig.suptitle(title)
    return fig


#: Panel columns of :func:`front_figure`: robustness axis -> (x label, PES column suffix).
FRONT_AXES = {
    "nominal": (r"nominal $r_1$ of the total loop [-]", "nominal"),
    "worst": (r"worst-case $r_1$ over the plant map [-]", "worst"),
}


def front_figure(designs: pd.DataFrame, *, targets: dict | None = None, title: str | None = None,
                 pes_range_pct: tuple[float, float] = (-20.0, 80.0)) -> Figure:
    """PES reduction against robustness for every design family: the Pareto fronts of the HDD study.

    Parameters
    ----------
    designs : pandas.DataFrame
        :attr:`dostudy.studies.hdd.fronts.Fronts.designs` (columns ``kind``, ``group``,
        ``parameter_hz``, ``stable``, ``nominal_r1``, ``worst_r1`` and
        ``{nominal,worst}_pes{,_noise}_pct`` [%]).
    targets : dict, optional
        ``{"nominal": r1, "worst": r1}``: operating points drawn as vertical dashed lines.
    title : str, optional
    pes_range_pct : (float, float)
        The y range drawn [%] (a re-tuned outer loop of low crossover loses hundreds of per cent).

    Returns
    -------
    matplotlib.figure.Figure
        2 x 2 panels: columns nominal / worst-case ``r1``, rows the PES reduction without and
        with sensor noise.  Curves: the re-tuned outer loop (grey), each conventional family and
        order (blues, swept over the bandwidth); the proposed DOs as markers; in the worst-case
        column only designs stable on every grid point.
    """
    _require_mpl()
    need = ("kind", "group", "parameter_hz", "stable", "nominal_r1", "worst_r1", "nominal_pes_pct",
            "worst_pes_pct", "nominal_pes_noise_pct", "worst_pes_noise_pct")
    missing = [c for c in need if c not in designs.columns]
    if missing:
        raise InvalidParameterError(f"front_figure: designs lacks columns {missing}")
    targets = dict(targets or {})
    bad = [k for k in targets if k not in FRONT_AXES]
    if bad:
        raise InvalidParameterError(
            f"front_figure: targets keys must be among {tuple(FRONT_AXES)}, got {bad}"
        )
    fig = Figure(figsize=(8.4, 6.4), layout="constrained")
    axes = fig.subplots(2, 2, sharey="row")
    conv_shades = ("#1f77b4", "#6baed6", "#08519c", "#9ecae1")
    prop_markers = ("*", "P", "o", "X")
    curves = [g for g in designs.group.unique() if designs[designs.group == g].kind.iloc[0] != "proposed"]
    proposed = [g for g in designs.group.unique() if g not in curves]
    for col, (axis, (xlabel, pre)) in enumerate(FRONT_AXES.items()):
        for row, suffix in enumerate(("pes_pct", "pes_noise_pct")):
            ax = axes[row, col]
            ycol, xcol = f"{pre}_{suffix}", f"{axis}_r1"
            ok = designs[designs.stable] if axis == "worst" else designs[designs.nominal_r1 > 0]
            k_conv = 0
            for g in curves:
                d = ok[ok.group == g].sort_values("parameter_hz")
                kind = d.kind.iloc[0] if len(d) else "outer_retuned"
                if kind == "outer_retuned":
                    colour, style = DESIGN_COLOURS["none"], "-"
                else:
                    colour = conv_shades[k_conv % len(conv_shades)]
                    style = "-" if "butterworth" in g else "--"
                    k_conv += 1
                ax.plot(d[xcol], d[ycol], linestyle=style, marker=".", markersize=3, color=colour, label=g)
            for k, g in enumerate(proposed):
                d = ok[ok.group == g]
                colour = DESIGN_COLOURS["proposed"] if k == 0 else shade(DESIGN_COLOURS["proposed"],
                                                                          VARIANT_SHADES[(k - 1) % 5])
                ax.plot(d[xcol], d[ycol], linestyle="none", marker=prop_markers[k % 4], markersize=9,
                        color=colour, markeredgecolor="black", markeredgewidth=0.5, label=g)
            if axis in targets:
                ax.axvline(targets[axis], color="black", linestyle=":", linewidth=1.0)
            ax.set_ylim(*pes_range_pct)
            ax.grid(True, alpha=0.3)
            if row == 1:
                ax.set_xlabel(xlabel)
            if col == 0:
                ax.set_ylabel("PES variance reduction [%]\n" + ("disturbance only" if row == 0 else
                                                                 "with sensor noise"))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize="small", frameon=False)
    if title:
        fig.suptitle(title)
    return fig

"""Figures of the study: Bode (in Hz), Nyquist with the r1/r2 circles, time responses, PSDs.

This is the only module of :mod:`dostudy` that imports :mod:`matplotlib`.  Every function
takes arrays or SISO systems, returns a :class:`matplotlib.figure.Figure`, and computes
nothing beyond evaluating frequency responses ``H(j 2π f)``: margins, radii, PSDs and
accumulated PES come from :mod:`dostudy.analysis`.

Figures are built with :class:`matplotlib.figure.Figure` directly (not ``pyplot``), so no
global figure state leaks between notebook cells; in a notebook, run ``%matplotlib inline``
once and end a cell with the returned figure to display it exactly once.

Colours follow :mod:`.style`, as in the recordings: a series whose label names a design is
grey (no DO), blue (conventional) or red (proposed), its variants lighter or darker shades of
that colour; every other series takes the next of :data:`~dostudy.io.style.OTHER_COLOURS`.
An explicit ``color`` in ``styles`` wins.  :func:`recording_figure` draws a recording (as read
back by :func:`dostudy.io.recording.read_recording`) the way its viewer lays it out: the
book's still image of each embedded viewer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InvalidParameterError, OptionalDependencyError
from . import style
from ._inputs import as_1d_finite, frequency_grid, frequency_response

try:
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
    Figure = Circle = None
    _MPL_IMPORT_ERROR: ImportError | None = exc
else:
    _MPL_IMPORT_ERROR = None

__all__ = [
    "bode_figure",
    "magnitude_figure",
    "nyquist_figure",
    "time_response_figure",
    "psd_figure",
    "recording_figure",
]

#: Default figure width [inch]; heights scale with the number of panels.
FIG_WIDTH = 7.5


def _require_mpl() -> None:
    if _MPL_IMPORT_ERROR is not None:
        raise OptionalDependencyError(
            f"dostudy.plotting needs matplotlib (pip install 'matplotlib==3.11.2'): {_MPL_IMPORT_ERROR}"
        )


def _nonempty_mapping(name: str, obj) -> Mapping:
    if not isinstance(obj, Mapping) or not obj:
        raise InvalidParameterError(f"{name} must be a non-empty mapping {{label: data}}")
    return obj


def _pair(name: str, pair, xname: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        x, y = pair
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a pair ({xname}, values)") from exc
    xx = as_1d_finite(f"{name} {xname}", x)
    yy = as_1d_finite(f"{name} values", y)
    if xx.shape != yy.shape:
        raise InvalidParameterError(f"{name}: {yy.size} values for {xx.size} {xname} samples")
    return xx, yy


def _finish_freq_axis(ax, f_lo: float, f_hi: float) -> None:
    ax.set_xscale("log")
    ax.set_xlim(f_lo, f_hi)
    ax.grid(True, which="both", alpha=0.3)


def bode_figure(
    systems: Mapping[str, object],
    freq_hz,
    *,
    phase: bool = True,
    bounds: Mapping[str, tuple] | None = None,
    title: str | None = None,
) -> Figure:
    """Bode diagram: magnitude [dB] and phase [deg] against frequency [Hz] (log axis).

    Parameters
    ----------
    systems : mapping
        ``{label: system}``; a system is a SISO continuous-time ``control.LTI``
        (evaluated at ``s = j 2π f``) or its complex response on ``freq_hz``.
    freq_hz : array_like
        Strictly increasing positive frequency grid [Hz].
    phase : bool, default True
        Add the unwrapped phase panel [deg].
    bounds : mapping, optional
        ``{label: (freq_hz, magnitude_db)}`` drawn dashed on the magnitude panel, e.g. the
        weight inverses ``|W1⁻¹|``, ``|W2⁻¹|`` of eq. (2) as design bounds.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require_mpl()
    f = frequency_grid(freq_hz)
    _nonempty_mapping("systems", systems)
    responses = {str(k): frequency_response(v, f, f"systems[{k!r}]") for k, v in systems.items()}
    fig = Figure(figsize=(FIG_WIDTH, 5.5 if phase else 3.4), layout="constrained")
    axes = fig.subplots(2 if phase else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax_m = axes[0]
    colours = style.series_colours([*responses, *(str(k) for k in (bounds or {}))])
    for label, h in responses.items():
        mag = np.abs(h)
        if np.any(mag == 0.0):
            raise InvalidParameterError(f"systems[{label!r}] has an exact zero on the grid (-inf dB)")
        ax_m.plot(f, 20.0 * np.log10(mag), label=label, color=colours[label])
        if phase:
            axes[1].plot(f, np.degrees(np.unwrap(np.angle(h))), label=label, color=colours[label])
    if bounds:
        for label, pair in _nonempty_mapping("bounds", bounds).items():
            fb, mb = _pair(f"bounds[{label!r}]", pair, "freq_hz")
            frequency_grid(fb, f"bounds[{label!r}] freq_hz")
            ax_m.plot(fb, mb, linestyle="--", linewidth=1.2, label=str(label), color=colours[str(label)])
    ax_m.set_ylabel("magnitude [dB]")
    ax_m.legend(loc="best", fontsize="small")
    if phase:
        axes[1].set_ylabel("phase [deg]")
    for ax in axes:
        _finish_freq_axis(ax, f[0], f[-1])
    axes[-1].set_xlabel("frequency [Hz]")
    if title:
        fig.suptitle(title)
    return fig


def magnitude_figure(
    curves: Mapping[str, tuple],
    *,
    ylabel: str = "magnitude [dB]",
    title: str | None = None,
    styles: Mapping[str, Mapping] | None = None,
    xlabel: str = "frequency [Hz]",
) -> Figure:
    """Precomputed magnitude curves against frequency [Hz] (log axis).

    Parameters
    ----------
    curves : mapping
        ``{label: (freq_hz, values)}``, values already in the unit of ``ylabel``.
    ylabel : str, default "magnitude [dB]"
        Y-axis label with its unit.
    title : str, optional
        Figure title.
    styles : mapping, optional
        ``{label: matplotlib line kwargs}``, e.g. ``{"|W1⁻¹|": {"linestyle": "--"}}``.
    xlabel : str, default "frequency [Hz]"
        X-axis label: the log axis may carry another frequency-like quantity (a compensator
        corner ``tau/2 pi`` [Hz]).

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require_mpl()
    _nonempty_mapping("curves", curves)
    styles = styles or {}
    fig = Figure(figsize=(FIG_WIDTH, 3.6), layout="constrained")
    ax = fig.subplots()
    lo, hi = np.inf, -np.inf
    colours = style.series_colours(str(k) for k in curves)
    for label, pair in curves.items():
        fx, y = _pair(f"curves[{label!r}]", pair, "freq_hz")
        frequency_grid(fx, f"curves[{label!r}] freq_hz")
        ax.plot(fx, y, label=str(label), **{"color": colours[str(label)], **dict(styles.get(label, {}))})
        lo, hi = min(lo, fx[0]), max(hi, fx[-1])
    _finish_freq_axis(ax, lo, hi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def nyquist_figure(
    loops: Mapping[str, object],
    freq_hz,
    *,
    r1: float | None = None,
    r2: float | None = None,
    markers: Mapping[str, complex] | None = None,
    mirror: bool = False,
    limits: tuple[float, float, float, float] | None = None,
    title: str | None = None,
) -> Figure:
    """Nyquist plot of open loops ``L(j 2π f)`` with the circles of Figure 3 / eq. (22).

    Parameters
    ----------
    loops : mapping
        ``{label: L}``: SISO ``control.LTI`` or complex responses on ``freq_hz``.
    freq_hz : array_like
        Strictly increasing positive frequency grid [Hz] (positive frequencies only).
    r1 : float, optional
        Radius of the stability-margin circle centred at (−1, 0) (Section 3.3), drawn
        when given.  Must be positive and finite.
    r2 : float, optional
        Radius of the high-frequency circle centred at (0, 0), drawn when given.
    markers : mapping, optional
        ``{label: point}`` complex points to mark, e.g. ``{"ω_c": L(jω_c)}``.
    mirror : bool, default False
        Also draw the negative-frequency branch (complex conjugate), dotted.
    limits : (xmin, xmax, ymin, ymax), optional
        Axis limits; by default the data and circles decide.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require_mpl()
    f = frequency_grid(freq_hz)
    _nonempty_mapping("loops", loops)
    fig = Figure(figsize=(5.8, 5.6), layout="constrained")
    ax = fig.subplots()
    colours = style.series_colours([*(str(k) for k in loops), *(str(k) for k in (markers or {}))])
    for label, sys in loops.items():
        h = frequency_response(sys, f, f"loops[{label!r}]")
        (line,) = ax.plot(h.real, h.imag, label=str(label), color=colours[str(label)])
        if mirror:
            ax.plot(h.real, -h.imag, linestyle=":", color=line.get_color())
    # reference geometry in black: red, blue and grey mean designs (see dostudy.io.style)
    ax.plot([-1.0], [0.0], marker="+", color="black", markersize=12, linestyle="none", label="(−1, 0)")
    for name, radius, centre, dash in (("r1", r1, (-1.0, 0.0), "-."), ("r2", r2, (0.0, 0.0), "--")):
        if radius is None:
            continue
        if not np.isfinite(radius) or radius <= 0.0:
            raise InvalidParameterError(f"{name} must be a positive finite radius, got {radius!r}")
        circle = Circle(centre, float(radius), fill=False, linestyle=dash, color="black", linewidth=0.9)
        circle.set_label(f"{name} = {radius:.3g}")
        ax.add_patch(circle)
    if markers:
        for label, point in _nonempty_mapping("markers", markers).items():
            z = complex(point)
            if not np.isfinite(z):
                raise InvalidParameterError(f"markers[{label!r}] is not finite")
            ax.plot([z.real], [z.imag], marker="o", linestyle="none", label=str(label),
                    color=colours[str(label)])
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.axvline(0.0, color="0.6", linewidth=0.8)
    # with fixed limits the box must adapt (adjusting the data limits would override them and
    # matplotlib warns "Ignoring fixed x limits"), otherwise the data limits adapt
    ax.set_aspect("equal", adjustable="box" if limits is not None else "datalim")
    if limits is not None:
        lim = np.asarray(limits, dtype=float)
        if lim.shape != (4,) or not np.all(np.isfinite(lim)) or lim[0] >= lim[1] or lim[2] >= lim[3]:
            raise InvalidParameterError(f"limits must be finite (xmin < xmax, ymin < ymax), got {limits!r}")
        ax.set_xlim(limits[0], limits[1])
        ax.set_ylim(limits[2], limits[3])
    ax.set_xlabel("Re L(jω)")
    ax.set_ylabel("Im L(jω)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def time_response_figure(
    panels: Mapping[str, Mapping[str, tuple]],
    *,
    time_unit: str = "s",
    title: str | None = None,
) -> Figure:
    """Time responses, one panel per quantity, sharing the time axis.

    Parameters
    ----------
    panels : mapping
        ``{y label with unit: {series label: (t_s, values)}}``, times in [s], e.g.
        ``{"PES [nm]": {"proposed DO": (t, e1), "conventional DO": (t, e2)}}``.
    time_unit : {"s", "ms"}, default "s"
        Unit of the time axis (the data are always given in [s]).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require_mpl()
    scale = {"s": 1.0, "ms": 1e3}.get(time_unit)
    if scale is None:
        raise InvalidParameterError(f"time_unit must be 's' or 'ms', got {time_unit!r}")
    _nonempty_mapping("panels", panels)
    fig = Figure(figsize=(FIG_WIDTH, 1.2 + 2.2 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    colours = style.series_colours(
        str(k) for series in panels.values() if isinstance(series, Mapping) for k in series
    )
    for ax, (ylabel, series) in zip(axes, panels.items(), strict=True):
        for label, pair in _nonempty_mapping(f"panels[{ylabel!r}]", series).items():
            t, y = _pair(f"panels[{ylabel!r}][{label!r}]", pair, "t_s")
            ax.plot(t * scale, y, label=str(label), color=colours[str(label)])
        ax.set_ylabel(str(ylabel))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel(f"time [{time_unit}]")
    if title:
        fig.suptitle(title)
    return fig


def psd_figure(
    freq_hz,
    psd: Mapping[str, Sequence[float]],
    *,
    accumulated: Mapping[str, Sequence[float]] | None = None,
    psd_label: str = "PSD [nm²/Hz]",
    accumulated_label: str = "accumulated PES [nm]",
    title: str | None = None,
) -> Figure:
    """Power spectral densities and accumulated PES (Figure 11 style).

    Parameters
    ----------
    freq_hz : array_like
        Strictly increasing positive frequency grid [Hz] shared by every curve.
    psd : mapping
        ``{label: PSD values}`` (linear, positive, in the unit of ``psd_label``), drawn
        on a logarithmic y axis.
    accumulated : mapping, optional
        ``{label: accumulated PES}`` on the same grid (e.g. the running RMS or 3σ from
        :mod:`dostudy.analysis`), drawn in a second panel.
    psd_label, accumulated_label : str
        Y-axis labels with units.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require_mpl()
    f = frequency_grid(freq_hz)
    _nonempty_mapping("psd", psd)
    n = 2 if accumulated else 1
    fig = Figure(figsize=(FIG_WIDTH, 1.4 + 2.6 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    colours = style.series_colours([*(str(k) for k in psd), *(str(k) for k in (accumulated or {}))])
    for label, vals in psd.items():
        v = as_1d_finite(f"psd[{label!r}]", vals)
        if v.shape != f.shape:
            raise InvalidParameterError(f"psd[{label!r}]: {v.size} values for {f.size} frequencies")
        if np.any(v <= 0.0):
            raise InvalidParameterError(
                f"psd[{label!r}] must be > 0 for a log axis (give linear units, not dB)"
            )
        axes[0].plot(f, v, label=str(label), color=colours[str(label)])
    axes[0].set_yscale("log")
    axes[0].set_ylabel(psd_label)
    if accumulated:
        for label, vals in accumulated.items():
            v = as_1d_finite(f"accumulated[{label!r}]", vals)
            if v.shape != f.shape:
                raise InvalidParameterError(
                    f"accumulated[{label!r}]: {v.size} values for {f.size} frequencies"
                )
            axes[1].plot(f, v, label=str(label), color=colours[str(label)])
        axes[1].set_ylabel(accumulated_label)
    for ax in axes:
        _finish_freq_axis(ax, f[0], f[-1])
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("frequency [Hz]")
    if title:
        fig.suptitle(title)
    return fig


def recording_figure(contents, *, width: float = FIG_WIDTH) -> Figure:
    """A recording drawn from its own data, laid out as its viewer shows it (the book's still image).

    Each view of the recording's :class:`~dostudy.io.style.RecordingLayout` becomes a panel
    with the view's title, members, names, colours and y range; views stacked in one column
    stay so, tabs become rows (a tab's views side by side), and each row's legend (if its views
    have one) stands right of the row, off the data.  Spectra are drawn
    against frequency [Hz] on a log axis (``10**(index/1000)``, the frequencies the timeline
    stands for), time series against time [s].  Nothing is computed: the lines are the
    recorded values.

    Parameters
    ----------
    contents : dostudy.io.recording.RecordingContents
        What :func:`~dostudy.io.recording.read_recording` returned.
    width : float, default FIG_WIDTH
        Figure width [inch].

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InvalidParameterError
        If the recording has no layout (series on several timelines) or its layout names a
        series it does not hold.
    """
    _require_mpl()
    layout = getattr(contents, "layout", None)
    if layout is None or not layout.views:
        raise InvalidParameterError("the recording has no layout (are its series on several timelines?)")
    if layout.tabs is None:
        rows = [[k] for k in range(len(layout.views))]
    else:
        rows = [list(ix) for _, ix in layout.tabs]
    ncols = max(len(r) for r in rows)
    fig = Figure(figsize=(width, 0.3 + 2.15 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), ncols, squeeze=False)
    for r, row in enumerate(rows):
        for c in range(ncols):
            ax = axes[r][c]
            if c >= len(row):
                ax.set_visible(False)
                continue
            view = layout.views[row[c]]
            time_axis = view.axis.startswith("time")
            for m in view.members:
                if m not in contents.series:
                    raise InvalidParameterError(f"the layout names {m!r}, which the recording does not hold")
                s = contents.series[m]
                x = s.index if time_axis else s.frequency_hz
                ax.plot(x, s.values, color=layout.colours.get(m), label=layout.names.get(m, m), linewidth=1.3)
            lo, hi = view.x_range
            if time_axis:
                ax.set_xlim(lo, hi)
                ax.set_xlabel("time [s]")
            else:
                ax.set_xscale("log")
                ax.set_xlim(10.0 ** (lo / 1000.0), 10.0 ** (hi / 1000.0))
                ax.set_xlabel("frequency [Hz]")
            ax.set_ylim(*view.y_range)
            ax.set_title(view.title, fontsize="medium")
            ax.grid(True, which="both", alpha=0.3)
        # one legend per row, right of it: a row's views show the same series (e.g. magnitude
        # and phase), and a still image has no room to spare inside small panels
        shown = [layout.views[k] for k in row if layout.views[k].legend]
        if shown:
            seen: dict[str, object] = {}
            for c in range(len(row)):
                for h, lab in zip(*axes[r][c].get_legend_handles_labels(), strict=True):
                    seen.setdefault(lab, h)
            axes[r][len(row) - 1].legend(
                list(seen.values()), list(seen), loc="upper left", bbox_to_anchor=(1.02, 1.0),
                borderaxespad=0.0, fontsize="small", frameon=False,
            )
    return fig

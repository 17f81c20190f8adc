"""Figures of the study: Bode (in Hz), Nyquist with the r1/r2 circles, time responses, PSDs.

This is the only module of :mod:`dostudy` that imports :mod:`matplotlib`.  Every function
takes arrays or SISO systems, returns a :class:`matplotlib.figure.Figure`, and computes
nothing beyond evaluating frequency responses ``H(j 2π f)``: margins, radii, PSDs and
accumulated PES come from :mod:`dostudy.analysis`.

Figures are built with :class:`matplotlib.figure.Figure` directly (not ``pyplot``), so no
global figure state leaks between notebook cells; in a notebook, run ``%matplotlib inline``
once and end a cell with the returned figure to display it exactly once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InvalidParameterError, OptionalDependencyError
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
    for label, h in responses.items():
        mag = np.abs(h)
        if np.any(mag == 0.0):
            raise InvalidParameterError(f"systems[{label!r}] has an exact zero on the grid (-inf dB)")
        ax_m.plot(f, 20.0 * np.log10(mag), label=label)
        if phase:
            axes[1].plot(f, np.degrees(np.unwrap(np.angle(h))), label=label)
    if bounds:
        for label, pair in _nonempty_mapping("bounds", bounds).items():
            fb, mb = _pair(f"bounds[{label!r}]", pair, "freq_hz")
            frequency_grid(fb, f"bounds[{label!r}] freq_hz")
            ax_m.plot(fb, mb, linestyle="--", linewidth=1.2, label=str(label))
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
    for label, pair in curves.items():
        fx, y = _pair(f"curves[{label!r}]", pair, "freq_hz")
        frequency_grid(fx, f"curves[{label!r}] freq_hz")
        ax.plot(fx, y, label=str(label), **dict(styles.get(label, {})))
        lo, hi = min(lo, fx[0]), max(hi, fx[-1])
    _finish_freq_axis(ax, lo, hi)
    ax.set_xlabel("frequency [Hz]")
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
    for label, sys in loops.items():
        h = frequency_response(sys, f, f"loops[{label!r}]")
        (line,) = ax.plot(h.real, h.imag, label=str(label))
        if mirror:
            ax.plot(h.real, -h.imag, linestyle=":", color=line.get_color())
    ax.plot([-1.0], [0.0], marker="+", color="red", markersize=12, linestyle="none", label="(−1, 0)")
    for name, radius, centre, style in (("r1", r1, (-1.0, 0.0), "-."), ("r2", r2, (0.0, 0.0), "--")):
        if radius is None:
            continue
        if not np.isfinite(radius) or radius <= 0.0:
            raise InvalidParameterError(f"{name} must be a positive finite radius, got {radius!r}")
        circle = Circle(centre, float(radius), fill=False, linestyle=style, color="0.35")
        circle.set_label(f"{name} = {radius:.3g}")
        ax.add_patch(circle)
    if markers:
        for label, point in _nonempty_mapping("markers", markers).items():
            z = complex(point)
            if not np.isfinite(z):
                raise InvalidParameterError(f"markers[{label!r}] is not finite")
            ax.plot([z.real], [z.imag], marker="o", linestyle="none", label=str(label))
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
    for ax, (ylabel, series) in zip(axes, panels.items(), strict=True):
        for label, pair in _nonempty_mapping(f"panels[{ylabel!r}]", series).items():
            t, y = _pair(f"panels[{ylabel!r}][{label!r}]", pair, "t_s")
            ax.plot(t * scale, y, label=str(label))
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
    for label, vals in psd.items():
        v = as_1d_finite(f"psd[{label!r}]", vals)
        if v.shape != f.shape:
            raise InvalidParameterError(f"psd[{label!r}]: {v.size} values for {f.size} frequencies")
        if np.any(v <= 0.0):
            raise InvalidParameterError(
                f"psd[{label!r}] must be > 0 for a log axis (give linear units, not dB)"
            )
        axes[0].plot(f, v, label=str(label))
    axes[0].set_yscale("log")
    axes[0].set_ylabel(psd_label)
    if accumulated:
        for label, vals in accumulated.items():
            v = as_1d_finite(f"accumulated[{label!r}]", vals)
            if v.shape != f.shape:
                raise InvalidParameterError(
                    f"accumulated[{label!r}]: {v.size} values for {f.size} frequencies"
                )
            axes[1].plot(f, v, label=str(label))
        axes[1].set_ylabel(accumulated_label)
    for ax in axes:
        _finish_freq_axis(ax, f[0], f[-1])
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("frequency [Hz]")
    if title:
        fig.suptitle(title)
    return fig

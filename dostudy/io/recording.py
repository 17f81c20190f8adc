"""Rerun recordings of the study: spectra, Bode diagrams and time series.

This is the only module of :mod:`dostudy` that imports :mod:`rerun`.  It writes
self-contained ``.rrd`` files (no viewer, no network), each with a readable default
blueprint, and reads them back for tests.

Conventions
-----------
* **Spectra** (Bode magnitude/phase, PSDs, accumulated PES) are logged as scalars on
  the integer sequence timeline :data:`LOG_FREQUENCY_TIMELINE`,
  ``round(1000 · log10(f / 1 Hz))``: Rerun has no logarithmic axis, so the time axis
  *is* the decade axis (1000 units per decade, 1 kHz = 3000).
* **Time series** are logged on the duration timeline :data:`TIME_TIMELINE` in [s].
* Only one timeline is shown at a time, so spectra and time series go to separate
  recordings.
* Entity paths say what they are, ``group/.../quantity_unit``, e.g.
  ``sensitivity/u_Pin_over_d/proposed_do/magnitude_db``.  By default one
  ``TimeSeriesView`` is made per (first segment, last segment) pair, so magnitudes
  and phases of one group land in separate views with a common unit.
* How it looks follows :mod:`.style`: each view is titled with what it shows, its unit and
  the x axis (``"torque transfer |y/d| [dB] vs log-frequency index"``); each series is named
  by what tells it apart in its view (``"proposed"``) and coloured by the design it
  identifies (no DO grey, conventional blue, proposed red); the legend sits in the corner
  the data leave free and the y range is the data's, with room for the legend.  Up to three
  views are stacked in one column, more go to tabs (one per group).  That layout
  (:class:`~dostudy.io.style.RecordingLayout`) is stored in the recording as the property
  ``dostudy_layout``, so the book's still image is drawn from the recording alone
  (:func:`read_recording`, :func:`dostudy.io.plotting.recording_figure`).
* Recordings are written with an explicit :class:`rerun.RecordingStream`, a fixed
  ``recording_id``, whole arrays through ``send_columns``, and ``disconnect()`` to
  write the footer; the file appears atomically (written to a temporary name first).

Where the book keeps them is :mod:`dostudy.io.book`; how its viewer is staged is book tooling
(``tools/viewer.py`` in the repository, not part of the package).

This module is longer than 600 lines because the writers and the reader share one entity-path,
layout and blueprint convention that must stay in one place (about 720 lines, half docstrings);
the colours, titles and legend rules themselves are in :mod:`.style`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InvalidParameterError, OptionalDependencyError, RecordingError
from . import style
from ._inputs import as_1d_finite, frequency_grid, frequency_response

try:  # rerun is an optional dependency (extra "recording")
    import rerun as rr
    import rerun.blueprint as rrb
    import rerun.chunk as rrc
except ImportError as exc:  # pragma: no cover - exercised only without rerun-sdk
    rr = rrb = rrc = None
    _RERUN_IMPORT_ERROR: ImportError | None = exc
else:
    _RERUN_IMPORT_ERROR = None

__all__ = [
    "LOG_FREQUENCY_TIMELINE",
    "TIME_TIMELINE",
    "log_frequency_index",
    "frequency_from_index",
    "entity_path",
    "default_views",
    "write_spectra",
    "write_bode",
    "write_time_series",
    "RecordedSeries",
    "RecordingContents",
    "read_recording",
    "PALETTE",
    "LAYOUT_PROPERTY",
]

#: Integer sequence timeline of spectra: ``round(1000 · log10(f / 1 Hz))``.
LOG_FREQUENCY_TIMELINE = "log10_f_Hz_x1000"
#: Duration timeline of time series [s].
TIME_TIMELINE = "time"
#: Units of the log-frequency timeline per decade.
_UNITS_PER_DECADE = 1000

_SEGMENT = re.compile(r"^[A-Za-z0-9_.\-]+$")

#: RGB colours of series that identify no design, in first-seen order (the design colours and
#: every rule are in :mod:`dostudy.io.style`).
PALETTE = tuple(style.to_rgb(c) for c in style.OTHER_COLOURS)
#: Recording property that holds the layout (:class:`~dostudy.io.style.RecordingLayout`, JSON).
LAYOUT_PROPERTY = "dostudy_layout"
#: The horizontal axis of each timeline, as view titles name it.
AXIS_NAMES = {"sequence": "log-frequency index", "duration": "time [s]"}


def _require_rerun() -> None:
    if _RERUN_IMPORT_ERROR is not None:
        raise OptionalDependencyError(
            f"dostudy.recording needs rerun-sdk (pip install 'rerun-sdk==0.41.0'): {_RERUN_IMPORT_ERROR}"
        )


# ---------------------------------------------------------------------------
# Small validated building blocks
# ---------------------------------------------------------------------------


def entity_path(*segments: str) -> str:
    """Join and validate entity-path segments.

    Parameters
    ----------
    *segments : str
        Path segments (or already slash-joined paths) made of letters, digits,
        ``_``, ``-`` and ``.``, e.g. ``("sensitivity", "u_Pin_over_d", "magnitude_db")``.

    Returns
    -------
    str
        The path without a leading slash, e.g. ``"sensitivity/u_Pin_over_d/magnitude_db"``.

    Raises
    ------
    InvalidParameterError
        If no segment is given or a segment is empty or holds other characters.
    """
    parts: list[str] = []
    for seg in segments:
        if not isinstance(seg, str):
            raise InvalidParameterError(f"entity path segments must be str, got {type(seg).__name__} {seg!r}")
        parts.extend(seg.strip("/").split("/"))
    if not parts or any(not p for p in parts):
        raise InvalidParameterError(
            f"entity path {'/'.join(segments)!r} has an empty segment: "
            "give names like 'group/system/quantity'"
        )
    bad = [p for p in parts if not _SEGMENT.match(p)]
    if bad:
        raise InvalidParameterError(
            f"entity path segment(s) {bad} may only contain letters, digits, '_', '-' and '.': "
            "rename them (e.g. 'u/P_in over d' -> 'u_Pin_over_d')"
        )
    return "/".join(parts)


def log_frequency_index(freq_hz) -> np.ndarray:
    """Map frequencies to the integer log-frequency timeline.

    Parameters
    ----------
    freq_hz : array_like
        Strictly increasing positive frequencies [Hz].

    Returns
    -------
    numpy.ndarray of int64
        ``round(1000 · log10(f))``; e.g. 10 Hz -> 1000, 1 kHz -> 3000.

    Raises
    ------
    InvalidParameterError
        If a frequency is not positive and finite, the grid is not strictly increasing,
        or two frequencies fall on the same index (more than 1000 points per decade).
    """
    f = frequency_grid(freq_hz)
    idx = np.round(_UNITS_PER_DECADE * np.log10(f)).astype(np.int64)
    if idx.size > 1 and np.any(np.diff(idx) <= 0):
        k = int(np.flatnonzero(np.diff(idx) <= 0)[0])
        raise InvalidParameterError(
            f"frequencies {f[k]:.6g} Hz and {f[k + 1]:.6g} Hz map to the same log-frequency index "
            f"{idx[k]}: use at most {_UNITS_PER_DECADE} points per decade "
            "(e.g. np.logspace with fewer points)"
        )
    return idx


def frequency_from_index(index) -> np.ndarray:
    """Inverse of :func:`log_frequency_index`: ``10**(index / 1000)`` [Hz]."""
    return 10.0 ** (np.asarray(index, dtype=float) / _UNITS_PER_DECADE)


def _check_ids(path, application_id: str, recording_id: str) -> Path:
    for name, val in (("application_id", application_id), ("recording_id", recording_id)):
        if not isinstance(val, str) or not val.strip():
            raise InvalidParameterError(f"{name} must be a non-empty string, got {val!r}")
    p = Path(path)
    if p.suffix != ".rrd":
        raise InvalidParameterError(f"recording path {str(p)!r} must end in '.rrd'")
    return p


def default_views(paths: Sequence[str]) -> dict[str, list[str]]:
    """Group entity paths into views: one per (first segment, last segment).

    Parameters
    ----------
    paths : sequence of str
        Entity paths such as ``sensitivity/u_Pin_over_d/proposed_do/magnitude_db``.

    Returns
    -------
    dict
        View title (``"sensitivity: magnitude_db"``) -> entity paths, in first-seen order.
    """
    views: dict[str, list[str]] = {}
    for p in paths:
        parts = p.split("/")
        title = f"{parts[0]}: {parts[-1]}" if len(parts) > 1 else parts[0]
        views.setdefault(title, []).append(p)
    return views


def _resolve_views(paths: list[str], views: Mapping[str, Sequence[str]] | None) -> dict[str, list[str]]:
    if views is None:
        return default_views(paths)
    if not isinstance(views, Mapping) or not views:
        raise InvalidParameterError("views must be a non-empty mapping {view title: [entity paths]}")
    known = set(paths)
    out: dict[str, list[str]] = {}
    for title, members in views.items():
        if isinstance(members, str):
            raise InvalidParameterError(f"view {title!r}: give a list of entity paths, not a single string")
        norm = [entity_path(m) for m in members]
        missing = [m for m in norm if m not in known]
        if missing:
            raise InvalidParameterError(f"view {title!r} lists entity paths that are not recorded: {missing}")
        if not norm:
            raise InvalidParameterError(f"view {title!r} is empty")
        out[str(title)] = norm
    return out


@dataclass
class _Column:
    path: str
    index: np.ndarray
    values: np.ndarray


def _title_names(title: str, name: str) -> bool:
    """True when ``title`` already says the legend ``name`` (every segment of it)."""
    return all(seg.replace("_over_", "/") in title for seg in name.split(" / "))


def _layout(
    columns: list[_Column],
    views: dict[str, list[str]],
    timeline: str,
    kind: str,
    *,
    titled: bool,
    names: Mapping[str, str] | None = None,
    colours: Mapping[str, str] | None = None,
) -> style.RecordingLayout:
    """The layout of a recording (see :mod:`.style`): titles, names, colours, ranges, legends.

    ``titled``: the view titles are the caller's (else made from the entity paths).  ``names`` and
    ``colours`` fix those of some entities (a recording read back keeps its own).
    """
    by_path = {c.path: c for c in columns}
    all_names: dict[str, str] = {}
    for members in views.values():
        vnames = style.legend_names(members)
        for m in members:
            all_names.setdefault(m, (names or {}).get(m) or vnames[m])
    # a series that is no design keeps one colour in the whole recording; the shades of a
    # design's variants are chosen within each view (the plain design name keeps the colour)
    others = style.series_colours(n for n in all_names.values() if style.design_of(n) is None)
    all_colours: dict[str, str] = {}
    titles = [key if titled else style.view_title(members) for key, members in views.items()]
    axis = AXIS_NAMES[kind]
    draft = [style.ViewLayout(t, axis, tuple(m), (0.0, 1.0), (0.0, 1.0), None)
             for t, m in zip(titles, views.values(), strict=True)]
    tabs = style.arrange(draft)
    stacked = [len(draft)] * len(draft)  # how many views share the viewer's height with each
    for _, ix in tabs or ():
        for k in ix:
            stacked[k] = len(ix)
    out = []
    for k, (title, members) in enumerate(zip(titles, views.values(), strict=True)):
        vcols = style.series_colours(all_names[m] for m in members)
        for m in members:
            n = all_names[m]
            all_colours.setdefault(m, (colours or {}).get(m) or others.get(n) or vcols[n])
        x_lo = min(float(by_path[m].index[0]) for m in members)
        x_hi = max(float(by_path[m].index[-1]) for m in members)
        curves = [(by_path[m].index.astype(float), by_path[m].values) for m in members]
        shown = not (len(members) == 1 and _title_names(title, all_names[members[0]]))
        unit = style.quantity_label(members[0].rsplit("/", 1)[-1])[1]
        box = style.legend_box([all_names[m] for m in members], stacked[k])
        corner, y_range = style.place_legend(
            curves, (x_lo, x_hi), len(members) if shown else 0, min_span=style.min_span(unit), box=box
        )
        legend = corner if shown else None
        out.append(style.ViewLayout(title, axis, tuple(members), (x_lo, x_hi), y_range, legend))
    return style.RecordingLayout(timeline, tuple(out), tabs, all_names, all_colours)


def _blueprint(layout: style.RecordingLayout, kind: str):
    blocks = []
    for v in layout.views:
        if kind == "sequence":
            start = rrb.TimeRangeBoundary.absolute(seq=int(v.x_range[0]))
            end = rrb.TimeRangeBoundary.absolute(seq=int(v.x_range[1]))
        else:
            start = rrb.TimeRangeBoundary.absolute(seconds=float(v.x_range[0]))
            end = rrb.TimeRangeBoundary.absolute(seconds=float(v.x_range[1]))
        legend = (
            rrb.PlotLegend(corner=getattr(rrb.Corner2D, v.legend), visible=True)
            if v.legend
            else rrb.PlotLegend(visible=False)
        )
        blocks.append(
            rrb.TimeSeriesView(
                origin="/",
                contents=[f"+ /{m}" for m in v.members],
                name=v.name,
                axis_x=rrb.TimeAxis(view_range=rrb.TimeRange(start=start, end=end)),
                axis_y=rrb.ScalarAxis(range=v.y_range, zoom_lock=False),
                plot_legend=legend,
            )
        )
    if layout.tabs is None:
        root = rrb.Vertical(*blocks)
    else:
        tabs = [
            rrb.Vertical(*[blocks[k] for k in ix], name=name) if len(ix) > 1 else blocks[ix[0]]
            for name, ix in layout.tabs
        ]
        root = rrb.Tabs(*tabs, active_tab=0)
    return rrb.Blueprint(
        root,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=layout.timeline, play_state="paused"),
    )


def _write(
    path: Path,
    application_id: str,
    recording_id: str,
    columns: list[_Column],
    timeline: str,
    kind: str,
    views: Mapping[str, Sequence[str]] | None,
) -> Path:
    paths = [c.path for c in columns]
    dup = {p for p in paths if paths.count(p) > 1}
    if dup:
        raise InvalidParameterError(f"entity paths recorded twice: {sorted(dup)}")
    resolved = _resolve_views(paths, views)
    layout = _layout(columns, resolved, timeline, kind, titled=views is not None)
    blueprint = _blueprint(layout, kind)

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    try:
        rec.save(tmp, default_blueprint=blueprint)
        rec.send_property(LAYOUT_PROPERTY, rr.AnyValues(json=layout.to_json()))
        for c in columns:
            colour = style.to_rgb(layout.colours[c.path])
            rec.log(c.path, rr.SeriesLines(names=layout.names[c.path], colors=[colour]), static=True)
            if kind == "sequence":
                time_col = rr.TimeColumn(timeline, sequence=c.index)
            else:
                time_col = rr.TimeColumn(timeline, duration=c.index)
            rec.send_columns(c.path, indexes=[time_col], columns=rr.Scalars.columns(scalars=c.values))
    except Exception as exc:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise RecordingError(f"could not write recording {str(path)!r}: {exc}") from exc
    rec.disconnect()  # writes the footer: without it the file is not complete
    if not tmp.exists() or tmp.stat().st_size == 0:
        raise RecordingError(f"rerun wrote no data to {str(tmp)!r}")
    os.replace(tmp, path)
    return path


# ---------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------


def write_spectra(
    path,
    application_id: str,
    recording_id: str,
    spectra: Mapping[str, tuple],
    *,
    views: Mapping[str, Sequence[str]] | None = None,
) -> Path:
    """Write real-valued spectra on the log-frequency timeline.

    Use it for Bode magnitudes [dB] and phases [deg], PSDs [dB or unit²/Hz] and
    accumulated PES (e.g. eqs. (31)-(32) style figures).  Values are logged as given:
    convert to dB before if the entity path says ``_db``.

    Parameters
    ----------
    path : str or Path
        Output ``.rrd`` file; parent folders are created.
    application_id : str
        Rerun application id (groups recordings in the viewer), e.g. ``"dostudy"``.
    recording_id : str
        Fixed recording id, e.g. ``"00_pipeline_check/bode"``, so that re-running a
        notebook produces the same recording identity.
    spectra : mapping
        ``{entity_path: (freq_hz, values)}`` with strictly increasing positive
        ``freq_hz`` [Hz] and finite real ``values`` of the same length.
    views : mapping, optional
        ``{view title: [entity paths]}``, the title saying what and the unit (the viewer
        shows it as ``"<title> vs log-frequency index"``); defaults to :func:`default_views`,
        titled from the entity paths (:func:`dostudy.io.style.view_title`).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InvalidParameterError
        On bad ids, paths, arrays (NaN/inf, mismatched lengths, duplicate indices).
    RecordingError
        If rerun fails to write the file.
    """
    _require_rerun()
    p = _check_ids(path, application_id, recording_id)
    if not isinstance(spectra, Mapping) or not spectra:
        raise InvalidParameterError("spectra must be a non-empty mapping {entity_path: (freq_hz, values)}")
    cols = []
    for key, pair in spectra.items():
        ep = entity_path(key)
        try:
            freq, vals = pair
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(f"spectra[{key!r}] must be a pair (freq_hz, values)") from exc
        idx = log_frequency_index(freq)
        v = as_1d_finite(f"spectra[{key!r}] values", vals)
        if v.shape != idx.shape:
            raise InvalidParameterError(
                f"spectra[{key!r}]: {v.size} values for {idx.size} frequencies: lengths must match"
            )
        cols.append(_Column(ep, idx, v))
    return _write(p, application_id, recording_id, cols, LOG_FREQUENCY_TIMELINE, "sequence", views)


def write_bode(
    path,
    application_id: str,
    recording_id: str,
    responses: Mapping[str, object],
    freq_hz,
    *,
    phase: bool = True,
    views: Mapping[str, Sequence[str]] | None = None,
) -> Path:
    """Write Bode magnitudes [dB] (and unwrapped phases [deg]) of SISO systems.

    Parameters
    ----------
    path, application_id, recording_id
        As in :func:`write_spectra`.
    responses : mapping
        ``{entity prefix: system}``; a system is a SISO ``control.LTI`` (evaluated at
        ``s = j 2π f``) or an array of complex frequency-response values on ``freq_hz``.
        Each prefix gets ``<prefix>/magnitude_db`` and ``<prefix>/phase_deg``.
    freq_hz : array_like
        Strictly increasing frequency grid [Hz], at most 1000 points per decade.
    phase : bool, default True
        Also record the unwrapped phase [deg].
    views : mapping, optional
        As in :func:`write_spectra`; defaults to one magnitude and one phase view per
        first path segment.

    Returns
    -------
    Path
        The written file.
    """
    _require_rerun()
    f = frequency_grid(freq_hz)
    log_frequency_index(f)  # validate the grid before evaluating anything
    if not isinstance(responses, Mapping) or not responses:
        raise InvalidParameterError("responses must be a non-empty mapping {entity prefix: system}")
    spectra: dict[str, tuple] = {}
    for key, sys in responses.items():
        prefix = entity_path(key)
        h = frequency_response(sys, f, prefix)
        mag = np.abs(h)
        if np.any(mag == 0.0):
            raise InvalidParameterError(
                f"{prefix}: the frequency response has a pole or an exact zero on the grid "
                "(inf or -inf dB): shift the grid off that frequency"
            )
        spectra[f"{prefix}/magnitude_db"] = (f, 20.0 * np.log10(mag))
        if phase:
            spectra[f"{prefix}/phase_deg"] = (f, np.degrees(np.unwrap(np.angle(h))))
    return write_spectra(path, application_id, recording_id, spectra, views=views)


def write_time_series(
    path,
    application_id: str,
    recording_id: str,
    series: Mapping[str, tuple],
    *,
    views: Mapping[str, Sequence[str]] | None = None,
) -> Path:
    """Write time responses on the duration timeline :data:`TIME_TIMELINE` [s].

    Parameters
    ----------
    path, application_id, recording_id
        As in :func:`write_spectra`.
    series : mapping
        ``{entity_path: (t_s, values)}`` with strictly increasing times ``t_s`` [s]
        (``>= 0``) and finite values of the same length, e.g.
        ``{"tracking/proposed_do/error_um": (t, e)}``.
    views : mapping, optional
        As in :func:`write_spectra`.

    Returns
    -------
    Path
        The written file.
    """
    _require_rerun()
    p = _check_ids(path, application_id, recording_id)
    if not isinstance(series, Mapping) or not series:
        raise InvalidParameterError("series must be a non-empty mapping {entity_path: (t_s, values)}")
    cols = []
    for key, pair in series.items():
        ep = entity_path(key)
        try:
            t, vals = pair
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(f"series[{key!r}] must be a pair (t_s, values)") from exc
        tt = as_1d_finite(f"series[{key!r}] times", t)
        if np.any(tt < 0.0):
            raise InvalidParameterError(f"series[{key!r}]: times must be >= 0 [s], got min {tt.min():g}")
        if tt.size > 1 and np.any(np.diff(tt) <= 0.0):
            raise InvalidParameterError(f"series[{key!r}]: times must be strictly increasing [s]")
        v = as_1d_finite(f"series[{key!r}] values", vals)
        if v.shape != tt.shape:
            raise InvalidParameterError(f"series[{key!r}]: {v.size} values for {tt.size} time samples")
        cols.append(_Column(ep, tt, v))
    return _write(p, application_id, recording_id, cols, TIME_TIMELINE, "duration", views)


# ---------------------------------------------------------------------------
# Reader (for tests and for checking the book's recordings)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RecordedSeries:
    """One scalar series read back from a recording.

    Attributes
    ----------
    entity_path : str
        Without the leading slash.
    timeline : str
        :data:`LOG_FREQUENCY_TIMELINE` or :data:`TIME_TIMELINE` (or another name).
    index : numpy.ndarray
        Timeline values: int64 log-frequency indices, or times [s] (float).
    values : numpy.ndarray
        The scalars, float64.
    name : str or None
        The legend name logged with the series.
    colour : str or None
        Its line colour ``"#rrggbb"`` as logged.
    """

    entity_path: str
    timeline: str
    index: np.ndarray
    values: np.ndarray
    name: str | None = None
    colour: str | None = None

    @property
    def frequency_hz(self) -> np.ndarray:
        """Frequencies [Hz] of a spectrum (``10**(index/1000)``)."""
        if self.timeline != LOG_FREQUENCY_TIMELINE:
            raise RecordingError(f"{self.entity_path} is on timeline {self.timeline!r}, not a spectrum")
        return frequency_from_index(self.index)


@dataclass(frozen=True)
class RecordingContents:
    """What :func:`read_recording` found in an ``.rrd`` file.

    ``layout`` is the stored :class:`~dostudy.io.style.RecordingLayout` (``layout_stored``), or,
    for a recording without one, the default layout of its series with their logged names
    and colours.
    """

    path: Path
    application_id: str
    recording_id: str
    series: dict[str, RecordedSeries] = field(default_factory=dict)
    has_blueprint: bool = False
    layout: style.RecordingLayout | None = None
    layout_stored: bool = False

    def __getitem__(self, entity: str) -> RecordedSeries:
        try:
            return self.series[entity.strip("/")]
        except KeyError:
            raise RecordingError(
                f"{entity!r} is not in {self.path.name}; it holds {sorted(self.series)}"
            ) from None


def _column_to_numpy(col) -> np.ndarray:
    import pyarrow as pa

    if pa.types.is_duration(col.type):
        unit = col.type.unit
        scale = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[unit]
        return col.cast(pa.int64()).to_numpy(zero_copy_only=False).astype(float) * scale
    return col.to_numpy(zero_copy_only=False)


def read_recording(path) -> RecordingContents:
    """Read every scalar series of an ``.rrd`` recording.

    Parameters
    ----------
    path : str or Path
        A file written by :func:`write_spectra`, :func:`write_bode` or
        :func:`write_time_series` (or any rerun 0.41 recording of ``Scalars``).

    Returns
    -------
    RecordingContents
        Application and recording ids, whether a blueprint is stored, and
        ``series[entity_path]`` sorted by timeline value.

    Raises
    ------
    RecordingError
        If the file is missing, is not a readable rerun recording, or holds no scalars.
    """
    _require_rerun()
    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"recording {str(p)!r} does not exist: run the notebook that writes it")
    try:
        reader = rrc.RrdReader(p)
        stores = reader.recordings()
        if not stores:
            raise RecordingError(f"{str(p)!r} holds no recording store")
        store = stores[0]
        has_bp = bool(reader.blueprints())
        chunks = list(reader.stream(store=store))
    except RecordingError:
        raise
    except Exception as exc:
        raise RecordingError(f"{str(p)!r} is not a readable rerun recording: {exc}") from exc

    names: dict[str, str] = {}
    colours: dict[str, str] = {}
    layout_json: str | None = None
    parts: dict[str, list[tuple[str, np.ndarray, np.ndarray]]] = {}
    for chunk in chunks:
        ep = chunk.entity_path.strip("/")
        batch = chunk.to_record_batch()
        cols = batch.schema.names
        if ep == f"__properties/{LAYOUT_PROPERTY}" and "json" in cols:
            vals = batch.column("json").to_pylist()
            if vals and vals[-1]:
                layout_json = vals[-1][0]
            continue
        if ep.startswith("__"):
            continue
        if chunk.is_static:
            if "SeriesLines:names" in cols:
                vals = batch.column("SeriesLines:names").to_pylist()
                if vals and vals[-1]:
                    names[ep] = vals[-1][0]
            if "SeriesLines:colors" in cols:
                vals = batch.column("SeriesLines:colors").to_pylist()
                if vals and vals[-1]:
                    rgba = int(vals[-1][0])
                    colours[ep] = f"#{(rgba >> 24) & 255:02x}{(rgba >> 16) & 255:02x}{(rgba >> 8) & 255:02x}"
            continue
        if "Scalars:scalars" not in cols:
            continue
        timelines = list(chunk.timeline_names)
        if len(timelines) != 1:
            raise RecordingError(f"{ep}: expected one timeline per chunk, found {timelines}")
        tl = timelines[0]
        idx = _column_to_numpy(batch.column(tl))
        scal = batch.column("Scalars:scalars").to_pylist()
        if any(s is None or len(s) != 1 for s in scal):
            raise RecordingError(f"{ep}: expected one scalar per row")
        parts.setdefault(ep, []).append((tl, idx, np.array([s[0] for s in scal], dtype=float)))

    if not parts:
        raise RecordingError(f"{str(p)!r} holds no scalar series")
    series = {}
    for ep, pieces in parts.items():
        tls = {tl for tl, _, _ in pieces}
        if len(tls) != 1:
            raise RecordingError(f"{ep} is logged on several timelines {sorted(tls)}")
        idx = np.concatenate([i for _, i, _ in pieces])
        val = np.concatenate([v for _, _, v in pieces])
        order = np.argsort(idx, kind="stable")
        series[ep] = RecordedSeries(ep, tls.pop(), idx[order], val[order], names.get(ep), colours.get(ep))
    layout = _read_layout(p, layout_json, series, names, colours)
    return RecordingContents(
        p, store.application_id, store.recording_id, series, has_bp, layout, layout_json is not None
    )


def _read_layout(p: Path, text: str | None, series: dict[str, RecordedSeries], names, colours):
    """The stored layout (checked against the series), or the default one of the series."""
    if text is not None:
        try:
            layout = style.RecordingLayout.from_json(text)
        except InvalidParameterError as exc:
            raise RecordingError(f"{str(p)!r}: its {LAYOUT_PROPERTY} property is unreadable: {exc}") from exc
        missing = sorted({m for v in layout.views for m in v.members} - set(series))
        if missing:
            raise RecordingError(f"{str(p)!r}: its layout names series it does not hold: {missing}")
        return layout
    timelines = {s.timeline for s in series.values()}
    timeline = timelines.pop() if len(timelines) == 1 else None
    if timeline is None:
        return None
    kind = "sequence" if timeline == LOG_FREQUENCY_TIMELINE else "duration"
    cols = [_Column(ep, s.index, s.values) for ep, s in series.items()]
    views = default_views(list(series))
    return _layout(cols, views, timeline, kind, titled=False, names=names, colours=colours)

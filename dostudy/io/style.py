"""How the study's series look, in figures (matplotlib) and recordings (rerun) alike.

Pure Python and NumPy (no matplotlib, no rerun), so that :mod:`.plotting` and :mod:`.recording`
share one palette and one way of naming and laying out what they show.

Colours
-------
1. A series whose name identifies one design has that design's colour everywhere:
   no DO ``#4d4d4d`` (grey), conventional DO ``#1f77b4`` (blue), proposed DO ``#d62728`` (red)
   (:data:`DESIGN_COLOURS`).  A name identifies a design when its words (split at anything but
   letters and digits, any case) contain exactly one of ``proposed``, ``conventional`` and
   ``none`` / ``no do`` / ``without do`` (:func:`design_of`), e.g. ``"proposed DO"``,
   ``"P_id_C_tot_conventional_do"``, ``"no_do"``, ``"proposed (DO-loop metric)"``.
2. Several series of one design in one figure or view (variants and readings, e.g.
   ``"proposed (DO-loop metric)"`` next to ``"proposed"``, or conventional DOs of four Q
   bandwidths): the plain name (only design words, e.g. ``"proposed"``, ``"proposed DO"``)
   keeps the design colour, the others get, in first-seen order, a lighter shade, a darker
   shade, a still lighter one, ... of it (:data:`VARIANT_SHADES`); without a plain name the
   first one seen keeps the design colour.
3. Every other series takes the next of :data:`OTHER_COLOURS` in first-seen order: never grey,
   blue or red, so that those three always mean a design.

Labels and layout of a recording's views
----------------------------------------
Entity paths say what they are, ``group/.../quantity_unit`` (see :mod:`.recording`).  A view's
title says what and in which unit (:func:`view_title`, e.g. ``"torque transfer |y/d| [dB]"``);
each series is named by the path segments that differ between the members of its view
(:func:`legend_names`, e.g. ``"proposed"``), in full; the legend goes to the plot corner the
data leave free, and the y range is the data range with a margin, extended where needed so
that the legend covers no data (:func:`place_legend`); a single series whose name the title
already says has no legend.  :class:`RecordingLayout` holds all of it, is stored in each
recording, and is what both the Rerun blueprint and the still image of the book are made from.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidParameterError

__all__ = [
    "DESIGN_COLOURS",
    "DESIGN_NAMES",
    "OTHER_COLOURS",
    "VARIANT_SHADES",
    "LEGEND_CORNERS",
    "design_of",
    "series_colours",
    "shade",
    "to_rgb",
    "quantity_label",
    "view_title",
    "legend_names",
    "place_legend",
    "legend_box",
    "min_span",
    "ViewLayout",
    "RecordingLayout",
    "arrange",
]

#: The colour of each design (rule 1 of the module docstring).
DESIGN_COLOURS: Mapping[str, str] = {"none": "#4d4d4d", "conventional": "#1f77b4", "proposed": "#d62728"}
#: How the designs are called in words.
DESIGN_NAMES: Mapping[str, str] = {
    "none": "no DO", "conventional": "conventional DO", "proposed": "proposed DO"
}
#: Colours of series that are not a design (rule 3): the tab10 colours without grey, blue and
#: red, then the same seven darker.
_OTHER_BASE = ("#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
#: Shades of a design's variants (rule 2): > 0 mixes with white, < 0 with black.
VARIANT_SHADES = (0.38, -0.35, 0.62, -0.55, 0.78)
#: Legend corners, in the order a tie is broken (the names of ``rerun.blueprint.Corner2D``).
LEGEND_CORNERS = ("RightTop", "LeftTop", "RightBottom", "LeftBottom")

_HEX = re.compile(r"^#[0-9a-fA-F]{6}$")
_WORD = re.compile(r"[A-Za-z0-9]+")
#: Words that a plain design name may hold besides the design word.
_PLAIN_WORDS = {"do", "design", "the", "observer"}


def to_rgb(colour: str) -> tuple[int, int, int]:
    """``"#rrggbb"`` -> ``(r, g, b)`` in 0..255."""
    if not isinstance(colour, str) or not _HEX.match(colour):
        raise InvalidParameterError(f"colour must be '#rrggbb', got {colour!r}")
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


def _to_hex(rgb) -> str:
    return "#" + "".join(f"{int(np.floor(min(255.0, max(0.0, float(c))) + 0.5)):02x}" for c in rgb)


def shade(colour: str, amount: float) -> str:
    """Mix ``colour`` with white (``amount > 0``) or black (``amount < 0``) by ``|amount|``.

    Examples
    --------
    >>> shade("#d62728", 0.5)
    '#eb9394'
    >>> shade("#d62728", -0.5)
    '#6b1414'
    """
    if not -1.0 <= amount <= 1.0:
        raise InvalidParameterError(f"shade amount must lie in [-1, 1], got {amount!r}")
    rgb = np.array(to_rgb(colour), dtype=float)
    target = 255.0 if amount > 0 else 0.0
    return _to_hex(rgb + (target - rgb) * abs(amount))


#: Colours of series that are not a design (rule 3 of the module docstring).
OTHER_COLOURS: tuple[str, ...] = _OTHER_BASE + tuple(shade(c, -0.4) for c in _OTHER_BASE)


def _words(name: str) -> list[str]:
    return [w.lower() for w in _WORD.findall(str(name))]


def design_of(name: str) -> str | None:
    """The design a series name identifies: ``"none"``, ``"conventional"``, ``"proposed"`` or ``None``.

    Examples
    --------
    >>> design_of("P_id C_tot, proposed DO"), design_of("no_do"), design_of("P_n")
    ('proposed', 'none', None)
    >>> design_of("proposed vs conventional") is None  # two designs: neither
    True
    """
    words = _words(name)
    found = set()
    if "proposed" in words:
        found.add("proposed")
    if "conventional" in words:
        found.add("conventional")
    pairs = set(zip(words, words[1:], strict=False))
    if "none" in words or ("no", "do") in pairs or ("without", "do") in pairs:
        found.add("none")
    return found.pop() if len(found) == 1 else None


def _is_plain(name: str, design: str) -> bool:
    extra = set(_words(name)) - _PLAIN_WORDS - {design, "none", "no", "without"}
    return not extra


def series_colours(names: Iterable[str]) -> dict[str, str]:
    """Colours ``{name: "#rrggbb"}`` of the series of one figure or view, by the rules above.

    Parameters
    ----------
    names : iterable of str
        Series names (legend labels) in the order they are drawn; repeats keep one colour.

    Examples
    --------
    >>> c = series_colours(["no DO", "conventional DO", "proposed DO", "proposed (DO-loop metric)", "P_n"])
    >>> c["no DO"], c["conventional DO"], c["proposed DO"]
    ('#4d4d4d', '#1f77b4', '#d62728')
    >>> c["proposed (DO-loop metric)"], c["P_n"]  # a lighter red; not a design: orange
    ('#e6797a', '#ff7f0e')
    """
    order = list(dict.fromkeys(str(n) for n in names))
    out: dict[str, str] = {}
    families: dict[str, list[str]] = {}
    others: list[str] = []
    for n in order:
        d = design_of(n)
        if d is None:
            others.append(n)
        else:
            families.setdefault(d, []).append(n)
    for d, members in families.items():
        plain = [m for m in members if _is_plain(m, d)]
        first = plain[0] if plain else members[0]
        ranked = [first] + [m for m in members if m != first]
        for k, m in enumerate(ranked):
            base = DESIGN_COLOURS[d]
            out[m] = base if k == 0 else shade(base, VARIANT_SHADES[(k - 1) % len(VARIANT_SHADES)])
    for k, n in enumerate(others):
        out[n] = OTHER_COLOURS[k % len(OTHER_COLOURS)]
    return {n: out[n] for n in order}


# ---------------------------------------------------------------------------
# Titles and names from entity paths
# ---------------------------------------------------------------------------

_UNITS = {
    "db": "dB", "deg": "deg", "rad": "rad", "rad2": "rad²", "a": "A", "v": "V", "nm": "nm",
    "nm2": "nm²", "um": "µm", "s": "s", "ms": "ms", "hz": "Hz", "khz": "kHz", "w": "W",
}
_ACRONYMS = {"psd": "PSD", "pes": "PES", "rms": "RMS", "do": "DO"}


def _unit_text(tokens: list[str]) -> str:
    low = [t.lower() for t in tokens]
    parts = [_UNITS.get(t, t) for t in low]
    if low[0] == "db" and len(low) > 1:
        return "dB re 1 " + "".join("/" if t == "per" else p for t, p in zip(low[1:], parts[1:], strict=True))
    return "".join("/" if t == "per" else p for t, p in zip(low, parts, strict=True))


def quantity_label(segment: str) -> tuple[str, str]:
    """``(quantity, unit)`` of the last entity-path segment ``quantity_unit`` (unit may be ``""``).

    Examples
    --------
    >>> quantity_label("magnitude_db"), quantity_label("psd_db_rad2_per_hz"), quantity_label("M")
    (('magnitude', 'dB'), ('PSD', 'dB re 1 rad²/Hz'), ('M', ''))
    """
    tokens = [t for t in str(segment).split("_") if t]
    if not tokens:
        return str(segment), ""
    for i in range(1, len(tokens)):
        rest = [t.lower() for t in tokens[i:]]
        if rest[0] in _UNITS and all(t in _UNITS or t == "per" for t in rest) and rest[-1] != "per":
            words = " ".join(_ACRONYMS.get(t.lower(), t) for t in tokens[:i])
            return words, _unit_text(tokens[i:])
    return " ".join(_ACRONYMS.get(t.lower(), t) for t in tokens), ""


def _signal(segment: str) -> str:
    return segment.replace("_over_", "/")


def _group(segment: str) -> str:
    return " ".join(_ACRONYMS.get(w.lower(), w) for w in segment.split("_") if w)


def _varying(parts: list[list[str]]) -> tuple[list[list[str]], list[str]]:
    """Per member the segments that differ between members, and the segments common to all."""
    if len({len(p) for p in parts}) == 1:
        n = len(parts[0])
        same = [all(p[k] == parts[0][k] for p in parts) for k in range(n)]
        return [[p[k] for k in range(n) if not same[k]] for p in parts], [
            parts[0][k] for k in range(n) if same[k]
        ]
    pre = 0
    while all(len(p) > pre + 1 and p[pre] == parts[0][pre] for p in parts):
        pre += 1
    suf = 0
    while all(len(p) > pre + suf + 1 and p[-1 - suf] == parts[0][-1 - suf] for p in parts):
        suf += 1
    common = parts[0][:pre] + (parts[0][len(parts[0]) - suf :] if suf else [])
    return [p[pre : len(p) - suf] for p in parts], common


def legend_names(members: Sequence[str]) -> dict[str, str]:
    """``{entity path: legend name}`` for the members of one view: the segments that differ.

    A single member is named by its segments between the first (group) and the last
    (quantity), or by the path without the quantity.

    Examples
    --------
    >>> legend_names(["s/u_over_d/none/magnitude_db", "s/u_over_d/proposed/magnitude_db"])
    {'s/u_over_d/none/magnitude_db': 'none', 's/u_over_d/proposed/magnitude_db': 'proposed'}
    """
    parts = [m.split("/") for m in members]
    if len(parts) == 1:
        p = parts[0]
        return {members[0]: " / ".join(p[1:-1] or p[:-1] or p)}
    diff, _ = _varying(parts)
    return {m: " / ".join(d) if d else m for m, d in zip(members, diff, strict=True)}


def view_title(members: Sequence[str]) -> str:
    """What a view shows and its unit, from its members' entity paths (without the x axis).

    Examples
    --------
    >>> view_title(["torque/y_over_d/none/magnitude_db", "torque/y_over_d/proposed/magnitude_db"])
    'torque |y/d| [dB]'
    >>> view_title(["plant/P_id/phase_deg", "plant/P_n/phase_deg"])
    'plant: phase [deg]'
    """
    parts = [m.split("/") for m in members]
    if len(parts) == 1:
        common = parts[0]
    else:
        _, common = _varying(parts)
    first = parts[0]
    last_common = len(common) > 0 and all(p[-1] == first[-1] for p in parts)
    quantity, unit = quantity_label(first[-1]) if last_common else ("", "")
    group_common = len(first) > 1 and all(p[0] == first[0] for p in parts)
    group = _group(first[0]) if group_common else ""
    inner = common[1 if group_common else 0 : len(common) - (1 if last_common else 0)]
    signal = " ".join(_signal(s) for s in inner)
    unit_txt = f" [{unit}]" if unit else ""
    if signal and quantity == "magnitude" and unit == "dB":
        body = f"|{signal}|{unit_txt}"
    elif signal and quantity == "phase":
        body = f"phase of {signal}{unit_txt}"
    elif signal:
        body = f"{signal}: {quantity}{unit_txt}" if quantity else signal
    elif quantity and group.lower().endswith(quantity.lower()):  # "PES PSD [dB ...]", not "PES PSD: PSD"
        return f"{group}{unit_txt}"
    else:
        body = f"{quantity}{unit_txt}"
    if group and body:
        return f"{group} {body}" if signal else f"{group}: {body}"
    return group or body or " / ".join(members)


# ---------------------------------------------------------------------------
# Legend corner and y range
# ---------------------------------------------------------------------------


#: Smallest y span worth showing, per unit: a 0 dB all-pass is drawn over 1 dB, not over its
#: 1e-13 dB of rounding noise.
MIN_SPANS = {"dB": 1.0, "deg": 1.0}


def min_span(unit: str) -> float:
    """The smallest y span of a view in ``unit`` (:data:`MIN_SPANS`; 0 for other units)."""
    return MIN_SPANS.get(unit.split(" ")[0], 0.0)


def _padded(lo: float, hi: float, least: float = 0.0) -> tuple[float, float]:
    floor = max(least, 1e-9 * max(abs(lo), abs(hi)))
    if hi - lo < floor or hi - lo <= 0.0:
        mid = 0.5 * (lo + hi)
        half = 0.5 * floor if floor > 0.0 else 1.0
        lo, hi = mid - half, mid + half
    span = hi - lo
    return lo - 0.05 * span, hi + 0.05 * span


#: The viewer as the book embeds it [px]: iframe width and height (``:height:`` is 560 to 640),
#: the viewer's top bar and collapsed time panel, a view's title bar and x-axis labels, the
#: width of its y-axis labels; a legend entry's height, the legend's padding, a character.
VIEWER_PX = {"width": 780, "height": 580, "chrome": 74, "view_chrome": 46, "y_labels": 60,
             "entry": 23, "padding": 14, "char": 7.2, "swatch": 40}


def legend_box(names: Sequence[str], stacked: int) -> tuple[float, float]:
    """The legend's width and height as shares of a plot among ``stacked`` views in one column.

    The Rerun legend has a fixed size in pixels (:data:`VIEWER_PX`), so in a short view it
    covers a larger share of the plot.

    Examples
    --------
    >>> w, h = legend_box(["none", "conventional", "proposed"], 3)
    >>> round(w, 2), round(h, 2)
    (0.18, 0.68)
    """
    px = VIEWER_PX
    plot_h = max(40.0, (px["height"] - px["chrome"]) / max(1, stacked) - px["view_chrome"])
    plot_w = px["width"] - px["y_labels"]
    longest = max((len(n) for n in names), default=0)
    w = (px["swatch"] + px["char"] * longest) / plot_w
    h = (px["padding"] + px["entry"] * len(names)) / plot_h
    return min(0.95, w), min(0.95, h)


def place_legend(
    curves: Sequence[tuple[np.ndarray, np.ndarray]],
    x_range: tuple[float, float],
    n_entries: int,
    *,
    min_span: float = 0.0,
    box: tuple[float, float] | None = None,
    max_growth: float = 1.0,
) -> tuple[str, tuple[float, float]]:
    """The legend corner and the y range that keep the legend off the data.

    Parameters
    ----------
    curves : sequence of (x, y)
        The view's series, x on the view's (linear) horizontal axis.
    x_range : (lo, hi)
        Horizontal range of the view.
    n_entries : int
        Legend entries; 0: no legend, only the y range.
    min_span : float, default 0
        Smallest span of the y range (see :func:`min_span`), centred on the data.
    box : (width, height), optional
        The legend's size as shares of the plot (:func:`legend_box`); by default
        ``(0.42, min(0.55, 0.06 + 0.075 n))``.
    max_growth : float, default 1
        The y range grows by at most this share of the data's range to make room for the
        legend; when that is not enough, the corner whose box covers the fewest data is taken.

    Returns
    -------
    corner : str
        One of :data:`LEGEND_CORNERS`: the one whose box covers the fewest data, then the one
        that needs the least extra range (then the order of :data:`LEGEND_CORNERS`).
    y_range : (lo, hi)
        The data range with a 5 % margin, extended on the legend's side as far as the data
        would otherwise reach into the legend's box.
    """
    xs, ys = [], []
    for x, y in curves:
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.size > 1:  # sample the drawn line, not only the points (a sparse grid has gaps)
            xi = np.linspace(x[0], x[-1], 400)
            xs.append(xi)
            ys.append(np.interp(xi, x, y))
        xs.append(x)
        ys.append(y)
    x_all, y_all = np.concatenate(xs), np.concatenate(ys)
    lo, hi = _padded(float(y_all.min()), float(y_all.max()), min_span)
    if n_entries <= 0:
        return LEGEND_CORNERS[0], (lo, hi)
    w, h = box if box is not None else (0.42, min(0.55, 0.06 + 0.075 * n_entries))
    h = min(h, 0.95)
    span = hi - lo
    x0, x1 = x_range
    span_x = (x1 - x0) or 1.0
    best = None
    for corner in LEGEND_CORNERS:
        band = x_all >= x1 - w * span_x if corner.startswith("Right") else x_all <= x0 + w * span_x
        yb = y_all[band]
        if corner.endswith("Top"):
            need = lo + (float(yb.max()) - lo) / (1.0 - h) if yb.size else hi
            new = (lo, min(max(hi, need), hi + max_growth * span))
            inside = band & (y_all > new[1] - h * (new[1] - new[0]))
        else:
            need = hi - (hi - float(yb.min())) / (1.0 - h) if yb.size else lo
            new = (max(min(lo, need), lo - max_growth * span), hi)
            inside = band & (y_all < new[0] + h * (new[1] - new[0]))
        key = (round(float(inside.mean()), 4), round(((new[1] - new[0]) - span) / span, 9))
        if best is None or key < best[0]:
            best = (key, corner, new)
    return best[1], best[2]


# ---------------------------------------------------------------------------
# The layout stored in a recording
# ---------------------------------------------------------------------------

#: Version of the JSON written by :meth:`RecordingLayout.to_json`.
LAYOUT_VERSION = 1


@dataclass(frozen=True)
class ViewLayout:
    """One plot of a recording.

    Attributes
    ----------
    title : str
        What and unit, e.g. ``"torque transfer |y/d| [dB]"``.
    axis : str
        The horizontal axis as the viewer shows it, e.g. ``"log-frequency index"`` or ``"time [s]"``.
    members : tuple of str
        Entity paths drawn in the view.
    x_range, y_range : (float, float)
        Axis ranges (x on the timeline: log-frequency index or seconds).
    legend : str or None
        A corner of :data:`LEGEND_CORNERS`, or ``None`` for no legend.
    """

    title: str
    axis: str
    members: tuple[str, ...]
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    legend: str | None

    @property
    def name(self) -> str:
        """The view's title in the viewer: ``"<title> vs <axis>"``."""
        return f"{self.title} vs {self.axis}"


@dataclass(frozen=True)
class RecordingLayout:
    """Views, their arrangement, names and colours of a recording (stored in it as JSON).

    Attributes
    ----------
    timeline : str
        The recording's timeline.
    views : tuple of ViewLayout
    tabs : tuple of (name, view indices) or None
        ``None``: the views stacked in one column; otherwise one tab per entry, its views stacked.
    names, colours : dict
        ``{entity path: legend name}`` and ``{entity path: "#rrggbb"}``.
    """

    timeline: str
    views: tuple[ViewLayout, ...]
    tabs: tuple[tuple[str, tuple[int, ...]], ...] | None
    names: dict[str, str] = field(default_factory=dict)
    colours: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> str:
        return json.dumps(
            {
                "version": LAYOUT_VERSION,
                "timeline": self.timeline,
                "views": [
                    {"title": v.title, "axis": v.axis, "members": list(v.members), "x_range": list(v.x_range),
                     "y_range": list(v.y_range), "legend": v.legend}
                    for v in self.views
                ],
                "tabs": None if self.tabs is None else [[n, list(ix)] for n, ix in self.tabs],
                "names": self.names,
                "colours": self.colours,
            },
            ensure_ascii=False,
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str) -> RecordingLayout:
        try:
            d = json.loads(text)
            if d.get("version") != LAYOUT_VERSION:
                raise ValueError(f"layout version {d.get('version')!r}, expected {LAYOUT_VERSION}")
            views = tuple(
                ViewLayout(v["title"], v["axis"], tuple(v["members"]), tuple(map(float, v["x_range"])),
                           tuple(map(float, v["y_range"])), v["legend"])
                for v in d["views"]
            )
            tabs = None if d["tabs"] is None else tuple((str(n), tuple(map(int, ix))) for n, ix in d["tabs"])
            return cls(str(d["timeline"]), views, tabs, dict(d["names"]), dict(d["colours"]))
        except (ValueError, KeyError, TypeError) as exc:
            raise InvalidParameterError(f"not a dostudy recording layout: {exc}") from exc


def arrange(
    views: Sequence[ViewLayout], max_column: int = 3
) -> tuple[tuple[str, tuple[int, ...]], ...] | None:
    """``None`` (one column) for up to ``max_column`` views, else tabs: one per group of views.

    Views are grouped by the first segment of their first member; a group of more than
    ``max_column`` views, or a single group, gets one tab per view.
    """
    if len(views) <= max_column:
        return None
    groups: dict[str, list[int]] = {}
    for k, v in enumerate(views):
        groups.setdefault(v.members[0].split("/")[0], []).append(k)
    if len(groups) == 1 or any(len(ix) > max_column for ix in groups.values()):
        return tuple((v.title, (k,)) for k, v in enumerate(views))
    return tuple(
        (_group(g) if len(ix) > 1 else views[ix[0]].title, tuple(ix)) for g, ix in groups.items()
    )

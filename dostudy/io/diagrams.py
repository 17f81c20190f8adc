"""Block diagrams of the paper's Figures 1 and 2 and of the study's two DO wirings (matplotlib).

Our own drawings, made from the equations (the extracted paper text lost its figures):

``"figure1"``
    Figure 1 of Kim & Suh (2020), the conventional DO (Section 2.1, eq. 1): the outer controller
    produces ``u_C = -C y`` (eq. 28, ``C`` with a positive gain), the DO subtracts its estimate,
    ``u = u_C - d~``, the disturbance ``d`` enters at the plant input, ``u_Pin = u + d``, the plant
    answers ``y = P_id u_Pin``, and the DO forms ``i_Q = P_n^-1 y - u`` and ``d~ = Q i_Q``.
    The paper's text names no measurement noise, so none is drawn.
``"figure2"``
    Figure 2, the framework the Q filter is designed in (eqs. 3, 6-12): the fictitious plant
    ``P = P_id P_n^-1`` sees ``w - u_Q``, ``W1`` weighs the residual ``z1 = W1 (w - u_Q)``, ``W2`` the
    DO effort ``z2 = W2 (-u_Q)``, and ``Q`` measures ``y = P (w - u_Q) + u_Q`` and returns ``u_Q = Q y``.
``"parallel"`` and ``"conventional"``
    The realized DO in the two wirings of :func:`dostudy.servo.servo_loop` (``structure``): in
    parallel with ``C``, ``d~ = C_DO y``; or as in Figure 1, ``d~ = C_DO y - C_U u_C``.

:func:`block_diagram_figure` returns a :class:`matplotlib.figure.Figure` (built without ``pyplot``)
whose labels are mathtext; its texts can be read back with :func:`diagram_texts`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidParameterError, OptionalDependencyError
from ..servo.loop import STRUCTURES

try:
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle
except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
    Figure = Circle = FancyArrowPatch = Rectangle = None
    _MPL_IMPORT_ERROR: ImportError | None = exc
else:
    _MPL_IMPORT_ERROR = None

__all__ = ["DIAGRAM_KINDS", "DIAGRAM_CAPTIONS", "block_diagram_figure", "diagram_texts"]

#: The diagrams :func:`block_diagram_figure` draws: the paper's two figures, then the study's
#: wirings named as :data:`dostudy.servo.STRUCTURES`.
DIAGRAM_KINDS = ("figure1", "figure2", *STRUCTURES)

#: One-line caption of each diagram (plain text, for alt texts and tables).
DIAGRAM_CAPTIONS = {
    "figure1": "Figure 1: the conventional DO structure (inner loop) with the outer controller C",
    "figure2": "Figure 2: the framework of the Q design, fictitious plant P = P_id P_n^-1 and weights W1, W2",
    "parallel": 'The realized DO wired in parallel with C (structure="parallel", eq. 21)',
    "conventional": 'The realized DO wired as in Figure 1 (structure="conventional")',
}

#: Inches per drawing unit.
_SCALE = 0.72
_R = 0.2  # summing-junction radius
_BOX_H = 0.64
_LW = 1.3
_FS_BLOCK = 13
_FS_SIGNAL = 12
_FS_SIGN = 11
_FS_NOTE = 11


def _require_mpl() -> None:
    if _MPL_IMPORT_ERROR is not None:
        raise OptionalDependencyError(
            f"dostudy.io.diagrams needs matplotlib (pip install 'matplotlib==3.11.2'): {_MPL_IMPORT_ERROR}"
        )


@dataclass(frozen=True)
class _Box:
    x: float
    y: float
    w: float
    h: float

    @property
    def left(self):
        return (self.x - self.w / 2, self.y)

    @property
    def right(self):
        return (self.x + self.w / 2, self.y)

    @property
    def top(self):
        return (self.x, self.y + self.h / 2)

    @property
    def bottom(self):
        return (self.x, self.y - self.h / 2)


class _Canvas:
    """Boxes, summing junctions, branch points and wires in drawing units on one axes."""

    def __init__(self, xlim: tuple[float, float], ylim: tuple[float, float]):
        _require_mpl()
        w, h = xlim[1] - xlim[0], ylim[1] - ylim[0]
        self.fig = Figure(figsize=(w * _SCALE, h * _SCALE))
        ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.axis("off")
        self.ax = ax

    def text(self, x, y, s, *, size=_FS_SIGNAL, ha="center", va="center", **kw):
        self.ax.text(x, y, s, fontsize=size, ha=ha, va=va, **kw)

    def box(self, x, y, label, *, w=1.1, h=_BOX_H) -> _Box:
        self.ax.add_patch(Rectangle((x - w / 2, y - h / 2), w, h, fill=False, lw=_LW, zorder=2))
        self.text(x, y, label, size=_FS_BLOCK)
        return _Box(x, y, w, h)

    def junction(self, x, y, signs: dict[str, str]) -> _Box:
        """A summing junction; ``signs`` maps the side an input enters by to ``"+"`` or ``"-"``."""
        self.ax.add_patch(Circle((x, y), _R, fill=False, lw=_LW, zorder=2))
        offsets = {
            "left": (-_R - 0.13, 0.2),
            "right": (_R + 0.13, -0.22),
            "top": (0.22, _R + 0.13),
            "bottom": (0.22, -_R - 0.13),
        }
        for side, sign in signs.items():
            if side not in offsets or sign not in ("+", "-"):
                raise InvalidParameterError(f"junction input {side!r}: {sign!r}")
            dx, dy = offsets[side]
            self.text(x + dx, y + dy, "$+$" if sign == "+" else "$-$", size=_FS_SIGN)
        return _Box(x, y, 2 * _R, 2 * _R)

    def node(self, x, y):
        self.ax.add_patch(Circle((x, y), 0.055, color="k", zorder=3))
        return (x, y)

    def wire(self, *points, arrow=True):
        """A polyline through ``points``; an arrow head on its last segment."""
        xs, ys = zip(*points, strict=True)
        if len(points) > 2 or not arrow:
            upto = -1 if arrow else len(points)
            self.ax.plot(xs[:upto] if arrow else xs, ys[:upto] if arrow else ys, color="k", lw=_LW,
                         solid_capstyle="butt", zorder=1)
        if arrow:
            self.ax.add_patch(FancyArrowPatch(points[-2], points[-1], arrowstyle="-|>", mutation_scale=13,
                                              lw=_LW, color="k", shrinkA=0, shrinkB=0, zorder=1))

    def frame(self, x0, y0, x1, y1, label, *, label_at="bottom right"):
        self.ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.0, ls=(0, (4, 3)),
                                    color="0.35", zorder=0))
        vert, horiz = label_at.split()
        x = x1 - 0.1 if horiz == "right" else x0 + 0.1
        y = y0 + 0.08 if vert == "bottom" else y1 - 0.08
        self.text(x, y, label, size=10, ha=horiz, va=vert, color="0.3", style="italic")


def _forward_row(c: _Canvas, y0: float, *, d_from: float, d_hat_side: str):
    """``u_C -> (+) -> u -> (+ d) -> P_id -> y`` at height ``y0``; returns the junction and plant boxes."""
    s_u = c.junction(1.2, y0, {"left": "+", d_hat_side: "-"})
    s_d = c.junction(3.4, y0, {"left": "+", "top": "+"})
    plant = c.box(5.2, y0, "$P_{id}$")
    c.wire(s_u.right, s_d.left)
    c.text(1.95, y0 + 0.24, "$u$")
    c.wire((3.4, d_from), s_d.top)
    c.text(3.4 - 0.28, d_from - 0.1, "$d$")
    c.wire(s_d.right, plant.left)
    c.text(4.1, y0 + 0.27, "$u_{P_{in}}$")
    c.node(6.9, y0)
    c.wire(plant.right, (8.0, y0))
    c.text(8.0, y0 + 0.24, "$y$", ha="right")
    return s_u, plant


def _outer_controller(c: _Canvas, y0: float, y_c: float, *, x_node: float = 6.9):
    """``y -> -C -> u_C`` along the bottom, back to the left input of the first junction."""
    cb = c.box(4.0, y_c, "$-C$")
    c.wire((x_node, y_c), cb.right)
    c.wire(cb.left, (0.3, y_c), (0.3, y0), (1.2 - _R, y0))
    c.text(0.2, (y0 + y_c) / 2, "$u_C$", ha="right")
    return cb


def _figure1() -> _Canvas:
    c = _Canvas((-0.45, 8.3), (-1.55, 4.55))
    y0, y1, yq, yc = 3.2, 1.85, 0.8, -0.45
    s_u, plant = _forward_row(c, y0, d_from=4.25, d_hat_side="bottom")
    pinv = c.box(5.2, y1, "$P_n^{-1}$")
    s_i = c.junction(3.4, y1, {"right": "+", "left": "-"})
    q = c.box(2.1, yq, "$Q$")
    c.wire((6.9, y0), (6.9, y1), pinv.right)
    c.node(6.9, y1)
    c.wire(pinv.left, s_i.right)
    c.text(4.25, y1 + 0.3, "$P_n^{-1} y$", size=_FS_SIGNAL - 1)
    c.node(2.6, y0)
    c.wire((2.6, y0), (2.6, y1), s_i.left)
    c.wire(s_i.bottom, (3.4, yq), q.right)
    c.text(3.68, (y1 + yq) / 2 - 0.1, "$i_Q$")
    c.wire(q.left, (1.2, yq), s_u.bottom)
    c.text(0.9, (y0 + yq) / 2 + 0.15, r"$\tilde{d}$")
    c.wire((6.9, y1), (6.9, yc), arrow=False)
    _outer_controller(c, y0, yc)
    c.frame(1.4, 0.3, 6.2, 2.42, "disturbance observer")
    c.text(4.1, -1.22, r"$i_Q = P_n^{-1} y - u,\quad \tilde{d} = Q\, i_Q,\quad u = u_C - \tilde{d}$"
           r"$\quad$ (eq. 1)", size=_FS_NOTE)
    return c


def _figure2() -> _Canvas:
    c = _Canvas((-0.15, 10.0), (-1.05, 5.45))
    yz, y0, yb, yq = 4.4, 3.0, 1.6, 0.2
    s_e = c.junction(1.4, y0, {"left": "+", "bottom": "-"})
    p = c.box(4.3, y0, "$P = P_{id}\\,P_n^{-1}$", w=2.0)
    s_y = c.junction(6.1, y0, {"left": "+", "bottom": "+"})
    w1 = c.box(4.3, yz, "$W_1$")
    neg = c.box(6.95, yb, "$-1$", w=0.62)
    w2 = c.box(7.95, yb, "$W_2$", w=0.9)
    q = c.box(4.3, yq, "$Q$")
    c.wire((0.0, y0), s_e.left)
    c.text(0.25, y0 + 0.24, "$w$")
    c.wire(s_e.right, (2.3, y0), p.left)
    c.node(2.3, y0)
    c.text(2.8, y0 + 0.27, "$w - u_Q$", size=_FS_SIGNAL - 1)
    c.wire((2.3, y0), (2.3, yz), w1.left)
    c.wire(w1.right, (9.35, yz))
    c.text(9.35, yz + 0.25, "$z_1$", ha="right")
    c.wire(p.right, s_y.left)
    c.wire(s_y.right, (9.65, y0), (9.65, yq), q.right)
    c.text(7.2, y0 + 0.24, "$y$")
    c.wire(q.left, (0.7, yq), (0.7, yb), arrow=False)
    c.text(2.4, yq + 0.25, "$u_Q$")
    c.node(1.4, yb)
    c.wire((0.7, yb), (1.4, yb), s_e.bottom)
    c.node(6.1, yb)
    c.wire((1.4, yb), (6.1, yb), s_y.bottom)
    c.wire((6.1, yb), neg.left)
    c.wire(neg.right, w2.left)
    c.wire(w2.right, (9.35, yb))
    c.text(9.35, yb + 0.25, "$z_2$", ha="right")
    c.frame(1.0, 1.05, 9.05, 5.2, "generalized plant, eq. (12)", label_at="top left")
    c.text(4.9, -0.6, r"$z_1 = W_1 (w - u_Q),\quad z_2 = W_2 (-u_Q),\quad y = P (w - u_Q) + u_Q,"
           r"\quad u_Q = Q\, y$", size=_FS_NOTE)
    return c


def _parallel() -> _Canvas:
    c = _Canvas((-0.45, 8.3), (-1.45, 4.35))
    y0, y1, yc = 3.0, 1.7, 0.4
    s_u, _ = _forward_row(c, y0, d_from=4.05, d_hat_side="bottom")
    cdo = c.box(4.0, y1, "$C_{DO}$")
    c.wire((6.9, y0), (6.9, y1), cdo.right)
    c.node(6.9, y1)
    c.wire(cdo.left, (1.2, y1), s_u.bottom)
    c.text(0.9, (y0 + y1) / 2 - 0.05, r"$\tilde{d}$")
    c.wire((6.9, y1), (6.9, yc), arrow=False)
    _outer_controller(c, y0, yc)
    c.frame(3.0, 0.98, 5.0, 2.3, "DO")
    c.text(4.1, -0.3, r"$\tilde{d} = C_{DO}\, y,\quad C_{DO} = \dfrac{Q}{1-Q}\,\dfrac{A}{B_s \bar{B}}\,"
           r"C_{comp1}$ (eq. 21)", size=_FS_NOTE)
    c.text(4.1, -1.1, r"$u = -(C + C_{DO})\, y$", size=_FS_NOTE)
    return c


def _conventional() -> _Canvas:
    c = _Canvas((-0.45, 8.3), (-0.6, 6.45))
    y0, yt, yu, yc = 3.0, 4.6, 5.55, 1.6
    s_u, _ = _forward_row(c, y0, d_from=3.95, d_hat_side="top")
    cdo = c.box(5.2, yt, "$C_{DO}$")
    s_o = c.junction(3.0, yt, {"right": "+", "top": "-"})
    cu = c.box(2.05, yu, "$C_U$")
    c.wire((6.9, y0), (6.9, yt), cdo.right)
    c.wire(cdo.left, s_o.right)
    c.node(0.3, y0)
    c.wire((0.3, y0), (0.3, yu), cu.left)
    c.wire(cu.right, (3.0, yu), s_o.top)
    c.wire(s_o.left, (1.2, yt), s_u.top)
    c.text(0.95, (y0 + yt) / 2 + 0.05, r"$\tilde{d}$")
    c.wire((6.9, y0), (6.9, yc), arrow=False)
    _outer_controller(c, y0, yc)
    c.frame(1.3, 4.08, 6.1, 6.1, "DO, Figure-1 wiring", label_at="top right")
    c.text(4.1, 0.7, r"$\tilde{d} = C_{DO}\, y - C_U\, u_C,\quad C_U = \dfrac{Q}{1-Q}\, F\,"
           r"\dfrac{B_{us}}{\bar{B}}$", size=_FS_NOTE)
    c.text(4.1, -0.2, r"$u = -\left((1 + C_U)\, C + C_{DO}\right) y$", size=_FS_NOTE)
    return c


_BUILDERS = {"figure1": _figure1, "figure2": _figure2, "parallel": _parallel, "conventional": _conventional}


def block_diagram_figure(kind: str) -> Figure:
    """The block diagram ``kind``, one of :data:`DIAGRAM_KINDS`.

    Parameters
    ----------
    kind : {"figure1", "figure2", "parallel", "conventional"}
        ``"figure1"``/``"figure2"``: the paper's Figures 1 and 2 redrawn; ``"parallel"`` /
        ``"conventional"``: the realized DO in the wiring of ``servo_loop(..., structure=kind)``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes without frame or ticks; every label is a text of that axes (mathtext).

    Raises
    ------
    InvalidParameterError
        For an unknown ``kind``.

    Examples
    --------
    >>> fig = block_diagram_figure("figure1")
    >>> "$P_n^{-1}$" in diagram_texts(fig)
    True
    """
    if not isinstance(kind, str) or kind not in _BUILDERS:
        raise InvalidParameterError(f"unknown block diagram {kind!r}; choose one of {DIAGRAM_KINDS}")
    return _BUILDERS[kind]().fig


def diagram_texts(fig: Figure) -> list[str]:
    """The non-empty texts of every axes of ``fig``, in drawing order."""
    return [t.get_text() for ax in fig.axes for t in ax.texts if t.get_text()]

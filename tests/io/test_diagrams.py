"""Tests of dostudy.io.diagrams: every block diagram renders, carries its labels, and fits its canvas.

Oracles: the signals and blocks of eq. (1) (Figure 1), eqs. (6)-(12) (Figure 2) and the two
wirings of ``dostudy.servo.servo_loop`` (its module docstring), written out here by hand.
"""

from __future__ import annotations

import io
import itertools

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from dostudy.errors import InvalidParameterError
from dostudy.io import diagrams
from dostudy.servo import STRUCTURES

#: Labels each diagram must show (mathtext as drawn).
EXPECTED = {
    "figure1": {"$P_{id}$", "$P_n^{-1}$", "$Q$", "$-C$", "$u_C$", "$u$", "$d$", "$u_{P_{in}}$", "$y$",
                r"$\tilde{d}$", "$i_Q$", "$P_n^{-1} y$"},
    "figure2": {"$P = P_{id}\\,P_n^{-1}$", "$W_1$", "$W_2$", "$-1$", "$Q$", "$w$", "$w - u_Q$", "$y$",
                "$u_Q$", "$z_1$", "$z_2$"},
    "parallel": {"$P_{id}$", "$C_{DO}$", "$-C$", "$u_C$", "$u$", "$d$", "$u_{P_{in}}$", "$y$",
                 r"$\tilde{d}$"},
    "conventional": {"$P_{id}$", "$C_{DO}$", "$C_U$", "$-C$", "$u_C$", "$u$", "$d$", "$u_{P_{in}}$", "$y$",
                     r"$\tilde{d}$"},
}

#: Signs drawn at the summing junctions: (number of "+", number of "-").
SIGNS = {"figure1": (4, 2), "figure2": (3, 1), "parallel": (3, 1), "conventional": (4, 2)}


@pytest.fixture(scope="module", params=diagrams.DIAGRAM_KINDS)
def drawn(request):
    fig = diagrams.block_diagram_figure(request.param)
    FigureCanvasAgg(fig).draw()
    return request.param, fig


def test_kinds_are_the_paper_figures_and_the_servo_wirings():
    assert diagrams.DIAGRAM_KINDS == ("figure1", "figure2", *STRUCTURES)
    assert set(diagrams.DIAGRAM_CAPTIONS) == set(diagrams.DIAGRAM_KINDS)
    assert set(EXPECTED) == set(diagrams.DIAGRAM_KINDS)


def test_each_diagram_has_its_labels_and_signs(drawn):
    kind, fig = drawn
    texts = diagrams.diagram_texts(fig)
    missing = EXPECTED[kind] - set(texts)
    assert not missing, f"{kind}: labels {missing} not drawn"
    assert (texts.count("$+$"), texts.count("$-$")) == SIGNS[kind]


def test_equations_under_the_diagrams(drawn):
    kind, fig = drawn
    notes = " ".join(diagrams.diagram_texts(fig))
    key = {
        "figure1": r"i_Q = P_n^{-1} y - u",
        "figure2": r"z_2 = W_2 (-u_Q)",
        "parallel": r"u = -(C + C_{DO})\, y",
        "conventional": r"\tilde{d} = C_{DO}\, y - C_U\, u_C",
    }[kind]
    assert key in notes


def test_every_text_is_inside_the_figure_and_none_overlap(drawn):
    kind, fig = drawn
    renderer = fig.canvas.get_renderer()
    fbox = fig.bbox
    boxes = []
    for t in fig.axes[0].texts:
        if not t.get_text():
            continue
        b = t.get_window_extent(renderer)
        assert fbox.x0 - 1 <= b.x0 and b.x1 <= fbox.x1 + 1 and fbox.y0 - 1 <= b.y0 and b.y1 <= fbox.y1 + 1, (
            f"{kind}: {t.get_text()!r} runs off the figure"
        )
        boxes.append((t.get_text(), b))
    for (ta, a), (tb, b) in itertools.combinations(boxes, 2):
        assert not a.overlaps(b), f"{kind}: {ta!r} overlaps {tb!r}"


def test_block_labels_sit_inside_their_boxes(drawn):
    kind, fig = drawn
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    rects = [p.get_window_extent(renderer) for p in ax.patches if type(p).__name__ == "Rectangle"]
    blocks = [t for t in ax.texts if t.get_fontsize() == diagrams._FS_BLOCK]
    assert blocks
    for t in blocks:
        b = t.get_window_extent(renderer)
        assert any(r.x0 < b.x0 and b.x1 < r.x1 and r.y0 < b.y0 and b.y1 < r.y1 for r in rects), (
            f"{kind}: block label {t.get_text()!r} is wider than its box"
        )


def test_svg_and_png_render(drawn):
    kind, fig = drawn
    for fmt in ("svg", "png"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt)
        assert len(buf.getvalue()) > 1000, (kind, fmt)


@pytest.mark.parametrize("bad", ["figure3", "Figure1", "", None, 1, ("figure1",)])
def test_unknown_kind_is_an_invalid_parameter(bad):
    with pytest.raises(InvalidParameterError, match="unknown block diagram"):
        diagrams.block_diagram_figure(bad)


def test_junction_rejects_a_bad_sign():
    canvas = diagrams._Canvas((0.0, 1.0), (0.0, 1.0))
    with pytest.raises(InvalidParameterError):
        canvas.junction(0.5, 0.5, {"left": "*"})
    with pytest.raises(InvalidParameterError):
        canvas.junction(0.5, 0.5, {"inside": "+"})

"""Tests of dostudy.io.maps: the robustness maps draw exactly the frame they are given.

Oracles: hand-made frames with known values (stable, unstable and non-finite cells) and one
frame from :func:`dostudy.studies.hdd.robustness.robustness_map` on the outer loop alone.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.patches import Rectangle

from dostudy.errors import InvalidParameterError
from dostudy.io import maps as M

F_NOM, Z_NOM = 5930.0, 0.04
FSC = np.array([0.8, 1.0, 1.2])
ZSC = np.array([0.5, 1.0, 2.0])


def _frame(values: dict[str, np.ndarray], stable: dict[str, np.ndarray], metric="r1") -> pd.DataFrame:
    """Rows of a (3 damping x 3 frequency) grid per design; values[d][i, j] at damping i, frequency j."""
    rows = []
    for d, V in values.items():
        for i, zs in enumerate(ZSC):
            for j, fs in enumerate(FSC):
                rows.append(
                    dict(
                        design=d,
                        resonance_scale=fs,
                        damping_scale=zs,
                        resonance_hz=F_NOM * fs,
                        damping_ratio=Z_NOM * zs,
                        stable=bool(stable[d][i, j]),
                        **{metric: float(V[i, j])},
                    )
                )
    return pd.DataFrame(rows)


@pytest.fixture
def frame():
    a = np.arange(9.0).reshape(3, 3) / 10  # 0 .. 0.8
    b = a + 1.0  # 1.0 .. 1.8
    sa = np.ones((3, 3), bool)
    sb = np.ones((3, 3), bool)
    sb[0, 2] = sb[1, 2] = False
    b[0, 2] = b[1, 2] = -5.0  # values of unstable loops must not set the colour scale
    a[2, 0] = math.inf  # a stable cell with a non-finite value
    return _frame({"none": a, "proposed": b}, {"none": sa, "proposed": sb})


def _meshes(fig):
    """The heat maps of the panels (the last axes is the colour bar, which draws its own mesh)."""
    return [c for ax in fig.axes[:-1] for c in ax.collections if isinstance(c, QuadMesh)]


def _hatched(ax, hatch):
    return [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch() == hatch]


def test_panels_share_one_colour_scale_over_stable_finite_cells(frame):
    fig = M.robustness_map_figure(frame, "r1")
    panels = fig.axes[:2]
    assert len(fig.axes) == 3  # two panels and the colour bar
    meshes = _meshes(fig)
    assert len(meshes) == 2
    for m in meshes:
        assert m.norm.vmin == 0.0 and m.norm.vmax == pytest.approx(1.8)  # finite stable values only
    # the cell data, masked where unstable or non-finite
    data_none = meshes[0].get_array()
    data_prop = meshes[1].get_array()
    assert data_none.shape == (3, 3) and data_none.mask[2, 0] and data_none.count() == 8
    assert data_prop.mask[0, 2] and data_prop.mask[1, 2] and data_prop.count() == 7
    np.testing.assert_allclose(data_prop[2, 2], 1.8)
    assert [ax.get_title() for ax in panels] == ["none", "proposed"]
    assert panels[1].title.get_color() == M.DESIGN_COLOURS["proposed"]
    assert panels[0].title.get_color() == M.DESIGN_COLOURS["none"]


def test_unstable_cells_are_hatched_and_named_in_the_legend(frame):
    fig = M.robustness_map_figure(frame, "r1")
    ax_none, ax_prop = fig.axes[:2]
    assert len(_hatched(ax_prop, "xxx")) == 2 and not _hatched(ax_none, "xxx")
    cells = sorted(
        (round(p.get_x() + p.get_width() / 2), round(p.get_y() * 1e6)) for p in _hatched(ax_prop, "xxx")
    )
    assert [c[0] for c in cells] == [round(F_NOM * 1.2)] * 2  # the last frequency column
    assert len(_hatched(ax_none, "...")) == 1  # the stable, non-finite cell
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "unstable" in labels and any(lb.startswith("stable, value not finite") for lb in labels)
    assert any("nominal" in lb for lb in labels)


def test_axes_units_log_damping_and_the_nominal_star(frame):
    fig = M.robustness_map_figure(frame, "r1", layout="column")
    ax0, ax1 = fig.axes[:2]
    assert ax1.get_xlabel() == "resonance frequency [Hz]" and ax0.get_ylabel() == "damping ratio [-]"
    assert ax0.get_yscale() == "log" and ax0.get_xscale() == "linear"
    assert ax0.get_position().y0 > ax1.get_position().y0  # stacked
    for ax in (ax0, ax1):
        (star,) = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert star.get_xdata()[0] == pytest.approx(F_NOM) and star.get_ydata()[0] == pytest.approx(Z_NOM)
    lo, hi = ax0.get_ylim()
    assert lo < Z_NOM * 0.5 and hi > Z_NOM * 2 and lo * hi == pytest.approx((Z_NOM * 0.5) * (Z_NOM * 2))


def test_designs_select_and_order_the_panels(frame):
    fig = M.robustness_map_figure(frame, "r1", designs=["proposed"], title="r1 map")
    assert len(fig.axes) == 2 and fig.axes[0].get_title() == "proposed"
    assert fig._suptitle.get_text() == "r1 map"
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:4] == b"\x89PNG"


def test_the_legend_says_nothing_about_unstable_cells_when_there_are_none():
    v = np.linspace(-5, 5, 9).reshape(3, 3)
    fr = _frame({"conventional": v}, {"conventional": np.ones((3, 3), bool)}, metric="pes_improvement_pct")
    fig = M.robustness_map_figure(fr, "pes_improvement_pct")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "unstable" not in labels
    (m,) = _meshes(fig)
    assert m.norm.vcenter == 0.0  # a diverging scale centred on "no change"


def test_design_colour_by_prefix():
    assert M.design_colour("proposed (metric on total)") == M.DESIGN_COLOURS["proposed"]
    assert M.design_colour("conventional") == "#1f77b4" and M.design_colour("other") == "black"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(metric="M"), "unknown metric"),
        (dict(metric="gm_db"), "no column 'gm_db'"),
        (dict(designs=["optimal"]), "not in the frame"),
        (dict(designs=[]), "not in the frame"),
        (dict(layout="mosaic"), "layout"),
    ],
)
def test_bad_arguments_raise(frame, kwargs, match):
    kw = dict(metric="r1") | kwargs
    with pytest.raises(InvalidParameterError, match=match):
        M.robustness_map_figure(frame, **kw)


def test_bad_frames_raise(frame):
    with pytest.raises(InvalidParameterError, match="lacks column"):
        M.robustness_map_figure(frame.drop(columns="stable"), "r1")
    with pytest.raises(InvalidParameterError, match="non-empty DataFrame"):
        M.robustness_map_figure(frame.iloc[:0], "r1")
    with pytest.raises(InvalidParameterError, match="duplicate"):
        M.robustness_map_figure(pd.concat([frame, frame.iloc[:1]]), "r1")


def test_a_computed_map_renders():
    from dostudy.models.hdd import hdd_models
    from dostudy.servo.outer import outer_loop
    from dostudy.studies.hdd.robustness import DesignSpec, robustness_map

    m = hdd_models()
    C = outer_loop(m.P_n, m.P_id, crossover_hz=960.0).C
    rm = robustness_map(
        {"none": DesignSpec(C)}, resonance_scale=(0.3, 1.0), n_resonance=3, n_damping=2, reference=None
    )
    fig = M.robustness_map_figure(rm.frame, "pm_deg")
    n_unstable = int((~rm.frame.stable).sum())
    assert n_unstable >= 1 and len(_hatched(fig.axes[0], "xxx")) == n_unstable
    assert _meshes(fig)[0].get_array().count() == int(rm.frame.stable.sum())


# ---------------------------------------------------------------- trade-off and compensator maps
def _tradeoff_table():
    rows = []
    for fam in ("butterworth", "binomial"):
        for k, bw in enumerate((100.0, 300.0, 1000.0)):
            rows.append(dict(family=fam, order=2, bandwidth_hz=bw, stable=k < 2, r1=0.6 - 0.1 * k,
                             gm_db=10.0 - k, pes_change_vs_none_pct=5.0 * (k + 1)))
    return pd.DataFrame(rows)


def test_tradeoff_figure_draws_only_stable_rows_and_the_proposed_point():
    fig = M.tradeoff_figure(_tradeoff_table(), {"r1": 0.58, "gm_db": 10.6, "pes_change_vs_none_pct": 62.0})
    ax_r1, ax_gm = fig.axes[:2]
    curves = [ln for ln in ax_r1.get_lines() if ln.get_label().startswith("conventional")]
    assert len(curves) == 2
    for ln in curves:  # the unstable 1 kHz rows are left out
        assert list(ln.get_xdata()) == [5.0, 10.0]
    star = [ln for ln in ax_gm.get_lines() if ln.get_label() == "proposed DO"][0]
    assert list(star.get_xdata()) == [62.0] and list(star.get_ydata()) == [10.6]
    with pytest.raises(InvalidParameterError, match="lacks columns"):
        point = {"r1": 0.5, "gm_db": 1, "pes_change_vs_none_pct": 1}
        M.tradeoff_figure(_tradeoff_table().drop(columns="r1"), point)
    with pytest.raises(InvalidParameterError, match="finite"):
        M.tradeoff_figure(_tradeoff_table(), {"r1": math.nan, "gm_db": 1, "pes_change_vs_none_pct": 1})


def test_compensator_stability_figure_counts_the_unstable_grid_points():
    lan = pd.DataFrame(dict(stage=["grid"] * 4 + ["refine"], tau_c1=[1e4, 2e4, 1e4, 2e4, 1.5e4],
                            zeta_c1=[0.1, 0.1, 0.5, 0.5, 0.3], stable=[True, False, True, False, False]))
    fig = M.compensator_stability_figure({"demo": lan})
    ax = fig.axes[0]
    assert "2 of 4 unstable" in ax.get_title()
    offsets = [c.get_offsets() for c in ax.collections]
    assert [len(o) for o in offsets] == [2, 2]  # the refine row is not drawn
    with pytest.raises(InvalidParameterError):
        M.compensator_stability_figure({})
    with pytest.raises(InvalidParameterError, match="lacks columns"):
        M.compensator_stability_figure({"bad": lan.drop(columns="stable")})


def test_grid_layout_puts_five_designs_in_two_rows():
    vals = {f"d{k}": np.full((3, 3), 0.5) for k in range(5)}
    stab = {k: np.ones((3, 3), bool) for k in vals}
    fig = M.robustness_map_figure(_frame(vals, stab), "r1", layout="grid")
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 5  # the sixth cell of the 2 x 3 grid is removed
    rows = {round(ax.get_position().y0, 3) for ax in panels}
    assert len(rows) == 2
    fig.canvas.draw()
    # the third panel has no panel below it: its frequency ticks are labelled
    assert any(t.get_text() for t in panels[2].get_xticklabels())
    assert not any(t.get_text() for t in panels[0].get_xticklabels())

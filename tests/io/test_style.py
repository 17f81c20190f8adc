"""Tests of dostudy.io.style: the one palette, the names and titles, the legend placement.

Oracles: the fixed design colours of the issue (no DO #4d4d4d, conventional #1f77b4, proposed
#d62728), exact colour arithmetic, and the geometry of the legend box (no data point inside it).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dostudy.errors import InvalidParameterError
from dostudy.io import style as S


@pytest.mark.parametrize(
    ("name", "design"),
    [
        ("no DO", "none"), ("none", "none"), ("no_do", "none"), ("P_id C (no DO)", "none"),
        ("without DO", "none"),
        ("conventional DO (1000 Hz Q)", "conventional"), ("conventional_Q_500Hz", "conventional"),
        ("P_id_C_tot_conventional_do", "conventional"),
        ("proposed", "proposed"), ("proposed DO", "proposed"), ("P_id C_DO, proposed DO alone", "proposed"),
        ("proposed (DO-loop metric)", "proposed"), ("PROPOSED_DO", "proposed"),
        ("P_n", None), ("zeta_0.05", None), ("unstable_Pn", None), ("donor", None),
        ("proposed vs conventional", None),
    ],
)
def test_design_of(name, design):
    assert S.design_of(name) == design


def test_designs_have_their_fixed_colours():
    c = S.series_colours(["no DO", "conventional DO", "proposed DO"])
    assert c == {"no DO": "#4d4d4d", "conventional DO": "#1f77b4", "proposed DO": "#d62728"}
    assert dict(S.DESIGN_COLOURS) == {"none": "#4d4d4d", "conventional": "#1f77b4", "proposed": "#d62728"}


def test_a_variant_is_a_lighter_shade_and_the_plain_name_keeps_the_colour():
    # the variant comes first, the plain name later: the plain one still gets the design colour
    c = S.series_colours(["proposed (DO-loop metric)", "proposed"])
    assert c["proposed"] == "#d62728"
    r, g, b = S.to_rgb(c["proposed (DO-loop metric)"])
    r0, g0, b0 = S.to_rgb("#d62728")
    assert r > r0 and g > g0 and b > b0, "a lighter red"
    assert r - g > 40, "still a red"
    # without a plain name the first one keeps the design colour; all shades are distinct
    c = S.series_colours([f"conventional DO, Q {q} Hz" for q in (500, 1000, 2000, 2296, 2500, 2700)])
    assert list(c.values())[0] == "#1f77b4"
    assert len(set(c.values())) == 6


def test_other_series_never_take_a_design_colour():
    names = [f"series {k}" for k in range(len(S.OTHER_COLOURS))]
    c = S.series_colours(names)
    assert len(set(c.values())) == len(names)
    assert not set(c.values()) & set(S.DESIGN_COLOURS.values())
    assert S.series_colours(["P_n", "P_n"]) == {"P_n": S.OTHER_COLOURS[0]}


def test_shade_and_rgb():
    assert S.shade("#102030", 0.0) == "#102030"
    assert S.shade("#000000", 1.0) == "#ffffff" and S.shade("#ffffff", -1.0) == "#000000"
    assert S.shade("#d62728", 0.5) == "#eb9394"
    assert S.to_rgb("#1f77b4") == (31, 119, 180)
    with pytest.raises(InvalidParameterError):
        S.to_rgb("red")
    with pytest.raises(InvalidParameterError):
        S.shade("#000000", 1.5)


@pytest.mark.parametrize(
    ("segment", "label"),
    [
        ("magnitude_db", ("magnitude", "dB")), ("phase_deg", ("phase", "deg")),
        ("psd_db_rad2_per_hz", ("PSD", "dB re 1 rad²/Hz")), ("variance_rad2", ("variance", "rad²")),
        ("current_A", ("current", "A")), ("error_um", ("error", "µm")), ("r2_db", ("r2", "dB")),
        ("M", ("M", "")), ("output", ("output", "")), ("angle_rad", ("angle", "rad")),
    ],
)
def test_quantity_label(segment, label):
    assert S.quantity_label(segment) == label


def test_view_titles_say_what_and_unit():
    assert S.view_title(["torque_transfer/y_over_d/none/magnitude_db",
                         "torque_transfer/y_over_d/proposed/magnitude_db"]) == "torque transfer |y/d| [dB]"
    phases = ["sensitivity/u_Pin_over_d/none/phase_deg", "sensitivity/u_Pin_over_d/proposed/phase_deg"]
    assert S.view_title(phases) == "sensitivity phase of u_Pin/d [deg]"
    assert S.view_title(["plant/P_id/magnitude_db", "plant/P_n/magnitude_db"]) == "plant: magnitude [dB]"
    assert S.view_title(["pes_psd/none/psd_db_rad2_per_hz", "pes_psd/proposed/psd_db_rad2_per_hz"]) == (
        "PES PSD [dB re 1 rad²/Hz]"
    )
    assert S.view_title(["step/P_r/output"]) == "step P_r: output"
    assert S.view_title(["fig9/d/current_A", "fig9/u_Pin/none/current_A"]) == "fig9: current [A]"


def test_legend_names_are_what_differs_in_full():
    long = "conventional_Q_2296Hz_with_a_long_and_descriptive_name"
    names = S.legend_names(["s/u_over_d/none/magnitude_db", f"s/u_over_d/{long}/magnitude_db"])
    assert list(names.values()) == ["none", long]
    assert S.legend_names(["g/a/x/q", "g/b/y/q"]) == {"g/a/x/q": "a / x", "g/b/y/q": "b / y"}
    assert S.legend_names(["w/W1/m", "b/gamma/m"]) == {"w/W1/m": "w / W1", "b/gamma/m": "b / gamma"}
    assert S.legend_names(["f/d/current_A", "f/u/none/current_A"]) == {
        "f/d/current_A": "d", "f/u/none/current_A": "u / none"
    }
    assert S.legend_names(["step/P_r/output"]) == {"step/P_r/output": "P_r"}


def _inside(corner, x, y, x_range, y_range, n):
    h = min(0.55, 0.06 + 0.075 * n)
    (x0, x1), (y0, y1) = x_range, y_range
    bx = x >= x1 - 0.42 * (x1 - x0) if corner.startswith("Right") else x <= x0 + 0.42 * (x1 - x0)
    by = y > y1 - h * (y1 - y0) + 1e-9 * (y1 - y0) if corner.endswith("Top") else (
        y < y0 + h * (y1 - y0) - 1e-9 * (y1 - y0))
    return bx & by


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 6),
    shape=st.sampled_from(["rising", "falling", "hump", "noise"]),
)
def test_the_legend_box_holds_no_data(seed, n, shape):
    rng = np.random.default_rng(seed)
    x = np.linspace(1000.0, 5000.0, 300)
    u = (x - 1000.0) / 4000.0
    base = {"rising": 40 * u, "falling": -60 * u, "hump": -30 * (2 * u - 1) ** 2, "noise": 0 * u}[shape]
    curves = [(x, base + rng.normal(0, 3, x.size) + 5 * k) for k in range(n)]
    corner, (lo, hi) = S.place_legend(curves, (x[0], x[-1]), n, max_growth=np.inf)
    assert corner in S.LEGEND_CORNERS
    ys = np.concatenate([c[1] for c in curves])
    assert lo < ys.min() and hi > ys.max()
    for cx, cy in curves:
        assert not np.any(_inside(corner, cx, cy, (x[0], x[-1]), (lo, hi), n))


def test_place_legend_picks_the_free_corner_and_keeps_a_tight_range():
    x = np.linspace(0.0, 1.0, 200)
    corner, (lo, hi) = S.place_legend([(x, -x)], (0.0, 1.0), 1)  # falling: top right is free
    assert corner == "RightTop"
    assert (lo, hi) == pytest.approx((-1.05, 0.05))
    corner, _ = S.place_legend([(x, x)], (0.0, 1.0), 1)  # rising: top left is free
    assert corner == "LeftTop"
    # a 0 dB line with rounding noise is shown over the unit's least span, not blown up
    _, (lo, hi) = S.place_legend([(x, 1e-13 * np.sin(40 * x))], (0.0, 1.0), 0, min_span=S.min_span("dB"))
    assert hi - lo == pytest.approx(1.1)


def test_layout_json_round_trip_and_errors():
    v = S.ViewLayout("plant: magnitude [dB]", "log-frequency index", ("plant/P/magnitude_db",),
                     (1000.0, 5000.0), (-10.0, 3.5), "LeftTop")
    lay = S.RecordingLayout("log10_f_Hz_x1000", (v,), None, {"plant/P/magnitude_db": "P"},
                            {"plant/P/magnitude_db": "#ff7f0e"})
    back = S.RecordingLayout.from_json(lay.to_json())
    assert back == lay
    assert back.views[0].name == "plant: magnitude [dB] vs log-frequency index"
    with pytest.raises(InvalidParameterError, match="layout"):
        S.RecordingLayout.from_json('{"version": 99}')
    with pytest.raises(InvalidParameterError, match="layout"):
        S.RecordingLayout.from_json("not json")


def _views(paths):
    return [S.ViewLayout(p, "x", (p,), (0.0, 1.0), (0.0, 1.0), None) for p in paths]


def test_arrange_one_column_or_tabs_by_group():
    assert S.arrange(_views(["a/x/m", "a/x/p", "b/y/m"])) is None
    tabs = S.arrange(_views(["plant/x/m", "plant/x/p", "open_loop/y/m", "open_loop/y/p", "sens/z/m"]))
    assert tabs == (("plant", (0, 1)), ("open loop", (2, 3)), ("sens/z/m", (4,)))
    assert S.arrange(_views([f"g/{k}/m" for k in range(4)])) == tuple((f"g/{k}/m", (k,)) for k in range(4))


def test_a_big_legend_grows_the_range_at_most_by_max_growth_and_takes_the_emptiest_corner():
    x = np.linspace(0.0, 1.0, 400)
    # data fill the whole height on the left, only the lower half on the right
    curves = [(x, np.where(x < 0.5, np.sin(60 * x), -0.5 + 0.5 * np.sin(60 * x)))]
    corner, (lo, hi) = S.place_legend(curves, (0.0, 1.0), 8, box=(0.3, 0.9), max_growth=0.5)
    span = 2.0 * 1.1
    assert corner == "RightTop"
    assert hi - lo <= 1.5 * span + 1e-9


def test_legend_box_is_fixed_in_pixels():
    w1, h1 = S.legend_box(["a", "b"], 1)
    w3, h3 = S.legend_box(["a", "b"], 3)
    assert w1 == w3 and h3 > 3 * h1, "three stacked views: each plot is less than a third as high"
    assert S.legend_box(["a" * 30], 1)[0] > S.legend_box(["a"], 1)[0]
    assert max(S.legend_box([f"s{k}" for k in range(40)], 3)) <= 0.95

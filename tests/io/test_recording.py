"""Tests of dostudy.io.recording: writing Rerun recordings and reading them back.

Oracles: the library's own frequency responses (``H(j 2π f)`` evaluated by python-control),
the analytic map f -> round(1000 log10 f) (10 Hz -> 1000, 1 kHz -> 3000), and exact
round trips of the arrays written.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from dostudy.errors import InvalidParameterError, RecordingError
from dostudy.io import recording as R
from dostudy.io import style
from dostudy.models import hdd_models

FREQ = np.logspace(1, 5, 401)  # 10 Hz .. 100 kHz, 100 points per decade


@pytest.fixture(scope="module")
def models():
    return hdd_models()


# --- entity paths and the log-frequency timeline ---------------------------------------


def test_entity_path_joins_and_strips():
    assert R.entity_path("sensitivity", "u_Pin_over_d/proposed_do", "magnitude_db") == (
        "sensitivity/u_Pin_over_d/proposed_do/magnitude_db"
    )
    assert R.entity_path("/plant/P_n/") == "plant/P_n"


@pytest.mark.parametrize("bad", ["", "a//b", "u/P in", "phase(deg)", "a/é"])
def test_entity_path_rejects_bad_segments(bad):
    with pytest.raises(InvalidParameterError):
        R.entity_path(bad)


def test_log_frequency_index_analytic_points():
    assert_array_equal(R.log_frequency_index([10.0, 100.0, 1000.0, 1e5]), [1000, 2000, 3000, 5000])
    assert_array_equal(R.log_frequency_index([0.1, 1.0]), [-1000, 0])


@given(st.floats(min_value=1e-3, max_value=1e7, allow_nan=False, allow_infinity=False))
def test_index_round_trip_within_half_a_milli_decade(f):
    back = R.frequency_from_index(R.log_frequency_index([f]))[0]
    # |round(x) - x| <= 0.5 milli-decade  =>  relative error <= 10**0.0005 - 1
    assert abs(math.log10(back / f)) <= 0.0005 + 1e-12


@pytest.mark.parametrize(
    "freq",
    [[10.0, 10.0], [100.0, 10.0], [0.0, 10.0], [-1.0, 10.0], [10.0, np.nan], [], [[10.0, 20.0]]],
)
def test_log_frequency_index_rejects_bad_grids(freq):
    with pytest.raises(InvalidParameterError):
        R.log_frequency_index(freq)


def test_log_frequency_index_rejects_collisions():
    # 2000 points per decade: two neighbours round to the same milli-decade
    with pytest.raises(InvalidParameterError, match="same log-frequency index"):
        R.log_frequency_index(np.logspace(1, 2, 2001))


# --- spectra / Bode ---------------------------------------------------------------------


def test_write_bode_round_trip_matches_library(tmp_path, models):
    path = R.write_bode(
        tmp_path / "bode.rrd",
        "dostudy_test",
        "test/bode",
        {"plant/P_id": models.P_id, "plant/P_r": models.P_r},
        FREQ,
    )
    assert path.is_file()
    assert not list(tmp_path.glob(".*.tmp")), "temporary file left behind"
    rec = R.read_recording(path)
    assert rec.application_id == "dostudy_test"
    assert rec.recording_id == "test/bode"
    assert rec.has_blueprint
    assert set(rec.series) == {
        "plant/P_id/magnitude_db",
        "plant/P_id/phase_deg",
        "plant/P_r/magnitude_db",
        "plant/P_r/phase_deg",
    }
    for name, sys in (("P_id", models.P_id), ("P_r", models.P_r)):
        h = np.array([control.evalfr(sys, 2j * math.pi * f) for f in FREQ])
        mag = rec[f"plant/{name}/magnitude_db"]
        assert mag.timeline == R.LOG_FREQUENCY_TIMELINE
        assert mag.name == name
        assert_array_equal(mag.index, np.round(1000 * np.log10(FREQ)).astype(np.int64))
        assert_allclose(mag.frequency_hz, FREQ, rtol=1.2e-3, atol=0.0)
        assert_allclose(mag.values, 20 * np.log10(np.abs(h)), rtol=1e-12, atol=1e-9)
        ph = rec[f"plant/{name}/phase_deg"].values
        assert_allclose(ph, np.degrees(np.unwrap(np.angle(h))), rtol=1e-12, atol=1e-9)
    # P_r = w_n^2 / (s^2 + 2 z w_n s + w_n^2): unit DC gain, phase -> -180 deg
    assert_allclose(rec["plant/P_r/magnitude_db"].values[0], 0.0, rtol=0, atol=1e-3)
    assert_allclose(rec["plant/P_r/phase_deg"].values[-1], -180.0, rtol=0, atol=2.0)


def test_write_bode_accepts_precomputed_responses(tmp_path):
    h = 1.0 / (1.0 + 1j * FREQ / 100.0)  # first-order low pass, corner 100 Hz
    rec = R.read_recording(R.write_bode(tmp_path / "lp.rrd", "t", "lp", {"lp/H": h}, FREQ, phase=False))
    assert set(rec.series) == {"lp/H/magnitude_db"}
    corner = np.argmin(np.abs(FREQ - 100.0))
    assert_allclose(rec["lp/H/magnitude_db"].values[corner], -10 * np.log10(2), rtol=0, atol=1e-9)


def test_write_spectra_views_and_errors(tmp_path):
    spectra = {
        "psd/pes/proposed_do/psd_db": (FREQ, -np.log10(FREQ)),
        "psd/pes/conventional_do/psd_db": (FREQ, 0 * FREQ),
    }
    views = {"PES PSD [dB]": ["psd/pes/proposed_do/psd_db", "psd/pes/conventional_do/psd_db"]}
    rec = R.read_recording(R.write_spectra(tmp_path / "s.rrd", "t", "s", spectra, views=views))
    assert_allclose(rec["psd/pes/proposed_do/psd_db"].values, -np.log10(FREQ), rtol=1e-15, atol=0)
    with pytest.raises(InvalidParameterError, match="not recorded"):
        R.write_spectra(tmp_path / "v.rrd", "t", "s", spectra, views={"x": ["psd/other"]})
    with pytest.raises(InvalidParameterError, match="lengths must match"):
        R.write_spectra(tmp_path / "l.rrd", "t", "s", {"a/b": (FREQ, FREQ[:-1])})
    with pytest.raises(InvalidParameterError, match="NaN"):
        R.write_spectra(tmp_path / "n.rrd", "t", "s", {"a/b": (FREQ, np.full_like(FREQ, np.nan))})
    with pytest.raises(InvalidParameterError, match="pair"):
        R.write_spectra(tmp_path / "p.rrd", "t", "s", {"a/b": FREQ})
    assert not list(tmp_path.glob("[vlnp].rrd")), "a failed write must not leave a file"


def test_write_bode_rejects_zero_and_bad_systems(tmp_path, models):
    zero = np.ones(FREQ.size, dtype=complex)
    zero[10] = 0.0
    with pytest.raises(InvalidParameterError, match="exact zero"):
        R.write_bode(tmp_path / "z.rrd", "t", "z", {"a": zero}, FREQ)
    inf = np.ones(FREQ.size, dtype=complex)
    inf[3] = np.inf
    with pytest.raises(InvalidParameterError, match="not finite"):
        R.write_bode(tmp_path / "i.rrd", "t", "i", {"a": inf}, FREQ)
    mimo = control.ss(np.eye(2) * -1.0, np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="SISO"):
        R.write_bode(tmp_path / "m.rrd", "t", "m", {"a": mimo}, FREQ)
    with pytest.raises(InvalidParameterError, match="continuous"):
        R.write_bode(tmp_path / "d.rrd", "t", "d", {"a": control.tf([1], [1, -0.5], 1e-4)}, FREQ)
    with pytest.raises(InvalidParameterError):
        R.write_bode(tmp_path / "s.rrd", "t", "s", {"a": "not a system"}, FREQ)


@pytest.mark.parametrize(
    ("path", "app", "rid"),
    [("x.txt", "a", "r"), ("x.rrd", "", "r"), ("x.rrd", "a", " "), ("x.rrd", None, "r")],
)
def test_bad_ids_and_paths(tmp_path, path, app, rid):
    with pytest.raises(InvalidParameterError):
        R.write_spectra(tmp_path / path, app, rid, {"a/b": (FREQ, FREQ)})


def test_duplicate_entity_paths_rejected(tmp_path):
    with pytest.raises(InvalidParameterError, match="twice"):
        R.write_spectra(tmp_path / "d.rrd", "t", "d", {"a/b": (FREQ, FREQ), "/a/b/": (FREQ, FREQ)})


def test_default_views_group_by_first_and_last_segment():
    views = R.default_views(
        ["sens/a/magnitude_db", "sens/b/magnitude_db", "sens/a/phase_deg", "time/x", "solo"]
    )
    assert views == {
        "sens: magnitude_db": ["sens/a/magnitude_db", "sens/b/magnitude_db"],
        "sens: phase_deg": ["sens/a/phase_deg"],
        "time: x": ["time/x"],
        "solo": ["solo"],
    }


# --- time series ------------------------------------------------------------------------


@given(
    n=st.integers(min_value=1, max_value=400),
    dt=st.floats(min_value=1e-6, max_value=1e-2),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
)
def test_time_series_round_trip(tmp_path_factory, n, dt, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    y = rng.standard_normal(n)
    path = tmp_path_factory.mktemp("ts") / "ts.rrd"
    rec = R.read_recording(R.write_time_series(path, "t", "ts", {"resp/y_nm": (t, y)}))
    s = rec["resp/y_nm"]
    assert s.timeline == R.TIME_TIMELINE
    assert_allclose(s.index, t, rtol=0, atol=1e-9)  # stored as integer nanoseconds
    assert_array_equal(s.values, y)


def test_time_series_rejects_bad_times(tmp_path):
    with pytest.raises(InvalidParameterError, match="increasing"):
        R.write_time_series(tmp_path / "a.rrd", "t", "a", {"x/y": ([0.0, 0.0], [1.0, 2.0])})
    with pytest.raises(InvalidParameterError, match=">= 0"):
        R.write_time_series(tmp_path / "b.rrd", "t", "b", {"x/y": ([-1.0, 0.0], [1.0, 2.0])})
    with pytest.raises(InvalidParameterError, match="2 values for 3"):
        R.write_time_series(tmp_path / "c.rrd", "t", "c", {"x/y": ([0.0, 1.0, 2.0], [1.0, 2.0])})


def test_spectrum_frequency_of_time_series_is_an_error(tmp_path):
    rec = R.read_recording(
        R.write_time_series(tmp_path / "t.rrd", "t", "t", {"x/y": ([0.0, 1.0], [1.0, 2.0])})
    )
    with pytest.raises(RecordingError, match="not a spectrum"):
        _ = rec["x/y"].frequency_hz
    with pytest.raises(RecordingError, match="holds"):
        rec["nope"]


# --- reader errors ------------------------------------------------------------------------


def test_read_recording_errors(tmp_path):
    with pytest.raises(RecordingError, match="does not exist"):
        R.read_recording(tmp_path / "missing.rrd")
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"this is not a rerun file" * 10)
    with pytest.raises(RecordingError):
        R.read_recording(junk)


# --- colours, names, titles and layout (dostudy.io.style) ---------------------------------


def _blueprint_views(path):
    """``{view name: {"contents", "legend_visible", "corner", "y_range"}}`` and the container kinds,
    read from the blueprint stored in a recording (what the viewer shows)."""
    import rerun.chunk as rrc

    reader = rrc.RrdReader(path)
    by_view: dict[str, dict] = {}
    kinds = []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        cols = batch.schema.names
        ep = chunk.entity_path.strip("/")
        if ep.startswith("container/") and "ContainerBlueprint:container_kind" in cols:
            kinds.append(batch.column("ContainerBlueprint:container_kind").to_pylist()[-1][0])
        if not ep.startswith("view/"):
            continue
        view = ep.split("/")[1]
        d = by_view.setdefault(view, {})
        for col, key in (("ViewBlueprint:display_name", "name"), ("ViewContents:query", "contents"),
                         ("PlotLegend:visible", "legend_visible"), ("PlotLegend:corner", "corner"),
                         ("ScalarAxis:range", "y_range")):
            if col in cols:
                val = batch.column(col).to_pylist()[-1]
                d[key] = val if key == "contents" else val[0]
    return {d.pop("name"): d for d in by_view.values()}, kinds


def _design_spectra():
    f = FREQ
    u = np.log10(f)
    return {
        "sensitivity/u_Pin_over_d/none/magnitude_db": (f, 10 * u - 40),
        "sensitivity/u_Pin_over_d/conventional/magnitude_db": (f, 10 * u - 42),
        "sensitivity/u_Pin_over_d/proposed/magnitude_db": (f, 10 * u - 44),
        "open_loop/P_id_C_tot_proposed_do/magnitude_db": (f, -20 * u + 60),
        "open_loop/P_id_C_DO_proposed_do/magnitude_db": (f, -20 * u + 50),
        "open_loop/P_id_C/magnitude_db": (f, -20 * u + 40),
    }


def test_designs_get_their_colours_and_names_say_what_differs(tmp_path):
    rec = R.read_recording(R.write_spectra(tmp_path / "d.rrd", "t", "d", _design_spectra()))
    colour = {ep: s.colour for ep, s in rec.series.items()}
    assert colour["sensitivity/u_Pin_over_d/none/magnitude_db"] == "#4d4d4d"
    assert colour["sensitivity/u_Pin_over_d/conventional/magnitude_db"] == "#1f77b4"
    assert colour["sensitivity/u_Pin_over_d/proposed/magnitude_db"] == "#d62728"
    # in the open-loop view the first proposed reading keeps red, the second is a lighter red;
    # the loop without a design word takes a colour that means no design
    assert colour["open_loop/P_id_C_tot_proposed_do/magnitude_db"] == "#d62728"
    assert colour["open_loop/P_id_C_DO_proposed_do/magnitude_db"] == style.series_colours(
        ["proposed", "proposed (variant)"])["proposed (variant)"]
    assert colour["open_loop/P_id_C/magnitude_db"] not in style.DESIGN_COLOURS.values()
    assert rec["sensitivity/u_Pin_over_d/proposed/magnitude_db"].name == "proposed"
    assert rec["open_loop/P_id_C_DO_proposed_do/magnitude_db"].name == "P_id_C_DO_proposed_do"
    assert rec.layout_stored and rec.layout.colours == colour


def test_blueprint_titles_legends_and_ranges_are_the_stored_layout(tmp_path):
    path = R.write_spectra(tmp_path / "b.rrd", "t", "b", _design_spectra())
    rec = R.read_recording(path)
    views, kinds = _blueprint_views(path)
    assert set(views) == {
        "sensitivity |u_Pin/d| [dB] vs log-frequency index",
        "open loop: magnitude [dB] vs log-frequency index",
    }
    assert kinds == [3], "two views stacked in one column (Vertical), no grid"
    corners = {c: k + 1 for k, c in enumerate(("LeftTop", "RightTop", "LeftBottom", "RightBottom"))}
    for v in rec.layout.views:
        bp = views[v.name]
        assert bp["contents"] == [f"+ /{m}" for m in v.members]
        assert bp["legend_visible"] is True and bp["corner"] == corners[v.legend]
        assert_allclose(bp["y_range"], v.y_range, rtol=1e-12, atol=0)
        data = np.concatenate([rec[m].values for m in v.members])
        assert v.y_range[0] < data.min() and v.y_range[1] > data.max()
    # rising sensitivities leave the top left free, falling loops the top right
    assert {v.title: v.legend for v in rec.layout.views} == {
        "sensitivity |u_Pin/d| [dB]": "LeftTop", "open loop: magnitude [dB]": "RightTop"}


def test_many_views_go_to_tabs_and_a_lone_named_series_has_no_legend(tmp_path, models):
    path = R.write_bode(tmp_path / "t.rrd", "t", "t",
                        {"plant/P_id": models.P_id, "plant/P_n": models.P_n, "open_loop/L": models.P_r}, FREQ)
    rec = R.read_recording(path)
    assert rec.layout.tabs == (("plant", (0, 1)), ("open loop", (2, 3)))
    views, kinds = _blueprint_views(path)
    assert sorted(kinds) == [1, 3, 3], "tabs of two columns"
    alone = views["open loop |L| [dB] vs log-frequency index"]
    assert alone["legend_visible"] is False


def test_given_view_titles_get_the_axis_and_time_series_say_seconds(tmp_path):
    spectra = {"a/x/magnitude_db": (FREQ, 0 * FREQ), "b/y/magnitude_db": (FREQ, 1 + 0 * FREQ)}
    rec = R.read_recording(R.write_spectra(tmp_path / "v.rrd", "t", "v", spectra,
                                           views={"both bounds [dB]": list(spectra)}))
    (view,) = rec.layout.views
    assert view.name == "both bounds [dB] vs log-frequency index"
    assert [rec.layout.names[m] for m in view.members] == ["a / x", "b / y"]
    t = np.linspace(0.0, 1.0, 11)
    ts = R.write_time_series(tmp_path / "ts.rrd", "t", "ts", {"resp/y/none/position_rad": (t, t)})
    rec = R.read_recording(ts)
    assert rec.layout.views[0].name == "resp y none: position [rad] vs time [s]"


def test_a_recording_without_a_stored_layout_gets_the_default_one(tmp_path):
    import rerun as rr

    path = tmp_path / "old.rrd"
    stream = rr.RecordingStream("t", recording_id="old")
    stream.save(path)
    idx = R.log_frequency_index(FREQ)
    for name, rgb in (("none", (1, 2, 3)), ("proposed", (4, 5, 6))):
        ep = f"g/{name}/magnitude_db"
        stream.log(ep, rr.SeriesLines(names=f"old {name}", colors=[rgb]), static=True)
        stream.send_columns(ep, indexes=[rr.TimeColumn(R.LOG_FREQUENCY_TIMELINE, sequence=idx)],
                            columns=rr.Scalars.columns(scalars=np.zeros(idx.size)))
    stream.disconnect()
    rec = R.read_recording(path)
    assert not rec.layout_stored
    assert [v.title for v in rec.layout.views] == ["g: magnitude [dB]"]
    # what the file says is kept: its names and colours, not today's rules
    assert rec.layout.names == {"g/none/magnitude_db": "old none", "g/proposed/magnitude_db": "old proposed"}
    assert rec.layout.colours == {"g/none/magnitude_db": "#010203", "g/proposed/magnitude_db": "#040506"}

"""Tests of dostudy.io.plotting: the figures draw exactly the data they are given.

Oracles: python-control's ``evalfr`` for the plotted frequency responses, the circle
definitions of Section 3.3 (r1 about (-1, 0), r2 about (0, 0)), and the input arrays.
"""

from __future__ import annotations

import io
import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.io import plotting as P
from dostudy.io import style
from dostudy.models import hdd_models

FREQ = np.logspace(1, 5, 301)


@pytest.fixture(scope="module")
def models():
    return hdd_models()


def _evalfr(sys, f):
    return np.array([control.evalfr(sys, 2j * math.pi * fk) for fk in f])


def test_bode_figure_draws_magnitude_and_phase(models):
    fig = P.bode_figure({"P_id": models.P_id, "P_n": models.P_n}, FREQ, title="HDD")
    ax_m, ax_p = fig.axes
    assert ax_m.get_xscale() == "log" and ax_p.get_xscale() == "log"
    assert "[dB]" in ax_m.get_ylabel() and "[deg]" in ax_p.get_ylabel() and "[Hz]" in ax_p.get_xlabel()
    assert [ln.get_label() for ln in ax_m.get_lines()] == ["P_id", "P_n"]
    h = _evalfr(models.P_id, FREQ)
    x, y = ax_m.get_lines()[0].get_data()
    assert_allclose(x, FREQ, rtol=0, atol=0)
    assert_allclose(y, 20 * np.log10(np.abs(h)), rtol=1e-12, atol=1e-9)
    assert_allclose(
        ax_p.get_lines()[0].get_ydata(), np.degrees(np.unwrap(np.angle(h))), rtol=1e-12, atol=1e-9
    )
    assert fig.get_suptitle() == "HDD"
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    assert buf.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bode_figure_magnitude_only_with_bounds(models):
    bound = -40.0 * np.ones_like(FREQ)
    fig = P.bode_figure({"P_r": models.P_r}, FREQ, phase=False, bounds={"|W1^-1|": (FREQ, bound)})
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["P_r", "|W1^-1|"]
    assert lines[1].get_linestyle() == "--"
    assert_allclose(lines[1].get_ydata(), bound, rtol=0, atol=0)


def test_bode_figure_rejects_bad_input(models):
    mimo = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="SISO"):
        P.bode_figure({"M": mimo}, FREQ)
    with pytest.raises(InvalidParameterError):
        P.bode_figure({}, FREQ)
    with pytest.raises(InvalidParameterError, match="increasing"):
        P.bode_figure({"P": models.P_n}, FREQ[::-1])
    with pytest.raises(InvalidParameterError, match="does not match"):
        P.bode_figure({"h": np.ones(3)}, FREQ)
    with pytest.raises(InvalidParameterError, match="exact zero"):
        P.bode_figure({"h": np.zeros(FREQ.size)}, FREQ)


@settings(max_examples=20, deadline=None)
@given(
    r1=st.floats(min_value=1e-3, max_value=10.0),
    r2=st.floats(min_value=1e-3, max_value=10.0),
)
def test_nyquist_circles_have_the_given_radii(r1, r2):
    loop = control.tf([2.0], [1.0, 1.0, 0.0])  # an integrator loop, finite on the grid
    fig = P.nyquist_figure({"L": loop}, FREQ[:50], r1=r1, r2=r2)
    (ax,) = fig.axes
    circles = {p.get_label().split(" ")[0]: p for p in ax.patches}
    assert set(circles) == {"r1", "r2"}
    assert_allclose(circles["r1"].center, (-1.0, 0.0), rtol=0, atol=0)
    assert_allclose(circles["r1"].get_radius(), r1, rtol=1e-15, atol=0)
    assert_allclose(circles["r2"].center, (0.0, 0.0), rtol=0, atol=0)
    assert_allclose(circles["r2"].get_radius(), r2, rtol=1e-15, atol=0)


def test_nyquist_draws_the_loop_and_markers(models):
    loop = models.P_r
    h = _evalfr(loop, FREQ)
    fig = P.nyquist_figure({"P_r": loop}, FREQ, markers={"w_c": h[100]}, mirror=True, limits=(-3, 3, -3, 3))
    (ax,) = fig.axes
    line = ax.get_lines()[0]
    assert_allclose(line.get_xdata(), h.real, rtol=1e-12, atol=1e-12)
    assert_allclose(line.get_ydata(), h.imag, rtol=1e-12, atol=1e-12)
    mirror = ax.get_lines()[1]
    assert_allclose(mirror.get_ydata(), -h.imag, rtol=1e-12, atol=1e-12)
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert "w_c" in labels and "(−1, 0)" in labels
    assert ax.get_xlim() == (-3.0, 3.0)


@pytest.mark.parametrize("radius", [0.0, -1.0, np.inf, np.nan])
def test_nyquist_rejects_bad_radius(radius):
    with pytest.raises(InvalidParameterError, match="radius"):
        P.nyquist_figure({"L": np.ones(FREQ.size)}, FREQ, r1=radius)


def test_nyquist_rejects_bad_limits():
    with pytest.raises(InvalidParameterError, match="limits"):
        P.nyquist_figure({"L": np.ones(FREQ.size)}, FREQ, limits=(1, -1, 0, 1))


def test_time_response_figure_panels_and_units():
    t = np.linspace(0, 0.01, 101)
    fig = P.time_response_figure(
        {"PES [nm]": {"a": (t, np.sin(t)), "b": (t, np.cos(t))}, "u [V]": {"a": (t, t)}}, time_unit="ms"
    )
    ax1, ax2 = fig.axes
    assert ax1.get_ylabel() == "PES [nm]" and ax2.get_xlabel() == "time [ms]"
    assert_allclose(ax1.get_lines()[1].get_xdata(), 1e3 * t, rtol=1e-15, atol=0)
    assert_allclose(ax1.get_lines()[1].get_ydata(), np.cos(t), rtol=0, atol=0)
    with pytest.raises(InvalidParameterError, match="time_unit"):
        P.time_response_figure({"y": {"a": (t, t)}}, time_unit="h")
    with pytest.raises(InvalidParameterError, match="values for"):
        P.time_response_figure({"y": {"a": (t, t[:-1])}})


def test_psd_figure_log_axes_and_accumulated():
    psd = 1.0 / FREQ
    acc = np.sqrt(np.cumsum(psd))
    fig = P.psd_figure(FREQ, {"proposed": psd}, accumulated={"proposed": acc})
    ax1, ax2 = fig.axes
    assert ax1.get_yscale() == "log" and ax1.get_xscale() == "log"
    assert_allclose(ax1.get_lines()[0].get_ydata(), psd, rtol=0, atol=0)
    assert_allclose(ax2.get_lines()[0].get_ydata(), acc, rtol=0, atol=0)
    with pytest.raises(InvalidParameterError, match="> 0"):
        P.psd_figure(FREQ, {"db": 10 * np.log10(psd)})
    with pytest.raises(InvalidParameterError, match="values for"):
        P.psd_figure(FREQ, {"p": psd[:-1]})


def test_magnitude_figure_styles():
    fig = P.magnitude_figure({"W1": (FREQ, -20 * np.log10(FREQ))}, styles={"W1": {"linestyle": ":"}})
    (ax,) = fig.axes
    assert ax.get_lines()[0].get_linestyle() == ":"
    assert ax.get_xlim() == (FREQ[0], FREQ[-1])
    with pytest.raises(InvalidParameterError, match="pair"):
        P.magnitude_figure({"W1": FREQ})


def test_nyquist_with_limits_keeps_them_without_matplotlib_complaints(caplog):
    # Regression: adjustable="datalim" with fixed limits made matplotlib log "Ignoring fixed x limits"
    # on stderr (which breaks a -W book build) and silently moved the limits.
    import logging

    import control
    import numpy as np

    from dostudy.io import plotting

    caplog.set_level(logging.WARNING)
    fig = plotting.nyquist_figure({"L": 5 * control.tf([1], [1, 1, 1])}, np.logspace(-2, 2, 200),
                                  limits=(-3.0, 1.0, -2.0, 2.0))
    fig.canvas.draw()
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.get_xlim(), (-3.0, 1.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ax.get_ylim(), (-2.0, 2.0), rtol=0, atol=1e-12)
    assert not [r for r in caplog.records if "Ignoring fixed" in r.getMessage()]


# --- colours per design and the still image of a recording --------------------------------


def test_figures_colour_series_by_design():
    from matplotlib.colors import to_hex

    t = np.linspace(0, 0.01, 51)
    one = np.ones(FREQ.size, dtype=complex)
    fig = P.bode_figure({"no DO": one, "conventional DO (1000 Hz Q)": 2 * one, "proposed DO": 3 * one,
                         "P_id C_DO, proposed DO alone": 4 * one, "P_n": 5 * one}, FREQ, phase=False)
    got = {ln.get_label(): to_hex(ln.get_color()) for ln in fig.axes[0].get_lines()}
    assert got["no DO"] == "#4d4d4d" and got["conventional DO (1000 Hz Q)"] == "#1f77b4"
    assert got["proposed DO"] == "#d62728"
    assert got["P_id C_DO, proposed DO alone"] == style.series_colours(
        ["proposed DO", "P_id C_DO, proposed DO alone"])["P_id C_DO, proposed DO alone"]
    assert got["P_n"] not in style.DESIGN_COLOURS.values()
    fig = P.time_response_figure({"u [A]": {"proposed DO": (t, t)},
                                  "y [rad]": {"no DO": (t, t), "proposed DO": (t, t)}})
    assert {to_hex(ln.get_color()) for ax in fig.axes for ln in ax.get_lines()
            if ln.get_label() == "proposed DO"} == {"#d62728"}
    fig = P.psd_figure(FREQ, {"conventional": 1 / FREQ}, accumulated={"conventional": FREQ})
    assert {to_hex(ax.get_lines()[0].get_color()) for ax in fig.axes} == {"#1f77b4"}
    # an explicit colour wins
    fig = P.magnitude_figure({"proposed": (FREQ, FREQ)}, styles={"proposed": {"color": "#123456"}})
    assert to_hex(fig.axes[0].get_lines()[0].get_color()) == "#123456"


def test_recording_figure_draws_the_recorded_data_as_laid_out(tmp_path):
    from matplotlib.colors import to_hex

    from dostudy.io import recording as R

    spectra = {f"sensitivity/u_over_d/{k}/magnitude_db": (FREQ, np.log10(FREQ) * (j + 1))
               for j, k in enumerate(("none", "conventional", "proposed"))}
    rec = R.read_recording(R.write_spectra(tmp_path / "s.rrd", "t", "s", spectra))
    fig = P.recording_figure(rec)
    (ax,) = fig.axes
    (view,) = rec.layout.views
    assert ax.get_title() == view.title == "sensitivity |u_over_d| [dB]".replace("u_over_d", "u/d")
    assert ax.get_xscale() == "log" and ax.get_xlabel() == "frequency [Hz]"
    assert_allclose(ax.get_ylim(), view.y_range, rtol=1e-12, atol=0)
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["none", "conventional", "proposed"]
    for ln, m in zip(lines, view.members, strict=True):
        assert_allclose(ln.get_xdata(), rec[m].frequency_hz, rtol=0, atol=0)
        assert_allclose(ln.get_ydata(), rec[m].values, rtol=0, atol=0)
        assert to_hex(ln.get_color()) == rec[m].colour
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["none", "conventional", "proposed"]
    # a time series: seconds on a linear axis; tabs become rows
    t = np.linspace(0.0, 0.5, 21)
    ts = R.read_recording(R.write_time_series(tmp_path / "t.rrd", "t", "t", {"r/y/none/pos_rad": (t, t)}))
    (ax,) = P.recording_figure(ts).axes
    assert ax.get_xlabel() == "time [s]" and ax.get_xscale() == "linear"
    assert_allclose(ax.get_lines()[0].get_xdata(), t, rtol=0, atol=1e-9)
    assert ax.get_legend() is None, "one series named by the title: no legend"


def test_recording_figure_tabs_become_rows(tmp_path, models):
    from dostudy.io import recording as R

    rec = R.read_recording(R.write_bode(tmp_path / "b.rrd", "t", "b",
                                        {"plant/P_id": models.P_id, "open_loop/L": models.P_r}, FREQ))
    fig = P.recording_figure(rec)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in shown] == [v.title for v in rec.layout.views]
    assert len(fig.axes) == 4 and rec.layout.tabs is not None
    with pytest.raises(InvalidParameterError, match="layout"):
        P.recording_figure(object())


def test_magnitude_figure_xlabel_names_the_quantity():
    import numpy as np

    from dostudy.io import plotting

    f = np.geomspace(1e3, 1e5, 10)
    fig = plotting.magnitude_figure({"r1": (f, np.ones_like(f))}, xlabel="compensator τ/2π [Hz]")
    assert fig.axes[0].get_xlabel() == "compensator τ/2π [Hz]"
    assert plotting.magnitude_figure({"r1": (f, f)}).axes[0].get_xlabel() == "frequency [Hz]"

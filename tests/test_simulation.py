"""Tests of dostudy.simulation: exact discretization, fast filters, disturbances."""

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy import simulation
from dostudy.do import conventional_do
from dostudy.errors import InvalidParameterError, ModelError
from dostudy.lti.sections import unit_circle_response
from dostudy.models import hdd_models
from dostudy.servo import outer_loop, servo_loop
from dostudy.studies.hdd import CONFIG, welch_psd

FS = 10_000.0


@pytest.fixture(scope="module")
def hdd_loops():
    m = hdd_models()
    outer = outer_loop(m.P_n, m.P_id)
    do = conventional_do(m.P_n, bandwidth_hz=1000.0)
    return {
        "none": servo_loop(m.P_id, outer.C),
        "conventional": servo_loop(m.P_id, outer.C, do),
    }


@pytest.mark.parametrize("method", ["schur", "sos", "loop"])
def test_first_order_step_analytic(method):
    # G = a/(s+a), unit step (exactly held by ZOH): y(kT) = 1 - exp(-a k T)
    a = 2 * math.pi * 50.0
    t = np.arange(2000) / FS
    y = simulation.simulate(control.ss(control.tf([a], [1, a])), np.ones(t.size), FS, method=method)
    (out,) = y.values()
    assert_allclose(out, 1 - np.exp(-a * t), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", ["schur", "sos"])
def test_second_order_step_analytic(method):
    # G = wn^2/(s^2 + 2 z wn s + wn^2), underdamped step response in closed form
    wn, z = 2 * math.pi * 200.0, 0.1
    wd = wn * math.sqrt(1 - z**2)
    t = np.arange(4000) / FS
    y = simulation.simulate(control.tf([wn**2], [1, 2 * z * wn, wn**2]), np.ones(t.size), FS, method=method)
    (out,) = y.values()
    expected = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z**2) * np.sin(wd * t))
    assert_allclose(out, expected, rtol=1e-8, atol=1e-10)


def test_foh_ramp_analytic():
    # integrator-like first-order lag driven by a ramp: FOH is exact for a ramp input
    a = 300.0
    t = np.arange(1500) / FS
    u = t.copy()
    (out,) = simulation.simulate(control.tf([a], [1, a]), u, FS, hold="foh").values()
    expected = t - (1 - np.exp(-a * t)) / a
    assert_allclose(out, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", ["none", "conventional"])
def test_against_forced_response(hdd_loops, name):
    # python-control interpolates the input linearly: compare with hold="foh"
    cl = hdd_loops[name]
    fs = CONFIG.fs_hz  # the study's 200 kHz
    d = simulation.random_disturbance(5000, fs, seed=1)
    t = np.arange(d.size) / fs
    ours = simulation.simulate(cl.sys, d, fs, hold="foh", outputs=["y", "u_Pin"])
    for out in ("y", "u_Pin"):
        ref = control.forced_response(cl.transfer(out), t, d).outputs
        scale = np.max(np.abs(ref))
        assert_allclose(ours[out] / scale, ref / scale, rtol=1e-7, atol=1e-8)


def test_schur_matches_loop_on_hdd(hdd_loops):
    cl = hdd_loops["conventional"]
    fs = CONFIG.fs_hz  # the study's 200 kHz
    d = simulation.fig9_disturbance(np.arange(3000) / fs)
    a = simulation.simulate(cl.sys, d, fs, method="schur", outputs=["y"])["y"]
    b = simulation.simulate(cl.sys, d, fs, method="loop", outputs=["y"])["y"]
    scale = np.max(np.abs(b))
    assert_allclose(a / scale, b / scale, rtol=1e-8, atol=1e-9)


def test_sinusoid_steady_state_gain():
    # after the transient, the response to a sine has the amplitude of the ZOH-equivalent |G_d(e^{jwT})|
    G = control.tf([1.0e4], [1, 140, 1.0e4])
    f0 = 37.0
    t = np.arange(40_000) / FS
    (y,) = simulation.simulate(G, np.sin(2 * math.pi * f0 * t), FS).values()
    d = simulation.discretize(control.ss(G), FS)
    z = np.exp(2j * math.pi * f0 / FS)
    h = unit_circle_response(*(np.asarray(x, dtype=float) for x in (d.A, d.B, d.C, d.D)), np.array([z]))[0]
    tail = y[-int(FS / f0) * 10 :]
    assert_allclose(np.max(np.abs(tail)), abs(h), rtol=2e-3, atol=0)


def test_discretize_zoh_matches_control_c2d():
    G = control.ss(control.tf([3, 1], [1, 4, 20]))
    ours = simulation.discretize(G, FS)
    ref = control.c2d(G, 1 / FS, method="zoh")
    z = np.exp(2j * math.pi * np.array([1.0, 50.0, 900.0]) / FS)
    h1 = unit_circle_response(*(np.asarray(x, dtype=float) for x in (ours.A, ours.B, ours.C, ours.D)), z)
    h2 = unit_circle_response(*(np.asarray(x, dtype=float) for x in (ref.A, ref.B, ref.C, ref.D)), z)
    assert_allclose(h1, h2, rtol=1e-10, atol=1e-14)


@given(a=st.floats(min_value=1.0, max_value=5000.0), k=st.floats(min_value=-10.0, max_value=10.0))
def test_linearity_property(a, k):
    G = control.tf([a], [1, a])
    u = simulation.random_disturbance(500, FS, seed=3)
    (y1,) = simulation.simulate(G, u, FS).values()
    (y2,) = simulation.simulate(G, k * u, FS).values()
    assert_allclose(y2, k * y1, rtol=1e-9, atol=1e-12)


def test_white_noise_psd_flat_with_right_level():
    fs = 50_000.0
    x = simulation.random_disturbance(2**20, fs, std=2.0, seed=7)
    f, p = welch_psd(x, fs, nperseg=2**12)
    level = 2 * 2.0**2 / fs  # one-sided PSD of white noise
    inner = p[1:-1]  # DC and Nyquist bins carry half the density
    assert_allclose(np.mean(inner), level, rtol=0.01, atol=0)
    # flat: the PSD averaged over 8 sub-bands is the same in every band
    bands = np.array_split(inner, 8)
    assert_allclose([b.mean() for b in bands], level, rtol=0.03, atol=0)


@pytest.mark.parametrize("kind", ["pink", "band_limited"])
def test_shaped_noise_psd(kind):
    fs = 50_000.0
    x = simulation.random_disturbance(2**20, fs, kind=kind, seed=11)
    f, p = welch_psd(x, fs, nperseg=2**12)
    expected = 2 / fs * simulation.disturbance_shape(f, kind)
    sel = (f > 50) & (f < 20_000) & (expected > 1e-3 * expected.max())
    ratio = p[sel] / expected[sel]
    assert_allclose(np.mean(ratio), 1.0, rtol=0.03, atol=0)


def test_seeded_noise_reproducible():
    a = simulation.random_disturbance(100, FS, seed=5)
    b = simulation.random_disturbance(100, FS, seed=5)
    c = simulation.random_disturbance(100, FS, seed=6)
    assert_allclose(a, b, rtol=0, atol=0)
    assert not np.allclose(a, c)


def test_fig9_disturbance_values():
    t = np.array([0.0, 1 / 200.0, 1 / 4000.0])
    expected = [
        0.0,
        math.sin(math.pi / 2) + 0.5 * math.sin(5 * math.pi) + 0.3 * math.sin(10 * math.pi),
        math.sin(2 * math.pi * 50 / 4000) + 0.5 * math.sin(2 * math.pi * 500 / 4000) + 0.3,
    ]
    assert_allclose(simulation.fig9_disturbance(t), expected, rtol=1e-12, atol=1e-12)


def test_bad_input():
    G = control.tf([1], [1, 1])
    with pytest.raises(InvalidParameterError, match="fs_hz"):
        simulation.discretize(G, 0.0)
    with pytest.raises(InvalidParameterError, match="hold"):
        simulation.discretize(G, FS, hold="cubic")
    with pytest.raises(InvalidParameterError, match="method"):
        simulation.simulate(G, np.ones(10), FS, method="euler")
    with pytest.raises(InvalidParameterError, match="NaN"):
        simulation.simulate(G, np.array([1.0, np.nan, 0.0]), FS)
    with pytest.raises(InvalidParameterError, match="unknown output"):
        simulation.simulate(G, np.ones(10), FS, outputs=["z"])
    with pytest.raises(ModelError, match="continuous-time"):
        simulation.simulate(control.tf([1], [1, 0.5], 0.1), np.ones(10), FS)
    with pytest.raises(ModelError, match="single-input"):
        simulation.simulate(control.ss(-np.eye(2), np.eye(2), np.eye(2), 0), np.ones(10), FS)
    with pytest.raises(InvalidParameterError, match="'sos' starts from a zero"):
        simulation.simulate(G, np.ones(10), FS, hold="foh", method="sos")
    with pytest.raises(InvalidParameterError, match="disturbance kind"):
        simulation.random_disturbance(10, FS, kind="brown", seed=0)
    with pytest.raises(InvalidParameterError, match="n must be"):
        simulation.random_disturbance(1, FS, seed=0)
    with pytest.raises(InvalidParameterError, match="samples"):
        simulation.time_vector(1e-9, FS)
    with pytest.raises(InvalidParameterError, match="fs_hz"):
        simulation.random_disturbance(10, 0.0, seed=0)

"""Tests of dostudy.models.nss: the NSS HDD benchmark plants (versions 2 and 1)."""

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.models import PACKAGE_DATA, load_nss_parameters, nss_loop_gains, nss_plants

TP = 2.54e-7  # track pitch [m], ``data/nss_hdd_benchmark.md`` sec. 1
MASS = 1e-3  # [kg]


def mode_sum(w, fn, zeta, g, kf):
    """The benchmark's plant written out directly: Kp sum g / (s^2 + 2 zeta w s + w^2) at s = j w."""
    s = 1j * np.asarray(w)[:, None]
    wn = 2 * math.pi * np.asarray(fn)
    return kf / (MASS * TP) * np.sum(np.asarray(g) / (s**2 + 2 * np.asarray(zeta) * wn * s + wn**2), axis=1)


def freqresp(sys, w):
    return np.array([complex(sys(1j * wi)) for wi in w])


W = 2 * math.pi * np.logspace(1, 4.5, 120)  # 10 Hz .. 31.6 kHz [rad/s]


@pytest.fixture(scope="module")
def v2():
    return nss_plants(2)


@pytest.fixture(scope="module")
def v1():
    return nss_plants(1)


def test_dc_gain_of_the_nominal_model(v2):
    kp = 1.0 / (MASS * TP)
    expected = kp / (2 * math.pi * 90.0) ** 2
    assert_allclose(expected, 1.231e4, rtol=1e-3)  # the benchmark reading's rounded value (sec. 2)
    assert_allclose(complex(v2.P_n(0)).real, expected, rtol=1e-12, atol=0)
    assert v2.P_n.nstates == 2 and v2.P_f.nstates == 14


def test_counts_and_order(v2, v1):
    assert len(v2.P_pert) == 18 and len(v1.P_pert) == 10
    # c fastest, then b, then a: ii = 6 (a - 1) + 2 (b - 1) + c
    for ii, (a, b, c) in enumerate(v2.pert_idx, start=1):
        assert ii == 6 * (a - 1) + 2 * (b - 1) + c
    assert v2.pert_idx[:3] == ((1, 1, 1), (1, 1, 2), (1, 2, 1)) and v2.pert_idx[-1] == (3, 3, 2)
    assert all(b == 1 for _, b, _ in v1.pert_idx) and v1.pert_idx[-1] == (5, 1, 2)


def test_model_1_is_the_full_order_nominal(v2, v1):
    for pl in (v2, v1):
        assert_allclose(freqresp(pl.P_pert[0], W), freqresp(pl.P_f, W), rtol=1e-13, atol=0)


def test_full_order_model_against_the_written_out_sum(v2):
    fn = [90, 3000, 4100, 5000, 7000, 12300, 16400]
    zeta = [0.5, 0.01, 0.03, 0.01, 0.01, 0.005, 0.005]
    g = [1.0, -0.01, -1.0, 0.3, -1.0, 1.0, -1.0]
    assert_allclose(freqresp(v2.P_f, W), mode_sum(W, fn, zeta, g, 1.0), rtol=1e-9, atol=0)


def test_poles_of_the_full_order_model_at_the_mode_frequencies(v2):
    fn = np.array([90, 3000, 4100, 5000, 7000, 12300, 16400.0])
    zeta = np.array([0.5, 0.01, 0.03, 0.01, 0.01, 0.005, 0.005])
    p = v2.P_f.poles()
    p = np.sort(p[p.imag > 0])
    wn = 2 * math.pi * fn
    expected = np.sort(-zeta * wn + 1j * wn * np.sqrt(1 - zeta**2))
    assert_allclose(np.sort(np.abs(p)), np.sort(wn), rtol=1e-10)
    assert_allclose(p, expected, rtol=1e-10)


@pytest.mark.parametrize("a, rows", [
    (2, [90, 3030, 4202.5, 5025, 7035, 12361.5, 16482]),
    (3, [90, 2940, 3895, 4900, 6860, 12054, 16072]),
])
def test_frequency_rows(v2, a, rows):
    ii = 6 * (a - 1) + 1  # b = c = 1
    p = v2.P_pert[ii - 1].poles()
    wn = np.sort(np.abs(p[p.imag > 0]))
    assert_allclose(wn / (2 * math.pi), np.sort(rows), rtol=1e-10)
    fn, _, _ = v2.params.modes(a, 1, 1)
    assert_allclose(fn, rows, rtol=1e-12)


@pytest.mark.parametrize("b, zeta567", [(2, [0.005, 0.0025, 0.0025]), (3, [0.02, 0.01, 0.01])])
def test_damping_rows(v2, b, zeta567):
    ii = 2 * (b - 1) + 1  # a = c = 1
    fn, zeta, g = v2.params.modes(1, b, 1)
    assert_allclose(zeta[4:], zeta567, rtol=1e-12)
    assert_allclose(zeta[:4], [0.5, 0.01, 0.03, 0.01], rtol=1e-12)
    assert_allclose(freqresp(v2.P_pert[ii - 1], W), mode_sum(W, fn, zeta, g, 1.0), rtol=1e-9, atol=0)
    # the 7 kHz pole moves to the damping of the row
    p = v2.P_pert[ii - 1].poles()
    near = p[np.argmin(np.abs(p - 2j * math.pi * 7000))]
    assert_allclose(-near.real / abs(near), zeta567[0], rtol=1e-9)


def test_gain_row_2_flips_signs(v2, v1):
    _, _, g = v2.params.modes(1, 1, 2)
    assert_allclose(g, [1.0, 0.01, -1.2, -0.3, -1.0, 1.0, -1.0], rtol=1e-12)
    # model 2 differs from model 1 exactly by the flipped 3 and 5 kHz modes and the +20 % of mode 3
    fn0 = [90, 3000, 4100, 5000, 7000, 12300, 16400]
    z0 = [0.5, 0.01, 0.03, 0.01, 0.01, 0.005, 0.005]
    assert_allclose(freqresp(v2.P_pert[1], W), mode_sum(W, fn0, z0, g, 1.0), rtol=1e-9, atol=0)
    _, _, g1 = v1.params.modes(1, 1, 2)
    assert_allclose(g1, [1, -1, 1, -1, 1, -0.01, -0.03], rtol=1e-12)


def test_version_1(v1):
    p = v1.params
    assert p.force_constant == 0.9512
    assert_allclose(p.plant_gain, 3.744882e9, rtol=1e-6)
    kp = 0.9512 / (MASS * TP)
    assert_allclose(complex(v1.P_n(0)).real, kp / (2 * math.pi * 90) ** 2, rtol=1e-12)
    fn, _, _ = p.modes(4, 1, 1)
    assert_allclose(fn, np.array([90, 4100, 8200, 12300, 16400, 3000, 5000]) * (1 + np.array(
        [0, 15, -15, -10, 10, 5, 5]) / 100), rtol=1e-12)


def test_timing_delay_and_loop_gains(v2):
    p = v2.params
    assert_allclose(p.sample_time, 1 / 26400, rtol=1e-12)
    assert_allclose(p.input_sample_time, p.sample_time / 2, rtol=1e-12)
    assert v2.input_delay == 1e-5
    assert v2.P_f.dt == 0 and v2.P_f.ninputs == v2.P_f.noutputs == 1
    assert_allclose(nss_loop_gains(), (1.0, 1.1, 0.9), rtol=1e-15)


def test_data_files_ship_with_the_package():
    for name in ("nss_hdd_v2.toml", "nss_hdd_v1.toml"):
        assert (PACKAGE_DATA / name).is_file()
    assert load_nss_parameters(2, PACKAGE_DATA / "nss_hdd_v2.toml").force_constant == 1.0


def _write_bad(tmp_path: Path, old: str, new: str) -> Path:
    text = (PACKAGE_DATA / "nss_hdd_v2.toml").read_text()
    assert old in text
    f = tmp_path / "bad.toml"
    f.write_text(text.replace(old, new, 1))
    return f


@pytest.mark.parametrize("old, new, field", [
    ("mass = 1.0e-3", "mass = -1.0e-3", "mass"),
    ("force_constant = 1.0 ", "force_constnt = 1.0 ", "force_constant"),
    ("damping = [0.5,", "damping = [1.5,", "damping"),
    ("gain = [1.0, -0.01, -1.0, 0.3, -1.0, 1.0, -1.0]", "gain = [1.0, -0.01]", "gain"),
    ("sectors = 220", "sectors = 200", "sample_time"),
    ('pert_idx_order = "product, c fastest"', 'pert_idx_order = "a fastest"', "pert_idx_order"),
])
def test_bad_data_file_names_the_field(tmp_path, old, new, field):
    with pytest.raises(InvalidParameterError, match=field):
        load_nss_parameters(2, _write_bad(tmp_path, old, new))


def test_wrong_version_and_missing_file(tmp_path):
    with pytest.raises(InvalidParameterError, match="version"):
        load_nss_parameters(1, PACKAGE_DATA / "nss_hdd_v2.toml")
    with pytest.raises(InvalidParameterError, match="not found"):
        load_nss_parameters(2, tmp_path / "none.toml")
    with pytest.raises(InvalidParameterError, match="version must be 1 or 2"):
        load_nss_parameters(3)

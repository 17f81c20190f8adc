"""Tests of dostudy.studies.nss.disturbances (benchmark sec. 4).

Oracles: the benchmark's numbers (``data/nss_hdd_benchmark.md``), ``numpy.random.default_rng`` with the
named seeds, the
continuous flutter filters' frequency response (python-control), exact stationary variances by
discrete Lyapunov equations with Bartlett standard errors, and the DFT of one RRO revolution.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.studies.nss import disturbances as dm
from tests.studies.nss.stats import variance_and_standard_error

TS = 60 / 7200 / 220
TU = TS / 2


def test_shipped_parameters_are_the_facts_sheet_values(dist_params):
    p = dist_params
    assert p.revolutions == 1000 and p.sectors == 220
    assert p.seeds == {"force": 1, "sensor_noise": 2, "flutter": 3, "rro": 4}
    assert_allclose(p.flutter_frequency_hz, [750, 780, 900, 1020, 1080, 1230, 1800, 3000, 5000], rtol=0)
    assert_allclose(p.rro_amplitude, [0.15, 0.03, 0.006], rtol=0)
    # benchmark sec. 4: mean 0.00191, std 0.01440, min -0.0396, max 0.0528 track (computed)
    seq = p.rro_sequence
    assert_allclose([seq.mean(), seq.std(), seq.min(), seq.max()], [0.00191, 0.01440, -0.0396, 0.0528],
                    atol=5e-5)


def test_seeds_are_default_rng_streams_and_levels(plants_v2, dist_params):
    d = dm.generate_disturbances(dist_params, plants_v2.params, revolutions=20)
    n = 20 * 220
    assert d.force.size == 2 * n and d.sensor_noise.size == n and d.flutter.size == n and d.rro.size == n
    assert_allclose(d.force, np.random.default_rng(1).standard_normal(2 * n) * 1e-4 * math.sqrt(2.0),
                    rtol=1e-12)
    assert_allclose(d.sensor_noise, np.random.default_rng(2).standard_normal(n) * 0.015, rtol=1e-12)
    assert_allclose(d.rro_phases, 2 * math.pi * np.random.default_rng(4).random(3), rtol=1e-12)
    other = dm.generate_disturbances(dist_params, plants_v2.params, revolutions=20, seed_force=7)
    assert not np.allclose(other.force, d.force)
    assert_allclose(other.sensor_noise, d.sensor_noise, rtol=0)


def test_force_and_noise_sigma(full_disturbances):
    d, _, _ = full_disturbances
    # standard error of a sample std of N Gaussian samples: sigma / sqrt(2 N); allow 5 of them
    for x, sigma in ((d.force, 1e-4 * math.sqrt(2.0)), (d.sensor_noise, 0.015)):
        assert_allclose(x.std(), sigma, rtol=5 / math.sqrt(2 * x.size))


def test_flutter_filters_have_unit_peak_and_are_the_zoh_of_the_continuous_ones(dist_params):
    for f0, z, filt in zip(dist_params.flutter_frequency_hz, dist_params.flutter_damping,
                           dm.flutter_filters(dist_params, TS), strict=True):
        w = 2 * math.pi * f0
        H = control.tf([2 * z * w * w], [1, 2 * z * w, w * w])
        assert_allclose(abs(H(1j * w)), 1.0, rtol=1e-12)
        assert_allclose(np.sort_complex(filt.poles()), np.sort_complex(np.exp(H.poles() * TS)), rtol=1e-12)
        assert_allclose(filt.dcgain(), 2 * z, rtol=1e-9)  # H(0) = 2 zeta; a ZOH model keeps the DC gain
        ref = control.sample_system(H, TS, method="zoh")
        zs = np.exp(1j * np.array([0.01, 0.3, 1.0, 2.5]))
        assert_allclose(filt(zs), ref(zs), rtol=1e-9)


def test_flutter_variance_matches_its_lyapunov_value(full_disturbances, dist_params):
    d, _, _ = full_disturbances
    systems = []
    for amp, filt in zip(dist_params.flutter_amplitude, dm.flutter_filters(dist_params, TS), strict=True):
        systems.append((filt.A, filt.B * amp, filt.C, filt.D * amp))
    var, se = variance_and_standard_error(systems, d.flutter.size)
    # the continuous estimate of the benchmark reading (sec. 4): total sigma ~ 0.017 track
    assert_allclose(math.sqrt(var), 0.017, rtol=0.03)
    kept = d.flutter[2000:]  # the slowest filter (5 kHz, zeta 0.002) forgets its zero start in ~2000 samples
    assert abs(kept.var() - var) < 4 * se, (kept.var(), var, se)
    # the check fails on a defect: one flutter mode missing
    var_missing, _ = variance_and_standard_error(systems[:-1], d.flutter.size)
    assert abs(kept.var() - var_missing) > 4 * se


def test_rro_revolution_harmonics_and_repetition(full_disturbances, dist_params):
    d, _, _ = full_disturbances
    rev = d.rro_revolution
    assert_allclose(d.rro.reshape(1000, 220), np.broadcast_to(rev, (1000, 220)), rtol=0)
    spec = np.fft.fft(rev - dist_params.rro_sequence) / 220
    for h, a, ph in zip((1, 2, 3), (0.15, 0.03, 0.006), d.rro_phases, strict=True):
        # a sin(h theta + ph) has the DFT bin h equal to a e^{j ph} / (2 j)
        assert_allclose(spec[h], a * np.exp(1j * ph) / 2j, rtol=1e-10)
    others = np.delete(np.abs(spec[:111]), [1, 2, 3])
    assert_allclose(others, 0.0, atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"revolutions": 0}, "revolutions"), ({"revolutions": 1.5}, "revolutions"),
     ({"seed_force": -1}, "seed_force"), ({"seed_rro": 2.0}, "seed_rro"),
     ({"scale_flutter": -1.0}, "scale_flutter"), ({"scale_rro": float("nan")}, "scale_rro")],
)
def test_bad_arguments_raise_typed_errors_naming_the_field(kwargs, field, dist_params, plants_v2):
    with pytest.raises(InvalidParameterError, match=field):
        dm.generate_disturbances(dist_params, plants_v2.params, **kwargs)


def test_bad_files_raise_typed_errors(tmp_path):
    with pytest.raises(InvalidParameterError, match="not found"):
        dm.load_disturbance_parameters(tmp_path / "missing.toml")
    bad = tmp_path / "d.toml"
    bad.write_text("[length]\nrevolutions = 10\n")
    with pytest.raises(InvalidParameterError, match="sequence_file"):
        dm.load_disturbance_parameters(bad)
    rro = tmp_path / "r.txt"
    rro.write_text("# header\n0.1\nabc\n")
    with pytest.raises(InvalidParameterError, match="abc"):
        dm.load_rro_sequence(rro)


def test_scales_switch_disturbances_off(dist_params, plants_v2):
    d = dm.generate_disturbances(dist_params, plants_v2.params, revolutions=3, scale_force=0.0, scale_rro=0.0,
                                 scale_sensor=2.0)
    ref = dm.generate_disturbances(dist_params, plants_v2.params, revolutions=3)
    assert not np.any(d.force) and not np.any(d.rro)
    assert_allclose(d.sensor_noise, 2.0 * ref.sensor_noise, rtol=1e-15)
    assert_allclose(d.output_disturbance, d.flutter + d.sensor_noise, rtol=1e-15)

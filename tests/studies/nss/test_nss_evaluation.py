"""Tests of dostudy.studies.nss.evaluation (``data/nss_hdd_benchmark.md`` sec. 6, 9.3).

Oracles: explicit per-sector loops with :mod:`statistics` (N - 1 normalization) on synthetic
records; for the simulated loop, the exact stationary variance of every random channel from
discrete Lyapunov equations of the Ts closed loop (built here from the closed-loop matrices,
flutter filters in series) with Bartlett standard errors, and the exact periodic steady state of
the RRO response by the DFT.  Every check is also run on a defect and shown to fail.
"""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.studies.nss.disturbances import flutter_filters
from dostudy.studies.nss.evaluation import (
    evaluate_pes,
    first_kept_sample,
    periodic_rro_response,
    pes_spectrum,
    stationary_pes_variance,
)
from dostudy.studies.nss.loop import simulate_pes
from tests.studies.nss.conftest import make_case
from tests.studies.nss.stats import variance_and_standard_error

TS = 60 / 7200 / 220


def reference_metrics(pes, k0, sectors, ddof=1):
    """RPE, RPEpp, NRPE 3 sigma by explicit loops (sector j of revolution i is k0 + i sectors + j)."""
    kept = [100.0 * v for v in pes[k0:]]
    rd = len(kept) // sectors
    rpe, var = [], []
    for j in range(sectors):
        column = [kept[i * sectors + j] for i in range(rd)]
        rpe.append(statistics.fmean(column))
        var.append(statistics.variance(column) if ddof == 1 else statistics.pvariance(column))
    return rpe, max(rpe) - min(rpe), 3.0 * math.sqrt(statistics.fmean(var)), max(kept) - min(kept)


def test_first_kept_sample_is_264_and_998_revolutions():
    assert first_kept_sample(220_001, TS) == 264
    m = evaluate_pes(np.zeros(220_001), TS)
    assert m.first_sample == 264 and m.revolutions == 998 and 220_001 - 264 == 219_737
    assert first_kept_sample(220_001, TS, 0.0) == 0


def test_metrics_against_explicit_loops_and_their_defects():
    rng = np.random.default_rng(11)
    sectors, rd = 220, 3
    n = 264 + rd * sectors + 150  # a partial revolution at the end is ignored by RPE / NRPE
    k = np.arange(n)
    pes = 0.05 * np.sin(2 * np.pi * k / sectors + 0.3) + 1e-3 * k / n + 0.01 * rng.standard_normal(n)
    m = evaluate_pes(pes, TS)
    rpe, rpe_pp, nrpe, tpe = reference_metrics(pes, 264, sectors)
    assert_allclose(m.rpe, rpe, rtol=1e-12)
    assert_allclose([m.rpe_pp, m.nrpe_3sigma, m.tpe_pp], [rpe_pp, nrpe, tpe], rtol=1e-12)
    # the same comparison catches a population std, a wrong discard and a lost 100x
    _, _, nrpe_pop, _ = reference_metrics(pes, 264, sectors, ddof=0)
    assert not np.isclose(m.nrpe_3sigma, nrpe_pop, rtol=1e-3)
    rpe_k0, _, _, _ = reference_metrics(pes, 0, sectors)
    assert not np.allclose(m.rpe, rpe_k0, rtol=1e-3)
    assert not np.isclose(m.rpe_pp, rpe_pp / 100.0)


def test_bad_records_raise():
    with pytest.raises(InvalidParameterError, match="revolution"):
        evaluate_pes(np.zeros(264 + 300), TS)
    with pytest.raises(InvalidParameterError, match="pes"):
        evaluate_pes(np.array([0.0, np.nan] * 1000), TS)
    with pytest.raises(InvalidParameterError, match="discard_s"):
        evaluate_pes(np.zeros(2000), TS, discard_s=-1.0)


def independent_channels(case, params):
    """The random channels as (A, B, C, D) systems driven by unit white noise, from the closed loop."""
    cl = case.closed_loop
    A, C = cl.A, cl.C[:1]
    s_f = params.force_sigma_at_ts * math.sqrt(2.0)
    chans = {"force": [(A, cl.B[:, 1:] * s_f, C, cl.D[:1, 1:] * s_f)],
             "sensor_noise": [(A, cl.B[:, :1] * params.sensor_sigma, C, cl.D[:1, :1] * params.sensor_sigma)],
             "flutter": []}
    for amp, filt in zip(params.flutter_amplitude, flutter_filters(params, TS), strict=True):
        Af, Bf, Cf = np.asarray(filt.A), np.asarray(filt.B), np.asarray(filt.C)
        n = A.shape[0]
        As = np.block([[Af, np.zeros((2, n))], [cl.B[:, :1] @ Cf, A]])
        Bs, Cs = np.vstack([Bf * amp, np.zeros((n, 1))]), np.hstack([cl.D[:1, :1] @ Cf, C])
        chans["flutter"].append((As, Bs, Cs, np.zeros((1, 1))))
    return chans


@pytest.mark.parametrize(("version", "model", "gain"), [(2, 1, 1.0), (1, 5, 1.1)])
def test_nrpe_equals_the_stationary_variance(version, model, gain, request, controllers, dist_params,
                                             full_disturbances):
    plants = request.getfixturevalue(f"plants_v{version}")
    case = make_case(plants, model, gain, controllers)
    _, d_out, force = full_disturbances
    m = evaluate_pes(simulate_pes(case, d_out, force), TS)
    chans = independent_channels(case, dist_params)
    n_used = m.revolutions * 220
    var, se = variance_and_standard_error([s for c in chans.values() for s in c], n_used)
    sv = stationary_pes_variance(case, dist_params)
    # the library's Lyapunov values equal the independently assembled ones
    for name, systems in chans.items():
        assert_allclose(getattr(sv, name), variance_and_standard_error(systems, n_used)[0], rtol=1e-10)
    nrpe_exact = 300.0 * math.sqrt(var)
    # NRPE = 300 sqrt(v): its standard error is 300 se / (2 sqrt(v)); allow 4 of them
    tol = 4 * 300.0 * se / (2 * math.sqrt(var))
    assert abs(m.nrpe_3sigma - nrpe_exact) < tol, (m.nrpe_3sigma, nrpe_exact, tol)
    assert tol / nrpe_exact < 0.03  # the test is sharp: a 3 % error would be seen
    # it fails on a defect: the force channel missing
    var_no_force, _ = variance_and_standard_error(chans["sensor_noise"] + chans["flutter"], n_used)
    assert abs(m.nrpe_3sigma - 300.0 * math.sqrt(var_no_force)) > tol


def test_rpe_equals_the_periodic_steady_state(nominal_case, full_disturbances):
    d, d_out, force = full_disturbances
    exact = 100.0 * periodic_rro_response(nominal_case, d.rro_revolution, first_sample=264)
    # RRO alone, 50 ms (1320 samples) discarded: the start-up transient, e-folding in
    # 1 / -ln(0.9916) = 118 samples, is down to e^-11 before the first kept sample
    rro_only = simulate_pes(nominal_case, np.append(d.rro, 0.0), np.zeros_like(force))
    m_rro = evaluate_pes(rro_only, TS, discard_s=0.05)
    exact_1320 = 100.0 * periodic_rro_response(nominal_case, d.rro_revolution,
                                               first_sample=m_rro.first_sample)
    assert m_rro.first_sample == 1320
    assert_allclose(m_rro.rpe, exact_1320, rtol=0, atol=1e-8 * np.ptp(exact))
    # it fails on a defect: sectors counted one sample late
    shifted = 100.0 * periodic_rro_response(nominal_case, d.rro_revolution, first_sample=1321)
    assert np.max(np.abs(m_rro.rpe - shifted)) > 1e-2 * np.ptp(exact)
    # all disturbances: the random part adds a sector mean of sigma / sqrt(rd) [%TP]; allow 5 of them
    m = evaluate_pes(simulate_pes(nominal_case, d_out, force), TS)
    sigma_mean = m.nrpe_3sigma / 3.0 / math.sqrt(m.revolutions)
    assert np.max(np.abs(m.rpe - exact)) < 5 * sigma_mean
    assert abs(m.rpe_pp - np.ptp(exact)) < 10 * sigma_mean


def test_pes_spectrum_integrates_to_the_mean_square(nominal_case, full_disturbances):
    _, d_out, force = full_disturbances
    pes = simulate_pes(nominal_case, d_out, force)
    f, psd = pes_spectrum(pes, TS)
    kept = 100.0 * pes[264:]
    assert_allclose(np.sum(psd) * (f[1] - f[0]), np.mean(kept**2), rtol=0.03)
    # the 120 Hz RRO harmonic stands out of its neighbourhood
    i = int(np.argmin(np.abs(f - 120.0)))
    assert psd[i] > 10 * np.median(psd[(f > 60) & (f < 180)])

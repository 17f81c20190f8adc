"""Tests of dostudy.analysis: bands, PES accumulation, interpretations, the three-design study."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy import analysis, loops
from dostudy.errors import InvalidParameterError


# ---------------------------------------------------------------- bands
def test_improvement_band_analytic():
    # |new/ref| = |s + 1| / |s + 10| * 10 / 1 ... choose ref = 1, new = (s + a)/(s + b) with a < b:
    # |new| < 1 where w^2 + a^2 < w^2 + b^2 -> everywhere; use a high-pass-vs-low-pass crossing instead
    a = 2 * math.pi * 100.0
    ref = control.tf([a], [1, a])  # low-pass
    new = control.tf([1, 0], [1, a])  # high-pass: |new| < |ref| for w < a
    f = analysis.frequency_grid(1.0, 1e4, 500)
    bands = analysis.improvement_bands(ref, new, f)
    assert len(bands) == 1
    assert_allclose(bands[0], (1.0, 100.0), rtol=1e-8, atol=0)


def test_improvement_band_threshold():
    a = 2 * math.pi * 100.0
    ref = control.tf([a], [1, a])
    new = control.tf([1, 0], [1, a])
    f = analysis.frequency_grid(1.0, 1e4, 500)
    # require 20 dB: |w/a| < 0.1 -> f < 10 Hz
    (band,) = analysis.improvement_bands(ref, new, f, threshold_db=20.0)
    assert_allclose(band, (1.0, 10.0), rtol=1e-6, atol=0)


def test_improvement_bands_none_and_bad_grid():
    s = control.tf([1], [1, 1])
    assert analysis.improvement_bands(s, 2 * s, analysis.frequency_grid(1, 10, 20)) == []
    with pytest.raises(InvalidParameterError, match="increasing"):
        analysis.improvement_bands(s, s, np.array([3.0, 2.0, 1.0]))


def test_band_covering():
    bands = [(1.0, 20.0), (300.0, 2000.0), (5000.0, 9000.0)]
    assert analysis.band_covering(bands, 500.0, 3000.0) == (300.0, 2000.0)
    assert analysis.band_covering([(1.0, 2.0)], 500.0, 3000.0) is None


# ---------------------------------------------------------------- PES
def test_accumulated_pes_variance_and_rms():
    f = np.linspace(0, 100, 1001)
    psd = np.full(f.size, 2.0)
    var = analysis.accumulated_pes(f, psd, accumulation="variance")
    rms = analysis.accumulated_pes(f, psd, accumulation="rms")
    assert_allclose(var[-1], 200.0, rtol=1e-12, atol=0)
    assert_allclose(rms, np.sqrt(var), rtol=1e-12, atol=0)
    assert np.all(np.diff(var) >= 0)
    with pytest.raises(InvalidParameterError, match="accumulation"):
        analysis.accumulated_pes(f, psd, accumulation="sum")


def test_welch_psd_parseval():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(2**16)
    f, p = analysis.welch_psd(x, 1000.0, nperseg=2**10)
    assert_allclose(np.trapezoid(p, f), np.var(x), rtol=0.03, atol=0)


# ---------------------------------------------------------------- interpretations
def test_interpretation_defaults_and_errors():
    it = analysis.Interpretation.of()
    for name, opts in analysis.INTERPRETATION_OPTIONS.items():
        assert getattr(it, name) == opts[0]
    with pytest.raises(InvalidParameterError, match="unknown interpretation option"):
        analysis.Interpretation.of(colour="red")
    with pytest.raises(InvalidParameterError, match="reference"):
        analysis.Interpretation.of(reference="paper")
    with pytest.raises(InvalidParameterError, match="unknown option"):
        analysis.interpretation_sweep({"colour": ("red",)})


# ---------------------------------------------------------------- the study (default interpretation)
@pytest.fixture(scope="module")
def study():
    return analysis.build_study()


def test_default_study_all_loops_internally_stable(study):
    for name, cl in study.loops.items():
        assert cl.stable, name
        assert np.all(cl.poles.real < 0)
    # every state is in the interconnection: P_id (4) + C (2) + DO
    assert study.loops["proposed"].poles.size == 4 + 2 + study.proposed.order


def test_default_study_orders_and_crossover(study):
    assert study.proposed.q_order == 6
    assert study.realization.order == 8
    assert abs(study.outer.crossover_hz - 960.0) <= 9.6


def test_proposed_block_matches_realization(study):
    # the two-input block's y column equals the realization module's C_DO (eq. 21)
    blk = study.proposed.block
    col = control.ss(blk.A, blk.B[:, :1], blk.C, blk.D[:, :1])
    f = np.logspace(0, 5, 50)
    ref = loops.freqresp(study.realization.C_DO, f)
    assert_allclose(loops.freqresp(col, f), ref, rtol=1e-6, atol=1e-9 * np.max(np.abs(ref)))


def test_frequency_responses_and_metrics(study):
    df = analysis.frequency_responses(study, analysis.frequency_grid(10, 1e4, 50))
    assert not df.isna().any().any()
    # y = P_id u_Pin: the dB difference T - S is the same for every design
    diff = (
        df[[f"T_{k}_db" for k in study.loops]].to_numpy() - df[[f"S_{k}_db" for k in study.loops]].to_numpy()
    )
    assert_allclose(diff - diff[:, :1], 0.0, rtol=0, atol=1e-6)
    lm = analysis.loop_metrics(study)
    assert set(lm["loop"]) == {
        "outer",
        "total_conventional",
        "do_conventional",
        "total_proposed",
        "do_proposed",
    }
    assert (lm["r1"] > 0).all()


def test_pes_comparison_consistent_with_exact(study):
    pes = analysis.pes_comparison(study, duration_s=0.5)
    # Welch-based and exact frequency-domain improvements agree within a few points
    assert abs(pes.improvement_pct - pes.improvement_analytic_pct) < 3.0
    for acc in pes.accumulated.values():
        assert np.all(np.diff(acc) >= -1e-30)


def test_fig9_time_responses(study):
    df = analysis.fig9_time_responses(study, duration_s=0.02)
    assert not df.isna().any().any()
    # the proposed DO attenuates the plant input for the Figure 9 disturbance (after 5 ms)
    late = df["t_s"] > 0.005
    assert np.std(df.loc[late, "u_Pin_proposed"]) < np.std(df.loc[late, "u_Pin_none"])


@pytest.mark.slow
def test_interpretation_sweep_small():
    df = analysis.interpretation_sweep({"reference": ("no_do", "conventional")}, pes_duration_s=0.5)
    assert len(df) == 2
    assert not df.isna().any().any()

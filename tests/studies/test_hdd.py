"""Tests of dostudy.studies.hdd: config, bands, PES accumulation, interpretations, the three-design study."""

import dataclasses
import math

import control
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.lti import loop_margins
from dostudy.studies import hdd
from dostudy.studies.hdd import CONFIG, StudyConfig
from dostudy.studies.hdd.pipeline import EQUAL_R1_CAP


# ---------------------------------------------------------------- bands
def test_improvement_band_analytic():
    # |new/ref| = |s + 1| / |s + 10| * 10 / 1 ... choose ref = 1, new = (s + a)/(s + b) with a < b:
    # |new| < 1 where w^2 + a^2 < w^2 + b^2 -> everywhere; use a high-pass-vs-low-pass crossing instead
    a = 2 * math.pi * 100.0
    ref = control.tf([a], [1, a])  # low-pass
    new = control.tf([1, 0], [1, a])  # high-pass: |new| < |ref| for w < a
    f = hdd.frequency_grid(1.0, 1e4, 500)
    bands = hdd.improvement_bands(ref, new, f)
    assert len(bands) == 1
    assert_allclose(bands[0], (1.0, 100.0), rtol=1e-8, atol=0)


def test_improvement_band_threshold():
    a = 2 * math.pi * 100.0
    ref = control.tf([a], [1, a])
    new = control.tf([1, 0], [1, a])
    f = hdd.frequency_grid(1.0, 1e4, 500)
    # require 20 dB: |w/a| < 0.1 -> f < 10 Hz
    (band,) = hdd.improvement_bands(ref, new, f, threshold_db=20.0)
    assert_allclose(band, (1.0, 10.0), rtol=1e-6, atol=0)


def test_improvement_bands_none_and_bad_grid():
    s = control.tf([1], [1, 1])
    assert hdd.improvement_bands(s, 2 * s, hdd.frequency_grid(1, 10, 20)) == []
    with pytest.raises(InvalidParameterError, match="increasing"):
        hdd.improvement_bands(s, s, np.array([3.0, 2.0, 1.0]))


def test_band_covering():
    bands = [(1.0, 20.0), (300.0, 2000.0), (5000.0, 9000.0)]
    assert hdd.band_covering(bands, 500.0, 3000.0) == (300.0, 2000.0)
    assert hdd.band_covering([(1.0, 2.0)], 500.0, 3000.0) is None


# ---------------------------------------------------------------- PES
def test_accumulated_pes_variance_and_rms():
    f = np.linspace(0, 100, 1001)
    psd = np.full(f.size, 2.0)
    var = hdd.accumulated_pes(f, psd, accumulation="variance")
    rms = hdd.accumulated_pes(f, psd, accumulation="rms")
    assert_allclose(var[-1], 200.0, rtol=1e-12, atol=0)
    assert_allclose(rms, np.sqrt(var), rtol=1e-12, atol=0)
    assert np.all(np.diff(var) >= 0)
    with pytest.raises(InvalidParameterError, match="accumulation"):
        hdd.accumulated_pes(f, psd, accumulation="sum")


def test_welch_psd_parseval():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(2**16)
    f, p = hdd.welch_psd(x, 1000.0, nperseg=2**10)
    assert_allclose(np.trapezoid(p, f), np.var(x), rtol=0.03, atol=0)


# ---------------------------------------------------------------- config
def test_config_values_and_units():
    assert CONFIG.alpha == 0.5 and CONFIG.fs_hz == 200000.0 and CONFIG.seed == 20200914
    two_pi_f = tuple(2 * math.pi * f for f in CONFIG.tau_bounds_hz)
    assert_allclose(CONFIG.tau_bounds, two_pi_f, rtol=1e-15, atol=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        CONFIG.alpha = 0.7  # type: ignore[misc]
    for bad in (dict(alpha=1.5), dict(tau_bounds_hz=(2e5, 1e3)), dict(seed=-1), dict(fs_hz=0.0),
                dict(estimator_ratio=0.5), dict(optimizer_n_tau=1.5)):
        with pytest.raises(InvalidParameterError):
            StudyConfig(**bad)


# ---------------------------------------------------------------- interpretations
def test_interpretation_defaults_and_errors():
    it = hdd.Interpretation.of()
    for name, opts in hdd.INTERPRETATION_OPTIONS.items():
        assert getattr(it, name) == opts[0]
    with pytest.raises(InvalidParameterError, match="unknown interpretation option"):
        hdd.Interpretation.of(colour="red")
    with pytest.raises(InvalidParameterError, match="reference"):
        hdd.Interpretation.of(reference="paper")
    with pytest.raises(InvalidParameterError, match="unknown option"):
        hdd.interpretation_sweep({"colour": ("red",)})


# ---------------------------------------------------------------- the study (default interpretation)
@pytest.fixture(scope="module")
def study():
    return hdd.build_study()


def test_default_study_all_loops_internally_stable(study):
    for name, cl in study.loops.items():
        assert cl.stable, name
        assert np.all(cl.poles.real < 0)
    # every state is in the interconnection: P_id (4) + C (2) + DO
    assert study.loops["proposed"].poles.size == 4 + 2 + study.proposed.order


def test_default_study_orders_and_crossover(study):
    # Section 5.2's count, plus the state of the sensor-noise weight of the realizable Q
    n_wn = 0 if study.q_design.sensor_noise is None else control.ss(study.q_design.sensor_noise).nstates
    assert study.interpretation.design_level == "realizable" and n_wn == 1
    assert study.proposed.q_order == 6 + n_wn
    assert study.proposed.order == 8 + n_wn
    paper = hdd.build_study(design_level="paper")
    assert (paper.proposed.q_order, paper.proposed.order) == (6, 8)
    assert abs(study.outer.crossover_hz - 960.0) <= 9.6


def test_proposed_do_is_one_type_with_both_wirings(study):
    # the one DisturbanceObserver: the y column of its Figure-1 block [y, u_C] -> d_hat is its
    # C_DO (eq. 21), and its u_C column is -C_U = -Q/(1-Q) C_comp1 (P_n minimum phase)
    do = study.proposed
    blk = do.block
    col = control.ss(blk.A, blk.B[:, :1], blk.C, blk.D[:, :1])
    f = np.logspace(0, 5, 50)
    ref = hdd.response_hz(do.C_DO, f)
    assert_allclose(hdd.response_hz(col, f), ref, rtol=1e-6, atol=1e-9 * np.max(np.abs(ref)))
    q = hdd.response_hz(study.q_design.Q, f)
    cu = q / (1 - q) * study.compensator.spec.frequency_response(2 * math.pi * f)
    assert_allclose(hdd.response_hz(do.C_U, f), cu, rtol=1e-6, atol=1e-9 * np.max(np.abs(cu)))
    assert do.design_value("gamma") == study.q_design.gamma
    assert_allclose(hdd.response_hz(do.parts.compensator, f),
                    study.compensator.spec.frequency_response(2 * math.pi * f), rtol=1e-9, atol=0)


def test_study_numbers_come_from_the_config(study):
    assert study.interpretation == hdd.Interpretation()
    assert abs(study.outer.crossover_hz - CONFIG.outer_crossover_hz) <= 0.01 * CONFIG.outer_crossover_hz
    # the default baseline is at equal total-loop r1 with the proposed DO (rule "equal_r1")
    assert study.interpretation.baseline_rule == "equal_r1"
    assert study.conventional.design_value("bandwidth_hz") == study.baseline_bandwidth_hz
    lm = hdd.loop_metrics(study).set_index("loop")
    r1_none, r1_prop = lm.loc["outer", "r1"], lm.loc["total_proposed", "r1"]
    if r1_prop >= EQUAL_R1_CAP * r1_none:
        # out of reach (a conventional DO only lowers r1): the baseline keeps EQUAL_R1_CAP of no DO's
        # r1, and says so
        assert "above what any conventional DO reaches" in study.baseline_note
        assert_allclose(lm.loc["total_conventional", "r1"], EQUAL_R1_CAP * r1_none, rtol=1e-6)
    else:
        assert study.baseline_note == ""
        assert_allclose(lm.loc["total_conventional", "r1"], r1_prop, rtol=1e-6)
    w1 = hdd.build_study(baseline_rule="w1_cutoff")
    assert w1.baseline_bandwidth_hz == CONFIG.w1_cutoff_hz
    (tau, zeta), = study.compensator.spec.complex_poles
    lo, hi = CONFIG.tau_bounds
    assert lo <= tau <= hi and CONFIG.zeta_bounds[0] <= zeta <= CONFIG.zeta_bounds[1]
    assert study.compensator.alpha == CONFIG.alpha


def test_margins_hz_is_the_margin_engine_in_hz(study):
    L = study.loops["none"].L_outer
    m, ref = hdd.margins_hz(L), loop_margins(L)
    two_pi = 2 * math.pi
    assert_allclose(m.crossover_hz, ref.crossover_w / two_pi, rtol=1e-15, atol=0)
    assert_allclose((m.gm_hz, m.pm_hz), (ref.w_gm / two_pi, ref.w_pm / two_pi), rtol=1e-15, atol=0)
    assert (m.gm_db, m.pm_deg) == (ref.gm_db, ref.pm_deg)
    assert_allclose(m.crossover_hz, study.outer.crossover_hz, rtol=1e-9, atol=0)
    # response_hz is freqresp at w = 2 pi f
    f = np.array([10.0, 1e3])
    s = 2j * math.pi * f
    P = study.models.P_n
    expected = np.array([complex(P(sk)) for sk in s])
    assert_allclose(hdd.response_hz(P, f), expected, rtol=1e-12, atol=0)


def test_frequency_responses_and_metrics(study):
    df = hdd.frequency_responses(study, hdd.frequency_grid(10, 1e4, 50))
    assert not df.isna().any().any()
    # y = P_id u_Pin: the dB difference T - S is the same for every design
    diff = (
        df[[f"T_{k}_db" for k in study.loops]].to_numpy() - df[[f"S_{k}_db" for k in study.loops]].to_numpy()
    )
    assert_allclose(diff - diff[:, :1], 0.0, rtol=0, atol=1e-6)
    lm = hdd.loop_metrics(study)
    assert set(lm["loop"]) == {
        "outer",
        "total_conventional",
        "do_conventional",
        "total_proposed",
        "do_proposed",
    }
    assert (lm["r1"] > 0).all()


def test_pes_comparison_consistent_with_exact(study):
    pes = hdd.pes_comparison(study, duration_s=0.5)
    # Welch-based and exact frequency-domain improvements agree within a few points
    assert abs(pes.improvement_pct - pes.improvement_analytic_pct) < 3.0
    for acc in pes.accumulated.values():
        assert np.all(np.diff(acc) >= -1e-30)


def test_fig9_time_responses(study):
    df = hdd.fig9_time_responses(study, duration_s=0.02)
    assert not df.isna().any().any()
    # the proposed DO attenuates the plant input for the Figure 9 disturbance (after 5 ms)
    late = df["t_s"] > 0.005
    assert np.std(df.loc[late, "u_Pin_proposed"]) < np.std(df.loc[late, "u_Pin_none"])


@pytest.mark.slow
def test_interpretation_sweep_small():
    options = {"reference": ("no_do", "conventional")}
    df = hdd.interpretation_sweep(options, pes_duration_s=0.5)
    assert len(df) == 2
    assert not df.isna().any().any()
    assert list(df["reference"]) == ["no_do", "conventional"]  # itertools.product order
    # worker processes (cold caches, fresh interpreters) give the same frame, float for float
    pd.testing.assert_frame_equal(
        hdd.interpretation_sweep(options, pes_duration_s=0.5, executor="process", max_workers=2), df,
        check_exact=True,
    )


#: amplitude [-] and frequency [Hz] of the components of the Figure-9 disturbance
FIG9_COMPONENTS = ((1.0, 50.0), (0.5, 500.0), (0.3, 1000.0))


def _steady_state(sys, t):
    # the analytic steady state of a sum of sinusoids through sys: sum_k A_k |H_k| sin(w_k t + arg H_k)
    out = np.zeros_like(t)
    for amp, f in FIG9_COMPONENTS:
        h = hdd.response_hz(sys, [f])[0]
        out += amp * abs(h) * np.sin(2 * np.pi * f * t + np.angle(h))
    return out


@pytest.mark.parametrize("hold, within", [("foh", True), ("zoh", False)])
def test_fig9_rms_matches_the_analytic_steady_state(study, hold, within):
    # Figure 9's u_Pin RMS over t >= 50 ms within 0.1 % of the exact steady state; the
    # zero-order hold misses it by 1-2 % (the feedthrough d -> u_Pin is not delayed, the
    # dynamic path is).  y has no feedthrough, so both holds must reach its steady state; the
    # equal-r1 conventional loop (138 Hz) has a slow pole (about -7.3 rad/s) whose transient is
    # still visible in y at 50-100 ms, so y is checked on a 1 s run, after 0.9 s (e^-6.6).
    tr = hdd.fig9_time_responses(study, hold=hold)
    t_settle = 0.9
    long = hdd.fig9_time_responses(study, hold=hold, duration_s=1.0)
    t_long = long["t_s"].to_numpy()
    settled = t_long >= t_settle
    t = tr["t_s"].to_numpy()
    keep = t >= 0.05
    for name, cl in study.loops.items():
        sim = np.sqrt(np.mean(tr[f"u_Pin_{name}"].to_numpy()[keep] ** 2))
        ref = np.sqrt(np.mean(_steady_state(cl.transfer("u_Pin"), t)[keep] ** 2))
        err = abs(sim / ref - 1)
        if within:
            assert err <= 1e-3, (hold, name, err)
        else:
            assert err > 5e-3, (hold, name, err)
        assert cl.spectral_abscissa * t_settle < -5.0, name  # the slowest mode has decayed by e^-5
        y_sim = np.sqrt(np.mean(long[f"y_{name}"].to_numpy()[settled] ** 2))
        y_ref = np.sqrt(np.mean(_steady_state(cl.transfer("y"), t_long)[settled] ** 2))
        assert abs(y_sim / y_ref - 1) <= 1e-3, (hold, name)


def test_fig9_hold_does_not_change_y(study):
    foh = hdd.fig9_time_responses(study, hold="foh")
    zoh = hdd.fig9_time_responses(study, hold="zoh")
    for name in study.loops:
        a, b = (np.sqrt(np.mean(x[f"y_{name}"].to_numpy()[x["t_s"] >= 0.05] ** 2)) for x in (foh, zoh))
        assert abs(a / b - 1) <= 1e-3, name


def test_config_fig9_hold_is_validated():
    with pytest.raises(InvalidParameterError, match="fig9_hold"):
        hdd.StudyConfig(fig9_hold="cubic")

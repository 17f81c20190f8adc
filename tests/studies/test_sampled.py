"""The HDD DO on a sampled servo (``dostudy.studies.hdd.sampled``): routes, targets, truth.

The target: the direct discrete design at 26.4 kHz with one sample of delay gives a stable
loop, a PES better than without DO, and a C_DO with every pole inside ``|z| < 1 - 1e-6``.  Every
reading is checked against an independent computation (the realized loop against the designed
one, the Lyapunov variance against the spectrum, the discrete loop against the continuous plant).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.lti.freqresp import freqresp
from dostudy.lti.sampling import zoh_closed_loop_response, zoh_with_delay
from dostudy.models import hdd_models
from dostudy.studies.hdd import sampled
from dostudy.studies.hdd.config import CONFIG
from dostudy.studies.hdd.sampled import lowest_working_rate, pes_spectrum, sampled_data_truth, sampled_design

RATE, DELAY = CONFIG.servo_rate_hz, CONFIG.servo_delay_samples


@pytest.fixture(scope="module")
def direct():
    return sampled_design(RATE, DELAY, "direct")


def test_target_direct_design_at_the_servo_clock(direct):
    assert (RATE, DELAY) == (26.4e3, 1.0)
    assert direct.status == "ok" and direct.stable
    assert direct.pes_change_pct < 0.0  # better than no DO at the same clock
    assert direct.cdo_pole_radius < 1.0 - 1e-6
    assert direct.q_design.theorem1.stable
    # the loop is rebuilt here: every pole of the interconnection inside the unit circle
    poles = np.linalg.eigvals(np.asarray(direct.loop.sys.A))
    assert np.max(np.abs(poles)) < 1.0
    assert direct.setup.none.stable


def test_realized_do_loop_is_the_loop_q_was_designed_for(direct):
    # C_DO P_id,d == Q/(1-Q) P on the unit circle: Theorem 1 covers the DO loop that is built
    st, qd = direct.setup, direct.q_design
    w = np.geomspace(10.0, 0.999 * math.pi / st.dt, 400)
    q = freqresp(qd.Q, w)
    designed = q / (1 - q) * freqresp(qd.fictitious_plant, w)
    realized = freqresp(direct.C_DO, w) * freqresp(st.P_id, w)
    assert_allclose(realized, designed, rtol=1e-6, atol=0)


def test_leaving_out_the_causality_delay_costs_the_margin(direct):
    # the alternative reading (inverse_model="allpass"): the delay cancels in P_id,d P_n,d^-1, so
    # Q never sees it, and the realized loop keeps a fraction of the margin and a worse PES
    alt = sampled_design(RATE, DELAY, "direct_allpass")
    assert alt.stable
    assert alt.r1 < 0.2 * direct.r1
    assert alt.pes_change_pct > 0.0 > direct.pes_change_pct
    assert direct.gamma > alt.gamma  # the delay in the synthesis costs gamma


def test_variance_is_the_integral_of_the_pes_spectrum(direct):
    f = np.linspace(0.0, RATE / 2, 400_001)
    psd, acc = pes_spectrum(direct.loop, f)
    assert np.all(psd >= 0) and np.all(np.diff(acc) >= 0)
    assert_allclose(acc[-1], direct.pes_variance, rtol=1e-4)
    none_psd, none_acc = pes_spectrum(direct.setup.none, f)
    assert_allclose(100 * (acc[-1] / none_acc[-1] - 1), direct.pes_change_pct, rtol=1e-3)


def test_the_discrete_conclusions_hold_for_the_continuous_plant(direct):
    truth = sampled_data_truth(direct, n_samples=600, oversample=4, seed=3)
    assert truth.max_rel_diff <= 1e-9
    assert truth.t_fine.size == 4 * truth.t.size and truth.intersample_ratio >= 1.0
    # the check can fail: the truth with the delay left out is not the discrete loop
    st = direct.setup
    d = np.random.default_rng(3).standard_normal(600)
    wrong = zoh_closed_loop_response(hdd_models().P_id, control.parallel(st.C, direct.C_DO), st.dt, 0.0,
                                     disturbance=d)
    assert np.max(np.abs(wrong.y - truth.y_discrete)) / np.max(np.abs(truth.y)) > 1e-3


@pytest.mark.parametrize("route", sampled.DISCRETIZATIONS)
def test_discretizations_of_the_continuous_cdo(route):
    st = sampled.sampled_setup(50e3, 0.0)
    C = sampled.continuous_cdo("realizable")
    Cd = sampled._discretize(C, st.dt, route)
    assert Cd.dt == st.dt
    if route == "tustin":  # prewarped: exact at the plant resonance
        w = 2 * math.pi * hdd_models().params.resonance_frequency_hz
        assert_allclose(freqresp(Cd, [w]), control.ss(C)(1j * w), rtol=1e-8)
    else:  # ZOH and matched pole-zero: poles e^{p dt}, DC gain kept
        p = np.linalg.eigvals(np.asarray(control.ss(C).A))
        pz = np.linalg.eigvals(np.asarray(Cd.A))
        for x in np.exp(p * st.dt):
            assert np.min(np.abs(pz - x)) <= 1e-8 * max(1.0, abs(x)) + 1e-12
        assert_allclose(freqresp(Cd, [1e-3]), control.ss(C)(1e-3j), rtol=1e-5)
    # Tustin and matched agree with the continuous C_DO well below Nyquist (3.3 % and 0.01 % at
    # 200 Hz); the ZOH (step invariance) does not: the fast poles of C_DO (63 and 227 kHz, above
    # the 25 kHz Nyquist frequency) collapse and |C_DO| at 200 Hz is 8.5 % off
    w = 2 * math.pi * 200.0
    err = abs(abs(freqresp(Cd, [w])[0]) / abs(control.ss(C)(1j * w)) - 1)
    assert (err > 0.05) if route == "zoh" else (err < 0.05)


def test_matched_map_survives_the_paper_level_cdo():
    # the paper-level C_DO has poles up to GHz and a zero near +2e10 rad/s: no overflow, no NaN
    st = sampled.sampled_setup(26.4e3, 1.0)
    Cd = sampled._discretize(sampled.continuous_cdo("paper"), st.dt, "matched")
    assert np.all(np.isfinite(np.asarray(Cd.A))) and np.max(np.abs(np.linalg.eigvals(Cd.A))) < 1.0


def test_lowest_working_rate_rule():
    row = dict(delay_samples=1.0, design_level="realizable")
    rows = [dict(row, route="direct", rate_hz=r, better_than_no_do=ok)
            for r, ok in ((10e3, False), (15e3, True), (20e3, False), (30e3, True), (40e3, True))]
    rows += [dict(row, route="zoh", rate_hz=r, better_than_no_do=False) for r in (10e3, 40e3)]
    out = lowest_working_rate(pd.DataFrame(rows)).set_index("route")
    assert out.loc["direct", "lowest_working_rate_hz"] == 30e3  # 15 kHz works but 20 kHz fails again
    assert out.loc["direct", "highest_failing_rate_hz"] == 20e3
    assert out.loc["zoh", "lowest_working_rate_hz"] == math.inf


def test_a_failed_design_is_a_row_not_an_exception():
    r = sampled._failed(sampled.sampled_setup(20e3, 1.0), "direct", "realizable", "RiccatiError: none")
    assert r.status == "design failed" and not r.stable and r.reason.startswith("RiccatiError")
    assert r.pes_change_pct == math.inf


def test_bad_arguments_are_typed_errors(direct):
    with pytest.raises(InvalidParameterError, match="route must be one of"):
        sampled_design(RATE, DELAY, "bilinear")
    with pytest.raises(InvalidParameterError, match="delay_samples must be >= 0"):
        sampled_design(RATE, -1.0)
    with pytest.raises(InvalidParameterError, match="design_level"):
        sampled_design(RATE, DELAY, design_level="best")
    with pytest.raises(InvalidParameterError, match="sampled"):
        pes_spectrum(sampled.servo_loop(hdd_models().P_id, control.tf([1.0], [1.0])), [0.0, 1.0])
    with pytest.raises(InvalidParameterError, match="Nyquist"):
        pes_spectrum(direct.loop, [0.0, RATE])
    with pytest.raises(InvalidParameterError, match="no stable loop"):
        sampled_data_truth(sampled._failed(direct.setup, "direct", "realizable", "x"))


def test_setup_uses_the_exact_zoh_with_delay():
    st = sampled.sampled_setup(RATE, 0.5)
    ref = zoh_with_delay(hdd_models().P_id, 1 / RATE, 0.5 / RATE)
    w = np.geomspace(10.0, 0.99 * math.pi * RATE, 200)
    assert_allclose(freqresp(st.P_id, w), freqresp(ref, w), rtol=1e-12)

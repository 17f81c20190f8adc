"""Tests of dostudy.studies.hdd.design_level and the study's choice of its Q."""

import dataclasses
import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.studies import hdd
from dostudy.studies.hdd import design_level, pipeline
from dostudy.studies.hdd.config import CONFIG, StudyConfig


@pytest.fixture(scope="module")
def paper():
    return pipeline.design_level_check(0.0)


@pytest.fixture(scope="module")
def chosen():
    return pipeline.design_level_check(pipeline.realizable_level())


def test_paper_level_q_fails_the_rule_for_the_stated_reasons(paper):
    # the paper-level Q: |Q| near 0 dB above 1 MHz and C_DO some 110 dB above C there
    assert not paper.passes
    assert paper.q_hf_gain_db > CONFIG.q_rolloff_max_db
    assert paper.cdo_excess_db > CONFIG.cdo_excess_max_db
    assert any("|Q|" in r for r in paper.reasons) and any("C_DO exceeds" in r for r in paper.reasons)
    # the study's paper-level Q is the central (Riccati) controller: strictly proper, yet |Q| stays
    # at 0 dB far above 1 MHz (its roll-off lies in the GHz range): not a low-pass filter in any band
    # a servo sees (the LMI point of the same level had Q(inf) = -1.88)
    assert paper.q_inf == 0.0 and paper.q_hf_gain_db > -1.0


def test_chosen_level_is_the_first_that_passes(chosen):
    assert chosen.passes and chosen.reasons == ()
    ladder = (0.0, *CONFIG.noise_weight_gains)
    k = ladder.index(chosen.noise_gain)
    assert k > 0
    for g in ladder[:k]:  # every earlier level fails (part 1 or part 2)
        q = pipeline.q_design_at(g).Q
        assert design_level.q_rule_reasons(q) or not pipeline.design_level_check(g).passes
    # what the rule states, recomputed here on a finer grid than the module's
    qd = pipeline.q_design_at(chosen.noise_gain)
    f = np.geomspace(CONFIG.q_rolloff_hz, 1e3 * CONFIG.q_rolloff_hz, 400)
    q = np.abs(control.frequency_response(qd.Q, 2 * math.pi * f).magnitude).ravel()
    assert 20 * np.log10(q.max()) <= CONFIG.q_rolloff_max_db + 0.1
    assert np.all(np.real(qd.Q.poles()) < 0)
    study = hdd.build_study()
    assert study.q_design is qd and study.interpretation.design_level == "realizable"
    lo, hi = CONFIG.cdo_excess_band_hz
    fb = np.geomspace(lo, hi, 400)
    g_do = np.abs(control.frequency_response(study.proposed.C_DO, 2 * math.pi * fb).magnitude).ravel()
    g_c = np.abs(control.frequency_response(study.outer.C, 2 * math.pi * fb).magnitude).ravel()
    assert 20 * np.log10(np.max(g_do / g_c)) <= CONFIG.cdo_excess_max_db + 0.1
    # the cost in the paper's objective is positive and a few per cent
    assert 0.0 < chosen.objective_gamma / 3.0920 - 1.0 < 0.1


def test_a_stricter_rule_picks_a_later_level(chosen, monkeypatch):
    # the rule is live: with the C_DO bound 1 dB below what the chosen level reaches, it fails
    strict = dataclasses.replace(CONFIG, cdo_excess_max_db=chosen.cdo_excess_db - 1.0)
    monkeypatch.setattr(design_level, "CONFIG", strict)
    qd = pipeline.q_design_at(chosen.noise_gain)
    _, do = pipeline.realize_proposed(qd)
    r = design_level.realizability(qd, do, hdd.build_study().outer.C, noise_gain=chosen.noise_gain)
    assert not r.passes and any("C_DO exceeds" in x for x in r.reasons)


def test_sensor_noise_response_against_a_direct_computation():
    study = hdd.build_study(design_level="paper", metric_loop="do", baseline_rule="w1_cutoff")
    loop = study.loops["none"]
    r = design_level.sensor_noise_response(loop, study.models.P_id)
    # T = L/(1+L) as its own state-space model, integrated on a different grid
    T = control.feedback(loop.L_total, 1)
    f = np.geomspace(1.0, 1e6, 20001)
    t = np.abs(control.frequency_response(T, 2 * math.pi * f).magnitude).ravel()
    assert_allclose(r.position_rms, np.sqrt(np.trapezoid(t**2, f)), rtol=1e-3)
    assert_allclose(r.t_peak_db, 20 * np.log10(t.max()), atol=0.05)


def test_config_validates_the_rule():
    with pytest.raises(InvalidParameterError, match="strictly increasing"):
        StudyConfig(noise_weight_gains=(1e-2, 1e-3))
    with pytest.raises(InvalidParameterError, match="noise_weight_hf_ratio"):
        StudyConfig(noise_weight_hf_ratio=0.5)
    with pytest.raises(InvalidParameterError):
        StudyConfig(cdo_excess_band_hz=(1e6, 1e5))
    with pytest.raises(InvalidParameterError):
        StudyConfig(q_rolloff_max_db=float("nan"))

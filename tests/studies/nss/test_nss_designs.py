"""The DO designs on the NSS benchmark: DO plant, Theorem 1, equal r1, cover, small gain, every case."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import linalg

from dostudy.do.metric import nyquist_metrics
from dostudy.errors import InvalidParameterError
from dostudy.lti.sampling import zoh_with_delay
from dostudy.studies.nss.comparison import design_comparison, design_set, disturbance_breakdown
from dostudy.studies.nss.config import NSSDOConfig
from dostudy.studies.nss.designs import (
    case_loop,
    do_plant,
    nominal_choice_effect,
    realized_do_loop_poles,
    recheck_q,
    response,
)
from dostudy.studies.nss.disturbances import flutter_filters
from dostudy.studies.nss.evaluation import stationary_pes_variance
from dostudy.studies.nss.margins import discrete_margins
from dostudy.studies.nss.robust import cover_check, failing_cases, small_gain_certificate

DO_NAMES = ("conventional", "proposed", "proposed_pf", "robust")


@pytest.fixture(scope="module")
def set_v2():
    return design_set(2)


@pytest.fixture(scope="module")
def set_v1():
    return design_set(1)


def test_do_plant_without_notch_is_the_zoh_model_with_the_delay(plants_v2):
    p = plants_v2.params
    one = control.tf([1.0], [1.0], p.input_sample_time)
    G = do_plant(plants_v2, plants_v2.P_n, fast_controller=one)
    ref = zoh_with_delay(plants_v2.P_n, p.sample_time, plants_v2.input_delay)
    f = np.geomspace(1.0, 0.5 / p.sample_time, 300)
    assert_allclose(response(G, f), response(ref, f), rtol=1e-9)


def test_do_plant_is_the_open_loop_over_the_slow_controller(plants_v2, set_v2):
    ks = set_v2["proposed"].slow_controller
    case = case_loop(plants_v2, plants_v2.P_pert[4], ks, loop_gain=1.1)
    G = do_plant(plants_v2, plants_v2.P_pert[4], loop_gain=1.1)
    f = np.linspace(50.0, 13000.0, 200)
    z = np.exp(2j * math.pi * f * plants_v2.params.sample_time)
    assert_allclose(case.open_loop(z), response(ks, f) * response(G, f), rtol=1e-7)


@pytest.mark.parametrize("name", ["proposed", "proposed_pf", "robust"])
def test_theorem1_rechecked_independently(set_v2, name):
    qd = set_v2[name].q_design
    r = recheck_q(qd)
    assert r.stable and r.spectral_radius < 1.0
    assert_allclose(r.spectral_radius, qd.theorem1.spectral_radius, rtol=1e-6)
    assert_allclose(r.weighted_norm, qd.gamma, rtol=1e-4)
    assert qd.q_stable


@pytest.mark.parametrize("name", ["proposed", "proposed_pf", "robust"])
def test_realized_do_loop_alone_is_stable(set_v2, name):
    assert realized_do_loop_poles(set_v2[name]) < 1.0


def test_recheck_fails_for_a_destabilizing_q(set_v2):
    qd = set_v2["proposed"].q_design
    # a static Q = 1.5: the Q-loop gain Q P / (1 - Q) = -3 P(1) ~ -3, positive feedback
    bad = qd.__class__(**{**qd.__dict__, "Q": control.ss([], [], [], [[1.5]], qd.dt)})
    r = recheck_q(bad)
    assert not r.stable and r.spectral_radius > 1.0 and math.isinf(r.weighted_norm)


def test_equal_r1_baseline_is_equal(set_v2, plants_v2):
    conv, prop = set_v2["conventional"], set_v2["proposed"]
    # 1e-3: r1 is read from nyquist_metrics' refined grid, Brent stops at its resolution (1.3e-4 here)
    assert_allclose(conv.info["r1"], prop.info["r1"], rtol=1e-3)
    # r1 = 1 / max|S| of the same loop, read from the unit-circle margins
    for d in (conv, prop):
        m = discrete_margins(case_loop(plants_v2, plants_v2.P_f, d.slow_controller))
        assert_allclose(d.info["r1"], 10 ** (-m.sensitivity_peak_db / 20), rtol=1e-3)
    # and it is a real constraint: a wider Q loses r1
    from dostudy.studies.nss.designs import conventional_design
    wider = conventional_design(2, bandwidth_hz=1.5 * conv.info["bandwidth_hz"])
    assert wider.info["r1"] < 0.95 * prop.info["r1"]


def test_r1_is_nyquist_metrics_of_the_series_loop(plants_v2, set_v2):
    d = set_v2["proposed"]
    L = control.series(do_plant(plants_v2, plants_v2.P_f), d.slow_controller)
    assert_allclose(nyquist_metrics(L).r1, d.info["r1"], rtol=1e-9)


def test_robust_cover_holds_on_the_denser_grid_and_fails_when_lowered(set_v2):
    data = set_v2["robust_data"]
    cover, unc, W = data["cover"], data["uncertainty"], data["fit"]["weight"]
    assert cover.covered and cover.min_ratio >= 1.0
    assert cover.points > NSSDOConfig().cover_fit_points
    # the envelope on the check grid is recomputed from the rows
    assert_allclose(unc.envelope, np.max(unc.magnitude, axis=0))
    assert unc.magnitude.shape[0] == 54
    lowered = control.tf(W.num, W.den, W.dt) * (0.98 / cover.min_ratio)
    c2 = cover_check(lowered, unc)
    assert not c2.covered and c2.min_ratio < 1.0


def test_small_gain_certificate_independent_and_failing_when_weight_raised(set_v2, plants_v2):
    d, W = set_v2["robust"], set_v2["robust_data"]["fit"]["weight"]
    cert = small_gain_certificate(d, W)
    assert cert.certified and cert.realized_norm < 1.0 and cert.plants_stable
    # independent lower bound on a dense grid: |W T| with T = L / (1 + L) of the realized DO loop
    f = np.linspace(1.0, 0.5 / plants_v2.params.sample_time, 40000)
    L = response(do_plant(plants_v2, plants_v2.P_f), f) * response(d.C_DO, f)
    grid_peak = float(np.max(np.abs(response(W, f) * L / (1 + L))))
    assert grid_peak <= cert.realized_norm * (1 + 1e-5)
    assert grid_peak >= 0.97 * cert.realized_norm
    raised = control.tf(W.num, W.den, W.dt) * (1.05 / cert.realized_norm)
    assert not small_gain_certificate(d, raised).certified


@pytest.mark.parametrize("name", ("reference", *DO_NAMES))
def test_every_v2_case_stable(set_v2, plants_v2, name):
    d = set_v2[name]
    radii = [case_loop(plants_v2, P, d.slow_controller, loop_gain=g).spectral_radius
             for g in (1.0, 1.1, 0.9) for P in plants_v2.P_pert]
    assert len(radii) == 54 and max(radii) < 1.0


def test_v1_failing_cases_table_lists_exactly_the_unstable_cases(set_v1, plants_v1):
    """On v1 (+-15 % resonance shifts) the DOs designed on v1's P_f lose some cases: the table says which."""
    table = failing_cases(1, set_v1)
    for name in ("reference", *DO_NAMES):
        d = set_v1[name]
        unstable = {(m, g) for g in (1.0, 1.1, 0.9) for m, P in enumerate(plants_v1.P_pert, start=1)
                    if not case_loop(plants_v1, P, d.slow_controller, loop_gain=g).stable}
        mine = table[table.design == name]
        listed = set(zip(mine.model, mine.loop_gain, strict=True))
        assert listed == unstable
    assert not (table.design == "reference").any()
    assert (table.spectral_radius >= 1.0).all()
    assert ((table.unstable_pole_hz >= 0) & (table.unstable_pole_hz <= 13200.0)).all()


def _total_variance_one_lyapunov(case, params) -> float:
    """Every random input at once (force channels, sensor noise, nine flutter drives): one Lyapunov."""
    cl = case.closed_loop
    A, n, m = cl.A, cl.A.shape[0], case.ratio
    sig_f = params.force_sigma_at_ts * math.sqrt(m)
    filters = flutter_filters(params, case.sample_time)
    nf = sum(f.nstates for f in filters)
    Af = linalg.block_diag(*[np.asarray(f.A, dtype=float) for f in filters])
    Bf = linalg.block_diag(*[np.asarray(f.B, dtype=float) * a
                             for f, a in zip(filters, params.flutter_amplitude, strict=True)])
    Cf = np.hstack([np.asarray(f.C, dtype=float) for f in filters])
    Df = np.hstack([np.asarray(f.D, dtype=float) * a for f, a in zip(filters, params.flutter_amplitude,
                                                                      strict=True)])
    bd, dd = cl.B[:, :1], cl.D[:1, :1]
    As = np.block([[Af, np.zeros((nf, n))], [bd @ Cf, A]])
    Bs = np.block([[np.zeros((nf, m)), np.zeros((nf, 1)), Bf],
                   [cl.B[:, 1:] * sig_f, bd * params.sensor_sigma, bd @ Df]])
    Cs = np.hstack([dd @ Cf, cl.C[:1]])
    Ds = np.hstack([cl.D[:1, 1:] * sig_f, dd * params.sensor_sigma, dd @ Df])
    X = linalg.solve_discrete_lyapunov(As, Bs @ Bs.T)
    return float((Cs @ X @ Cs.T + Ds @ Ds.T)[0, 0])


@pytest.mark.parametrize("name", ["reference", "proposed", "robust"])
def test_breakdown_sums_to_the_total_stationary_variance(set_v2, plants_v2, dist_params, name):
    d = set_v2[name]
    b = disturbance_breakdown(2, {name: d})
    row = b[(b.model == 7) & (b.loop_gain == 1.1)].iloc[0]
    case = case_loop(plants_v2, plants_v2.P_pert[6], d.slow_controller, loop_gain=1.1)
    total = _total_variance_one_lyapunov(case, dist_params)
    # tolerance: the unscaled one-shot Lyapunov loses ~5 digits on this loop (evaluation.py)
    assert_allclose(row.var_force + row.var_sensor_noise + row.var_flutter, total, rtol=1e-4)
    assert_allclose(row.var_random, stationary_pes_variance(case, dist_params).total, rtol=1e-12)


def test_design_comparison_counts_match_the_table(set_v2):
    ds = {k: set_v2[k] for k in ("reference", "proposed")}
    r = design_comparison(2, revolutions=20, designs=ds)
    t = r.table
    assert len(t) == 108 and set(t.design) == {"reference", "proposed"}
    ref = t[t.design == "reference"].set_index(["model", "loop_gain"])
    prop = t[t.design == "proposed"].set_index(["model", "loop_gain"])
    n_better = int((prop.nrpe_3sigma < ref.nrpe_3sigma).sum())
    assert r.summary.loc["proposed", "n_nrpe_improved"] == n_better == r.answer["nrpe_improved_cases"]
    assert r.summary.loc["reference", "n_nrpe_improved"] == 0
    assert_allclose(r.summary.loc["proposed", "nrpe_mean"], prop.nrpe_3sigma.mean())
    channels = {"force", "sensor_noise", "flutter", "rro"}
    assert set(r.answer["rejects"]) | set(r.answer["amplifies"]) <= channels
    assert r.answer_design == "proposed"


def test_design_comparison_answers_for_the_named_design(set_v2):
    ds = {"reference": set_v2["reference"], "mine": set_v2["proposed"]}
    r = design_comparison(2, revolutions=5, designs=ds, answer_design="mine")
    assert r.answer_design == "mine"
    assert r.answer["nrpe_improved_cases"] == r.summary.loc["mine", "n_nrpe_improved"]
    with pytest.raises(InvalidParameterError, match="'proposed'"):
        design_comparison(2, revolutions=5, designs=ds)
    with pytest.raises(InvalidParameterError, match="'reference'"):
        design_comparison(2, revolutions=5, designs={"mine": set_v2["proposed"]}, answer_design="mine")


def test_config_and_version_errors_name_the_field():
    with pytest.raises(InvalidParameterError, match="cover_margin"):
        NSSDOConfig(cover_margin=0.9)
    with pytest.raises(InvalidParameterError, match="cover_check_points"):
        NSSDOConfig(cover_check_points=10)
    with pytest.raises(InvalidParameterError, match="version"):
        design_set(3)


def test_nominal_with_or_without_notch_changes_only_the_realization():
    """Eq. (12) is the mixed-sensitivity problem of the DO loop C_DO G: P_n only parametrizes it."""
    eff = nominal_choice_effect(2)
    a, b = eff["without_notch"], eff["with_notch"]
    assert (a["nominal_order"], b["nominal_order"]) == (3, 11)
    # the notch chain's extra states (38 against 30 before the reduction) weigh less than the
    # study's Hankel-tail bound (NSSDOConfig.minimal_tail_rtol): both reduced C_DO are the same size
    assert b["cdo_order"] == a["cdo_order"]
    assert_allclose(b["cdo_pole_radius"], a["cdo_pole_radius"], rtol=1e-6)
    assert_allclose(a["gamma"], b["gamma"], rtol=1e-6)
    assert_allclose(a["r1"], b["r1"], rtol=1e-5)


def test_robust_v1_is_certified_after_lowering_w1(set_v1):
    d, W = set_v1["robust"], set_v1["robust_data"]["fit"]["weight"]
    cert = small_gain_certificate(d, W)
    assert cert.certified and cert.realized_norm < 1.0
    assert d.info["certified"] and 0 < d.info["w1_scale"] <= 1.0
    assert set_v1["robust_data"]["cover"].covered

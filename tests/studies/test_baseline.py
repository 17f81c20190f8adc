"""Tests of dostudy.studies.hdd.baseline: the equal-r1 conventional DO, its trade-off table, the paper match.

The expectations are computed here independently: ``r1`` from python-control's own frequency
response of ``P_id (C + C_DO)`` (not the servo interconnection, not dostudy's margin engine),
the bands and the PES from the study's :func:`improvement_bands` and ``analytic_variance``.
The loops come from the HDD plants and the outer controller of the config (cheap); the loop
the conventional DO is compared with is any stable loop, so the tests do not depend on the
(slow, changing) proposed design.
"""

import math

import control
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy import optimize

from dostudy.do.conventional import conventional_do
from dostudy.errors import InvalidParameterError, OptimizationError
from dostudy.models import hdd_models
from dostudy.servo.limits import conventional_do_stability_limit
from dostudy.servo.loop import servo_loop
from dostudy.servo.outer import outer_loop
from dostudy.studies.hdd import baseline as bl
from dostudy.studies.hdd import claim_rules
from dostudy.studies.hdd.config import CONFIG
from dostudy.studies.hdd.measures import analytic_variance, band_covering, frequency_grid, improvement_bands


@pytest.fixture(scope="module")
def plant():
    m = hdd_models()
    C = outer_loop(
        m.P_n,
        m.P_id,
        crossover_hz=CONFIG.outer_crossover_hz,
        regulator_zeta=CONFIG.regulator_zeta,
        estimator_ratio=CONFIG.estimator_ratio,
        estimator_zeta=CONFIG.estimator_zeta,
    ).C
    return m.P_n, m.P_id, C


def independent_r1(P_id, C, do=None) -> float:
    """``min_w |1 + P_id (C + C_DO)(j w)|`` by python-control on a dense grid, refined by Brent."""
    Ctot = control.ss(C) if do is None else control.parallel(control.ss(C), do.C_DO)
    L = control.series(Ctot, control.ss(P_id))
    w = np.geomspace(1.0, 1e7, 6000)
    mag = np.abs(1.0 + np.asarray(control.frequency_response(L, w).complex).ravel())
    k = int(np.argmin(mag))
    lo, hi = math.log(w[max(k - 1, 0)]), math.log(w[min(k + 1, w.size - 1)])
    r = optimize.minimize_scalar(
        lambda lw: abs(1.0 + complex(L(1j * math.exp(lw)))),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return float(min(r.fun, mag[k], 1.0))  # |1 + L(j inf)| = 1 (strictly proper loop)


# ---------------------------------------------------------------- equal_r1_bandwidth
@pytest.mark.parametrize(("family", "order"), [("butterworth", 2), ("binomial", 3)])
def test_equal_r1_rechecked_on_an_independently_built_loop(plant, family, order):
    P_n, P_id, C = plant
    r1_none = independent_r1(P_id, C)
    target = 0.92 * r1_none
    res = bl.equal_r1_bandwidth(P_n, P_id, C, target, family=family, order=order)
    assert (res.family, res.order, res.target_r1) == (family, order, target)
    do = conventional_do(P_n, bandwidth_hz=res.bandwidth_hz, order=order, family=family)
    assert servo_loop(P_id, C, do).stable
    r1 = independent_r1(P_id, C, do)
    assert_allclose(r1, target, rtol=1e-6)
    assert_allclose(res.r1, r1, rtol=1e-6)
    assert_allclose(res.r1_no_do, r1_none, rtol=1e-6)
    assert res.bandwidth_hz < res.stability_limit_hz
    # the bandwidth is where r1 crosses the target from above: a wider Q is less robust
    wider = conventional_do(P_n, bandwidth_hz=1.01 * res.bandwidth_hz, order=order, family=family)
    assert (
        independent_r1(P_id, C, wider)
        < target
        < independent_r1(
            P_id, C, conventional_do(P_n, bandwidth_hz=res.bandwidth_hz / 1.01, order=order, family=family)
        )
    )
    # margins of the same loop
    mg = control.stability_margins(control.series(control.parallel(control.ss(C), do.C_DO), control.ss(P_id)))
    assert_allclose(res.pm_deg, mg[1], rtol=1e-3)
    assert res.gm_db > 0


def test_r1_decreases_over_the_stable_branch(plant):
    P_n, P_id, C = plant
    lim = conventional_do_stability_limit(P_n, P_id, C, family="butterworth", order=2)
    bws = np.geomspace(50.0, 0.97 * lim.stable_hz, 12)
    r1 = [
        independent_r1(P_id, C, conventional_do(P_n, bandwidth_hz=b, order=2, family="butterworth"))
        for b in bws
    ]
    assert np.all(np.diff(r1) < 0)
    assert r1[0] < independent_r1(P_id, C)
    res = bl.equal_r1_bandwidth(P_n, P_id, C, 0.5 * (r1[3] + r1[4]), family="butterworth", order=2)
    assert res.monotone and res.n_crossings == 1
    assert np.all(np.diff(res.scan_r1) <= 1e-9)
    assert bws[3] < res.bandwidth_hz < bws[4]


def test_unattainable_targets_raise_typed_errors(plant):
    P_n, P_id, C = plant
    r1_none = independent_r1(P_id, C)
    with pytest.raises(OptimizationError, match="loop without DO"):
        bl.equal_r1_bandwidth(P_n, P_id, C, 1.01 * r1_none)
    with pytest.raises(OptimizationError, match="lowest bandwidth"):
        bl.equal_r1_bandwidth(P_n, P_id, C, 0.995 * r1_none, bracket_hz=(1500.0, 1.0e5), n_scan=4)
    with pytest.raises(OptimizationError, match="no crossing"):
        bl.equal_r1_bandwidth(P_n, P_id, C, 1e-9, n_scan=5)
    with pytest.raises(InvalidParameterError):
        bl.equal_r1_bandwidth(P_n, P_id, C, -0.1)
    with pytest.raises(InvalidParameterError, match="family"):
        bl.equal_r1_bandwidth(P_n, P_id, C, 0.5, family="chebyshev")


# ---------------------------------------------------------------- conventional_tradeoff
def test_tradeoff_rows_agree_with_direct_computation(plant):
    P_n, P_id, C = plant
    other = servo_loop(P_id, C, conventional_do(P_n, bandwidth_hz=700.0, order=3, family="binomial"))
    lim = conventional_do_stability_limit(P_n, P_id, C, family="butterworth", order=2)
    bw_bad = 1.5 * lim.unstable_hz
    ref_bad = servo_loop(P_id, C, conventional_do(P_n, bandwidth_hz=bw_bad, order=2))
    assert not ref_bad.stable
    grid = (1.0, 1.0e5, 600)
    tab = bl.conventional_tradeoff(
        P_n,
        P_id,
        C,
        [900.0, bw_bad],
        families=("butterworth",),
        orders=(2,),
        proposed_loop=other,
        band_grid_hz=grid,
    )
    assert list(tab.columns) == list(bl.TRADEOFF_COLUMNS) + list(bl._COMPARISON_COLUMNS)
    assert len(tab) == 2 and not tab.isna().any().any()
    good, bad = tab.iloc[0], tab.iloc[1]

    do900 = conventional_do(P_n, bandwidth_hz=900.0, order=2, family="butterworth")
    ref = servo_loop(P_id, C, do900)
    assert bool(good["stable"]) and not bool(bad["stable"])
    assert_allclose(good["r1"], independent_r1(P_id, C, do900), rtol=1e-6)
    mg = control.stability_margins(
        control.series(control.parallel(control.ss(C), do900.C_DO), control.ss(P_id))
    )
    assert_allclose(good["pm_deg"], mg[1], rtol=1e-3)
    f = frequency_grid(*grid)
    for nm, sig, paper in (("S", "u_Pin", CONFIG.paper_S_band_hz), ("T", "y", CONFIG.paper_T_band_hz)):
        bands = improvement_bands(ref.transfer(sig), other.transfer(sig), f)
        band = band_covering(bands, *paper)
        assert band is not None and bool(good[f"{nm}_has_band"])
        assert_allclose([good[f"{nm}_band_lo_hz"], good[f"{nm}_band_hi_hz"]], band, rtol=1e-9)
        assert good[f"{nm}_n_bands"] == len(bands)
    fs = CONFIG.fs_hz
    v_ref = analytic_variance(ref.transfer("y"), fs, "white")
    v_new = analytic_variance(other.transfer("y"), fs, "white")
    v_none = analytic_variance(servo_loop(P_id, C).transfer("y"), fs, "white")
    assert_allclose(good["pes_var"], v_ref, rtol=1e-9)
    assert_allclose(good["pes_improvement_pct"], 100 * (1 - v_new / v_ref), rtol=1e-7, atol=1e-9)
    assert_allclose(good["pes_change_vs_none_pct"], 100 * (1 - v_ref / v_none), rtol=1e-7, atol=1e-9)
    for k, v in bl.UNSTABLE_SENTINELS.items():
        assert bad[k] == v, k


def test_tradeoff_without_proposed_loop_and_bad_arguments(plant):
    P_n, P_id, C = plant
    tab = bl.conventional_tradeoff(P_n, P_id, C, [500.0], families=("binomial",), orders=(2,))
    assert list(tab.columns) == list(bl.TRADEOFF_COLUMNS)
    with pytest.raises(InvalidParameterError):
        bl.conventional_tradeoff(P_n, P_id, C, [-1.0])
    with pytest.raises(InvalidParameterError, match="family"):
        bl.conventional_tradeoff(P_n, P_id, C, [500.0], families=("elliptic",))


# ---------------------------------------------------------------- the paper match
def _row(**kw):
    base = dict(
        family="butterworth",
        order=2,
        bandwidth_hz=1.0,
        stable=True,
        S_has_band=True,
        S_band_lo_hz=500.0,
        S_band_hi_hz=3000.0,
        T_has_band=True,
        T_band_lo_hz=430.0,
        T_band_hi_hz=3000.0,
        pes_improvement_pct=10.8,
    )
    base.update(kw)
    return base


def test_match_rule_on_a_hand_made_table():
    third = 2.0 ** (1.0 / 3.0)
    rows = [
        _row(bandwidth_hz=1.0),  # exact
        _row(
            bandwidth_hz=2.0,
            S_band_lo_hz=500 * third * (1 - 1e-9),
            T_band_lo_hz=430 / third * (1 + 1e-9),
            pes_improvement_pct=10.8 * 1.0499,
        ),  # all just inside
        _row(bandwidth_hz=3.0, S_band_lo_hz=500 * third * 1.001),  # S edge just outside
        _row(bandwidth_hz=4.0, T_band_lo_hz=430 / third / 1.001),  # T edge just outside
        _row(bandwidth_hz=5.0, pes_improvement_pct=10.8 * 0.9499),  # PES just outside
        _row(bandwidth_hz=6.0, S_has_band=False, S_band_lo_hz=0.0, S_band_hi_hz=0.0),  # no S band
        _row(bandwidth_hz=7.0, stable=False),  # unstable: never a candidate
    ]
    pm = bl.match_table(pd.DataFrame(rows))
    t = pm.table
    assert t["S_match"].tolist() == [True, True, False, True, True, False, False]
    assert t["T_match"].tolist() == [True, True, True, False, True, True, False]
    assert t["pes_match"].tolist() == [True, True, True, True, False, True, False]
    assert t["match_all"].tolist() == [True, True, False, False, False, False, False]
    assert pm.any_match and pm.n_candidates == 6
    assert (pm.n_S_match, pm.n_T_match, pm.n_pes_match, pm.n_match_all, pm.n_S_and_T_match) == (4, 5, 5, 2, 3)
    assert pm.best["bandwidth_hz"] == 1.0 and pm.best["distance"] == 0.0
    pen = math.log2(CONFIG.band_grid_hz[1] / CONFIG.band_grid_hz[0])
    assert_allclose(t["distance"].iloc[5], pen**2, rtol=1e-12)
    assert_allclose(t["distance"].iloc[2], math.log2(third * 1.001) ** 2, rtol=1e-9)
    assert t["distance"].iloc[6] == math.inf
    # the tolerances are the claims rules
    assert bl.EDGE_FACTOR == claim_rules.BAND_FACTOR and bl.PES_RTOL == claim_rules.REL_TOL


def test_match_rule_when_the_proposed_loop_improves_nowhere():
    rows = [
        _row(
            bandwidth_hz=b,
            S_has_band=False,
            S_band_lo_hz=0.0,
            S_band_hi_hz=0.0,
            T_has_band=False,
            T_band_lo_hz=0.0,
            T_band_hi_hz=0.0,
            pes_improvement_pct=p,
        )
        for b, p in ((1.0, -30.0), (2.0, -5.0), (3.0, 10.5))
    ]
    pm = bl.match_table(pd.DataFrame(rows))
    assert not pm.any_match and not pm.any_S_match and not pm.any_T_match
    assert pm.n_pes_match == 1 and pm.best["bandwidth_hz"] == 3.0
    assert np.all(np.isfinite(pm.table["distance"]))
    with pytest.raises(InvalidParameterError, match="no stable row"):
        bl.match_table(pd.DataFrame([_row(stable=False)]))
    with pytest.raises(InvalidParameterError, match="lacks columns"):
        bl.match_table(pd.DataFrame([{"stable": True}]))


def test_paper_match_search_end_to_end_on_a_small_grid(plant):
    P_n, P_id, C = plant
    other = servo_loop(P_id, C, conventional_do(P_n, bandwidth_hz=700.0, order=3, family="binomial"))
    pm = bl.paper_match_search(
        P_n,
        P_id,
        C,
        other,
        families=("butterworth",),
        orders=(2,),
        n_bandwidths=3,
        band_grid_hz=(1.0, 1e5, 400),
    )
    t = pm.table
    assert len(t) == 3 and t["stable"].all() and not t.isna().any().any()
    assert t["bandwidth_hz"].iloc[0] == pytest.approx(100.0)
    assert pm.n_candidates == 3 and pm.best["distance"] == t["distance"].min()
    assert pm.n_match_all == int(t["match_all"].sum())


def test_unstable_rows_follow_the_study_convention():
    """The baseline tables, the robustness map and the fronts mark an unstable loop alike."""
    from dostudy.studies.hdd.measures import UNSTABLE_METRICS
    from dostudy.studies.hdd.robustness import UNSTABLE_SENTINELS as MAP

    same = {"r1": "r1", "gm_db": "gm_db", "pm_deg": "pm_deg", "pes_var": "pes_variance",
            "pes_change_vs_none_pct": "pes_improvement_pct", "pes_improvement_pct": "pes_improvement_pct"}
    for col, key in same.items():
        assert bl.UNSTABLE_SENTINELS[col] == UNSTABLE_METRICS[key] == MAP[key], col
    # a PES change of an unstable loop is below any a stable loop can have (not 0 %)
    assert bl.UNSTABLE_SENTINELS["pes_change_vs_none_pct"] == -math.inf

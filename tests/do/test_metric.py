"""Tests of dostudy.do.metric: Section 3.3 (eqs. 22-23) and Propositions 1-2."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.do.metric import (
    NyquistMetrics,
    nyquist_metrics,
    optimize_compensator,
    proposition_table,
    unified_metric,
)
from dostudy.errors import (
    IllPosedError,
    ImaginaryAxisError,
    ImproperModelError,
    InvalidParameterError,
    OptimizationError,
)
from dostudy.lti.margins import LoopMargins, closed_loop_poles, loop_margins


def fr_abs(sys, w):
    """|sys(j w)| for w [rad/s]."""
    return np.abs(np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel())


def third_order(k: float) -> control.TransferFunction:
    """L = k / (s (s + 1) (s + 2)): w_180 = sqrt(2), |L(j w_180)| = k/6, stable iff k < 6."""
    return control.tf([k], [1.0, 3.0, 2.0, 0.0])


# ---------------------------------------------------------------- known margins


@given(k=st.floats(0.3, 5.5))
def test_third_order_loop_analytic(k):
    met = nyquist_metrics(third_order(k), alpha=0.3)
    assert_allclose(met.w_180, [math.sqrt(2.0)], rtol=1e-10, atol=0)
    assert_allclose(met.gm, 6.0 / k, rtol=1e-9, atol=0)
    # |L| decreases monotonically, so the tail beyond w_180 peaks at w_180: r2 = k/6
    assert_allclose(met.r2, k / 6.0, rtol=1e-9, atol=0)
    # gain crossover: k^2 = w^2 (w^2 + 1)(w^2 + 4)
    wc = met.w_c[0]
    assert_allclose(wc**2 * (wc**2 + 1) * (wc**2 + 4), k**2, rtol=1e-9, atol=0)
    assert_allclose(met.pm, 90.0 - math.degrees(math.atan(wc) + math.atan(wc / 2)), rtol=1e-9, atol=1e-9)
    # r1 against python-control's stability margin (an independent polynomial method)
    sm = control.stability_margins(third_order(k))[2]
    assert_allclose(met.r1, sm, rtol=1e-7, atol=1e-12)
    assert_allclose(met.M, 0.3 * met.r1 + 0.7 * 6.0 / k, rtol=1e-12, atol=0)
    assert met.closed_loop_stable


def test_third_order_unstable_detected():
    met = nyquist_metrics(third_order(7.0))
    assert not met.closed_loop_stable
    assert met.gm < 1.0 and met.r1 > 0.0  # r1 alone cannot tell the loop is unstable
    assert np.max(closed_loop_poles(third_order(7.0)).real) > 0


def test_first_order_loop_no_phase_crossover():
    k = 4.0
    met = nyquist_metrics(control.tf([k], [1.0, 1.0]))
    wc = math.sqrt(k * k - 1)
    assert_allclose(met.w_c, [wc], rtol=1e-10, atol=0)
    assert_allclose(met.pm, 180.0 - math.degrees(math.atan(wc)), rtol=1e-10, atol=0)
    assert met.w_180.size == 0 and math.isinf(met.gm)
    # |1 + L|^2 = ((1 + k)^2 + w^2)/(1 + w^2) >= 1, approached as w -> inf
    assert_allclose(met.r1, 1.0, rtol=1e-12, atol=1e-12)
    # documented fallback: r2 = sup |L| beyond the gain crossover = 1
    assert_allclose(met.r2, 1.0, rtol=1e-9, atol=0)
    assert met.r2_basis == (
        f"no qualifying phase crossover: sup |L| for w >= first gain crossover {wc:.6g} rad/s"
    )
    with pytest.raises(InvalidParameterError, match=r"no phase crossover.*w_c = \[3\.872983\]\)"):
        nyquist_metrics(control.tf([k], [1.0, 1.0]), no_crossover="raise")
    # |L| < 1 everywhere: no gain crossover either, r2 = sup |L| = L(0)
    met2 = nyquist_metrics(control.tf([0.5], [1.0, 1.0]))
    assert met2.w_c.size == 0 and math.isinf(met2.pm)
    assert_allclose(met2.r2, 0.5, rtol=1e-9, atol=0)
    assert met2.r2_basis == "no qualifying phase crossover and no gain crossover: sup |L| over all w"


def resonant_loop(zeta: float) -> control.TransferFunction:
    """10/(s (s/20 + 1)) times a resonance at 1000 rad/s of damping zeta."""
    wn = 1000.0
    return control.tf([10.0], [1 / 20, 1.0, 0.0]) * control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])


@pytest.mark.parametrize("zeta", [0.001, 0.01, 0.1])
def test_resonant_loop_against_control(zeta):
    L = resonant_loop(zeta)
    met = nyquist_metrics(L)
    gm, pm, sm, w180, wc, _ = control.stability_margins(L, returnall=True)
    assert_allclose(met.w_c, np.sort(wc), rtol=1e-8, atol=0)
    assert_allclose(met.w_180, np.sort(w180), rtol=1e-8, atol=0)
    assert_allclose(met.gain_margins, np.asarray(gm)[np.argsort(w180)], rtol=1e-7, atol=0)
    assert_allclose(met.r1, np.min(sm), rtol=1e-6, atol=1e-12)
    if zeta <= 0.01:
        # the resonance peak beyond the phase crossover is r2, close to |L| at wn:
        # |L(j wn)| = 10 / (wn |j wn/20 + 1| 2 zeta)
        peak_est = 10.0 / (1000.0 * abs(1j * 1000 / 20 + 1) * 2 * zeta)
        assert_allclose(met.r2, peak_est, rtol=2 * zeta + 1e-3, atol=0)
        assert met.w_r2 == pytest.approx(1000.0, rel=3 * zeta)
        # the refined peak is a true local maximum of |L|
        h = np.abs(fr_abs(L, met.w_r2 * np.array([1 - 1e-7, 1.0, 1 + 1e-7])))
        assert h[1] >= h[0] and h[1] >= h[2]
    else:  # well damped: the tail peaks at the phase crossover itself
        assert_allclose(met.r2, 1.0 / met.gain_margins[0], rtol=1e-9, atol=0)


def notch_loop() -> control.TransferFunction:
    """10/(s (s/20+1)(s/50+1)) with an anti-resonance at 1000 and a resonance at 1500 rad/s.

    Three phase crossovers (31.6, ~999, ~1500 rad/s; python-control agrees).
    """
    wz, wp = 1000.0, 1500.0
    base = control.tf([10.0], np.polymul([1 / 20, 1.0, 0.0], [1 / 50, 1.0]))
    return base * control.tf([1 / wz**2, 2 * 0.01 / wz, 1.0], [1 / wp**2, 2 * 0.001 / wp, 1.0])


def test_r2_rules_with_several_phase_crossovers():
    L = notch_loop()
    gm, _, _, w180, _, _ = control.stability_margins(L, returnall=True)
    order = np.argsort(w180)
    first = nyquist_metrics(L, r2_rule="first")
    after = nyquist_metrics(L, r2_rule="first_after_wc")
    last = nyquist_metrics(L, r2_rule="last")
    assert_allclose(first.w_180, np.asarray(w180)[order], rtol=1e-8, atol=0)
    assert_allclose(first.gain_margins, np.asarray(gm)[order], rtol=1e-6, atol=0)
    assert first.w_180_r2 == first.w_180[0] and last.w_180_r2 == last.w_180[-1]
    assert after.w_180_r2 == after.w_180[after.w_180 > after.w_c[0]][0]
    assert last.r2 <= after.r2 <= first.r2
    # |L| beyond 31.6 rad/s never again exceeds |L(j w_180,1)|; beyond the last crossing the
    # resonance is already past its peak: both r2 equal 1/GM at their crossing
    assert_allclose(first.r2, 1.0 / first.gain_margins[0], rtol=1e-9, atol=0)
    assert_allclose(last.r2, 1.0 / last.gain_margins[-1], rtol=1e-6, atol=0)


def test_metrics_carry_the_margins_of_the_one_engine():
    # NyquistMetrics reads its margins from dostudy.lti.margins.loop_margins (same curve)
    L = notch_loop()
    met = nyquist_metrics(L)
    assert isinstance(met, NyquistMetrics) and isinstance(met.margins, LoopMargins)
    ref = loop_margins(L)
    assert_allclose(met.w_c, ref.w_gain_crossings, rtol=1e-12, atol=0)
    assert_allclose(met.w_180, ref.w_phase_crossings, rtol=1e-12, atol=0)
    assert_allclose(met.gain_margins, ref.gain_margins, rtol=1e-12, atol=0)
    assert_allclose(met.phase_margins, ref.phase_margins_deg, rtol=1e-12, atol=0)
    assert (met.gm, met.gm_db, met.w_gm) == (ref.gm, ref.gm_db, ref.w_gm)
    assert (met.pm, met.w_pm) == (ref.pm_deg, ref.w_pm)
    assert met.r1 == ref.modulus_margin and met.w_r1 == ref.w_modulus
    assert met.closed_loop_stable is ref.closed_loop_stable
    assert_allclose(np.sort_complex(met.closed_loop_poles), np.sort_complex(ref.closed_loop_poles),
                    rtol=1e-12, atol=0)
    assert met.w_range == ref.w_range and met.n_evaluations >= ref.n_evaluations > 0


def test_state_space_and_transfer_function_agree():
    L = resonant_loop(0.01)
    a = nyquist_metrics(L)
    b = nyquist_metrics(control.ss(L))
    for name in ("r1", "r2", "pm", "gm", "M"):
        assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-7, atol=1e-12)
    assert_allclose(b.w_c, a.w_c, rtol=1e-8, atol=0)


@st.composite
def random_loops(draw):
    k = draw(st.floats(0.2, 20.0))
    p = [draw(st.floats(0.1, 100.0)) for _ in range(draw(st.integers(1, 3)))]
    wn, z = draw(st.floats(1.0, 100.0)), draw(st.floats(0.01, 0.9))
    den = np.array([1.0, 0.0])  # integrator
    for pi in p:
        den = np.polymul(den, [1.0 / pi, 1.0])
    den = np.polymul(den, [1.0 / wn**2, 2 * z / wn, 1.0])
    return control.tf([k], den)


@given(random_loops())
def test_random_loops_against_control(L):
    met = nyquist_metrics(L)
    gm, pm, sm, w180, wc, _ = control.stability_margins(L, returnall=True)
    # python-control's sm is the least *stationary* value at finite w; r1 also includes the
    # limit |1 + L(j inf)| = 1 of a strictly proper loop (smaller when the curve ends from the
    # right, e.g. a fourth-order loop whose phase tends to -360 deg)
    sm_min = float(np.min(sm)) if np.size(sm) else math.inf
    assert_allclose(met.r1, min(sm_min, 1.0), rtol=1e-6, atol=1e-10)
    assert_allclose(met.w_c, np.sort(wc), rtol=1e-7, atol=0)
    assert_allclose(met.w_180, np.sort(w180), rtol=1e-7, atol=0)
    if met.closed_loop_stable:
        assert met.r1 > 0


def test_metric_bad_input():
    L = third_order(1.0)
    for a in (-0.1, 1.5, math.nan):
        with pytest.raises(InvalidParameterError, match="alpha"):
            nyquist_metrics(L, alpha=a)
    with pytest.raises(InvalidParameterError):
        unified_metric(0.5, 0.1, alpha=2.0)
    with pytest.raises(InvalidParameterError):
        unified_metric(0.5, 0.0)
    with pytest.raises(InvalidParameterError):
        nyquist_metrics(L, r2_rule="middle")
    with pytest.raises(InvalidParameterError):
        nyquist_metrics(L, w_min=10.0, w_max=1.0)
    with pytest.raises(ImproperModelError):
        nyquist_metrics(control.tf([1.0, 1.0, 1.0], [1.0, 1.0]))
    with pytest.raises(ImaginaryAxisError):
        nyquist_metrics(control.tf([1.0], [1.0, 0.0, 4.0]))
    with pytest.raises(IllPosedError):
        nyquist_metrics(control.tf([-1.0, 0.0], [1.0, 1.0]))  # 1 + L(inf) = 0
    with pytest.raises(InvalidParameterError):
        nyquist_metrics(control.tf([0.0], [1.0, 1.0]))


def test_unified_metric_eq22():
    assert_allclose(unified_metric(0.8, 0.25, alpha=0.5), 0.5 * 0.8 + 0.5 * 4.0, rtol=1e-15, atol=0)
    assert_allclose(unified_metric(0.8, 0.25, alpha=1.0), 0.8, rtol=1e-15, atol=0)
    assert_allclose(unified_metric(0.8, 0.25, alpha=0.0), 4.0, rtol=1e-15, atol=0)


# ---------------------------------------------------------------- optimizer (eq. 23)


def base_loop(C):
    """A toy DO-like loop: 2/(s (s/5 + 1)) times the compensator and a resonance at 60 rad/s."""
    return control.tf([2.0], [0.2, 1.0, 0.0]) * control.tf([3600.0], [1.0, 2 * 0.02 * 60.0, 3600.0]) * C


def test_optimizer_finds_grid_max_and_is_deterministic():
    opt = optimize_compensator(base_loop, 2, tau_bounds=(3.0, 300.0), n_tau=8, n_zeta=5, local_maxfev=40)
    lan = opt.landscape
    assert set(lan["stage"]) == {"grid", "refine"}
    assert (lan["stage"] == "grid").sum() == 40
    stable = lan[lan["stable"]]
    assert opt.M == pytest.approx(stable["M"].max(), rel=1e-12)
    assert opt.metrics.closed_loop_stable
    assert np.all(np.isneginf(lan.loc[~lan["stable"], "M"]))
    # the returned record is consistent with a fresh evaluation
    again = nyquist_metrics(base_loop(opt.compensator))
    assert_allclose(again.M, opt.M, rtol=1e-10, atol=0)
    ((tau, zeta),) = opt.spec.complex_poles
    assert 3.0 <= tau <= 300.0 and 0.05 <= zeta <= 1.0
    # an interior optimum (tau about 36 rad/s, zeta about 0.16): no parameter at a bound of the box
    assert 10.0 < tau < 100.0 and 0.1 < zeta < 0.3 and opt.at_bounds == ()
    opt2 = optimize_compensator(base_loop, 2, tau_bounds=(3.0, 300.0), n_tau=8, n_zeta=5, local_maxfev=40)
    assert opt2.spec == opt.spec


def test_optimizer_excludes_unstable_loops():
    # high gain: slow compensators destabilize; r1 can still look fine on those
    def loop(C):
        return control.tf([6.0], [1.0, 1.0, 0.0]) * C

    opt = optimize_compensator(loop, 2, tau_bounds=(0.5, 500.0), n_tau=10, n_zeta=5, local_maxfev=40)
    assert (~opt.landscape["stable"]).any() and opt.landscape["stable"].any()
    assert opt.metrics.closed_loop_stable
    with pytest.raises(OptimizationError):
        optimize_compensator(
            lambda C: control.tf([60.0], [1.0, 0.0, 0.0]) * C * control.tf([1.0], [1.0, 1.0]),
            2,
            tau_bounds=(0.5, 5.0),
            n_tau=4,
            n_zeta=3,
        )


def test_optimizer_bad_input():
    with pytest.raises(InvalidParameterError):
        optimize_compensator(base_loop, 2, tau_bounds=(10.0, 1.0))
    with pytest.raises(InvalidParameterError):
        optimize_compensator(base_loop, 2, tau_bounds=(1.0, 10.0), structure=(1, 1))
    with pytest.raises(InvalidParameterError):
        optimize_compensator(base_loop, 0, tau_bounds=(1.0, 10.0))
    with pytest.raises(InvalidParameterError, match="alpha"):
        optimize_compensator(base_loop, 2, tau_bounds=(1.0, 10.0), alpha=1.2)


def test_optimizer_real_poles_structure_halton():
    opt = optimize_compensator(
        base_loop, 2, tau_bounds=(3.0, 300.0), structure=(0, 2), n_tau=30, max_grid=40, local_maxfev=30
    )
    assert (opt.landscape["stage"] == "grid").sum() == 40  # Halton set instead of the 900-point grid
    assert opt.spec.structure == (0, 2)


# ---------------------------------------------------------------- Propositions 1 and 2


def test_proposition_table_on_third_order_loop():
    w_c = nyquist_metrics(third_order(1.0)).w_c[0]
    tab = proposition_table(lambda C: third_order(1.0) * C, w_c=w_c)
    assert set(tab["group"]) == {"P1 distance", "P2 same tau", "P2 same -3 dB"}
    p1 = tab[tab["group"] == "P1 distance"]
    assert len(p1["filter"].unique()) == 2 and len(p1) >= 4  # a complex pair and two real poles
    for label in p1["filter"].unique():
        rows = p1[p1["filter"] == label].sort_values("tau_rad_s")
        # Proposition 1: farther poles lose less phase and leave more phase margin
        assert np.all(np.diff(rows["phase_loss_deg"]) < 0)
        assert np.all(np.diff(rows["pm_deg"]) > 0)
    same_tau = tab[tab["group"] == "P2 same tau"]
    real = same_tau[same_tau["filter"] == "two real poles"].iloc[0]
    cplx = same_tau[same_tau["filter"] != "two real poles"]
    # Proposition 2 at the same tau: any complex pair (zeta < 1) loses less phase below tau
    assert np.all(cplx["phase_loss_deg"] < real["phase_loss_deg"])
    # at the same -3 dB frequency the ranking depends on zeta: check against closed forms
    same_bw = tab[tab["group"] == "P2 same -3 dB"]
    assert_allclose(same_bw["w3db_rad_s"], 5.0 * w_c, rtol=1e-9, atol=0)
    for _, row in same_bw.iterrows():
        tau, z = row["tau_rad_s"], row["zeta"]
        if row["filter"] == "two real poles":
            expect = 2 * math.degrees(math.atan(w_c / tau))
        else:
            expect = math.degrees(math.atan2(2 * z * tau * w_c, tau * tau - w_c * w_c))
        assert_allclose(row["phase_loss_deg"], expect, rtol=1e-10, atol=1e-10)
    assert set(tab.columns) >= {"phase_loss_deg", "pm_deg", "gm_db", "r1", "r2", "M", "stable"}


# ---------------------------------------------------------------- HDD (slow)


@pytest.mark.slow
def test_hdd_do_loop_optimum():
    from dostudy.do import do_controller
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import design_q

    m = hdd_models()
    W1, W2 = table2_weights()
    qd = design_q(m.P_id, m.P_n, W1, W2, suboptimality=0.05)

    def do_loop(C):
        return do_controller(qd, m.P_n, compensator=C).open_loop(m.P_id)

    two_pi = 2 * math.pi
    opt = optimize_compensator(do_loop, 2, tau_bounds=(two_pi * 1e3, two_pi * 1e5), n_tau=12, n_zeta=6)
    assert opt.metrics.closed_loop_stable
    assert opt.M >= opt.landscape.loc[opt.landscape["stable"], "M"].max() - 1e-12
    # Proposition 1 on the HDD DO loop: far poles leave more phase margin
    tab = proposition_table(do_loop, w_c=nyquist_metrics(do_loop(opt.compensator)).w_c[0])
    p1 = tab[(tab["group"] == "P1 distance") & (tab["filter"] == "two real poles")]
    assert np.all(np.diff(p1["pm_deg"]) > 0)


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_unified_metric_edges_and_checks():
    # r1 = 0 (the loop touches -1) is a valid distance: M = (1 - alpha) / r2
    assert unified_metric(0.0, 2.0, alpha=0.5) == 0.25
    assert_allclose(unified_metric(1.0, 4.0, alpha=0.25), 0.25 + 0.75 / 4.0, rtol=1e-15)
    with pytest.raises(InvalidParameterError, match="r1 is a distance and must be >= 0"):
        unified_metric(-1e-12, 1.0)
    with pytest.raises(InvalidParameterError, match="r2"):
        unified_metric(0.5, 0.0)
    with pytest.raises(InvalidParameterError, match="alpha"):
        unified_metric(0.5, 1.0, alpha=1.5)


def test_optimizer_names_bounds_and_landscape_records():
    # structure (1, 1): parameters tau_c1, zeta_c1, tau_r1; the optimum's zeta sits on its lower bound
    opt = optimize_compensator(base_loop, 3, tau_bounds=(3.0, 300.0), structure=(1, 1), n_tau=4, n_zeta=3,
                               local_maxfev=20)
    lan = opt.landscape
    assert list(lan.columns[:3]) == ["tau_c1", "zeta_c1", "tau_r1"]
    assert (lan["stage"] == "grid").sum() == 4 * 3 * 4 and set(lan["stage"]) == {"grid", "refine"}
    assert opt.at_bounds == ("zeta_c1",)
    ((tau_c, zeta_c),) = opt.spec.complex_poles
    assert zeta_c == pytest.approx(0.05, abs=1e-3)
    assert 3.0 < tau_c < 300.0 and 3.0 < opt.spec.real_poles[0] < 300.0
    stable = lan[lan["stable"]]
    assert np.all(np.isfinite(stable[["r1", "r2", "pm_deg", "gm_db", "M"]].to_numpy()))
    assert_allclose(stable["M"], 0.5 * stable["r1"] + 0.5 / stable["r2"], rtol=1e-12)
    assert opt.r2 == pytest.approx(opt.metrics.r2, rel=1e-15) and opt.n_evaluations == len(lan)
    # a fixed zeta (equal bounds): one zeta level, taus inside the box are not at a bound
    fixed = optimize_compensator(base_loop, 3, tau_bounds=(3.0, 300.0), structure=(1, 1),
                                 zeta_bounds=(0.5, 0.5), n_tau=4, n_zeta=3, local_maxfev=20)
    assert (fixed.landscape["stage"] == "grid").sum() == 16
    assert np.all(fixed.landscape["zeta_c1"] == 0.5)
    assert fixed.at_bounds == ()
    # a box too slow for the loop: the optimum at the upper tau bound and the upper zeta bound
    edge = optimize_compensator(base_loop, 2, tau_bounds=(3.0, 6.0), zeta_bounds=(0.05, 0.3), n_tau=4,
                                n_zeta=3, local_maxfev=20)
    assert edge.spec.complex_poles == ((6.0, 0.3),)
    assert edge.at_bounds == ("tau_c1", "zeta_c1")
    # the default zeta grid has 12 levels; one start suffices
    one = optimize_compensator(base_loop, 2, tau_bounds=(3.0, 300.0), n_tau=1, n_starts=1, local_maxfev=5)
    assert (one.landscape["stage"] == "grid").sum() == 12


def test_proposition_table_checks_its_factor():
    with pytest.raises(InvalidParameterError, match="^bandwidth_factor "):
        proposition_table(lambda C: third_order(1.0) * C, w_c=1.0, bandwidth_factor=-5.0)


def test_optimizer_checks_name_the_argument():
    for nm in ("n_tau", "n_zeta", "max_grid", "n_starts"):
        with pytest.raises(InvalidParameterError, match=f"{nm} must be an integer >= 1"):
            optimize_compensator(base_loop, 2, tau_bounds=(3.0, 300.0), **{nm: 0})
    with pytest.raises(InvalidParameterError, match="tau_bounds must satisfy 0 < lo < hi"):
        optimize_compensator(base_loop, 2, tau_bounds=(3.0, 3.0))
    with pytest.raises(OptimizationError, match="no candidate on the 12-point grid over tau in"):
        optimize_compensator(
            lambda C: control.tf([60.0], [1.0, 0.0, 0.0]) * C * control.tf([1.0], [1.0, 1.0]),
            2, tau_bounds=(0.5, 5.0), n_tau=4, n_zeta=3,
        )

"""Tests of dostudy.studies.hdd.fronts and .front_readings: the HDD designs' PES reduction against robustness.

Oracles: the robustness map's own evaluation (r1 of ``nyquist_metrics``, the stationary PES, the
no-DO reference on the same plant), python-control's closed loop ``T = L/(1+L)`` and ZOH
sampling with scipy's discrete Lyapunov solver for the noise channel, brute-force dominance for
the Pareto mask, and small hand-made design tables for the verdict rule.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import solve_discrete_lyapunov

from dostudy.errors import InvalidParameterError
from dostudy.studies.hdd.front_readings import front_verdicts, operating_points, read_front
from dostudy.studies.hdd.fronts import (
    REFERENCE_DESIGN,
    FrontOptions,
    candidates,
    evaluate_fronts,
    pareto_mask,
    pes_reduction,
)
from dostudy.studies.hdd.pipeline import study_base
from dostudy.studies.hdd.robustness import DesignSpec, robustness_map
from tests.scopes import MODULE

# three bandwidths of one family (the last, 4 kHz, beyond the stability limit), two crossovers,
# the cheap proposed reading, a 3 x 3 plant grid; one refinement pass
SMALL = FrontOptions(
    families=("butterworth",),
    orders=(2,),
    n_bandwidth=3,
    refine=1,
    n_crossover=2,
    metric_loops=("do",),
    design_levels=("paper",),
    n_resonance=3,
    n_damping=3,
    executor="serial",
)


@pytest.fixture(scope=MODULE)
def fronts():
    return evaluate_fronts(SMALL)


def test_reference_reduction_is_zero_everywhere(fronts):
    ref = fronts.points[fronts.points.design == REFERENCE_DESIGN]
    assert len(ref) == 9 and ref.stable.all()
    np.testing.assert_allclose(ref.pes_reduction_pct, 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.pes_noise_reduction_pct, 0.0, atol=1e-12)


def test_points_agree_with_the_robustness_map(fronts):
    """r1, stability and PES reduction per plant equal the robustness map's (its own engine)."""
    m, _, _, outer = study_base()
    c = next(c for c in candidates(SMALL) if c.design.startswith("conventional") and "@ 100.0" in c.design)
    rm = robustness_map({"none": DesignSpec(outer.C), "c": c.spec}, n_resonance=3, n_damping=3)
    got = fronts.points[fronts.points.design == c.design].sort_values(["resonance_scale", "damping_scale"])
    want = rm.frame[rm.frame.design == "c"].sort_values(["resonance_scale", "damping_scale"])
    np.testing.assert_array_equal(got.stable.to_numpy(), want.stable.to_numpy())
    np.testing.assert_allclose(got.r1.to_numpy(), want.r1.to_numpy(), rtol=1e-6)
    np.testing.assert_allclose(
        got.pes_reduction_pct.to_numpy(), want.pes_improvement_pct.to_numpy(), rtol=1e-9, atol=1e-9
    )


def test_noise_channel_is_the_complementary_sensitivity(fronts):
    """The unit-noise variance at the nominal plant is the ZOH-sampled H2 norm of L/(1+L)."""
    spec = next(c for c in candidates(SMALL) if c.design == REFERENCE_DESIGN).spec
    m, _, _, _ = study_base()
    L = spec.loop(m.P_id).L_total
    T = control.feedback(L, 1)
    Td = control.sample_system(T, 1.0 / 200_000.0, method="zoh")
    X = solve_discrete_lyapunov(Td.A, Td.B @ Td.B.T, method="bilinear")
    want = float((Td.C @ X @ Td.C.T + Td.D @ Td.D.T)[0, 0])
    got = fronts.points[(fronts.points.design == REFERENCE_DESIGN) & fronts.points.nominal].noise_variance
    np.testing.assert_allclose(got.iloc[0], want, rtol=1e-6)
    # the noise level makes SMALL.noise_share of the reference's nominal PES variance
    vd = fronts.points[(fronts.points.design == REFERENCE_DESIGN) & fronts.points.nominal].pes_variance.iloc[
        0
    ]
    share = fronts.noise_variance * want / (vd + fronts.noise_variance * want)
    np.testing.assert_allclose(share, SMALL.noise_share, rtol=1e-6)


def test_unstable_design_has_sentinels_not_nan(fronts):
    d = fronts.designs.set_index("design")
    row = d.loc["conventional butterworth 2 @ 4000.0 Hz"]
    assert not row.stable and row.n_stable == 0 and row.worst_r1 == 0.0 and row.nominal_r1 == 0.0
    assert row.worst_pes_pct == -math.inf and row.nominal_gm_db == -math.inf
    assert not fronts.designs.drop(columns=["kind", "group", "design"]).isna().any().any()
    assert not fronts.points.drop(columns=["kind", "group", "design"]).isna().any().any()


def test_refinement_inserts_midpoints_on_the_front(fronts):
    first = {c.design for c in candidates(SMALL)}
    added = fronts.designs[~fronts.designs.design.isin(first)]
    assert len(added) > 0
    conv = fronts.group("conventional DO, butterworth order 2").parameter_hz.to_numpy()
    grid = np.geomspace(*SMALL.bandwidth_hz, SMALL.n_bandwidth)
    for bw in added[added.kind == "conventional"].parameter_hz:
        k = np.searchsorted(grid, bw)
        np.testing.assert_allclose(bw, math.sqrt(grid[k - 1] * grid[k]), rtol=1e-12)
    assert np.all(np.diff(conv) > 0)


def test_worst_case_is_the_minimum_over_the_grid(fronts):
    for _, row in fronts.designs[fronts.designs.stable].iterrows():
        pts = fronts.points[fronts.points.design == row.design]
        assert row.worst_r1 == pts.r1.min() <= row.nominal_r1 + 1e-12
        assert row.worst_pes_pct == pts.pes_reduction_pct.min()


def test_read_front_takes_the_best_design_meeting_the_constraint(fronts):
    d = fronts.designs
    target = float(d.loc[d.kind == "proposed", "worst_r1"].iloc[0])
    best = read_front(d, value="worst_pes_pct", constraint="worst_r1", at_least=target, require_stable=True)
    assert (best.worst_r1 >= target).all() and best.stable.all()
    for _, row in best.iterrows():
        rivals = d[(d.group == row.group) & (d.worst_r1 >= target) & d.stable]
        assert row.worst_pes_pct == rivals.worst_pes_pct.max()
    with pytest.raises(InvalidParameterError, match="unknown column"):
        read_front(d, value="nope", constraint="worst_r1", at_least=0.1)
    with pytest.raises(InvalidParameterError, match="finite"):
        read_front(d, value="worst_pes_pct", constraint="worst_r1", at_least=math.nan)


@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=25))
def test_pareto_mask_is_the_set_of_non_dominated_points(pairs):
    x, y = (np.array(v, float) for v in zip(*pairs, strict=True))
    mask = pareto_mask(x, y)
    for i in range(len(x)):
        dominated = any(x[j] >= x[i] and y[j] >= y[i] and (x[j] > x[i] or y[j] > y[i]) for j in range(len(x)))
        assert mask[i] == (not dominated)


def test_pes_reduction_sentinel():
    np.testing.assert_allclose(pes_reduction([1.0, 0.5], [1.0, 1.0]), [0.0, 50.0])
    assert pes_reduction([math.inf], [1.0])[0] == -math.inf


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"families": ("chebyshev",)}, "families"),
        ({"orders": (1,)}, "orders"),
        ({"noise_share": 1.0}, "noise_share"),
        ({"bandwidth_hz": (500.0, 100.0)}, "bandwidth_hz"),
        ({"refine": -1}, "refine"),
        ({"executor": "threads"}, "executor"),
        ({"metric_loops": ()}, "metric_loops"),
    ],
)
def test_options_reject_bad_values(kw, match):
    with pytest.raises(InvalidParameterError, match=match):
        FrontOptions(**kw)


def test_evaluate_rejects_non_options():
    with pytest.raises(InvalidParameterError, match="FrontOptions"):
        evaluate_fronts({"n_bandwidth": 3})


def _synthetic(proposed_pes: float) -> pd.DataFrame:
    """Four designs: the headline (fragile), its robust reading, one conventional DO, one outer loop."""
    rows = [
        ("proposed DO (M on total loop, realizable Q)", "proposed", "realizable", False, 0.60, 0.0, 70.0),
        (
            "proposed DO (M on DO loop, realizable Q)",
            "proposed",
            "realizable",
            True,
            0.55,
            0.40,
            proposed_pes,
        ),
        ("conv", "conventional", "n/a", True, 0.50, 0.41, 40.0),
        ("outer", "outer_retuned", "n/a", True, 0.58, 0.42, 30.0),
    ]
    out = []
    for name, kind, level, stable, r1n, r1w, pes in rows:
        out.append(
            dict(
                design=name,
                kind=kind,
                group=name if kind == "proposed" else kind,
                design_level=level,
                parameter_hz=0.0,
                stable=stable,
                n_stable=63 if stable else 50,
                n_points=63,
                nominal_r1=r1n,
                worst_r1=r1w,
                nominal_gm_db=8.0,
                nominal_pm_deg=40.0,
                nominal_pes_pct=pes,
                worst_pes_pct=pes - 5.0 if stable else -math.inf,
                nominal_pes_noise_pct=pes / 2,
                worst_pes_noise_pct=pes / 3,
            )
        )
    return pd.DataFrame(out)


@pytest.mark.parametrize(("proposed_pes", "verdict"), [(41.5, "yes"), (40.5, "no")])
def test_verdicts_follow_the_lead_rule(proposed_pes, verdict):
    d = _synthetic(proposed_pes)
    readings = operating_points(d)
    v = front_verdicts(d, readings).set_index("id")
    assert v.at["V1", "verdict"] == "no" and "50/63" in v.at["V1", "measured"]
    # equal worst-case r1 (>= 0.40): the robust reading against the conventional DO (lead 1.5 or 0.5 points)
    assert v.at["V4", "verdict"] == verdict
    assert "equal worst-case r1" in v.at["V4", "question"] and "conventional" in v.at["V4", "question"]
    # equal nominal r1 (>= 0.60): no realizable proposed design but the headline meets it
    assert v.at["V2", "verdict"] == "yes"
    assert not v.isna().any().any()


def test_verdicts_leave_out_the_paper_level_q():
    d = _synthetic(45.0)
    d.loc[d.design.str.contains("DO loop"), "design_level"] = "paper"
    v = front_verdicts(d, operating_points(d)).set_index("id")
    assert v.at["V4", "verdict"] == "no" and "no proposed design meets it" in v.at["V4", "measured"]


def test_operating_points_need_the_named_designs(fronts):
    with pytest.raises(InvalidParameterError, match="not on the fronts"):
        operating_points(fronts.designs)


def test_point_is_invariant_to_the_controller_realization():
    """r1 and both variances of a design do not depend on how its controller is realized."""
    from dostudy.studies.hdd.fronts import _point

    m, _, _, outer = study_base()
    C = control.ss(outer.C)
    rng = np.random.default_rng(3)
    T = rng.normal(size=(C.nstates, C.nstates)) + 3 * np.eye(C.nstates)
    Ti = np.linalg.inv(T)
    C2 = control.ss(Ti @ C.A @ T, 1e3 * (Ti @ C.B), 1e-3 * (C.C @ T), C.D)  # similarity and input scaling
    a = _point(DesignSpec(C), m.params, 200_000.0)
    b = _point(DesignSpec(C2), m.params, 200_000.0)
    assert a["stable"] and b["stable"]
    # the similarity (condition number ~7e6 after balancing, a 1e3 input scaling) costs up to 3e-5 in
    # the ZOH discretization and the bilinear Lyapunov solve (a Schur solver, slycot's SB03MD, gets
    # 1e-7); the defect this guards against, scipy's Kronecker solve below 10 states, was 11 % off on
    # the PES variance and a factor 12 on the noise variance
    for k in ("r1", "pes_variance", "noise_variance"):
        np.testing.assert_allclose(b[k], a[k], rtol=1e-4, err_msg=k)

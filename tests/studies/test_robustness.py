"""Tests of dostudy.studies.hdd.robustness: the designs on a perturbed real plant.

Oracles: the study's own loops and loop table (nominal point), closed-loop poles of
``P_id / (1 + P_id C)`` from python-control (stability), python-control's ZOH sampling and
discrete H2 norm (PES variance), the study's quadrature of the same integral, and closed forms.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from dostudy.do.metric import nyquist_metrics
from dostudy.errors import InvalidParameterError
from dostudy.models.hdd import hdd_models
from dostudy.models.params import load_hdd_parameters
from dostudy.studies.hdd import INTERPRETATION_OPTIONS, build_study, loop_metrics
from dostudy.studies.hdd.measures import analytic_variance
from dostudy.studies.hdd.robustness import (
    STATUS,
    UNSTABLE_SENTINELS,
    DesignSpec,
    perturbed_parameters,
    robustness_map,
    stationary_variance,
    study_designs,
)
from tests.scopes import MODULE

FS = 200_000.0
DESIGNS = ("none", "conventional", "proposed")

# The cheapest reading of the study (a few seconds to design): the DO metric on the DO loop, the
# 1 kHz baseline and the paper's own design level.  Options the study does not (yet) know are
# left at their defaults.
CHEAP = {
    k: v
    for k, v in {"metric_loop": "do", "baseline_rule": "w1_cutoff", "design_level": "paper"}.items()
    if v in INTERPRETATION_OPTIONS.get(k, ())
}


@pytest.fixture(scope=MODULE)
def study():
    return build_study(**CHEAP)


@pytest.fixture(scope=MODULE)
def rmap(study):
    return robustness_map(study, n_resonance=3, n_damping=3, fs_hz=FS)


def _row(frame, design, fs=1.0, zs=1.0):
    sel = frame[(frame.design == design) & (frame.resonance_scale == fs) & (frame.damping_scale == zs)]
    assert len(sel) == 1
    return sel.iloc[0]


def test_grid_layout_and_perturbed_plants(rmap):
    f = rmap.frame
    assert len(f) == 3 * 9 and list(dict.fromkeys(f.design)) == list(DESIGNS)
    np.testing.assert_array_equal(rmap.resonance_scales, [0.8, 1.0, 1.2])
    np.testing.assert_allclose(rmap.damping_scales, [0.5, 1.0, 2.0], rtol=1e-15)
    assert rmap.damping_scales[1] == 1.0  # the nominal factor is exact, so the nominal row exists
    p = load_hdd_parameters()
    np.testing.assert_allclose(f.resonance_hz, p.resonance_frequency_hz * f.resonance_scale, rtol=1e-15)
    np.testing.assert_allclose(f.damping_ratio, p.damping_ratio * f.damping_scale, rtol=1e-15)
    assert f.nominal.sum() == 3 and set(f[f.nominal].resonance_hz) == {5930.0}
    assert set(f.status) <= set(STATUS)
    assert not f.select_dtypes("number").isna().any().any()


def test_nominal_point_reproduces_the_study(study, rmap):
    table = loop_metrics(study).set_index("loop")
    for name in DESIGNS:
        row = _row(rmap.frame, name)
        cl = study.loops[name]
        nm = nyquist_metrics(cl.L_total)
        assert bool(row.stable) == cl.stable
        np.testing.assert_allclose([row.r1, row.gm_db, row.pm_deg], [nm.r1, nm.gm_db, nm.pm], rtol=1e-9)
        key = "outer" if name == "none" else f"total_{name}"  # the study's own table
        np.testing.assert_allclose(
            [row.r1, row.gm_db, row.pm_deg],
            table.loc[key, ["r1", "gm_db", "pm_deg"]].to_numpy(float),
            rtol=1e-9,
        )
        s = rmap.summaries[name]
        assert s.nominal_stable == cl.stable
        np.testing.assert_allclose(
            [s.nominal_r1, s.nominal_gm_db, s.nominal_pm_deg], [nm.r1, nm.gm_db, nm.pm], rtol=1e-9
        )
        # the PES: the study's analytic definition (quadrature of the sampled spectrum)
        ref = analytic_variance(cl.transfer("y"), FS, "white")
        np.testing.assert_allclose(row.pes_variance, ref, rtol=1e-6)
        np.testing.assert_allclose(s.nominal_pes_variance, row.pes_variance, rtol=1e-12)


def test_the_perturbation_changes_the_loops(rmap):
    """Off the nominal point the metrics differ: the plant really is rebuilt (not the study's loop)."""
    f = rmap.frame
    for name in DESIGNS:
        sub = f[f.design == name]
        assert sub.r1.nunique() == 9 and sub.pes_variance.nunique() == 9


def test_pes_of_no_do_matches_an_independent_h2_norm(study, rmap):
    C = study.outer.C
    for _, row in rmap.frame[rmap.frame.design == "none"].iterrows():
        p = perturbed_parameters(load_hdd_parameters(), row.resonance_scale, row.damping_scale)
        T = control.feedback(control.ss(hdd_models(p).P_id), C)  # d -> y = P / (1 + P C)
        Td = control.sample_system(T, 1.0 / FS, method="zoh")
        expected = control.norm(Td, 2) ** 2
        np.testing.assert_allclose(row.pes_variance, expected, rtol=1e-6)
        assert row.pes_improvement_pct == 0.0 and row.status == "ok"


def test_pes_improvement_is_relative_to_no_do_on_the_same_plant(rmap):
    f = rmap.frame
    for name in ("conventional", "proposed"):
        for _, row in f[f.design == name].iterrows():
            ref = _row(f, "none", row.resonance_scale, row.damping_scale)
            assert row.pes_improvement_pct == pytest.approx(
                100 * (1 - row.pes_variance / ref.pes_variance), rel=1e-12
            )


def test_summary_reads_the_frame(rmap):
    f = rmap.frame
    for name, s in rmap.summaries.items():
        sub = f[(f.design == name) & f.stable]
        assert s.n_points == 9 and s.n_stable == len(sub) and s.fraction_stable == len(sub) / 9
        assert s.worst_r1 == sub.r1.min() and s.worst_pm_deg == sub.pm_deg.min()
        assert s.worst_gm_db == sub.gm_db.min() and s.worst_pes_variance == sub.pes_variance.max()
        assert s.worst_pes_improvement_pct == sub.pes_improvement_pct.min()
        at = sub.loc[sub.r1.idxmin()]
        assert s.worst_r1_at == (at.resonance_hz, at.damping_ratio)
    tab = rmap.summary_frame()
    assert list(tab.design) == list(DESIGNS)


def test_a_resonance_inside_the_bandwidth_is_flagged_unstable(study):
    """Resonance at 0.3-0.4 x 5930 Hz (1.8-2.4 kHz), just above the 960 Hz crossover: all loops unstable."""
    rm = robustness_map(
        study, resonance_scale=(0.3, 0.4), n_resonance=2, damping_scale=(1.0, 1.0), n_damping=1
    )
    f = rm.frame
    assert len(f) == 6
    for _, row in f[f.design == "none"].iterrows():  # independent: the closed-loop poles of P/(1 + P C)
        p = perturbed_parameters(load_hdd_parameters(), row.resonance_scale, row.damping_scale)
        poles = control.feedback(control.ss(hdd_models(p).P_id), study.outer.C).poles()
        assert poles.real.max() > 0
        assert row.spectral_abscissa == pytest.approx(poles.real.max(), rel=1e-6)
    assert not f.stable.any() and (f.status == "unstable").all() and (f.spectral_abscissa > 0).all()
    for col, v in UNSTABLE_SENTINELS.items():
        assert (f[col] == v).all(), col
    assert not f.select_dtypes("number").isna().any().any()
    for s in rm.summaries.values():
        assert s.fraction_stable == 0.0 and s.worst_r1 is None and s.worst_pm_deg is None
        assert s.nominal_stable  # the nominal plant is still judged separately


def test_a_do_destabilized_by_the_resonance_is_flagged_while_the_outer_loop_is_stable(study):
    """At 0.6 x 5930 Hz and half the damping the outer loop survives but both DOs do not."""
    assert (
        study.interpretation.structure == "parallel"
    )  # the independent check below is for u = -(C + C_DO) y
    rm = robustness_map(
        study, resonance_scale=(0.6, 0.6), n_resonance=1, damping_scale=(0.5, 0.5), n_damping=1
    )
    p = perturbed_parameters(load_hdd_parameters(), 0.6, 0.5)
    P = control.ss(hdd_models(p).P_id)
    for name in DESIGNS:
        row = _row(rm.frame, name, 0.6, 0.5)
        do = {"none": None, "conventional": study.conventional, "proposed": study.proposed}[name]
        C_tot = study.outer.C if do is None else control.parallel(study.outer.C, do.C_DO)
        expected = control.feedback(P, C_tot).poles().real.max() < 0
        assert bool(row.stable) == expected
        assert row.status == ("ok" if expected else "unstable")
    assert _row(rm.frame, "none", 0.6, 0.5).stable
    assert not _row(rm.frame, "proposed", 0.6, 0.5).stable
    assert _row(rm.frame, "proposed", 0.6, 0.5).pes_improvement_pct == -math.inf
    assert rm.summaries["proposed"].fraction_stable == 0.0 and rm.summaries["none"].fraction_stable == 1.0


def test_reference_unstable_gives_the_documented_limit(study):
    C = study.outer.C
    designs = {"good": DesignSpec(C), "bad": lambda P: DesignSpec(30.0 * C).loop(P)}
    rm = robustness_map(
        designs, reference="bad", n_resonance=1, resonance_scale=(1, 1), n_damping=1, damping_scale=(1, 1)
    )
    good, bad = _row(rm.frame, "good"), _row(rm.frame, "bad")
    assert good.stable and not bad.stable
    assert good.status == "reference_unstable" and good.pes_improvement_pct == 100.0
    assert bad.status == "unstable" and bad.pes_improvement_pct == -math.inf
    assert math.isfinite(good.pes_variance) and bad.pes_variance == math.inf


def test_without_reference_there_is_no_improvement_column(study):
    rm = robustness_map(
        {"none": DesignSpec(study.outer.C)},
        reference=None,
        n_resonance=1,
        resonance_scale=(1.0, 1.0),
        n_damping=2,
    )
    assert "pes_improvement_pct" not in rm.frame and rm.summaries["none"].worst_pes_improvement_pct is None
    assert rm.summaries["none"].nominal_pes_improvement_pct is None


def test_study_designs_merge_several_studies(study):
    a = study_designs(study)
    b = study_designs(study, names=("proposed",), label="{name} (again)")
    assert list(a) == list(DESIGNS) and list(b) == ["proposed (again)"]
    assert (
        a["none"].do is None
        and a["proposed"].do is study.proposed
        and a["conventional"].do is study.conventional
    )
    assert all(d.structure == study.interpretation.structure for d in a.values())
    lp = a["proposed"](study.models.P_id)
    np.testing.assert_allclose(
        np.sort_complex(lp.poles), np.sort_complex(study.loops["proposed"].poles), rtol=1e-9
    )


def test_stationary_variance_closed_forms():
    # first order: (1 - e^-a)^2 / (1 - e^-2a) = tanh(a/2) for 1/(s+1) sampled at T = a
    for fs in (1.0, 10.0, 1000.0):
        a = 1.0 / fs
        assert stationary_variance(control.tf([1.0], [1.0, 1.0]), fs) == pytest.approx(
            math.tanh(a / 2), rel=1e-12
        )
    assert stationary_variance(control.tf([3.0], [1.0]), 5.0) == pytest.approx(9.0)  # static gain
    assert stationary_variance(control.tf([1.0], [1.0, -1.0]), 10.0) == math.inf


def test_perturbed_parameters_only_touches_the_resonance():
    p = load_hdd_parameters()
    q = perturbed_parameters(p, 1.2, 2.0)
    assert (
        q.resonance_frequency_hz == p.resonance_frequency_hz * 1.2
        and q.damping_ratio == p.damping_ratio * 2.0
    )
    assert (q.torque_constant, q.inertia, q.spring_coefficient) == (
        p.torque_constant,
        p.inertia,
        p.spring_coefficient,
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(resonance_scale=(1.2, 0.8)), "lo < hi"),
        (dict(resonance_scale=(-0.1, 1.2)), r"resonance_scale\[0\] must be > 0"),
        (dict(resonance_scale=1.0), "pair"),
        (dict(damping_scale=(0.5, float("nan"))), "finite"),
        (dict(n_resonance=0), "n_resonance must be >= 1"),
        (dict(n_damping=2.5), "n_damping must be an integer"),
        (dict(n_damping=True), "n_damping must be an integer"),
        (dict(n_resonance=1), "lo == hi"),
        (dict(damping_scale=(0.5, 30.0)), ">= 1"),
        (dict(reference="proposd"), "not among the designs"),
        (dict(fs_hz=0.0), "fs_hz must be > 0"),
        (dict(params="table 1"), "HDDParameters"),
    ],
)
def test_bad_arguments_raise_typed_errors(study, kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        robustness_map({"none": DesignSpec(study.outer.C)}, **kwargs)


@pytest.mark.parametrize(
    "designs, match",
    [
        ({}, "non-empty mapping"),
        ([1, 2], "non-empty mapping"),
        ({"x": 3}, "callable"),
        ({"": print}, "non-empty"),
    ],
)
def test_bad_designs_raise(designs, match):
    with pytest.raises(InvalidParameterError, match=match):
        robustness_map(designs)


def test_other_bad_inputs_raise(study):
    with pytest.raises(InvalidParameterError, match="structure"):
        DesignSpec(study.outer.C, structure="series")
    with pytest.raises(InvalidParameterError, match="DisturbanceObserver"):
        DesignSpec(study.outer.C, do=study.outer.C)
    with pytest.raises(InvalidParameterError, match="subset"):
        study_designs(study, names=("proposed", "optimal"))
    with pytest.raises(InvalidParameterError, match="duplicate"):
        study_designs(study, label="same")
    with pytest.raises(InvalidParameterError, match="Study"):
        study_designs("study")
    with pytest.raises(InvalidParameterError, match="ServoLoop"):
        robustness_map(
            {"x": lambda P: P},
            reference=None,
            n_resonance=1,
            resonance_scale=(1, 1),
            n_damping=1,
            damping_scale=(1, 1),
        )
    with pytest.raises(InvalidParameterError, match="damping_scale"):
        perturbed_parameters(load_hdd_parameters(), 1.0, 0.0)


@pytest.mark.slow
def test_default_study_nominal_point():
    """The study's default reading (expensive to design): the nominal point is its loops."""
    s = build_study()
    rm = robustness_map(s, n_resonance=1, resonance_scale=(1.0, 1.0), n_damping=1, damping_scale=(1.0, 1.0))
    for name in DESIGNS:
        nm = nyquist_metrics(s.loops[name].L_total)
        row = _row(rm.frame, name)
        assert bool(row.stable) == s.loops[name].stable
        np.testing.assert_allclose([row.r1, row.gm_db, row.pm_deg], [nm.r1, nm.gm_db, nm.pm], rtol=1e-9)

"""The re-tuned PID baseline: the grid metrics are the rebuilt loops', the search keeps its rules."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.studies.nss.config import IMPROVED_DO_CONFIG
from dostudy.studies.nss.disturbances import load_disturbance_parameters
from dostudy.studies.nss.evaluation import stationary_pes_variance
from dostudy.studies.nss.improved import design_problem, realized_case_loops
from dostudy.studies.nss.margins import discrete_margins
from dostudy.studies.nss.reference import load_reference_design
from dostudy.studies.nss.retune import (
    PRACTITIONER_COLUMNS,
    RetuneOptions,
    pid_grid_metrics,
    practitioner_table,
    retuned_pid,
)


@pytest.fixture(scope="module")
def retuned_v2():
    return retuned_pid(2)


def test_grid_metrics_of_the_reference_gains_are_the_design_problems():
    ref = load_reference_design()
    rms, peak = pid_grid_metrics((ref.proportional, ref.integral, ref.derivative), 2)
    prob = design_problem(2)
    expected = [np.sqrt(np.sum(prob.weights * c.spectrum * np.abs(c.sensitivity) ** 2)) for c in prob.cases]
    assert_allclose(rms, expected, rtol=1e-12, atol=0)
    assert 13.2 < peak < 13.4  # the reference's worst case on v2


def test_the_retuned_pid_is_stable_everywhere_and_its_numbers_are_the_rebuilt_loops(retuned_v2):
    r = retuned_v2
    assert r.feasible
    lo, hi = RetuneOptions().scale_bounds
    assert np.all(r.scale >= lo * (1 - 1e-12)) and np.all(r.scale <= hi * (1 + 1e-12))
    loops = realized_case_loops(r.design.slow_controller, 2)
    # stability from the poles of every rebuilt loop, independently of the search
    assert all(np.max(np.abs(np.linalg.eigvals(c.closed_loop.A))) < 1 for c in loops)
    params = load_disturbance_parameters()
    nrpe = np.array([stationary_pes_variance(c, params).nrpe_3sigma for c in loops])
    assert_allclose(300 * r.rms, nrpe, rtol=1e-8)
    peak = max(discrete_margins(c).sensitivity_peak_db for c in loops)
    assert peak <= IMPROVED_DO_CONFIG.sensitivity_peak_db + 0.01
    # it does at least as well as the reference on the objective it was tuned for
    ref = load_reference_design()
    rms0, _ = pid_grid_metrics((ref.proportional, ref.integral, ref.derivative), 2)
    lam = IMPROVED_DO_CONFIG.nominal_weight
    assert (1 - lam) * r.rms.max() + lam * r.rms[0] < (1 - lam) * rms0.max() + lam * rms0[0]


def test_options_are_validated():
    with pytest.raises(InvalidParameterError, match="max_evaluations"):
        RetuneOptions(max_evaluations=3)
    with pytest.raises(InvalidParameterError, match="bracket"):
        RetuneOptions(scale_bounds=(1.5, 4.0))


def test_practitioner_table_rows(retuned_v2):
    from dostudy.studies.nss.designs import reference_design

    t = practitioner_table(2, {"reference": reference_design(2), "retuned": retuned_v2.design},
                           labels={"retuned": "re-tuned PID"})
    assert list(t.columns) == list(PRACTITIONER_COLUMNS)
    assert list(t.design) == ["reference", "re-tuned PID"]
    assert list(t["stable cases"]) == ["54/54", "54/54"] and list(t["controller states"]) == ["2", "2"]
    assert t.iloc[0]["NRPE 3σ nominal [%TP]"] == "8.15"  # the reference's Lyapunov value, 8.145
    assert float(t.iloc[1]["NRPE 3σ worst [%TP]"]) == pytest.approx(300 * retuned_v2.rms.max(), abs=0.006)
    with pytest.raises(InvalidParameterError, match="NSSDesign"):
        practitioner_table(2, {"x": object()})

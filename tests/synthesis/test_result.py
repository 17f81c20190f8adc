"""Tests of dostudy.synthesis.lmi.result: the read-only records of the synthesis diagnostics."""

import pytest

from dostudy.synthesis.lmi.result import GammaStep


def test_record_mapping_view_hides_none_fields():
    step = GammaStep("optimal", 1.5, 2.0)  # iterations and options are None
    assert step["status"] == "optimal" and step["gamma"] == 1.5
    assert "iterations" not in step and step.get("iterations", "absent") == "absent"
    assert set(step) == {"status", "gamma", "z_scaling", "failed_tries", "solve_time"} and len(step) == 5
    for key in ("iterations", "options", "no_such_field", 0):
        with pytest.raises(KeyError):
            step[key]
    assert dict(GammaStep("infeasible", float("inf"), 1.0, iterations=7))["iterations"] == 7

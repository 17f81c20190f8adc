"""The certified disturbance-aware add-on DO on the NSS benchmark (dostudy.studies.nss.improved)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.studies.nss import reference_design
from dostudy.studies.nss.disturbances import load_disturbance_parameters
from dostudy.studies.nss.evaluation import stationary_nrpe_3sigma
from dostudy.studies.nss.improved import (
    case_responses,
    certify_on_cases,
    design_problem,
    improved_design,
    realized_case_loops,
)
from dostudy.synthesis.addon_design import unit_circle_grid

VERSION = 1  # 30 cases: the smaller design set (v2's 54 run in the notebook and the design command)


@pytest.fixture(scope="module")
def designed():
    return improved_design(VERSION)


def test_q_zero_is_the_reference_controller():
    par = design_problem(VERSION).parametrization
    import control

    K = par.controller(control.ss([], [], [], [[0.0]], par.dt))
    theta, _ = unit_circle_grid(512)
    z = np.exp(1j * theta)
    assert_allclose(par.outer_response(z), _resp(K, z), rtol=1e-9)
    assert_allclose(par.outer_response(z), _resp(reference_design(VERSION).slow_controller, z), rtol=1e-12)


def _resp(sys, z):
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    sol = np.linalg.solve(
        z[:, None, None] * np.eye(A.shape[0]) - A, np.broadcast_to(B[:, 0], (z.size, A.shape[0]))[..., None]
    )
    return (C[0] @ sol)[..., 0] + D[0, 0]


def test_every_case_is_certified_on_a_finer_grid_and_its_rebuilt_loop_is_stable(designed):
    design, addon = designed
    cert = certify_on_cases(design.info["Q"], VERSION)
    assert cert.certified
    assert cert.certificate_value.max() < 0.6
    loops = realized_case_loops(design.slow_controller, VERSION)
    assert len(loops) == 30
    assert all(c.stable for c in loops)


def test_the_rebuilt_loops_give_the_design_numbers_and_beat_the_reference(designed):
    design, addon = designed
    params = load_disturbance_parameters()
    loops = realized_case_loops(design.slow_controller, VERSION)
    nrpe = np.array([stationary_nrpe_3sigma(c, params) for c in loops])
    # the grid evaluation of the delivered (reduced) Q through the parametrization's formula
    prob = design_problem(VERSION)
    z = np.exp(1j * prob.theta)
    q = _resp(design.info["Q"], z)
    grid = [
        300
        * math.sqrt(
            np.sum(
                prob.weights * c.spectrum * np.abs(prob.parametrization.perturbed_sensitivity(z, q, g)) ** 2
            )
        )
        for c, g in zip(prob.cases, case_responses(VERSION, z), strict=True)
    ]
    assert_allclose(nrpe, grid, rtol=1e-6)
    assert_allclose(nrpe, 300 * addon.rms, rtol=1e-2)  # the FIR before the reduction
    ref = np.array(
        [
            stationary_nrpe_3sigma(c, params)
            for c in realized_case_loops(reference_design(VERSION).slow_controller, VERSION)
        ]
    )
    assert nrpe.max() < ref.max()
    assert nrpe[0] < 0.9 * ref[0]
    assert math.isfinite(nrpe.mean()) and nrpe.mean() < ref.mean()

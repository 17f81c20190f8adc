"""The LMI synthesis on the NSS HDD benchmark problem.

``P = P_f / P_n`` of the v2 benchmark plant (order 12, bi-proper: a regular problem) with the
Table 2 weights: 16 states. The conditioning objective of the design solve stalls on it
(Clarabel ``InsufficientProgress`` at every level up to 1.3e-3 above ``gamma_opt``; 73 s and a
controller 0.16 % above the Riccati optimum before); the objective ``"margin"`` that ``"auto"``
picks for it solves the first level.
"""

import importlib.util
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import SolverInaccurateError
from dostudy.lti.hinfnorm import hinf_norm
from dostudy.models import nss_plants, table2_weights
from dostudy.synthesis import fictitious_plant, generalized_plant, hinfsyn_lmi
from dostudy.synthesis.lmi.options import LmiOptions
from dostudy.synthesis.lmi.result import Attempt

HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None


@pytest.fixture(scope="module")
def nss_problem():
    pl = nss_plants(2)
    P = fictitious_plant(pl.P_f, pl.P_n)
    W1, W2 = table2_weights()
    return P, generalized_plant(P, W1, W2)


@pytest.fixture(scope="module")
def nss_lmi(nss_problem):
    return hinfsyn_lmi(nss_problem[1])


def test_problem_size_and_regularity(nss_problem):
    P, G = nss_problem
    assert P.nstates == 12 and G.n == 16
    assert_allclose(np.asarray(P.D).item(), -0.71, rtol=1e-9)  # sum of the modal gains of v2
    assert LmiOptions().resolve(G).regular


def test_verified_controller_first_attempt(nss_problem, nss_lmi):
    _, G = nss_problem
    r = nss_lmi
    attempts = r.diagnostics.attempts
    # no failed attempt before the accepted one (the old ladder failed eight levels)
    assert len(attempts) == 1 and attempts[0].succeeded and attempts[0].error is None
    assert attempts[0].failed_tries == ()
    assert r.diagnostics.options.design_objective == "margin"
    # gamma is our own recomputed closed-loop norm, below the certified level
    assert r.closed_loop_spectral_abscissa < 0
    assert_allclose(hinf_norm(G.lft(r.K)), r.gamma, rtol=1e-6, atol=0)
    assert r.gamma <= r.gamma_solver * (1 + 1e-6)
    assert r.gamma_opt <= r.gamma <= r.gamma_opt * (1 + 1e-3)
    # its time is measured by benchmarks/wallclock_bench.py


@pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed (the Riccati reference)")
def test_within_0p1_percent_of_riccati(nss_problem, nss_lmi):
    from dostudy.synthesis.riccati import riccati_hinfsyn

    _, G = nss_problem
    ric = riccati_hinfsyn(G)
    g_ric = hinf_norm(G.lft(ric.K))  # verified here, not the reported level
    assert math.isfinite(g_ric)
    assert nss_lmi.gamma >= g_ric * (1 - 1e-6)  # nothing beats the optimum
    assert_allclose(nss_lmi.gamma, g_ric, rtol=1e-3, atol=0)


def test_stalled_ladder_ends_with_a_typed_error():
    from dostudy.synthesis.lmi.ladder import STALLED_LEVELS, stalled

    # off by default (notebook 03 has a design that recovers after more failed levels)
    eight = [Attempt(gamma_design=3.75 * (1 + 1e-5 * 2**k), coupling_margin=1e-3, status="solver_error")
             for k in range(8)]
    assert stalled(eight, LmiOptions()) is None
    opts = LmiOptions(design_objective="conditioning", stall_levels=STALLED_LEVELS)
    fail = [Attempt(gamma_design=3.75 * (1 + 1e-5 * 2**k), coupling_margin=1e-3, status="solver_error")
            for k in range(STALLED_LEVELS)]
    assert stalled(fail[:1], opts) is None
    ok = Attempt(gamma_design=3.8, coupling_margin=1e-3, status="optimal")
    assert stalled([ok, *fail[:1]], opts) is None
    # one level tried with several coupling margins counts once
    same = [Attempt(gamma_design=3.76, coupling_margin=m, status="solver_error") for m in (1e-3, 1e-2, 1e-1)]
    assert stalled(same + fail[: STALLED_LEVELS - 2], opts) is None
    err = stalled(fail, opts)
    assert isinstance(err, SolverInaccurateError)
    assert "design_objective='margin'" in str(err) and "consecutive levels" in str(err)

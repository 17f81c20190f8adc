"""Tests of dostudy.synthesis.riccati: guarded sb10ad, regularization, eps sweep reference."""

from __future__ import annotations

import importlib.util
import math
import sys

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import (
    InvalidParameterError,
    ModelError,
    OptionalDependencyError,
    RiccatiError,
    RiccatiTimeoutError,
)
from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz
from dostudy.synthesis.riccati import regularize, riccati_hinfsyn, riccati_reference
from tests.scopes import MODULE

pytestmark = pytest.mark.filterwarnings("ignore:connect:FutureWarning")  # inside control.augw

HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None
riccati = pytest.mark.riccati
needs_slycot = pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")


@pytest.fixture(scope=MODULE)
def hdd_reference(hdd_plant):
    return riccati_reference(hdd_plant)


def sp_example_2_11():
    """Skogestad & Postlethwaite (1st ed.), Example 2.11: S/KS mixed sensitivity, a regular problem."""
    s = control.tf([1, 0], [1])
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    w1 = (s / 1.5 + 10) / (s + 10 * 1e-4)
    return control.augw(g, w1, control.tf(1, 1))


def freqresp(sys, w):
    return np.asarray(sys(1j * np.asarray(w)))


# --------------------------------------------------------------------------------------
# regularize
# --------------------------------------------------------------------------------------
class TestRegularize:
    def test_hdd_adds_sensor_noise_only(self, hdd_plant):
        Preg = regularize(hdd_plant, 1e-3).sys
        # D12 = [-1; -100] has full column rank: only the noise input is added
        assert (Preg.ninputs, Preg.noutputs) == (3, 3)
        D = np.asarray(Preg.D)
        assert_allclose(D[2, :], [0.0, 1e-3, 1.0], rtol=0, atol=1e-15)

    def test_original_is_a_subblock(self, hdd_plant):
        Preg = regularize(hdd_plant, 1e-2, control_penalty=True).sys
        w = np.geomspace(1e2, 1e6, 9)
        G = freqresp(hdd_plant.sys, w)
        R = freqresp(Preg, w)
        # inputs [w, v, u], outputs [z1, z2, z_u, y]
        sub = R[np.ix_([0, 1, 3], [0, 2])]
        assert_allclose(sub, G, rtol=1e-10, atol=1e-12)
        assert_allclose(R[2, 2], 1e-2, rtol=1e-12, atol=0)
        assert_allclose(R[3, 1], 1e-2, rtol=1e-12, atol=0)

    @given(eps=st.floats(1e-9, 1.0))
    def test_regularized_D_has_full_rank(self, eps):
        P = sp_example_2_11()
        Preg = regularize(P, eps, 1, 1, sensor=True, control_penalty=True)
        D = np.asarray(Preg.D)
        D12, D21 = D[:3, 2:], D[3:, :2]
        assert np.linalg.matrix_rank(D12) == 1
        assert np.linalg.matrix_rank(D21) == 1
        assert_allclose(D21[0, 1], eps, rtol=1e-14, atol=0)
        # the blocks of w stay where they were: D11 in the z rows, 0 in the penalty row, D21 in y
        D0 = np.asarray(P.D)
        assert_allclose(D[:2, 0], D0[:2, 0], rtol=0, atol=0)
        assert_allclose(D[2, 0], 0.0, rtol=0, atol=0)
        assert_allclose(D[3, 0], D0[2, 0], rtol=0, atol=0)

    @pytest.mark.parametrize("eps", [0.0, -1e-3, float("nan"), float("inf")])
    def test_bad_eps(self, hdd_plant, eps):
        with pytest.raises(InvalidParameterError, match="eps"):
            regularize(hdd_plant, eps)

    def test_needs_partition_for_plain_ss(self, hdd_plant):
        with pytest.raises(InvalidParameterError, match="nmeas"):
            regularize(hdd_plant.sys, 1e-3)

    def test_partition_mismatch(self, hdd_plant):
        with pytest.raises(InvalidParameterError, match="disagree"):
            regularize(hdd_plant, 1e-3, nmeas=2, ncon=1)

    def test_bad_option(self, hdd_plant):
        with pytest.raises(InvalidParameterError, match="sensor"):
            regularize(hdd_plant, 1e-3, sensor="yes")


# --------------------------------------------------------------------------------------
# riccati_hinfsyn
# --------------------------------------------------------------------------------------
@riccati
@needs_slycot
class TestRiccatiHinfsyn:
    def test_regular_problem_sp_2_11(self):
        P = sp_example_2_11()
        r = riccati_hinfsyn(P, 1, 1)
        CL = P.lft(r.K)
        assert is_hurwitz(CL.A)
        assert_allclose(r.gamma, hinf_norm(CL), rtol=1e-9, atol=0)
        # S&P report gamma = 1.37 (2 decimals); see tests/test_literature.py
        assert_allclose(r.gamma, 1.37, rtol=0, atol=6e-3)
        assert r.gamma <= r.gamma_reported * (1 + 1e-3)

    def test_slicot_search_agrees_on_regular_problem(self):
        P = sp_example_2_11()
        a = riccati_hinfsyn(P, 1, 1)
        b = riccati_hinfsyn(P, 1, 1, search="slicot")
        assert_allclose(b.gamma, a.gamma, rtol=2e-3, atol=0)

    def test_slicot_search_reported_gamma_can_be_wrong(self, hdd_plant):
        # measured: control.hinfsyn reports ~1.02 on this regularized problem; the
        # result must carry the verified norm, not the reported one.
        r = riccati_hinfsyn(regularize(hdd_plant, 1e-2), search="slicot")
        Preg = regularize(hdd_plant, 1e-2).sys
        assert_allclose(r.gamma, hinf_norm(Preg.lft(r.K)), rtol=1e-9, atol=0)
        assert r.gamma > 1.5 * r.gamma_reported

    def test_loop_shift_equals_slicot_d22(self, hdd_plant):
        Preg = regularize(hdd_plant, 1e-3)
        a = riccati_hinfsyn(Preg, loop_shift=True)
        b = riccati_hinfsyn(Preg, loop_shift=False)
        assert a.loop_shifted and not b.loop_shifted
        assert_allclose(a.gamma, b.gamma, rtol=1e-4, atol=0)
        w = np.geomspace(1e2, 1e6, 7)
        assert_allclose(freqresp(a.K, w), freqresp(b.K, w), rtol=1e-2, atol=1e-6)

    def test_fixed_gamma_is_suboptimal(self, hdd_plant, hdd_reference):
        Preg = regularize(hdd_plant, 1e-3)
        g = 1.05 * hdd_reference.gamma
        r = riccati_hinfsyn(Preg, gamma=g)
        assert r.calls == 1
        assert r.gamma <= g * (1 + 1e-6)
        assert_allclose(r.gamma_reported, g, rtol=1e-12, atol=0)

    def test_too_small_gamma_raises(self, hdd_plant):
        with pytest.raises(RiccatiError):
            riccati_hinfsyn(regularize(hdd_plant, 1e-3), gamma=1.0)

    def test_singular_plant_refused_fast(self, hdd_plant):
        # refused by the rank check before any solve (the time: benchmarks/wallclock_bench.py)
        with pytest.raises(RiccatiError, match="D21 has rank 0"):
            riccati_hinfsyn(hdd_plant)

    def test_ill_posed_plant_times_out(self, hdd_plant):
        # the unregularized singular plant (D21 = 0): sb10ad does not return (measured)
        # the guard ends it (its wall time: benchmarks/wallclock_bench.py)
        with pytest.raises(RiccatiTimeoutError, match="did not return within 2 s"):
            riccati_hinfsyn(hdd_plant, timeout=2.0, check_rank=False, search="slicot")

    def test_bad_arguments(self, hdd_plant):
        Preg = regularize(hdd_plant, 1e-3).sys
        with pytest.raises(InvalidParameterError, match="timeout"):
            riccati_hinfsyn(Preg, 1, 1, timeout=0)
        with pytest.raises(InvalidParameterError, match="gamma"):
            riccati_hinfsyn(Preg, 1, 1, gamma=-1.0)
        with pytest.raises(InvalidParameterError, match="search"):
            riccati_hinfsyn(Preg, 1, 1, search="fast")
        with pytest.raises(InvalidParameterError, match="nmeas"):
            riccati_hinfsyn(Preg, 3, 1)
        with pytest.raises(ModelError, match="continuous"):
            riccati_hinfsyn(control.ss(Preg.A, Preg.B, Preg.C, Preg.D, 0.1), 1, 1)
        A = np.array(Preg.A)
        A[0, 0] = np.nan
        with pytest.raises(InvalidParameterError, match="NaN"):
            riccati_hinfsyn(control.ss(A, Preg.B, Preg.C, Preg.D), 1, 1)


def test_missing_slycot_raises_optional_dependency_error(monkeypatch):
    P = sp_example_2_11()
    monkeypatch.setitem(sys.modules, "slycot", None)
    with pytest.raises(OptionalDependencyError, match="pip install slycot"):
        riccati_hinfsyn(P, 1, 1)


# --------------------------------------------------------------------------------------
# riccati_reference (HDD problem)
# --------------------------------------------------------------------------------------
@riccati
@needs_slycot
class TestHDDReference:
    def test_sweep_is_monotone_and_verified(self, hdd_plant, hdd_reference):
        ref = hdd_reference
        rows = [r for r in ref.rows if not r.error]
        assert len(rows) == len(ref.rows) == 5
        g0 = np.array([r.gamma_original for r in rows])
        greg = np.array([r.gamma_regularized for r in rows])
        # the original loop is a sub-block of the regularized one
        assert np.all(g0 <= greg * (1 + 1e-6))
        # the regularized optimum decreases as eps -> 0
        assert np.all(np.diff(g0) <= 1e-6 * g0[1:])
        assert all(r.stable for r in rows)

    def test_reference_value(self, hdd_plant, hdd_reference):
        ref = hdd_reference
        # independent recomputation with the stored controller
        CL = hdd_plant.sys.lft(ref.K)
        assert is_hurwitz(CL.A)
        assert_allclose(hinf_norm(CL), ref.gamma, rtol=1e-8, atol=0)
        # measured: 3.12363 (eps 1e-2), 3.09534, 3.08806, 3.08578, 3.08510 (eps 1e-6); the Riccati
        # feasibility boundary at eps = 1e-9 is 3.08473, so the reference is converged to ~0.02 %
        assert ref.eps == 1e-6
        assert_allclose(ref.gamma, 3.0851, rtol=3e-4, atol=0)
        assert 0 < ref.convergence < 1e-3

    def test_breakdown_stops_the_walk(self, hdd_plant):
        # with a single realization, below eps ~ 1e-7 the controllers degrade: the rule must
        # stop at the last monotone level instead of reporting a broken one
        ref = riccati_reference(hdd_plant, eps_values=(1e-3, 1e-5, 1e-9), freq_scales=(1.0,))
        g0 = [r.gamma_original for r in ref.rows]
        assert ref.gamma == min(g0[: [r.eps for r in ref.rows].index(ref.eps) + 1])
        assert ref.gamma <= g0[0]

    def test_bad_eps_values(self, hdd_plant):
        with pytest.raises(InvalidParameterError, match="eps_values"):
            riccati_reference(hdd_plant, eps_values=())
        with pytest.raises(InvalidParameterError, match="eps_values"):
            riccati_reference(hdd_plant, eps_values=(1e-3, 0.0))


@riccati
@needs_slycot
def test_lmi_gamma_opt_within_0p2_percent_of_riccati_reference(hdd_plant, hdd_reference):
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    res = lmi.hinfsyn_lmi(hdd_plant)
    # the LMI's minimized bound and the Riccati reference are independent routes to the optimum
    assert abs(res.gamma_opt - hdd_reference.gamma) <= 2e-3 * hdd_reference.gamma


@riccati
@needs_slycot
@pytest.mark.lmi_accuracy
def test_lmi_verified_gamma_within_0p2_percent_of_riccati_reference(hdd_plant, hdd_reference):
    # measured: 3.08898 vs reference 3.08510 (+0.13 %)
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    res = lmi.hinfsyn_lmi(hdd_plant)
    CL = hdd_plant.sys.lft(res.K)
    assert is_hurwitz(CL.A)
    g = hinf_norm(CL)
    assert_allclose(res.gamma, g, rtol=1e-5, atol=0)
    assert abs(g - hdd_reference.gamma) <= 2e-3 * hdd_reference.gamma


@riccati
@needs_slycot
def test_lmi_and_riccati_agree_on_regular_problem():
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    P = sp_example_2_11()
    r = riccati_hinfsyn(P, 1, 1)
    res = lmi.hinfsyn_lmi(P, 1, 1, mode="optimal")
    g = hinf_norm(P.lft(res.K))
    assert_allclose(g, r.gamma, rtol=1e-3, atol=0)
    assert_allclose(res.gamma_opt, r.gamma, rtol=1e-3, atol=0)


@pytest.mark.riccati
@pytest.mark.parametrize("factor", [1.3, 1.02])
def test_reference_keeps_the_best_verified_level_past_a_bad_one(hdd_plant, monkeypatch, factor):
    # one bad solve (the eps = 1e-4 controller detuned: x 1.3 destabilizes the loop, x 1.02 only
    # raises its norm) must neither stop the sweep nor displace the best verified level
    # (eps = 1e-5); the first rule stopped at the bad level and returned eps = 1e-3
    pytest.importorskip("slycot")
    import dataclasses

    from dostudy.synthesis import riccati as R

    real = R.riccati_hinfsyn

    def detuned(P, nmeas, ncon, **kw):
        r = real(P, nmeas, ncon, **kw)
        sys_ = P.sys if hasattr(P, "sys") else P
        eps = float(np.asarray(sys_.D)[-1, sys_.ninputs - 2])  # the fictitious noise input of regularize
        if abs(eps - 1e-4) < 1e-12:
            K = control.ss(r.K.A, r.K.B, factor * np.asarray(r.K.C), factor * np.asarray(r.K.D))
            r = dataclasses.replace(r, K=K)
        return r

    monkeypatch.setattr(R, "riccati_hinfsyn", detuned)
    ref = R.riccati_reference(hdd_plant, eps_values=(1e-3, 1e-4, 1e-5), timeout=30)
    by_eps = {row.eps: row for row in ref.rows}
    if by_eps[1e-4].stable:  # worse but stabilizing: a reported monotonicity violation
        assert by_eps[1e-4].gamma_original > by_eps[1e-3].gamma_original
        assert not ref.monotone and ref.violations == (1e-4,)
    else:  # destabilizing: an invalid level, skipped
        assert math.isinf(by_eps[1e-4].gamma_original)
    assert ref.eps == 1e-5 and ref.gamma == by_eps[1e-5].gamma_original
    assert ref.gamma < by_eps[1e-3].gamma_original

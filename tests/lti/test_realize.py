"""Tests of dostudy.lti.realize: well-scaled realizations."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import ImproperModelError, InvalidParameterError
from dostudy.lti.realize import (
    cascade_realization,
    companion_realization,
    realize,
)
from tests.frf import assert_same_frf


def test_realization_is_balanced_and_exact():
    sys = control.tf([3.0, 0.0, 7e8], [1.0, 30.0, 4e6]) * control.tf([1.0], [1.0, 5.0])
    r = cascade_realization(sys)
    assert r.nstates == 3
    assert_same_frf(r, sys)


def test_companion_and_realize_forms():
    # the 14-decade coefficients of Q/(1-Q) for a 1 kHz filter stay exact in companion form
    wq = 2 * np.pi * 1000.0
    sys = control.tf([3 * wq**2, wq**3], [1.0, 3 * wq, 0.0, 0.0])
    assert_same_frf(companion_realization(sys), sys, w=np.geomspace(1.0, 1e6, 100), rtol=1e-9)
    for form in ("companion", "cascade"):
        assert_same_frf(realize(control.tf([1.0], [1.0, 2.0, 1.0]), form=form),
                        control.tf([1.0], [1.0, 2.0, 1.0]))
    with pytest.raises(InvalidParameterError, match="realization form"):
        realize(control.tf([1.0], [1.0, 1.0]), form="jordan")
    with pytest.raises(ImproperModelError):
        cascade_realization(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))


# --- mutation-testing survivors (data/benchmarks/mutation.md): exact values of the small helpers ---


def test_ss_relative_degree_from_markov_parameters():
    from dostudy.lti.realize import ss_relative_degree

    # 1/(s+1)^3 and s/(s+1)^3 in companion form: the first nonzero C A^(k-1) B is at k = 3, resp. 2
    for num, d in (([1.0], 3), ([1.0, 0.0], 2), ([1.0, 0.0, 0.0], 1), ([2.0, 0.0, 0.0, 1.0], 0)):
        sys = control.ss(control.tf(num, [1.0, 3.0, 3.0, 1.0]))
        assert ss_relative_degree(sys) == d, num
    # badly scaled: 1e8 / ((s + 1e4)(s + 1e-2)), Markov parameters 0 then 1e8: degree 2
    sys = control.ss([[-1e4, 1.0], [0.0, -1e-2]], [[0.0], [1e8]], [[1.0, 0.0]], [[0.0]])
    assert ss_relative_degree(sys) == 2
    # a first Markov parameter 1e-12 of the scale |C||B| counts as zero at rtol 1e-9, not at 1e-13
    sys = control.ss([[-1.0, 1.0], [0.0, -1.0]], [[1e-12], [1.0]], [[1.0, 0.0]], [[0.0]])
    assert ss_relative_degree(sys) == 2
    assert ss_relative_degree(sys, rtol=1e-13) == 1
    with pytest.raises(InvalidParameterError, match="zero system has no relative degree"):
        ss_relative_degree(control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.0]]))
    with pytest.raises(InvalidParameterError, match="identically zero"):
        ss_relative_degree(control.ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]]))


def test_row_realization_is_exact_and_checks_properness():
    from dostudy.lti.realize import row_realization

    den = np.array([2.0, 6.0, 4.0])  # 2 (s + 1)(s + 2): a non-monic denominator
    nums = [np.array([2.0]), np.array([4.0, 0.0]), np.array([2.0, 1.0, 0.0])]
    sys = row_realization(nums, den)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (2, 3, 1)
    for j, num in enumerate(nums):
        ref = control.tf(num, den)
        got = control.ss(sys.A, sys.B[:, [j]], sys.C, sys.D[:, [j]])
        assert_same_frf(got, ref, w=np.geomspace(1e-2, 1e3, 40), rtol=1e-12)
    assert_allclose(sys.D, [[0.0, 0.0, 1.0]], atol=0)
    with pytest.raises(ImproperModelError, match="improper entry in a DO block"):
        row_realization([np.array([1.0, 0.0, 0.0, 0.0])], den)


def test_check_grid_spans_two_decades_past_the_roots():
    from dostudy.lti.realize import check_grid

    w = check_grid(control.tf([1.0, 10.0], [1.0, 1100.0, 1e5]))  # zero 10, poles 100 and 1000
    assert w.size == 400
    assert_allclose([w[0], w[-1]], [10.0 / 100.0, 1000.0 * 100.0], rtol=1e-12)
    w = check_grid(control.ss([[-3.0, 0.0], [0.0, -300.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]]))
    assert_allclose([w[0], w[-1]], [3e-2, 3e4], rtol=1e-12)
    # roots at the origin are ignored; no root at all: 1e-3 .. 1e3
    assert_allclose(check_grid(control.tf([1.0], [1.0, 0.0]))[[0, -1]], [1e-3, 1e3], rtol=1e-12)
    assert_allclose(check_grid(control.tf([1.0], [1.0, 0.0, 0.0]), control.tf([1.0], [1.0, 5.0]))[[0, -1]],
                    [5e-2, 5e2], rtol=1e-12)


def test_minimal_if_exact_removes_only_exact_cancellations():
    from dostudy.lti.realize import minimal_if_exact

    # 1/(s + 5) with an uncontrollable mode at -2: a removable state
    full = control.ss([[-2.0, 0.0], [0.0, -5.0]], [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    red = minimal_if_exact(full, 1e-8)
    assert red.nstates == 1
    assert_same_frf(red, control.tf([1.0], [1.0, 5.0]), w=np.geomspace(1e-2, 1e3, 40), rtol=1e-9)
    # a minimal system and the empty one come back as they are
    mini = control.ss(control.tf([1.0], [1.0, 3.0, 2.0]))
    assert minimal_if_exact(mini, 1e-8) is mini
    static = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])
    assert minimal_if_exact(static, 1e-8) is static


def test_minimal_if_exact_keeps_a_reduction_that_changes_the_response(monkeypatch):
    import importlib

    realize_mod = importlib.import_module("dostudy.lti.realize")  # (dostudy.lti.realize is also a function)

    full = control.ss([[-2.0, 0.0], [0.0, -5.0]], [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    wrong = control.ss([[-5.0]], [[1.0]], [[1.001]], [[0.0]])  # 0.1 % off everywhere
    # the stable route (balanced truncation) and the unstable one (minreal) are both checked
    reduced = (wrong.A, wrong.B, wrong.C, None)
    monkeypatch.setattr(realize_mod, "balanced_minimal", lambda A, B, C, **k: reduced)
    assert realize_mod.minimal_if_exact(full, 1e-4) is full
    assert realize_mod.minimal_if_exact(full, 2e-3).nstates == 1
    monkeypatch.setattr(realize_mod, "balanced_minimal", lambda A, B, C, **k: None)
    monkeypatch.setattr(realize_mod.control, "minreal", lambda sys, tol=None, verbose=False: wrong)
    assert realize_mod.minimal_if_exact(full, 1e-4) is full
    assert realize_mod.minimal_if_exact(full, 2e-3).nstates == 1

    def boom(*a, **k):
        raise np.linalg.LinAlgError("slycot failure")

    monkeypatch.setattr(realize_mod.control, "minreal", boom)
    assert realize_mod.minimal_if_exact(full, 1e-4) is full


def test_companion_realization_static_strictly_proper_and_improper():
    static = companion_realization(control.tf([6.0], [2.0]))
    assert static.nstates == 0 and float(static.D[0, 0]) == 3.0
    # pole at the origin (w0 from the nonzero poles only) and a biproper numerator
    sys = control.tf([2.0, 3.0, 1.0], [4.0, 40.0, 0.0])
    r = companion_realization(sys)
    assert r.nstates == 2 and float(r.D[0, 0]) == 0.5
    assert_same_frf(r, sys, w=np.geomspace(1e-2, 1e4, 60), rtol=1e-10)
    # all poles at the origin (w0 = 1)
    assert_same_frf(companion_realization(control.tf([1.0, 1.0], [1.0, 0.0, 0.0])),
                    control.tf([1.0, 1.0], [1.0, 0.0, 0.0]), w=np.geomspace(1e-2, 1e2, 30), rtol=1e-10)
    with pytest.raises(ImproperModelError, match="relative degree -1"):
        companion_realization(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))


@pytest.mark.parametrize("split", [0.0, 1e-11, 1e-10, 1e-9])
def test_discrete_order_does_not_depend_on_how_rounding_splits_a_cancellation(split):
    """A sampled DO carries pole-zero pairs that cancel in exact arithmetic; the rounding of the
    upstream synthesis splits them by amounts that differ with the BLAS kernel, and their Hankel
    values land anywhere from 1e-16 to 1e-8 of the largest (the NSS DO: 6.9e-10 on one kernel, 1.0e-8
    on another). With ``tail_rtol`` the order does not follow: the cut is the balanced-truncation
    bound over the whole tail, not one Hankel threshold (the 1e-11 threshold alone, the default,
    keeps a pair split by 1e-10 or more: order 3 instead of 2)."""
    from dostudy.lti.realize import minimal_realization

    dt = 1e-4

    def canonical(num, den):  # controllable canonical form, built by hand (no cancellation on the way)
        num, den = np.asarray(num, float) / den[0], np.asarray(den, float) / den[0]
        n = len(den) - 1
        num = np.concatenate([np.zeros(n + 1 - len(num)), num])
        A = np.zeros((n, n))
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
        B = np.zeros((n, 1))
        B[0, 0] = 1.0
        return control.ss(A, B, (num[1:] - num[0] * den[1:])[None, :], [[num[0]]], dt)

    core = canonical([0.3, 0.1], [1.0, -1.2, 0.5])  # poles inside |z| < 1
    a = 0.6

    def with_pair(delta):  # a pole at z = a against a zero at a + delta
        return control.series(canonical([1.0, -(a + delta)], [1.0, -a]), core)

    full = with_pair(split)
    assert full.nstates == 3
    red = minimal_realization(full, 1e-9, tail_rtol=1e-7)
    assert red.nstates == 2
    # the default removes only what is below the Hankel threshold: exact to rounding
    assert minimal_realization(full, 1e-9).nstates == (2 if split <= 1e-11 else 3)
    w = np.linspace(1.0, np.pi / dt, 200)
    h_full = np.array([complex(full(np.exp(1j * x * dt))) for x in w])
    h_red = np.array([complex(red(np.exp(1j * x * dt))) for x in w])
    assert np.max(np.abs(h_full - h_red)) <= 1e-7 * np.max(np.abs(h_full))
    # a genuine mode is kept: the same pair split by 1e-3 is a dynamic of its own, not rounding
    assert minimal_realization(with_pair(1e-3), 1e-9, tail_rtol=1e-7).nstates == 3


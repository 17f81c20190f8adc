"""Tests of dostudy.synthesis.plant: fictitious plant, eq. (12), PBH checks."""

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import (
    ImproperModelError,
    InvalidParameterError,
    NotSISOError,
    NotStabilizableError,
    VerificationError,
)
from dostudy.models import ModelType, hdd_models, random_plant, table2_weights
from dostudy.synthesis.fictitious import fictitious_plant
from dostudy.synthesis.plant import (
    GeneralizedPlant,
    check_detectable,
    check_stabilizable,
    generalized_plant,
)
from tests.frf import assert_same_frf


def test_hdd_fictitious_plant_is_P_r():
    m = hdd_models()
    P = fictitious_plant(m.P_id, m.P_n)
    assert isinstance(P, control.StateSpace)
    assert P.nstates == 2  # P_n cancelled exactly: O(P) = O(P_r)
    assert_same_frf(P, m.P_r)
    # its poles are those of P_r (eq. 26)
    poles = np.sort_complex(np.linalg.eigvals(P.A))
    assert_allclose(poles, np.sort_complex(m.P_r.poles()), rtol=1e-9, atol=0)


@given(seed=st.integers(0, 2**31 - 1), mt=st.sampled_from(list(ModelType)), stable=st.booleans())
def test_cancels_any_nominal_model(seed, mt, stable):
    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, mt, stable=stable)
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True)
    P = fictitious_plant(P_n * P_r, P_n)
    # unstable / non-minimum-phase factors of P_n cancel: P is P_r, with P_r's order
    assert P.nstates == len(np.atleast_1d(P_r.poles()))
    w = np.geomspace(1e-2, 1e4, 200)
    assert_same_frf(P, P_r, w=w, rtol=1e-5)


def test_mismatch_keeps_all_dynamics():
    P_n = control.tf([2.0], [1.0, 3.0])
    P_id = control.tf([2.2], [1.0, 3.3]) * control.tf([100.0], [1.0, 10.0, 100.0])
    P = fictitious_plant(P_id, P_n)
    assert P.nstates == 3
    assert_same_frf(P, P_id / P_n)


def test_fictitious_plant_bad_input():
    P_n = control.tf([1.0], [1.0, 1.0, 1.0])
    with pytest.raises(ImproperModelError, match=r"1 - 2"):
        fictitious_plant(control.tf([1.0], [1.0, 1.0]), P_n)
    with pytest.raises(NotSISOError):
        fictitious_plant(control.rss(2, 2, 2), P_n)
    with pytest.raises(InvalidParameterError):
        fictitious_plant(control.tf([np.nan], [1.0, 1.0]), P_n)
    with pytest.raises(InvalidParameterError):
        fictitious_plant(P_n, control.tf([0.0], [1.0, 1.0]))


def test_generalized_plant_eq12_blocks():
    m = hdd_models()
    W1, W2 = table2_weights()
    P = fictitious_plant(m.P_id, m.P_n)
    G = generalized_plant(P, W1, W2)
    assert G.sys.input_labels == ["w", "u_Q"]
    assert G.sys.output_labels == ["z1", "z2", "y"]
    assert (G.nw, G.nu, G.nz, G.ny, G.n) == (1, 1, 2, 1, 6)
    assert_allclose(G.D, [[1.0, -1.0], [0.0, -100.0], [0.0, 1.0]], rtol=1e-12, atol=1e-12)
    # each channel by frequency response (eqs. 6-11)
    w = np.geomspace(1e1, 1e6, 50)
    ch = {
        (0, 0): W1, (0, 1): -W1,  # z1 = W1 (w - u_Q)
        (1, 0): 0 * W2, (1, 1): -W2,  # z2 = -W2 u_Q
        (2, 0): m.P_r, (2, 1): 1 - m.P_r,  # y = P (w - u_Q) + u_Q
    }
    for (i, j), ref in ch.items():
        got = np.array([G.sys(1j * wk)[i, j] for wk in w])
        exp = np.array([complex(ref(1j * wk)) for wk in w])
        assert_allclose(got, exp, rtol=1e-8, atol=1e-10)


def test_generalized_plant_static_weights_and_biproper_P():
    P = control.tf([2.0, 1.0], [1.0, 3.0])  # D_p = 2 -> D22 = -1
    G = generalized_plant(P, 0.5, control.tf([1.0, 2.0], [1.0, 20.0]))
    assert G.n == 2
    assert_allclose(G.D21, [[2.0]], rtol=0, atol=1e-12)
    assert_allclose(G.D22, [[-1.0]], rtol=0, atol=1e-12)
    assert_allclose(G.D11, [[0.5], [0.0]], rtol=0, atol=1e-12)


def test_generalized_plant_bad_input():
    W1, W2 = table2_weights()
    with pytest.raises(ImproperModelError):
        generalized_plant(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]), W1, W2)
    with pytest.raises(NotSISOError):
        generalized_plant(control.tf([1.0], [1.0, 1.0]), control.rss(1, 2, 1), W2)
    with pytest.raises(InvalidParameterError):
        generalized_plant(control.tf([1.0], [1.0, np.inf]), W1, W2)


def test_lft_matches_python_control_and_closes_d22():
    # the closed loop w -> z of eq. (12) with u = K y, for D22 = 0 (strictly proper P) and
    # D22 = -1 (bi-proper P): python-control's lft (no D22 term when D22 = 0) and the formula
    W1, W2 = table2_weights()
    K = control.ss([[-50.0]], [[1.0]], [[40.0]], [[0.2]])
    w = np.geomspace(1e-1, 1e5, 60)
    for P in (control.tf([1e4], [1.0, 20.0, 1e4]), control.tf([2.0, 1.0], [1.0, 3.0])):
        G = generalized_plant(P, W1, W2)
        cl = G.lft(K)
        assert_same_frf(cl, G.sys.lft(K, 1, 1), w=w, rtol=1e-8)
        # channel w -> z1 is W1 (1 - Q) / (1 - Q + Q P) with u_Q = K y (Section 2.3)
        q = np.array([complex(K(1j * wk)) for wk in w])
        p = np.array([complex(P(1j * wk)) for wk in w])
        w1 = np.array([complex(W1(1j * wk)) for wk in w])
        z1 = np.array([complex(cl(1j * wk)[0, 0]) for wk in w])
        assert_allclose(z1, w1 * (1 - q) / (1 - q + q * p), rtol=1e-8, atol=1e-12)
    # u = K y with D_K D22 = 1 is not well posed
    G = generalized_plant(control.tf([2.0, 1.0], [1.0, 3.0]), W1, W2)  # D22 = -1
    with pytest.raises(VerificationError, match="not well posed"):
        G.lft(control.ss([], [], [], [[-1.0]]))
    with pytest.raises(InvalidParameterError, match="input"):
        G.lft(control.rss(1, 2, 1))


def test_partition_validation():
    sys = control.rss(3, 3, 2)
    G = GeneralizedPlant.from_ss(sys, nmeas=1, ncon=1)
    assert (G.nw, G.nu, G.nz, G.ny) == (1, 1, 2, 1)
    assert_allclose(G.B2, np.asarray(sys.B)[:, 1:], rtol=0, atol=0)
    assert_allclose(G.D21, np.asarray(sys.D)[2:, :1], rtol=0, atol=0)
    with pytest.raises(InvalidParameterError):
        GeneralizedPlant(sys, nw=1, nu=2, nz=2, ny=1)
    with pytest.raises(InvalidParameterError):
        GeneralizedPlant.from_ss(sys, nmeas=0, ncon=1)


def test_pbh_checks():
    A = np.diag([1.0, -2.0])
    check_stabilizable(A, [[1.0], [0.0]])  # the unstable mode is controllable
    with pytest.raises(NotStabilizableError, match="eigenvalue 1"):
        check_stabilizable(A, [[0.0], [1.0]])
    check_detectable([[1.0, 0.0]], A)
    with pytest.raises(NotStabilizableError, match="detectable"):
        check_detectable([[0.0, 1.0]], A)
    # an uncontrollable *stable* mode is fine
    check_stabilizable(np.diag([-1.0, -2.0]), [[0.0], [1.0]])


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_cancel_tolerance_is_relative_to_the_larger_root():
    from dostudy.synthesis.fictitious import _cancel as _cancel_records

    def _cancel(zeros, poles, rtol):
        z, p, records = _cancel_records(zeros, poles, rtol)
        return z, p, sum(c.cancelled for c in records)

    # |p - z| = 0.0101 <= 0.01 max(|z|, |p|) = 0.010101: cancelled (not against |z| = 1 alone)
    z, p, n = _cancel(np.array([1.0]), np.array([1.0101, -5.0]), 0.01)
    assert n == 1 and z.size == 0
    assert_allclose(p, [-5.0], rtol=0)
    # the same pair with the roles swapped, and one just outside the tolerance
    z, p, n = _cancel(np.array([1.0101]), np.array([1.0]), 0.01)
    assert n == 1 and z.size == 0 and p.size == 0
    z, p, n = _cancel(np.array([1.0]), np.array([1.0102]), 0.01)
    assert n == 0 and z.size == 1 and p.size == 1
    # a complex pair cancels against its nearest pole only; roots at the origin use the 1e-8 floor
    z, p, n = _cancel(np.array([-1 + 2j, -1 - 2j]), np.array([-1 - 2j, -1 + 2j, -3.0]), 1e-9)
    assert n == 2 and z.size == 0
    assert_allclose(p, [-3.0], rtol=0)
    z, p, n = _cancel(np.array([0.0]), np.array([1e-15, -10.0]), 1e-6)
    assert n == 1
    assert_allclose(p, [-10.0], rtol=0)


def test_pbh_threshold_scales_with_the_norm_of_the_matrices():
    # |[A, B]| = 2e3: a mode whose input gain is 1e-8 is uncontrollable at tol 1e-9 x 2e3 = 2e-6
    A = np.diag([1e3, -2e3])
    with pytest.raises(NotStabilizableError, match="eigenvalue 1000"):
        check_stabilizable(A, [[1e-8], [1.0]])
    check_stabilizable(A, [[1e-5], [1.0]])  # 1e-5 > 2e-6: controllable
    with pytest.raises(NotStabilizableError, match="detectable"):
        check_detectable([[1e-8, 1.0]], A)
    check_detectable([[1e-5, 1.0]], A)


# ---------------------------------------------------------------- the sensor-noise channel
def test_generalized_plant_with_sensor_noise_adds_only_the_n_column():
    m = hdd_models()
    W1, W2 = table2_weights()
    P = fictitious_plant(m.P_id, m.P_n)
    Wn = control.tf([1e-2 / 1e5, 1e-2], [1 / 1e7, 1.0])
    G0 = generalized_plant(P, W1, W2)
    G = generalized_plant(P, W1, W2, Wn=Wn)
    assert (G.nw, G.nu, G.nz, G.ny) == (2, 1, 2, 1)
    assert G.sys.input_labels == ["w", "n", "u_Q"]
    assert G.sys.nstates == G0.sys.nstates + 1
    # the w and u_Q columns are eq. (12) unchanged; n reaches y through Wn and nothing else
    for j_new, j_old in ((0, 0), (2, 1)):
        for i in range(3):
            assert_same_frf(G.sys[i, j_new], G0.sys[i, j_old])
    assert_same_frf(G.sys[2, 1], control.ss(Wn))
    for i in (0, 1):
        resp = control.frequency_response(G.sys[i, 1], np.geomspace(1.0, 1e7, 20))
        assert np.max(np.abs(resp.magnitude)) == 0.0
    # D21 = [D_p, Wn(inf)] has full row rank: the problem becomes regular
    assert np.linalg.matrix_rank(G.D21) == 1 and np.linalg.matrix_rank(G0.D21) == 0

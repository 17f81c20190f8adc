"""Tests of dostudy.do.observer: the one DisturbanceObserver type, eqs. (14), (18), (21), Table 3.

Both wirings of the one type are checked here on the DO itself (``C_DO`` for the parallel
wiring, the two-input ``block`` for the Figure-1 wiring); the servo interconnection of either
wiring is tested in ``tests/servo/test_loop.py``.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.do import (
    TABLE3,
    AllpassInverse,
    CompensatorSpec,
    DisturbanceObserver,
    allpass_inverse,
    compensator_structure,
    do_controller,
    order_formula,
    realized_fictitious_plant,
)
from dostudy.errors import (
    IllPosedError,
    ImaginaryAxisError,
    ImproperModelError,
    InvalidParameterError,
    ModelError,
)
from dostudy.lti import closed_loop_poles, freqresp
from dostudy.models import ModelType, classify, hdd_models, random_plant, table2_weights
from tests.scopes import MODULE


def fr(sys, w):
    """Frequency response of a SISO system at w [rad/s]."""
    return np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel()


def column(sys: control.StateSpace, j: int) -> control.StateSpace:
    """Input column ``j`` of a two-input state-space block."""
    return control.ss(sys.A, sys.B[:, j : j + 1], sys.C, sys.D[:, j : j + 1])


# ---------------------------------------------------------------- DO assembly (Table 3)


def binomial_q(tau: float, order: int = 3) -> control.TransferFunction:
    """Stand-in Q filter ((order*tau s + 1)/(tau s + 1)^order), Q(0) = 1, strictly proper."""
    den = np.array([1.0])
    for _ in range(order):
        den = np.polymul(den, [tau, 1.0])
    return control.tf([order * tau, 1.0], den)


def test_ill_posed_do_controller():
    Q = control.ss([[-1.0]], [[1.0]], [[1.0]], [[1.0]])  # Q(inf) = 1
    with pytest.raises(IllPosedError, match="1 - Q"):
        do_controller(Q, control.tf([1.0, 1.0], [1.0, 2.0]))


def test_hdd_do_standin_matches_eq21():
    m = hdd_models()
    Q = binomial_q(1 / (2 * math.pi * 1000))
    spec = CompensatorSpec(complex_poles=((2 * math.pi * 8000, 0.5),))
    r = do_controller(Q, m.P_n, compensator=spec)
    assert r.model_type is ModelType.MP_STRICTLY_PROPER
    assert r.minimally_required == TABLE3[ModelType.MP_STRICTLY_PROPER][0]
    assert r.order == 3 + 2  # O(Q) + O(P_n): the compensator poles are the inverse's states
    w = np.logspace(1, 6, 200)
    q = fr(Q, w)
    expected = q / (1 - q) / fr(m.P_n, w) * spec.frequency_response(w)
    assert_allclose(fr(r.C_DO, w), expected, rtol=1e-8, atol=0)
    # the DO loop equals Q/(1-Q) P_r C_comp (P_id = P_n P_r) and is stable for this stand-in
    L = r.open_loop(m.P_id)
    assert_allclose(fr(L, w), q / (1 - q) * fr(m.P_r, w) * spec.frequency_response(w), rtol=1e-6, atol=0)
    assert np.all(closed_loop_poles(L).real < 0)


def test_do_controller_errors():
    P_n = hdd_models().P_n
    Q = binomial_q(1e-4)
    with pytest.raises(ImproperModelError, match="compensator"):
        do_controller(Q, P_n)
    with pytest.raises(InvalidParameterError, match="does not match"):
        do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(1e5,)))
    with pytest.raises(InvalidParameterError, match="does not match"):
        do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(1e5,), complex_poles=((1e5, 0.5),)))
    # a first-order compensator suffices for properness with a strictly proper Q ("proper" rule)
    r = do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(1e5,)), degree_rule="proper")
    assert r.C_DO.nstates >= 3
    assert "C_DO realized from the product transfer function (improper inverse part)" in r.notes
    # ... and the Figure-1 block is realized too: its y column is C_DO, its u_C column -C_U
    w = np.logspace(1, 6, 100)
    q = fr(Q, w)
    F = 1e5 / (1j * w + 1e5)
    assert_allclose(fr(column(r.block, 0), w), fr(r.C_DO, w), rtol=1e-6, atol=0)
    assert_allclose(fr(r.C_DO, w), q / (1 - q) / fr(P_n, w) * F, rtol=1e-6, atol=0)
    assert_allclose(fr(r.C_U, w), q / (1 - q) * F, rtol=1e-6, atol=0)
    with pytest.raises(ImproperModelError, match="improper"):
        do_controller(
            control.tf([0.5, 1.0], [1.0, 2.0]),
            P_n,
            compensator=CompensatorSpec(real_poles=(1e5,)),
            degree_rule="proper",
        )
    with pytest.raises(InvalidParameterError):
        do_controller(Q, P_n, compensator=CompensatorSpec(complex_poles=((1e5, 0.5),)), degree_rule="nope")
    with pytest.raises(ImproperModelError):
        do_controller(
            Q,
            P_n,
            compensator=CompensatorSpec(complex_poles=((1e5, 0.5),)),
            optional_filter=control.tf([1.0, 1.0], [1.0]),
        )
    with pytest.raises(ImaginaryAxisError):
        do_controller(Q, control.tf([1.0, 0.0, 1.0], [1.0, 2.0, 1.0]))


def test_biproper_optional_filter():
    P_n = control.tf([1.0, -2.0], [1.0, 3.0])  # non-minimum phase, bi-proper
    Q = binomial_q(0.5, order=2)
    r0 = do_controller(Q, P_n)
    assert r0.model_type is ModelType.NMP_BIPROPER and r0.optional == "C_comp1"
    w = np.logspace(-2, 3, 100)
    q = fr(Q, w)
    # B_bar(s) = B_us(-s) = -(s + 2): inverse = -(s + 3)/(s + 2), equal to 1/P_n at DC
    assert_allclose(fr(r0.C_DO, w), -q / (1 - q) * (1j * w + 3) / (1j * w + 2), rtol=1e-9, atol=0)
    r1 = do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(20.0,)))
    assert_allclose(fr(r1.C_DO, w), fr(r0.C_DO, w) * 20 / (1j * w + 20), rtol=1e-9, atol=0)
    assert r1.order == r0.order + 1


def _standin_q_for(P_eff) -> control.TransferFunction:
    """A second-order low-pass Q (Q(0) = 1) made slow enough that sup |Q (1 - P_eff)| < 0.8.

    The small-gain theorem then certifies the Q-loop 1 - Q + Q P_eff stable (Q, P_eff stable):
    an independent check for the realized loop below.
    """
    w = np.logspace(-4, 4, 2000)
    one_minus_p = 1 - fr(P_eff, w)
    wq = 10.0
    for _ in range(60):
        q = (wq / (1j * w + wq)) ** 2
        if np.max(np.abs(q * one_minus_p)) < 0.8:
            return control.tf([wq * wq], [1.0, 2 * wq, wq * wq])
        wq /= 1.5
    raise AssertionError("no stand-in Q found")


@given(
    seed=st.integers(0, 2**32 - 1),
    model_type=st.sampled_from(list(ModelType)),
    stable=st.booleans(),
)
def test_table3_random_plants_proper_and_stable(seed, model_type, stable):
    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, model_type, stable=stable)
    cls = classify(P_n)
    d = cls.relative_degree
    fast = 20.0 * float(np.max(np.abs(np.concatenate([cls.poles, cls.zeros, [1.0]]))))
    spec = None
    if d > 0:
        p, q = compensator_structure(d)
        spec = CompensatorSpec.from_parameters((p, q), [fast] * (p + q), [0.6] * p)
    P_eff = realized_fictitious_plant(P_n, spec)  # P_id = P_n: the Q-loop plant of the realized DO
    Q = _standin_q_for(P_eff)
    r = do_controller(Q, P_n, compensator=spec)
    assert r.model_type is model_type
    # proper (a state-space realization) and equal to eq. (21) on the j-omega axis
    w = np.logspace(-2, 3, 120)
    q = fr(Q, w)
    inv = allpass_inverse(P_n)
    comp = spec.frequency_response(w) if spec is not None else 1.0
    assert_allclose(fr(r.C_DO, w), q / (1 - q) * fr(inv.inverse, w) * comp, rtol=1e-6, atol=1e-12)
    # realized loop C_DO P_n equals the designed loop Q/(1-Q) P_eff ...
    L_real = r.open_loop(P_n)
    assert_allclose(fr(L_real, w), q / (1 - q) * fr(P_eff, w), rtol=1e-5, atol=1e-10)
    # ... which is stable (1 - Q + Q P_eff Hurwitz)
    char = control.tf([1.0], [1.0]) - Q + Q * P_eff
    num = control.minreal(char, verbose=False).num[0][0]
    assert np.all(np.roots(num).real < 0)
    if stable:  # internal stability of the DO loop itself (hidden modes = poles of P_n)
        assert np.all(closed_loop_poles(L_real).real < 0)


def _random_do(seed: int, model_type: ModelType, stable: bool):
    """A random P_n of a Table 3 type, its compensator (if required), a stand-in Q and the DO."""
    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, model_type, stable=stable)
    cls = classify(P_n)
    d = cls.relative_degree
    fast = 20.0 * float(np.max(np.abs(np.concatenate([cls.poles, cls.zeros, [1.0]]))))
    spec = None
    if d > 0:
        p, q = compensator_structure(d)
        spec = CompensatorSpec.from_parameters((p, q), [fast] * (p + q), [0.6] * p)
    Q = _standin_q_for(realized_fictitious_plant(P_n, spec))
    return P_n, spec, Q, do_controller(Q, P_n, compensator=spec)


@given(
    seed=st.integers(0, 2**32 - 1),
    model_type=st.sampled_from(list(ModelType)),
    stable=st.booleans(),
)
def test_one_type_holds_both_wirings(seed, model_type, stable):
    # one DisturbanceObserver for every Table 3 row: the C_DO column of the Figure-1 block
    # [y, u_C] -> d_hat is the parallel-wiring controller C_DO, and the u_C column is
    # -C_U = -Q/(1-Q) F B_us/B_bar (F the compensator, 1 when absent)
    P_n, spec, Q, r = _random_do(seed, model_type, stable)
    assert isinstance(r, DisturbanceObserver) and r.name == "proposed"
    assert (r.block.ninputs, r.block.noutputs) == (2, 1)
    w = np.logspace(-2, 3, 120)
    c_do = fr(r.C_DO, w)
    assert_allclose(fr(column(r.block, 0), w), c_do, rtol=1e-6, atol=1e-9 * np.max(np.abs(c_do)))
    q = fr(Q, w)
    inv = allpass_inverse(P_n)
    comp = spec.frequency_response(w) if spec is not None else 1.0
    expected_cu = q / (1 - q) * comp * fr(inv.allpass, w)
    assert_allclose(fr(r.C_U, w), expected_cu, rtol=1e-6, atol=1e-9 * np.max(np.abs(expected_cu)))
    assert_allclose(
        fr(column(r.block, 1), w), -expected_cu, rtol=1e-6, atol=1e-9 * np.max(np.abs(expected_cu))
    )
    # C_U shares the states of the block
    assert r.C_U.nstates == r.block.nstates
    # the record: Table 3 texts, orders, the inverse and the compensator it was built from
    assert (r.minimally_required, r.optional) == TABLE3[model_type]
    assert r.order == r.C_DO.nstates and r.q_order == 2
    assert isinstance(r.inverse, AllpassInverse)
    assert_allclose(r.inverse.B_bar, inv.B_bar, rtol=1e-12, atol=0)
    assert r.compensator_spec == spec
    assert (r.parts.compensator is None) == (spec is None)
    if spec is not None:
        assert_allclose(fr(r.parts.compensator, w), comp, rtol=1e-9, atol=0)
    # the parallel-wiring open loop is C_DO * P_id
    P_id = P_n * control.tf([1e4], [1.0, 100.0, 1e4])
    assert_allclose(fr(r.open_loop(P_id), w), c_do * fr(P_id, w), rtol=1e-6, atol=1e-12)


def test_figure1_block_of_a_non_minimum_phase_model():
    # P_n = 2 (2 - s) / ((s + 1)(s + 3)): one RHP zero, strictly proper (relative degree 1)
    P_n = control.tf([-2.0, 4.0], [1.0, 4.0, 3.0])
    spec = CompensatorSpec(real_poles=(200.0,))
    Q = _standin_q_for(realized_fictitious_plant(P_n, spec))
    r = do_controller(Q, P_n, compensator=spec)
    assert r.model_type is ModelType.NMP_STRICTLY_PROPER
    w = np.logspace(-2, 3, 200)
    s = 1j * w
    q = fr(Q, w)
    F = 200.0 / (s + 200.0)
    # B_us = s - 2, B_bar = B_us(-s) = -(s + 2): all-pass (s - 2)/(-(s + 2)), +1 at DC
    allpass = (s - 2.0) / (-(s + 2.0))
    inverse = (s + 1.0) * (s + 3.0) / (-2.0 * -(s + 2.0))  # A / (gain B_s B_bar), gain = -2
    assert_allclose(fr(r.C_DO, w), q / (1 - q) * inverse * F, rtol=1e-8, atol=0)
    assert_allclose(fr(column(r.block, 0), w), q / (1 - q) * inverse * F, rtol=1e-8, atol=0)
    assert_allclose(fr(r.C_U, w), q / (1 - q) * F * allpass, rtol=1e-8, atol=0)
    # for a nominal plant y = P_n u the row inverse * y - allpass * u vanishes (eq. 17)
    assert_allclose(inverse * fr(P_n, w), allpass, rtol=1e-12, atol=0)


# ---------------------------------------------------------------- HDD with the synthesized Q


@pytest.fixture(scope=MODULE)
def hdd_design():
    from dostudy.synthesis import design_q

    m = hdd_models()
    W1, W2 = table2_weights()
    # 5 % above the optimum: a well-conditioned Q; the default 0.1 % gave a Q
    # with a pole at +6e11 rad/s during development
    return m, design_q(m.P_id, m.P_n, W1, W2, suboptimality=0.05)


def test_hdd_do_from_design_q(hdd_design):
    m, qd = hdd_design
    W1, W2 = table2_weights()
    oc = order_formula(W1, W2, m.P_r, m.P_n)
    assert qd.Q.nstates == oc.O_Q == 6
    spec = CompensatorSpec(complex_poles=((2 * math.pi * 1e4, 0.5),))
    r = do_controller(qd, m.P_n, compensator=spec)
    assert r.order == oc.O_DO == 8  # the 2 compensator states carry the O(P_n) of Section 5.2
    assert r.model_type is ModelType.MP_STRICTLY_PROPER
    w = np.logspace(1, 6, 200)
    q = fr(qd.Q, w)
    expected = q / (1 - q) / fr(m.P_n, w) * spec.frequency_response(w)
    assert_allclose(fr(r.C_DO, w), expected, rtol=1e-6, atol=0)
    # the DO loop is internally stable (hidden modes: the stable poles of P_n)
    L = r.open_loop(m.P_id)
    assert np.all(closed_loop_poles(L).real < 0)
    # the record of the design: gamma, and the loop-shifted Q/(1-Q) of the synthesis is used
    assert r.design_value("gamma") == qd.gamma and r.design_value("missing", 1.5) == 1.5
    assert any("taken from the design" in n for n in r.notes)
    assert r.compensator_spec == spec and r.q_order == 6
    # both wirings: the y column of the Figure-1 block is C_DO, the u_C column -Q/(1-Q) C_comp1
    blk_y = fr(column(r.block, 0), w)
    assert_allclose(blk_y, fr(r.C_DO, w), rtol=1e-6, atol=1e-9 * np.max(np.abs(blk_y)))
    cu = q / (1 - q) * spec.frequency_response(w)
    assert_allclose(fr(r.C_U, w), cu, rtol=1e-6, atol=1e-9 * np.max(np.abs(cu)))


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


class _Design:
    """A synthesis result as do_controller reads it: ``Q`` and the design's ``Q_shifted``."""

    def __init__(self, Q, Q_shifted):
        self.Q, self.Q_shifted = Q, Q_shifted


def test_design_q_shifted_is_used_only_when_it_equals_q_over_1_minus_q():
    P_n = control.tf([1.0], [1.0, 1.0])
    Q = control.tf([10.0], [1.0, 11.0])  # Q/(1-Q) = 10/(s + 1): |Q/(1-Q)| = 10 at dc
    comp = CompensatorSpec(real_poles=(100.0,))
    own = control.tf([10.0], [1.0, 1.0])
    w = np.geomspace(1e-2, 1e4, 60)
    ref = do_controller(Q, P_n, compensator=comp)
    # equal to 1e-7 (relative): the design's Q_shifted is taken
    close = do_controller(_Design(Q, own * (1.0 + 1e-7)), P_n, compensator=comp)
    assert "Q/(1-Q) taken from the design (loop-shifted controller)" in close.notes
    assert_allclose(freqresp(close.parts.Q_shifted, w), freqresp(own, w) * (1.0 + 1e-7), rtol=1e-12)
    assert_allclose(freqresp(close.C_DO, w), freqresp(ref.C_DO, w) * (1.0 + 1e-7), rtol=1e-10)
    # 1e-3 off: the own Q/(1-Q) is used, with a note giving the difference
    far = do_controller(_Design(Q, own * 1.001), P_n, compensator=comp)
    assert not any("taken from the design" in n for n in far.notes)
    assert any(n.startswith("design's Q_shifted differs from Q/(1-Q) by 1.00e-03") for n in far.notes)
    assert_allclose(freqresp(far.C_DO, w), freqresp(ref.C_DO, w), rtol=1e-10)
    assert_allclose(freqresp(far.parts.Q_shifted, w), freqresp(own, w), rtol=1e-10)
    # the parts of the assembly: Q/(1-Q), the inverse s + 1 (all-pass part 1), the compensator
    assert ref.parts.compensator is not None and ref.parts.optional_filter is None
    assert_allclose(freqresp(ref.parts.Q_shifted, w), freqresp(own, w), rtol=1e-10)


def test_an_unstable_filter_is_refused_with_its_poles():
    P_n = control.tf([1.0], [1.0, 1.0])
    Q = control.tf([10.0], [1.0, 11.0])
    msg = r"optional_filter has poles \[2\.\] not in the open left half plane; an unstable filter would make"
    with pytest.raises(ModelError, match=msg):
        do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(100.0,)),
                      optional_filter=control.tf([1.0], [1.0, -2.0]))

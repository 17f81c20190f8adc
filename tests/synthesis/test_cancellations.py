"""Honest cancellations in ``P = P_id P_n^-1``: an unstable pair cancels only when it is one root.

ZOH does not preserve zeros: for ``P_id = P_n P_r`` the sampled models share their poles (``e^{pT}``)
but not their zeros, so the outside zero of a non-minimum-phase ``P_n,d`` meets a zero of
``P_id,d`` only approximately. Such a pair must be kept (``P`` has that unstable pole) and Theorem 1
checked on the true plant; the exact inverse of a non-minimum-phase ``P_n`` is refused by default.
"""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import NotStabilizableError, UnstableInverseError
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models.classify import classify
from dostudy.models.weights import sp_weight
from dostudy.synthesis.design import design_q, theorem1_check
from dostudy.synthesis.fictitious import EXACT_CANCEL_RTOL, factor_fictitious_plant

s = control.tf("s")
DT = 1.0 / 26.4e3
#: a resonance 20 krad/s (3.2 kHz) that P_id adds to P_n
P_R = 2.0e4**2 / (s**2 + 0.1 * 2.0e4 * s + 2.0e4**2)

#: the four model types of Table 3: (stable, minimum phase) of P_n
TABLE3 = {
    "stable_mp": 1e5 / (s**2 + 100 * s + 1e5),
    "stable_nmp": 1e5 * (1 - s / 500.0) / (s**2 + 100 * s + 1e5),
    "unstable_mp": 1e5 / ((s - 300.0) * (s + 1000.0)),
    "unstable_nmp": 1e5 * (1 - s / 500.0) / ((s - 300.0) * (s + 1000.0)),
}


def _outside(roots, discrete):
    roots = np.atleast_1d(roots)
    return int(np.sum(np.abs(roots) >= 1.0)) if discrete else int(np.sum(roots.real >= 0.0))


def _true_ratio(P_id, P_n):
    """``P_id / P_n`` as transfer-function arithmetic: every root kept, nothing cancelled."""
    return control.ss(control.tf(P_id) / control.tf(P_n))


@pytest.mark.parametrize("kind", list(TABLE3))
@pytest.mark.parametrize("sampled", [False, True], ids=["s", "z"])
def test_unstable_poles_of_the_fictitious_plant_are_those_of_the_true_ratio(kind, sampled):
    P_n = TABLE3[kind]
    P_id = P_n * P_R
    if sampled:
        P_id, P_n = zoh_with_delay(P_id, DT, 0.0), zoh_with_delay(P_n, DT, 0.0)
    f = factor_fictitious_plant(P_id, P_n)
    cls_n, cls_id = classify(P_n), classify(P_id)
    # the true P: unstable poles of P_id (the same roots as P_n's, removed with them) and the
    # outside zeros of P_n (poles of P_n^-1), unless P_id has exactly that zero: never for ZOH
    expected = _outside(cls_n.zeros, sampled)
    if not sampled:
        expected = 0  # P_id = P_n P_r: the outside zero of P_n is a zero of P_id, exactly
    got = _outside(np.linalg.eigvals(np.asarray(f.P.A)), sampled)
    assert got == expected, (kind, sampled, f.cancellations)
    # every cancelled unstable pair is one root to rounding, every stable one within the tolerance
    for c in f.cancellations:
        if c.cancelled and not c.stable:
            assert c.backward_error <= EXACT_CANCEL_RTOL
    # the frequency response is the ratio's
    w = np.geomspace(10.0, 0.9 * np.pi / DT, 200)
    pts = np.exp(1j * w * DT) if sampled else 1j * w
    ratio = np.array([P_id(x) / P_n(x) for x in pts])
    assert_allclose([f.P(x) for x in pts], ratio, rtol=1e-6, atol=0.0)
    assert cls_id is not None


def _nmp_case():
    # the outside zero of P_n,d at z = 1.0191 meets a zero of P_id,d 9e-7 (relative) away
    P_n = 1e5 * (1 - s / 500.0) / (s**2 + 100 * s + 1e5)
    return zoh_with_delay(P_n * P_R, DT, 0.0), zoh_with_delay(P_n, DT, 0.0)


def test_a_close_unstable_pair_is_kept_and_recorded():
    P_id_d, P_n_d = _nmp_case()
    f = factor_fictitious_plant(P_id_d, P_n_d)
    kept = f.kept_unstable
    assert len(kept) == 1
    assert abs(kept[0].pole - 1.0191208) < 1e-6 and kept[0].distance < 1e-5
    assert kept[0].backward_error > 1e3 * EXACT_CANCEL_RTOL
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(f.P.A)))) > 1.019


def test_the_exact_inverse_design_sees_the_true_plant():
    """Allowed, the exact-inverse design keeps the pole at 1.0191: here it is (numerically) not
    stabilizable, and the design says so, where cancelling it certified a Q that leaves it outside."""
    P_id_d, P_n_d = _nmp_case()
    W1 = sp_weight(M_db=0, A_db=-40, wb_hz=100.0, n=2)
    W2 = sp_weight(M_db=-40, A_db=0, wb_hz=5000.0, n=2)
    try:
        qd = design_q(P_id_d, P_n_d, W1, W2, allow_unstable_inverse=True)
    except NotStabilizableError as exc:
        assert "1.01912" in str(exc)
        return
    # a returned Q must stabilize P_id,d / P_n,d with nothing cancelled
    th = theorem1_check(_true_ratio(P_id_d, P_n_d), qd.Q)
    assert th.stable, th.spectral_radius


@pytest.mark.parametrize("sampled", [False, True], ids=["s", "z"])
def test_the_exact_inverse_of_a_non_minimum_phase_model_is_refused(sampled):
    P_n = TABLE3["stable_nmp"]
    P_id = P_n * P_R
    W1 = sp_weight(M_db=0, A_db=-40, wb_hz=100.0, n=2)
    W2 = sp_weight(M_db=-40, A_db=0, wb_hz=5000.0, n=2)
    kw = dict(dt=DT) if sampled else {}
    with pytest.raises(UnstableInverseError, match="inverse_model='allpass'"):
        design_q(P_id, P_n, W1, W2, **kw)
    # the all-pass based inverse is accepted
    qd = design_q(P_id, P_n, W1, W2, inverse_model="allpass", **kw)
    assert qd.theorem1.stable


@pytest.mark.parametrize("gap, refused", [(3.8e-6, True), (5e-5, True), (1e-2, False)])
def test_an_unstable_pole_all_but_cancelled_by_a_zero_is_refused(gap, refused):
    """An unstable pole of P with a zero at a relative ``gap`` is a nearly unobservable unstable
    mode. The discrete property test found one (NMP P_n,d, exact inverse: pole 1.0151185, zero
    3.8e-6 away): the certified Q gave |z| = 0.992 on the design plant and 1.018 on the same ratio
    built otherwise. Such a P is refused; a pair 1 % apart is an ordinary unstable plant."""
    from dostudy.synthesis.fictitious import refuse_fragile_pairs

    p = 1.0151185
    P = control.tf(np.poly([p * (1 + gap), 0.3]), np.poly([p, 0.5, 0.2]), 0.01)
    if refused:
        with pytest.raises(NotStabilizableError, match="inverse_model='allpass'"):
            refuse_fragile_pairs(P)
    else:
        refuse_fragile_pairs(P)  # no error
    # a stable pair that close is an ordinary near-cancellation: never refused
    refuse_fragile_pairs(control.tf(np.poly([0.9 * (1 + gap), 0.3]), np.poly([0.9, 0.5, 0.2]), 0.01))

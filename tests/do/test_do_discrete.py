"""Tests of the all-pass inverse, the compensator and the DO of Table 3 in ``z`` (discrete P_n and Q).

The HDD nominal model behind a ZOH at 26.4 kHz (dt = 37.88 us) with 0, 1/2 and 1 sample of input
delay is the main case: the half-sample delay puts a zero near z = -5.8 (non-minimum phase).
Systems are compared by poles/zeros and by frequency response on the unit circle z = e^{j w dt}.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.do import CompensatorSpec, allpass_inverse, do_controller
from dostudy.errors import (
    IllPosedError,
    ImaginaryAxisError,
    InvalidParameterError,
    TimeBaseError,
    UnitCircleError,
)
from dostudy.lti.freqresp import freqresp
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models import ModelType, classify, hdd_models

DT = 37.88e-6  # [s], 26.4 kHz
NYQ = math.pi / DT  # [rad/s]
W = np.geomspace(1.0, 0.999 * NYQ, 400)  # [rad/s] up to just below Nyquist


def tustin_q(dt: float = DT, f_hz: float = 1000.0, zeta: float = 0.7) -> control.TransferFunction:
    """A stand-in Q in z: a Tustin-discretized second-order low-pass (Q(1) = 1, proper, stable)."""
    wq = 2 * math.pi * f_hz
    return control.sample_system(control.tf([wq * wq], [1.0, 2 * zeta * wq, wq * wq]), dt, "tustin")


def hdd_zoh(fraction: float) -> control.StateSpace:
    return zoh_with_delay(hdd_models().P_n, DT, fraction * DT)


def zr(sys, w=W):
    return freqresp(sys, w)


# ---------------------------------------------------------------- the inverse (eqs. 15-18 in z)


@pytest.mark.parametrize(
    ("fraction", "mtype", "d", "n_us"),
    [
        (0.0, ModelType.MP_STRICTLY_PROPER, 1, 0),
        (0.5, ModelType.NMP_STRICTLY_PROPER, 1, 1),
        (1.0, ModelType.MP_STRICTLY_PROPER, 2, 0),
    ],
)
def test_hdd_zoh_inverse(fraction, mtype, d, n_us):
    P = hdd_zoh(fraction)
    assert classify(P).model_type is mtype
    inv = allpass_inverse(P)
    assert inv.dt == DT and inv.relative_degree == d and inv.n_unstable_zeros == n_us
    assert inv.delay_samples == d  # default: the least delay that makes the inverse causal
    # the all-pass factor B_us/B_bar and the realized z^-d B_us/B_bar: |.| = 1 on the circle, 1 at z = 1
    for ap in (inv.mirror_ratio, inv.allpass):
        assert_allclose(np.abs(zr(ap)), 1.0, rtol=0, atol=1e-12)
        assert_allclose(complex(ap(1.0)), 1.0, rtol=0, atol=1e-12)
    # the inverse is proper (causal) and stable in z, and P_n * inverse = allpass (eq. 17)
    num, den = inv.inverse.num[0][0], inv.inverse.den[0][0]
    assert len(np.trim_zeros(den, "f")) >= len(np.trim_zeros(num, "f"))
    assert np.max(np.abs(inv.inverse.poles())) < 1.0
    # (1e-7: the state-space P_n against the TF inverse near the zero -0.9945, where |P_n| is small)
    assert_allclose(zr(P) * zr(inv.inverse), zr(inv.allpass), rtol=1e-7, atol=0)
    if n_us:
        z_out = classify(P).zeros[np.abs(classify(P).zeros) > 1]
        assert_allclose(z_out.real, -5.796054, rtol=1e-6)
        # the mirrored zero is 1/conj(z): about -0.1725, inside the circle
        assert_allclose(np.roots(inv.B_bar), 1.0 / np.conj(z_out), rtol=1e-12)


def test_continuous_mirror_is_not_allpass_on_the_unit_circle():
    # B_us(-z) (the s-mirror applied to a z-polynomial) keeps the zero -5.8 -> +5.8 outside the circle
    # and its ratio is not all-pass on z = e^{j w dt}: the reciprocal mirror is needed
    inv = allpass_inverse(hdd_zoh(0.5))
    wrong = control.tf(inv.B_us, inv.B_us * np.array([-1.0, 1.0]), DT)
    assert np.max(np.abs(np.abs(zr(wrong)) - 1.0)) > 0.1


def test_delay_samples_below_d_leaves_the_inverse_non_causal():
    inv = allpass_inverse(hdd_zoh(1.0), delay_samples=1)
    num, den = inv.inverse.num[0][0], inv.inverse.den[0][0]
    assert len(den) - len(num) == -1  # improper by d - k = 1: a compensator must make it up
    assert_allclose(zr(hdd_zoh(1.0)) * zr(inv.inverse), zr(inv.allpass), rtol=1e-7, atol=0)


def test_inverse_errors():
    # ZOH of 1/s^2: sampling zero exactly at z = -1 (on the circle)
    with pytest.raises(UnitCircleError, match="unit circle"):
        allpass_inverse(zoh_with_delay(control.tf([1.0], [1.0, 0.0, 0.0]), 0.1))
    with pytest.raises(ImaginaryAxisError):  # UnitCircleError is an ImaginaryAxisError
        allpass_inverse(control.tf([1.0, 1.0], [1.0, 0.5, 0.0], 0.1))
    with pytest.raises(InvalidParameterError, match="continuous"):
        allpass_inverse(hdd_models().P_n, delay_samples=1)
    with pytest.raises(InvalidParameterError, match=">= 0"):
        allpass_inverse(hdd_zoh(0.0), delay_samples=-1)


# ---------------------------------------------------------------- the compensator (eqs. 19-20 in z)


@pytest.mark.parametrize("zeros", ["infinity", "nyquist"])
def test_matched_pole_zero_compensator(zeros):
    spec = CompensatorSpec(real_poles=(2 * math.pi * 3000,), complex_poles=((2 * math.pi * 8000, 0.6),))
    C = spec.discrete_transfer_function(DT, zeros)
    assert C.dt == DT
    assert_allclose(complex(C(1.0)), 1.0, rtol=0, atol=1e-12)  # unit DC gain
    assert_allclose(np.sort_complex(C.poles()), np.sort_complex(np.exp(spec.poles() * DT)), rtol=1e-10)
    rd = len(C.den[0][0]) - len(np.trim_zeros(C.num[0][0], "f"))
    assert rd == (spec.relative_degree if zeros == "infinity" else 0)
    # magnitude close to the continuous compensator well below Nyquist: error O((w dt)^2)
    w = np.geomspace(10.0, 0.2 * NYQ, 200)
    ratio = np.abs(zr(C, w)) / np.abs(spec.frequency_response(w))
    assert np.all(np.abs(ratio - 1.0) <= 0.3 * (w * DT) ** 2)
    with pytest.raises(InvalidParameterError, match="zeros must be one of"):
        spec.discrete_transfer_function(DT, "origin")


# ---------------------------------------------------------------- the DO of Table 3 in z


def four_types():
    """Discrete models of the four Table 3 rows (ZOH of the HDD model and z-domain constructions)."""
    return [
        (ModelType.MP_BIPROPER, control.tf([1.0, -0.5], [1.0, -0.8], DT)),
        (ModelType.MP_STRICTLY_PROPER, hdd_zoh(0.0)),
        (ModelType.MP_STRICTLY_PROPER, hdd_zoh(1.0)),
        (ModelType.NMP_BIPROPER, control.tf(np.poly([1.5, -0.2]), np.poly([0.6, 0.4]), DT)),
        (ModelType.NMP_STRICTLY_PROPER, hdd_zoh(0.5)),
        (ModelType.NMP_STRICTLY_PROPER, control.tf([2.0, -3.0], np.poly([0.9, 0.5, 0.0]), DT)),
    ]


@pytest.mark.parametrize("with_comp", [False, True])
@pytest.mark.parametrize(("mtype", "P"), four_types())
def test_table3_in_z_loop_identities(mtype, P, with_comp):
    Q = tustin_q()
    spec = CompensatorSpec(real_poles=(2 * math.pi * 8000,)) if with_comp else None
    r = do_controller(Q, P, compensator=spec)
    assert r.model_type is mtype
    assert r.C_DO.dt == DT and r.block.dt == DT and r.C_U.dt == DT
    assert np.max(np.abs(np.linalg.eigvals(r.C_DO.A))) < 1.0 + 1e-9  # proper state space, poles in/on
    inv, d = r.inverse, r.inverse.relative_degree
    comp = zr(r.parts.compensator) if with_comp else 1.0
    d_comp = 1 if with_comp else 0
    assert inv.delay_samples == max(0, d - d_comp)
    q = zr(Q)
    ref = q / (1 - q) * zr(inv.inverse) * comp
    scale = np.max(np.abs(ref))
    assert_allclose(zr(r.C_DO), ref, rtol=1e-6, atol=1e-9 * scale)
    # DO loop: C_DO P_n = Q/(1-Q) z^-k C(z) B_us/B_bar
    loop = q / (1 - q) * comp * zr(inv.mirror_ratio) * np.exp(-1j * W * DT * inv.delay_samples)
    assert_allclose(zr(r.open_loop(P)), loop, rtol=1e-6, atol=1e-9 * np.max(np.abs(loop)))
    # Figure-1 wiring: [y, u_C] -> C_DO y - C_U u_C with C_U = Q/(1-Q) F allpass
    y_col = control.ss(r.block.A, r.block.B[:, :1], r.block.C, r.block.D[:, :1], DT)
    assert_allclose(zr(y_col), ref, rtol=1e-6, atol=1e-9 * scale)
    cu = q / (1 - q) * comp * zr(inv.allpass)
    assert_allclose(zr(r.C_U), cu, rtol=1e-6, atol=1e-9 * np.max(np.abs(cu)))
    # a nominal plant gives no estimate: inverse * P_n - allpass = 0 (eq. 17)
    assert_allclose(zr(inv.inverse) * zr(P), zr(inv.allpass), rtol=1e-7, atol=0)


@pytest.mark.parametrize("fraction", [0.0, 0.5, 1.0])
def test_hdd_do_in_z_loop_is_stable(fraction):
    P = hdd_zoh(fraction)
    r = do_controller(tustin_q(), P, compensator=CompensatorSpec(complex_poles=((2 * math.pi * 8000, 0.6),)),
                      compensator_zeros="nyquist")
    assert r.inverse.delay_samples == r.inverse.relative_degree  # bi-proper compensator: delay = d
    cl = control.feedback(r.open_loop(P), 1)
    assert cl.dt == DT
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1.0


def test_discrete_q_from_a_design_and_its_shifted_q():
    class _Design:
        def __init__(self, Q, Q_shifted):
            self.Q, self.Q_shifted, self.gamma = Q, Q_shifted, 2.5

    Q = tustin_q()
    num, den = Q.num[0][0], Q.den[0][0]
    own = control.tf(num, np.polysub(den, num), DT)
    r = do_controller(_Design(Q, own), hdd_zoh(0.0))
    assert "Q/(1-Q) taken from the design (loop-shifted controller)" in r.notes
    assert r.design_value("gamma") == 2.5
    # a state-space Q gives the same DO
    r_ss = do_controller(control.ss(Q), hdd_zoh(0.0))
    assert_allclose(zr(r_ss.C_DO), zr(r.C_DO), rtol=1e-8, atol=0)


def test_time_base_errors():
    P = hdd_zoh(0.5)
    with pytest.raises(TimeBaseError, match=r"Q is discrete-time with dt = 7\.576e-05 s but P_n is discrete"):
        do_controller(tustin_q(2 * DT), P)
    with pytest.raises(TimeBaseError, match=r"Q is continuous-time \(dt = 0\) but P_n is discrete-time"):
        do_controller(control.tf([1.0], [1e-4, 1.0]), P)
    msg = r"Q is discrete-time with dt = 3\.788e-05 s but P_n is continuous"
    with pytest.raises(TimeBaseError, match=msg):
        do_controller(tustin_q(), hdd_models().P_n)
    with pytest.raises(TimeBaseError, match="compensator is continuous-time"):
        do_controller(tustin_q(), P, compensator=control.tf([1.0], [1e-4, 1.0]))
    with pytest.raises(IllPosedError, match="1 - Q"):
        do_controller(control.ss([[0.5]], [[1.0]], [[1.0]], [[1.0]], DT), P)
    with pytest.raises(InvalidParameterError, match="exceeds the relative degree"):
        do_controller(tustin_q(), P, compensator=CompensatorSpec(complex_poles=((1e5, 0.6),)))
    with pytest.raises(UnitCircleError):
        do_controller(tustin_q(0.1), zoh_with_delay(control.tf([1.0], [1.0, 0.0, 0.0]), 0.1))

"""Tests of dostudy.models.classify in discrete time: unit circle, eqs. (15)-(16) in z, sampling zeros.

References: the closed-form ZOH model of the double integrator (zero at exactly -1), the
limiting sampling zeros of Astrom, Hagander & Sternby (1984) for relative degree 3
(``-2 -+ sqrt(3)``), the identity ``z^-n G(z)`` of whole-sample delays, and the all-pass
property ``|B_us(e^{jw}) / B_bar(e^{jw})| = 1`` evaluated on the unit circle.
"""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import ImaginaryAxisError, ModelError, UnitCircleError
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models import (
    ModelType,
    Properness,
    classify,
    factorize,
    hdd_models,
    mirror_polynomial,
    mirrored_model,
    sampling_zeros,
)

DT_HDD = 37.88e-6  # [s], 26.4 kHz
THETA = np.linspace(0.0, math.pi, 301)  # [rad/sample]


def dfr(sys, theta=THETA):
    """Frequency response of a discrete SISO model on the unit circle ``z = e^{j theta}``."""
    num, den = control.tfdata(control.tf(sys))
    z = np.exp(1j * theta)
    return np.polyval(num[0][0], z) / np.polyval(den[0][0], z)


def sorted_roots(p):
    return np.sort_complex(np.roots(p))


def test_double_integrator_sampling_zero_is_exactly_minus_one():
    P = control.tf([1.0], [1.0, 0.0, 0.0])
    G = zoh_with_delay(P, 0.1)
    c = classify(G)
    assert c.dt == 0.1 and c.relative_degree == 1 and c.properness is Properness.STRICTLY_PROPER
    assert_allclose(c.zeros, [-1.0], rtol=0, atol=1e-12)
    assert c.marginal_zeros and not c.minimum_phase  # on the circle: neither inside nor outside
    # the double pole at z = 1: a repeated root is computed only to sqrt(eps) ~ 1e-8
    assert not c.stable and classify(G, tol=1e-7).marginal_poles
    with pytest.raises(UnitCircleError, match="unit circle"):
        factorize(G)
    with pytest.raises(ImaginaryAxisError):  # the z analogue is caught as the s one
        mirrored_model(G)
    assert_allclose(sampling_zeros(P, G).sampling, [-1.0], rtol=0, atol=1e-12)


def test_relative_degree_two_has_a_sampling_zero_near_minus_one():
    P = hdd_models().P_n
    G = zoh_with_delay(P, DT_HDD)
    c = classify(G)
    assert c.stable and c.minimum_phase and c.model_type is ModelType.MP_STRICTLY_PROPER
    assert c.relative_degree == 1 and c.order == 2
    (z0,) = sampling_zeros(P, G).sampling
    assert abs(z0.imag) < 1e-12 and -1.0 < z0.real < -0.99  # inside, within 1 % of -1
    assert_allclose(np.sort_complex(c.poles), np.sort_complex(np.exp(classify(P).poles * DT_HDD)),
                    rtol=1e-12, atol=0)


def test_relative_degree_three_gives_the_limiting_zeros_and_a_non_minimum_phase_model():
    # ZOH of 1/(s + 1)^3 at dt -> 0: sampling zeros -> -2 -+ sqrt(3), one outside the circle
    P = control.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    G = zoh_with_delay(P, 1e-3)
    sz = sampling_zeros(P, G)
    assert_allclose(np.sort(sz.sampling.real), [-2 - math.sqrt(3), -2 + math.sqrt(3)], rtol=2e-3, atol=0)
    assert_allclose(sz.outside.real, [-2 - math.sqrt(3)], rtol=2e-3, atol=0)
    c = classify(G)
    assert c.stable and not c.minimum_phase and c.model_type is ModelType.NMP_STRICTLY_PROPER


def test_half_sample_delay_moves_a_zero_out_of_the_unit_circle():
    P = hdd_models().P_n
    G = zoh_with_delay(P, DT_HDD, 0.5 * DT_HDD)
    c = classify(G)
    assert c.stable and not c.minimum_phase and not c.marginal_zeros
    assert c.model_type is ModelType.NMP_STRICTLY_PROPER and c.relative_degree == 1 and c.order == 3
    sz = sampling_zeros(P, G)
    assert sz.sampling.size == 2 and sz.outside.size == 1 and sz.intrinsic.size == 0
    f = factorize(G)
    assert f.dt == DT_HDD
    assert_allclose(np.roots(f.B_us), sz.outside, rtol=1e-12, atol=0)
    assert np.all(np.abs(np.roots(f.B_s)) < 1.0) and f.B_s.size == 2
    rebuilt = f.gain * np.polyval(f.B_s, np.exp(1j * THETA)) * np.polyval(f.B_us, np.exp(1j * THETA))
    rebuilt = rebuilt / np.polyval(f.A, np.exp(1j * THETA))
    assert_allclose(rebuilt, dfr(G), rtol=1e-9, atol=0)


@pytest.mark.parametrize(
    "P, d0",
    [
        (hdd_models().P_n, 1),
        (control.tf([2.0, 1.0], [1.0, 5.0]), 0),
        (control.tf([1.0, 4.0], [1.0, 3.0, 2.0]), 1),
    ],
)
def test_relative_degree_in_z_is_the_delay_in_samples(P, d0):
    dt = DT_HDD if P.den[0][0][-1] > 1e3 else 0.05
    assert classify(zoh_with_delay(P, dt)).relative_degree == d0
    for n in (1, 2, 3):
        cn = classify(zoh_with_delay(P, dt, n * dt))
        assert cn.relative_degree == d0 + n
        assert_allclose(np.sort_complex(cn.zeros), np.sort_complex(classify(zoh_with_delay(P, dt)).zeros),
                        rtol=1e-8, atol=1e-12)
    # a fraction of a sample: no feed-through left, one sample of relative degree, one more zero
    cf = classify(zoh_with_delay(P, dt, 0.3 * dt))
    assert cf.relative_degree == 1 and cf.zeros.size == cf.order - 1
    assert classify(zoh_with_delay(P, dt, 2.3 * dt)).relative_degree == 3


@pytest.mark.parametrize("rho", [0.0014, 0.264, 0.9, 0.99, 0.999, 2.3, 2.99])
def test_fractional_delay_zeros_are_all_found(rho):
    # the zero outside the circle runs from -1 (rho -> 0+) to -infinity (rho -> 1-); the
    # numerator must keep it (no round-off trimming) and no spurious zero may appear
    P = hdd_models().P_n
    c = classify(zoh_with_delay(P, DT_HDD, rho * DT_HDD))
    assert c.relative_degree == 1 + math.floor(rho) and c.zeros.size == 2
    assert c.model_type is ModelType.NMP_STRICTLY_PROPER
    (outer,) = c.zeros[np.abs(c.zeros) > 1]
    assert outer.real < -1.0 and abs(outer.imag) == 0.0
    ref = classify(zoh_with_delay(P, DT_HDD, (rho % 1.0) * DT_HDD)).zeros
    assert_allclose(np.sort(c.zeros.real), np.sort(ref.real), rtol=1e-8, atol=0)


def test_stability_in_z():
    c = classify(control.tf([1.0], [1.0, -1.2], 0.1))
    assert not c.stable and not c.marginal_poles and c.minimum_phase
    c = classify(control.tf([1.0, 0.5], [1.0, -1.0], 0.1))  # summator: a pole at z = 1
    assert c.marginal_poles and not c.stable and c.properness is Properness.BIPROPER
    c = classify(control.tf([1.0, 0.5, 0.0], [1.0, 0.0, 0.25], True))  # dt unspecified: 1
    assert c.stable and c.minimum_phase and c.dt == 1.0 and c.model_type is ModelType.MP_BIPROPER
    # just outside the tolerance the root is off the circle; inside it, on
    assert not classify(control.tf([1.0, -(1 + 1e-6)], [1.0, 0.0], 0.1)).marginal_zeros
    assert classify(control.tf([1.0, -(1 + 1e-12)], [1.0, 0.0], 0.1)).marginal_zeros
    assert classify(control.tf([1.0, -(1 + 1e-6)], [1.0, 0.0], 0.1), tol=1e-5).marginal_zeros


def random_discrete_nmp(rng):
    """A stable discrete model with zeros inside and outside the circle (one complex pair outside)."""
    r_out = rng.uniform(1.2, 4.0)
    phi = rng.uniform(0.2, 2.8)
    pair = [r_out * np.exp(1j * phi), r_out * np.exp(-1j * phi)]
    zeros = pair + [rng.uniform(-3.0, -1.1), rng.uniform(-0.9, 0.9)]
    poles = rng.uniform(0.1, 0.95, 6) * np.exp(1j * rng.uniform(0, math.pi, 6))
    den = np.real(np.poly(np.concatenate([poles[:3], np.conj(poles[:3])])))
    return control.tf(rng.uniform(0.5, 2.0) * np.real(np.poly(zeros)), den, 0.01), np.array(zeros)


@pytest.mark.parametrize("seed", range(8))
def test_mirror_in_z_is_an_all_pass_of_unit_modulus(seed):
    P, zeros = random_discrete_nmp(np.random.default_rng(seed))
    f = factorize(P)
    assert_allclose(sorted_roots(f.B_us), np.sort_complex(zeros[np.abs(zeros) > 1]), rtol=1e-9, atol=0)
    B_bar = mirror_polynomial(f.B_us, discrete=True)
    assert_allclose(sorted_roots(B_bar), np.sort_complex(1.0 / np.conj(zeros[np.abs(zeros) > 1])),
                    rtol=1e-9, atol=1e-12)
    z = np.exp(1j * THETA)
    allpass = np.polyval(f.B_us, z) / np.polyval(B_bar, z)
    assert_allclose(np.abs(allpass), 1.0, rtol=1e-12, atol=0)  # constant modulus on the circle
    assert_allclose(np.polyval(f.B_us, 1.0) / np.polyval(B_bar, 1.0), 1.0, rtol=1e-13, atol=0)  # unit DC gain
    M = mirrored_model(P)
    cm, cp = classify(M), classify(P)
    assert M.dt == P.dt and cm.minimum_phase and cm.stable
    assert cm.relative_degree == cp.relative_degree and not cp.minimum_phase
    assert_allclose(dfr(P) / dfr(M), allpass, rtol=1e-9, atol=0)  # P = M * B_us/B_bar (eq. 17 in z)
    assert_allclose(np.sort_complex(cm.poles), np.sort_complex(cp.poles), rtol=1e-9, atol=1e-12)


def test_mirror_of_a_minimum_phase_discrete_model_is_itself():
    P = zoh_with_delay(hdd_models().P_n, DT_HDD)
    assert_allclose(dfr(mirrored_model(P)), dfr(P), rtol=1e-10, atol=0)


def test_sampling_zeros_keep_the_images_of_continuous_zeros():
    P = control.tf([1.0, 3.0], [1.0, 8.0, 17.0, 10.0])  # (s + 3) / ((s + 1)(s + 2)(s + 5)), d = 2
    dt = 1e-3
    sz = sampling_zeros(P, zoh_with_delay(P, dt))
    assert_allclose(sz.mapped, [math.exp(-3.0 * dt)], rtol=1e-14, atol=0)
    assert_allclose(sz.intrinsic, sz.mapped, rtol=1e-5, atol=0)  # only approximately (ZOH)
    assert sz.sampling.size == 1 and abs(sz.sampling[0] + 1.0) < 1e-2
    sz = sampling_zeros(P, zoh_with_delay(P, dt, 0.5 * dt))  # the delay adds one sampling zero
    assert sz.intrinsic.size == 1 and sz.sampling.size == 2 and sz.outside.size == 1


def test_sampling_zeros_refuses_models_that_do_not_belong_together():
    P = control.tf([1.0], [1.0, 3.0, 2.0])
    G = zoh_with_delay(P, 0.01)
    with pytest.raises(ModelError, match="not a sample"):
        sampling_zeros(P, control.ss(G.A, G.B, G.C, G.D, 0.02))  # sampled at 0.01, labelled 0.02
    with pytest.raises(ModelError, match="not a sample"):
        sampling_zeros(control.tf([1.0], [1.0, 4.0, 2.0]), G)
    with pytest.raises(ModelError, match="discrete-time"):
        sampling_zeros(P, P)
    with pytest.raises(ModelError, match="continuous-time"):
        sampling_zeros(G, G)


@pytest.mark.parametrize(
    "rho, model_type, rel_deg, zeros",
    [
        (0.0, ModelType.MP_STRICTLY_PROPER, 1, [-0.99446195]),
        (0.5, ModelType.NMP_STRICTLY_PROPER, 1, [-5.79605441, -0.17062549]),
        (1.0, ModelType.MP_STRICTLY_PROPER, 2, [-0.99446195]),
    ],
)
def test_hdd_nominal_model_at_26_4_khz(rho, model_type, rel_deg, zeros):
    """The numbers of the report (P_n of Table 1 at dt = 37.88 us with 0, 1/2, 1 sample of delay)."""
    P = hdd_models().P_n
    G = zoh_with_delay(P, DT_HDD, rho * DT_HDD)
    c = classify(G)
    assert c.model_type is model_type and c.relative_degree == rel_deg and c.stable
    sz = sampling_zeros(P, G)  # P_n has no finite zeros: every discrete zero is a sampling zero
    assert_allclose(np.sort(sz.sampling.real), zeros, rtol=1e-7, atol=0)
    assert_allclose(sz.sampling.imag, 0.0, rtol=0, atol=1e-12)

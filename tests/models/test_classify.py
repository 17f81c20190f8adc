"""Tests of dostudy.models.classify: Definition 1, Table 3, eq. (15) and the mirror of eq. (16)."""

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import ImaginaryAxisError
from dostudy.models import (
    ModelType,
    Properness,
    classify,
    factorize,
    mirror_polynomial,
    mirrored_model,
    random_plant,
)


def freqresp(sys, w):
    return np.array([complex(sys(1j * wi)) for wi in w])


def test_classification_cases():
    s = control.tf("s")
    c = classify((s - 1) / ((s + 2) * (s - 3)))
    assert (c.stable, c.minimum_phase, c.properness, c.relative_degree) == (
        False, False, Properness.STRICTLY_PROPER, 1)
    c = classify((s + 1) / (s + 2))
    assert c.properness is Properness.BIPROPER and c.model_type is ModelType.MP_BIPROPER
    c = classify((s**2 + 1) / (s + 2))
    assert c.properness is Properness.IMPROPER and c.relative_degree == -1 and c.marginal_zeros
    assert not c.minimum_phase
    c = classify(1 / (s * (s + 1)))
    assert c.marginal_poles and not c.stable


def test_factorization_eq_15():
    s = control.tf("s")
    P = 3 * (s - 2) * (s + 5) * (s**2 - 2 * s + 10) / ((s + 1) * (s + 3) ** 4)
    f = factorize(P)
    assert_allclose(np.sort(np.roots(f.B_us).real), [1.0, 1.0, 2.0], rtol=1e-9, atol=1e-9)
    assert_allclose(np.roots(f.B_s), [-5.0], rtol=1e-9, atol=1e-12)
    w = np.logspace(-2, 2, 30)
    rebuilt = f.gain * np.polyval(f.B_s, 1j * w) * np.polyval(f.B_us, 1j * w) / np.polyval(f.A, 1j * w)
    assert_allclose(rebuilt, freqresp(P, w), rtol=1e-9, atol=1e-12)
    with pytest.raises(ImaginaryAxisError, match="imaginary axis"):
        factorize((s**2 + 4) / (s + 1) ** 3)


def test_mirror_polynomial_is_p_of_minus_s():
    # B_bar(s) = B_us(-s) (eq. 16): s - 2 -> -s - 2; (s - 1)(s^2 - 2 s + 10) -> roots mirrored
    assert_allclose(mirror_polynomial([1.0, -2.0]), [-1.0, -2.0], rtol=0, atol=0)
    p = np.polymul([1.0, -1.0], [1.0, -2.0, 10.0])
    s = np.array([0.3j, 1.0 + 2.0j, -4.0])
    assert_allclose(np.polyval(mirror_polynomial(p), s), np.polyval(p, -s), rtol=1e-12, atol=0)
    mirrored = np.sort_complex(np.roots(mirror_polynomial(p)))
    assert_allclose(mirrored, np.sort_complex(-np.conj(np.roots(p))), rtol=1e-9, atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), stable=st.booleans(),
       kind=st.sampled_from([ModelType.NMP_BIPROPER, ModelType.NMP_STRICTLY_PROPER]))
def test_mirrored_model_is_the_minimum_phase_counterpart(seed, stable, kind):
    P = random_plant(np.random.default_rng(seed), kind, stable=stable)
    M = mirrored_model(P)
    c = classify(M)
    assert c.minimum_phase and c.relative_degree == classify(P).relative_degree
    w = np.logspace(-2, 3, 40)
    ratio = freqresp(P, w) / freqresp(M, w)
    # P = M * B_us/B_bar: an all-pass of unit gain with unit DC value (eq. 17)
    assert_allclose(np.abs(ratio), 1.0, rtol=1e-8, atol=0)
    assert_allclose(complex(P(0)) / complex(M(0)), 1.0, rtol=1e-8, atol=1e-12)
    assert_allclose(np.sort_complex(np.roots(M.den[0][0])), np.sort_complex(np.roots(P.den[0][0])),
                    rtol=1e-8, atol=1e-10)

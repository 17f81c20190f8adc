"""Tests of dostudy.do.inverse: the all-pass based inverse of eqs. (15)-(18)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.do import allpass_inverse, inverse_row_polynomials
from dostudy.errors import ImaginaryAxisError, ImproperModelError, InvalidParameterError
from dostudy.models import hdd_models


def fr(sys, w):
    """Frequency response of a SISO system at w [rad/s]."""
    return np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel()


W = np.logspace(-2, 3, 301)


root_mag = st.floats(0.1, 30.0)
damping = st.floats(0.05, 0.95)


@st.composite
def nmp_models(draw):
    """Random P_n with real and complex unstable zeros, stable zeros and stable poles."""
    zeros: list[complex] = []
    for _ in range(draw(st.integers(0, 2))):  # real unstable zeros
        zeros.append(complex(draw(root_mag), 0.0))
    for _ in range(draw(st.integers(0, 1))):  # complex unstable pair
        m, z = draw(root_mag), draw(damping)
        zeros += [complex(z * m, m * math.sqrt(1 - z * z)), complex(z * m, -m * math.sqrt(1 - z * z))]
    if not zeros:
        zeros.append(complex(draw(root_mag), 0.0))
    for _ in range(draw(st.integers(0, 1))):  # stable zero
        zeros.append(complex(-draw(root_mag), 0.0))
    n_poles = len(zeros) + draw(st.integers(0, 2))
    poles = [complex(-draw(root_mag), 0.0) for _ in range(n_poles)]
    gain = draw(st.floats(0.2, 5.0)) * draw(st.sampled_from([-1.0, 1.0]))
    return control.tf(gain * np.real(np.poly(zeros)), np.real(np.poly(poles))), zeros


@given(nmp_models())
def test_allpass_unit_gain_hurwitz_and_dc_sign(model):
    P_n, zeros = model
    inv = allpass_inverse(P_n)
    n_us = sum(1 for z in zeros if z.real > 0)
    assert inv.n_unstable_zeros == n_us
    # |B_us/B_bar (j w)| = 1 on the j-omega axis (eq. 17)
    assert_allclose(np.abs(fr(inv.allpass, W)), 1.0, rtol=1e-9, atol=1e-12)
    # B_bar is Hurwitz and its roots mirror the unstable zeros
    r_bar = np.roots(inv.B_bar)
    assert np.all(r_bar.real < 0)
    unstable = np.array(sorted((z for z in zeros if z.real > 0), key=lambda z: (z.real, z.imag)))
    mirrored = np.array(sorted((-np.conj(r) for r in r_bar), key=lambda z: (z.real, z.imag)))
    assert_allclose(mirrored, unstable, rtol=1e-6, atol=1e-8)
    # +1 DC convention and (-1)^n_us at infinity
    assert_allclose(fr(inv.allpass, [0.0]), [1.0], rtol=1e-9, atol=1e-12)
    assert_allclose(fr(inv.allpass, [1e9]), [(-1.0) ** n_us], rtol=1e-6, atol=1e-6)
    # P_n * inverse = all-pass (eqs. 16-17), and the inverse is stable
    assert_allclose(fr(P_n, W) * fr(inv.inverse, W), fr(inv.allpass, W), rtol=1e-8, atol=1e-10)
    assert (
        np.all(np.roots(np.polymul(inv.B_s, inv.B_bar)).real < 0)
        if len(inv.B_s) + len(inv.B_bar) > 2
        else True
    )


def test_minimum_phase_inverse_is_exact_hdd():
    P_n = hdd_models().P_n
    inv = allpass_inverse(P_n)
    assert inv.minimum_phase and inv.relative_degree == 2
    assert_allclose(fr(inv.allpass, W), 1.0, rtol=1e-12, atol=1e-12)
    w = np.logspace(1, 6, 50)
    assert_allclose(fr(inv.inverse, w) * fr(P_n, w), 1.0, rtol=1e-10, atol=1e-12)
    # A/(gain) with gain = K_t/J_m (eq. 25)
    p = hdd_models().params
    assert_allclose(inv.gain, p.torque_constant / p.inertia, rtol=1e-12, atol=0)


def test_allpass_inverse_bad_input():
    with pytest.raises(ImaginaryAxisError):
        allpass_inverse(control.tf([1, 0, 4], [1, 3, 3, 1]))  # zeros at +-2j
    with pytest.raises(ImaginaryAxisError):
        allpass_inverse(control.tf([1, 0], [1, 1]))  # zero at the origin
    with pytest.raises(ImproperModelError):
        allpass_inverse(control.tf([1, 1, 1], [1, 1]))
    with pytest.raises(InvalidParameterError):
        allpass_inverse(control.tf([0.0], [1, 1]))


@given(nmp_models())
def test_inverse_row_estimates_allpass_times_d(model):
    # Figure 1: [inverse, allpass] = [n_y, n_u] / den, so inverse * P_n - allpass = 0 (eq. 17)
    P_n, _ = model
    inv = allpass_inverse(P_n)
    n_y, n_u, den = inverse_row_polynomials(P_n)
    s = 1j * W
    assert_allclose(np.polyval(n_y, s) / np.polyval(den, s), fr(inv.inverse, W), rtol=1e-9, atol=1e-12)
    assert_allclose(np.polyval(n_u, s) / np.polyval(den, s), fr(inv.allpass, W), rtol=1e-9, atol=1e-12)
    # the shared denominator gain B_s B_bar is Hurwitz: the row is a stable filter
    assert np.all(np.roots(den).real < 0) if len(den) > 1 else True

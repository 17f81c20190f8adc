"""Margins of discrete loops: the exact bilinear map to the imaginary axis (``dostudy.lti.margins``).

Every reading is checked against an independent one made directly on the unit circle
``z = e^{j w dt}``: :func:`control.stability_margins` (which works on the discrete loop itself),
a dense grid of ``|1 + L|`` and the eigenvalues of the discrete closed loop.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.do.metric import nyquist_metrics
from dostudy.errors import InvalidParameterError
from dostudy.lti.margins import bilinear_equivalent, loop_margins, physical_frequency

DT = 1.0 / 26400.0  # [s]


def _servo_like_loop(gain: float = 1.0, delay_samples: int = 1) -> control.TransferFunction:
    """A double integrator behind a ZOH with a lead controller and a computation delay, at 26.4 kHz."""
    wc = 2 * math.pi * 900.0
    P = control.sample_system(control.tf([1.0], [1.0, 0.0, 0.0]), DT, "zoh")
    lead = control.tf([1.0, wc / 3.0], [1.0, 3.0 * wc])
    C = control.sample_system(lead, DT, "tustin", prewarp_frequency=wc)
    L = C * P * control.tf([1.0], [1.0] + [0.0] * delay_samples, DT)
    k = 1.0 / abs(complex(control.evalfr(L, np.exp(1j * wc * DT))))
    return gain * k * L


def _unit_circle(L, n: int = 200_000) -> tuple[np.ndarray, np.ndarray]:
    w = np.linspace(1e-3, math.pi / DT * (1 - 1e-9), n)
    return w, np.asarray(L(np.exp(1j * w * DT)), dtype=complex).ravel()


@pytest.mark.parametrize("delay_samples", [0, 1, 2])
def test_margins_equal_control_stability_margins_on_the_circle(delay_samples):
    L = _servo_like_loop(delay_samples=delay_samples)
    m = loop_margins(L)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L, method="frd")
    assert_allclose(m.gm, gm, rtol=1e-4)
    assert_allclose(m.w_gm, wpc, rtol=1e-4)
    assert_allclose(m.pm_deg, pm, rtol=1e-4)
    assert_allclose(m.crossover_w, wgc, rtol=1e-4)
    assert_allclose(m.crossover_w, 2 * math.pi * 900.0, rtol=1e-9)  # the loop was scaled there
    # the refined modulus margin is below every grid value and attained on the circle
    w, h = _unit_circle(L)
    r1_grid = float(np.min(np.abs(1.0 + h)))
    assert m.modulus_margin <= r1_grid + 1e-12
    assert_allclose(m.modulus_margin, r1_grid, rtol=1e-6)
    assert 0.0 < m.w_modulus < math.pi / DT


def test_stability_is_the_unit_circle_and_poles_are_in_z():
    for gain, expected in ((1.0, True), (30.0, False)):
        L = _servo_like_loop(gain=gain)
        m = loop_margins(L)
        cl = control.ss(control.feedback(L, 1))
        eig = np.linalg.eigvals(cl.A)
        assert m.closed_loop_stable is expected
        assert bool(np.all(np.abs(eig) < 1.0)) is expected
        assert_allclose(np.sort_complex(m.closed_loop_poles), np.sort_complex(eig), rtol=1e-7, atol=1e-9)


def test_nyquist_metrics_of_a_discrete_loop_read_the_circle():
    L = _servo_like_loop()
    nm = nyquist_metrics(L)
    w, h = _unit_circle(L)
    assert_allclose(nm.r1, np.min(np.abs(1.0 + h)), rtol=1e-6)
    # r2: sup |L| beyond the phase crossover, read directly on the circle
    tail = w >= nm.w_180_r2
    at_start = abs(complex(L(np.exp(1j * nm.w_180_r2 * DT))))
    assert nm.r2 >= np.max(np.abs(h[tail])) - 1e-12
    assert_allclose(nm.r2, max(at_start, np.max(np.abs(h[tail]))), rtol=1e-6)
    assert nm.w_180_r2 < math.pi / DT and "discrete loop" in nm.r2_basis
    assert nm.margins.closed_loop_stable


def test_bilinear_map_and_frequency_are_exact():
    L = _servo_like_loop()
    Lc, dt = bilinear_equivalent(L)
    assert dt == DT
    w = np.array([10.0, 2 * math.pi * 900.0, 2 * math.pi * 12e3])
    nu = np.tan(w * DT / 2)
    hc = np.array([complex(control.evalfr(Lc, 1j * x)) for x in nu])
    hz = np.asarray(L(np.exp(1j * w * DT)), dtype=complex).ravel()
    assert_allclose(hc, hz, rtol=1e-7)  # a double integrator near z = 1: both evaluations lose ~1e-8
    assert_allclose(physical_frequency(nu, DT), w, rtol=1e-12)
    assert physical_frequency(math.inf, DT) == pytest.approx(math.pi / DT)
    # a continuous loop passes unchanged
    S, dt0 = bilinear_equivalent(control.tf([1.0], [1.0, 1.0]))
    assert dt0 == 0.0 and S.nstates == 1


def test_bad_discrete_loops_are_typed_errors():
    with pytest.raises(InvalidParameterError, match="pole at z = -1"):
        loop_margins(control.tf([1.0], [1.0, 1.0], DT))
    with pytest.raises(InvalidParameterError, match="unspecified sample time"):
        loop_margins(control.tf([1.0], [1.0, -0.5], True))
    with pytest.raises(InvalidParameterError, match="Nyquist frequency"):
        loop_margins(_servo_like_loop(), w_max=2 * math.pi * 20e3)

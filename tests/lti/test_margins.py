"""Tests of dostudy.lti.margins: the one margin engine (crossings, gain/phase and modulus margins).

Oracles: closed forms, and python-control's :func:`control.stability_margins` (a polynomial
method independent of the Nyquist-curve search; it replaced ``loops.stability_margins``).
"""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import IllPosedError, ImaginaryAxisError, ImproperModelError, InvalidParameterError
from dostudy.lti.margins import _sign_change_roots, closed_loop_poles, loop_margins


# ---------------------------------------------------------------- closed forms
def test_margins_analytic_integrator():
    # L = k/s: crossover at k rad/s, PM = 90 deg, no phase crossover
    k = 2 * math.pi * 100.0
    m = loop_margins(control.tf([k], [1, 0]))
    assert_allclose(m.crossover_w, k, rtol=1e-9, atol=0)
    assert_allclose(m.pm_deg, 90.0, rtol=1e-9, atol=1e-9)
    assert m.gm_db == math.inf and m.gm == math.inf and math.isnan(m.w_gm)
    assert m.w_phase_crossings.size == 0


def test_margins_analytic_triple_pole():
    # L = k/(s+1)^3: phase -180 at w = sqrt(3), |L| = k/8 there -> GM = 8/k
    k = 4.0
    m = loop_margins(control.tf([k], [1, 3, 3, 1]), w_min=2 * math.pi * 1e-3, w_max=2 * math.pi * 10)
    assert_allclose(m.w_gm, math.sqrt(3), rtol=1e-8, atol=0)
    assert_allclose(m.gm_db, 20 * math.log10(8 / k), rtol=1e-8, atol=1e-9)
    # |L| = 1 at w = sqrt(k^(2/3) - 1); the closed loop s^3 + 3 s^2 + 3 s + 1 + k is stable (k < 8)
    assert_allclose(m.crossover_w, math.sqrt(k ** (2 / 3) - 1), rtol=1e-9, atol=0)
    assert m.closed_loop_stable
    assert_allclose(np.sort_complex(m.closed_loop_poles), np.sort_complex(np.roots([1, 3, 3, 1 + k])),
                    rtol=1e-9, atol=0)


def test_modulus_margin_includes_the_limits():
    # L = 4/(s + 1): |1 + L|^2 = (25 + w^2)/(1 + w^2) > 1, approached as w -> inf
    m = loop_margins(control.tf([4.0], [1.0, 1.0]))
    assert_allclose(m.modulus_margin, 1.0, rtol=1e-12, atol=1e-12)
    assert m.w_modulus == math.inf
    # L = -1.5/(s + 2): 1 + L = (s + 0.5)/(s + 2), smallest at DC (1/4)
    m = loop_margins(control.tf([-1.5], [1.0, 2.0]))
    assert_allclose(m.modulus_margin, 0.25, rtol=1e-12, atol=0)
    assert m.w_modulus == 0.0 and m.closed_loop_stable
    # L = -0.5 (s + 2)/(s + 4): 1 + L = (0.5 s + 3)/(s + 4), smallest at infinity (1/2, from D)
    m = loop_margins(control.tf([-0.5, -1.0], [1.0, 4.0]))
    assert_allclose(m.modulus_margin, 0.5, rtol=1e-12, atol=0)
    assert m.w_modulus == math.inf


def test_closed_loop_poles():
    assert_allclose(closed_loop_poles(control.tf([2.0], [1.0, 1.0])), [-3.0], rtol=1e-12, atol=0)
    # the state-space form keeps modes hidden in a non-minimal realization
    L = control.ss([[-1.0, 0.0], [0.0, 5.0]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]])
    assert_allclose(np.sort(closed_loop_poles(L).real), [-2.0, 5.0], rtol=1e-12, atol=0)
    assert not loop_margins(L).closed_loop_stable


def test_margins_bad_input():
    with pytest.raises(ImproperModelError):
        loop_margins(control.tf([1.0, 1.0, 1.0], [1.0, 1.0]))
    with pytest.raises(ImaginaryAxisError):
        loop_margins(control.tf([1.0], [1.0, 0.0, 4.0]))
    with pytest.raises(IllPosedError):
        loop_margins(control.tf([-1.0, 0.0], [1.0, 1.0]))  # 1 + L(inf) = 0
    with pytest.raises(InvalidParameterError):
        loop_margins(control.tf([0.0], [1.0, 1.0]))
    with pytest.raises(InvalidParameterError):
        loop_margins(control.tf([1.0], [1.0, 1.0]), w_min=10.0, w_max=1.0)
    with pytest.raises(InvalidParameterError, match="points_per_decade"):
        loop_margins(control.tf([1.0], [1.0, 1.0]), points_per_decade=2)


# ---------------------------------------------------------------- against python-control
def _resonant(zeta: float) -> control.TransferFunction:
    wn = 1000.0
    return control.tf([10.0], [1 / 20, 1.0, 0.0]) * control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])


def _notch() -> control.TransferFunction:
    """Three phase crossovers: 10/(s (s/20+1)(s/50+1)) with an anti-resonance and a resonance."""
    wz, wp = 1000.0, 1500.0
    base = control.tf([10.0], np.polymul([1 / 20, 1.0, 0.0], [1 / 50, 1.0]))
    return base * control.tf([1 / wz**2, 2 * 0.01 / wz, 1.0], [1 / wp**2, 2 * 0.001 / wp, 1.0])


LOOPS = {
    "third_order": control.tf([1.5], [1.0, 3.0, 2.0, 0.0]),
    "third_order_unstable": control.tf([7.0], [1.0, 3.0, 2.0, 0.0]),
    "triple_pole": control.tf([4.0], [1.0, 3.0, 3.0, 1.0]),
    "lead_lag": control.tf([500.0, 1000.0], np.polymul([1.0, 0.5], np.polymul([1.0, 10.0], [1.0, 20.0]))),
    "resonant_0.01": _resonant(0.01),
    "resonant_0.1": _resonant(0.1),
    "notch": _notch(),
    "hdd_like": control.tf([5e8], [1.0, 40.0, 0.0]) * control.tf([1.4e9], [1.0, 3e3, 1.4e9])
    * control.tf([1.0, 3e3], [1.0, 3e4]),
}


@pytest.mark.parametrize("name", list(LOOPS))
def test_margin_engine_agrees_with_control_stability_margins(name):
    L = LOOPS[name]
    m = loop_margins(L)
    m_ss = loop_margins(control.ss(L))
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    gms, pms, sms, w180s, wcs, _ = control.stability_margins(L, returnall=True)
    # every crossing, in order
    assert_allclose(m.w_gain_crossings, np.sort(wcs), rtol=1e-8, atol=0)
    assert_allclose(m.w_phase_crossings, np.sort(w180s), rtol=1e-8, atol=0)
    assert_allclose(m.gain_margins, np.asarray(gms)[np.argsort(w180s)], rtol=1e-7, atol=0)
    # phase margins are the angular distance of each crossing from -1, in [0, 180]:
    # python-control's PM up to its sign (negative when a phase lead would reach -1)
    assert_allclose(m.phase_margins_deg, np.abs(np.asarray(pms)[np.argsort(wcs)]), rtol=1e-7, atol=1e-7)
    # the headline numbers: gm closest to 0 dB, pm of smallest magnitude, their frequencies
    if math.isinf(gm):
        assert math.isinf(m.gm) and math.isnan(m.w_gm)
    else:
        assert_allclose(m.gm, gm, rtol=1e-7, atol=0)
        assert_allclose(m.gm_db, 20 * math.log10(gm), rtol=1e-7, atol=1e-9)
        assert_allclose(m.w_gm, wpc, rtol=1e-8, atol=0)
    assert_allclose(m.pm_deg, abs(pm), rtol=1e-7, atol=1e-7)
    assert_allclose(m.w_pm, wgc, rtol=1e-8, atol=0)
    # the crossover: the lowest frequency where |L| falls through 1
    down = [w for w in np.sort(wcs) if abs(complex(L(1j * w * (1 + 1e-6)))) < 1.0]
    assert_allclose(m.crossover_w, min(down), rtol=1e-8, atol=0)
    # the modulus margin is at most python-control's least stationary |1 + L| (r1 also
    # includes the limits w = 0 and w = inf)
    assert m.modulus_margin <= float(np.min(sms)) * (1 + 1e-7) if np.size(sms) else True
    if np.size(sms) and float(np.min(sms)) < 1.0:
        assert_allclose(m.modulus_margin, sm, rtol=1e-6, atol=1e-12)
        assert_allclose(m.w_modulus, wms, rtol=1e-4, atol=0)
    # the state-space and transfer-function evaluations agree
    for attr in ("gm", "pm_deg", "crossover_w", "modulus_margin"):
        assert_allclose(getattr(m_ss, attr), getattr(m, attr), rtol=1e-7, atol=1e-12)
    # closed-loop stability by the poles of 1/(1 + L), as control.feedback says
    cl_poles = control.feedback(L, 1).poles()
    assert m.closed_loop_stable == bool(np.all(cl_poles.real < 0))


def test_sign_change_with_inconsistent_scalar_evaluation_does_not_raise():
    # Regression: the grid (batched) and the scalar evaluation of Im L can disagree in sign at
    # round-off level far above every crossover; brentq then raised and aborted the optimizer.
    x = np.array([0.0, 1.0, 2.0])
    vals = np.array([-1e-18, 3e-18, 5.0])
    roots = _sign_change_roots(lambda xx: 1.0, x, vals, 1e-12)
    assert_allclose(roots, [0.0], rtol=0, atol=0)


# --- mutation-testing survivors (data/benchmarks/mutation.md): grid, edges of the range, checks ---


def test_single_closed_loop_pole_stability():
    # L = -2/(s + 1): 1 + L = (s - 1)/(s + 1), one closed-loop pole at +1
    m = loop_margins(control.tf([-2.0], [1.0, 1.0]))
    assert_allclose(m.closed_loop_poles, [1.0], rtol=1e-12)
    assert m.closed_loop_stable is False
    assert loop_margins(control.tf([2.0], [1.0, 1.0])).closed_loop_stable is True  # pole at -3
    # the same loops as one-state state-space models (the eigenvalues of A - B C / (1 + D))
    assert_allclose(closed_loop_poles(control.ss([[-1.0]], [[1.0]], [[-2.0]], [[0.0]])), [1.0], rtol=1e-12)
    m = loop_margins(control.ss([[-1.0]], [[2.0]], [[1.0]], [[0.5]]))  # L = 0.5 + 2/(s + 1)
    assert_allclose(m.closed_loop_poles, [-1.0 - 2.0 / 1.5], rtol=1e-12)
    assert m.closed_loop_stable is True


def test_crossing_and_minimum_in_the_last_grid_interval():
    L = control.tf([4.0], [1.0, 2.0, 1.0])  # |L| = 1 at sqrt(3); min |1 + L| at w = sqrt(7)
    m = loop_margins(L, w_min=0.01, w_max=1.75)
    assert_allclose(m.crossover_w, math.sqrt(3.0), rtol=1e-10)
    # w_max = 2 < sqrt(7): |1 + L| is still falling there, its minimum over the range is at w_max
    m = loop_margins(L, w_min=0.01, w_max=2.0)
    assert m.w_modulus == pytest.approx(2.0, rel=1e-12)
    assert_allclose(m.modulus_margin, abs(1 + 4 / (2j + 1) ** 2), rtol=1e-12)


def test_adaptive_grid_density_refinement_and_range():
    from dostudy.lti.margins import nyquist_curve

    # no lightly damped root: only the base grid, 40 points per decade
    _, w = nyquist_curve(control.tf([1.0], [1.0, 1.0]), w_min=0.01, w_max=100.0)
    assert w.size == 161
    assert_allclose(w[[0, -1]], [0.01, 100.0], rtol=1e-12)
    # a resonance at 10 rad/s with zeta 0.01: points at wn exp(+-zeta g), g up to 30, on both sides
    L = control.tf([100.0], [1.0, 0.2, 100.0])
    _, w = nyquist_curve(L, w_min=1.0, w_max=100.0)
    for edge in (10.0 * math.exp(-0.3), 10.0 * math.exp(0.3), 10.0 * math.exp(-0.01 * 1e-3)):
        assert np.min(np.abs(w / edge - 1.0)) < 1e-12, edge
    # the grid stays inside the range even when the refinement would leave it
    _, w = nyquist_curve(L, w_min=1.0, w_max=9.0)
    assert w.min() >= 1.0 and w.max() <= 9.0
    with pytest.raises(InvalidParameterError, match="points_per_decade must be an integer >= 4"):
        nyquist_curve(L, points_per_decade=40.5)
    with pytest.raises(InvalidParameterError, match="points_per_decade"):
        nyquist_curve(L, points_per_decade=True)
    with pytest.raises(InvalidParameterError, match="^origin_tol "):
        nyquist_curve(L, origin_tol=-1.0)
    # the offending poles, to 6 decimals
    six_decimals = r"imaginary axis at \[-?0\.\+1\.234568j +-?0\.-1\.234568j\]"
    with pytest.raises(ImaginaryAxisError, match=six_decimals):
        loop_margins(control.tf([1.0], [1.0, 0.0, 1.23456789**2]))

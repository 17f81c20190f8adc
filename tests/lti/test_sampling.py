"""Tests of dostudy.lti.sampling: the exact ZOH model with a fractional input delay and its truth.

References independent of the code under test: ``control.sample_system`` (delay 0), the identity
``z^-1 G(z)`` (one whole sample), closed-form step responses of first- and second-order plants
with the delay shifted (the exactness check), and the sampled-data stepping of
:func:`zoh_sampled_response` against the discrete model at the sample instants.
"""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import ImproperModelError, InvalidParameterError, ModelError
from dostudy.lti.sampling import (
    SampleDelay,
    delay_in_samples,
    hold_exponentials,
    zoh_sampled_response,
    zoh_with_delay,
)
from dostudy.models import hdd_models

DT_HDD = 37.88e-6  # [s], 26.4 kHz PES sampling
THETA = np.linspace(1e-3, math.pi - 1e-3, 200)  # [rad/sample]


def dfr(G, theta=THETA):
    """Frequency response ``C (zI - A)^-1 B + D`` on the unit circle, shape (N, p, m)."""
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (G.A, G.B, G.C, G.D))
    z = np.exp(1j * theta)
    M = z[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B, (z.size,) + B.shape))
    return C[None] @ X + D[None]


def run(G, u):
    """Plain state recursion of a discrete SISO model from zero state."""
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (G.A, G.B, G.C, G.D))
    x = np.zeros(A.shape[0])
    y = np.empty(len(u))
    for k, uk in enumerate(u):
        y[k] = (C @ x + D[:, 0] * uk)[0]
        x = A @ x + B[:, 0] * uk
    return y


def step_second_order(t, gain, wn, zeta):
    """Closed-form step response of ``gain wn^2 / (s^2 + 2 zeta wn s + wn^2)``, 0 for t < 0 (zeta < 1)."""
    t = np.asarray(t, dtype=float)
    wd = wn * math.sqrt(1.0 - zeta**2)
    tt = np.maximum(t, 0.0)
    y = 1.0 - np.exp(-zeta * wn * tt) * (np.cos(wd * tt) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * tt))
    return gain * np.where(t >= 0.0, y, 0.0)


def hdd_pn():
    """The paper's nominal HDD model ``P_n = K / (s^2 + a s + b)`` and its (gain, wn, zeta)."""
    P = hdd_models().P_n
    num, den = P.num[0][0], P.den[0][0]
    b, a, K = float(den[2]), float(den[1]), float(num[-1])
    wn = math.sqrt(b)
    return P, (K / b, wn, a / (2.0 * wn))


LIGHT = (2.0, 2 * math.pi * 12_300.0, 0.005)  # gain, wn [rad/s], zeta: a mode near the PES Nyquist
P_LIGHT = control.tf([LIGHT[0] * LIGHT[1] ** 2], [1.0, 2 * LIGHT[2] * LIGHT[1], LIGHT[1] ** 2])


def test_delay_in_samples():
    d = delay_in_samples(10e-6, DT_HDD / 2)
    assert isinstance(d, SampleDelay) and d.samples == 0
    assert_allclose(d.fraction, 10e-6 / (DT_HDD / 2), rtol=1e-12, atol=0)
    d = delay_in_samples(2.3 * DT_HDD, DT_HDD)
    assert d.samples == 2
    assert_allclose([d.fraction, d.tau, d.in_samples], [0.3, 0.3 * DT_HDD, 2.3], rtol=1e-9, atol=0)
    for k in range(6):  # k * dt in floating point is k whole samples
        d = delay_in_samples(k * DT_HDD, DT_HDD)
        assert (d.samples, d.fraction) == (k, 0.0)


@pytest.mark.parametrize(
    "sys",
    [
        control.tf([3.0], [1.0, 0.4, 4.0]),
        control.tf([1.0, -2.0, 5.0], [1.0, 3.0, 4.0, 2.0]),
        control.tf([2.0, 1.0], [1.0, 5.0]),  # bi-proper: D = 2
        control.ss([[-1.0, 2.0], [0.0, -3.0]], [[1.0, 0.0], [0.5, 1.0]], [[1.0, 1.0], [0.0, 2.0]],
                   [[0.0, 0.1], [0.2, 0.0]]),  # MIMO 2x2
    ],
)
def test_delay_zero_is_control_sample_system(sys):
    dt = 0.05
    sys = control.ss(sys)  # one realization for both (a tf -> ss conversion each would differ)
    G = zoh_with_delay(sys, dt)
    ref = control.sample_system(sys, dt, "zoh")
    assert G.dt == dt and G.nstates == ref.nstates
    assert_allclose(dfr(G), dfr(ref), rtol=1e-12, atol=1e-12 * np.max(np.abs(dfr(ref))))


@pytest.mark.parametrize(
    "sys", [control.tf([3.0], [1.0, 0.4, 4.0]), control.tf([2.0, 1.0], [1.0, 5.0]), P_LIGHT]
)
def test_whole_sample_delays_are_unit_delays(sys):
    dt = 1.0 / 26_400 if sys is P_LIGHT else 0.05
    G0 = zoh_with_delay(sys, dt)
    z = np.exp(1j * THETA)[:, None, None]
    scale = np.max(np.abs(dfr(G0)))
    for n in (1, 2, 3):
        Gn = zoh_with_delay(sys, dt, n * dt)
        assert Gn.nstates == G0.nstates + n
        assert_allclose(dfr(Gn), z**-n * dfr(G0), rtol=1e-12, atol=1e-12 * scale)
    # whole plus fractional samples: z^-2 times the model of the fraction
    G23, G03 = zoh_with_delay(sys, dt, 2.3 * dt), zoh_with_delay(sys, dt, 0.3 * dt)
    assert_allclose(dfr(G23), z**-2 * dfr(G03), rtol=1e-11, atol=1e-12 * scale)


def step_first_order(t, a=50.0):
    """Closed-form step response of ``a / (s + a)``, 0 for t < 0."""
    return np.where(t >= 0, 1 - np.exp(-a * np.maximum(t, 0)), 0.0)


def step_biproper(t):
    """Closed-form step response of ``(2 s + 1) / (s + 5) = 2 - 9 / (s + 5)``, 0 for t < 0, 2 at t = 0."""
    return np.where(t >= 0, 2.0 - 1.8 * (1 - np.exp(-5.0 * np.maximum(t, 0))), 0.0)


EXACT_CASES = [
    ("first order", control.tf([50.0], [1.0, 50.0]), 0.01, step_first_order),
    # feed-through: at t = k dt the delayed input is still the previous sample's (y(t<0) = 0)
    ("bi-proper", control.tf([2.0, 1.0], [1.0, 5.0]), 0.01, step_biproper),
    ("HDD P_n", hdd_pn()[0], DT_HDD, lambda t: step_second_order(t, *hdd_pn()[1])),
    ("light mode", P_LIGHT, DT_HDD, lambda t: step_second_order(t, *LIGHT)),
]
DELAYS = (0.0, 0.264, 0.5, 0.528, 0.9, 1.0, 2.7)  # [samples]


def step_error(G, dt, delay, step, n=400):
    """Max |discrete step response - continuous step response of the delayed plant| / max |y|."""
    t = dt * np.arange(n)
    y_true = step(t - delay)
    return float(np.max(np.abs(run(G, np.ones(n)) - y_true)) / np.max(np.abs(y_true)))


@pytest.mark.parametrize("name, sys, dt, step", EXACT_CASES, ids=[c[0] for c in EXACT_CASES])
@pytest.mark.parametrize("rho", DELAYS)
def test_step_response_is_exact_at_the_samples(name, sys, dt, step, rho):
    assert step_error(zoh_with_delay(sys, dt, rho * dt), dt, rho * dt, step) <= 1e-9


def _swapped(sys, dt, tau):
    """The model with Gamma0 and Gamma1 exchanged (a plausible bug), for the check of the check."""
    ss = control.ss(sys)
    A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (ss.A, ss.B, ss.C))
    Phi, _ = hold_exponentials(A, B, dt)
    E0, Gamma0 = hold_exponentials(A, B, dt - tau)
    Gamma1 = E0 @ hold_exponentials(A, B, tau)[1]
    n = A.shape[0]
    Af = np.block([[Phi, Gamma0], [np.zeros((1, n)), np.zeros((1, 1))]])
    return control.ss(Af, np.vstack([Gamma1, [[1.0]]]), np.hstack([C, [[0.0]]]), [[0.0]], dt)


@pytest.mark.parametrize("name, sys, dt, step", EXACT_CASES, ids=[c[0] for c in EXACT_CASES])
def test_exactness_check_detects_swapped_gammas_and_a_wrong_delay(name, sys, dt, step):
    rho = 0.3
    assert step_error(_swapped(sys, dt, rho * dt), dt, rho * dt, step) > 1e-4
    assert step_error(zoh_with_delay(sys, dt, rho * dt), dt, 0.35 * dt, step) > 1e-4


def test_bad_input_raises_typed_errors():
    P = control.tf([1.0], [1.0, 1.0])
    with pytest.raises(InvalidParameterError, match="delay must be >= 0"):
        zoh_with_delay(P, 0.1, -1e-3)
    for dt in (0.0, -0.1, math.nan):
        with pytest.raises(InvalidParameterError, match="dt"):
            zoh_with_delay(P, dt)
    with pytest.raises(InvalidParameterError, match="delay"):
        zoh_with_delay(P, 0.1, math.inf)
    with pytest.raises(ModelError, match="continuous-time"):
        zoh_with_delay(control.sample_system(P, 0.1), 0.1)
    with pytest.raises(ImproperModelError, match="improper"):
        zoh_with_delay(control.tf([1.0, 0.0, 1.0], [1.0, 1.0]), 0.1)
    with pytest.raises(ModelError, match="StateSpace or TransferFunction"):
        zoh_with_delay(np.eye(2), 0.1)
    with pytest.raises(InvalidParameterError, match="oversample"):
        zoh_sampled_response(P, [1.0], 0.1, oversample=0)
    with pytest.raises(InvalidParameterError, match="shape"):
        zoh_sampled_response(P, np.ones((3, 2)), 0.1)
    with pytest.raises(InvalidParameterError, match="NaN"):
        zoh_sampled_response(P, [1.0, math.nan], 0.1)


@pytest.mark.parametrize("name, sys", [("HDD P_n", hdd_pn()[0]), ("light mode", P_LIGHT)])
@pytest.mark.parametrize("rho", (0.0, 0.5, 1.0, 0.264, 1.6))
def test_sampled_data_truth_equals_the_discrete_model_at_the_samples(name, sys, rho):
    u = np.random.default_rng(7).standard_normal(300)
    r = zoh_sampled_response(sys, u, DT_HDD, rho * DT_HDD, oversample=8)
    y_d = run(zoh_with_delay(sys, DT_HDD, rho * DT_HDD), u)
    assert_allclose(r.t, DT_HDD * np.arange(300), rtol=1e-14, atol=0)
    assert_allclose(r.y_fine[::8], r.y, rtol=0, atol=0)
    assert np.max(np.abs(r.y - y_d)) <= 1e-9 * np.max(np.abs(y_d))


@pytest.mark.parametrize("rho", (0.0, 0.5, 0.3, 1.0, 2.7))
@pytest.mark.parametrize("oversample", (1, 5, 10))
def test_sampled_data_truth_is_exact_between_the_samples(rho, oversample):
    r = zoh_sampled_response(P_LIGHT, np.ones(200), DT_HDD, rho * DT_HDD, oversample=oversample)
    y_true = step_second_order(r.t_fine - rho * DT_HDD, *LIGHT)
    assert np.max(np.abs(r.y_fine - y_true)) <= 1e-9 * np.max(np.abs(y_true))


def test_the_output_between_samples_is_not_the_discrete_output():
    # a lightly damped mode at the sampling frequency: every sample sees the same phase of the
    # oscillation, so the samples decay without ringing while the plant rings between them
    wn, zeta = 2 * math.pi / DT_HDD, 0.002
    P = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    u = np.zeros(400)
    u[0] = 1.0
    r = zoh_sampled_response(P, u, DT_HDD, 0.5 * DT_HDD, oversample=16)
    y_d = run(zoh_with_delay(P, DT_HDD, 0.5 * DT_HDD), u)
    assert np.max(np.abs(r.y - y_d)) <= 1e-9 * np.max(np.abs(y_d))
    # from sample 20 on: the samples move by < 2 % of the swing the plant makes within each sample
    swing = np.ptp(r.y_fine[16 * 20 :].reshape(-1, 16), axis=1)  # peak-to-peak within sample k
    step = np.abs(np.diff(r.y[20:]))  # |y[k+1] - y[k]|
    assert np.all(step < 0.02 * swing[:-1])
    # the samples keep one sign (no ringing seen), the output changes sign within every sample
    assert np.all(np.sign(r.y[20:]) == np.sign(r.y[20]))
    fine = r.y_fine[16 * 20 :].reshape(-1, 16)
    assert np.all(np.min(fine, axis=1) < 0.0) and np.all(np.max(fine, axis=1) > 0.0)


def test_mimo_fractional_delay_matches_the_truth():
    sys = control.ss([[-1.0, 2.0], [-3.0, -0.5]], [[1.0, 0.0], [0.5, 1.0]], [[1.0, 1.0], [0.0, 2.0]],
                     [[0.0, 0.1], [0.2, 0.0]])
    dt, delay = 0.05, 1.4 * 0.05
    G = zoh_with_delay(sys, dt, delay)
    assert (G.ninputs, G.noutputs, G.nstates) == (2, 2, 2 + 2 + 2)
    u = np.random.default_rng(3).standard_normal((120, 2))
    A, B, C, D = (np.asarray(x, dtype=float) for x in (G.A, G.B, G.C, G.D))
    x, y_d = np.zeros(A.shape[0]), np.empty((120, 2))
    for k in range(120):
        y_d[k] = C @ x + D @ u[k]
        x = A @ x + B @ u[k]
    r = zoh_sampled_response(sys, u, dt, delay, oversample=3)
    assert r.y.shape == (120, 2) and r.y_fine.shape == (360, 2)
    assert np.max(np.abs(r.y - y_d)) <= 1e-9 * np.max(np.abs(y_d))


def test_a_biproper_model_with_a_pole_at_the_origin_is_proper():
    # (s + 1)/s = 1 + 1/s (a PI controller): its denominator ends in a zero coefficient, which must
    # not count against its degree (with it trimmed, (s + 1)/1 would be called improper). ZOH at
    # T = 1: 1 + 1/(z - 1)
    G = control.ss2tf(zoh_with_delay(control.tf([1.0, 1.0], [1.0, 0.0]), 1.0))
    w = np.array([0.3, 1.0, 2.5])
    z = np.exp(1j * w)
    ref = 1.0 + 1.0 / (z - 1.0)  # D = 1 plus the ZOH of 1/s
    assert_allclose(np.array([complex(G(zk)) for zk in z]), ref, rtol=1e-12, atol=0)

"""``design_q`` in discrete time: the HDD at 20-100 kHz, bad inputs, Theorem 1 property.

The Q filter is designed in ``z``: ``P_id``, ``P_n`` sampled by ``zoh_with_delay``, the weights by
``discretize_weight`` (prewarped Tustin at Table 2's omega_B*), ``P = P_id,d P_n,d^-1``, eq. (12)
in ``z``, the certified ``hinfsyn`` and Theorem 1 in the unit circle.  The checks below close the
loop of eq. (11) by hand (``tests/certificates.q_loop_poles``) and evaluate the weighted maps from
``P_id,d / P_n,d`` pointwise on the unit circle, independently of the library's certificate.
"""

from __future__ import annotations

import collections
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, event, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import (
    InfeasibleError,
    InvalidParameterError,
    ModelError,
    NotStabilizableError,
    SolverInaccurateError,
    VerificationError,
)
from dostudy.lti.convert import tf_coefficients
from dostudy.lti.freqresp import freqresp
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models import (
    ModelType,
    classify,
    hdd_models,
    mirrored_model,
    random_plant,
    sp_weight,
    table2_weights,
)
from dostudy.models.weights import discretize_weight, sensor_noise_weight, weight_bandwidth_hz
from dostudy.synthesis.design import design_q
from dostudy.synthesis.fictitious import fictitious_plant
from tests.certificates import q_loop_poles
from tests.scopes import MODULE

DT_26K = 37.88e-6  # the paper's 26.4 kHz
#: a bi-proper weight with distinct zeros (-1, -2 rad/s): not of the form of eq. (2)
NOT_EQ2 = control.tf([1.0, 3.0, 2.0], [1.0, 30.0, 200.0])


def _zresp(sys, theta: np.ndarray) -> np.ndarray:
    """``sys(e^{j theta})`` from the transfer function's own polynomials (python-control only)."""
    if isinstance(sys, (int, float)):
        return np.full(theta.shape, float(sys), dtype=complex)
    tf = control.ss2tf(sys) if isinstance(sys, control.StateSpace) else sys
    z = np.exp(1j * theta)
    return np.polyval(tf.num[0][0], z) / np.polyval(tf.den[0][0], z)


def _unit_circle_peak(P_id_d, P_n_d, Q, W1d, W2d, n: int = 6000) -> float:
    """``max_theta sqrt(|W1 E|^2 + |W2 U|^2)`` with ``P = P_id,d / P_n,d`` evaluated pointwise."""
    theta = np.concatenate([np.geomspace(1e-5, 1e-1, n // 3), np.linspace(0.1, np.pi, 2 * n // 3)])
    p = _zresp(P_id_d, theta) / _zresp(P_n_d, theta)
    q = _zresp(Q, theta)
    den = 1.0 - q + q * p
    e, u = (1.0 - q) / den, q * p / den
    return float(np.max(np.sqrt(np.abs(_zresp(W1d, theta) * e) ** 2 + np.abs(_zresp(W2d, theta) * u) ** 2)))


# --------------------------------------------------------------------------------------
# the paper's HDD
# --------------------------------------------------------------------------------------
#: (sample rate [Hz], delay [samples], inverse model)
HDD_CASES = [(1 / DT_26K, 0.0, "exact"), (1 / DT_26K, 0.5, "exact"), (1 / DT_26K, 0.5, "allpass"),
             (1 / DT_26K, 1.0, "exact")] + [(f, d, "exact") for f in (20e3, 50e3, 100e3) for d in (0.0, 1.0)]

#: verified gamma of the cases above (the Riccati route of hinfsyn; measured):
#: at whole-sample delays P_id,d and P_n,d share the z^-n, so 0 and 1 sample agree
HDD_GAMMA = {(26.4, 0.0, "exact"): 2.91162, (26.4, 0.5, "exact"): 1046.104, (26.4, 0.5, "allpass"): 3.12604,
             (26.4, 1.0, "exact"): 2.91162, (20.0, 0.0, "exact"): 2.60344, (20.0, 1.0, "exact"): 2.60344,
             (50.0, 0.0, "exact"): 3.11523, (50.0, 1.0, "exact"): 3.11523, (100.0, 0.0, "exact"): 3.13006,
             (100.0, 1.0, "exact"): 3.13006}


@pytest.fixture(scope=MODULE)
def hdd():
    m = hdd_models()
    W1, W2 = table2_weights()
    out = {}
    for fs, d, inv in HDD_CASES:
        dt = 1.0 / fs if fs != 1 / DT_26K else DT_26K
        # the exact inverse at a fractional delay (non-minimum-phase P_n,d) is studied on purpose
        out[(round(fs / 1e3, 1), d, inv)] = (dt, design_q(m.P_id, m.P_n, W1, W2, dt=dt, delay=d * dt,
                                                            inverse_model=inv, allow_unstable_inverse=True))
    return m, W1, W2, out


@pytest.mark.parametrize("key", list(HDD_GAMMA))
def test_hdd_theorem1_in_the_unit_circle(hdd, key):
    m, _, _, out = hdd
    dt, d = out[key]
    assert d.dt == dt and d.Q.dt == dt and d.fictitious_plant.dt == dt and d.theorem1.dt == dt
    assert_allclose(d.delay, key[1] * dt, rtol=1e-12, atol=0.0)
    assert d.weight_rule == "prewarped_tustin" and all(W.dt == dt for W in d.weights)
    assert d.theorem1.stable and d.theorem1.spectral_radius < 1.0
    # the loop closed by hand, on the library's minimal P: every pole inside the unit circle
    poles = q_loop_poles(d.fictitious_plant, d.Q)
    assert poles.size == d.fictitious_plant.nstates + d.Q.nstates
    assert np.max(np.abs(poles)) < 1.0
    assert_allclose(np.max(np.abs(poles)), d.theorem1.spectral_radius, rtol=1e-8, atol=0.0)


@pytest.mark.parametrize("key", list(HDD_GAMMA))
def test_hdd_gamma_is_finite_pinned_and_the_unit_circle_peak(hdd, key):
    m, _, _, out = hdd
    dt, d = out[key]
    assert math.isfinite(d.gamma)
    assert_allclose(d.gamma, HDD_GAMMA[key], rtol=2e-5, atol=0.0)
    assert_allclose(d.objective_gamma, d.gamma, rtol=1e-5, atol=0.0)
    # gamma bounds the weighted maps of eq. (12) evaluated from P_id,d / P_n,d themselves, and is attained
    delay = key[1] * dt
    Pid_d, Pn_d = zoh_with_delay(m.P_id, dt, delay), zoh_with_delay(m.P_n, dt, delay)
    if key[2] == "allpass":
        from dostudy.models.classify import mirrored_model
        Pn_d = mirrored_model(Pn_d)
    peak = _unit_circle_peak(Pid_d, Pn_d, d.Q, *d.weights)
    assert peak <= d.gamma * (1 + 1e-5)
    assert peak >= d.gamma * (1 - 1e-3)


def test_hdd_orders_and_routes(hdd):
    _, _, _, out = hdd
    for key, (_dt, d) in out.items():
        # P_id,d / P_n,d is bi-proper (both have relative degree 1 in z): a regular problem, plain sb10dd
        assert d.synthesis.route == "riccati", key
        nP = 4 if key[1] == 0.5 else 3  # the fractional delay adds a zero to P_n,d: a pole of P
        assert d.fictitious_plant.nstates == nP, key
        assert d.Q.nstates == nP + 4, key  # + two second-order weights


def test_hdd_fractional_delay_exact_inverse_is_unstable_allpass_is_not(hdd):
    # half a sample of delay puts a zero of P_n,d at z = -5.80: the exact inverse makes P unstable,
    # the certified Q still stabilizes it (Theorem 1) but costs gamma ~ 1e3 and is itself unstable;
    # the all-pass inverse mirrors the zero to -0.1725: P stable, gamma 3.126, Q stable
    _, _, _, out = hdd
    exact, allpass = out[(26.4, 0.5, "exact")][1], out[(26.4, 0.5, "allpass")][1]
    rho_p = np.max(np.abs(exact.fictitious_plant.poles()))
    assert_allclose(rho_p, 5.7961, rtol=1e-4, atol=0.0)
    assert not exact.q_stable and exact.theorem1.stable
    assert np.max(np.abs(allpass.fictitious_plant.poles())) < 1.0
    assert allpass.q_stable and allpass.inverse_model == "allpass"
    assert allpass.gamma < exact.gamma / 100


def test_hdd_whole_samples_are_delay_free(hdd):
    # z^-1 in both P_id,d and P_n,d cancels: the same Q as without delay
    _, _, _, out = hdd
    for fs in (26.4, 20.0, 50.0, 100.0):
        d0, d1 = out[(fs, 0.0, "exact")][1], out[(fs, 1.0, "exact")][1]
        assert_allclose(d1.gamma, d0.gamma, rtol=1e-6, atol=0.0)


def test_hdd_given_discrete_models_equal_sampling_inside(hdd):
    m, W1, W2, out = hdd
    dt, d = out[(26.4, 0.0, "exact")]
    Pid_d, Pn_d = zoh_with_delay(m.P_id, dt), zoh_with_delay(m.P_n, dt)
    W1d, W2d = discretize_weight(W1, dt, 1e3), discretize_weight(W2, dt, 7e3)
    g = design_q(Pid_d, Pn_d, W1d, W2d)
    assert g.dt == dt and g.delay == 0.0
    assert_allclose(g.gamma, d.gamma, rtol=1e-9, atol=0.0)


@pytest.mark.lmi_accuracy
def test_hdd_lmi_route_on_request(hdd):
    m, W1, W2, out = hdd
    dt, d = out[(26.4, 0.0, "exact")]
    # suboptimality 1e-3: at the default 1e-5 the discrete LMI's design solves fail (CLARABEL
    # solver_error) up to 0.06 % above gamma_opt and the call takes ~45 s; here ~3 s
    lmi = design_q(m.P_id, m.P_n, W1, W2, dt=dt, method="lmi", suboptimality=1e-3)
    assert lmi.synthesis.route == "lmi" and lmi.theorem1.stable and lmi.q_stable
    assert d.gamma * (1 - 1e-4) <= lmi.gamma <= d.gamma * (1 + 2e-3)


# --------------------------------------------------------------------------------------
# weights, fictitious plant in z, bad inputs
# --------------------------------------------------------------------------------------
def test_weight_bandwidth_reads_table2_and_refuses_other_shapes():
    W1, W2 = table2_weights()
    assert_allclose([weight_bandwidth_hz(W1), weight_bandwidth_hz(W2)], [1e3, 7e3], rtol=1e-9, atol=0.0)
    assert_allclose(weight_bandwidth_hz(sp_weight(-6.0, -30.0, 250.0, 1)), 250.0, rtol=1e-9, atol=0.0)
    # a first-order lead-lag is always of the form of eq. (2): the sensor-noise weight reads
    # wb = gain * hf_ratio * corner (here 2e4 Hz, as gain * hf_ratio = 1)
    assert_allclose(weight_bandwidth_hz(sensor_noise_weight(1e-2, 2e4, 100.0)), 2e4, rtol=1e-9, atol=0.0)
    with pytest.raises(InvalidParameterError, match="explicitly"):
        weight_bandwidth_hz(NOT_EQ2)


@pytest.mark.parametrize("f_hz", [1e3, 7e3])
def test_prewarped_tustin_is_exact_at_the_bandwidth(f_hz):
    W = sp_weight(0.0, -40.0, f_hz, 2)
    Wd = discretize_weight(W, DT_26K)
    w = 2 * math.pi * f_hz
    assert_allclose(Wd(np.exp(1j * w * DT_26K)), W(1j * w), rtol=1e-9, atol=0.0)
    # DC and Nyquist: the weight's low- and high-frequency values
    assert_allclose([abs(Wd(1.0)), abs(Wd(-1.0))], [100.0, 1.0], rtol=1e-9, atol=0.0)


def test_other_weight_rules():
    W1, W2 = table2_weights()
    dt = 1 / 10e3  # W2's 7 kHz is above Nyquist: the default falls back to plain Tustin
    assert_allclose(discretize_weight(W2, dt).num[0][0], discretize_weight(W2, dt, rule="tustin").num[0][0],
                    rtol=1e-12, atol=0.0)
    m = discretize_weight(W1, DT_26K, rule="matched")
    assert_allclose(abs(m(1.0)), 100.0, rtol=1e-9, atol=0.0)
    assert_allclose(np.sort(np.abs(m.poles())), np.exp(-2 * np.pi * 1e3 * 10 ** (-1) * DT_26K) * np.ones(2),
                    rtol=1e-6, atol=0.0)
    s = discretize_weight(2.5, DT_26K)
    assert s.dt == DT_26K
    assert_allclose(float(s.num[0][0][-1] / s.den[0][0][-1]), 2.5, rtol=1e-15, atol=0.0)
    with pytest.raises(InvalidParameterError, match="rule"):
        discretize_weight(W1, DT_26K, rule="euler")
    with pytest.raises(InvalidParameterError):
        discretize_weight(W1, 0.0)


def test_fictitious_plant_in_z_cancels_the_nominal_model():
    # direct z constructions: P_n (NMP, zero at z = 1.5), P_r stable resonance; P_id = P_n P_r
    dt = 0.01
    P_n = control.tf([1.0, -1.5], [1.0, -1.2, 0.5], dt)
    P_r = control.tf([0.3, 0.2], [1.0, -0.9, 0.4], dt)
    P = fictitious_plant(P_n * P_r, P_n)
    assert P.dt == dt and P.nstates == 2
    th = np.linspace(0.01, np.pi, 50)
    assert_allclose(_zresp(P, th), _zresp(P_r, th), rtol=1e-8, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="time base"):
        fictitious_plant(P_n * P_r, control.tf([1.0], [1.0, 1.0]))


@pytest.fixture(scope=MODULE)
def hdd_models_and_weights():
    m = hdd_models()
    return m, *table2_weights()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(dt=0.0), "dt"),
        (dict(dt=-1e-5), "dt"),
        (dict(dt=math.nan), "dt"),
        (dict(dt=DT_26K, delay=-1e-6), "delay"),
        (dict(delay=1e-6), "sample time"),
        (dict(method="newton"), "method"),
        (dict(dt=DT_26K, method="newton"), "method"),
        (dict(dt=DT_26K, weight_rule="euler"), "weight_rule"),
        (dict(dt=DT_26K, weight_frequencies_hz=(1e3,)), "2 or 3"),
        (dict(dt=DT_26K, stable_q="sometimes"), "stable_q"),
        (dict(inverse_model="realized"), "discrete-time realization"),
        (dict(dt=DT_26K, sensor_noise=None, W1=None), "W1"),
    ],
)
def test_bad_arguments_are_typed_errors(hdd_models_and_weights, kwargs, match):
    m, W1, W2 = hdd_models_and_weights
    if "W1" in kwargs:  # a weight with two distinct zeros: no omega_B* to read, none given
        kwargs = {k: v for k, v in kwargs.items() if k != "W1"}
        W1 = NOT_EQ2
    with pytest.raises(InvalidParameterError, match=match):
        design_q(m.P_id, m.P_n, W1, W2, **kwargs)


def test_mixed_time_bases_are_typed_errors(hdd_models_and_weights):
    m, W1, W2 = hdd_models_and_weights
    Pid_d, Pn_d = zoh_with_delay(m.P_id, DT_26K), zoh_with_delay(m.P_n, DT_26K)
    with pytest.raises(InvalidParameterError, match="both discrete"):
        design_q(Pid_d, m.P_n, W1, W2, dt=DT_26K)
    with pytest.raises(InvalidParameterError, match="same sample time"):
        design_q(Pid_d, zoh_with_delay(m.P_n, 2 * DT_26K), W1, W2)
    with pytest.raises(InvalidParameterError, match="omit dt"):
        design_q(Pid_d, Pn_d, W1, W2, dt=2 * DT_26K)
    with pytest.raises(InvalidParameterError, match="already in them"):
        design_q(Pid_d, Pn_d, W1, W2, delay=DT_26K / 2)
    with pytest.raises(InvalidParameterError, match="time base"):  # a weight on another dt
        design_q(Pid_d, Pn_d, discretize_weight(W1, 2 * DT_26K, 1e3), W2)


def test_sensor_noise_with_its_corner(hdd_models_and_weights):
    m, W1, W2 = hdd_models_and_weights
    # 20 kHz is above Nyquist (13.2 kHz): plain Tustin for Wn
    d = design_q(m.P_id, m.P_n, W1, W2, dt=DT_26K, sensor_noise=sensor_noise_weight(1e-2, 2e4, 100.0),
                 weight_frequencies_hz=(1e3, 7e3, 2e4))
    assert d.theorem1.stable and d.sensor_noise.dt == DT_26K
    assert d.objective_gamma <= d.gamma * (1 + 1e-6)


# --------------------------------------------------------------------------------------
# property: Theorem 1 in the unit circle for random plants of the four model types
# --------------------------------------------------------------------------------------
#: examples without a design, by reason (reported, never silently passed)
INFEASIBLE: collections.Counter = collections.Counter()
#: examples run
RUN: collections.Counter = collections.Counter()
#: why each infeasible example had no design
REASONS: list = []
N_EXAMPLES = 24


def _ratio_sharing_only_poles(P_id_d, P_n_d) -> control.StateSpace:
    """``P_id,d / P_n,d`` with the common poles divided out of ``den P_id,d`` and nothing else."""
    (n_id, d_id), (n_n, d_n) = (tf_coefficients(control.tf(x)) for x in (P_id_d, P_n_d))
    quotient, remainder = np.polydiv(d_id / d_id[0], d_n / d_n[0])
    assert np.max(np.abs(remainder)) <= 1e-9 * np.max(np.abs(d_id / d_id[0]))
    num = n_id / d_id[0] * d_n[0]
    return control.ss(control.tf(num, np.polymul(quotient, n_n), P_id_d.dt))


def _weights_for(lo=0.5, hi=50.0):
    # eq. (2) weights in the frequency range of the random models [rad/s] (continuous: design_q samples them)
    wb = np.sqrt(lo * hi) / (2 * np.pi)
    return sp_weight(0.0, -20.0, wb / 3, 1), sp_weight(-20.0, 0.0, 3 * wb, 1)


@settings(max_examples=N_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(
    seed=st.integers(0, 2**31 - 1),
    mt=st.sampled_from(list(ModelType)),
    stable=st.booleans(),
    dt=st.sampled_from([0.01, 0.03]),
    delay_samples=st.sampled_from([0.0, 0.5, 1.0]),
    inverse=st.sampled_from(["exact", "allpass"]),
)
def test_theorem1_property_in_the_unit_circle(seed, mt, stable, dt, delay_samples, inverse):
    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, mt, stable=stable)
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True, order=2)
    W1, W2 = _weights_for()
    RUN["examples"] += 1
    try:
        # the exact inverse of a non-minimum-phase P_n,d is refused by default; allowed here so that
        # Theorem 1 is checked on the true plant P_id,d / P_n,d (below)
        d = design_q(P_n * P_r, P_n, W1, W2, dt=dt, delay=delay_samples * dt, inverse_model=inverse,
                     allow_unstable_inverse=True)
    except (InfeasibleError, NotStabilizableError, SolverInaccurateError, ModelError) as exc:
        # counted and shown (e.g. a sampled zero on the unit circle refused by the all-pass inverse)
        INFEASIBLE[type(exc).__name__] += 1
        REASONS.append(f"{mt.name} stable={stable} dt={dt} delay={delay_samples} {inverse}: {str(exc)[:400]}")
        event(f"no design: {type(exc).__name__}")
        assume(False)
    except VerificationError as exc:
        # a failed Theorem 1 check is a bug, never an infeasible example
        assert "Theorem 1" not in str(exc), f"Theorem 1 violated ({mt}, stable={stable}): {exc}"
        INFEASIBLE["VerificationError (no certified route)"] += 1
        REASONS.append(f"{mt.name} stable={stable} dt={dt} delay={delay_samples} {inverse}: {str(exc)[:400]}")
        event("no design: no certified route")
        assume(False)
    assert d.dt == dt and d.Q.dt == dt
    # Theorem 1 on the loop closed by hand: every pole inside the unit circle
    poles = q_loop_poles(d.fictitious_plant, d.Q)
    assert np.max(np.abs(poles)) < 1.0, f"Theorem 1 violated: |z| = {np.max(np.abs(poles))}"
    assert d.theorem1.stable and math.isfinite(d.gamma)
    # ... and on the true ratio: only the poles ZOH maps exactly (e^{pT} of P_n's poles, shared by
    # P_id,d and P_n,d) are divided out, by polynomial division; an unstable pole of P_n,d^-1 that
    # is only close to a zero of P_id,d must not be lost
    delay = delay_samples * dt
    Pid_d, Pn_d = zoh_with_delay(P_n * P_r, dt, delay), zoh_with_delay(P_n, dt, delay)
    nominal = Pn_d if inverse == "exact" else mirrored_model(Pn_d)
    true_poles = q_loop_poles(_ratio_sharing_only_poles(Pid_d, nominal), d.Q)
    worst = np.max(np.abs(true_poles))
    assert worst < 1.0, f"Theorem 1 violated on the true plant: |z| = {worst}"
    event(f"{mt.name} delay {delay_samples} {inverse}")


def test_theorem1_property_infeasible_cases_are_few():
    # runs after the property test (file order): the reasons are printed with -s
    total = sum(INFEASIBLE.values())
    print(f"discrete Theorem 1 property: {RUN['examples']} examples, infeasible {dict(INFEASIBLE)}")
    for r in REASONS:
        print("  ", r)
    assert total <= N_EXAMPLES // 4, f"{total} of {RUN['examples']} examples infeasible: {dict(INFEASIBLE)}"


@pytest.mark.parametrize("fraction", [0.0, 0.5, 1.0])
def test_realized_inverse_puts_the_causality_delay_in_the_fictitious_plant(hdd_models_and_weights, fraction):
    # P = z^-d P_id,d A/(gain B_s B_bar): the Q-loop of Theorem 1 is the realized DO loop
    m, W1, W2 = hdd_models_and_weights
    qr = design_q(m.P_id, m.P_n, W1, W2, dt=DT_26K, delay=fraction * DT_26K, inverse_model="realized")
    qa = design_q(m.P_id, m.P_n, W1, W2, dt=DT_26K, delay=fraction * DT_26K, inverse_model="allpass")
    Pn_d = zoh_with_delay(m.P_n, DT_26K, fraction * DT_26K)
    d = classify(Pn_d).relative_degree
    w = np.geomspace(10.0, 0.999 * math.pi / DT_26K, 300)
    zr = lambda s: freqresp(s, w)  # noqa: E731
    assert_allclose(zr(qr.fictitious_plant), zr(qa.fictitious_plant) * np.exp(-1j * w * DT_26K * d),
                    rtol=1e-6, atol=0)
    assert qr.theorem1.stable and qr.gamma > qa.gamma

"""Performance weights, eq. (2) of Kim & Suh (2020) (Skogestad & Postlethwaite form)."""

from __future__ import annotations

import math

import control
import numpy as np

from .params import WeightSpec, load_weight_specs

__all__ = [
    "sp_weight",
    "weight_from_spec",
    "table2_weights",
    "sensor_noise_weight",
    "weight_bandwidth_hz",
    "discretize_weight",
    "WEIGHT_RULES",
]

#: Discretization rules of :func:`discretize_weight`.
WEIGHT_RULES = ("prewarped_tustin", "tustin", "matched")


def sp_weight(M_db: float, A_db: float, wb_hz: float, n: int = 1) -> control.TransferFunction:
    """Weight of eq. (2): ``W(s) = ((s / M^(1/n) + wb) / (s + wb A^(1/n)))^n``.

    ``|W^-1|`` goes from ``A`` at low frequency to ``M`` at high frequency, i.e.
    ``|W(0)| = 1/A`` and ``|W(j inf)| = 1/M``.

    Parameters
    ----------
    M_db : float
        High-frequency bound of ``|W^-1|`` [dB].
    A_db : float
        Low-frequency bound of ``|W^-1|`` [dB].
    wb_hz : float
        Bandwidth ``omega_B*`` [Hz] (converted to rad/s internally).
    n : int
        Order (``n >= 1``).

    Returns
    -------
    control.TransferFunction
        The weight, of order ``n``, stable and minimum phase.

    Raises
    ------
    InvalidParameterError
        NaN/inf, ``wb_hz <= 0``, ``n < 1`` or ``M_db == A_db``.

    Examples
    --------
    >>> from dostudy.models.weights import sp_weight
    >>> W1 = sp_weight(M_db=0.0, A_db=-40.0, wb_hz=1000.0, n=2)     # W1 of Table 2
    >>> round(float(abs(W1(0))), 6), round(float(abs(W1(1e12j))), 6)  # 1/A and 1/M
    (100.0, 1.0)
    >>> len(W1.poles())
    2
    """
    spec = WeightSpec(M_db, A_db, wb_hz, n)  # validates
    return weight_from_spec(spec)


def weight_from_spec(spec: WeightSpec) -> control.TransferFunction:
    """Eq. (2) for a validated :class:`~dostudy.models.params.WeightSpec`."""
    M = 10.0 ** (spec.M_db / 20.0)
    A = 10.0 ** (spec.A_db / 20.0)
    wb = 2.0 * math.pi * spec.wb_hz
    n = spec.n
    first = np.array([1.0 / M ** (1.0 / n), wb])
    den1 = np.array([1.0, wb * A ** (1.0 / n)])
    num = np.array([1.0])
    den = np.array([1.0])
    for _ in range(n):
        num = np.polymul(num, first)
        den = np.polymul(den, den1)
    return control.tf(num, den)


def table2_weights() -> tuple[control.TransferFunction, control.TransferFunction]:
    """``(W1, W2)`` of Table 2 (read from the shipped ``weights_table2.toml``)."""
    s1, s2 = load_weight_specs()
    return weight_from_spec(s1), weight_from_spec(s2)


def sensor_noise_weight(gain: float, corner_hz: float, hf_ratio: float) -> control.TransferFunction:
    """Sensor-noise weight of the noise-aware Q design (an extension of eq. 12).

    ``Wn(s) = gain (s / w_a + 1) / (s / (hf_ratio w_a) + 1)`` with ``w_a = 2 pi corner_hz``:
    ``gain`` at low frequency, rising by 20 dB/decade above ``corner_hz`` to
    ``gain * hf_ratio`` (the shape of position noise seen through ``P_n^-1``, which rises
    with frequency, bounded so that the weight stays proper).

    Parameters
    ----------
    gain : float
        Low-frequency level ``|Wn(0)|`` [-] (relative to the unit disturbance ``w``), > 0.
    corner_hz : float
        Frequency where the weight starts to rise [Hz], > 0.
    hf_ratio : float
        ``|Wn(j inf)| / |Wn(0)|`` [-], >= 1 (1 gives the constant ``gain``).

    Raises
    ------
    InvalidParameterError
        A non-finite or non-positive value, or ``hf_ratio < 1``.

    Examples
    --------
    >>> from dostudy.models.weights import sensor_noise_weight
    >>> Wn = sensor_noise_weight(1e-2, 2.0e4, 100.0)
    >>> round(float(abs(Wn(0))), 6), round(float(abs(Wn(1e12j))), 4)
    (0.01, 1.0)
    """
    from ..errors import InvalidParameterError
    from ..validation import check_positive

    g = check_positive("gain", gain)
    fa = check_positive("corner_hz", corner_hz)
    r = check_positive("hf_ratio", hf_ratio)
    if r < 1.0:
        raise InvalidParameterError(f"hf_ratio must be >= 1 (the weight rises or stays flat), got {r}")
    if r == 1.0:
        return control.tf([g], [1.0])
    wa = 2.0 * math.pi * fa
    return control.tf([g / wa, g], [1.0 / (r * wa), 1.0])


def weight_bandwidth_hz(W, *, rtol: float = 1e-6) -> float:
    """The bandwidth ``omega_B*`` [Hz] of a weight of the form of eq. (2), read from the weight.

    Eq. (2) of order ``n`` has an ``n``-fold zero at ``-wb M^(1/n)`` and an ``n``-fold pole at
    ``-wb A^(1/n)``, with ``A = 1 / |W(0)|`` and ``M = 1 / |W(j inf)|``; hence
    ``wb = sqrt(|zero| |pole|) / (M A)^(1/(2 n))``.  Every first-order lead-lag
    ``k (s + a) / (s + b)`` (``a, b > 0``) is of this form, with ``wb = k a``.

    Parameters
    ----------
    W : control.TransferFunction or control.StateSpace
        Continuous-time SISO weight.
    rtol : float
        Relative tolerance under which the ``n`` zeros (poles) count as one repeated root.

    Returns
    -------
    float
        ``omega_B* / (2 pi)`` [Hz].

    Raises
    ------
    InvalidParameterError
        ``W`` is not of the form of eq. (2) (not bi-proper, or zeros/poles not one repeated real
        negative root each, e.g. the sensor-noise weight); give its characteristic frequency
        explicitly instead.

    Examples
    --------
    >>> from dostudy.models.weights import table2_weights, weight_bandwidth_hz
    >>> [round(weight_bandwidth_hz(W), 6) for W in table2_weights()]   # Table 2: 1 kHz and 7 kHz
    [1000.0, 7000.0]
    """
    from ..errors import InvalidParameterError
    from ..lti.convert import as_siso_tf, tf_coefficients

    num, den = tf_coefficients(as_siso_tf(W, "W"))
    n = len(den) - 1
    zeros = np.roots(num) if len(num) > 1 else np.array([])
    poles = np.roots(den) if len(den) > 1 else np.array([])
    fix = "not a weight of eq. (2); give its characteristic frequency [Hz] explicitly"

    def one_root(r) -> float:
        r = np.asarray(r, dtype=complex)
        c = complex(np.mean(r))
        if abs(c.imag) > rtol * abs(c) or c.real >= 0 or np.max(np.abs(r - c)) > 1e-3 * abs(c):
            raise InvalidParameterError(f"W has roots {np.round(r, 6)}: {fix}")
        return -c.real

    if n < 1 or len(zeros) != n:
        raise InvalidParameterError(f"W has {len(zeros)} zero(s) and {n} pole(s): {fix}")
    z, p = one_root(zeros), one_root(poles)
    A = 1.0 / abs(num[-1] / den[-1])
    M = 1.0 / abs(num[0] / den[0])
    return float(math.sqrt(z * p) / (M * A) ** (1.0 / (2 * n)) / (2.0 * math.pi))


def discretize_weight(W, dt: float, f_char_hz: float | None = None, *,
                      rule: str = "prewarped_tustin") -> control.TransferFunction:
    """A continuous weight at sample time ``dt`` [s], by one of :data:`WEIGHT_RULES`.

    ``"prewarped_tustin"`` (default): Tustin (bilinear) prewarped at the weight's
    characteristic frequency ``f_char_hz`` [Hz] (its Table 2 bandwidth ``omega_B*``; read by
    :func:`weight_bandwidth_hz` when not given) when that lies below the Nyquist frequency
    ``1 / (2 dt)``, so that the discrete weight equals the continuous one exactly there; at or
    above Nyquist it cannot be matched and plain Tustin is used (``s = inf`` maps to ``z = -1``:
    the weight's high-frequency value is kept at Nyquist). ``"tustin"``: plain Tustin.
    ``"matched"``: the pole-zero matched map ``z = e^{s dt}`` with the DC gain kept.
    A static weight (a number or a model without states) is returned as a static gain on ``dt``.

    Parameters
    ----------
    W : control.TransferFunction or control.StateSpace or float
        Continuous-time SISO weight (eq. 2, or the sensor-noise weight).
    dt : float
        Sample time [s], ``> 0``.
    f_char_hz : float, optional
        Prewarping frequency [Hz] of ``"prewarped_tustin"`` (unused by the other rules).
    rule : str
        One of :data:`WEIGHT_RULES`.

    Returns
    -------
    control.TransferFunction
        The weight on the time base ``dt``.

    Raises
    ------
    InvalidParameterError
        ``dt <= 0``, ``f_char_hz <= 0``, an unknown ``rule``, or (``"prewarped_tustin"`` without
        ``f_char_hz``) a weight not of the form of eq. (2).
    ModelError
        ``W`` is already discrete-time.

    Examples
    --------
    >>> from dostudy.models.weights import discretize_weight, table2_weights
    >>> W1, _ = table2_weights()
    >>> W1d = discretize_weight(W1, 37.88e-6)                   # prewarped at 1 kHz
    >>> w = 2 * math.pi * 1e3
    >>> round(float(abs(W1d(np.exp(1j * w * 37.88e-6))) / abs(W1(1j * w))), 12)
    1.0
    """
    from ..errors import InvalidParameterError
    from ..lti.convert import as_siso_tf, tf_coefficients
    from ..validation import check_positive

    dt = check_positive("dt", dt)
    if rule not in WEIGHT_RULES:
        raise InvalidParameterError(f"rule must be one of {WEIGHT_RULES}, got {rule!r}")
    tw = as_siso_tf(W, "W")
    num, den = tf_coefficients(tw)
    if len(den) <= 1:
        return control.tf([float(num[-1] / den[-1])], [1.0], dt)
    if rule == "tustin":
        return control.sample_system(tw, dt, method="tustin")
    if rule == "matched":
        return control.sample_system(tw, dt, method="matched")
    f = weight_bandwidth_hz(tw) if f_char_hz is None else check_positive("f_char_hz", f_char_hz)
    if f < 0.5 / dt:
        return control.sample_system(tw, dt, method="tustin", prewarp_frequency=2.0 * math.pi * f)
    return control.sample_system(tw, dt, method="tustin")

"""Performance weights, eq. (2) of Kim & Suh (2020) (Skogestad & Postlethwaite form)."""

from __future__ import annotations

import math

import control
import numpy as np

from .params import WeightSpec, load_weight_specs

__all__ = ["sp_weight", "weight_from_spec", "table2_weights", "sensor_noise_weight"]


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

"""The all-pass based inverse of a nominal model: Section 3.1 of Kim & Suh (2020), eqs. (15)-(18).

The unstable zeros of ``P_n`` are replaced by their mirror images, so that
``P_n * inverse = B_us/B_bar`` is all-pass with unit DC gain and the inverse is stable.

Discrete-time ``P_n`` (``dt > 0`` [s], a rational function in ``z``)
--------------------------------------------------------------------
The same construction with the unit circle as the boundary: ``B_s`` holds the zeros inside,
``B_us`` those outside the circle, and the mirror is the reciprocal polynomial
``B_bar(z) = z^m B_us(1/z)`` (roots ``1/conj(z_i)``, :func:`~dostudy.models.classify.mirror_polynomial`),
so that ``|B_us/B_bar| = 1`` on ``z = e^{j w dt}`` and ``B_us(1)/B_bar(1) = 1`` (unit DC gain).
The continuous mirror ``B_us(-s)`` would be wrong here: its roots ``-conj(z_i)`` are not inside
the circle in general and the ratio is not all-pass on the circle.

Where the continuous rule differs: in ``s`` the inverse ``A/(gain B_s B_bar)`` of a strictly
proper ``P_n`` (relative degree ``d``) is improper and only the low-pass compensator of
eqs. (19)-(20) makes the DO realizable.  In ``z`` it is *non-causal* (it needs ``d`` future
samples), and a pure delay of ``d`` samples suffices: the realized discrete inverse is

``inverse(z) = z^-k A(z) / (gain B_s(z) B_bar(z))``,  ``k = delay_samples`` (default ``d``),

proper for ``k >= d``, with poles at ``z = 0`` (the delay), at the stable zeros and at the mirrored
zeros: stable.  Then ``P_n * inverse = z^-k B_us/B_bar`` is still all-pass with unit DC gain
(``|z^-k| = 1`` on the circle, ``1`` at ``z = 1``), at the price of ``k`` samples of phase lag
``k w dt`` [rad].  :func:`dostudy.do.observer.do_controller` lowers ``k`` by the relative degree in
``z`` of the compensator (``k = d - d_comp``), so that delay and compensator together supply the
``d`` of the paper's rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import ImproperModelError, InvalidParameterError
from ..lti.convert import as_siso_tf, is_discrete, relative_degree, tf_coefficients
from ..models.classify import factorize, mirror_polynomial
from ..validation import check_int

__all__ = ["AllpassInverse", "allpass_inverse", "inverse_row_polynomials"]


@dataclass(frozen=True)
class AllpassInverse:
    """The all-pass based inverse of a nominal model (eqs. 15-18).

    With ``P_n = gain * B_s * B_us / A`` (eq. 15, ``B_s``, ``B_us`` monic) the realized
    inverse is ``inverse = A / (gain * B_s * B_bar)`` (eq. 16) and
    ``P_n * inverse = B_us / B_bar = allpass`` (eq. 17).

    Sign convention: ``B_bar(s) = B_us(-s)``.  Its roots ``-conj(z)`` are the mirror images
    of the unstable zeros ``z`` about the imaginary axis, so ``|allpass(j w)| = 1`` for all
    ``w``, and ``allpass(0) = B_us(0)/B_us(-0) = +1`` exactly (unit DC gain with positive
    sign: the inverse agrees with ``1/P_n`` at DC).  At high frequency
    ``allpass(j inf) = (-1)**n_us`` (``n_us`` = number of unstable zeros).  ``B_bar`` is thus
    monic up to the sign ``(-1)**n_us`` of its leading coefficient.

    Attributes
    ----------
    gain : float
        High-frequency gain ``gain`` of ``P_n`` (ratio of leading coefficients).
    B_s, B_us, B_bar, A : numpy.ndarray
        Polynomials, highest power first: stable zeros (monic), unstable zeros (monic),
        mirrored unstable zeros (``B_us(-s)``), poles (monic).
    inverse : control.TransferFunction
        ``A/(gain B_s B_bar)`` (eq. 16); improper when ``P_n`` is strictly proper.
    allpass : control.TransferFunction
        ``B_us/B_bar`` (eq. 17); ``1`` for a minimum-phase ``P_n`` (then ``inverse`` is the
        exact inverse ``1/P_n``).
    relative_degree : int
        Relative degree ``d`` of ``P_n`` (Definition 1; in ``z`` for a discrete model).
    dt : float
        Sample time [s] of ``P_n``; ``0.0`` for a continuous model.
    delay_samples : int
        ``k``: the inverse and the all-pass carry the factor ``z^-k`` (discrete models only,
        module docstring; ``0`` in continuous time).  In ``z`` the polynomials are in ``z``,
        ``B_bar(z) = z^m B_us(1/z)``, ``inverse = z^-k A/(gain B_s B_bar)`` (proper for
        ``k >= d``) and ``allpass = z^-k B_us/B_bar``.
    """

    gain: float
    B_s: np.ndarray
    B_us: np.ndarray
    B_bar: np.ndarray
    A: np.ndarray
    inverse: control.TransferFunction
    allpass: control.TransferFunction
    relative_degree: int
    dt: float = 0.0
    delay_samples: int = 0

    @property
    def discrete(self) -> bool:
        """True for a discrete-time ``P_n`` (polynomials in ``z``)."""
        return self.dt > 0

    @property
    def mirror_ratio(self) -> control.TransferFunction:
        """``B_us/B_bar`` (eq. 17) without the delay ``z^-k``: all-pass, unit DC gain."""
        if self.discrete:
            return control.tf(self.B_us, self.B_bar, self.dt)
        return control.tf(self.B_us, self.B_bar)

    @property
    def minimum_phase(self) -> bool:
        """True if ``P_n`` has no unstable zero (the inverse is exact)."""
        return len(self.B_us) == 1

    @property
    def n_unstable_zeros(self) -> int:
        """Number of zeros of ``P_n`` in the open right half plane."""
        return len(self.B_us) - 1


def allpass_inverse(P_n, *, delay_samples: int | None = None) -> AllpassInverse:
    """All-pass based inverse of the nominal model ``P_n`` (eqs. 15-18), in ``s`` or in ``z``.

    Parameters
    ----------
    P_n : control.TransferFunction or control.StateSpace
        SISO nominal model (proper; zeros off the imaginary axis), continuous-time, or
        discrete-time with ``dt > 0`` [s] (zeros off the unit circle; module docstring).
    delay_samples : int, optional
        Discrete models only: the ``k`` of ``z^-k`` in the inverse (default: the relative
        degree ``d`` in ``z``, the least ``k`` that makes the inverse proper; a smaller
        ``k >= 0`` leaves it improper, for a compensator to make up).  Must be omitted (or 0)
        for a continuous model.

    Returns
    -------
    AllpassInverse
        ``inverse = A/(gain B_s B_bar)`` with ``B_bar(s) = B_us(-s)`` and the all-pass
        ``B_us/B_bar`` (unit gain on the j-omega axis, ``+1`` at ``s = 0``).

    Raises
    ------
    ImaginaryAxisError
        A zero of ``P_n`` lies on the imaginary axis (no mirror image exists).
    UnitCircleError
        (a subclass of :class:`ImaginaryAxisError`) A zero of a discrete ``P_n`` lies on the
        unit circle.
    ImproperModelError
        ``P_n`` is improper (in ``z``: non-causal).
    InvalidParameterError
        ``P_n`` is identically zero or contains NaN/inf; ``delay_samples`` is negative, not an
        integer, or given for a continuous model.

    Examples
    --------
    >>> import control
    >>> from dostudy.do.inverse import allpass_inverse
    >>> inv = allpass_inverse(control.tf([-1.0, 1.0], [1.0, 2.0, 1.0]))  # (1 - s) / (s + 1)^2
    >>> inv.relative_degree, inv.n_unstable_zeros, inv.B_bar.round(9).tolist()  # B_bar = -s - 1
    (1, 1, [-1.0, -1.0])
    >>> round(float(abs(inv.allpass(3j))), 9), round(float(inv.allpass(0).real), 9)  # all-pass, +1 at DC
    (1.0, 1.0)

    In ``z``: ``(z - 2)/(z (z - 0.5))`` (relative degree 1) gets ``B_bar = 1 - 2 z`` and one
    sample of delay, ``inverse = z^-1 z (z - 0.5)/(1 - 2 z)``.

    >>> inv = allpass_inverse(control.tf([1.0, -2.0], [1.0, -0.5, 0.0], 0.1))
    >>> inv.B_bar.tolist(), inv.delay_samples, inv.inverse.den[0][0].tolist()
    ([-2.0, 1.0], 1, [-2.0, 1.0, 0.0])
    """
    tfm_any = as_siso_tf(P_n, "P_n", allow_discrete=True)
    if is_discrete(tfm_any):
        return _allpass_inverse_z(tfm_any, delay_samples)
    if delay_samples not in (None, 0):
        raise InvalidParameterError(
            f"delay_samples={delay_samples!r} is for a discrete-time P_n (dt > 0); P_n is "
            "continuous-time: omit it (the compensator of eqs. 19-20 makes the inverse proper)"
        )
    tfm = as_siso_tf(P_n, "P_n")
    d = relative_degree(tfm)  # raises for the zero transfer function
    if d < 0:
        raise ImproperModelError(
            f"P_n is improper (relative degree {d}); a nominal model must be proper (Definition 1)"
        )
    fac = factorize(tfm)  # raises ImaginaryAxisError
    B_bar = mirror_polynomial(fac.B_us)
    inverse = control.tf(fac.A, fac.gain * np.polymul(fac.B_s, B_bar))
    allpass = control.tf(fac.B_us, B_bar)
    return AllpassInverse(
        gain=fac.gain,
        B_s=fac.B_s,
        B_us=fac.B_us,
        B_bar=B_bar,
        A=fac.A,
        inverse=inverse,
        allpass=allpass,
        relative_degree=d,
    )


def _allpass_inverse_z(tfm: control.TransferFunction, delay_samples: int | None) -> AllpassInverse:
    """The discrete branch of :func:`allpass_inverse` (``tfm`` a SISO TF in ``z``, ``dt > 0``)."""
    if tfm.dt is True:
        raise InvalidParameterError(
            "P_n has an unspecified sample time (dt=True); give the sample time in seconds"
        )
    dt = float(tfm.dt)
    num, den = tf_coefficients(tfm)
    if np.all(num == 0):
        raise InvalidParameterError("P_n is identically zero: it has no inverse")
    d = (len(den) - 1) - (len(num) - 1)
    if d < 0:
        raise ImproperModelError(
            f"P_n is improper in z (relative degree {d}): a non-causal discrete model; a nominal "
            "model must be proper (Definition 1)"
        )
    k = d if delay_samples is None else check_int("delay_samples", delay_samples)
    if k < 0:
        raise InvalidParameterError(f"delay_samples must be >= 0 (samples of delay), got {k}")
    fac = factorize(tfm)  # raises UnitCircleError
    B_bar = mirror_polynomial(fac.B_us, discrete=True)
    z_k = np.concatenate([[1.0], np.zeros(k)])  # z^k
    B_bar_k = np.polymul(B_bar, z_k)
    return AllpassInverse(
        gain=fac.gain,
        B_s=fac.B_s,
        B_us=fac.B_us,
        B_bar=B_bar,
        A=fac.A,
        inverse=control.tf(fac.A, fac.gain * np.polymul(fac.B_s, B_bar_k), dt),
        allpass=control.tf(fac.B_us, B_bar_k, dt),
        relative_degree=d,
        dt=dt,
        delay_samples=k,
    )


def inverse_row_polynomials(
    P_n, *, delay_samples: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polynomials ``(n_y, n_u, den)`` of the DO input row ``[inverse, allpass] = [n_y, n_u] / den``.

    The DO of Figure 1 estimates the disturbance from ``inverse * y - allpass * u``: for a
    nominal plant ``y = P_n (u + d)`` this is ``allpass * d`` since ``inverse * P_n = allpass``
    (eq. 17).  For a minimum-phase ``P_n`` (``allpass = 1``) the row is the exact
    ``[P_n^-1, 1] = [den_p, num_p] / num_p`` in the model's own coefficients; for a
    non-minimum-phase one, ``[A, gain B_s B_us] / (gain B_s B_bar)`` (eqs. 15-17).

    For a discrete ``P_n`` (polynomials in ``z``) the row carries the delay ``z^-k``
    (``k = delay_samples``, default the relative degree ``d``; :func:`allpass_inverse`): the
    denominator is multiplied by ``z^k``.

    Raises
    ------
    ImaginaryAxisError
        A zero of ``P_n`` on the imaginary axis (:class:`~dostudy.errors.UnitCircleError`: on the
        unit circle).
    """
    tfm_any = as_siso_tf(P_n, "P_n", allow_discrete=True)
    if is_discrete(tfm_any):
        num_p, den_p = tf_coefficients(tfm_any)
        inv = allpass_inverse(tfm_any, delay_samples=delay_samples)
        z_k = np.concatenate([[1.0], np.zeros(inv.delay_samples)])
        if inv.minimum_phase:
            return den_p, num_p, np.polymul(num_p, z_k)
        lead = inv.gain * inv.B_s
        return inv.A, np.polymul(lead, inv.B_us), np.polymul(np.polymul(lead, inv.B_bar), z_k)
    tfm = as_siso_tf(P_n, "P_n")
    num_p, den_p = tf_coefficients(tfm)
    inv = allpass_inverse(tfm)
    if inv.minimum_phase:
        return den_p, num_p, num_p
    lead = inv.gain * inv.B_s
    return inv.A, np.polymul(lead, inv.B_us), np.polymul(lead, inv.B_bar)

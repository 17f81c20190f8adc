"""The all-pass based inverse of a nominal model: Section 3.1 of Kim & Suh (2020), eqs. (15)-(18).

The unstable zeros of ``P_n`` are replaced by their mirror images, so that
``P_n * inverse = B_us/B_bar`` is all-pass with unit DC gain and the inverse is stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import ImproperModelError
from ..lti.convert import as_siso_tf, relative_degree, tf_coefficients
from ..models.classify import factorize, mirror_polynomial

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
        Relative degree ``d`` of ``P_n`` (Definition 1).
    """

    gain: float
    B_s: np.ndarray
    B_us: np.ndarray
    B_bar: np.ndarray
    A: np.ndarray
    inverse: control.TransferFunction
    allpass: control.TransferFunction
    relative_degree: int

    @property
    def minimum_phase(self) -> bool:
        """True if ``P_n`` has no unstable zero (the inverse is exact)."""
        return len(self.B_us) == 1

    @property
    def n_unstable_zeros(self) -> int:
        """Number of zeros of ``P_n`` in the open right half plane."""
        return len(self.B_us) - 1


def allpass_inverse(P_n) -> AllpassInverse:
    """All-pass based inverse of the nominal model ``P_n`` (eqs. 15-18).

    Parameters
    ----------
    P_n : control.TransferFunction or control.StateSpace
        SISO continuous-time nominal model (proper; zeros off the imaginary axis).

    Returns
    -------
    AllpassInverse
        ``inverse = A/(gain B_s B_bar)`` with ``B_bar(s) = B_us(-s)`` and the all-pass
        ``B_us/B_bar`` (unit gain on the j-omega axis, ``+1`` at ``s = 0``).

    Raises
    ------
    ImaginaryAxisError
        A zero of ``P_n`` lies on the imaginary axis (no mirror image exists).
    ImproperModelError
        ``P_n`` is improper.
    InvalidParameterError
        ``P_n`` is identically zero or contains NaN/inf.

    Examples
    --------
    >>> import control
    >>> from dostudy.do.inverse import allpass_inverse
    >>> inv = allpass_inverse(control.tf([-1.0, 1.0], [1.0, 2.0, 1.0]))  # (1 - s) / (s + 1)^2
    >>> inv.relative_degree, inv.n_unstable_zeros, inv.B_bar.round(9).tolist()  # B_bar = -s - 1
    (1, 1, [-1.0, -1.0])
    >>> round(float(abs(inv.allpass(3j))), 9), round(float(inv.allpass(0).real), 9)  # all-pass, +1 at DC
    (1.0, 1.0)
    """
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


def inverse_row_polynomials(P_n) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polynomials ``(n_y, n_u, den)`` of the DO input row ``[inverse, allpass] = [n_y, n_u] / den``.

    The DO of Figure 1 estimates the disturbance from ``inverse * y - allpass * u``: for a
    nominal plant ``y = P_n (u + d)`` this is ``allpass * d`` since ``inverse * P_n = allpass``
    (eq. 17).  For a minimum-phase ``P_n`` (``allpass = 1``) the row is the exact
    ``[P_n^-1, 1] = [den_p, num_p] / num_p`` in the model's own coefficients; for a
    non-minimum-phase one, ``[A, gain B_s B_us] / (gain B_s B_bar)`` (eqs. 15-17).

    Raises
    ------
    ImaginaryAxisError
        A zero of ``P_n`` on the imaginary axis.
    """
    tfm = as_siso_tf(P_n, "P_n")
    num_p, den_p = tf_coefficients(tfm)
    inv = allpass_inverse(tfm)
    if inv.minimum_phase:
        return den_p, num_p, num_p
    lead = inv.gain * inv.B_s
    return inv.A, np.polymul(lead, inv.B_us), np.polymul(lead, inv.B_bar)

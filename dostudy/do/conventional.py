"""The conventional DO of Section 2.1 of Kim & Suh (2020): a low-pass Q filter tuned by hand.

Built as the same :class:`~dostudy.do.observer.DisturbanceObserver` as the proposed DO, so
that both go through the same servo interconnection and analyses.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import InvalidParameterError, ModelError
from ..lti.balance import diagonal_balance
from ..lti.convert import as_siso_tf, relative_degree, tf_coefficients
from ..lti.realize import row_realization
from ..models.classify import classify
from ..synthesis.loop_shift import shifted_q, shifted_q_polynomials
from ..validation import check_positive
from .inverse import allpass_inverse, inverse_row_polynomials
from .observer import TABLE3, DisturbanceObserver, DOParts

__all__ = ["Q_FAMILIES", "lowpass_q", "conventional_do"]

#: Families of the low-pass Q filter.
Q_FAMILIES = ("butterworth", "binomial")


def _roots_butterworth(n: int) -> np.ndarray:
    k = np.arange(n)
    return np.exp(1j * np.pi * (2 * k + n + 1) / (2 * n))


def lowpass_q(bandwidth_hz: float, order: int, *, family: str = "butterworth", damping: float | None = None):
    """A standard low-pass Q filter with unit DC gain (Section 2.1).

    Parameters
    ----------
    bandwidth_hz : float
        Pole radius ``omega_q / 2 pi`` [Hz] (the -3 dB frequency for the Butterworth family).
    order : int
        Number of poles, also the relative degree (no zeros), ``>= 1``.
    family : {"butterworth", "binomial"}
        Butterworth poles on a circle, or all ``order`` poles at ``-omega_q``
        (``Q = (omega_q / (s + omega_q))^n``, the classic binomial Q).
    damping : float, optional
        For ``order == 2`` only: overrides the family with ``omega_q^2 / (s^2 + 2 zeta omega_q s +
        omega_q^2)``.

    Returns
    -------
    control.TransferFunction
    """
    wq = 2 * math.pi * check_positive("bandwidth_hz", bandwidth_hz)
    if isinstance(order, bool) or int(order) != order or order < 1:
        raise InvalidParameterError(f"order must be an integer >= 1, got {order!r}")
    order = int(order)
    if damping is not None:
        z = check_positive("damping", damping)
        if order != 2:
            raise InvalidParameterError(
                "damping applies to a second-order Q only; set order=2 or damping=None"
            )
        den = np.array([1.0, 2 * z * wq, wq**2])
    elif family == "butterworth":
        den = np.real(np.poly(wq * _roots_butterworth(order)))
    elif family == "binomial":
        den = np.real(np.poly(-wq * np.ones(order)))
    else:
        raise InvalidParameterError(f"unknown Q family {family!r}; use 'butterworth' or 'binomial'")
    return control.tf([den[-1]], den)


def conventional_do(
    P_n,
    *,
    bandwidth_hz: float,
    order: int | None = None,
    family: str = "butterworth",
    damping: float | None = None,
) -> DisturbanceObserver:
    """The conventional DO of Section 2.1 with a low-pass Q (Figure 1).

    ``d_hat = Q (P_n^-1 y - u)`` closed around ``u = u_C - d_hat`` gives
    ``d_hat = Q/(1-Q) (P_n^-1 y - u_C)``; both channels share the denominator
    ``(D_Q - N_Q) N_Pn`` and are realized together (order ``O(Q) + O(zeros of P_n)``).

    Parameters
    ----------
    P_n : LTI
        Nominal model.  A non-minimum-phase ``P_n`` is inverted by the all-pass based
        inverse of eq. (16) (its unstable zeros mirrored), as the proposed DO is.
    bandwidth_hz : float
        Q bandwidth [Hz] (see :func:`lowpass_q`; pick it with :func:`baseline_bandwidth`).
    order : int, optional
        Order of Q; default the relative degree of ``P_n`` (the smallest order that makes
        ``Q P_n^-1`` proper), at least 1.
    family, damping
        See :func:`lowpass_q`.

    Raises
    ------
    ModelError
        ``order`` is below the relative degree of ``P_n``.
    ImaginaryAxisError
        ``P_n`` has a zero on the imaginary axis.

    Examples
    --------
    >>> import control
    >>> do = conventional_do(control.tf([1.0], [1.0, 1.0, 0.0]), bandwidth_hz=10.0)
    >>> do.q_order, do.order, do.model_type.name
    (2, 2, 'MP_STRICTLY_PROPER')
    """
    P = as_siso_tf(P_n, "P_n")
    rd = relative_degree(P)
    if order is None:
        order = max(rd, 1)
    if order < rd:
        raise ModelError(
            f"Q of order {order} with P_n of relative degree {rd}: Q P_n^-1 is improper; use order >= {rd}"
        )
    Q = lowpass_q(bandwidth_hz, order, family=family, damping=damping)
    nq, dq = tf_coefficients(Q)
    s_num, s_den = shifted_q_polynomials(nq, dq)  # Q/(1-Q) = N_Q/(D_Q - N_Q), exact zeros
    n_y, n_u, den_inv = inverse_row_polynomials(P)
    # the whole block [y, u_C] -> Q/(1-Q) (inverse y - allpass u_C) over one denominator:
    # order O(Q) + deg(den of the inverse), one realization for both wirings
    den = np.polymul(s_den, den_inv)
    block = diagonal_balance(row_realization([np.polymul(s_num, n_y), -np.polymul(s_num, n_u)], den))
    C_DO = control.ss(block.A, block.B[:, :1], block.C, block.D[:, :1])
    inv = allpass_inverse(P)
    mtype = classify(P).model_type
    parts = DOParts(
        Q_shifted=shifted_q(Q), inverse=inv.inverse, compensator=None, optional_filter=None
    )
    return DisturbanceObserver(
        name="conventional",
        C_DO=C_DO,
        block=block,
        Q=Q,
        model_type=mtype,
        minimally_required=TABLE3[mtype][0],
        optional=TABLE3[mtype][1],
        parts=parts,
        order=C_DO.nstates,
        q_order=order,
        inverse=inv,
        design=(("bandwidth_hz", float(bandwidth_hz)), ("family", family), ("damping", damping)),
    )

"""The order count of Section 5.2 of Kim & Suh (2020): ``O(Q)`` and ``O(DO)``."""

from __future__ import annotations

from dataclasses import dataclass

import control

from ..lti.convert import as_siso_tf, tf_coefficients

__all__ = ["model_order", "OrderCount", "order_formula"]


def model_order(sys) -> int:
    """McMillan degree (states of a minimal realization) of a SISO system."""
    if isinstance(sys, control.StateSpace):
        if sys.nstates == 0:
            return 0
        return int(control.minreal(sys, verbose=False).nstates)
    tfm = control.minreal(as_siso_tf(sys), tol=1e-10, verbose=False)
    num, den = tf_coefficients(tfm)
    return max(len(den) - 1, len(num) - 1)


@dataclass(frozen=True)
class OrderCount:
    """Orders of Section 5.2.

    ``O_Q = O_W1 + O_W2 + O_P_r`` and ``O_DO = O_Q + O_P_n`` (``= O_W1 + O_W2 + O_P_id``).
    """

    O_W1: int
    O_W2: int
    O_P_r: int
    O_P_n: int
    O_Q: int
    O_DO: int


def order_formula(W1, W2, P_r, P_n) -> OrderCount:
    """The order count of Section 5.2.

    Parameters
    ----------
    W1, W2 : control LTI
        Weights of eq. (2).
    P_r : control LTI
        Fictitious plant seen by Q (``P_id/P_n``; eq. 26 for the HDD).
    P_n : control LTI
        Nominal model (eq. 25).

    Returns
    -------
    OrderCount
        ``O(Q) = O(W1) + O(W2) + O(P_r)`` (a full-order H-infinity controller has the order of
        the generalized plant (12)) and ``O(DO) = O(Q) + O(P_n)``.

    Notes
    -----
    The paper's ``O(P_n)`` term counts the states of the inverse-model part: in the realized
    DO (eq. 21) these states are the poles of ``A/(B_s B_bar) * C_comp1``, i.e.
    ``deg(B_s B_bar) + d = deg A = O(P_n)`` when the compensator has exactly the relative degree
    ``d`` of ``P_n``; the compensator's poles *are* those states.  An optional filter adds its
    own order on top.

    Examples
    --------
    >>> from dostudy.do.orders import order_formula
    >>> from dostudy.models import hdd_models, table2_weights
    >>> m = hdd_models()
    >>> W1, W2 = table2_weights()
    >>> c = order_formula(W1, W2, m.P_r, m.P_n)
    >>> c.O_Q, c.O_DO                       # 2 + 2 + 2 and 6 + 2 (Section 5.2)
    (6, 8)
    """
    o = [model_order(x) for x in (W1, W2, P_r, P_n)]
    O_Q = o[0] + o[1] + o[2]
    return OrderCount(O_W1=o[0], O_W2=o[1], O_P_r=o[2], O_P_n=o[3], O_Q=O_Q, O_DO=O_Q + o[3])

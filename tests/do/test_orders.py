"""Tests of dostudy.do.orders: the order count of Section 5.2."""

from __future__ import annotations

import math

import control
import numpy as np

from dostudy.do import CompensatorSpec, do_controller, model_order, order_formula
from dostudy.models import hdd_models, table2_weights


def binomial_q(tau: float, order: int = 3) -> control.TransferFunction:
    """Stand-in Q filter ((order*tau s + 1)/(tau s + 1)^order), Q(0) = 1, strictly proper."""
    den = np.array([1.0])
    for _ in range(order):
        den = np.polymul(den, [tau, 1.0])
    return control.tf([order * tau, 1.0], den)


def test_order_formula_hdd():
    m = hdd_models()
    W1, W2 = table2_weights()
    oc = order_formula(W1, W2, m.P_r, m.P_n)
    assert (oc.O_W1, oc.O_W2, oc.O_P_r, oc.O_P_n) == (2, 2, 2, 2)
    assert oc.O_Q == 6 and oc.O_DO == 8
    # a full-order stand-in Q of order 6 realizes a DO of order 8 with the second-order compensator
    Q = binomial_q(1 / (2 * math.pi * 1000), order=6)
    r = do_controller(Q, m.P_n, compensator=CompensatorSpec(complex_poles=((5e4, 0.5),)))
    assert r.order == oc.O_DO


def test_model_order_is_the_mcmillan_degree():
    s = control.tf("s")
    # a cancelling pole-zero pair does not count, in either form
    G = (s + 1) / ((s + 1) * (s + 2) * (s**2 + s + 4))
    assert model_order(G) == 3
    series = control.ss(control.tf([1.0], [1.0, 2.0])) * control.ss(control.tf([1.0], [1.0, 3.0]))
    assert model_order(series) == 2
    assert model_order(control.ss([], [], [], [[2.0]])) == 0

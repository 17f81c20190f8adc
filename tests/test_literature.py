"""Published H-infinity examples with known optimal gamma, solved by our LMI and Riccati routes.

Each example states where its reference gamma comes from. The references are published with
two decimals, so the honest tolerance is half a unit of the last digit (0.005) plus a small
solver slack (1e-3): ``atol = 6e-3``. The closed loop is always rebuilt (``P.lft(K)``, u = K y)
and its norm recomputed with :func:`hinf_norm`; the synthesis' own gamma is not trusted.
"""

from __future__ import annotations

import importlib.util

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz

pytestmark = pytest.mark.filterwarnings("ignore:connect:FutureWarning")  # inside control.augw

HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None

#: half a unit of the published second decimal + solver slack
PUBLISHED_ATOL = 6e-3


def skogestad_example_2_11():
    """S/KS mixed sensitivity of Skogestad & Postlethwaite, Example 2.11.

    Source: S. Skogestad and I. Postlethwaite, *Multivariable Feedback Control*, 1st ed.
    (Wiley 1996), Example 2.11: ``G = 200 / ((10 s + 1)(0.05 s + 1)^2)``, performance weight
    ``w_P = (s/M + w_B) / (s + w_B A)`` with ``M = 1.5``, ``w_B = 10 rad/s``, ``A = 1e-4``,
    ``w_u = 1``; the book reports an optimal H-infinity norm of 1.37. python-control's own test
    ``control/tests/robust_test.py::TestMixsyn::testSiso`` checks the same number (``atol=1e-2``).
    """
    s = control.tf([1, 0], [1])
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    w_p = (s / 1.5 + 10) / (s + 10 * 1e-4)
    return control.augw(g, w_p, control.tf(1, 1)), 1, 1, 1.37


def scherer_1997_example():
    """Output-feedback example of Scherer, Gahinet & Chilali (1997), p. 907.

    Source: C. Scherer, P. Gahinet and M. Chilali, "Multiobjective output-feedback control via
    LMI optimization", IEEE Trans. Automatic Control 42(7):896-911, 1997, the example on p. 907
    (third-order unstable plant, H-infinity channel ``z = [x1; u]``, ``y = x2 + 2 w``). The
    optimal H-infinity gamma 9.51 is the value quoted by dkpy's documentation for this plant
    (``example_scherer1997_p907`` in the docstrings of ``dkpy.HinfSynSlicot``, ``HinfSynLmi``
    and ``HinfSynLmiBisection``; the plant is dkpy's ``conftest.py`` fixture).
    """
    A = np.array([[0.0, 10.0, 2.0], [-1.0, 1.0, 0.0], [0.0, 2.0, -5.0]])
    B1 = np.array([[1.0], [0.0], [1.0]])
    B2 = np.array([[0.0], [1.0], [0.0]])
    C1 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    C2 = np.array([[0.0, 1.0, 0.0]])
    D11 = np.zeros((2, 1))
    D12 = np.array([[0.0], [1.0]])
    D21 = np.array([[2.0]])
    D22 = np.zeros((1, 1))
    P = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))
    return P, 1, 1, 9.51


EXAMPLES = {
    "skogestad_postlethwaite_ex_2_11": skogestad_example_2_11,
    "scherer_gahinet_chilali_1997_p907": scherer_1997_example,
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.lmi_accuracy
def test_lmi_matches_published_gamma(name):
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    P, nmeas, ncon, gamma_pub = EXAMPLES[name]()
    # the gamma-optimal controller (mode="optimal"), rebuilt and verified
    res = lmi.hinfsyn_lmi(P, nmeas, ncon, mode="optimal")
    CL = P.lft(res.K)
    assert is_hurwitz(CL.A)
    g = hinf_norm(CL)
    assert_allclose(res.gamma, g, rtol=1e-5, atol=0)
    assert_allclose(g, gamma_pub, rtol=0, atol=PUBLISHED_ATOL)
    assert_allclose(res.gamma_opt, gamma_pub, rtol=0, atol=PUBLISHED_ATOL)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_lmi_default_design_near_published_gamma(name):
    """The default design (slightly above the optimum, ``max_suboptimality = 0.1``)."""
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    P, nmeas, ncon, gamma_pub = EXAMPLES[name]()
    res = lmi.hinfsyn_lmi(P, nmeas, ncon)
    g = hinf_norm(P.lft(res.K))
    assert gamma_pub - PUBLISHED_ATOL <= g <= (gamma_pub + PUBLISHED_ATOL) * 1.1


@pytest.mark.riccati
@pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_riccati_matches_published_gamma(name):
    from dostudy.synthesis.riccati import riccati_hinfsyn

    P, nmeas, ncon, gamma_pub = EXAMPLES[name]()
    r = riccati_hinfsyn(P, nmeas, ncon)
    CL = P.lft(r.K)
    assert is_hurwitz(CL.A)
    assert_allclose(hinf_norm(CL), r.gamma, rtol=1e-9, atol=0)
    assert_allclose(r.gamma, gamma_pub, rtol=0, atol=PUBLISHED_ATOL)


@pytest.mark.riccati
@pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")
@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.lmi_accuracy
def test_lmi_and_riccati_agree_tightly(name):
    """Both are regular problems: the two routes must agree far better than the published digits."""
    lmi = pytest.importorskip("dostudy.synthesis.lmi")
    from dostudy.synthesis.riccati import riccati_hinfsyn

    P, nmeas, ncon, _ = EXAMPLES[name]()
    r = riccati_hinfsyn(P, nmeas, ncon)
    g = hinf_norm(P.lft(lmi.hinfsyn_lmi(P, nmeas, ncon, mode="optimal").K))
    assert_allclose(g, r.gamma, rtol=1e-3, atol=0)

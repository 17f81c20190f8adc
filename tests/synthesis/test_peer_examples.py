"""Two H-infinity examples of a peer library, built from their own data, solved by every route.

The plants are the mixed-sensitivity examples ``examples/hinf_example_MIT.jl`` (SISO, the
process ``200 / (0.025 s^3 + 1.0025 s^2 + 10.1 s + 1)``, ``W_S = (s/1.5 + 10) / (s + 1e-3)``,
``W_U = 0.1``) and ``examples/hinf_example_tank.jl`` (the 2x2 quadruple tank linearized at its
operating point, ``W_S = 100 (s + 1) / (1000 s + 1)``, ``W_U = 0.01``, ``W_T = (10 s + 0.1) /
(s + 1)`` on each channel) of RobustAndOptimalControl.jl; the parameters carry over, the
generalized plant is python-control's ``augw`` (not our constructors). The reference level is
SLICOT's own gamma search (``control.hinfsyn``), its controller's closed loop re-evaluated with
:func:`hinf_norm`. Both problems are regular and have slow weight poles (``1e-3`` rad/s), which
makes the LMI solutions near the optimum large and the optimal controller stiff.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz
from dostudy.synthesis.hinfsyn import hinfsyn
from dostudy.synthesis.lmi import hinfsyn_lmi
from tests.scopes import MODULE

pytestmark = [pytest.mark.riccati, pytest.mark.filterwarnings("ignore:connect:FutureWarning")]

#: the accuracy target: verified gamma within 0.1 % of the best known level
TARGET_RTOL = 1e-3
#: SLICOT's gamma search stops within about this of the optimum: a route may land below it
REF_RTOL = 1e-4


def mit_example() -> tuple[control.StateSpace, int]:
    """The MIT OpenCourseWare 16.323 example as RobustAndOptimalControl.jl states it."""
    G = control.tf([200.0], [0.025, 1.0025, 10.1, 1.0])
    W_S = control.tf([1 / 1.5, 10.0], [1.0, 10.0 * 1e-4])
    return control.augw(G, W_S, control.tf(0.1, 1)), 1


def quadruple_tank_example() -> tuple[control.StateSpace, int]:
    """The quadruple tank of RobustAndOptimalControl.jl's ``hinf_example_tank.jl``."""
    k1, k2, kc, g = 3.33, 3.35, 0.5, 981.0
    A1, A3, A2, A4 = 28.0, 28.0, 32.0, 32.0
    a1, a3, a2, a4 = 0.071, 0.071, 0.057, 0.057
    h01, h02, h03, h04 = 12.4, 12.7, 1.8, 1.4
    T1, T2 = (A1 / a1) * np.sqrt(2 * h01 / g), (A2 / a2) * np.sqrt(2 * h02 / g)
    T3, T4 = (A3 / a3) * np.sqrt(2 * h03 / g), (A4 / a4) * np.sqrt(2 * h04 / g)
    g1, g2 = 0.7, 0.6
    A = np.array([[-1 / T1, 0, A3 / (A1 * T3), 0], [0, -1 / T2, 0, A4 / (A2 * T4)],
                  [0, 0, -1 / T3, 0], [0, 0, 0, -1 / T4]])
    B = np.array([[g1 * k1 / A1, 0], [0, g2 * k2 / A2], [0, (1 - g2) * k2 / A3], [(1 - g1) * k1 / A4, 0]])
    C = np.array([[kc, 0, 0, 0], [0, kc, 0, 0]])
    G = control.ss(A, B, C, np.zeros((2, 2)))
    w_s = control.ss(100 * control.tf([1, 1], [1000, 1]))
    w_t = control.ss(control.tf([10, 0.1], [1, 1]))
    W_S, W_T = control.append(w_s, w_s), control.append(w_t, w_t)
    W_U = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), 0.01 * np.eye(2))
    return control.augw(G, W_S, W_U, W_T), 2


EXAMPLES = {"mit": mit_example, "quadruple_tank": quadruple_tank_example}


@pytest.fixture(scope=MODULE)
def references():
    out = {}
    for name, build in EXAMPLES.items():
        P, n = build()
        K = control.hinfsyn(P, n, n)[0]
        CL = P.lft(K)
        assert is_hurwitz(CL.A)
        out[name] = (P, n, float(hinf_norm(CL)))
    return out


@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.parametrize("method", ["riccati", "auto"])
def test_riccati_and_auto_reach_the_slicot_level(references, name, method):
    """Before the certificate's resolution was evaluated on the balanced closed loop, every Riccati
    controller of the MIT example up to 1e-3 above its optimum was refused as "not numerically
    resolved" (1.3e-6 > 1e-6, an artefact of the unbalanced stiff loop): ``"riccati"`` raised and
    ``"auto"`` fell back to the LMI, +0.28 %."""
    P, n, ref = references[name]
    r = hinfsyn(P, n, n, method=method)
    assert is_hurwitz(P.lft(r.K).A)
    assert ref * (1 - REF_RTOL) <= r.verified_gamma <= ref * (1 + TARGET_RTOL)


def test_the_lmi_default_is_within_target_on_the_mit_example(references):
    """The objective ``"auto"`` picks ``"margin"`` here (large ``X Y``), whose first level has no
    bounded solution: the conditioning ladder takes over (before: the margin ladder climbed to
    ``1e-2`` above the optimum, verified +0.28 %)."""
    P, n, ref = references["mit"]
    r = hinfsyn_lmi(P, n, n)
    objectives = [a.objective for a in r.diagnostics.attempts]
    assert objectives[0] == "margin" and objectives[-1] == "conditioning"
    assert r.diagnostics.options.design_objective == "conditioning"  # what produced the controller
    assert ref * (1 - REF_RTOL) <= hinf_norm(P.lft(r.K)) <= ref * (1 + TARGET_RTOL)


@pytest.mark.lmi_accuracy
@pytest.mark.xfail(strict=True, reason="measured +0.137 % (0.954743 for 0.953438) with the default "
                   "frequency scaling w0 = 0.0265 rad/s; +0.032 % without it: the target is open")
def test_the_lmi_default_is_within_target_on_the_quadruple_tank(references):
    P, n, ref = references["quadruple_tank"]
    r = hinfsyn(P, n, n, method="lmi")
    assert r.verified_gamma <= ref * (1 + TARGET_RTOL)

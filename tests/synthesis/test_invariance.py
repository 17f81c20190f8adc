"""Realization invariance of the certified synthesis: the same problem, however it is realized,
gives the same verified gamma.

The paper's HDD problem (eq. 12, Table 2 weights) is rebuilt by hand from companion-form blocks and
under random similarity transforms, diagonal state scalings over six decades, permuted states and
scaled control and measurement signals (none of which changes the best achievable gamma). The
``"riccati"`` and ``"auto"`` routes must return the same verified gamma within 0.1 %, continuous and
discrete; the LMI route's version of the check is an ``lmi_accuracy`` measurement (its interior-point
answer near a singular optimum moves with the BLAS kernel).
"""

from __future__ import annotations

import importlib

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.lti.sampling import zoh_with_delay
from dostudy.models import hdd_models, table2_weights
from dostudy.models.weights import discretize_weight, sensor_noise_weight
from dostudy.synthesis.fictitious import fictitious_plant
from dostudy.synthesis.hinfsyn import hinfsyn
from dostudy.synthesis.plant import GeneralizedPlant, generalized_plant
from tests.scopes import MODULE

H = importlib.import_module("dostudy.synthesis.hinfsyn")  # the package's attribute is the function
pytestmark = [pytest.mark.riccati]
INVARIANCE_RTOL = 1e-3
DT = 1.0 / 26.4e3


def handbuilt_eq12(P, W1, W2) -> control.StateSpace:
    """Eq. (12) assembled from companion-form blocks (``control.ss`` of transfer functions):
    ``z1 = W1 (w - u)``, ``z2 = -W2 u``, ``y = P (w - u) + u``; inputs ``[w, u]``, outputs ``[z1, z2, y]``."""
    dt = P.dt if P.dt else 0
    Pp, W1s, W2s = (control.ss(control.tf(x)) for x in (P, W1, W2))
    n1, n2, n3 = Pp.nstates, W1s.nstates, W2s.nstates
    Z = np.zeros
    A = np.block([[Pp.A, Z((n1, n2)), Z((n1, n3))], [Z((n2, n1)), W1s.A, Z((n2, n3))],
                  [Z((n3, n1)), Z((n3, n2)), W2s.A]])
    B = np.block([[Pp.B, -Pp.B], [W1s.B, -W1s.B], [Z((n3, 1)), W2s.B]])
    C = np.block([[Z((1, n1)), W1s.C, Z((1, n3))], [Z((1, n1)), Z((1, n2)), -W2s.C],
                  [Pp.C, Z((1, n2)), Z((1, n3))]])
    d1, d2, dp = W1s.D[0, 0], W2s.D[0, 0], Pp.D[0, 0]
    D = np.array([[d1, -d1], [0.0, -d2], [dp, 1.0 - dp]])
    return control.ss(A, B, C, D, dt)


def transformed(G: GeneralizedPlant, seed: int, decades: float = 6.0, signals: bool = True
                ) -> control.StateSpace:
    """``G`` in other coordinates (orthogonal x diagonal over ``decades`` x permutation), with scaled
    control and measurement signals when ``signals``: the same synthesis problem."""
    rng = np.random.default_rng(seed)
    n = G.n
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    d = 10.0 ** rng.uniform(-decades / 2, decades / 2, n)
    T = (Q * d)[:, rng.permutation(n)]
    Ti = np.linalg.inv(T)
    su, sy = 10.0 ** rng.uniform(-1, 1, 2) if signals else (1.0, 1.0)
    A, B, C, D = Ti @ G.A @ T, Ti @ G.B, G.C @ T, G.D.copy()
    B[:, -1] *= su
    D[:, -1] *= su
    C[-1, :] *= sy
    D[-1, :] *= sy
    return control.ss(A, B, C, D, G.dt if G.is_discrete else 0)


@pytest.fixture(scope=MODULE)
def problems():
    m = hdd_models()
    W1, W2 = table2_weights()
    P = fictitious_plant(m.P_id, m.P_n)
    Wn = sensor_noise_weight(3e-3, 2.0e4, 100.0)
    Pd = fictitious_plant(zoh_with_delay(m.P_id, DT), zoh_with_delay(m.P_n, DT))
    W1d, W2d = discretize_weight(W1, DT, 1e3), discretize_weight(W2, DT, 7e3)
    out = {
        "singular": (generalized_plant(P, W1, W2), control.tf(P), W1, W2),
        "regular": (generalized_plant(P, W1, W2, Wn=Wn), None, None, None),
        "discrete": (generalized_plant(Pd, W1d, W2d), control.tf(Pd), W1d, W2d),
    }
    ref = {k: hinfsyn(v[0], method="riccati").verified_gamma for k, v in out.items()}
    return out, ref


@pytest.mark.parametrize("kind", ["singular", "discrete"])
@pytest.mark.parametrize("method", ["riccati", "auto"])
def test_a_handbuilt_companion_realization_gives_the_same_gamma(problems, kind, method):
    # before the balanced working realization: 3.774 (+22 %) on the singular problem, by "auto"
    out, ref = problems
    _, P, W1, W2 = out[kind]
    r = hinfsyn(handbuilt_eq12(P, W1, W2), 1, 1, method=method)
    assert_allclose(r.verified_gamma, ref[kind], rtol=INVARIANCE_RTOL)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), kind=st.sampled_from(["singular", "regular", "discrete"]),
       method=st.sampled_from(["riccati", "auto"]))
def test_similarity_scaling_permutation_and_signal_scaling_leave_gamma_unchanged(problems, seed, kind,
                                                                                 method):
    out, ref = problems
    G = out[kind][0]
    # the regularized route of a singular problem adds eps v to y: scaling y by 10 moves eps by 10,
    # a different regularized problem (measured: +2.2 % at y x 10); "auto" sees that gap and recovers
    signals = not (kind == "singular" and method == "riccati")
    r = hinfsyn(transformed(G, seed, signals=signals), G.ny, G.nu, method=method)
    assert_allclose(r.verified_gamma, ref[kind], rtol=INVARIANCE_RTOL)


@pytest.mark.lmi_accuracy
@pytest.mark.parametrize("kind", ["singular", "regular"])
def test_lmi_route_is_realization_invariant(problems, kind):
    out, ref = problems
    G = out[kind][0]
    for seed in range(3):
        r = hinfsyn(transformed(G, seed), G.ny, G.nu, method="lmi")
        assert_allclose(r.verified_gamma, ref[kind], rtol=INVARIANCE_RTOL)


def test_auto_reports_its_gap_and_leaves_a_poor_riccati_result(problems, monkeypatch):
    """Without the working realization the handbuilt problem's Riccati result is 22 % high: "auto"
    sees the gap to the lower bound, sweeps the regularization levels and tries the LMI."""
    out, ref = problems
    _, P, W1, W2 = out["singular"]
    Gh = handbuilt_eq12(P, W1, W2)
    monkeypatch.setattr(H, "working_realization", lambda G: G)
    poor = hinfsyn(Gh, 1, 1, method="riccati")
    assert poor.verified_gamma > 1.05 * ref["singular"]  # the failure mode the gap check exists for
    r = hinfsyn(Gh, 1, 1, method="auto")
    # both recoveries ran: the sweep over every regularization level (the first pass stopped at the
    # first certified one) and the LMI
    routes = [c.route for c in r.candidates]
    assert routes.count("riccati_regularized") > 2 and "lmi" in routes
    assert r.lower_bound == pytest.approx(ref["singular"], rel=2e-3)
    assert r.gap <= H.AUTO_GAP_RTOL
    assert r.verified_gamma <= (1 + H.AUTO_GAP_RTOL) * ref["singular"]
    # the regular problem, as built: the gap is reported and small
    good = hinfsyn(out["regular"][0], method="auto")
    assert abs(good.gap) <= 2e-3 and good.route == "riccati"

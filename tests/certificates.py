"""Independent certificates for the tests: Theorem 1 and the closed-loop maps from P and Q directly.

Nothing here calls dostudy's interconnections, realizations or norm (``generalized_plant``,
``GeneralizedPlant.lft``, ``closed_loop_maps``, ``servo_loop``, ``hinf_norm``, the frequency
evaluator): the loop of eq. (11) is closed by hand from the state-space data of P and Q, the
maps E = (1 - Q)/(1 - Q + Q P) and U = Q P/(1 - Q + Q P) are evaluated pointwise with numpy
solves, and the weighted peak is found on a dense grid refined by golden-section search.  A
defect in the library's certificate code therefore cannot hide itself here.
"""

from __future__ import annotations

import math

import control
import numpy as np

__all__ = ["ss_data", "response", "q_loop_matrix", "q_loop_poles", "weighted_maps", "weighted_peak"]


def ss_data(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of a SISO model (a transfer function through ``control.tf2ss``)."""
    if isinstance(sys, (int, float)):
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[float(sys)]])
    if not isinstance(sys, control.StateSpace):
        sys = control.tf2ss(sys)
    n = sys.nstates
    return (np.asarray(sys.A, float).reshape(n, n), np.asarray(sys.B, float).reshape(n, 1),
            np.asarray(sys.C, float).reshape(1, n), np.asarray(sys.D, float).reshape(1, 1))


def response(sys, w: np.ndarray) -> np.ndarray:
    """``sys(j w)`` by one dense solve per frequency (a transfer function by ``numpy.polyval``)."""
    w = np.asarray(w, dtype=float)
    if isinstance(sys, control.TransferFunction):
        num, den = (np.asarray(x[0][0], float) for x in control.tfdata(sys))
        s = 1j * w
        return np.polyval(num, s) / np.polyval(den, s)
    A, B, C, D = ss_data(sys)
    if A.shape[0] == 0:
        return np.full(w.shape, D[0, 0], dtype=complex)
    out = np.empty(w.shape, dtype=complex)
    eye = np.eye(A.shape[0])
    for k, wk in enumerate(w):
        out[k] = (C @ np.linalg.solve(1j * wk * eye - A, B))[0, 0] + D[0, 0]
    return out


def q_loop_matrix(P, Q) -> np.ndarray:
    """State matrix of the loop of eq. (11): ``u_Q = Q y``, ``y = P (w - u_Q) + u_Q`` (``w = 0``).

    With ``P = (Ap, Bp, Cp, Dp)`` and ``Q = (Aq, Bq, Cq, Dq)``:
    ``y = Cp xp + (1 - Dp) u_Q`` and ``u_Q = Cq xq + Dq y`` give
    ``u_Q = (Cq xq + Dq Cp xp) / (1 - Dq (1 - Dp))``.
    """
    Ap, Bp, Cp, Dp = ss_data(P)
    Aq, Bq, Cq, Dq = ss_data(Q)
    dp, dq = Dp[0, 0], Dq[0, 0]
    den = 1.0 - dq * (1.0 - dp)
    if abs(den) < 1e-12:
        raise ValueError("the Q loop is not well posed: 1 - Dq (1 - Dp) = 0")
    # u_Q = kp xp + kq xq
    kp = dq * Cp / den
    kq = Cq / den
    # y = Cp xp + (1 - Dp) u_Q
    yp = Cp + (1.0 - dp) * kp
    yq = (1.0 - dp) * kq
    # xp' = Ap xp + Bp (w - u_Q);  xq' = Aq xq + Bq y
    top = np.hstack([Ap - Bp @ kp, -Bp @ kq])
    bot = np.hstack([Bq @ yp, Aq + Bq @ yq])
    return np.vstack([top, bot])


def q_loop_poles(P, Q) -> np.ndarray:
    """Poles of the loop of eq. (11) (every state of P and Q) [rad/s]."""
    M = q_loop_matrix(P, Q)
    return np.linalg.eigvals(M) if M.size else np.array([], dtype=complex)


def weighted_maps(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``E = (1 - Q)/(1 - Q + Q P)`` and ``U = Q P/(1 - Q + Q P)`` from pointwise responses."""
    d = 1.0 - q + q * p
    return (1.0 - q) / d, q * p / d


def weighted_peak(P_of_w, Q, W1, W2, w_min: float, w_max: float, n: int = 4000) -> tuple[float, float]:
    """``sup_w sqrt(|W1 E|^2 + |W2 U|^2)`` and where [rad/s]: the norm eq. (12) bounds by gamma.

    ``P_of_w`` maps an array of frequencies [rad/s] to ``P(j w)`` (so P can be evaluated from the
    models it is defined by, e.g. ``P_id/P_n``).  A dense log grid, then golden-section
    refinement around the five largest local maxima.
    """
    def z(w):
        w = np.atleast_1d(np.asarray(w, dtype=float))
        e, u = weighted_maps(P_of_w(w), response(Q, w))
        return np.sqrt(np.abs(response(W1, w) * e) ** 2 + np.abs(response(W2, w) * u) ** 2)

    w = np.geomspace(w_min, w_max, n)
    v = z(w)
    peaks = [i for i in range(1, n - 1) if v[i] >= v[i - 1] and v[i] >= v[i + 1]]
    peaks = sorted(peaks, key=lambda i: -v[i])[:5] or [int(np.argmax(v))]
    best, w_best = float(np.max(v)), float(w[int(np.argmax(v))])
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for i in peaks:
        a, b = math.log(w[max(i - 1, 0)]), math.log(w[min(i + 1, n - 1)])
        for _ in range(80):
            c, d = b - g * (b - a), a + g * (b - a)
            if z(math.exp(c))[0] > z(math.exp(d))[0]:
                b = d
            else:
                a = c
        x = 0.5 * (a + b)
        val = float(z(math.exp(x))[0])
        if val > best:
            best, w_best = val, math.exp(x)
    return best, w_best

"""The DO as an add-on to a fixed outer controller: a Youla parametrization around that controller.

Setting (negative feedback, SISO, one time base, ``s`` or ``z``)::

    PES = y + d                      measured output (d: every output-side disturbance)
    y   = G u                        plant, u its input (an input-side disturbance enters G's
                                     other inputs and appears at y like d)
    u   = K0 e + Q r,   e = -PES     the fixed outer controller K0 plus the add-on
    r   = M~ PES - N~ u              the residual of an observer of the nominal model G0

``G0 = M~^-1 N~`` is the left coprime factorization of the nominal model given by an observer
gain ``L`` with ``A - L C`` stable: ``M~ = I - C (xI - A + L C)^-1 L`` and
``N~ = C (xI - A + L C)^-1 (B - L D) + D``, both stable (``x`` is ``s`` or ``z``).  On the
nominal plant the residual sees only the disturbance, ``r = M~ (PES - G0 u) = M~ w``, so the
add-on is a stable feed-forward of it: every stable ``Q`` keeps the nominal loop internally
stable, ``Q = 0`` is the outer loop alone, and the nominal closed-loop maps are affine in ``Q``::

    PES = S0 (1 + Q N~) w,    S0 = 1 / (1 + K0 G0)

(``w``: the output-side sum of every disturbance of the open loop).  These are all the
controllers that stabilize ``G0`` (the Youla parametrization centred at ``K0``, in the
observer form: Tay, Mareels and Moore 1997; Zhou, Doyle and Glover 1996, ch. 12).  A
perturbed plant ``G`` closes one more loop: an input ``v`` added to ``u`` reaches the residual as
``H v`` with

    H = M~ (G - G0) S,     S = 1 / (1 + K0 G),

stable whenever ``K0`` stabilizes ``G``; the loop with the add-on is then internally stable iff
the positive-feedback loop of the stable ``Q`` and ``H`` is, and its output map is
``S (1 + Q N~) / (1 - Q H)`` (:meth:`AddOnParametrization.perturbed_sensitivity`).

The controller from ``e`` to ``u`` is ``K = (K0 - Q M~) / (1 + Q N~)``; the add-on alone, in
the DO convention of the export (input the plant output ``y``, output ``d_hat`` subtracted from
the plant input), is ``C_DO = K - K0``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg as sla

from ..errors import InvalidParameterError, ModelError, NotStabilizableError
from ..lti.convert import as_ss, check_time_bases, finite_ss_matrices, is_discrete, time_base
from ..lti.sections import unit_circle_response

__all__ = ["AddOnParametrization", "kalman_observer_gain", "addon_parametrization", "frequency_points"]


def frequency_points(f_hz, dt: float) -> np.ndarray:
    """``e^{j 2 pi f dt}`` (discrete, ``dt > 0`` [s]) or ``j 2 pi f`` (``dt = 0``) at ``f`` [Hz]."""
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    w = 2.0 * np.pi * f
    return np.exp(1j * w * dt) if dt > 0 else 1j * w


def _stable(A: np.ndarray, discrete: bool) -> bool:
    if A.shape[0] == 0:
        return True
    lam = np.linalg.eigvals(A)
    return bool(np.all(np.abs(lam) < 1.0)) if discrete else bool(np.all(lam.real < 0.0))


def kalman_observer_gain(plant: control.StateSpace, process_input, noise_std: float) -> np.ndarray:
    """Steady-state Kalman gain ``L`` of ``plant`` (``A - L C`` stable) [-].

    Parameters
    ----------
    plant : control.StateSpace
        SISO model (continuous or discrete); any realization of the nominal model, e.g. one
        augmented with the states of an output-disturbance model (uncontrollable from ``u``,
        stable): the observer then estimates the disturbance too and its residual is white on
        the nominal plant.
    process_input : array_like
        ``B_w``, shape ``(n, k)``: unit-variance white process noise enters as ``B_w w`` (the
        standard deviations are folded into ``B_w``).
    noise_std : float
        Standard deviation of the white output noise.

    Raises
    ------
    NotStabilizableError
        The Riccati equation has no stabilizing solution (e.g. an unstable mode invisible at the output).
    """
    A, _, C, _ = finite_ss_matrices(plant, "plant")
    n = A.shape[0]
    Bw = np.asarray(process_input, dtype=float).reshape(n, -1)
    if not noise_std > 0:
        raise InvalidParameterError(f"noise_std must be > 0, got {noise_std!r}")
    W = Bw @ Bw.T
    # a small multiple of the identity excites every mode: the Riccati equation then has a
    # stabilizing solution for any detectable plant, whatever B_w misses
    W = W + 1e-12 * max(float(np.trace(W)), 1e-300) / max(n, 1) * np.eye(n)
    V = np.array([[noise_std**2]])
    discrete = is_discrete(plant)
    try:
        if discrete:
            P = sla.solve_discrete_are(A.T, C.T, W, V)
            L = A @ P @ C.T @ np.linalg.inv(C @ P @ C.T + V)
        else:
            P = sla.solve_continuous_are(A.T, C.T, W, V)
            L = P @ C.T @ np.linalg.inv(V)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NotStabilizableError(
            f"no Kalman gain for this plant: {exc}; check that every unstable "
            "mode of the nominal model is observable"
        ) from exc
    if not _stable(A - L @ C, discrete):
        raise NotStabilizableError(
            "the Kalman gain does not stabilize A - L C: an unstable mode is "
            "unobservable from the output; the add-on cannot be parametrized"
        )
    return L


@dataclass(frozen=True, eq=False)
class AddOnParametrization:
    """All controllers ``K(Q)`` that stabilize ``plant``, centred at the fixed ``outer`` (module docstring).

    Attributes
    ----------
    plant : control.StateSpace
        Nominal model ``G0`` (SISO), input ``u``, output ``y``.
    outer : control.StateSpace
        ``K0`` from ``e = -PES`` to ``u``, stabilizing ``G0``.
    observer_gain : numpy.ndarray
        ``L``, shape ``(n, 1)``, ``A - L C`` stable.
    dt : float
        Common sample time [s] (0: continuous).
    """

    plant: control.StateSpace
    outer: control.StateSpace
    observer_gain: np.ndarray
    dt: float
    #: ``(M~, N~, K0, G0)`` on the last few point sets (the design and the certificate evaluate
    #: every case's maps on one grid: the nominal responses are computed once per grid, not per case)
    _responses: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    # -- the factors ------------------------------------------------------------------------------
    def _nominal_responses(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=complex)
        key = (x.shape, hashlib.sha1(np.ascontiguousarray(x).tobytes()).digest())
        hit = self._responses.get(key)
        if hit is None:
            Ao, Bo, C, D, L = self._observer()
            A, B, Cp, Dp = finite_ss_matrices(self.plant, "plant")
            hit = (
                unit_circle_response(Ao, -L, C, np.eye(1), x),
                unit_circle_response(Ao, Bo, C, D, x),
                unit_circle_response(*finite_ss_matrices(self.outer, "outer"), x),
                unit_circle_response(A, B[:, :1], Cp[:1], Dp[:1, :1], x),
            )
            for a in hit:
                a.setflags(write=False)
            while len(self._responses) >= 4:
                self._responses.pop(next(iter(self._responses)))
            self._responses[key] = hit
        return hit

    def _observer(self):
        A, B, C, D = finite_ss_matrices(self.plant, "plant")
        L = self.observer_gain
        return A - L @ C, B - L @ D, C, D, L

    def coprime_factors(self) -> tuple[control.StateSpace, control.StateSpace]:
        """``(M~, N~)``: stable, ``M~ G0 = N~``."""
        Ao, Bo, C, D, L = self._observer()
        M = control.ss(Ao, -L, C, np.eye(1), self.dt)
        N = control.ss(Ao, Bo, C, D, self.dt)
        return M, N

    def factor_responses(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``M~(x)``, ``N~(x)`` at the complex points ``x`` (``z`` or ``s``)."""
        M, N, _, _ = self._nominal_responses(x)
        return M, N

    def outer_response(self, x) -> np.ndarray:
        """``K0(x)``."""
        return self._nominal_responses(x)[2]

    def plant_response(self, x, plant=None) -> np.ndarray:
        """``G(x)`` of ``plant`` (default the nominal model; first input and output)."""
        if plant is None:
            return self._nominal_responses(x)[3]
        A, B, C, D = finite_ss_matrices(as_ss(plant, "plant", allow_discrete=True), "plant")
        return unit_circle_response(A, B[:, :1], C[:1], D[:1, :1], x)

    # -- closed-loop maps -------------------------------------------------------------------------
    def nominal_sensitivity(self, x, q) -> np.ndarray:
        """``S0 (1 + Q N~)`` at ``x`` for the values ``q = Q(x)`` [-] (affine in ``q``)."""
        _, N = self.factor_responses(x)
        S0 = 1.0 / (1.0 + self.outer_response(x) * self.plant_response(x))
        return S0 * (1.0 + np.asarray(q) * N)

    def perturbation_response(self, x, plant_response: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(H, S)`` of a plant with response ``G(x)``: ``H = M~ (G - G0) S``, ``S = 1/(1 + K0 G)``."""
        G = np.asarray(plant_response, dtype=complex)
        M, _ = self.factor_responses(x)
        S = 1.0 / (1.0 + self.outer_response(x) * G)
        return M * (G - self.plant_response(x)) * S, S

    def perturbed_sensitivity(self, x, q, plant_response: np.ndarray) -> np.ndarray:
        """``S (1 + Q N~) / (1 - Q H)``: the output map of the loop with the add-on on plant ``G``."""
        H, S = self.perturbation_response(x, plant_response)
        _, N = self.factor_responses(x)
        q = np.asarray(q)
        return S * (1.0 + q * N) / (1.0 - q * H)

    # -- realization ------------------------------------------------------------------------------
    def _check_q(self, Q) -> control.StateSpace:
        Qs = as_ss(Q, "Q", siso=True, allow_discrete=True)
        check_time_bases(Q=Qs, plant=self.plant)
        if not _stable(np.asarray(Qs.A, dtype=float), self.dt > 0):
            raise ModelError(
                "Q must be stable: the parametrization covers exactly the stable Q "
                "(an unstable Q gives an internally unstable loop)"
            )
        return Qs

    def controller(self, Q) -> control.StateSpace:
        """``K(Q)`` from ``e = -PES`` to ``u`` (state ``[x_observer; x_Q; x_K0]``), not reduced.

        ``Q = 0`` returns a realization of ``K0`` (with the observer's states uncontrollable).
        """
        Qs = self._check_q(Q)
        Ao, Bo, C, D, L = self._observer()
        Aq, Bq, Cq, Dq = finite_ss_matrices(Qs, "Q")
        Ak, Bk, Ck, Dk = finite_ss_matrices(self.outer, "outer")
        no, nq, nk = Ao.shape[0], Aq.shape[0], Ak.shape[0]
        # inputs: y (= PES); u = -K0 y + Q r, r = y - C xo - D u; solve the algebraic part for u
        # u = ( Ck xk - Dk y + Cq xq + Dq (y - C xo) ) / (1 + Dq D)   (K0 acts on e = -y)
        den = 1.0 + float(Dq[0, 0] * D[0, 0])
        if abs(den) < 1e-12:
            raise ModelError(
                "1 + Q(inf) G0(inf) = 0: the add-on loop is ill-posed; give Q without feed-through"
            )
        Ku_x = np.hstack([-Dq @ C, Cq, Ck]) / den  # u = Ku_x x + Ku_y y
        Ku_y = (Dq - Dk) / den
        # r = y - C xo - D u
        Rx = np.hstack([-C, np.zeros((1, nq + nk))]) - D @ Ku_x
        Ry = np.eye(1) - D @ Ku_y
        Ax = sla.block_diag(Ao, Aq, Ak)
        Bx_u = np.vstack([Bo, np.zeros((nq + nk, 1))])
        Bx_y = np.vstack([L, np.zeros((nq, 1)), -Bk])  # e = -y feeds K0
        Bx_r = np.vstack([np.zeros((no, 1)), Bq, np.zeros((nk, 1))])
        A = Ax + Bx_u @ Ku_x + Bx_r @ Rx
        By = Bx_y + Bx_u @ Ku_y + Bx_r @ Ry
        # from e = -y: flip the input sign
        return control.ss(A, -By, Ku_x, -Ku_y, self.dt)

    def add_on(self, Q) -> control.StateSpace:
        """``C_DO = K(Q) - K0`` (same input ``e``), not reduced; see :meth:`controller`."""
        return control.ss(control.parallel(self.controller(Q), -control.ss(self.outer)))


def addon_parametrization(
    plant, outer, *, observer_gain=None, process_input=None, noise_std: float = 1.0
) -> AddOnParametrization:
    """Validate the models and build :class:`AddOnParametrization`.

    Parameters
    ----------
    plant : control.StateSpace or TransferFunction
        Nominal model ``G0``, SISO.
    outer : control.StateSpace or TransferFunction
        ``K0``, SISO, same time base; must stabilize ``G0``.
    observer_gain : array_like, optional
        ``L`` with ``A - L C`` stable; default :func:`kalman_observer_gain` with ``process_input``
        (default ``B``: unit process noise at the plant input) and ``noise_std``.

    Raises
    ------
    TimeBaseError
        The models have different time bases.
    NotStabilizableError
        ``K0`` does not stabilize ``G0`` (then no add-on can be centred at it) or ``L`` is not stabilizing.
    """
    G0 = as_ss(plant, "plant", siso=True, allow_discrete=True)
    K0 = as_ss(outer, "outer", siso=True, allow_discrete=True)
    check_time_bases(plant=G0, outer=K0)
    discrete = is_discrete(G0)
    A, B, C, D = finite_ss_matrices(G0, "plant")
    L = (
        kalman_observer_gain(G0, B if process_input is None else process_input, noise_std)
        if observer_gain is None
        else np.asarray(observer_gain, dtype=float).reshape(A.shape[0], 1)
    )
    if not _stable(A - L @ C, discrete):
        raise NotStabilizableError("observer_gain does not make A - L C stable")
    cl = control.feedback(control.series(K0, G0), 1)
    if not _stable(np.asarray(control.ss(cl).A, dtype=float), discrete):
        raise NotStabilizableError(
            "the outer controller does not stabilize the nominal plant; the add-on is "
            "centred at a stabilizing controller: fix K0 first"
        )
    return AddOnParametrization(G0, K0, L, time_base(G0))

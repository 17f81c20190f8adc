"""The track-following loop of ``SimTrackFollowing.mdl``, lifted to one closed loop at ``Ts`` (sec. 5).

Wiring (``data/nss_hdd_benchmark.md`` sec. 5; ``M = Ts/Tu = 2`` fast steps per PES sample)::

    e[k] = -PES[k]                                          (Sum "|+-", reference 0)
    u_s  = K_s(z) e            slow controller at Ts         (the PID; later PID + DO)
    u_h[n] = u_s[floor(n/M)]   ZOH up-sampling to Tu
    u_f  = K_f(z_f) u_h        fast controller at Tu         (the notch chain)
    v[n] = g (u_f[n] + f[n])   loop gain g times control AND force disturbance f [A]
    y_f  = P_d(z_f) v          plant, exact ZOH at Tu with the input delay Td (zoh_with_delay)
    y[k] = y_f[M k]            every M-th plant output sample
    PES[k] = y[k] + flutter[k] + noise[k] + rro[k]       [track]

Sign convention: both controllers act on ``e = -PES`` through ``u_s``; the loop is ordinary
negative feedback with the open loop ``L(z) = K_s(z) G(z)`` at ``Ts``, ``G`` the lifted map
from the held ``u_s`` [A] to ``y`` [track], and ``PES = S d`` with ``S = 1/(1 + L)`` for any
output-side disturbance ``d``.  A disturbance observer ``C_DO(z)`` at ``Ts`` that acts on the
PES in parallel with the PID enters as ``K_s = PID + C_DO`` (give the sum, e.g.
``control.parallel(pid, c_do)``); any SISO discrete model at ``Ts`` from ``e`` to ``u_s`` is
accepted.

Lifting: over one PES period the fast part (``K_f``, loop gain, ``P_d``; state ``x``) sees
a held ``u_s`` and the ``M`` force samples ``f[Mk], ..., f[Mk+M-1]``, so with the fast model
``x+ = A x + B_u u + B_f f``, ``y = C x + D_u u + D_f f``::

    x[k+1] = A^M x[k] + (sum_i A^i) B_u u_s[k] + sum_j A^(M-1-j) B_f f[Mk+j]
    y[k]   = C x[k] + D_u u_s[k] + D_f f[Mk]

an exact single-rate LTI at ``Ts`` with ``1 + M`` inputs.  Closing ``K_s`` around it gives one
closed loop per case with inputs ``[d, f_0, ..., f_{M-1}]`` and outputs ``[PES, u_s]``; its
eigenvalues are those of every state (fast controller, plant, delay state, slow controller),
so hidden modes are included (``|lambda^M| < 1`` iff ``|lambda| < 1``).

The PES is simulated in the closed loop's modal coordinates (one complex first-order
:func:`scipy.signal.lfilter` per eigenvalue, conjugates paired), checked at build time against
the plain state recursion (which runs instead when the check fails);
:func:`simulate_multirate_direct` is the sample-by-sample reference that proves the wiring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import control
import numpy as np
from scipy import signal

from ...errors import IllPosedError, InvalidParameterError, ModelError, SimulationError, TimeBaseError
from ...lti.convert import is_discrete
from ...lti.sampling import zoh_with_delay
from ...lti.sections import unit_circle_response
from ...validation import check_positive

__all__ = [
    "StateSpaceArrays",
    "ModalResponse",
    "discrete_siso",
    "fast_path",
    "lift",
    "CaseLoop",
    "build_case_loop",
    "simulate_pes",
    "simulate_multirate_direct",
]

#: Build-time accuracy required of the modal simulation against the plain recursion (relative to peak).
MODAL_CHECK_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class StateSpaceArrays:
    """``x+ = A x + B u``, ``y = C x + D u`` at sample time ``dt`` [s] (plain arrays)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    def response(self, z: np.ndarray, input_index: int = 0) -> np.ndarray:
        """``C (z I - A)^-1 B + D`` for output 0 and input ``input_index`` at the complex points ``z``.

        One linear solve per point (the reference evaluation; see :class:`ModalResponse`).
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        j = slice(input_index, input_index + 1)
        return unit_circle_response(self.A, self.B[:, j], self.C[:1], self.D[:1, j], z)


class ModalResponse:
    """Fast SISO frequency response ``sum_i r_i / (z - lambda_i) + d`` from the eigen-decomposition.

    Checked at build time against :meth:`StateSpaceArrays.response` on 32 unit-circle points
    (relative to the peak); when the eigenvectors are too ill-conditioned for ``rtol`` the
    linear-solve evaluation is used instead (slower, exact).
    """

    def __init__(self, sys: StateSpaceArrays, input_index: int = 0, rtol: float = 1e-9) -> None:
        self.sys, self.input_index = sys, input_index
        self.d = complex(sys.D[0, input_index])
        self.modal = False
        if sys.n == 0:
            return
        lam, V = np.linalg.eig(sys.A)
        try:
            self.lam = lam
            self.res = (sys.C[0] @ V) * np.linalg.solve(V, sys.B[:, input_index])
        except np.linalg.LinAlgError:
            return
        z = np.exp(1j * np.linspace(1e-3, math.pi, 32))
        ref = sys.response(z, input_index)
        self.modal = True
        err = np.max(np.abs(self(z) - ref)) / max(float(np.max(np.abs(ref))), 1e-300)
        self.modal = bool(err <= rtol)

    def __call__(self, z) -> np.ndarray:
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        if not self.modal:
            return self.sys.response(z, self.input_index)
        return (1.0 / (z[:, None] - self.lam[None, :])) @ self.res + self.d


def discrete_siso(sys, dt: float, name: str) -> StateSpaceArrays:
    """Arrays of a SISO discrete model whose sample time is ``dt`` [s].

    Raises
    ------
    ModelError
        Not an LTI model or not SISO.
    TimeBaseError
        Continuous, or sampled at another period (both named).
    """
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ModelError(f"{name} must be a control.StateSpace or TransferFunction, got {type(sys).__name__}")
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ModelError(f"{name} must be SISO, got {sys.noutputs} outputs x {sys.ninputs} inputs")
    if not is_discrete(sys) or sys.dt is True or not math.isclose(float(sys.dt), dt, rel_tol=1e-9):
        raise TimeBaseError(
            f"{name} must be discrete with dt = {dt!r} s, got dt = {sys.dt!r}; sample it at {dt!r} s")
    ss = control.ss(sys) if isinstance(sys, control.TransferFunction) else sys
    arrs = [np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D)]
    n = ss.nstates
    A = arrs[0].reshape(n, n)
    B = arrs[1].reshape(n, 1)
    C = arrs[2].reshape(1, n)
    D = arrs[3].reshape(1, 1)
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise ModelError(f"{name} has NaN/inf entries")
    return StateSpaceArrays(A, B, C, D, float(dt))


def fast_path(plant_fast: StateSpaceArrays, fast_controller: StateSpaceArrays, loop_gain: float
              ) -> StateSpaceArrays:
    """The Tu-rate part ``u_h, f -> y_f``: ``y_f = P_d g (K_f u_h + f)``; inputs ``[u_h, f]``.

    State ``[x_K; x_P]`` (fast controller, then plant with its delay state).
    """
    Ak, Bk, Ck, Dk = fast_controller.A, fast_controller.B, fast_controller.C, fast_controller.D
    Ap, Bp, Cp, Dp = plant_fast.A, plant_fast.B, plant_fast.C, plant_fast.D
    g = loop_gain
    nk, npl = Ak.shape[0], Ap.shape[0]
    A = np.block([[Ak, np.zeros((nk, npl))], [g * Bp @ Ck, Ap]])
    B = np.block([[Bk, np.zeros((nk, 1))], [g * Bp @ Dk, g * Bp]])
    C = np.hstack([g * Dp @ Ck, Cp])
    D = np.hstack([g * Dp @ Dk, g * Dp])
    return StateSpaceArrays(A, B, C, D, plant_fast.dt)


def lift(fast: StateSpaceArrays, ratio: int) -> StateSpaceArrays:
    """Lift a fast model with inputs ``[u_h, f]`` over ``ratio`` steps (``u_h`` held).

    Returns the model at ``ratio * fast.dt`` with inputs ``[u_s, f_0, ..., f_{ratio-1}]``
    (``f_j = f[ratio k + j]``) and the output at the slow instant (module docstring).
    """
    A, bu, bf = fast.A, fast.B[:, :1], fast.B[:, 1:2]
    n = A.shape[0]
    powers = [np.eye(n)]
    for _ in range(ratio):
        powers.append(A @ powers[-1])
    Bu = sum(powers[i] for i in range(ratio)) @ bu
    Bf = np.hstack([powers[ratio - 1 - j] @ bf for j in range(ratio)])
    D = np.hstack([fast.D[:, :1], fast.D[:, 1:2], np.zeros((1, ratio - 1))])
    return StateSpaceArrays(powers[ratio], np.hstack([Bu, Bf]), fast.C.copy(), D, ratio * fast.dt)


@dataclass(frozen=True, eq=False)
class CaseLoop:
    """One case (plant, loop gain, controllers) as a single-rate closed loop at ``Ts``.

    Attributes
    ----------
    sample_time : float
        ``Ts`` [s].
    ratio : int
        Fast steps per PES sample ``M = Ts/Tu``.
    loop_gain : float
        ``1 + DeltaKp`` [-].
    lifted : StateSpaceArrays
        Lifted plant path, inputs ``[u_s, f_0, .., f_{M-1}]`` [A], output ``y`` [track].
    slow_controller : StateSpaceArrays
        ``K_s`` at ``Ts``, ``e = -PES`` [track] -> ``u_s`` [A].
    closed_loop : StateSpaceArrays
        Inputs ``[d, f_0, .., f_{M-1}]`` (``d`` [track] at the PES, ``f`` [A]), outputs
        ``[PES, u_s]``; state ``[x_lifted; x_slow]``.
    """

    sample_time: float
    ratio: int
    loop_gain: float
    lifted: StateSpaceArrays
    slow_controller: StateSpaceArrays
    closed_loop: StateSpaceArrays

    @property
    def poles(self) -> np.ndarray:
        """Every closed-loop eigenvalue (hidden modes included) [-], z-plane at ``Ts``."""
        return np.linalg.eigvals(self.closed_loop.A)

    @property
    def spectral_radius(self) -> float:
        """``max |z|`` of :attr:`poles` [-]."""
        return float(np.max(np.abs(self.poles), initial=0.0))

    @property
    def stable(self) -> bool:
        """All closed-loop eigenvalues strictly inside the unit circle."""
        return self.spectral_radius < 1.0

    @cached_property
    def _open_loop_factors(self) -> tuple[ModalResponse, ModalResponse]:
        return ModalResponse(self.slow_controller), ModalResponse(self.lifted, 0)

    def open_loop(self, z: np.ndarray) -> np.ndarray:
        """``L(z) = K_s(z) G(z)`` at the complex points ``z`` (negative feedback) [-]."""
        k, g = self._open_loop_factors
        return k(z) * g(z)


def build_case_loop(plant, *, sample_time: float, input_sample_time: float, input_delay: float,
                    loop_gain: float, slow_controller, fast_controller) -> CaseLoop:
    """The lifted closed loop of one case (module docstring).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant without the delay, input [A], output [track] (``NSSPlants.P_pert[i]``).
    sample_time, input_sample_time : float
        ``Ts``, ``Tu`` [s]; ``Ts/Tu`` must be an integer.
    input_delay : float
        ``Td`` [s].
    loop_gain : float
        ``1 + DeltaKp`` [-], ``> 0``.
    slow_controller : control.StateSpace or TransferFunction
        SISO, discrete at ``Ts``: ``e = -PES`` -> ``u_s``.
    fast_controller : control.StateSpace or TransferFunction
        SISO, discrete at ``Tu``: held ``u_s`` -> control current [A].

    Raises
    ------
    InvalidParameterError
        Bad sample times or loop gain.
    ModelError, TimeBaseError
        A controller is not SISO or not sampled at its period.
    IllPosedError
        ``1 + D_G D_Ks = 0`` (an algebraic loop without a solution).
    """
    ts = check_positive("sample_time", sample_time)
    tu = check_positive("input_sample_time", input_sample_time)
    g = check_positive("loop_gain", loop_gain)
    ratio = round(ts / tu)
    if ratio < 1 or abs(ts / tu - ratio) > 1e-9:
        raise InvalidParameterError(f"sample_time / input_sample_time = {ts / tu!r} must be an integer >= 1")
    pd = zoh_with_delay(plant, tu, input_delay)
    plant_fast = StateSpaceArrays(*(np.asarray(m, dtype=float) for m in (pd.A, pd.B, pd.C, pd.D)), tu)
    kf = discrete_siso(fast_controller, tu, "fast_controller")
    ks = discrete_siso(slow_controller, ts, "slow_controller")
    lifted = lift(fast_path(plant_fast, kf, g), ratio)
    return CaseLoop(ts, ratio, g, lifted, ks, _close(lifted, ks))


def _close(G: StateSpaceArrays, K: StateSpaceArrays) -> StateSpaceArrays:
    """Close ``u = K(-PES)`` around ``PES = G [u; f] + d``; inputs ``[d; f]``, outputs ``[PES; u]``."""
    nf = G.B.shape[1] - 1
    Cg, Du, Df = G.C, G.D[0, 0], G.D[:, 1:]
    den = 1.0 + Du * K.D[0, 0]
    if abs(den) < 1e-12:
        raise IllPosedError("1 + G(inf) K_s(inf) = 0: the loop has no solution; change the feed-through")
    alpha = 1.0 / den
    ng, nk = G.n, K.n
    Cy = alpha * np.hstack([Cg, Du * K.C])
    Dy = alpha * np.hstack([np.ones((1, 1)), Df])
    Cu = np.hstack([np.zeros((1, ng)), K.C]) - K.D @ Cy
    Du_w = -K.D @ Dy
    Bg_u, Bg_f = G.B[:, :1], G.B[:, 1:]
    A = np.block([[G.A, np.zeros((ng, nk))], [np.zeros((nk, ng)), K.A]])
    A = A + np.vstack([Bg_u, np.zeros((nk, 1))]) @ Cu - np.vstack([np.zeros((ng, 1)), K.B]) @ Cy
    B = np.block([[np.zeros((ng, 1)), Bg_f], [np.zeros((nk, 1 + nf))]])
    B = B + np.vstack([Bg_u, np.zeros((nk, 1))]) @ Du_w - np.vstack([np.zeros((ng, 1)), K.B]) @ Dy
    return StateSpaceArrays(A, B, np.vstack([Cy, Cu]), np.vstack([Dy, Du_w]), G.dt)


def _recursion(A, B, C, D, W: np.ndarray) -> np.ndarray:
    """Plain ``x+ = A x + B w``, ``y = C x + D w`` (zero initial state); ``W`` is (inputs, N)."""
    x = np.zeros(A.shape[0])
    out = np.empty((C.shape[0], W.shape[1]))
    for k in range(W.shape[1]):
        out[:, k] = C @ x + D @ W[:, k]
        x = A @ x + B @ W[:, k]
    return out


def _modal_run(lam, Bm, Cm, weight, D, W) -> np.ndarray:
    y = D @ W
    for i in range(lam.size):
        drive = Bm[i] @ W
        zi = signal.lfilter([0.0, 1.0], [1.0, -lam[i]], drive)
        y += weight[i] * np.real(np.outer(Cm[:, i], zi))
    return y


def simulate_pes(case: CaseLoop, output_disturbance: np.ndarray, force: np.ndarray, *,
                 outputs: str = "pes") -> np.ndarray:
    """PES [track] (or ``[PES; u_s]``) of one case from the disturbances, zero initial state.

    Parameters
    ----------
    case : CaseLoop
    output_disturbance : numpy.ndarray
        ``d[k] = flutter + noise + rro`` at ``Ts`` [track], ``N`` samples.
    force : numpy.ndarray
        Force at ``Tu`` [A], ``M N`` samples.
    outputs : {"pes", "both"}
        ``"pes"``: the PES, shape ``(N,)``; ``"both"``: shape ``(2, N)``, rows PES [track] and the
        slow command ``u_s`` [A].

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    InvalidParameterError
        Lengths do not match.
    SimulationError
        The closed loop is unstable.

    Notes
    -----
    The modal form is used when it reproduces the plain recursion's first 400 impulse-response
    samples to :data:`MODAL_CHECK_RTOL`; otherwise (ill-conditioned eigenvectors) the plain
    state recursion runs instead.
    """
    d = np.asarray(output_disturbance, dtype=float)
    f = np.asarray(force, dtype=float)
    if d.ndim != 1 or f.ndim != 1 or f.size != case.ratio * d.size:
        raise InvalidParameterError(
            f"force must have ratio x len(output_disturbance) = {case.ratio} x {d.size} samples, "
            f"got {f.size}")
    if outputs not in ("pes", "both"):
        raise InvalidParameterError(f"outputs must be 'pes' or 'both', got {outputs!r}")
    if not case.stable:
        raise SimulationError(f"closed loop is unstable (spectral radius {case.spectral_radius:.6f}); "
                              "its PES diverges: evaluate stability first")
    W = np.vstack([d[None, :], f.reshape(-1, case.ratio).T])
    cl = case.closed_loop
    rows = slice(0, 1) if outputs == "pes" else slice(0, 2)
    C, D = cl.C[rows], cl.D[rows]
    lam, V = np.linalg.eig(cl.A)
    Bm = np.linalg.solve(V, cl.B)
    Cm = C @ V
    # one of each conjugate pair, counted twice; real eigenvalues once
    keep = lam.imag >= 0
    weight = np.where(np.abs(lam.imag) > 0, 2.0, 1.0)[keep]
    lam_k, Bm_k, Cm_k = lam[keep], Bm[keep], Cm[:, keep]
    n_chk = min(400, d.size)
    imp = np.zeros((W.shape[0], n_chk))
    imp[:, 0] = 1.0
    ref = _recursion(cl.A, cl.B, C, D, imp)
    got = _modal_run(lam_k, Bm_k, Cm_k, weight, D, imp)
    err = float(np.max(np.abs(got - ref)) / max(float(np.max(np.abs(ref))), 1e-300))
    if not err <= MODAL_CHECK_RTOL:
        # nearly repeated eigenvalues (e.g. an observer-based DO whose error dynamics sit next to
        # the loop's own modes): the plain recursion, slower (about 2 s per 220 000 samples) but exact
        y = _recursion(cl.A, cl.B, C, D, W)
        return y[0] if outputs == "pes" else y
    y = _modal_run(lam_k, Bm_k, Cm_k, weight, D, W)
    return y[0] if outputs == "pes" else y


def simulate_multirate_direct(plant, *, sample_time: float, input_sample_time: float, input_delay: float,
                              loop_gain: float, slow_controller, fast_controller,
                              output_disturbance: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The Simulink wiring stepped sample by sample at ``Tu`` (reference; slow, no lifting).

    Each block keeps its own state: ``K_s`` updates at every ``M``-th fast step, its output is
    held for ``M`` steps, ``K_f`` and the plant ``P_d = zoh_with_delay(plant, Tu, Td)`` update
    at every fast step, the PES is formed from the plant output at the slow instants.

    Returns
    -------
    numpy.ndarray
        PES [track], one value per PES sample.

    Raises
    ------
    ModelError
        The sampled plant has a feed-through (the PES would need the current control input).
    """
    tu = check_positive("input_sample_time", input_sample_time)
    ratio = round(check_positive("sample_time", sample_time) / tu)
    pd = zoh_with_delay(plant, tu, input_delay)
    Ap, Bp, Cp, Dp = (np.asarray(m, dtype=float) for m in (pd.A, pd.B, pd.C, pd.D))
    if np.any(Dp != 0):
        raise ModelError("the sampled plant has a feed-through; the direct simulation needs D = 0")
    ks = discrete_siso(slow_controller, sample_time, "slow_controller")
    kf = discrete_siso(fast_controller, tu, "fast_controller")
    d = np.asarray(output_disturbance, dtype=float)
    f = np.asarray(force, dtype=float)
    xp, xs, xf = np.zeros(Ap.shape[0]), np.zeros(ks.n), np.zeros(kf.n)
    pes = np.empty(d.size)
    u_s = 0.0
    for n in range(ratio * d.size):
        if n % ratio == 0:
            k = n // ratio
            pes[k] = float(Cp[0] @ xp) + d[k]
            e = -pes[k]
            u_s = float(ks.C[0] @ xs + ks.D[0, 0] * e)
            xs = ks.A @ xs + ks.B[:, 0] * e
        u_f = float(kf.C[0] @ xf + kf.D[0, 0] * u_s)
        xf = kf.A @ xf + kf.B[:, 0] * u_s
        v = loop_gain * (u_f + f[n])
        xp = Ap @ xp + Bp[:, 0] * v
    return pes

"""Zero-order-hold sampling of a continuous plant with an input delay, and its sampled-data truth.

A continuous model ``x' = A x + B v``, ``y = C x + D v`` is driven through a zero-order hold
and an input delay ``delay`` [s]: ``v(t) = u[k]`` for ``k dt <= t - delay < (k + 1) dt``
(``v = 0`` before ``delay``).  The delay is split into whole samples and a fraction,

``delay = n dt + tau``,  ``n = 0, 1, 2, ...``,  ``0 <= tau < dt``   (:func:`delay_in_samples`).

Over one sample ``[k dt, (k + 1) dt)`` the delayed input holds ``u[k-n-1]`` during the first
``tau`` seconds and ``u[k-n]`` during the remaining ``dt - tau``, so the exact sampled model is
(Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, sec. 4.3.4; the NSS HDD
``data/nss_hdd_benchmark.md`` sec. 3)::

    x[k+1] = Phi x[k] + Gamma1 w[k-1] + Gamma0 w[k],     w[k] = u[k-n]
    Phi    = e^{A dt}
    Gamma0 = int_0^{dt-tau} e^{A s} ds B
    Gamma1 = e^{A (dt-tau)} int_0^{tau} e^{A s} ds B

with one extra state (per input) holding ``w[k-1]`` when ``tau > 0`` and ``n`` unit delays
(per input) in front.  Each pair ``(e^{A h}, int_0^h e^{A s} ds B)`` comes from ONE matrix
exponential of the augmented matrix ``[[A, B], [0, 0]] h`` (Van Loan); no quadrature.

:func:`zoh_sampled_response` is the sampled-data truth used to check the model: it steps the
*continuous* state over sub-intervals of each sample (the intersample grid, split where the
delayed input switches) and so also returns the output between the samples.
:func:`zoh_closed_loop_response` steps the same way with the held input computed each sample by
a discrete controller from the sampled output: the truth for a discrete loop built on
:func:`zoh_with_delay`, and the loop's output between the samples.  It lives here,
beside :func:`zoh_with_delay`, because both are the one home of "a continuous plant behind a
ZOH with an input delay" (the delay split, the hold convention ``v = u[k]`` on
``[k dt + delay, (k + 1) dt + delay)``); :mod:`dostudy.simulation` runs closed loops that have
already been discretized and sits above ``servo`` in the layering, where the models layer
could not use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg

from ..errors import (
    IllPosedError,
    ImproperModelError,
    InvalidParameterError,
    ModelError,
    NotSISOError,
    SimulationError,
    TimeBaseError,
)
from ..validation import as_1d_finite, check_finite, check_int, check_positive
from .convert import finite_ss_matrices, is_discrete

__all__ = [
    "SampleDelay",
    "delay_in_samples",
    "hold_exponentials",
    "zoh_with_delay",
    "SampledResponse",
    "zoh_sampled_response",
    "ClosedLoopSampledResponse",
    "zoh_closed_loop_response",
]

#: Relative distance ``|delay/dt - round(delay/dt)|`` under which a delay counts as whole samples.
WHOLE_SAMPLE_RTOL = 1e-9


@dataclass(frozen=True)
class SampleDelay:
    """An input delay expressed in samples: ``delay = (samples + fraction) dt``.

    Attributes
    ----------
    delay : float
        Input delay [s], ``>= 0``.
    dt : float
        Sample time [s], ``> 0``.
    samples : int
        Whole samples ``n = floor(delay / dt)`` (the extra unit delays ``z^-n``).
    fraction : float
        Fractional part ``rho = tau / dt`` in ``[0, 1)`` (``0`` when the delay is within
        ``WHOLE_SAMPLE_RTOL`` of whole samples).
    """

    delay: float
    dt: float
    samples: int
    fraction: float

    @property
    def tau(self) -> float:
        """Fractional delay ``tau = fraction dt`` [s], ``0 <= tau < dt``."""
        return self.fraction * self.dt

    @property
    def in_samples(self) -> float:
        """Total delay ``samples + fraction`` [samples]."""
        return self.samples + self.fraction


def delay_in_samples(delay: float, dt: float) -> SampleDelay:
    """Split an input delay ``delay`` [s] into whole samples and a fraction of ``dt`` [s].

    A delay within relative ``WHOLE_SAMPLE_RTOL`` of a whole number of samples is snapped to it
    (``3 * dt`` computed in floating point is 3 samples, not 2 samples and a fraction ``1 - 1e-16``).

    Raises
    ------
    InvalidParameterError
        ``dt <= 0``, ``delay < 0`` or either is NaN/inf.

    Examples
    --------
    >>> d = delay_in_samples(10e-6, 1 / 52_800)   # NSS benchmark: Td = 10 us at Tu = Ts/2
    >>> d.samples, round(d.fraction, 3)
    (0, 0.528)
    >>> delay_in_samples(3 * 0.1, 0.1).samples, delay_in_samples(3 * 0.1, 0.1).fraction
    (3, 0.0)
    """
    dt = check_positive("dt", dt)
    delay = check_finite("delay", delay)
    if delay < 0.0:
        raise InvalidParameterError(
            f"delay must be >= 0 s (a causal input delay), got {delay!r}; a prediction cannot be sampled"
        )
    ratio = delay / dt
    whole = round(ratio)
    if abs(ratio - whole) <= WHOLE_SAMPLE_RTOL * max(1.0, ratio):
        return SampleDelay(delay, dt, int(whole), 0.0)
    n = math.floor(ratio)
    return SampleDelay(delay, dt, int(n), float(ratio - n))


def _continuous_arrays(sys, name: str = "sys"):
    """``(A, B, C, D)`` of a proper continuous-time model, with typed errors."""
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ModelError(f"{name} must be a control.StateSpace or TransferFunction, got {type(sys).__name__}")
    if is_discrete(sys):
        raise ModelError(
            f"{name} must be continuous-time (dt=0), got dt={sys.dt!r}: it is already sampled; "
            "give the continuous plant"
        )
    if isinstance(sys, control.TransferFunction):
        for i in range(sys.noutputs):
            for j in range(sys.ninputs):
                num = np.trim_zeros(np.asarray(sys.num[i][j], dtype=float), "f")
                den = np.trim_zeros(np.asarray(sys.den[i][j], dtype=float), "f")
                if num.size > den.size:
                    raise ImproperModelError(
                        f"{name}[{i}, {j}] is improper (numerator degree {num.size - 1} > denominator "
                        f"degree {den.size - 1}): a held input would give an impulsive output; "
                        "add poles (a roll-off) first"
                    )
        sys = control.ss(sys)
    return finite_ss_matrices(sys, name)


def hold_exponentials(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A h}, int_0^h e^{A s} ds B)`` from one exponential of ``[[A, B], [0, 0]] h`` (Van Loan).

    The state transition and the input integral of a constant input held for ``h`` [s]: the one
    home of the ZOH step (also used by :func:`dostudy.simulation.discretize`).

    Raises
    ------
    SimulationError
        The exponential overflowed (a huge unstable pole times ``h``).
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * h
    M[:n, n:] = B * h
    E = linalg.expm(M)
    if not np.all(np.isfinite(E)):
        raise SimulationError(
            f"matrix exponential overflowed over h = {h:g} s: the model has a huge unstable pole; "
            "use a shorter sample time"
        )
    return E[:n, :n], E[:n, n:]


def zoh_with_delay(sys, dt: float, delay: float = 0.0) -> control.StateSpace:
    """Exact ZOH model of a continuous plant with an input delay (whole and fractional samples).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Proper continuous-time model (SISO or MIMO; the delay acts on every input).
    dt : float
        Sample time [s], ``> 0``.
    delay : float
        Input delay [s], ``>= 0``, any size: ``n = floor(delay/dt)`` whole samples become
        ``n`` unit delays, the fraction ``tau = delay - n dt`` enters through
        ``Gamma0, Gamma1`` (module docstring).

    Returns
    -------
    control.StateSpace
        Discrete model with ``dt`` set.  State ``[x; w[k-1]; u[k-1]; ...; u[k-n]]``: the
        plant state, the held input of the previous sample (only if ``tau > 0``) and the
        delay line (only if ``n > 0``), ``m`` entries each (``m`` inputs).  Output
        ``y[k] = C x[k] + D v(k dt)`` with ``v(k dt) = u[k-n-1]`` if ``tau > 0`` (the
        delayed input switches ``tau`` after the sample instant) else ``u[k-n]``.
        For ``delay = 0`` this is ``control.sample_system(sys, dt, "zoh")``.

    Raises
    ------
    ModelError
        ``sys`` is discrete-time or not an LTI model.
    ImproperModelError
        ``sys`` is an improper transfer function.
    InvalidParameterError
        ``dt <= 0``, ``delay < 0``, NaN/inf.
    SimulationError
        The matrix exponential overflowed (a huge unstable pole times ``dt``).

    Examples
    --------
    Half a sample of delay on ``1/s`` at ``dt = 1``: ``(0.5 z + 0.5) / (z (z - 1))``.

    >>> import control
    >>> G = control.ss2tf(zoh_with_delay(control.tf([1.0], [1.0, 0.0]), 1.0, 0.5))
    >>> [round(float(c), 12) + 0.0 for c in G.num[0][0]], [round(float(c), 12) + 0.0 for c in G.den[0][0]]
    ([0.5, 0.5], [1.0, -1.0, 0.0])
    """
    A, B, C, D = _continuous_arrays(sys)
    sd = delay_in_samples(delay, dt)
    nx, m = B.shape
    p = C.shape[0]
    Phi, Gamma = hold_exponentials(A, B, sd.dt)
    if sd.fraction > 0.0:
        E0, Gamma0 = hold_exponentials(A, B, sd.dt - sd.tau)
        _, G_tau = hold_exponentials(A, B, sd.tau)
        Gamma1 = E0 @ G_tau
        Af = np.block([[Phi, Gamma1], [np.zeros((m, nx)), np.zeros((m, m))]])
        Bf = np.vstack([Gamma0, np.eye(m)])
        Cf = np.hstack([C, D])
        Df = np.zeros((p, m))
    else:
        Af, Bf, Cf, Df = Phi, Gamma, C, D
    nd = sd.samples * m
    if nd:
        # w[k] = u[k-n] from the line d_j[k] = u[k-j], j = 1..n (d_1 first)
        shift = np.zeros((nd, nd))
        shift[m:, :-m] = np.eye(nd - m)
        last = np.zeros((m, nd))
        last[:, -m:] = np.eye(m)
        nf = Af.shape[0]
        Af = np.block([[Af, Bf @ last], [np.zeros((nd, nf)), shift]])
        Bf = np.vstack([np.zeros((nf, m)), np.eye(nd, m)])
        Cf = np.hstack([Cf, Df @ last])
        Df = np.zeros((p, m))
    inputs = getattr(sys, "input_labels", None)
    outputs = getattr(sys, "output_labels", None)
    return control.ss(Af, Bf, Cf, Df, sd.dt, inputs=inputs, outputs=outputs)


@dataclass(frozen=True)
class SampledResponse:
    """Exact response of a continuous plant behind a ZOH with input delay, on and between samples.

    Attributes
    ----------
    delay : SampleDelay
        The input delay in samples.
    oversample : int
        Grid points per sample.
    t : numpy.ndarray
        Sample instants ``k dt`` [s], ``k = 0 .. N-1``.
    y : numpy.ndarray
        Output at ``t``, shape ``(N,)`` for one output, ``(N, p)`` otherwise.
    t_fine : numpy.ndarray
        Intersample grid ``j dt / oversample`` [s], ``j = 0 .. N oversample - 1``
        (``t_fine[::oversample] == t``).
    y_fine : numpy.ndarray
        Output at ``t_fine`` (same layout as ``y``).
    """

    delay: SampleDelay
    oversample: int
    t: np.ndarray
    y: np.ndarray
    t_fine: np.ndarray
    y_fine: np.ndarray


def zoh_sampled_response(sys, u, dt: float, delay: float = 0.0, *, oversample: int = 1) -> SampledResponse:
    """Exact sampled-data response: continuous plant, ZOH input ``u[k]``, input delay, zero initial state.

    The continuous state is stepped by ``(e^{A h}, int_0^h e^{A s} ds B)`` (one augmented
    exponential per distinct sub-interval length ``h``) over each sample split at the
    intersample grid ``i dt / oversample`` and at ``tau`` (where the delayed input switches
    from ``u[k-n-1]`` to ``u[k-n]``).  No discrete model is used: it is the independent truth
    for :func:`zoh_with_delay` and shows what happens between the samples.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Proper continuous-time model.
    u : array_like
        Held input samples, shape ``(N,)`` (one input) or ``(N, m)``; ``u[k]`` is applied on
        ``[k dt + delay, (k + 1) dt + delay)`` and the input is 0 before ``delay``.
    dt : float
        Sample time [s].
    delay : float
        Input delay [s], ``>= 0``.
    oversample : int
        Output points per sample (``>= 1``; 1 gives the sample instants only).

    Returns
    -------
    SampledResponse

    Examples
    --------
    The step response of ``1/(s + 1)`` with a 0.25 s delay, sampled at 0.5 s: at ``t = 0.5``,
    ``1 - e^{-0.25}``.

    >>> import control, math
    >>> r = zoh_sampled_response(control.tf([1.0], [1.0, 1.0]), [1.0, 1.0, 1.0], 0.5, 0.25, oversample=2)
    >>> round(float(r.y[1]), 12) == round(1 - math.exp(-0.25), 12), r.t_fine.tolist()
    (True, [0.0, 0.25, 0.5, 0.75, 1.0, 1.25])
    """
    A, B, C, D = _continuous_arrays(sys)
    sd = delay_in_samples(delay, dt)
    M = _check_oversample(oversample)
    nx, m = B.shape
    U = np.asarray(u, dtype=float)
    if U.ndim == 1 and m == 1:
        U = U[:, None]
    if U.ndim != 2 or U.shape[1] != m or U.shape[0] == 0:
        raise InvalidParameterError(
            f"u must have shape (N,) for one input or (N, {m}) for {m} inputs with N >= 1, got {U.shape}"
        )
    if not np.all(np.isfinite(U)):
        raise InvalidParameterError("u contains NaN or inf; give finite input samples")
    N = U.shape[0]
    n = sd.samples
    # delayed held input: w[k] = u[k-n] (0 for k < n); during [k dt, k dt + tau) it is w[k-1]
    W = np.vstack([np.zeros((n + 1, m)), U])  # W[k + 1] = w[k], W[0] = w[-1] = 0
    hold = _HeldSample(A, B, C, D, sd, M)
    y_fine = np.empty((N * M, C.shape[0]))
    x = np.zeros(nx)
    for k in range(N):
        x = hold.advance(x, W[k], W[k + 1], y_fine[k * M : (k + 1) * M])
    return _response(sd, M, y_fine)


def _check_oversample(oversample) -> int:
    M = check_int("oversample", oversample)
    if M < 1:
        raise InvalidParameterError(f"oversample must be >= 1 (points per sample), got {M}")
    return M


def _response(sd: SampleDelay, M: int, y_fine: np.ndarray, cls=SampledResponse, **extra):
    """Pack the grid outputs ``(N M, p)`` of the stepper as ``cls`` (one output column -> 1-D)."""
    y_fine = y_fine[:, 0] if y_fine.shape[1] == 1 else y_fine
    t_fine = np.arange(y_fine.shape[0]) * (sd.dt / M)
    return cls(sd, M, t_fine[::M], y_fine[::M], t_fine, y_fine, **extra)


class _HeldSample:
    """One sample ``[k dt, (k + 1) dt)`` of the continuous plant behind the delayed ZOH, stepped exactly.

    The sample is split at the intersample grid ``i dt / M`` and at ``tau`` (where the delayed
    input switches from ``w[k-1]`` to ``w[k]``); each sub-interval of length ``h`` is one
    ``(e^{A h}, int_0^h e^{A s} ds B)`` pair (:func:`hold_exponentials`, computed once here).
    The shared stepper of :func:`zoh_sampled_response` and :func:`zoh_closed_loop_response`.
    """

    def __init__(self, A, B, C, D, sd: SampleDelay, M: int):
        self.C, self.D = C, D
        self.switches_late = sd.fraction > 0.0  # v(k dt) is still w[k-1]
        grid = sd.dt * np.arange(M) / M
        cuts = np.union1d(grid, [sd.tau]) if sd.fraction > 0.0 else grid
        keep = np.concatenate([[True], np.diff(cuts) > 1e-12 * sd.dt])
        cuts = cuts[keep]
        ends = np.append(cuts[1:], sd.dt)
        self.steps = [hold_exponentials(A, B, float(h)) for h in ends - cuts]
        self.late = cuts >= sd.tau - 1e-12 * sd.dt  # sub-interval holds w[k] (else w[k-1])
        self.on_grid = np.isin(np.arange(cuts.size), np.searchsorted(cuts, grid - 1e-12 * sd.dt))

    def advance(self, x: np.ndarray, w_prev: np.ndarray, w_now: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ``y`` on the sample's grid into ``out`` (``(M, p)``) and return ``x((k + 1) dt)``."""
        C, D = self.C, self.D
        j = 0
        for i, (E, G) in enumerate(self.steps):
            v = w_now if self.late[i] else w_prev
            if self.on_grid[i]:
                out[j] = C @ x + D @ v
                j += 1
            x = E @ x + G @ v
        return x


@dataclass(frozen=True)
class ClosedLoopSampledResponse(SampledResponse):
    """Exact response of a sampled-data loop (continuous plant, discrete controller), on and between samples.

    Attributes
    ----------
    u : numpy.ndarray
        Controller commands ``u[k]`` at ``t``, shape ``(N,)`` (before the input disturbance is
        added and before the hold and the delay).

    The other attributes are those of :class:`SampledResponse`; ``y`` is the plant output
    sampled at ``k dt``, the value the controller reads.
    """

    u: np.ndarray


def _discrete_controller_arrays(controller, dt: float):
    """``(A, B, C, D)`` of a proper SISO discrete controller at sample time ``dt`` [s], with typed errors."""
    if not isinstance(controller, (control.StateSpace, control.TransferFunction)):
        raise ModelError(
            f"controller must be a control.StateSpace or TransferFunction, got {type(controller).__name__}"
        )
    cdt = controller.dt  # ``dt=True`` (unspecified) and ``None`` tested by identity: True == 1.0
    if cdt is True or cdt is None or not math.isclose(float(cdt), dt, rel_tol=1e-9):
        what = "has an unspecified sample time (dt=True)" if cdt is True else f"has dt = {cdt!r} s"
        raise TimeBaseError(
            f"controller {what} but the loop samples at dt = {dt:.6g} s; give a discrete controller at "
            "that dt (e.g. control.sample_system(C, dt, 'tustin') of a continuous design)"
        )
    if (controller.ninputs, controller.noutputs) != (1, 1):
        raise NotSISOError(
            f"controller must be SISO (one measured output, one command), got "
            f"{controller.noutputs}x{controller.ninputs}"
        )
    if isinstance(controller, control.TransferFunction):
        num = np.trim_zeros(np.asarray(controller.num[0][0], dtype=float), "f")
        den = np.trim_zeros(np.asarray(controller.den[0][0], dtype=float), "f")
        if num.size > den.size:
            raise ImproperModelError(
                f"controller is improper (numerator degree {num.size - 1} > denominator degree "
                f"{den.size - 1}): u[k] would need future samples of y"
            )
    return finite_ss_matrices(controller, "controller")


def zoh_closed_loop_response(
    plant,
    controller,
    dt: float,
    delay: float = 0.0,
    *,
    disturbance,
    reference=None,
    oversample: int = 1,
) -> ClosedLoopSampledResponse:
    """Exact sampled-data closed loop: continuous plant behind a delayed ZOH, discrete controller, zero state.

    The loop, sample ``k = 0 .. N-1`` (``N = len(disturbance)``), in this order:

    1. ``y[k] = y(k dt)``: the plant output sampled at ``k dt`` (the held input is
       right-continuous, as in :func:`zoh_with_delay`: at a switch instant the new value counts);
    2. ``u[k] = C(z) (r[k] - y[k])``, i.e. ``u[k] = -C(z) y[k]`` for no reference: with
       ``controller = (Ac, Bc, Cc, Dc)``, ``e[k] = r[k] - y[k]``, ``u[k] = Cc xc[k] + Dc e[k]``,
       ``xc[k+1] = Ac xc[k] + Bc e[k]``, computed at ``k dt`` with no computation time
       (feedthrough ``Dc`` allowed; model a computation time as part of ``delay``);
    3. the held plant input ``u[k] + d[k]`` (``d`` a held input disturbance) is applied on
       ``[k dt + delay, (k + 1) dt + delay)``; the plant input is 0 before ``delay``.

    With ``delay = 0`` the sample ``y[k]`` already sees ``u[k]`` through the plant's feedthrough
    ``D``: when ``D Dc != 0`` this algebraic loop is solved,
    ``y[k] = (C x + D (Cc xc + Dc r[k] + d[k])) / (1 + D Dc)``.  At the samples the result is the
    discrete loop ``y = feedback(zoh_with_delay(plant, dt, delay), controller) (d + C(z) r)``,
    but it is computed without that model: the continuous plant state is stepped exactly over
    each sample (the stepper of :func:`zoh_sampled_response`), so the output between the samples
    (``oversample > 1``) is the continuous plant's.

    Parameters
    ----------
    plant : control.StateSpace or control.TransferFunction
        Proper continuous-time SISO model.
    controller : control.StateSpace or control.TransferFunction
        Proper discrete-time SISO controller ``C(z)`` with sample time ``dt``.
    dt : float
        Sample time [s], ``> 0``.
    delay : float
        Input delay [s], ``>= 0`` (whole and fractional samples).
    disturbance : array_like
        Held input disturbance ``d[k]``, shape ``(N,)``, finite, in the plant-input unit; its
        length sets the number of samples.
    reference : array_like, optional
        Reference ``r[k]``, shape ``(N,)``, in the output unit (default 0).
    oversample : int
        Output points per sample (``>= 1``).

    Returns
    -------
    ClosedLoopSampledResponse
        ``t``, ``y`` (samples), ``t_fine``, ``y_fine`` (intersample grid ``j dt / oversample``)
        and ``u`` (the commands), all 1-D.

    Raises
    ------
    ModelError
        ``plant`` is discrete-time or either model is not an LTI model.
    NotSISOError
        ``plant`` or ``controller`` is not SISO.
    TimeBaseError
        ``controller`` is continuous-time, has ``dt=True`` or a sample time other than ``dt``.
    ImproperModelError
        ``plant`` or ``controller`` is an improper transfer function.
    InvalidParameterError
        Bad ``dt``, ``delay``, ``oversample``; a NaN/inf or empty ``disturbance``; a
        ``reference`` of another length.
    IllPosedError
        ``delay = 0`` and ``1 + D Dc = 0`` (the algebraic loop has no solution).
    SimulationError
        The loop is unstable and its state overflowed (no NaN or inf is returned: an unstable
        loop that stays finite over ``N`` samples is returned as it grows).

    Examples
    --------
    ``1/(s + 1)`` under the PI controller ``(5 z - 4.5) / (z - 1)`` at ``dt = 0.1``: a step
    input disturbance is rejected (the output returns to 0, the command to -1).

    >>> import control
    >>> K = control.tf([5.0, -4.5], [1.0, -1.0], 0.1)
    >>> r = zoh_closed_loop_response(control.tf([1.0], [1.0, 1.0]), K, 0.1, disturbance=[1.0] * 300)
    >>> abs(float(r.y[-1])) < 1e-9, round(float(r.u[-1]), 9)
    (True, -1.0)
    """
    A, B, C, D = _continuous_arrays(plant, "plant")
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise NotSISOError(f"plant must be SISO, got {C.shape[0]}x{B.shape[1]}")
    sd = delay_in_samples(delay, dt)
    Ac, Bc, Cc, Dc = _discrete_controller_arrays(controller, sd.dt)
    M = _check_oversample(oversample)
    d = as_1d_finite("disturbance", disturbance)
    N = d.size
    if reference is None:
        r = np.zeros(N)
    else:
        r = as_1d_finite("reference", reference)
        if r.size != N:
            raise InvalidParameterError(
                f"reference has {r.size} samples but disturbance has {N}; give one value per sample of each"
            )
    Bc, Cc, dc = Bc[:, 0], Cc[0], float(Dc[0, 0])
    instant = sd.samples == 0 and sd.fraction == 0.0  # y[k] sees u[k] + d[k] through D
    dp = float(D[0, 0])
    loop_gain = 1.0 + dp * dc
    if instant and abs(loop_gain) <= 1e-12 * max(1.0, abs(dp * dc)):
        raise IllPosedError(
            f"the sampled loop is not well posed: delay = 0 and 1 + D Dc = {loop_gain:.3g} (plant D = "
            f"{dp:.6g}, controller Dc = {dc:.6g}), so y[k] has no solution; add a delay or change Dc"
        )
    n = sd.samples
    W = np.zeros((N + n + 1, 1))  # W[k + 1] = w[k] = u[k-n] + d[k-n] (0 for k < n); W[0] = w[-1] = 0
    hold = _HeldSample(A, B, C, D, sd, M)
    y_fine = np.empty((N * M, 1))
    u = np.empty(N)
    x, xc = np.zeros(A.shape[0]), np.zeros(Ac.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(N):
            xcv = float(Cc @ xc)
            if instant:
                yk = float(C[0] @ x + dp * (xcv + dc * r[k] + d[k])) / loop_gain
            else:
                v0 = W[k] if hold.switches_late else W[k + 1]  # v(k dt) = w[k-1] or w[k], both known
                yk = float(C[0] @ x + dp * v0[0])
            e = r[k] - yk
            u[k] = xcv + dc * e
            W[k + n + 1, 0] = u[k] + d[k]
            xc = Ac @ xc + Bc * e
            x = hold.advance(x, W[k], W[k + 1], y_fine[k * M : (k + 1) * M])
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(xc)) and math.isfinite(u[k])):
                raise SimulationError(
                    f"the sampled loop diverged: its state overflowed at sample {k} (t = {k * sd.dt:g} s); "
                    "it is unstable (see the poles of feedback(zoh_with_delay(plant, dt, delay), "
                    "controller)); simulate fewer samples to see the growth"
                )
    if not np.all(np.isfinite(y_fine)):
        raise SimulationError("the sampled loop diverged: y overflowed between samples; use fewer samples")
    return _response(sd, M, y_fine, ClosedLoopSampledResponse, u=u)

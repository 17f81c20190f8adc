"""Fast, exact time responses of the continuous-time loops (Figures 9 and 11).

The continuous-time closed loop (plant, outer controller and DO, see
:mod:`dostudy.servo`) is discretized *exactly* for a held input: zero-order hold
(piecewise-constant input, the default) or first-order hold (piecewise-linear input,
the convention of :func:`control.forced_response`), both by one matrix exponential of an
augmented matrix.  The discrete model is then run by a compiled filter:

``"schur"`` (default)
    real Schur form of ``A_d`` (orthogonal: no conditioning loss), solved block row by
    block row over the whole horizon with first/second-order :func:`scipy.signal.lfilter`.
``"sos"``
    poles ``eig(A_d)``, transmission zeros from the Rosenbrock pencil, gain fitted to the
    exact frequency response, one cascade of second-order sections
    (:func:`dostudy.lti.sections.cascade_sections`, shared with the filter export).
``"loop"``
    the plain state recursion ``x[k+1] = A_d x[k] + B_d u[k]`` (reference; slow).

Each fast form is checked against the state-space frequency response of the discrete
model at build time (``check_rtol``); a failed check raises :class:`SimulationError`.

Sampling rate: ``fs_hz`` [Hz], always given by the caller (the HDD study chooses 200 kHz, 34
times the 5.93 kHz resonance, in :class:`dostudy.studies.hdd.config.StudyConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg, signal

from .errors import InvalidParameterError, ModelError, SimulationError
from .lti.balance import diagonal_balance
from .lti.convert import as_ss
from .lti.sampling import hold_exponentials
from .lti.sections import cascade_sections, unit_circle_response
from .validation import check_positive

__all__ = [
    "HOLDS",
    "METHODS",
    "DISTURBANCE_KINDS",
    "discretize",
    "DiscreteFilter",
    "make_filter",
    "simulate",
    "time_vector",
    "fig9_disturbance",
    "random_disturbance",
    "disturbance_shape",
]

#: Input holds between samples.
HOLDS = ("zoh", "foh")
METHODS = ("schur", "sos", "loop")
#: Spectra of the random disturbance (interpretation (d)).
DISTURBANCE_KINDS = ("white", "pink", "band_limited")


def discretize(sys, fs_hz: float, *, hold: str = "zoh") -> control.StateSpace:
    """Exact discretization of a continuous-time LTI model for a held input.

    ZOH: ``A_d = e^{A T}``, ``B_d = int_0^T e^{A t} dt B`` from
    ``expm([[A, B], [0, 0]] T)`` (:func:`dostudy.lti.sampling.hold_exponentials`; with an input
    delay use :func:`dostudy.lti.sampling.zoh_with_delay`).  FOH (input linear between
    samples): the three-block exponential of :func:`control.forced_response`, rewritten as a
    causal model with the state ``xi[k] = x[k] - B_1 u[k]``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time model, any number of inputs/outputs.
    fs_hz : float
        Sampling rate [Hz], ``T = 1 / fs_hz`` [s].
    hold : {"zoh", "foh"}

    Returns
    -------
    control.StateSpace
        Discrete-time model with ``dt = 1 / fs_hz`` (signal names kept).  For FOH its
        state is ``xi = x - B_1 u``: a run from ``x(0) = 0`` starts at ``xi(0) = -B_1 u[0]``
        (:func:`make_filter` and :func:`simulate` do so).
    """
    return _discretize(sys, fs_hz, hold)[0]


def _discretize(sys, fs_hz: float, hold: str) -> tuple[control.StateSpace, np.ndarray]:
    """Exact discretization; also returns ``B_1`` (FOH state offset, zeros for ZOH)."""
    s = as_ss(sys)
    fs = check_positive("fs_hz", fs_hz)
    if hold not in HOLDS:
        raise InvalidParameterError(f"unknown hold {hold!r}; use one of {HOLDS}")
    T = 1.0 / fs
    A, B, C, D = (np.asarray(m, dtype=float) for m in (s.A, s.B, s.C, s.D))
    n, m = B.shape
    if hold == "zoh":
        Ad, Bd = hold_exponentials(A, B, T)
        Cd, Dd = C, D
        B1 = np.zeros((n, m))
    else:
        M = np.zeros((n + 2 * m, n + 2 * m))
        M[:n, :n] = A * T
        M[:n, n : n + m] = B * T
        M[n : n + m, n + m :] = np.eye(m)
        E = linalg.expm(M)
        Ad = E[:n, :n]
        B1 = E[:n, n + m :]
        B0 = E[:n, n : n + m] - B1
        Bd = Ad @ B1 + B0
        Cd, Dd = C, D + C @ B1
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
        raise SimulationError("matrix exponential overflowed: the model has a huge unstable pole")
    return control.ss(Ad, Bd, Cd, Dd, T, inputs=s.input_labels, outputs=s.output_labels), B1


@dataclass(frozen=True)
class DiscreteFilter:
    """A SISO discrete model in a fast form: ``y = D u + sum_i sosfilt(sections[i], u)``.

    Attributes
    ----------
    method : str
        ``"schur"`` (real Schur back-substitution), ``"sos"`` (one cascade) or ``"loop"``.
    fs_hz : float
        Sampling rate [Hz].
    model : control.StateSpace
        The exact discrete state-space model (reference of the check and of ``"loop"``).
    sections : tuple of numpy.ndarray
        Second-order-section arrays, run in parallel and summed (``"sos"``).
    feedthrough : float
        Direct term added to the sum.
    check_error : float
        ``"sos"``: max error of the fast form's frequency response against
        ``model``, relative to the peak of ``|model|`` on the check grid; ``"schur"``: max
        error of the impulse response against the plain recursion, relative to its peak.
    schur : tuple or None
        ``(T, b, c, d, blocks)`` of the ``"schur"`` form.
    x0_gain : numpy.ndarray or None
        Initial state ``xi(0) = x0_gain u[0]`` of the recursion (``-B_1`` for FOH so that
        ``x(0) = 0``; in Schur coordinates for ``"schur"``); None means zero.
    """

    method: str
    fs_hz: float
    model: control.StateSpace
    sections: tuple
    feedthrough: float
    check_error: float
    schur: tuple | None = None
    x0_gain: np.ndarray | None = None

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """Filter the input sequence ``u`` (zero initial state); returns ``y`` (same length)."""
        u = np.asarray(u, dtype=float)
        if u.ndim != 1:
            raise InvalidParameterError(f"input must be a 1-D array, got shape {u.shape}")
        if not np.all(np.isfinite(u)):
            raise InvalidParameterError("input contains NaN or inf")
        x0 = None if self.x0_gain is None or u.size == 0 else self.x0_gain * u[0]
        if self.method == "loop":
            return _loop(self.model, u, x0)
        if self.method == "schur":
            return _run_schur(self.schur, u, x0)
        y = self.feedthrough * u
        for sos in self.sections:
            y = y + signal.sosfilt(sos, u)
        return y

    def frequency_response(self, z: np.ndarray) -> np.ndarray:
        """Response of the fast form at points ``z`` of the unit circle."""
        h = np.full(z.shape, self.feedthrough, dtype=complex)
        for sos in self.sections:
            _, hk = signal.sosfreqz(sos, worN=np.angle(z))
            h = h + hk
        return h


def _loop(dsys: control.StateSpace, u: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
    A, B, C, D = (np.asarray(x, dtype=float) for x in (dsys.A, dsys.B, dsys.C, dsys.D))
    x = np.zeros(A.shape[0]) if x0 is None else np.array(x0, dtype=float)
    y = np.empty_like(u)
    b, c, d = B[:, 0], C[0], D[0, 0]
    for k in range(u.size):
        y[k] = c @ x + d * u[k]
        x = A @ x + b * u[k]
    return y


def _check_points(n: int) -> np.ndarray:
    # log-spaced normalized frequencies in (0, pi); z = 1 avoided (integrators)
    om = np.geomspace(1e-5, 0.999, max(60, 8 * n)) * np.pi
    return np.exp(1j * om)


def _schur_form(Ad: np.ndarray, Bd: np.ndarray, Cd: np.ndarray, Dd: np.ndarray) -> tuple:
    """Real Schur form ``A_d = U T U^T`` (orthogonal ``U``): ``((T, U^T b, c U, d, blocks), U)``."""
    T, U = linalg.schur(Ad, output="real")
    n = T.shape[0]
    blocks = []
    i = 0
    while i < n:
        if i + 1 < n and T[i + 1, i] != 0.0:
            blocks.append((i, 2))
            i += 2
        else:
            blocks.append((i, 1))
            i += 1
    return (T, (U.T @ Bd)[:, 0], (Cd @ U)[0], float(Dd[0, 0]), tuple(blocks)), U


def _delay(x: np.ndarray, k: int) -> np.ndarray:
    out = np.zeros_like(x)
    out[k:] = x[: x.size - k]
    return out


def _run_schur(form: tuple, u: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
    """``xi[k+1] = T xi[k] + b u[k]``, ``y = c xi + d u``, solved block row by block row.

    ``T`` is upper quasi-triangular, so the last block is driven by ``u`` only and every
    block above by ``u`` and the (already known, whole-horizon) states below it: each block
    is a first- or second-order recursion run by :func:`scipy.signal.lfilter`.
    """
    T, b, c, d, blocks = form
    if x0 is not None:
        # xi[0] = x0 is the response at k = 0 to a drive x0 applied at k = -1
        u_ext = np.concatenate([[0.0], u])
        drive = np.outer(b, u_ext)
        drive[:, 0] = x0
        return _run_schur_drive(T, c, d, blocks, drive, u_ext)[1:]
    return _run_schur_drive(T, c, d, blocks, np.outer(b, u), u)


def _run_schur_drive(T, c, d, blocks, drive, u) -> np.ndarray:
    # drive[i] = b_i u + sum_{j>i} T_ij xi_j, completed bottom-up
    n = T.shape[0]
    N = u.size
    xi = np.zeros((n, N))
    for i0, m in reversed(blocks):
        if m == 1:
            xi[i0] = signal.lfilter([0.0, 1.0], [1.0, -T[i0, i0]], drive[i0])
        else:
            t11, t12, t21, t22 = T[i0, i0], T[i0, i0 + 1], T[i0 + 1, i0], T[i0 + 1, i0 + 1]
            a = [1.0, -(t11 + t22), t11 * t22 - t12 * t21]
            h1 = signal.lfilter([1.0], a, drive[i0])
            h2 = signal.lfilter([1.0], a, drive[i0 + 1])
            h1d1, h1d2, h2d1, h2d2 = _delay(h1, 1), _delay(h1, 2), _delay(h2, 1), _delay(h2, 2)
            xi[i0] = h1d1 - t22 * h1d2 + t12 * h2d2
            xi[i0 + 1] = t21 * h1d2 + h2d1 - t11 * h2d2
        if i0 > 0:
            drive[:i0] += T[:i0, i0 : i0 + m] @ xi[i0 : i0 + m]
    return c @ xi + d * u


def make_filter(
    sys,
    fs_hz: float,
    *,
    hold: str = "zoh",
    method: str = "schur",
    check_rtol: float = 1e-5,
) -> DiscreteFilter:
    """Exact discretization of a SISO continuous model in a fast, verified filter form.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        SISO continuous-time model.
    fs_hz : float
        Sampling rate [Hz].
    hold : {"zoh", "foh"}
    method : {"schur", "sos", "loop"}
        ``"schur"`` (default): the exact discrete recursion in real Schur coordinates
        (orthogonal transformation, hence no conditioning loss), solved block row by block
        row over the whole horizon with first/second-order :func:`scipy.signal.lfilter`
        calls; checked on the impulse response against the plain recursion.
        ``"sos"``: one cascade built from the poles and
        zeros of the discrete model (can fail the check on stiff loops with poles clustered
        near ``z = 1``).  ``"loop"``: plain state recursion (slow, reference).
    check_rtol : float
        Allowed disagreement between the fast form and the exact discrete model (frequency
        response for ``"sos"``, impulse response against the plain recursion for
        ``"schur"``), relative to the peak.  Both sides are double-precision evaluations; on the
        stiff DO loops (states from 1e2 to 1e10 rad/s) the plain recursion itself carries
        relative rounding errors of about 1e-6, hence the default 1e-5.

    Raises
    ------
    SimulationError
        The fast form is not accurate to ``check_rtol``: use another ``method``.
    """
    csys = as_ss(sys)
    if csys.ninputs != 1 or csys.noutputs != 1:
        raise ModelError(f"make_filter needs a SISO model, got {csys.noutputs}x{csys.ninputs}")
    if method not in METHODS:
        raise InvalidParameterError(f"unknown method {method!r}; use one of {METHODS}")
    check_rtol = check_positive("check_rtol", check_rtol)
    fs = check_positive("fs_hz", fs_hz)
    csys = diagonal_balance(csys)
    dsys, B1 = _discretize(csys, fs, hold)
    x0_gain = -B1[:, 0] if hold == "foh" and np.any(B1) else None
    if method == "sos" and x0_gain is not None:
        raise InvalidParameterError("method 'sos' starts from a zero filter state; use 'schur' for FOH")
    Ad, Bd, Cd, Dd = (np.asarray(x, dtype=float) for x in (dsys.A, dsys.B, dsys.C, dsys.D))
    n = Ad.shape[0]
    if method == "loop" or n == 0:
        return DiscreteFilter("loop", fs, dsys, (), float(Dd[0, 0]) if n == 0 else 0.0, 0.0, None, x0_gain)
    z = _check_points(n)
    ref = unit_circle_response(Ad, Bd, Cd, Dd, z)
    scale = max(float(np.max(np.abs(ref))), abs(Dd[0, 0]), 1e-300)
    if method == "schur":
        form, form_u = _schur_form(Ad, Bd, Cd, Dd)
        n_chk = 4096
        imp = np.zeros(n_chk)
        imp[0] = 1.0
        x0c = None if x0_gain is None else x0_gain
        ref_t = _loop(dsys, imp, x0c)
        xs = None if x0_gain is None else form_u.T @ x0_gain
        got = _run_schur(form, imp, xs)
        err = float(np.max(np.abs(got - ref_t)) / max(float(np.max(np.abs(ref_t))), 1e-300))
        if not err <= check_rtol:
            raise SimulationError(
                f"schur form of the discrete model is inaccurate (relative error {err:.2e} > "
                f"{check_rtol:.1e}); use method='loop'"
            )
        return DiscreteFilter("schur", fs, dsys, (), 0.0, err, form, xs)
    if method == "sos":
        sos = cascade_sections(Ad, Bd, Cd, Dd, z, ref)
        filt = DiscreteFilter("sos", fs, dsys, (sos,), 0.0, 0.0)  # direct term inside the cascade
    err = float(np.max(np.abs(filt.frequency_response(z) - ref)) / scale)
    if not err <= check_rtol:
        raise SimulationError(
            f"{method} form of the discrete model is inaccurate (relative error {err:.2e} > "
            f"{check_rtol:.1e}); use another method (e.g. 'loop')"
        )
    return DiscreteFilter(filt.method, fs, dsys, filt.sections, filt.feedthrough, err)


def simulate(
    sys,
    u: np.ndarray,
    fs_hz: float,
    *,
    hold: str = "zoh",
    method: str = "schur",
    outputs: list[str] | None = None,
    check_rtol: float = 1e-5,
) -> dict[str, np.ndarray]:
    """Response of a continuous-time single-input model to samples ``u`` (zero initial state).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time model with one input (e.g. ``ClosedLoop.sys``: ``d -> [y, u_Pin, ...]``).
    u : numpy.ndarray
        Input samples ``u[k] = u(k T)``, ``T = 1/fs_hz``.
    fs_hz : float
        Sampling rate [Hz].
    hold : {"zoh", "foh"}
        Input between samples: constant (ZOH) or linear (FOH, as :func:`control.forced_response`).
    method : {"schur", "sos", "loop"}
    outputs : list of str, optional
        Output names to compute (default all).

    Returns
    -------
    dict
        Output name -> response samples (same length as ``u``).

    Examples
    --------
    The unit step response of a first-order lag (``tau = 1 ms``) sampled at 10 kHz:

    >>> import math
    >>> import control
    >>> import numpy as np
    >>> from dostudy.simulation import simulate, time_vector
    >>> lag = control.ss(-1000.0, 1000.0, 1.0, 0.0, outputs=["y"])
    >>> t = time_vector(0.01, 10_000.0)                  # 100 samples
    >>> y = simulate(lag, np.ones_like(t), 10_000.0)["y"]
    >>> len(y), round(float(y[10]), 6), round(1.0 - math.exp(-1.0), 6)  # y(tau) = 1 - 1/e
    (100, 0.632121, 0.632121)
    """
    s = as_ss(sys)
    if s.ninputs != 1:
        raise ModelError(f"simulate needs a single-input model, got {s.ninputs} inputs")
    names = list(s.output_labels)
    sel = names if outputs is None else list(outputs)
    for nm in sel:
        if nm not in names:
            raise InvalidParameterError(f"unknown output {nm!r}; choose from {names}")
    out = {}
    for nm in sel:
        k = names.index(nm)
        sk = control.ss(s.A, s.B, s.C[k : k + 1, :], s.D[k : k + 1, :])
        out[nm] = make_filter(sk, fs_hz, hold=hold, method=method, check_rtol=check_rtol)(u)
    return out


def time_vector(duration_s: float, fs_hz: float) -> np.ndarray:
    """Sample instants ``k / fs_hz`` [s], ``k = 0 .. round(duration_s fs_hz) - 1``."""
    dur = check_positive("duration_s", duration_s)
    fs = check_positive("fs_hz", fs_hz)
    n = int(round(dur * fs))
    if n < 2:
        raise InvalidParameterError(f"duration {dur} s at {fs} Hz gives {n} samples; need >= 2")
    return np.arange(n) / fs


def fig9_disturbance(t: np.ndarray) -> np.ndarray:
    """Disturbance of Figure 9: ``sin(2 pi 50 t) + 0.5 sin(2 pi 500 t) + 0.3 sin(2 pi 1000 t)``, ``t`` [s]."""
    t = np.asarray(t, dtype=float)
    return (
        np.sin(2 * np.pi * 50.0 * t)
        + 0.5 * np.sin(2 * np.pi * 500.0 * t)
        + 0.3 * np.sin(2 * np.pi * 1000.0 * t)
    )


def disturbance_shape(
    f_hz: np.ndarray,
    kind: str = "white",
    *,
    corner_hz: float = 10.0,
    band_hz: float = 5000.0,
    band_order: int = 4,
) -> np.ndarray:
    """Relative PSD shape ``S(f) / S_white`` of the random disturbance (interpretation (d)).

    ``"white"``: 1.  ``"pink"``: ``min(1, corner_hz / f)`` (1/f above ``corner_hz`` [Hz],
    flat below it to keep the variance finite).  ``"band_limited"``: Butterworth
    ``1 / (1 + (f / band_hz)^(2 band_order))``.
    """
    f = np.abs(np.asarray(f_hz, dtype=float))
    if kind == "white":
        return np.ones_like(f)
    if kind == "pink":
        c = check_positive("corner_hz", corner_hz)
        return np.minimum(1.0, c / np.maximum(f, 1e-300))
    if kind == "band_limited":
        b = check_positive("band_hz", band_hz)
        return 1.0 / (1.0 + (f / b) ** (2 * int(band_order)))
    raise InvalidParameterError(f"unknown disturbance kind {kind!r}; use one of {DISTURBANCE_KINDS}")


def random_disturbance(
    n: int,
    fs_hz: float,
    *,
    kind: str = "white",
    seed: int,
    std: float = 1.0,
    **shape_kw,
) -> np.ndarray:
    """Seeded Gaussian random disturbance with a prescribed spectrum.

    White Gaussian samples of standard deviation ``std`` are shaped in the frequency domain
    by ``sqrt(disturbance_shape(f))``, so that the one-sided PSD is
    ``2 std^2 / fs_hz * disturbance_shape(f)`` [unit^2/Hz].

    Parameters
    ----------
    n : int
        Number of samples.
    fs_hz : float
        Sampling rate [Hz].
    kind : {"white", "pink", "band_limited"}
    seed : int
        Seed of :func:`numpy.random.default_rng` (fixed default for reproducibility).
    std : float
        Standard deviation of the white noise before shaping.
    """
    if isinstance(n, bool) or int(n) != n or n < 2:
        raise InvalidParameterError(f"n must be an integer >= 2, got {n!r}")
    fs = check_positive("fs_hz", fs_hz)
    std = check_positive("std", std)
    rng = np.random.default_rng(seed)
    w = rng.standard_normal(int(n)) * std
    if kind == "white":
        return w
    W = np.fft.rfft(w)
    f = np.fft.rfftfreq(int(n), 1.0 / fs)
    W *= np.sqrt(disturbance_shape(f, kind, **shape_kw))
    return np.fft.irfft(W, n=int(n))

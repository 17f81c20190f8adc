"""Conversions between model forms: validated SISO transfer functions and state-space models.

Every layer above :mod:`dostudy.lti` gets its models through these functions, so a bad
model (MIMO where SISO is needed, NaN/inf, discrete time) is refused with the same typed
error everywhere.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import InvalidParameterError, ModelError, NotSISOError, TimeBaseError

__all__ = [
    "as_siso_tf", "tf_coefficients", "relative_degree", "as_ss", "ss_matrices", "time_base", "is_discrete",
    "check_time_bases",
]


def _trim(p: np.ndarray) -> np.ndarray:
    """Strip exactly-zero leading coefficients of a polynomial.

    No relative threshold is applied on purpose: the coefficients of the HDD
    polynomials span more than 14 decades (s^4 ... 2.7e14), so any threshold
    relative to the largest coefficient would delete genuine leading terms.
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    if not np.all(np.isfinite(p)):
        return p  # reported by the caller's finiteness check
    idx = np.flatnonzero(p != 0.0)
    if idx.size == 0:
        return np.array([0.0])
    return p[idx[0]:]


def _trim_roundoff(num: np.ndarray, den: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Drop round-off leading numerator terms left by a state-space to transfer-function conversion.

    The comparison is made in the frequency-scaled variable ``s = w0 * sigma`` with
    ``w0`` the geometric mean of the pole magnitudes, where the coefficients are
    balanced, so that a relative threshold is meaningful.
    """
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))) or len(num) <= 1:
        return num
    n = len(den) - 1
    w0 = abs(den[-1] / den[0]) ** (1.0 / n) if n > 0 and den[-1] != 0 else 1.0
    m = len(num) - 1
    scaled = np.abs(num) * w0 ** (m - np.arange(m + 1))
    keep = np.flatnonzero(scaled > rtol * scaled.max())
    return num[keep[0]:] if keep.size else np.array([0.0])


def _trim_discrete(
    sys: control.StateSpace, num: np.ndarray, den: np.ndarray, rtol: float = 1e-10
) -> np.ndarray:
    """Numerator of a discrete SISO state-space model cut to its degree ``n - d`` in ``z``.

    The relative degree ``d`` (the delay in samples) is the index of the first Markov parameter
    ``h_k = C A^(k-1) B`` (``h_0 = D``) above ``rtol`` times the largest of ``h_0 .. h_(n+1)``;
    the leading numerator coefficient is then set to ``h_d a_0`` exactly (``a_0`` the leading
    denominator coefficient), since ``num(z) / den(z) = sum_k h_k z^-k``.  The frequency scaling
    of :func:`_trim_roundoff` does not apply in ``z``: poles at ``z = 0`` (delay states) make the
    geometric mean of the pole magnitudes meaningless, and the round-off leading term that
    ``ss2tf`` leaves for a delay line would put a spurious zero near ``|z| = 1e9``.  A genuine zero
    of modulus ``> 1 / rtol`` relative to the others is not resolved.
    """
    n = sys.nstates
    if len(num) <= 1 or not np.any(num) or n == 0 or len(den) - 1 != n:
        return num
    A, B, C, D = ss_matrices(sys)
    h = np.empty(n + 2)
    h[0] = D[0, 0]
    v = B[:, 0].copy()
    for k in range(1, n + 2):
        h[k] = C[0] @ v
        v = A @ v
    big = float(np.max(np.abs(h)))
    if not (big > 0 and np.isfinite(big)):
        return num
    d = int(np.flatnonzero(np.abs(h) > rtol * big)[0])
    if d > n:
        return num
    out = np.array(num[-(n - d + 1):], dtype=float) if len(num) >= n - d + 1 else np.array(num, dtype=float)
    if len(out) == n - d + 1:
        out[0] = h[d] * den[0]
    return out


def _check_finite_array(name: str, arr: np.ndarray) -> None:
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} contains NaN or inf; give finite coefficients")


def as_siso_tf(sys, name: str = "model", *, allow_discrete: bool = False) -> control.TransferFunction:
    """Return a SISO :class:`control.TransferFunction` equal to ``sys`` (continuous-time by default).

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or float
    name : str
        Used in error messages.
    allow_discrete : bool
        Also accept a discrete-time model (``dt > 0`` [s] or ``dt=True``); the result keeps
        its ``dt`` (a rational function in ``z``).

    Raises
    ------
    NotSISOError
        ``sys`` has more than one input or output.
    InvalidParameterError
        ``sys`` contains NaN/inf.
    ModelError
        ``sys`` is discrete-time (and ``allow_discrete`` is False).
    """
    if isinstance(sys, (int, float, np.floating, np.integer)):
        sys = control.tf([float(sys)], [1.0])
    if not isinstance(sys, (control.TransferFunction, control.StateSpace)):
        raise NotSISOError(
            f"{name} must be a control.TransferFunction or control.StateSpace, "
            f"got {type(sys).__name__}"
        )
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise NotSISOError(
            f"{name} must be SISO, got {sys.noutputs} output(s) x {sys.ninputs} input(s); "
            "select one channel, e.g. sys[0, 0]"
        )
    dt = 0 if sys.dt is None else sys.dt
    if dt is not True and dt == 0:
        dt = 0
    elif not allow_discrete:
        raise ModelError(f"{name} must be continuous-time (dt=0), got dt={sys.dt}")
    if isinstance(sys, control.StateSpace):
        for m, nm in ((sys.A, "A"), (sys.B, "B"), (sys.C, "C"), (sys.D, "D")):
            _check_finite_array(f"{name}.{nm}", np.asarray(m))
        num, den = tf_coefficients(control.ss2tf(sys))
        if dt == 0:
            num = _trim_roundoff(num, den)
        else:
            num = _trim_discrete(sys, num, den)
        sys = control.tf(num, den, dt)
    num, den = tf_coefficients(sys)
    _check_finite_array(f"{name} numerator", num)
    _check_finite_array(f"{name} denominator", den)
    if np.all(den == 0):
        raise InvalidParameterError(f"{name} has a zero denominator")
    return control.tf(num, den, dt)


def tf_coefficients(sys) -> tuple[np.ndarray, np.ndarray]:
    """Trimmed numerator and denominator coefficient arrays (highest power first)."""
    num, den = control.tfdata(sys)
    return _trim(np.asarray(num[0][0], dtype=float)), _trim(np.asarray(den[0][0], dtype=float))


def relative_degree(sys) -> int:
    """Relative degree ``d = deg(den) - deg(num)`` (Definition 1)."""
    num, den = tf_coefficients(as_siso_tf(sys))
    if np.all(num == 0):
        raise InvalidParameterError("the relative degree of the zero transfer function is undefined")
    return (len(den) - 1) - (len(num) - 1)


def as_ss(sys, name: str = "model", *, siso: bool = False,
          allow_discrete: bool = False) -> control.StateSpace:
    """A validated continuous-time (or, with ``allow_discrete``, any) :class:`control.StateSpace` for ``sys``.

    A transfer function is converted with :func:`control.ss` (python-control's own
    realization; use :func:`dostudy.lti.realize.realize` for a well-scaled one).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
    name : str
        Used in error messages.
    siso : bool
        Require one input and one output (the transfer function is then normalized by
        :func:`as_siso_tf` first).
    allow_discrete : bool
        Accept a discrete-time model (its sample time is kept).

    Raises
    ------
    NotSISOError, ModelError, InvalidParameterError
        Not an LTI model, not SISO when required, discrete-time (unless allowed), or NaN/inf entries.

    Examples
    --------
    >>> import control
    >>> as_ss(control.tf([1.0], [1.0, 1.0]), siso=True).nstates
    1
    """
    if isinstance(sys, control.StateSpace):
        if siso and (sys.ninputs != 1 or sys.noutputs != 1):
            raise NotSISOError(f"{name} must be SISO, got {sys.noutputs} output(s) x {sys.ninputs} input(s)")
        if is_discrete(sys) and not allow_discrete:
            raise ModelError(f"{name} must be continuous-time (dt=0), got dt={sys.dt}")
        for m, nm in ((sys.A, "A"), (sys.B, "B"), (sys.C, "C"), (sys.D, "D")):
            _check_finite_array(f"{name}.{nm}", np.asarray(m, dtype=float))
        return sys
    if siso:
        return control.ss(as_siso_tf(sys, name, allow_discrete=allow_discrete))
    if not isinstance(sys, control.TransferFunction):
        raise ModelError(f"{name} must be a control.StateSpace or TransferFunction, got {type(sys).__name__}")
    return as_ss(control.ss(sys), name, allow_discrete=allow_discrete)


def ss_matrices(sys: control.StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` as float arrays of consistent 2-D shapes (also for 0 states)."""
    n = sys.nstates
    return (
        np.asarray(sys.A, dtype=float).reshape(n, n),
        np.asarray(sys.B, dtype=float).reshape(n, sys.ninputs),
        np.asarray(sys.C, dtype=float).reshape(sys.noutputs, n),
        np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs),
    )


def finite_ss_matrices(sys, name: str = "sys") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`ss_matrices` of a state-space model (a transfer function is realized first), checked finite.

    Raises
    ------
    InvalidParameterError
        A matrix contains NaN or inf (the message names ``name.A`` ... ``name.D``).
    """
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    arrs = ss_matrices(sys)
    for M, nm in zip(arrs, "ABCD", strict=True):
        if not np.all(np.isfinite(M)):
            raise InvalidParameterError(f"{name}.{nm} contains NaN or inf; give finite coefficients")
    return arrs


def is_discrete(sys) -> bool:
    """Whether ``sys`` is a discrete-time python-control model (``dt > 0`` or ``dt=True``).

    The one test of the time domain in dostudy (``dt`` 0, ``None`` or a plain number: continuous);
    :func:`time_base` gives the sample time itself.

    Examples
    --------
    >>> import control
    >>> is_discrete(control.tf([1.0], [1.0, 1.0])), is_discrete(control.tf([1.0], [1.0, -0.5], 1e-3))
    (False, True)
    """
    if not isinstance(sys, control.LTI):
        return False
    dt = sys.dt
    return dt is True or (dt is not None and dt is not False and dt != 0)


def time_base(sys) -> float:
    """Sample time [s] of an LTI model, ``0.0`` for continuous time (and for a plain number).

    Raises
    ------
    InvalidParameterError
        ``dt=True`` (python-control's unspecified sample time): give the sample time in seconds.

    Examples
    --------
    >>> import control
    >>> time_base(control.tf([1.0], [1.0, 1.0])), time_base(control.tf([1.0], [1.0, -0.5], 1e-3))
    (0.0, 0.001)
    """
    dt = getattr(sys, "dt", 0)
    if dt is None or (dt is not True and dt == 0):
        return 0.0
    if dt is True:
        raise InvalidParameterError("a model has an unspecified sample time (dt=True); give dt in seconds")
    return float(dt)


def _describe(dt: float) -> str:
    return "continuous-time (dt = 0)" if dt == 0 else f"discrete-time with dt = {dt:.6g} s"


def check_time_bases(**systems) -> float:
    """The common sample time [s] of named models; raise if two differ.

    Raises
    ------
    TimeBaseError
        A continuous/discrete mix or two different sample times (relative ``1e-9``); the
        message names both time bases.
    """
    items = [(name, time_base(s)) for name, s in systems.items() if s is not None]
    ref_name, ref = items[0]
    for name, dt in items[1:]:
        same = (dt == 0) == (ref == 0) and (dt == 0 or math.isclose(dt, ref, rel_tol=1e-9))
        if not same:
            raise TimeBaseError(
                f"{name} is {_describe(dt)} but {ref_name} is {_describe(ref)}: they are combined "
                "in one loop, so they need one time base; discretize both with the same dt "
                "(e.g. dostudy.lti.sampling.zoh_with_delay) or use continuous models throughout"
            )
    return ref

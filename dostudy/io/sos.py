"""A discrete-time SISO model as second-order sections, checked against the model on the unit circle.

Rules of :func:`to_sos`
-----------------------
*Pairing and order*: :func:`scipy.signal.zpk2sos` with ``pairing="nearest"``, through the shared
:func:`dostudy.lti.sections.cascade_sections`: each pole pair, taken from the one nearest the
unit circle on, is put with the zeros nearest to it (a pole and a nearby zero partly cancel in
one section, so the section's gain stays moderate), and the sections run in order of pole
radius, the poles nearest the unit circle last.
*Gain*: L-infinity scaling of the partial cascades
(:func:`dostudy.lti.sections.peak_scale_sections`): every partial product ``H_1 ... H_i``,
``i < n``, has the peak gain 1 on the unit circle, and the last section carries the filter's own
level.  No intermediate signal is then larger than the input's peak (for a sinusoid), nor
needlessly small.
*Stability*: a pole on or outside the unit circle is refused unless ``allow_unstable=True``.
An exported filter runs open loop, in finite precision, on a processor: an unstable (or
marginal) pole makes its state grow from any rounding error or offset until it overflows,
whatever the loop around it does, and no finite-precision implementation of it can track the
model.  The DO of this study is stable by design (``stable_q``), so a pole at ``|z| >= 1``
there is a defect to fix before export.

*Accuracy*: the sections must reproduce the model to ``SOS_RTOL`` (1e-9) of its peak gain, or,
when the model's own conditioning does not permit that, to :data:`SOS_FLOOR_FACTOR` times its
measured rounding floor (at most :data:`SOS_RTOL_MAX`); see :func:`sos_with_accuracy`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ..errors import ExportError, ImproperModelError, InvalidParameterError, ModelError, NotSISOError
from ..lti.balance import balance_arrays
from ..lti.sections import cascade_response, cascade_sections, peak_scale_sections, unit_circle_response
from ..validation import check_positive

__all__ = ["SOS_RTOL", "SOS_FLOOR_FACTOR", "SOS_RTOL_MAX", "SosAccuracy", "to_sos", "sos_with_accuracy",
           "unit_circle_check_points"]

#: Allowed error of the sections against the model on the unit circle, relative to the peak gain,
#: when the model's own conditioning permits it (see :data:`SOS_FLOOR_FACTOR`).
SOS_RTOL = 1e-9
#: The allowed error rises to this many times the model's rounding floor: the disagreement of the
#: sections computed from rounding-equivalent realizations of the same model (the given one and two
#: fixed orthogonal similarity transforms of it). The roots of a filter with a double pole (e.g. the
#: double pole of a Table-2 weight inside Q) are only accurate to about the square root of the
#: rounding unit, so no section form reproduces it to 1e-9 (the HDD C_DO at 26.4 kHz: 5e-9 to 7e-8,
#: depending on the BLAS kernel); a systematic error (a wrong pairing, a lost root) is the same in
#: every realization and is still caught.
SOS_FLOOR_FACTOR = 10.0
#: The allowed error never exceeds this (relative to the peak gain); beyond it the sections are
#: refused (:class:`~dostudy.errors.ExportError`) and the state-space form is the export.
SOS_RTOL_MAX = 1e-6

# ----------------------------------------------------------------------------- model -> sections
def unit_circle_check_points(roots: np.ndarray, n_log: int = 400, n_lin: int = 400) -> np.ndarray:
    """Points of the upper unit circle: log-spaced and uniform angles plus the angles of ``roots``.

    The angle 0 (``z = 1``) is left out; the angle of each root puts a point where a lightly
    damped resonance or notch has its extreme gain.
    """
    theta = np.concatenate(
        [
            np.geomspace(1e-5, 1.0, n_log) * np.pi,
            np.linspace(0.0, np.pi, n_lin + 1)[1:],
            np.abs(np.angle(roots[np.abs(roots) > 0])),
        ]
    )
    theta = np.unique(theta[theta > 0.0])
    return np.exp(1j * theta)


def _discrete_siso(sys_d, allow_unstable: bool):
    """Validated ``(A, B, C, D, response)`` of a discrete SISO model; ``response(z)`` is its exact value."""
    if not isinstance(sys_d, (control.StateSpace, control.TransferFunction)):
        raise ModelError(
            f"to_sos needs a control.StateSpace or control.TransferFunction, got {type(sys_d).__name__}"
        )
    if sys_d.ninputs != 1 or sys_d.noutputs != 1:
        raise NotSISOError(
            f"to_sos needs a SISO model, got {sys_d.noutputs} output(s) x {sys_d.ninputs} input(s); "
            "export one channel at a time, e.g. sys[0, 0]"
        )
    dt = sys_d.dt
    if dt is None or dt is False or dt == 0:
        raise ModelError(
            f"to_sos needs a discrete-time model (dt > 0), got dt={dt!r}; discretize first, e.g. "
            "control.sample_system(sys, T, method='tustin')"
        )
    if dt is True or not (float(dt) > 0 and math.isfinite(float(dt))):
        raise ModelError(
            f"to_sos needs a numeric sample time dt > 0 [s], got dt={dt!r}: the exported filter "
            "is only meaningful at the rate it was designed for"
        )
    if isinstance(sys_d, control.TransferFunction):
        num = np.trim_zeros(np.asarray(sys_d.num[0][0], dtype=float), "f")
        den = np.trim_zeros(np.asarray(sys_d.den[0][0], dtype=float), "f")
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))) or den.size == 0:
            raise InvalidParameterError(
                "the transfer function has NaN/inf coefficients or a zero denominator: give finite ones"
            )
        if num.size > den.size:
            raise ImproperModelError(
                f"the transfer function is improper (numerator degree {num.size - 1} > denominator "
                f"degree {den.size - 1}): it is not causal and has no realization as a filter"
            )
        ss = control.ss(sys_d)

        def response(z):
            return np.polyval(num, z) / np.polyval(den, z)
    else:
        ss = sys_d
        response = None
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D))
    if A.size and not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise InvalidParameterError("the state-space model has NaN/inf entries")
    if A.size:
        A, B, C, _ = balance_arrays(A, B, C)  # powers of 2: exact
    if response is None:

        def response(z):
            return unit_circle_response(A, B, C, D, z)

    poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if poles.size and not allow_unstable and np.max(np.abs(poles)) >= 1.0:
        worst = poles[np.argmax(np.abs(poles))]
        raise ModelError(
            f"the filter has a pole at |z| = {abs(worst):.12g} >= 1 (z = {worst:.6g}): an exported "
            "filter must be stable, or its state grows from rounding errors until it overflows; "
            "fix the design, or pass allow_unstable=True if the filter only runs inside a loop that "
            "stabilizes it"
        )
    return A, B, C, D, poles, response


def to_sos(sys_d, *, allow_unstable: bool = False, rtol: float = SOS_RTOL) -> np.ndarray:
    """Second-order sections of a discrete-time SISO model, checked on the unit circle.

    Parameters
    ----------
    sys_d : control.StateSpace or control.TransferFunction
        Discrete-time SISO model, sample time ``dt > 0`` [s].
    allow_unstable : bool
        Accept poles with ``|z| >= 1`` (default False: refused, see the module docstring).
    rtol : float
        Allowed ``max |H_sos(z) - H(z)| / max |H(z)|`` over the check points of the unit circle
        (default :data:`SOS_RTOL` = 1e-9).

    Returns
    -------
    numpy.ndarray
        Shape ``(n_sections, 6)``, float64, rows ``[b0, b1, b2, 1, a1, a2]`` (scipy's
        convention, :func:`scipy.signal.sosfilt` runs it).  ``n_sections = ceil(n / 2)`` for
        ``n`` states (1 for a static gain).  Pairing, order and gain rules: module docstring.

    Raises
    ------
    ModelError
        Not a control model, continuous-time or without a numeric sample time, or unstable
        (unless ``allow_unstable``).
    NotSISOError
        More than one input or output.
    ImproperModelError
        A transfer function whose numerator degree exceeds its denominator's (not causal).
    InvalidParameterError
        NaN/inf coefficients, or ``rtol`` not positive.
    ExportError
        The sections do not reproduce the model to ``rtol`` (e.g. poles clustered so tightly
        that their pairing is ill-conditioned): export a better-conditioned realization.

    Examples
    --------
    >>> import control
    >>> sos = to_sos(control.tf([0.5, 0.5], [1.0, -0.2], 1e-4))
    >>> sos.shape, [round(float(c), 12) for c in sos[0]]  # exact up to rounding
    ((1, 6), [0.5, 0.5, 0.0, 1.0, -0.2, 0.0])
    """
    rtol = check_positive("rtol", rtol)
    A, B, C, D, poles, response = _discrete_siso(sys_d, allow_unstable)
    if A.size == 0:
        return np.array([[float(D[0, 0]), 0.0, 0.0, 1.0, 0.0, 0.0]])
    return sos_with_accuracy(sys_d, allow_unstable=allow_unstable, rtol=rtol).sos


@dataclass(frozen=True)
class SosAccuracy:
    """Second-order sections and how well they reproduce the model (see :func:`sos_with_accuracy`).

    Attributes
    ----------
    sos : numpy.ndarray
        Rows ``[b0, b1, b2, 1, a1, a2]``.
    error : float
        ``max |H_sos(z) - H(z)| / max |H(z)|`` on the unit-circle check points.
    rounding_floor : float
        The same measure between the sections of rounding-equivalent realizations of the model.
    allowed : float
        ``min(SOS_RTOL_MAX, max(rtol, SOS_FLOOR_FACTOR * rounding_floor))``.
    """

    sos: np.ndarray
    error: float
    rounding_floor: float
    allowed: float


def _householder(n: int, k: int) -> np.ndarray:
    """A fixed orthogonal matrix (a Householder reflection of ``v_i = (i + 1)^k``): machine-independent."""
    v = np.arange(1.0, n + 1.0) ** k
    return np.eye(n) - 2.0 * np.outer(v, v) / float(v @ v)


def sos_with_accuracy(sys_d, *, allow_unstable: bool = False, rtol: float = SOS_RTOL) -> SosAccuracy:
    """:func:`to_sos` with its accuracy: the sections, their error and the tolerance they met.

    The sections are computed from the model's (diagonally balanced) realization and from two fixed
    orthogonal similarity transforms of it; the one closest to the exact response is kept. Their
    spread is the rounding floor of the root computation, which sets the allowed error
    (:data:`SOS_FLOOR_FACTOR`, between ``rtol`` and :data:`SOS_RTOL_MAX`).

    Raises
    ------
    ExportError
        The best sections miss the allowed error (the message gives both and the floor).
    """
    rtol = check_positive("rtol", rtol)
    A, B, C, D, poles, response = _discrete_siso(sys_d, allow_unstable)
    if A.size == 0:
        return SosAccuracy(np.array([[float(D[0, 0]), 0.0, 0.0, 1.0, 0.0, 0.0]]), 0.0, 0.0, rtol)
    z = unit_circle_check_points(poles)
    ref = response(z)
    finite = np.isfinite(ref)  # a pole on the circle (allow_unstable) has no finite value there
    z, ref = z[finite], ref[finite]
    scale = max(float(np.max(np.abs(ref))), 1e-300)
    n = A.shape[0]
    candidates = []
    for T in (np.eye(n), _householder(n, 1), _householder(n, 2)):
        sos = peak_scale_sections(cascade_sections(T.T @ A @ T, T.T @ B, C @ T, D, z, ref), z)
        h = cascade_response(sos, z) if np.all(np.isfinite(sos)) else np.full(z.shape, np.inf)
        candidates.append((float(np.max(np.abs(h - ref))) / scale, sos, h))
    candidates.sort(key=lambda c: c[0])
    err, sos, h_best = candidates[0]
    floor = max(float(np.max(np.abs(h - h_best))) / scale for _, _, h in candidates[1:])
    floor = floor if math.isfinite(floor) else math.inf
    allowed = min(SOS_RTOL_MAX, max(rtol, SOS_FLOOR_FACTOR * floor))
    if not (np.all(np.isfinite(sos)) and err <= allowed):
        raise ExportError(
            f"the second-order sections do not reproduce the model: max error {err:.2e} relative to "
            f"the peak gain, allowed {allowed:.1e} (rtol {rtol:.1e}; rounding floor of this model "
            f"{floor:.1e}); minimize the realization (dostudy.lti.minimal_realization) or export the "
            "state-space form"
        )
    return SosAccuracy(sos=sos, error=err, rounding_floor=floor, allowed=allowed)

"""State-space realizations of SISO models, and the diagonal balancing that keeps them accurate.

The HDD data span 10 Hz to 100 kHz: a raw companion form of its polynomials (coefficients over
14 decades) loses all accuracy, so every realization built by dostudy comes from here, in one
of three named forms:

* :func:`cascade_realization` -- first/second-order sections, poles grouped by magnitude,
  Osborne-balanced (:func:`osborne_balance`, rows of ``[A, B]`` against columns of ``[A; C]``);
  the form of the synthesis plants;
* :func:`companion_realization` -- frequency-scaled controllable companion form, then
  :func:`diagonal_balance` (scipy's ``matrix_balance`` of ``A``); the form of DO factors;
* :func:`row_realization` -- the observable form of a row ``[n_1/den, n_2/den, ...]`` that
  shares one denominator (two-input DO blocks).

:func:`realize` dispatches on a named ``form``.  Frequencies in [rad/s].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control
import numpy as np

from ..errors import ImproperModelError, InvalidParameterError, ModelError
from .balance import diagonal_balance, osborne_balance
from .convert import as_siso_tf, is_discrete, relative_degree, tf_coefficients
from .freqresp import freqresp
from .gramians import gramian_factors

__all__ = [
    "REALIZATION_FORMS",
    "realize",
    "cascade_realization",
    "cascade_from_roots",
    "companion_realization",
    "row_realization",
    "ss_relative_degree",
    "minimal_if_exact",
    "minimal_realization",
    "balanced_minimal",
    "HSV_RTOL",
    "check_grid",
]

#: Hankel singular values at or below this fraction of the largest are the exactly cancelling or
#: uncontrollable/unobservable modes that :func:`balanced_minimal` removes (rounding leaves them
#: near 1e-16 of the largest; a genuine mode of the study's filters is above 1e-9).
HSV_RTOL = 1e-11

#: :func:`minimal_realization` (without ``tail_rtol``) keeps a reduction only when its response error
#: is below ``rtol / REDUCTION_MARGIN``: the measured errors of the study's exact cancellations lie
#: below 0.45 rtol or at 0.8 to 1.9 rtol (where the BLAS kernel decided), none in between.
REDUCTION_MARGIN = 2.0

#: A reduction whose response differs by at most this (relative, as :func:`minimal_realization`
#: measures it) removed only exact cancellations.
EXACT_REDUCTION_RTOL = 1e-12

#: The named realization forms of :func:`realize`.
REALIZATION_FORMS = ("cascade", "companion")


def realize(sys, name: str = "model", *, form: str = "companion") -> control.StateSpace:
    """A well-scaled state-space model of a proper SISO system.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        A StateSpace is validated and returned unchanged.
    name : str
        Used in error messages.
    form : {"companion", "cascade"}
        See the module docstring.

    Raises
    ------
    ImproperModelError
        The transfer function is improper.
    InvalidParameterError
        Unknown ``form``.

    Examples
    --------
    >>> import control
    >>> realize(control.tf([1.0], [1.0, 2.0, 1.0]), form="cascade").nstates
    2
    """
    if form not in REALIZATION_FORMS:
        raise InvalidParameterError(f"unknown realization form {form!r}; use one of {REALIZATION_FORMS}")
    if isinstance(sys, control.StateSpace):
        as_siso_tf(sys, name)  # validates SISO / finite / continuous
        return sys
    if form == "cascade":
        return cascade_realization(sys, name)
    tfm = as_siso_tf(sys, name)
    if relative_degree(tfm) < 0:
        raise ImproperModelError(f"{name} is improper (relative degree {relative_degree(tfm)})")
    return companion_realization(tfm)


def _group(roots: np.ndarray) -> list[np.ndarray]:
    """Real roots and conjugate pairs (one group each), sorted by magnitude."""
    roots = np.asarray(roots, dtype=complex)
    is_real = np.abs(roots.imag) <= 1e-10 * np.abs(roots)
    real = sorted(float(r.real) for r in roots[is_real])
    upper = sorted(roots[~is_real & (roots.imag > 0)], key=abs)
    if int(np.sum(~is_real & (roots.imag < 0))) != len(upper):
        raise ModelError("roots do not come in conjugate pairs: the polynomial has complex coefficients")
    groups: list[np.ndarray] = [np.array([r, np.conj(r)]) for r in upper]
    groups += [np.array([complex(r)]) for r in real]
    return sorted(groups, key=lambda g: float(np.max(np.abs(g))))


def _sections(zeros: np.ndarray, poles: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Split ``prod(s - z) / prod(s - p)`` into proper sections of order <= 2 (monic polys)."""
    pg = _group(poles)
    zg = _group(zeros)

    def merge_reals(groups):
        pairs = [g for g in groups if g.size == 2]
        singles = [g for g in groups if g.size == 1]
        while len(singles) >= 2:
            pairs.append(np.concatenate([singles.pop(0), singles.pop(0)]))
        return sorted(pairs, key=lambda g: float(np.max(np.abs(g)))), singles

    ppairs, psingle = merge_reals(pg)
    zpairs, zsingle = merge_reals(zg)
    secs_p = ppairs + psingle
    secs_z: list[list[complex]] = [[] for _ in secs_p]
    cap = [g.size for g in secs_p]
    for zgroup in zpairs + zsingle:  # pairs first, nearest magnitude with enough capacity
        mag = float(np.max(np.abs(zgroup)))
        ok = [i for i in range(len(secs_p)) if cap[i] >= zgroup.size]
        if not ok:  # only when a pair must be split over two first-order capacities
            for z in zgroup:
                i = min((i for i in range(len(secs_p)) if cap[i] >= 1),
                        key=lambda i: abs(np.log(max(np.max(np.abs(secs_p[i])), 1e-300) / max(mag, 1e-300))))
                secs_z[i].append(complex(z))
                cap[i] -= 1
            continue
        i = min(ok, key=lambda i: abs(np.log(max(np.max(np.abs(secs_p[i])), 1e-300) / max(mag, 1e-300))))
        secs_z[i] += list(zgroup)
        cap[i] -= zgroup.size
    out = []
    for p, z in zip(secs_p, secs_z, strict=True):
        den = np.real(np.poly(p))
        num = np.real(np.poly(np.asarray(z))) if z else np.array([1.0])
        out.append((num, den))
    return out


def _section_ss(num: np.ndarray, den: np.ndarray):
    """Scaled controllable-form realization of a proper section ``num/den`` (monic den, order 1 or 2)."""
    n = len(den) - 1
    num = np.concatenate([np.zeros(n + 1 - len(num)), num])
    d = num[0]
    rem = num[1:] - d * den[1:]  # strictly proper remainder, coefficients s^(n-1) .. s^0
    if n == 1:
        A = np.array([[-den[1]]])
        B = np.array([[1.0]])
        C = np.array([[rem[0]]])
    else:
        a1, a0 = den[1], den[2]
        w = math.sqrt(abs(a0)) if a0 != 0 else max(abs(a1), 1.0)
        # x1' = w x1, x2 = dx1/dt
        A = np.array([[0.0, w], [-a0 / w, -a1]])
        B = np.array([[0.0], [1.0]])
        C = np.array([[rem[1] / w, rem[0]]])
    return A, B, C, np.array([[d]])


def cascade_from_roots(gain: float, zeros, poles) -> control.StateSpace:
    zeros = np.asarray(zeros, dtype=complex)
    poles = np.asarray(poles, dtype=complex)
    if zeros.size > poles.size:
        raise ImproperModelError("more zeros than poles: improper")
    if poles.size == 0:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[gain]])
    secs = [_section_ss(nu, de) for nu, de in _sections(zeros, poles)]
    g = abs(gain) ** (1.0 / len(secs))
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.array([[1.0]])
    for k, (a, b, c, d) in enumerate(secs):
        sg = math.copysign(1.0, gain) if k == 0 else 1.0
        b = b * math.sqrt(g) * sg
        c = c * math.sqrt(g)
        d = d * g * sg
        # series: new section driven by the output of the previous cascade
        nA = A.shape[0]
        A = np.block([[A, np.zeros((nA, a.shape[0]))], [b @ C, a]])
        B = np.vstack([B, b @ D])
        C = np.hstack([d @ C, c])
        D = d @ D
    if gain == 0.0:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.0]])
    A, B, C, _ = osborne_balance(A, B, C)
    return control.ss(A, B, C, D)


def cascade_realization(sys, name: str = "model") -> control.StateSpace:
    """A minimal, well-scaled state-space realization of a proper SISO model.

    A :class:`control.TransferFunction` is realized as a cascade of first- and
    second-order sections (scaled controllable form, poles grouped in increasing
    magnitude); a :class:`control.StateSpace` is returned unchanged after checks.

    Raises
    ------
    NotSISOError, InvalidParameterError, ModelError
        From :func:`dostudy.lti.convert.as_siso_tf`.
    ImproperModelError
        The model has more zeros than poles.
    """
    tfm = as_siso_tf(sys, name)
    num, den = tf_coefficients(tfm)
    if len(num) > len(den):
        raise ImproperModelError(
            f"{name} is improper (relative degree {len(den) - len(num)}); only proper models can be realized"
        )
    if isinstance(sys, control.StateSpace):
        return sys
    if np.all(num == 0):
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.0]])
    gain = num[0] / den[0]
    zeros = np.roots(num) if len(num) > 1 else np.array([])
    poles = np.roots(den) if len(den) > 1 else np.array([])
    return cascade_from_roots(gain, zeros, poles)


def companion_realization(tfm: control.TransferFunction) -> control.StateSpace:
    """Realization of a proper SISO TF, frequency-scaled companion form then balanced.

    ``s = w0 s_hat`` with ``w0`` the geometric mean of the nonzero pole magnitudes; the
    controllable canonical form of the normalized polynomials is mapped back by
    ``A = w0 A_hat``, ``B = w0 B_hat``.  (``control.tf2ss`` lost all accuracy on the
    14-decade coefficients of ``Q/(1-Q)`` for a 1 kHz Q filter.)
    """
    num, den = tf_coefficients(tfm)
    n = len(den) - 1
    if len(num) - 1 > n:
        raise ImproperModelError(
            f"cannot realize an improper transfer function (relative degree {n - len(num) + 1})"
        )
    num = num / den[0]
    den = den / den[0]
    if n == 0:
        return control.ss([], [], [], [[float(num[0])]])
    roots = np.roots(den)
    mags = np.abs(roots)
    mags = mags[mags > 0]
    w0 = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    k = np.arange(n + 1)
    a_hat = den / w0**k
    b = np.concatenate([np.zeros(n + 1 - len(num)), num])
    b_hat = b / w0**k
    D = b_hat[0]
    r_hat = b_hat[1:] - D * a_hat[1:]
    A_hat = np.zeros((n, n))
    A_hat[0, :] = -a_hat[1:]
    A_hat[1:, :-1] = np.eye(n - 1)
    B_hat = np.zeros((n, 1))
    B_hat[0, 0] = 1.0
    return diagonal_balance(control.ss(w0 * A_hat, w0 * B_hat, r_hat[None, :], [[D]]))


def ss_relative_degree(sys: control.StateSpace, rtol: float = 1e-9) -> int:
    """Relative degree of a SISO state-space system from its Markov parameters.

    ``d = 0`` if ``D != 0``; else the first ``k`` with ``|C A^(k-1) B|`` above
    ``rtol * |C| |B| |A|^(k-1)`` (after diagonal balancing).
    """
    D = float(np.asarray(sys.D)[0, 0])
    if D != 0.0:
        return 0
    n = sys.nstates
    if n == 0:
        raise InvalidParameterError("the zero system has no relative degree")
    bal = diagonal_balance(control.ss(sys.A, sys.B, sys.C, [[D]]))
    A, B, C = np.asarray(bal.A), np.asarray(bal.B), np.asarray(bal.C)
    norm_a = max(float(np.linalg.norm(A, 2)), 1e-300)
    ref = float(np.linalg.norm(C) * np.linalg.norm(B))
    v = B.copy()
    for k in range(1, n + 1):
        if abs(float((C @ v)[0, 0])) > rtol * ref:
            return k
        v = (A @ v) / norm_a  # keep h_k / |A|^(k-1) to avoid overflow
    raise InvalidParameterError("the system is identically zero (all Markov parameters vanish)")


def row_realization(nums: Sequence[np.ndarray], den: np.ndarray) -> control.StateSpace:
    """Observable canonical realization of the row ``[n_1/den, n_2/den, ...]`` (proper)."""
    den = np.asarray(den, dtype=float)
    a0 = den[0]
    den = den / a0
    n = len(den) - 1
    B = np.zeros((n, len(nums)))
    D = np.zeros((1, len(nums)))
    for j, num in enumerate(nums):
        num = np.asarray(num, dtype=float) / a0
        if len(num) > n + 1:
            raise ImproperModelError(
                "improper entry in a DO block; raise the relative degree of Q or the compensator"
            )
        num = np.concatenate([np.zeros(n + 1 - len(num)), num])
        D[0, j] = num[0]
        B[:, j] = num[1:] - num[0] * den[1:]
    A = np.zeros((n, n))
    A[:, 0] = -den[1:]
    A[:-1, 1:] = np.eye(n - 1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return control.ss(A, B, C, D)


def check_grid(*systems) -> np.ndarray:
    roots = []
    for s in systems:
        if isinstance(s, control.StateSpace) and s.nstates:
            roots.extend(np.linalg.eigvals(np.asarray(s.A, dtype=float)))
        elif isinstance(s, control.TransferFunction):
            roots.extend(s.poles())
            roots.extend(s.zeros())
    mags = np.abs(np.asarray(roots, dtype=complex))
    mags = mags[mags > 0]
    lo, hi = (mags.min() / 100.0, mags.max() * 100.0) if mags.size else (1e-3, 1e3)
    return np.logspace(math.log10(lo), math.log10(hi), 400)


def balanced_minimal(A, B, C, *, discrete: bool, hsv_rtol: float = HSV_RTOL, tail_rtol: float | None = None,
                     exact_scaling: bool = False):
    """Square-root balanced realization of a stable model without its modes of negligible Hankel value.

    Returns ``(A_r, B_r, C_r, hsv)``: the balanced realization of the states whose Hankel singular
    values exceed ``hsv_rtol`` times the largest, and all the Hankel singular values. With
    ``tail_rtol``, the smallest states are removed as long as twice the sum of their Hankel values
    stays within ``tail_rtol`` times the largest: the balanced-truncation bound then guarantees
    ``||G - G_r||_inf <= tail_rtol * sigma_1 <= tail_rtol * ||G||_inf`` (a cut that does not sit on
    one Hankel value near a threshold, but on the whole tail). The balanced
    form is unique up to the signs of its states (for distinct values), so two realizations of one
    model give the same reduced model to rounding: what makes the export and the margins of a
    filter the same on every machine. ``None`` if the model is not stable (no Gramians).
    """
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    # the Gramians of a badly scaled realization lose the small Hankel values to rounding (a sampled
    # DO's 3.0e-8 came out as 0 and its mode was dropped: 1e-5 pointwise error at 50 Hz); a diagonal
    # similarity first keeps them. Osborne's, of [A, B; C, 0]: balancing A alone scaled a nearly
    # decoupled state of a matched-z DO by 1e17 and wrecked its Gramians
    if exact_scaling:
        # the same scaling rounded to powers of 2: an exact similarity (unrounded, it turned the
        # Hankel value 0 of an exact cancellation into 8e-7 of the largest; see minimal_realization)
        t = 2.0 ** np.round(np.log2(osborne_balance(A, B, C)[3]))
        A, B, C = (1.0 / t)[:, None] * A * t[None, :], B / t[:, None], C * t[None, :]
    else:
        A, B, C, _ = osborne_balance(A, B, C)
    ev = np.linalg.eigvals(A)
    # a mode this close to the stability boundary (an integrator realized to rounding) has no
    # well-conditioned Gramian: left to the caller's other route
    near = (np.max(np.abs(ev)) >= 1.0 - 1e-9) if discrete else (
        np.max(ev.real) >= -1e-9 * max(1.0, float(np.max(np.abs(ev)))))
    if near:
        return None
    factors = gramian_factors(A, B, C, discrete=discrete)
    if factors is None:
        return None
    Lc, Lo = factors
    U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
    if not hsv.size or hsv[0] <= 0.0:
        return None
    r = int(np.sum(hsv > hsv_rtol * hsv[0]))
    if tail_rtol is not None:
        tail = 2.0 * np.cumsum(hsv[::-1])[::-1]  # tail[k] = 2 * sum(hsv[k:])
        r = min(r, int(np.sum(tail > tail_rtol * hsv[0])))
    inv_sqrt = 1.0 / np.sqrt(hsv[:r])
    T = (Lc @ Vt[:r].T) * inv_sqrt
    Ti = (U[:, :r].T @ Lo.T) * inv_sqrt[:, None]
    return Ti @ A @ T, Ti @ B, C @ T, hsv


def _response_error(full: control.StateSpace, red: control.StateSpace) -> float:
    """Largest relative error of ``red`` against ``full``: pointwise on ``check_grid`` in s; in z up to
    Nyquist, relative to the peak gain."""
    dt = full.dt
    if is_discrete(full) and dt is not True:
        nyq = math.pi / float(dt)
        angles = np.abs(np.angle(np.linalg.eigvals(np.asarray(full.A, dtype=float)))) / float(dt)
        w = np.unique(np.concatenate([np.geomspace(1e-6 * nyq, nyq, 800), angles[angles > 0]]))
        z = np.exp(1j * w * float(dt))

        def resp(m):
            A_, B_, C_, D_ = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (m.A, m.B, m.C, m.D))
            if not A_.size:
                return np.full(z.shape, D_[0, 0], dtype=complex)
            n = A_.shape[0]
            return np.array([(C_ @ np.linalg.solve(zz * np.eye(n) - A_, B_))[0, 0] + D_[0, 0] for zz in z])

        h_full, h_red = resp(full), resp(red)
        # relative to the peak gain, as the filter export checks: a sampled filter's zeros near the
        # unit circle make a pointwise relative error meaningless there (an exact cancellation of a
        # matched-z DO: 3.6e-4 pointwise, 4.7e-10 of the peak)
        return float(np.max(np.abs(h_full - h_red)) / max(float(np.max(np.abs(h_full))), 1e-300))
    else:
        w = check_grid(full)
        h_full, h_red = freqresp(full, w), freqresp(red, w)
    return float(np.max(np.abs(h_full - h_red) / np.maximum(np.abs(h_full), 1e-300)))


def minimal_realization(sys: control.StateSpace, rtol: float, *, hsv_rtol: float = HSV_RTOL,
                        tail_rtol: float | None = None) -> control.StateSpace:
    """A minimal realization of ``sys`` (continuous or discrete) when it reproduces ``sys`` to ``rtol``.

    A stable model gets the balanced realization without its negligible Hankel modes
    (:func:`balanced_minimal`): exactly cancelling pole-zero pairs go, and the result does not
    depend on the realization ``sys`` came in. An unstable one goes through ``control.minreal``
    (slycot). Either way the reduced model is accepted only if its frequency response (in s on
    :func:`check_grid` pointwise, in z on the unit circle up to Nyquist relative to the peak gain)
    agrees with ``sys``'s to ``rtol / REDUCTION_MARGIN`` (:data:`REDUCTION_MARGIN`: an error close
    to ``rtol`` is rounding that the BLAS kernel decides); otherwise ``sys`` is returned unchanged.
    The sample time is kept.

    ``tail_rtol`` (a stable model only) also removes the smallest modes as long as the
    balanced-truncation bound (:func:`balanced_minimal`) stays within ``tail_rtol`` of the largest
    Hankel value, and the reduced model is then accepted at ``max(rtol, tail_rtol)``. Why: a
    design can carry pole-zero pairs that cancel in exact arithmetic but that the
    rounding of an upstream synthesis splits, differently under each BLAS kernel; their Hankel
    values land anywhere from 1e-16 to 1e-8 of the largest (the NSS DO: 6.9e-10 on one kernel,
    1.0e-8 on another), and one threshold among them makes the order of the same model differ
    between machines. The bound is relative to the peak gain: where a loop needs the model
    pointwise at low gain (a DO in front of a high-gain plant), leave it ``None``.
    """
    if not isinstance(sys, control.StateSpace):
        raise ModelError(f"minimal_realization needs a control.StateSpace, got {type(sys).__name__}")
    if sys.nstates == 0:
        return sys
    dt = sys.dt
    discrete = is_discrete(sys)
    D = np.atleast_2d(np.asarray(sys.D, dtype=float))
    bal = balanced_minimal(sys.A, sys.B, sys.C, discrete=discrete, hsv_rtol=hsv_rtol, tail_rtol=tail_rtol)
    # the Gramians' small Hankel values carry errors of ~sqrt(eps) in one scaling and not in the
    # other: an exact cancellation (the response unchanged to EXACT_REDUCTION_RTOL) found with the
    # exact power-of-2 scaling wins over the plain Osborne scaling
    exact = balanced_minimal(sys.A, sys.B, sys.C, discrete=discrete, hsv_rtol=hsv_rtol, tail_rtol=tail_rtol,
                             exact_scaling=True)
    if exact is not None and (bal is None or exact[0].shape[0] < bal[0].shape[0]):
        Ae, Be, Ce, _ = exact
        cand = control.ss(Ae, Be, Ce, D, dt) if Ae.size else control.ss([], [], [], D, dt)
        if _response_error(sys, cand) <= min(rtol, EXACT_REDUCTION_RTOL):
            return cand
    if bal is not None:
        Ar, Br, Cr, _ = bal
        if Ar.shape[0] == sys.nstates:
            return sys  # already minimal: kept as it came
        red = control.ss(Ar, Br, Cr, D, dt) if Ar.size else control.ss([], [], [], D, dt)
    else:
        try:
            red = control.minreal(sys, tol=None, verbose=False)
        except Exception:  # noqa: BLE001 - slycot/numerical failure: keep the full realization
            return sys
        red = control.ss(red.A, red.B, red.C, red.D, dt)
    if red.nstates == sys.nstates:
        return sys
    if tail_rtol is None:
        # an exact cancellation's removal changes the response only by the rounding of the balancing
        # similarity, which depends on the BLAS kernel: one 8-state DO came out 8.1e-9 from its
        # truncation on one kernel and 1.9e-8 on another, against rtol 1e-8, so its order was 7 or 8.
        # A candidate within REDUCTION_MARGIN of the tolerance is decided by the machine: it is refused
        return red if _response_error(sys, red) <= rtol / REDUCTION_MARGIN else sys
    return red if _response_error(sys, red) <= max(rtol, tail_rtol) else sys


def minimal_if_exact(sys: control.StateSpace, rtol: float) -> control.StateSpace:
    """:func:`minimal_realization` (kept for its callers)."""
    return minimal_realization(sys, rtol)

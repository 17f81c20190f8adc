"""The fictitious plant ``P = P_id P_n^-1`` of eq. (3), with an honest record of its cancellations.

Kim & Suh (2020), Section 2.2: the Q filter sees the single plant ``P = P_id P_n^-1``. Its zeros
are the roots of ``num P_id`` and ``den P_n``, its poles those of ``den P_id`` and ``num P_n``;
a stable pole-zero pair that is close cancels, an unstable one only when it is one shared root
(:func:`factor_fictitious_plant`), so that the synthesis and Theorem 1 see the true plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import ImproperModelError, InvalidParameterError, NotStabilizableError, UnstableInverseError
from ..lti.convert import as_siso_tf, is_discrete, tf_coefficients
from ..lti.realize import cascade_from_roots
from ..models.classify import classify
from .plant import common_timebase

__all__ = [
    "Cancellation",
    "FictitiousPlant",
    "fictitious_plant",
    "factor_fictitious_plant",
    "refuse_unstable_inverse",
    "refuse_fragile_pairs",
    "CANCEL_RTOL",
    "FRAGILE_PAIR_RTOL",
    "EXACT_CANCEL_RTOL",
]

#: Default relative tolerance under which a zero and a pole of ``P_id P_n^-1`` cancel.
CANCEL_RTOL = 1e-6
#: Largest relative backward error at which an *unstable* (or marginal) pole-zero pair of
#: ``P_id P_n^-1`` counts as one shared root: each root, put into the other polynomial, leaves a
#: residual of at most this fraction of ``sum |a_i| |x|^i`` (rounding). A pair that is merely
#: close (e.g. ZOH zeros of ``P_id,d`` and ``P_n,d``, 3e-7 apart) is kept. In z every root of a
#: finely sampled model sits near ``z = 1``, where a distinct root can leave a small residual: a
#: ZOH zero with a half-sample delay 5.4e-8 from the mapped non-minimum-phase zero of ``P_n,d`` left
#: 8.1e-11 (and was cancelled at the former 1e-10), while the poles ``e^{pT}`` the two ZOHs share
#: leave 6e-14 to 1.7e-13.
EXACT_CANCEL_RTOL = 1e-12

#: An unstable pole of ``P`` with a zero closer than this (relative) is refused by
#: :func:`refuse_fragile_pairs`: a Q that stabilizes it has almost no margin (an NMP ``P_n,d`` with
#: the exact inverse: its outside zero becomes a pole of ``P`` 3.9e-6 from a ZOH zero of ``P_id,d``;
#: the certified Q gave |z| = 0.992 on the design plant and 1.018 on the same ratio built otherwise).
FRAGILE_PAIR_RTOL = 1e-4


@dataclass(frozen=True)
class Cancellation:
    """One pole-zero pair of ``P_id P_n^-1`` that was cancelled (or, ``cancelled=False``, kept).

    Attributes
    ----------
    zero, pole : complex
        The zero (a root of ``num P_id`` or ``den P_n``) and the pole (a root of ``den P_id`` or
        ``num P_n``) [rad/s, or ``z`` in discrete time].
    distance : float
        ``|zero - pole|``.
    stable : bool
        Both roots strictly stable (``Re < 0``; discrete time ``|z| < 1``).
    backward_error : float
        The larger relative residual of each root put into the other's polynomial (0: the same
        root to rounding).
    cancelled : bool
        ``True`` when removed: a stable pair within ``cancel_rtol``, or an unstable pair that is one
        root (``backward_error <= EXACT_CANCEL_RTOL``). ``False``: an unstable pair within
        ``cancel_rtol`` that is not the same root, kept so that Theorem 1 is checked on the true
        plant.
    """

    zero: complex
    pole: complex
    distance: float
    stable: bool
    backward_error: float
    cancelled: bool


@dataclass(frozen=True)
class FictitiousPlant:
    """``P = P_id P_n^-1`` (minimal) with the record of every pole-zero pair it cancelled or kept.

    Attributes
    ----------
    P : control.StateSpace
    cancellations : tuple of Cancellation
        Every near pair found (``cancelled`` tells which were removed).
    """

    P: control.StateSpace
    cancellations: tuple

    @property
    def kept_unstable(self) -> tuple:
        """The unstable near pairs that were kept (not one shared root)."""
        return tuple(c for c in self.cancellations if not c.cancelled)


def _backward_error(x: complex, poly: np.ndarray) -> float:
    """``|poly(x)| / sum |a_i| |x|^i``: the relative residual of ``x`` as a root of ``poly``."""
    poly = np.asarray(poly, dtype=float)
    mags = np.abs(poly) * np.abs(x) ** np.arange(poly.size - 1, -1, -1)
    scale = float(np.sum(mags))
    return float(abs(np.polyval(poly, x)) / scale) if scale > 0 else 0.0


def _is_stable_root(r: complex, discrete: bool) -> bool:
    return bool(abs(r) < 1.0) if discrete else bool(r.real < 0.0)


def _cancel(zeros, poles, rtol: float, *, discrete: bool = False, zero_polys=None, pole_polys=None):
    """Cancel near pole-zero pairs; an unstable pair only when it is one shared root.

    ``zero_polys[i]`` / ``pole_polys[j]`` are the polynomials the ``i``-th zero / ``j``-th pole is a
    root of (for the backward-error test); ``None``: every unstable pair within ``rtol`` cancels
    (used for a product's own factors, where the pair is the same root by construction).
    Returns ``(kept zeros, kept poles, records)``.
    """
    zeros = list(np.asarray(zeros, dtype=complex))
    poles = list(np.asarray(poles, dtype=complex))
    zpolys = list(zero_polys) if zero_polys is not None else [None] * len(zeros)
    ppolys = list(pole_polys) if pole_polys is not None else [None] * len(poles)
    allr = np.abs(np.array(zeros + poles)) if zeros or poles else np.array([1.0])
    floor = 1e-8 * max(float(np.max(allr)), 1e-300)
    kept_z = []
    records = []
    for z, zp in zip(zeros, zpolys, strict=True):
        if poles:
            d = np.abs(np.array(poles) - z)
            i = int(np.argmin(d))
            p, pp = poles[i], ppolys[i]
            if d[i] <= rtol * max(abs(z), abs(p), floor):
                stable = _is_stable_root(z, discrete) and _is_stable_root(p, discrete)
                be = 0.0
                if zp is not None and pp is not None:
                    be = max(_backward_error(z, pp), _backward_error(p, zp))
                cancel = stable or be <= EXACT_CANCEL_RTOL
                records.append(Cancellation(zero=complex(z), pole=complex(p), distance=float(d[i]),
                                            stable=stable, backward_error=be, cancelled=cancel))
                if cancel:
                    poles.pop(i)
                    ppolys.pop(i)
                    continue
        kept_z.append(z)
    return np.array(kept_z, dtype=complex), np.array(poles, dtype=complex), tuple(records)


def fictitious_plant(P_id, P_n, *, cancel_rtol: float = CANCEL_RTOL) -> control.StateSpace:
    """The plant ``P = P_id P_n^-1`` seen by the Q filter (eq. 3), as a minimal realization.

    ``factor_fictitious_plant(...).P``; :func:`factor_fictitious_plant` also returns the record of
    every pole-zero cancellation.

    Examples
    --------
    >>> from dostudy.models import hdd_models
    >>> from dostudy.synthesis import fictitious_plant
    >>> m = hdd_models()
    >>> P = fictitious_plant(m.P_id, m.P_n)  # P_id = P_n P_r, so P = P_r (eq. 26)
    >>> P.nstates, round(float(abs(P(0))), 6)
    (2, 1.0)
    """
    return factor_fictitious_plant(P_id, P_n, cancel_rtol=cancel_rtol).P


def factor_fictitious_plant(P_id, P_n, *, cancel_rtol: float = CANCEL_RTOL) -> FictitiousPlant:
    """The plant ``P = P_id P_n^-1`` seen by the Q filter (eq. 3), and its pole-zero cancellations.

    The zeros of ``P`` are the roots of ``num(P_id)`` and ``den(P_n)``, its poles the
    roots of ``den(P_id)`` and ``num(P_n)``, each polynomial factored separately (more
    accurate than factoring the product). A *stable* zero and pole cancel when
    ``|z - p| <= cancel_rtol * max(|z|, |p|)``. An *unstable* (or marginal) pair cancels only
    when it is one shared root to rounding (each root leaves a relative residual
    ``<= EXACT_CANCEL_RTOL`` in the other's polynomial), as for ``P_id = P_n P_r`` in continuous
    time with an unstable or non-minimum-phase ``P_n``; a pair that is merely close (ZOH does not
    preserve zeros: ``P_id,d`` and ``P_n,d`` zeros 3e-7 apart) is kept, so that the synthesis and
    Theorem 1 see the true plant. The result is realized by
    :func:`dostudy.lti.realize.cascade_realization` (cascade of sections).

    Parameters
    ----------
    P_id, P_n : control.TransferFunction or control.StateSpace
        Identified plant and nominal model, SISO, ``P_n != 0``; both continuous-time, or both
        discrete-time with the same sample time (e.g. both sampled by
        :func:`~dostudy.lti.sampling.zoh_with_delay`): the roots are then in ``z`` and the
        result keeps the ``dt``.
    cancel_rtol : float
        Relative pole-zero cancellation tolerance (default :data:`CANCEL_RTOL`). Raise
        it when ``P_id`` was built numerically with repeated roots.

    Returns
    -------
    FictitiousPlant
        ``P`` (minimal, no shared root left) and ``cancellations``, every near pair found.

    Raises
    ------
    NotSISOError
        A model is not SISO.
    ImproperModelError
        ``P`` is improper: relative degree ``d(P_id) - d(P_n) < 0``.
    InvalidParameterError
        NaN/inf coefficients, ``P_n = 0``, an invalid tolerance, or ``P_id`` and ``P_n`` on
        different time bases.

    Examples
    --------
    >>> from dostudy.models import hdd_models
    >>> from dostudy.synthesis import fictitious_plant
    >>> m = hdd_models()
    >>> P = fictitious_plant(m.P_id, m.P_n)  # P_id = P_n P_r, so P = P_r (eq. 26)
    >>> P.nstates, round(float(abs(P(0))), 6)
    (2, 1.0)
    """
    if not (0.0 < cancel_rtol < 0.1):
        raise InvalidParameterError(f"cancel_rtol must be in (0, 0.1), got {cancel_rtol!r}")
    dt = common_timebase([("P_id", P_id), ("P_n", P_n)])
    tid = as_siso_tf(P_id, "P_id", allow_discrete=dt is not None)
    tn = as_siso_tf(P_n, "P_n", allow_discrete=dt is not None)
    nid, did = tf_coefficients(tid)
    nn, dn = tf_coefficients(tn)
    if np.all(nn == 0):
        raise InvalidParameterError("P_n is identically zero and has no inverse")
    if np.all(nid == 0):
        raise InvalidParameterError("P_id is identically zero: the fictitious plant P_id P_n^-1 is zero")
    d_id = len(did) - len(nid)
    d_n = len(dn) - len(nn)
    if d_id - d_n < 0:
        raise ImproperModelError(
            f"P = P_id P_n^-1 is improper: relative degree d(P_id) - d(P_n) = {d_id} - {d_n} "
            f"= {d_id - d_n} < 0; "
            "the nominal model must not have a larger relative degree than the identified plant"
        )

    def rts(p):
        return np.roots(p) if len(p) > 1 else np.array([], dtype=complex)

    sources = ((nid, rts(nid)), (dn, rts(dn)))
    sinks = ((did, rts(did)), (nn, rts(nn)))
    zeros = np.concatenate([r for _, r in sources])
    poles = np.concatenate([r for _, r in sinks])
    zero_polys = [poly for poly, r in sources for _ in r]
    pole_polys = [poly for poly, r in sinks for _ in r]
    gain = (nid[0] * dn[0]) / (did[0] * nn[0])
    zeros, poles, records = _cancel(zeros, poles, cancel_rtol, discrete=dt is not None,
                                    zero_polys=zero_polys, pole_polys=pole_polys)
    P = cascade_from_roots(float(gain), zeros, poles)
    if dt is not None:
        # the cascade is algebraic in the variable: the same sections realize the function of z
        P = control.ss(P.A, P.B, P.C, P.D, dt)
    return FictitiousPlant(P=P, cancellations=records)


def refuse_unstable_inverse(P_n) -> None:
    """Raise :class:`~dostudy.errors.UnstableInverseError` for a non-minimum-phase ``P_n``.

    Its exact inverse is unstable: ``P = P_id P_n^-1`` keeps unstable poles and a DO realized on
    ``P_n^-1`` is not internally stable; the message names the all-pass based inverse.
    """
    discrete = is_discrete(P_n)
    cls = classify(P_n)
    if cls.minimum_phase:
        return
    outside = [complex(z) for z in np.atleast_1d(cls.zeros) if (abs(z) >= 1.0 if discrete else z.real >= 0.0)]
    shown = ", ".join(f"{z.real:.6g}{z.imag:+.3g}j" for z in outside[:4])
    raise UnstableInverseError(
        f"P_n is non-minimum phase (zeros with {'|z| >= 1' if discrete else 'Re >= 0'}: {shown}): the exact "
        "inverse P_n^-1 is unstable, so P = P_id P_n^-1 keeps unstable poles and a DO realized with it is "
        "not internally stable; use inverse_model='allpass' (the all-pass based inverse of eq. 16, which "
        "the realized DO uses), or allow_unstable_inverse=True to study the exact-inverse design anyway"
    )


def refuse_fragile_pairs(P, rtol: float = FRAGILE_PAIR_RTOL) -> None:
    """Raise :class:`~dostudy.errors.NotStabilizableError` when ``P`` has an unstable (or marginal)
    pole with a zero within ``rtol`` of it (relative).

    Such a pair is all but a cancelled unstable mode: the pole is nearly unobservable, and a Q that
    stabilizes it does so with a loop that a relative change of ``P`` far below any model error
    (1e-9) destabilizes. Theorem 1 would hold on the design plant and fail on the plant. The
    message names the all-pass based inverse (the usual cause: the exact inverse of a
    non-minimum-phase ``P_n,d``, whose outside zero ZOH does not share with ``P_id,d``).
    """
    discrete = is_discrete(P)
    poles = np.atleast_1d(np.asarray(P.poles(), dtype=complex))
    zeros = np.atleast_1d(np.asarray(P.zeros(), dtype=complex))
    if not (poles.size and zeros.size):
        return
    for p in poles:
        if _is_stable_root(p, discrete):
            continue
        dist = float(np.min(np.abs(zeros - p)))
        if dist <= rtol * max(abs(p), 1e-300):
            raise NotStabilizableError(
                f"P = P_id P_n^-1 has an unstable pole at {p.real:.8g}{p.imag:+.3g}j with a zero "
                f"{dist / abs(p):.1e} (relative) away: the mode is all but cancelled, and a Q that "
                "stabilizes it keeps no margin (a relative change of P far below any model error "
                "would destabilize the loop); use inverse_model='allpass', or give P_id and P_n that "
                "share the root exactly"
            )

"""Classification and factorization of SISO models: Definition 1, Table 3 and eq. (15), in s and in z.

Kim & Suh (2020): stable/unstable, minimum/non-minimum phase, strictly proper/bi-proper
(by relative degree, Definition 1), the four rows of Table 3, the factorization
``P_n = gain B_s B_us / A`` (eq. 15) and the mirror ``B_bar(s) = B_us(-s)`` of eq. (16).

Discrete-time models (``dt > 0`` [s])
-------------------------------------
The same definitions with the unit circle as the boundary: stable = every pole inside,
minimum phase = every finite zero inside, a root with ``||z| - 1| <= tol`` is *on* the circle
(``marginal_*``; :func:`factorize` raises :class:`~dostudy.errors.UnitCircleError`).  The
relative degree is ``deg den - deg num`` of the rational function in ``z``: the delay in
samples from the input to the first nonzero Markov parameter (0 = direct feed-through, 1 for
a ZOH model without input delay, ``1 + n`` with ``n`` whole samples of delay).  Eq. (15) splits
the zeros at the unit circle, and the mirror of eq. (16) is the reciprocal polynomial

``B_bar(z) = z^m B_us(1/z)``  (``m = deg B_us``; the coefficients reversed),

whose roots are ``1/conj(z_i)`` (inside the circle) for the roots ``z_i`` of ``B_us``.  This
normalization makes ``B_us/B_bar`` all-pass with ``|B_us(e^{jw})/B_bar(e^{jw})| = 1`` for all
``w`` and ``B_us(1)/B_bar(1) = 1`` (unit DC gain, as ``B_us(0)/B_bar(0) = 1`` in s); ``B_bar``
is not monic, its leading coefficient is ``B_us(0) = prod(-z_i)``.

:func:`sampling_zeros` separates the zeros of a sampled model into the images ``e^{z dt}``
of the continuous zeros and the zeros created by the sampling (and the input delay).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import ImaginaryAxisError, ImproperModelError, ModelError, UnitCircleError
from ..lti.convert import as_siso_tf, tf_coefficients

__all__ = [
    "Properness",
    "ModelType",
    "ModelClass",
    "classify",
    "Factorization",
    "factorize",
    "mirror_polynomial",
    "mirrored_model",
    "SamplingZeros",
    "sampling_zeros",
    "IMAG_AXIS_TOL",
]

#: Relative tolerance on ``|Re(root)| / max(1, |root|)`` under which a root counts as
#: lying on the imaginary axis; for a discrete model, on ``||root| - 1|`` (the unit circle).
IMAG_AXIS_TOL = 1e-9


class Properness(enum.Enum):
    """Definition 1 of the paper, by relative degree ``d``."""

    STRICTLY_PROPER = "strictly proper"  # d > 0
    BIPROPER = "bi-proper"  # d = 0
    IMPROPER = "improper"  # d < 0


class ModelType(enum.Enum):
    """The four rows of Table 3 (each holds for stable and unstable models)."""

    MP_BIPROPER = "minimum phase, bi-proper"
    MP_STRICTLY_PROPER = "minimum phase, strictly proper"
    NMP_BIPROPER = "non-minimum phase, bi-proper"
    NMP_STRICTLY_PROPER = "non-minimum phase, strictly proper"

    @property
    def minimum_phase(self) -> bool:
        return self in (ModelType.MP_BIPROPER, ModelType.MP_STRICTLY_PROPER)

    @property
    def biproper(self) -> bool:
        return self in (ModelType.MP_BIPROPER, ModelType.NMP_BIPROPER)

    @classmethod
    def of(cls, minimum_phase: bool, biproper: bool) -> ModelType:
        if minimum_phase:
            return cls.MP_BIPROPER if biproper else cls.MP_STRICTLY_PROPER
        return cls.NMP_BIPROPER if biproper else cls.NMP_STRICTLY_PROPER


def _on_axis(roots: np.ndarray, tol: float) -> np.ndarray:
    return np.abs(roots.real) <= tol * np.maximum(1.0, np.abs(roots))


def _on_circle(roots: np.ndarray, tol: float) -> np.ndarray:
    return np.abs(np.abs(roots) - 1.0) <= tol


def _siso(sys) -> tuple[np.ndarray, np.ndarray, float]:
    """Trimmed ``(num, den)`` and the sample time [s] (0 for continuous time, 1 for ``dt=True``)."""
    tfm = as_siso_tf(sys, allow_discrete=True)
    num, den = tf_coefficients(tfm)
    dt = 1.0 if tfm.dt is True else float(tfm.dt or 0.0)
    return num, den, dt


def _boundary(roots: np.ndarray, tol: float, dt: float) -> np.ndarray:
    """Mask of the roots on the stability boundary: imaginary axis (dt = 0) or unit circle."""
    if not roots.size:
        return np.zeros(0, dtype=bool)
    return _on_circle(roots, tol) if dt > 0 else _on_axis(roots, tol)


def _inside(roots: np.ndarray, dt: float) -> np.ndarray:
    """Mask of the roots in the stable region: open left half plane or open unit disc."""
    return np.abs(roots) < 1.0 if dt > 0 else roots.real < 0


@dataclass(frozen=True)
class ModelClass:
    """Classification of a SISO model (Definition 1 and Table 3).

    ``stable`` / ``minimum_phase`` are False when a pole / zero is on the imaginary
    axis (the unit circle for ``dt > 0``); ``marginal_poles`` / ``marginal_zeros`` then say so.
    ``dt`` is the sample time [s] (0 for a continuous model); ``poles`` and ``zeros`` are in
    ``z`` for a discrete model.
    """

    stable: bool
    minimum_phase: bool
    properness: Properness
    relative_degree: int
    order: int
    poles: np.ndarray
    zeros: np.ndarray
    marginal_poles: bool
    marginal_zeros: bool
    dt: float = 0.0

    @property
    def model_type(self) -> ModelType:
        """Row of Table 3; raises for an improper model."""
        if self.properness is Properness.IMPROPER:
            raise ImproperModelError(
                f"improper model (relative degree {self.relative_degree}) has no Table 3 row"
            )
        return ModelType.of(self.minimum_phase, self.properness is Properness.BIPROPER)


def classify(sys, tol: float = IMAG_AXIS_TOL) -> ModelClass:
    """Classify a SISO model: stability, phase, properness, relative degree.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO model, continuous-time or discrete-time (``dt > 0`` [s]: stability and phase
        with respect to the unit circle, relative degree in ``z``; module docstring).
    tol : float
        Relative tolerance for a root to count as on the imaginary axis; for a discrete
        model, tolerance on ``||z| - 1|`` for a root on the unit circle.

    Examples
    --------
    >>> import control
    >>> from dostudy.models.classify import classify
    >>> c = classify(control.tf([1.0, -1.0], [1.0, 3.0, 2.0]))  # (s - 1) / ((s + 1)(s + 2))
    >>> c.stable, c.minimum_phase, c.relative_degree, c.model_type.name
    (True, False, 1, 'NMP_STRICTLY_PROPER')

    In ``z``: ``(z + 2) / (z (z - 0.5))`` has a zero outside the unit circle.

    >>> c = classify(control.tf([1.0, 2.0], [1.0, -0.5, 0.0], 0.1))
    >>> c.stable, c.minimum_phase, c.relative_degree, c.model_type.name
    (True, False, 1, 'NMP_STRICTLY_PROPER')
    """
    num, den, dt = _siso(sys)
    d = (len(den) - 1) - (len(num) - 1)
    poles = np.roots(den) if len(den) > 1 else np.array([], dtype=complex)
    zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    mp = _boundary(poles, tol, dt).any()
    mz = _boundary(zeros, tol, dt).any()
    stable = bool(np.all(_inside(poles, dt))) and not mp
    minimum_phase = bool(np.all(_inside(zeros, dt))) and not mz
    prop = (
        Properness.STRICTLY_PROPER if d > 0 else Properness.BIPROPER if d == 0 else Properness.IMPROPER
    )
    return ModelClass(stable, minimum_phase, prop, d, len(den) - 1, poles, zeros, bool(mp), bool(mz), dt)


@dataclass(frozen=True)
class Factorization:
    """``P_n = B_s B_us / A`` (eq. 15), polynomials highest power first.

    ``gain`` is kept separately so that ``B_s`` and ``B_us`` are monic:
    ``P_n = gain * B_s * B_us / A``.  ``dt`` [s] is 0 for polynomials in ``s``, the sample time
    for polynomials in ``z`` (``B_s``: zeros inside the unit circle, ``B_us``: outside).
    """

    gain: float
    B_s: np.ndarray
    B_us: np.ndarray
    A: np.ndarray
    dt: float = 0.0


def factorize(sys, tol: float = IMAG_AXIS_TOL) -> Factorization:
    """Split the numerator of a SISO model into stable and unstable zeros (eq. 15).

    For a discrete model (``dt > 0`` [s]) the split is at the unit circle: ``B_s`` holds the
    zeros with ``|z| < 1``, ``B_us`` those with ``|z| > 1``.

    Raises
    ------
    ImaginaryAxisError
        A zero lies on the imaginary axis: it is neither stable nor mirrorable and the
        inverse of eqs. (16)-(18) does not exist. Move the zero off the axis.
    UnitCircleError
        (a subclass of :class:`ImaginaryAxisError`) A zero of a discrete model lies on the
        unit circle, e.g. the sampling zero at exactly ``z = -1`` of a ZOH double integrator.

    Examples
    --------
    >>> import control
    >>> from dostudy.models.classify import factorize
    >>> f = factorize(control.tf([2.0, 2.0, -4.0], [1.0, 4.0, 3.0]))  # 2 (s + 2)(s - 1) / ((s + 1)(s + 3))
    >>> float(f.gain), f.B_s.round(9).tolist(), f.B_us.round(9).tolist(), f.A.tolist()
    (2.0, [1.0, 2.0], [1.0, -1.0], [1.0, 4.0, 3.0])
    """
    num, den, dt = _siso(sys)
    lead_den = den[0]
    zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    on = _boundary(zeros, tol, dt)
    if on.any():
        if dt > 0:
            raise UnitCircleError(
                f"zero(s) on the unit circle at z = {np.round(zeros[on], 6)} (| |z| - 1 | <= {tol:g}): "
                "the all-pass based inverse (eqs. 16-18) needs every zero strictly inside or outside "
                "the circle; change the sampling (rate, hold, delay) or move the zero off the circle"
            )
        raise ImaginaryAxisError(
            f"zero(s) on the imaginary axis at {np.round(zeros[on], 6)}: the all-pass based inverse "
            "(eqs. 16-18) needs every zero strictly inside a half plane"
        )
    inside = _inside(zeros, dt)
    stable_z = zeros[inside]
    unstable_z = zeros[~inside]
    B_s = np.real_if_close(np.poly(stable_z)) if stable_z.size else np.array([1.0])
    B_us = np.real_if_close(np.poly(unstable_z)) if unstable_z.size else np.array([1.0])
    return Factorization(
        gain=float(num[0] / lead_den),
        B_s=np.real(B_s).astype(float),
        B_us=np.real(B_us).astype(float),
        A=den / lead_den,
        dt=dt,
    )


def mirrored_model(sys, tol: float = IMAG_AXIS_TOL) -> control.TransferFunction:
    """Minimum-phase counterpart ``gain B_s B_bar / A`` of a SISO model (eqs. 15-17).

    ``B_bar(s) = B_us(-s)`` carries the mirror images of the unstable zeros, so
    ``sys = mirrored_model(sys) * B_us/B_bar`` with an all-pass ``B_us/B_bar`` of unit DC
    gain; ``1/mirrored_model(sys)`` is the all-pass based inverse of eq. (16). For a
    minimum-phase model this is the model itself.  For a discrete model (``dt > 0``)
    ``B_bar(z) = z^m B_us(1/z)`` (zeros ``1/conj(z_i)``, all-pass of modulus 1 on the unit
    circle and unit DC gain at ``z = 1``; module docstring) and the result keeps ``dt``.

    Raises
    ------
    ImaginaryAxisError
        A zero on the imaginary axis, or (:class:`~dostudy.errors.UnitCircleError`) on the
        unit circle (see :func:`factorize`).

    Examples
    --------
    ``(z - 2) / (z (z - 0.5))``: the zero at 2 becomes 1/2, the all-pass ``(z - 2)/(1 - 2 z)``
    is 1 at ``z = 1``.

    >>> import control
    >>> M = mirrored_model(control.tf([1.0, -2.0], [1.0, -0.5, 0.0], 0.1))
    >>> M.num[0][0].tolist(), M.den[0][0].tolist(), M.dt
    ([-2.0, 1.0], [1.0, -0.5, 0.0], 0.1)
    """
    f = factorize(sys, tol)
    discrete = f.dt > 0
    B_bar = mirror_polynomial(f.B_us, discrete=discrete)
    if discrete:
        return control.tf(f.gain * np.polymul(f.B_s, B_bar), f.A, f.dt)
    return control.tf(f.gain * np.polymul(f.B_s, B_bar), f.A)


def mirror_polynomial(poly, *, discrete: bool = False) -> np.ndarray:
    """The mirror ``B_bar`` of eq. (16) (highest power first): ``p(-s)``, or ``z^m p(1/z)`` in z.

    Continuous (default): the coefficients of ``p(-s)``, whose roots are the mirror images
    ``-conj(z)`` of the roots ``z`` of ``p`` about the imaginary axis.  ``discrete=True``: the
    reciprocal polynomial ``z^m p(1/z)`` (``m = deg p``, the coefficients reversed), whose roots
    are ``1/conj(z)`` (the mirror images about the unit circle, for real coefficients) and
    which equals ``p`` at ``z = 1`` and in modulus on the whole unit circle.

    Examples
    --------
    >>> mirror_polynomial([1.0, -2.0])  # s - 2  ->  -s - 2
    array([-1., -2.])
    >>> mirror_polynomial([1.0, -2.0], discrete=True)  # z - 2  ->  1 - 2 z (zero at 1/2)
    array([-2.,  1.])
    """
    poly = np.asarray(poly, dtype=float)
    if discrete:
        return poly[::-1].copy()
    n = len(poly) - 1
    return poly * (-1.0) ** (n - np.arange(n + 1))


@dataclass(frozen=True)
class SamplingZeros:
    """The zeros of a sampled model, split into images of the continuous zeros and sampling zeros.

    Attributes
    ----------
    dt : float
        Sample time [s] of the discrete model.
    sampling : numpy.ndarray
        Zeros of the discrete model (in ``z``) with no counterpart among the images
        ``e^{z_c dt}`` of the continuous zeros ``z_c``: created by the sampling (ZOH of a
        relative degree ``d`` plant adds ``d - 1``) and by a fractional input delay (one more).
        Sorted by decreasing modulus.
    intrinsic : numpy.ndarray
        The discrete zeros matched to the continuous zeros (same order as ``mapped``).
    mapped : numpy.ndarray
        ``e^{z_c dt}`` of the continuous zeros; they equal ``intrinsic`` only as ``dt -> 0``
        (ZOH maps poles exactly, zeros only approximately).
    """

    dt: float
    sampling: np.ndarray
    intrinsic: np.ndarray
    mapped: np.ndarray

    @property
    def outside(self) -> np.ndarray:
        """Sampling zeros outside the unit circle (they make the discrete model non-minimum phase)."""
        return self.sampling[np.abs(self.sampling) > 1.0]


def sampling_zeros(P_c, P_d, *, pole_tol: float = 1e-9) -> SamplingZeros:
    """Zeros of a sampled model ``P_d`` that are not images ``e^{z dt}`` of the zeros of ``P_c``.

    The discrete zeros are assigned one to one to the images of the finite continuous zeros
    (minimum total distance, :func:`scipy.optimize.linear_sum_assignment`); the unassigned ones
    are the sampling zeros.  As a guard against a ``P_d`` that is not a sample of ``P_c``, every
    pole image ``e^{p dt}`` must be a root of the denominator ``a_d`` of ``P_d``, to the backward
    error ``|a_d(z)| / sum_k |a_k| |z|^k <= pole_tol`` (extra poles, e.g. at ``z = 0`` for the
    delay states, are allowed).

    Parameters
    ----------
    P_c : control.TransferFunction or control.StateSpace
        SISO continuous-time model, without the input delay (``e^{-s delay}`` has no zeros).
    P_d : control.TransferFunction or control.StateSpace
        Its discrete model (``dt > 0`` [s]), e.g. :func:`dostudy.lti.sampling.zoh_with_delay`.
    pole_tol : float
        Backward-error tolerance of the pole check (a 1 % error in ``dt`` on the HDD ``P_n`` at
        26.4 kHz gives 1.2e-6, 0.1 % gives 1.2e-7).

    Raises
    ------
    ModelError
        ``P_c`` is discrete or ``P_d`` continuous, ``P_d`` has fewer zeros than ``P_c``, or a
        pole image of ``P_c`` is not a pole of ``P_d`` (wrong ``dt`` or not the same plant).

    Examples
    --------
    ZOH of ``1/s^2`` at ``dt = 0.1``: ``0.005 (z + 1) / (z - 1)^2``, one sampling zero at -1.

    >>> import control
    >>> from dostudy.lti.sampling import zoh_with_delay
    >>> P = control.tf([1.0], [1.0, 0.0, 0.0])
    >>> sampling_zeros(P, zoh_with_delay(P, 0.1)).sampling.round(12).tolist()
    [-1.0]
    """
    cont = classify(P_c)
    disc = classify(P_d)
    if cont.dt != 0:
        raise ModelError(f"P_c must be the continuous-time model (dt=0), got dt={cont.dt}")
    if disc.dt == 0:
        raise ModelError("P_d must be a discrete-time model (dt > 0); sample P_c first (zoh_with_delay)")
    dt = disc.dt
    _, den_d, _ = _siso(P_d)
    for p in np.exp(cont.poles * dt):
        # backward error of p as a root of den_d: insensitive to repeated poles, whose computed
        # roots are accurate only to eps^(1/multiplicity)
        powers = np.abs(p) ** np.arange(den_d.size - 1, -1, -1)
        err = abs(np.polyval(den_d, p)) / float(np.sum(np.abs(den_d) * powers))
        if not err <= pole_tol:
            raise ModelError(
                f"the pole image e^(p dt) = {p:.6g} of P_c is not a pole of P_d (backward error "
                f"{err:.1e} > {pole_tol:.0e}): P_d is not a sample of P_c at dt = {dt:g} s "
                "(check dt and the model)"
            )
    mapped = np.exp(cont.zeros * dt)
    zd = disc.zeros
    if zd.size < mapped.size:
        raise ModelError(
            f"P_d has {zd.size} zeros, fewer than the {mapped.size} of P_c: not a sampled model of P_c"
        )
    if mapped.size:
        rows, cols = linear_sum_assignment(np.abs(mapped[:, None] - zd[None, :]))
        intrinsic = zd[cols[np.argsort(rows)]]
        rest = np.delete(zd, cols)
    else:
        intrinsic, rest = np.array([], dtype=complex), zd
    rest = rest[np.argsort(-np.abs(rest), kind="stable")]
    return SamplingZeros(dt, rest, intrinsic, mapped)

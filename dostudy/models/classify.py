"""Classification and factorization of SISO models: Definition 1, Table 3 and eq. (15).

Kim & Suh (2020): stable/unstable, minimum/non-minimum phase, strictly proper/bi-proper
(by relative degree, Definition 1), the four rows of Table 3, the factorization
``P_n = gain B_s B_us / A`` (eq. 15) and the mirror ``B_bar(s) = B_us(-s)`` of eq. (16).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import control
import numpy as np

from ..errors import ImaginaryAxisError, ImproperModelError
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
    "IMAG_AXIS_TOL",
]

#: Relative tolerance on ``|Re(root)| / max(1, |root|)`` under which a root counts as
#: lying on the imaginary axis.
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


@dataclass(frozen=True)
class ModelClass:
    """Classification of a SISO model (Definition 1 and Table 3).

    ``stable`` / ``minimum_phase`` are False when a pole / zero is on the imaginary
    axis; ``marginal_poles`` / ``marginal_zeros`` then say so.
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
        SISO continuous-time model.
    tol : float
        Relative tolerance for a root to count as on the imaginary axis.

    Examples
    --------
    >>> import control
    >>> from dostudy.models.classify import classify
    >>> c = classify(control.tf([1.0, -1.0], [1.0, 3.0, 2.0]))  # (s - 1) / ((s + 1)(s + 2))
    >>> c.stable, c.minimum_phase, c.relative_degree, c.model_type.name
    (True, False, 1, 'NMP_STRICTLY_PROPER')
    """
    tfm = as_siso_tf(sys)
    num, den = tf_coefficients(tfm)
    d = (len(den) - 1) - (len(num) - 1)
    poles = np.roots(den) if len(den) > 1 else np.array([], dtype=complex)
    zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    mp = _on_axis(poles, tol).any() if poles.size else False
    mz = _on_axis(zeros, tol).any() if zeros.size else False
    stable = bool(np.all(poles.real < 0)) and not mp
    minimum_phase = bool(np.all(zeros.real < 0)) and not mz
    prop = (
        Properness.STRICTLY_PROPER if d > 0 else Properness.BIPROPER if d == 0 else Properness.IMPROPER
    )
    return ModelClass(stable, minimum_phase, prop, d, len(den) - 1, poles, zeros, bool(mp), bool(mz))


@dataclass(frozen=True)
class Factorization:
    """``P_n = B_s B_us / A`` (eq. 15), polynomials highest power first.

    ``gain`` is kept separately so that ``B_s`` and ``B_us`` are monic:
    ``P_n = gain * B_s * B_us / A``.
    """

    gain: float
    B_s: np.ndarray
    B_us: np.ndarray
    A: np.ndarray


def factorize(sys, tol: float = IMAG_AXIS_TOL) -> Factorization:
    """Split the numerator of a SISO model into stable and unstable zeros (eq. 15).

    Raises
    ------
    ImaginaryAxisError
        A zero lies on the imaginary axis: it is neither stable nor mirrorable and the
        inverse of eqs. (16)-(18) does not exist. Move the zero off the axis.

    Examples
    --------
    >>> import control
    >>> from dostudy.models.classify import factorize
    >>> f = factorize(control.tf([2.0, 2.0, -4.0], [1.0, 4.0, 3.0]))  # 2 (s + 2)(s - 1) / ((s + 1)(s + 3))
    >>> float(f.gain), f.B_s.round(9).tolist(), f.B_us.round(9).tolist(), f.A.tolist()
    (2.0, [1.0, 2.0], [1.0, -1.0], [1.0, 4.0, 3.0])
    """
    tfm = as_siso_tf(sys)
    num, den = tf_coefficients(tfm)
    lead_den = den[0]
    zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    if zeros.size and _on_axis(zeros, tol).any():
        bad = zeros[_on_axis(zeros, tol)]
        raise ImaginaryAxisError(
            f"zero(s) on the imaginary axis at {np.round(bad, 6)}: the all-pass based inverse "
            "(eqs. 16-18) needs every zero strictly inside a half plane"
        )
    stable_z = zeros[zeros.real < 0]
    unstable_z = zeros[zeros.real > 0]
    B_s = np.real_if_close(np.poly(stable_z)) if stable_z.size else np.array([1.0])
    B_us = np.real_if_close(np.poly(unstable_z)) if unstable_z.size else np.array([1.0])
    return Factorization(
        gain=float(num[0] / lead_den),
        B_s=np.real(B_s).astype(float),
        B_us=np.real(B_us).astype(float),
        A=den / lead_den,
    )


def mirrored_model(sys, tol: float = IMAG_AXIS_TOL) -> control.TransferFunction:
    """Minimum-phase counterpart ``gain B_s B_bar / A`` of a SISO model (eqs. 15-17).

    ``B_bar(s) = B_us(-s)`` carries the mirror images of the unstable zeros, so
    ``sys = mirrored_model(sys) * B_us/B_bar`` with an all-pass ``B_us/B_bar`` of unit DC
    gain; ``1/mirrored_model(sys)`` is the all-pass based inverse of eq. (16). For a
    minimum-phase model this is the model itself.

    Raises
    ------
    ImaginaryAxisError
        A zero on the imaginary axis (see :func:`factorize`).
    """
    f = factorize(sys, tol)
    return control.tf(f.gain * np.polymul(f.B_s, mirror_polynomial(f.B_us)), f.A)


def mirror_polynomial(poly) -> np.ndarray:
    """Coefficients of ``p(-s)`` for ``p(s)`` (highest power first): ``B_bar(s) = B_us(-s)`` of eq. (16).

    Its roots are the mirror images ``-conj(z)`` of the roots ``z`` of ``p`` about the imaginary
    axis.

    Examples
    --------
    >>> mirror_polynomial([1.0, -2.0])  # s - 2  ->  -s - 2
    array([-1., -2.])
    """
    poly = np.asarray(poly, dtype=float)
    n = len(poly) - 1
    return poly * (-1.0) ** (n - np.arange(n + 1))

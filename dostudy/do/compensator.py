"""Low-pass compensators of eqs. (19)-(20) and the phase loss of Propositions 1-2 (Kim & Suh 2020, 3.2).

``C_comp1`` has unit DC gain and the relative degree of ``P_n`` so that the realized DO is
proper.  Natural frequencies ``tau`` are in [rad/s] (the unit of the formulas); the study
layer states its search box in [Hz].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize

from ..errors import InvalidParameterError
from ..lti.freqresp import phase_deg
from ..validation import check_int, check_positive

__all__ = [
    "CompensatorSpec",
    "DISCRETE_ZERO_RULES",
    "lowpass_compensator",
    "compensator_structure",
    "phase_loss",
    "equal_bandwidth_real_tau",
    "equal_bandwidth_complex_tau",
]


#: Rules of :meth:`CompensatorSpec.discrete_transfer_function` for the zeros at infinity.
DISCRETE_ZERO_RULES = ("infinity", "nyquist")


@dataclass(frozen=True)
class CompensatorSpec:
    """Low-pass compensator of eq. (20), unit DC gain.

    ``C_comp1(s) = prod_i 1/(s/tau_i + 1) * prod_j tau_j^2/(s^2 + 2 zeta_j tau_j s + tau_j^2)``

    Attributes
    ----------
    real_poles : tuple of float
        ``tau_i`` [rad/s] of the ``q`` first-order factors (pole at ``s = -tau_i``).
    complex_poles : tuple of (float, float)
        ``(tau_j [rad/s], zeta_j [-])`` of the ``p`` second-order factors (natural frequency
        ``tau_j``, damping ``zeta_j > 0``; ``zeta_j >= 1`` gives two real poles).

    Notes
    -----
    Eq. (19) is the special case ``complex_poles = ()``.  The relative degree is
    ``d = 2 p + q``; the empty spec is the identity (``d = 0``).

    Examples
    --------
    >>> from dostudy.do.compensator import CompensatorSpec
    >>> spec = CompensatorSpec(real_poles=(2000.0,), complex_poles=((5000.0, 0.7),))
    >>> spec.structure, spec.relative_degree        # (p, q) and d = 2 p + q
    ((1, 1), 3)
    >>> round(float(spec.transfer_function().dcgain()), 12)
    1.0
    """

    real_poles: tuple[float, ...] = ()
    complex_poles: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        try:
            reals = tuple(self.real_poles)
            cplx = tuple(tuple(pair) for pair in self.complex_poles)
        except TypeError as exc:
            raise InvalidParameterError(
                "real_poles must be a sequence of tau [rad/s] and complex_poles a sequence of "
                f"(tau [rad/s], zeta) pairs; got {self.real_poles!r}, {self.complex_poles!r}"
            ) from exc
        reals = tuple(check_positive(f"real_poles[{i}] (tau, rad/s)", t) for i, t in enumerate(reals))
        checked = []
        for j, pair in enumerate(cplx):
            if len(pair) != 2:
                raise InvalidParameterError(
                    f"complex_poles[{j}] must be a (tau [rad/s], zeta) pair, got {pair!r}"
                )
            tau = check_positive(f"complex_poles[{j}] tau (rad/s)", pair[0])
            zeta = check_positive(f"complex_poles[{j}] zeta", pair[1])
            checked.append((tau, zeta))
        object.__setattr__(self, "real_poles", reals)
        object.__setattr__(self, "complex_poles", tuple(checked))

    @classmethod
    def from_parameters(cls, structure: tuple[int, int], taus, zetas=()) -> CompensatorSpec:
        """Build from a structure ``(p, q)`` and flat parameter lists.

        Parameters
        ----------
        structure : (int, int)
            ``p`` complex pairs and ``q`` real poles.
        taus : sequence of float
            ``p + q`` values [rad/s]: first the ``p`` complex-pair ``tau_j``, then the ``q``
            real ``tau_i``.
        zetas : sequence of float
            ``p`` damping ratios.
        """
        p, q = structure
        taus = list(taus)
        zetas = list(zetas)
        if len(taus) != p + q or len(zetas) != p:
            raise InvalidParameterError(
                f"structure (p={p}, q={q}) needs {p + q} taus and {p} zetas, got {len(taus)} and {len(zetas)}"
            )
        return cls(real_poles=tuple(taus[p:]), complex_poles=tuple(zip(taus[:p], zetas, strict=True)))

    @property
    def structure(self) -> tuple[int, int]:
        """``(p, q)``: number of complex pairs and of real poles (eq. 20)."""
        return len(self.complex_poles), len(self.real_poles)

    @property
    def relative_degree(self) -> int:
        """``d = 2 p + q`` (eq. 20)."""
        p, q = self.structure
        return 2 * p + q

    def poles(self) -> np.ndarray:
        """Poles [rad/s] (complex array)."""
        out: list[complex] = [complex(-t, 0.0) for t in self.real_poles]
        for tau, zeta in self.complex_poles:
            out.extend(np.roots([1.0, 2.0 * zeta * tau, tau * tau]).astype(complex))
        return np.array(out, dtype=complex)

    def transfer_function(self) -> control.TransferFunction:
        """Eq. (20) as a :class:`control.TransferFunction` (unit DC gain)."""
        num = np.array([1.0])
        den = np.array([1.0])
        for tau in self.real_poles:
            num = num * tau
            den = np.polymul(den, [1.0, tau])
        for tau, zeta in self.complex_poles:
            num = num * tau * tau
            den = np.polymul(den, [1.0, 2.0 * zeta * tau, tau * tau])
        return control.tf(num, den)

    def discrete_transfer_function(self, dt: float, zeros: str = "infinity") -> control.TransferFunction:
        """Eq. (20) in ``z`` by the matched pole-zero map: poles at ``e^{p dt}``, ``C(1) = 1``.

        Every continuous pole ``p`` of the spec becomes a pole ``e^{p dt}`` (inside the unit
        circle: stable), factor by factor, and each factor is scaled to unit gain at ``z = 1``
        (unit DC gain, as ``C_comp1(0) = 1``).  The continuous factors have no finite zero;
        their zeros at infinity are mapped according to ``zeros``:

        * ``"infinity"`` (default): kept at infinity, ``(1 - a)/(z - a)`` and
          ``den(1)/den(z)``.  Relative degree in ``z`` = ``2 p + q`` (the same ``d`` as in
          ``s``): the z-domain rule of eq. (19) holds literally, the compensator alone makes
          ``C(z) A/(gain B_s B_bar)`` proper.
        * ``"nyquist"``: to ``z = -1`` (the classic matched pole-zero rule),
          ``(1 - a)(z + 1)/(2 (z - a))``; bi-proper in ``z`` (relative degree 0), magnitude
          zero at the Nyquist frequency.  The delay of the inverse then supplies the ``d``.

        Both approximate ``C_comp1(j w)`` well below the Nyquist frequency ``pi/dt``
        (relative magnitude error ``O((w dt)^2)``, tested at ``<= 0.3 (w dt)^2`` up to a fifth of
        Nyquist; with ``"infinity"`` each pole adds a phase lag of about ``(w dt)(1/2 + tau dt/12)``
        [rad] beyond the continuous one, about half a sample).

        Parameters
        ----------
        dt : float
            Sample time [s], ``> 0``.
        zeros : {"infinity", "nyquist"}
            Where the zeros at infinity of eq. (20) go.

        Returns
        -------
        control.TransferFunction
            Discrete (``dt``), stable, ``C(1) = 1``.

        Raises
        ------
        InvalidParameterError
            ``dt`` not a finite positive number, or an unknown ``zeros`` rule.
        """
        dt = check_positive("dt (s)", dt)
        if zeros not in DISCRETE_ZERO_RULES:
            raise InvalidParameterError(
                f"zeros must be one of {DISCRETE_ZERO_RULES} (where the zeros at infinity of eq. 20 "
                f"go in z), got {zeros!r}"
            )
        num = np.array([1.0])
        den = np.array([1.0])
        factors = [np.array([-t], dtype=complex) for t in self.real_poles]
        factors += [np.roots([1.0, 2.0 * z * t, t * t]).astype(complex) for t, z in self.complex_poles]
        for roots in factors:
            fden = np.real(np.poly(np.exp(roots * dt)))
            m = len(roots)
            fnum = np.array([np.polyval(fden, 1.0)])
            if zeros == "nyquist":
                fnum = fnum * np.real(np.poly(-np.ones(m))) / 2.0**m
            num = np.polymul(num, fnum)
            den = np.polymul(den, fden)
        return control.tf(num, den, dt)

    def state_space(self) -> control.StateSpace:
        """Eq. (20) as a cascade of first/second-order sections (well scaled)."""
        sections = []
        for tau in self.real_poles:
            sections.append(control.ss([[-tau]], [[tau]], [[1.0]], [[0.0]]))
        for tau, zeta in self.complex_poles:
            # x1' = tau x2, x2' = -tau x1 - 2 zeta tau x2 + tau u, y = x1
            sections.append(
                control.ss([[0.0, tau], [-tau, -2.0 * zeta * tau]], [[0.0], [tau]], [[1.0, 0.0]], [[0.0]])
            )
        if not sections:
            return control.ss([], [], [], [[1.0]])
        out = sections[0]
        for sec in sections[1:]:
            out = control.series(out, sec)
        return out

    def frequency_response(self, w) -> np.ndarray:
        """``C_comp1(j w)`` for ``w`` [rad/s] (product form, accurate)."""
        s = 1j * np.asarray(w, dtype=float)
        h = np.ones_like(s)
        for tau in self.real_poles:
            h = h / (s / tau + 1.0)
        for tau, zeta in self.complex_poles:
            h = h * tau * tau / (s * s + 2.0 * zeta * tau * s + tau * tau)
        return h

    def phase_deg(self, w) -> np.ndarray:
        """Continuous phase [deg] of ``C_comp1(j w)`` (``0`` at DC, decreasing)."""
        w = np.asarray(w, dtype=float)
        ph = np.zeros_like(w)
        for tau in self.real_poles:
            ph = ph - np.arctan(w / tau)
        for tau, zeta in self.complex_poles:
            ph = ph - np.arctan2(2.0 * zeta * tau * w, tau * tau - w * w)
        return np.degrees(ph)

    def bandwidth(self) -> float:
        """The -3 dB frequency ``w_b`` [rad/s]: the first ``w`` with ``|C(j w)| = 1/sqrt(2)``.

        Raises
        ------
        InvalidParameterError
            For the identity spec (no pole: no bandwidth) or a resonant spec whose gain
            never falls to -3 dB before the last pole (not possible for eq. 20: the gain
            tends to zero, so a crossing always exists).
        """
        if self.relative_degree == 0:
            raise InvalidParameterError("the identity compensator (no pole) has no -3 dB bandwidth")
        target = 1.0 / math.sqrt(2.0)

        def f(x: float) -> float:
            return float(np.abs(self.frequency_response(math.exp(x)))) - target

        taus = [t for t in self.real_poles] + [t for t, _ in self.complex_poles]
        lo, hi = math.log(min(taus)) - 12.0, math.log(max(taus)) + 12.0
        xs = np.linspace(lo, hi, 4000)
        vals = np.abs(self.frequency_response(np.exp(xs))) - target
        idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
        if idx.size == 0:  # pragma: no cover - eq. (20) always rolls off
            raise InvalidParameterError("compensator gain never reaches -3 dB")
        i = int(idx[0])
        return math.exp(scipy.optimize.brentq(f, xs[i], xs[i + 1], xtol=1e-14, rtol=1e-14))


def lowpass_compensator(real_poles=(), complex_poles=()) -> control.TransferFunction:
    """Low-pass compensator of eqs. (19)-(20) with unit DC gain.

    Parameters
    ----------
    real_poles : sequence of float
        ``tau_i`` [rad/s] of the first-order factors ``1/(s/tau_i + 1)``.
    complex_poles : sequence of (float, float)
        ``(tau_j [rad/s], zeta_j)`` of the factors ``tau_j^2/(s^2 + 2 zeta_j tau_j s + tau_j^2)``.

    Returns
    -------
    control.TransferFunction
        Relative degree ``2 p + q``, ``C(0) = 1``.

    Raises
    ------
    InvalidParameterError
        A ``tau`` or ``zeta`` is not a finite positive number.
    """
    return CompensatorSpec(tuple(real_poles), tuple(complex_poles)).transfer_function()


def compensator_structure(relative_degree: int, prefer_complex: bool = True) -> tuple[int, int]:
    """Numbers ``(p, q)`` of complex pairs and real poles with ``d = 2 p + q`` (eq. 20).

    Parameters
    ----------
    relative_degree : int
        ``d >= 0``, the relative degree the compensator must supply (that of ``P_n``).
    prefer_complex : bool
        True (Proposition 2's recommendation): ``p = d // 2``, ``q = d % 2``.
        False: ``p = 0``, ``q = d`` (eq. 19).

    Raises
    ------
    InvalidParameterError
        ``d`` is not an integer or is negative.
    """
    d = check_int("relative_degree", relative_degree)
    if d < 0:
        raise InvalidParameterError(
            f"relative degree {d} < 0: the model is improper and no low-pass compensator applies"
        )
    if prefer_complex:
        return d // 2, d % 2
    return 0, d


def phase_loss(compensator, w) -> np.ndarray:
    """Phase lag [deg] that a unit-DC-gain low-pass compensator adds at ``w`` [rad/s].

    ``phase_loss = phase(C(j 0+)) - phase(C(j w))`` (positive = lag), the quantity behind
    Propositions 1 and 2: it is what the compensator subtracts from the phase margin at a
    gain crossover ``w``.

    Parameters
    ----------
    compensator : CompensatorSpec or control LTI
        The compensator (eqs. 19-20 or any SISO filter with poles/zeros off the j-omega axis).
    w : float or array_like
        Frequencies [rad/s], >= 0.

    Returns
    -------
    numpy.ndarray or float
        Phase loss [deg].
    """
    scalar = np.ndim(w) == 0
    w = np.atleast_1d(np.asarray(w, dtype=float))
    loss = phase_deg(compensator, np.zeros(1))[0] - phase_deg(compensator, w)
    return float(loss[0]) if scalar else loss


def equal_bandwidth_real_tau(w_b: float, n: int = 2) -> float:
    """``tau`` [rad/s] of ``n`` equal real poles ``1/(s/tau + 1)^n`` with -3 dB frequency ``w_b`` [rad/s].

    ``(1 + (w_b/tau)^2)^n = 2``  =>  ``tau = w_b / sqrt(2^(1/n) - 1)`` (``1.554 w_b`` for n = 2).
    """
    w_b = check_positive("w_b", w_b)
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InvalidParameterError(f"n must be an integer >= 1, got {n!r}")
    return w_b / math.sqrt(2.0 ** (1.0 / n) - 1.0)


def equal_bandwidth_complex_tau(w_b: float, zeta: float) -> float:
    """``tau`` [rad/s] of ``tau^2/(s^2 + 2 zeta tau s + tau^2)`` with -3 dB frequency ``w_b`` [rad/s].

    ``w_b/tau = sqrt(1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1))`` (``= 1`` at ``zeta = 1/sqrt 2``).
    """
    w_b = check_positive("w_b", w_b)
    z = check_positive("zeta", zeta)
    c = 1.0 - 2.0 * z * z
    return w_b / math.sqrt(c + math.sqrt(c * c + 1.0))

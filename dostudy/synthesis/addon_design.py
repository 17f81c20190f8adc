"""Disturbance-aware, multi-model design of the add-on ``Q`` (discrete time, a fixed basis, cone programs).

The parametrization of :mod:`.youla` makes every closed-loop map of the nominal loop affine in
``Q``.  Here ``Q(z) = sum_k theta_k L_k(z)`` in a fixed stable basis (:class:`LaguerreBasis`: the
FIR ``z^-k`` for pole 0, discrete Laguerre functions otherwise; ``taps`` coefficients, stable for
any ``theta``) and the design is a sequence of cone programs on a uniform grid of the unit circle:

* **objective** -- the PES variance of each design case, ``J_i = mean_theta Phi_i |S_i (1 + Q N~) /
  (1 - Q H_i)|^2`` (``Phi_i``: the spectrum of every disturbance at the output of case ``i``'s open
  loop; a uniform grid of ``N`` points gives the variance exactly up to the aliasing
  ``sum_m r(m N)`` of the autocorrelation), combined as ``(1 - lam) max_i sqrt(J_i) + lam sqrt(J_0)``
  (``lam = nominal_weight``; case 0 is the nominal model), or the nominal H-infinity form
  ``max_theta sqrt(Phi_0) |S_0 (1 + Q N~)|`` (the paper's ``|W1 S|`` with ``W1`` the disturbance
  spectrum);
* **certificate** -- ``Re(Q H_i) <= 1 - margin`` on the grid for every case: ``1 - Q H_i`` then has
  a positive real part, no winding, and the loop of the stable ``Q`` and ``H_i`` (hence case ``i``'s
  realized total loop) is stable; it also covers every plant whose ``H`` lies, frequency by
  frequency, in the convex hull of the cases' ``H_i`` (the constraint is linear in ``H``);
* **sensitivity limit** -- ``|S_i (1 + Q N~)| <= s_max Re((1 - Q H_i) conj(u_i)) / |u_i|`` with
  ``u_i = 1 - Q_prev H_i``: a convex inner approximation of ``|S_i^DO| <= s_max``.

The denominators ``1 - Q H_i`` are frozen at the previous iterate (Steiglitz-McBride style); the
iterate with the best exact objective is kept.  Each case's quadratic form is compressed to its
triangular factor (``QR`` of the stacked real and imaginary rows) before it enters cvxpy.

:func:`certify_addon` re-checks a realized ``Q`` on a denser grid from its state space, not from
the optimizer's coefficients.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import control
import cvxpy as cp
import numpy as np

from ..errors import InvalidParameterError, OptimizationError, TimeBaseError
from ..lti.realize import balanced_minimal
from ..lti.sections import unit_circle_response
from ..validation import check_finite, check_int, check_positive
from .youla import AddOnParametrization

__all__ = [
    "FIRBasis",
    "LaguerreBasis",
    "DesignCase",
    "AddOnOptions",
    "AddOnDesign",
    "AddOnCertificate",
    "unit_circle_grid",
    "design_case",
    "design_addon",
    "certify_addon",
    "reduced_q",
]


#: Excess of ``max Re(Q H_i)`` over ``1 - margin`` on the full grid still counted as keeping the margin [-].
MARGIN_TOLERANCE = 1e-6
#: Fraction of the sensitivity limit above which a stride point carries its cone from the start [-] (-6 dB).
SENSITIVITY_NEAR = 0.5
#: Fraction of the limit above which an iterate adds a full-grid point to the cone set [-] (-1 dB).
SENSITIVITY_CUT = 10 ** (-1 / 20)


def unit_circle_grid(points: int) -> tuple[np.ndarray, np.ndarray]:
    """``(theta, weights)``: ``points`` midpoint angles ``pi (m + 1/2) / points`` on ``(0, pi)`` [rad].

    ``sum weights * |T(e^{j theta})|^2`` (``weights = 1/points``) is the mean of ``|T|^2`` over the
    full circle for a real ``T``, i.e. the variance of ``T`` driven by unit white noise, up to the
    aliasing of its autocorrelation at lags ``2 points``.  The midpoints avoid ``z = 1`` and
    ``z = -1``, where a plant with an integrator (or a loop with a pole at the Nyquist frequency)
    cannot be evaluated.
    """
    n = check_int("points", points)
    if n < 16:
        raise InvalidParameterError(f"points must be >= 16, got {n}")
    theta = np.pi * (np.arange(n) + 0.5) / n
    return theta, np.full(n, 1.0 / n)


@dataclass(frozen=True)
class LaguerreBasis:
    """``Q(z) = theta_0 + sum_{1<=k<taps} theta_k L_k(z)``, discrete Laguerre functions with one real pole.

    ``L_1(z) = sqrt(1 - a^2)/(z - a)`` and ``L_{k+1} = L_k (1 - a z)/(z - a)`` (orthonormal on the
    unit circle, stable for ``|a| < 1``); ``a = 0`` is the FIR basis ``z^-k``.  With ``a`` near the
    time scale of the optimal ``Q`` a few functions replace many taps (on the NSS benchmark 40
    functions at ``a = 0.8`` do better than a 64-tap FIR,
    :class:`~dostudy.studies.nss.config.ImprovedDOConfig`).

    Attributes
    ----------
    taps : int
        Number of functions, the constant included (``Q`` has ``taps - 1`` states).
    dt : float
        Sample time [s].
    pole : float
        ``a`` in ``(-1, 1)`` [-].
    """

    taps: int
    dt: float
    pole: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "taps", check_int("taps", self.taps))
        if self.taps < 1:
            raise InvalidParameterError(f"taps must be >= 1, got {self.taps}")
        check_positive("dt", self.dt)
        if not -1.0 < float(self.pole) < 1.0:
            raise InvalidParameterError(f"pole must lie in (-1, 1) (a stable basis), got {self.pole!r}")

    def matrix(self, theta_grid: np.ndarray) -> np.ndarray:
        """``E[m, k] = L_k(e^{j theta_m})`` (``L_0 = 1``): ``Q(e^{j theta}) = E @ coefficients``."""
        z = np.exp(1j * np.asarray(theta_grid, dtype=float))
        a = float(self.pole)
        E = np.empty((z.size, self.taps), dtype=complex)
        E[:, 0] = 1.0
        if self.taps > 1:
            all_pass = (1.0 - a * z) / (z - a)
            E[:, 1] = math.sqrt(1.0 - a * a) / (z - a)
            for k in range(2, self.taps):
                E[:, k] = E[:, k - 1] * all_pass
        return E

    def realize(self, coefficients) -> control.StateSpace:
        """The Laguerre network, ``x_k = L_k u`` as states (``A`` lower triangular, ``a`` on the diagonal).

        ``A[i, i] = a``, ``A[i, j] = (1 - a^2)(-a)^(i-j-1)`` below it, ``B[i] = sqrt(1 - a^2)(-a)^i``;
        for ``a = 0`` the shift register of the FIR.
        """
        c = np.asarray(coefficients, dtype=float).ravel()
        if c.size != self.taps or not np.all(np.isfinite(c)):
            raise InvalidParameterError(f"coefficients must be {self.taps} finite numbers")
        n = self.taps - 1
        if n == 0:
            return control.ss([], [], [], [[c[0]]], self.dt)
        a = float(self.pole)
        i, j = np.indices((n, n))
        lag = np.where(i > j, i - j - 1, 0)
        A = np.where(i > j, (1.0 - a * a) * (-a) ** lag, 0.0) + a * np.eye(n)
        B = (math.sqrt(1.0 - a * a) * (-a) ** np.arange(n)).reshape(n, 1)
        return control.ss(A, B, c[1:].reshape(1, n), [[c[0]]], self.dt)


@dataclass(frozen=True)
class FIRBasis(LaguerreBasis):
    """``Q(z) = sum_{k<taps} theta_k z^-k`` at sample time ``dt`` [s]: the Laguerre basis at pole 0.

    Its realization is the shift register (``taps - 1`` states, feed-through ``theta_0``).
    """

    pole: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pole != 0.0:
            raise InvalidParameterError(f"an FIR basis has its pole at 0, got {self.pole!r}")

    def matrix(self, theta_grid: np.ndarray) -> np.ndarray:
        """``E[m, k] = e^{-j k theta_m}``: ``Q(e^{j theta}) = E @ coefficients``."""
        return np.exp(-1j * np.outer(np.asarray(theta_grid, dtype=float), np.arange(self.taps)))


@dataclass(frozen=True, eq=False)
class DesignCase:
    """One plant of the design set on the grid.

    Attributes
    ----------
    name : str
    spectrum : numpy.ndarray
        ``Phi_i``: disturbance spectrum at the open-loop output [unit^2 per unit white noise].
    sensitivity : numpy.ndarray
        ``S_i = 1/(1 + K0 G_i)`` (outer loop alone).
    perturbation : numpy.ndarray
        ``H_i = M~ (G_i - G0) S_i`` (0 for the nominal model).
    """

    name: str
    spectrum: np.ndarray
    sensitivity: np.ndarray
    perturbation: np.ndarray


def design_case(
    param: AddOnParametrization, z: np.ndarray, plant_response, spectrum, name: str
) -> DesignCase:
    """A :class:`DesignCase` from the plant's response ``G_i(z)`` and its disturbance spectrum."""
    phi = np.asarray(spectrum, dtype=float)
    if phi.shape != np.shape(z) or np.any(phi < 0) or not np.all(np.isfinite(phi)):
        raise InvalidParameterError(f"spectrum of {name} must be finite, >= 0, one value per grid point")
    H, S = param.perturbation_response(z, plant_response)
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(S))):
        raise InvalidParameterError(f"{name}: the outer loop has a pole on the unit circle (S not finite)")
    return DesignCase(name, phi, S, H)


@dataclass(frozen=True)
class AddOnOptions:
    """Options of :func:`design_addon` (frozen; every number named).

    Attributes
    ----------
    taps : int
        FIR length of ``Q`` [samples].
    objective : {"h2", "hinf"}
        Variance (the ``nominal_weight`` blend of worst case and nominal) or the nominal
        spectrum-weighted H-infinity form.
    nominal_weight : float
        ``lam`` in ``[0, 1]``: 0 minimizes the worst case, 1 the nominal case.
    certificate_margin : float
        ``Re(Q H_i) <= 1 - margin`` on the design grid, in ``(0, 1)``.
    certificate_stride : int
        The certificate and the sensitivity limit are imposed on every ``stride``-th grid point
        (:func:`certify_addon` re-checks the full grid and more).
    sensitivity_peak_db : float or None
        ``max |S_i^DO| <= this`` [dB] on every case (``None``: no limit).
    iterations : int
        Frozen-denominator iterations.
    solver_tolerance : float
        Clarabel's relative gap and feasibility tolerances.
    basis_pole : float
        Pole of the :class:`LaguerreBasis` of ``Q`` in ``(-1, 1)`` [-]; 0 (the default) is the FIR
        of ``taps`` taps.
    """

    taps: int = 48
    objective: str = "h2"
    nominal_weight: float = 0.0
    certificate_margin: float = 0.5
    certificate_stride: int = 8
    sensitivity_peak_db: float | None = None
    iterations: int = 4
    solver_tolerance: float = 1e-8
    basis_pole: float = 0.0

    def __post_init__(self) -> None:
        check_int("taps", self.taps)
        if not -1.0 < check_finite("basis_pole", self.basis_pole) < 1.0:
            raise InvalidParameterError(f"basis_pole must lie in (-1, 1), got {self.basis_pole!r}")
        if self.objective not in ("h2", "hinf"):
            raise InvalidParameterError(f"objective must be 'h2' or 'hinf', got {self.objective!r}")
        if not 0.0 <= self.nominal_weight <= 1.0:
            raise InvalidParameterError(f"nominal_weight must lie in [0, 1], got {self.nominal_weight!r}")
        if not 0.0 < self.certificate_margin < 1.0:
            raise InvalidParameterError(
                f"certificate_margin must lie in (0, 1), got {self.certificate_margin!r}"
            )
        if check_int("certificate_stride", self.certificate_stride) < 1:
            raise InvalidParameterError("certificate_stride must be >= 1")
        if self.sensitivity_peak_db is not None and not self.sensitivity_peak_db > 0:
            raise InvalidParameterError(
                f"sensitivity_peak_db must be > 0 dB, got {self.sensitivity_peak_db!r}"
            )
        if check_int("iterations", self.iterations) < 1:
            raise InvalidParameterError("iterations must be >= 1")
        check_positive("solver_tolerance", self.solver_tolerance)


@dataclass(frozen=True, eq=False)
class AddOnDesign:
    """A designed add-on with what the design saw.

    Attributes
    ----------
    Q : control.StateSpace
        ``Q`` in its basis (FIR or Laguerre; stable by construction).
    coefficients : numpy.ndarray
    controller : control.StateSpace
        ``K(Q)`` (:meth:`~.youla.AddOnParametrization.controller`).
    rms : numpy.ndarray
        ``sqrt(J_i)`` of every case at the kept iterate (grid evaluation) [unit].
    certificate_value : float
        ``max_i max_grid Re(Q H_i)`` on the full design grid [-] (``< 1``: certified).
    history : list of dict
        Per iteration: solver status, worst and nominal rms, certificate value.
    """

    Q: control.StateSpace
    coefficients: np.ndarray
    controller: control.StateSpace
    rms: np.ndarray
    certificate_value: float
    history: list = field(default_factory=list)


def _rms(case: DesignCase, q: np.ndarray, N: np.ndarray, w: np.ndarray) -> float:
    t = case.sensitivity * (1.0 + q * N) / (1.0 - q * case.perturbation)
    return math.sqrt(float(np.sum(w * case.spectrum * np.abs(t) ** 2)))


def design_addon(
    param: AddOnParametrization,
    cases: list[DesignCase],
    theta: np.ndarray,
    weights: np.ndarray,
    options: AddOnOptions = AddOnOptions(),
) -> AddOnDesign:
    """Design ``Q`` for the cases (``cases[0]`` the nominal model) on the grid ``theta``, ``weights``.

    Raises
    ------
    TimeBaseError
        The parametrization is continuous (the FIR basis is discrete).
    OptimizationError
        No iteration returned an optimal solution (the message gives the statuses).
    """
    if param.dt <= 0:
        raise TimeBaseError("design_addon designs a discrete FIR Q: give a discrete parametrization")
    if not cases:
        raise InvalidParameterError("cases must hold at least the nominal model")
    z = np.exp(1j * theta)
    basis = LaguerreBasis(options.taps, param.dt, options.basis_pole)
    E = basis.matrix(theta)
    _, N = param.factor_responses(z)
    sw = np.sqrt(weights)
    sub = slice(None, None, options.certificate_stride)
    s_max = None if options.sensitivity_peak_db is None else 10 ** (options.sensitivity_peak_db / 20)
    coef = np.zeros(options.taps)
    # the sensitivity limit's cones sit where it can bind (they are the cost of the program): the
    # stride grid points where the outer loop comes within 6 dB of the limit, and then every point of
    # the full grid where an iterate came within 1 dB of it or broke it (a cutting-plane set; an
    # iterate that breaks the limit anywhere on the full grid is not kept)
    active = {}
    # the certificate likewise: the stride points, then every full-grid point an iterate pushed past
    # 1 - margin (between stride points Re(Q H) can rise by tens of percent near a resonance)
    stride_all = np.arange(len(theta))[sub]
    cert_active = {id(case): set(stride_all.tolist()) for case in cases}
    if s_max is not None:
        for case in cases:
            active[id(case)] = set(
                stride_all[np.abs(case.sensitivity[sub]) > s_max * SENSITIVITY_NEAR].tolist()
            )
    best = None
    history = []
    for it in range(options.iterations):
        q_prev = E @ coef
        x = cp.Variable(options.taps, name="q_coefficients")
        cons = []
        rms_terms = []
        cert_rows = []
        for case in cases:
            u = 1.0 - q_prev * case.perturbation
            if options.objective == "h2" or case is cases[0]:
                a = sw * np.sqrt(case.spectrum) * case.sensitivity / u
                B = (a * N)[:, None] * E
                M = np.vstack([np.column_stack([B.real, a.real]), np.column_stack([B.imag, a.imag])])
                R = np.linalg.qr(M, mode="r")
                rms_terms.append(cp.norm(R @ cp.hstack([x, np.ones(1)])))
            ci = np.array(sorted(cert_active[id(case)]), dtype=int)
            cert_rows.append((E[ci] * case.perturbation[ci, None]).real)
            if s_max is not None:
                idx = np.array(sorted(active[id(case)]), dtype=int)
                if idx.size == 0:
                    continue
                Es, Hs, Ss, us = E[idx], case.perturbation[idx], case.sensitivity[idx], u[idx]
                SN = (Ss * N[idx])[:, None] * Es  # S_i N~ E: the Q-part of S_i (1 + Q N~)
                g = np.conj(us) / np.abs(us)  # Re((1 - Q H) conj(u)) / |u| is linear
                lin = (-(Hs[:, None] * Es) * g[:, None]).real @ x + g.real
                cons.append(
                    cp.SOC(s_max * lin, cp.vstack([SN.real @ x + Ss.real, SN.imag @ x + Ss.imag]), axis=0)
                )
        cons.append(np.vstack(cert_rows) @ x <= 1.0 - options.certificate_margin)
        if options.objective == "h2":
            worst = cp.Variable(name="worst_rms")
            cons += [t <= worst for t in rms_terms]
            obj = (1.0 - options.nominal_weight) * worst + options.nominal_weight * rms_terms[0]
        else:
            a0 = np.sqrt(cases[0].spectrum) * cases[0].sensitivity
            B0 = (a0 * N)[:, None] * E
            wpeak = cp.Variable(name="weighted_peak")
            cons.append(
                cp.SOC(
                    wpeak * np.ones(len(theta)),
                    cp.vstack([B0.real @ x + a0.real, B0.imag @ x + a0.imag]),
                    axis=0,
                )
            )
            obj = wpeak
        prob = cp.Problem(cp.Minimize(obj), cons)
        tol = options.solver_tolerance
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": the status says so in the history, and every kept
                # iterate is re-evaluated from its coefficients (certificate, limit, objective)
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(solver=cp.CLARABEL, tol_gap_rel=tol, tol_feas=tol, tol_gap_abs=tol * 1e-6)
        except cp.error.SolverError as exc:
            history.append({"iteration": it, "status": f"solver error: {exc}"})
            break
        if prob.status not in ("optimal", "optimal_inaccurate") or x.value is None:
            history.append({"iteration": it, "status": prob.status})
            # linearized around an iterate that broke the limits, the next program can be
            # infeasible: linearize again around the best iterate kept so far, or Q = 0 (the
            # cutting-plane sets keep what the bad iterate taught)
            anchor = best[1] if best is not None else np.zeros(options.taps)
            if not np.array_equal(coef, anchor):
                coef = anchor.copy()
                continue
            break
        coef = np.asarray(x.value, dtype=float)
        q = E @ coef
        rms = np.array([_rms(c, q, N, weights) for c in cases])
        cert_values = [(q * c.perturbation).real for c in cases]
        cert = max(float(np.max(v)) for v in cert_values)
        for c, v in zip(cases, cert_values, strict=True):
            cert_active[id(c)].update(np.flatnonzero(v > 1.0 - options.certificate_margin).tolist())
        peaks = [np.abs(c.sensitivity * (1 + q * N) / (1 - q * c.perturbation)) for c in cases]
        peak = max(float(np.max(p)) for p in peaks)
        if s_max is not None:
            for c, p in zip(cases, peaks, strict=True):
                active[id(c)].update(np.flatnonzero(p > s_max * SENSITIVITY_CUT).tolist())
        score = (
            (1.0 - options.nominal_weight) * rms.max() + options.nominal_weight * rms[0]
            if options.objective == "h2"
            else float(np.max(np.sqrt(cases[0].spectrum) * np.abs(cases[0].sensitivity * (1 + q * N))))
        )
        history.append(
            {
                "iteration": it,
                "status": prob.status,
                "worst_rms": float(rms.max()),
                "nominal_rms": float(rms[0]),
                "certificate_value": cert,
                "score": score,
                "sensitivity_peak_db": 20 * math.log10(peak),
            }
        )
        within = s_max is None or peak <= s_max * (1 + 1e-9)
        # prefer an iterate that keeps the margin on the full grid; any iterate with a value below 1
        # is certified (module docstring), the margin is the design's robustness target
        key = (cert > 1.0 - options.certificate_margin + MARGIN_TOLERANCE, score)
        if cert < 1.0 and within and (best is None or key < best[0]):
            best = (key, coef.copy(), rms, cert)
        elif not (cert < 1.0 and within):
            # a safeguarded iteration: the next program is linearized around a certified iterate
            coef = best[1].copy() if best is not None else np.zeros(options.taps)
    if best is None:
        raise OptimizationError(f"no certified iterate: {history}")
    _, coef, rms, cert = best
    Q = basis.realize(coef)
    return AddOnDesign(Q, coef, param.controller(Q), rms, cert, history)


@dataclass(frozen=True)
class AddOnCertificate:
    """Independent re-check of a realized ``Q`` on the cases.

    Attributes
    ----------
    certificate_value : numpy.ndarray
        ``max Re(Q H_i)`` per case on the check grid (from ``Q``'s state space) [-].
    sensitivity_peak_db : numpy.ndarray
        ``max |S_i (1 + Q N~)/(1 - Q H_i)|`` per case [dB].
    certified : bool
        Every value ``< 1`` (the positive-real argument of the module docstring).
    points : int
        Grid points of the check.
    """

    certificate_value: np.ndarray
    sensitivity_peak_db: np.ndarray
    certified: bool
    points: int


def certify_addon(param: AddOnParametrization, Q, plant_responses, z: np.ndarray) -> AddOnCertificate:
    """Evaluate the certificate of ``Q`` for plants given by their responses ``G_i(z)`` on ``z``.

    ``Q`` is evaluated from its realization; ``H_i`` and ``S_i`` from the parametrization.
    """
    Qs = control.ss(Q)
    q = unit_circle_response(*(np.asarray(m, dtype=float) for m in (Qs.A, Qs.B, Qs.C, Qs.D)), z)
    _, N = param.factor_responses(z)
    vals, peaks = [], []
    for G in plant_responses:
        H, S = param.perturbation_response(z, G)
        vals.append(float(np.max((q * H).real)))
        peaks.append(20 * math.log10(float(np.max(np.abs(S * (1 + q * N) / (1 - q * H))))))
    v = np.array(vals)
    return AddOnCertificate(v, np.array(peaks), bool(np.all(v < 1.0)), int(z.size))


def reduced_q(Q, tail_rtol: float) -> tuple[control.StateSpace, float]:
    """Balanced truncation of a stable ``Q`` with the bound ``||Q - Q_r||_inf <= bound``.

    The states are cut as long as twice the sum of the removed Hankel values stays within
    ``tail_rtol`` times the largest (:func:`~dostudy.lti.realize.balanced_minimal`); the feed-through
    is kept.  A certificate value ``v_i = max Re(Q H_i)`` then moves by at most
    ``bound * max |H_i|``, and :func:`certify_addon` re-checks ``Q_r`` itself.

    Returns
    -------
    (control.StateSpace, float)
        ``Q_r`` and ``bound`` (twice the removed Hankel values).
    """
    Qs = control.ss(Q)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (Qs.A, Qs.B, Qs.C, Qs.D))
    check_positive("tail_rtol", tail_rtol)
    if A.shape[0] == 0:
        return Qs, 0.0
    out = balanced_minimal(A, B, C, discrete=True, tail_rtol=tail_rtol)
    if out is None:
        raise InvalidParameterError("Q is not stable: no balanced truncation")
    Ar, Br, Cr, hsv = out
    bound = 2.0 * float(np.sum(np.sort(hsv)[::-1][Ar.shape[0]:]))
    return control.ss(Ar, Br, Cr, D, Qs.dt), bound

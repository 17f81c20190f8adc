"""The outer loop of the HDD servo: estimator-based state feedback of eq. (28) (Kim & Suh 2020, Section 4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy import optimize

from ..errors import InvalidParameterError, ModelError, NotStabilizableError
from ..lti.convert import as_siso_tf, relative_degree, tf_coefficients
from ..lti.margins import LoopMargins, loop_margins
from ..validation import check_positive
from .loop import servo_loop

__all__ = ["physical_realization", "OuterLoop", "outer_loop"]


def physical_realization(P_n) -> control.StateSpace:
    """State-space ``(A_n, B_n, C_n, D_n)`` of eq. (27) with states ``[y, dy/dt, ...]``.

    For ``P_n = b0 / (s^n + a_{n-1} s^{n-1} + ... + a0)`` (no finite zeros, the HDD case of
    eq. 25) the states are the output and its derivatives (position [rad] and velocity
    [rad/s] for the HDD), so that ``K`` and ``L`` have a physical meaning.  Models with
    zeros get the observable canonical form.

    Raises
    ------
    ModelError
        ``P_n`` is bi-proper or improper (eq. 28 needs ``D_n = 0``).
    """
    P = as_siso_tf(P_n, "P_n")
    num, den = tf_coefficients(P)
    num, den = num / den[0], den / den[0]
    n = len(den) - 1
    if relative_degree(P) < 1:
        raise ModelError("the outer loop of eq. (28) needs a strictly proper P_n (D_n = 0)")
    if len(num) == 1:
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1, :] = -den[1:][::-1]
        B = np.zeros((n, 1))
        B[-1, 0] = num[0]
        C = np.zeros((1, n))
        C[0, 0] = 1.0
    else:
        numf = np.concatenate([np.zeros(n + 1 - len(num)), num])
        A = np.zeros((n, n))
        A[:, 0] = -den[1:]
        A[:-1, 1:] = np.eye(n - 1)
        B = numf[1:].reshape(n, 1)
        C = np.zeros((1, n))
        C[0, 0] = 1.0
    return control.ss(A, B, C, np.zeros((1, 1)))


def _poly_from_wz(w: float, zeta: float, n: int) -> np.ndarray:
    """Roots: ``n//2`` pairs ``w (-zeta +- j sqrt(1-zeta^2))`` plus one real root ``-w`` if n odd."""
    roots: list[complex] = []
    for _ in range(n // 2):
        if zeta < 1.0:
            roots += [w * complex(-zeta, math.sqrt(1 - zeta**2)), w * complex(-zeta, -math.sqrt(1 - zeta**2))]
        else:
            r = math.sqrt(zeta**2 - 1)
            roots += [w * (-zeta + r), w * (-zeta - r)]
    if n % 2:
        roots.append(-w)
    return np.array(roots)


def _place(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Ackermann's formula (single input), exact for the small orders used here."""
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(n)])
    if np.linalg.matrix_rank(ctrb) < n:
        raise NotStabilizableError("(A_n, B_n) is not controllable: no state feedback places the poles")
    coeffs = np.real(np.poly(poles))
    phi = sum(c * np.linalg.matrix_power(A, n - k) for k, c in enumerate(coeffs))
    e_n = np.zeros((1, n))
    e_n[0, -1] = 1.0
    return e_n @ np.linalg.solve(ctrb, phi)


@dataclass(frozen=True)
class OuterLoop:
    """The outer loop of eq. (28): estimator-based state feedback designed on ``P_n``.

    Attributes
    ----------
    C : control.StateSpace
        Controller ``y -> -u_C`` (positive-gain convention: ``u_C = -C y``),
        ``C = ss(A_n - B_n K - L C_n, L, K, 0)``.
    K : numpy.ndarray
        State-feedback gain, shape (1, n) (for the HDD [A/rad, A s/rad]).
    L : numpy.ndarray
        Estimator gain, shape (n, 1).
    plant : control.StateSpace
        The realization ``(A_n, B_n, C_n, D_n)`` of eq. (27) that ``K`` and ``L`` refer to.
    crossover_hz : float
        Achieved gain crossover of ``P_id C`` [Hz].
    margins : dostudy.lti.margins.LoopMargins
        Margins of ``P_id C`` (frequencies in [rad/s]).
    poles : numpy.ndarray
        Closed-loop poles of ``P_id`` with ``C`` [rad/s] (full interconnection).
    regulator_wn_hz, regulator_zeta, estimator_ratio, estimator_zeta : float
        The design parameters: regulator poles at natural frequency ``regulator_wn_hz`` [Hz]
        and damping ``regulator_zeta``; estimator poles ``estimator_ratio`` times faster
        with damping ``estimator_zeta``.
    method : str
    """

    C: control.StateSpace
    K: np.ndarray
    L: np.ndarray
    plant: control.StateSpace
    crossover_hz: float
    margins: LoopMargins
    poles: np.ndarray
    regulator_wn_hz: float
    regulator_zeta: float
    estimator_ratio: float
    estimator_zeta: float
    method: str

    @property
    def gm_db(self) -> float:
        """Gain margin of ``P_id C`` [dB]."""
        return self.margins.gm_db

    @property
    def gm_hz(self) -> float:
        """Frequency of the gain margin of ``P_id C`` [Hz]."""
        return self.margins.w_gm / (2 * math.pi)

    @property
    def pm_deg(self) -> float:
        """Phase margin of ``P_id C`` [deg]."""
        return self.margins.pm_deg


def _observer_controller(plant: control.StateSpace, wn: float, zeta: float, ratio: float, zeta_e: float):
    A, B, Cn = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C))
    n = A.shape[0]
    K = _place(A, B, _poly_from_wz(wn, zeta, n))
    Lg = _place(A.T, Cn.T, _poly_from_wz(ratio * wn, zeta_e, n)).T
    C = control.ss(A - B @ K - Lg @ Cn, Lg, K, np.zeros((1, 1)))
    return C, K, Lg


def outer_loop(
    P_n,
    P_id,
    *,
    crossover_hz: float = 960.0,
    method: str = "pole_placement",
    regulator_zeta: float = 0.7,
    estimator_ratio: float = 3.0,
    estimator_zeta: float = 0.7,
    crossover_rtol: float = 1e-4,
) -> OuterLoop:
    """Design the estimator-based state feedback of eq. (28) for a target crossover.

    The paper gives neither ``K`` nor ``L``, only the 960 Hz crossover of ``P_id C`` and
    "reasonable" margins.  Method ``"pole_placement"`` (the only one implemented): the
    regulator poles ``eig(A_n - B_n K)`` are placed at natural frequency ``w_r`` with damping
    ``regulator_zeta``, the estimator poles ``eig(A_n - L C_n)`` at ``estimator_ratio * w_r``
    with damping ``estimator_zeta``, and ``w_r`` is found by a 1-D bracketed root search
    (Brent) so that the crossover of ``P_id C`` equals ``crossover_hz``.

    Parameters
    ----------
    P_n : control.TransferFunction or control.StateSpace
        Nominal model of eq. (25), strictly proper.
    P_id : control.TransferFunction or control.StateSpace
        Identified model of eq. (24); the crossover and margins are those of ``P_id C``.
    crossover_hz : float
        Target gain crossover of ``P_id C`` [Hz] (960 Hz in the paper).
    method : str
        ``"pole_placement"``.
    regulator_zeta, estimator_zeta : float
        Damping ratios in (0, 1.5].  Defaults 0.7 (a standard well-damped choice).
    estimator_ratio : float
        Estimator poles / regulator poles, > 1 (default 3, the usual "2-5 times faster" rule).
    crossover_rtol : float
        Relative tolerance on the achieved crossover.

    Returns
    -------
    OuterLoop

    Raises
    ------
    InvalidParameterError
        Unknown method, non-finite or out-of-range parameters, or no regulator frequency
        reaches the target crossover.

    Examples
    --------
    >>> from dostudy.models import hdd_models
    >>> m = hdd_models()
    >>> outer = outer_loop(m.P_n, m.P_id, crossover_hz=960.0)
    >>> round(outer.crossover_hz, 1), bool(outer.gm_db > 6)
    (960.0, True)
    """
    if method != "pole_placement":
        raise InvalidParameterError(f"unknown outer-loop method {method!r}; use 'pole_placement'")
    target = check_positive("crossover_hz", crossover_hz)
    for nm, v in (("regulator_zeta", regulator_zeta), ("estimator_zeta", estimator_zeta)):
        v = check_positive(nm, v)
        if v > 1.5:
            raise InvalidParameterError(f"{nm} must lie in (0, 1.5], got {v}")
    ratio = check_positive("estimator_ratio", estimator_ratio)
    if ratio <= 1.0:
        raise InvalidParameterError(f"estimator_ratio must be > 1 (estimator faster), got {ratio}")
    plant = physical_realization(P_n)
    Pid = as_siso_tf(P_id, "P_id")

    w_target = 2 * math.pi * target

    def crossover_of(wr_hz: float) -> float:
        C, _, _ = _observer_controller(plant, 2 * math.pi * wr_hz, regulator_zeta, ratio, estimator_zeta)
        m = loop_margins(Pid * control.tf(C), w_min=w_target / 100, w_max=w_target * 100)
        return m.crossover_w / (2 * math.pi)

    grid = np.geomspace(target / 50.0, target * 5.0, 25)
    vals = np.array([crossover_of(g) for g in grid]) - target
    ok = np.flatnonzero(np.isfinite(vals[:-1]) & np.isfinite(vals[1:]) & (vals[:-1] * vals[1:] <= 0))
    if ok.size == 0:
        raise InvalidParameterError(
            f"no regulator frequency in [{grid[0]:.3g}, {grid[-1]:.3g}] Hz gives a {target} Hz crossover "
            "of P_id C; change the damping ratios or the estimator ratio"
        )
    i = ok[0]
    wr_hz = optimize.brentq(
        lambda g: crossover_of(g) - target, grid[i], grid[i + 1], rtol=crossover_rtol / 10
    )
    C, K, Lg = _observer_controller(plant, 2 * math.pi * wr_hz, regulator_zeta, ratio, estimator_zeta)
    margins = loop_margins(Pid * control.tf(C))
    crossover_hz = margins.crossover_w / (2 * math.pi)
    if abs(crossover_hz - target) > 10 * crossover_rtol * target:
        raise InvalidParameterError(
            f"crossover search converged to {crossover_hz:.6g} Hz, not {target} Hz"
        )
    cl = servo_loop(Pid, C)
    return OuterLoop(
        C=C,
        K=K,
        L=Lg,
        plant=plant,
        crossover_hz=crossover_hz,
        margins=margins,
        poles=cl.poles,
        regulator_wn_hz=float(wr_hz),
        regulator_zeta=float(regulator_zeta),
        estimator_ratio=float(ratio),
        estimator_zeta=float(estimator_zeta),
        method=method,
    )

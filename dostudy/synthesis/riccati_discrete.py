"""Discrete-time Riccati (SLICOT ``sb10dd``) H-infinity synthesis, guarded and verified.

The discrete-time sibling of :func:`~dostudy.synthesis.riccati.riccati_hinfsyn`, with the same
machinery (:mod:`.riccati`): the plant checks, the regularization of a singular problem
(:func:`~dostudy.synthesis.riccati.regularize` keeps ``dt``), the fork-guarded child with a
timeout, the verified bisection on gamma and the loop shift of ``D22``.

What ``sb10dd`` needs (slycot 0.7.1, ``slycot/synthesis.py``)::

    gamma_est, Ak, Bk, Ck, Dk, X, Z, rcond = sb10dd(n, m, np, ncon, nmeas, gamma, A, B, C, D,
                                                    tol=0.0, ldwork=None)

* the *given* level ``gamma`` only: there is no ``job`` and no gamma search (``gamma_est`` is
  the ``gamma`` passed in), so the optimum is always found by our verified bisection;
* (A1) ``(A, B2)`` stabilizable and ``(C2, A)`` detectable; (A2) ``D12`` full column rank and
  ``D21`` full row rank (the paper's problem has ``D21 = D_p = 0`` for a ZOH model of a strictly
  proper ``P``: regularize it); (A3)/(A4) no invariant zeros of ``[A - z I, B2; C1, D12]`` and
  ``[A - z I, B1; C2, D21]`` on the unit circle; ``D22`` is handled by ``sb10dd`` itself
  (``rcond[5]`` is that of ``I + Dk_hat D22``), here removed by loop shifting by default;
* errors are raised as ``SlycotArithmeticError`` with ``info`` 1-9 (5: gamma too small; 6, 7:
  a Riccati equation not solved).  **Below the optimum ``sb10dd`` can return a controller without
  any error that does not stabilize the plant** (measured on the discrete HDD problem: gamma 2.3
  at 26.4 kHz, closed-loop spectral radius 1.88), so every controller is rebuilt and its closed
  loop checked in the unit circle (:func:`~dostudy.lti.discrete.is_schur`) and its norm recomputed
  (:func:`~dostudy.lti.hinfnorm.hinf_norm`, discrete) before a level is accepted.

The plant is diagonally balanced (an exact similarity: the controller, a map ``y -> u``, is the
same for every state coordinate); a time scaling, as in continuous time, has no discrete analogue.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import control
import numpy as np

from ..errors import InvalidParameterError, ReconstructionError, RiccatiError, RiccatiVerificationError
from ..lti.balance import balance_arrays
from ..lti.discrete import equivalent_abscissa, is_schur, sample_time, spectral_radius
from ..lti.hinfnorm import hinf_norm
from . import riccati as _R
from .loop_shift import unshift_controller

__all__ = ["DiscreteRiccatiResult", "riccati_hinfsyn_discrete"]


def _require_sb10dd():
    _R.require_slycot()  # OptionalDependencyError without slycot (one home for the hint)
    from slycot import sb10dd

    return sb10dd


def _verify_discrete(sys: control.StateSpace, K: control.StateSpace) -> tuple[float, bool, float]:
    """Closed loop ``sys.lft(K)`` in discrete time: (verified norm, Schur stable?, spectral radius)."""
    CL = sys.lft(K)
    A = np.asarray(CL.A, dtype=float)
    rho = spectral_radius(A) if CL.nstates else 0.0
    if not is_schur(A):
        return math.inf, False, rho
    return float(hinf_norm(CL)), True, rho


def _solve_child_discrete(A, B, C, D, nmeas, ncon, dt, gamma, rtol, verify_rtol, gamma_max, tol):
    """Body of the guarded discrete computation (runs in the child process)."""
    sb10dd = _require_sb10dd()
    n, m = B.shape
    p = C.shape[0]
    sys = control.ss(A, B, C, D, dt)
    As, Bs, Cs, _ = balance_arrays(A, B, C)
    t0 = time.perf_counter()
    calls = 0
    best = None
    last_error = ""

    def attempt(g):
        nonlocal calls, best, last_error
        calls += 1
        try:
            out = sb10dd(n, m, p, ncon, nmeas, g, As, Bs, Cs, D, tol=tol)
        except Exception as exc:  # slycot raises SlycotArithmeticError / SlycotParameterError
            last_error = f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
            return None
        K = control.ss(out[1], out[2], out[3], out[4], dt)
        ver, stable, rho = _verify_discrete(sys, K)
        if not stable:
            last_error = (f"sb10dd returned a controller at gamma={g:.7g} with closed-loop spectral radius "
                          f"{rho:.4g}")
        rec = {"gamma_reported": float(g), "ver": ver, "stable": stable,
               "K": tuple(np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D)),
               "rcond": tuple(float(r) for r in out[7])}
        if stable and (best is None or ver < best["ver"]):
            best = rec
        return rec

    if gamma is not None:  # suboptimal (central) controller at the given level
        chosen = attempt(gamma)
    else:
        chosen = _R.verified_bisection(attempt, lambda: best, rtol, verify_rtol, gamma_max)
        if "error" in chosen:
            return dict(chosen, error=chosen["error"] + last_error, calls=calls)
    solve_time = time.perf_counter() - t0
    if chosen is None:
        return {"error": last_error or "sb10dd returned no controller", "calls": calls}
    return dict(chosen, calls=calls, solve_time=solve_time)


@dataclass(frozen=True)
class DiscreteRiccatiResult(_R.RiccatiResult):
    """A discrete-time Riccati (``sb10dd``) controller with its independent verification.

    The attributes of :class:`~dostudy.synthesis.riccati.RiccatiResult` (``K`` on the plant's
    ``dt``; ``stable``: closed loop Schur; ``spectral_abscissa``: ``ln(spectral_radius) / dt``
    [rad/s], the equivalent continuous decay rate; ``rcond``: the 8 estimates of ``sb10dd``), and

    Attributes
    ----------
    spectral_radius : float
        Largest ``|z|`` of the closed-loop poles (``< 1``).
    dt : float
        Sample time [s] (1.0 for ``dt=True``).
    """

    spectral_radius: float = math.nan
    dt: float = math.nan


def riccati_hinfsyn_discrete(
    P,
    nmeas: int | None = None,
    ncon: int | None = None,
    *,
    gamma: float | None = None,
    timeout: float = _R.DEFAULT_TIMEOUT,
    loop_shift: bool = True,
    rtol: float = 1e-6,
    verify_rtol: float = 1e-3,
    gamma_max: float = 1e8,
    check_rank: bool = True,
    rank_tol: float = 1e-10,
    tol: float = 0.0,
) -> DiscreteRiccatiResult:
    """Discrete-time H-infinity output-feedback synthesis by SLICOT ``sb10dd``, guarded and verified.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Discrete-time generalized plant (``dt > 0`` or ``True``), inputs ``[w, u]``, outputs
        ``[z, y]`` (``u``, ``y`` last), regular (``D12`` full column rank, ``D21`` full row rank;
        :func:`~dostudy.synthesis.riccati.regularize` otherwise).
    nmeas, ncon : int, optional
        Numbers of measurements and controls (taken from a ``GeneralizedPlant``).
    gamma : float, optional
        A central controller at this level; ``None``: the verified bisection on gamma (levels
        ``1, 4, 16, ...`` until one is accepted, then halving to ``rtol``), a level being accepted
        only when the rebuilt closed loop is Schur with verified discrete norm ``<= gamma (1 +
        verify_rtol)``; the controller of least verified norm is returned.
    timeout : float
        Wall-time limit [s] of the whole computation (a forked child process).
    loop_shift : bool
        Remove ``D22`` before calling ``sb10dd`` and map the controller back,
        ``K = K0 (I + D22 K0)^-1``; with False ``sb10dd`` handles ``D22``.
    rtol, verify_rtol, gamma_max, check_rank, rank_tol
        As in :func:`~dostudy.synthesis.riccati.riccati_hinfsyn`.
    tol : float
        ``sb10dd``'s rank tolerance (``<= 0``: its default ``1000 eps``).

    Returns
    -------
    DiscreteRiccatiResult

    Raises
    ------
    OptionalDependencyError
        slycot is not installed.
    RiccatiTimeoutError
        The computation did not finish within ``timeout``.
    RiccatiError
        ``sb10dd`` failed at every level, the problem is singular (``check_rank``) or the loop
        shift is ill posed.
    RiccatiVerificationError
        The returned controller does not pass the parent's check.
    InvalidParameterError, ModelError
        Bad arguments, or a continuous-time plant.

    Examples
    --------
    >>> import control
    >>> # x+ = 0.5 x + w + u, z = [x; u], y = x + w (regular)
    >>> G = control.ss([[0.5]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], 0.1)
    >>> r = riccati_hinfsyn_discrete(G, 1, 1, rtol=1e-4)
    >>> r.stable, r.K.dt, bool(r.spectral_radius < 1)
    (True, 0.1, True)
    """
    _require_sb10dd()
    sys, ny, nu = _R.plant_state_space(P, nmeas, ncon, discrete=True)
    dt = sample_time(sys)
    for nm, v in (("timeout", timeout), ("gamma_max", gamma_max)):
        if not (math.isfinite(v) and v > 0):
            raise InvalidParameterError(f"{nm} must be finite and > 0, got {v!r}")
    if gamma is not None and not (math.isfinite(gamma) and gamma > 0):
        raise InvalidParameterError(f"gamma must be finite and > 0 (or None for optimal), got {gamma!r}")
    if not (0 < rtol < 0.5 and 0 <= verify_rtol < 0.5):
        raise InvalidParameterError(
            f"need 0 < rtol < 0.5 and 0 <= verify_rtol < 0.5, got {rtol}, {verify_rtol}")
    if not math.isfinite(tol):
        raise InvalidParameterError(f"tol must be finite, got {tol!r}")
    t0 = time.perf_counter()
    A, B, C, D = _R.controller_matrices(sys)
    if check_rank:
        _R.check_regular(D, nu, ny, rank_tol, "sb10dd")
    D22 = D[-ny:, -nu:].copy()
    shifted = bool(loop_shift and np.any(D22))
    Dsyn = D.copy()
    if shifted:
        Dsyn[-ny:, -nu:] = 0.0
    res = _R.run_guarded((A, B, C, Dsyn, ny, nu, sys.dt, gamma, rtol, verify_rtol, gamma_max, float(tol)),
                          timeout, target=_solve_child_discrete, routine="sb10dd")
    if "error" in res:
        raise RiccatiError(f"sb10dd found no stabilizing controller ({res['calls']} calls): {res['error']}")
    K = control.ss(*res["K"], sys.dt)
    if shifted:
        try:
            K0 = unshift_controller(K, D22)  # the one loop shift (dostudy.synthesis.loop_shift)
        except ReconstructionError as exc:
            raise RiccatiError(f"loop shifting is ill posed ({exc}); retry with loop_shift=False") from exc
        K = control.ss(K0.A, K0.B, K0.C, K0.D, sys.dt)
    ver, stable, rho = _verify_discrete(sys, K)
    if not stable:
        raise RiccatiVerificationError(
            "the sb10dd controller does not stabilize the plant "
            f"(closed-loop spectral radius {rho:.6g} >= 1)")
    level = float(res["gamma_reported"])
    if not ver <= level * (1.0 + verify_rtol):
        raise RiccatiVerificationError(
            f"verified closed-loop norm {ver:.6g} exceeds the accepted level {level:.6g} "
            f"(1 + verify_rtol = {1 + verify_rtol:g})")
    return DiscreteRiccatiResult(
        K=K, gamma=ver, gamma_reported=level, stable=stable, spectral_abscissa=equivalent_abscissa(rho, dt),
        solve_time=float(res["solve_time"]), total_time=time.perf_counter() - t0, calls=int(res["calls"]),
        rcond=tuple(res["rcond"]), loop_shifted=shifted, spectral_radius=rho, dt=dt)

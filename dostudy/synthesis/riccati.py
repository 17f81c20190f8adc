"""Riccati (SLICOT ``sb10ad``) H-infinity synthesis as an independent reference for the LMI route.

The Q filter of Kim & Suh (2020) is an H-infinity controller of the generalized plant of
eq. (12), which is *singular*: ``D21 = D_p = 0`` for a strictly proper fictitious plant.
The Riccati formulas (Glover & Doyle 1988; Doyle, Glover, Khargonekar & Francis 1989, as
implemented by SLICOT ``SB10AD`` behind :func:`control.hinfsyn`) need ``D12`` of full column
rank and ``D21`` of full row rank, so this module

* regularizes the plant (:func:`regularize`: a fictitious sensor-noise input ``eps v`` on
  ``y`` and, if ``D12`` is rank deficient, a fictitious control penalty ``eps u``);
* runs every ``sb10ad`` call in a forked child process with a timeout (``sb10ad`` can hang
  forever on an ill-posed problem) and raises :class:`RiccatiTimeoutError`;
* never trusts the reported gamma: each controller is rebuilt, the closed loop
  ``P.lft(K)`` (``u = K y``) is checked for stability and its norm recomputed with
  :func:`~dostudy.synthesis.hinfnorm.hinf_norm` (``control.hinfsyn`` reported gamma = 1.02 for
  a controller of closed-loop norm 18.6 on the regularized HDD problem);
* removes ``D22`` by loop shifting (``sb10ad`` handles ``D22 != 0`` itself; on the HDD
  problem both give the same controller, the option is kept to check it);
* sweeps ``eps -> 0`` (:func:`riccati_reference`) to approach the optimum of the singular
  problem, evaluating each regularized controller on the original plant.

``slycot`` is optional: it is imported inside the functions that need it.

This module is longer than 600 lines because the fork-guarded SLICOT call, its verification
and the epsilon sweep of the reference form one route with one set of failure modes.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import time
from dataclasses import dataclass, field

import control
import numpy as np

from ..errors import (
    InvalidParameterError,
    ModelError,
    OptionalDependencyError,
    ReconstructionError,
    RiccatiError,
    RiccatiTimeoutError,
    RiccatiVerificationError,
)
from ..lti.balance import balance_arrays
from ..lti.convert import is_discrete
from ..lti.hinfnorm import hinf_norm, spectral_abscissa
from .loop_shift import unshift_controller
from .plant import GeneralizedPlant

__all__ = [
    "RiccatiResult",
    "RiccatiSweepRow",
    "RiccatiReference",
    "regularize",
    "riccati_hinfsyn",
    "riccati_reference",
    "DEFAULT_TIMEOUT",
]

#: Default wall-time limit [s] of one guarded slycot computation.
DEFAULT_TIMEOUT = 30.0

_SLYCOT_HINT = "pip install slycot==0.7.1 (or: pip install 'dostudy[riccati]')"


def require_slycot():
    """SLICOT's ``sb10ad`` (raises :class:`~dostudy.errors.OptionalDependencyError` without slycot)."""
    try:
        import slycot  # noqa: F401
        from slycot import sb10ad
    except ImportError as exc:  # pragma: no cover - exercised only without slycot
        raise OptionalDependencyError(
            f"the Riccati route needs slycot (SLICOT sb10ad), which is not installed: {_SLYCOT_HINT}"
        ) from exc
    return sb10ad


# --------------------------------------------------------------------------------------
# plant handling
# --------------------------------------------------------------------------------------
def plant_state_space(P, nmeas, ncon, *,
                      discrete: bool | None = False) -> tuple[control.StateSpace, int, int]:
    """Accept a ``control.StateSpace`` or a ``GeneralizedPlant``; check the partition.

    ``discrete``: False (default) requires a continuous-time plant, True a discrete-time one
    (``dt > 0`` or ``True``), None accepts both.
    """
    sys = getattr(P, "sys", P)
    if hasattr(P, "ny") and hasattr(P, "nu"):
        nmeas = P.ny if nmeas is None else nmeas
        ncon = P.nu if ncon is None else ncon
        if (nmeas, ncon) != (P.ny, P.nu):
            raise InvalidParameterError(
                f"nmeas={nmeas}, ncon={ncon} disagree with the GeneralizedPlant partition "
                f"(ny={P.ny}, nu={P.nu}); omit them or pass matching values"
            )
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise ModelError(f"expected a control.StateSpace or GeneralizedPlant, got {type(P).__name__}")
    if discrete is False and is_discrete(sys):
        raise ModelError(
            f"the Riccati route handles continuous-time plants only (dt=0), got dt={sys.dt}; for a "
            "discrete-time plant use dostudy.synthesis.riccati_discrete.riccati_hinfsyn_discrete (sb10dd)"
        )
    if discrete is True and not is_discrete(sys):
        raise ModelError(f"the discrete Riccati route needs a discrete-time plant (dt > 0), got dt={sys.dt}")
    if nmeas is None or ncon is None:
        raise InvalidParameterError("give nmeas and ncon (numbers of measurements and controls)")
    nmeas, ncon = int(nmeas), int(ncon)
    if not (1 <= nmeas < sys.noutputs and 1 <= ncon < sys.ninputs):
        raise InvalidParameterError(
            f"need 1 <= nmeas < {sys.noutputs} outputs and 1 <= ncon < {sys.ninputs} inputs, "
            f"got nmeas={nmeas}, ncon={ncon}"
        )
    if sys.nstates == 0:
        raise ModelError("the generalized plant has no states; the Riccati route needs n >= 1")
    for name in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(np.asarray(getattr(sys, name), dtype=float))):
            raise InvalidParameterError(f"plant matrix {name} contains NaN or inf; give finite matrices")
    return sys, nmeas, ncon


def controller_matrices(sys):
    """``(A, B, C, D)`` of a state-space system as 2-D float arrays of its shape (0 states kept)."""
    n, m, p = sys.nstates, sys.ninputs, sys.noutputs
    A = np.asarray(sys.A, dtype=float).reshape(n, n)
    B = np.asarray(sys.B, dtype=float).reshape(n, m)
    C = np.asarray(sys.C, dtype=float).reshape(p, n)
    D = np.asarray(sys.D, dtype=float).reshape(p, m)
    return A, B, C, D


def regularize(P, eps: float, nmeas: int | None = None, ncon: int | None = None, *,
               sensor: bool | str = "auto", control_penalty: bool | str = "auto",
               rank_tol: float = 1e-10) -> control.StateSpace:
    """Regularized plant for the Riccati formulas (fictitious sensor noise / control penalty).

    With ``P: [w, u] -> [z, y]``, the regularized plant is::

        inputs  [w, v, u]        y   = C2 x + D21 w + eps * v + D22 u     (v: nmeas fictitious noises)
        outputs [z, z_u, y]      z_u = eps * u                            (z_u: ncon fictitious penalties)

    so ``D21_reg = [D21, eps I]`` has full row rank and ``D12_reg = [D12; eps I]`` full column
    rank. The closed loop of the original plant is the ``w -> z`` sub-block of the regularized
    one, so for any controller ``||T_orig|| <= ||T_reg||`` and the regularized optimum
    decreases monotonically to the singular optimum as ``eps -> 0``.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant with ``u`` the last ``ncon`` inputs, ``y`` the last ``nmeas`` outputs.
    eps : float
        Regularization level (``> 0``), in the units of ``y`` per unit ``v`` (and of ``z`` per ``u``).
    nmeas, ncon : int, optional
        Numbers of measurements and controls (taken from a ``GeneralizedPlant``).
    sensor : {"auto", True, False}
        Add the noise input ``v``: always (True), never (False), or when ``D21`` is row-rank
        deficient (``"auto"``, default).
    control_penalty : {"auto", True, False}
        Add the output ``z_u``: always, never, or when ``D12`` is column-rank deficient (default).
    rank_tol : float
        Relative singular-value threshold of the rank tests.

    Returns
    -------
    control.StateSpace or GeneralizedPlant
        The regularized plant (a ``GeneralizedPlant`` if ``P`` is one); measurements and
        controls are still last. A discrete-time plant stays discrete (same ``dt``).

    Raises
    ------
    InvalidParameterError
        ``eps`` not finite and positive, or bad partition.
    """
    if not (isinstance(eps, (int, float, np.floating)) and math.isfinite(eps) and eps > 0):
        raise InvalidParameterError(f"eps must be a finite number > 0, got {eps!r}")
    for nm, opt in (("sensor", sensor), ("control_penalty", control_penalty)):
        if opt not in ("auto", True, False):
            raise InvalidParameterError(f"{nm} must be 'auto', True or False, got {opt!r}")
    sys, ny, nu = plant_state_space(P, nmeas, ncon, discrete=None)
    A, B, C, D = controller_matrices(sys)
    n = A.shape[0]
    nw, nz = B.shape[1] - nu, C.shape[0] - ny
    D12, D21 = D[:nz, nw:], D[nz:, :nw]

    def deficient(M, k):
        if M.size == 0:
            return True
        s = np.linalg.svd(M, compute_uv=False)
        return int(np.sum(s > rank_tol * max(1.0, s[0]))) < k

    add_v = deficient(D21, ny) if sensor == "auto" else bool(sensor)
    add_z = deficient(D12, nu) if control_penalty == "auto" else bool(control_penalty)
    kv = ny if add_v else 0
    kz = nu if add_z else 0
    B_new = np.hstack([B[:, :nw], np.zeros((n, kv)), B[:, nw:]])
    C_new = np.vstack([C[:nz], np.zeros((kz, n)), C[nz:]])
    D_new = np.zeros((nz + kz + ny, nw + kv + nu))
    D_new[:nz, :nw] = D[:nz, :nw]
    D_new[:nz, nw + kv:] = D12
    D_new[nz + kz:, :nw] = D21
    D_new[nz + kz:, nw + kv:] = D[nz:, nw:]
    if kv:
        D_new[nz + kz:, nw:nw + kv] = eps * np.eye(ny)
    if kz:
        D_new[nz:nz + kz, nw + kv:] = eps * np.eye(nu)
    if not is_discrete(sys):
        out = control.ss(A, B_new, C_new, D_new)
    else:  # a discrete plant stays on its time base
        out = control.ss(A, B_new, C_new, D_new, sys.dt)
    if isinstance(P, GeneralizedPlant):
        return GeneralizedPlant(out, nw + kv, nu, nz + kz, ny)
    return out


def check_regular(D, nu: int, ny: int, rank_tol: float, routine: str) -> None:
    """Raise :class:`RiccatiError` unless ``D12`` has full column rank and ``D21`` full row rank."""
    nw, nz = D.shape[1] - nu, D.shape[0] - ny
    for name, M, k in (("D12", D[:nz, nw:], nu), ("D21", D[nz:, :nw], ny)):
        s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
        rank = int(np.sum(s > rank_tol * max(1.0, s[0]))) if s.size else 0
        if rank < k:
            raise RiccatiError(
                f"{name} has rank {rank} < {k}: a singular H-infinity problem, outside the Riccati "
                f"formulas ({routine} may hang on it); regularize it with regularize(P, eps, nmeas, ncon) "
                "or use the LMI route"
            )


# --------------------------------------------------------------------------------------
# guarded slycot computations
# --------------------------------------------------------------------------------------
def _verify(sys, K) -> tuple[float, bool, float]:
    """Closed loop ``sys.lft(K)``: (verified H-inf norm, stable?, spectral abscissa [rad/s])."""
    CL = sys.lft(K)
    a = spectral_abscissa(np.asarray(CL.A, dtype=float)) if CL.nstates else -math.inf
    if not a < 0:
        return math.inf, False, a
    return float(hinf_norm(CL)), True, a


def _scaled(A, B, C, freq_scale):
    """Realization of ``G(freq_scale * s)`` with diagonal balancing of ``A``."""
    As, Bs, Cs, _ = balance_arrays(A / freq_scale, B / freq_scale, C)
    return As, Bs, Cs


def _solve_child(A, B, C, D, nmeas, ncon, gamma, search, freq_scale, rtol, verify_rtol, gamma_max):
    """Body of the guarded computation (runs in the child process).

    Returns a dict with the best verified controller (matrices in unscaled time).
    """
    sb10ad = require_slycot()
    n, m = B.shape
    p = C.shape[0]
    sys = control.ss(A, B, C, D)
    As, Bs, Cs = _scaled(A, B, C, freq_scale)
    t0 = time.perf_counter()
    calls = 0
    best = None
    last_error = ""

    def attempt(g, job):
        nonlocal calls, best, last_error
        calls += 1
        try:
            out = sb10ad(n, m, p, ncon, nmeas, g, As, Bs, Cs, D, job=job)
        except Exception as exc:  # slycot raises SlycotArithmeticError / SlycotParameterError
            last_error = f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
            return None
        K = control.ss(out[1] * freq_scale, out[2] * freq_scale, out[3], out[4])
        ver, stable, _a = _verify(sys, K)
        rec = {"gamma_reported": float(out[0]), "ver": ver, "stable": stable,
               "K": tuple(np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D)),
               "rcond": tuple(float(r) for r in out[9])}
        if stable and (best is None or ver < best["ver"]):
            best = rec
        return rec

    if search == "slicot":  # control.hinfsyn behaviour: sb10ad's own bisection + scan from gamma
        rec = attempt(1e100 if gamma is None else gamma, 3)
        chosen = rec
    elif gamma is not None:  # suboptimal controller at the given level
        chosen = attempt(gamma, 4)
    else:  # verified bisection on gamma (job=4 at each level)
        chosen = verified_bisection(lambda g: attempt(g, 4), lambda: best, rtol, verify_rtol, gamma_max)
        if "error" in chosen:
            return dict(chosen, error=chosen["error"] + last_error, calls=calls)
    solve_time = time.perf_counter() - t0
    if chosen is None:
        return {"error": last_error or "sb10ad returned no controller", "calls": calls}
    return dict(chosen, calls=calls, solve_time=solve_time)


def verified_bisection(attempt, best, rtol, verify_rtol, gamma_max) -> dict:
    """Verified bisection on gamma (runs in the child): the level of least accepted gamma.

    ``attempt(g)`` computes and verifies the central controller at ``g`` (a record dict, or
    ``None`` when the solver failed); a level is accepted when its record is stable with verified
    norm ``<= g (1 + verify_rtol)``. Levels ``1, 4, 16, ...`` bracket the optimum, then the bracket
    is halved until its relative width is ``<= rtol``. Returns ``best()`` (the stable record of
    least verified norm) with ``gamma_reported`` = the least accepted level, or ``{"error": ...}``.
    """
    lo, hi, g = 0.0, None, 1.0
    while hi is None and g <= gamma_max:
        rec = attempt(g)
        if rec is not None and rec["stable"] and rec["ver"] <= g * (1 + verify_rtol):
            hi = g
        else:
            lo, g = g, 4.0 * g
    if hi is None:
        return {"error": f"no verified controller for gamma up to {gamma_max:g}; last: "}
    while hi - lo > rtol * hi:
        g = 0.5 * (lo + hi)
        rec = attempt(g)
        if rec is not None and rec["stable"] and rec["ver"] <= g * (1 + verify_rtol):
            hi = g
        else:
            lo = g
    return dict(best(), gamma_reported=hi)


def _child_entry(conn, args, target=None):
    try:
        conn.send(("ok", (_solve_child if target is None else target)(*args)))
    except BaseException as exc:  # report everything to the parent
        conn.send(("exc", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def run_guarded(args, timeout, *, target=None, routine: str = "sb10ad"):
    """Run :func:`_solve_child` (or ``target``) in a forked process; kill it after ``timeout`` [s]."""
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods else "spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child_entry, args=(child, args, target), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout):
            raise RiccatiTimeoutError(
                f"slycot {routine} did not return within {timeout:g} s (it can hang on an ill-posed plant, "
                "e.g. rank-deficient D12 or D21): regularize the plant (regularize(P, eps)) or raise timeout"
            )
        try:
            status, payload = parent.recv()
        except EOFError as exc:
            raise RiccatiError(
                f"the slycot child process died (exit code {proc.exitcode}) without a result"
            ) from exc
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        parent.close()
    if status == "exc":
        if payload.startswith("OptionalDependencyError"):
            raise OptionalDependencyError(payload)
        raise RiccatiError(f"the Riccati computation failed: {payload}")
    return payload


# --------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RiccatiResult:
    """A Riccati (``sb10ad``) H-infinity controller with its independent verification.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (closed loop ``P.lft(K)``), in the plant's time units [s].
    gamma : float
        Verified closed-loop H-infinity norm of ``P.lft(K)`` (by :func:`hinf_norm`), on the
        plant given (the regularized one if it was regularized).
    gamma_reported : float
        The gamma the Riccati route reports: ``sb10ad``'s estimate for ``search="slicot"``,
        the level given for a fixed ``gamma``, the upper end of the verified bisection otherwise.
    stable : bool
        The closed loop is internally stable (all poles ``Re < 0``).
    spectral_abscissa : float
        Largest real part of the closed-loop poles [rad/s].
    solve_time : float
        Wall time of the slycot computation in the child [s].
    total_time : float
        Wall time including the process fork and the parent's verification [s].
    calls : int
        Number of ``sb10ad`` calls.
    rcond : tuple of float
        ``sb10ad``'s reciprocal condition estimates (control/measurement transformations,
        X and Y Riccati equations) of the returned controller.
    loop_shifted : bool
        Whether ``D22`` was removed by loop shifting before calling ``sb10ad``.
    """

    K: control.StateSpace
    gamma: float
    gamma_reported: float
    stable: bool
    spectral_abscissa: float
    solve_time: float
    total_time: float
    calls: int
    rcond: tuple
    loop_shifted: bool


def riccati_hinfsyn(
    P,
    nmeas: int | None = None,
    ncon: int | None = None,
    *,
    gamma: float | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    search: str = "verified",
    loop_shift: bool = True,
    freq_scale: float = 1.0,
    rtol: float = 1e-6,
    verify_rtol: float = 1e-3,
    gamma_max: float = 1e8,
    check_rank: bool = True,
    rank_tol: float = 1e-10,
) -> RiccatiResult:
    """H-infinity output-feedback synthesis by the Riccati formulas (SLICOT ``sb10ad``), guarded.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant, inputs ``[w, u]``, outputs ``[z, y]`` (``u``, ``y`` last). It must
        satisfy the regular-problem assumptions (``D12`` full column rank, ``D21`` full row
        rank); use :func:`regularize` otherwise.
    nmeas, ncon : int, optional
        Numbers of measurements ``y`` and controls ``u`` (taken from a ``GeneralizedPlant``).
    gamma : float, optional
        If given, a suboptimal controller at this level (``sb10ad`` job 4). If None, the optimum
        is searched (see ``search``).
    timeout : float
        Wall-time limit [s] of the whole slycot computation (run in a forked child process).
    search : {"verified", "slicot"}
        ``"verified"`` (default): bisection on gamma with ``sb10ad`` job 4 at each level, a level
        being accepted only when the rebuilt closed loop is stable with verified norm
        ``<= gamma (1 + verify_rtol)``; the controller of least verified norm is returned.
        ``"slicot"``: ``sb10ad``'s own bisection + scan (job 3) from ``gamma`` (default 1e100),
        exactly what :func:`control.hinfsyn` does; its reported gamma may be far off.
    loop_shift : bool
        Remove ``D22`` before calling ``sb10ad`` (synthesis for ``y0 = y - D22 u``) and map the
        controller back, ``K = K0 (I + D22 K0)^-1``. With False, ``sb10ad`` handles ``D22``.
    freq_scale : float
        Time-unit scaling [rad/s]: ``sb10ad`` sees ``G(freq_scale * s)`` (balanced); the controller
        is mapped back. The norm is invariant; ``sb10ad``'s numerics are not.
    rtol : float
        Relative width at which the verified bisection stops.
    verify_rtol : float
        Relative excess of the verified norm over the level tolerated when accepting a level.
    gamma_max : float
        Largest level tried by the verified bisection before giving up.
    check_rank : bool
        Refuse at once (``RiccatiError``) a plant with ``D12`` column-rank or ``D21`` row-rank
        deficient, on which ``sb10ad`` may hang until the timeout. False sends it to ``sb10ad``.
    rank_tol : float
        Relative singular-value threshold of that rank check.

    Returns
    -------
    RiccatiResult

    Raises
    ------
    OptionalDependencyError
        slycot is not installed.
    RiccatiTimeoutError
        The computation did not finish within ``timeout``.
    RiccatiError
        ``sb10ad`` failed (assumptions violated, gamma too small) or the controller is not
        stabilizing / not well posed.
    InvalidParameterError, ModelError
        Bad arguments.
    """
    require_slycot()
    sys, ny, nu = plant_state_space(P, nmeas, ncon)
    for nm, v, lo_ok in (("timeout", timeout, 0.0), ("freq_scale", freq_scale, 0.0),
                         ("gamma_max", gamma_max, 0.0)):
        if not (math.isfinite(v) and v > lo_ok):
            raise InvalidParameterError(f"{nm} must be finite and > 0, got {v!r}")
    if gamma is not None and not (math.isfinite(gamma) and gamma > 0):
        raise InvalidParameterError(f"gamma must be finite and > 0 (or None for optimal), got {gamma!r}")
    if search not in ("verified", "slicot"):
        raise InvalidParameterError(f"search must be 'verified' or 'slicot', got {search!r}")
    if not (0 < rtol < 0.5 and 0 <= verify_rtol < 0.5):
        raise InvalidParameterError(
            f"need 0 < rtol < 0.5 and 0 <= verify_rtol < 0.5, got {rtol}, {verify_rtol}"
        )
    t0 = time.perf_counter()
    A, B, C, D = controller_matrices(sys)
    if check_rank:
        check_regular(D, nu, ny, rank_tol, "sb10ad")
    D22 = D[-ny:, -nu:].copy()
    shifted = bool(loop_shift and np.any(D22))
    Dsyn = D.copy()
    if shifted:
        Dsyn[-ny:, -nu:] = 0.0
    res = run_guarded((A, B, C, Dsyn, ny, nu, gamma, search, float(freq_scale), rtol, verify_rtol,
                        gamma_max), timeout)
    if "error" in res:
        raise RiccatiError(f"sb10ad found no stabilizing controller ({res['calls']} calls): {res['error']}")
    K = control.ss(*res["K"])
    if shifted:
        # K0: y0 -> u with y0 = y - D22 u  =>  u = K0 (y - D22 u)  =>  K = K0 (I + D22 K0)^-1,
        # the loop shift of the LMI route (one home: dostudy.synthesis.loop_shift)
        try:
            K = unshift_controller(K, D22)
        except ReconstructionError as exc:
            raise RiccatiError(
                f"loop shifting is ill posed ({exc}); retry with loop_shift=False"
            ) from exc
    ver, stable, a = _verify(sys, K)
    if not stable:
        raise RiccatiVerificationError(
            "the sb10ad controller does not stabilize the plant "
            f"(closed-loop spectral abscissa {a:.3g} rad/s)"
        )
    level = float(res["gamma_reported"])
    if search != "slicot" and not ver <= level * (1.0 + verify_rtol):
        # the verified search accepted this level only after the same check in the child: a
        # failure here means the returned controller is not the one that was checked
        raise RiccatiVerificationError(
            f"verified closed-loop norm {ver:.6g} exceeds the accepted level {level:.6g} "
            f"(1 + verify_rtol = {1 + verify_rtol:g}); retry with another freq_scale or the LMI route"
        )
    return RiccatiResult(K=K, gamma=ver, gamma_reported=float(res["gamma_reported"]), stable=stable,
                         spectral_abscissa=a, solve_time=float(res["solve_time"]),
                         total_time=time.perf_counter() - t0, calls=int(res["calls"]),
                         rcond=tuple(res["rcond"]), loop_shifted=shifted)


@dataclass(frozen=True)
class RiccatiSweepRow:
    """One regularization level of :func:`riccati_reference`.

    Attributes
    ----------
    eps : float
        Regularization level.
    gamma_reported : float
        Gamma reported by the Riccati route on the regularized plant (nan on failure).
    gamma_regularized : float
        Verified closed-loop norm on the regularized plant (nan on failure).
    gamma_original : float
        Verified closed-loop norm of the same controller on the original (singular) plant.
    stable : bool
        Closed loop with the original plant internally stable.
    time : float
        Wall time of this level [s].
    freq_scale : float
        The ``freq_scale`` of the best of the tried realizations.
    error : str
        Failure message ("" on success).
    """

    eps: float
    gamma_reported: float
    gamma_regularized: float
    gamma_original: float
    stable: bool
    time: float
    freq_scale: float = 1.0
    error: str = ""


@dataclass(frozen=True)
class RiccatiReference:
    """The ``eps -> 0`` sweep and its converged reference gamma.

    Attributes
    ----------
    rows : tuple of RiccatiSweepRow
        One row per ``eps`` (in the order of decreasing ``eps``).
    gamma : float
        Reference gamma: verified original-plant norm at the converged level (see
        :func:`riccati_reference` for the rule). It is attained by ``K``, so it is an upper
        bound of the optimum of the singular problem.
    eps : float
        The level selected.
    convergence : float
        Relative decrease from the previous accepted level to the selected one (an estimate of
        how far from converged the reference is; ``nan`` if only one level was accepted).
    K : control.StateSpace
        The controller attaining ``gamma`` on the original plant.
    monotone : bool
        The verified original-plant norms of the valid levels do not increase as ``eps``
        decreases (within ``monotone_rtol``), as the exact regularized optimum does not.
    violations : tuple of float
        The levels ``eps`` whose norm rose above that of a larger ``eps`` (a numerical breakdown
        of the Riccati formulas or of ``sb10ad``'s search; their controllers still count, since
        each is verified on the original plant).
    """

    rows: tuple
    gamma: float
    eps: float
    convergence: float
    K: control.StateSpace = field(repr=False)
    monotone: bool = True
    violations: tuple = ()

    def table(self) -> list[dict]:
        """The sweep as a list of dicts (for ``pandas.DataFrame``)."""
        return [dict(r.__dict__) for r in self.rows]


def riccati_reference(
    P,
    nmeas: int | None = None,
    ncon: int | None = None,
    eps_values=(1e-2, 1e-3, 1e-4, 1e-5, 1e-6),
    timeout: float = DEFAULT_TIMEOUT,
    *,
    freq_scales=(1.0, 1e-1, 1e-2, 1e-3),
    monotone_rtol: float = 1e-6,
    **kwargs,
) -> RiccatiReference:
    """Reference optimum of a (possibly singular) H-infinity problem by regularization ``eps -> 0``.

    For each ``eps`` (sorted decreasing) the plant is regularized (:func:`regularize`) and solved
    with :func:`riccati_hinfsyn` (verified bisection, every call under ``timeout``), once per
    ``freq_scale`` (different, norm-invariant realizations: ``sb10ad``'s accuracy depends on
    them), keeping the controller of least verified norm on the regularized plant. That
    controller is then evaluated on the original plant.

    Rule for the reference: a level is *valid* when its controller stabilizes the original
    plant and its norm there was recomputed (every such norm is attained, hence an upper bound
    of the singular optimum).  The reference is the least verified original-plant norm over the
    valid levels.  The norms should not increase as ``eps`` decreases; a level whose norm does
    (by more than ``monotone_rtol`` over the best of the larger levels) is reported in
    ``violations`` and ``monotone`` is False, but it cannot displace a better level.  (The first
    rule walked the levels and stopped at the first non-monotone one: a single bad solve could
    then hide every later, better level.)

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Original generalized plant.
    nmeas, ncon : int, optional
        Partition (taken from a ``GeneralizedPlant``).
    eps_values : sequence of float
        Regularization levels (> 0).
    timeout : float
        Time limit [s] of each guarded call.
    freq_scales : sequence of float
        Realization time scalings [rad/s] tried at each level.
    monotone_rtol : float
        Tolerance of the monotonicity test.
    **kwargs
        Passed to :func:`riccati_hinfsyn` (``rtol``, ``verify_rtol``, ``loop_shift``).

    Returns
    -------
    RiccatiReference

    Raises
    ------
    RiccatiError
        No level produced a stabilizing verified controller.
    """
    sys, ny, nu = plant_state_space(P, nmeas, ncon)
    eps_values = sorted((float(e) for e in eps_values), reverse=True)
    if not eps_values or not all(math.isfinite(e) and e > 0 for e in eps_values):
        raise InvalidParameterError(f"eps_values must be non-empty finite numbers > 0, got {eps_values!r}")
    if not freq_scales or not all(math.isfinite(f) and f > 0 for f in freq_scales):
        raise InvalidParameterError(f"freq_scales must be non-empty finite numbers > 0, got {freq_scales!r}")
    rows = []
    controllers = []
    for eps in eps_values:
        t0 = time.perf_counter()
        Preg = regularize(sys, eps, ny, nu)
        best, errors = None, []
        for fs in freq_scales:
            try:
                r = riccati_hinfsyn(Preg, ny, nu, timeout=timeout, freq_scale=fs, **kwargs)
            except RiccatiError as exc:  # includes timeouts: recorded, not dropped
                errors.append(f"freq_scale={fs:g}: {exc}")
                continue
            if best is None or r.gamma < best[0].gamma:
                best = (r, fs)
        dt = time.perf_counter() - t0
        if best is None:
            rows.append(RiccatiSweepRow(eps, math.nan, math.nan, math.nan, False, dt, math.nan,
                                        "; ".join(errors)))
            controllers.append(None)
            continue
        r, fs = best
        g0, st0, _ = _verify(sys, r.K)  # same controller on the original plant
        rows.append(RiccatiSweepRow(eps, r.gamma_reported, r.gamma, g0, st0, dt, fs, ""))
        controllers.append(r.K)
    valid = [i for i, row in enumerate(rows)
             if not row.error and row.stable and math.isfinite(row.gamma_original)]
    if not valid:
        raise RiccatiError(
            "no regularization level gave a stabilizing verified controller: "
            + "; ".join(f"eps={r.eps:g}: {r.error or 'unstable'}" for r in rows)
        )
    violations = []
    best_so_far = math.inf
    for i in valid:  # decreasing eps
        g = rows[i].gamma_original
        if g > best_so_far * (1 + monotone_rtol):
            violations.append(rows[i].eps)
        best_so_far = min(best_so_far, g)
    k = min(valid, key=lambda i: rows[i].gamma_original)
    larger = [i for i in valid if i < k]
    conv = (math.nan if not larger else
            (min(rows[i].gamma_original for i in larger) - rows[k].gamma_original) / rows[k].gamma_original)
    return RiccatiReference(rows=tuple(rows), gamma=rows[k].gamma_original, eps=rows[k].eps,
                            convergence=conv, K=controllers[k], monotone=not violations,
                            violations=tuple(violations))

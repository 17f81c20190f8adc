"""Discrete-time H-infinity norm and stability in the unit circle.

The peak gain ``||G||_inf = sup_theta sigma_max(G(e^{j theta}))``, ``theta`` in [rad/sample],
of a stable discrete-time state-space system ``x+ = A x + B u``, ``y = C x + D u``.

Method (``method="auto"``)
--------------------------
1. **Exact bilinear (Cayley) map** to continuous time.  ``z = (1 + s)/(1 - s)`` maps the
   unit circle onto the imaginary axis (``theta = 2 atan(w)``) and the open unit disc onto
   the open left half plane, so the continuous system

   ``Ac = I - 2 F^-1,  Bc = sqrt(2) F^-1 B,  Cc = sqrt(2) C F^-1,  Dc = D - C F^-1 B``,
   ``F = A + I``,

   has ``Gc(j w) = G(e^{j 2 atan w})`` exactly and the same H-infinity norm; its norm is
   computed by the level-set routine of :mod:`.hinfnorm`.
   The map needs ``A + I`` invertible, and it is ill-conditioned when an eigenvalue of ``A``
   is near ``-1`` (a continuous pole near ``-2/|lambda + 1|``).  A real Moebius map of the
   unit circle onto the imaginary axis must send ``+1`` or ``-1`` to infinity (real
   coefficients keep the real axis, which meets the circle only at ``+-1``; a rotation
   ``z -> e^{j phi} z`` would make the matrices complex), so the other choice is the map of
   ``G(-z)`` (realization ``(-A, B, -C, D)``, ``theta = pi - 2 atan(w)``), which sends ``+1``
   to infinity.  The map whose point at infinity is farther from the eigenvalues of ``A`` is
   used.  When both ``+1`` and ``-1`` are within ``1e-3`` of the spectrum, the bilinear step is
   skipped and step 2 runs alone from a grid lower bound.
2. **Symplectic-pencil level set on the unit circle** (the discrete form of
   Boyd-Balakrishnan / Bruinsma-Steinbuch): ``gamma`` is a singular value of
   ``G(e^{j theta})`` iff ``e^{j theta}`` is a generalized eigenvalue of the pencil
   ``M - z N`` (:func:`_pencil`; it needs no inverse of ``A``, ``A + I`` or
   ``gamma^2 I - D^T D``).  Started from the value found in step 1 *re-evaluated on the
   discrete system*, one eigenproblem at ``(1 + 2 rtol) gamma`` normally certifies it; when
   it does not, the iteration goes on (midpoints of the arcs) until it does.

``method="cayley"`` runs step 1 only (then the polish), ``method="pencil"`` step 2 only;
they are independent, which the tests use.  Every reported norm is a value of
``sigma_max(G(e^{j theta}))`` actually evaluated on the discrete system at the reported
``theta``: a lower bound within relative ``2 rtol`` of the supremum.

Unstable systems follow the continuous convention of :func:`.hinfnorm.hinf_norm` (``inf``
for a pole with ``Re >= 0`` even if it is uncontrollable): ``inf`` at ``theta = nan`` when
``spectral_radius(A) >= 1`` (a pole on the unit circle, e.g. exactly at ``-1``, counts as
unstable; it maps to a pole at infinity / on the axis).

Sample time: ``dt > 0`` [s]; ``dt=True`` (python-control's "unspecified") is taken as 1, so
the frequency in [rad/s] equals ``theta``.  ``control.norm`` is not used (see
:mod:`dostudy.lti.hinfnorm`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import InvalidParameterError, ModelError
from .convert import finite_ss_matrices
from .hinfnorm import HinfNormResult, check_norm_options, hinf_norm_details
from .realize import balance_arrays

__all__ = [
    "DiscreteHinfNormResult",
    "hinf_norm_discrete",
    "hinf_norm_discrete_details",
    "sigma_max_unit_circle",
    "cayley_to_continuous",
    "spectral_radius",
    "is_schur",
    "equivalent_abscissa",
    "sample_time",
]

#: Below this distance of both +1 and -1 to the spectrum of A, "auto" skips the bilinear map.
CAYLEY_MIN_DISTANCE = 1e-3
METHODS = ("auto", "cayley", "pencil")


@dataclass(frozen=True)
class DiscreteHinfNormResult(HinfNormResult):
    """Discrete-time H-infinity norm with the peak frequency in both units.

    Attributes
    ----------
    norm : float
        ``||G||_inf`` (an attained value, within relative ``2 rtol`` of the supremum);
        ``inf`` if ``spectral_radius(A) >= 1``.
    frequency : float
        Peak frequency [rad/s], ``theta / dt`` (``nan`` if unstable).
    iterations : int
        Eigenproblems solved: continuous Hamiltonian ones plus unit-circle pencil ones.
    theta : float
        Peak frequency [rad/sample] in ``[0, pi]`` (``nan`` if unstable).
    dt : float
        Sample time [s] (1.0 for ``dt=True``).
    route : str
        ``"cayley(-1)"`` / ``"cayley(+1)"`` (the point of the circle sent to infinity),
        suffixed ``"+pencil"`` when certified by the pencil; ``"pencil"`` alone; ``"static"``,
        ``"unstable"``.
    """

    theta: float
    dt: float
    route: str


def sample_time(sys) -> float:
    """Sample time [s] of a discrete-time python-control system (``dt=True`` -> 1.0).

    Raises
    ------
    ModelError
        ``sys`` is not a python-control LTI system or is continuous-time (``dt`` 0 or None).
    """
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ModelError(f"sys must be a control.StateSpace or TransferFunction, got {type(sys).__name__}")
    dt = sys.dt
    if dt is True:
        return 1.0
    if dt is None or dt is False or dt == 0:
        raise ModelError(f"sys must be discrete-time (dt > 0 or dt=True), got dt={dt!r}")
    dt = float(dt)
    if not (dt > 0 and math.isfinite(dt)):
        raise ModelError(f"sample time must be finite and > 0, got dt={dt!r}")
    return dt


def spectral_radius(A) -> float:
    """Largest eigenvalue modulus of ``A``; 0 for an empty matrix."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return 0.0
    if not np.all(np.isfinite(A)):
        raise InvalidParameterError("matrix contains NaN or inf; give a finite matrix")
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def is_schur(A, *, margin: float = 0.0) -> bool:
    """True iff every eigenvalue of ``A`` has modulus ``< 1 - margin`` (stable in the unit circle).

    Parameters
    ----------
    A : array_like
        Square state matrix of a discrete-time system (an empty matrix is Schur).
    margin : float
        Required distance to the unit circle, ``0 <= margin < 1``.

    Examples
    --------
    >>> is_schur([[0.5, 10.0], [0.0, -0.9]]), is_schur([[0.5, 10.0], [0.0, -0.9]], margin=0.2)
    (True, False)
    """
    if not (0.0 <= margin < 1.0):
        raise InvalidParameterError(f"margin must be in [0, 1), got {margin!r}")
    return spectral_radius(A) < 1.0 - margin


def equivalent_abscissa(rho: float, dt: float) -> float:
    """``ln(rho) / dt`` [rad/s]: the largest real part of ``s = ln(z) / dt`` over poles of modulus ``<= rho``.

    The continuous-time decay rate equivalent to a discrete spectral radius ``rho`` at sample time
    ``dt`` [s]: negative iff ``rho < 1``, ``-inf`` for ``rho = 0`` (every pole at the origin).

    Examples
    --------
    >>> round(equivalent_abscissa(0.5, 0.1), 6), equivalent_abscissa(1.0, 0.1), equivalent_abscissa(0.0, 0.1)
    (-6.931472, 0.0, -inf)
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidParameterError(f"dt must be finite and > 0, got {dt!r}")
    if not (rho >= 0 and math.isfinite(rho)):
        raise InvalidParameterError(f"rho must be finite and >= 0, got {rho!r}")
    return -math.inf if rho == 0.0 else math.log(rho) / dt


def _arrays(sys):
    return finite_ss_matrices(sys)


def sigma_max_unit_circle(A, B, C, D, thetas) -> np.ndarray:
    """Largest singular value of ``G(e^{j theta}) = C (e^{j theta} I - A)^-1 B + D``.

    ``theta`` in [rad/sample] (any shape; the result has the same shape).
    """
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    out = np.empty(thetas.shape)
    if n == 0:
        out[:] = np.linalg.norm(D, 2) if D.size else 0.0
        return out
    eye = np.eye(n)
    z = np.exp(1j * thetas.ravel())
    flat = out.reshape(-1)
    for start in range(0, z.size, 1024):
        zz = z[start : start + 1024]
        M = zz[:, None, None] * eye[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(B, (zz.size,) + B.shape))
        G = C[None] @ X + D[None]
        flat[start : start + zz.size] = np.linalg.svd(G, compute_uv=False)[:, 0]
    return out


def cayley_to_continuous(A, B, C, D, *, infinity: int = -1):
    """Continuous ``(Ac, Bc, Cc, Dc)`` with ``Gc(j w) = G(e^{j theta})`` exactly.

    ``infinity=-1``: ``z = (1 + s)/(1 - s)``, ``theta = 2 atan(w)`` (``z = -1`` <-> ``s = inf``).
    ``infinity=+1``: the same map applied to ``G(-z)``, ``theta = pi - 2 atan(w)`` for the
    conjugate-symmetric folding to ``[0, pi]`` (``z = +1`` <-> ``s = inf``).

    Raises
    ------
    ModelError
        ``A`` has the eigenvalue ``infinity`` (``A - infinity I`` singular).
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    if infinity not in (-1, 1):
        raise InvalidParameterError(f"infinity must be -1 or +1, got {infinity!r}")
    if infinity == 1:
        A, C = -A, -C
    n = A.shape[0]
    F = A + np.eye(n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)  # singular F: reported below
        lu = scipy.linalg.lu_factor(F, check_finite=False)
    if np.min(np.abs(np.diag(lu[0]))) == 0.0:
        raise ModelError(f"A has an eigenvalue at {infinity:+d}: the bilinear map is singular")
    Fi = scipy.linalg.lu_solve(lu, np.eye(n))
    X = Fi @ B
    Ac = np.eye(n) - 2.0 * Fi
    Bc = math.sqrt(2.0) * X
    Cc = math.sqrt(2.0) * (C @ Fi)
    Dc = D - C @ X
    return Ac, Bc, Cc, Dc


def _pencil(A, B, C, D):
    """``(M, N)``: ``1`` is a singular value of ``G(z)``, ``|z| = 1``, iff ``det(M - z N) = 0``.

    Unknowns ``(x, p, u, v)`` with ``z x = A x + B u``, ``p = z (A^T p + C^T v)``,
    ``C x + D u = v``, ``B^T p + D^T v = u`` (``G u = v``, ``G(z)^* v = u`` on the circle,
    where ``conj(z) = 1/z``).  The eigenvalues come in pairs ``z, 1/conj(z)``; the rows of the
    algebraic part give infinite eigenvalues, a singular ``A`` gives pairs ``0, inf``.
    """
    n, m = B.shape
    p = C.shape[0]
    In, Im, Ip = np.eye(n), np.eye(m), np.eye(p)
    Z = np.zeros
    M = np.block(
        [
            [A, Z((n, n)), B, Z((n, p))],
            [Z((n, n)), In, Z((n, m)), Z((n, p))],
            [C, Z((p, n)), D, -Ip],
            [Z((m, n)), B.T, -Im, D.T],
        ]
    )
    N = np.block(
        [
            [In, Z((n, n)), Z((n, m)), Z((n, p))],
            [Z((n, n)), A.T, Z((n, m)), C.T],
            [Z((p + m, 2 * n + m + p))],
        ]
    )
    return M, N


def _unit_circle_angles(A, B, C, D, gamma: float, tol: float) -> np.ndarray:
    """Sorted angles in ``[0, pi]`` of the pencil eigenvalues within ``tol`` of the unit circle.

    At level ``gamma``: the realization is scaled to ``G / gamma`` (``B, C`` by ``gamma^-1/2``).
    """
    s = 1.0 / math.sqrt(gamma)
    M, N = _pencil(A, B * s, C * s, D / gamma)
    ab = scipy.linalg.eig(M, N, right=False, homogeneous_eigvals=True, check_finite=False)
    al, be = ab[0], ab[1]
    ma, mb = np.abs(al), np.abs(be)
    big = np.maximum(ma, mb)
    on = (big > 0) & (np.abs(ma - mb) <= tol * big) & (mb > 0)
    return np.sort(np.unique(np.abs(np.angle(al[on] * np.conj(be[on])))))


def _polish(A, B, C, D, poles, g: float, th: float) -> tuple[float, float]:
    """Bounded local maximization of ``sigma_max`` around an interior ``th``; only accepts a rise.

    The window is the distance from ``e^{j th}`` to the nearest pole (the width of a resonance
    there), at most 0.5 rad.  The endpoints ``0`` and ``pi`` are left as they are.
    """
    if not (0.0 < th < math.pi):
        return g, th
    d = float(np.min(np.abs(np.exp(1j * th) - poles))) if poles.size else 0.5
    d = min(max(d, 1e-12), 0.5)
    lo, hi = max(0.0, th - d), min(math.pi, th + d)

    def neg(t: float) -> float:
        return -float(sigma_max_unit_circle(A, B, C, D, [t])[0])

    res = scipy.optimize.minimize_scalar(
        neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * max(1.0, th)}
    )
    if -res.fun > g:
        return float(-res.fun), float(res.x)
    return g, th


def _level_set(A, B, C, D, g_lb, th_pk, *, rtol, tol, max_iter):
    """Unit-circle level-set iteration from the attained lower bound ``g_lb`` at ``th_pk``."""
    it = 0
    while it < max_iter:
        it += 1
        ths = _unit_circle_angles(A, B, C, D, (1.0 + 2.0 * rtol) * g_lb, tol)
        if ths.size == 0:
            break
        pts = ths if ths.size == 1 else np.concatenate([ths, 0.5 * (ths[:-1] + ths[1:])])
        vals = sigma_max_unit_circle(A, B, C, D, pts)
        k = int(np.argmax(vals))
        if vals[k] <= g_lb * (1.0 + 0.5 * rtol):
            break  # only spurious near-circle eigenvalues
        g_lb, th_pk = float(vals[k]), float(pts[k])
    return g_lb, th_pk, it


def hinf_norm_discrete_details(
    sys,
    *,
    rtol: float = 1e-6,
    imag_tol: float = 1e-5,
    max_iter: int = 60,
    n_grid: int = 40,
    method: str = "auto",
) -> DiscreteHinfNormResult:
    """As :func:`hinf_norm_discrete`, returning a :class:`DiscreteHinfNormResult`."""
    check_norm_options(rtol, imag_tol, max_iter, n_grid)
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    dt = sample_time(sys)
    A, B, C, D = _arrays(sys)
    n = A.shape[0]

    def result(g, th, it, route):
        return DiscreteHinfNormResult(float(g), th / dt, int(it), float(th), dt, route)

    if B.shape[1] == 0 or C.shape[0] == 0:
        return result(0.0, 0.0, 0, "static")
    if n == 0:
        return result(np.linalg.norm(D, 2), 0.0, 0, "static")
    poles = np.linalg.eigvals(A)
    if np.max(np.abs(poles)) >= 1.0:
        return result(math.inf, math.nan, 0, "unstable")
    A, B, C, _ = balance_arrays(A, B, C)  # exact diagonal similarity (powers of 2)

    d_minus = float(np.min(np.abs(poles + 1.0)))
    d_plus = float(np.min(np.abs(poles - 1.0)))
    use_cayley = method == "cayley" or (method == "auto" and max(d_minus, d_plus) >= CAYLEY_MIN_DISTANCE)
    it = 0
    if use_cayley:
        infinity = -1 if d_minus >= d_plus else 1
        Ac, Bc, Cc, Dc = cayley_to_continuous(A, B, C, D, infinity=infinity)
        cres = hinf_norm_details(
            control.ss(Ac, Bc, Cc, Dc), rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid
        )
        it += cres.iterations
        half = 2.0 * math.atan(cres.frequency) if math.isfinite(cres.frequency) else math.pi
        th0 = half if infinity == -1 else math.pi - half
        th0 = min(max(th0, 0.0), math.pi)
        # the value reported is the discrete system's own, at the mapped frequency
        cand = np.array([th0, 0.0, math.pi])
        route = f"cayley({infinity:+d})"
    else:
        ang = np.abs(np.angle(poles))
        cand = np.concatenate([[0.0, math.pi], ang, np.linspace(0.0, math.pi, n_grid + 2)[1:-1]])
        route = "pencil"
    vals = sigma_max_unit_circle(A, B, C, D, cand)
    k = int(np.argmax(vals))
    g, th = float(vals[k]), float(cand[k])
    if g == 0.0:
        return result(0.0, 0.0, it, route)
    if method != "cayley":
        g, th, it_p = _level_set(A, B, C, D, g, th, rtol=rtol, tol=imag_tol, max_iter=max_iter)
        it += it_p
        if route != "pencil":
            route += "+pencil"
    g, th = _polish(A, B, C, D, poles, g, th)
    return result(g, th, it, route)


def hinf_norm_discrete(
    sys,
    *,
    rtol: float = 1e-6,
    return_frequency: bool = False,
    method: str = "auto",
    imag_tol: float = 1e-5,
    max_iter: int = 60,
    n_grid: int = 40,
):
    """H-infinity norm of a discrete-time state-space system (MIMO), ``sup_theta sigma_max(G(e^{j theta}))``.

    :func:`dostudy.lti.hinfnorm.hinf_norm` dispatches here for ``sys.dt > 0`` (or
    ``dt=True``); see the module docstring for the method and its edge cases.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Discrete-time system (``dt > 0`` [s], or ``True`` = unspecified, taken as 1).
    rtol : float
        Relative accuracy: ``g <= ||G||_inf <= (1 + 2 rtol) g``.
    return_frequency : bool
        If True return ``(norm, peak_frequency)``, the frequency in [rad/s] (``theta / dt``;
        :func:`hinf_norm_discrete_details` also gives ``theta`` [rad/sample]).
    method : {"auto", "cayley", "pencil"}
        ``"auto"``: bilinear map, then certified on the unit-circle pencil; the others run one
        step alone.
    imag_tol : float
        Tolerance of the continuous routine for imaginary eigenvalues, and of the pencil for
        ``||z| - 1|`` (spurious candidates are checked by evaluation).
    max_iter, n_grid : int
        As in :func:`dostudy.lti.hinfnorm.hinf_norm` (``n_grid``: also the linear grid of the
        pencil's starting bound).

    Returns
    -------
    float or tuple of float
        ``||G||_inf`` (``inf`` if ``spectral_radius(A) >= 1``), and the peak frequency
        [rad/s] (``nan`` if unstable).

    Examples
    --------
    ``0.5 / (z - 0.9)`` peaks at ``theta = 0`` with ``0.5 / (1 - 0.9) = 5``:

    >>> import control
    >>> g, w = hinf_norm_discrete(control.tf([0.5], [1.0, -0.9], 0.01), return_frequency=True)
    >>> round(g, 6), w
    (5.0, 0.0)
    """
    res = hinf_norm_discrete_details(
        sys, rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid, method=method
    )
    if return_frequency:
        return res.norm, res.frequency
    return res.norm

"""One entry point for H-infinity output-feedback synthesis: :func:`hinfsyn`, certified, with a ``method``.

Three routes produce a controller ``K`` (``u = K y``, closed loop ``G.lft(K)``):

``"riccati"``
    SLICOT ``sb10ad`` on the plant itself (:func:`~dostudy.synthesis.riccati.riccati_hinfsyn`,
    verified bisection, fork-guarded with a timeout). Needs a *regular* problem: ``D12`` of full
    column rank and ``D21`` of full row rank.
``"riccati_regularized"``
    A *singular* problem (the paper's HDD problem has ``D21 = 0``) is regularized
    (:func:`~dostudy.synthesis.riccati.regularize`: fictitious sensor noise ``eps v`` on ``y``
    and, if ``D12`` is rank deficient, a control penalty ``eps u``) and solved by the same guarded
    ``sb10ad``, for the levels ``eps_values`` in turn; every candidate is verified on the
    *unregularized* plant.
``"lmi"``
    :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`, the paper's route (eq. 13, no rank assumption),
    run in a forked child with a timeout (a discrete plant:
    :func:`~dostudy.synthesis.lmi.hinfsyn_lmi_discrete`, in the same child).

``method="auto"`` (default) takes the fastest route that gives a certified controller at the
requested level: Riccati on a regular problem, the regularized sweep on a singular one, the LMI
when the Riccati route fails, times out or cannot reach the requested level. ``"riccati"``
(either Riccati route, by regularity) and ``"lmi"`` force a route.

**Discrete time** (``G.dt > 0`` or ``True``): the Riccati routes use SLICOT
``sb10dd`` (:func:`~dostudy.synthesis.riccati_discrete.riccati_hinfsyn_discrete`: the same
verified bisection, guard and regularization; no time scaling), and the certificate below checks
the closed loop in the unit circle (:func:`~dostudy.lti.discrete.is_schur`), the norm over the
unit circle and the resolution on ``z = e^{j theta}``. The LMI route is
:func:`~dostudy.synthesis.lmi.hinfsyn_lmi_discrete` (the discrete projected LMIs of Gahinet &
Apkarian 1994 and the discrete change-of-variables LMI of Scherer, Gahinet & Chilali 1997; no
rank assumption): ``method="lmi"`` forces it and ``"auto"`` falls back to it when the discrete
Riccati route fails, as in continuous time.  Measured on the paper's HDD problem in
discrete time (ZOH plant, Tustin weights; ``data/benchmarks/synthesis_entry.md``, medians of 7):
``"auto"`` takes the regularized sb10dd route at ``eps = 1e-5`` in 71 ms at 26.4 kHz (verified
gamma 2.98540, +0.004 % of 2.98528, the optimum of the same problem mapped to continuous time by
the exact bilinear map) and 70 ms at 50 kHz (3.15057, +0.004 %); with the noise weight (regular)
plain sb10dd, 74 / 76 ms. ``method="lmi"`` (this machine, one BLAS thread, medians of 5 calls
outside the tests): gamma_opt 2.98530 / 3.15048 (+0.0008 % / +0.0009 % of the bilinear optima
2.98528 / 3.15046), verified controllers 2.98746 in 0.60 s at 26.4 kHz and 3.15260 in 1.15 s at
50 kHz (+0.07 % / +0.06 % of the Riccati route).

**Certificate.** Whatever the route, the returned controller passed the same check, made here
and not by the route: the closed loop of the *original* plant is rebuilt with
:meth:`~dostudy.synthesis.plant.GeneralizedPlant.lft`, its state matrix is Hurwitz, and its
H-infinity norm recomputed by :func:`~dostudy.lti.hinfnorm.hinf_norm` (``verified_gamma``) is
``<= gamma (1 + CERT_RTOL)``, ``gamma`` being what the route reports (the Riccati route: its own
verified norm on the plant it solved, the regularized one for a singular problem; the LMI: the
bound certified by the design LMI). On a regularized plant the original loop is the ``w -> z``
sub-block of the regularized one, so the check holds for a correct regularization and fails for
one that changed the plant. A norm to ``CERT_RTOL`` also needs numerics that resolve it: two
evaluations of the closed-loop gain (state space, and the LFT of the pointwise responses of ``G``
and ``K``) must agree to ``resolution_rtol`` on a grid through the closed-loop poles (a controller
with poles ten decades above the plant's was found off by 4e-4). Otherwise
:class:`~dostudy.errors.VerificationError` is raised.

**Requested level.** ``gamma`` asks for a controller at that level (the Riccati routes: the
central controller ``sb10ad`` job 4 at ``gamma``; the LMI: mode ``"fixed"``), verified
``<= gamma (1 + CERT_RTOL)``. ``suboptimality=s`` asks for a design a relative ``s`` above the
best verified level found: the Riccati routes first search the optimum (verified bisection),
then return the central controller at ``verified_gamma_best (1 + s)`` (better conditioned: its
poles are slower; at ``(1 + 2 s)`` or ``(1 + 4 s)`` when the first fails its check by rounding,
:data:`SUBOPTIMALITY_STEPS`); the LMI uses its own ``gamma_opt (1 + s)``. Neither: the least verified level
the route finds.

Measured on the paper's HDD problem (``data/benchmarks/synthesis_entry.md``: 2 cores, one BLAS
thread, medians of 7 calls): ``"auto"`` takes the regularized route at ``eps = 1e-5`` in 41 ms,
verified gamma 3.08594 (+0.005 % of 3.0858, the Riccati reference at ``eps = 1e-5``; +0.027 % of
3.0851, the full sweep's best at ``eps = 1e-6``), fastest controller pole 1.7e11 rad/s; the LMI
gives 3.08898 in 0.3 s. The noise-aware (regular) plant: plain Riccati, 60 ms.

This module is longer than 600 lines because the one entry point carries its three routes, the
certificate they share (in continuous and discrete time) and the guarded LMI child (with the
transport of its result) under one failure policy; the certificate can move to a module of its
own when another caller needs it.
"""

from __future__ import annotations

import copyreg
import io
import math
import multiprocessing as mp
import pickle
import time
import types
from dataclasses import dataclass, field

import control
import numpy as np

from .. import errors as _errors
from ..errors import (
    DostudyError,
    InvalidParameterError,
    ModelError,
    OptionalDependencyError,
    RiccatiTimeoutError,
    SynthesisError,
    VerificationError,
)
from ..lti.balance import balance_arrays
from ..lti.discrete import equivalent_abscissa, is_schur, sigma_max_unit_circle, spectral_radius
from ..lti.hinfnorm import hinf_norm, sigma_max, spectral_abscissa
from .lmi import LmiOptions, hinfsyn_lmi, hinfsyn_lmi_discrete, make_options
from .lmi.options import is_regular
from .plant import GeneralizedPlant

__all__ = [
    "hinfsyn",
    "SynthesisResult",
    "Candidate",
    "METHODS",
    "ROUTES",
    "CERT_RTOL",
    "DEFAULT_TIMEOUT",
    "DEFAULT_EPS_VALUES",
    "DEFAULT_FREQ_SCALES",
    "certify",
    "Certificate",
    "RESOLUTION_RTOL",
    "working_realization",
    "WORKING_HSV_RTOL",
    "gamma_lower_bound",
    "AUTO_GAP_RTOL",
]

#: The values of ``method``.
METHODS = ("auto", "riccati", "lmi")
#: The routes a result can come from.
ROUTES = ("riccati", "riccati_regularized", "lmi")
#: Relative excess of the independent norm over the reported gamma that the certificate tolerates.
CERT_RTOL = 1e-6
#: Default largest disagreement of two evaluations of the closed loop, relative to its norm, for
#: the certificate to count as numerically resolved (:attr:`Certificate.resolution`).
RESOLUTION_RTOL = 1e-6
#: Default wall-time limit [s] of each guarded solver call (one Riccati level, the LMI).
DEFAULT_TIMEOUT = 120.0
#: Default regularization levels of a singular problem, in the order tried (units of ``y`` per
#: unit fictitious noise; ``z`` per unit ``u`` for the control penalty). ``1e-5`` first: the HDD
#: sweep is monotone to ``1e-6`` and breaks down below; larger levels only when it fails.
DEFAULT_EPS_VALUES = (1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1)
#: Default time scalings [rad/s] of the realization given to ``sb10ad``, tried in turn at a level
#: until one gives a certified controller (``sb10ad``'s accuracy depends on the realization).
DEFAULT_FREQ_SCALES = (1.0, 1e-3)
#: The values of ``sweep``.
SWEEPS = ("first", "all")


@dataclass(frozen=True)
class Candidate:
    """One controller a route computed (or failed to), and its certificate.

    Attributes
    ----------
    route : str
        One of :data:`ROUTES`.
    eps : float or None
        Regularization level (``None`` unless ``route == "riccati_regularized"``).
    freq_scale : float or None
        Time scaling of the realization given to ``sb10ad`` [rad/s] (``None`` for the LMI and for a
        discrete plant: ``sb10dd`` gets no time scaling).
    level : float or None
        Requested level (fixed-gamma design); ``None`` for an optimum search.
    gamma : float
        What the route reports for its controller (``nan`` if it returned none).
    verified_gamma : float
        Independent norm of the closed loop of the original plant (``inf`` if unstable, ``nan``
        if not reached).
    stable : bool
        Closed loop of the original plant internally stable.
    certified : bool
        Stable, ``verified_gamma <= gamma (1 + CERT_RTOL)`` and, with a level,
        ``verified_gamma <= level (1 + CERT_RTOL)``.
    time : float
        Wall time of the route call and the certificate [s].
    error : str
        Why the candidate failed (``""`` if certified).
    K : control.StateSpace or None
        The controller (``None`` if the route returned none).
    spectral_abscissa : float
        Of the closed loop [rad/s] (discrete time: ``ln(spectral_radius) / dt``).
    resolution : float
        :attr:`Certificate.resolution`.
    detail : object
        The route's result, or its exception.
    spectral_radius : float
        Largest ``|z|`` of the closed-loop poles (discrete time; ``nan`` in continuous time).
    """

    route: str
    eps: float | None
    freq_scale: float | None
    level: float | None
    gamma: float
    verified_gamma: float
    stable: bool
    certified: bool
    time: float
    error: str = ""
    K: control.StateSpace | None = field(default=None, repr=False, compare=False)
    spectral_abscissa: float = math.nan
    resolution: float = math.nan
    detail: object = field(default=None, repr=False, compare=False)
    spectral_radius: float = math.nan


@dataclass(frozen=True)
class SynthesisResult:
    """A certified H-infinity controller from :func:`hinfsyn`, and how it was found.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y``; closed loop ``G.lft(K)`` (for eq. 12: the Q filter).
    gamma : float
        The level the route reports (Riccati: its verified norm on the plant it solved, the
        regularized one for a singular problem; LMI: the bound of the design LMI).
    verified_gamma : float
        H-infinity norm of the closed loop of the *original* plant, recomputed here by
        :func:`~dostudy.lti.hinfnorm.hinf_norm` (``<= gamma (1 + CERT_RTOL)``): the number to use.
    stable : bool
        Closed loop internally stable (always True for a returned result): Hurwitz in continuous
        time, Schur (poles inside the unit circle) in discrete time.
    route : str
        ``"riccati"``, ``"riccati_regularized"`` or ``"lmi"``.
    method : str
        The ``method`` asked for.
    epsilon : float or None
        Regularization level of the controller (``None`` unless regularized).
    regular : bool
        ``D12`` full column rank and ``D21`` full row rank.
    level : float or None
        The requested level (``gamma``, or ``best (1 + suboptimality)``), ``None`` for an optimum.
    spectral_abscissa : float
        Largest real part of the closed-loop poles [rad/s] (discrete time: of ``s = ln(z) / dt``,
        i.e. ``ln(spectral_radius) / dt``).
    resolution : float
        Numerical resolution of the certificate (:attr:`Certificate.resolution`, ``<= resolution_rtol``).
    fastest_controller_pole : float
        Largest ``|pole|`` of ``K`` [rad/s] (0 for a static controller). Discrete time: the largest
        equivalent continuous frequency ``|ln z| / dt`` of a pole ``z`` of ``K`` (``inf`` for a pole
        exactly at ``z = 0``), its modulus in :attr:`fastest_controller_pole_z`.
    times : tuple of (str, float)
        Wall time [s] of each route tried, in order.
    skipped : tuple of (str, str)
        For each route not used, or tried and failed: ``(route, reason)``.
    candidates : tuple of Candidate
        Every controller computed, in order (the failed ones with their reason).
    total_time : float
        Wall time of the whole call [s].
    detail : RiccatiResult or HinfSynResult
        The route's own result (``HinfSynResult`` comes back from the forked child: its
        ``StateSpace`` objects are rebuilt from their matrices, without signal names;
        ``DiscreteRiccatiResult`` for a discrete plant).
    dt : float
        Sample time of the plant [s] (``0.0``: continuous; ``1.0`` for ``dt=True``); ``K`` is on the
        plant's time base.
    spectral_radius : float
        Discrete time: largest ``|z|`` of the closed-loop poles (``< 1``); ``nan`` in continuous time.
    fastest_controller_pole_z : float
        Discrete time: ``|z|`` of the pole of ``K`` counted in :attr:`fastest_controller_pole`
        (``nan`` in continuous time or for a static controller).
    lower_bound : float
        ``method="auto"`` with no requested ``gamma``: :func:`gamma_lower_bound` of the plant
        (``nan`` otherwise, or when it failed).
    gap : float
        ``verified_gamma / lower_bound - 1``: how far the result is from the best any controller
        can do (up to the lower bound's own accuracy); above :data:`AUTO_GAP_RTOL` the entry point
        swept every regularization level and tried the LMI route before accepting it.
    """

    K: control.StateSpace
    gamma: float
    verified_gamma: float
    stable: bool
    route: str
    method: str
    epsilon: float | None
    regular: bool
    level: float | None
    spectral_abscissa: float
    resolution: float
    fastest_controller_pole: float
    times: tuple[tuple[str, float], ...]
    skipped: tuple[tuple[str, str], ...]
    candidates: tuple[Candidate, ...]
    total_time: float
    detail: object = field(default=None, repr=False, compare=False)
    dt: float = 0.0
    spectral_radius: float = math.nan
    fastest_controller_pole_z: float = math.nan
    lower_bound: float = math.nan
    gap: float = math.nan

    def time_of(self, route: str) -> float:
        """Wall time [s] spent in ``route`` (``nan`` if it was not tried)."""
        return next((t for r, t in self.times if r == route), math.nan)

    def reason(self, route: str) -> str | None:
        """Why ``route`` was not used (``None`` if it produced the result or has no entry)."""
        return next((why for r, why in self.skipped if r == route), None)


# --------------------------------------------------------------------------------------
# the certificate
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Certificate:
    """The independent check of one controller on the original plant (see :func:`certify`).

    Attributes
    ----------
    verified_gamma : float
        ``hinf_norm(G.lft(K))`` (``inf`` if the closed loop is not Hurwitz, or for a discrete plant
        not Schur; the norm is then the discrete one, over the unit circle).
    stable : bool
        Closed-loop state matrix Hurwitz (discrete plant: Schur, :func:`~dostudy.lti.discrete.is_schur`).
    spectral_abscissa : float
        Largest real part of the closed-loop poles [rad/s] (discrete: ``ln(spectral_radius) / dt``).
    peak_frequency : float
        Where the norm is attained [rad/s] (``inf``: at infinite frequency; ``nan`` if unstable;
        discrete: ``theta / dt``).
    resolution : float
        Largest disagreement, relative to ``verified_gamma``, between two evaluations of the
        closed-loop gain on a frequency grid through the closed-loop pole range and at the peak:
        the state-space closed loop, and ``G11 + G12 K (I - G22 K)^-1 G21`` from the pointwise
        responses of ``G`` and of ``K`` (as given and diagonally balanced). A controller with poles
        many decades above the plant's is evaluated with errors far above ``CERT_RTOL``; a norm
        certified to ``CERT_RTOL`` needs ``resolution`` below that order (``nan`` if unstable).
    """

    verified_gamma: float
    stable: bool
    spectral_abscissa: float
    peak_frequency: float
    resolution: float
    spectral_radius: float = math.nan


def _freqresp(A, B, C, D, w, *, points=None) -> np.ndarray:
    """``C (j w I - A)^-1 B + D`` for each ``w`` [rad/s], shape ``(len(w), p, m)`` (batched solves).

    ``points``: evaluate at these complex points instead of ``j w`` (discrete time: ``e^{j theta}``).
    """
    n = A.shape[0]
    out = np.broadcast_to(D.astype(complex), (w.size,) + D.shape).copy()
    if n:
        M = (1j * w if points is None else points)[:, None, None] * np.eye(n)[None] - A[None]
        out += C[None] @ np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape))
    return out


def _grid_discrete(Acl: np.ndarray, theta_peak: float) -> np.ndarray:
    """Angles [rad/sample] through the closed-loop poles' range of ``|ln z|``, up to ``pi``, and the peak."""
    ev = np.linalg.eigvals(Acl).astype(complex)  # eigvals of a real matrix can come back real
    mag = np.abs(np.log(ev[np.abs(ev) > 0]))
    mag = mag[mag > 0]
    lo = min(float(np.min(mag)) / 10.0, math.pi / 10.0) if mag.size else 1e-3
    th = np.geomspace(max(lo, 1e-12), math.pi, 48)
    if math.isfinite(theta_peak) and 0 < theta_peak <= math.pi:
        th = np.append(th, theta_peak)
    return th


def _resolution(G: GeneralizedPlant, K: control.StateSpace, cl: control.StateSpace, g: float,
                w_peak: float) -> float:
    Acl = np.asarray(cl.A, dtype=float)
    # the state-space evaluation on the diagonally balanced closed loop, as hinf_norm evaluates it:
    # unbalanced, a stiff loop's own rounding (MIT example at 1e-3 above its optimum: 1.3e-6 against
    # 2.6e-10 balanced) would be charged to the norm, which never sees that realization
    Ab, Bb, Cb = balance_arrays(Acl, np.asarray(cl.B, float), np.asarray(cl.C, float))[:3]
    Dcl = np.asarray(cl.D, float)
    points = None
    if G.is_discrete:
        w = _grid_discrete(Acl, w_peak * G.sample_time)  # theta [rad/sample]
        points = np.exp(1j * w)
        s_ss = sigma_max_unit_circle(Ab, Bb, Cb, Dcl, w)
    else:
        ev = np.abs(np.linalg.eigvals(Acl))
        ev = ev[ev > 0]
        lo, hi = (float(np.min(ev)) / 10.0, float(np.max(ev)) * 10.0) if ev.size else (1e-3, 1e3)
        w = np.geomspace(lo, hi, 48)
        if math.isfinite(w_peak) and w_peak > 0:
            w = np.append(w, w_peak)
        s_ss = sigma_max(Ab, Bb, Cb, Dcl, w)
    Gw = _freqresp(G.A, G.B, G.C, G.D, w, points=points)
    G11, G12 = Gw[:, : G.nz, : G.nw], Gw[:, : G.nz, G.nw:]
    G21, G22 = Gw[:, G.nz:, : G.nw], Gw[:, G.nz:, G.nw:]
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (K.A, K.B, K.C, K.D))
    n_k = K.nstates
    Ak, Bk, Ck = Ak.reshape(n_k, n_k), Bk.reshape(n_k, G.ny), Ck.reshape(G.nu, n_k)
    worst = 0.0
    for A_, B_, C_ in ((Ak, Bk, Ck), balance_arrays(Ak, Bk, Ck)[:3]):
        Kw = _freqresp(A_, B_, C_, Dk.reshape(G.nu, G.ny), w, points=points)
        T = G11 + G12 @ Kw @ np.linalg.solve(np.eye(G.ny)[None] - G22 @ Kw, G21)
        s_pw = np.linalg.svd(T, compute_uv=False)[:, 0]
        worst = max(worst, float(np.max(np.abs(s_pw - s_ss))) / g)
    return worst if math.isfinite(worst) else math.inf


def certify(G: GeneralizedPlant, K: control.StateSpace) -> Certificate:
    """The independent check of ``K`` on the original plant ``G``: stability, norm, resolution.

    The closed loop is rebuilt with :meth:`GeneralizedPlant.lft`, checked Hurwitz (a discrete
    plant: Schur, :func:`~dostudy.lti.discrete.is_schur`), its norm computed by
    :func:`~dostudy.lti.hinfnorm.hinf_norm` (over the unit circle for a discrete plant), and the
    numerical resolution of that norm estimated (:class:`Certificate`).

    Raises
    ------
    VerificationError
        The loop is not well posed (``I - D_K D22`` singular).
    """
    cl = G.lft(K)
    A = np.asarray(cl.A, dtype=float)
    if G.is_discrete:
        rho = spectral_radius(A)
        sa = equivalent_abscissa(rho, G.sample_time)
        if not is_schur(A):
            return Certificate(math.inf, False, sa, math.nan, math.nan, rho)
        g, w_peak = hinf_norm(cl, return_frequency=True)
        g = float(g)
        res = _resolution(G, K, cl, g, float(w_peak)) if g > 0 else 0.0
        return Certificate(g, True, sa, float(w_peak), res, rho)
    sa = spectral_abscissa(A) if A.size else -math.inf
    if not sa < 0:
        return Certificate(math.inf, False, sa, math.nan, math.nan)
    g, w_peak = hinf_norm(cl, return_frequency=True)
    g = float(g)
    res = _resolution(G, K, cl, g, float(w_peak)) if g > 0 else 0.0
    return Certificate(g, True, sa, float(w_peak), res)


def _candidate(G, route, eps, fs, level, gamma, K, t0, opts, detail=None) -> Candidate:
    """Certify ``K`` (reported ``gamma``, requested ``level``) on the original plant ``G``."""
    try:
        cert = certify(G, K)
    except VerificationError as exc:
        return Candidate(route, eps, fs, level, gamma, math.nan, False, False, time.perf_counter() - t0,
                         f"VerificationError: {exc}", K, math.nan, math.nan, detail)
    ver, tol = cert.verified_gamma, opts["resolution_rtol"]
    error = ""
    if not cert.stable and G.is_discrete:
        error = ("the closed loop of the original plant is not Schur (spectral radius "
                 f"{cert.spectral_radius:.6g} >= 1)")
    elif not cert.stable:
        error = ("the closed loop of the original plant is not Hurwitz (spectral abscissa "
                 f"{cert.spectral_abscissa:.3g} rad/s)")
    elif not ver <= gamma * (1 + CERT_RTOL):
        error = (f"certificate failed: the norm on the original plant, {ver:.7g}, exceeds the reported "
                 f"gamma {gamma:.7g} (1 + {CERT_RTOL:g})")
    elif not cert.resolution <= tol:
        error = (f"certificate not numerically resolved: two evaluations of the closed loop differ by "
                 f"{cert.resolution:.2g} of its norm (> resolution_rtol = {tol:g}); the controller is too "
                 "ill-conditioned (a larger eps or a suboptimality gives slower poles)")
    elif level is not None and not ver <= level * (1 + CERT_RTOL):
        error = f"verified norm {ver:.7g} above the requested level {level:.7g}"
    return Candidate(route, eps, fs, level, gamma, ver, cert.stable, not error, time.perf_counter() - t0,
                     error, K, cert.spectral_abscissa, cert.resolution, detail, cert.spectral_radius)


def _failed(route, eps, fs, level, t0, exc) -> Candidate:
    msg = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return Candidate(route, eps, fs, level, math.nan, math.nan, False, False, time.perf_counter() - t0, msg,
                     detail=exc)


# --------------------------------------------------------------------------------------
# Riccati routes
# --------------------------------------------------------------------------------------
def _riccati_module():
    try:
        from . import riccati
    except Exception as exc:  # noqa: BLE001 - an optional module may fail for any reason
        raise OptionalDependencyError(f"the Riccati route is unavailable: {exc}") from exc
    return riccati


@dataclass
class _Stage:
    """What one route did: candidates, the chosen one, why it failed, its time."""

    route: str
    candidates: list = field(default_factory=list)
    chosen: Candidate | None = None
    reason: str = ""
    time: float = 0.0
    last_error: Exception | None = None


def _riccati_discrete_module():
    try:
        from . import riccati_discrete
    except Exception as exc:  # noqa: BLE001 - an optional module may fail for any reason
        raise OptionalDependencyError(f"the discrete Riccati route is unavailable: {exc}") from exc
    return riccati_discrete


#: Hankel singular values below this fraction of the largest belong to states that no input excites
#: or no output sees: the working realization of :func:`working_realization` drops them (exactly).
WORKING_HSV_RTOL = 1e-13


def working_realization(G: GeneralizedPlant) -> GeneralizedPlant:
    """The realization the routes solve: balanced when ``A`` is stable, so the same plant in another
    realization (a similarity transform, a state scaling, a permuted or companion form) gives the
    same working plant to rounding and the same controller.

    A stable ``G`` (continuous: ``Re < 0``; discrete: ``|z| < 1``) is put in its square-root
    balanced realization over all inputs ``[w, u]`` and outputs ``[z, y]``
    (:func:`~dostudy.lti.realize.balanced_minimal`; states with Hankel values below
    :data:`WORKING_HSV_RTOL` of the largest are neither excited nor seen and are dropped). An
    unstable one keeps its realization (the routes then balance it diagonally as before). Every
    controller is still certified on the plant as given.
    """
    from ..lti.realize import balanced_minimal

    if G.n == 0:
        return G
    bal = balanced_minimal(G.A, G.B, G.C, discrete=G.is_discrete, hsv_rtol=WORKING_HSV_RTOL)
    if bal is None or bal[0].shape[0] == 0:
        return G
    A, B, C, _ = bal
    sys = control.ss(A, B, C, G.D, G.dt if G.is_discrete else 0)
    return GeneralizedPlant.from_ss(sys, G.ny, G.nu)


#: ``suboptimality=s`` on the Riccati routes: the central controller is asked at ``(1 + k s)`` times
#: the best verified level for these ``k`` in turn, until one is certified.
SUBOPTIMALITY_STEPS = (1.0, 2.0, 4.0)


#: ``method="auto"``: a Riccati result more than this far above the lower bound (relative) makes the
#: entry point sweep every regularization level and then try the LMI route.
AUTO_GAP_RTOL = 0.01


def gamma_lower_bound(G: GeneralizedPlant) -> float:
    """A cheap estimate of the optimal H-infinity level of ``G``: the minimized projected LMIs.

    The gamma minimization of the LMI route (no controller is built, so none of the design solves'
    failures near the optimum matter). In exact arithmetic its minimum is the optimal level, a lower
    bound of every controller's; the interior-point answer is only within the solver's accuracy of
    it, on either side (the HDD problem: 0.03 to 0.12 % above the certified Riccati level, depending
    on the rounding of the working realization), which is why :data:`AUTO_GAP_RTOL` is 1 %. A
    discrete plant is mapped to a continuous one by the exact bilinear map (``G_c(j w) =
    G(e^{j theta})`` for every controller, so the optimal levels agree).
    ``nan`` when the minimization fails.
    """
    from ..lti.discrete import cayley_to_continuous
    from .lmi.stages import minimize_gamma, partition, scale

    try:
        P = G
        if G.is_discrete:
            Ac, Bc, Cc, Dc = cayley_to_continuous(G.A, G.B, G.C, G.D)
            P = GeneralizedPlant.from_ss(control.ss(Ac, Bc, Cc, Dc), G.ny, G.nu)
        opts = make_options(None)
        Gp = partition(P, None, None, opts)
        resolved = opts.resolve(Gp)
        return float(minimize_gamma(scale(Gp, resolved), resolved).gamma_opt)
    except (SynthesisError, ModelError, ValueError, np.linalg.LinAlgError):
        return math.nan


def _riccati_call(G, eps, fs, level, opts, route, work=None) -> Candidate:
    t0 = time.perf_counter()
    try:
        R = _riccati_module()
        W = G if work is None else work
        Psyn = W if eps is None else R.regularize(W, eps)
        if G.is_discrete:  # SLICOT sb10dd (no time scaling: fs is None)
            r = _riccati_discrete_module().riccati_hinfsyn_discrete(
                Psyn, gamma=level, timeout=opts["timeout"], rtol=opts["rtol"])
        else:
            r = R.riccati_hinfsyn(Psyn, gamma=level, timeout=opts["timeout"], freq_scale=fs,
                                  rtol=opts["rtol"])
    except (SynthesisError, OptionalDependencyError, ModelError) as exc:
        return _failed(route, eps, fs, level, t0, exc)
    return _candidate(G, route, eps, fs, level, float(r.gamma), r.K, t0, opts, r)


def _least(good: list, rtol: float) -> Candidate:
    """The certified candidate of least verified gamma; candidates within ``rtol`` of it (the
    bisection's resolution) count as equal and the first tried wins (the plant as given before its
    working realization), so that rounding cannot flip the choice between two equal controllers."""
    g_min = min(c.verified_gamma for c in good)
    return next(c for c in good if c.verified_gamma <= g_min * (1.0 + rtol))


def _riccati_stage(G: GeneralizedPlant, regular: bool, gamma, suboptimality, opts) -> _Stage:
    """The Riccati route of ``G``: plain on a regular problem, the verified eps sweep otherwise."""
    route = "riccati" if regular else "riccati_regularized"
    st = _Stage(route)
    t0 = time.perf_counter()
    levels = [None] if regular else list(opts["eps_values"])
    fatal = None
    scales = (None,) if G.is_discrete else opts["freq_scales"]  # a time scaling is continuous-only
    # sb10ad's accuracy depends on the realization: each level is solved on the plant as given and
    # on its balanced working realization (the same plant however it was built), every time scaling,
    # and the least verified gamma of the level is kept
    works = [G] + [w for w in (opts.get("work_plant"),) if w is not None and w is not G]
    solved_on: dict[int, GeneralizedPlant] = {}
    for eps in levels:
        for work in works:
            for fs in scales:
                c = _riccati_call(G, eps, fs, gamma, opts, route, work)
                st.candidates.append(c)
                solved_on[id(c)] = work
                if isinstance(c.detail, Exception):
                    st.last_error = c.detail
                    if isinstance(c.detail, (RiccatiTimeoutError, OptionalDependencyError)):
                        fatal = c  # a hang or a missing slycot will not improve at the next level
                        break
                if c.certified:
                    break  # the next time scaling of this realization: only when this one failed
            if fatal is not None:
                break
        if fatal is not None:
            break
        if opts["sweep"] == "first" and any(c.certified for c in st.candidates):
            break
    good = [c for c in st.candidates if c.certified]
    if good and suboptimality is not None:
        best = _least(good, opts["rtol"])
        # the central controller at that level: on the best's realization and scaling first, then on
        # the others (sb10ad's accuracy at a fixed level also depends on the realization). Near a
        # singular optimum the central controller's norm can land a rounding above its level (the
        # all-pass-kept example of page 03 on one BLAS kernel: 6.680527 for the level 6.680457):
        # then the level steps to (1 + 2 s) and (1 + 4 s), and the result reports the level it met
        combos = [(solved_on[id(best)], best.freq_scale)] + [
            (w, f) for w in works for f in scales if (w, f) != (solved_on[id(best)], best.freq_scale)]
        for step in SUBOPTIMALITY_STEPS:
            level = best.verified_gamma * (1.0 + step * suboptimality)
            for work, fs in combos:
                c = _riccati_call(G, best.eps, fs, level, opts, route, work)
                if c.certified:
                    break
            if c.certified:
                break
        st.candidates.append(c)
        good = [c] if c.certified else []
        if not c.certified:
            st.reason = (f"the central controller at the requested level {level:.7g} (best verified "
                         f"{best.verified_gamma:.7g} x (1 + {SUBOPTIMALITY_STEPS[-1]:g} x "
                         f"{suboptimality:g}), after the smaller steps {SUBOPTIMALITY_STEPS[:-1]}) failed: "
                         f"{c.error}")
    st.time = time.perf_counter() - t0
    if good:
        st.chosen = _least(good, opts["rtol"])
    elif not st.reason:
        at = "" if gamma is None else f" at the requested level {gamma:.7g}"
        st.reason = f"no certified controller{at}: " + "; ".join(_label(c) + c.error for c in st.candidates)
    return st


def _label(c: Candidate) -> str:
    parts = [] if c.eps is None else [f"eps={c.eps:g}"]
    if c.freq_scale is not None:
        parts.append(f"freq_scale={c.freq_scale:g}")
    return (", ".join(parts) + ": ") if parts else ""


# --------------------------------------------------------------------------------------
# LMI route (forked child with a timeout)
# --------------------------------------------------------------------------------------
def _rebuild_ss(A, B, C, D, dt):
    return control.ss(A, B, C, D, dt)


def _rebuild_mappingproxy(d):
    return types.MappingProxyType(d)


def _rebuild_array(buf, dtype, shape, writeable):
    a = np.frombuffer(buf, dtype=np.dtype(dtype)).reshape(shape).copy()
    a.flags.writeable = writeable
    return a


class _ResultPickler(pickle.Pickler):
    """Pickles the LMI result: ``StateSpace`` (holds a local lambda) and ``mappingproxy`` (not
    picklable) as their data, read-only arrays kept read-only. A private dispatch table: the
    process's global pickling is not changed."""

    dispatch_table = copyreg.dispatch_table.copy()
    dispatch_table[control.StateSpace] = lambda s: (_rebuild_ss, (np.asarray(s.A), np.asarray(s.B),
                                                                  np.asarray(s.C), np.asarray(s.D), s.dt))
    dispatch_table[types.MappingProxyType] = lambda m: (_rebuild_mappingproxy, (dict(m),))
    dispatch_table[np.ndarray] = lambda a: (
        a.__reduce_ex__(pickle.HIGHEST_PROTOCOL) if a.dtype.hasobject else
        (_rebuild_array, (np.ascontiguousarray(a).tobytes(), a.dtype.str, a.shape, bool(a.flags.writeable))))


def _dumps(obj) -> bytes:
    buf = io.BytesIO()
    _ResultPickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


def _lmi_child(conn, G, options):
    try:
        try:
            route = hinfsyn_lmi_discrete if G.is_discrete else hinfsyn_lmi
            payload = ("ok", route(G, options=options))
        except BaseException as exc:  # report everything to the parent
            payload = ("exc", type(exc).__name__, str(exc))
        try:
            data = _dumps(payload)
        except BaseException as exc:
            data = pickle.dumps(("exc", "SynthesisError", f"the LMI result could not be sent back: {exc}"))
        conn.send_bytes(data)
    finally:
        conn.close()


def _error_of(name: str, message: str) -> Exception:
    cls = getattr(_errors, name, None)
    if isinstance(cls, type) and issubclass(cls, DostudyError):
        return cls(message)
    return SynthesisError(f"{name}: {message}")


def _lmi_guarded(G: GeneralizedPlant, options: LmiOptions, timeout: float):
    """:func:`hinfsyn_lmi` (a discrete ``G``: :func:`hinfsyn_lmi_discrete`) in a forked child; raise its
    error, or :class:`SynthesisError` on a timeout."""
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_lmi_child, args=(child, G, options), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout):
            raise SynthesisError(
                f"the LMI synthesis did not return within {timeout:g} s (timeout); raise timeout, or ask "
                "for a larger suboptimality / gamma"
            )
        try:
            payload = pickle.loads(parent.recv_bytes())
        except EOFError as exc:
            raise SynthesisError(
                f"the LMI child process died (exit code {proc.exitcode}) without a result") from exc
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        parent.close()
    if payload[0] == "exc":
        raise _error_of(payload[1], payload[2])
    return payload[1]


def _lmi_stage(G: GeneralizedPlant, gamma, suboptimality, opts) -> _Stage:
    st = _Stage("lmi")
    t0 = time.perf_counter()
    try:
        res = _lmi_guarded(G, opts["lmi_options"], opts["timeout"])
    except SynthesisError as exc:
        c = _failed("lmi", None, None, gamma, t0, exc)
        st.last_error = exc
    else:
        c = _candidate(G, "lmi", None, None, gamma, float(res.gamma_solver), res.K, t0, opts, res)
    st.candidates.append(c)
    st.time = time.perf_counter() - t0
    if c.certified:
        st.chosen = c
    else:
        st.reason = c.error
    return st


# --------------------------------------------------------------------------------------
# entry point
# --------------------------------------------------------------------------------------
def _as_plant(P, nmeas, ncon) -> GeneralizedPlant:
    if isinstance(P, GeneralizedPlant):
        for nm, v, have in (("nmeas", nmeas, P.ny), ("ncon", ncon, P.nu)):
            if v is not None and v != have:
                raise InvalidParameterError(
                    f"{nm}={v} disagrees with the GeneralizedPlant partition ({have}); omit it"
                )
        return P
    if isinstance(P, control.TransferFunction):
        P = control.ss(P)
    if not isinstance(P, control.StateSpace):
        raise ModelError(f"P must be a GeneralizedPlant or control.StateSpace, got {type(P).__name__}")
    if nmeas is None or ncon is None:
        raise InvalidParameterError("give nmeas and ncon (measurements, controls) for a StateSpace")
    return GeneralizedPlant.from_ss(P, nmeas=nmeas, ncon=ncon)


def _positive(name, v, allow_none=False):
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not (
            math.isfinite(v) and v > 0):
        what = " or None" if allow_none else ""
        raise InvalidParameterError(f"{name} must be a finite number > 0{what}, got {v!r}")
    return float(v)


def _rank_note(G: GeneralizedPlant) -> str:
    def rank(M):
        s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
        return int(np.sum(s > 1e-9 * max(1.0, s[0]))) if s.size else 0

    return (f"D12 rank {rank(G.D12)} of {G.nu} columns, D21 rank {rank(G.D21)} of {G.ny} rows")


def hinfsyn(P, nmeas: int | None = None, ncon: int | None = None, *, method: str = "auto",
            gamma: float | None = None, suboptimality: float | None = None,
            timeout: float = DEFAULT_TIMEOUT, eps_values=DEFAULT_EPS_VALUES, sweep: str = "first",
            freq_scales=DEFAULT_FREQ_SCALES, rtol: float = 1e-4, resolution_rtol: float = RESOLUTION_RTOL,
            lmi_options: LmiOptions | None = None) -> SynthesisResult:
    """Certified H-infinity controller of a generalized plant (continuous or discrete time), by ``method``.

    A discrete-time plant (``dt > 0`` or ``True``) takes the discrete Riccati route (SLICOT
    ``sb10dd``, :func:`~dostudy.synthesis.riccati_discrete.riccati_hinfsyn_discrete`; regularized
    if singular) and discrete certificates (closed loop Schur, norm over the unit circle); its LMI
    route is :func:`~dostudy.synthesis.lmi.hinfsyn_lmi_discrete` (forced by ``method="lmi"``, the
    fallback of ``"auto"``).

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        Generalized plant, inputs ``[w, u]``, outputs ``[z, y]`` (``u``, ``y`` last); continuous
        or discrete time.
    nmeas, ncon : int, optional
        Numbers of measurements and controls (needed for a StateSpace; checked for a
        GeneralizedPlant).
    method : {"auto", "riccati", "lmi"}
        ``"auto"``: the fastest route that gives a certified controller at the requested level
        (Riccati on a regular problem, the verified regularized sweep on a singular one, the LMI
        when that fails, times out or cannot reach the level). ``"riccati"``: the Riccati route
        (regularized if the problem is singular). ``"lmi"``: :func:`hinfsyn_lmi` (the paper's).
    gamma : float, optional
        Requested level (a fixed-gamma design, verified ``<= gamma (1 + CERT_RTOL)``).
    suboptimality : float, optional
        Design level a relative ``suboptimality`` above the best verified level found (Riccati) or
        above ``gamma_opt`` (LMI). Not together with ``gamma``.
    timeout : float
        Wall-time limit [s] of each guarded solver call (each Riccati level, the LMI); a Riccati
        timeout ends the Riccati route.
    eps_values : sequence of float
        Regularization levels of a singular problem, in the order tried.
    sweep : {"first", "all"}
        ``"first"``: stop at the first level that gives a certified controller; ``"all"``: try
        every level, keep the least verified gamma.
    freq_scales : sequence of float
        Realization time scalings [rad/s] given to ``sb10ad``, tried in turn at a level until one
        gives a certified controller (continuous time only: unused for a discrete plant).
    rtol : float
        Relative width at which the Riccati verified bisection on gamma stops.
    resolution_rtol : float
        Largest :attr:`Certificate.resolution` accepted: a controller whose closed loop two
        evaluations disagree on by more (relative to its norm) is not certified.
    lmi_options : LmiOptions, optional
        Options of the LMI route (``gamma`` and ``suboptimality`` are applied on top).

    Returns
    -------
    SynthesisResult
        Certified: closed loop of the original plant stable and ``verified_gamma <= gamma (1 +
        CERT_RTOL)``; ``route``, ``times`` and ``skipped`` say how it was found.

    Raises
    ------
    InvalidParameterError
        An unknown ``method`` or ``sweep``, ``gamma`` with ``suboptimality``, or a bad value.
    ModelError, NotStabilizableError
        Not a partitioned plant; ``(A, B2)`` not stabilizable or ``(C2, A)`` not detectable (for a
        discrete plant: the modes with ``|z| >= 1``).
    VerificationError
        No route gave a certified controller (the message lists every attempt and what to try).
        A forced route that returned no controller at all raises its own error type instead
        (e.g. :class:`~dostudy.errors.InfeasibleError` of the LMI at a too small ``gamma``,
        :class:`~dostudy.errors.OptionalDependencyError` without slycot).

    Examples
    --------
    >>> import control
    >>> from dostudy.synthesis import hinfsyn
    >>> # x' = -x + w + u, z = [x; u], y = x + w (regular: D12 = [0; 1], D21 = 1)
    >>> G = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    >>> r = hinfsyn(G, 1, 1)
    >>> r.route, round(r.verified_gamma, 3), r.reason("lmi")[:10]
    ('riccati', 0.707, 'not needed')
    """
    t_start = time.perf_counter()
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    if sweep not in SWEEPS:
        raise InvalidParameterError(f"sweep must be one of {SWEEPS}, got {sweep!r}")
    gamma = _positive("gamma", gamma, allow_none=True)
    suboptimality = _positive("suboptimality", suboptimality, allow_none=True)
    if gamma is not None and suboptimality is not None:
        raise InvalidParameterError("give gamma (a fixed level) or suboptimality (relative), not both")
    timeout = _positive("timeout", timeout)
    rtol = _positive("rtol", rtol)
    resolution_rtol = _positive("resolution_rtol", resolution_rtol)
    if not rtol < 0.5:
        raise InvalidParameterError(f"rtol must be < 0.5, got {rtol!r}")
    eps_values = tuple(_positive("eps_values entries", e) for e in (eps_values or ()))
    freq_scales = tuple(_positive("freq_scales entries", f) for f in (freq_scales or ()))
    if not eps_values or not freq_scales:
        raise InvalidParameterError("eps_values and freq_scales must be non-empty sequences of numbers > 0")
    over = {k: v for k, v in (("gamma", gamma), ("suboptimality", suboptimality)) if v is not None}
    opts = dict(timeout=timeout, eps_values=eps_values, sweep=sweep, freq_scales=freq_scales, rtol=rtol,
                resolution_rtol=resolution_rtol,
                lmi_options=make_options(lmi_options, **over))  # validated before any solve
    G = _as_plant(P, nmeas, ncon)
    G.check_assumptions()
    regular = is_regular(G)
    opts["work_plant"] = working_realization(G)
    ric_route = "riccati" if regular else "riccati_regularized"
    skipped: list[tuple[str, str]] = []
    if regular:
        skipped.append(("riccati_regularized", f"regular problem ({_rank_note(G)}): not regularized"))
    else:
        skipped.append(("riccati", f"singular problem ({_rank_note(G)}): outside the Riccati formulas, "
                                   "solved regularized instead"))
    stages: list[_Stage] = []
    if method == "lmi":
        skipped.append((ric_route, "method='lmi' forces the LMI route (the paper's)"))
    else:
        st = _riccati_stage(G, regular, gamma, suboptimality, opts)
        stages.append(st)
        if st.chosen is None:
            skipped.append((ric_route, st.reason))
    if method == "riccati":
        skipped.append(("lmi", "method='riccati' forces the Riccati route"))
    elif stages and stages[-1].chosen is not None:
        c = stages[-1].chosen
        skipped.append(("lmi", f"not needed: the {ric_route} route gave a certified controller (verified "
                               f"gamma {c.verified_gamma:.7g}) in {stages[-1].time * 1e3:.0f} ms; the "
                               "LMI's interior-point solves are slower"))
    else:
        st = _lmi_stage(G, gamma, suboptimality, opts)
        stages.append(st)
        if st.chosen is None:
            skipped.append(("lmi", st.reason))
    chosen = stages[-1].chosen if stages else None
    lower, gap = math.nan, math.nan
    if method == "auto" and chosen is not None and gamma is None:
        # is the certified controller near the best level? compare with a lower bound; far above
        # it (a realization sb10ad handles badly, an early regularization level), keep looking
        lower = gamma_lower_bound(opts["work_plant"])
        gap = chosen.verified_gamma / lower - 1.0 if lower > 0 else math.nan
        if math.isfinite(gap) and gap > AUTO_GAP_RTOL and chosen.route != "lmi" and suboptimality is None:
            more = []
            if not regular and sweep == "first":
                more.append(_riccati_stage(G, regular, gamma, suboptimality, dict(opts, sweep="all")))
            more.append(_lmi_stage(G, gamma, suboptimality, opts))
            stages.extend(more)
            skipped[:] = [(r, why) for r, why in skipped if not why.startswith("not needed")]
            found = [c for st in stages if st.chosen is not None for c in (st.chosen,)]
            chosen = min(found, key=lambda c: c.verified_gamma)
            gap = chosen.verified_gamma / lower - 1.0
    if chosen is None:
        raise _no_controller(method, stages, skipped)
    K = chosen.K
    kp = np.linalg.eigvals(np.asarray(K.A, dtype=float)) if K.nstates else np.zeros(0)
    fastest, fastest_z, dt = (float(np.max(np.abs(kp))) if kp.size else 0.0), math.nan, 0.0
    if G.is_discrete:
        dt = G.sample_time
        fastest, fastest_z = _fastest_discrete_pole(kp, dt)
    return SynthesisResult(
        K=K, gamma=chosen.gamma, verified_gamma=chosen.verified_gamma, stable=chosen.stable,
        route=chosen.route, method=method, epsilon=chosen.eps, regular=regular, level=chosen.level,
        spectral_abscissa=chosen.spectral_abscissa, resolution=chosen.resolution,
        fastest_controller_pole=fastest,
        times=tuple((s.route, s.time) for s in stages), skipped=tuple(skipped),
        candidates=tuple(c for s in stages for c in s.candidates), total_time=time.perf_counter() - t_start,
        detail=chosen.detail, dt=dt, spectral_radius=chosen.spectral_radius,
        fastest_controller_pole_z=fastest_z, lower_bound=lower, gap=gap,
    )


def _fastest_discrete_pole(kp: np.ndarray, dt: float) -> tuple[float, float]:
    """``(|ln z| / dt, |z|)`` of the pole ``z`` of largest equivalent continuous frequency.

    ``(0, nan)`` for a static controller; a pole exactly at ``z = 0`` counts as infinitely fast.
    """
    if not kp.size:
        return 0.0, math.nan
    kp = np.asarray(kp, dtype=complex)  # the log of a negative real pole is complex
    freq = np.where(kp == 0, math.inf, np.abs(np.log(np.where(kp == 0, 1.0, kp)))) / dt
    k = int(np.argmax(freq))
    return float(freq[k]), float(abs(kp[k]))


def _no_controller(method: str, stages: list[_Stage], skipped) -> Exception:
    """The error when no route gave a certified controller: every reason, and what to try."""
    tried = "; ".join(f"{r}: {why}" for r, why in skipped if any(s.route == r for s in stages))
    hint = ("try: a larger gamma or suboptimality; other eps_values (larger ones are better conditioned, "
            "smaller ones reach lower levels); a larger timeout")
    hint += ("; method='auto'" if method != "auto" else
             "; method='lmi' with lmi_options (e.g. max_suboptimality)")
    msg = f"no certified controller (method={method!r}): {tried}. {hint}"
    produced = any(c.K is not None for s in stages for c in s.candidates)
    last = next((s.last_error for s in reversed(stages) if s.last_error is not None), None)
    if method != "auto" and not produced and last is not None:
        return type(last)(msg) if isinstance(last, DostudyError) else VerificationError(msg)
    return VerificationError(msg)

"""The discrete-time LMI route: :func:`hinfsyn_lmi_discrete`.

H-infinity output feedback of a discrete-time generalized plant (``dt > 0`` or ``dt=True``),
with no rank assumption on ``D12`` / ``D21`` (the discrete HDD problem has ``D21 = 0``). The
stages mirror the continuous route of :mod:`.stages`, with the discrete bounded-real lemma in
place of the continuous one:

1. :func:`~.stages.partition` with ``discrete=True`` (PBH tests in the unit circle);
2. :func:`scale_discrete` -- diagonal (Osborne) balancing and the loop shift (``D22`` dropped).
   **No frequency scaling**: ``z`` is not a frequency variable that can be rescaled (``z -> z/w0``
   would move the unit circle), so ``frequency_scaling`` is ignored and ``w0 = 1`` is recorded;
   a state similarity (balancing, re-balancing) leaves the problem invariant as in continuous time;
3. gamma minimization: :func:`~.stages.minimize_gamma` with the discrete projected LMIs
   (:func:`solve_projected_min_gamma_discrete`; P. Gahinet and P. Apkarian, "A linear matrix
   inequality approach to H-infinity control", Int. J. Robust Nonlinear Control 4 (1994) 421-448,
   the discrete-time theorem of Section 5), with the same re-balancing re-solves and output
   scalings;
4. for each level of the ladder (:func:`~.ladder.design_schedule`): :func:`design_solve_discrete`
   (the discrete change-of-variables LMI, :func:`solve_change_of_variables_discrete`; C. Scherer,
   P. Gahinet and M. Chilali, "Multiobjective output-feedback control via LMI optimization",
   IEEE TAC 42 (1997) 896-911, Section VI / the discrete-time version of the bounded-real
   inequality; the same form as M. C. de Oliveira, J. C. Geromel and J. Bernussou, "Extended H2
   and H-infinity norm characterizations and controller parametrizations for discrete-time
   systems", Int. J. Control 75 (2002) 666-679, without their extra slack variable) ->
   :func:`~.stages.reconstruct` (the inverse change of variables is the same algebra as in
   continuous time; ``w0 = 1``; the loop shift ``K = Ks (I + D22 Ks)^-1`` is an identity of the
   realization, valid on any time base) -> :func:`verify_discrete` (the closed loop of the
   *original* plant rebuilt, Schur, its norm over the unit circle recomputed by
   :func:`~dostudy.lti.hinfnorm.hinf_norm`, the controller poles recorded).

Every conic solve goes through :func:`~.lmis.solve_clarabel` with explicit tolerances and
``max_iter`` (the options of :class:`~.options.ResolvedLmiOptions`).

**The LMIs.** Closed loop ``(Acl, Bcl, Ccl, Dcl)``; the discrete bounded-real lemma in the
gamma-scaled form: ``||T||_inf < gamma`` iff some ``P > 0`` has
``M' diag(P, I / gamma) M < diag(P, gamma I)``, ``M = [[Acl, Bcl], [Ccl, Dcl]]`` (a congruence
of the standard ``M' diag(P, I) M < diag(P, gamma^2 I)``; linear in gamma after Schur
complements). With ``N_R = null([B2', D12'])`` and ``N_S = null([C2, D21])`` the projection
lemma eliminates the controller: ``(R, S)`` with

* ``[N_R 0; 0 I]' [[A R A' - R, A R C1', B1], [C1 R A', C1 R C1' - gamma I, D11],
  [B1', D11', -gamma I]] [N_R 0; 0 I] < 0``,
* ``[N_S 0; 0 I]' [[A' S A - S, A' S B1, C1'], [B1' S A, B1' S B1 - gamma I, D11'],
  [C1, D11, -gamma I]] [N_S 0; 0 I] < 0``,
* ``[[R, I], [I, S]] >= 0``

(in the code ``X = S`` and ``Y = R``, the roles of the continuous ``X``, ``Y``). The design LMI is
the congruence of the Schur-complemented lemma ``[[P^-1, Acl, Bcl, 0], [Acl', P, 0, Ccl'],
[Bcl', 0, gamma I, Dcl'], [0, Ccl, Dcl, gamma I]] > 0`` by ``diag(P Pi1, Pi1, I, I)``,
``Pi1 = [[Y, I], [V', 0]]``; with ``Ahat``, ``Bhat``, ``Chat``, ``Dhat`` of the continuous route
it is (size ``4 n + nw + nz``)::

    [[ [[Y, I], [I, X]],   PsiA,               PsiB,     0     ],
     [ PsiA',              [[Y, I], [I, X]],   0,        PsiC' ],
     [ PsiB',              0,                  gamma I,  Dcl'  ],
     [ 0,                  PsiC,               Dcl,      gamma I]] > 0

    PsiA = [[A Y + B2 Chat, A + B2 Dhat C2], [Ahat, X A + Bhat C2]]
    PsiB = [[B1 + B2 Dhat D21], [X B1 + Bhat D21]]
    PsiC = [C1 Y + D12 Chat, C1 + D12 Dhat C2],   Dcl = D11 + D12 Dhat D21

At fixed gamma it keeps the coupling margin ``[[X - mu I, I], [I, Y]] >= 0`` of the continuous
design solve but is solved *centered* (no objective), the conditioning objective of the continuous
route (minimize ``t`` with ``X, Y <= t I``) being the fallback: in discrete time that objective
stalls near the optimum (:func:`solve_change_of_variables_discrete` has the measurements).

**Controller poles** are recorded as ``z`` (``fastest_controller_pole_z``: the modulus of the
pole counted as fastest) and by their continuous equivalent ``|ln z| / dt`` [rad/s]
(``fastest_controller_pole``; a pole at ``z = 0`` counts as infinitely fast), the convention of
:func:`~dostudy.synthesis.hinfsyn`; ``max_controller_pole`` [rad/s] and
``require_stable_controller`` (``|z| < 1``) apply to them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import control
import cvxpy as cp
import numpy as np
import scipy.linalg

from ...errors import SynthesisError
from ...lti.balance import osborne_balance
from ...lti.discrete import equivalent_abscissa, is_schur, spectral_radius
from ...lti.hinfnorm import hinf_norm
from ..plant import GeneralizedPlant
from .driver import run_ladder
from .ladder import AttemptOutcome
from .lmis import ScaledPlant, solve_clarabel, sym
from .options import LmiOptions, ResolvedLmiOptions, make_options
from .result import Attempt, HinfSynResult, readonly_array, readonly_mapping
from .stages import DesignSolution, Verification, minimize_gamma, partition, reconstruct

__all__ = [
    "hinfsyn_lmi_discrete",
    "scale_discrete",
    "solve_projected_min_gamma_discrete",
    "solve_change_of_variables_discrete",
    "design_solve_discrete",
    "verify_discrete",
    "DiscreteVerification",
    "discrete_pole_speeds",
]


# --------------------------------------------------------------------------------------
# scaling (balancing only) and the LMIs
# --------------------------------------------------------------------------------------
def scale_discrete(G: GeneralizedPlant, options: ResolvedLmiOptions) -> ScaledPlant:
    """Balanced LMI data of the discrete plant ``G`` with ``D22`` dropped (``w0 = 1``).

    Only ``options.balance`` is used: frequency scaling does not apply in discrete time (the
    unit circle is fixed), so ``frequency_scaling`` is ignored.
    """
    A = np.array(G.A, dtype=float)
    B = np.hstack([G.B1, G.B2])
    C = np.vstack([G.C1, G.C2])
    if options.balance and G.n:
        A, B, C, _ = osborne_balance(A, B, C)
    return ScaledPlant(A, B[:, : G.nw], B[:, G.nw :], C[: G.nz], C[G.nz :], G.D11, G.D12, G.D21, w0=1.0)


def solve_projected_min_gamma_discrete(S: ScaledPlant, strict: float, opts):
    """Minimize gamma subject to the discrete projected LMIs (Gahinet & Apkarian 1994, Section 5).

    The variables are ``X`` (the ``S`` of the paper, on ``null([C2, D21])``) and ``Y`` (``R``, on
    ``null([B2', D12'])``), coupled by ``[[X, I], [I, Y]] >= 0`` (see the module docstring); no
    rank assumption on ``D12`` or ``D21``.

    Parameters
    ----------
    S : ScaledPlant
        Plant data (discrete time, ``D22`` dropped).
    strict : float
        Margin of the projected LMIs (``<= -strict I``).
    opts : Mapping
        Clarabel options.

    Returns
    -------
    outcome : SolveOutcome
    gamma : float
        Minimized bound of ``S`` (``nan`` unless solved).
    X, Y : numpy.ndarray or None
        The Lyapunov matrices (``None`` unless solved).
    """
    n = S.A.shape[0]
    nw, nz = S.B1.shape[1], S.C1.shape[0]
    A, B1, C1, D11 = S.A, S.B1, S.C1, S.D11
    NS = scipy.linalg.null_space(np.hstack([S.C2, S.D21]))  # (n + nw) x k
    NR = scipy.linalg.null_space(np.hstack([S.B2.T, S.D12.T]))  # (n + nz) x k
    X = cp.Variable((n, n), symmetric=True, name="X")
    Y = cp.Variable((n, n), symmetric=True, name="Y")
    g = cp.Variable(name="gamma")
    cons = []
    if NR.shape[1] > 0:
        LR = cp.bmat([
            [A @ Y @ A.T - Y, A @ Y @ C1.T, B1],
            [C1 @ Y @ A.T, C1 @ Y @ C1.T - g * np.eye(nz), D11],
            [B1.T, D11.T, -g * np.eye(nw)],
        ])
        TR = scipy.linalg.block_diag(NR, np.eye(nw))
        ER = TR.T @ LR @ TR
        cons.append(sym(ER) << -strict * np.eye(ER.shape[0]))
    if NS.shape[1] > 0:
        LS = cp.bmat([
            [A.T @ X @ A - X, A.T @ X @ B1, C1.T],
            [B1.T @ X @ A, B1.T @ X @ B1 - g * np.eye(nw), D11.T],
            [C1, D11, -g * np.eye(nz)],
        ])
        TS = scipy.linalg.block_diag(NS, np.eye(nz))
        ES = TS.T @ LS @ TS
        cons.append(sym(ES) << -strict * np.eye(ES.shape[0]))
    I = np.eye(n)
    cons += [sym(cp.bmat([[X, I], [I, Y]])) >> 0, g >= 0]
    prob = cp.Problem(cp.Minimize(g), cons)
    outcome = solve_clarabel(prob, opts)
    if outcome.solved and g.value is not None:
        return outcome, float(g.value), X.value, Y.value
    return outcome, math.nan, None, None


def solve_change_of_variables_discrete(S: ScaledPlant, gamma, mu: float, strict: float, opts,
                                       minimize_gamma: bool = False):
    """The discrete change-of-variables LMI at fixed gamma (centered solve), or minimizing it.

    The LMI of the module docstring (Scherer, Gahinet & Chilali 1997, discrete time), of size
    ``4 n + nw + nz``, ``>= strict I``, with the coupling margin ``[[X - mu I, I], [I, Y]] >= 0``
    of the continuous design solve. At fixed gamma it is solved **centered**: with no objective,
    so the interior-point method returns a point well inside the feasible set (away from the
    boundary where ``I - X Y`` and the controller degenerate). Only if that fails is the
    conditioning objective of the continuous route tried (minimize ``t`` with ``X, Y <= t I``);
    ``outcome.failed_tries`` then starts with the failed centered solve. The order is the reverse
    of the continuous route because, measured in discrete time, the conditioning objective stalls
    (Clarabel ``InsufficientProgress`` with every fallback option) on the discrete HDD problem at
    every level up to 0.8 % above gamma_opt, and on a 9-state random plant of the property test it
    returned after 41 iterations (4 s) an inaccurate point whose controller does not stabilize;
    the centered solve of the same LMI takes 15-20 iterations and verifies, on the HDD problem at
    26.4 kHz, 2.98746 at 0.1 % above gamma_opt (+0.07 % of the Riccati route).
    With ``minimize_gamma``: minimize gamma.

    Returns
    -------
    outcome : SolveOutcome
    values : dict or None
        ``X, Y, Ah, Bh, Ch, Dh`` and ``gamma`` (certified level of ``S``); ``None`` unless solved.
    """
    n = S.A.shape[0]
    nw, nu = S.B1.shape[1], S.B2.shape[1]
    nz, ny = S.C1.shape[0], S.C2.shape[0]
    X = cp.Variable((n, n), symmetric=True, name="X")
    Y = cp.Variable((n, n), symmetric=True, name="Y")
    Ah = cp.Variable((n, n), name="Ahat")
    Bh = cp.Variable((n, ny), name="Bhat")
    Ch = cp.Variable((nu, n), name="Chat")
    Dh = cp.Variable((nu, ny), name="Dhat")
    g = cp.Variable(name="gamma") if minimize_gamma else float(gamma)
    A, B1, B2, C1, C2, D11, D12, D21 = S.A, S.B1, S.B2, S.C1, S.C2, S.D11, S.D12, S.D21
    I = np.eye(n)
    Pxy = cp.bmat([[Y, I], [I, X]])
    PsiA = cp.bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, X @ A + Bh @ C2]])
    PsiB = cp.bmat([[B1 + B2 @ Dh @ D21], [X @ B1 + Bh @ D21]])
    PsiC = cp.bmat([[C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2]])
    Dcl = D11 + D12 @ Dh @ D21
    L = cp.bmat([
        [Pxy, PsiA, PsiB, np.zeros((2 * n, nz))],
        [PsiA.T, Pxy, np.zeros((2 * n, nw)), PsiC.T],
        [PsiB.T, np.zeros((nw, 2 * n)), g * np.eye(nw), Dcl.T],
        [np.zeros((nz, 2 * n)), PsiC, Dcl, g * np.eye(nz)],
    ])
    cons = [sym(L) >> strict * np.eye(L.shape[0])]
    if minimize_gamma:
        outcome = solve_clarabel(cp.Problem(cp.Minimize(g), cons), opts)
    else:
        cons.append(sym(cp.bmat([[X - mu * I, I], [I, Y]])) >> 0)
        # centered: no objective (see the docstring for why not the conditioning objective first)
        outcome = solve_clarabel(cp.Problem(cp.Minimize(0), cons), opts)
        if not outcome.solved:
            first = outcome
            t = cp.Variable(name="t")
            outcome = solve_clarabel(cp.Problem(cp.Minimize(t), cons + [X << t * I, Y << t * I]), opts)
            outcome = replace(outcome, solve_time=first.solve_time + outcome.solve_time, failed_tries=(
                f"centered solve: {first.status} ({'; '.join(first.failed_tries) or 'no detail'}); "
                "solved with the conditioning objective (minimize t, X, Y <= t I)", *outcome.failed_tries))
    if not outcome.solved or X.value is None:
        return outcome, None
    vals = dict(X=X.value, Y=Y.value, Ah=Ah.value, Bh=Bh.value, Ch=Ch.value, Dh=Dh.value,
                gamma=float(g.value) if minimize_gamma else float(gamma))
    return outcome, vals


def design_solve_discrete(S: ScaledPlant, gamma_design: float, coupling_margin: float,
                          options: ResolvedLmiOptions, *, raise_on_failure: bool = True) -> DesignSolution:
    """:func:`~.stages.design_solve` with the discrete change-of-variables LMI (same arguments)."""
    k = S.z_scaling
    if options.mode == "optimal":
        out, v = solve_change_of_variables_discrete(S, None, options.coupling_margin, options.strictness,
                                                    options.gamma_solver_options, minimize_gamma=True)
    else:
        out, v = solve_change_of_variables_discrete(S, gamma_design / k, coupling_margin, options.strictness,
                                                    options.design_solver_options)
    if v is None:
        sol = DesignSolution(gamma_design, out)
        if raise_on_failure:
            sol.check()
        return sol
    return DesignSolution(gamma_design, out, v["gamma"] * k, *(readonly_array(v[nm]) for nm in
                                                              ("X", "Y", "Ah", "Bh", "Ch", "Dh")))


# --------------------------------------------------------------------------------------
# verification
# --------------------------------------------------------------------------------------
def discrete_pole_speeds(poles, dt: float) -> tuple[float, float]:
    """``(|ln z| / dt [rad/s], |z|)`` of the pole of largest continuous-equivalent frequency.

    ``(0, nan)`` without poles; a pole at ``z = 0`` counts as infinitely fast.
    """
    kp = np.asarray(poles, dtype=complex)
    if not kp.size:
        return 0.0, math.nan
    freq = np.where(kp == 0, math.inf, np.abs(np.log(np.where(kp == 0, 1.0, kp)))) / dt
    k = int(np.argmax(freq))
    return float(freq[k]), float(abs(kp[k]))


@dataclass(frozen=True)
class DiscreteVerification(Verification):
    """:class:`~.stages.Verification` of a discrete loop.

    ``spectral_abscissa`` is the continuous equivalent ``ln(spectral_radius) / dt`` [rad/s],
    ``controller_poles`` are ``z`` values and ``fastest_controller_pole`` is ``|ln z| / dt``
    [rad/s] of the fastest one.

    Attributes
    ----------
    spectral_radius : float
        Largest ``|z|`` of the closed-loop poles.
    fastest_controller_pole_z : float or None
        ``|z|`` of the pole counted in ``fastest_controller_pole`` (``nan`` for a static controller).
    max_controller_pole_modulus : float or None
        Largest ``|z|`` of the controller poles (0 for a static controller).
    dt : float
        Sample time [s].
    """

    spectral_radius: float = math.nan
    fastest_controller_pole_z: float | None = None
    max_controller_pole_modulus: float | None = None
    dt: float = 1.0

    @property
    def controller_stable(self) -> bool:
        """All controller poles strictly inside the unit circle (``False`` if not measured)."""
        kp = self.controller_poles
        return kp is not None and bool(kp.size == 0 or np.max(np.abs(kp)) < 1.0)


def verify_discrete(G: GeneralizedPlant, K: control.StateSpace, gamma_design: float,
                    options: ResolvedLmiOptions, *, raise_on_failure: bool = True) -> DiscreteVerification:
    """Independent check of ``K`` on the *original* discrete plant: rebuild, Schur, norm, poles.

    ``G.lft(K)`` (``D22`` included) must be Schur (:func:`~dostudy.lti.discrete.is_schur`), its norm
    over the unit circle (:func:`~dostudy.lti.hinfnorm.hinf_norm`) ``<= gamma_design (1 +
    verify_rtol)``; then ``require_stable_controller`` (``|z| < 1``) and ``max_controller_pole``
    (on ``|ln z| / dt`` [rad/s]). The checks stop at the first failure.

    Raises
    ------
    VerificationError
        The loop is not well posed, or (with ``raise_on_failure``) a check failed.
    """
    dt = G.sample_time

    def done(**kw) -> DiscreteVerification:
        ver = DiscreteVerification(dt=dt, **kw)
        if raise_on_failure:
            ver.check()
        return ver

    cl = G.lft(K)
    Acl = np.asarray(cl.A, dtype=float)
    rho = spectral_radius(Acl)
    sa = equivalent_abscissa(rho, dt) if math.isfinite(rho) else math.inf
    if not is_schur(Acl):
        return done(spectral_abscissa=sa, spectral_radius=rho, failure=(
            f"the rebuilt closed loop is not Schur (spectral radius {rho:.6g} >= 1) at gamma = "
            f"{gamma_design:.6g}; raise the suboptimality or the coupling margin"))
    g_ver = float(hinf_norm(cl))
    if not g_ver <= gamma_design * (1.0 + options.verify_rtol):
        return done(spectral_abscissa=sa, spectral_radius=rho, gamma=g_ver, failure=(
            f"verified closed-loop norm {g_ver:.6g} exceeds the solver bound {gamma_design:.6g}; raise the "
            "suboptimality or tighten solver_tol"))
    kp = np.linalg.eigvals(np.asarray(K.A, dtype=float)) if K.nstates else np.zeros(0, dtype=complex)
    fastest, fastest_z = discrete_pole_speeds(kp, dt)
    kmax = float(np.max(np.abs(kp))) if kp.size else 0.0
    measured = dict(spectral_abscissa=sa, spectral_radius=rho, gamma=g_ver,
                    controller_poles=readonly_array(kp), fastest_controller_pole=fastest,
                    fastest_controller_pole_z=fastest_z, max_controller_pole_modulus=kmax)
    if options.require_stable_controller and kmax >= 1.0:
        return done(**measured, failure=(
            f"the controller has a pole of modulus {kmax:.6g} >= 1 (unstable) and require_stable_controller "
            "is set; raise max_suboptimality"))
    mcp = options.max_controller_pole
    if mcp is not None and fastest > mcp:
        return done(**measured, failure=(
            f"fastest controller pole |ln z|/dt = {fastest:.3g} rad/s (|z| = {fastest_z:.3g}) exceeds "
            f"max_controller_pole {mcp:.3g}; raise max_suboptimality"))
    return done(**measured)


# --------------------------------------------------------------------------------------
# one attempt and the driver
# --------------------------------------------------------------------------------------
def _design_attempt(G: GeneralizedPlant, S: ScaledPlant, gamma_design: float, coupling_margin: float,
                    options: ResolvedLmiOptions) -> AttemptOutcome:
    """:func:`design_solve_discrete` -> :func:`~.stages.reconstruct` -> :func:`verify_discrete`."""
    rec: dict = {"gamma_design": gamma_design, "coupling_margin": coupling_margin}
    sol = recon = ver = None
    try:
        sol = design_solve_discrete(S, gamma_design, coupling_margin, options, raise_on_failure=False)
        out = sol.outcome
        rec.update(status=out.status, iterations=out.iterations, options=readonly_mapping(out.options),
                   failed_tries=out.failed_tries, solve_time=out.solve_time)
        sol.check()
        rec["gamma_design"] = sol.gamma
        recon = reconstruct(S, sol, G)
        ver = verify_discrete(G, recon.K, sol.gamma, options, raise_on_failure=False)
        rec.update(gamma_verified=ver.gamma, fastest_controller_pole=ver.fastest_controller_pole)
        ver.check()
    except SynthesisError as exc:
        rec["error"] = f"{type(exc).__name__}: {exc}"
        return AttemptOutcome(Attempt(**rec), sol, recon, ver, exc)
    return AttemptOutcome(Attempt(**rec), sol, recon, ver)


def hinfsyn_lmi_discrete(P, nmeas: int | None = None, ncon: int | None = None, *,
                         options: LmiOptions | None = None, **overrides) -> HinfSynResult:
    """H-infinity output-feedback controller of a discrete-time generalized plant, by LMIs.

    The discrete counterpart of :func:`~dostudy.synthesis.lmi.hinfsyn_lmi` (same options, modes,
    ladder and result type; see the module docstring for the LMIs). ``frequency_scaling`` does
    not apply in discrete time and is ignored (``w0 = 1``); the state balancing is kept.

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        Discrete-time generalized plant (``dt > 0`` or ``True``); a StateSpace needs ``nmeas`` and
        ``ncon``.
    nmeas, ncon : int, optional
        Numbers of measurements and controls (ignored for a GeneralizedPlant).
    options : LmiOptions, optional
        The synthesis options (default ``LmiOptions()``).
    **overrides
        Field names of :class:`~.options.LmiOptions`, applied to ``options``.

    Returns
    -------
    HinfSynResult
        Verified on the original plant: ``G.lft(K)`` Schur and its norm over the unit circle
        ``gamma <= gamma_solver (1 + verify_rtol)``; ``K`` on the plant's time base.
        ``closed_loop_spectral_abscissa`` is ``ln(spectral_radius) / dt`` [rad/s] and
        ``fastest_controller_pole`` is ``|ln z| / dt`` [rad/s]; ``dt``,
        ``closed_loop_spectral_radius`` and ``fastest_controller_pole_z`` are set.

    Raises
    ------
    InvalidParameterError
        An unknown option name or an invalid value.
    ModelError
        ``P`` is continuous-time (use :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`) or not a plant.
    NotStabilizableError
        A mode with ``|z| >= 1`` is not stabilizable from ``u`` or not detectable from ``y``.
    InfeasibleError
        The LMIs are infeasible (at the fixed ``gamma``: raise it).
    SolverInaccurateError
        The gamma minimization failed numerically (try ``balance=True`` or a looser
        ``gamma_solver_tol``).
    ReconstructionError, VerificationError
        No design attempt produced a verified controller (raise ``suboptimality`` /
        ``max_suboptimality`` or the fixed ``gamma``).

    Examples
    --------
    >>> import control
    >>> from dostudy.synthesis.lmi import hinfsyn_lmi_discrete
    >>> # x+ = 0.5 x + w + u, z = [x; u], y = x + w (regular), dt = 0.1 s
    >>> G = control.ss([[0.5]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], 0.1)
    >>> r = hinfsyn_lmi_discrete(G, 1, 1)
    >>> r.K.dt, bool(r.gamma <= r.gamma_solver * (1 + 1e-6)), bool(r.closed_loop_spectral_radius < 1)
    (0.1, True, True)
    """
    t_start = time.perf_counter()
    requested = make_options(options, **overrides)
    G = partition(P, nmeas, ncon, requested, discrete=True)
    opts = requested.resolve(G)
    S = scale_discrete(G, opts)
    gmin = minimize_gamma(S, opts, solve=solve_projected_min_gamma_discrete)
    # the shared ladder and result; what differs in discrete time is recorded: no frequency scaling
    # (w0 = 1) and the unit-circle measures of the verification
    return run_ladder(G, opts, gmin, _design_attempt, t_start, w0=1.0,
                      recorded_options=replace(opts, frequency_scaling=None), extra_fields=_discrete_fields)


def _discrete_fields(ver) -> dict:
    return dict(dt=ver.dt, closed_loop_spectral_radius=float(ver.spectral_radius),
                fastest_controller_pole_z=float(ver.fastest_controller_pole_z))

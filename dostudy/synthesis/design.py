"""Design of the all-stabilizing Q filter (Kim & Suh 2020, Sections 2.2-2.3, Theorem 1).

``design_q`` chains the steps of the paper: the fictitious plant ``P = P_id P_n^-1``
(eq. 3), the generalized plant of eq. (12), the H-infinity LMI controller ``Q``
(eq. 13) and the check of Theorem 1 (``Q`` stabilizes ``P``), which is repeated on
every call. The closed-loop maps of Section 2.3 are::

    w -> w - u_Q :  (1 - Q) / (1 - Q + Q P)
    w -> u_Q     :  Q P / (1 - Q + Q P)
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import IllPosedError, InvalidParameterError, VerificationError
from ..lti.convert import is_discrete
from ..lti.discrete import equivalent_abscissa, is_schur, sample_time, spectral_radius
from ..lti.hinfnorm import hinf_norm, spectral_abscissa
from ..lti.realize import cascade_realization
from ..lti.sampling import zoh_with_delay
from ..models.classify import classify, mirrored_model
from ..models.weights import WEIGHT_RULES, discretize_weight
from ..validation import check_finite, check_positive
from .fictitious import CANCEL_RTOL, factor_fictitious_plant, refuse_fragile_pairs, refuse_unstable_inverse
from .hinfsyn import METHODS, SynthesisResult, hinfsyn
from .lmi import HinfSynResult, hinfsyn_lmi, make_options
from .loop_shift import shifted_q
from .plant import GeneralizedPlant, generalized_plant

__all__ = ["Theorem1Check", "QDesign", "design_q", "closed_loop_maps", "theorem1_check"]


@dataclass(frozen=True)
class Theorem1Check:
    """Closed-loop stability of the loop of eq. (11) between ``P`` and ``Q`` (Theorem 1).

    Attributes
    ----------
    poles : numpy.ndarray
        Closed-loop poles [rad/s] (states of ``P`` and ``Q``); discrete time: the poles ``z``.
    spectral_abscissa : float
        Largest real part of ``poles`` [rad/s]; discrete time: ``ln(spectral_radius) / dt``, the
        largest real part of the equivalent ``s = ln(z) / dt``.
    stable : bool
        ``spectral_abscissa < 0``; discrete time: all poles inside the unit circle
        (:func:`~dostudy.lti.discrete.is_schur`).
    spectral_radius : float
        Discrete time: largest ``|z|`` of ``poles``; ``nan`` in continuous time.
    dt : float
        Sample time [s] (``0.0``: continuous time).
    """

    poles: np.ndarray
    spectral_abscissa: float
    stable: bool
    spectral_radius: float = float("nan")
    dt: float = 0.0


@dataclass(frozen=True)
class QDesign:
    """A certified Q filter (eq. 13) for the fictitious plant ``P_id P_n^-1``.

    Attributes
    ----------
    Q : control.StateSpace
        ``u_Q = Q y`` (eq. 13).
    Q_shifted : control.StateSpace or None
        ``Q / (1 - Q)``: the loop-shifted controller (``D22 = 1 - D_p``; for a strictly
        proper ``P`` exactly the DO factor of eq. 14). Discrete time: computed from ``Q``
        (``None`` if ``Q(inf) = 1``).
    gamma : float
        Verified H-infinity norm of the weighted closed loop (eq. 12 with ``Q``); continuous
        time: the LMI's certified bound, discrete time: ``synthesis.verified_gamma`` (the norm over
        the unit circle recomputed by the certificate of :func:`~dostudy.synthesis.hinfsyn.hinfsyn`).
    fictitious_plant : control.StateSpace
        ``P = P_id P_n^-1`` (minimal).
    plant : GeneralizedPlant
        The plant ``Q`` was synthesized on: eq. (12), or eq. (12) with the sensor-noise
        input when ``sensor_noise`` is given (``gamma`` is the norm of its closed loop).
    synthesis : HinfSynResult or SynthesisResult
        The LMI synthesis result (``gamma_opt``, times, conditioning, ...); in discrete time the
        :class:`~dostudy.synthesis.hinfsyn.SynthesisResult` (route, times, certificate).
    theorem1 : Theorem1Check
        Stability of the loop between ``P`` and ``Q``.
    objective_gamma : float
        ``||[W1 E; W2 U]||_inf`` of eq. (12) with this ``Q``, recomputed on the paper's
        plant (the ``w`` channel only) independently of the synthesis.  Equal to ``gamma``
        up to verification tolerance for the paper's design; with a sensor-noise weight
        ``gamma`` bounds the augmented problem and ``objective_gamma`` is what the noise
        awareness costs in the paper's objective.
    sensor_noise : control.TransferFunction or None
        The sensor-noise weight ``Wn`` the Q was designed with (``None``: eq. 12; in discrete
        time the discretized weight).
    dt : float
        Sample time [s] of ``Q`` and of the fictitious plant (``0.0``: continuous time).
    delay : float
        Input delay [s] the continuous models were sampled with by
        :func:`~dostudy.lti.sampling.zoh_with_delay` (``0.0`` for given discrete models and in
        continuous time).
    weight_rule : str or None
        How continuous weights were discretized (:func:`~dostudy.models.weights.discretize_weight`;
        ``None`` in continuous time).
    weights : tuple
        ``(W1, W2)`` on the time base of ``Q`` (discrete time; ``()`` in continuous time).
    inverse_model : str
        ``"exact"``, ``"allpass"`` or ``"realized"`` (see :func:`design_q`).
    cancellations : tuple of Cancellation
        Every near pole-zero pair of ``P_id P_n^-1`` and whether it was cancelled
        (:func:`~dostudy.synthesis.fictitious.factor_fictitious_plant`): a stable pair within
        ``cancel_rtol``, an unstable one only when it is one shared root.
    stable_q_fallback : bool
        ``stable_q="prefer"`` found no stable Q on the synthesis ladder and the unconstrained
        design was returned (read from ``synthesis.diagnostics``).
    """

    Q: control.StateSpace
    Q_shifted: control.StateSpace
    gamma: float
    fictitious_plant: control.StateSpace
    plant: GeneralizedPlant
    synthesis: HinfSynResult
    theorem1: Theorem1Check
    objective_gamma: float = float("nan")
    sensor_noise: object = None
    dt: float = 0.0
    delay: float = 0.0
    weight_rule: str | None = None
    weights: tuple = ()
    inverse_model: str = "exact"
    cancellations: tuple = ()

    @property
    def stable_q_fallback(self) -> bool:
        """``True`` when the stable-Q preference fell back to the unconstrained design.

        Always ``False`` in discrete time (``hinfsyn`` has no stable-Q ladder; see
        :attr:`q_stable`).
        """
        diagnostics = getattr(self.synthesis, "diagnostics", None)
        return bool(diagnostics.stable_q_fallback) if diagnostics is not None else False

    @property
    def q_stable(self) -> bool:
        """``Q`` itself is stable: poles with negative real part, or (``dt > 0``) inside the unit circle."""
        A = np.asarray(self.Q.A, dtype=float)
        if not A.size:
            return True
        return bool(is_schur(A)) if self.dt > 0 else bool(spectral_abscissa(A) < 0)


def _unit_weight_plant(P) -> GeneralizedPlant:
    # eq. (12) with W1 = W2 = 1: z1 = w - u_Q, z2 = -u_Q, states of P only
    if is_discrete(P):  # a discrete StateSpace as given, a discrete transfer function as a cascade
        return generalized_plant(P, 1.0, 1.0)
    return generalized_plant(cascade_realization(P, "P"), 1.0, 1.0)


def theorem1_check(P, Q: control.StateSpace) -> Theorem1Check:
    """Poles of the loop ``u_Q = Q y``, ``y = P (w - u_Q) + u_Q`` (eq. 11) and their stability.

    For a discrete-time ``P`` (``dt > 0`` or ``True``; ``Q`` on the same time base) the loop is
    stable when its poles are inside the unit circle.
    """
    cl = _unit_weight_plant(P).lft(Q)
    A = np.asarray(cl.A, dtype=float)
    poles = np.linalg.eigvals(A) if A.size else np.array([], dtype=complex)
    if is_discrete(P):
        dt = sample_time(P)
        rho = spectral_radius(A)
        return Theorem1Check(poles=poles, spectral_abscissa=equivalent_abscissa(rho, dt),
                             stable=bool(is_schur(A)), spectral_radius=rho, dt=dt)
    sa = spectral_abscissa(A)
    return Theorem1Check(poles=poles, spectral_abscissa=sa, stable=bool(sa < 0))


def closed_loop_maps(P, Q: control.StateSpace) -> tuple[control.StateSpace, control.StateSpace]:
    """State-space closed-loop maps of Section 2.3.

    Returns
    -------
    E, U : control.StateSpace
        ``E: w -> w - u_Q = (1 - Q) / (1 - Q + Q P)`` and
        ``U: w -> u_Q = Q P / (1 - Q + Q P)``.
    """
    cl = _unit_weight_plant(P).lft(Q)
    E = cl[0, 0]
    U = -cl[1, 0]
    return E, U


STABLE_Q_CHOICES = ("prefer", "require", "ignore")


#: The design-solve objective of the continuous design_q (the reproduction's; see _synthesize_q).
PAPER_DESIGN_OBJECTIVE = "conditioning"


def _synthesize_q(G, stable_q: str, synthesis_options: dict):
    """Run the LMI synthesis with the stable-Q policy of :func:`design_q`.

    ``synthesis_options`` are the keywords of :func:`design_q`: field names of
    :class:`~dostudy.synthesis.lmi.LmiOptions` and optionally ``options=LmiOptions(...)``; they
    are merged into one validated options object before any solve (an unknown name raises
    :class:`~dostudy.errors.InvalidParameterError`). An explicit ``require_stable_controller``
    keyword, or ``require_stable_controller=True`` in ``options``, overrides ``stable_q``.
    """
    if stable_q not in STABLE_Q_CHOICES:
        raise InvalidParameterError(f"stable_q must be one of {STABLE_Q_CHOICES}, got {stable_q!r}")
    overrides = dict(synthesis_options)
    base = overrides.pop("options", None)
    if base is None and "design_objective" not in overrides:
        # the paper's route as the study reproduces it: the conditioning objective of the design
        # solve. hinfsyn_lmi's own default ("auto") picks the margin objective for a regular
        # problem with large X, Y, which moves the noise-aware HDD design (gamma 3.173 -> 3.164)
        # and every number of the study built on it; a user passes design_objective="auto"
        # (e.g. for the NSS HDD plant, 281 s -> 17 s)
        overrides["design_objective"] = PAPER_DESIGN_OBJECTIVE
    options = make_options(base, **overrides)
    explicit = "require_stable_controller" in synthesis_options or options.require_stable_controller
    if explicit or stable_q == "ignore":
        return hinfsyn_lmi(G, options=options)
    try:
        return hinfsyn_lmi(G, options=options, require_stable_controller=True)
    except VerificationError:
        # No stable Q on the ladder: for an unstable fictitious plant a stable stabilizing
        # controller need not exist at all (parity interlacing), so "prefer" falls back to
        # the unconstrained design; its diagnostics say so (a new, flagged result: results
        # are immutable).
        if stable_q == "require":
            raise
    return hinfsyn_lmi(G, options=options).replace_diagnostics(stable_q_fallback=True)


INVERSE_MODEL_CHOICES = ("exact", "allpass", "realized")


def design_q(
    P_id,
    P_n,
    W1,
    W2,
    *,
    cancel_rtol: float = CANCEL_RTOL,
    stable_q: str = "prefer",
    inverse_model: str = "exact",
    sensor_noise=None,
    dt: float | None = None,
    delay: float = 0.0,
    weight_rule: str = "prewarped_tustin",
    weight_frequencies_hz=None,
    method: str | None = None,
    allow_unstable_inverse: bool = False,
    **synthesis_options,
) -> QDesign:
    """Design the all-stabilizing Q filter of Kim & Suh (2020) for ``P = P_id P_n^-1``.

    **Discrete time**: given discrete ``P_id`` and ``P_n`` (the same ``dt``),
    or continuous ones with a sample time ``dt`` (both then sampled by
    :func:`~dostudy.lti.sampling.zoh_with_delay` with the input ``delay``), the same chain runs in
    ``z`` (:func:`_design_q_discrete`): ``P = P_id,d P_n,d^-1``, eq. (12) with the weights
    discretized by ``weight_rule``, ``Q`` by the certified :func:`~dostudy.synthesis.hinfsyn.hinfsyn`
    (``method``, default ``"auto"``) and Theorem 1 checked in the unit circle.

    Parameters
    ----------
    P_id, P_n : control.TransferFunction or control.StateSpace
        Identified plant and nominal model (SISO); continuous-time, or both discrete-time with the
        same sample time.
    W1, W2 : control.TransferFunction or control.StateSpace or float
        Weights on ``w - u_Q`` and on ``u_Q`` (eq. 2, Table 2 for the HDD). In discrete time a
        continuous weight is discretized by ``weight_rule``; a discrete one must have the plant's
        ``dt``.
    cancel_rtol : float
        Pole-zero cancellation tolerance of :func:`~dostudy.synthesis.fictitious.fictitious_plant`.
    stable_q : {"prefer", "require", "ignore"}
        Whether Q itself must be stable (not only stabilizing). A Q-filter is implemented as
        a filter; near gamma_opt the singular HDD problem (D21 = 0) gives Q(inf) close to 1 and
        a spurious real pole that crosses infinity (+5.9e11 rad/s at 0.1 % suboptimality).
        ``"prefer"`` (default) asks the synthesis ladder for a stable Q and falls back to the
        unconstrained design when none is found (an unstable P may admit no stable
        stabilizing Q); ``"require"`` raises instead; ``"ignore"`` skips the constraint.
        In discrete time ``hinfsyn`` has no stable-Q ladder: ``"require"`` raises
        :class:`~dostudy.errors.VerificationError` for a Q with a pole ``|z| >= 1``, the other
        two only report it (:attr:`QDesign.q_stable`).
        An explicit ``require_stable_controller`` synthesis option overrides this.
    inverse_model : {"exact", "allpass", "realized"}
        Which inverse the fictitious plant is built with. ``"exact"`` (the paper, Section 2.3):
        ``P = P_id P_n^-1``. ``"allpass"`` (an extension): ``P = P_id * (A / (gain B_s B_bar))``,
        the all-pass based inverse of eq. (16) that the realized DO of eqs. (18)/(21) actually
        uses. For a non-minimum-phase ``P_n`` the two differ by the all-pass ``B_us/B_bar``:
        with ``"exact"`` Theorem 1 covers a loop that is not the one realized, and the realized
        loop can be unstable; with ``"allpass"`` Theorem 1 covers the realized loop (before the
        compensator of eq. 20). Identical for a minimum-phase ``P_n``. In discrete time the
        mirror is about the unit circle (:func:`~dostudy.models.classify.mirrored_model` of
        ``P_n,d``). A fractional ``delay`` makes ``P_n,d`` non-minimum phase (the paper's HDD at
        26.4 kHz and half a sample: a zero at ``z = -5.80``): ``"exact"`` is then refused (see
        ``allow_unstable_inverse``; allowed, the fictitious plant is unstable and the certified ``Q``
        is itself unstable, gamma about 1046); ``"allpass"`` mirrors the zero to ``-0.1725`` and
        gives gamma 3.126 with a stable ``Q`` - use it for fractional delays.
        ``"realized"`` (discrete time only): the all-pass based inverse *and* the delay
        ``z^-d`` (``d`` the relative degree of ``P_n,d`` in ``z``) that makes the realized DO
        causal, ``P = z^-d P_id,d (A / (gain B_s B_bar))``: exactly the loop that
        ``do_controller`` realizes without compensator (``C_DO P_id = Q/(1-Q) z^-d P_id
        A/(gain B_s B_bar)``), so Theorem 1 covers the realized DO loop itself. With
        ``"exact"``/``"allpass"`` the synthesis never sees that delay (it cancels in
        ``P_id,d P_n,d^-1``); on the HDD at 26.4 kHz with one sample of delay the realized loop
        then keeps only ``r1 = 0.011``.
    allow_unstable_inverse : bool
        ``False`` (default): ``inverse_model="exact"`` with a non-minimum-phase ``P_n`` raises
        :class:`~dostudy.errors.UnstableInverseError` (the exact inverse is unstable, the DO built on
        it is not internally stable, and Theorem 1 would cover a loop that is not the realized one).
        ``True`` designs it anyway, to study that gap (notebooks 03 and 06). Either way an unstable
        pole-zero pair of ``P_id P_n^-1`` is cancelled only when it is one shared root
        (:func:`~dostudy.synthesis.fictitious.factor_fictitious_plant`); :attr:`QDesign.cancellations`
        records every pair.
    dt : float, optional
        Sample time [s], ``> 0``, for continuous ``P_id``, ``P_n``: design in discrete time. For
        discrete models it may be omitted (or must equal theirs).
    delay : float
        Input delay [s], ``>= 0``, of the ZOH sampling of continuous models (whole and fractional
        samples; with a fractional delay ``P_n,d`` is non-minimum phase, see ``inverse_model``).
        Must be 0 for given discrete models (their delay is already in them).
    weight_rule : {"prewarped_tustin", "tustin", "matched"}
        Discretization of continuous weights (:func:`~dostudy.models.weights.discretize_weight`).
        Default: Tustin prewarped at each weight's bandwidth ``omega_B*`` (Table 2), plain Tustin if
        that is at or above Nyquist.
    weight_frequencies_hz : tuple of float, optional
        The prewarping frequencies [Hz] of ``(W1, W2)`` (and of ``sensor_noise`` as a third entry).
        ``None`` (or a ``None`` entry): read from the weight by
        :func:`~dostudy.models.weights.weight_bandwidth_hz` (the inverse of eq. 2: Table 2's
        omega_B*; a weight not of that form raises and needs its frequency here).
    method : {"auto", "riccati", "lmi"}, optional
        Continuous time: ``None`` or ``"lmi"`` (default) is the paper's LMI route
        (:func:`~dostudy.synthesis.lmi.hinfsyn_lmi` with the stable-Q ladder of ``stable_q``);
        ``"riccati"`` or ``"auto"`` take :func:`~dostudy.synthesis.hinfsyn.hinfsyn`, whose central
        Riccati controller at a level is unique, so its numbers are the same on every BLAS kernel and
        realization (the HDD study's choice, :attr:`~dostudy.studies.hdd.config.StudyConfig.q_method`);
        there ``stable_q="require"`` raises for an unstable Q, the other values only report it.
        Discrete time: the route of :func:`~dostudy.synthesis.hinfsyn.hinfsyn`; ``None`` means
        ``"auto"``: the sb10dd Riccati route (``P_id,d P_n,d^-1`` of ZOH models is bi-proper, so
        eq. 12 is regular and plain sb10dd applies; 0.12-0.18 s per call on the HDD at 20-100 kHz,
        certified), the LMI route (the paper's) only when it fails. ``"lmi"`` forces the LMI: on the
        HDD at 26.4 kHz gamma 2.9137 (+0.07 %) in about 3 s with ``suboptimality=1e-3``, about 45 s
        at its default ``1e-5`` (failed design solves).
    **synthesis_options
        Continuous time, LMI route: passed to :func:`~dostudy.synthesis.lmi.hinfsyn_lmi` (``suboptimality``,
        ``gamma``, ``max_controller_pole``, ...); ``design_objective`` defaults to
        :data:`PAPER_DESIGN_OBJECTIVE` (``"conditioning"``, the study's), not the ``"auto"`` of
        ``hinfsyn_lmi``: pass ``design_objective="auto"`` for plants like the NSS HDD model.
        Discrete time, and the continuous ``"riccati"``/``"auto"`` methods: keywords of
        :func:`~dostudy.synthesis.hinfsyn.hinfsyn` (``gamma``,
        ``suboptimality``, ``timeout``, ``lmi_options``, ...).

    Returns
    -------
    QDesign

    Raises
    ------
    NotSISOError, ImproperModelError, InvalidParameterError
        Bad models (see :func:`~dostudy.synthesis.fictitious.fictitious_plant`).
    UnstableInverseError
        ``inverse_model="exact"`` with a non-minimum-phase ``P_n`` (the message names
        ``inverse_model="allpass"``).
    NotStabilizableError, InfeasibleError, SolverInaccurateError, ReconstructionError
        From the synthesis; ``NotStabilizableError`` also before it, when ``P`` has an unstable
        pole with a zero within ``FRAGILE_PAIR_RTOL`` of it (a mode all but cancelled: see
        :func:`~dostudy.synthesis.fictitious.refuse_fragile_pairs`).
    VerificationError
        The synthesis result failed verification, or the loop of Theorem 1 is unstable.

    Examples
    --------
    The HDD problem of Section 4 (about a second):

    >>> from dostudy.models import hdd_models, table2_weights
    >>> from dostudy.synthesis.design import design_q
    >>> m = hdd_models()
    >>> W1, W2 = table2_weights()
    >>> qd = design_q(m.P_id, m.P_n, W1, W2)
    >>> round(float(qd.gamma), 2), qd.Q.nstates
    (3.09, 6)
    """
    if inverse_model not in INVERSE_MODEL_CHOICES:
        raise InvalidParameterError(
            f"inverse_model must be one of {INVERSE_MODEL_CHOICES}, got {inverse_model!r}"
        )
    if dt is None and not (is_discrete(P_id) or is_discrete(P_n)) and inverse_model == "realized":
        raise InvalidParameterError(
            "inverse_model='realized' is the discrete-time realization (the delay z^-d); give dt, "
            "or use 'allpass' in continuous time (the compensator of eq. 20 is chosen after Q)"
        )
    if dt is not None or is_discrete(P_id) or is_discrete(P_n):
        return _design_q_discrete(
            P_id, P_n, W1, W2, cancel_rtol=cancel_rtol, stable_q=stable_q, inverse_model=inverse_model,
            sensor_noise=sensor_noise, dt=dt, delay=delay, weight_rule=weight_rule,
            weight_frequencies_hz=weight_frequencies_hz, method=method,
            allow_unstable_inverse=allow_unstable_inverse, synthesis_options=synthesis_options,
        )
    if check_finite("delay", delay) != 0.0:
        raise InvalidParameterError(
            f"delay={delay!r} s needs a sample time: give dt [s] to design in discrete time "
            "(a continuous design has no input delay)"
        )
    if method is not None and method not in METHODS:
        raise InvalidParameterError(f"method must be None or one of {METHODS}, got {method!r}")
    if stable_q not in STABLE_Q_CHOICES:
        raise InvalidParameterError(f"stable_q must be one of {STABLE_Q_CHOICES}, got {stable_q!r}")
    if inverse_model == "exact" and not allow_unstable_inverse:
        refuse_unstable_inverse(P_n)
    nominal = mirrored_model(P_n) if inverse_model == "allpass" else P_n
    factored = factor_fictitious_plant(P_id, nominal, cancel_rtol=cancel_rtol)
    P = factored.P
    refuse_fragile_pairs(P)
    G = generalized_plant(P, W1, W2)
    G_design = G if sensor_noise is None else generalized_plant(P, W1, W2, Wn=sensor_noise)
    if method in (None, "lmi"):
        # the paper's route (eq. 13) with the stable-Q ladder of the LMI synthesis
        res = _synthesize_q(G_design, stable_q, synthesis_options)
        Q, Q_shifted, gamma = res.K, res.K_shifted, res.gamma
    else:
        # the certified entry point: the central (Riccati) controller, unique for a given plant and
        # level, so its numbers do not depend on the BLAS kernel or the realization (an LMI point is
        # one of many feasible ones and does)
        res = hinfsyn(G_design, method=method, **synthesis_options)
        Q, gamma = res.K, res.verified_gamma
        Q_shifted = _shifted(Q)
        if stable_q == "require" and not (Q.nstates == 0 or spectral_abscissa(np.asarray(Q.A, float)) < 0):
            raise VerificationError(
                f"stable_q='require': the {res.route} route's Q has a pole with real part "
                f"{spectral_abscissa(np.asarray(Q.A, float)):.3g} rad/s >= 0; the Riccati routes have no "
                "stable-Q constraint - use method='lmi' (its stable-Q ladder) or a larger suboptimality"
            )
    # the paper's objective, rebuilt on eq. (12) itself (not the synthesis's own report)
    objective_gamma = float(hinf_norm(G.lft(Q)))
    th = theorem1_check(P, Q)
    if not th.stable:
        raise VerificationError(
            "Theorem 1 check failed: the loop of P and Q has a pole with real part "
            f"{th.spectral_abscissa:.3g} rad/s; this contradicts the synthesis certificate - report it, "
            "and try a larger suboptimality"
        )
    return QDesign(
        Q=Q,
        Q_shifted=Q_shifted,
        gamma=gamma,
        fictitious_plant=P,
        plant=G_design,
        synthesis=res,
        theorem1=th,
        objective_gamma=objective_gamma,
        sensor_noise=sensor_noise,
        inverse_model=inverse_model,
        cancellations=factored.cancellations,
    )


def _timebase_of(P) -> float:
    """``0.0`` for a continuous model, else its sample time [s]."""
    return sample_time(P) if is_discrete(P) else 0.0


def _discrete_models(P_id, P_n, dt, delay):
    """``(P_id,d, P_n,d, dt, delay)``: given discrete models, or continuous ones sampled by ZOH."""
    delay = check_finite("delay", delay)
    if delay < 0.0:
        raise InvalidParameterError(f"delay must be >= 0 s (a causal input delay), got {delay!r}")
    if dt is not None:
        dt = check_positive("dt", dt)
    t_id, t_n = _timebase_of(P_id), _timebase_of(P_n)
    if (t_id > 0) != (t_n > 0) or (t_id > 0 and t_id != t_n):
        raise InvalidParameterError(
            f"P_id has dt={t_id!r} s and P_n has dt={t_n!r} s (0: continuous): give both continuous "
            "(with dt) or both discrete with the same sample time"
        )
    if t_id > 0:
        if dt is not None and dt != t_id:
            raise InvalidParameterError(
                f"dt={dt!r} s differs from the models' sample time {t_id!r} s: omit dt for discrete models"
            )
        if delay != 0.0:
            raise InvalidParameterError(
                f"delay={delay!r} s with discrete models: their delay is already in them; give the "
                "continuous models with dt and delay instead"
            )
        return P_id, P_n, t_id, 0.0
    return zoh_with_delay(P_id, dt, delay), zoh_with_delay(P_n, dt, delay), dt, delay


def _discrete_weight(name, W, dt, f_hz, rule):
    if is_discrete(W):
        return W  # generalized_plant checks its time base
    try:
        return discretize_weight(W, dt, f_hz, rule=rule)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{name}: {exc}") from exc


def _design_q_discrete(P_id, P_n, W1, W2, *, cancel_rtol, stable_q, inverse_model, sensor_noise, dt,
                       delay, weight_rule, weight_frequencies_hz, method, allow_unstable_inverse,
                       synthesis_options) -> QDesign:
    """:func:`design_q` in discrete time (the models, weights and synthesis in ``z``)."""
    if weight_rule not in WEIGHT_RULES:
        raise InvalidParameterError(f"weight_rule must be one of {WEIGHT_RULES}, got {weight_rule!r}")
    method = "auto" if method is None else method
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    if stable_q not in STABLE_Q_CHOICES:
        raise InvalidParameterError(f"stable_q must be one of {STABLE_Q_CHOICES}, got {stable_q!r}")
    freqs = (None, None, None) if weight_frequencies_hz is None else tuple(weight_frequencies_hz)
    if len(freqs) not in (2, 3):
        raise InvalidParameterError(
            f"weight_frequencies_hz must hold 2 or 3 frequencies [Hz] (W1, W2[, Wn]), got {len(freqs)}"
        )
    freqs = freqs + (None,) * (3 - len(freqs))
    Pid_d, Pn_d, dt, delay = _discrete_models(P_id, P_n, dt, delay)
    if inverse_model == "exact" and not allow_unstable_inverse:
        refuse_unstable_inverse(Pn_d)
    if inverse_model == "realized":
        # the causality delay of the realized DO, z^-d, belongs to the loop Q must stabilize
        P, cancellations = _realized_plant(Pid_d, Pn_d, dt, cancel_rtol)
    else:
        nominal = Pn_d if inverse_model == "exact" else mirrored_model(Pn_d)
        factored = factor_fictitious_plant(Pid_d, nominal, cancel_rtol=cancel_rtol)
        P, cancellations = factored.P, factored.cancellations
    refuse_fragile_pairs(P)
    W1d = _discrete_weight("W1", W1, dt, freqs[0], weight_rule)
    W2d = _discrete_weight("W2", W2, dt, freqs[1], weight_rule)
    Wnd = None if sensor_noise is None else _discrete_weight("sensor_noise", sensor_noise, dt, freqs[2],
                                                                weight_rule)
    G = generalized_plant(P, W1d, W2d)
    G_design = G if Wnd is None else generalized_plant(P, W1d, W2d, Wn=Wnd)
    res: SynthesisResult = hinfsyn(G_design, method=method, **synthesis_options)
    Q = res.K
    objective_gamma = float(hinf_norm(G.lft(Q)))
    th = theorem1_check(P, Q)
    if not th.stable:
        raise VerificationError(
            "Theorem 1 check failed in the unit circle: the loop of P and Q has a pole of modulus "
            f"{th.spectral_radius:.6g} >= 1; this contradicts the synthesis certificate - report it, "
            "and try another method or a suboptimality"
        )
    design = QDesign(
        Q=Q, Q_shifted=_shifted(Q), gamma=res.verified_gamma, fictitious_plant=P, plant=G_design,
        synthesis=res, theorem1=th, objective_gamma=objective_gamma, sensor_noise=Wnd, dt=dt,
        delay=delay, weight_rule=weight_rule, weights=(W1d, W2d), inverse_model=inverse_model,
        cancellations=cancellations,
    )
    if stable_q == "require" and not design.q_stable:
        rho = spectral_radius(np.asarray(Q.A, dtype=float))
        raise VerificationError(
            f"stable_q='require': the discrete Q has a pole of modulus {rho:.6g} >= 1; the discrete "
            "route has no stable-Q constraint - try method='lmi' with "
            "lmi_options=LmiOptions(require_stable_controller=True), or a suboptimality"
        )
    return design


def _shift(n: int, dt: float) -> control.StateSpace:
    """``z^-n`` as a state space (a chain of ``n`` unit delays)."""
    return control.ss(np.eye(n, k=-1), np.eye(n, 1), np.eye(1, n, k=n - 1), [[0.0]], dt)


def _realized_plant(Pid_d, Pn_d, dt, cancel_rtol):
    """``z^-d P_id,d A/(gain B_s B_bar)``, the fictitious plant of ``inverse_model="realized"``.

    The all-pass route's fictitious plant followed by the chain of ``d`` unit delays: the delay
    is appended to a plant whose cancellations are already done, so no pole-zero pair at the
    origin is left for the synthesis (putting the delay first left one, and the Riccati rank
    test on the unit circle failed).
    """
    factored = factor_fictitious_plant(Pid_d, mirrored_model(Pn_d), cancel_rtol=cancel_rtol)
    P = factored.P
    d = classify(Pn_d).relative_degree
    return (control.series(P, _shift(d, dt)) if d > 0 else P), factored.cancellations


def _shifted(Q: control.StateSpace) -> control.StateSpace | None:
    """``Q / (1 - Q)`` (:func:`~.loop_shift.shifted_q`; ``None`` when ``Q/(1 - Q)`` is ill posed)."""
    try:
        return shifted_q(Q)
    except IllPosedError:
        return None

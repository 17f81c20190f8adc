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

from ..errors import InvalidParameterError, VerificationError
from ..lti.discrete import equivalent_abscissa, is_schur, sample_time, spectral_radius
from ..lti.hinfnorm import hinf_norm, spectral_abscissa
from ..lti.realize import cascade_realization
from ..models.classify import mirrored_model
from .lmi import HinfSynResult, hinfsyn_lmi, make_options
from .plant import CANCEL_RTOL, GeneralizedPlant, fictitious_plant, generalized_plant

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
    Q_shifted : control.StateSpace
        ``Q / (1 - Q)``: the loop-shifted controller (``D22 = 1 - D_p``; for a strictly
        proper ``P`` exactly the DO factor of eq. 14).
    gamma : float
        Verified H-infinity norm of the weighted closed loop (eq. 12 with ``Q``).
    fictitious_plant : control.StateSpace
        ``P = P_id P_n^-1`` (minimal).
    plant : GeneralizedPlant
        The plant ``Q`` was synthesized on: eq. (12), or eq. (12) with the sensor-noise
        input when ``sensor_noise`` is given (``gamma`` is the norm of its closed loop).
    synthesis : HinfSynResult
        The LMI synthesis result (``gamma_opt``, times, conditioning, ...).
    theorem1 : Theorem1Check
        Stability of the loop between ``P`` and ``Q``.
    objective_gamma : float
        ``||[W1 E; W2 U]||_inf`` of eq. (12) with this ``Q``, recomputed on the paper's
        plant (the ``w`` channel only) independently of the synthesis.  Equal to ``gamma``
        up to verification tolerance for the paper's design; with a sensor-noise weight
        ``gamma`` bounds the augmented problem and ``objective_gamma`` is what the noise
        awareness costs in the paper's objective.
    sensor_noise : control.TransferFunction or None
        The sensor-noise weight ``Wn`` the Q was designed with (``None``: eq. 12).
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

    @property
    def stable_q_fallback(self) -> bool:
        """``True`` when the stable-Q preference fell back to the unconstrained design."""
        return bool(self.synthesis.diagnostics.stable_q_fallback)


def _is_discrete(P) -> bool:
    return isinstance(P, (control.StateSpace, control.TransferFunction)) and P.dt not in (0, None)


def _unit_weight_plant(P) -> GeneralizedPlant:
    # eq. (12) with W1 = W2 = 1: z1 = w - u_Q, z2 = -u_Q, states of P only
    if _is_discrete(P):  # a discrete StateSpace as given, a discrete transfer function as a cascade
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
    if _is_discrete(P):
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
    options = make_options(overrides.pop("options", None), **overrides)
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


INVERSE_MODEL_CHOICES = ("exact", "allpass")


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
    **synthesis_options,
) -> QDesign:
    """Design the all-stabilizing Q filter of Kim & Suh (2020) for ``P = P_id P_n^-1``.

    Parameters
    ----------
    P_id, P_n : control.TransferFunction or control.StateSpace
        Identified plant and nominal model (SISO, continuous-time).
    W1, W2 : control.TransferFunction or control.StateSpace or float
        Weights on ``w - u_Q`` and on ``u_Q`` (eq. 2, Table 2 for the HDD).
    cancel_rtol : float
        Pole-zero cancellation tolerance of :func:`~dostudy.synthesis.plant.fictitious_plant`.
    stable_q : {"prefer", "require", "ignore"}
        Whether Q itself must be stable (not only stabilizing). A Q-filter is implemented as
        a filter; near gamma_opt the singular HDD problem (D21 = 0) gives Q(inf) close to 1 and
        a spurious real pole that crosses infinity (+5.9e11 rad/s at 0.1 % suboptimality).
        ``"prefer"`` (default) asks the synthesis ladder for a stable Q and falls back to the
        unconstrained design when none is found (an unstable P may admit no stable
        stabilizing Q); ``"require"`` raises instead; ``"ignore"`` skips the constraint.
        An explicit ``require_stable_controller`` synthesis option overrides this.
    inverse_model : {"exact", "allpass"}
        Which inverse the fictitious plant is built with. ``"exact"`` (the paper, Section 2.3):
        ``P = P_id P_n^-1``. ``"allpass"`` (an extension): ``P = P_id * (A / (gain B_s B_bar))``,
        the all-pass based inverse of eq. (16) that the realized DO of eqs. (18)/(21) actually
        uses. For a non-minimum-phase ``P_n`` the two differ by the all-pass ``B_us/B_bar``:
        with ``"exact"`` Theorem 1 covers a loop that is not the one realized, and the realized
        loop can be unstable; with ``"allpass"`` Theorem 1 covers the realized loop (before the
        compensator of eq. 20). Identical for a minimum-phase ``P_n``.
    **synthesis_options
        Passed to :func:`~dostudy.synthesis.lmi.hinfsyn_lmi` (``suboptimality``,
        ``gamma``, ``max_controller_pole``, ...).

    Returns
    -------
    QDesign

    Raises
    ------
    NotSISOError, ImproperModelError, InvalidParameterError
        Bad models (see :func:`~dostudy.synthesis.plant.fictitious_plant`).
    NotStabilizableError, InfeasibleError, SolverInaccurateError, ReconstructionError
        From the synthesis.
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
    nominal = mirrored_model(P_n) if inverse_model == "allpass" else P_n
    P = fictitious_plant(P_id, nominal, cancel_rtol=cancel_rtol)
    G = generalized_plant(P, W1, W2)
    G_design = G if sensor_noise is None else generalized_plant(P, W1, W2, Wn=sensor_noise)
    res = _synthesize_q(G_design, stable_q, synthesis_options)
    Q = res.K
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
        Q_shifted=res.K_shifted,
        gamma=res.gamma,
        fictitious_plant=P,
        plant=G_design,
        synthesis=res,
        theorem1=th,
        objective_gamma=objective_gamma,
        sensor_noise=sensor_noise,
    )

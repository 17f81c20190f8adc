"""The design level of the study's Q: how close to ``gamma_opt``, and with which sensor-noise weight.

The paper's problem (eq. 12) leaves ``Q`` free wherever the fictitious plant ``P`` is small:
at high frequency ``E -> 1`` and ``U -> 0`` whatever ``Q`` does.  Near ``gamma_opt`` the
synthesis uses that freedom: the paper-level HDD design has ``Q(inf) = -1.88``, a pole at
GHz and a ``C_DO`` whose gain still rises at 1 MHz.  Such a Q cannot be implemented.  The
study therefore chooses its default design level by a stated rule (:func:`realizability`,
thresholds in :class:`~.config.StudyConfig`):

1. ``Q`` is stable and rolls off: ``|Q(j 2 pi f)| <= q_rolloff_max_db`` for every ``f`` from
   ``q_rolloff_hz`` (1 MHz) to 1000 times that;
2. ``C_DO`` adds at most ``cdo_excess_max_db`` (60 dB) to the outer controller's gain on the
   band ``cdo_excess_band_hz`` (100 kHz .. 1 MHz), and does not rise above 1 MHz.

The levels tried are the paper's problem and then the noise-aware problem
(:func:`~dostudy.models.weights.sensor_noise_weight`) with the gains of
``noise_weight_gains`` in increasing order; the first level that passes is the default.  The
cost is read in the paper's own objective, ``objective_gamma`` of eq. (12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...lti.freqresp import freqresp
from ...models.weights import sensor_noise_weight
from .config import CONFIG

__all__ = [
    "Realizability",
    "realizability",
    "q_rule_reasons",
    "noise_weight",
    "DESIGN_LEVEL_PAPER",
    "SensorNoiseResponse",
    "sensor_noise_response",
]

#: The noise gain that stands for the paper's problem (no sensor-noise channel).
DESIGN_LEVEL_PAPER = 0.0


def noise_weight(gain: float):
    """The study's sensor-noise weight at level ``gain`` (``None`` for the paper's level 0)."""
    if gain == DESIGN_LEVEL_PAPER:
        return None
    return sensor_noise_weight(gain, CONFIG.noise_weight_corner_hz, CONFIG.noise_weight_hf_ratio)


def _db(x) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(x), 1e-300))


@dataclass(frozen=True)
class Realizability:
    """What a designed Q and its DO would ask of an implementation, and the rule's verdict.

    Attributes
    ----------
    noise_gain : float
        Level of the sensor-noise weight (0: the paper's eq. 12).
    gamma, objective_gamma : float
        Synthesis norm and the paper's objective of eq. (12) with this Q (recomputed).
    q_order : int
    q_stable : bool
    q_inf : float
        ``Q(j inf)`` (the direct feedthrough) [-].
    q_fastest_pole_hz : float
        Largest pole modulus of ``Q`` / ``2 pi`` [Hz].
    q_hf_gain_db : float
        ``max |Q|`` from ``q_rolloff_hz`` to ``1000 q_rolloff_hz`` [dB].
    cdo_fastest_pole_hz : float
        Largest pole modulus of ``C_DO`` / ``2 pi`` [Hz].
    cdo_gain_100khz_db, cdo_gain_1mhz_db : float
        ``|C_DO|`` at 100 kHz and 1 MHz [dB re 1 A/rad].
    cdo_excess_db : float
        ``max |C_DO| / |C|`` on ``cdo_excess_band_hz`` [dB].
    cdo_rise_db : float
        ``max |C_DO|`` above 1 MHz (to 1 GHz) minus ``|C_DO(1 MHz)|`` [dB] (> 0: still rising).
    passes : bool
        The rule of the module docstring holds.
    reasons : tuple of str
        The parts of the rule that fail (empty when ``passes``).
    """

    noise_gain: float
    gamma: float
    objective_gamma: float
    q_order: int
    q_stable: bool
    q_inf: float
    q_fastest_pole_hz: float
    q_hf_gain_db: float
    cdo_fastest_pole_hz: float
    cdo_gain_100khz_db: float
    cdo_gain_1mhz_db: float
    cdo_excess_db: float
    cdo_rise_db: float
    passes: bool
    reasons: tuple[str, ...]


def _q_rule(Q) -> tuple[bool, float, list[str]]:
    q_poles = np.asarray(Q.poles())
    q_stable = bool(q_poles.size == 0 or np.max(q_poles.real) < 0)
    f_hi = np.logspace(math.log10(CONFIG.q_rolloff_hz), math.log10(CONFIG.q_rolloff_hz) + 3.0, 121)
    q_hf = float(np.max(_db(freqresp(Q, 2 * math.pi * f_hi))))
    reasons = []
    if not q_stable:
        reasons.append("Q is unstable")
    if q_hf > CONFIG.q_rolloff_max_db:
        reasons.append(
            f"|Q| = {q_hf:.1f} dB above {CONFIG.q_rolloff_hz / 1e6:g} MHz "
            f"(rule: <= {CONFIG.q_rolloff_max_db:g} dB)"
        )
    return q_stable, q_hf, reasons


def q_rule_reasons(Q) -> tuple[str, ...]:
    """Part 1 of the rule (Q stable and rolling off) alone: the parts that fail (empty: passes).

    Cheap (no compensator is needed), so the ladder of :func:`~.pipeline.realizable_level`
    realizes a DO only for the levels that pass it.
    """
    return tuple(_q_rule(Q)[2])


def realizability(q_design, do, C, *, noise_gain: float = DESIGN_LEVEL_PAPER) -> Realizability:
    """Evaluate the realizability rule for a Q design, its DO and the outer controller.

    Parameters
    ----------
    q_design : dostudy.synthesis.design.QDesign
    do : dostudy.do.observer.DisturbanceObserver
        The DO realized from ``q_design`` (its ``C_DO`` is judged).
    C : LTI
        The outer controller (``u_C = -C y``) the DO's gain is compared with.
    noise_gain : float
        The level ``q_design`` was made at (recorded only).

    Returns
    -------
    Realizability
    """
    Q = q_design.Q
    q_poles = np.asarray(Q.poles())
    q_stable, q_hf, reasons = _q_rule(Q)
    lo, hi = CONFIG.cdo_excess_band_hz
    f_band = np.logspace(math.log10(lo), math.log10(hi), 101)
    cdo = _db(freqresp(do.C_DO, 2 * math.pi * f_band))
    excess = float(np.max(cdo - _db(freqresp(C, 2 * math.pi * f_band))))
    f_above = np.logspace(6.0, 9.0, 121)
    cdo_above = _db(freqresp(do.C_DO, 2 * math.pi * f_above))
    rise = float(np.max(cdo_above) - cdo_above[0])
    cdo_poles = np.asarray(do.C_DO.poles())
    if excess > CONFIG.cdo_excess_max_db:
        reasons.append(f"C_DO exceeds C by {excess:.1f} dB on {lo / 1e3:g}-{hi / 1e3:g} kHz "
                       f"(rule: <= {CONFIG.cdo_excess_max_db:g} dB)")
    if rise > 0.5:  # 0.5 dB: grid ripple, not a rising gain
        reasons.append(f"|C_DO| still rises above 1 MHz (+{rise:.1f} dB)")
    return Realizability(
        noise_gain=float(noise_gain),
        gamma=float(q_design.gamma),
        objective_gamma=float(q_design.objective_gamma),
        q_order=int(Q.nstates),
        q_stable=q_stable,
        q_inf=float(np.squeeze(Q.D)),
        q_fastest_pole_hz=float(np.max(np.abs(q_poles)) / (2 * math.pi)) if q_poles.size else 0.0,
        q_hf_gain_db=q_hf,
        cdo_fastest_pole_hz=float(np.max(np.abs(cdo_poles)) / (2 * math.pi)) if cdo_poles.size else 0.0,
        cdo_gain_100khz_db=float(_db(freqresp(do.C_DO, 2 * math.pi * 1e5))),
        cdo_gain_1mhz_db=float(_db(freqresp(do.C_DO, 2 * math.pi * 1e6))),
        cdo_excess_db=excess,
        cdo_rise_db=rise,
        passes=not reasons,
        reasons=tuple(reasons),
    )


@dataclass(frozen=True)
class SensorNoiseResponse:
    """How a servo loop passes position-sensor noise ``n`` (added to the measured ``y``).

    With ``u = -C_tot (y + n)`` the true position is ``y = -T n`` and the plant input
    ``u = -(T / P_id) n``, ``T = L / (1 + L)`` of the total loop ``L``.

    Attributes
    ----------
    position_rms : float
        ``sqrt(int |T(j 2 pi f)|^2 df)`` from 1 Hz to 1 MHz: the RMS position error per unit
        one-sided noise density [rad per rad/sqrt(Hz)].
    t_peak_db : float
        ``max |T|`` [dB].
    current_peak_db, current_peak_hz : float
        ``max |u / n|`` from 10 kHz to 1 MHz [dB re 1 A/rad] and where [Hz].
    current_rms : float
        ``sqrt(int |u/n|^2 df)`` from 1 Hz to 1 MHz [A per rad/sqrt(Hz)].
    """

    position_rms: float
    t_peak_db: float
    current_peak_db: float
    current_peak_hz: float
    current_rms: float


def sensor_noise_response(loop, P_id) -> SensorNoiseResponse:
    """:class:`SensorNoiseResponse` of a :class:`~dostudy.servo.loop.ServoLoop` on the plant ``P_id``."""
    f = np.logspace(0.0, 6.0, 3001)
    w = 2 * math.pi * f
    L = freqresp(loop.L_total, w)
    T = L / (1.0 + L)
    U = T / freqresp(P_id, w)
    hf = f >= 1.0e4
    k = int(np.argmax(np.abs(U[hf])))
    return SensorNoiseResponse(
        position_rms=float(np.sqrt(np.trapezoid(np.abs(T) ** 2, f))),
        t_peak_db=float(np.max(_db(T))),
        current_peak_db=float(_db(U[hf][k])),
        current_peak_hz=float(f[hf][k]),
        current_rms=float(np.sqrt(np.trapezoid(np.abs(U) ** 2, f))),
    )

"""Classical margins of the lifted NSS loop on the unit circle at ``Ts`` (benchmark sec. 5).

The benchmark's loop is discrete, ``L(z) = K_s(z) G(z)`` at ``Ts`` (:class:`~.loop.CaseLoop`).
Its margins come from the package's one margin engine, :func:`dostudy.lti.margins.loop_margins`,
which judges a discrete loop exactly on ``z = exp(j w Ts)`` through the bilinear map; its
sensitivity peak is the H-infinity norm of the discrete ``S = 1/(1 + L)``
(:func:`dostudy.lti.hinf_norm`).  This module only builds the open loop of a case as a
``control.StateSpace`` (:func:`open_loop_model`) and reads the engine's results into the
benchmark's terms (:class:`DiscreteMargins`, frequencies in [Hz]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ...lti import hinf_norm, loop_margins
from .loop import CaseLoop

__all__ = ["DiscreteMargins", "discrete_margins", "open_loop_model", "sensitivity_model"]


@dataclass(frozen=True)
class DiscreteMargins:
    """Classical margins of a discrete open loop ``L`` on the unit circle (negative feedback).

    Attributes
    ----------
    crossover_hz : float
        Lowest frequency where ``|L|`` falls through 1 [Hz] (nan if none).
    phase_margin_deg : float
        Smallest ``180 - |angle L|`` over every gain crossover [deg] (inf if none).
    gain_margin_db : float
        Upper gain margin: smallest ``-20 log10 |L|`` over the phase crossovers (``L`` real and
        negative) with ``|L| < 1``, the Nyquist frequency included [dB] (inf if none).
    lower_gain_margin_db : float
        Largest ``-20 log10 |L|`` over the phase crossovers with ``|L| > 1`` [dB]: the gain
        reduction that destabilizes (negative; ``-inf`` if none).
    sensitivity_peak_db : float
        ``max |1/(1 + L)|`` on the unit circle [dB].
    sensitivity_peak_hz : float
        Where it is attained [Hz].
    phase_margin_hz, gain_margin_hz : float
        Where the phase margin and the upper gain margin are attained [Hz] (nan if none).
    """

    crossover_hz: float
    phase_margin_deg: float
    gain_margin_db: float
    lower_gain_margin_db: float
    sensitivity_peak_db: float
    sensitivity_peak_hz: float
    phase_margin_hz: float = math.nan
    gain_margin_hz: float = math.nan


def open_loop_model(case: CaseLoop) -> control.StateSpace:
    """``L = K_s G`` of one case as a discrete ``control.StateSpace`` at ``Ts`` [-].

    ``G`` is the lifted path from the held ``u_s`` [A] to ``y`` [track] (input 0 of
    :attr:`~.loop.CaseLoop.lifted`), ``K_s`` the slow controller; state ``[x_G; x_K]``.
    """
    G, K = case.lifted, case.slow_controller
    ng, nk = G.n, K.n
    bg, dg = G.B[:, :1], G.D[:, :1]
    A = np.block([[G.A, bg @ K.C], [np.zeros((nk, ng)), K.A]])
    B = np.vstack([bg @ K.D, K.B])
    C = np.hstack([G.C, dg @ K.C])
    D = dg @ K.D
    return control.ss(A, B, C, D, case.sample_time)


def sensitivity_model(case: CaseLoop) -> control.StateSpace:
    """``S = 1/(1 + L)`` of one case (output disturbance -> PES) at ``Ts`` [-].

    Its state matrix is that of :attr:`~.loop.CaseLoop.closed_loop` up to the state order, so
    it is stable exactly when the case is.
    """
    return control.feedback(control.ss([], [], [], [[1.0]], case.sample_time), open_loop_model(case))


def discrete_margins(case: CaseLoop) -> DiscreteMargins:
    """Margins and sensitivity peak of ``L = K_s G`` of one case at ``Ts`` (unit circle).

    Method: :func:`dostudy.lti.loop_margins` of :func:`open_loop_model` (every crossing on the
    engine's adaptive grid, refined).  ``z = -1`` (the Nyquist frequency, where the bilinear
    map sends the frequency to infinity) counts as a phase crossover when ``L(-1) < 0``.  The
    sensitivity peak is the H-infinity norm of :func:`sensitivity_model` when the case is
    stable; for an unstable case (infinite norm) the peak of ``|S|`` on the circle is read
    from the engine's modulus margin, ``1 / min |1 + L|``.
    """
    L = open_loop_model(case)
    ts = case.sample_time
    m = loop_margins(L)
    hz = 1.0 / (2.0 * math.pi)
    gains = [float(g) for g in m.gain_margins]  # 1/|L| at each phase crossover
    where = [float(w) * hz for w in m.w_phase_crossings]
    l_nyq = _value_at_nyquist(L)
    if l_nyq < 0.0 and not any(math.isclose(f, 0.5 / ts, rel_tol=1e-9) for f in where):
        gains.append(1.0 / abs(l_nyq))
        where.append(0.5 / ts)
    upper = [(20.0 * math.log10(g), f) for g, f in zip(gains, where, strict=True) if g > 1.0]
    lower = [20.0 * math.log10(g) for g in gains if g < 1.0]
    if case.stable:
        peak, w_peak = hinf_norm(sensitivity_model(case), return_frequency=True)
    else:
        peak, w_peak = 1.0 / m.modulus_margin, m.w_modulus
    return DiscreteMargins(
        crossover_hz=float(m.crossover_w * hz) if math.isfinite(m.crossover_w) else math.nan,
        phase_margin_deg=float(m.pm_deg),
        gain_margin_db=float(min(upper)[0]) if upper else math.inf,
        lower_gain_margin_db=float(max(lower)) if lower else -math.inf,
        sensitivity_peak_db=float(20.0 * math.log10(peak)),
        sensitivity_peak_hz=float(w_peak * hz),
        phase_margin_hz=float(m.w_pm * hz),
        gain_margin_hz=float(min(upper)[1]) if upper else math.nan,
    )


def _value_at_nyquist(L: control.StateSpace) -> float:
    """``L(-1) = C (-I - A)^-1 B + D`` by one linear solve (real for a real model) [-]."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (L.A, L.B, L.C, L.D))
    return float((C @ np.linalg.solve(-np.eye(A.shape[0]) - A, B) + D)[0, 0])

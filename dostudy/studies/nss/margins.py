"""Classical margins of the lifted NSS loop on the unit circle at ``Ts`` (facts sheet sec. 5).

:mod:`dostudy.lti.margins` judges continuous loops on the imaginary axis; the benchmark's loop is
discrete (``L(z) = K_s(z) G(z)`` at ``Ts``, :class:`~.loop.CaseLoop`), so its margins are found
here on ``z = exp(j 2 pi f Ts)``, ``0 < f <= 1/(2 Ts)``, by the method of
:func:`discrete_margins`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from .loop import CaseLoop

__all__ = ["DiscreteMargins", "discrete_margins"]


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
        ``max |1/(1 + L)|`` [dB].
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


def _grid_hz(poles: np.ndarray, ts: float, n_linear: int) -> np.ndarray:
    """Dense grid on ``(0, f_Nyquist]`` [Hz]: log below 200 Hz, linear above, clustered at resonances."""
    f_nyq = 0.5 / ts
    parts = [np.geomspace(0.5, 200.0, 400), np.linspace(f_nyq / n_linear, f_nyq, n_linear)]
    mag = np.abs(poles)
    for p in poles[(mag > 0.5) & (mag < 1.0) & (poles.imag > 0)]:
        # a lightly damped pole: half-power half-width ~ -ln|p| / (2 pi Ts) [Hz]
        f0, bw = np.angle(p) / (2 * math.pi * ts), -math.log(abs(p)) / (2 * math.pi * ts)
        parts.append(f0 + bw * np.linspace(-6.0, 6.0, 49))
    f = np.unique(np.concatenate(parts))
    return f[(f > 0) & (f <= f_nyq)]


def discrete_margins(case: CaseLoop, *, n_linear: int = 8000) -> DiscreteMargins:
    """Margins and sensitivity peak of ``L = K_s G`` of one case at ``Ts`` (unit circle).

    Method: ``L(e^{j 2 pi f Ts})`` on a dense grid (log-spaced 0.5-200 Hz, ``n_linear`` linear
    points up to the Nyquist frequency, and 49 points across +-6 half-widths of every lightly
    damped pole of ``L``); every sign change of ``log|L|`` (gain crossover) and of ``Im L`` with
    ``Re L < 0`` (phase crossover) is refined with :func:`scipy.optimize.brentq` on the exact
    response, the sensitivity peak with a bounded scalar maximization between the grid
    neighbours of the largest grid value.  ``z = -1`` (Nyquist) counts as a phase crossover when
    ``L(-1) < 0``.
    """
    ts = case.sample_time
    poles = np.concatenate([np.linalg.eigvals(case.lifted.A), np.linalg.eigvals(case.slow_controller.A)])
    f = _grid_hz(poles, ts, n_linear)

    def L(fr):
        return case.open_loop(np.exp(2j * math.pi * np.atleast_1d(fr) * ts))

    h = L(f)
    mag = np.abs(h)
    logmag = np.log(mag)
    gain_cross = _roots(lambda x: math.log(abs(L(x)[0])), f, logmag)
    down = [fc for fc in gain_cross if abs(L(fc * (1 + 1e-7))[0]) < 1.0]
    pm = [180.0 - abs(math.degrees(np.angle(L(fc)[0]))) for fc in gain_cross]
    phase_cross = [fc for fc in _roots(lambda x: L(x)[0].imag, f, h.imag) if L(fc)[0].real < 0]
    gains = [abs(L(fc)[0]) for fc in phase_cross]
    if h[-1].real < 0 and f[-1] == 0.5 / ts:
        gains.append(abs(h[-1]))
        phase_cross.append(float(f[-1]))
    upper = [(-20 * math.log10(gm), fc) for gm, fc in zip(gains, phase_cross, strict=True) if gm < 1.0]
    lower = [-20 * math.log10(gm) for gm in gains if gm > 1.0]
    i_pm = int(np.argmin(pm)) if pm else -1
    sens = 1.0 / np.abs(1.0 + h)
    i = int(np.argmax(sens))
    lo, hi = f[max(i - 1, 0)], f[min(i + 1, f.size - 1)]
    res = optimize.minimize_scalar(lambda x: -1.0 / abs(1.0 + L(x)[0]), bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-6 * max(lo, 1.0)})
    s_pk, f_pk = (-res.fun, res.x) if -res.fun > sens[i] else (sens[i], f[i])
    return DiscreteMargins(
        crossover_hz=float(min(down)) if down else math.nan,
        phase_margin_deg=float(pm[i_pm]) if pm else math.inf,
        gain_margin_db=float(min(upper)[0]) if upper else math.inf,
        lower_gain_margin_db=float(max(lower)) if lower else -math.inf,
        sensitivity_peak_db=float(20 * math.log10(s_pk)),
        sensitivity_peak_hz=float(f_pk),
        phase_margin_hz=float(gain_cross[i_pm]) if pm else math.nan,
        gain_margin_hz=float(min(upper)[1]) if upper else math.nan,
    )


def _roots(fun, x: np.ndarray, vals: np.ndarray) -> list[float]:
    """Refined sign changes of ``fun`` between grid neighbours (``vals = fun(x)`` on the grid)."""
    out = []
    for i in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]:
        fa, fb = fun(x[i]), fun(x[i + 1])
        if fa == 0.0 or fb == 0.0:
            out.append(float(x[i] if fa == 0.0 else x[i + 1]))
        elif fa * fb < 0:
            out.append(optimize.brentq(fun, x[i], x[i + 1], xtol=1e-9))
        else:
            # the vectorized and the scalar evaluation disagree in sign at a root on the grid
            # point itself (rounding): the linear interpolation of the grid values is as exact
            out.append(float(x[i] - vals[i] * (x[i + 1] - x[i]) / (vals[i + 1] - vals[i])))
    return out

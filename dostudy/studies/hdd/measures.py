"""The measures of the HDD study, in [Hz]: margins, frequency responses, improvement bands, the
stationary PES variance.

They take systems and return numbers; none builds a design, so the pipeline, the baseline search,
the realizability rule and the analyses all build on this module and it on none of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate, optimize

from ... import simulation
from ...errors import InvalidParameterError
from ...lti.balance import diagonal_balance
from ...lti.convert import as_ss
from ...lti.freqresp import freqresp
from ...lti.margins import loop_margins
from ...lti.sections import unit_circle_response
from ...lti.variance import output_variance, white_noise_variance
from ...validation import check_positive
from .config import CONFIG

__all__ = [
    "MarginsHz",
    "margins_hz",
    "response_hz",
    "frequency_grid",
    "improvement_bands",
    "band_covering",
    "analytic_variance",
    "stationary_variance",
    "UNSTABLE_METRICS",
]

#: The study's one convention for the metrics of a loop that is not internally stable (every
#: table of :mod:`.robustness`, :mod:`.baseline` and :mod:`.fronts`): no distance to -1 left,
#: no margin, an unbounded PES variance and so an unbounded loss of PES (never NaN, and never a
#: value a stable loop could have, such as a 0 % change).
UNSTABLE_METRICS = {
    "r1": 0.0,
    "gm_db": -math.inf,
    "pm_deg": -math.inf,
    "pes_variance": math.inf,
    "pes_improvement_pct": -math.inf,
}


@dataclass(frozen=True)
class MarginsHz:
    """The classical margins of an open loop in [Hz] (from :func:`dostudy.lti.margins.loop_margins`).

    Attributes
    ----------
    crossover_hz : float
        Lowest frequency where ``|L|`` falls through 1 [Hz] (``inf`` if none).
    gm_db, gm_hz : float
        Gain margin closest to 0 dB [dB] and its frequency [Hz].
    pm_deg, pm_hz : float
        Phase margin of smallest magnitude [deg] and its frequency [Hz].
    """

    crossover_hz: float
    gm_db: float
    gm_hz: float
    pm_deg: float
    pm_hz: float


def margins_hz(L) -> MarginsHz:
    """:class:`MarginsHz` of the open loop ``L`` (negative feedback)."""
    m = loop_margins(L)
    to_hz = 1.0 / (2.0 * math.pi)
    return MarginsHz(m.crossover_w * to_hz, m.gm_db, m.w_gm * to_hz, m.pm_deg, m.w_pm * to_hz)


def response_hz(sys, f_hz) -> np.ndarray:
    """``sys(j 2 pi f)`` for ``f_hz`` [Hz]: :func:`dostudy.lti.freqresp.freqresp` in the study's unit."""
    return freqresp(sys, 2.0 * math.pi * np.asarray(f_hz, dtype=float))


def frequency_grid(f_min_hz: float = 1.0, f_max_hz: float = 1.0e5, n: int = 4000) -> np.ndarray:
    """Log-spaced frequency grid [Hz]."""
    if not (0 < f_min_hz < f_max_hz) or n < 2:
        raise InvalidParameterError(
            f"need 0 < f_min_hz < f_max_hz and n >= 2, got {f_min_hz}, {f_max_hz}, {n}"
        )
    return np.logspace(math.log10(f_min_hz), math.log10(f_max_hz), int(n))


def improvement_bands(
    ref_sys, new_sys, f_hz: np.ndarray, *, threshold_db: float = 0.0
) -> list[tuple[float, float]]:
    """Frequency bands [Hz] where ``|new| < |ref|`` by more than ``threshold_db`` [dB].

    The band edges (sign changes of ``20 log10 |new/ref| + threshold_db`` on the grid) are
    refined with Brent's method on the exact frequency responses.  A band that starts at
    the first grid point or ends at the last one is open on that side (its edge is the grid
    limit).

    Parameters
    ----------
    ref_sys, new_sys : LTI
        SISO systems to compare (e.g. ``u_Pin/d`` of the reference and the proposed loop).
    f_hz : numpy.ndarray
        Increasing frequency grid [Hz].
    threshold_db : float
        Required improvement [dB] (0: any improvement).
    """
    f = np.asarray(f_hz, dtype=float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] <= 0:
        raise InvalidParameterError("f_hz must be a positive, strictly increasing 1-D grid")

    def g(fk):
        fk = np.atleast_1d(fk)
        r = np.abs(response_hz(new_sys, fk)) / np.abs(response_hz(ref_sys, fk))
        return 20 * np.log10(r) + threshold_db

    vals = g(f)
    better = vals < 0
    bands = []
    i = 0
    n = f.size
    while i < n:
        if not better[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and better[j + 1]:
            j += 1
        lo = f[0] if i == 0 else _edge(g, f[i - 1], f[i])
        hi = f[-1] if j == n - 1 else _edge(g, f[j], f[j + 1])
        bands.append((float(lo), float(hi)))
        i = j + 1
    return bands


def _edge(g, a: float, b: float) -> float:
    try:
        r = optimize.brentq(lambda lf: float(g(math.exp(lf))[0]), math.log(a), math.log(b), xtol=1e-10)
        return math.exp(r)
    except ValueError:
        return math.sqrt(a * b)


def band_covering(
    bands: list[tuple[float, float]], f_lo_hz: float, f_hi_hz: float
) -> tuple[float, float] | None:
    """The band of ``bands`` with the largest (log-frequency) overlap with ``[f_lo_hz, f_hi_hz]``."""
    best, best_ov = None, 0.0
    for lo, hi in bands:
        ov = math.log(min(hi, f_hi_hz)) - math.log(max(lo, f_lo_hz))
        if ov > best_ov:
            best, best_ov = (lo, hi), ov
    return best


def analytic_variance(sys, fs_hz: float, kind: str, n: int = 200_000) -> float:
    """``int_0^{fs/2} |H_zoh(e^{j 2 pi f / fs})|^2 (2 / fs) shape(f) df`` (unit white variance)."""
    dsys = simulation.discretize(diagonal_balance(as_ss(sys)), fs_hz)
    f = np.linspace(0.0, fs_hz / 2, n)
    z = np.exp(2j * np.pi * f / fs_hz)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (dsys.A, dsys.B, dsys.C, dsys.D))
    h = np.empty(f.size, dtype=complex)
    step = 20000
    for k in range(0, f.size, step):
        h[k : k + step] = unit_circle_response(A, B, C, D, z[k : k + step])
    S = 2.0 / fs_hz * simulation.disturbance_shape(f, kind)
    return float(integrate.trapezoid(np.abs(h) ** 2 * S, f))


def stationary_variance(sys, fs_hz: float = CONFIG.fs_hz) -> float:
    """Stationary variance of the sampled output for a unit-variance white input held over each sample.

    The exact zero-order-hold discretization ``(A_d, B_d, C_d, D_d)`` at ``fs_hz``
    (:func:`dostudy.simulation.discretize`, after a diagonal balance) gives the squared
    discrete H2 norm from the discrete Lyapunov equation
    ``X = A_d X A_d^T + B_d B_d^T``, ``var = C_d X C_d^T + D_d D_d^T``.  This is the study's
    analytic PES for a white disturbance (the integral
    ``int_0^{fs/2} |H(e^{j 2 pi f/fs})|^2 (2/fs) df`` that the Figure-11 cross-check of
    :func:`~.analyses.pes_comparison` evaluates by quadrature), computed without quadrature.

    A discrete ``sys`` (a sampled loop, :mod:`.sampled`) is used as it is: the white input is
    its own sample sequence and ``fs_hz`` is ignored.

    Parameters
    ----------
    sys : LTI
        Stable SISO system (e.g. ``d -> y`` of a servo loop), continuous or discrete.
    fs_hz : float
        Sampling rate [Hz] of the held white disturbance (continuous ``sys`` only).

    Returns
    -------
    float
        Variance [output unit^2] per unit input variance (``inf`` if the discretized system is
        not stable).

    Examples
    --------
    >>> import control, math
    >>> v = stationary_variance(control.tf([1.0], [1.0, 1.0]), fs_hz=1.0)
    >>> round(v, 9), round(math.tanh(0.5), 9)  # (1 - e^-1)^2 / (1 - e^-2) = tanh(1/2)
    (0.462117157, 0.462117157)
    """
    fs = check_positive("fs_hz", fs_hz)
    if getattr(sys, "dt", 0):
        return white_noise_variance(sys)
    s = as_ss(sys, "sys", siso=True)
    if s.nstates == 0:
        return float(np.asarray(s.D, dtype=float)[0, 0] ** 2)
    d = simulation.discretize(diagonal_balance(s), fs, hold="zoh")
    return output_variance(d.A, d.B, d.C, d.D)

"""The robust NSS DO: a measured multiplicative uncertainty, its weight, and the small-gain certificate.

Uncertainty
-----------
For every case ``k`` (plant ``P_k`` of the version times loop gain ``g``) the DO plant at ``Ts``
is ``G_k`` (:func:`~.designs.do_plant`: multirate path with the notch chain).  Around the design
plant ``G_0`` (``P_f``, ``g = 1``) the multiplicative uncertainty on the unit circle is

    ``Delta_k(e^{jw}) = G_k(e^{jw}) / G_0(e^{jw}) - 1``.

:func:`uncertainty_weight` fits a stable, minimum-phase weight ``W_Delta`` of the form of eq. (2)
(monotone from ``|W(1)| = 1/A`` to ``|W(-1)| = 1/M``, Tustin prewarped at its bandwidth):
``A`` and ``M`` from the envelope's low-frequency value and its peak, the bandwidth the largest
one (bisection) with ``|W_Delta| >= cover_margin * max_k |Delta_k|`` on the fit grid.
:func:`cover_check` re-checks the cover on a denser grid.

The small-gain argument (which loop, what it covers)
----------------------------------------------------
The loop is the DO loop alone, ``L = C_DO G`` in negative feedback (the Q-loop of eq. 11:
``C_DO G_0 = Q/(1 - Q) z^-1 A/(B_s B_bar) G_0``, the realized DO; for the design's own
fictitious plant without the ``z^-1`` the same statement holds with ``T_Q``).  With
``G_k = G_0 (1 + Delta_k)`` the perturbed loop is ``L_k = L (1 + Delta_k)``.  Suppose

1. the nominal DO loop is stable (every pole of its closed loop in ``|z| < 1``);
2. ``L_k`` and ``L`` have the same open-loop poles outside the unit disc and none on the
   circle (here: every ``G_k`` and ``G_0`` is stable, ``C_DO`` is shared);
3. ``|W_Delta T| < 1`` on the unit circle, ``T = L/(1 + L)``, and ``|Delta_k| <= |W_Delta|``.

Then ``|Delta_k L| <= |W_Delta| |L| < |1 + L|``, so ``1 + L + t Delta_k L`` does not vanish on
the circle for any ``t`` in ``[0, 1]``; the winding number of ``1 + L_k`` about 0 equals that of
``1 + L`` and, with the open-loop poles of 2., the Nyquist criterion gives a stable
``1/(1 + L_k)``.  Condition 3 is ``||W_Delta T||_inf < 1``, computed here independently
(:func:`small_gain_certificate`, ``dostudy.lti.hinf_norm`` on the unit circle).  The argument
needs no stability of ``Delta_k`` itself (``G_0`` has zeros outside the unit circle).

What it does **not** cover: the total loop ``(PID + C_DO) G_k`` with the notch chain; the
certificate says nothing about it (the PID adds its own loop), so the total loop is checked
numerically on every case (lifted-loop eigenvalues, :func:`~.comparison.design_comparison`).
It also covers only the sampled cases' frequency responses on the grid used for the cover
(not intersample behaviour, not plants outside the benchmark's set).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd

from ...errors import InvalidParameterError, OptimizationError
from ...lti.hinfnorm import hinf_norm
from ...models.nss import nss_loop_gains
from ...models.weights import discretize_weight, sp_weight
from ...synthesis.loop_shift import shifted_q
from .config import NSS_DO_CONFIG, NSSDOConfig
from .designs import (
    NSSDesign,
    benchmark_plants,
    design_cases,
    design_weights,
    do_plant,
    proposed_design,
    response,
)
from .loop import ModalResponse, StateSpaceArrays
from .margins import discrete_margins

__all__ = [
    "Uncertainty",
    "CoverCheck",
    "SmallGainCertificate",
    "uncertainty_grid",
    "multiplicative_uncertainty",
    "uncertainty_weight",
    "cover_check",
    "small_gain_certificate",
    "robust_design",
    "failing_cases",
]


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """``|Delta_k|`` of every case on a grid.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies [Hz], ascending, in ``(0, 1/(2 Ts)]``.
    magnitude : numpy.ndarray
        ``|Delta_k(e^{j 2 pi f Ts})|`` [-], one row per case (loop gains outer, models inner).
    cases : tuple of (int, float)
        ``(model, loop_gain)`` per row (model 1-based).
    """

    f_hz: np.ndarray
    magnitude: np.ndarray
    cases: tuple

    @property
    def envelope(self) -> np.ndarray:
        """``max_k |Delta_k|`` per frequency [-]."""
        return self.magnitude.max(axis=0)


def _case_plants(version: int):
    pl = benchmark_plants(version)
    return [(m, g, P) for g in nss_loop_gains(pl.params) for m, P in enumerate(pl.P_pert, start=1)]


def uncertainty_grid(version: int, n_linear: int) -> np.ndarray:
    """Linear grid of ``n_linear`` points up to Nyquist plus 49 points across +-6 half-widths of every
    lightly damped pole (``|z| > 0.5``) of every case's DO plant [Hz]."""
    pl = benchmark_plants(version)
    ts = pl.params.sample_time
    f_nyq = 0.5 / ts
    parts = [np.linspace(f_nyq / n_linear, f_nyq, n_linear), np.geomspace(0.5, 200.0, 200)]
    for _, g, P in _case_plants(version):
        for p in np.linalg.eigvals(np.asarray(do_plant(pl, P, loop_gain=g).A, dtype=float)):
            if 0.5 < abs(p) < 1.0 and p.imag > 0:
                f0, bw = np.angle(p) / (2 * math.pi * ts), -math.log(abs(p)) / (2 * math.pi * ts)
                parts.append(f0 + bw * np.linspace(-6.0, 6.0, 49))
    f = np.unique(np.concatenate(parts))
    return f[(f > 0) & (f <= f_nyq)]


def multiplicative_uncertainty(version: int, f_hz) -> Uncertainty:
    """``|G_k / G_0 - 1|`` of every case of ``version`` at ``f_hz`` [Hz] (module docstring)."""
    pl = benchmark_plants(version)
    f = np.asarray(f_hz, dtype=float)
    z = np.exp(2j * math.pi * f * pl.params.sample_time)

    def resp(P, g):  # modal evaluation, checked against linear solves at build (loop.ModalResponse)
        G = do_plant(pl, P, loop_gain=g)
        arrs = StateSpaceArrays(*(np.asarray(x, dtype=float) for x in (G.A, G.B, G.C, G.D)),
                                pl.params.sample_time)
        return ModalResponse(arrs)(z)

    g0 = resp(pl.P_f, 1.0)
    rows, cases = [], []
    for m, g, P in _case_plants(version):
        rows.append(np.abs(resp(P, g) / g0 - 1.0))
        cases.append((m, g))
    return Uncertainty(f, np.vstack(rows), tuple(cases))


def _weight(low: float, high: float, wb_hz: float, order: int, ts: float) -> control.TransferFunction:
    # eq. (2): |W(0)| = 1/A = low, |W(inf)| = 1/M = high
    Wc = sp_weight(-20 * math.log10(high), -20 * math.log10(low), wb_hz, order)
    return discretize_weight(Wc, ts, wb_hz if wb_hz < 0.5 / ts else None, rule="prewarped_tustin")


def uncertainty_weight(unc: Uncertainty, ts: float, config: NSSDOConfig = NSS_DO_CONFIG) -> dict:
    """Fit ``W_Delta`` (discrete, eq. 2 form) over ``config.cover_margin * envelope`` on ``unc``'s grid.

    ``|W(1)|`` = margin times the envelope at the lowest grid frequency, ``|W(-1)|`` =
    ``weight_high_factor`` times margin times the envelope's peak; the bandwidth [Hz] is the
    largest in 1 Hz .. Nyquist with the cover satisfied (bisection in log bandwidth: ``|W|``
    rises pointwise as the bandwidth falls).

    Returns
    -------
    dict
        ``weight`` (control.TransferFunction at ``ts``), ``low``, ``high`` [-], ``bandwidth_hz``,
        ``fit_min_ratio`` (``min |W| / envelope`` on the fit grid, ``>= cover_margin``).

    Raises
    ------
    OptimizationError
        No bandwidth covers the envelope.
    """
    env = unc.envelope
    m = config.cover_margin
    low, high = m * float(env[0]), config.weight_high_factor * m * float(env.max())
    if not high > low:
        raise InvalidParameterError("the uncertainty envelope does not rise above its low-frequency value")
    f_nyq = 0.5 / ts

    def ratio(wb: float) -> float:
        W = _weight(low, high, wb, config.weight_order, ts)
        return float(np.min(np.abs(response(W, unc.f_hz)) / env))

    lo, hi = math.log(1.0), math.log(0.999 * f_nyq)
    if ratio(math.exp(lo)) < m:
        raise OptimizationError(f"no eq.-(2) weight of order {config.weight_order} covers the uncertainty "
                                f"envelope with margin {m}; raise weight_order")
    if ratio(math.exp(hi)) >= m:
        lo = hi
    for _ in range(60):
        if hi - lo < 1e-6:
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(math.exp(mid)) >= m else (lo, mid)
    wb = math.exp(lo)
    W = _weight(low, high, wb, config.weight_order, ts)
    return {"weight": W, "low": low, "high": high, "bandwidth_hz": wb, "fit_min_ratio": ratio(wb)}


@dataclass(frozen=True)
class CoverCheck:
    """``|W_Delta| >= max_k |Delta_k|`` on a grid.

    Attributes
    ----------
    min_ratio : float
        ``min_f |W_Delta| / max_k |Delta_k|`` [-].
    at_hz : float
        Where it is attained [Hz].
    points : int
        Grid points checked.
    covered : bool
        ``min_ratio >= 1``.
    """

    min_ratio: float
    at_hz: float
    points: int
    covered: bool


def cover_check(weight, unc: Uncertainty) -> CoverCheck:
    """Check ``|weight| >= envelope`` on ``unc``'s grid (give a denser grid than the fit's)."""
    r = np.abs(response(weight, unc.f_hz)) / unc.envelope
    i = int(np.argmin(r))
    return CoverCheck(float(r[i]), float(unc.f_hz[i]), int(r.size), bool(r[i] >= 1.0))


@dataclass(frozen=True)
class SmallGainCertificate:
    """``||W_Delta T||_inf`` of the realized DO loop and of the design's Q-loop.

    Attributes
    ----------
    realized_norm : float
        ``||W_Delta C_DO G_0 / (1 + C_DO G_0)||_inf`` (the loop realized, with ``z^-1``) [-].
    q_loop_norm : float
        ``||W_Delta T_Q||_inf``, ``T_Q = QP/(1 - Q + QP)`` on the design's fictitious plant [-].
    nominal_spectral_radius : float
        Of the realized DO loop's closed loop [-] (condition 1).
    plants_stable : bool
        Every case's DO plant and ``G_0`` stable (condition 2).
    certified : bool
        ``realized_norm < 1``, the nominal DO loop stable and ``plants_stable``.
    """

    realized_norm: float
    q_loop_norm: float
    nominal_spectral_radius: float
    plants_stable: bool
    certified: bool


def small_gain_certificate(design: NSSDesign, weight) -> SmallGainCertificate:
    """Compute the certificate of the module docstring for ``design`` and ``weight`` (independently)."""
    if design.C_DO is None:
        raise InvalidParameterError(f"design {design.name!r} has no DO")
    pl = benchmark_plants(design.version)
    G0 = do_plant(pl, pl.P_f)
    W = control.ss(weight)
    T = control.feedback(control.series(G0, design.C_DO), 1)
    rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(T.A, dtype=float)))))
    realized = float(hinf_norm(control.series(T, W))) if rho < 1 else math.inf
    q_norm = math.nan
    if design.q_design is not None:
        qd = design.q_design
        P, Q = control.ss(qd.fictitious_plant), control.ss(qd.Q)
        # T_Q = L_Q / (1 + L_Q), L_Q = Q P / (1 - Q)
        LQ = control.series(P, shifted_q(Q))
        q_norm = float(hinf_norm(control.series(control.feedback(LQ, 1), W)))
    radii = [np.max(np.abs(np.linalg.eigvals(np.asarray(do_plant(pl, P, loop_gain=g).A, dtype=float))))
             for _, g, P in _case_plants(design.version)]
    stable = bool(max(radii) < 1.0)
    return SmallGainCertificate(realized, q_norm, rho, bool(stable),
                                bool(realized < 1.0 and rho < 1.0 and stable))


def robust_design(version: int = 2, config: NSSDOConfig = NSS_DO_CONFIG) -> tuple[NSSDesign, dict]:
    """The robust DO: ``W2 = W_Delta`` fitted on ``version``'s cases, ``W1`` of the config.

    ``W1`` is scaled by ``robust_w1_scale`` and halved until :func:`small_gain_certificate` holds
    (at most ``robust_max_halvings`` times; the last design is returned uncertified otherwise,
    ``info["certified"] = False``).

    Returns
    -------
    (NSSDesign, dict)
        The design (``name="robust"``; ``info`` with ``gamma``, the weight's numbers, the cover
        and the certificate) and ``{"fit": ..., "cover": CoverCheck, "certificate": ...,
        "uncertainty": Uncertainty (check grid)}``.
    """
    pl = benchmark_plants(version)
    ts = pl.params.sample_time
    fit_unc = multiplicative_uncertainty(version, uncertainty_grid(version, config.cover_fit_points))
    fit = uncertainty_weight(fit_unc, ts, config)
    check_unc = multiplicative_uncertainty(version, uncertainty_grid(version, config.cover_check_points))
    cover = cover_check(fit["weight"], check_unc)

    W1_base, _ = design_weights(config, w1_bandwidth_hz=config.robust_w1_bandwidth_hz)
    scale = config.robust_w1_scale
    for _ in range(config.robust_max_halvings + 1):
        W1 = W1_base * scale if scale != 1.0 else W1_base
        d = proposed_design(version, config=config, W1=W1, W2=fit["weight"], name="robust")
        cert = small_gain_certificate(d, fit["weight"])
        if cert.certified:
            break
        scale *= 0.5
    else:
        scale *= 2.0  # the last design tried
    d.info["w1_scale"] = scale
    d.info.update(weight_low=fit["low"], weight_high=fit["high"], weight_bandwidth_hz=fit["bandwidth_hz"],
                  cover_min_ratio=cover.min_ratio, cover_at_hz=cover.at_hz, cover_points=cover.points,
                  small_gain_realized=cert.realized_norm, small_gain_q_loop=cert.q_loop_norm,
                  certified=cert.certified)
    return d, {"fit": fit, "cover": cover, "certificate": cert, "uncertainty": check_unc}


def failing_cases(version: int, designs: dict) -> pd.DataFrame:
    """Every case whose total lifted loop is unstable, per design, and why.

    Columns: ``design``, ``model``, ``pert_idx``, ``loop_gain``, ``spectral_radius`` [-],
    ``unstable_pole_hz`` (angle of the largest-modulus pole over ``2 pi Ts``) [Hz], and the open
    loop's unit-circle margins at that case (``crossover_hz``, ``gain_margin_db``,
    ``phase_margin_deg``, ``sensitivity_peak_db``; for an unstable loop they describe the Nyquist
    plot, not a stability reserve).  Empty when every case is stable.
    """
    pl = benchmark_plants(version)
    ts = pl.params.sample_time
    rows = []
    for name, _, g, model, case in design_cases(pl, designs):
        if case.stable:
            continue
        poles = case.poles
        p = poles[int(np.argmax(np.abs(poles)))]
        m = discrete_margins(case)
        rows.append({"design": name, "model": model, "pert_idx": pl.pert_idx[model - 1], "loop_gain": g,
                     "spectral_radius": case.spectral_radius,
                     "unstable_pole_hz": abs(float(np.angle(p))) / (2 * math.pi * ts),
                     "crossover_hz": m.crossover_hz, "gain_margin_db": m.gain_margin_db,
                     "phase_margin_deg": m.phase_margin_deg, "sensitivity_peak_db": m.sensitivity_peak_db})
    cols = ["design", "model", "pert_idx", "loop_gain", "spectral_radius", "unstable_pole_hz", "crossover_hz",
            "gain_margin_db", "phase_margin_deg", "sensitivity_peak_db"]
    return pd.DataFrame(rows, columns=cols)

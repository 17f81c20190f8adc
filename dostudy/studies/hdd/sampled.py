"""The HDD DO on a sampled servo: the continuous design discretized against the direct discrete design.

A real HDD servo runs the controller on a DSP at a few tens of kHz, with a computation and
actuation delay.  This module puts the study's designs on such a clock and judges the sampled
loop exactly at the sample instants:

* the plant ``P_id`` behind a zero-order hold with an input delay of ``delay_samples`` samples,
  discretized exactly (:func:`dostudy.lti.sampling.zoh_with_delay`, fractional delays by an
  augmented state);
* the outer controller of eq. (28) mapped to ``z`` by Tustin prewarped at the outer crossover
  (the same for every route, so that only the DO differs; the stated choice ``OUTER_RULE``);
* two routes to a DO in ``z``:

  ``"direct"``
      the direct discrete design: ``design_q`` on the sampled models (weights by prewarped
      Tustin, Theorem 1 checked in the unit circle), realized by ``do_controller`` in ``z`` with
      the all-pass based inverse and the delay ``z^-d`` that makes it causal (no compensator:
      in ``z`` the delay alone suffices, Table 3 in ``z``; the continuous compensator of
      eq. (23) sits at 6-13 kHz, at or above the Nyquist frequency of the slower rates).  Q is
      designed for the *realized* fictitious plant ``z^-d P_id,d A/(gain B_s B_bar)``
      (``inverse_model="realized"``), so Theorem 1 covers the DO loop that is built;
  ``"direct_allpass"``
      the same with ``inverse_model="allpass"``: the fictitious plant ``P_id,d P_n,d^-1``
      without the causality delay (it cancels against the delay in ``P_n,d``), which the
      realized DO then adds to a loop that was not designed for it;
  ``"tustin"``, ``"zoh"``, ``"matched"``
      the study's continuous ``C_DO`` (eq. 21 with the compensator of eq. 23) discretized:
      Tustin prewarped at the plant resonance, zero-order hold, matched pole-zero.

The disturbance of the PES figures is an input-referred sequence ``d[k]``: unit-variance white,
added to the command ``u[k]`` and so held and delayed with it (the discrete-time input
disturbance the DO estimates).  Its PES variance is the exact stationary variance of the
sampled loop (a discrete Lyapunov equation), compared with the loop without DO at the same
rate and delay.  Frequencies in [Hz] at this level.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd

from ...do.metric import nyquist_metrics
from ...do.observer import do_controller
from ...errors import DostudyError, InvalidParameterError
from ...lti.balance import diagonal_balance
from ...lti.freqresp import freqresp
from ...lti.realize import cascade_from_roots, minimal_realization
from ...lti.sampling import zoh_closed_loop_response, zoh_with_delay
from ...servo.loop import ServoLoop, servo_loop
from ...synthesis.design import QDesign, design_q
from ...validation import check_finite, check_positive
from .design_level import DESIGN_LEVEL_PAPER, noise_weight
from .measures import stationary_variance
from .pipeline import build_study, realizable_level, study_base

__all__ = [
    "ROUTES",
    "DISCRETIZATIONS",
    "OUTER_RULE",
    "SampledSetup",
    "SampledDesign",
    "sampled_setup",
    "sampled_design",
    "continuous_cdo",
    "route_table",
    "lowest_working_rate",
    "pes_spectrum",
    "SampledTruth",
    "sampled_data_truth",
]

#: The two routes: the direct discrete design, and the three discretizations of the continuous C_DO.
DISCRETIZATIONS = ("tustin", "zoh", "matched")
#: ``"direct"`` designs Q on the realized fictitious plant (``inverse_model="realized"``: the DO's
#: causality delay included); ``"direct_allpass"`` is the alternative that leaves it out.
DIRECT_ROUTES = {"direct": "realized", "direct_allpass": "allpass"}
ROUTES = (*DIRECT_ROUTES, *DISCRETIZATIONS)

#: How the outer controller of eq. (28) is mapped to ``z`` (every route shares it).
OUTER_RULE = "Tustin prewarped at the outer crossover"

#: The synthesis route of the direct design (``design_q(method=...)``).
DIRECT_METHOD = "riccati"

#: Hankel threshold of the minimal C_DO (relative to the largest; the reduction is accepted only
#: if the response is unchanged to 1e-9 of the peak): an exactly cancelling mode of a sampled C_DO
#: comes out of the Gramians at 0 on one BLAS kernel and at 2.3e-11 on another (50 kHz, no delay,
#: ``direct_allpass``), so the library's 1e-11 kept it on one machine only.
CDO_HSV_RTOL = 1e-9

#: The design levels of the Q filter (as in the continuous study: the paper's problem, or the
#: study's realizable noise-aware level).
DESIGN_LEVELS = ("realizable", "paper")


@dataclass(frozen=True)
class SampledSetup:
    """The sampled plant and outer controller at one rate and delay.

    Attributes
    ----------
    rate_hz : float
        Sample rate [Hz].
    delay_samples : float
        Input delay in samples (``delay = delay_samples / rate_hz`` [s]).
    dt, delay_s : float
        Sample time and input delay [s].
    P_id, P_n : control.StateSpace
        The identified and nominal plants behind a ZOH with the delay (exact), at ``dt``.
    C : control.StateSpace
        The outer controller in ``z`` (``OUTER_RULE``).
    none : ServoLoop
        The sampled loop without DO.
    """

    rate_hz: float
    delay_samples: float
    dt: float
    delay_s: float
    P_id: control.StateSpace
    P_n: control.StateSpace
    C: control.StateSpace
    none: ServoLoop


@dataclass(frozen=True)
class SampledDesign:
    """One route's DO on the sampled HDD loop, judged at the sample instants.

    Attributes
    ----------
    setup : SampledSetup
    route : str
        One of :data:`ROUTES`.
    design_level : str
        ``"realizable"`` or ``"paper"``.
    status : str
        ``"ok"`` (stable loop), ``"unstable"`` or ``"design failed"`` (then see ``reason``).
    stable : bool
        The whole sampled loop (plant, outer controller, DO: every state) inside ``|z| < 1``.
    r1, gm_db, pm_deg, crossover_hz : float
        Modulus margin [-], gain margin [dB], phase margin [deg] and crossover [Hz] of the total
        loop, read on the unit circle (``nan`` only when the design failed).
    pes_variance : float
        Stationary PES variance for the unit white input disturbance [rad^2] (``inf`` if unstable).
    pes_change_pct : float
        ``100 (var / var_no_DO - 1)``: negative is better than no DO.
    cdo_peak_db, cdo_peak_hz : float
        ``max |C_DO(e^{j w dt})|`` up to the Nyquist frequency [dB] and where [Hz].
    cdo_nyquist_db : float
        ``|C_DO|`` at the Nyquist frequency [dB].
    c_peak_db : float
        ``max |C(e^{j w dt})|`` of the outer controller, for scale [dB].
    cdo_pole_radius : float
        Largest pole modulus of ``C_DO`` [-].
    gamma : float or None
        The H-infinity level of the direct design (None for a discretized continuous design).
    q_design : QDesign or None
    C_DO : control.StateSpace or None
    loop : ServoLoop or None
    reason : str
        Why the design failed (the synthesis error's first clause; empty otherwise).
    """

    setup: SampledSetup
    route: str
    design_level: str
    status: str
    stable: bool
    r1: float
    gm_db: float
    pm_deg: float
    crossover_hz: float
    pes_variance: float
    pes_change_pct: float
    cdo_peak_db: float
    cdo_peak_hz: float
    cdo_nyquist_db: float
    c_peak_db: float
    cdo_pole_radius: float
    gamma: float | None
    q_design: QDesign | None
    C_DO: control.StateSpace | None
    loop: ServoLoop | None
    reason: str = ""


def _check_rate_delay(rate_hz, delay_samples) -> tuple[float, float]:
    rate = check_positive("rate_hz", rate_hz)
    delay = check_finite("delay_samples", delay_samples)
    if delay < 0:
        raise InvalidParameterError(f"delay_samples must be >= 0 (a delay, in samples), got {delay!r}")
    return rate, delay


@functools.lru_cache(maxsize=128)
def _setup(rate_hz: float, delay_samples: float) -> SampledSetup:
    m, _, _, outer = study_base()
    dt = 1.0 / rate_hz
    delay = delay_samples * dt
    P_id = zoh_with_delay(m.P_id, dt, delay)
    P_n = zoh_with_delay(m.P_n, dt, delay)
    C = control.ss(control.sample_system(
        control.ss(outer.C), dt, "tustin", prewarp_frequency=2 * math.pi * outer.crossover_hz
    ))
    return SampledSetup(rate_hz, delay_samples, dt, delay, P_id, P_n, C, servo_loop(P_id, C))


def sampled_setup(rate_hz: float, delay_samples: float = 0.0) -> SampledSetup:
    """The HDD plant and outer controller sampled at ``rate_hz`` [Hz], ``delay_samples`` of delay (cached)."""
    return _setup(*_check_rate_delay(rate_hz, delay_samples))


def _noise_gain(design_level: str) -> float:
    if design_level not in DESIGN_LEVELS:
        raise InvalidParameterError(f"design_level must be one of {DESIGN_LEVELS}, got {design_level!r}")
    return DESIGN_LEVEL_PAPER if design_level == "paper" else realizable_level()


@functools.lru_cache(maxsize=4)
def continuous_cdo(design_level: str) -> control.StateSpace:
    """The continuous-time DO controller ``C_DO`` of the study's proposed design at ``design_level``
    (``"paper"`` or ``"realizable"``), the one the discretization routes start from."""
    return control.ss(build_study(design_level=design_level).proposed.C_DO)


def _discretize(C_DO: control.StateSpace, dt: float, route: str) -> control.StateSpace:
    if route == "tustin":
        m, _, _, _ = study_base()
        f_res = m.params.resonance_frequency_hz
        if f_res >= 0.5 / dt:  # prewarping above Nyquist has no meaning: plain Tustin
            return control.ss(control.sample_system(C_DO, dt, "tustin"))
        return control.ss(control.sample_system(C_DO, dt, "tustin", prewarp_frequency=2 * math.pi * f_res))
    if route == "zoh":
        return control.ss(control.sample_system(C_DO, dt, "zoh"))
    return _matched_pole_zero(C_DO, dt)


def _matched_pole_zero(C_DO: control.StateSpace, dt: float) -> control.StateSpace:
    """The matched pole-zero map ``z = e^{s dt}``, zeros at infinity to ``z = -1``, DC gain kept.

    Zeros with ``Re(s) dt >= 30`` count as zeros at infinity (``e^{30} = 1e13``).

    Done on roots (not on the transfer-function coefficients, which overflow for the paper-level
    C_DO with poles up to GHz) and realized as a cascade of sections.
    """
    S = diagonal_balance(C_DO)
    poles = np.linalg.eigvals(np.asarray(S.A, dtype=float))
    zeros = np.asarray(S.zeros(), dtype=complex)
    # a zero far in the right half plane (the paper-level C_DO has one near +2e10 rad/s: a
    # feedthrough of ~1e-10 of the wrong sign) maps beyond any float; it is a zero at infinity
    zeros = zeros[np.isfinite(zeros) & (zeros.real * dt < 30.0)]
    pz = np.exp(poles * dt)
    zz = np.concatenate([np.exp(zeros * dt), -np.ones(poles.size - zeros.size)])
    A, B, C, D = (np.asarray(x, dtype=float) for x in (S.A, S.B, S.C, S.D))
    dc = float((C @ np.linalg.solve(-A, B) + D)[0, 0])  # C_DO(0)
    gain = (dc * np.prod(1.0 - pz) / np.prod(1.0 - zz)).real
    out = cascade_from_roots(float(gain), zz, pz)
    return control.ss(out.A, out.B, out.C, out.D, dt)


def _db(x: float) -> float:
    return 20.0 * math.log10(x) if x > 0 else -math.inf


def _judge(st: SampledSetup, route: str, level: str, C_DO, qd, gamma) -> SampledDesign:
    # minimal and balanced when its response is unchanged to 1e-9 (exact cancellations only)
    C_DO = minimal_realization(C_DO, 1e-9, hsv_rtol=CDO_HSV_RTOL)
    # the parallel wiring (the study's default): u = -(C + C_DO) y, one total controller
    loop = servo_loop(st.P_id, control.parallel(st.C, C_DO))
    nm = nyquist_metrics(loop.L_total)
    var = stationary_variance(loop.transfer("y")) if loop.stable else math.inf
    var0 = stationary_variance(st.none.transfer("y")) if st.none.stable else math.inf
    change = 100.0 * (var / var0 - 1.0) if math.isfinite(var) and math.isfinite(var0) else math.inf
    nyq = math.pi / st.dt
    w = np.geomspace(1e-4 * nyq, nyq, 4000)
    mag = np.abs(freqresp(C_DO, w))
    k = int(np.argmax(mag))
    cmag = float(np.max(np.abs(freqresp(st.C, w))))
    return SampledDesign(
        setup=st, route=route, design_level=level,
        status="ok" if loop.stable else "unstable", stable=loop.stable,
        r1=float(nm.r1), gm_db=float(nm.margins.gm_db), pm_deg=float(nm.margins.pm_deg),
        crossover_hz=float(nm.margins.crossover_w / (2 * math.pi)),
        pes_variance=float(var), pes_change_pct=float(change),
        cdo_peak_db=_db(float(mag[k])), cdo_peak_hz=float(w[k] / (2 * math.pi)),
        cdo_nyquist_db=_db(float(mag[-1])), c_peak_db=_db(cmag),
        cdo_pole_radius=float(np.max(np.abs(np.linalg.eigvals(C_DO.A)), initial=0.0)),
        gamma=gamma, q_design=qd, C_DO=C_DO, loop=loop,
    )


def _failed(st: SampledSetup, route: str, level: str, reason: str) -> SampledDesign:
    nan = math.nan
    return SampledDesign(st, route, level, "design failed", False, nan, nan, nan, nan,
                         math.inf, math.inf, nan, nan, nan, nan, nan, None, None, None, None, reason)


@functools.lru_cache(maxsize=512)
def _design(rate_hz: float, delay_samples: float, route: str, design_level: str) -> SampledDesign:
    st = _setup(rate_hz, delay_samples)
    if route in DIRECT_ROUTES:
        m, W1, W2, _ = study_base()
        gain = _noise_gain(design_level)
        try:
            # the Riccati route only: where it finds no controller the LMI fallback of "auto"
            # takes minutes per rate and a rate scan only needs to know that the route stops
            qd = design_q(m.P_id, m.P_n, W1, W2, sensor_noise=noise_weight(gain) if gain else None,
                          dt=st.dt, delay=st.delay_s, inverse_model=DIRECT_ROUTES[route],
                          method=DIRECT_METHOD)
            do = do_controller(qd, st.P_n)
        except DostudyError as exc:
            return _failed(st, route, design_level, f"{type(exc).__name__}: {str(exc).split(';')[0]}")
        return _judge(st, route, design_level, control.ss(do.C_DO), qd, float(qd.gamma))
    C_DO = _discretize(continuous_cdo(design_level), st.dt, route)
    return _judge(st, route, design_level, C_DO, None, None)


def sampled_design(rate_hz: float, delay_samples: float = 1.0, route: str = "direct", *,
                   design_level: str = "realizable") -> SampledDesign:
    """One route's DO on the HDD loop sampled at ``rate_hz`` [Hz] with ``delay_samples`` of delay (cached).

    Parameters
    ----------
    rate_hz : float
        Sample rate [Hz].
    delay_samples : float
        Input delay [samples], ``>= 0`` (fractions allowed: an exact augmented-state model).
    route : {"direct", "direct_allpass", "tustin", "zoh", "matched"}
        The direct discrete design (on the realized fictitious plant, or without its causality
        delay) or a discretization of the continuous ``C_DO`` (module docstring).
    design_level : {"realizable", "paper"}
        The study's realizable noise-aware Q (default) or the paper's own problem.

    Returns
    -------
    SampledDesign
        A failed direct design is returned with ``status = "design failed: ..."``, not raised,
        so that a rate scan shows where the route stops working.

    Examples
    --------
    >>> r = sampled_design(26400.0, 1.0, "direct")  # doctest: +SKIP
    >>> r.stable, r.pes_change_pct < 0  # doctest: +SKIP
    (True, True)
    """
    rate, delay = _check_rate_delay(rate_hz, delay_samples)
    if route not in ROUTES:
        raise InvalidParameterError(f"route must be one of {ROUTES}, got {route!r}")
    _noise_gain(design_level)
    return _design(rate, delay, route, design_level)


def route_table(rates_hz, delays_samples, routes=ROUTES, design_levels=("realizable",)) -> pd.DataFrame:
    """Every route at every rate and delay, plus the loop without DO: one row each.

    Columns: ``rate_hz``, ``delay_samples``, ``route`` (``"none"`` for no DO), ``design_level``,
    ``status``, ``stable``, ``r1``, ``gm_db``, ``pm_deg``, ``crossover_hz``, ``pes_change_pct``
    (vs no DO at the same rate and delay), ``better_than_no_do``, ``cdo_peak_db``,
    ``cdo_peak_hz``, ``cdo_nyquist_db``, ``c_peak_db``, ``cdo_pole_radius``, ``gamma``,
    ``reason``.
    """
    rows = []
    for rate in rates_hz:
        for delay in delays_samples:
            st = sampled_setup(rate, delay)
            nm = nyquist_metrics(st.none.L_total)
            rows.append(dict(
                rate_hz=float(rate), delay_samples=float(delay), route="none", design_level="-",
                status="ok" if st.none.stable else "unstable", stable=st.none.stable,
                r1=nm.r1, gm_db=nm.margins.gm_db, pm_deg=nm.margins.pm_deg,
                crossover_hz=nm.margins.crossover_w / (2 * math.pi), pes_change_pct=0.0,
                better_than_no_do=False,
            ))
            for level in design_levels:
                for route in routes:
                    r = sampled_design(rate, delay, route, design_level=level)
                    rows.append(dict(
                        rate_hz=float(rate), delay_samples=float(delay), route=route, design_level=level,
                        status=r.status, stable=r.stable, r1=r.r1, gm_db=r.gm_db, pm_deg=r.pm_deg,
                        crossover_hz=r.crossover_hz, pes_change_pct=r.pes_change_pct,
                        better_than_no_do=bool(r.stable and st.none.stable and r.pes_change_pct < 0),
                        cdo_peak_db=r.cdo_peak_db, cdo_peak_hz=r.cdo_peak_hz,
                        cdo_nyquist_db=r.cdo_nyquist_db, c_peak_db=r.c_peak_db,
                        cdo_pole_radius=r.cdo_pole_radius, gamma=r.gamma, reason=r.reason,
                    ))
    return pd.DataFrame(rows)


def lowest_working_rate(table: pd.DataFrame) -> pd.DataFrame:
    """Per route, delay and design level: the lowest rate from which on the route works.

    "Works" is the issue's rule: a stable sampled loop with a PES variance below the loop
    without DO at the same rate and delay.  The answer is the lowest scanned rate at which the
    route works *and keeps working at every higher scanned rate* (``inf`` if it fails at the
    highest), with the highest rate at which it fails (``0`` if it never fails).
    """
    out = []
    rows = table[table.route != "none"]
    for (route, delay, level), g in rows.groupby(["route", "delay_samples", "design_level"], sort=False):
        g = g.sort_values("rate_hz")
        ok = g.better_than_no_do.to_numpy()
        rates = g.rate_hz.to_numpy()
        failing = rates[~ok]
        highest_fail = float(failing.max()) if failing.size else 0.0
        above = rates[rates > highest_fail]
        out.append(dict(route=route, delay_samples=delay, design_level=level,
                        lowest_working_rate_hz=float(above.min()) if above.size else math.inf,
                        highest_failing_rate_hz=highest_fail, rates_scanned=int(rates.size)))
    return pd.DataFrame(out)


def pes_spectrum(loop: ServoLoop, f_hz) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PES PSD [rad^2/Hz] and its accumulation [rad^2] of a sampled loop, up to Nyquist.

    For the unit-variance white input disturbance sequence at the loop's rate ``fs``, the PSD
    of ``y`` is ``|H(e^{j 2 pi f / fs})|^2 2 / fs`` on ``[0, fs/2]``; its integral is the
    stationary variance (:func:`~.measures.stationary_variance`), which the accumulation
    reaches at the Nyquist frequency on a fine enough grid.

    Parameters
    ----------
    loop : ServoLoop
        A discrete (sampled) loop.
    f_hz : array_like
        Ascending frequencies in ``[0, fs/2]`` [Hz].
    """
    dt = float(loop.sys.dt or 0.0)
    if not dt:
        raise InvalidParameterError("pes_spectrum needs a sampled (discrete) loop; see sampled_setup")
    f = np.asarray(f_hz, dtype=float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] < 0 or f[-1] > 0.5 / dt * (1 + 1e-12):
        raise InvalidParameterError(f"f_hz must ascend within [0, {0.5 / dt:.6g}] Hz (Nyquist)")
    h = freqresp(loop.transfer("y"), 2 * math.pi * f)
    psd = np.abs(h) ** 2 * 2.0 * dt
    acc = np.concatenate([[0.0], np.cumsum(0.5 * (psd[1:] + psd[:-1]) * np.diff(f))])
    return psd, acc


@dataclass(frozen=True)
class SampledTruth:
    """The sampled-data truth of one design: the continuous plant in the loop, exactly.

    Attributes
    ----------
    t, y : numpy.ndarray
        Sample instants [s] and the PES read there [rad], from the exact sampled-data
        simulation (:func:`dostudy.lti.sampling.zoh_closed_loop_response`: the continuous
        ``P_id`` stepped by matrix exponentials, the ZOH, the delay, the discrete controller).
    y_discrete : numpy.ndarray
        The same PES from the discrete loop model (``servo_loop`` of the sampled plant).
    t_fine, y_fine : numpy.ndarray
        The continuous head position between the samples [s], [rad].
    max_rel_diff : float
        ``max |y - y_discrete| / max |y|``: the discrete analysis at the sample instants
        against the truth (at most ``1e-9``).
    intersample_ratio : float
        ``max |y_fine| / max |y|``: how much larger the position gets between the samples.
    """

    t: np.ndarray
    y: np.ndarray
    y_discrete: np.ndarray
    t_fine: np.ndarray
    y_fine: np.ndarray
    max_rel_diff: float
    intersample_ratio: float


def sampled_data_truth(design: SampledDesign, *, n_samples: int = 2000, oversample: int = 8,
                       seed: int = 0) -> SampledTruth:
    """Simulate a sampled design with the continuous plant and compare with its discrete model.

    The input disturbance is the study's unit-variance white sequence (seeded), added to the
    command and held with it.  ``u[k] = -(C + C_DO)(z) y[k]`` (the parallel wiring).

    Parameters
    ----------
    design : SampledDesign
        A design with a stable loop (``design.stable``).
    n_samples : int
        Samples simulated (``>= 10``).
    oversample : int
        Points per sample of the intersample grid (``>= 1``).
    seed : int
        Seed of :func:`numpy.random.default_rng` for the disturbance.
    """
    if design.loop is None or not design.stable:
        raise InvalidParameterError(
            f"the {design.route} design at {design.setup.rate_hz:g} Hz has no stable loop "
            f"(status {design.status!r}): nothing to simulate"
        )
    if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 10:
        raise InvalidParameterError(f"n_samples must be an integer >= 10, got {n_samples!r}")
    st = design.setup
    m, _, _, _ = study_base()
    d = np.random.default_rng(seed).standard_normal(int(n_samples))
    C_tot = control.parallel(st.C, design.C_DO)
    truth = zoh_closed_loop_response(m.P_id, C_tot, st.dt, st.delay_s, disturbance=d, oversample=oversample)
    Ty = design.loop.transfer("y")
    y_d = np.asarray(control.forced_response(Ty, T=np.arange(int(n_samples)) * st.dt, U=d).outputs).ravel()
    scale = float(np.max(np.abs(truth.y)))
    return SampledTruth(
        t=truth.t, y=truth.y, y_discrete=y_d, t_fine=truth.t_fine, y_fine=truth.y_fine,
        max_rel_diff=float(np.max(np.abs(truth.y - y_d)) / scale),
        intersample_ratio=float(np.max(np.abs(truth.y_fine)) / scale),
    )

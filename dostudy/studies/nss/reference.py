"""The benchmark's reference design "PID + Notch Filter" and the evaluation of every case (sec. 7, 6).

``example1/followdemo.m`` (designer H. Uchida, made for parameter version 1):

* PID at ``Ts``: ``C(z) = [P (z^2 - z) + I z + D (z - 1)^2] / [g_adjust (z^2 - z)]``, P = 2,
  I = 0.05, D = 70, g_adjust = 1.665e3 (``e = -PES`` [track] -> current [A]);
* four notch filters at ``Tc = Ts/2``, each the 2-state companion form
  ``A = [[a1, a2], [1, 0]], B = [b, 0]^T, C = [c1, c2], D = b``, in series.

The coefficients live in ``data/nss_reference_controller.toml``.  :func:`evaluate_cases` runs
the benchmark's evaluation (``evperf.m``, ``robust_sw = 1``) of any slow/fast controller pair
on every perturbed plant and loop gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import pandas as pd

from ...errors import InvalidParameterError
from ...models.nss import nss_loop_gains, nss_plants
from ...validation import check_finite, check_int, check_positive
from ..sweep import sweep
from .disturbances import DisturbanceParameters, Disturbances, generate_disturbances, read_data_toml
from .evaluation import evaluate_pes
from .loop import build_case_loop, simulate_pes
from .margins import discrete_margins

__all__ = [
    "NotchFilter",
    "ReferenceDesign",
    "load_reference_design",
    "reference_pid",
    "notch_filter",
    "reference_notch_chain",
    "notch_characteristics",
    "CaseResults",
    "evaluate_cases",
]

REFERENCE_FILE = "nss_reference_controller.toml"


@dataclass(frozen=True)
class NotchFilter:
    """One notch of the reference design (companion-form coefficients, benchmark sec. 7)."""

    name: str
    a1: float
    a2: float
    b: float
    c1: float
    c2: float


@dataclass(frozen=True)
class ReferenceDesign:
    """PID gains and notch coefficients of the reference design.

    Attributes
    ----------
    proportional, integral, derivative : float
        ``P, I, D`` [-].
    gain_adjust : float
        ``g_adjust`` [-] (the PID is divided by it).
    notch_ratio : int
        ``Ts / Tc`` (2).
    notches : tuple of NotchFilter
        In the series order of ``followdemo.m``.
    """

    proportional: float
    integral: float
    derivative: float
    gain_adjust: float
    notch_ratio: int
    notches: tuple[NotchFilter, ...]


def load_reference_design(path: str | Path | None = None) -> ReferenceDesign:
    """Read the reference design from the shipped ``nss_reference_controller.toml`` (or ``path``).

    Raises
    ------
    InvalidParameterError
        Missing file, table or key (named), or a non-finite / non-positive value.

    Examples
    --------
    >>> d = load_reference_design()
    >>> d.derivative, d.gain_adjust, [n.name for n in d.notches]
    (70.0, 1665.0, ['NF_4100', 'NF_8200', 'NF_12300', 'NF_5000'])
    """
    raw, name = read_data_toml(path, REFERENCE_FILE)
    pid, notch = raw.get("pid"), raw.get("notch")
    if not isinstance(pid, dict) or not isinstance(notch, dict):
        raise InvalidParameterError(f"{name} needs the tables [pid] and [notch]; see data/{REFERENCE_FILE}")

    def key(table: dict, tname: str, k: str):
        if k not in table:
            raise InvalidParameterError(f"{name}: [{tname}] has no key {k!r}; see data/{REFERENCE_FILE}")
        return table[k]

    gains = {k: check_finite(f"[pid] {k}", key(pid, "pid", k))
             for k in ("proportional", "integral", "derivative")}
    g_adj = check_positive("[pid] gain_adjust", key(pid, "pid", "gain_adjust"))
    ratio = check_int("[notch] sample_time_ratio", key(notch, "notch", "sample_time_ratio"))
    if ratio < 1:
        raise InvalidParameterError(f"{name}: [notch] sample_time_ratio must be >= 1, got {ratio}")
    notches = []
    for nm in key(notch, "notch", "order"):
        sec = notch.get(nm)
        if not isinstance(sec, dict):
            raise InvalidParameterError(
                f"{name}: the notch {nm!r} of [notch] order has no table [notch.{nm}]")
        notches.append(NotchFilter(nm, *(check_finite(f"[notch.{nm}] {c}", key(sec, f"notch.{nm}", c))
                                         for c in ("a1", "a2", "b", "c1", "c2"))))
    return ReferenceDesign(gains["proportional"], gains["integral"], gains["derivative"], g_adj, ratio,
                           tuple(notches))


def reference_pid(sample_time: float, design: ReferenceDesign | None = None) -> control.TransferFunction:
    """The PID at ``Ts`` [A/track]: ``[(P + D) z^2 + (I - P - 2 D) z + D] / [g_adjust (z^2 - z)]``."""
    d = design if design is not None else load_reference_design()
    ts = check_positive("sample_time", sample_time)
    P, I, D = d.proportional, d.integral, d.derivative  # noqa: E741
    num = np.array([P + D, I - P - 2 * D, D]) / d.gain_adjust
    return control.tf(num, [1.0, -1.0, 0.0], ts)


def notch_filter(notch: NotchFilter, control_sample_time: float) -> control.StateSpace:
    """One notch as its 2-state companion-form model at ``Tc`` [-]."""
    tc = check_positive("control_sample_time", control_sample_time)
    return control.ss([[notch.a1, notch.a2], [1.0, 0.0]], [[notch.b], [0.0]], [[notch.c1, notch.c2]],
                      [[notch.b]], tc)


def reference_notch_chain(control_sample_time: float, design: ReferenceDesign | None = None
                          ) -> control.StateSpace:
    """The series connection of the four notches at ``Tc = Ts/2`` (8 states) [-]."""
    d = design if design is not None else load_reference_design()
    chain = None
    for n in d.notches:
        nf = notch_filter(n, control_sample_time)
        chain = nf if chain is None else control.series(chain, nf)
    return chain


def notch_characteristics(notch: NotchFilter, control_sample_time: float, *, points: int = 200_001
                          ) -> dict:
    """Zero frequency [Hz], notch minimum [dB] and its frequency [Hz], DC gain [-] of one notch.

    The zero frequency is the angle of the numerator root ``b (z^2 + (c1 - a1) z + (c2 - a2))``
    over ``2 pi Tc``; the minimum is searched on a uniform grid of ``points`` up to the Nyquist
    frequency of ``Tc``.
    """
    tc = check_positive("control_sample_time", control_sample_time)
    num = notch.b * np.array([1.0, notch.c1 - notch.a1, notch.c2 - notch.a2])
    den = np.array([1.0, -notch.a1, -notch.a2])
    zero = np.roots(num)
    f_zero = float(np.max(np.abs(np.angle(zero)))) / (2 * math.pi * tc)
    f = np.linspace(0.0, 0.5 / tc, points)
    z = np.exp(2j * math.pi * f * tc)
    mag = np.abs(np.polyval(num, z) / np.polyval(den, z))
    i = int(np.argmin(mag))
    return {"zero_hz": f_zero, "min_db": float(20 * math.log10(mag[i])), "min_hz": float(f[i]),
            "dc_gain": float(np.polyval(num, 1.0) / np.polyval(den, 1.0))}


@dataclass(frozen=True)
class CaseResults:
    """The evaluation of one design on every case.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per case in ``evperf.m`` order (loop gains 1, 1.1, 0.9 outer, model inner):
        ``model`` (1-based), ``loop_gain``, ``stable``, ``spectral_radius``, ``crossover_hz``,
        ``gain_margin_db`` (and where, ``gain_margin_hz``), ``phase_margin_deg`` (``phase_margin_hz``),
        ``sensitivity_peak_db`` (see :class:`~.margins.DiscreteMargins`), ``nrpe_3sigma`` [%TP],
        ``rpe_pp`` [%TP], ``tpe_pp`` [%TP] (NaN metrics for an unstable case).
    summary : pandas.DataFrame
        Mean and worst case (max, or min for the margins) of the numeric columns over the
        stable cases, with ``n_cases`` and ``n_stable``.
    version : int
    revolutions : int
    """

    table: pd.DataFrame
    summary: pd.DataFrame
    version: int
    revolutions: int


def _summary(table: pd.DataFrame) -> pd.DataFrame:
    stable = table[table["stable"]]
    worst_max = ["spectral_radius", "sensitivity_peak_db", "nrpe_3sigma", "rpe_pp", "tpe_pp"]
    worst_min = ["gain_margin_db", "phase_margin_deg"]
    cols = ["crossover_hz"] + worst_min + worst_max
    worst = pd.concat([stable[worst_min].min(), stable[worst_max].max()])
    rows = {"mean": stable[cols].mean(), "worst": worst,
            "min": stable[cols].min(), "max": stable[cols].max()}
    out = pd.DataFrame(rows).T[cols]
    out["n_cases"] = len(table)
    out["n_stable"] = int(table["stable"].sum())
    return out


def _picklable(sys) -> tuple:
    """``(A, B, C, D, dt)`` arrays of a SISO model (python-control models do not pickle; worker
    processes receive these and rebuild the same ``control.StateSpace``)."""
    ss = control.ss(sys)
    return (*(np.array(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D)), ss.dt)


def _case_row(*, model: int, plant: tuple, loop_gain: float, sample_time: float, input_sample_time: float,
              input_delay: float, slow_controller, fast_controller, output_disturbance: np.ndarray,
              force: np.ndarray, discard_s: float, sectors: int, margins: bool) -> dict:
    """One row of :attr:`CaseResults.table`: stability, margins and PES metrics of one case.

    Top level (a worker process imports it by name); the arguments are those of
    :func:`~.loop.build_case_loop` (the models as the arrays of :func:`_picklable`), the padded
    disturbances of :func:`~.loop.simulate_pes` and the evaluation's ``discard_s`` [s] and ``sectors``.
    """
    plant, slow_controller, fast_controller = (control.ss(*m) for m in (plant, slow_controller,
                                                                        fast_controller))
    case = build_case_loop(plant, sample_time=sample_time, input_sample_time=input_sample_time,
                           input_delay=input_delay, loop_gain=loop_gain, slow_controller=slow_controller,
                           fast_controller=fast_controller)
    row = {"model": model, "loop_gain": loop_gain, "stable": case.stable,
           "spectral_radius": case.spectral_radius}
    nan = math.nan
    row.update(crossover_hz=nan, gain_margin_db=nan, gain_margin_hz=nan, phase_margin_deg=nan,
               phase_margin_hz=nan, sensitivity_peak_db=nan, nrpe_3sigma=nan, rpe_pp=nan, tpe_pp=nan)
    if case.stable:
        if margins:
            m = discrete_margins(case)
            row.update(crossover_hz=m.crossover_hz, gain_margin_db=m.gain_margin_db,
                       gain_margin_hz=m.gain_margin_hz, phase_margin_deg=m.phase_margin_deg,
                       phase_margin_hz=m.phase_margin_hz, sensitivity_peak_db=m.sensitivity_peak_db)
        metrics = evaluate_pes(simulate_pes(case, output_disturbance, force), sample_time,
                               discard_s=discard_s, sectors=sectors)
        row.update(nrpe_3sigma=metrics.nrpe_3sigma, rpe_pp=metrics.rpe_pp, tpe_pp=metrics.tpe_pp)
    return row


def evaluate_cases(version: int = 2, *, slow_controller=None, fast_controller=None, revolutions: int = 1000,
                   disturbances: Disturbances | None = None,
                   disturbance_parameters: DisturbanceParameters | None = None, seeds: dict | None = None,
                   discard_s: float = 10e-3, margins: bool = True, executor: str = "serial",
                   max_workers: int | None = None, scheduler_address: str | None = None) -> CaseResults:
    """Evaluate a design on every perturbed plant and loop gain (``evperf.m``, ``robust_sw = 1``).

    Parameters
    ----------
    version : {2, 1}
        Plant parameter version: 18 models x 3 gains = 54 cases (v2) or 10 x 3 = 30 (v1).
    slow_controller : control.StateSpace or TransferFunction, optional
        SISO at ``Ts`` from ``e = -PES`` to ``u_s`` (default: the reference PID); a DO acting on
        the PES in parallel with the PID enters as the sum ``PID + C_DO``.
    fast_controller : control.StateSpace or TransferFunction, optional
        SISO at ``Tu = Ts/2`` on the held ``u_s`` (default: the reference notch chain).
    revolutions : int
        Simulated revolutions (1000 in the benchmark).
    disturbances : Disturbances, optional
        A ready realization (then ``revolutions`` and ``seeds`` are ignored).
    disturbance_parameters : DisturbanceParameters, optional
        Default: the shipped file.
    seeds : dict, optional
        Any of ``seed_force``, ``seed_sensor``, ``seed_flutter``, ``seed_rro`` for
        :func:`~.disturbances.generate_disturbances` (default 1, 2, 3, 4).
    discard_s : float
        Initial time discarded by the evaluation [s] (10 ms).
    margins : bool
        Compute the margins (the PES metrics alone are cheaper).
    executor : {"serial", "process", "dask"}
        Where the cases run, through :func:`dostudy.studies.sweep.sweep`; the table does not
        depend on it.  Default ``"serial"``: one case takes 0.2-0.4 s at 1000 revolutions,
        while each worker process starts a fresh interpreter (2-5 s of imports) and receives the
        disturbance realization (5.3 MB per case at 1000 revolutions).  On the project's shared
        2-core machine ``"process"`` (2 workers) was slower than ``"serial"`` even for the full
        v2 evaluation (19-34 s against 10-24 s); it pays off with more cores, or ``"dask"`` on a
        cluster.
    max_workers : int, optional
        Worker processes (``"process"`` and a local dask cluster).
    scheduler_address : str, optional
        A running dask scheduler (``executor="dask"``).

    Returns
    -------
    CaseResults
    """
    plants = nss_plants(version)
    p = plants.params
    ts, tu = p.sample_time, p.input_sample_time
    ks = slow_controller if slow_controller is not None else reference_pid(ts)
    kf = fast_controller if fast_controller is not None else reference_notch_chain(tu)
    if disturbances is None:
        extra = dict(seeds or {})
        allowed = {"seed_force", "seed_sensor", "seed_flutter", "seed_rro"}
        if set(extra) - allowed:
            raise InvalidParameterError(
                f"seeds has unknown keys {sorted(set(extra) - allowed)}; use {sorted(allowed)}")
        disturbances = generate_disturbances(disturbance_parameters, p, revolutions=revolutions, **extra)
    # Simulink runs to t = N Ts: one more PES sample, with every disturbance zero after its last sample
    d_out = np.append(disturbances.output_disturbance, 0.0)
    force = np.append(disturbances.force, np.zeros(round(ts / tu)))
    common = dict(sample_time=ts, input_sample_time=tu, input_delay=plants.input_delay,
                  slow_controller=_picklable(ks), fast_controller=_picklable(kf), output_disturbance=d_out,
                  force=force, discard_s=discard_s,
                  sectors=p.sectors, margins=margins)
    cases = [dict(model=model, plant=_picklable(plant), loop_gain=g, **common)
             for g in nss_loop_gains(p) for model, plant in enumerate(plants.P_pert, start=1)]
    rows = sweep(_case_row, cases, executor=executor, max_workers=max_workers,
                 scheduler_address=scheduler_address, as_frame=False)
    table = pd.DataFrame(rows)
    return CaseResults(table, _summary(table), version, disturbances.n_samples // p.sectors)

"""The practitioner's baseline: re-tune the reference PID instead of adding a DO.

The add-on DO of :mod:`.improved` is, as a whole, one feedback controller ``K(Q)`` (the Youla
parametrization centred at the PID), so the fair question is not "DO or feedback?" but "does the
extra order buy anything that the PID's own three gains cannot?".  :func:`retuned_pid` answers it
with the DO's own rules: the same objective (the blend of worst-case and nominal PES standard
deviation, on the same grid and disturbance spectra), the same sensitivity limit on every case,
stability of every rebuilt loop, and the notch chain, the sample time and the structure of the
reference PID kept.  Only ``P``, ``I`` and ``D`` move.

Search: Nelder-Mead on the logarithms of the three gains relative to the reference (scale-free,
the gains stay positive) over an extended-value objective (``inf`` outside the feasible set), in
two phases: first the largest sensitivity-limit excess is driven to zero (when the reference
itself breaks the limit, as on version 1), then the objective is minimized among feasible gains.
Stability is read from the poles of every rebuilt lifted loop at each evaluation, not from the
grid.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd
from scipy import optimize

from ...errors import InvalidParameterError
from ...validation import check_int, check_positive
from .config import IMPROVED_DO_CONFIG, ImprovedDOConfig
from .designs import NSSDesign, benchmark_plants
from .disturbances import load_disturbance_parameters
from .evaluation import stationary_pes_variance
from .improved import DesignProblem, case_responses, design_problem, realized_case_loops
from .margins import discrete_margins
from .reference import ReferenceDesign, load_reference_design, reference_pid

__all__ = ["RetuneOptions", "RetunedPID", "retuned_pid", "pid_grid_metrics", "practitioner_table",
           "PRACTITIONER_COLUMNS"]


@dataclass(frozen=True)
class RetuneOptions:
    """Search options of :func:`retuned_pid` (frozen).

    Attributes
    ----------
    max_evaluations : int
        Objective evaluations per phase (each rebuilds every case's loop).
    x_tolerance : float
        Nelder-Mead's simplex size at convergence, in the log of the gains [-] (1e-3: 0.1 %).
    initial_step : float
        Initial simplex edge in the log of the gains [-] (0.2: gains x 1.22).
    scale_bounds : tuple of float
        Each gain stays within these multiples of the reference's [-]: (0.25, 4).  The objective is
        the stationary random PES, which does not see a bias or the RRO: unbounded, the search
        drives the integral gain to zero (1e-13 of the reference on v2, worst case 8.68 %TP), a PID
        no drive would ship.
    """

    max_evaluations: int = 300
    x_tolerance: float = 1e-3
    initial_step: float = 0.2
    scale_bounds: tuple = (0.25, 4.0)

    def __post_init__(self) -> None:
        if check_int("max_evaluations", self.max_evaluations) < 10:
            raise InvalidParameterError("max_evaluations must be >= 10")
        check_positive("x_tolerance", self.x_tolerance)
        check_positive("initial_step", self.initial_step)
        lo, hi = (check_positive("scale_bounds", b) for b in self.scale_bounds)
        if not lo < 1.0 < hi:
            raise InvalidParameterError(
                f"scale_bounds must bracket the reference (lo < 1 < hi), got {self.scale_bounds!r}")


@dataclass(frozen=True, eq=False)
class RetunedPID:
    """The re-tuned PID and what the search saw.

    Attributes
    ----------
    design : NSSDesign
        ``slow_controller`` is the re-tuned PID (the notch chain stays in the lifted plant).
    gains : tuple of float
        ``(P, I, D)`` [-] (divided by the reference's ``g_adjust`` like the reference's).
    scale : numpy.ndarray
        ``gains / reference gains`` [-].
    rms : numpy.ndarray
        Grid PES standard deviation of every case [track] (benchmark order).
    sensitivity_peak_db : float
        Largest ``|S|`` over the cases on the grid [dB].
    feasible : bool
        Every rebuilt loop stable and the sensitivity limit met.
    evaluations : int
    """

    design: NSSDesign
    gains: tuple
    scale: np.ndarray
    rms: np.ndarray
    sensitivity_peak_db: float
    feasible: bool
    evaluations: int


@functools.lru_cache(maxsize=2)
def _grid(version: int, grid_points: int) -> tuple[DesignProblem, np.ndarray]:
    prob = design_problem(version, grid_points)
    G = np.array(case_responses(version, np.exp(1j * prob.theta)))
    G.setflags(write=False)
    return prob, G


def _pid_response(design: ReferenceDesign, z: np.ndarray) -> np.ndarray:
    P, I, D = design.proportional, design.integral, design.derivative  # noqa: E741
    num = np.array([P + D, I - P - 2 * D, D]) / design.gain_adjust
    return np.polyval(num, z) / (z * (z - 1.0))


def pid_grid_metrics(
    gains, version: int = 2, *, config: ImprovedDOConfig = IMPROVED_DO_CONFIG
) -> tuple[np.ndarray, float]:
    """``(rms per case [track], worst |S| [dB])`` of the PID ``gains = (P, I, D)`` on the design grid.

    ``S_i = 1/(1 + G_i K)`` with ``G_i`` the held-input path of case ``i`` (notches, loop gain,
    ZOH and delay inside) and ``K`` the PID at ``Ts``; ``rms_i^2 = sum w Phi_i |S_i|^2``.
    """
    prob, G = _grid(version, config.grid_points)
    ref = load_reference_design()
    d = dataclasses.replace(ref, proportional=gains[0], integral=gains[1], derivative=gains[2])
    K = _pid_response(d, np.exp(1j * prob.theta))
    S = 1.0 / (1.0 + G * K[None, :])
    phi = np.array([c.spectrum for c in prob.cases])
    rms = np.sqrt(np.sum(prob.weights[None, :] * phi * np.abs(S) ** 2, axis=1))
    return rms, 20 * math.log10(float(np.max(np.abs(S))))


def retuned_pid(
    version: int = 2,
    *,
    config: ImprovedDOConfig = IMPROVED_DO_CONFIG,
    options: RetuneOptions = RetuneOptions(),
) -> RetunedPID:
    """Re-tune ``P, I, D`` for the add-on DO's objective and limits (module docstring).

    Returns
    -------
    RetunedPID
        ``feasible`` is ``False`` when no gains found meet the limit (the least-excess gains are
        returned, with their peak).
    """
    ref = load_reference_design()
    ref_gains = np.array([ref.proportional, ref.integral, ref.derivative])
    if np.any(ref_gains <= 0):
        raise InvalidParameterError("the reference PID's gains must be positive to search their logarithms")
    ts = benchmark_plants(version).params.sample_time
    lam = config.nominal_weight
    count = [0]

    def controller(x) -> control.StateSpace:
        g = ref_gains * np.exp(x)
        d = dataclasses.replace(ref, proportional=g[0], integral=g[1], derivative=g[2])
        return control.ss(reference_pid(ts, d))

    @functools.lru_cache(maxsize=4096)
    def evaluate(key: tuple) -> tuple[bool, np.ndarray, float]:
        count[0] += 1
        x = np.array(key)
        stable = all(c.stable for c in realized_case_loops(controller(x), version))
        rms, peak = pid_grid_metrics(ref_gains * np.exp(x), version, config=config)
        return stable, rms, peak

    def excess(x) -> float:
        stable, _, peak = evaluate(tuple(np.round(x, 12)))
        return max(peak - config.sensitivity_peak_db, 0.0) if stable else math.inf

    def score(x) -> float:
        stable, rms, peak = evaluate(tuple(np.round(x, 12)))
        if not stable or peak > config.sensitivity_peak_db:
            return math.inf
        return (1.0 - lam) * float(rms.max()) + lam * float(rms[0])

    bounds = optimize.Bounds(*(np.full(3, math.log(b)) for b in options.scale_bounds))
    step = options.initial_step * np.eye(3)
    nm = {"xatol": options.x_tolerance, "fatol": 0.0, "maxfev": options.max_evaluations}
    x = np.zeros(3)
    if excess(x) > 0:
        res = optimize.minimize(excess, x, method="Nelder-Mead", bounds=bounds,
                                options={**nm, "initial_simplex": np.vstack([x, x + step])})
        x = res.x
    feasible = excess(x) == 0.0
    if feasible:
        res = optimize.minimize(score, x, method="Nelder-Mead", bounds=bounds,
                                options={**nm, "initial_simplex": np.vstack([x, x + step])})
        if score(res.x) <= score(x):
            x = res.x
    stable, rms, peak = evaluate(tuple(np.round(x, 12)))
    gains = ref_gains * np.exp(x)
    design = NSSDesign("retuned_pid", version, "-", controller(x), info={"gains": tuple(gains)})
    return RetunedPID(design, tuple(float(g) for g in gains), np.exp(x), rms, peak,
                      bool(feasible and stable), count[0])


#: Columns of :func:`practitioner_table`.
PRACTITIONER_COLUMNS = (
    "version",
    "design",
    "controller states",
    "stable cases",
    "NRPE 3σ nominal [%TP]",
    "NRPE 3σ mean [%TP]",
    "NRPE 3σ worst [%TP]",
    "min GM [dB]",
    "min PM [deg]",
    "max |S| [dB]",
)


def practitioner_table(version: int, designs: dict, labels: dict | None = None) -> pd.DataFrame:
    """Exact stationary NRPE 3 sigma and margins of each design on every case of ``version``.

    One row per design (display strings; the NRPE from the Lyapunov equations of every rebuilt
    lifted loop, the margins on the unit circle; means, worst cases and margins over the stable
    cases, ``"–"`` when none is stable).  ``labels`` maps design names to display names.
    """
    if not designs:
        raise InvalidParameterError("give at least one design")
    params = load_disturbance_parameters()
    rows = []
    for name, d in designs.items():
        if not isinstance(d, NSSDesign):
            raise InvalidParameterError(f"{name!r} is not an NSSDesign")
        loops = realized_case_loops(d.slow_controller, version)
        ok = [c for c in loops if c.stable]
        nrpe = np.array([stationary_pes_variance(c, params).nrpe_3sigma for c in ok])
        margins = [discrete_margins(c) for c in ok]
        nominal_ok = loops[0].stable

        def fmt(values, spec, pick):
            return format(pick(values), spec) if len(values) else "–"

        rows.append({
            "version": f"v{version}",
            "design": (labels or {}).get(name, name),
            "controller states": str(control.ss(d.slow_controller).nstates),
            "stable cases": f"{len(ok)}/{len(loops)}",
            "NRPE 3σ nominal [%TP]": format(nrpe[0], ".2f") if nominal_ok else "unstable",
            "NRPE 3σ mean [%TP]": fmt(nrpe, ".2f", np.mean),
            "NRPE 3σ worst [%TP]": fmt(nrpe, ".2f", np.max),
            "min GM [dB]": fmt([m.gain_margin_db for m in margins], ".2f", min),
            "min PM [deg]": fmt([m.phase_margin_deg for m in margins], ".1f", min),
            "max |S| [dB]": fmt([m.sensitivity_peak_db for m in margins], ".1f", max),
        })
    return pd.DataFrame(rows, columns=list(PRACTITIONER_COLUMNS))

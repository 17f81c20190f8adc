"""The HDD study's pipeline: the three designs and their servo loops for one interpretation.

No DO, the conventional DO of Section 2.1 (low-pass Q) and the proposed DO (H-infinity Q of
eq. 13, realized by eq. 21 with the compensator of eq. 23) on the identified plant ``P_id``
with the outer loop of eq. (28).  Every number comes from :data:`~.config.CONFIG`; the designs
are cached per interpretation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import control

from ...do.conventional import conventional_do
from ...do.metric import CompensatorOptimum, optimize_compensator
from ...do.observer import DisturbanceObserver, do_controller
from ...lti.convert import relative_degree
from ...models.hdd import HDDModels, hdd_models
from ...models.weights import table2_weights
from ...servo.limits import StabilityLimit, baseline_bandwidth, conventional_do_stability_limit
from ...servo.loop import ServoLoop, servo_loop
from ...servo.outer import OuterLoop, outer_loop
from ...synthesis.design import QDesign, design_q
from .config import CONFIG
from .interpretation import Interpretation

__all__ = ["Study", "build_study"]


@dataclass(frozen=True)
class Study:
    """The three designs and their loops, for one interpretation.

    Attributes
    ----------
    models : dostudy.models.hdd.HDDModels
    W1, W2 : control.TransferFunction
        Weights of Table 2 (eq. 2).
    outer : dostudy.servo.outer.OuterLoop
    q_design : dostudy.synthesis.design.QDesign
        The certified Q filter (``.Q``, ``.Q_shifted``, ``.gamma``).
    compensator : dostudy.do.metric.CompensatorOptimum
        The compensator of eq. (23).
    proposed, conventional : dostudy.do.observer.DisturbanceObserver
        The proposed DO (eq. 21) and the conventional DO.
    baseline_bandwidth_hz : float
        Bandwidth of the conventional Q [Hz].
    stability_limit : dostudy.servo.limits.StabilityLimit
        Bandwidth above which the conventional DO destabilizes the real loop.
    loops : dict
        ``"none"``, ``"conventional"``, ``"proposed"`` -> :class:`dostudy.servo.loop.ServoLoop`.
    interpretation : Interpretation
    """

    models: HDDModels
    W1: control.TransferFunction
    W2: control.TransferFunction
    outer: OuterLoop
    q_design: QDesign
    compensator: CompensatorOptimum
    proposed: DisturbanceObserver
    conventional: DisturbanceObserver
    baseline_bandwidth_hz: float
    stability_limit: StabilityLimit
    loops: dict[str, ServoLoop]
    interpretation: Interpretation


@functools.lru_cache(maxsize=1)
def _base():
    m = hdd_models()
    W1, W2 = table2_weights()
    outer = outer_loop(
        m.P_n,
        m.P_id,
        crossover_hz=CONFIG.outer_crossover_hz,
        regulator_zeta=CONFIG.regulator_zeta,
        estimator_ratio=CONFIG.estimator_ratio,
        estimator_zeta=CONFIG.estimator_zeta,
    )
    return m, W1, W2, outer


@functools.lru_cache(maxsize=1)
def _q_design() -> QDesign:
    m, W1, W2, _ = _base()
    return design_q(m.P_id, m.P_n, W1, W2)


@functools.lru_cache(maxsize=4)
def _proposed(metric_loop: str, structure: str) -> tuple[CompensatorOptimum, DisturbanceObserver]:
    m, _, _, outer = _base()
    qd = _q_design()
    Pid_ss = control.ss(m.P_id)

    def open_loop(Ccomp):
        do = do_controller(qd, m.P_n, compensator=Ccomp)
        if metric_loop == "do":
            return do.open_loop(m.P_id)
        if structure == "parallel":
            return control.series(control.parallel(outer.C, do.C_DO), Pid_ss)
        return servo_loop(m.P_id, outer.C, do, structure=structure).L_total

    opt = optimize_compensator(
        open_loop,
        relative_degree(m.P_n),  # the compensator supplies the relative degree of P_n (eq. 19)
        tau_bounds=CONFIG.tau_bounds,
        alpha=CONFIG.alpha,
        zeta_bounds=CONFIG.zeta_bounds,
        n_tau=CONFIG.optimizer_n_tau,
        n_zeta=CONFIG.optimizer_n_zeta,
        n_starts=CONFIG.optimizer_n_starts,
        local_maxfev=CONFIG.optimizer_local_maxfev,
    )
    return opt, do_controller(qd, m.P_n, compensator=opt.compensator)


@functools.lru_cache(maxsize=4)
def _stability_limit(structure: str) -> StabilityLimit:
    m, _, _, outer = _base()
    return conventional_do_stability_limit(m.P_n, m.P_id, outer.C, structure=structure)


def build_study(**interpretation) -> Study:
    """Design (cached) and interconnect the three loops for one interpretation.

    Parameters
    ----------
    **interpretation
        Options of :class:`~.interpretation.Interpretation` (defaults documented there).

    Returns
    -------
    Study

    Examples
    --------
    >>> study = build_study()  # doctest: +SKIP
    >>> sorted(study.loops)  # doctest: +SKIP
    ['conventional', 'none', 'proposed']
    """
    it = Interpretation.of(**interpretation)
    m, W1, W2, outer = _base()
    opt, prop = _proposed(it.metric_loop, it.structure)
    lim = _stability_limit(it.structure)
    bw = baseline_bandwidth(
        it.baseline_rule,
        w1_cutoff_hz=CONFIG.w1_cutoff_hz,
        outer_crossover_hz=outer.crossover_hz,
        stability_limit_hz=lim.limit_hz,
    )
    conv = conventional_do(m.P_n, bandwidth_hz=bw)
    cls = {
        "none": servo_loop(m.P_id, outer.C),
        "conventional": servo_loop(m.P_id, outer.C, conv, structure=it.structure),
        "proposed": servo_loop(m.P_id, outer.C, prop, structure=it.structure),
    }
    return Study(m, W1, W2, outer, _q_design(), opt, prop, conv, bw, lim, cls, it)

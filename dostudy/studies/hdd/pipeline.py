"""The HDD study's pipeline: the three designs and their servo loops for one interpretation.

No DO, the conventional DO of Section 2.1 (low-pass Q) and the proposed DO (H-infinity Q of
eq. 13, realized by eq. 21 with the compensator of eq. 23) on the identified plant ``P_id``
with the outer loop of eq. (28).  Every number comes from :data:`~.config.CONFIG`; the designs
are cached per interpretation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import control

from ...do.conventional import conventional_do
from ...do.metric import CompensatorOptimum, nyquist_metrics, optimize_compensator
from ...do.observer import DisturbanceObserver, do_controller
from ...errors import VerificationError
from ...lti.convert import relative_degree
from ...models.hdd import HDDModels, hdd_models
from ...models.weights import table2_weights
from ...servo.limits import StabilityLimit, baseline_bandwidth, conventional_do_stability_limit
from ...servo.loop import ServoLoop, servo_loop
from ...servo.outer import OuterLoop, outer_loop
from ...synthesis.design import QDesign, design_q
from .baseline import equal_r1_bandwidth
from .config import CONFIG
from .design_level import DESIGN_LEVEL_PAPER, Realizability, noise_weight, q_rule_reasons, realizability
from .interpretation import Interpretation

__all__ = [
    "Study",
    "StudyBase",
    "study_base",
    "study_outer_loop",
    "build_study",
    "design_level_check",
    "realizable_level",
    "noise_gain_of",
    "realize_proposed",
    "q_design_at",
]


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
    baseline_note : str
        Why the baseline departs from its rule (empty when it does not): with
        ``baseline_rule="equal_r1"`` a proposed DO more robust than no DO cannot be matched
        by any conventional DO, and the baseline is then the conventional DO that costs
        ``1 - EQUAL_R1_CAP`` (1 %) of the outer loop's ``r1``.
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
    baseline_note: str = ""


#: With ``baseline_rule="equal_r1"``: the fraction of the outer loop's r1 kept by the baseline when
#: the proposed DO's r1 is out of reach (a conventional DO only lowers r1).
EQUAL_R1_CAP = 0.99


class StudyBase(NamedTuple):
    """What every design of the HDD study starts from.

    Attributes
    ----------
    models : HDDModels
        ``P_id``, ``P_n`` and the parameters of Table 1 (:func:`~dostudy.models.hdd_models`).
    W1, W2 : control.TransferFunction
        The weights of Table 2.
    outer : OuterLoop
        The outer controller designed on ``P_n`` at the study's crossover
        (:func:`~dostudy.servo.outer_loop`).
    """

    models: HDDModels
    W1: control.TransferFunction
    W2: control.TransferFunction
    outer: OuterLoop


@functools.lru_cache(maxsize=1)
def study_base() -> StudyBase:
    """The models, the Table 2 weights and the outer loop of :data:`CONFIG` (cached)."""
    m = hdd_models()
    W1, W2 = table2_weights()
    return StudyBase(m, W1, W2, study_outer_loop(CONFIG.outer_crossover_hz, m))


def study_outer_loop(crossover_hz: float, models: HDDModels | None = None) -> OuterLoop:
    """The outer controller of eq. (28) with the study's pole choices, at a crossover [Hz].

    The same design as :func:`study_base`'s (``CONFIG.regulator_zeta``, ``estimator_ratio``,
    ``estimator_zeta``) at another crossover: the outer loop re-tuned (:mod:`.fronts`).
    """
    m = hdd_models() if models is None else models
    return outer_loop(
        m.P_n,
        m.P_id,
        crossover_hz=crossover_hz,
        regulator_zeta=CONFIG.regulator_zeta,
        estimator_ratio=CONFIG.estimator_ratio,
        estimator_zeta=CONFIG.estimator_zeta,
    )


@functools.lru_cache(maxsize=16)
def _q_design(noise_gain: float = DESIGN_LEVEL_PAPER) -> QDesign:
    m, W1, W2, _ = study_base()
    return design_q(m.P_id, m.P_n, W1, W2, sensor_noise=noise_weight(noise_gain), **_q_synthesis())


def _q_synthesis() -> dict:
    """The synthesis keywords of the study's Q (:attr:`~.config.StudyConfig.q_method`)."""
    return dict(method=CONFIG.q_method, suboptimality=CONFIG.q_suboptimality)


@functools.lru_cache(maxsize=32)
def _proposed(metric_loop: str, structure: str, noise_gain: float = DESIGN_LEVEL_PAPER
              ) -> tuple[CompensatorOptimum, DisturbanceObserver]:
    return realize_proposed(_q_design(noise_gain), metric_loop, structure)


def realize_proposed(qd: QDesign, metric_loop: str = "total", structure: str = "parallel"
                     ) -> tuple[CompensatorOptimum, DisturbanceObserver]:
    """The compensator of eq. (23) for a designed Q and the realized proposed DO (eq. 21).

    Parameters
    ----------
    qd : dostudy.synthesis.design.QDesign
    metric_loop : {"total", "do"}
        The open loop ``M`` is maximized on (interpretation (a)).
    structure : {"parallel", "conventional"}
        The wiring (interpretation (b)).
    """
    m, _, _, outer = study_base()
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


def q_design_at(noise_gain: float = DESIGN_LEVEL_PAPER, **synthesis_options) -> QDesign:
    """The HDD Q at a sensor-noise level, with optional synthesis options (e.g. ``suboptimality``).

    The options override the study's (:attr:`~.config.StudyConfig.q_method` and
    ``q_suboptimality``); LMI options need ``method="lmi"``.
    """
    if not synthesis_options:
        return _q_design(float(noise_gain))
    m, W1, W2, _ = study_base()
    options = {**_q_synthesis(), **synthesis_options}
    return design_q(m.P_id, m.P_n, W1, W2, sensor_noise=noise_weight(noise_gain), **options)


def design_level_check(noise_gain: float) -> Realizability:
    """The realizability rule (:mod:`.design_level`) at one level, with the default realization.

    The DO is realized as the study's default does (compensator of eq. 23 on the total loop,
    parallel wiring), because the rule judges ``C_DO`` and the compensator shapes it.
    """
    _, _, _, outer = study_base()
    _, do = _proposed("total", "parallel", float(noise_gain))
    return realizability(_q_design(float(noise_gain)), do, outer.C, noise_gain=noise_gain)


@functools.lru_cache(maxsize=1)
def realizable_level() -> float:
    """The noise gain of the study's default Q: the first level of the ladder that passes.

    The paper's own problem is tried first, then ``CONFIG.noise_weight_gains`` in order.

    Raises
    ------
    VerificationError
        No level passes the rule (then relax the thresholds in :class:`~.config.StudyConfig`
        or extend the ladder); the message lists why each level failed.
    """
    failures = []
    for g in (DESIGN_LEVEL_PAPER, *CONFIG.noise_weight_gains):
        # part 1 (Q alone) first: a DO is realized (a compensator search) only when it passes
        reasons = q_rule_reasons(_q_design(float(g)).Q) or design_level_check(g).reasons
        if not reasons:
            return float(g)
        failures.append(f"level {g:g}: " + "; ".join(reasons))
    raise VerificationError("no design level passes the realizability rule: " + " | ".join(failures))


def noise_gain_of(design_level: str) -> float:
    """The sensor-noise gain of a ``design_level`` option (``"paper"`` -> 0)."""
    return DESIGN_LEVEL_PAPER if design_level == "paper" else realizable_level()


@functools.lru_cache(maxsize=8)
def _stability_limit(structure: str, family: str = "butterworth") -> StabilityLimit:
    m, _, _, outer = study_base()
    return conventional_do_stability_limit(m.P_n, m.P_id, outer.C, structure=structure, family=family)


@functools.lru_cache(maxsize=16)
def _equal_r1(target_r1: float, family: str, structure: str):

    m, _, _, outer = study_base()
    return equal_r1_bandwidth(m.P_n, m.P_id, outer.C, target_r1, family=family, structure=structure)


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
    m, W1, W2, outer = study_base()
    gain = noise_gain_of(it.design_level)
    opt, prop = _proposed(it.metric_loop, it.structure, gain)
    lim = _stability_limit(it.structure, it.baseline_family)
    proposed_loop = servo_loop(m.P_id, outer.C, prop, structure=it.structure)
    none_loop = servo_loop(m.P_id, outer.C)
    note = ""
    if it.baseline_rule == "equal_r1":
        # same robustness as the proposed DO: the total loop's distance to -1 matched
        target = nyquist_metrics(proposed_loop.L_total).r1
        r1_none = nyquist_metrics(none_loop.L_total).r1
        if target >= EQUAL_R1_CAP * r1_none:
            # every conventional DO lowers r1 below the outer loop's: none can match a proposed
            # DO that is more robust than no DO; take the one that costs 1 % of r1 (stated rule)
            note = (f"the proposed DO's r1 {target:.4f} is above what any conventional DO reaches "
                    f"(no DO: {r1_none:.4f}); baseline at r1 = {EQUAL_R1_CAP:g} x {r1_none:.4f}")
            target = EQUAL_R1_CAP * r1_none
        bw = _equal_r1(float(target), it.baseline_family, it.structure).bandwidth_hz
    else:
        bw = baseline_bandwidth(
            it.baseline_rule,
            w1_cutoff_hz=CONFIG.w1_cutoff_hz,
            outer_crossover_hz=outer.crossover_hz,
            stability_limit_hz=lim.limit_hz,
        )
    conv = conventional_do(m.P_n, bandwidth_hz=bw, family=it.baseline_family)
    cls = {
        "none": none_loop,
        "conventional": servo_loop(m.P_id, outer.C, conv, structure=it.structure),
        "proposed": proposed_loop,
    }
    return Study(m, W1, W2, outer, _q_design(gain), opt, prop, conv, bw, lim, cls, it, note)

"""The design pipeline of ``python -m dostudy design``: the HDD study's stages for any plant.

The stages follow :mod:`dostudy.studies.hdd.pipeline` and call the library for every step:

1. *models*: ``P_id``, ``P_n`` from the configuration; for a discrete design both sampled by
   :func:`~dostudy.lti.sampling.zoh_with_delay` (ZOH with the input delay);
2. *classify*: the Table 3 row of ``P_n`` (in ``s``, and of ``P_n,d`` in ``z``);
3. *Q design*: :func:`~dostudy.synthesis.design.design_q` (continuous, or discrete with ``dt``);
4. *outer controller*: eq. (28) by :func:`~dostudy.servo.outer.outer_loop`, or the explicit one;
   on a discrete design a continuous controller is Tustin-discretized (prewarped at the crossover
   for the observer rule);
5. *compensator*: the eq. (23) search (:func:`~dostudy.do.metric.optimize_compensator`) where the
   model type needs one, a fixed low-pass, or none;
6. *disturbance observer*: :func:`~dostudy.do.observer.do_controller`;
7. *checks*, independent of the results above: Theorem 1 recomputed on the designed ``P`` and
   ``Q``; the closed-loop poles of the interconnection without and with the DO (continuous:
   :func:`~dostudy.servo.loop.servo_loop`; discrete: the loop rebuilt in ``z`` here, because
   ``servo_loop`` is continuous-only) and the margins ``r1``, GM, PM of the loop broken at the
   plant input (:func:`~dostudy.do.metric.nyquist_metrics`; in ``z`` on the exact bilinear image
   :func:`~dostudy.lti.discrete.cayley_to_continuous`, which keeps every value on the unit circle
   and maps the frequencies by ``w T = 2 atan(v)``); the pole verdict and the margin engine's own
   stability verdict must agree;
8. *export model*: the discrete ``C_DO`` (or a Tustin image of a continuous one at the
   ``[sampling]`` rate);
9. *evaluation* (``[evaluation]``, NSS benchmark plants only): the benchmark's PES metrics of every
   case without and with the DO (:func:`~dostudy.studies.nss.evaluate_cases`).

A multirate configuration (an NSS benchmark plant, a fast controller or a fast input rate; see
:mod:`dostudy.app.multirate`) designs the DO on the lifted Ts-rate plant, and its total-loop check
is the whole lifted loop (:func:`~dostudy.studies.nss.build_case_loop`): eigenvalues of every
state, margins of ``L = K_s G`` at ``Ts`` by the discrete margin engine.

A stage that raises stops the pipeline with :class:`DesignFailure` (which stage and why); failed
checks are collected in :attr:`DesignResult.failures` so that the report still shows them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np

from ..do.compensator import CompensatorSpec
from ..do.metric import CompensatorOptimum, NyquistMetrics, nyquist_metrics, optimize_compensator
from ..do.observer import DisturbanceObserver, do_controller
from ..errors import DostudyError, ModelError
from ..lti.convert import relative_degree, ss_matrices
from ..lti.discrete import cayley_to_continuous, spectral_radius
from ..lti.freqresp import freqresp
from ..lti.sampling import zoh_with_delay
from ..models.classify import ModelType, classify
from ..servo.loop import servo_loop
from ..servo.outer import OuterLoop, outer_loop
from ..studies.nss.margins import DiscreteMargins
from ..synthesis.design import QDesign, Theorem1Check, design_q, theorem1_check
from .config import DesignConfig
from .multirate import benchmark_margins, evaluate_benchmark, lifted_loop, lifted_models

__all__ = ["DesignFailure", "LoopCheck", "DesignResult", "Stages", "run_pipeline"]


class DesignFailure(DostudyError):
    """A pipeline stage failed; ``stage`` names it, the message says why."""

    def __init__(self, stage: str, reason: str):
        super().__init__(f"design failed at stage '{stage}': {reason}")
        self.stage = stage
        self.reason = reason


@dataclass(frozen=True)
class LoopCheck:
    """Stability and margins of one servo loop (loop broken at the plant input).

    Attributes
    ----------
    label : str
        ``"no DO"`` or ``"with DO"``.
    stable : bool
        All poles of the interconnection inside the stability region.
    pole_measure : float
        ``max Re(p)`` [rad/s] (continuous) or ``max |z|`` (discrete) of those poles.
    n_poles : int
        Number of closed-loop poles (states of plant, controllers and DO).
    metrics : NyquistMetrics
        ``r1``, ``r2``, gain and phase margins of the open loop (in ``z``: of its bilinear image).
    crossover_hz, gm_hz : float
        Gain crossover and gain-margin frequency [Hz] on the real frequency axis.
    discrete : DiscreteMargins or None
        Multirate loops: the benchmark's margins of ``L = K_s G`` at ``Ts`` (upper gain margin,
        sensitivity peak; :func:`~dostudy.studies.nss.discrete_margins`), ``None`` otherwise or
        for an unstable loop.
    """

    label: str
    stable: bool
    pole_measure: float
    n_poles: int
    metrics: NyquistMetrics
    crossover_hz: float
    gm_hz: float
    discrete: DiscreteMargins | None = None

    @property
    def agrees(self) -> bool:
        """The pole verdict equals the margin engine's closed-loop verdict."""
        return bool(self.stable) == bool(self.metrics.closed_loop_stable)


@dataclass(frozen=True)
class DesignResult:
    """Everything the report shows (see the module docstring for the stages).

    Attributes
    ----------
    config : DesignConfig
    P_id, P_n : control LTI
        Continuous-time models [rad/s].
    P_id_loop, P_n_loop : control LTI
        The models the DO and the loop use: ``P_id``, ``P_n`` or their ZOH images in ``z``.
    dt : float
        Sample time [s] of the design (``0.0``: continuous).
    nominal_type, nominal_type_z : ModelType, ModelType or None
        Table 3 row of ``P_n`` and (discrete design) of ``P_n,d``.
    q : QDesign
    theorem1 : Theorem1Check
        Recomputed by :func:`~dostudy.synthesis.design.theorem1_check` on ``q``'s ``P`` and ``Q``.
    outer : OuterLoop or None
        The eq. (28) design (``rule = "observer"``).
    C : control LTI
        Outer controller on the loop's time base (``u_C = -C y``).
    compensator : CompensatorOptimum or None
        The eq. (23) search result.
    compensator_tf : control.TransferFunction or None
        The compensator used (continuous; mapped to ``z`` by the DO assembly).
    compensator_note : str
    do : DisturbanceObserver
    loops : dict
        ``"no_do"``, ``"with_do"`` -> :class:`LoopCheck`.
    freq_hz : numpy.ndarray
        Grid of :attr:`responses` [Hz].
    responses : dict
        Complex responses on ``freq_hz``: ``"Q"``, ``"C_DO"``, ``"C"``, ``"S_no_do"``,
        ``"S_with_do"`` (``S = 1/(1 + L)``).
    export_model : control LTI or None
        Discrete ``C_DO`` to export (``None``: nothing to export, see ``export_note``).
    export_note : str
    timings : tuple of (str, float)
        Stage name and wall time [s].
    failures : tuple of str
        Failed checks (empty on success).
    evaluation : dict or None
        ``[evaluation]``: ``"no DO"``, ``"with DO"`` -> ``{"results": CaseResults, "nominal": row}``
        (:func:`~dostudy.app.multirate.evaluate_benchmark`).
    """

    config: DesignConfig
    P_id: object
    P_n: object
    P_id_loop: object
    P_n_loop: object
    dt: float
    nominal_type: ModelType
    nominal_type_z: ModelType | None
    q: QDesign
    theorem1: Theorem1Check
    outer: OuterLoop | None
    C: object
    compensator: CompensatorOptimum | None
    compensator_tf: object
    compensator_note: str
    do: DisturbanceObserver
    loops: dict
    freq_hz: np.ndarray
    responses: dict
    export_model: object
    export_note: str
    timings: tuple = field(default=())
    failures: tuple = field(default=())
    evaluation: dict | None = None


class Stages:
    """Runs named stages, timing them and reporting progress lines ``(stage, elapsed s)``."""

    def __init__(self, progress: Callable[[str], None] | None):
        self.progress = progress or (lambda line: None)
        self.start = time.perf_counter()
        self.timings: list[tuple[str, float]] = []

    def __call__(self, name: str, fn: Callable):
        self.progress(f"{name} ...")
        t0 = time.perf_counter()
        try:
            out = fn()
        except DesignFailure:
            raise
        except DostudyError as exc:
            raise DesignFailure(name, f"{type(exc).__name__}: {exc}") from exc
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise DesignFailure(name, f"{type(exc).__name__}: {exc}") from exc
        dt = time.perf_counter() - t0
        self.timings.append((name, dt))
        self.progress(f"{name} done in {dt:.2f} s (total {time.perf_counter() - self.start:.2f} s)")
        return out


def _margins(L, dt: float) -> tuple[NyquistMetrics, float, float]:
    """Metrics of ``L`` and its crossover / gain-margin frequencies [Hz] (discrete: via the bilinear map)."""
    if dt == 0.0:
        met = nyquist_metrics(L)
        return met, met.margins.crossover_w / (2 * math.pi), met.w_gm / (2 * math.pi)
    A, B, C, D = ss_matrices(control.ss(L))
    for infinity in (-1, 1):  # z = -1 or z = +1 to infinity, whichever is not a pole (lti.discrete)
        try:
            met = nyquist_metrics(control.ss(*cayley_to_continuous(A, B, C, D, infinity=infinity)))
        except ModelError:
            continue

        def to_hz(v, inf=infinity):
            theta = 2 * math.atan(v) if inf == -1 else math.pi - 2 * math.atan(v)
            return theta / dt / (2 * math.pi) if math.isfinite(theta) else math.nan

        return met, to_hz(met.margins.crossover_w), to_hz(met.w_gm)
    raise ModelError("the open loop has poles at both z = 1 and z = -1: no bilinear image to judge")


def _loop_check(label: str, P, C_tot, dt: float, do=None, C=None) -> LoopCheck:
    if dt == 0.0:
        sl = servo_loop(P, C, do)
        poles, stable, measure = sl.poles, sl.stable, sl.spectral_abscissa
        L = sl.L_total
    else:
        # the sampled loop u = -C_tot y around P_id,d, rebuilt in z (servo_loop is continuous-only)
        Pd, Cd = control.ss(P), control.ss(C_tot)
        cl = control.feedback(Pd, Cd, sign=-1)
        A = np.asarray(cl.A, dtype=float)
        poles = np.linalg.eigvals(A) if A.size else np.array([])
        measure = spectral_radius(A) if A.size else 0.0
        stable = bool(measure < 1.0)
        L = control.series(Cd, Pd)
    met, f_c, f_gm = _margins(L, dt)
    return LoopCheck(label, bool(stable), float(measure), int(poles.size), met, f_c, f_gm)


def _lifted_check(label: str, cfg: DesignConfig, K_s, dt: float) -> LoopCheck:
    """The total-loop check of a multirate design: the whole lifted loop with ``K_s`` at ``Ts``."""
    bl = benchmark_margins(lifted_loop(cfg, K_s))
    met, f_c, f_gm = _margins(bl.open_loop, dt)
    return LoopCheck(label, bl.case.stable, bl.case.spectral_radius, bl.case.closed_loop.n, met, f_c, f_gm,
                     bl.margins)


def _outer(cfg: DesignConfig, P_id, P_n, dt: float):
    o = cfg.outer
    if o.rule == "observer":
        ol = outer_loop(P_n, P_id, crossover_hz=o.crossover_hz, regulator_zeta=o.regulator_zeta,
                        estimator_ratio=o.estimator_ratio, estimator_zeta=o.estimator_zeta)
        C = ol.C
        if dt > 0:
            C = control.sample_system(control.ss(C), dt, method="tustin",
                                      prewarp_frequency=2 * math.pi * o.crossover_hz)
        return ol, C
    C = o.controller
    if dt > 0 and o.domain == "s":
        C = control.sample_system(C, dt, method="tustin")
    return None, C


def _grid(cfg: DesignConfig, dt: float) -> np.ndarray:
    out = cfg.output
    f_hi_default = 0.999 * 0.5 / dt if dt > 0 else 1.0e5
    f_lo = out.f_min_hz if out.f_min_hz is not None else 1.0
    f_hi = out.f_max_hz if out.f_max_hz is not None else f_hi_default
    if dt > 0:
        f_hi = min(f_hi, 0.999 * 0.5 / dt)
    if not f_lo < f_hi:
        raise DesignFailure("frequency grid", f"f_min_hz {f_lo:g} Hz is not below f_max_hz {f_hi:g} Hz "
                            "(for a discrete design f_max is at most the Nyquist frequency)")
    return np.geomspace(f_lo, f_hi, out.n_points)


def run_pipeline(cfg: DesignConfig, progress: Callable[[str], None] | None = None) -> DesignResult:
    """Run every stage for a validated configuration.

    Parameters
    ----------
    cfg : DesignConfig
    progress : callable, optional
        Receives one line per stage start and end (stage name, elapsed [s]).

    Returns
    -------
    DesignResult
        With :attr:`DesignResult.failures` listing failed checks (empty on success).

    Raises
    ------
    DesignFailure
        A stage raised; the message names the stage and the cause.
    """
    stage = Stages(progress)
    s = cfg.sampling
    dt = s.sample_time_s if cfg.discrete else 0.0
    delay = s.input_delay_s if cfg.discrete else 0.0
    P_id, P_n = cfg.plant.model, cfg.nominal.model

    def models():
        if cfg.multirate:
            return lifted_models(cfg)
        if dt > 0:
            return zoh_with_delay(P_id, dt, delay), zoh_with_delay(P_n, dt, delay)
        return P_id, P_n

    P_id_l, P_n_l = stage("models", models)
    types = stage("classify", lambda: (classify(P_n).model_type,
                                       classify(P_n_l).model_type if dt > 0 else None))

    def q_design():
        opts = dict(inverse_model=cfg.design.inverse_model, stable_q=cfg.design.stable_q)
        if dt > 0:
            opts.update(dt=dt, delay=delay, weight_rule=s.weight_rule, method=cfg.design.method,
                        weight_frequencies_hz=(cfg.weights.w1_hz, cfg.weights.w2_hz))
        if cfg.multirate:  # the lifted models are discrete, their delay is in them
            opts.update(delay=0.0)
            return design_q(P_id_l, P_n_l, cfg.weights.W1, cfg.weights.W2, **opts)
        return design_q(P_id, P_n, cfg.weights.W1, cfg.weights.W2, **opts)

    q = stage("Q design", q_design)
    ol, C = stage("outer controller", lambda: _outer(cfg, P_id, P_n, dt))

    comp_cfg = cfg.compensator
    mode = comp_cfg.mode
    if mode == "auto":
        mode = "search" if dt == 0 and not types[0].biproper else "none"
    optimum, comp, note = None, None, ""
    if mode == "search":
        Pid_ss = control.ss(P_id)

        def open_loop(Ccomp):
            do_c = do_controller(q, P_n, compensator=Ccomp)
            if comp_cfg.metric_loop == "do":
                return do_c.open_loop(P_id)
            return control.series(control.parallel(C, do_c.C_DO), Pid_ss)

        optimum = stage("compensator", lambda: optimize_compensator(
            open_loop, relative_degree(P_n), alpha=comp_cfg.alpha,
            tau_bounds=tuple(2 * math.pi * f for f in comp_cfg.tau_bounds_hz),
            zeta_bounds=comp_cfg.zeta_bounds,
            n_tau=comp_cfg.n_tau, n_zeta=comp_cfg.n_zeta, n_starts=comp_cfg.n_starts,
            local_maxfev=comp_cfg.local_maxfev))
        comp = optimum.compensator
        note = (f"eq. (23) search on the {comp_cfg.metric_loop} loop: M = {optimum.M:.4g} "
                f"({optimum.n_evaluations} candidates)")
        if optimum.at_bounds:
            note += f"; on the search box bound: {', '.join(optimum.at_bounds)} (widen tau_bounds_hz)"
    elif mode == "fixed":
        comp = CompensatorSpec(real_poles=tuple(2 * math.pi * f for f in comp_cfg.real_poles_hz),
                               complex_poles=tuple((2 * math.pi * f, z) for f, z in comp_cfg.complex_poles))
        note = "fixed low-pass from [compensator]" + (" (mapped to z by matched poles)" if dt > 0 else "")
    else:
        note = ("none: in z the delay z^-k makes the DO causal (Table 3 in z)" if dt > 0
                else "none: P_n is bi-proper (Table 3: the compensator is optional)"
                if types[0].biproper else "none ([compensator].mode = 'none')")
    rule = "proper" if dt > 0 else "match"
    do = stage("disturbance observer", lambda: do_controller(q, P_n_l, compensator=comp, degree_rule=rule,
                                                             minimal_tail_rtol=cfg.design.minimal_tail_rtol))
    comp_tf = comp.transfer_function() if isinstance(comp, CompensatorSpec) else comp

    def checks():
        th = theorem1_check(q.fictitious_plant, q.Q)
        C_tot = control.parallel(control.ss(C), do.C_DO)
        if cfg.multirate:
            return th, {"no_do": _lifted_check("no DO", cfg, C, dt),
                        "with_do": _lifted_check("with DO", cfg, C_tot, dt)}
        loops = {"no_do": _loop_check("no DO", P_id_l, C, dt, C=C),
                 "with_do": _loop_check("with DO", P_id_l, C_tot, dt, do=do, C=C)}
        return th, loops

    th, loops = stage("checks", checks)

    def responses():
        f = _grid(cfg, dt)
        w = 2 * math.pi * f
        hP, hC, hD = freqresp(P_id_l, w), freqresp(C, w), freqresp(do.C_DO, w)
        return f, {"Q": freqresp(q.Q, w), "C_DO": hD, "C": hC,
                   "S_no_do": 1.0 / (1.0 + hP * hC), "S_with_do": 1.0 / (1.0 + hP * (hC + hD))}

    f, resp = stage("frequency responses", responses)
    export, enote = None, ""
    if dt > 0:
        export, enote = do.C_DO, f"the discrete C_DO of the design (dt = {dt:g} s)"
    elif s is not None:
        export = stage("export model",
                       lambda: control.sample_system(do.C_DO, s.sample_time_s, method="tustin"))
        enote = (f"Tustin image of the continuous C_DO at dt = {s.sample_time_s:g} s "
                 "([sampling] design = 'continuous')")
    else:
        enote = "skipped: a continuous design without [sampling] has no sample time to export C_DO at"

    evaluation = None
    if cfg.evaluation is not None:
        evaluation = stage("evaluation", lambda: evaluate_benchmark(
            cfg, {"no DO": C, "with DO": control.parallel(control.ss(C), do.C_DO)}))

    failures = []
    if not th.stable:
        failures.append("Theorem 1: the recomputed loop of P and Q is unstable")
    if bool(th.stable) != bool(q.theorem1.stable):
        failures.append("Theorem 1: the recomputed verdict differs from design_q's")
    for lc in loops.values():
        if not lc.stable:
            failures.append(f"total loop ({lc.label}): closed-loop poles outside the stability region "
                            f"({'max |z|' if dt > 0 else 'max Re p'} = {lc.pole_measure:.6g})")
        if not lc.agrees:
            failures.append(f"total loop ({lc.label}): the pole verdict and the Nyquist verdict disagree")
    return DesignResult(
        config=cfg, P_id=P_id, P_n=P_n, P_id_loop=P_id_l, P_n_loop=P_n_l, dt=dt, nominal_type=types[0],
        nominal_type_z=types[1], q=q, theorem1=th, outer=ol, C=C, compensator=optimum, compensator_tf=comp_tf,
        compensator_note=note, do=do, loops=loops, freq_hz=f, responses=resp, export_model=export,
        export_note=enote, timings=tuple(stage.timings), failures=tuple(failures), evaluation=evaluation,
    )

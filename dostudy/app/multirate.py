"""The lifted (multirate) loop of a design: the DO's Ts-rate plant, the total-loop check, the evaluation.

Used by :mod:`dostudy.app.design` when :attr:`~dostudy.app.config.DesignConfig.multirate` holds:
the plant is sampled at the fast rate ``Tu = Ts / M`` (ZOH with the input delay ``Td``), a fast
controller ``K_f`` (identity when none is given) runs at ``Tu`` on the held output of the slow
controller ``K_s`` at ``Ts`` -- the wiring of the NSS benchmark (``data/nss_hdd_benchmark.md`` sec. 5,
:mod:`dostudy.studies.nss.loop`).

* The DO runs at ``Ts`` beside ``K_s`` (``K_s = C + C_DO``), so the plant it sees is the lifted
  fast path from the held ``u_s`` [A] to ``y`` (:func:`lifted_plant`); its nominal model is
  ``P_n`` sampled the same way with ``K_f = 1`` (which is the ZOH of ``P_n`` at ``Ts`` with the
  delay ``Td``; the fast controller is left to the fictitious plant ``P = P_id P_n^-1``).
* The total loop is :func:`~dostudy.studies.nss.build_case_loop`: stable when every eigenvalue
  of the whole lifted loop (plant, delay state, both controllers, DO) is inside the unit circle;
  the margins are those of ``L = K_s G`` at ``Ts`` by the discrete margin engine (the loop broken
  at the slow controller's output).
* The optional evaluation is :func:`~dostudy.studies.nss.evaluate_cases` without and with the DO.

:func:`lifted_plant` is the minimal piece this command needs of a DO design on the benchmark; it
is written here from :func:`~dostudy.studies.nss.loop.fast_path` and
:func:`~dostudy.studies.nss.loop.lift` (a study module for NSS DO designs may later own it).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..lti.sampling import zoh_with_delay
from ..studies.nss.loop import CaseLoop, StateSpaceArrays, build_case_loop, discrete_siso, fast_path, lift
from ..studies.nss.margins import DiscreteMargins, discrete_margins, open_loop_model
from ..studies.nss.reference import CaseResults, evaluate_cases

__all__ = ["identity", "lifted_plant", "lifted_models", "lifted_loop", "benchmark_margins",
           "evaluate_benchmark"]


def identity(dt: float) -> control.TransferFunction:
    """The unit gain at sample time ``dt`` [s] (the fast controller when none is given)."""
    return control.tf([1.0], [1.0], dt)


def lifted_plant(plant, *, sample_time: float, input_sample_time: float, input_delay: float,
                 fast_controller=None, loop_gain: float = 1.0) -> control.StateSpace:
    """The Ts-rate plant a slow controller sees: held ``u_s`` -> ``y`` through ``K_f``, ``g`` and ``P``.

    Parameters
    ----------
    plant : control LTI
        Continuous plant without its delay, input [A], output [track].
    sample_time, input_sample_time : float
        ``Ts`` and ``Tu = Ts / M`` [s] (integer ``M``).
    input_delay : float
        ``Td`` [s] of the ZOH model at ``Tu``.
    fast_controller : control LTI, optional
        ``K_f`` at ``Tu`` (default the identity).
    loop_gain : float
        ``g`` [-].

    Returns
    -------
    control.StateSpace
        Discrete at ``Ts``; state: ``K_f``, then the sampled plant with its delay state.
    """
    tu = float(input_sample_time)
    kf = fast_controller if fast_controller is not None else identity(tu)
    kf = discrete_siso(kf, tu, "fast_controller")
    pd = zoh_with_delay(plant, tu, input_delay)
    pf = StateSpaceArrays(*(np.asarray(m, dtype=float) for m in (pd.A, pd.B, pd.C, pd.D)), tu)
    ratio = round(sample_time / tu)
    G = lift(fast_path(pf, kf, loop_gain), ratio)
    return control.ss(G.A, G.B[:, :1], G.C, G.D[:, :1], ratio * tu)


def _timing(cfg) -> dict:
    s = cfg.sampling
    return dict(sample_time=s.sample_time_s, input_sample_time=s.fast_sample_time_s,
                input_delay=s.input_delay_s)


def _gain(cfg) -> float:
    bp = cfg.plant.benchmark
    return bp.loop_gain if bp is not None else 1.0


def lifted_models(cfg):
    """``(P_id at Ts, P_n at Ts)`` of a multirate configuration (module docstring)."""
    t = _timing(cfg)
    P_id = lifted_plant(cfg.plant.model, fast_controller=cfg.outer.fast_controller, loop_gain=_gain(cfg), **t)
    P_n = lifted_plant(cfg.nominal.model, **t)
    return P_id, P_n


def lifted_loop(cfg, slow_controller) -> CaseLoop:
    """The whole lifted loop of the configuration's plant with ``K_s = slow_controller`` at ``Ts``."""
    t = _timing(cfg)
    fast = cfg.outer.fast_controller
    fast = fast if fast is not None else identity(t["input_sample_time"])
    return build_case_loop(cfg.plant.model, loop_gain=_gain(cfg), slow_controller=slow_controller,
                           fast_controller=fast, **t)


@dataclass(frozen=True)
class BenchmarkLoop:
    """One lifted loop: the case, its open loop at ``Ts`` and its margins (:class:`DiscreteMargins`)."""

    case: CaseLoop
    open_loop: control.StateSpace
    margins: DiscreteMargins | None


def benchmark_margins(case: CaseLoop) -> BenchmarkLoop:
    """The open loop ``K_s G`` and, for a stable case, :func:`discrete_margins` (``None`` otherwise)."""
    return BenchmarkLoop(case, open_loop_model(case), discrete_margins(case) if case.stable else None)


def evaluate_benchmark(cfg, slow_controllers: dict) -> dict:
    """:func:`evaluate_cases` of every case for each ``label -> K_s``, at the configured revolutions.

    Returns
    -------
    dict
        ``label -> {"results": CaseResults, "nominal": dict or None}``, ``nominal`` the row of the
        configuration's case (its model and loop gain) with ``nrpe_3sigma`` and ``rpe_pp`` [%TP]
        (``None`` when the loop gain is not one of the benchmark's).
    """
    bp, ev = cfg.plant.benchmark, cfg.evaluation
    fast = cfg.outer.fast_controller
    tu = cfg.sampling.fast_sample_time_s
    out = {}
    for label, ks in slow_controllers.items():
        res: CaseResults = evaluate_cases(bp.version, slow_controller=ks,
                                          fast_controller=fast if fast is not None else identity(tu),
                                          revolutions=ev.revolutions, margins=False, executor=ev.executor)
        t = res.table
        hit = t[(t["model"] == bp.model) & np.isclose(t["loop_gain"], bp.loop_gain, rtol=1e-12, atol=0)]
        nominal = hit.iloc[0].to_dict() if len(hit) else None
        out[label] = {"results": res, "nominal": nominal}
    return out

"""A disturbance-aware DO, certified on every case, added to the benchmark's reference controller.

The paper's DO (notebook 08) is designed for a low-frequency input disturbance and one plant; on
the benchmark it makes the PES worse.  Here the DO is the add-on ``Q`` of
:mod:`dostudy.synthesis.youla`, centred at the reference PID (the notch chain, the loop gain,
the ZOH and the delay are in the lifted plant at ``Ts``), and designed by
:func:`dostudy.synthesis.addon_design.design_addon` on the benchmark's own disturbance models:

* the force (``M = Ts/Tu`` white inputs of the lifted plant, sec. 4.1), the flutter (the nine
  resonances, sec. 4.3) and the sensor noise (sec. 4.2) enter as the spectrum ``Phi_i`` of the
  output-side disturbance of case ``i``'s open loop (RRO is repeatable and left out, as in the
  NRPE);
* the design set is every case of the version (18 or 10 models x 3 loop gains): the
  certificate ``Re(Q H_i) <= 1 - margin`` covers each of them, the objective blends the
  worst-case and the nominal (model 1, gain 1) PES variance, the sensitivity peak of every case
  is limited.

The nominal model of the parametrization is the lifted path of ``P_f`` (``P_pert[0]``, model 1)
at loop gain 1; its observer gain is the Kalman gain for the force at the plant input and the
sensor noise at the output (:func:`~dostudy.synthesis.youla.kalman_observer_gain`).  The
*reference line* is the same parametrization optimized for the nominal case alone with a long
FIR ``Q`` and no certificate: the minimum-variance LTI controller of the nominal loop within that
basis (its length is converged, :data:`~.config.ImprovedDOConfig.reference_line_taps`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import control
import numpy as np

from ...synthesis.addon_design import (
    AddOnDesign,
    AddOnOptions,
    DesignCase,
    FIRBasis,
    certify_addon,
    design_addon,
    design_case,
    reduced_q,
    unit_circle_grid,
)
from ...synthesis.youla import AddOnParametrization, addon_parametrization
from .config import IMPROVED_DO_CONFIG, ImprovedDOConfig
from .designs import NSSDesign, benchmark_plants, design_cases, reference_design
from .disturbances import DisturbanceParameters, flutter_filters, load_disturbance_parameters
from .loop import StateSpaceArrays, discrete_siso

__all__ = [
    "DesignProblem",
    "design_problem",
    "output_spectrum",
    "case_responses",
    "improved_design",
    "reference_line",
    "certify_on_cases",
    "realized_case_loops",
]


@dataclass(frozen=True, eq=False)
class DesignProblem:
    """The add-on design problem of one benchmark version on one grid.

    Attributes
    ----------
    version : int
    parametrization : AddOnParametrization
    cases : list of DesignCase
        In the benchmark's order (loop gains outer, models inner); ``cases[0]`` is the nominal.
    labels : list of tuple
        ``(model, loop_gain)`` of each case.
    theta, weights : numpy.ndarray
        The grid (:func:`~dostudy.synthesis.addon_design.unit_circle_grid`).
    """

    version: int
    parametrization: AddOnParametrization
    cases: list
    labels: list
    theta: np.ndarray
    weights: np.ndarray


def output_spectrum(lifted: StateSpaceArrays, z: np.ndarray, params: DisturbanceParameters) -> np.ndarray:
    """``Phi`` of force + flutter + sensor noise at the output of one case's open loop [track^2].

    Per unit of normalized white noise: ``sum weights |T|^2 Phi`` is the PES variance for the
    loop map ``T`` (benchmark sec. 4: force ``sigma_F sqrt(M)`` on each of the ``M`` lifted
    inputs, flutter filter ``i`` driven by ``A_i``, sensor noise ``sigma_n``).
    """
    ts = lifted.dt
    m = lifted.B.shape[1] - 1
    sig_f = params.force_sigma_at_ts * math.sqrt(m)
    force = sum(np.abs(lifted.response(z, j)) ** 2 for j in range(1, m + 1)) * sig_f**2
    flutter = sum(
        a**2 * np.abs(discrete_siso(f, ts, "flutter filter").response(z)) ** 2
        for a, f in zip(params.flutter_amplitude, flutter_filters(params, ts), strict=True)
    )
    return force + flutter + params.sensor_sigma**2


def case_responses(version: int, z: np.ndarray) -> list[np.ndarray]:
    """``G_i(z)`` (held ``u_s`` -> ``y``) of every case of ``version``, benchmark order."""
    pl = benchmark_plants(version)
    ref = reference_design(version)
    return [case.lifted.response(z, 0) for *_, case in design_cases(pl, {"reference": ref})]


@functools.lru_cache(maxsize=4)
def design_problem(version: int = 2, grid_points: int = IMPROVED_DO_CONFIG.grid_points) -> DesignProblem:
    """Build :class:`DesignProblem` (cached per version and grid)."""
    pl = benchmark_plants(version)
    params = load_disturbance_parameters()
    ref = reference_design(version)
    ts = pl.params.sample_time
    loops = [(g, m, case) for _, _, g, m, case in design_cases(pl, {"reference": ref})]
    nominal = loops[0][2].lifted
    m = nominal.B.shape[1] - 1
    G0 = control.ss(nominal.A, nominal.B[:, :1], nominal.C, nominal.D[:, :1], ts)
    param = addon_parametrization(
        G0,
        ref.slow_controller,
        process_input=nominal.B[:, 1:] * params.force_sigma_at_ts * math.sqrt(m),
        noise_std=params.sensor_sigma,
    )
    theta, weights = unit_circle_grid(grid_points)
    z = np.exp(1j * theta)
    cases = [
        design_case(
            param,
            z,
            case.lifted.response(z, 0),
            output_spectrum(case.lifted, z, params),
            f"model {mod}, gain {g:g}",
        )
        for g, mod, case in loops
    ]
    return DesignProblem(version, param, cases, [(mod, g) for g, mod, _ in loops], theta, weights)


def improved_design(
    version: int = 2,
    *,
    config: ImprovedDOConfig = IMPROVED_DO_CONFIG,
    objective: str = "h2",
    problem: DesignProblem | None = None,
) -> tuple[NSSDesign, AddOnDesign]:
    """The certified disturbance-aware DO of ``version`` (``objective`` ``"h2"`` or ``"hinf"``).

    Returns the :class:`~.designs.NSSDesign` (``slow_controller`` is ``K(Q_r)`` with the balanced
    truncation ``Q_r`` of the designed ``Q``, ``C_DO`` the add-on alone) and the
    :class:`~dostudy.synthesis.addon_design.AddOnDesign` of ``Q`` in its basis with its history.
    """
    prob = problem if problem is not None else design_problem(version, config.grid_points)
    opts = AddOnOptions(
        taps=config.taps,
        objective=objective,
        nominal_weight=config.nominal_weight,
        certificate_margin=config.certificate_margin,
        certificate_stride=config.certificate_stride,
        sensitivity_peak_db=config.sensitivity_peak_db,
        iterations=config.iterations,
        basis_pole=config.basis_pole,
    )
    des = design_addon(prob.parametrization, prob.cases, prob.theta, prob.weights, opts)
    Q_r, bound = reduced_q(des.Q, config.q_reduction_rtol)
    par = prob.parametrization
    name = "improved_h2" if objective == "h2" else "improved_hinf"
    info = {
        "taps": config.taps,
        "Q": Q_r,
        "q_order": Q_r.nstates,
        "q_reduction_bound": bound,
        "nominal_nrpe_grid": 300 * float(des.rms[0]),
        "worst_nrpe_grid": 300 * float(des.rms.max()),
        "certificate_value": des.certificate_value,
    }
    return NSSDesign(name, version, "P_f", par.controller(Q_r), par.add_on(Q_r), info=info), des


def reference_line(
    version: int = 2, *, config: ImprovedDOConfig = IMPROVED_DO_CONFIG, problem: DesignProblem | None = None
) -> dict:
    """The nominal minimum-variance add-on (long FIR, nominal case only, no certificate).

    Returns ``{"coefficients", "Q", "nominal_nrpe", "taps"}`` (NRPE 3 sigma [%TP] on the grid).
    """
    prob = problem if problem is not None else design_problem(version, config.grid_points)
    basis = FIRBasis(config.reference_line_taps, prob.parametrization.dt)
    E = basis.matrix(prob.theta)
    z = np.exp(1j * prob.theta)
    _, N = prob.parametrization.factor_responses(z)
    c0: DesignCase = prob.cases[0]
    a = np.sqrt(prob.weights * c0.spectrum) * c0.sensitivity
    B = (a * N)[:, None] * E
    coef = np.linalg.lstsq(np.vstack([B.real, B.imag]), -np.concatenate([a.real, a.imag]), rcond=None)[0]
    resid = a + B @ coef
    return {
        "coefficients": coef,
        "Q": basis.realize(coef),
        "taps": config.reference_line_taps,
        "nominal_nrpe": 300 * math.sqrt(float(np.sum(np.abs(resid) ** 2))),
    }


def certify_on_cases(Q, version: int, *, points: int = IMPROVED_DO_CONFIG.check_points):
    """:func:`~dostudy.synthesis.addon_design.certify_addon` of ``Q`` on a denser grid than the design's."""
    prob = design_problem(version)
    theta, _ = unit_circle_grid(points)
    z = np.exp(1j * theta)
    return certify_addon(prob.parametrization, Q, case_responses(version, z), z)


def realized_case_loops(slow_controller, version: int):
    """The rebuilt lifted closed loop of every case with ``slow_controller`` (benchmark order)."""
    pl = benchmark_plants(version)
    d = NSSDesign("check", version, "-", control.ss(slow_controller))
    return [case for *_, case in design_cases(pl, {"check": d})]

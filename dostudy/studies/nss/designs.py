"""Disturbance observers on the NSS HDD benchmark, on top of the reference PID + notch controller.

The DO's plant at ``Ts``
------------------------
The DO runs at ``Ts`` on ``e = -PES`` in parallel with the PID, ahead of the notch chain at
``Tu = Ts/2`` (``data/nss_hdd_benchmark.md`` sec. 5): ``K_s = PID + C_DO``.  What it drives is the benchmark's
multirate path, ZOH up-sampling -> notch chain at ``Tu`` -> loop gain -> plant at ``Tu`` with
``Td`` -> every second sample, an exact LTI at ``Ts`` (:func:`~.loop.lift`).  :func:`do_plant`
returns it (through :func:`~.loop.build_case_loop`, the ``u_s -> y`` channel of its lifted
path), so the DO loop ``C_DO G`` is the DO part of the loop :mod:`.evaluation` judges.

The nominal model of the DO is ``P_n`` (90 Hz mode) sampled the same way *without* the notch
chain: without the notch the lifted path is exactly the ZOH model of ``P_n`` at ``Ts`` with the
delay ``Td`` (a held input over two ``Tu`` steps is a held input over ``Ts``), three states.
With the notch chain the inverse ``P_n,d^-1`` would contain the inverse of the four notches,
whose lightly damped zeros become poles of ``C_DO`` (:func:`nominal_choice_effect` shows both).
``Td = 0.264 Ts`` puts a sampling zero of ``P_n,d`` at ``z = -2.49``: the inverse is the
all-pass based one (eq. 16 in ``z``).

Designs (frequencies in [Hz], every choice in :data:`~.config.NSS_DO_CONFIG`)
---------------------------------------------------------------------------
* ``reference`` -- the benchmark's PID + notch, no DO;
* ``proposed`` -- the paper's Q (``design_q``, discrete, ``P_id`` = the DO plant of ``P_f``,
  ``P_n`` as above, Table-2-shaped weights), realized by ``do_controller``;
* ``proposed_pf`` -- the same with the full-order ``P_f`` (ZOH at ``Ts`` with ``Td``, no notch)
  as the nominal model;
* ``conventional`` -- a binomial low-pass Q in ``z`` realized by the same ``do_controller``,
  its bandwidth set so that the total loop's ``r1`` on ``P_f`` equals the proposed DO's;
* ``robust`` -- :mod:`.robust`: ``W2`` fitted over the measured uncertainty of every case.

The H-infinity problem of eq. (12) is the mixed-sensitivity problem of the DO loop ``C_DO G``
(``E = S``, ``U = T`` of that loop), so ``P_n`` enters only the realization: ``proposed`` and
``proposed_pf`` have the same gamma and loop, and differ in ``C_DO``'s order.  The answer to
"does the paper's DO improve the reference" is computed by :func:`~.comparison.design_comparison`
(``answer``); on v2 with 1000 revolutions it is no (every case stable, NRPE 3 sigma +4.9 % and
RPEpp +2.4 % on average, better on 12 of 54 cases each; the force contribution -18 %, the
sensor-noise one +18 %; the worst gain margin 2.1 -> 0.7 dB).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy import optimize

from ...do.conventional import lowpass_q
from ...do.metric import nyquist_metrics
from ...do.observer import DisturbanceObserver, do_controller
from ...errors import InvalidParameterError, OptimizationError
from ...lti.freqresp import freqresp
from ...lti.hinfnorm import hinf_norm
from ...lti.sampling import zoh_with_delay
from ...models.nss import NSSPlants, nss_loop_gains, nss_plants
from ...models.weights import sp_weight
from ...synthesis.design import QDesign, design_q
from ...validation import check_positive
from .config import NSS_DO_CONFIG, NSSDOConfig
from .loop import CaseLoop, build_case_loop
from .reference import reference_notch_chain, reference_pid

__all__ = [
    "NSSDesign",
    "QRecheck",
    "do_plant",
    "nominal_do_model",
    "design_weights",
    "proposed_design",
    "conventional_design",
    "total_r1",
    "equal_r1_conventional",
    "recheck_q",
    "realized_do_loop_poles",
    "nominal_choice_effect",
    "case_loop",
    "reference_design",
    "design_cases",
]


@dataclass(frozen=True, eq=False)
class NSSDesign:
    """One controller of the NSS comparison.

    Attributes
    ----------
    name : str
        ``"reference"``, ``"conventional"``, ``"proposed"``, ``"proposed_pf"``, ``"robust"``.
    version : int
        Plant parameter version the DO was designed on.
    model : str
        Nominal model of the DO (``"P_n"``, ``"P_f"``; ``"-"`` without DO).
    slow_controller : control.StateSpace
        ``K_s = PID + C_DO`` at ``Ts`` (``e = -PES`` [track] -> ``u_s`` [A]).
    C_DO : control.StateSpace or None
        The DO at ``Ts`` [A/track].
    observer : DisturbanceObserver or None
    q_design : QDesign or None
        The certified Q (proposed, robust); ``None`` for the reference and conventional DO.
    info : dict
        Design numbers (``gamma``, ``bandwidth_hz``, ``r1``, ...).
    """

    name: str
    version: int
    model: str
    slow_controller: control.StateSpace
    C_DO: control.StateSpace | None = None
    observer: DisturbanceObserver | None = None
    q_design: QDesign | None = None
    info: dict = field(default_factory=dict)


def benchmark_plants(version: int) -> NSSPlants:
    if version not in (1, 2):
        raise InvalidParameterError(
            f"version must be 1 or 2 (the benchmark's parameter versions), got {version!r}")
    return _plants_cached(version)


@functools.lru_cache(maxsize=2)
def _plants_cached(version: int) -> NSSPlants:
    return nss_plants(version)


def case_loop(plants: NSSPlants, plant, slow_controller, *, loop_gain: float = 1.0,
              fast_controller=None) -> CaseLoop:
    """The lifted benchmark loop of one plant and loop gain with ``K_s`` and the notch chain."""
    p = plants.params
    kf = fast_controller if fast_controller is not None else reference_notch_chain(p.input_sample_time)
    return build_case_loop(plant, sample_time=p.sample_time, input_sample_time=p.input_sample_time,
                           input_delay=plants.input_delay, loop_gain=loop_gain,
                           slow_controller=slow_controller, fast_controller=kf)


def do_plant(plants: NSSPlants, plant, *, loop_gain: float = 1.0, fast_controller=None) -> control.StateSpace:
    """The plant the DO sees at ``Ts``: held ``u_s`` [A] -> ``y`` [track] through the multirate path.

    ZOH up-sampling to ``Tu``, the fast controller (default the reference notch chain), the loop
    gain, the plant at ``Tu`` with ``Td``, every second sample: the first input of the lifted
    path of :func:`~.loop.build_case_loop` (module docstring).
    """
    ts = plants.params.sample_time
    zero = control.tf([0.0], [1.0], ts)
    lifted = case_loop(plants, plant, zero, loop_gain=loop_gain, fast_controller=fast_controller).lifted
    return control.ss(lifted.A, lifted.B[:, :1], lifted.C, lifted.D[:, :1], ts)


def nominal_do_model(plants: NSSPlants, model: str = "P_n", *, with_notch: bool = False
                     ) -> control.StateSpace:
    """The DO's nominal model at ``Ts``: ``P_n`` (or ``P_f``) with the ZOH and ``Td``.

    ``with_notch=False`` (the choice, module docstring): the exact ZOH model at ``Ts`` with the
    input delay (equal to the lifted path without the notch chain); ``True``: the lifted path
    with the notch chain (:func:`do_plant`).
    """
    if model not in ("P_n", "P_f"):
        raise InvalidParameterError(f"model must be 'P_n' or 'P_f', got {model!r}")
    P = plants.P_n if model == "P_n" else plants.P_f
    if with_notch:
        return do_plant(plants, P)
    return control.ss(zoh_with_delay(P, plants.params.sample_time, plants.input_delay))


def design_weights(config: NSSDOConfig = NSS_DO_CONFIG, *, w1_bandwidth_hz: float | None = None
                   ) -> tuple[control.TransferFunction, control.TransferFunction]:
    """``(W1, W2)`` in ``s`` (eq. 2, Table 2 shape; ``W1`` at ``w1_bandwidth_hz`` [Hz])."""
    wb = (config.w1_bandwidth_hz if w1_bandwidth_hz is None
          else check_positive("w1_bandwidth_hz", w1_bandwidth_hz))
    return (sp_weight(config.w1_M_db, config.w1_A_db, wb, config.w1_order),
            sp_weight(config.w2_M_db, config.w2_A_db, config.w2_bandwidth_hz, config.w2_order))


def _pid(plants: NSSPlants) -> control.StateSpace:
    return control.ss(reference_pid(plants.params.sample_time))


#: Relative response change allowed when a common mode of ``PID + C_DO`` is removed [-].
PARALLEL_MINREAL_RTOL = 1e-8


def _with_do(plants: NSSPlants, C_DO: control.StateSpace) -> control.StateSpace:
    """``PID + C_DO`` as one minimal controller.

    A low-pass Q has ``Q(1) = 1``, so ``C_DO`` carries an integrator like the PID; the plain
    parallel connection then holds two integrators driven by the same ``e``, and their
    difference is an uncontrollable mode at ``z = 1`` (the lifted loop's spectral radius is 1 to
    rounding).  One integrator is the controller that is implemented: common modes are removed
    when the response on the unit circle is unchanged to :data:`PARALLEL_MINREAL_RTOL`.
    """
    full = control.ss(control.parallel(_pid(plants), C_DO))
    try:
        red = control.ss(control.minreal(full, tol=1e-9, verbose=False))
    except Exception:  # noqa: BLE001 - numerical failure: keep the full realization
        return full
    if red.nstates == full.nstates:
        return full
    f = np.geomspace(0.1, 0.5 / plants.params.sample_time, 2000)
    h = response(full, f)
    err = float(np.max(np.abs(response(red, f) - h) / np.maximum(np.abs(h), 1e-300)))
    if err > PARALLEL_MINREAL_RTOL:
        return full
    return control.ss(red.A, red.B, red.C, red.D, plants.params.sample_time)


def design_cases(plants: NSSPlants, designs: dict):
    """Every :class:`NSSDesign` of ``designs`` on every case of ``plants``, in the benchmark's order.

    Yields ``(name, design, loop_gain, model, case)``: the designs in the order of the dict, then the
    loop gains (:func:`~dostudy.models.nss.nss_loop_gains`), then the models (1-based, ``P_pert``);
    ``case`` is :func:`case_loop`. Entries of ``designs`` that are not designs (data) are skipped.
    """
    for name, d in designs.items():
        if not isinstance(d, NSSDesign):
            continue
        for g in nss_loop_gains(plants.params):
            for model, P in enumerate(plants.P_pert, start=1):
                yield name, d, g, model, case_loop(plants, P, d.slow_controller, loop_gain=g)


def reference_design(version: int = 2) -> NSSDesign:
    """The benchmark's PID + notch without DO."""
    return NSSDesign("reference", version, "-", _pid(benchmark_plants(version)))


def proposed_design(version: int = 2, *, model: str = "P_n", config: NSSDOConfig = NSS_DO_CONFIG,
                    W1=None, W2=None, name: str | None = None) -> NSSDesign:
    """The paper's DO on the NSS loop (discrete ``design_q`` + ``do_controller`` at ``Ts``).

    Parameters
    ----------
    version : {2, 1}
        Plant version (``P_id`` = the DO plant of its ``P_f``, loop gain 1).
    model : {"P_n", "P_f"}
        Nominal model of the DO (ZOH at ``Ts`` with ``Td``, no notch).
    config : NSSDOConfig
    W1, W2 : LTI, optional
        Weights (continuous, or discrete at ``Ts``); default :func:`design_weights`.
    name : str, optional
        Default ``"proposed"`` (``"proposed_pf"`` for ``model="P_f"``).

    Returns
    -------
    NSSDesign
        ``info``: ``gamma``, ``objective_gamma``, ``q_order``, ``cdo_order``, ``inverse_model``.
    """
    pl = benchmark_plants(version)
    d1, d2 = design_weights(config)
    W1 = d1 if W1 is None else W1
    W2 = d2 if W2 is None else W2
    G = do_plant(pl, pl.P_f)
    Pn = nominal_do_model(pl, model, with_notch=config.nominal_with_notch)
    qd = design_q(G, Pn, W1, W2, inverse_model=config.inverse_model, method=config.synthesis_method)
    do = do_controller(qd, Pn, minimal_tail_rtol=config.minimal_tail_rtol)
    C_DO = control.ss(do.C_DO)
    nm = name if name is not None else ("proposed" if model == "P_n" else "proposed_pf")
    info = {"gamma": float(qd.gamma), "objective_gamma": float(qd.objective_gamma),
            "q_order": int(qd.Q.nstates),
            "cdo_order": int(C_DO.nstates), "inverse_model": config.inverse_model,
            "q_stable": bool(qd.q_stable)}
    ks = _with_do(pl, C_DO)
    info["r1"] = total_r1(version, ks)
    return NSSDesign(nm, version, model, ks, C_DO, do, qd, info)


def _conventional_do(pl: NSSPlants, bandwidth_hz: float, config: NSSDOConfig) -> DisturbanceObserver:
    ts = pl.params.sample_time
    Qc = lowpass_q(bandwidth_hz, config.conventional_order, family=config.conventional_family)
    f = min(bandwidth_hz, 0.45 / ts)
    Qz = control.sample_system(Qc, ts, "tustin", prewarp_frequency=2 * math.pi * f)
    return do_controller(Qz, nominal_do_model(pl, "P_n", with_notch=config.nominal_with_notch),
                         name="conventional", minimal_tail_rtol=config.minimal_tail_rtol)


def conventional_design(version: int = 2, *, bandwidth_hz: float, config: NSSDOConfig = NSS_DO_CONFIG
                        ) -> NSSDesign:
    """The conventional DO: low-pass Q in ``z`` (config: family, order, Tustin prewarped), same inverse.

    ``bandwidth_hz`` [Hz] is the Q's pole radius (``omega_q / 2 pi``).
    """
    pl = benchmark_plants(version)
    bw = check_positive("bandwidth_hz", bandwidth_hz)
    do = _conventional_do(pl, bw, config)
    C_DO = control.ss(do.C_DO)
    ks = _with_do(pl, C_DO)
    info = {"bandwidth_hz": bw, "family": config.conventional_family, "q_order": config.conventional_order,
            "cdo_order": int(C_DO.nstates), "r1": total_r1(version, ks)}
    return NSSDesign("conventional", version, "P_n", ks, C_DO, do, None, info)


def total_r1(version: int, slow_controller, *, plant=None, loop_gain: float = 1.0) -> float:
    """``r1 = min |1 + L|`` of the total loop ``L = K_s G`` at ``Ts`` (``nyquist_metrics``), 0 if unstable.

    ``plant`` defaults to the nominal full-order ``P_f`` of ``version``.
    """
    pl = benchmark_plants(version)
    P = pl.P_f if plant is None else plant
    if not case_loop(pl, P, slow_controller, loop_gain=loop_gain).stable:
        return 0.0
    G = do_plant(pl, P, loop_gain=loop_gain)
    return float(nyquist_metrics(control.series(G, control.ss(slow_controller))).r1)


def equal_r1_conventional(version: int, target_r1: float, *, config: NSSDOConfig = NSS_DO_CONFIG,
                          n_scan: int = 24) -> NSSDesign:
    """The conventional DO whose total-loop ``r1`` on ``P_f`` equals ``target_r1`` [-].

    A log scan of the bandwidth over ``config.conventional_bandwidth_bracket_hz`` finds the first
    bracket where ``r1`` falls through the target, then Brent's method in log bandwidth
    (``xtol`` from ``config.r1_rtol``).

    Raises
    ------
    OptimizationError
        The target is not crossed in the bracket (named with the ``r1`` range reached).
    """
    target = check_positive("target_r1", target_r1)
    lo, hi = config.conventional_bandwidth_bracket_hz
    pl = benchmark_plants(version)

    def r1_of(log_bw: float) -> float:
        do = _conventional_do(pl, math.exp(log_bw), config)
        return total_r1(version, _with_do(pl, control.ss(do.C_DO)))

    grid = np.linspace(math.log(lo), math.log(hi), n_scan)
    vals = [r1_of(x) for x in grid]
    for i in range(n_scan - 1):
        if (vals[i] - target) * (vals[i + 1] - target) <= 0 and vals[i] > 0:
            x = optimize.brentq(lambda v: r1_of(v) - target, grid[i], grid[i + 1], xtol=1e-10,
                                rtol=max(config.r1_rtol, 4 * np.finfo(float).eps))
            out = conventional_design(version, bandwidth_hz=math.exp(x), config=config)
            out.info["target_r1"] = target
            return out
    raise OptimizationError(
        f"target_r1 = {target:.4g} is not crossed by the conventional DO's r1 over "
        f"{lo}-{hi} Hz (r1 from {min(vals):.4g} to {max(vals):.4g}); widen "
        "conventional_bandwidth_bracket_hz or state another baseline rule")


@dataclass(frozen=True)
class QRecheck:
    """Independent re-check of a designed Q on its fictitious plant (Theorem 1).

    Attributes
    ----------
    spectral_radius : float
        Largest ``|z|`` of the loop of ``P`` and ``Q`` rebuilt here [-].
    stable : bool
        ``spectral_radius < 1``.
    weighted_norm : float
        ``||[W1 (w - u_Q); W2 u_Q]||_inf`` on the unit circle (``dostudy.lti.hinf_norm``) [-].
    gamma : float
        The design's reported gamma [-].
    """

    spectral_radius: float
    stable: bool
    weighted_norm: float
    gamma: float


def recheck_q(qd: QDesign) -> QRecheck:
    """Rebuild ``u_Q = Q y``, ``y = P (w - u_Q) + u_Q`` by hand and recompute poles and the weighted norm.

    Independent of ``design_q``'s own check: the loop is closed here from the state-space
    matrices of ``P = qd.fictitious_plant`` and ``Q``, and ``||[W1 E; W2 U]||_inf`` is the
    discrete norm of that loop in series with the design's discrete weights.
    """
    P, Q = control.ss(qd.fictitious_plant), control.ss(qd.Q)
    dt = float(qd.dt)
    Ap, Bp, Cp, Dp = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (P.A, P.B, P.C, P.D))
    Aq, Bq, Cq, Dq = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (Q.A, Q.B, Q.C, Q.D))
    dp, dq = float(Dp[0, 0]), float(Dq[0, 0])
    # u = Cq xq + dq y,  y = Cp xp + dp w + (1 - dp) u  ->  u = a (Cq xq + dq Cp xp + dq dp w)
    a = 1.0 / (1.0 - dq * (1.0 - dp))
    Cu = a * np.hstack([dq * Cp, Cq])
    Du = a * dq * dp
    Cy = np.hstack([Cp, np.zeros((1, Aq.shape[0]))]) + (1.0 - dp) * Cu
    Dy = dp + (1.0 - dp) * Du
    A = np.block([[Ap, np.zeros((Ap.shape[0], Aq.shape[0]))], [np.zeros((Aq.shape[0], Ap.shape[0])), Aq]])
    # xp+ = Ap xp + Bp (w - u), xq+ = Aq xq + Bq y
    A = A + np.vstack([-Bp @ Cu, Bq @ Cy])
    B = np.vstack([Bp * (1.0 - Du), Bq * Dy])
    E = control.ss(A, B, -Cu, [[1.0 - Du]], dt)
    U = control.ss(A, B, Cu, [[Du]], dt)
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    W1d, W2d = qd.weights
    Z = control.append(control.series(E, control.ss(W1d)), control.series(U, control.ss(W2d)))
    Zw = control.series(control.ss([], [], [], [[1.0], [1.0]], dt), Z)
    norm = float(hinf_norm(Zw)) if rho < 1.0 else math.inf
    return QRecheck(rho, rho < 1.0, norm, float(qd.gamma))


def realized_do_loop_poles(design: NSSDesign, plant=None, *, loop_gain: float = 1.0) -> float:
    """Spectral radius [-] of the realized DO loop ``C_DO G`` alone (no PID), ``G`` the DO plant of ``plant``.

    With ``inverse_model="allpass"`` Theorem 1 covers ``Q/(1-Q) A/(B_s B_bar) G`` without the
    DO's causality delay ``z^-1``; this is the loop actually realized.
    """
    if design.C_DO is None:
        raise InvalidParameterError(f"design {design.name!r} has no DO")
    pl = benchmark_plants(design.version)
    P = pl.P_f if plant is None else plant
    return case_loop(pl, P, design.C_DO, loop_gain=loop_gain).spectral_radius


def nominal_choice_effect(version: int = 2, config: NSSDOConfig = NSS_DO_CONFIG) -> dict:
    """What the notch chain in the nominal model changes: the proposed DO designed both ways.

    Returns
    -------
    dict
        Per choice (``"without_notch"``, ``"with_notch"``): ``nominal_order``, ``gamma``,
        ``cdo_order``, ``cdo_pole_radius`` (largest ``|z|`` of ``C_DO``'s poles), ``r1`` of the
        total loop on ``P_f``, or ``error`` when the design fails.
    """
    out = {}
    for label, flag in (("without_notch", False), ("with_notch", True)):
        cfg = NSSDOConfig(**{**config.__dict__, "nominal_with_notch": flag})
        pl = benchmark_plants(version)
        row = {"nominal_order": int(nominal_do_model(pl, "P_n", with_notch=flag).nstates)}
        try:
            d = proposed_design(version, config=cfg)
        except Exception as exc:  # noqa: BLE001 - a failing choice is a result here
            row["error"] = f"{type(exc).__name__}: {str(exc)[:200]}"
        else:
            poles = np.linalg.eigvals(np.asarray(d.C_DO.A, dtype=float))
            row.update(gamma=d.info["gamma"], cdo_order=d.info["cdo_order"],
                       cdo_pole_radius=float(np.max(np.abs(poles))), r1=d.info["r1"])
        out[label] = row
    return out


def response(sys, f_hz) -> np.ndarray:
    """``sys(e^{j 2 pi f Ts})`` at the frequencies ``f_hz`` [Hz]."""
    return freqresp(sys, 2 * math.pi * np.asarray(f_hz, dtype=float))

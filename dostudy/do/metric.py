"""The unified Nyquist metric of Kim & Suh (2020), Section 3.3 (eqs. 22-23), and Propositions 1-2.

On the Nyquist curve of an open loop ``L(j w)`` (negative feedback):

* ``r1 = min_w |1 + L(j w)|`` -- the modulus margin, from :func:`dostudy.lti.margins.loop_margins`;
* ``r2 = sup_{w >= w_180} |L(j w)|`` -- radius of the circle centred at the origin tangent to
  the curve beyond the phase crossover ``w_180`` (small = little excitation of high-frequency
  dynamics).  Which phase crossover is meant is the named option ``r2_rule``;
* ``M = alpha r1 + (1 - alpha)/r2`` (eq. 22), maximized over the compensator (eq. 23) by
  :func:`optimize_compensator`.

Frequencies are in [rad/s] throughout.  Where to add a new metric: here if it reads a
Nyquist curve for the DO design; :mod:`dostudy.lti.margins` if it is a classical margin.

This module is longer than 600 lines because eq. (22) and eq. (23) belong together: the
metric, its result type, the compensator search that maximizes it and the Propositions table
that reads it (about 660 lines, a third of them docstrings).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd
import scipy.optimize
import scipy.stats.qmc

from ..errors import IllPosedError, InvalidParameterError, OptimizationError
from ..lti.margins import (
    LoopMargins,
    bilinear_equivalent,
    bilinear_frequency,
    loop_margins,
    nyquist_curve,
    physical_frequency,
    physical_margins,
)
from ..validation import check_finite, check_positive
from .compensator import (
    CompensatorSpec,
    compensator_structure,
    equal_bandwidth_complex_tau,
    equal_bandwidth_real_tau,
    phase_loss,
)

__all__ = [
    "R2_RULES",
    "NO_CROSSOVER_RULES",
    "NyquistMetrics",
    "nyquist_metrics",
    "unified_metric",
    "CompensatorOptimum",
    "optimize_compensator",
    "proposition_table",
]

#: Readings of "the phase crossover" beyond which ``r2`` is measured.
R2_RULES = ("first_after_wc", "first", "last")
#: What ``r2`` is when no phase crossover qualifies.
NO_CROSSOVER_RULES = ("tail_after_wc", "raise")


@dataclass(frozen=True)
class NyquistMetrics:
    """The radii and the unified metric of a Nyquist curve (Figure 3, eq. 22), with its margins.

    Attributes
    ----------
    r1 : float
        ``min_w |1 + L(j w)|`` over ``[0, inf]`` (including the limits) [-] (the modulus margin).
    w_r1 : float
        Where ``r1`` is attained [rad/s] (``0`` or ``inf`` for the limits).
    r2 : float
        ``sup_{w >= w_180*} |L(j w)|`` [-], see ``r2_basis``.
    w_r2 : float
        Where ``r2`` is attained [rad/s] (``inf`` for the high-frequency limit ``|L(j inf)|``).
    w_180_r2 : float or None
        The phase crossover ``w_180*`` chosen by ``r2_rule`` [rad/s] (None: no crossover).
    r2_rule : str
        ``"first_after_wc"`` (first phase crossover above the first gain crossover),
        ``"first"`` (lowest phase crossover), ``"last"`` (highest phase crossover).
    r2_basis : str
        Plain-text statement of how ``r2`` was obtained.
    alpha : float
        Weight of eq. (22).
    M : float
        ``alpha r1 + (1 - alpha)/r2`` (eq. 22).
    margins : dostudy.lti.margins.LoopMargins
        Crossovers, gain/phase margins and closed-loop poles of the same curve (the one margin
        engine); the properties below read them.
    """

    r1: float
    w_r1: float
    r2: float
    w_r2: float
    w_180_r2: float | None
    r2_rule: str
    r2_basis: str
    alpha: float
    M: float
    margins: LoopMargins

    @property
    def w_c(self) -> np.ndarray:
        """All gain crossovers [rad/s]."""
        return self.margins.w_gain_crossings

    @property
    def w_180(self) -> np.ndarray:
        """All phase crossovers [rad/s]."""
        return self.margins.w_phase_crossings

    @property
    def gain_margins(self) -> np.ndarray:
        """``1/|L(j w_180)|`` at each phase crossover [-]."""
        return self.margins.gain_margins

    @property
    def phase_margins(self) -> np.ndarray:
        """Phase margin at each gain crossover [deg]."""
        return self.margins.phase_margins_deg

    @property
    def gm(self) -> float:
        """Gain margin closest to 0 dB [-]."""
        return self.margins.gm

    @property
    def gm_db(self) -> float:
        """Gain margin closest to 0 dB [dB]."""
        return self.margins.gm_db

    @property
    def w_gm(self) -> float:
        """Frequency of ``gm`` [rad/s]."""
        return self.margins.w_gm

    @property
    def pm(self) -> float:
        """Phase margin of smallest magnitude [deg]."""
        return self.margins.pm_deg

    @property
    def w_pm(self) -> float:
        """Frequency of ``pm`` [rad/s]."""
        return self.margins.w_pm

    @property
    def closed_loop_stable(self) -> bool:
        """All poles of ``1/(1 + L)`` in the open left half plane."""
        return self.margins.closed_loop_stable

    @property
    def closed_loop_poles(self) -> np.ndarray:
        """Poles of ``1/(1 + L)`` [rad/s]."""
        return self.margins.closed_loop_poles

    @property
    def w_range(self) -> tuple[float, float]:
        """Frequency range examined [rad/s]."""
        return self.margins.w_range

    @property
    def n_evaluations(self) -> int:
        """Number of frequency-response evaluations."""
        return self.margins.n_evaluations


def _check_alpha(alpha) -> float:
    a = check_finite("alpha", alpha)
    if not 0.0 <= a <= 1.0:
        raise InvalidParameterError(f"alpha must lie in [0, 1] (eq. 22), got {a!r}")
    return a


def unified_metric(r1: float, r2: float, alpha: float = 0.5) -> float:
    """Eq. (22): ``M = alpha r1 + (1 - alpha)/r2``.

    Raises
    ------
    InvalidParameterError
        ``alpha`` outside ``[0, 1]``, ``r1 < 0`` or ``r2 <= 0`` or non-finite.
    """
    a = _check_alpha(alpha)
    r1 = check_finite("r1", r1)
    r2 = check_positive("r2", r2)
    if r1 < 0:
        raise InvalidParameterError(f"r1 is a distance and must be >= 0, got {r1!r}")
    return a * r1 + (1.0 - a) / r2


def nyquist_metrics(
    L,
    *,
    alpha: float = 0.5,
    w_min: float | None = None,
    w_max: float | None = None,
    r2_rule: str = "first_after_wc",
    no_crossover: str = "tail_after_wc",
    points_per_decade: int = 40,
    stability_tol: float = 1e-10,
    origin_tol: float = 1e-7,
) -> NyquistMetrics:
    """Stability margins, ``r1``, ``r2`` and the unified metric ``M`` of an open loop (eq. 22).

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        Proper SISO open loop, negative feedback (closed loop ``1/(1 + L)``).  Poles at the
        origin are allowed; other imaginary-axis poles are not.
    alpha : float
        Weight in ``[0, 1]`` of eq. (22) (``0.5`` in the paper's HDD example).
    w_min, w_max : float, optional
        Frequency range [rad/s]; default three decades beyond the smallest / largest pole or
        zero magnitude.  ``w = 0`` and ``w = inf`` are always included as limits.
    r2_rule : {"first_after_wc", "first", "last"}
        Which phase crossover ``w_180*`` starts the tail whose largest ``|L|`` is ``r2``:
        ``"first_after_wc"`` (default) the first phase crossover above the first (lowest)
        gain crossover ``w_c1`` -- the crossing of Figure 3 that sets the usual gain margin,
        so ``r2`` sees every high-frequency loop after it, including a resonance that pokes
        out of the unit circle again, and ignores low-frequency crossings with ``|L| > 1``
        of conditionally stable loops (with no gain crossover at all: the first phase
        crossover); ``"first"`` the lowest phase crossover; ``"last"`` the highest (only the
        tail after the last crossing, usually smaller).
    no_crossover : {"tail_after_wc", "raise"}
        When no phase crossover qualifies (e.g. a first-order loop never reaches -180 deg):
        ``"tail_after_wc"`` (default) takes ``r2 = sup |L|`` over ``w >= w_c1`` (the first
        gain crossover; ``r2 >= 1`` then, the tail is not attenuated beyond the crossover) --
        or over all ``w`` if ``|L| < 1`` everywhere; ``"raise"`` raises
        :class:`InvalidParameterError`.  Note the jump this implies: a loop whose phase just
        reaches -180 deg at small ``|L|`` gets a small ``r2``, one that just misses it gets
        ``r2 >= 1``.
    points_per_decade : int
        Density of the base log grid (refinement around poles/zeros comes on top).
    stability_tol : float
        A closed-loop pole counts as stable if ``Re p < -stability_tol * max(1, |p|)``.
    origin_tol : float
        Open-loop poles with ``|p| <= origin_tol * max|root|`` count as integrators at ``s = 0``
        (a double pole at the origin is realized only to about ``sqrt(eps)``; it must neither
        trigger the imaginary-axis error nor stretch the default range).

    Returns
    -------
    NyquistMetrics
        For a discrete ``L`` (sample time ``dt``), read on the unit circle through the exact
        bilinear map (:func:`dostudy.lti.margins.bilinear_equivalent`): the frequencies are
        physical, in ``[0, pi/dt]`` [rad/s], ``w_min``/``w_max`` too.

    Raises
    ------
    InvalidParameterError
        ``alpha`` outside ``[0, 1]``, unknown rule, bad range, zero loop.
    ImproperModelError
        ``L`` is improper.
    ImaginaryAxisError
        ``L`` has a pole on the imaginary axis other than at the origin.
    IllPosedError
        ``1 + L(inf) = 0``.

    Examples
    --------
    >>> import control
    >>> from dostudy.do.metric import nyquist_metrics
    >>> m = nyquist_metrics(control.tf([2.0], [1.0, 3.0, 3.0, 1.0]))  # L = 2 / (s + 1)^3
    >>> round(float(m.r1), 3), round(float(m.r2), 3), round(float(m.M), 3)  # M = 0.6/2 + 0.5/0.25
    (0.6, 0.25, 2.3)
    >>> round(float(m.gm), 3), bool(m.closed_loop_stable)
    (4.0, True)
    """
    a = _check_alpha(alpha)
    if getattr(L, "dt", 0):
        # a discrete loop: the same readings on the unit circle, through the exact bilinear map
        Lc, dt = bilinear_equivalent(L)
        m = nyquist_metrics(
            Lc, alpha=a, w_min=bilinear_frequency(w_min, dt), w_max=bilinear_frequency(w_max, dt),
            r2_rule=r2_rule, no_crossover=no_crossover, points_per_decade=points_per_decade,
            stability_tol=stability_tol, origin_tol=origin_tol,
        )
        phys = lambda nu: None if nu is None else physical_frequency(nu, dt)  # noqa: E731
        return dataclasses.replace(
            m, w_r1=phys(m.w_r1), w_r2=phys(m.w_r2), w_180_r2=phys(m.w_180_r2),
            r2_basis=m.r2_basis + f" (bilinear axis; discrete loop, dt = {dt:.6g} s)",
            margins=physical_margins(m.margins, dt),
        )
    if r2_rule not in R2_RULES:
        raise InvalidParameterError(f"r2_rule must be one of {R2_RULES}, got {r2_rule!r}")
    if no_crossover not in NO_CROSSOVER_RULES:
        raise InvalidParameterError(f"no_crossover must be one of {NO_CROSSOVER_RULES}, got {no_crossover!r}")
    curve = nyquist_curve(
        L, w_min=w_min, w_max=w_max, points_per_decade=points_per_decade, origin_tol=origin_tol
    )
    loop, w = curve
    mg = loop_margins(L, stability_tol=stability_tol, curve=curve)
    w_c, w_180 = mg.w_gain_crossings, mg.w_phase_crossings

    # r2 = sup |L| beyond the chosen phase crossover
    w_star: float | None = None
    if w_180.size:
        if r2_rule == "first":
            w_star = float(w_180[0])
        elif r2_rule == "last":
            w_star = float(w_180[-1])
        else:
            above = w_180[w_180 > w_c[0]] if w_c.size else w_180
            w_star = float(above[0]) if above.size else None
    if w_star is not None:
        start = w_star
        basis = f"sup |L| for w >= w_180* = {w_star:.6g} rad/s ({r2_rule})"
    else:
        if no_crossover == "raise":
            raise InvalidParameterError(
                f"no phase crossover qualifies for r2_rule={r2_rule!r} (w_180 = {np.round(w_180, 6)}, "
                f"w_c = {np.round(w_c, 6)}); use no_crossover='tail_after_wc' or another r2_rule"
            )
        if w_c.size:
            start = float(w_c[0])
            basis = f"no qualifying phase crossover: sup |L| for w >= first gain crossover {start:.6g} rad/s"
        else:
            start = 0.0
            basis = "no qualifying phase crossover and no gain crossover: sup |L| over all w"
    r2, w_r2 = loop.peak_magnitude(w, start)
    if not r2 > 0:
        raise InvalidParameterError("r2 = 0: |L| vanishes beyond the phase crossover; eq. (22) is undefined")
    r1 = mg.modulus_margin
    return NyquistMetrics(
        r1=float(r1),
        w_r1=float(mg.w_modulus),
        r2=float(r2),
        w_r2=float(w_r2),
        w_180_r2=w_star,
        r2_rule=r2_rule,
        r2_basis=basis,
        alpha=a,
        M=float(a * r1 + (1.0 - a) / r2),
        margins=dataclasses.replace(mg, n_evaluations=loop.evals),
    )


@dataclass(frozen=True)
class CompensatorOptimum:
    """Result of :func:`optimize_compensator` (eq. 23).

    Attributes
    ----------
    spec : CompensatorSpec
        ``(tau*, zeta*)`` of eq. (23).
    compensator : control.TransferFunction
        ``C_comp1(tau*, zeta*)`` (eq. 20).
    M, r1, r2 : float
        Unified metric (eq. 22) and its parts at the optimum.
    metrics : NyquistMetrics
        Full readings of the optimal open loop.
    alpha : float
        Weight of eq. (22).
    structure : (int, int)
        ``(p, q)`` of eq. (20).
    landscape : pandas.DataFrame
        Every evaluated candidate: columns ``tau_c<j>`` [rad/s], ``zeta_c<j>``, ``tau_r<i>``
        [rad/s], ``M``, ``r1``, ``r2``, ``pm_deg``, ``gm_db``, ``stable``, ``stage``
        (``"grid"`` or ``"refine"``).  Unstable candidates have ``M = -inf``.
    n_evaluations : int
        Number of open loops judged.
    at_bounds : tuple of str
        Parameters whose optimum lies on a bound of the search box (enlarge the box).
    """

    spec: CompensatorSpec
    compensator: control.TransferFunction
    M: float
    r1: float
    r2: float
    metrics: NyquistMetrics
    alpha: float
    structure: tuple[int, int]
    landscape: pd.DataFrame
    n_evaluations: int
    at_bounds: tuple[str, ...]


def _check_bounds(name: str, bounds, allow_equal: bool) -> tuple[float, float]:
    try:
        lo, hi = bounds
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a (lo, hi) pair, got {bounds!r}") from exc
    lo = check_positive(f"{name}[0]", lo)
    hi = check_positive(f"{name}[1]", hi)
    if hi < lo or (hi == lo and not allow_equal):
        raise InvalidParameterError(f"{name} must satisfy 0 < lo < hi, got {bounds!r}")
    return lo, hi


def optimize_compensator(
    open_loop: Callable[[control.TransferFunction], object],
    relative_degree: int,
    *,
    tau_bounds: tuple[float, float],
    alpha: float = 0.5,
    zeta_bounds: tuple[float, float] = (0.05, 1.0),
    structure: tuple[int, int] | None = None,
    n_tau: int = 24,
    n_zeta: int = 12,
    max_grid: int = 600,
    n_starts: int = 3,
    local_maxfev: int = 150,
    metric_options: dict | None = None,
) -> CompensatorOptimum:
    """Find ``(tau*, zeta*)`` maximizing the unified metric ``M`` (eqs. 22-23).

    A deterministic global-then-local search: a coarse grid over the box (log-spaced in
    ``tau``, linear in ``zeta``; a Halton set when the full grid would exceed ``max_grid``),
    then bounded Nelder-Mead from the ``n_starts`` best admissible grid points.  Candidates
    whose closed loop ``1/(1 + L)`` is unstable (checked by its poles; ``r1`` alone cannot
    tell) or not well posed are inadmissible (``M = -inf`` in the landscape).

    Parameters
    ----------
    open_loop : callable
        ``open_loop(C) -> L``: maps a compensator transfer function ``C`` (eq. 20) to the open
        loop whose Nyquist curve is judged (e.g. the DO loop ``do_controller(Q, P_n,
        compensator=C).open_loop(P_id)``, or the total loop with the outer controller).
    relative_degree : int
        ``d`` the compensator must supply (that of ``P_n``), ``d >= 1``.
    tau_bounds : (float, float)
        Search box for every ``tau`` [rad/s].
    alpha : float
        Weight of eq. (22), in ``[0, 1]``.
    zeta_bounds : (float, float)
        Search box for every ``zeta``.
    structure : (int, int), optional
        ``(p, q)`` with ``2 p + q = d``; default :func:`compensator_structure` ``(d)`` (complex
        pairs first, Proposition 2).
    n_tau, n_zeta : int
        Grid points per ``tau`` / ``zeta`` dimension.
    max_grid : int
        Upper bound on the number of grid points.
    n_starts : int
        Number of local refinements.
    local_maxfev : int
        Evaluations per local refinement.
    metric_options : dict, optional
        Keyword arguments for :func:`nyquist_metrics` (e.g. ``r2_rule``).

    Returns
    -------
    CompensatorOptimum

    Raises
    ------
    InvalidParameterError
        Bad bounds, ``alpha``, structure not matching ``d``, or ``d < 1``.
    OptimizationError
        No admissible (closed-loop stable) candidate on the grid.
    """
    a = _check_alpha(alpha)
    d = int(relative_degree) if not isinstance(relative_degree, bool) else -1
    if d != relative_degree or d < 1:
        raise InvalidParameterError(f"relative_degree must be an integer >= 1, got {relative_degree!r}")
    if structure is None:
        structure = compensator_structure(d)
    p, q = (int(v) for v in structure)
    if p < 0 or q < 0 or 2 * p + q != d:
        raise InvalidParameterError(
            f"structure (p={p}, q={q}) gives relative degree {2 * p + q}, not the required {d} (eq. 20)"
        )
    t_lo, t_hi = _check_bounds("tau_bounds", tau_bounds, allow_equal=False)
    z_lo, z_hi = _check_bounds("zeta_bounds", zeta_bounds, allow_equal=True)
    for nm, v in (("n_tau", n_tau), ("n_zeta", n_zeta), ("max_grid", max_grid), ("n_starts", n_starts)):
        if isinstance(v, bool) or int(v) != v or v < 1:
            raise InvalidParameterError(f"{nm} must be an integer >= 1, got {v!r}")
    opts = dict(metric_options or {})
    opts.pop("alpha", None)

    names = [f"tau_c{j + 1}" for j in range(p)] + [f"zeta_c{j + 1}" for j in range(p)]
    names += [f"tau_r{i + 1}" for i in range(q)]
    kinds = ["tau"] * p + ["zeta"] * p + ["tau"] * q
    k = len(names)

    def to_params(u: np.ndarray) -> np.ndarray:
        u = np.clip(u, 0.0, 1.0)
        out = np.empty(k)
        for i, kind in enumerate(kinds):
            if kind == "tau":
                out[i] = math.exp(math.log(t_lo) + u[i] * (math.log(t_hi) - math.log(t_lo)))
            else:
                out[i] = z_lo + u[i] * (z_hi - z_lo)
        return out

    def to_spec(theta: np.ndarray) -> CompensatorSpec:
        taus = list(theta[:p]) + list(theta[2 * p :])
        return CompensatorSpec.from_parameters((p, q), taus, theta[p : 2 * p])

    rows: list[dict] = []
    cache: dict[tuple, tuple[float, NyquistMetrics | None]] = {}

    def evaluate(u: np.ndarray, stage: str) -> float:
        theta = to_params(np.asarray(u, dtype=float))
        key = tuple(np.round(theta, 12))
        if key in cache:
            return cache[key][0]
        spec = to_spec(theta)
        L = open_loop(spec.transfer_function())
        try:
            met = nyquist_metrics(L, alpha=a, **opts)
        except IllPosedError:
            met = None
        ok = met is not None and met.closed_loop_stable
        score = met.M if ok else -math.inf
        cache[key] = (score, met if ok else None)
        row = dict(zip(names, theta, strict=True))
        row.update(
            M=score,
            r1=met.r1 if met else math.nan,
            r2=met.r2 if met else math.nan,
            pm_deg=met.pm if met else math.nan,
            gm_db=met.gm_db if met else math.nan,
            stable=bool(ok),
            stage=stage,
        )
        rows.append(row)
        return score

    # --- coarse grid
    axes = [np.linspace(0.0, 1.0, n_tau) if kd == "tau" else np.linspace(0.0, 1.0, n_zeta) for kd in kinds]
    if z_lo == z_hi:
        axes = [ax if kd == "tau" else np.array([0.0]) for ax, kd in zip(axes, kinds, strict=True)]
    full = int(np.prod([len(ax) for ax in axes]))
    if full <= max_grid:
        grid = np.array(list(itertools.product(*axes)), dtype=float)
    else:
        grid = scipy.stats.qmc.Halton(d=k, scramble=False).random(int(max_grid) + 1)[1:]
    scores = np.array([evaluate(u, "grid") for u in grid])
    admissible = np.flatnonzero(np.isfinite(scores))
    if admissible.size == 0:
        raise OptimizationError(
            f"no candidate on the {len(grid)}-point grid over tau in {tau_bounds} rad/s, zeta in "
            f"{zeta_bounds} gives a stable closed loop 1/(1 + L); widen the box or check open_loop"
        )

    # --- local refinements from the best distinct grid points
    order = admissible[np.argsort(-scores[admissible], kind="stable")]
    starts: list[np.ndarray] = []
    for i in order:
        if all(np.max(np.abs(grid[i] - s0)) > 1.5 / max(n_tau, 2) for s0 in starts):
            starts.append(grid[i])
        if len(starts) >= n_starts:
            break
    for u0 in starts:
        scipy.optimize.minimize(
            lambda u: -evaluate(u, "refine") if np.isfinite(evaluate(u, "refine")) else 1e6,
            u0,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * k,
            options={"xatol": 1e-4, "fatol": 1e-10, "maxfev": int(local_maxfev)},
        )
    # the best admissible candidate ever evaluated (grid or refinement)
    best_key = max(cache, key=lambda key_: cache[key_][0])
    theta = np.array(best_key)
    best_u = np.array(
        [
            (math.log(t) - math.log(t_lo)) / (math.log(t_hi) - math.log(t_lo))
            if kd == "tau"
            else ((t - z_lo) / (z_hi - z_lo) if z_hi > z_lo else 0.0)
            for t, kd in zip(theta, kinds, strict=True)
        ]
    )
    spec = to_spec(theta)
    met = cache[best_key][1]
    assert met is not None  # best_score is finite
    at_bounds = tuple(
        nm
        for nm, ui, kd in zip(names, np.clip(best_u, 0, 1), kinds, strict=True)
        if (kd == "tau" or z_hi > z_lo) and (ui <= 1e-3 or ui >= 1 - 1e-3)
    )
    return CompensatorOptimum(
        spec=spec,
        compensator=spec.transfer_function(),
        M=float(met.M),
        r1=float(met.r1),
        r2=float(met.r2),
        metrics=met,
        alpha=a,
        structure=(p, q),
        landscape=pd.DataFrame(rows),
        n_evaluations=len(rows),
        at_bounds=at_bounds,
    )


def proposition_table(
    open_loop: Callable[[control.TransferFunction], object],
    *,
    w_c: float,
    zeta: float = 0.5,
    tau_factors: tuple[float, ...] = (2.0, 5.0, 10.0, 20.0),
    zetas: tuple[float, ...] = (0.2, 0.5, 1.0 / math.sqrt(2.0)),
    bandwidth_factor: float = 5.0,
    alpha: float = 0.5,
    metric_options: dict | None = None,
) -> pd.DataFrame:
    """Propositions 1 and 2 measured: phase loss at a crossover and the resulting margins.

    Second-order compensators (relative degree 2) are compared in three groups:

    * ``"P1 distance"``: for ``tau = k w_c``, ``k`` in ``tau_factors``, a complex pair
      ``(tau, zeta)`` and two real poles at ``tau`` (Proposition 1: farther = more stable);
    * ``"P2 same tau"``: at ``tau = bandwidth_factor * w_c``, complex pairs with each ``zeta``
      in ``zetas`` versus two real poles at the same ``tau`` (= the ``zeta = 1`` pair);
    * ``"P2 same -3 dB"``: every filter has its -3 dB frequency at ``w_b = bandwidth_factor *
      w_c`` (:func:`equal_bandwidth_complex_tau`, :func:`equal_bandwidth_real_tau`).

    Parameters
    ----------
    open_loop : callable
        ``open_loop(C) -> L`` as in :func:`optimize_compensator`.
    w_c : float
        Crossover [rad/s] at which the phase loss is read (e.g. the gain crossover of the loop).
    zeta : float
        Damping of the complex pairs of the ``"P1 distance"`` group.
    tau_factors : tuple of float
        ``tau / w_c`` ratios of the ``"P1 distance"`` group.
    zetas : tuple of float
        Dampings of the ``"P2"`` groups.
    bandwidth_factor : float
        ``tau / w_c`` (same tau) and ``w_b / w_c`` (same -3 dB) of the ``"P2"`` groups.
    alpha : float
        Weight of eq. (22) for the ``M`` column.
    metric_options : dict, optional
        Keyword arguments for :func:`nyquist_metrics`.

    Returns
    -------
    pandas.DataFrame
        Columns ``group``, ``filter``, ``tau_rad_s``, ``zeta``, ``w3db_rad_s``,
        ``phase_loss_deg`` (at ``w_c``), ``pm_deg``, ``gm_db``, ``loop_wc_rad_s`` (the loop's
        own crossover at ``pm``), ``r1``, ``r2``, ``M``, ``stable``.
    """
    w_c = check_positive("w_c", w_c)
    zeta = check_positive("zeta", zeta)
    bf = check_positive("bandwidth_factor", bandwidth_factor)
    opts = dict(metric_options or {})
    opts.pop("alpha", None)
    cases: list[tuple[str, str, CompensatorSpec]] = []
    for kf in tau_factors:
        tau = check_positive("tau_factors", kf) * w_c
        cases.append(
            ("P1 distance", f"complex pair zeta={zeta:g}", CompensatorSpec(complex_poles=((tau, zeta),)))
        )
        cases.append(("P1 distance", "two real poles", CompensatorSpec(real_poles=(tau, tau))))
    tau0 = bf * w_c
    for z in zetas:
        cases.append(
            ("P2 same tau", f"complex pair zeta={z:.3g}", CompensatorSpec(complex_poles=((tau0, z),)))
        )
    cases.append(("P2 same tau", "two real poles", CompensatorSpec(real_poles=(tau0, tau0))))
    w_b = bf * w_c
    for z in zetas:
        t = equal_bandwidth_complex_tau(w_b, z)
        cases.append(
            ("P2 same -3 dB", f"complex pair zeta={z:.3g}", CompensatorSpec(complex_poles=((t, z),)))
        )
    tr = equal_bandwidth_real_tau(w_b, 2)
    cases.append(("P2 same -3 dB", "two real poles", CompensatorSpec(real_poles=(tr, tr))))

    rows = []
    for group, label, spec in cases:
        met = nyquist_metrics(open_loop(spec.transfer_function()), alpha=alpha, **opts)
        if spec.complex_poles:
            tau, z = spec.complex_poles[0]
        else:
            tau, z = spec.real_poles[0], 1.0
        rows.append(
            dict(
                group=group,
                filter=label,
                tau_rad_s=tau,
                zeta=z,
                w3db_rad_s=spec.bandwidth(),
                phase_loss_deg=phase_loss(spec, w_c),
                pm_deg=met.pm,
                gm_db=met.gm_db,
                loop_wc_rad_s=met.w_pm,
                r1=met.r1,
                r2=met.r2,
                M=met.M,
                stable=met.closed_loop_stable,
            )
        )
    return pd.DataFrame(rows)

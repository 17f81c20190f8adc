"""Pareto fronts of the HDD study: PES reduction against robustness, for every kind of design.

A comparison at one operating point (the conventional DO at the proposed DO's nominal ``r1``)
is only as good as the point: where a family's curve is flat, a small change of the target
moves the verdict a lot.  This module evaluates *families* of designs on the robustness map's
plant grid (:func:`.robustness.perturbed_parameters`: the resonance of ``P_r`` scaled by
0.8 .. 1.2, its damping by 0.5 .. 2) and reads the comparison off the fronts:

* ``outer_retuned``: no DO, the outer loop of eq. (28) re-designed over its crossover (the
  practitioner's first alternative: re-tune the one feedback controller);
* ``conventional``: the low-pass-Q DO of Section 2.1, each family and order over a dense
  log grid of bandwidths, refined where the curve is on a front (no grid artefacts);
* ``proposed``: the DO of the paper (H-infinity Q, eq. 21, compensator of eq. 23) under each
  metric reading (interpretation (a)) and design level (g).

Every design is judged on every grid point by its rebuilt servo loop: internal stability,
``r1 = 1/||S||_inf`` of the total loop (:func:`dostudy.lti.modulus.modulus_margin_exact`, the
exact norm), the PES variance for a held white torque disturbance
(:func:`~.measures.stationary_variance`) and the variance that position-sensor noise ``n``
adds to the true position (``y = -T n``, ``T = L/(1 + L)`` of the total loop).  PES reductions
are against the study's own outer loop without DO (960 Hz) *on the same perturbed plant*.  The
noise level is a stated choice (:attr:`FrontOptions.noise_share`); because both variances are
kept per point, any other share is a re-reading of the same table (:func:`pes_reduction`).

No NaN anywhere: an unstable point has the study's one convention
(:data:`.measures.UNSTABLE_METRICS`: ``r1 = 0``, infinite variances, the reduction ``-inf``);
a design that is unstable on any point has ``worst_r1 = 0`` and ``stable = False``.
Frequencies in [Hz].
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd

from ...do.conventional import Q_FAMILIES, conventional_do
from ...do.metric import nyquist_metrics
from ...errors import InvalidParameterError
from ...lti.margins import OpenLoop
from ...lti.modulus import modulus_margin_exact
from ...models.hdd import hdd_models
from ...models.params import HDDParameters
from ...validation import check_int
from ..sweep import EXECUTORS, sweep
from .config import CONFIG
from .front_readings import read_front
from .interpretation import INTERPRETATION_OPTIONS
from .measures import UNSTABLE_METRICS, stationary_variance
from .pipeline import noise_gain_of, q_design_at, realize_proposed, study_base, study_outer_loop
from .robustness import DesignSpec, perturbed_parameters, scale_axis

__all__ = [
    "FRONT_KINDS",
    "REFERENCE_DESIGN",
    "FrontOptions",
    "FrontCandidate",
    "Fronts",
    "candidates",
    "evaluate_fronts",
    "pareto_mask",
    "pes_reduction",
    "refine_at",
]

#: The kinds of design on the fronts (module docstring).
FRONT_KINDS = ("outer_retuned", "conventional", "proposed")
#: How the metric readings (interpretation (a)) are named in the design labels.
_LOOP_NAMES = {"total": "total", "do": "DO"}
#: The design every PES reduction is taken against (the study's outer loop, no DO).
REFERENCE_DESIGN = "no DO (study outer loop)"


@dataclass(frozen=True)
class FrontOptions:
    """What the fronts sweep (one frozen, validated options object).

    Attributes
    ----------
    families : tuple of str
        Conventional Q families (:data:`dostudy.do.conventional.Q_FAMILIES`).
    orders : tuple of int
        Conventional Q orders (at least the relative degree of ``P_n``, 2).
    bandwidth_hz : (float, float)
        Range of the conventional Q bandwidth [Hz], log grid of ``n_bandwidth`` points.
    n_bandwidth : int
    refine : int
        Refinement passes: each inserts the geometric midpoint between neighbours of a curve
        of which one is on a front.
    crossover_hz : (float, float)
        Range of the re-tuned outer loop's crossover [Hz], log grid of ``n_crossover`` points.
    n_crossover : int
    metric_loops, design_levels : tuple of str
        The proposed DOs: every combination of these readings (a) and levels (g).
    noise_share : float
        Sensor-noise level, in ``[0, 1)``: the share of the *reference* loop's nominal PES
        variance that the noise makes (0.2: a fifth).  Only the "with noise" columns use it.
    resonance_scale, damping_scale : (float, float)
    n_resonance, n_damping : int
        The plant grid (the robustness map's 9 x 7 by default).
    executor : str
        :func:`dostudy.studies.sweep.sweep` executor (``"process"``: one design per task).
    """

    families: tuple[str, ...] = Q_FAMILIES
    orders: tuple[int, ...] = (2, 3)
    bandwidth_hz: tuple[float, float] = (100.0, 4000.0)
    n_bandwidth: int = 20
    refine: int = 0
    crossover_hz: tuple[float, float] = (400.0, 2000.0)
    n_crossover: int = 11
    metric_loops: tuple[str, ...] = INTERPRETATION_OPTIONS["metric_loop"]
    design_levels: tuple[str, ...] = INTERPRETATION_OPTIONS["design_level"]
    noise_share: float = 0.2
    resonance_scale: tuple[float, float] = (0.8, 1.2)
    damping_scale: tuple[float, float] = (0.5, 2.0)
    n_resonance: int = 9
    n_damping: int = 7
    executor: str = "process"

    def __post_init__(self) -> None:
        def subset(name, allowed):
            v = tuple(getattr(self, name))
            bad = [x for x in v if x not in allowed]
            if not v or bad:
                raise InvalidParameterError(f"{name} must be a non-empty subset of {allowed}, got {v!r}")
            object.__setattr__(self, name, v)

        subset("families", Q_FAMILIES)
        subset("metric_loops", INTERPRETATION_OPTIONS["metric_loop"])
        subset("design_levels", INTERPRETATION_OPTIONS["design_level"])
        orders = tuple(check_int("orders[i]", o) for o in self.orders)
        if not orders or min(orders) < 2:
            raise InvalidParameterError(
                f"orders must be integers >= 2 (relative degree of P_n), got {orders!r}"
            )
        object.__setattr__(self, "orders", orders)
        for rng, n in (("bandwidth_hz", "n_bandwidth"), ("crossover_hz", "n_crossover")):
            scale_axis(rng, getattr(self, rng), n, getattr(self, n), log=True)
        check_int("refine", self.refine)
        if self.refine < 0:
            raise InvalidParameterError(f"refine must be >= 0, got {self.refine}")
        share = float(self.noise_share)
        if not 0.0 <= share < 1.0:
            raise InvalidParameterError(f"noise_share must be in [0, 1), got {self.noise_share!r}")
        scale_axis("resonance_scale", self.resonance_scale, "n_resonance", self.n_resonance, log=False)
        scale_axis("damping_scale", self.damping_scale, "n_damping", self.n_damping, log=True)
        if self.executor not in EXECUTORS:
            raise InvalidParameterError(f"executor must be one of {EXECUTORS}, got {self.executor!r}")


@dataclass(frozen=True)
class FrontCandidate:
    """One design on the fronts: its label, kind, group (curve), swept parameter and recipe.

    ``recipe`` rebuilds the design anywhere (a worker process cannot receive a
    ``control.StateSpace``): ``("outer", crossover_hz)``, ``("conventional", family, order,
    bandwidth_hz)`` or ``("proposed", metric_loop, design_level)``.
    """

    design: str
    kind: str
    group: str
    parameter_hz: float
    recipe: tuple

    @property
    def spec(self) -> DesignSpec:
        """The design's fixed controller pieces (:class:`~.robustness.DesignSpec`)."""
        return _spec(self.recipe)


@functools.lru_cache(maxsize=512)
def _spec(recipe: tuple) -> DesignSpec:
    m, _, _, outer = study_base()
    kind, *args = recipe
    if kind == "outer":
        (fc,) = args
        if fc == float(outer.crossover_hz):
            return DesignSpec(outer.C)
        return DesignSpec(study_outer_loop(fc).C)
    if kind == "conventional":
        family, order, bw = args
        return DesignSpec(outer.C, conventional_do(m.P_n, bandwidth_hz=bw, order=order, family=family))
    if kind == "proposed":
        metric_loop, level = args
        _, do = realize_proposed(q_design_at(noise_gain_of(level)), metric_loop, "parallel")
        return DesignSpec(outer.C, do)
    raise InvalidParameterError(f"unknown recipe {recipe!r}")


def _conventional(family: str, order: int, bw: float) -> FrontCandidate:
    return FrontCandidate(
        f"conventional {family} {order} @ {bw:.1f} Hz",
        "conventional",
        f"conventional DO, {family} order {order}",
        float(bw),
        ("conventional", family, int(order), float(bw)),
    )


def _retuned(fc: float) -> FrontCandidate:
    return FrontCandidate(
        f"no DO, crossover {fc:.1f} Hz",
        "outer_retuned",
        "no DO, outer loop re-tuned",
        float(fc),
        ("outer", float(fc)),
    )


def candidates(options: FrontOptions = FrontOptions()) -> list[FrontCandidate]:
    """The designs of the first pass: the reference, the re-tuned outer loops, the conventional
    DOs of every family and order on the bandwidth grid, and the proposed DOs."""
    if not isinstance(options, FrontOptions):
        raise InvalidParameterError(f"options must be FrontOptions, got {type(options).__name__}")
    _, _, _, outer = study_base()
    fc0 = float(outer.crossover_hz)
    out = [
        FrontCandidate(REFERENCE_DESIGN, "outer_retuned", "no DO, outer loop re-tuned", fc0, ("outer", fc0))
    ]
    out += [_retuned(fc) for fc in np.geomspace(*options.crossover_hz, options.n_crossover)]
    for fam in options.families:
        for order in options.orders:
            out += [
                _conventional(fam, order, bw)
                for bw in np.geomspace(*options.bandwidth_hz, options.n_bandwidth)
            ]
    for ml in options.metric_loops:
        for level in options.design_levels:
            out.append(
                FrontCandidate(
                    f"proposed DO (M on {_LOOP_NAMES[ml]} loop, {level} Q)",
                    "proposed",
                    f"proposed DO, M on {_LOOP_NAMES[ml]} loop, {level} Q",
                    math.nan,
                    ("proposed", ml, level),
                )
            )
    return out


def _point(spec: DesignSpec, params: HDDParameters, fs_hz: float) -> dict:
    """One design on one plant: stability, r1, disturbance and unit-noise PES variances."""
    loop = spec.loop(hdd_models(params).P_id)
    if not loop.stable:
        u = UNSTABLE_METRICS
        return dict(stable=False, r1=u["r1"], pes_variance=u["pes_variance"],
                    noise_variance=u["pes_variance"])
    r1, _ = modulus_margin_exact(OpenLoop(loop.L_total))  # 1/||S||_inf, the level-set norm
    T = control.feedback(loop.L_total, 1)  # y = -T n for noise n on the measured position
    return dict(
        stable=True,
        r1=float(r1),
        pes_variance=stationary_variance(loop.transfer("y"), fs_hz),
        noise_variance=stationary_variance(T, fs_hz),
    )


def _design_rows(recipe: tuple, resonance_scales, damping_scales, fs_hz: float) -> list:
    """Every grid point of one design (top level: a worker process runs it), the nominal
    margins of its loop and its nominal point."""
    spec, params = _spec(recipe), study_base().models.params
    rows = []
    for a in resonance_scales:
        for b in damping_scales:
            p = perturbed_parameters(params, float(a), float(b))
            rows.append(
                dict(
                    resonance_scale=float(a),
                    damping_scale=float(b),
                    nominal=bool(a == 1.0 and b == 1.0),
                    **_point(spec, p, fs_hz),
                )
            )
    loop = spec.loop(hdd_models(params).P_id)
    margins = dict(gm_db=UNSTABLE_METRICS["gm_db"], pm_deg=UNSTABLE_METRICS["pm_deg"])
    if loop.stable:
        nm = nyquist_metrics(loop.L_total, alpha=CONFIG.alpha)
        margins = dict(gm_db=float(nm.gm_db), pm_deg=float(nm.pm))
    return [rows, margins, _point(spec, params, fs_hz)]


def pes_reduction(variance, reference_variance) -> np.ndarray:
    """``100 (1 - var / var_ref)`` [%]; ``-inf`` where ``var`` is infinite (unstable loop)."""
    v, r = np.asarray(variance, float), np.asarray(reference_variance, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = 100.0 * (1.0 - v / r)
    return np.where(np.isfinite(v), out, UNSTABLE_METRICS["pes_improvement_pct"])


def pareto_mask(x, y) -> np.ndarray:
    """Rows not dominated when both ``x`` and ``y`` are to be maximized (ties kept)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.ones(x.size, bool)
    for i in range(x.size):
        dominated = (x >= x[i]) & (y >= y[i]) & ((x > x[i]) | (y > y[i]))
        keep[i] = not dominated.any() and np.isfinite(y[i])
    return keep


@dataclass(frozen=True, eq=False)
class Fronts:
    """Result of :func:`evaluate_fronts`.

    Attributes
    ----------
    points : pandas.DataFrame
        One row per design and grid point: ``design``, ``kind``, ``group``, ``parameter_hz``
        [Hz] (bandwidth or crossover; NaN-free: 0 for the proposed DOs), the grid scales,
        ``resonance_hz``, ``damping_ratio``, ``nominal``, ``stable``, ``r1`` [-],
        ``pes_variance`` and ``noise_variance`` (per unit noise variance) [rad^2],
        ``pes_reduction_pct`` and ``pes_noise_reduction_pct`` [%] against
        :data:`REFERENCE_DESIGN` on the same plant.
    designs : pandas.DataFrame
        One row per design: ``design_level`` (of a proposed DO; ``"n/a"`` otherwise),
        ``stable`` (on every grid point), ``n_stable``, ``nominal_r1``,
        ``worst_r1``, ``nominal_gm_db``, ``nominal_pm_deg``, and the four PES columns
        ``{nominal,worst}_pes{,_noise}_pct``; ``on_nominal_front`` / ``on_worst_front`` (Pareto
        front of PES reduction against nominal / worst-case ``r1``, without noise).
    noise_variance : float
        The sensor-noise variance of the "with noise" columns [rad^2 per unit disturbance
        variance] (from :attr:`FrontOptions.noise_share`).
    options : FrontOptions
    candidates : tuple of FrontCandidate
        Every design evaluated (first pass, refinements, operating-point bisections).
    raw : dict
        The per-design evaluations the tables are built from (:func:`refine_at` extends them).
    """

    points: pd.DataFrame
    designs: pd.DataFrame
    noise_variance: float
    options: FrontOptions
    candidates: tuple = dataclasses.field(default=(), repr=False)
    raw: dict = dataclasses.field(default_factory=dict, repr=False)

    def group(self, name: str) -> pd.DataFrame:
        """The designs of one curve (``group``), sorted by their parameter."""
        g = self.designs[self.designs.group == name]
        if g.empty:
            raise InvalidParameterError(f"no group {name!r}; groups: {sorted(self.designs.group.unique())}")
        return g.sort_values("parameter_hz")


def _evaluate(cands: list[FrontCandidate], options: FrontOptions, progress=None) -> dict:
    fsc = scale_axis("resonance_scale", options.resonance_scale, "n_resonance", options.n_resonance,
                     log=False)
    zsc = scale_axis("damping_scale", options.damping_scale, "n_damping", options.n_damping, log=True)
    out = {}
    # the proposed DOs run here: a worker would repeat their synthesis (they are few)
    for local in (True, False):
        cases = {
            c.design: dict(recipe=c.recipe, resonance_scales=fsc, damping_scales=zsc, fs_hz=CONFIG.fs_hz)
            for c in cands
            if (c.kind == "proposed") == local
        }
        if cases:
            res = sweep(
                _design_rows,
                cases,
                executor="serial" if local else options.executor,
                progress=progress,
                as_frame=False,
            )
            out.update(zip(cases, res, strict=True))
    return out


def _tables(
    cands: list[FrontCandidate], raw: dict, options: FrontOptions
) -> tuple[pd.DataFrame, pd.DataFrame, float]:
    m, _, _, _ = study_base()
    rows = []
    ref_rows, _, ref_nominal = raw[REFERENCE_DESIGN]
    ref_d = np.array([r["pes_variance"] for r in ref_rows])
    ref_n = np.array([r["noise_variance"] for r in ref_rows])
    vd0, vn0 = ref_nominal["pes_variance"], ref_nominal["noise_variance"]
    share = options.noise_share
    noise_var = share * vd0 / ((1.0 - share) * vn0)  # noise makes `share` of the reference's nominal PES
    summaries = []
    for c in cands:
        pts, margins, nom = raw[c.design]
        frame = pd.DataFrame(pts)
        par_hz = 0.0 if math.isnan(c.parameter_hz) else c.parameter_hz
        for k, v in reversed(
            (("design", c.design), ("kind", c.kind), ("group", c.group), ("parameter_hz", par_hz))
        ):
            frame.insert(0, k, v)
        p = [
            perturbed_parameters(m.params, a, b)
            for a, b in zip(frame.resonance_scale, frame.damping_scale, strict=True)
        ]
        frame["resonance_hz"] = [q.resonance_frequency_hz for q in p]
        frame["damping_ratio"] = [q.damping_ratio for q in p]
        frame["pes_reduction_pct"] = pes_reduction(frame.pes_variance, ref_d)
        frame["pes_noise_reduction_pct"] = pes_reduction(
            frame.pes_variance + noise_var * frame.noise_variance, ref_d + noise_var * ref_n
        )
        rows.append(frame)
        nom_d = pes_reduction(nom["pes_variance"], vd0)
        nom_n = pes_reduction(nom["pes_variance"] + noise_var * nom["noise_variance"], vd0 + noise_var * vn0)
        summaries.append(
            dict(
                design=c.design,
                kind=c.kind,
                group=c.group,
                parameter_hz=frame.parameter_hz.iloc[0],
                design_level=c.recipe[2] if c.kind == "proposed" else "n/a",
                stable=bool(frame.stable.all()),
                n_stable=int(frame.stable.sum()),
                n_points=len(frame),
                nominal_r1=nom["r1"],
                worst_r1=float(frame.r1.min()),
                **{f"nominal_{k}": v for k, v in margins.items()},
                nominal_pes_pct=float(nom_d),
                worst_pes_pct=float(frame.pes_reduction_pct.min()),
                nominal_pes_noise_pct=float(nom_n),
                worst_pes_noise_pct=float(frame.pes_noise_reduction_pct.min()),
            )
        )
    designs = pd.DataFrame(summaries)
    designs["on_nominal_front"] = pareto_mask(designs.nominal_r1, designs.nominal_pes_pct)
    designs["on_worst_front"] = pareto_mask(designs.worst_r1, designs.worst_pes_pct) & designs.stable
    return pd.concat(rows, ignore_index=True), designs, float(noise_var)


def _refined(designs: pd.DataFrame, cands: list[FrontCandidate], seen: set) -> list[FrontCandidate]:
    """Midpoints between curve neighbours of which one is on a front (not yet evaluated)."""
    by_name = {c.design: c for c in cands}
    new = []
    for _, g in designs[designs.kind != "proposed"].groupby("group"):
        g = g[g.design != REFERENCE_DESIGN].sort_values("parameter_hz")
        front = (g.on_nominal_front | g.on_worst_front).to_numpy()
        par = g.parameter_hz.to_numpy()
        for i in range(len(g) - 1):
            if front[i] or front[i + 1]:
                mid = float(np.sqrt(par[i] * par[i + 1]))
                c0 = by_name[g.design.iloc[i]]
                c = _candidate_like(c0, mid)
                if c.design not in seen:
                    seen.add(c.design)
                    new.append(c)
    return new


def evaluate_fronts(options: FrontOptions = FrontOptions(), *, progress=None) -> Fronts:
    """Evaluate every design of :func:`candidates` on the plant grid, refine, tabulate.

    Parameters
    ----------
    options : FrontOptions
    progress : callable, optional
        ``progress(done, total, design)`` of :func:`~dostudy.studies.sweep.sweep` (per pass).

    Returns
    -------
    Fronts

    Examples
    --------
    >>> opts = FrontOptions(families=("butterworth",), orders=(2,), n_bandwidth=3, refine=0,
    ...                     n_crossover=2, metric_loops=("do",), design_levels=("realizable",),
    ...                     n_resonance=3, n_damping=3, executor="serial")
    >>> f = evaluate_fronts(opts)  # doctest: +SKIP
    >>> sorted(f.designs.kind.unique())  # doctest: +SKIP
    ['conventional', 'outer_retuned', 'proposed']
    """
    if not isinstance(options, FrontOptions):
        raise InvalidParameterError(f"options must be FrontOptions, got {type(options).__name__}")
    cands = candidates(options)
    raw = _evaluate(cands, options, progress)
    seen = {c.design for c in cands}
    for _ in range(options.refine):
        _, designs, _ = _tables(cands, raw, options)
        new = _refined(designs, cands, seen)
        if not new:
            break
        raw.update(_evaluate(new, options, progress))
        cands = cands + new
    points, designs, noise_var = _tables(cands, raw, options)
    return Fronts(points, designs, noise_var, options, tuple(cands), raw)


def _candidate_like(c: FrontCandidate, parameter_hz: float) -> FrontCandidate:
    if c.kind == "outer_retuned":
        return _retuned(parameter_hz)
    _, family, order, _ = c.recipe  # ("conventional", family, order, bandwidth_hz)
    return _conventional(family, order, parameter_hz)


def refine_at(
    fronts: Fronts,
    *,
    constraint: str,
    at_least: float,
    value: str,
    require_stable: bool = False,
    steps: int = 5,
    progress=None,
) -> Fronts:
    """Bisect every curve at an operating point: the front read there without grid steps.

    For each curve (the re-tuned outer loop, each conventional family and order), the best
    design meeting ``constraint >= at_least`` (:func:`read_front`) and its neighbours on the
    curve that do not meet it bracket the operating point; ``steps`` bisections in log
    parameter close the bracket (each step evaluates the midpoints of every curve on the whole
    plant grid, in parallel).

    Returns
    -------
    Fronts
        ``fronts`` with the bisection designs added.
    """
    if not isinstance(fronts, Fronts):
        raise InvalidParameterError(f"fronts must be Fronts (evaluate_fronts()), got {type(fronts).__name__}")
    steps = check_int("steps", steps)
    if steps < 0:
        raise InvalidParameterError(f"steps must be >= 0, got {steps}")
    cands, raw, options = list(fronts.candidates), dict(fronts.raw), fronts.options
    if not cands:
        raise InvalidParameterError("fronts carries no candidates to refine (build it with evaluate_fronts)")
    by_name = {c.design: c for c in cands}
    designs = fronts.designs
    for _ in range(steps):
        new = []
        best = read_front(
            designs, value=value, constraint=constraint, at_least=at_least, require_stable=require_stable
        )
        for _, row in best[best.kind != "proposed"].iterrows():
            g = designs[designs.group == row.group].sort_values("parameter_hz").reset_index(drop=True)
            i = int(np.flatnonzero(g.design == row.design)[0])
            meets = (g[constraint] >= at_least) & (g.stable if require_stable else True)
            for j in (i - 1, i + 1):
                if 0 <= j < len(g) and not meets.iloc[j]:
                    mid = float(np.sqrt(g.parameter_hz.iloc[i] * g.parameter_hz.iloc[j]))
                    c = _candidate_like(by_name[row.design], mid)
                    if c.design not in by_name:
                        by_name[c.design] = c
                        new.append(c)
        if not new:
            break
        raw.update(_evaluate(new, options, progress))
        cands += new
        _, designs, _ = _tables(cands, raw, options)
    points, designs, noise_var = _tables(cands, raw, options)
    return Fronts(points, designs, noise_var, options, tuple(cands), raw)

"""Robustness of the study's designs to the real plant's resonance: maps over a perturbed ``P_r``.

The controllers stay as designed on the nominal models (the outer ``C`` of eq. 28 and each
DO's ``C_DO`` of eq. 21 or the conventional low-pass DO, all built on ``P_n``); only the real
plant ``P_id = P_n P_r`` (eq. 24) changes: the resonance frequency of ``P_r`` (eq. 26,
Table 1: 5930 Hz) is scaled linearly and its damping ratio (Table 1: 0.04) logarithmically.
On every grid point the full servo loop (:func:`dostudy.servo.loop.servo_loop`) is rebuilt
and judged:

* internal stability of the whole interconnection (:attr:`ServoLoop.stable`, every state);
* ``r1`` [-], gain margin [dB] and phase margin [deg] of the total open loop ``L_total``
  (:func:`dostudy.do.metric.nyquist_metrics`, the study's one margin engine);
* the PES variance for a white disturbance (:func:`~.measures.stationary_variance`, the study's
  one exact PES), and its change against the no-DO loop *on the same perturbed plant*.

Unstable points carry explicit sentinels, never NaN (see :data:`UNSTABLE_SENTINELS` and
:data:`STATUS`).  Frequencies are in [Hz] at this level.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...do.metric import nyquist_metrics
from ...do.observer import DisturbanceObserver
from ...errors import InvalidParameterError
from ...models.hdd import hdd_models
from ...models.params import HDDParameters, load_hdd_parameters
from ...servo.loop import STRUCTURES, ServoLoop, servo_loop
from ...validation import check_int, check_positive
from .config import CONFIG
from .measures import UNSTABLE_METRICS, stationary_variance
from .pipeline import Study

__all__ = [
    "STATUS",
    "UNSTABLE_SENTINELS",
    "DesignSpec",
    "study_designs",
    "perturbed_parameters",
    "scale_axis",
    "stationary_variance",
    "RobustnessSummary",
    "RobustnessMap",
    "robustness_map",
]

#: Meaning of the ``status`` column of :attr:`RobustnessMap.frame`.
STATUS = {
    "ok": "loop internally stable; every column is a computed value",
    "unstable": "loop not internally stable: r1, GM, PM, PES are the sentinels of UNSTABLE_SENTINELS",
    "reference_unstable": (
        "loop stable but the reference (no-DO) loop on the same plant is not: its PES is infinite, "
        "so pes_improvement_pct is the limit 100"
    ),
}

#: Values written for an internally unstable loop (no margin left, unbounded PES): the study's
#: one convention, :data:`.measures.UNSTABLE_METRICS`.
UNSTABLE_SENTINELS = dict(UNSTABLE_METRICS)


@dataclass(frozen=True)
class DesignSpec:
    """The fixed controller pieces of one design, from which its loop on any plant is rebuilt.

    Attributes
    ----------
    C : control.StateSpace
        Outer controller (positive-gain convention, ``u_C = -C y``), eq. (28).
    do : dostudy.do.observer.DisturbanceObserver or None
        The DO (None: the outer loop alone).
    structure : {"parallel", "conventional"}
        DO wiring (interpretation (b), :mod:`dostudy.servo.loop`).
    """

    C: object
    do: DisturbanceObserver | None = None
    structure: str = "parallel"

    def __post_init__(self) -> None:
        if self.structure not in STRUCTURES:
            raise InvalidParameterError(f"unknown structure {self.structure!r}; use one of {STRUCTURES}")
        if self.do is not None and not isinstance(self.do, DisturbanceObserver):
            raise InvalidParameterError(
                f"do must be a DisturbanceObserver or None, got {type(self.do).__name__}"
            )

    def loop(self, P_id) -> ServoLoop:
        """The servo loop of this design around the plant ``P_id``."""
        return servo_loop(P_id, self.C, self.do, structure=self.structure)

    __call__ = loop


def study_designs(
    study: Study, *, names: tuple[str, ...] | None = None, label: str = "{name}"
) -> dict[str, DesignSpec]:
    """The designs of a :class:`~.pipeline.Study` as :class:`DesignSpec` (controllers fixed).

    Parameters
    ----------
    study : Study
    names : tuple of str, optional
        Which of ``"none"``, ``"conventional"``, ``"proposed"`` (default all three).
    label : str
        Format of the keys, with ``{name}`` the design (e.g. ``"{name} (metric on total)"``
        to merge the designs of several studies into one mapping).

    Returns
    -------
    dict
        Label -> :class:`DesignSpec`.
    """
    if not isinstance(study, Study):
        raise InvalidParameterError(f"study must be a Study (build_study()), got {type(study).__name__}")
    dos = {"none": None, "conventional": study.conventional, "proposed": study.proposed}
    names = tuple(dos) if names is None else tuple(names)
    unknown = [n for n in names if n not in dos]
    if unknown or not names:
        raise InvalidParameterError(f"names must be a non-empty subset of {tuple(dos)}, got {names!r}")
    try:
        keys = [label.format(name=n) for n in names]
    except (KeyError, IndexError, AttributeError) as exc:
        raise InvalidParameterError(
            f"label must be a format string using only {{name}}, got {label!r}"
        ) from exc
    if len(set(keys)) != len(keys):
        raise InvalidParameterError(f"label {label!r} gives duplicate keys {keys}; include {{name}}")
    st = study.interpretation.structure
    return {k: DesignSpec(study.outer.C, dos[n], st) for k, n in zip(keys, names, strict=True)}


def perturbed_parameters(
    params: HDDParameters, resonance_scale: float, damping_scale: float
) -> HDDParameters:
    """``params`` with the resonance frequency and damping ratio of ``P_r`` scaled.

    Parameters
    ----------
    params : HDDParameters
        Nominal parameters (Table 1).
    resonance_scale, damping_scale : float
        Factors [-] on ``resonance_frequency_hz`` and ``damping_ratio`` (1 = nominal).

    Examples
    --------
    >>> from dostudy.models.params import load_hdd_parameters
    >>> p = perturbed_parameters(load_hdd_parameters(), 1.1, 0.5)
    >>> round(p.resonance_frequency_hz, 6), round(p.damping_ratio, 6)
    (6523.0, 0.02)
    """
    if not isinstance(params, HDDParameters):
        raise InvalidParameterError(f"params must be HDDParameters, got {type(params).__name__}")
    fs = check_positive("resonance_scale", resonance_scale)
    zs = check_positive("damping_scale", damping_scale)
    zeta = params.damping_ratio * zs
    if not zeta < 1.0:
        raise InvalidParameterError(
            f"damping_scale {zs:g} makes the damping ratio {zeta:g} >= 1 (nominal {params.damping_ratio:g}); "
            "the resonance model of eq. (26) needs 0 < zeta < 1: choose a smaller scale"
        )
    return dataclasses.replace(
        params, resonance_frequency_hz=params.resonance_frequency_hz * fs, damping_ratio=zeta
    )


@dataclass(frozen=True)
class RobustnessSummary:
    """One design over the whole perturbation grid.

    ``worst_*`` are taken over the internally stable points only (None if there is none);
    ``fraction_stable`` says how many points that is.

    Attributes
    ----------
    design : str
    n_points, n_stable : int
    fraction_stable : float
        ``n_stable / n_points`` [-].
    worst_r1 : float or None
        Smallest ``r1`` [-].
    worst_r1_at : (float, float) or None
        ``(resonance [Hz], damping ratio [-])`` of ``worst_r1``.
    worst_gm_db, worst_pm_deg : float or None
        Smallest gain margin [dB] and phase margin [deg].
    worst_pes_variance : float or None
        Largest PES variance [rad^2 per unit disturbance variance].
    worst_pes_improvement_pct : float or None
        Smallest PES improvement against the reference [%] (None without reference).
    nominal_stable : bool
    nominal_r1, nominal_gm_db, nominal_pm_deg, nominal_pes_variance : float
        The same on the nominal plant (sentinels if unstable).
    nominal_pes_improvement_pct : float or None
    """

    design: str
    n_points: int
    n_stable: int
    fraction_stable: float
    worst_r1: float | None
    worst_r1_at: tuple[float, float] | None
    worst_gm_db: float | None
    worst_pm_deg: float | None
    worst_pes_variance: float | None
    worst_pes_improvement_pct: float | None
    nominal_stable: bool
    nominal_r1: float
    nominal_gm_db: float
    nominal_pm_deg: float
    nominal_pes_variance: float
    nominal_pes_improvement_pct: float | None


@dataclass(frozen=True, eq=False)
class RobustnessMap:
    """Result of :func:`robustness_map`.

    Attributes
    ----------
    frame : pandas.DataFrame
        One row per design and grid point.  Columns: ``design``; ``resonance_scale``,
        ``damping_scale`` [-]; ``resonance_hz`` [Hz], ``damping_ratio`` [-] of the perturbed
        ``P_r``; ``nominal`` (both scales 1); ``stable`` (internal stability of the whole
        loop); ``spectral_abscissa`` [rad/s] (largest real part of the loop's poles, finite
        always: how unstable); ``status`` (:data:`STATUS`); ``r1`` [-], ``gm_db`` [dB],
        ``pm_deg`` [deg] of ``L_total`` (``gm_db = inf``: no phase crossover);
        ``pes_variance`` (:func:`stationary_variance` of ``d -> y``); with a reference also
        ``pes_improvement_pct`` = ``100 (1 - var / var_reference)`` [%] on the same plant.
        No NaN: unstable points hold :data:`UNSTABLE_SENTINELS`.
    summaries : dict
        Design -> :class:`RobustnessSummary`.
    nominal : HDDParameters
        The unperturbed parameters.
    resonance_scales, damping_scales : numpy.ndarray
        The grid factors [-].
    reference : str or None
        The design the PES is compared with.
    fs_hz : float
        Sampling rate of the PES variance [Hz].
    """

    frame: pd.DataFrame
    summaries: dict[str, RobustnessSummary]
    nominal: HDDParameters
    resonance_scales: np.ndarray
    damping_scales: np.ndarray
    reference: str | None
    fs_hz: float

    def summary_frame(self) -> pd.DataFrame:
        """The summaries as one table (one row per design)."""
        return pd.DataFrame([dataclasses.asdict(s) for s in self.summaries.values()])


def scale_axis(name: str, bounds, n_name: str, n, *, log: bool) -> np.ndarray:
    """A validated grid of ``n`` scale factors on ``bounds`` (linear, or geometric with ``log``).

    The nominal factor 1 is snapped exactly when the grid comes within 1e-12 of it; ``name`` and
    ``n_name`` name the arguments in the error messages.
    """
    try:
        lo, hi = bounds
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(
            f"{name} must be a (lo, hi) pair of scale factors, got {bounds!r}"
        ) from exc
    lo, hi = check_positive(f"{name}[0]", lo), check_positive(f"{name}[1]", hi)
    n = check_int(n_name, n)
    if n < 1:
        raise InvalidParameterError(f"{n_name} must be >= 1, got {n}")
    if n == 1 and lo != hi:
        raise InvalidParameterError(f"{n_name}=1 needs {name} with lo == hi, got {bounds!r}")
    if n > 1 and not lo < hi:
        raise InvalidParameterError(f"{name} must satisfy lo < hi for {n} points, got {bounds!r}")
    x = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    x[np.isclose(x, 1.0, rtol=0.0, atol=1e-12)] = 1.0  # the nominal factor exactly
    return x


def _as_designs(designs) -> tuple[dict[str, Callable], HDDParameters | None]:
    if isinstance(designs, Study):
        return dict(study_designs(designs)), designs.models.params
    if not isinstance(designs, Mapping) or not designs:
        raise InvalidParameterError(
            "designs must be a Study or a non-empty mapping name -> DesignSpec "
            "(or a callable P_id -> ServoLoop)"
        )
    out = {}
    for k, v in designs.items():
        if not isinstance(k, str) or not k:
            raise InvalidParameterError(f"design names must be non-empty strings, got {k!r}")
        if not callable(v):
            raise InvalidParameterError(
                f"design {k!r} must be a DesignSpec or a callable P_id -> ServoLoop, got {type(v).__name__}"
            )
        out[k] = v
    return out, None


def _evaluate(loop: ServoLoop, fs_hz: float) -> dict:
    if not isinstance(loop, ServoLoop):
        raise InvalidParameterError(f"a design callable must return a ServoLoop, got {type(loop).__name__}")
    row = dict(stable=bool(loop.stable), spectral_abscissa=float(loop.spectral_abscissa))
    if not loop.stable:
        row.update({k: v for k, v in UNSTABLE_SENTINELS.items() if k != "pes_improvement_pct"})
        return row
    nm = nyquist_metrics(loop.L_total, alpha=CONFIG.alpha)
    row.update(
        r1=float(nm.r1),
        gm_db=float(nm.gm_db),
        pm_deg=float(nm.pm),
        pes_variance=stationary_variance(loop.transfer("y"), fs_hz),
    )
    return row


def _improvement(row: dict, ref: dict) -> tuple[float, str]:
    if not row["stable"]:
        return UNSTABLE_SENTINELS["pes_improvement_pct"], "unstable"
    if not ref["stable"]:
        return 100.0, "reference_unstable"
    return 100.0 * (1.0 - row["pes_variance"] / ref["pes_variance"]), "ok"


def _worst(rows: pd.DataFrame, col: str, largest: bool = False):
    if rows.empty or col not in rows:
        return None, None
    i = rows[col].idxmax() if largest else rows[col].idxmin()
    return float(rows.at[i, col]), (float(rows.at[i, "resonance_hz"]), float(rows.at[i, "damping_ratio"]))


def robustness_map(
    designs,
    *,
    params: HDDParameters | None = None,
    resonance_scale: tuple[float, float] = (0.8, 1.2),
    damping_scale: tuple[float, float] = (0.5, 2.0),
    n_resonance: int = 9,
    n_damping: int = 7,
    reference: str | None = "none",
    fs_hz: float = CONFIG.fs_hz,
) -> RobustnessMap:
    """Evaluate fixed designs on a grid of perturbed real plants ``P_id`` (resonance of ``P_r``).

    Parameters
    ----------
    designs : Study or mapping
        A :class:`~.pipeline.Study` (its three designs), or name -> :class:`DesignSpec` (or
        any callable ``P_id -> ServoLoop``), e.g. merged :func:`study_designs` of several
        studies.
    params : HDDParameters, optional
        Nominal plant; default the study's (for a Study) or Table 1.
    resonance_scale : (float, float)
        Range of the factor on the resonance frequency [-] (default +-20 %), linear grid.
    damping_scale : (float, float)
        Range of the factor on the damping ratio [-] (default x0.5 .. x2), log grid.
    n_resonance, n_damping : int
        Grid sizes (odd sizes of ranges symmetric about 1 contain the nominal plant).
    reference : str or None
        Design whose PES on the same perturbed plant the others are compared with
        (``pes_improvement_pct``); None for no comparison.  Must be a key of ``designs``.
        Independent of the study's ``interpretation.reference`` (default: the no-DO loop).
    fs_hz : float
        Sampling rate of the held white disturbance for the PES variance [Hz].

    Returns
    -------
    RobustnessMap
        ``frame`` (tidy, one row per design x grid point) and ``summaries`` (per design).

    Raises
    ------
    InvalidParameterError
        Bad ranges or sizes, a damping ratio pushed to >= 1, unknown reference, bad designs.

    Examples
    --------
    >>> from dostudy.studies.hdd import build_study
    >>> rm = robustness_map(build_study(), n_resonance=3, n_damping=3)  # doctest: +SKIP
    >>> len(rm.frame), sorted(rm.summaries)  # doctest: +SKIP
    (27, ['conventional', 'none', 'proposed'])
    >>> rm.summary_frame()[["design", "fraction_stable", "worst_r1", "nominal_r1"]]  # doctest: +SKIP

    An outer loop of eq. (28) alone (960 Hz crossover) needs no DO design and is fast:

    >>> from dostudy.models.hdd import hdd_models
    >>> from dostudy.servo.outer import outer_loop
    >>> m = hdd_models()
    >>> C = outer_loop(m.P_n, m.P_id, crossover_hz=960.0).C
    >>> rm = robustness_map({"none": DesignSpec(C)}, n_resonance=3, n_damping=3)
    >>> rm.summaries["none"].fraction_stable, rm.frame.status.unique().tolist()
    (1.0, ['ok'])
    """
    specs, study_params = _as_designs(designs)
    if params is None:
        params = study_params if study_params is not None else load_hdd_parameters()
    if not isinstance(params, HDDParameters):
        raise InvalidParameterError(f"params must be HDDParameters, got {type(params).__name__}")
    fsc = scale_axis("resonance_scale", resonance_scale, "n_resonance", n_resonance, log=False)
    zsc = scale_axis("damping_scale", damping_scale, "n_damping", n_damping, log=True)
    perturbed_parameters(params, float(fsc[-1]), float(zsc[-1]))  # checks zeta < 1 up front
    if reference is not None and reference not in specs:
        raise InvalidParameterError(
            f"reference {reference!r} is not among the designs {sorted(specs)}; pass reference=None to skip"
        )
    fs = check_positive("fs_hz", fs_hz)

    def point(p: HDDParameters) -> dict[str, dict]:
        P_id = hdd_models(p).P_id
        res = {name: _evaluate(spec(P_id), fs) for name, spec in specs.items()}
        for row in res.values():
            if reference is None:
                row["status"] = "ok" if row["stable"] else "unstable"
            else:
                row["pes_improvement_pct"], row["status"] = _improvement(row, res[reference])
        return res

    rows = []
    for a in fsc:
        for b in zsc:
            p = perturbed_parameters(params, float(a), float(b))
            for name, r in point(p).items():
                rows.append(
                    dict(
                        design=name,
                        resonance_scale=float(a),
                        damping_scale=float(b),
                        resonance_hz=p.resonance_frequency_hz,
                        damping_ratio=p.damping_ratio,
                        nominal=bool(a == 1.0 and b == 1.0),
                        **r,
                    )
                )
    cols = [
        "design",
        "resonance_scale",
        "damping_scale",
        "resonance_hz",
        "damping_ratio",
        "nominal",
        "stable",
        "spectral_abscissa",
        "status",
        "r1",
        "gm_db",
        "pm_deg",
        "pes_variance",
    ]
    if reference is not None:
        cols.append("pes_improvement_pct")
    frame = pd.DataFrame(rows, columns=cols)

    nominal = point(params)
    summaries = {}
    for name in specs:
        sub = frame[frame.design == name]
        ok = sub[sub.stable]
        nom = nominal[name]
        w_r1, at = _worst(ok, "r1")
        summaries[name] = RobustnessSummary(
            design=name,
            n_points=len(sub),
            n_stable=len(ok),
            fraction_stable=len(ok) / len(sub),
            worst_r1=w_r1,
            worst_r1_at=at,
            worst_gm_db=_worst(ok, "gm_db")[0],
            worst_pm_deg=_worst(ok, "pm_deg")[0],
            worst_pes_variance=_worst(ok, "pes_variance", largest=True)[0],
            worst_pes_improvement_pct=_worst(ok, "pes_improvement_pct")[0] if reference else None,
            nominal_stable=nom["stable"],
            nominal_r1=nom["r1"],
            nominal_gm_db=nom["gm_db"],
            nominal_pm_deg=nom["pm_deg"],
            nominal_pes_variance=nom["pes_variance"],
            nominal_pes_improvement_pct=nom.get("pes_improvement_pct"),
        )
    return RobustnessMap(frame, summaries, params, fsc, zsc, reference, fs)

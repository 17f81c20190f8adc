"""The multirate parts of a design configuration: the NSS benchmark plant, a multirate outer loop.

Private helper of :mod:`dostudy.app.config` (split off to keep that module short).  It reads

* ``[plant] form = "nss"``: a plant of the public NSS HDD benchmark (``version``, 1-based
  ``model``, ``loop_gain``), continuous and without its input delay, with the benchmark's
  timing (:class:`BenchmarkPlant`); ``[nominal] form = "first_mode"`` is then the benchmark's
  ``P_n`` (the 90 Hz mode);
* ``[sampling] input_sample_time_s``: the fast rate ``Tu = Ts / M`` (integer ``M``) at which the
  plant is sampled (ZOH with the input delay) and a fast controller runs;
* ``[outer] rule = "multirate"`` (a slow controller at ``Ts`` and a fast one at ``Tu``, each a
  ``num``/``den`` in ``z``) and its documented example ``rule = "nss_reference"`` (the benchmark's
  PID at ``Ts`` and notch chain at ``Tu``, from ``data/nss_reference_controller.toml`` through
  :mod:`dostudy.studies.nss.reference`);
* ``[evaluation]``: the benchmark's PES evaluation (:func:`~dostudy.studies.nss.evaluate_cases`)
  at a given number of revolutions, without and with the DO.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control

from ..errors import DostudyError
from ..models.nss import NSSPlants, nss_plants
from ..studies.nss.reference import load_reference_design, reference_notch_chain, reference_pid
from ..studies.sweep import EXECUTORS
from .tables import Table

__all__ = ["BenchmarkPlant", "EvaluationConfig", "nss_plant", "benchmark_nominal", "check_benchmark_timing",
           "multirate_outer",
           "evaluation", "NSS_PLANT_KEYS", "MULTIRATE_OUTER_KEYS", "EVALUATION_KEYS"]

NSS_PLANT_KEYS = ("form", "version", "model", "loop_gain")
MULTIRATE_OUTER_KEYS = ("slow_num", "slow_den", "fast_num", "fast_den", "file")
EVALUATION_KEYS = ("revolutions", "executor")

#: Relative tolerance of the timing comparisons [-].
TIME_RTOL = 1e-9


@dataclass(frozen=True)
class BenchmarkPlant:
    """The NSS benchmark plant of ``[plant] form = "nss"``.

    Attributes
    ----------
    version : int
        Parameter version (2 or 1).
    model : int
        1-based index of the perturbed plant (``1`` is ``P_f``, the nominal full-order model).
    loop_gain : float
        ``1 + DeltaKp`` [-] of the case (1.0, 1.1 or 0.9 in the evaluation; any ``> 0`` here).
    plants : NSSPlants
        The version's models (:func:`~dostudy.models.nss.nss_plants`).
    """

    version: int
    model: int
    loop_gain: float
    plants: NSSPlants

    @property
    def sample_time(self) -> float:
        """``Ts`` [s]."""
        return float(self.plants.params.sample_time)

    @property
    def input_sample_time(self) -> float:
        """``Tu`` [s]."""
        return float(self.plants.params.input_sample_time)

    @property
    def input_delay(self) -> float:
        """``Td`` [s]."""
        return float(self.plants.input_delay)


def nss_plant(t: Table):
    """``(model, description, BenchmarkPlant)`` of ``[plant] form = "nss"``."""
    t.only(NSS_PLANT_KEYS, "form = 'nss'")
    version = t.integer("version", 2)
    if version not in (1, 2):
        t.fail(f"{t.field('version')} must be 1 or 2 (the benchmark's parameter versions), got {version}")
    try:
        plants = nss_plants(version)
    except DostudyError as exc:  # a damaged shipped parameter file
        t.fail(f"{t.field('version')} = {version}: the benchmark's parameters cannot be read: {exc}")
    n = len(plants.P_pert)
    model = t.integer("model", 1)
    if model > n:
        t.fail(f"{t.field('model')} must be 1 .. {n} (version {version} has {n} perturbed plants), "
               f"got {model}")
    gain = t.number("loop_gain", 1.0, positive=True)
    bp = BenchmarkPlant(version, model, gain, plants)
    what = "P_f, the nominal full-order model" if model == 1 else "a perturbed plant"
    states = plants.P_pert[model - 1].nstates
    text = (f"NSS HDD benchmark v{version}, model {model} ({what}; {states} states), loop gain {gain:g}; "
            f"sampled at Tu = {bp.input_sample_time:.6g} s with the input delay Td = {bp.input_delay:g} s")
    return plants.P_pert[model - 1], text, bp


def benchmark_nominal(bp: BenchmarkPlant) -> tuple:
    """``(model, description)`` of ``[nominal] form = "first_mode"`` on the benchmark: its ``P_n``."""
    pl = bp.plants
    f, z = float(pl.params.frequency_hz[0]), float(pl.params.damping[0])
    return pl.P_n, f"the benchmark's P_n, its first mode ({f:g} Hz, damping {z:g}), sampled like the plant"


def check_benchmark_timing(t: Table, bp: BenchmarkPlant, sampling) -> None:
    """A benchmark plant needs a discrete ``[sampling]`` whose every time is the benchmark's."""
    if sampling is None or not sampling.discrete:
        t.fail("[plant].form = 'nss' is a sampled benchmark: add [sampling] with its sample_time_s, "
               "input_sample_time_s and input_delay_s (design = 'discrete')")
    for key, given, own, sym in (("sample_time_s", sampling.sample_time_s, bp.sample_time, "Ts"),
                                 ("input_sample_time_s", sampling.fast_sample_time_s, bp.input_sample_time,
                                  "Tu"),
                                 ("input_delay_s", sampling.input_delay_s, bp.input_delay, "Td")):
        if not math.isclose(given, own, rel_tol=TIME_RTOL, abs_tol=0.0):
            t.fail(f"{t.field(key)} = {given:.10g} s differs from the NSS benchmark's {sym} = {own:.10g} s "
                   f"([plant].form = 'nss', version {bp.version}); give {own!r}")


def multirate_outer(t: Table, rule: str, sampling) -> tuple:
    """``(slow at Ts, fast at Tu, file or None)`` of ``[outer] rule = "multirate"`` or ``"nss_reference"``."""
    if sampling is None or not sampling.discrete:
        t.fail(f"{t.field('rule')} = {rule!r} (a multirate controller in z) needs a discrete design: add "
               "[sampling] with sample_time_s and input_sample_time_s (and design = 'discrete')")
    ts, tu = sampling.sample_time_s, sampling.fast_sample_time_s
    if rule == "nss_reference":
        t.only(("rule", "file"), "rule = 'nss_reference'")
        path = t.string("file") if t.has("file") else None
        try:
            design = load_reference_design(path)
        except DostudyError as exc:
            t.fail(f"{t.field('file')}: {exc}")
        if not math.isclose(ts / tu, design.notch_ratio, rel_tol=TIME_RTOL):
            t.fail(f"{t.field('rule')} = 'nss_reference' runs its notches at Ts/{design.notch_ratio}, but "
                   f"[sampling].input_sample_time_s = {tu:.6g} s is Ts/{ts / tu:.6g}")
        return reference_pid(ts, design), reference_notch_chain(tu, design), path
    t.only(("rule", "slow_num", "slow_den", "fast_num", "fast_den"), "rule = 'multirate'")
    out = []
    for part, dt in (("slow", ts), ("fast", tu)):
        num, den = t.polynomial(f"{part}_num"), t.polynomial(f"{part}_den")
        if len(num) > len(den):
            t.fail(f"{t.field(part + '_num')} has a higher degree than {part}_den: the {part} controller is "
                   "improper (not causal)")
        out.append(control.tf(list(num), list(den), dt))
    return (*out, None)


@dataclass(frozen=True)
class EvaluationConfig:
    """The optional ``[evaluation]`` section (``[plant] form = "nss"`` only).

    Attributes
    ----------
    revolutions : int
        Simulated disk revolutions of :func:`~dostudy.studies.nss.evaluate_cases` (the benchmark:
        1000; a few tens are enough for a first look, about 0.1 s per case at 20).
    executor : {"serial", "process", "dask"}
        Where the 54 (v2) or 30 (v1) cases run (:func:`~dostudy.studies.sweep.sweep`).
    """

    revolutions: int
    executor: str = "serial"


def evaluation(t: Table, bp: BenchmarkPlant | None) -> EvaluationConfig:
    """Read ``[evaluation]`` (it needs the benchmark plant: its disturbances and cases)."""
    if bp is None:
        t.fail("[evaluation] runs the NSS benchmark's PES evaluation: it needs [plant].form = 'nss'")
    return EvaluationConfig(t.integer("revolutions", minimum=1), t.choice("executor", EXECUTORS, "serial"))

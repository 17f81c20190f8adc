"""The configuration of ``python -m dostudy design CONFIG.toml``: frozen, validated, documented.

A design configuration is one TOML file with the sections below (the README section "Design your
own plant" is the user's reference; ``data/design_hdd_paper.toml`` and
``data/design_hdd_sampled.toml`` are commented examples)::

    [plant]        the identified plant P_id (u -> y): modes, transfer function, state space, or
                   form = "nss" (a plant of the NSS HDD benchmark, with its timing)
    [nominal]      the nominal model P_n: the same forms, or form = "first_mode"
    [weights]      W1 (on w - u_Q) and W2 (on u_Q): eq. (2) parameters or explicit num/den
    [sampling]     optional: sample time [s], input delay [s], fast input rate [s], weight rule,
                   design in z or in s
    [design]       optional: inverse model, stable-Q policy, discrete synthesis route
    [compensator]  optional: the eq. (23) search, a fixed low-pass, or none
    [outer]        the outer controller: rule = "observer" (eq. 28), an explicit num/den, or a
                   multirate pair (rule = "multirate", or the benchmark's "nss_reference")
    [evaluation]   optional (form = "nss"): the benchmark's PES evaluation at a few revolutions
    [output]       optional: directory, artefacts, frequency range, filter name

The multirate parts are read by :mod:`dostudy.app.config_multirate`.

The dataclasses below are made by :func:`load_config`, which checks every value when the file
is read (build them through it); a bad one raises :class:`ConfigError` whose
message names the section, the field and the file, e.g.
``[weights].w1_cutoff_hz must be > 0, got -3 (design.toml)``.  Unknown sections and keys are
rejected with the list of the allowed ones.  Frequencies are in [Hz] and times in [s] here; the
models built from the configuration are in [rad/s] (the unit of the library).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from ..models.weights import WEIGHT_RULES, sp_weight
from ..synthesis.design import INVERSE_MODEL_CHOICES, STABLE_Q_CHOICES
from ..synthesis.hinfsyn import METHODS
from .config_compensator import CompensatorConfig, compensator_section
from .config_multirate import (
    EVALUATION_KEYS,
    MULTIRATE_OUTER_KEYS,
    NSS_PLANT_KEYS,
    TIME_RTOL,
    BenchmarkPlant,
    EvaluationConfig,
    benchmark_nominal,
    check_benchmark_timing,
    evaluation,
    multirate_outer,
    nss_plant,
)
from .tables import ConfigError, Table, read_toml

__all__ = [
    "ConfigError",
    "LtiSpec",
    "WeightsConfig",
    "SamplingConfig",
    "DesignOptions",
    "CompensatorConfig",
    "OuterConfig",
    "OutputConfig",
    "DesignConfig",
    "ARTEFACTS",
    "load_config",
]

#: What ``[output].artefacts`` may list.
ARTEFACTS = ("report", "recording", "export")
LTI_FORMS = ("modes", "tf", "ss")
PLANT_FORMS = (*LTI_FORMS, "nss")
OUTER_RULES = ("observer", "explicit", "multirate", "nss_reference")
SECTIONS = ("plant", "nominal", "weights", "sampling", "design", "compensator", "outer", "evaluation",
            "output")


# ----------------------------------------------------------------------------- models
@dataclass(frozen=True)
class LtiSpec:
    """A continuous-time SISO model given in one of three forms ([plant], [nominal]).

    Attributes
    ----------
    form : {"modes", "tf", "ss"}
        ``"modes"``: ``P(s) = gain_scale * sum_i gain_i / (s^2 + 2 zeta_i w_i s + w_i^2)``,
        ``w_i = 2 pi frequency_hz[i]`` [rad/s] (a mode at 0 Hz with damping 0 is a rigid body
        ``1/s^2``).  ``"tf"``: ``num(s)/den(s)``.  ``"ss"``: ``(A, B, C, D)`` [rad/s].
    model : control.TransferFunction or control.StateSpace
        The model built from the fields.
    description : str
        One line for the report.
    modes : tuple of (float, float, float)
        ``(frequency_hz, damping, gain * gain_scale)`` per mode (form ``"modes"`` only).
    benchmark : BenchmarkPlant or None
        Form ``"nss"`` (``[plant]`` only): the benchmark plant, its case and timing.
    """

    form: str
    model: object
    description: str
    modes: tuple = ()
    benchmark: BenchmarkPlant | None = None


def _modes_model(freqs, zetas, gains, scale) -> control.TransferFunction:
    total = control.tf([0.0], [1.0])
    for f, z, g in zip(freqs, zetas, gains, strict=True):
        w = 2 * math.pi * f
        total = total + control.tf([g * scale], [1.0, 2.0 * z * w, w * w])
    return control.minreal(total, verbose=False) if len(freqs) > 1 else total


def _lti(t: Table) -> LtiSpec:
    form = t.choice("form", PLANT_FORMS if t.section == "plant" else LTI_FORMS)
    if form == "nss":
        model, text, bp = nss_plant(t)
        return LtiSpec("nss", model, text, benchmark=bp)
    if form == "modes":
        t.only(("form", "frequency_hz", "damping", "gain", "gain_scale"), "form = 'modes'")
        f = t.numbers("frequency_hz")
        z = t.numbers("damping")
        g = t.numbers("gain")
        scale = t.number("gain_scale", 1.0)
        if not (len(f) == len(z) == len(g)):
            t.fail(f"{t.field('frequency_hz')}, damping and gain must have one entry per mode, got "
                   f"{len(f)}, {len(z)} and {len(g)}")
        for i, (fi, zi, gi) in enumerate(zip(f, z, g, strict=True)):
            if fi < 0:
                t.fail(f"{t.field('frequency_hz')}[{i}] must be >= 0 Hz, got {fi:g}")
            if zi < 0:
                t.fail(f"{t.field('damping')}[{i}] must be >= 0, got {zi:g}")
            if gi == 0:
                t.fail(f"{t.field('gain')}[{i}] must be nonzero (drop the mode instead)")
        if scale == 0:
            t.fail(f"{t.field('gain_scale')} must be nonzero")
        model = _modes_model(f, z, g, scale)
        modes = tuple((fi, zi, gi * scale) for fi, zi, gi in zip(f, z, g, strict=True))
        return LtiSpec("modes", model, f"{len(f)} mode(s) at {', '.join(f'{x:g}' for x in f)} Hz", modes)
    if form == "tf":
        t.only(("form", "num", "den"), "form = 'tf'")
        num, den = t.polynomial("num"), t.polynomial("den")
        if len(num) > len(den):
            t.fail(f"{t.field('num')} has degree {len(num) - 1} > degree {len(den) - 1} of den: the model "
                   "is improper")
        return LtiSpec("tf", control.tf(list(num), list(den)),
                       f"transfer function of order {len(den) - 1}")
    t.only(("form", "A", "B", "C", "D"), "form = 'ss'")
    A, B, C = t.matrix("A"), t.matrix("B"), t.matrix("C")
    D = t.matrix("D", [[0.0]])
    n = A.shape[0]
    if A.shape != (n, n) or B.shape != (n, 1) or C.shape != (1, n) or D.shape != (1, 1):
        t.fail(f"[{t.section}] A, B, C, D must be n x n, n x 1, 1 x n and 1 x 1 (SISO), got "
               f"{A.shape}, {B.shape}, {C.shape}, {D.shape}")
    return LtiSpec("ss", control.ss(A, B, C, D), f"state space with {n} state(s)")


def _first_mode(t: Table, plant: LtiSpec) -> LtiSpec:
    t.only(("form",), "form = 'first_mode'")
    if plant.form == "nss":
        return LtiSpec("first_mode", *benchmark_nominal(plant.benchmark))
    if plant.form != "modes":
        t.fail(f"{t.field('form')} = 'first_mode' needs [plant].form = 'modes' or 'nss', got {plant.form!r}")
    f, z, g = plant.modes[0]
    w = 2 * math.pi * f
    return LtiSpec("first_mode", control.tf([g], [1.0, 2.0 * z * w, w * w]),
                   f"first mode of the plant ({f:g} Hz, damping {z:g})", (plant.modes[0],))


# ----------------------------------------------------------------------------- weights
@dataclass(frozen=True)
class WeightsConfig:
    """``W1`` (on ``w - u_Q``) and ``W2`` (on ``u_Q``), continuous time (eq. 2 or explicit).

    Attributes
    ----------
    W1, W2 : control.TransferFunction
        The weights.
    w1_hz, w2_hz : float or None
        Their characteristic frequencies [Hz] (the cutoffs of eq. 2; ``None`` for an explicit
        num/den, then read from the weight by the discrete design if it needs them).
    text : tuple of str
        One line per weight for the report.
    """

    W1: control.TransferFunction
    W2: control.TransferFunction
    w1_hz: float | None
    w2_hz: float | None
    text: tuple[str, str]


def _weight(t: Table, k: str, lowpass: bool):
    explicit = t.has(f"{k}_num") or t.has(f"{k}_den")
    params = [p for p in ("cutoff_hz", "dc_db", "hf_db", "order") if t.has(f"{k}_{p}")]
    if explicit and params:
        t.fail(f"[weights] gives {k} both as {k}_num/{k}_den and as eq. (2) parameters "
               f"({', '.join(f'{k}_{p}' for p in params)}): choose one")
    if explicit:
        num, den = t.polynomial(f"{k}_num"), t.polynomial(f"{k}_den")
        if len(num) > len(den):
            t.fail(f"{t.field(k + '_num')} has a higher degree than {k}_den: the weight is improper")
        W = control.tf(list(num), list(den))
        if np.any(np.real(W.poles()) >= 0):
            t.fail(f"[weights].{k}_den has a root with Re >= 0: a weight must be stable")
        return W, None, f"{k.upper()} = explicit num/den of order {len(den) - 1}"
    fc = t.number(f"{k}_cutoff_hz", positive=True)
    dc = t.number(f"{k}_dc_db")
    hf = t.number(f"{k}_hf_db")
    n = t.integer(f"{k}_order", 1)
    if lowpass and not dc < hf:
        t.fail(f"[weights].{k}_dc_db must be < {k}_hf_db: |{k.upper()}^-1| rises from its DC level to its "
               f"high-frequency level ({k.upper()} is a low-pass weight), got {dc:g} and {hf:g}")
    if not lowpass and not dc > hf:
        t.fail(f"[weights].{k}_dc_db must be > {k}_hf_db: |{k.upper()}^-1| falls from its DC level to its "
               f"high-frequency level ({k.upper()} is a high-pass weight), got {dc:g} and {hf:g}")
    W = sp_weight(M_db=hf, A_db=dc, wb_hz=fc, n=n)
    return W, fc, (f"{k.upper()}: eq. (2), |{k.upper()}^-1| from {dc:g} dB (DC) to {hf:g} dB, "
                   f"cutoff {fc:g} Hz, order {n}")


def _weights(t: Table) -> WeightsConfig:
    W1, f1, s1 = _weight(t, "w1", lowpass=True)
    W2, f2, s2 = _weight(t, "w2", lowpass=False)
    return WeightsConfig(W1, W2, f1, f2, (s1, s2))


# ----------------------------------------------------------------------------- sampling, design
@dataclass(frozen=True)
class SamplingConfig:
    """The optional ``[sampling]`` section.

    Attributes
    ----------
    sample_time_s : float
        Sample time [s], ``> 0``.
    input_delay_s : float
        Input delay [s] of the ZOH models (``>= 0``; discrete design only).
    input_sample_time_s : float or None
        The fast rate ``Tu = Ts / M`` [s] (integer ``M >= 1``) at which the plant is sampled and a
        fast controller runs; ``None``: ``Tu = Ts`` (single rate).
    weight_rule : str
        Discretization of the weights (:data:`~dostudy.models.weights.WEIGHT_RULES`).
    design : {"discrete", "continuous"}
        ``"discrete"``: ``Q``, the DO and the loop in ``z`` at ``sample_time_s``;
        ``"continuous"``: the design stays in ``s`` and only the exported ``C_DO`` is
        Tustin-discretized at ``sample_time_s``.
    """

    sample_time_s: float
    input_delay_s: float = 0.0
    weight_rule: str = "prewarped_tustin"
    design: str = "discrete"
    input_sample_time_s: float | None = None

    @property
    def discrete(self) -> bool:
        return self.design == "discrete"

    @property
    def fast_sample_time_s(self) -> float:
        """``Tu`` [s] (``Ts`` when no fast rate is given)."""
        return self.sample_time_s if self.input_sample_time_s is None else self.input_sample_time_s


@dataclass(frozen=True)
class DesignOptions:
    """The optional ``[design]`` section (the options of :func:`~dostudy.synthesis.design.design_q`).

    Attributes
    ----------
    inverse_model : {"exact", "allpass"}
        ``P = P_id P_n^-1`` or with the all-pass based inverse (for a non-minimum-phase ``P_n,d``,
        e.g. after a fractional input delay).
    stable_q : {"prefer", "require", "ignore"}
        Whether ``Q`` itself must be stable.
    method : {"auto", "riccati", "lmi"} or None
        Discrete route of :func:`~dostudy.synthesis.hinfsyn.hinfsyn` (``None``: ``"auto"``).
    minimal_tail_rtol : float or None
        ``minimal_tail_rtol`` of :func:`~dostudy.do.observer.do_controller`: also remove the DO's
        modes whose balanced-truncation bound stays within this fraction of the peak gain (cancellations
        that rounding split; ``None``: only those below 1e-11).
    """

    inverse_model: str = "exact"
    stable_q: str = "prefer"
    method: str | None = None
    minimal_tail_rtol: float | None = None


def _sampling(t: Table) -> SamplingConfig:
    dt = t.number("sample_time_s", positive=True)
    delay = t.number("input_delay_s", 0.0, nonnegative=True)
    rule = t.choice("weight_rule", WEIGHT_RULES, "prewarped_tustin")
    design = t.choice("design", ("discrete", "continuous"), "discrete")
    if design == "continuous" and delay != 0.0:
        t.fail(f"{t.field('input_delay_s')} = {delay:g} s needs design = 'discrete' (a continuous design "
               "has no input delay; the Tustin export is delay-free)")
    tu = t.number("input_sample_time_s", None, positive=True)
    if tu is not None:
        if design == "continuous":
            t.fail(f"{t.field('input_sample_time_s')} (a fast input rate) needs design = 'discrete'")
        ratio = dt / tu
        if round(ratio) < 1 or not math.isclose(ratio, round(ratio), rel_tol=TIME_RTOL):
            t.fail(f"{t.field('input_sample_time_s')} = {tu:g} s must divide sample_time_s = {dt:g} s an "
                   f"integer number of times (Ts/Tu = {ratio:.6g})")
    return SamplingConfig(dt, delay, rule, design, tu)


def _design(t: Table) -> DesignOptions:
    return DesignOptions(
        t.choice("inverse_model", INVERSE_MODEL_CHOICES, "exact"),
        t.choice("stable_q", STABLE_Q_CHOICES, "prefer"),
        t.choice("method", METHODS, None) if t.has("method") else None,
        t.number("minimal_tail_rtol", None, positive=True, below=1e-2),
    )


# ----------------------------------------------------------------------------- outer loop, output
@dataclass(frozen=True)
class OuterConfig:
    """The ``[outer]`` section: the outer controller ``C`` (``u_C = -C y``, loop ``P_id C``).

    Attributes
    ----------
    rule : {"observer", "explicit"}
        ``"observer"``: the estimator-based state feedback of eq. (28) designed on ``P_n`` for
        ``crossover_hz`` (:func:`~dostudy.servo.outer.outer_loop`); ``"explicit"``: ``num/den``.
    crossover_hz, regulator_zeta, estimator_ratio, estimator_zeta : float
        ``rule = "observer"``: target crossover of ``P_id C`` [Hz] and the pole-placement choices.
    controller : control.TransferFunction or None
        ``rule = "explicit"``: ``C`` in ``s`` or (``domain = "z"``) in ``z`` at the design's sample
        time; ``rule = "multirate"`` / ``"nss_reference"``: the slow controller at ``Ts``.
    domain : {"s", "z"}
        Time base of the explicit controller.
    fast_controller : control LTI or None
        ``rule = "multirate"`` / ``"nss_reference"``: the fast controller at ``Tu``, in series after the
        held slow output (``u = K_f(hold(K_s e))``, ``e = -y``).
    file : str or None
        ``rule = "nss_reference"``: the controller file given (``None``: the shipped one).
    """

    rule: str
    crossover_hz: float = 960.0
    regulator_zeta: float = 0.7
    estimator_ratio: float = 3.0
    estimator_zeta: float = 0.7
    controller: object = None
    domain: str = "s"
    fast_controller: object = None
    file: str | None = None


def _outer(t: Table, sampling: SamplingConfig | None) -> OuterConfig:
    rule = t.choice("rule", OUTER_RULES)
    if rule in ("multirate", "nss_reference"):
        slow, fast, file = multirate_outer(t, rule, sampling)
        return OuterConfig(rule, controller=slow, domain="z", fast_controller=fast, file=file)
    if rule == "observer":
        t.only(("rule", "crossover_hz", "regulator_zeta", "estimator_ratio", "estimator_zeta"),
               "rule = 'observer'")
        ratio = t.number("estimator_ratio", 3.0, positive=True)
        if ratio <= 1.0:
            t.fail(f"{t.field('estimator_ratio')} must be > 1 (the estimator faster than the regulator), "
                   f"got {ratio:g}")
        return OuterConfig(rule, t.number("crossover_hz", positive=True),
                           t.number("regulator_zeta", 0.7, positive=True), ratio,
                           t.number("estimator_zeta", 0.7, positive=True))
    t.only(("rule", "num", "den", "domain", "sample_time_s"), "rule = 'explicit'")
    domain = t.choice("domain", ("s", "z"), "s")
    num, den = t.polynomial("num"), t.polynomial("den")
    if len(num) > len(den):
        t.fail(f"{t.field('num')} has a higher degree than den: the controller is improper")
    if domain == "s":
        if t.has("sample_time_s"):
            t.fail(f"{t.field('sample_time_s')} is given but domain = 's' (a continuous controller has none)")
        return OuterConfig(rule, controller=control.tf(list(num), list(den)), domain="s")
    if sampling is None or not sampling.discrete:
        t.fail(f"{t.field('domain')} = 'z' (a discrete controller) needs a discrete design: add [sampling] "
               "with sample_time_s (and design = 'discrete'); multirate controllers are not supported yet")
    dt = sampling.sample_time_s
    if t.has("sample_time_s"):
        given = t.number("sample_time_s", positive=True)
        if not math.isclose(given, dt, rel_tol=1e-9):
            t.fail(f"{t.field('sample_time_s')} = {given:g} s differs from [sampling].sample_time_s = "
                   f"{dt:g} s: the controller must run at the design's sample time (multirate is not "
                   "supported yet)")
    return OuterConfig(rule, controller=control.tf(list(num), list(den), dt), domain="z")


@dataclass(frozen=True)
class OutputConfig:
    """The optional ``[output]`` section.

    Attributes
    ----------
    directory : pathlib.Path
        Output folder (a relative path is relative to the current working directory); ``--out``
        overrides it.
    artefacts : tuple of str
        Subset of :data:`ARTEFACTS`: ``"report"`` (report.md, report.html, figures), ``"recording"``
        (design.rrd), ``"export"`` (the SOS coefficients of the discrete ``C_DO``: JSON and C header).
    name : str
        C identifier of the exported filter.
    f_min_hz, f_max_hz : float or None
        Frequency range [Hz] of the figures and the recording (default 1 Hz to 100 kHz, or to just
        below Nyquist for a discrete design).
    n_points : int
        Points of the log-spaced grid.
    """

    directory: Path
    artefacts: tuple[str, ...] = ARTEFACTS
    name: str = "c_do"
    f_min_hz: float | None = None
    f_max_hz: float | None = None
    n_points: int = 600


def _output(t: Table) -> OutputConfig:
    directory = Path(t.string("directory", "design_out"))
    arts = t.raw.get("artefacts", list(ARTEFACTS))
    if not isinstance(arts, list) or any(a not in ARTEFACTS for a in arts):
        t.fail(f"{t.field('artefacts')} must be a list drawn from {', '.join(map(repr, ARTEFACTS))}, "
               f"got {arts!r}")
    name = t.string("name", "c_do")
    if not name.isidentifier() or not name.isascii():
        t.fail(f"{t.field('name')} must be a C identifier ([A-Za-z_][A-Za-z0-9_]*), got {name!r}")
    lo, hi = t.number("f_min_hz", None, positive=True), t.number("f_max_hz", None, positive=True)
    if lo is not None and hi is not None and not lo < hi:
        t.fail(f"{t.field('f_min_hz')} must be < f_max_hz, got {lo:g} and {hi:g}")
    n_points = t.integer("n_points", 600, minimum=20)
    return OutputConfig(directory, tuple(dict.fromkeys(arts)), name, lo, hi, n_points)


# ----------------------------------------------------------------------------- the whole file
@dataclass(frozen=True)
class DesignConfig:
    """A validated design configuration (one TOML file).

    Attributes
    ----------
    path : pathlib.Path
        The file read.
    plant, nominal : LtiSpec
        ``P_id`` and ``P_n`` (continuous time).
    weights : WeightsConfig
    sampling : SamplingConfig or None
        ``None``: a continuous design without export.
    design : DesignOptions
    compensator : CompensatorConfig
    outer : OuterConfig
    output : OutputConfig
    evaluation : EvaluationConfig or None
        ``[evaluation]`` (``[plant] form = "nss"`` only).
    """

    path: Path
    plant: LtiSpec
    nominal: LtiSpec
    weights: WeightsConfig
    sampling: SamplingConfig | None
    design: DesignOptions
    compensator: CompensatorConfig
    outer: OuterConfig
    output: OutputConfig
    evaluation: EvaluationConfig | None = None

    @property
    def discrete(self) -> bool:
        """The design runs in ``z`` (``[sampling]`` given with ``design = "discrete"``)."""
        return self.sampling is not None and self.sampling.discrete

    @property
    def multirate(self) -> bool:
        """The loop is lifted (:mod:`dostudy.app.multirate`): a benchmark plant, a fast controller or a
        fast input rate."""
        return self.discrete and (self.plant.benchmark is not None or self.outer.fast_controller is not None
                                  or self.sampling.input_sample_time_s is not None)


_ALLOWED = {
    "plant": ("form", "frequency_hz", "damping", "gain", "gain_scale", "num", "den", "A", "B", "C", "D",
              *NSS_PLANT_KEYS[1:]),
    "weights": tuple(f"{w}_{p}" for w in ("w1", "w2")
                     for p in ("cutoff_hz", "dc_db", "hf_db", "order", "num", "den")),
    "sampling": ("sample_time_s", "input_delay_s", "weight_rule", "design", "input_sample_time_s"),
    "design": ("inverse_model", "stable_q", "method", "minimal_tail_rtol"),
    "compensator": ("mode", "alpha", "tau_bounds_hz", "zeta_bounds", "n_tau", "n_zeta", "n_starts",
                    "local_maxfev", "metric_loop", "real_poles_hz", "complex_poles"),
    "outer": ("rule", "crossover_hz", "regulator_zeta", "estimator_ratio", "estimator_zeta", "num", "den",
              "domain", "sample_time_s", *MULTIRATE_OUTER_KEYS),
    "evaluation": EVALUATION_KEYS,
    "output": ("directory", "artefacts", "name", "f_min_hz", "f_max_hz", "n_points"),
}
_ALLOWED["nominal"] = _ALLOWED["plant"][:11]


def load_config(path) -> DesignConfig:
    """Read and validate a design configuration.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.

    Returns
    -------
    DesignConfig

    Raises
    ------
    ConfigError
        Missing file, invalid TOML, a missing required section or key, an unknown section or key,
        a value of the wrong type or out of range, or a time base that does not match; the
        message names the field and the file.
    """
    p = Path(path)
    file = p.name
    raw = read_toml(p)
    unknown = sorted(set(raw) - set(SECTIONS))
    if unknown:
        raise ConfigError(f"unknown section(s) {', '.join(f'[{u}]' for u in unknown)}; allowed: "
                          f"{', '.join(f'[{s}]' for s in SECTIONS)} ({file})")
    for required in ("plant", "nominal", "weights", "outer"):
        if required not in raw:
            raise ConfigError(f"missing section [{required}] (required: [plant], [nominal], [weights], "
                              f"[outer]) ({file})")

    def table(name):
        return Table(name, raw.get(name, {}), file, _ALLOWED[name])

    plant = _lti(table("plant"))
    nt = table("nominal")
    nominal = _first_mode(nt, plant) if nt.raw.get("form") == "first_mode" else _lti(nt)
    weights = _weights(table("weights"))
    sampling = _sampling(table("sampling")) if "sampling" in raw else None
    design = _design(table("design"))
    comp = compensator_section(table("compensator"))
    if comp.mode == "search" and sampling is not None and sampling.discrete:
        raise ConfigError("[compensator].mode = 'search' is not supported for a discrete design yet (the "
                          "eq. (23) search runs in s); use 'auto', 'fixed' or 'none' "
                          f"({file})")
    if design.method is not None and not (sampling is not None and sampling.discrete):
        raise ConfigError(f"[design].method = {design.method!r} applies to a discrete design only (add "
                          f"[sampling] with design = 'discrete') ({file})")
    bp = plant.benchmark
    if bp is not None:
        check_benchmark_timing(table("sampling"), bp, sampling)
    outer = _outer(table("outer"), sampling)
    output = _output(table("output"))
    ev = evaluation(table("evaluation"), bp) if "evaluation" in raw else None
    return DesignConfig(p, plant, nominal, weights, sampling, design, comp, outer, output, ev)

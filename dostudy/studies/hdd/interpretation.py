"""The readings of the paper's open points (interpretations (a)-(f)) for the HDD study.

Three designs are compared on the identified plant ``P_id`` with the outer loop of eq. (28):
no DO, the conventional DO of Section 2.1 (low-pass Q), and the proposed DO (H-infinity Q of
eq. 13, realized by eq. 21 with the compensator of eq. 23).  The paper leaves several
readings open; each is a named option of :class:`Interpretation` with a documented default:

``metric_loop`` (a)
    The open loop whose Nyquist curve the unified metric ``M`` (eq. 22) is maximized on:
    ``"total"`` (default) the loop ``P_id C_tot`` of the whole controller, the loop whose
    margins the servo actually has; ``"do"`` the DO loop alone ``P_id C_DO`` (Section 3.3
    realizes the DO on its own, before the outer controller).  On the DO loop the optimum
    is degenerate: it sits on the search box (``zeta* = 1``, against Proposition 2), ``alpha``
    is inert and ``M`` follows Q's high-frequency poles (notebook 04).
``structure`` (b)
    ``"parallel"`` (default) or ``"conventional"`` (the Figure-1 wiring), see :mod:`dostudy.servo.loop`.
``baseline_rule`` (c)
    Bandwidth rule of the conventional Q: ``"equal_r1"`` (default) the bandwidth at which
    the conventional DO's total loop has the same ``r1`` (distance to -1) as the proposed
    DO's, a comparison at equal robustness (:func:`.baseline.equal_r1_bandwidth`); or a
    rule of :func:`dostudy.servo.limits.baseline_bandwidth` (``"w1_cutoff"``: 1 kHz, ...).
``baseline_family`` (c')
    Form of the conventional Q: ``"butterworth"`` (default) or ``"binomial"`` (all poles at
    the bandwidth), order the relative degree of ``P_n``.
``disturbance`` (d)
    Spectrum of the random disturbance: ``"white"`` (default; the paper names no spectrum),
    ``"pink"`` or ``"band_limited"`` (:func:`dostudy.simulation.disturbance_shape`).
``accumulation`` (e)
    Accumulated PES as the cumulative variance ``int_0^f S_y`` (``"variance"``, default) or
    its square root, the cumulative RMS (``"rms"``).
``reference`` (f)
    The design the proposed DO is compared with: ``"conventional"`` (default; the
    conventional DO of ``baseline_rule``) or ``"no_do"`` (the outer loop alone, Figure 5).
``design_level`` (g)
    Which Q: ``"realizable"`` (default) the first level of :mod:`.design_level` whose Q rolls
    off and whose ``C_DO`` stays within the stated gain of the outer controller, or
    ``"paper"`` the design of eq. (12) near ``gamma_opt`` (0.1 % suboptimality).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ...errors import InvalidParameterError
from ...servo.limits import BASELINE_RULES
from ...servo.loop import STRUCTURES
from ...simulation import DISTURBANCE_KINDS

__all__ = ["INTERPRETATION_OPTIONS", "Interpretation"]


#: Every option of every interpretation; the first entry is the default.
INTERPRETATION_OPTIONS: dict[str, tuple[str, ...]] = {
    "metric_loop": ("total", "do"),
    "structure": STRUCTURES,
    "baseline_rule": ("equal_r1", *BASELINE_RULES),
    "baseline_family": ("butterworth", "binomial"),
    "disturbance": DISTURBANCE_KINDS,
    "accumulation": ("variance", "rms"),
    "reference": ("conventional", "no_do"),
    "design_level": ("realizable", "paper"),
}


@dataclass(frozen=True)
class Interpretation:
    """One reading of the paper's open points (see the module docstring for each option)."""

    metric_loop: str = "total"
    structure: str = "parallel"
    baseline_rule: str = "equal_r1"
    baseline_family: str = "butterworth"
    disturbance: str = "white"
    accumulation: str = "variance"
    reference: str = "conventional"
    design_level: str = "realizable"

    def __post_init__(self) -> None:
        for name, allowed in INTERPRETATION_OPTIONS.items():
            v = getattr(self, name)
            if v not in allowed:
                raise InvalidParameterError(f"{name}={v!r} is not an option; choose one of {allowed}")

    @classmethod
    def of(cls, **kw) -> Interpretation:
        """Build from keyword options, rejecting unknown names."""
        unknown = set(kw) - set(INTERPRETATION_OPTIONS)
        if unknown:
            raise InvalidParameterError(
                f"unknown interpretation option(s) {sorted(unknown)}; known: {sorted(INTERPRETATION_OPTIONS)}"
            )
        return cls(**kw)

    def label(self) -> str:
        """Short text ``metric_loop=do, structure=parallel, ...``."""
        return ", ".join(f"{k}={v}" for k, v in asdict(self).items())

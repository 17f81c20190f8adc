"""The readings of the paper's open points (interpretations (a)-(f)) for the HDD study.

Three designs are compared on the identified plant ``P_id`` with the outer loop of eq. (28):
no DO, the conventional DO of Section 2.1 (low-pass Q), and the proposed DO (H-infinity Q of
eq. 13, realized by eq. 21 with the compensator of eq. 23).  The paper leaves several
readings open; each is a named option of :class:`Interpretation` with a documented default:

``metric_loop`` (a)
    The open loop whose Nyquist curve the unified metric ``M`` (eq. 22) is maximized on:
    ``"do"`` (default) the DO loop alone ``P_id C_DO`` -- Section 3.3 realizes the DO on its
    own, before and independently of the outer controller; ``"total"`` the loop
    ``P_id C_tot`` of the whole controller.
``structure`` (b)
    ``"parallel"`` (default) or ``"conventional"`` (the Figure-1 wiring), see :mod:`dostudy.servo.loop`.
``baseline_rule`` (c)
    Bandwidth rule of the conventional Q (see :func:`dostudy.servo.limits.baseline_bandwidth`);
    default ``"w1_cutoff"`` (1 kHz).
``disturbance`` (d)
    Spectrum of the random disturbance: ``"white"`` (default; the paper names no spectrum),
    ``"pink"`` or ``"band_limited"`` (:func:`dostudy.simulation.disturbance_shape`).
``accumulation`` (e)
    Accumulated PES as the cumulative variance ``int_0^f S_y`` (``"variance"``, default) or
    its square root, the cumulative RMS (``"rms"``).
``reference`` (f)
    The design the proposed DO is compared with: ``"no_do"`` (default; the outer loop alone,
    the design of Figure 5) or ``"conventional"``.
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
    "metric_loop": ("do", "total"),
    "structure": STRUCTURES,
    "baseline_rule": BASELINE_RULES,
    "disturbance": DISTURBANCE_KINDS,
    "accumulation": ("variance", "rms"),
    "reference": ("no_do", "conventional"),
}


@dataclass(frozen=True)
class Interpretation:
    """One reading of the paper's open points (see the module docstring for each option)."""

    metric_loop: str = "do"
    structure: str = "parallel"
    baseline_rule: str = "w1_cutoff"
    disturbance: str = "white"
    accumulation: str = "variance"
    reference: str = "no_do"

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

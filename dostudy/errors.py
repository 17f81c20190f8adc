"""Typed errors of dostudy.

Every error says what is wrong and what to try.  They all derive from
:class:`DostudyError`; input errors also derive from :class:`ValueError` so that
generic callers that catch ``ValueError`` keep working.
"""

from __future__ import annotations

__all__ = [
    "DostudyError",
    "InvalidParameterError",
    "ModelError",
    "NotSISOError",
    "ImproperModelError",
    "UnstableInverseError",
    "ImaginaryAxisError",
    "UnitCircleError",
    "TimeBaseError",
    "SynthesisError",
    "NotStabilizableError",
    "InfeasibleError",
    "SolverInaccurateError",
    "ReconstructionError",
    "VerificationError",
    "RiccatiError",
    "RiccatiVerificationError",
    "RiccatiTimeoutError",
    "OptionalDependencyError",
    "IllPosedError",
    "OptimizationError",
    "SimulationError",
    "RecordingError",
    "ExportError",
    "BookError",
]


class DostudyError(Exception):
    """Base class of every error raised by dostudy."""


class InvalidParameterError(DostudyError, ValueError):
    """A numerical parameter is NaN/inf, out of range or non-physical."""


class ModelError(DostudyError, ValueError):
    """A system model cannot be used for the requested operation."""


class NotSISOError(ModelError):
    """A single-input single-output model was required."""


class ImproperModelError(ModelError):
    """A transfer function is improper (relative degree < 0) and cannot be realized."""


class UnstableInverseError(ModelError):
    """The exact inverse ``P_n^-1`` of a non-minimum-phase model is unstable: a DO built on it is not
    internally stable (use the all-pass based inverse, ``inverse_model="allpass"``)."""


class ImaginaryAxisError(ModelError):
    """A pole or zero lies on the imaginary axis where the step needs it off the axis."""


class UnitCircleError(ImaginaryAxisError):
    """A pole or zero of a discrete-time model lies on the unit circle (the z-plane analogue of
    :class:`ImaginaryAxisError`, so that callers catching the latter also catch it)."""


class TimeBaseError(ModelError):
    """Models that must be combined live on different time bases (continuous and discrete, or two
    different sample times); the message names both."""


class SynthesisError(DostudyError):
    """H-infinity synthesis did not produce a certified controller."""


class NotStabilizableError(SynthesisError, ValueError):
    """(A, B2) is not stabilizable or (C2, A) is not detectable: no stabilizing controller exists."""


class InfeasibleError(SynthesisError):
    """The synthesis LMIs are infeasible (at the requested gamma)."""


class SolverInaccurateError(SynthesisError):
    """The conic solver stopped without an accurate solution."""


class ReconstructionError(SynthesisError):
    """The controller could not be reconstructed from the LMI solution."""


class VerificationError(SynthesisError):
    """The rebuilt closed loop failed the independent stability or norm check."""


class RiccatiError(SynthesisError):
    """The Riccati (slycot) reference computation failed."""


class RiccatiVerificationError(RiccatiError, VerificationError):
    """A Riccati (slycot) controller failed the independent check (unstable loop or norm above its level)."""


class RiccatiTimeoutError(RiccatiError):
    """A Riccati (slycot) call did not return within its time limit."""


class OptionalDependencyError(DostudyError, ImportError):
    """An optional dependency (slycot, rerun, matplotlib) is missing."""


class IllPosedError(ModelError):
    """A feedback interconnection is not well posed (e.g. ``1 - Q(inf) = 0`` or ``1 + L(inf) = 0``)."""


class OptimizationError(DostudyError):
    """A parameter search found no admissible candidate (e.g. every closed loop was unstable)."""


class SimulationError(DostudyError):
    """A fast time-domain filter failed its accuracy self-check or the model cannot be simulated."""


class RecordingError(DostudyError):
    """A Rerun recording could not be written or read back (missing file, not an .rrd, no data)."""


class ExportError(DostudyError):
    """An exported filter does not reproduce its model, or an export file does not read back intact."""


class BookError(DostudyError):
    """The book tooling found an inconsistency (missing notebook, recording or staged viewer)."""

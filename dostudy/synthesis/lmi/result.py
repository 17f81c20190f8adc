"""The result of :func:`~dostudy.synthesis.lmi.hinfsyn_lmi` and its diagnostics, all immutable.

Every record is a frozen dataclass whose containers are immutable too (tuples,
:class:`types.MappingProxyType`, read-only numpy arrays), so a result cannot be changed after the
synthesis; a changed copy is made with :func:`dataclasses.replace` (e.g.
:meth:`HinfSynResult.replace_diagnostics`). The diagnostic records are also read-only mappings
whose keys are their fields that are set (not ``None``): ``result.info["attempts"][0]["status"]``
reads as it did when ``info`` was a dict, and assignment raises ``TypeError``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from types import MappingProxyType

import control
import numpy as np

from .options import ResolvedLmiOptions

__all__ = [
    "HinfSynResult",
    "SynthesisDiagnostics",
    "Attempt",
    "GammaStep",
    "Conditioning",
    "readonly_array",
    "readonly_mapping",
]


def readonly_array(a) -> np.ndarray:
    """A read-only copy of ``a`` (values unchanged)."""
    out = np.array(a, copy=True)
    out.flags.writeable = False
    return out


def readonly_mapping(m) -> MappingProxyType | None:
    """A read-only copy of the mapping ``m`` (``None`` stays ``None``)."""
    return None if m is None else MappingProxyType(dict(m))


class _Record(Mapping):
    """Read-only mapping view of a frozen dataclass: the keys are the fields that are not ``None``.

    Lets the records be read like the dicts they replace (``record["status"]``, ``.get``, ``in``,
    ``dict(record)``) while attribute access stays the primary interface.
    """

    __slots__ = ()

    def _keys(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if getattr(self, f.name) is not None)

    def __getitem__(self, key):
        if isinstance(key, str) and key in self._keys():
            return getattr(self, key)
        raise KeyError(key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())


@dataclass(frozen=True)
class GammaStep(_Record):
    """One solve of the gamma minimization (projected LMIs).

    Attributes
    ----------
    status : str
        cvxpy status (``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``, ``"solver_error"``, ...).
    gamma : float
        Minimized bound in the units of the original plant (``nan`` on failure).
    z_scaling : float
        Divisor ``k`` of the performance outputs in this solve (``z -> z / k``).
    iterations : int, optional
        Interior-point iterations of the accepted solve.
    options : Mapping, optional
        Clarabel options of the accepted solve (after the fallbacks, if any).
    failed_tries : tuple of str
        Failed solver tries before the accepted one (or all tries).
    solve_time : float
        Solver time of this step [s].
    """

    status: str
    gamma: float
    z_scaling: float
    iterations: int | None = None
    options: Mapping | None = None
    failed_tries: tuple[str, ...] = ()
    solve_time: float = 0.0


@dataclass(frozen=True)
class Attempt(_Record):
    """One design attempt of the ladder: design solve, reconstruction, verification.

    The fields after ``coupling_margin`` are set as far as the attempt got (``None`` = not reached).

    Attributes
    ----------
    gamma_design : float
        Design level; after the solve, the level certified by the design LMI.
    coupling_margin : float
        ``mu`` of the design solve (scaled units).
    status : str, optional
        cvxpy status of the design solve.
    iterations : int, optional
        Interior-point iterations of the accepted solve.
    options : Mapping, optional
        Clarabel options of the accepted solve.
    failed_tries : tuple of str, optional
        Failed solver tries.
    gamma_verified : float, optional
        Recomputed H-infinity norm of the closed loop of the original plant.
    fastest_controller_pole : float, optional
        Largest ``|pole|`` of the controller [rad/s].
    error : str, optional
        ``"ErrorType: message"`` of a failed attempt.
    solve_time : float, optional
        Solver time of the design solve [s].
    objective : str, optional
        Objective of the design solve (``"conditioning"`` or ``"margin"``).
    margin : float, optional
        Maximized LMI margin of the objective ``"margin"`` (scaled units).
    """

    gamma_design: float
    coupling_margin: float
    status: str | None = None
    iterations: int | None = None
    options: Mapping | None = None
    failed_tries: tuple[str, ...] | None = None
    gamma_verified: float | None = None
    fastest_controller_pole: float | None = None
    error: str | None = None
    solve_time: float | None = None
    objective: str | None = None
    margin: float | None = None

    @property
    def succeeded(self) -> bool:
        """The attempt produced a verified controller."""
        return self.error is None and self.gamma_verified is not None


@dataclass(frozen=True)
class Conditioning(_Record):
    """Conditioning of the design solution, in the scaled balanced coordinates.

    Attributes
    ----------
    cond_X, cond_Y : float
        2-norm condition numbers of the Lyapunov matrices ``X`` and ``Y``.
    cond_I_minus_XY : float
        Condition number of ``I - X Y`` (its inverse enters the controller).
    max_eig_XY : float
        Largest real part of ``eig(X Y)`` (``>= 1``: ``X`` and ``Y^-1`` are coupled).
    w0 : float
        Frequency scaling ``s -> s / w0`` [rad/s].
    """

    cond_X: float
    cond_Y: float
    cond_I_minus_XY: float
    max_eig_XY: float
    w0: float


@dataclass(frozen=True, eq=False)
class SynthesisDiagnostics(_Record):
    """What the synthesis did: sizes, resolved options, every solve and attempt.

    Read as a mapping (``result.info[...]``), the keys are those of the former ``info`` dict
    (``gamma_minimization`` only in mode ``"suboptimal"``), plus ``stable_q_fallback`` and
    ``options``.

    Attributes
    ----------
    n, nw, nu, nz, ny : int
        Numbers of states, disturbances, controls, performance outputs, measurements.
    mode : str
        Resolved mode.
    attempts : tuple of Attempt
        Every design attempt, in order (the last one succeeded).
    suboptimality : float
        Resolved suboptimality (dimensionless).
    regular : bool
        ``D12`` full column rank and ``D21`` full row rank.
    large_problem : bool
        More than ``large_problem_states`` states (large-problem defaults).
    rebalance_iterations : int
        Resolved number of re-balancing re-solves.
    w0 : float
        Frequency scaling [rad/s].
    gamma_minimization : tuple of GammaStep or None
        The solves of the gamma minimization (``None`` outside mode ``"suboptimal"``).
    z_scaling : float
        Divisor of the performance outputs of the accepted gamma minimization.
    controller_poles : numpy.ndarray
        Poles of ``K`` [rad/s] (read-only).
    controller_stable : bool
        All controller poles in the open left half plane.
    solver : str
        ``"CLARABEL"``.
    design_options, gamma_options : Mapping
        Requested Clarabel options of the design solves and of the gamma minimization.
    stable_q_fallback : bool
        Set by :func:`~dostudy.synthesis.design.design_q` when ``stable_q="prefer"`` found no
        stable controller and returned the unconstrained design.
    options : ResolvedLmiOptions or None
        The options the synthesis ran with.
    """

    n: int
    nw: int
    nu: int
    nz: int
    ny: int
    mode: str
    attempts: tuple[Attempt, ...]
    suboptimality: float
    regular: bool
    large_problem: bool
    rebalance_iterations: int
    w0: float
    gamma_minimization: tuple[GammaStep, ...] | None
    z_scaling: float
    controller_poles: np.ndarray
    controller_stable: bool
    solver: str
    design_options: Mapping
    gamma_options: Mapping
    stable_q_fallback: bool = False
    options: ResolvedLmiOptions | None = None

    # identity semantics: the field-wise comparison of a dataclass (or of a Mapping) would compare
    # numpy arrays, whose truth value is ambiguous
    def __eq__(self, other) -> bool:
        return self is other

    __hash__ = object.__hash__


@dataclass(frozen=True)
class HinfSynResult:
    """A verified H-infinity controller (see :func:`~dostudy.synthesis.lmi.hinfsyn_lmi`).

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y``; closed loop ``G.lft(K)``.
    K_shifted : control.StateSpace
        Controller of the loop-shifted plant (``D22 = 0``): ``K = Ks (I + D22 Ks)^-1``.
    gamma : float
        H-infinity norm of the closed loop of the original plant, recomputed by
        :func:`~dostudy.lti.hinfnorm.hinf_norm`.
    gamma_solver : float
        Bound certified by the design LMI (``gamma <= gamma_solver``).
    gamma_opt : float
        Minimized bound of the gamma minimization (``nan`` in fixed-gamma mode).
    status : str
        Status of the design solve (``"optimal"`` or ``"optimal_inaccurate"``: in
        both cases the controller passed the independent verification).
    solve_time : float
        Total solver time [s] (all conic solves).
    total_time : float
        Wall-clock time of the whole synthesis incl. verification [s].
    closed_loop_spectral_abscissa : float
        Largest real part of the closed-loop poles [rad/s].
    fastest_controller_pole : float
        Largest ``|pole|`` of ``K`` [rad/s] (``0`` for a static controller).
    conditioning : Conditioning
        ``w0`` (frequency scaling [rad/s]), ``cond_X``, ``cond_Y``, ``cond_I_minus_XY``
        (of the design solution, in the scaled balanced coordinates), ``max_eig_XY``;
        readable as a mapping (``result.conditioning["w0"]``).
    diagnostics : SynthesisDiagnostics
        Solver statistics, sizes, every design attempt, options (also as :attr:`info`).
    dt : float
        Sample time of the plant and of ``K`` [s] (``0.0``: continuous time). For a discrete
        plant (:func:`~dostudy.synthesis.lmi.hinfsyn_lmi_discrete`)
        ``closed_loop_spectral_abscissa`` is the continuous equivalent ``ln(rho) / dt`` and
        ``fastest_controller_pole`` is ``|ln z| / dt`` [rad/s] of the fastest pole ``z`` of ``K``.
    closed_loop_spectral_radius : float
        Discrete time: largest ``|z|`` of the closed-loop poles (``nan`` in continuous time).
    fastest_controller_pole_z : float
        Discrete time: ``|z|`` of the pole counted in ``fastest_controller_pole`` (``nan`` in
        continuous time or for a static controller).
    """

    K: control.StateSpace
    K_shifted: control.StateSpace
    gamma: float
    gamma_solver: float
    gamma_opt: float
    status: str
    solve_time: float
    total_time: float
    closed_loop_spectral_abscissa: float
    fastest_controller_pole: float
    conditioning: Conditioning
    diagnostics: SynthesisDiagnostics
    dt: float = 0.0
    closed_loop_spectral_radius: float = math.nan
    fastest_controller_pole_z: float = math.nan

    @property
    def info(self) -> SynthesisDiagnostics:
        """The diagnostics as a read-only mapping with the keys of the former ``info`` dict."""
        return self.diagnostics

    def replace_diagnostics(self, **changes) -> HinfSynResult:
        """A copy with some diagnostics fields replaced (the result itself is never changed).

        Parameters
        ----------
        **changes
            Field names of :class:`SynthesisDiagnostics` and their new values.
        """
        return replace(self, diagnostics=replace(self.diagnostics, **changes))

"""The servo interconnection: plant, outer controller and a DO in either wiring (Kim & Suh 2020, Figure 1).

Signal conventions (Figure 1, eqs. 1, 14, 28), all scalar::

                 d
                 |            u_Pin = u + d             y
    u_C ---(+)---+--(+)------------------> P_id ------+------->
      ^     -^                                        |
      |      | d_hat                                  |
      |      +------------- DO <----------------------+
      |                      ^ (u_C, conventional structure only)
      +------ -C <-----------------------------------+

* ``d`` disturbance at the plant input, ``u_Pin = u + d`` the plant input, ``y = P_id u_Pin``;
* outer controller ``u_C = -C y`` where ``C(s) = K (sI - A_n + B_n K + L C_n)^-1 L`` is the
  estimator-based state feedback of eq. (28) written with a *positive* gain, so that the
  outer open loop is ``P_id C`` with negative feedback;
* net command ``u = u_C - d_hat``;
* DO estimate ``d_hat = Q i_Q`` with ``i_Q = P_n^-1 y - u`` (eq. 1).  Solving the inner
  loop gives ``d_hat = Q/(1-Q) (P_n^-1 y - u_C)``.

Two readings of how the DO is wired (interpretation (b) of the study, the option
``structure``):

``"parallel"`` (default)
    The DO is the feedback path ``d_hat = C_DO y`` of eq. (14) taken at ``u = 0``, parallel
    to ``C``: ``u = -(C + C_DO) y``.  This is the controller that Section 3 realizes (eq. 21).
``"conventional"`` (the Figure-1 wiring)
    The structure of Figure 1 also feeds the outer command through the DO:
    ``d_hat = C_DO y - C_U u_C`` with ``C_U = Q/(1-Q) F B_us/B_bar`` (``F`` the compensator,
    ``F = 1`` for a conventional low-pass Q whose relative degree already makes ``Q P_n^-1``
    proper; the all-pass ``B_us/B_bar = 1`` for a minimum-phase ``P_n``).
    Then ``u = -((1 + C_U) C + C_DO) y``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ..do.observer import DisturbanceObserver
from ..errors import InvalidParameterError
from ..lti.convert import as_ss, check_time_bases, finite_ss_matrices
from ..lti.discrete import equivalent_abscissa
from ..validation import check_finite

__all__ = ["STRUCTURES", "ServoLoop", "servo_loop"]

#: The two readings of the DO wiring (see the module docstring).
STRUCTURES = ("parallel", "conventional")

#: Output signals of the closed loop (input: ``d``).
_OUTPUTS = ("y", "u_Pin", "u", "u_C", "d_hat")


@dataclass(frozen=True)
class ServoLoop:
    """The full loop as one state-space model with named signals.

    Attributes
    ----------
    sys : control.StateSpace
        Inputs ``["d"]``; outputs ``["y", "u_Pin", "u", "u_C", "d_hat"]``.
    poles : numpy.ndarray
        Eigenvalues of the interconnected ``A`` [rad/s] (every state of plant, outer
        controller and DO: internal stability, hidden modes included).
    stable : bool
        All poles in the open left half plane.
    spectral_abscissa : float
        ``max Re(poles)`` [rad/s].
    L_total : control.StateSpace
        Loop broken at the plant input: ``P_id C_tot`` with ``u = -C_tot y``.
    L_outer, L_do : control.StateSpace or None
        ``P_id C`` and ``P_id C_DO`` (None without DO).
    structure : str
    """

    sys: control.StateSpace
    poles: np.ndarray
    stable: bool
    spectral_abscissa: float
    L_total: control.StateSpace
    L_outer: control.StateSpace
    L_do: control.StateSpace | None
    structure: str

    def transfer(self, output: str) -> control.StateSpace:
        """The SISO map ``d -> output`` (``"y"`` torque transfer, ``"u_Pin"`` sensitivity, ...)."""
        names = list(self.sys.output_labels)
        if output not in names:
            raise InvalidParameterError(f"unknown output {output!r}; choose one of {names}")
        k = names.index(output)
        s = self.sys
        return control.ss(s.A, s.B, s.C[k : k + 1, :], s.D[k : k + 1, :], s.dt)


def _discrete_ss(sys, name: str, dt: float) -> control.StateSpace:
    """A validated SISO discrete state space (``dt`` [s] checked by the caller)."""
    S = control.ss(sys)
    if S.ninputs != 1 or S.noutputs != 1:
        raise InvalidParameterError(f"{name} must be SISO, got {S.noutputs} output(s) x {S.ninputs} input(s)")
    A, B, Cm, D = finite_ss_matrices(S, name)
    return control.ss(A, B, Cm, D, dt)


def servo_loop(
    P_id, C, do: DisturbanceObserver | None = None, *, structure: str = "parallel", stability_tol: float = 0.0
) -> ServoLoop:
    """Interconnect plant, outer controller and (optionally) a DO; see the module diagram.

    Parameters
    ----------
    P_id : LTI
        Identified (real) plant, ``u_Pin -> y``.
    C : LTI
        Outer controller (positive-gain convention, ``u_C = -C y``).
    do : DisturbanceObserver, optional
        None for the loop without DO.
    structure : {"parallel", "conventional"}
        How the DO is wired (interpretation (b), see module docstring).
    stability_tol : float
        Poles with ``Re(p) < -stability_tol * max(1, |p|)`` count as stable (default 0); in
        discrete time, poles with ``|p| < 1 - stability_tol``.

    Discrete time
    -------------
    When ``P_id``, ``C`` and the DO are discrete with one sample time ``dt`` [s] (e.g. a plant
    sampled by :func:`dostudy.lti.sampling.zoh_with_delay`), the loop is the sampled loop in
    ``z``: ``poles`` are ``z``-plane eigenvalues, ``stable`` means inside the unit circle and
    ``spectral_abscissa`` is the equivalent decay rate ``ln(rho)/dt`` [1/s].  A mix of time bases
    raises :class:`~dostudy.errors.TimeBaseError`.

    Returns
    -------
    ServoLoop

    Examples
    --------
    >>> import control
    >>> loop = servo_loop(control.tf([1.0], [1.0, 1.0]), control.tf([2.0], [1.0]))
    >>> loop.stable, round(float(loop.spectral_abscissa), 6)
    (True, -3.0)
    """
    if structure not in STRUCTURES:
        raise InvalidParameterError(f"unknown structure {structure!r}; use one of {STRUCTURES}")
    check_finite("stability_tol", stability_tol)
    dt = check_time_bases(P_id=P_id, C=C, C_DO=None if do is None else do.C_DO)
    if dt:
        P, Cs = (_discrete_ss(x, name, dt) for x, name in ((P_id, "P_id"), (C, "C")))
    else:
        P = as_ss(P_id, "P_id", siso=True)
        Cs = as_ss(C, "C", siso=True)
    P = control.ss(P.A, P.B, P.C, P.D, dt, inputs=["u_Pin"], outputs=["y"], name="P_id")
    Cblk = control.ss(
        Cs.A, Cs.B, -np.asarray(Cs.C), -np.asarray(Cs.D), dt, inputs=["y"], outputs=["u_C"], name="C"
    )
    sum_pin = control.summing_junction(inputs=["u", "d"], output="u_Pin", name="sum_pin")
    systems = [P, Cblk, sum_pin]
    if do is None:
        sum_u = control.summing_junction(inputs=["u_C"], output="u", name="sum_u")
        dzero = control.ss([], [], [], [[0.0]], dt, inputs=["y"], outputs=["d_hat"], name="DO")
        systems += [sum_u, dzero]
    else:
        sum_u = control.summing_junction(inputs=["u_C", "-d_hat"], output="u", name="sum_u")
        if structure == "parallel":
            D = do.C_DO
            Dblk = control.ss(D.A, D.B, D.C, D.D, dt, inputs=["y"], outputs=["d_hat"], name="DO")
        else:
            D = do.block
            Dblk = control.ss(D.A, D.B, D.C, D.D, dt, inputs=["y", "u_C"], outputs=["d_hat"], name="DO")
        systems += [sum_u, Dblk]
    sys = control.interconnect(
        systems,
        inplist=["d"],
        outlist=list(_OUTPUTS),
        inputs=["d"],
        outputs=list(_OUTPUTS),
        check_unused=False,
        name="loop",
    )
    poles = np.linalg.eigvals(np.asarray(sys.A)) if sys.nstates else np.array([], dtype=complex)
    if dt:
        # z-plane: inside the circle of radius 1 - stability_tol; the abscissa is the equivalent
        # continuous decay rate ln(rho)/dt of the spectral radius rho
        rho = float(np.max(np.abs(poles))) if poles.size else 0.0
        stable = rho < 1.0 - stability_tol
        absc = equivalent_abscissa(rho, dt)
    else:
        thr = -stability_tol * np.maximum(1.0, np.abs(poles))
        stable = bool(np.all(poles.real < thr)) if poles.size else True
        absc = float(np.max(poles.real)) if poles.size else -math.inf
    L_outer = control.series(Cs, P)
    # total controller u = -C_tot y
    if do is None:
        C_tot = Cs
        L_do = None
    else:
        if structure == "parallel":
            C_tot = control.parallel(Cs, do.C_DO)
        else:
            # d_hat = C_DO y - C_U u_C with u_C = -C y: u = u_C - d_hat = -(C + C_U C ... ) y
            CU = do.C_U
            C_tot = control.parallel(control.parallel(Cs, control.series(Cs, CU)), do.C_DO)
        L_do = control.series(do.C_DO, P)
    L_total = control.series(C_tot, P)
    return ServoLoop(sys, poles, stable, absc, L_total, L_outer, L_do, structure)

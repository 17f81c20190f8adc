"""H-infinity output-feedback synthesis by LMIs (Clarabel, or a structured interior-point method), verified.

The Q filter of Kim & Suh (2020) is "the H-infinity (LMI) dynamic output feedback
controller of (12)" (eq. 13). This module solves that synthesis for any
continuous-time generalized plant, MIMO included, with no rank assumption on
``D12``/``D21`` (the HDD problem has ``D21 = 0``: it is *singular*); a discrete-time plant
goes through the same stages with the discrete LMIs (:func:`hinfsyn_lmi_discrete`, module
:mod:`.discrete`). The continuous route:

1. **Loop shifting** (exact): ``D22`` is removed, the controller ``Kt`` is designed
   for the plant with ``D22 = 0`` and ``K = Kt (I + D22 Kt)^-1`` is returned.
2. **Conditioning**: frequency scaling ``s -> s / w0`` and a diagonal balancing of the
   realization; then ``rebalance_iterations`` re-solves of the gamma minimization in
   the coordinates that balance the previous solution ``(X, Y)`` (``T' X T =
   T^-1 Y T^-T``). State similarities and frequency scaling leave the problem
   invariant; they only change the numerics.
3. **gamma minimization**: the projected LMIs of P. Gahinet and P. Apkarian, "A linear
   matrix inequality approach to H-infinity control", Int. J. Robust Nonlinear Control
   4 (1994) 421-448 (Thm. 4.3) in ``(X, Y, gamma)``, with the null spaces of
   ``[C2, D21]`` and ``[B2', D12']`` (no rank assumption).
4. **Design solve** at ``gamma_d = gamma_opt (1 + suboptimality)``: the
   change-of-variables LMI of C. Scherer, P. Gahinet and M. Chilali, "Multiobjective
   output-feedback control via LMI optimization", IEEE TAC 42 (1997) 896-911, in
   ``(X, Y, Ahat, Bhat, Chat, Dhat)``, minimizing ``t`` with ``X, Y <= t I`` and the
   coupling margin ``[[X - mu I, I], [I, Y]] >= 0`` (bounded, well-separated ``X`` and
   ``Y^-1``: this is what keeps ``I - XY`` invertible and the controller poles finite).
   The controller follows from the exact inverse change of variables.
5. **Verification**: the closed loop of the *original* plant with ``K`` is rebuilt,
   checked Hurwitz and its H-infinity norm recomputed with
   :func:`dostudy.lti.hinfnorm.hinf_norm`; it must not exceed the design bound.

Cost and backends (``LmiOptions.backend``): Clarabel factors the dense Hessian block of every PSD
cone (dimension ``k (k + 1) / 2`` for a ``k x k`` LMI, ``k = 2 n`` for the coupling LMI), so one of
its interior-point iterations costs about ``n^6``: measured on this project's 2-core machine (one
thread), 0.01 s per iteration at 12 states, 0.25-0.45 s at 24 and about 7 s at 48, minutes per solve
at 48 states. Above ``large_problem_states`` (16) states the default backend is therefore this
project's structure-exploiting interior-point method (:mod:`.ipm`, the problems in
:mod:`.structured`): it forms the Newton system from Kronecker products of the LMIs' congruence
terms, works on ``X, Y`` alone for gamma (the projected LMIs), and finds the controller variables in
a second solve with ``X, Y`` fixed. Measured (random S/KS plants,
``data/benchmarks/synthesis_entry.md``; Clarabel's time from ``synthesis.md``): 1.2 s against
Clarabel's 29 s at 24 states, 38 s at 48 states (Clarabel: over 60 s), 193 s at 64. Clarabel
stays the reference route (the paper's results, every plant up to 16 states), and the two are
cross-checked in ``tests/synthesis/test_lmi_structured.py``.

At the exact optimum the singular HDD problem is only approached as ``X -> inf``
(controllers with poles at 1e7 rad/s and more, solvers report "inaccurate"): the
design solve is therefore made slightly above the optimum. If a design attempt fails
(solver, reconstruction or verification), the design ``gamma`` is raised along a
geometric ladder of suboptimalities up to ``max_suboptimality``; every attempt is
recorded in ``result.diagnostics.attempts`` (also ``result.info["attempts"]``). A controller is
never returned unverified.

Package layout (the driver :func:`hinfsyn_lmi` runs the stages in this order):

* :mod:`.options` -- :class:`LmiOptions` (frozen, validated; every option defined once) and
  :meth:`LmiOptions.resolve`, the size- and regularity-dependent defaults for one plant;
* :mod:`.stages` -- ``partition`` (and checks) -> ``scale`` -> ``minimize_gamma`` -> for each
  level of the ladder ``design_solve`` -> ``reconstruct`` -> ``verify``;
* :mod:`.ladder` -- the ladder of ``(gamma, mu)`` levels and one design attempt;
* :mod:`.driver` -- :func:`hinfsyn_lmi`, which reads as that list;
* :mod:`.lmis` -- the cvxpy problems and the Clarabel solve with its fallbacks;
* :mod:`.ipm`, :mod:`.structured` -- the structure-exploiting backend and its problems;
* :mod:`.discrete` -- :func:`hinfsyn_lmi_discrete`, the same stages for a discrete-time plant
  (the discrete projected and change-of-variables LMIs; no frequency scaling);
* :mod:`.result` -- :class:`HinfSynResult` and its immutable diagnostics
  (:class:`SynthesisDiagnostics`, :class:`Attempt`, :class:`GammaStep`, :class:`Conditioning`).
"""

from .discrete import hinfsyn_lmi_discrete
from .driver import hinfsyn_lmi
from .options import (
    LARGE_PROBLEM_STATES,
    OPTION_NAMES,
    REGULAR_SUBOPTIMALITY,
    SINGULAR_SUBOPTIMALITY,
    LmiOptions,
    ResolvedLmiOptions,
    make_options,
)
from .result import Attempt, Conditioning, GammaStep, HinfSynResult, SynthesisDiagnostics

__all__ = [
    "hinfsyn_lmi",
    "hinfsyn_lmi_discrete",
    "HinfSynResult",
    "LmiOptions",
    "ResolvedLmiOptions",
    "make_options",
    "OPTION_NAMES",
    "LARGE_PROBLEM_STATES",
    "SINGULAR_SUBOPTIMALITY",
    "REGULAR_SUBOPTIMALITY",
    "SynthesisDiagnostics",
    "Attempt",
    "GammaStep",
    "Conditioning",
]

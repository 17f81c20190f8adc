"""The DO of Table 3 in ``z``: :func:`dostudy.do.observer.do_controller` for a discrete ``P_n`` and ``Q``.

Kim & Suh (2020) design in ``s``; this module assembles the same controller of eq. (21),

``C_DO(z) = Q/(1 - Q) * z^-k A/(gain B_s B_bar) * C(z) [* optional filter]``,

when the nominal model ``P_n`` and the Q filter are discrete-time models with one sample time
``dt`` [s].  What changes in ``z`` (module docstring of :mod:`dostudy.do.inverse`):

* the inverse uses the reciprocal mirror ``B_bar(z) = z^m B_us(1/z)`` (zeros ``1/conj(z_i)``);
* causality replaces properness: a strictly proper ``P_n`` (relative degree ``d >= 1`` in ``z``)
  has a non-causal inverse, and ``d`` samples of the total relative degree in ``z`` must come
  from the delay ``z^-k`` or from the compensator.  The rule (z-domain eq. 19):

  ``k + d_comp = d``  (``degree_rule="match"``, needs ``d_comp <= d`` when ``d >= 1``; for a
  bi-proper ``P_n``, ``k = 0`` and any proper compensator), or
  ``k = max(0, d - d_comp - d_filter - d_Q)``  (``degree_rule="proper"``),

  with ``d_comp``, ``d_filter`` the relative degrees in ``z`` of the compensator and the
  optional filter and ``d_Q`` that of ``Q/(1-Q)``.  A compensator is therefore *optional* in
  every Table 3 row in ``z`` (a delay ``z^-d`` alone makes the DO causal), whereas in ``s`` it is
  required for a strictly proper ``P_n``; a :class:`~dostudy.do.compensator.CompensatorSpec`
  is mapped to ``z`` by :meth:`~dostudy.do.compensator.CompensatorSpec.discrete_transfer_function`;
* the loop identities hold on the unit circle ``z = e^{j w dt}``: ``C_DO P_n = Q/(1-Q) z^-k
  C(z) B_us/B_bar``, and the Figure-1 row is ``Q/(1-Q) F [inverse, -allpass]``.

The continuous assembly is untouched: :func:`do_controller` dispatches here only when ``P_n``
or ``Q`` is discrete, and a mix of time bases raises :class:`~dostudy.errors.TimeBaseError`.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import ImproperModelError, InvalidParameterError, ModelError, TimeBaseError
from ..lti.balance import diagonal_balance
from ..lti.convert import as_siso_tf, check_time_bases, ss_matrices, tf_coefficients
from ..lti.freqresp import freqresp
from ..lti.realize import companion_realization, minimal_realization, row_realization
from ..models.classify import ModelType, classify
from ..synthesis.loop_shift import shifted_q
from .compensator import CompensatorSpec
from .inverse import allpass_inverse, inverse_row_polynomials

__all__ = ["TABLE3_Z", "unit_circle_grid"]

#: Table 3 in ``z``: the delay ``z^-d`` makes the DO causal, so ``C_comp1`` is optional in every row.
TABLE3_Z: dict[ModelType, tuple[str, str]] = {
    ModelType.MP_BIPROPER: ("Q P_n^-1 / (1 - Q)", "C_comp1(z)"),
    ModelType.MP_STRICTLY_PROPER: ("Q z^-k P_n^-1 / (1 - Q) [* C_comp1(z)], k + d_comp = d", "C_comp1(z)"),
    ModelType.NMP_BIPROPER: ("Q/(1 - Q) * A/(B_s B_bar)", "C_comp1(z)"),
    ModelType.NMP_STRICTLY_PROPER: (
        "Q/(1 - Q) * z^-k A/(B_s B_bar) [* C_comp1(z)], k + d_comp = d",
        "C_comp1(z)",
    ),
}


def unit_circle_grid(dt: float, n: int = 400) -> np.ndarray:
    """Frequencies [rad/s] from ``1e-5`` of the Nyquist frequency ``pi/dt`` up to it (log-spaced)."""
    nyq = math.pi / dt
    return np.geomspace(1e-5 * nyq, nyq, n)


def _with_dt(sys: control.StateSpace, dt: float) -> control.StateSpace:
    A, B, C, D = ss_matrices(sys)
    return control.ss(A, B, C, D, dt)


def _realize_z(tfm: control.TransferFunction, dt: float) -> control.StateSpace:
    """Balanced companion realization of a proper TF in ``z`` (the similarity is valid in any variable)."""
    return _with_dt(companion_realization(tfm), dt)


def _relative_degree_z(tfm: control.TransferFunction) -> int:
    num, den = tf_coefficients(tfm)
    if np.all(num == 0):
        raise InvalidParameterError("the relative degree of the zero transfer function is undefined")
    return (len(den) - 1) - (len(num) - 1)


def _shifted_q_z(Q, dt: float, wellposed_tol: float) -> control.StateSpace:
    """``Q/(1 - Q)`` in ``z`` (eq. 14): :func:`~dostudy.synthesis.loop_shift.shifted_q` on ``dt``."""
    return _with_dt(shifted_q(Q, wellposed_tol), dt)


def _filter_z(
    obj, name: str, dt: float, zeros: str
) -> tuple[control.TransferFunction, CompensatorSpec | None]:
    if isinstance(obj, CompensatorSpec):
        return obj.discrete_transfer_function(dt, zeros), obj
    check_time_bases(P_n=control.tf([1.0], [1.0], dt), **{name: obj})
    tfm = as_siso_tf(obj, name, allow_discrete=True)
    cls = classify(tfm)
    if cls.relative_degree < 0:
        raise ImproperModelError(
            f"{name} is improper in z (relative degree {cls.relative_degree}): not causal; a filter "
            "must be proper"
        )
    if not cls.stable:
        raise ModelError(
            f"{name} has poles {np.round(cls.poles, 6)} not inside the unit circle; an unstable "
            "filter would make the DO unstable"
        )
    return tfm, None


def assemble_z(
    q_design_or_Q, P_n, *, name, compensator, optional_filter, degree_rule, wellposed_tol,
    minimal_rtol, compensator_zeros, minimal_tail_rtol=None,
):
    """The discrete branch of :func:`~dostudy.do.observer.do_controller` (module docstring).

    Returns the keyword arguments of :class:`~dostudy.do.observer.DisturbanceObserver` and the
    :class:`~dostudy.do.observer.DOParts` fields as two dicts.
    """
    Q_obj = getattr(q_design_or_Q, "Q", q_design_or_Q)
    dt = check_time_bases(P_n=P_n, Q=Q_obj)
    if dt == 0:  # pragma: no cover - the caller dispatches here only with a discrete model
        raise TimeBaseError("assemble_z needs discrete-time models")
    Q_tf = as_siso_tf(Q_obj, "Q", allow_discrete=True)
    if np.all(tf_coefficients(Q_tf)[0] == 0):
        raise InvalidParameterError("Q is identically zero: there is no DO to realize")
    Q_ss = Q_obj if isinstance(Q_obj, control.StateSpace) else _realize_z(Q_tf, dt)
    if _relative_degree_z(Q_tf) < 0:
        raise ImproperModelError("Q is improper in z (not causal); a Q filter must be proper")
    Q_shift = _shifted_q_z(Q_obj if isinstance(Q_obj, control.StateSpace) else Q_tf, dt, wellposed_tol)
    notes: list[str] = []
    given_shift = getattr(q_design_or_Q, "Q_shifted", None)
    if given_shift is not None:
        check_time_bases(P_n=P_n, Q_shifted=given_shift)
        w = unit_circle_grid(dt)
        h_own = freqresp(Q_shift, w)
        h_given = freqresp(given_shift, w)
        # relative to the peak below 1e-9 of it: a Tustin Q vanishes at z = -1 (Nyquist)
        floor = max(1e-9 * float(np.max(np.abs(h_own))), 1e-300)
        err = np.max(np.abs(h_own - h_given) / np.maximum(np.abs(h_own), floor))
        if err < 1e-6:
            Q_shift = given_shift if isinstance(given_shift, control.StateSpace) else _realize_z(
                as_siso_tf(given_shift, "Q_shifted", allow_discrete=True), dt
            )
            notes.append("Q/(1-Q) taken from the design (loop-shifted controller)")
        else:
            notes.append(f"design's Q_shifted differs from Q/(1-Q) by {err:.2e} (relative); own used")

    mtype = classify(as_siso_tf(P_n, "P_n", allow_discrete=True)).model_type
    d = allpass_inverse(P_n).relative_degree  # validates P_n (UnitCircleError, improper, zero)
    comp_tf, comp_spec = (None, None)
    if compensator is not None:
        comp_tf, comp_spec = _filter_z(compensator, "compensator", dt, compensator_zeros)
    filt_tf = None
    if optional_filter is not None:
        filt_tf, _ = _filter_z(optional_filter, "optional_filter", dt, compensator_zeros)
    d_comp = _relative_degree_z(comp_tf) if comp_tf is not None else 0
    d_filt = _relative_degree_z(filt_tf) if filt_tf is not None else 0
    d_qs = _relative_degree_z(as_siso_tf(Q_shift, "Q_shifted", allow_discrete=True))
    if degree_rule == "match":
        if d > 0 and d_comp > d:
            raise InvalidParameterError(
                f"compensator relative degree {d_comp} in z exceeds the relative degree {d} of P_n "
                "(z-domain eq. 19: delay + compensator = d); it would only add delay: use a "
                "compensator with zeros='nyquist' or degree_rule='proper'"
            )
        k = max(0, d - d_comp)
    else:
        k = max(0, d - d_comp - d_filt - d_qs)
    inv = allpass_inverse(P_n, delay_samples=k)
    if k:
        notes.append(f"inverse delayed by z^-{k} ({k} sample(s), {k * dt:.6g} s) to make it causal")

    F = inv.inverse
    for f in (comp_tf, filt_tf):
        if f is not None:
            F = F * f
    F = control.minreal(F, tol=1e-10, verbose=False)
    F_row = None
    for f in (comp_tf, filt_tf):
        if f is not None:
            F_row = f if F_row is None else F_row * f
    n_y, n_u, den = inverse_row_polynomials(P_n, delay_samples=k)
    nf, df = tf_coefficients(F_row) if F_row is not None else (np.array([1.0]), np.array([1.0]))
    if _relative_degree_z(F) < 0:
        Qs_tf = as_siso_tf(Q_shift, "Q_shifted", allow_discrete=True)
        whole = control.minreal(Qs_tf * F, tol=1e-10, verbose=False)
        if _relative_degree_z(whole) < 0:
            raise ImproperModelError(
                f"the DO would not be causal (relative degree in z {_relative_degree_z(whole)} = {d_qs} "
                f"(Q/(1-Q)) - {d} (inverse) + {k} (delay) + {d_comp} (compensator) + {d_filt} (filter))"
            )
        C_full = _realize_z(whole, dt)
        ns, ds = tf_coefficients(Qs_tf)
        lead = np.polymul(ns, nf)
        row = row_realization(
            [np.polymul(lead, n_y), -np.polymul(lead, n_u)], np.polymul(np.polymul(ds, df), den)
        )
        block = _with_dt(diagonal_balance(_with_dt(row, dt)), dt)
        notes.append("C_DO realized from the product transfer function (non-causal inverse part)")
    else:
        C_full = control.series(Q_shift, _realize_z(F, dt))
        row = row_realization([np.polymul(nf, n_y), -np.polymul(nf, n_u)], np.polymul(df, den))
        block = _with_dt(diagonal_balance(control.series(_with_dt(row, dt), Q_shift)), dt)
    C_DO = minimal_realization(C_full, minimal_rtol, tail_rtol=minimal_tail_rtol)  # dt kept
    if C_DO.nstates < C_full.nstates:
        notes.append(f"removed {C_full.nstates - C_DO.nstates} cancelling mode(s)")
    design = tuple(
        (key, float(getattr(q_design_or_Q, key))) for key in ("gamma",) if hasattr(q_design_or_Q, key)
    )
    parts = dict(Q_shifted=Q_shift, inverse=inv.inverse, compensator=comp_tf, optional_filter=filt_tf)
    fields = dict(
        name=name,
        C_DO=C_DO,
        block=block,
        Q=Q_ss,
        model_type=mtype,
        minimally_required=TABLE3_Z[mtype][0],
        optional=TABLE3_Z[mtype][1],
        order=int(C_DO.nstates),
        q_order=int(Q_shift.nstates),
        inverse=inv,
        compensator_spec=comp_spec,
        notes=tuple(notes),
        design=design,
    )
    return fields, parts

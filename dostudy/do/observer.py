"""The disturbance observer: one type for every Table 3 model type and both wirings.

Kim & Suh (2020), eqs. (14), (18), (21), Table 3 and Figure 1.  The Q filter (eq. 13,
``u_Q = Q y``) becomes the implementable controller ``d_hat = C_DO y`` (eq. 14 at ``u = 0``)::

    C_DO = Q/(1 - Q) * A/(gain B_s B_bar) * C_comp1 [* optional filter]      (eq. 21)
           '--------'   '---------------'   '-----'
           loop shift   all-pass inverse     low-pass compensator
           (synthesis)  (dostudy.do.inverse) (dostudy.do.compensator)

:func:`do_controller` assembles it for any Q (synthesized or not) and returns a
:class:`DisturbanceObserver` holding both wirings; :func:`dostudy.do.conventional.conventional_do`
builds the conventional low-pass-Q observer of Section 2.1 as the same type.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ..errors import ImproperModelError, InvalidParameterError, ModelError
from ..lti.convert import as_siso_tf, check_time_bases, relative_degree, tf_coefficients, time_base
from ..lti.freqresp import freqresp
from ..lti.realize import (
    check_grid,
    companion_realization,
    diagonal_balance,
    minimal_realization,
    realize,
    row_realization,
    ss_relative_degree,
)
from ..models.classify import ModelType, Properness, classify
from ..synthesis.loop_shift import WELLPOSED_TOL, shifted_q
from .compensator import CompensatorSpec, compensator_structure
from .discrete import assemble_z
from .inverse import AllpassInverse, allpass_inverse, inverse_row_polynomials

__all__ = [
    "TABLE3",
    "DOParts",
    "DisturbanceObserver",
    "do_controller",
    "realized_fictitious_plant",

]


#: Table 3 of the paper: (minimally required controller, optional filter) per model type.
TABLE3: dict[ModelType, tuple[str, str]] = {
    ModelType.MP_BIPROPER: ("Q P_n^-1 / (1 - Q)", "C_comp1"),
    ModelType.MP_STRICTLY_PROPER: ("Q P_n^-1 / (1 - Q) * C_comp1", "-"),
    ModelType.NMP_BIPROPER: ("Q/(1 - Q) * A/(B_s B_bar)", "C_comp1"),
    ModelType.NMP_STRICTLY_PROPER: ("Q/(1 - Q) * A/(B_s B_bar) * C_comp1", "-"),
}


@dataclass(frozen=True)
class DOParts:
    """Factors of ``C_DO`` (eq. 21).

    Attributes
    ----------
    Q_shifted : control.StateSpace
        ``Q/(1 - Q)``.
    inverse : control.TransferFunction
        ``A/(gain B_s B_bar)`` (eq. 16; the exact ``1/P_n`` when minimum phase).
    compensator : control.TransferFunction or None
        ``C_comp1`` (eq. 20), required for a strictly proper ``P_n``.
    optional_filter : control.TransferFunction or None
        Extra proper filter in series (not part of Table 3's minimal controller).
    """

    Q_shifted: control.StateSpace
    inverse: control.TransferFunction
    compensator: control.TransferFunction | None
    optional_filter: control.TransferFunction | None


@dataclass(frozen=True)
class DisturbanceObserver:
    """A realized DO for every Table 3 model type and both wirings (eqs. 14, 18, 21; Figure 1).

    The DO is the two-input block ``d_hat = C_DO y - C_U u_C``.  The *parallel* wiring
    (eq. 21, Section 3) uses only ``C_DO``; the *Figure-1* ("conventional") wiring also feeds
    the outer command through ``C_U = Q/(1-Q) F allpass`` (``F`` the compensator and optional
    filter, ``allpass = B_us/B_bar``, both ``1`` when absent).

    Attributes
    ----------
    name : str
        ``"proposed"``, ``"conventional"`` or a caller's label.
    C_DO : control.StateSpace
        Proper controller from the plant output ``y`` to the estimate ``d_hat`` (the plant
        input is ``u - d_hat``): the DO open loop is ``C_DO * P_id`` in negative feedback.
    block : control.StateSpace
        Two-input realization ``[y, u_C] -> d_hat`` of ``[C_DO, -C_U]`` (Figure-1 wiring).
    Q : control.StateSpace or control.TransferFunction
        The Q filter.
    model_type : ModelType
        Table 3 row of ``P_n``.
    minimally_required, optional : str
        Table 3 texts of the minimally required controller and of the optional filter.
    parts : DOParts
        The factors (``Q/(1 - Q)``, inverse, compensator, optional filter).
    order : int
        Number of states of ``C_DO`` (after removal of exactly cancelling modes).
    q_order : int
        Order of ``Q``.
    inverse : AllpassInverse
        The inverse of eqs. (15)-(18).
    compensator_spec : CompensatorSpec or None
        The compensator parameters when given as a spec.
    notes : tuple of str
        What the assembly did (cancellations, which ``Q/(1-Q)`` was used).
    design : tuple of (str, object)
        Design data (e.g. ``("bandwidth_hz", 1000.0)``, ``("gamma", 3.09)``); read with
        :meth:`design_value`.
    """

    name: str
    C_DO: control.StateSpace
    block: control.StateSpace
    Q: object
    model_type: ModelType
    minimally_required: str
    optional: str
    parts: DOParts
    order: int
    q_order: int
    inverse: AllpassInverse
    compensator_spec: CompensatorSpec | None = None
    notes: tuple[str, ...] = field(default=())
    design: tuple[tuple[str, object], ...] = field(default=())

    def design_value(self, key: str, default=None):
        """The design datum ``key`` (see :attr:`design`), or ``default``."""
        return dict(self.design).get(key, default)

    @property
    def C_U(self) -> control.StateSpace:
        """``u_C -> -d_hat`` gain of the Figure-1 wiring (``+C_U``, same states as :attr:`block`)."""
        b = self.block
        if time_base(b) > 0:
            return control.ss(b.A, b.B[:, 1:2], -np.asarray(b.C), -np.asarray(b.D[:, 1:2]), b.dt)
        return control.ss(b.A, b.B[:, 1:2], -np.asarray(b.C), -np.asarray(b.D[:, 1:2]))

    def open_loop(self, P_id) -> control.StateSpace:
        """DO open loop ``L = C_DO * P_id`` (negative feedback, loop broken at the plant input side).

        Note: a series realization; modes of ``P_id`` cancelled by zeros of ``C_DO`` (the
        poles of ``P_n``) stay in it as hidden modes, so its closed-loop poles show the
        internal stability of the DO loop alone.
        """
        if time_base(self.C_DO) > 0 or time_base(P_id) > 0:
            dt = check_time_bases(C_DO=self.C_DO, P_id=P_id)
            P = P_id
            if not isinstance(P, control.StateSpace):
                P = control.ss(as_siso_tf(P_id, "P_id", allow_discrete=True))
            return control.series(control.ss(P.A, P.B, P.C, P.D, dt), self.C_DO)
        return control.series(realize(P_id, "P_id"), self.C_DO)


def _input_row(P_n, F: control.TransferFunction | None) -> control.StateSpace:
    """``[y, u_C] -> F (inverse y - allpass u_C)`` (proper, balanced), ``F = 1`` when None."""
    n_y, n_u, den = inverse_row_polynomials(P_n)
    nf, df = tf_coefficients(F) if F is not None else (np.array([1.0]), np.array([1.0]))
    row = row_realization([np.polymul(nf, n_y), -np.polymul(nf, n_u)], np.polymul(df, den))
    return diagonal_balance(row)


def _product_block(
    Q_shift: control.StateSpace, P_n, F: control.TransferFunction | None
) -> control.StateSpace:
    """``[y, u_C] -> Q/(1-Q) F (inverse y - allpass u_C)`` over one denominator (balanced).

    For an input row ``F [inverse, -allpass]`` that is improper on its own (``degree_rule="proper"``
    with a compensator of lower degree than ``P_n``, made proper by a strictly proper ``Q``).
    """
    n_y, n_u, den = inverse_row_polynomials(P_n)
    nf, df = tf_coefficients(F) if F is not None else (np.array([1.0]), np.array([1.0]))
    ns, ds = tf_coefficients(as_siso_tf(Q_shift, "Q_shifted"))
    lead = np.polymul(ns, nf)
    row = row_realization(
        [np.polymul(lead, n_y), -np.polymul(lead, n_u)], np.polymul(np.polymul(ds, df), den)
    )
    return diagonal_balance(row)


def _lti_or_spec(obj, name: str) -> tuple[control.TransferFunction, CompensatorSpec | None]:
    if isinstance(obj, CompensatorSpec):
        return obj.transfer_function(), obj
    tfm = as_siso_tf(obj, name)
    cls = classify(tfm)
    if cls.properness is Properness.IMPROPER:
        raise ImproperModelError(
            f"{name} is improper (relative degree {cls.relative_degree}); a filter must be proper"
        )
    if not cls.stable:
        raise ModelError(
            f"{name} has poles {np.round(cls.poles, 6)} not in the open left half plane; "
            "an unstable filter would make the DO unstable"
        )
    return tfm, None


def _series_proper_tf(parts: list[control.TransferFunction]) -> control.TransferFunction:
    out = parts[0]
    for p in parts[1:]:
        out = out * p
    return control.minreal(out, tol=1e-10, verbose=False)


def do_controller(
    q_design_or_Q,
    P_n,
    *,
    name: str = "proposed",
    compensator=None,
    optional_filter=None,
    degree_rule: str = "match",
    wellposed_tol: float = WELLPOSED_TOL,
    minimal_rtol: float = 1e-8,
    compensator_zeros: str = "infinity",
    minimal_tail_rtol: float | None = None,
) -> DisturbanceObserver:
    """Assemble the DO controller of Table 3 (eqs. 14, 18, 21), in ``s`` or in ``z``.

    ::

        y --> [ Q/(1-Q) ] --> [ A/(gain B_s B_bar) ] --> [ C_comp1 ] --> [ optional ] --> d~

    Parameters
    ----------
    q_design_or_Q : QDesign or control LTI
        A synthesis result with attribute ``Q`` (and optionally ``Q_shifted = Q/(1-Q)``), or
        the Q filter itself (``u_Q = Q y``, eq. 13), proper SISO.
    P_n : control LTI
        Nominal model (eq. 15); its Table 3 row decides what is required.
    compensator : CompensatorSpec or control LTI, optional
        ``C_comp1`` (eq. 20).  Required when ``P_n`` is strictly proper; then (with
        ``degree_rule="match"``) its relative degree must equal that of ``P_n`` (eq. 19:
        ``d`` is the relative degree of ``P_n``).  Optional for a bi-proper ``P_n`` (Table 3's
        optional filter), any relative degree >= 0.
    optional_filter : control LTI, optional
        An extra proper stable filter in series (e.g. a notch), allowed in every row.
    degree_rule : {"match", "proper"}
        ``"match"`` (default, the paper's eq. 19): compensator degree == ``d``.  ``"proper"``:
        only require the resulting ``C_DO`` to be proper (a strictly proper ``Q`` then lets a
        lower-degree compensator suffice).
    wellposed_tol : float
        ``|1 - Q(inf)|`` at or below this raises :class:`IllPosedError`.
    minimal_rtol : float
        Cancelling modes are removed (:func:`~dostudy.lti.realize.minimal_realization`) only if
        the frequency response is unchanged to this relative tolerance (in s pointwise, in z
        relative to the peak gain); otherwise the series realization is kept.
    minimal_tail_rtol : float, optional
        Also remove the smallest balanced modes while the balanced-truncation bound stays within
        this fraction of the largest Hankel value (``tail_rtol`` of
        :func:`~dostudy.lti.realize.minimal_realization`). For a DO whose smallest Hankel values
        the rounding of the synthesis does not reproduce (the NSS DO: 26 or 29 states with the BLAS
        kernel); ``None`` (default) removes only what is below ``HSV_RTOL``.

    name : str
        Label of the DO (``"proposed"`` by default).
    compensator_zeros : {"infinity", "nyquist"}
        Discrete models only: how a :class:`CompensatorSpec` is mapped to ``z``
        (:meth:`CompensatorSpec.discrete_transfer_function`).

    Discrete time
    -------------
    When ``P_n`` and ``Q`` are discrete with one sample time ``dt`` [s], the DO is assembled in
    ``z`` by :mod:`dostudy.do.discrete`: the reciprocal mirror ``B_bar(z) = z^m B_us(1/z)``, and a
    delay ``z^-k`` with ``k + d_comp = d`` (``"match"``) or ``k = max(0, d - d_comp - d_filter -
    d_Q)`` (``"proper"``) instead of a required compensator; the result has the plant's ``dt``.
    A continuous/discrete mix or two sample times raise :class:`~dostudy.errors.TimeBaseError`.

    Returns
    -------
    DisturbanceObserver
        With both wirings: ``C_DO`` (parallel) and ``block`` (Figure 1).

    Raises
    ------
    ImproperModelError
        ``P_n`` or a filter is improper, or the compensator is missing / too short for a
        strictly proper ``P_n`` (the DO would be improper).
    InvalidParameterError
        Compensator degree does not match ``d`` (``degree_rule="match"``), unknown rule.
    IllPosedError
        ``1 - Q(inf) = 0``.
    ImaginaryAxisError
        ``P_n`` has a zero on the imaginary axis.

    Examples
    --------
    >>> import control
    >>> from dostudy.do import CompensatorSpec, do_controller
    >>> P_n = control.tf([1.0], [1.0, 1.0])
    >>> Q = control.tf([10.0], [1.0, 11.0])          # Q(0) = 10/11, strictly proper
    >>> do = do_controller(Q, P_n, compensator=CompensatorSpec(real_poles=(100.0,)))
    >>> do.model_type.name, do.order   # Q/(1-Q) = 10/(s+1) cancels P_n^-1 = s+1 exactly
    ('MP_STRICTLY_PROPER', 1)
    """
    if degree_rule not in ("match", "proper"):
        raise InvalidParameterError(f"degree_rule must be 'match' or 'proper', got {degree_rule!r}")
    Q_obj = getattr(q_design_or_Q, "Q", q_design_or_Q)
    if time_base(Q_obj) > 0 or time_base(P_n) > 0:
        fields, parts = assemble_z(
            q_design_or_Q,
            P_n,
            name=name,
            compensator=compensator,
            optional_filter=optional_filter,
            degree_rule=degree_rule,
            wellposed_tol=wellposed_tol,
            minimal_rtol=minimal_rtol,
            minimal_tail_rtol=minimal_tail_rtol,
            compensator_zeros=compensator_zeros,
        )
        return DisturbanceObserver(parts=DOParts(**parts), **fields)
    Q_ss = realize(Q_obj, "Q")
    Q_shift = shifted_q(Q_obj, wellposed_tol)  # raises IllPosedError
    given_shift = getattr(q_design_or_Q, "Q_shifted", None)
    notes: list[str] = []
    if given_shift is not None:
        w = check_grid(Q_shift)
        h_own = freqresp(Q_shift, w)
        h_given = freqresp(realize(given_shift, "Q_shifted"), w)
        err = np.max(np.abs(h_own - h_given) / np.maximum(np.abs(h_own), 1e-300))
        if err < 1e-6:
            Q_shift = realize(given_shift, "Q_shifted")
            notes.append("Q/(1-Q) taken from the design (loop-shifted controller)")
        else:
            notes.append(f"design's Q_shifted differs from Q/(1-Q) by {err:.2e} (relative); own used")

    inv = allpass_inverse(P_n)
    mclass = classify(as_siso_tf(P_n, "P_n"))
    mtype = mclass.model_type
    d = inv.relative_degree
    try:
        d_q = (
            relative_degree(Q_obj)
            if isinstance(Q_obj, control.TransferFunction)
            else ss_relative_degree(Q_ss)
        )
    except InvalidParameterError as exc:
        raise InvalidParameterError("Q is identically zero: there is no DO to realize") from exc

    comp_tf, comp_spec = (None, None)
    if compensator is not None:
        comp_tf, comp_spec = _lti_or_spec(compensator, "compensator")
    filt_tf = None
    if optional_filter is not None:
        filt_tf, _ = _lti_or_spec(optional_filter, "optional_filter")

    d_comp = relative_degree(comp_tf) if comp_tf is not None else 0
    d_filt = relative_degree(filt_tf) if filt_tf is not None else 0
    if not mtype.biproper:
        if comp_tf is None:
            p, q = compensator_structure(d)
            raise ImproperModelError(
                f"P_n is strictly proper (relative degree {d}, Table 3 row '{mtype.value}'): the DO "
                f"{TABLE3[mtype][0]} needs the compensator C_comp1 of relative degree {d}; pass "
                f"compensator=CompensatorSpec(...) with p={p} complex pair(s) and q={q} real pole(s)"
            )
        if degree_rule == "match" and d_comp != d:
            raise InvalidParameterError(
                f"compensator relative degree {d_comp} does not match the relative degree {d} of P_n "
                "it must cancel (eq. 19); use compensator_structure(d) or degree_rule='proper'"
            )
    total = d_q - d + d_comp + d_filt
    if total < 0:
        raise ImproperModelError(
            f"the DO would be improper (relative degree {total} = {d_q} (Q/(1-Q)) - {d} (inverse) + "
            f"{d_comp} (compensator) + {d_filt} (filter)); raise the compensator degree"
        )

    factors = [inv.inverse] + [f for f in (comp_tf, filt_tf) if f is not None]
    F = _series_proper_tf(factors)
    if relative_degree(F) < 0:
        # Only with degree_rule="proper" and a strictly proper Q: realize Q_shifted * F as a TF.
        whole = _series_proper_tf([control.ss2tf(Q_shift), F])
        C_full = companion_realization(whole)
        notes.append("C_DO realized from the product transfer function (improper inverse part)")
    else:
        F_ss = companion_realization(F)
        C_full = control.series(Q_shift, F_ss)
    C_DO = minimal_realization(C_full, minimal_rtol, tail_rtol=minimal_tail_rtol)
    if C_DO.nstates < C_full.nstates:
        notes.append(f"removed {C_full.nstates - C_DO.nstates} cancelling mode(s)")

    parts = DOParts(Q_shifted=Q_shift, inverse=inv.inverse, compensator=comp_tf, optional_filter=filt_tf)
    F_row = None  # compensator and optional filter of the input row (no re-normalization)
    for f in (comp_tf, filt_tf):
        if f is not None:
            F_row = f if F_row is None else F_row * f
    if relative_degree(F) < 0:
        # the input row alone is improper (as for C_DO above): realize the product
        block = _product_block(Q_shift, P_n, F_row)
    else:
        block = diagonal_balance(control.series(_input_row(P_n, F_row), Q_shift))
    design = tuple(
        (k, float(getattr(q_design_or_Q, k))) for k in ("gamma",) if hasattr(q_design_or_Q, k)
    )
    return DisturbanceObserver(
        name=name,
        C_DO=C_DO,
        block=block,
        Q=Q_ss,
        model_type=mtype,
        minimally_required=TABLE3[mtype][0],
        optional=TABLE3[mtype][1],
        parts=parts,
        order=int(C_DO.nstates),
        q_order=int(Q_shift.nstates),
        inverse=inv,
        compensator_spec=comp_spec,
        notes=tuple(notes),
        design=design,
    )


def realized_fictitious_plant(P_n, compensator=None, *, P_r=None, optional_filter=None):
    """The plant the Q filter really sees once the DO is realized, for ``P_id = P_n * P_r``.

    ``P_eff = P_id * inverse * C_comp1 [* filter] = P_r * (B_us/B_bar) * C_comp1 [* filter]``,
    built from the factors (no numerical pole-zero cancellation).  With an exact inverse and no
    compensator it is ``P_r``, the paper's fictitious plant (Section 2.3).  The Q-loop of the
    realized DO is stable iff ``1 - Q + Q P_eff`` has its zeros in the open left half plane.

    Parameters
    ----------
    P_n : control LTI
        Nominal model.
    compensator, optional_filter : CompensatorSpec or control LTI, optional
    P_r : control LTI, optional
        Residual dynamics (default ``1``).

    Returns
    -------
    control.TransferFunction
    """
    inv = allpass_inverse(P_n)
    out = inv.allpass
    if P_r is not None:
        out = out * as_siso_tf(P_r, "P_r")
    for obj, name in ((compensator, "compensator"), (optional_filter, "optional_filter")):
        if obj is not None:
            out = out * _lti_or_spec(obj, name)[0]
    return out

"""The one margin engine of dostudy: crossings, gain/phase margins and the modulus margin of a loop.

On the Nyquist curve of a SISO open loop ``L(j w)`` (negative feedback, closed loop
``1/(1 + L)``), :func:`loop_margins` finds every gain crossover (``|L| = 1``) and phase
crossover (crossing of the negative real axis), the gain and phase margins, and the modulus
margin ``min_w |1 + L(j w)|`` (the ``r1`` of Kim & Suh 2020, eq. 22; ``sm`` of
:func:`control.stability_margins`).  The unified metric's ``r2`` is built on
:meth:`OpenLoop.peak_magnitude` by :mod:`dostudy.do.metric`.

The curve is evaluated without a fixed coarse grid: a log grid made dense around every pole
and zero (in units of its damping, so a resonance with ``zeta = 0.001`` is resolved), every
crossing refined with ``brentq`` and every extremum with a bounded scalar minimizer.
Frequencies are in [rad/s] throughout.

A discrete open loop ``L(z)`` (sample time ``dt`` [s]) is judged on the unit circle through
the exact bilinear (Cayley) map ``z = (1 + s)/(1 - s)``: the continuous ``L_c(j nu) =
L(e^{j theta})`` with ``theta = 2 atan(nu)`` has the same Nyquist curve, so every margin and
``r1`` is exact, and closed-loop poles inside the unit circle are exactly those in the left
half plane (:func:`bilinear_equivalent`).  The frequencies reported for a discrete loop are
physical, ``w = theta / dt`` in ``[0, pi/dt]`` [rad/s], and its closed-loop poles are given in
the ``z``-plane.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize

from ..errors import IllPosedError, ImaginaryAxisError, ImproperModelError, InvalidParameterError
from ..validation import check_positive
from .convert import time_base
from .discrete import cayley_to_continuous
from .freqresp import FrequencyEvaluator
from .modulus import modulus_margin_exact

__all__ = [
    "OpenLoop",
    "LoopMargins",
    "loop_margins",
    "nyquist_curve",
    "closed_loop_poles",
    "bilinear_equivalent",
    "physical_frequency",
    "bilinear_frequency",
    "physical_margins",
]


class OpenLoop(FrequencyEvaluator):
    """A SISO open loop ``L`` to be judged on its Nyquist curve (negative feedback).

    Adds to :class:`~dostudy.lti.freqresp.FrequencyEvaluator` the cluster of poles at the
    origin (integrators are realized only to about ``sqrt(eps)``), ``L(0)``, the closed-loop
    poles of ``1/(1 + L)`` and the adaptive grid.

    Raises
    ------
    InvalidParameterError
        ``L`` is identically zero.
    ImproperModelError
        ``L`` is improper.
    """

    def __init__(self, L, origin_tol: float = 1e-7) -> None:
        super().__init__(L)
        if self.kind == "zpk":
            if np.all(self.num == 0):
                raise InvalidParameterError("L is identically zero: no Nyquist curve to judge")
            if self.relative_degree < 0:
                raise ImproperModelError(
                    f"L is improper (relative degree {self.relative_degree}); an open loop must be proper"
                )
        elif self.n == 0 and self.D == 0.0:
            raise InvalidParameterError("L is identically zero: no Nyquist curve to judge")
        # roots this close to s = 0 (relative to the largest root) count as at the origin: a
        # double integrator, e.g. of Q/(1-Q) with Q(0) = 1, is only realized to ~sqrt(eps)
        self.scale = float(np.max(np.abs(np.concatenate([self.poles, self.zeros])), initial=0.0))
        self.origin_radius = origin_tol * self.scale
        self.pole_at_origin = np.abs(self.poles) <= self.origin_radius

    def finite_roots(self) -> np.ndarray:
        """Poles and zeros away from the origin cluster."""
        roots = np.concatenate([self.poles, self.zeros])
        return roots[np.abs(roots) > self.origin_radius]

    def dc_value(self) -> complex | None:
        """``L(0)`` if finite (no pole at the origin), else None."""
        if np.any(self.pole_at_origin):
            return None
        return self.dc_gain()

    def closed_loop_poles(self) -> np.ndarray:
        """Poles of ``1/(1 + L)`` [rad/s] (modes hidden in a non-minimal ``L`` included)."""
        if abs(1.0 + self.D) <= 1e-12:
            raise IllPosedError("1 + L(inf) = 0: the feedback loop 1/(1 + L) is not well posed")
        if self.kind == "zpk":
            n = max(len(self.num), len(self.den))
            pad = lambda p: np.concatenate([np.zeros(n - len(p)), p])  # noqa: E731
            return np.roots(pad(self.den) + pad(self.num))
        if self.n == 0:
            return np.array([], dtype=complex)
        A, B, C = self.balanced
        return np.linalg.eigvals(A - B @ C / (1.0 + self.D))

    def check_no_axis_poles(self) -> None:
        """Raise :class:`ImaginaryAxisError` for a pole on the imaginary axis other than ``s = 0``."""
        if self.poles.size:
            mags = np.abs(self.poles)
            on_axis = (np.abs(self.poles.real) <= 1e-12 * np.maximum(1.0, mags)) & ~self.pole_at_origin
            if on_axis.any():
                raise ImaginaryAxisError(
                    f"L has pole(s) on the imaginary axis at {np.round(self.poles[on_axis], 6)} [rad/s]; "
                    "the Nyquist curve is unbounded there: move the pole(s) off the axis"
                )

    def peak_magnitude(self, w: np.ndarray, start: float, xtol: float = 1e-13) -> tuple[float, float]:
        """``(sup |L(j w)|, w*)`` over ``w >= start`` [rad/s], refined between the points of ``w``.

        The limits ``|L(0)|`` (when ``start = 0``) and ``|L(j inf)|`` are included
        (``w* = 0`` or ``inf``); ``(0, inf)`` for an empty range.
        """
        x = np.log(w)
        mask = w > start
        xs = np.concatenate([[math.log(start)] if start > 0 else [], x[mask]])
        mags = np.abs(self(np.exp(xs))) if xs.size else np.array([])
        xr, neg = _refine_extrema(lambda xx: -abs(complex(self(math.exp(xx))[0])), xs, -mags, xtol)
        peak = -neg if xr is not None else 0.0
        w_peak = math.exp(xr) if xr is not None else math.inf
        if abs(self.D) > peak:
            peak, w_peak = abs(self.D), math.inf
        dc = self.dc_value()
        if start == 0.0 and dc is not None and abs(dc) > peak:
            peak, w_peak = abs(dc), 0.0
        return float(peak), float(w_peak)


def closed_loop_poles(L) -> np.ndarray:
    """Poles of ``1/(1 + L)`` [rad/s] (including modes hidden in a non-minimal realization of ``L``).

    Examples
    --------
    >>> import control
    >>> closed_loop_poles(control.tf([2.0], [1.0, 1.0]))
    array([-3.])
    """
    return OpenLoop(L).closed_loop_poles()


def _is_stable(poles: np.ndarray, tol: float) -> bool:
    if poles.size == 0:
        return True
    return bool(np.all(poles.real < -tol * np.maximum(1.0, np.abs(poles))))


# --------------------------------------------------------------------------------------
# adaptive grid
# --------------------------------------------------------------------------------------


def _root_frequencies(roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mags = np.abs(roots)
    keep = mags > 0
    mags = mags[keep]
    zetas = np.abs(roots[keep].real) / mags
    return mags, zetas


def _adaptive_grid(loop: OpenLoop, w_min: float, w_max: float, points_per_decade: int) -> np.ndarray:
    decades = math.log10(w_max / w_min)
    base = np.logspace(math.log10(w_min), math.log10(w_max), max(int(points_per_decade * decades), 16) + 1)
    pieces = [base]
    mags, zetas = _root_frequencies(loop.finite_roots())
    # offsets in units of the damping: exp(+-zeta * g), g from 1e-3 to 30 half-widths
    g = np.concatenate([[0.0], np.geomspace(1e-3, 30.0, 40)])
    for wn, z in zip(mags, zetas, strict=True):
        if z >= 0.7:
            continue
        width = max(z, 1e-12)
        wd = wn * math.sqrt(max(1.0 - z * z, 0.0))
        for centre in (wn, wd):
            pts = centre * np.exp(np.concatenate([-width * g[::-1], width * g[1:]]))
            pieces.append(pts)
    w = np.unique(np.concatenate(pieces))
    w = w[(w >= w_min) & (w <= w_max)]
    return w


def _default_range(loop: OpenLoop) -> tuple[float, float]:
    mags = np.abs(loop.finite_roots())
    if mags.size == 0:
        return 1e-3, 1e3
    return float(mags.min()) / 1e3, float(mags.max()) * 1e3


def _sign_change_roots(f: Callable[[float], float], x: np.ndarray, vals: np.ndarray, xtol: float):
    """Refined roots of ``f`` (in ``x``) at the sign changes of the sampled ``vals``."""
    roots = []
    finite = np.isfinite(vals)
    for i in range(len(x) - 1):
        a, b = vals[i], vals[i + 1]
        if not (finite[i] and finite[i + 1]):
            continue
        if a == 0.0:
            roots.append(x[i])
        elif a * b < 0.0:
            fa, fb = f(x[i]), f(x[i + 1])
            if fa * fb < 0.0:
                eps4 = 4 * np.finfo(float).eps
                roots.append(scipy.optimize.brentq(f, x[i], x[i + 1], xtol=xtol, rtol=eps4))
            else:
                # The batched grid evaluation and the scalar one disagree in sign (both are at
                # round-off level, e.g. Im L near 0 far above every crossover): keep the sampled
                # crossing at the grid point of smaller magnitude instead of failing the search.
                roots.append(x[i] if abs(a) <= abs(b) else x[i + 1])
    if finite[-1] and vals[-1] == 0.0:
        roots.append(x[-1])
    return np.array(sorted(set(roots)))


def _refine_extrema(g: Callable[[float], float], x: np.ndarray, vals: np.ndarray, xtol: float):
    """Local minima of ``g`` on the grid, each refined by a bounded scalar minimization.

    Returns (x*, g(x*)) of the global minimum among the refined candidates.
    """
    n = len(x)
    if n == 0:
        return None, math.inf
    if n < 3:
        i = int(np.argmin(vals))
        return x[i], float(vals[i])
    interior = np.flatnonzero((vals[1:-1] <= vals[:-2]) & (vals[1:-1] <= vals[2:])) + 1
    cands = [(x[0], float(vals[0])), (x[-1], float(vals[-1]))]
    # refine the few best local minima (all of them is costly for very wiggly curves)
    order = interior[np.argsort(vals[interior])][:12]
    for i in order:
        res = scipy.optimize.minimize_scalar(
            g, bounds=(x[i - 1], x[i + 1]), method="bounded", options={"xatol": xtol}
        )
        val = float(res.fun)
        if val <= vals[i]:
            cands.append((float(res.x), val))
        else:
            cands.append((x[i], float(vals[i])))
    best = min(cands, key=lambda c: c[1])
    return best


@dataclass(frozen=True)
class LoopMargins:
    """Classical margins and the modulus margin of an open loop ``L`` (negative feedback).

    Attributes
    ----------
    w_gain_crossings : numpy.ndarray
        Every gain crossover ``|L(j w)| = 1`` [rad/s], ascending.
    crossover_w : float
        The gain crossover where ``|L|`` falls through 1 at the lowest frequency [rad/s]
        (``inf`` if ``|L|`` never falls through 1).
    w_phase_crossings : numpy.ndarray
        Every crossing of the negative real axis [rad/s], ascending.
    gain_margins : numpy.ndarray
        ``1/|L(j w_180)|`` at each phase crossover [-].
    phase_margins_deg : numpy.ndarray
        ``180 - |angle L(j w_c)|`` (angle in ``(-180, 180]``) at each gain crossover [deg]: the
        angular distance of the crossing from ``-1``, in ``[0, 180]``, whether a phase lag or
        a lead would reach it (:func:`control.stability_margins` gives the lead case a minus
        sign; the distance is the robustness a designer reads).
    gm, gm_db : float
        The gain margin closest to 0 dB (the :func:`control.stability_margins` convention;
        ``inf`` if there is no phase crossover) [-], [dB].
    w_gm : float
        Its frequency [rad/s] (nan if none).
    pm_deg : float
        The smallest phase margin [deg] (``inf`` if no gain crossover).
    w_pm : float
        Its frequency [rad/s] (nan if none).
    modulus_margin : float
        ``min_w |1 + L(j w)|`` over ``[0, inf]``, limits included [-] (``r1`` of eq. 22).
    w_modulus : float
        Where it is attained [rad/s] (``0`` or ``inf`` for the limits).
    closed_loop_stable : bool
        All poles of ``1/(1 + L)`` (of the given realization) in the open left half plane.
    closed_loop_poles : numpy.ndarray
        Those poles [rad/s].
    w_range : (float, float)
        Frequency range examined [rad/s] (the limits ``0`` and ``inf`` are added analytically).
    n_evaluations : int
        Number of frequency-response evaluations.
    """

    w_gain_crossings: np.ndarray
    crossover_w: float
    w_phase_crossings: np.ndarray
    gain_margins: np.ndarray
    phase_margins_deg: np.ndarray
    gm: float
    gm_db: float
    w_gm: float
    pm_deg: float
    w_pm: float
    modulus_margin: float
    w_modulus: float
    closed_loop_stable: bool
    closed_loop_poles: np.ndarray
    w_range: tuple[float, float]
    n_evaluations: int


def _check_points_per_decade(points_per_decade) -> int:
    if (
        isinstance(points_per_decade, bool)
        or int(points_per_decade) != points_per_decade
        or points_per_decade < 4
    ):
        raise InvalidParameterError(f"points_per_decade must be an integer >= 4, got {points_per_decade!r}")
    return int(points_per_decade)


def nyquist_curve(
    L,
    *,
    w_min: float | None = None,
    w_max: float | None = None,
    points_per_decade: int = 40,
    origin_tol: float = 1e-7,
) -> tuple[OpenLoop, np.ndarray]:
    """The validated loop and its adaptive grid [rad/s] (shared by the margins and ``r2``)."""
    ppd = _check_points_per_decade(points_per_decade)
    loop = OpenLoop(L, origin_tol=check_positive("origin_tol", origin_tol))
    loop.check_no_axis_poles()
    lo_d, hi_d = _default_range(loop)
    lo = check_positive("w_min", w_min) if w_min is not None else lo_d
    hi = check_positive("w_max", w_max) if w_max is not None else hi_d
    if not lo < hi:
        raise InvalidParameterError(f"need w_min < w_max, got {lo!r} >= {hi!r}")
    loop.w_range = (lo, hi)
    return loop, _adaptive_grid(loop, lo, hi, ppd)


# --------------------------------------------------------------------------------------
# discrete loops: the exact bilinear map to the imaginary axis
# --------------------------------------------------------------------------------------


def bilinear_equivalent(L) -> tuple[control.StateSpace, float]:
    """The continuous loop with the same Nyquist curve as a discrete ``L``, and ``dt``.

    Parameters
    ----------
    L : control LTI
        SISO open loop; continuous (returned as a state space, ``dt = 0``) or discrete with a
        sample time ``dt`` [s].

    Returns
    -------
    (control.StateSpace, float)
        ``L_c`` with ``L_c(j nu) = L(e^{j 2 atan(nu)})`` exactly (``z = (1 + s)/(1 - s)``, so
        ``nu = tan(w dt / 2)``), and ``dt`` [s].

    Raises
    ------
    InvalidParameterError
        Unspecified sample time, or ``L`` has a pole at ``z = -1`` (the Nyquist frequency;
        the map sends it to infinity).

    Examples
    --------
    >>> import control, math
    >>> Lc, dt = bilinear_equivalent(control.tf([0.5], [1.0, -0.5], 0.1))  # 0.5 / (z - 0.5)
    >>> dt, round(abs(complex(control.evalfr(Lc, 1j * math.tan(0.5 * 3.0 * 0.1)))), 9)
    (0.1, 0.92110009)
    """
    dt = time_base(L)
    S = control.ss(L)
    if not dt:
        return S, 0.0
    if S.ninputs != 1 or S.noutputs != 1:
        raise InvalidParameterError(f"L must be SISO, got {S.noutputs}x{S.ninputs}")
    A, B, C, D = (np.asarray(x, dtype=float) for x in (S.A, S.B, S.C, S.D))
    if A.shape[0] == 0:
        return control.ss([], [], [], D), dt
    try:
        Ac, Bc, Cc, Dc = cayley_to_continuous(A, B, C, D, infinity=-1)
    except Exception as exc:  # ModelError: an eigenvalue at z = -1
        raise InvalidParameterError(
            f"L has a pole at z = -1 (the Nyquist frequency {0.5 / dt:.6g} Hz): its Nyquist curve is "
            "unbounded there; move the pole inside the unit circle"
        ) from exc
    return control.ss(Ac, Bc, Cc, Dc), dt


def physical_frequency(nu, dt: float):
    """``w = 2 atan(nu) / dt`` [rad/s]: the frequency of the bilinear axis ``nu`` on the circle.

    ``nu = inf`` gives the Nyquist frequency ``pi / dt``; ``dt = 0`` returns ``nu`` unchanged.
    """
    if not dt:
        return nu
    out = 2.0 * np.arctan(np.asarray(nu, dtype=float)) / dt
    return float(out) if np.ndim(out) == 0 else out


def bilinear_frequency(w, dt: float):
    """The inverse of :func:`physical_frequency`: ``nu = tan(w dt / 2)`` (``w <= pi/dt``)."""
    if w is None:
        return None
    w = check_positive("w", w)
    if w * dt >= math.pi:
        raise InvalidParameterError(
            f"frequency {w:.6g} rad/s is at or above the Nyquist frequency {math.pi / dt:.6g} rad/s"
        )
    return math.tan(0.5 * w * dt)


def _z_poles(s_poles: np.ndarray) -> np.ndarray:
    """``z = (1 + s)/(1 - s)`` of the bilinear poles (``s = 1`` is excluded by the map)."""
    return (1.0 + s_poles) / (1.0 - s_poles)


def physical_margins(m: LoopMargins, dt: float) -> LoopMargins:
    """The margins of :func:`bilinear_equivalent`'s loop read back on the circle (``w`` [rad/s], ``z``)."""
    f = lambda nu: physical_frequency(nu, dt)  # noqa: E731
    return dataclasses.replace(
        m,
        w_gain_crossings=f(m.w_gain_crossings),
        crossover_w=f(m.crossover_w),
        w_phase_crossings=f(m.w_phase_crossings),
        w_gm=f(m.w_gm),
        w_pm=f(m.w_pm),
        w_modulus=f(m.w_modulus),
        closed_loop_poles=_z_poles(m.closed_loop_poles),
        w_range=(f(m.w_range[0]), f(m.w_range[1])),
    )


def loop_margins(
    L,
    *,
    w_min: float | None = None,
    w_max: float | None = None,
    points_per_decade: int = 40,
    stability_tol: float = 1e-10,
    origin_tol: float = 1e-7,
    curve: tuple[OpenLoop, np.ndarray] | None = None,
) -> LoopMargins:
    """Crossovers, gain/phase margins and modulus margin of an open loop ``L``.

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        Proper SISO open loop, negative feedback.  Poles at the origin are allowed; other
        imaginary-axis poles are not.
    w_min, w_max : float, optional
        Frequency range [rad/s]; default three decades beyond the smallest / largest pole or
        zero magnitude.  ``w = 0`` and ``w = inf`` are always included as limits.
    points_per_decade : int
        Density of the base log grid (refinement around poles/zeros comes on top).
    stability_tol : float
        A closed-loop pole counts as stable if ``Re p < -stability_tol * max(1, |p|)``.
    origin_tol : float
        Open-loop poles with ``|p| <= origin_tol * max|root|`` count as integrators at ``s = 0``.
    curve : (OpenLoop, numpy.ndarray), optional
        A curve from :func:`nyquist_curve` to reuse (then ``L`` and the range are ignored;
        continuous loops only).

    A discrete ``L`` is judged on the unit circle (module docstring): the frequencies, the
    range ``w_min``/``w_max`` (below the Nyquist frequency ``pi/dt``) are physical [rad/s], and
    ``closed_loop_poles`` are ``z``-plane poles (``closed_loop_stable``: all inside ``|z| < 1``).

    Returns
    -------
    LoopMargins

    Raises
    ------
    InvalidParameterError
        Bad range, zero loop.
    ImproperModelError
        ``L`` is improper.
    ImaginaryAxisError
        ``L`` has a pole on the imaginary axis other than at the origin.
    IllPosedError
        ``1 + L(inf) = 0``.

    Examples
    --------
    >>> import control
    >>> m = loop_margins(control.tf([4.0], [1.0, 2.0, 1.0]))
    >>> round(m.crossover_w, 4), round(m.pm_deg, 2), m.gm
    (1.7321, 60.0, inf)
    """
    dt = time_base(L) if curve is None else 0.0
    if dt:
        Lc, _ = bilinear_equivalent(L)
        m = loop_margins(
            Lc,
            w_min=bilinear_frequency(w_min, dt),
            w_max=bilinear_frequency(w_max, dt),
            points_per_decade=points_per_decade,
            stability_tol=stability_tol,
            origin_tol=origin_tol,
        )
        return physical_margins(m, dt)
    loop, w = curve if curve is not None else nyquist_curve(
        L, w_min=w_min, w_max=w_max, points_per_decade=points_per_decade, origin_tol=origin_tol
    )
    x = np.log(w)
    h = loop(w)
    xtol = 1e-13

    def H(xx: float) -> complex:
        return complex(loop(math.exp(xx))[0])

    # gain crossovers: log|L| = 0
    with np.errstate(divide="ignore"):
        logmag = np.log(np.abs(h))
    x_c = _sign_change_roots(lambda xx: math.log(abs(H(xx))), x, logmag, xtol)
    w_c = np.exp(x_c)
    # phase crossovers: Im L = 0 with Re L < 0
    x_im = _sign_change_roots(lambda xx: H(xx).imag, x, h.imag, xtol)
    w_im = np.exp(x_im)
    h_im = loop(w_im) if w_im.size else np.array([], dtype=complex)
    neg = h_im.real < 0
    w_180 = w_im[neg]
    h_180 = h_im[neg]

    gain_margins = 1.0 / np.abs(h_180) if w_180.size else np.array([])
    h_c = loop(w_c) if w_c.size else np.array([], dtype=complex)
    phase_margins = 180.0 - np.abs(np.angle(h_c, deg=True)) if w_c.size else np.array([])
    if gain_margins.size:
        i = int(np.argmin(np.abs(np.log(gain_margins))))
        gm, w_gm = float(gain_margins[i]), float(w_180[i])
    else:
        gm, w_gm = math.inf, math.nan
    if phase_margins.size:
        i = int(np.argmin(np.abs(phase_margins)))
        pm, w_pm = float(phase_margins[i]), float(w_c[i])
    else:
        pm, w_pm = math.inf, math.nan
    # the crossover: |L| falls through 1 (slope of log|L| negative just above the root)
    down = [wk for wk in w_c if abs(H(math.log(wk * (1 + 1e-6)))) < 1.0]
    crossover = float(min(down)) if down else math.inf

    # modulus margin: min |1 + L| over [0, inf]
    xr1, r1 = _refine_extrema(lambda xx: abs(1.0 + H(xx)), x, np.abs(1.0 + h), xtol)
    w_r1 = math.exp(xr1)
    limit_inf = abs(1.0 + loop.D)
    if limit_inf < r1:
        r1, w_r1 = limit_inf, math.inf
    dc = loop.dc_value()
    if dc is not None and abs(1.0 + dc) < r1:
        r1, w_r1 = abs(1.0 + dc), 0.0

    poles_cl = loop.closed_loop_poles()
    stable = _is_stable(poles_cl, stability_tol)
    if stable:
        # a grid (even refined) can step over a narrow dip of |1 + L| and then moves with the
        # loop's parameters in steps: r1 = 1 / ||S||_inf of the stable closed loop, by the
        # level-set H-infinity norm, is exact to MODULUS_RTOL and smooth in the parameters
        r1_exact, w_exact = modulus_margin_exact(loop)
        lo, hi = loop.w_range  # a range given by the caller limits the reading
        if r1_exact < r1 and lo <= w_exact <= hi:
            r1, w_r1 = r1_exact, w_exact
    return LoopMargins(
        w_gain_crossings=w_c,
        crossover_w=crossover,
        w_phase_crossings=w_180,
        gain_margins=gain_margins,
        phase_margins_deg=phase_margins,
        gm=gm,
        gm_db=20.0 * math.log10(gm) if math.isfinite(gm) else math.inf,
        w_gm=w_gm,
        pm_deg=pm,
        w_pm=w_pm,
        modulus_margin=float(r1),
        w_modulus=float(w_r1),
        closed_loop_stable=stable,
        closed_loop_poles=poles_cl,
        w_range=loop.w_range,
        n_evaluations=loop.evals,
    )

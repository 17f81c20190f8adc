"""The generalized plant of eq. (12) (the fictitious plant ``P = P_id P_n^-1`` is in :mod:`.fictitious`).

Kim & Suh (2020), Sections 2.2-2.3: the Q filter sees the single plant
``P = P_id P_n^-1`` (eq. 3); with the weights ``W1`` (on the residual disturbance
``w - u_Q``) and ``W2`` (on the DO effort ``u_Q``), eqs. (6)-(11) assemble into the
partitioned plant (12)::

                 +-----------------+
        w  ----->|                 |-----> z1 = W1 (w - u_Q)
                 |     G  (12)     |-----> z2 = -W2 u_Q
      u_Q  ----->|                 |-----> y  = P (w - u_Q) + u_Q
                 +-----------------+

with ``x = [x_p; x_W1; x_W2]``. All realizations built here are minimal and well
scaled: a cascade of first/second-order sections in scaled coordinates (a raw
companion form is badly conditioned on the HDD data).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from ..errors import (
    InvalidParameterError,
    ModelError,
    NotStabilizableError,
    VerificationError,
)
from ..lti.convert import is_discrete, ss_matrices, tf_coefficients
from ..lti.discrete import sample_time
from ..lti.realize import cascade_realization

__all__ = [
    "GeneralizedPlant",
    "common_timebase",
    "generalized_plant",
    "check_stabilizable",
    "check_detectable",
    "PBH_TOL",
]

#: Default relative tolerance of the PBH rank tests.
PBH_TOL = 1e-9


def _mat(x, r, c) -> np.ndarray:
    return np.asarray(x, dtype=float).reshape(r, c)


@dataclass(frozen=True)
class GeneralizedPlant:
    """A partitioned plant ``[z; y] = G [w; u]``, continuous-time or discrete-time.

    Inputs are ordered ``[w (nw), u (nu)]`` and outputs ``[z (nz), y (ny)]``::

        dx/dt = A x + B1 w + B2 u        (discrete time, dt > 0: x[k+1] = A x[k] + B1 w[k] + B2 u[k])
        z     = C1 x + D11 w + D12 u
        y     = C2 x + D21 w + D22 u

    Attributes
    ----------
    sys : control.StateSpace
        The whole plant; its ``dt`` is the plant's time base (``0`` or ``None``: continuous;
        ``dt > 0`` [s] or ``True``, python-control's unspecified sample time: discrete).
    nw, nu, nz, ny : int
        Numbers of exogenous inputs, control inputs, performance outputs and
        measurements (``ncon = nu``, ``nmeas = ny``).
    """

    sys: control.StateSpace
    nw: int
    nu: int
    nz: int
    ny: int

    def __post_init__(self) -> None:
        sys = self.sys
        if not isinstance(sys, control.StateSpace):
            raise ModelError(f"GeneralizedPlant.sys must be a control.StateSpace, got {type(sys).__name__}")
        if is_discrete(sys):
            sample_time(sys)  # discrete: dt > 0 finite, or True (raises ModelError otherwise)
        for name in ("nw", "nu", "nz", "ny"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise InvalidParameterError(f"{name} must be an integer >= 1, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.nw + self.nu != sys.ninputs:
            raise InvalidParameterError(
                f"nw + nu = {self.nw} + {self.nu} must equal the number of inputs {sys.ninputs}"
            )
        if self.nz + self.ny != sys.noutputs:
            raise InvalidParameterError(
                f"nz + ny = {self.nz} + {self.ny} must equal the number of outputs {sys.noutputs}"
            )
        for name in ("A", "B", "C", "D"):
            if not np.all(np.isfinite(np.asarray(getattr(sys, name), dtype=float))):
                raise InvalidParameterError(f"plant matrix {name} contains NaN or inf; give finite matrices")

    @classmethod
    def from_ss(cls, sys: control.StateSpace, nmeas: int, ncon: int) -> GeneralizedPlant:
        """Partition ``sys`` with the last ``ncon`` inputs and last ``nmeas`` outputs as ``u``, ``y``."""
        if not isinstance(sys, control.StateSpace):
            raise ModelError(f"expected a control.StateSpace, got {type(sys).__name__}")
        return cls(sys, sys.ninputs - int(ncon), int(ncon), sys.noutputs - int(nmeas), int(nmeas))

    # --- time base ---------------------------------------------------------------------
    @property
    def dt(self) -> float | bool | None:
        """The time base of ``sys``: ``0`` (or ``None``) continuous, ``> 0`` [s] or ``True`` discrete."""
        return self.sys.dt

    @property
    def is_discrete(self) -> bool:
        """``dt > 0`` or ``dt=True``: stability is in the unit circle, frequencies ``z = e^{j theta}``."""
        return is_discrete(self.sys)

    @property
    def sample_time(self) -> float:
        """Sample time [s] (``1.0`` for ``dt=True``; ``0.0`` for a continuous plant)."""
        return sample_time(self.sys) if self.is_discrete else 0.0

    # --- sizes -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of states."""
        return self.sys.nstates

    @property
    def nmeas(self) -> int:
        return self.ny

    @property
    def ncon(self) -> int:
        return self.nu

    # --- blocks ------------------------------------------------------------------------
    @property
    def A(self) -> np.ndarray:
        return _mat(self.sys.A, self.n, self.n)

    @property
    def B(self) -> np.ndarray:
        return _mat(self.sys.B, self.n, self.nw + self.nu)

    @property
    def C(self) -> np.ndarray:
        return _mat(self.sys.C, self.nz + self.ny, self.n)

    @property
    def D(self) -> np.ndarray:
        return _mat(self.sys.D, self.nz + self.ny, self.nw + self.nu)

    @property
    def B1(self) -> np.ndarray:
        return self.B[:, : self.nw]

    @property
    def B2(self) -> np.ndarray:
        return self.B[:, self.nw :]

    @property
    def C1(self) -> np.ndarray:
        return self.C[: self.nz, :]

    @property
    def C2(self) -> np.ndarray:
        return self.C[self.nz :, :]

    @property
    def D11(self) -> np.ndarray:
        return self.D[: self.nz, : self.nw]

    @property
    def D12(self) -> np.ndarray:
        return self.D[: self.nz, self.nw :]

    @property
    def D21(self) -> np.ndarray:
        return self.D[self.nz :, : self.nw]

    @property
    def D22(self) -> np.ndarray:
        return self.D[self.nz :, self.nw :]

    def lft(self, K: control.StateSpace, *, cond_limit: float = 1e12) -> control.StateSpace:
        """Closed loop ``w -> z`` with ``u = K y`` (the lower LFT, ``D22`` included).

        The formulas are the same in discrete time; the closed loop keeps the plant's ``dt``.

        Parameters
        ----------
        K : control.StateSpace
            Controller with ``ny`` inputs and ``nu`` outputs; with states, on the plant's time base
            (a static ``K`` fits both).
        cond_limit : float
            ``I - D_K D22`` with a larger condition number counts as singular.

        Raises
        ------
        VerificationError
            The loop is not well posed (``I - D_K D22`` singular).
        InvalidParameterError
            Wrong sizes, or a dynamic ``K`` on another time base than the plant.

        Examples
        --------
        >>> import control
        >>> G = GeneralizedPlant(control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]]),
        ...                      nw=1, nu=1, nz=1, ny=1)
        >>> G.lft(control.ss([], [], [], [[-1.0]])).A
        array([[-2.]])
        """
        A, B1, B2 = self.A, self.B1, self.B2
        C1, C2 = self.C1, self.C2
        D11, D12, D21, D22 = self.D11, self.D12, self.D21, self.D22
        if K.ninputs != self.ny or K.noutputs != self.nu:
            raise InvalidParameterError(
                f"K must have {self.ny} input(s) and {self.nu} output(s), got {K.ninputs} and {K.noutputs}"
            )
        if K.nstates and not _same_timebase(self.sys.dt, K.dt):
            raise InvalidParameterError(
                f"K has dt={K.dt!r} but the plant has dt={self.sys.dt!r}: a controller with states must "
                "be on the plant's time base"
            )
        Ak, Bk, Ck, Dk = ss_matrices(K)
        M = np.eye(self.nu) - Dk @ D22
        if np.linalg.cond(M) > cond_limit:
            raise VerificationError(
                "the loop u = K y is not well posed: I - D_K D22 is singular; "
                "change the controller feedthrough"
            )
        R = np.linalg.solve(M, np.eye(self.nu))
        S = np.eye(self.ny) + D22 @ R @ Dk
        Acl = np.block([[A + B2 @ R @ Dk @ C2, B2 @ R @ Ck], [Bk @ S @ C2, Ak + Bk @ D22 @ R @ Ck]])
        Bcl = np.vstack([B1 + B2 @ R @ Dk @ D21, Bk @ S @ D21])
        Ccl = np.hstack([C1 + D12 @ R @ Dk @ C2, D12 @ R @ Ck])
        Dcl = D11 + D12 @ R @ Dk @ D21
        if self.is_discrete:
            return control.ss(Acl, Bcl, Ccl, Dcl, self.sys.dt)
        return control.ss(Acl, Bcl, Ccl, Dcl)

    def check_assumptions(self, tol: float = PBH_TOL) -> None:
        """Raise :class:`NotStabilizableError` unless ``(A, B2)`` is stabilizable and
        ``(C2, A)`` detectable (PBH tests, see :func:`check_stabilizable`; for a discrete plant
        the modes tested are those with ``|z| >= 1``)."""
        check_stabilizable(self.A, self.B2, tol=tol, discrete=self.is_discrete)
        check_detectable(self.C2, self.A, tol=tol, discrete=self.is_discrete)


def _continuous_dt(dt) -> bool:
    return dt is None or dt is False or (dt is not True and dt == 0)


def _same_timebase(dt1, dt2) -> bool:
    """Both continuous, or both discrete with the same sample time (``None``: unspecified, fits both)."""
    if dt1 is None or dt2 is None:
        return True
    if _continuous_dt(dt1) or _continuous_dt(dt2):
        return _continuous_dt(dt1) and _continuous_dt(dt2)
    if dt1 is True or dt2 is True:
        return dt1 is True and dt2 is True
    return float(dt1) == float(dt2)


# --------------------------------------------------------------------------------------
# PBH tests
# --------------------------------------------------------------------------------------
def _pbh(A: np.ndarray, M: np.ndarray, tol: float, what: str, fix: str, discrete: bool = False) -> None:
    n = A.shape[0]
    if n == 0:
        return
    if not (0.0 < tol < 1.0):
        raise InvalidParameterError(f"PBH tolerance must be in (0, 1), got {tol!r}")
    scale = max(1.0, np.linalg.norm(np.hstack([A, M]), 2))
    region = "|z| >= 1" if discrete else "Re >= 0"
    for lam in np.linalg.eigvals(A):
        if discrete and abs(lam) < 1.0 - tol:
            continue  # stable mode (inside the unit circle): no condition
        if not discrete and lam.real < -tol * max(1.0, abs(lam)):
            continue  # stable mode: no condition
        W = np.hstack([A - lam * np.eye(n), M])
        smin = np.linalg.svd(W, compute_uv=False)[-1] if W.shape[0] <= W.shape[1] else 0.0
        if smin <= tol * scale:
            raise NotStabilizableError(
                f"{what}: the mode at eigenvalue {lam:.6g} ({region}) is {fix} "
                f"(PBH: smallest singular value {smin:.3g} <= {tol:.1e} x {scale:.3g}); no stabilizing "
                "controller exists. Check that unstable poles of P_n are not cancelled in P_id P_n^-1, "
                "or use stable weights."
            )


def check_stabilizable(A, B, *, tol: float = PBH_TOL, discrete: bool = False) -> None:
    """PBH test: ``rank [A - lam I, B] = n`` for every eigenvalue ``lam`` of ``A`` with ``Re lam >= 0``
    (``discrete=True``: with ``|lam| >= 1``).

    Raises
    ------
    NotStabilizableError
        With the offending eigenvalue [rad/s] (discrete: in the z-plane).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    _pbh(A, B, tol, "(A, B2) is not stabilizable", "uncontrollable from u", discrete)


def check_detectable(C, A, *, tol: float = PBH_TOL, discrete: bool = False) -> None:
    """PBH test: ``rank [A - lam I; C] = n`` for every eigenvalue with ``Re lam >= 0``
    (``discrete=True``: with ``|lam| >= 1``).

    Raises
    ------
    NotStabilizableError
        With the offending eigenvalue [rad/s] (discrete: in the z-plane).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    _pbh(A.T, C.T, tol, "(C2, A) is not detectable", "unobservable from y", discrete)


def _siso_mats(sys, name):
    r = cascade_realization(sys, name)
    n = r.nstates
    return _mat(r.A, n, n), _mat(r.B, n, 1), _mat(r.C, 1, n), _mat(r.D, 1, 1)


def _is_static(sys) -> bool:
    if isinstance(sys, (int, float, np.floating, np.integer)):
        return True
    if isinstance(sys, control.StateSpace):
        return sys.nstates == 0
    if isinstance(sys, control.TransferFunction) and sys.ninputs == 1 and sys.noutputs == 1:
        _num, den = tf_coefficients(sys)
        return len(den) <= 1
    return False


def common_timebase(models) -> float | bool | None:
    """The one discrete ``dt`` of ``models`` (``(name, model)`` pairs), or ``None`` if continuous.

    Static gains (numbers, models without states) fit any time base. Every other model must be
    continuous, or discrete with the same ``dt`` (``True`` matches only ``True``; ``dt=None``,
    python-control's unspecified time base, fits any).

    Raises
    ------
    InvalidParameterError
        Two models with dynamics on different time bases (both are named).
    """
    lti = [(nm, m) for nm, m in models if isinstance(m, (control.StateSpace, control.TransferFunction))]
    dyn = [(nm, m.dt) for nm, m in lti if m.dt is not None and not _is_static(m)]
    for (n1, d1), (n2, d2) in zip(dyn, dyn[1:], strict=False):
        if not _same_timebase(d1, d2):
            raise InvalidParameterError(
                f"{n1} has dt={d1!r} but {n2} has dt={d2!r}: every model of eq. (12) must be on the same "
                "time base; discretize the weights at the plant's sample time (e.g. "
                "control.sample_system(W, dt, method='tustin', prewarp_frequency=...))"
            )
    if dyn:
        return None if _continuous_dt(dyn[0][1]) else dyn[0][1]
    static_dt = [m.dt for _nm, m in lti if not _continuous_dt(m.dt)]
    return static_dt[0] if static_dt else None


def _siso_mats_any(sys, name):
    """``(A, B, C, D)`` of a SISO model, continuous or discrete (or of a static gain).

    Continuous models go to :func:`_siso_mats` unchanged. Discrete ones: a StateSpace is used
    as given; a transfer function ``N(z)/D(z)`` is realized by
    :func:`~dostudy.lti.realize.cascade_realization` as the same rational function (a
    realization is algebraic: it does not depend on whether the variable is ``s`` or ``z``).
    """
    if isinstance(sys, control.StateSpace) and is_discrete(sys):
        sys = control.ss(sys.A, sys.B, sys.C, sys.D)  # same matrices; the time base is the plant's
    elif isinstance(sys, control.TransferFunction) and is_discrete(sys):
        sys = control.tf(sys.num, sys.den)
    return _siso_mats(sys, name)


def generalized_plant(P, W1, W2, *, Wn=None) -> GeneralizedPlant:
    """The generalized plant of eq. (12) for the fictitious plant ``P`` and weights ``W1``, ``W2``.

    With ``x = [x_p; x_W1; x_W2]`` (eqs. 6-11)::

        A   = diag(A_p, A_W1, A_W2)
        B1  = [ B_p ; B_W1 ; 0 ]            B2  = [ -B_p ; -B_W1 ; -B_W2 ]
        C1  = [ 0  C_W1  0 ; 0  0  C_W2 ]   D11 = [ D_W1 ; 0 ]      D12 = [ -D_W1 ; -D_W2 ]
        C2  = [ C_p  0  0 ]                 D21 = D_p               D22 = 1 - D_p

    Discrete time: the same formulas for a discrete-time ``P`` and weights (``dt > 0`` or
    ``True``), e.g. a ZOH model of ``P`` and Tustin weights; the result has their ``dt``.

    Parameters
    ----------
    P : control.TransferFunction or control.StateSpace
        Proper SISO fictitious plant ``P_id P_n^-1`` (a StateSpace is used as given).
        Continuous-time, or discrete-time with the weights on the same ``dt``.
    W1, W2 : control.TransferFunction or control.StateSpace or float
        Proper SISO weights of any order (0 = static gain; a static gain fits any time base).
    Wn : control.TransferFunction or control.StateSpace or float, optional
        Sensor-noise weight (an extension, not in the paper): a second exogenous input ``n``
        enters the measurement as ``y = P (w - u_Q) + u_Q + Wn n``.  The paper's problem has
        ``D21 = D_p`` (zero for the strictly proper HDD ``P``), so nothing in eq. (12) bounds
        ``Q`` where ``P`` is small: at high frequency ``E -> 1`` and ``U -> 0`` whatever ``Q``
        does, and near ``gamma_opt`` the synthesis returns ``Q(inf) != 0`` with poles at GHz.
        With ``Wn`` the map ``n -> z2 = -W2 Q/(1 - Q + Q P) Wn`` bounds ``Q`` there, and
        ``D21 = [D_p, Wn(inf)]`` makes the problem regular.  Default ``None``: eq. (12).

    Returns
    -------
    GeneralizedPlant
        ``sys`` has inputs ``['w', 'u_Q']`` (``['w', 'n', 'u_Q']`` with ``Wn``), outputs
        ``['z1', 'z2', 'y']``, ``nu = ny = 1``, ``nz = 2``, ``nw = 1`` (2 with ``Wn``).

    Raises
    ------
    NotSISOError, ImproperModelError, InvalidParameterError
        A model is not SISO, improper, or contains NaN/inf.
    InvalidParameterError
        Models with dynamics on different time bases (continuous and discrete, or two sample
        times): the message names both.

    Examples
    --------
    >>> from dostudy.models import hdd_models, table2_weights
    >>> from dostudy.synthesis import fictitious_plant, generalized_plant
    >>> m = hdd_models()
    >>> W1, W2 = table2_weights()
    >>> G = generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2)
    >>> G.sys.nstates, G.sys.input_labels, G.sys.output_labels  # O(P) + O(W1) + O(W2) states
    (6, ['w', 'u_Q'], ['z1', 'z2', 'y'])
    """
    dt = common_timebase((("P", P), ("W1", W1), ("W2", W2), ("Wn", Wn)))
    # discrete time: the same formulas (eqs. 6-12 hold for z as for s), on the models' own dt
    mats = _siso_mats_any
    tb = {} if dt is None else {"dt": dt}
    Ap, Bp, Cp, Dp = mats(P, "P")
    A1, B1w, C1w, D1w = mats(W1, "W1")
    A2, B2w, C2w, D2w = mats(W2, "W2")
    npn, n1, n2 = Ap.shape[0], A1.shape[0], A2.shape[0]
    n = npn + n1 + n2
    A = scipy.linalg.block_diag(Ap, A1, A2) if n else np.zeros((0, 0))
    Bw = np.vstack([Bp, B1w, np.zeros((n2, 1))])
    Bu = np.vstack([-Bp, -B1w, -B2w])
    Cz = np.vstack(
        [
            np.hstack([np.zeros((1, npn)), C1w, np.zeros((1, n2))]),
            np.hstack([np.zeros((1, npn)), np.zeros((1, n1)), C2w]),
        ]
    )
    Cy = np.hstack([Cp, np.zeros((1, n1 + n2))])
    D11 = np.vstack([D1w, [[0.0]]])
    D12 = np.vstack([-D1w, -D2w])
    D21 = Dp
    D22 = 1.0 - Dp
    Bm = np.hstack([Bw, Bu])
    Cm = np.vstack([Cz, Cy])
    Dm = np.block([[D11, D12], [D21, D22]])
    states = [f"xp[{i}]" for i in range(npn)] + [f"xW1[{i}]" for i in range(n1)]
    states += [f"xW2[{i}]" for i in range(n2)]
    if Wn is None:
        sys = control.ss(
            A, Bm, Cm, Dm, inputs=["w", "u_Q"], outputs=["z1", "z2", "y"], states=states, name="eq12", **tb
        )
        return GeneralizedPlant(sys, nw=1, nu=1, nz=2, ny=1)
    # the noise input n goes through the states of Wn into y only (column between w and u_Q)
    An, Bn, Cn, Dn = mats(Wn, "Wn")
    nn = An.shape[0]
    A = scipy.linalg.block_diag(A, An) if n + nn else np.zeros((0, 0))
    Bm = np.block([[Bw, np.zeros((n, 1)), Bu], [np.zeros((nn, 1)), Bn, np.zeros((nn, 1))]])
    Cm = np.block([[Cz, np.zeros((2, nn))], [Cy, Cn]])
    Dm = np.block([[D11, np.zeros((2, 1)), D12], [D21, Dn, np.array([[D22.item()]])]])
    states += [f"xWn[{i}]" for i in range(nn)]
    sys = control.ss(
        A, Bm, Cm, Dm, inputs=["w", "n", "u_Q"], outputs=["z1", "z2", "y"], states=states, name="eq12_noise",
        **tb,
    )
    return GeneralizedPlant(sys, nw=2, nu=1, nz=2, ny=1)


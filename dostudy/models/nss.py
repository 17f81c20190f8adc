"""The NSS / IEEJ HDD benchmark plants (track following, parameter versions 2 and 1).

The benchmark (``macs-lab/NSS-HDD-Benchmark``, files ``hdd_plantparam_v2.m`` / ``_v1.m``,
``SetPlantModel.m``, ``make_plant.m``) models the actuator as a parallel sum of 2-state
mechanical modes ``g_i / (s^2 + 2 zeta_i w_i s + w_i^2)``, ``w_i = 2 pi Fn_i``, scaled by
``Kp = Kf / (m Tp)`` so that the input is the coil current [A] and the output the head position
in tracks [track]. Every plant carries an input delay ``Td``; here the models are returned
*without* it (continuous time) and the delay is a separate field, to be handled by the caller.

The parameters live in the shipped files ``data/nss_hdd_v2.toml`` and ``data/nss_hdd_v1.toml``.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from ..errors import InvalidParameterError
from ..validation import check_finite, check_positive
from .params import PACKAGE_DATA

__all__ = [
    "NSSParameters",
    "NSSPlants",
    "load_nss_parameters",
    "nss_plants",
    "nss_mode_plant",
    "nss_loop_gains",
]

_FILES = {1: "nss_hdd_v1.toml", 2: "nss_hdd_v2.toml"}
#: The only ``pert_idx`` ordering of the benchmark files: every combination, ``c`` fastest.
_PERT_ORDER = "product, c fastest"


def _array(name: str, value, *, ndim: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be an array of numbers: {exc}") from exc
    if arr.ndim != ndim or arr.size == 0:
        raise InvalidParameterError(f"{name} must be a non-empty {ndim}-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite, got {value!r}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class NSSParameters:
    """Plant parameters of one version of the NSS HDD benchmark (frozen, validated).

    Attributes
    ----------
    version : int
        Parameter version (1 or 2).
    mass : float
        Equivalent mass ``m`` [kg].
    track_pitch : float
        ``Tp`` [m]; the output unit is one track.
    force_constant : float
        ``Kf`` [N/A].
    loop_gain_variation : numpy.ndarray
        ``DeltaKp`` [-] (``[0, 0.1, -0.1]``).
    rpm : float
        Spindle speed [rev/min].
    sectors : int
        Servo sectors per revolution.
    sample_time : float
        PES sampling period ``Ts = 60 / rpm / sectors`` [s].
    input_sample_time : float
        Plant-input period ``Tu`` [s].
    input_delay : float
        ``Td`` [s].
    frequency_hz, damping, gain : numpy.ndarray
        Nominal modes ``Fn0`` [Hz], ``zeta0`` [-], ``g0`` [-] (mode 1 is the rigid-body-like 90 Hz mode).
    frequency_pct, damping_pct, gain_pct : numpy.ndarray
        Perturbation tables ``DeltaFn``, ``DeltaZeta``, ``DeltaGain`` [%], one row per level,
        one column per mode; row 1 is the nominal (all zeros).
    """

    version: int
    mass: float
    track_pitch: float
    force_constant: float
    loop_gain_variation: np.ndarray
    rpm: float
    sectors: int
    sample_time: float
    input_sample_time: float
    input_delay: float
    frequency_hz: np.ndarray
    damping: np.ndarray
    gain: np.ndarray
    frequency_pct: np.ndarray
    damping_pct: np.ndarray
    gain_pct: np.ndarray

    def __post_init__(self) -> None:
        set_ = lambda nm, v: object.__setattr__(self, nm, v)  # noqa: E731
        if self.version not in _FILES:
            raise InvalidParameterError(f"version must be 1 or 2, got {self.version!r}")
        for nm in ("mass", "track_pitch", "force_constant", "rpm", "sample_time", "input_sample_time"):
            set_(nm, check_positive(nm, getattr(self, nm)))
        td = check_finite("input_delay", self.input_delay)
        if td < 0:
            raise InvalidParameterError(f"input_delay must be >= 0 [s], got {td!r}")
        set_("input_delay", td)
        if isinstance(self.sectors, bool) or int(self.sectors) != self.sectors or self.sectors < 1:
            raise InvalidParameterError(f"sectors must be an integer >= 1, got {self.sectors!r}")
        set_("sectors", int(self.sectors))
        ts = 60.0 / self.rpm / self.sectors
        if not math.isclose(self.sample_time, ts, rel_tol=1e-9):
            raise InvalidParameterError(
                f"sample_time = {self.sample_time!r} s does not equal 60 / rpm / sectors = {ts!r} s; "
                "correct sample_time, rpm or sectors")
        set_("loop_gain_variation", _array("loop_gain_variation", self.loop_gain_variation, ndim=1))
        for nm in ("frequency_hz", "damping", "gain"):
            set_(nm, _array(nm, getattr(self, nm), ndim=1))
        nm_modes = self.frequency_hz.size
        if self.damping.size != nm_modes or self.gain.size != nm_modes:
            raise InvalidParameterError(
                f"frequency_hz, damping and gain must have one entry per mode, got sizes "
                f"{nm_modes}, {self.damping.size}, {self.gain.size}")
        if np.any(self.frequency_hz <= 0):
            raise InvalidParameterError(f"frequency_hz must be > 0 [Hz], got {self.frequency_hz.tolist()}")
        if np.any(self.damping <= 0) or np.any(self.damping >= 1):
            raise InvalidParameterError(
                f"damping must lie in (0, 1) for every mode, got {self.damping.tolist()}")
        for nm in ("frequency_pct", "damping_pct", "gain_pct"):
            tab = _array(nm, getattr(self, nm), ndim=2)
            if tab.shape[1] != nm_modes:
                raise InvalidParameterError(
                    f"{nm} must have one column per mode ({nm_modes}), got shape {tab.shape}")
            if np.any(tab[0] != 0):
                raise InvalidParameterError(
                    f"row 1 of {nm} must be the nominal (all zeros), got {tab[0].tolist()}")
            set_(nm, tab)
        if np.any(self.frequency_pct <= -100) or np.any(self.damping_pct <= -100):
            raise InvalidParameterError("frequency_pct and damping_pct must stay above -100 % "
                                        "(a mode frequency and damping stay positive)")

    @property
    def n_modes(self) -> int:
        """Number of mechanical modes."""
        return int(self.frequency_hz.size)

    @property
    def plant_gain(self) -> float:
        """``Kp = Kf / (m Tp)`` [track/(s^2 A)]."""
        return self.force_constant / (self.mass * self.track_pitch)

    @property
    def pert_idx(self) -> tuple[tuple[int, int, int], ...]:
        """The 1-based rows ``(a, b, c)`` of the perturbed models, in the benchmark's order
        (every combination of the table rows, ``c`` fastest, then ``b``, then ``a``)."""
        na, nb, nc = (t.shape[0] for t in (self.frequency_pct, self.damping_pct, self.gain_pct))
        return tuple(itertools.product(range(1, na + 1), range(1, nb + 1), range(1, nc + 1)))

    def modes(self, a: int = 1, b: int = 1, c: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Fn [Hz], zeta, g)`` of the perturbation row ``(a, b, c)`` (1-based)."""
        tabs = (self.frequency_pct, self.damping_pct, self.gain_pct)
        for nm, k, t in zip("abc", (a, b, c), tabs, strict=True):
            if isinstance(k, bool) or int(k) != k or not 1 <= k <= t.shape[0]:
                raise InvalidParameterError(f"{nm} must be an integer in 1..{t.shape[0]}, got {k!r}")
        return (self.frequency_hz * (1 + self.frequency_pct[a - 1] / 100),
                self.damping * (1 + self.damping_pct[b - 1] / 100),
                self.gain * (1 + self.gain_pct[c - 1] / 100))


def load_nss_parameters(version: int = 2, path: str | Path | None = None) -> NSSParameters:
    """Read the NSS HDD benchmark parameters from the shipped TOML file (or ``path``).

    Parameters
    ----------
    version : {2, 1}
        Parameter version (file ``nss_hdd_v2.toml`` or ``nss_hdd_v1.toml``).
    path : str or Path, optional
        Another file with the same layout; its ``version`` key must equal ``version``.

    Raises
    ------
    InvalidParameterError
        Unknown version, missing/unreadable file, missing table or key (named in the message), or
        a value out of range.

    Examples
    --------
    >>> p = load_nss_parameters(2)
    >>> p.force_constant, len(p.pert_idx), p.input_delay
    (1.0, 18, 1e-05)
    """
    if version not in _FILES:
        raise InvalidParameterError(f"version must be 1 or 2, got {version!r}")
    source = Path(path) if path is not None else PACKAGE_DATA / _FILES[version]
    name = str(source)
    try:
        with source.open("rb") as fh:
            raw = tomllib.load(fh)
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"parameter file {name!r} not found: give an existing TOML path") from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError(f"parameter file {name!r} is not valid TOML: {exc}") from exc
    layout = {
        "physical": ("mass", "track_pitch", "force_constant", "loop_gain_variation"),
        "timing": ("rpm", "sectors", "sample_time", "input_sample_time", "input_delay"),
        "modes": ("frequency_hz", "damping", "gain"),
        "perturbation": ("frequency_pct", "damping_pct", "gain_pct", "pert_idx_order"),
    }
    kw: dict = {}
    for table, keys in layout.items():
        sec = raw.get(table)
        if not isinstance(sec, dict):
            raise InvalidParameterError(
                f"{name} has no [{table}] table; see data/{_FILES[version]} for the layout")
        for key in keys:
            if key not in sec:
                raise InvalidParameterError(
                    f"{name}: [{table}] has no key {key!r}; add it (see data/{_FILES[version]})")
            kw[key] = sec[key]
    if raw.get("version") != version:
        raise InvalidParameterError(
            f"{name}: version = {raw.get('version')!r} but version {version} was requested; "
            "load it with its own version number")
    order = kw.pop("pert_idx_order")
    if order != _PERT_ORDER:
        raise InvalidParameterError(
            f"{name}: [perturbation] pert_idx_order = {order!r} is not supported; use {_PERT_ORDER!r}")
    try:
        return NSSParameters(version=version, **kw)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{name}: {exc}") from exc


def nss_mode_plant(params: NSSParameters, frequency_hz, damping, gain) -> control.StateSpace:
    """``Kp sum_i g_i / (s^2 + 2 zeta_i w_i s + w_i^2)`` as a parallel sum of 2-state blocks.

    Each block has the states (position, velocity) of ``x'' + 2 zeta w x' + w^2 x = g a``;
    ``Kp = Kf / (m Tp)`` scales the input to [A] and the output to [track]. No delay.

    Parameters
    ----------
    params : NSSParameters
    frequency_hz, damping, gain : array_like
        Modal frequencies [Hz], damping ratios [-] and gains [-].

    Returns
    -------
    control.StateSpace
        Continuous time, input [A], output [track], ``2 len(frequency_hz)`` states.
    """
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    z = np.atleast_1d(np.asarray(damping, dtype=float))
    g = np.atleast_1d(np.asarray(gain, dtype=float))
    k = f.size
    A = np.zeros((2 * k, 2 * k))
    B = np.zeros((2 * k, 1))
    C = np.zeros((1, 2 * k))
    for i, (fi, zi, gi) in enumerate(zip(f, z, g, strict=True)):
        w = 2 * math.pi * fi
        A[2 * i: 2 * i + 2, 2 * i: 2 * i + 2] = [[0.0, 1.0], [-w * w, -2 * zi * w]]
        B[2 * i + 1, 0] = gi * params.plant_gain
        C[0, 2 * i] = 1.0
    return control.ss(A, B, C, np.zeros((1, 1)))


@dataclass(frozen=True)
class NSSPlants:
    """The plants of one version of the NSS HDD benchmark (all without the input delay).

    Attributes
    ----------
    P_n : control.StateSpace
        Nominal model: mode 1 only (90 Hz) [track/A].
    P_f : control.StateSpace
        Full-order nominal model: every mode, row 1 of each table [track/A].
    P_pert : tuple of control.StateSpace
        The perturbed models in ``pert_idx`` order (18 for v2, 10 for v1); ``P_pert[0]`` is ``P_f``.
    pert_idx : tuple of (int, int, int)
        The 1-based table rows ``(a, b, c)`` of each perturbed model.
    input_delay : float
        ``Td`` [s] of every plant (not included in the models above).
    params : NSSParameters
    """

    P_n: control.StateSpace
    P_f: control.StateSpace
    P_pert: tuple[control.StateSpace, ...]
    pert_idx: tuple[tuple[int, int, int], ...]
    input_delay: float
    params: NSSParameters


def nss_plants(version: int = 2, params: NSSParameters | None = None) -> NSSPlants:
    """Build ``P_n``, ``P_f`` and the perturbed plants of the NSS HDD benchmark.

    Parameters
    ----------
    version : {2, 1}
        Parameter version (ignored when ``params`` is given).
    params : NSSParameters, optional
        Defaults to the shipped file of ``version``.

    Returns
    -------
    NSSPlants

    Examples
    --------
    >>> pl = nss_plants(2)
    >>> pl.P_n.nstates, pl.P_f.nstates, len(pl.P_pert), pl.input_delay
    (2, 14, 18, 1e-05)
    """
    p = params if params is not None else load_nss_parameters(version)
    f0, z0, g0 = p.modes()
    P_n = nss_mode_plant(p, f0[:1], z0[:1], g0[:1])
    pert = tuple(nss_mode_plant(p, *p.modes(a, b, c)) for a, b, c in p.pert_idx)
    return NSSPlants(P_n=P_n, P_f=pert[0], P_pert=pert, pert_idx=p.pert_idx, input_delay=p.input_delay,
                     params=p)


def nss_loop_gains(params: NSSParameters | None = None) -> tuple[float, ...]:
    """The loop-gain factors ``1 + DeltaKp`` of the evaluation: ``(1.0, 1.1, 0.9)`` [-]."""
    p = params if params is not None else load_nss_parameters(2)
    return tuple(float(1.0 + d) for d in p.loop_gain_variation)

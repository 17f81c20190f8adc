"""The four disturbances of the NSS / IEEJ HDD benchmark (``data/nss_hdd_benchmark.md`` sec. 4).

* **Force** [A]: white, sampled at the plant-input period ``Tu = Ts/2``, added to the control
  current before the loop-gain block; per-sample sigma ``1e-4 sqrt(Ts/Tu)`` (the benchmark's
  ``whitenoise(N, Tu)`` times ``1e-4 sqrt(2 Ts)``).
* **Sensor noise** [track]: white at ``Ts``, sigma 0.015 track per sample, added to the PES.
* **Flutter** [track]: nine *parallel* resonances
  ``H_i(s) = a_i 2 zeta_i w_i^2 / (s^2 + 2 zeta_i w_i s + w_i^2)``, ``a_i = A_i sqrt(2 Ts)``,
  each driven by its own unit-one-sided-PSD white sequence ``randn / sqrt(2 Ts)`` at
  ``Ty = Ts``, summed and added to the PES.  MATLAB's ``lsim`` of the continuous filters is
  read as the exact zero-order-hold discretization at ``Ts`` (``data/nss_hdd_benchmark.md`` sec. 9.2:
  ``lsim`` may pick ZOH or FOH by itself; ZOH is the natural reading of a sampled white
  input).  The drive of filter ``i`` is then simply ``A_i randn``.
* **RRO** [track]: three harmonics of the 120 Hz rotation with uniform random phases plus the
  measured written-in sequence, one revolution of 220 samples repeated.

Random streams: every generator takes its seed as a named parameter, defaulting to the
benchmark's 1 (force), 2 (sensor), 3 (flutter), 4 (RRO), and draws from
:func:`numpy.random.default_rng`.  MATLAB's legacy ``randn('state', s)`` / ``rand('state', s)``
streams cannot be reproduced in numpy, and the benchmark's stored realizations
(``mainDistData.mat``) are missing from its repository, so the realizations here are
statistically equivalent, not sample-identical, to the MATLAB ones (``data/nss_hdd_benchmark.md`` sec. 9.1).

The parameters live in the shipped ``data/nss_hdd_disturbances.toml`` and
``data/nss_hdd_rro.txt``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np
from scipy import signal

from ...errors import InvalidParameterError
from ...lti.sampling import zoh_with_delay
from ...models.nss import NSSParameters, load_nss_parameters
from ...models.params import PACKAGE_DATA
from ...validation import check_int, check_positive

__all__ = [
    "DisturbanceParameters",
    "Disturbances",
    "load_disturbance_parameters",
    "load_rro_sequence",
    "read_data_toml",
    "flutter_filters",
    "force_disturbance",
    "sensor_noise",
    "flutter_disturbance",
    "rro_revolution",
    "generate_disturbances",
]

DISTURBANCE_FILE = "nss_hdd_disturbances.toml"


def read_data_toml(path: str | Path | None, default: str) -> tuple[dict, str]:
    """``(contents, name)`` of a TOML file: ``path`` or the shipped package file ``default``.

    Raises
    ------
    InvalidParameterError
        Missing or invalid file (the message names it).
    """
    source = Path(path) if path is not None else PACKAGE_DATA / default
    name = str(source)
    try:
        with source.open("rb") as fh:
            return tomllib.load(fh), name
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"data file {name!r} not found: give an existing TOML path") from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError(f"data file {name!r} is not valid TOML: {exc}") from exc


def _vector(name: str, value, size: int | None = None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a list of numbers: {exc}") from exc
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be a non-empty 1-D list of finite numbers, got {value!r}")
    if size is not None and arr.size != size:
        raise InvalidParameterError(
            f"{name} must have {size} entries (one per mode/harmonic), got {arr.size}")
    arr.flags.writeable = False
    return arr


def _seed(name: str, value) -> int:
    s = check_int(name, value)
    if s < 0:
        raise InvalidParameterError(f"{name} must be a non-negative integer seed, got {s}")
    return s


@dataclass(frozen=True, eq=False)
class DisturbanceParameters:
    """Disturbance models of the benchmark (``data/nss_hdd_benchmark.md`` sec. 4; frozen, validated).

    Attributes
    ----------
    revolutions : int
        Simulated revolutions (``num_sim_revolution``, 1000).
    seeds : dict
        Default seeds ``{"force": 1, "sensor_noise": 2, "flutter": 3, "rro": 4}``.
    force_sigma_at_ts : float
        Force level: 1 sigma when sampled at ``Ts`` [A] (``AmpForceDist / scl``).
    sensor_sigma : float
        Sensor-noise sigma per PES sample [track].
    flutter_frequency_hz, flutter_damping, flutter_amplitude : numpy.ndarray
        The nine flutter resonances: ``f_i`` [Hz], ``zeta_i`` [-], ``A_i`` [track] (the peak
        one-sided ASD is ``A_i sqrt(2 Ts)`` [track/sqrt(Hz)]).
    rro_harmonics : numpy.ndarray
        RRO harmonic numbers ``h`` of the rotation frequency (integers).
    rro_amplitude : numpy.ndarray
        Their amplitudes [track].
    rro_sequence : numpy.ndarray
        One revolution of written-in RRO, one value per sector [track].
    """

    revolutions: int
    seeds: dict
    force_sigma_at_ts: float
    sensor_sigma: float
    flutter_frequency_hz: np.ndarray
    flutter_damping: np.ndarray
    flutter_amplitude: np.ndarray
    rro_harmonics: np.ndarray
    rro_amplitude: np.ndarray
    rro_sequence: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        set_ = lambda nm, v: object.__setattr__(self, nm, v)  # noqa: E731
        set_("revolutions", check_int("revolutions", self.revolutions))
        if self.revolutions < 1:
            raise InvalidParameterError(f"revolutions must be >= 1, got {self.revolutions}")
        names = ("force", "sensor_noise", "flutter", "rro")
        if not isinstance(self.seeds, dict) or set(self.seeds) != set(names):
            raise InvalidParameterError(
                f"seeds must be a table with exactly the keys {names}, got {self.seeds!r}")
        set_("seeds", {k: _seed(f"seeds.{k}", self.seeds[k]) for k in names})
        set_("force_sigma_at_ts", check_positive("force_sigma_at_ts", self.force_sigma_at_ts))
        set_("sensor_sigma", check_positive("sensor_sigma", self.sensor_sigma))
        f = _vector("flutter_frequency_hz", self.flutter_frequency_hz)
        set_("flutter_frequency_hz", f)
        set_("flutter_damping", _vector("flutter_damping", self.flutter_damping, f.size))
        set_("flutter_amplitude", _vector("flutter_amplitude", self.flutter_amplitude, f.size))
        if np.any(f <= 0):
            raise InvalidParameterError(f"flutter_frequency_hz must be > 0 [Hz], got {f.tolist()}")
        if np.any(self.flutter_damping <= 0) or np.any(self.flutter_damping >= 1):
            raise InvalidParameterError(
                f"flutter_damping must lie in (0, 1), got {self.flutter_damping.tolist()}")
        if np.any(self.flutter_amplitude < 0):
            raise InvalidParameterError(
                f"flutter_amplitude must be >= 0 [track], got {self.flutter_amplitude.tolist()}")
        h = _vector("rro_harmonics", self.rro_harmonics)
        if np.any(h != np.round(h)) or np.any(h < 1):
            raise InvalidParameterError(f"rro_harmonics must be integers >= 1, got {h.tolist()}")
        set_("rro_harmonics", h)
        set_("rro_amplitude", _vector("rro_amplitude", self.rro_amplitude, h.size))
        set_("rro_sequence", _vector("rro_sequence", self.rro_sequence))

    @property
    def sectors(self) -> int:
        """Sectors per revolution (the length of ``rro_sequence``)."""
        return int(self.rro_sequence.size)


def load_rro_sequence(path: str | Path | None = None) -> np.ndarray:
    """The measured RRO sequence (one revolution, one value per sector) [track].

    Reads ``path`` or the shipped ``nss_hdd_rro.txt`` (``#`` comment lines, one number a line).

    Raises
    ------
    InvalidParameterError
        Missing file or a line that is not a finite number.
    """
    source = Path(path) if path is not None else PACKAGE_DATA / "nss_hdd_rro.txt"
    try:
        text = source.read_text()
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"RRO sequence file {str(source)!r} not found") from exc
    values = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        try:
            values.append(float(s))
        except ValueError as exc:
            raise InvalidParameterError(f"{source}:{lineno}: {s!r} is not a number") from exc
    return _vector(f"RRO sequence in {source}", values)


def load_disturbance_parameters(path: str | Path | None = None) -> DisturbanceParameters:
    """Read the disturbance models from the shipped ``nss_hdd_disturbances.toml`` (or ``path``).

    The RRO sequence file named in ``[rro] sequence_file`` is looked up beside the shipped data
    (or beside ``path``).

    Raises
    ------
    InvalidParameterError
        Missing file, table or key (named in the message), or a value out of range.

    Examples
    --------
    >>> p = load_disturbance_parameters()
    >>> p.revolutions, p.sectors, p.flutter_frequency_hz.size, p.seeds["flutter"]
    (1000, 220, 9, 3)
    """
    raw, name = read_data_toml(path, DISTURBANCE_FILE)

    def get(table: str, key: str):
        sec = raw.get(table)
        if not isinstance(sec, dict) or key not in sec:
            raise InvalidParameterError(f"{name}: [{table}] has no key {key!r}; see data/{DISTURBANCE_FILE}")
        return sec[key]

    seq_name = get("rro", "sequence_file")
    seq_path = (Path(path).parent / seq_name) if path is not None else PACKAGE_DATA / seq_name
    try:
        return DisturbanceParameters(
            revolutions=get("length", "revolutions"),
            seeds=dict(raw.get("seeds", {})),
            force_sigma_at_ts=get("force", "sigma_at_ts"),
            sensor_sigma=get("sensor_noise", "sigma"),
            flutter_frequency_hz=get("flutter", "frequency_hz"),
            flutter_damping=get("flutter", "damping"),
            flutter_amplitude=get("flutter", "amplitude"),
            rro_harmonics=get("rro", "harmonics"),
            rro_amplitude=get("rro", "amplitude"),
            rro_sequence=load_rro_sequence(seq_path),
        )
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{name}: {exc}") from exc


def _timing(timing: NSSParameters | None) -> NSSParameters:
    return timing if timing is not None else load_nss_parameters(2)


def _length(name: str, n) -> int:
    n = check_int(name, n)
    if n < 1:
        raise InvalidParameterError(f"{name} must be >= 1 sample, got {n}")
    return n


def force_disturbance(n_input_samples: int, sample_time: float, input_sample_time: float,
                      sigma_at_ts: float = 1e-4, *, seed: int = 1) -> np.ndarray:
    """White force disturbance at the plant-input period ``Tu`` [A] (``data/nss_hdd_benchmark.md`` sec. 4).

    ``whitenoise(N, Tu) * sigma_at_ts * sqrt(2 Ts)`` = ``randn * sigma_at_ts * sqrt(Ts / Tu)``:
    the same one-sided PSD ``sigma_at_ts^2 2 Ts`` [A^2/Hz] as a sigma-``sigma_at_ts`` sequence at
    ``Ts``, hence the larger per-sample sigma at the faster ``Tu``.

    Parameters
    ----------
    n_input_samples : int
        Number of samples at ``Tu`` (440 000 for 1000 revolutions).
    sample_time, input_sample_time : float
        ``Ts`` and ``Tu`` [s].
    sigma_at_ts : float
        Level [A] (``1e-4``).
    seed : int
        Seed of :func:`numpy.random.default_rng` (benchmark: 1).
    """
    n = _length("n_input_samples", n_input_samples)
    ts = check_positive("sample_time", sample_time)
    tu = check_positive("input_sample_time", input_sample_time)
    sig = check_positive("sigma_at_ts", sigma_at_ts)
    rng = np.random.default_rng(_seed("seed", seed))
    return rng.standard_normal(n) * (sig * math.sqrt(ts / tu))


def sensor_noise(n_samples: int, sigma: float = 1.5e-2, *, seed: int = 2) -> np.ndarray:
    """White sensor noise at ``Ts`` with sigma ``sigma`` [track] per sample (benchmark seed 2)."""
    n = _length("n_samples", n_samples)
    sig = check_positive("sigma", sigma)
    return np.random.default_rng(_seed("seed", seed)).standard_normal(n) * sig


def flutter_filters(params: DisturbanceParameters, sample_time: float) -> tuple[control.StateSpace, ...]:
    """The nine unit-peak flutter filters ``2 zeta w^2 / (s^2 + 2 zeta w s + w^2)``, ZOH at ``Ts``.

    Filter ``i`` driven by ``A_i randn`` (``params.flutter_amplitude[i]``) gives flutter mode
    ``i`` [track]: ``a_i whitenoise = A_i sqrt(2 Ts) randn / sqrt(2 Ts)``.  Each filter is a
    2-state (position, velocity) model discretized exactly for a held input (sec. 9.2).

    Returns
    -------
    tuple of control.StateSpace
        Discrete, ``dt = sample_time``, no feed-through.
    """
    ts = check_positive("sample_time", sample_time)
    out = []
    for f, z in zip(params.flutter_frequency_hz, params.flutter_damping, strict=True):
        w = 2 * math.pi * f
        A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
        B = np.array([[0.0], [2 * z * w * w]])
        out.append(zoh_with_delay(control.ss(A, B, [[1.0, 0.0]], [[0.0]]), ts, 0.0))
    return tuple(out)


def flutter_disturbance(n_samples: int, params: DisturbanceParameters, sample_time: float,
                        *, seed: int = 3) -> np.ndarray:
    """Flutter at ``Ty = Ts`` [track]: the sum of the nine resonances, each with its own drive.

    The drives are nine consecutive draws of ``n_samples`` from one stream, in the list order
    of the modes (as ``SetFlutterDist.m`` draws them).  Each filter is run by its exact ZOH
    recursion (a second-order :func:`scipy.signal.lfilter`; zero initial state).
    """
    n = _length("n_samples", n_samples)
    rng = np.random.default_rng(_seed("seed", seed))
    total = np.zeros(n)
    for amp, filt in zip(params.flutter_amplitude, flutter_filters(params, sample_time), strict=True):
        drive = amp * rng.standard_normal(n)
        # a 2-state recursion as one second-order lfilter (num[0] = 0: no feed-through)
        num, den = signal.ss2tf(filt.A, filt.B, filt.C, filt.D)
        total += signal.lfilter(num[0], den, drive)
    return total


def rro_revolution(params: DisturbanceParameters, sample_time: float, *, seed: int = 4
                   ) -> tuple[np.ndarray, np.ndarray]:
    """One revolution of RRO [track] and the harmonics' phases [rad] (``data/nss_hdd_benchmark.md`` sec. 4).

    ``r[k] = sum_h A_h sin(2 pi h f_rot k Ts + phi_h) + RROSequence[k]``, ``k = 0 .. sectors-1``,
    ``f_rot = 1 / (sectors Ts)`` (120 Hz), ``phi_h = 2 pi U(0, 1)`` drawn in harmonic order.
    """
    ts = check_positive("sample_time", sample_time)
    phases = 2 * math.pi * np.random.default_rng(_seed("seed", seed)).random(params.rro_harmonics.size)
    k = np.arange(params.sectors)
    f_rot = 1.0 / (params.sectors * ts)
    rev = params.rro_sequence.copy()
    for h, a, ph in zip(params.rro_harmonics, params.rro_amplitude, phases, strict=True):
        rev += a * np.sin(2 * math.pi * h * f_rot * k * ts + ph)
    return rev, phases


@dataclass(frozen=True, eq=False)
class Disturbances:
    """One realization of the four disturbances (arrays are read-only).

    Attributes
    ----------
    sample_time : float
        ``Ts`` [s] of ``sensor_noise``, ``flutter``, ``rro``.
    input_sample_time : float
        ``Tu`` [s] of ``force``.
    force : numpy.ndarray
        Force disturbance at ``Tu`` [A], ``n_fast = (Ts/Tu) n`` samples.
    sensor_noise, flutter, rro : numpy.ndarray
        Output-side disturbances at ``Ts`` [track], ``n`` samples each.
    rro_revolution : numpy.ndarray
        One revolution of ``rro`` [track].
    rro_phases : numpy.ndarray
        Random phases of the RRO harmonics [rad].
    seeds : dict
        The seeds used.
    """

    sample_time: float
    input_sample_time: float
    force: np.ndarray
    sensor_noise: np.ndarray
    flutter: np.ndarray
    rro: np.ndarray
    rro_revolution: np.ndarray
    rro_phases: np.ndarray
    seeds: dict

    def __post_init__(self) -> None:
        n = self.sensor_noise.size
        if self.flutter.size != n or self.rro.size != n:
            raise InvalidParameterError("sensor_noise, flutter and rro must have the same length")
        ratio = self.sample_time / self.input_sample_time
        if abs(ratio - round(ratio)) > 1e-9 or self.force.size != round(ratio) * n:
            raise InvalidParameterError(
                f"force must have (Ts/Tu) n = {round(ratio) * n} samples at Tu, got {self.force.size}")
        for nm in ("force", "sensor_noise", "flutter", "rro", "rro_revolution", "rro_phases"):
            getattr(self, nm).flags.writeable = False

    @property
    def n_samples(self) -> int:
        """Samples at ``Ts``."""
        return int(self.sensor_noise.size)

    @property
    def output_disturbance(self) -> np.ndarray:
        """``flutter + sensor_noise + rro`` [track]: everything added at the PES."""
        return self.flutter + self.sensor_noise + self.rro


def generate_disturbances(params: DisturbanceParameters | None = None, timing: NSSParameters | None = None,
                          *, revolutions: int | None = None, seed_force: int | None = None,
                          seed_sensor: int | None = None, seed_flutter: int | None = None,
                          seed_rro: int | None = None, scale_force: float = 1.0, scale_sensor: float = 1.0,
                          scale_flutter: float = 1.0, scale_rro: float = 1.0) -> Disturbances:
    """The four disturbances over ``revolutions`` revolutions (``data/nss_hdd_benchmark.md`` sec. 4).

    Parameters
    ----------
    params : DisturbanceParameters, optional
        Default: the shipped file.
    timing : NSSParameters, optional
        Source of ``Ts``, ``Tu`` and the sectors per revolution (the same in v1 and v2);
        default version 2.
    revolutions : int, optional
        Default ``params.revolutions`` (1000 -> 220 000 samples at ``Ts``).
    seed_force, seed_sensor, seed_flutter, seed_rro : int, optional
        Seeds of :func:`numpy.random.default_rng`; default ``params.seeds`` (1, 2, 3, 4).  MATLAB's
        legacy streams with these seeds cannot be reproduced.
    scale_force, scale_sensor, scale_flutter, scale_rro : float
        Factors ``g_torque, g_sensor, g_flutter, g_rro`` of the Simulink model (all 1 in the
        benchmark); 0 switches a disturbance off.

    Raises
    ------
    InvalidParameterError
        Bad length, seed or scale (named), or timing whose sectors differ from the RRO sequence.
    """
    p = params if params is not None else load_disturbance_parameters()
    tm = _timing(timing)
    if tm.sectors != p.sectors:
        raise InvalidParameterError(
            f"timing has {tm.sectors} sectors per revolution but the RRO sequence has {p.sectors}; "
            "use matching parameter files")
    revs = p.revolutions if revolutions is None else check_int("revolutions", revolutions)
    if revs < 1:
        raise InvalidParameterError(f"revolutions must be >= 1, got {revs}")
    scales = {}
    for nm, v in (("scale_force", scale_force), ("scale_sensor", scale_sensor),
                  ("scale_flutter", scale_flutter), ("scale_rro", scale_rro)):
        try:
            s = float(v)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(f"{nm} must be a real number, got {v!r}") from exc
        if not math.isfinite(s) or s < 0:
            raise InvalidParameterError(f"{nm} must be a finite number >= 0 (0 switches it off), got {v!r}")
        scales[nm] = s
    seeds = {"force": p.seeds["force"] if seed_force is None else seed_force,
             "sensor_noise": p.seeds["sensor_noise"] if seed_sensor is None else seed_sensor,
             "flutter": p.seeds["flutter"] if seed_flutter is None else seed_flutter,
             "rro": p.seeds["rro"] if seed_rro is None else seed_rro}
    seeds = {k: _seed(f"seed_{k}", v) for k, v in seeds.items()}
    ts, tu = tm.sample_time, tm.input_sample_time
    ratio = round(ts / tu)
    if abs(ts / tu - ratio) > 1e-9:
        raise InvalidParameterError(f"Ts / Tu = {ts / tu!r} must be an integer (the multi-rate ratio)")
    n = revs * p.sectors
    force = scales["scale_force"] * force_disturbance(ratio * n, ts, tu, p.force_sigma_at_ts,
                                                      seed=seeds["force"])
    noise = scales["scale_sensor"] * sensor_noise(n, p.sensor_sigma, seed=seeds["sensor_noise"])
    flutter = scales["scale_flutter"] * flutter_disturbance(n, p, ts, seed=seeds["flutter"])
    rev, phases = rro_revolution(p, ts, seed=seeds["rro"])
    rev = scales["scale_rro"] * rev
    return Disturbances(sample_time=ts, input_sample_time=tu, force=force, sensor_noise=noise,
                        flutter=flutter, rro=np.tile(rev, revs), rro_revolution=rev, rro_phases=phases,
                        seeds=seeds)

"""Every number the HDD study chooses, in one frozen, validated :class:`StudyConfig`.

The paper (Kim & Suh 2020, Section 4) fixes the plant (Table 1), the weights (Table 2), the
960 Hz outer-loop crossover and ``alpha = 0.5``; everything else the study has to choose
(search boxes, sampling rate, seeds, simulation lengths, grids) lives here, in [Hz] at this
level.  Where to put a new study constant: a new field here, with its unit and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import InvalidParameterError
from ...validation import check_finite, check_int, check_positive

__all__ = ["StudyConfig", "CONFIG"]


def _pair(name: str, value, *, positive: bool = True) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a (lo, hi) pair, got {value!r}") from exc
    check = check_positive if positive else check_finite
    lo, hi = check(f"{name}[0]", lo), check(f"{name}[1]", hi)
    if not lo < hi:
        raise InvalidParameterError(f"{name} must satisfy lo < hi, got {value!r}")
    return lo, hi


def _ascending(name: str, value, *, above: float) -> tuple[float, ...]:
    """A non-empty strictly increasing tuple of finite numbers, all ``> above``."""
    try:
        vals = tuple(check_finite(f"{name}[i]", v) for v in value)
    except TypeError as exc:
        raise InvalidParameterError(f"{name} must be a sequence of numbers, got {value!r}") from exc
    if not vals or any(b <= a for a, b in zip(vals, vals[1:], strict=False)) or vals[0] <= above:
        raise InvalidParameterError(
            f"{name} must be non-empty, strictly increasing and above {above:g}, got {value!r}"
        )
    return vals


@dataclass(frozen=True)
class StudyConfig:
    """The HDD study's choices (frozen; every field validated).

    Attributes
    ----------
    alpha : float
        Weight of the unified metric, eq. (22) (0.5 in the paper).
    tau_bounds_hz : (float, float)
        Search box of the compensator natural frequency ``tau/2 pi`` [Hz] (1 kHz .. 200 kHz).
    zeta_bounds : (float, float)
        Search box of the compensator damping ratio [-].
    optimizer_n_tau, optimizer_n_zeta, optimizer_n_starts, optimizer_local_maxfev : int
        Grid size and local refinements of the eq. (23) search (a coarse grid suffices: the
        landscape is smooth, notebook 04).
    outer_crossover_hz : float
        Crossover of ``P_id C`` [Hz] (960 Hz, Section 4).
    regulator_zeta, estimator_ratio, estimator_zeta : float
        The eq. (28) pole-placement choices (the paper gives neither K nor L).
    w1_cutoff_hz : float
        Cutoff of ``W1^-1`` [Hz] (Table 2): the ``"w1_cutoff"`` baseline Q bandwidth.
    fs_hz : float
        Sampling rate of the time-domain simulations [Hz] (34 x the 5.93 kHz resonance).
    seed : int
        Seed of the random disturbance.
    pes_duration_s, fig9_duration_s : float
        Lengths of the random-disturbance (Figure 11) and Figure-9 simulations [s].
    fig9_hold : {"foh", "zoh"}
        Input hold of the Figure-9 simulation.  ``"foh"`` (default): the smooth sinusoidal
        disturbance is linear between samples, so the sampled response is exact to
        ``O((w T)^2)``; ``"zoh"`` delays the dynamic path by half a sample while the direct
        feedthrough ``d -> u_Pin`` is not, which biased the ``u_Pin`` RMS by +1 % to +2 %
        (measured; ``y`` has no feedthrough and is unaffected).  The random disturbance of
        Figure 11 stays zero-order held (white noise held over each sample).
    welch_nperseg : int
        Welch segment length of the PES spectra [samples].
    band_grid_hz : (float, float, int)
        Grid of the improvement-band search ``(f_min [Hz], f_max [Hz], points)``.
    paper_S_band_hz, paper_T_band_hz : (float, float)
        The bands the paper reports for ``u_Pin/d`` and ``y/d`` [Hz] (Section 4).
    paper_pes_improvement_pct : float
        The accumulated-PES improvement the paper reports (Abstract, Section 4, Figure 11) [%].
    noise_weight_gains : tuple of float
        The ladder of sensor-noise weight levels tried, in increasing order, after the
        paper's own problem when the study picks its realizable Q (:mod:`.design_level`).
    noise_weight_corner_hz, noise_weight_hf_ratio : float
        Shape of the sensor-noise weight: flat up to the corner [Hz], then rising by
        20 dB/decade to ``hf_ratio`` times its low-frequency level [-].
    q_rolloff_hz, q_rolloff_max_db : float
        Realizability rule, part 1: ``|Q| <= q_rolloff_max_db`` [dB] from ``q_rolloff_hz``
        [Hz] to 1000 times that, and ``Q`` stable.
    cdo_excess_band_hz, cdo_excess_max_db : (float, float), float
        Realizability rule, part 2: on this band [Hz] ``|C_DO|`` exceeds the outer
        controller's ``|C|`` by at most ``cdo_excess_max_db`` [dB] (60 dB: a factor 1000 in
        the current commanded from sensor noise), and ``|C_DO|`` does not rise above 1 MHz.
    sampled_rates_hz : tuple of float
        Sample rates of the sampled-servo comparison [Hz] (20, 26.4, 50, 100 kHz;
        26.4 kHz is the PES rate of the public NSS HDD benchmark).
    sampled_delays : tuple of float
        Input delays of that comparison [samples] (0, 1/2, 1).
    sampled_scan_hz : tuple of float
        The finer rate scan that finds the lowest working rate of each route [Hz].
    sampled_scan_delay : float
        The delay of that scan [samples] (one sample: a computation delay of a full period).
    servo_rate_hz, servo_delay_samples : float
        The target servo clock: 26.4 kHz with one sample of delay.
    q_method : {"riccati", "lmi"}
        Synthesis route of the study's Q (:func:`~dostudy.synthesis.design.design_q`).
        ``"riccati"`` (default): the certified central controller of
        :func:`~dostudy.synthesis.hinfsyn.hinfsyn`, regularized on the paper's singular problem. It
        is unique for a given plant and level, so the study's numbers are the same on every BLAS
        kernel and for every realization of the plant. ``"lmi"``: the paper's LMI route (eq. 13);
        it solves the same problem to nearly the same gamma, but its design solve returns one of
        many feasible points, and which one moves with the BLAS kernel (gamma 3.0919 / 3.0922 /
        3.0983 under the Haswell / Sandybridge / Prescott kernels on one machine).
    q_suboptimality : float
        Design level of the study's Q, relative to the best verified level found [-] (the central
        controller at ``gamma_best (1 + q_suboptimality)``): slightly above the optimum, where Q
        is better conditioned (the level the LMI route's ladder accepted on the paper's problem).

    Examples
    --------
    >>> import dataclasses
    >>> from dostudy.studies.hdd.config import CONFIG, StudyConfig
    >>> CONFIG.fs_hz, CONFIG.alpha, round(CONFIG.tau_bounds[0], 1)  # tau_bounds in [rad/s]
    (200000.0, 0.5, 6283.2)
    >>> dataclasses.replace(CONFIG, seed=1).seed          # a variant is a new frozen config
    1
    >>> StudyConfig(alpha=2.0)
    Traceback (most recent call last):
        ...
    dostudy.errors.InvalidParameterError: alpha must lie in [0, 1] (eq. 22), got 2.0
    """

    alpha: float = 0.5
    tau_bounds_hz: tuple[float, float] = (1.0e3, 2.0e5)
    zeta_bounds: tuple[float, float] = (0.05, 1.0)
    optimizer_n_tau: int = 12
    optimizer_n_zeta: int = 6
    optimizer_n_starts: int = 2
    optimizer_local_maxfev: int = 60
    outer_crossover_hz: float = 960.0
    regulator_zeta: float = 0.7
    estimator_ratio: float = 3.0
    estimator_zeta: float = 0.7
    w1_cutoff_hz: float = 1000.0
    fs_hz: float = 200_000.0
    seed: int = 20200914
    pes_duration_s: float = 2.0
    fig9_duration_s: float = 0.1
    fig9_hold: str = "foh"
    welch_nperseg: int = 2**14
    band_grid_hz: tuple[float, float, int] = (1.0, 1.0e5, 3000)
    paper_S_band_hz: tuple[float, float] = (500.0, 3000.0)
    paper_T_band_hz: tuple[float, float] = (430.0, 3000.0)
    paper_pes_improvement_pct: float = 10.8
    noise_weight_gains: tuple[float, ...] = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2)
    noise_weight_corner_hz: float = 2.0e4
    noise_weight_hf_ratio: float = 100.0
    q_rolloff_hz: float = 1.0e6
    q_rolloff_max_db: float = -20.0
    cdo_excess_band_hz: tuple[float, float] = (1.0e5, 1.0e6)
    cdo_excess_max_db: float = 60.0
    sampled_rates_hz: tuple[float, ...] = (20.0e3, 26.4e3, 50.0e3, 100.0e3)
    sampled_delays: tuple[float, ...] = (0.0, 0.5, 1.0)
    sampled_scan_hz: tuple[float, ...] = (8.0e3, 10.0e3, 12.0e3, 14.0e3, 16.0e3, 18.0e3, 20.0e3, 23.0e3,
                                          26.4e3, 30.0e3, 35.0e3, 40.0e3, 50.0e3, 70.0e3, 100.0e3)
    sampled_scan_delay: float = 1.0
    servo_rate_hz: float = 26.4e3
    servo_delay_samples: float = 1.0
    q_method: str = "riccati"
    q_suboptimality: float = 2.0e-3

    def __post_init__(self) -> None:
        a = check_finite("alpha", self.alpha)
        if not 0.0 <= a <= 1.0:
            raise InvalidParameterError(f"alpha must lie in [0, 1] (eq. 22), got {a!r}")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 - frozen dataclass
        set_("alpha", a)
        for k in ("tau_bounds_hz", "zeta_bounds", "paper_S_band_hz", "paper_T_band_hz", "cdo_excess_band_hz"):
            set_(k, _pair(k, getattr(self, k)))
        for k in ("optimizer_n_tau", "optimizer_n_zeta", "optimizer_n_starts", "optimizer_local_maxfev",
                  "seed", "welch_nperseg"):
            v = check_int(k, getattr(self, k))
            if v < (0 if k == "seed" else 1):
                raise InvalidParameterError(f"{k} must be >= {0 if k == 'seed' else 1}, got {v}")
            set_(k, v)
        for k in ("outer_crossover_hz", "regulator_zeta", "estimator_ratio", "estimator_zeta", "w1_cutoff_hz",
                  "fs_hz", "pes_duration_s", "fig9_duration_s", "noise_weight_corner_hz",
                  "noise_weight_hf_ratio", "q_rolloff_hz", "paper_pes_improvement_pct"):
            set_(k, check_positive(k, getattr(self, k)))
        set_("q_rolloff_max_db", check_finite("q_rolloff_max_db", self.q_rolloff_max_db))
        set_("cdo_excess_max_db", check_finite("cdo_excess_max_db", self.cdo_excess_max_db))
        try:
            gains = tuple(check_positive("noise_weight_gains[i]", g) for g in self.noise_weight_gains)
        except TypeError as exc:
            raise InvalidParameterError(
                f"noise_weight_gains must be a sequence of positive numbers, got {self.noise_weight_gains!r}"
            ) from exc
        if not gains or any(b <= a for a, b in zip(gains, gains[1:], strict=False)):
            raise InvalidParameterError(
                "noise_weight_gains must be non-empty and strictly increasing, "
                f"got {self.noise_weight_gains!r}"
            )
        set_("noise_weight_gains", gains)
        for k, lo in (("sampled_rates_hz", 0.0), ("sampled_delays", -1.0), ("sampled_scan_hz", 0.0)):
            set_(k, _ascending(k, getattr(self, k), above=lo))
        set_("servo_rate_hz", check_positive("servo_rate_hz", self.servo_rate_hz))
        for k in ("sampled_scan_delay", "servo_delay_samples"):
            v = check_finite(k, getattr(self, k))
            if v < 0:
                raise InvalidParameterError(f"{k} must be >= 0 samples (a delay), got {v!r}")
            set_(k, v)
        if self.noise_weight_hf_ratio < 1.0:
            raise InvalidParameterError(
                f"noise_weight_hf_ratio must be >= 1, got {self.noise_weight_hf_ratio}"
            )
        if self.q_method not in ("riccati", "lmi"):
            raise InvalidParameterError(f"q_method must be 'riccati' or 'lmi', got {self.q_method!r}")
        set_("q_suboptimality", check_positive("q_suboptimality", self.q_suboptimality))
        if self.fig9_hold not in ("foh", "zoh"):
            raise InvalidParameterError(f"fig9_hold must be 'foh' or 'zoh', got {self.fig9_hold!r}")
        if self.estimator_ratio <= 1.0:
            raise InvalidParameterError(f"estimator_ratio must be > 1, got {self.estimator_ratio}")
        try:
            f_lo, f_hi, n = self.band_grid_hz
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(
                f"band_grid_hz must be (f_min, f_max, n), got {self.band_grid_hz!r}"
            ) from exc
        f_lo, f_hi = _pair("band_grid_hz", (f_lo, f_hi))
        set_("band_grid_hz", (f_lo, f_hi, check_int("band_grid_hz[2]", n)))

    @property
    def tau_bounds(self) -> tuple[float, float]:
        """The compensator search box in [rad/s] (the unit of :mod:`dostudy.do`)."""
        return (2 * math.pi * self.tau_bounds_hz[0], 2 * math.pi * self.tau_bounds_hz[1])


#: The study's configuration (the defaults above).
CONFIG = StudyConfig()

"""The benchmark's PES metrics (``evperf.m``, ``PES_PlotTD.m``; benchmark sec. 6) and exact counterparts.

Simulated metrics (:func:`evaluate_pes`):

* keep the PES samples with ``t = k Ts >= 10 ms`` (first kept ``k = 264``, sec. 9.3) and
  multiply by 100: unit **%TP** (percent of the track pitch);
* arrange the first ``rd = floor(len / sectors)`` full revolutions as sectors x revolutions,
  starting at the first kept sample;
* **RPE** = per-sector mean over the revolutions, **RPEpp** = ``max(RPE) - min(RPE)``;
* **NRPE 3 sigma** = ``3 sqrt(mean_j s_j^2)``, ``s_j`` the per-sector standard deviation over
  the revolutions with ``N - 1`` normalization (``evperf.m``'s NRPE6sigma / 2);
* **TPEpp** = ``max(PES) - min(PES)`` over every kept sample;
* the PES spectrum by Welch's method (Hann window, 50 % overlap, one-sided PSD).

Exact counterparts for a linear loop (:func:`stationary_nrpe_3sigma`,
:func:`periodic_rro_response`): the stationary variance of the random part of the PES from
discrete Lyapunov equations of the ``Ts`` closed loop per random channel (the flutter channel
includes its nine filters), and the periodic steady state of the RRO response from the
closed loop's frequency response at the harmonics of the rotation frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from ...errors import InvalidParameterError
from ...lti.variance import output_variance
from ...validation import check_int, check_positive
from .disturbances import DisturbanceParameters, flutter_filters
from .loop import CaseLoop

__all__ = [
    "PESMetrics",
    "first_kept_sample",
    "evaluate_pes",
    "pes_spectrum",
    "StationaryVariance",
    "stationary_pes_variance",
    "stationary_nrpe_3sigma",
    "periodic_rro_response",
]


@dataclass(frozen=True, eq=False)
class PESMetrics:
    """The benchmark's metrics of one PES record (benchmark sec. 6).

    Attributes
    ----------
    first_sample : int
        Index ``k`` of the first kept sample.
    revolutions : int
        Full revolutions ``rd`` used for RPE / NRPE.
    rpe : numpy.ndarray
        Per-sector mean [%TP], one value per sector (sector 0 = first kept sample).
    rpe_pp : float
        ``max(RPE) - min(RPE)`` [%TP].
    nrpe_3sigma : float
        ``3 sqrt(mean_j s_j^2)`` [%TP].
    tpe_pp : float
        ``max(PES) - min(PES)`` over every kept sample [%TP].
    """

    first_sample: int
    revolutions: int
    rpe: np.ndarray
    rpe_pp: float
    nrpe_3sigma: float
    tpe_pp: float


def first_kept_sample(n_samples: int, sample_time: float, discard_s: float = 10e-3) -> int:
    """Smallest ``k`` with ``k Ts >= discard_s`` (``k Ts`` in double precision, as Simulink's time).

    Examples
    --------
    >>> first_kept_sample(220_001, 60 / 7200 / 220)
    264
    """
    n = check_int("n_samples", n_samples)
    ts = check_positive("sample_time", sample_time)
    t0 = float(discard_s)
    if not math.isfinite(t0) or t0 < 0:
        raise InvalidParameterError(f"discard_s must be a finite time >= 0 [s], got {discard_s!r}")
    kept = np.nonzero(np.arange(n) * ts >= t0)[0]
    if kept.size == 0:
        raise InvalidParameterError(f"discard_s = {t0} s discards all {n} samples; simulate longer")
    return int(kept[0])


def evaluate_pes(pes, sample_time: float, *, discard_s: float = 10e-3, sectors: int = 220) -> PESMetrics:
    """RPE, RPEpp, NRPE 3 sigma and TPEpp of a PES record [track] (benchmark sec. 6).

    Parameters
    ----------
    pes : array_like
        PES samples ``k = 0, 1, ...`` at ``Ts`` [track].
    sample_time : float
        ``Ts`` [s].
    discard_s : float
        Samples with ``k Ts < discard_s`` are dropped [s] (10 ms).
    sectors : int
        Samples per revolution (220).

    Raises
    ------
    InvalidParameterError
        Not a finite 1-D record, or fewer than two full revolutions after the discard.
    """
    x = np.asarray(pes, dtype=float)
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise InvalidParameterError("pes must be a finite 1-D array [track]")
    ns = check_int("sectors", sectors)
    if ns < 1:
        raise InvalidParameterError(f"sectors must be >= 1, got {ns}")
    k0 = first_kept_sample(x.size, sample_time, discard_s)
    kept = 100.0 * x[k0:]
    rd = kept.size // ns
    if rd < 2:
        raise InvalidParameterError(f"only {rd} full revolution(s) after the discard; NRPE needs >= 2")
    grid = kept[: rd * ns].reshape(rd, ns)  # row = revolution, column = sector
    rpe = grid.mean(axis=0)
    s2 = grid.var(axis=0, ddof=1)
    rpe.flags.writeable = False
    return PESMetrics(first_sample=k0, revolutions=rd, rpe=rpe, rpe_pp=float(rpe.max() - rpe.min()),
                      nrpe_3sigma=float(3.0 * math.sqrt(s2.mean())), tpe_pp=float(kept.max() - kept.min()))


def pes_spectrum(pes, sample_time: float, *, discard_s: float = 10e-3, nfft: int = 16384
                 ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD of the kept PES [%TP^2/Hz] by Welch (Hann window, 50 % overlap); ``(f [Hz], psd)``.

    ``nfft`` is ``PES_FFT.m``'s default 16384 (``HDDBenchPlot`` uses 26400).
    """
    x = np.asarray(pes, dtype=float)
    k0 = first_kept_sample(x.size, sample_time, discard_s)
    n = check_int("nfft", nfft)
    kept = 100.0 * x[k0:]
    if not 8 <= n <= kept.size:
        raise InvalidParameterError(f"nfft must lie in 8..{kept.size} (the kept samples), got {n}")
    return signal.welch(kept, fs=1.0 / sample_time, window="hann", nperseg=n, noverlap=n // 2,
                        detrend=False, scaling="density")


@dataclass(frozen=True)
class StationaryVariance:
    """Stationary PES variance per random channel [track^2] and the NRPE 3 sigma it implies.

    Attributes
    ----------
    force, sensor_noise, flutter : float
        Variance of each channel's contribution to the PES [track^2].
    nrpe_3sigma : float
        ``3 sqrt(sum) * 100`` [%TP].
    """

    force: float
    sensor_noise: float
    flutter: float

    @property
    def total(self) -> float:
        """Sum of the channels [track^2] (they are independent)."""
        return self.force + self.sensor_noise + self.flutter

    @property
    def nrpe_3sigma(self) -> float:
        """``300 sqrt(total)`` [%TP]."""
        return 300.0 * math.sqrt(self.total)


def stationary_pes_variance(case: CaseLoop, params: DisturbanceParameters) -> StationaryVariance:
    """Exact stationary variance of the random PES of a stable linear case (benchmark sec. 4, 6).

    Channels (independent): the force, ``M`` white inputs of sigma ``sigma_F sqrt(Ts/Tu)`` [A];
    the sensor noise, white sigma ``sigma_n`` at the PES; the flutter, the nine ZOH filters
    :func:`~.disturbances.flutter_filters` driven by ``A_i randn`` in series with the closed
    loop's PES channel.  Each is one discrete Lyapunov equation of the ``Ts`` closed loop.
    """
    cl = case.closed_loop
    A, C = cl.A, cl.C[:1]
    m = case.ratio
    sig_f = params.force_sigma_at_ts * math.sqrt(m)  # Ts / Tu = M
    var_force = output_variance(A, cl.B[:, 1:] * sig_f, C, cl.D[:1, 1:] * sig_f)
    var_noise = output_variance(A, cl.B[:, :1] * params.sensor_sigma, C, cl.D[:1, :1] * params.sensor_sigma)
    bd, dd = cl.B[:, :1], cl.D[:1, :1]
    var_flutter = 0.0
    n = A.shape[0]
    for amp, filt in zip(params.flutter_amplitude, flutter_filters(params, case.sample_time), strict=True):
        Af, Bf, Cf, Df = (np.asarray(x, dtype=float) for x in (filt.A, filt.B, filt.C, filt.D))
        # series: flutter filter -> PES channel of the closed loop
        As = np.block([[Af, np.zeros((Af.shape[0], n))], [bd @ Cf, A]])
        Bs = np.vstack([Bf, bd @ Df]) * amp
        Cs = np.hstack([dd @ Cf, C])
        var_flutter += output_variance(As, Bs, Cs, dd @ Df * amp)
    return StationaryVariance(force=var_force, sensor_noise=var_noise, flutter=var_flutter)


def stationary_nrpe_3sigma(case: CaseLoop, params: DisturbanceParameters) -> float:
    """NRPE 3 sigma [%TP] predicted from the stationary variance (no simulation)."""
    return stationary_pes_variance(case, params).nrpe_3sigma


def periodic_rro_response(case: CaseLoop, rro_revolution, *, first_sample: int = 0) -> np.ndarray:
    """Periodic steady-state PES [track] of one revolution of RRO, by the frequency response.

    The RRO is exactly periodic with ``sectors`` samples, so in steady state the PES is
    ``IDFT(S(z_h) DFT(r))`` with ``S`` the closed loop ``d -> PES`` at the ``sectors``
    harmonics ``z_h = exp(j 2 pi h / sectors)`` of the rotation frequency.  The result is
    rotated so that its entry 0 is the PES at ``k = first_sample`` (the evaluation's sector 0).
    """
    r = np.asarray(rro_revolution, dtype=float)
    if r.ndim != 1 or r.size < 2 or not np.all(np.isfinite(r)):
        raise InvalidParameterError("rro_revolution must be a finite 1-D array of >= 2 samples [track]")
    ns = r.size
    z = np.exp(2j * math.pi * np.arange(ns) / ns)
    S = case.closed_loop.response(z, 0)
    y = np.real(np.fft.ifft(S * np.fft.fft(r)))
    return np.roll(y, -(check_int("first_sample", first_sample) % ns))

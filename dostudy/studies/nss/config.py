"""Every number the NSS disturbance-observer designs choose, in one frozen :class:`NSSDOConfig`.

The benchmark fixes the plants, the timing, the disturbances and the reference PID + notch
controller (``data/nss_hdd_benchmark.md``); the paper (Kim & Suh 2020) fixes the shape of
the weights (eq. 2, Table 2).  Everything the DO designs on top of the reference controller
choose lives here, with its unit and why.  Frequencies in [Hz].
"""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import InvalidParameterError
from ...validation import check_finite, check_int, check_positive

__all__ = ["NSSDOConfig", "NSS_DO_CONFIG", "ImprovedDOConfig", "IMPROVED_DO_CONFIG"]


@dataclass(frozen=True)
class NSSDOConfig:
    """The NSS DO designs' choices (frozen; every field validated).

    Attributes
    ----------
    w1_M_db, w1_A_db, w1_order : float, float, int
        Shape of ``W1`` (eq. 2): Table 2's 0 dB / -40 dB, second order (disturbance rejection on
        ``w - u_Q``: 40 dB below ``w1_bandwidth_hz``).
    w1_bandwidth_hz : float
        ``omega_B*`` of ``W1`` [Hz].  Table 2 puts it at 1 kHz for an outer crossover of 960 Hz;
        on the NSS loop (reference crossover 0.95-1.3 kHz) 1 kHz drives the nominal total crossover
        to 1.9 kHz and the gain margin to 1.1 dB, 400 Hz destabilizes nothing but raises the exact
        NRPE 3 sigma mean on v2 from 8.35 to 12.05 %TP; 50/100/200 Hz give 8.42/8.51/8.78 %TP (all
        54 cases stable).  No scanned bandwidth improves the reference's NRPE; 200 Hz is kept as
        the design at which the DO visibly acts (force contribution -18 %) at a stated cost, the
        HDD shape with its bandwidth scaled by 1/5 (below the reference crossover, away from the
        750-1230 Hz flutter band).
    w2_M_db, w2_A_db, w2_bandwidth_hz, w2_order : float, float, float, int
        ``W2`` of Table 2 unchanged (0 dB below, +40 dB above 7 kHz; robustness on ``u_Q``): 7 kHz
        lies below the PES Nyquist frequency 13.2 kHz and above the 3-7 kHz resonances.
    inverse_model : str
        ``"allpass"`` (default, the designs of the comparison): Theorem 1 covers the DO loop
        without its one-sample causality delay, and the realized loop is checked separately
        (:func:`~.designs.realized_do_loop_poles`, the small-gain certificate on the realized
        loop).  ``"realized"`` puts that delay in the fictitious plant, so that Theorem 1 covers
        the realized loop itself; notebook 08 runs it as one more row (gamma 1.620 against
        1.555, a little worse on the benchmark's metrics).  An earlier version of that option
        left a pole-zero pair at ``z = 0`` in the plant and failed here (sb10dd found no
        stabilizing solution); the delay is now appended after the all-pass plant.
    synthesis_method : str
        ``"riccati"``: the certified sb10dd route (0.6 s per design); the LMI route is not needed.
    minimal_tail_rtol : float
        ``minimal_tail_rtol`` of :func:`~dostudy.do.observer.do_controller` (2e-5 of the peak
        gain): the proposed DO's Hankel values below ~1e-5 of the largest are not reproducible
        (they come out of sb10dd 2-5x apart under two BLAS kernels, e.g. 7.1e-7, 3.2e-7, ... against
        1.0e-6, 6.3e-7, ... for the ``P_f`` model), and a cut among them gave the same DO 26 states
        on one kernel and 29 on another. The balanced-truncation bound at 2e-5 removes that whole
        tail (22 states on both, for ``P_n``, ``P_f`` and the notch variant); the next Hankel
        value, 9.0e-5, keeps a factor 9 of margin. The realized loop is checked afterwards as
        before (Theorem 1 on ``C_DO G``).
    nominal_with_notch : bool
        ``False``: the DO's nominal model is ``P_n`` (90 Hz mode) behind the ZOH at ``Ts`` with
        ``Td``, *without* the notch chain (the notch chain's lightly damped zeros would become
        poles of the inverse, i.e. of ``C_DO``; see :func:`~.designs.nominal_choice_effect`).
    conventional_family, conventional_order : str, int
        The conventional low-pass Q: binomial (all poles at ``-omega_q``), order 2, mapped to
        ``z`` by Tustin prewarped at ``omega_q`` (DC gain 1 and ``|Q|`` at the bandwidth kept,
        ``Q(-1) = 0``), realized by the same ``do_controller`` as the proposed DO.
    conventional_bandwidth_bracket_hz : (float, float)
        Search range of the equal-``r1`` bandwidth [Hz].
    r1_rtol : float
        Relative tolerance of the equal-``r1`` match [-].
    cover_margin : float
        The uncertainty weight must exceed ``cover_margin * max_k |Delta_k|`` on the fit grid
        [-] (1.1: 0.83 dB).
    cover_fit_points, cover_check_points : int
        Linear unit-circle grid points of the fit and of the (denser) cover check, both plus
        49 points across every lightly damped pole of the perturbed plants.
    robust_w1_bandwidth_hz : float
        ``omega_B*`` of ``W1`` in the robust design [Hz] (the proposed value: the robust DO differs
        only in ``W2``).
    robust_w1_scale : float
        Starting factor on ``W1`` of the robust design [-] (1: the proposed ``W1``).
    robust_max_halvings : int
        The robust design halves the ``W1`` factor until the small-gain certificate holds, at most
        this many times (v2 is certified at factor 1; v1, whose uncertainty envelope peaks at 47,
        needs 0.5: ``||W_Delta T|| = 1.12`` at 1, 0.72 at 0.5).
    weight_order : int
        Order of the uncertainty weight (eq. 2 form, monotone from ``A`` to ``M``).
    weight_high_factor : float
        ``|W_Delta(-1)| = weight_high_factor * cover_margin * max |Delta|`` [-]: an eq.-(2)
        weight reaches its high-frequency value only at the Nyquist frequency, so the envelope's
        peak (10.3 kHz, the aliased 16.4 kHz mode) needs head-room; 2 (+6 dB).
    """

    w1_M_db: float = 0.0
    w1_A_db: float = -40.0
    w1_bandwidth_hz: float = 200.0
    w1_order: int = 2
    w2_M_db: float = -40.0
    w2_A_db: float = 0.0
    w2_bandwidth_hz: float = 7000.0
    w2_order: int = 2
    inverse_model: str = "allpass"
    synthesis_method: str = "riccati"
    minimal_tail_rtol: float = 2e-5
    nominal_with_notch: bool = False
    conventional_family: str = "binomial"
    conventional_order: int = 2
    conventional_bandwidth_bracket_hz: tuple[float, float] = (5.0, 3000.0)
    r1_rtol: float = 1e-6
    cover_margin: float = 1.1
    cover_fit_points: int = 4000
    cover_check_points: int = 40000
    robust_w1_bandwidth_hz: float = 200.0
    robust_w1_scale: float = 1.0
    robust_max_halvings: int = 4
    weight_order: int = 2
    weight_high_factor: float = 2.0

    def __post_init__(self) -> None:
        for nm in ("w1_M_db", "w1_A_db", "w2_M_db", "w2_A_db"):
            check_finite(nm, getattr(self, nm))
        for nm in ("w1_bandwidth_hz", "w2_bandwidth_hz", "r1_rtol", "robust_w1_bandwidth_hz",
                   "robust_w1_scale", "minimal_tail_rtol"):
            check_positive(nm, getattr(self, nm))
        if check_int("robust_max_halvings", self.robust_max_halvings) < 0:
            raise InvalidParameterError(f"robust_max_halvings must be >= 0, got {self.robust_max_halvings!r}")
        for nm in ("w1_order", "w2_order", "conventional_order", "cover_fit_points", "cover_check_points",
                   "weight_order"):
            if check_int(nm, getattr(self, nm)) < 1:
                raise InvalidParameterError(f"{nm} must be an integer >= 1, got {getattr(self, nm)!r}")
        if self.inverse_model not in ("exact", "allpass", "realized"):
            raise InvalidParameterError(f"inverse_model must be 'exact', 'allpass' or 'realized', "
                                        f"got {self.inverse_model!r}")
        if self.conventional_family not in ("binomial", "butterworth"):
            raise InvalidParameterError(
                f"conventional_family must be 'binomial' or 'butterworth', got {self.conventional_family!r}")
        lo, hi = (check_positive(f"conventional_bandwidth_bracket_hz[{i}]", v)
                  for i, v in enumerate(self.conventional_bandwidth_bracket_hz))
        if not lo < hi:
            raise InvalidParameterError(
                f"conventional_bandwidth_bracket_hz must satisfy lo < hi, got {(lo, hi)!r}")
        if check_positive("weight_high_factor", self.weight_high_factor) <= 1.0:
            raise InvalidParameterError(f"weight_high_factor must be > 1, got {self.weight_high_factor!r}")
        if check_positive("cover_margin", self.cover_margin) < 1.0:
            raise InvalidParameterError(f"cover_margin must be >= 1 (a cover), got {self.cover_margin!r}")
        if self.cover_check_points <= self.cover_fit_points:
            raise InvalidParameterError("cover_check_points must exceed cover_fit_points (a denser check)")


NSS_DO_CONFIG = NSSDOConfig()


@dataclass(frozen=True)
class ImprovedDOConfig:
    """The choices of the disturbance-aware, certified add-on DO (:mod:`~.improved`; frozen, validated).

    Attributes
    ----------
    taps : int
        Number of basis functions of ``Q`` at ``Ts`` (the constant included; ``Q`` has ``taps - 1``
        states): 40.
    basis_pole : float
        Pole of the Laguerre basis (:class:`~dostudy.synthesis.addon_design.LaguerreBasis`) [-]: 0.8
        (a time constant of 4.5 samples, 0.17 ms).  Measured, design grid, v2 (v1) nominal / worst
        NRPE 3 sigma [%TP]: a 64-tap FIR (pole 0) 7.06 / 7.65 (7.04 / 7.88) in 100-150 s (60 s);
        32 functions at 0.75 7.11 / 7.66 (6.97 / 7.70); 40 at 0.8 6.99 / 7.45 (6.86 / 7.51) in about
        35 s (12 s); 48 at 0.8 6.95 / 7.42 (6.83 / 7.50).  40 at 0.8 keeps the design within the
        minute at a third of the FIR's order.  Without the certificate the nominal FIR optimum is
        7.13 / 6.94 / 6.83 / 6.64 / 6.59 %TP for 24 / 48 / 96 / 192 / 384 taps (v2).
    nominal_weight : float
        Blend of the nominal (model 1, gain 1) and the worst-case rms in the objective [-]: 0.5.
    certificate_margin : float
        ``Re(Q H_i) <= 1 - margin`` on every case [-]: 0.5, so ``|1 - Q H_i| >= 0.5`` (the DO at most
        doubles any case's sensitivity through the perturbation loop).
    certificate_stride : int
        The certificate and the sensitivity limit sit on every 8th design-grid point; the certificate
        is re-checked on :attr:`check_points`.
    sensitivity_peak_db : float
        ``max |S|`` of every case with the DO [dB]: 13.3, the reference's worst case on v2.
    iterations : int
        Frozen-denominator iterations: 4 (the worst case settles to 0.05 %TP after the third).
    grid_points : int
        Design grid on ``[0, pi]``: 8192 (1.6 Hz spacing at ``Ts``; the narrowest flutter resonance,
        5 kHz with zeta 0.002, is 20 Hz wide); the grid variance of the reference loop equals the
        Lyapunov variance to 1e-12 relative.
    check_points : int
        Grid of the independent certificate check: 65536.
    q_reduction_rtol : float
        Balanced truncation of the designed ``Q`` (:func:`~dostudy.synthesis.addon_design.reduced_q`):
        the removed tail is at most this fraction of the largest Hankel value [-].  The basis'
        realization has one defective eigenvalue (the Laguerre pole, or ``z = 0`` for an FIR) that
        the modal PES simulation cannot use; the balanced ``Q_r`` has distinct poles, and its
        certificate is re-checked.
    reference_line_taps : int
        FIR length of the uncertified nominal optimum (the reference line): 768 (20 ms; 384 taps
        give the same NRPE to 0.02 %TP).
    """

    taps: int = 40
    basis_pole: float = 0.8
    nominal_weight: float = 0.5
    certificate_margin: float = 0.5
    certificate_stride: int = 8
    sensitivity_peak_db: float = 13.3
    iterations: int = 4
    grid_points: int = 8192
    check_points: int = 65536
    q_reduction_rtol: float = 1e-4
    reference_line_taps: int = 768

    def __post_init__(self) -> None:
        for name in ("taps", "certificate_stride", "iterations", "grid_points", "check_points",
                     "reference_line_taps"):
            if check_int(name, getattr(self, name)) < 1:
                raise InvalidParameterError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if not 0.0 <= check_finite("nominal_weight", self.nominal_weight) <= 1.0:
            raise InvalidParameterError(f"nominal_weight must lie in [0, 1], got {self.nominal_weight!r}")
        if not 0.0 < check_finite("certificate_margin", self.certificate_margin) < 1.0:
            raise InvalidParameterError(
                f"certificate_margin must lie in (0, 1), got {self.certificate_margin!r}")
        check_positive("sensitivity_peak_db", self.sensitivity_peak_db)
        if not -1.0 < check_finite("basis_pole", self.basis_pole) < 1.0:
            raise InvalidParameterError(f"basis_pole must lie in (-1, 1), got {self.basis_pole!r}")
        if not 0.0 < check_finite("q_reduction_rtol", self.q_reduction_rtol) < 1.0:
            raise InvalidParameterError(f"q_reduction_rtol must lie in (0, 1), got {self.q_reduction_rtol!r}")


#: The configuration of the improved DO.
IMPROVED_DO_CONFIG = ImprovedDOConfig()

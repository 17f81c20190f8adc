"""Example plants beyond the HDD: random nominal models of every Table 3 type (tests, notebook 06)."""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import InvalidParameterError
from .classify import ModelType

__all__ = ["random_plant"]


def random_plant(
    rng: np.random.Generator,
    model_type: ModelType,
    stable: bool = True,
    order: int | None = None,
    freq_range: tuple[float, float] = (0.5, 50.0),
) -> control.TransferFunction:
    """A random nominal model ``P_n`` of a given Table 3 type.

    Poles and zeros are placed at magnitudes log-uniform in ``freq_range`` [rad/s],
    well off the imaginary axis (damping >= 0.2), real or complex.

    Parameters
    ----------
    rng : numpy.random.Generator
    model_type : ModelType
        Minimum / non-minimum phase and bi-proper / strictly proper.
    stable : bool
        If False, at least one pole is placed in the open right half plane.
    order : int, optional
        Number of poles (1..4; default random). A strictly proper model has
        relative degree 1 or 2; a non-minimum-phase model needs ``order >= 2``
        when strictly proper so that it has a zero.
    """
    lo, hi = freq_range
    if not (0 < lo < hi) or not math.isfinite(hi):
        raise InvalidParameterError(f"freq_range must satisfy 0 < lo < hi < inf, got {freq_range}")
    biproper = model_type.biproper
    nmp = not model_type.minimum_phase
    min_order = 2 if (nmp and not biproper) else 1
    if order is None:
        order = int(rng.integers(min_order, 4))
    if order < min_order:
        raise InvalidParameterError(
            f"order {order} too small for {model_type.value}; need >= {min_order}"
        )
    if biproper:
        rel = 0
    else:
        rel = int(rng.integers(1, min(2, order - (1 if nmp else 0)) + 1))
    nz = order - rel

    def draw_roots(k: int, sign: float) -> list[complex]:
        roots: list[complex] = []
        while len(roots) < k:
            mag = math.exp(rng.uniform(math.log(lo), math.log(hi)))
            if k - len(roots) >= 2 and rng.random() < 0.5:
                zeta = rng.uniform(0.2, 0.9)
                wd = mag * math.sqrt(1 - zeta**2)
                roots += [complex(sign * zeta * mag, wd), complex(sign * zeta * mag, -wd)]
            else:
                roots.append(complex(sign * mag, 0.0))
        return roots

    if nmp:
        n_us = int(rng.integers(1, nz + 1))
        zeros = draw_roots(n_us, +1.0) + draw_roots(nz - n_us, -1.0)
    else:
        zeros = draw_roots(nz, -1.0)
    if stable:
        poles = draw_roots(order, -1.0)
    else:
        n_up = int(rng.integers(1, order + 1))
        poles = draw_roots(n_up, +1.0) + draw_roots(order - n_up, -1.0)
    num = np.real(np.poly(zeros)) if zeros else np.array([1.0])
    den = np.real(np.poly(poles))
    gain = math.exp(rng.uniform(math.log(0.2), math.log(5.0)))
    # normalize DC-ish scale so that |P_n| is O(1) around the roots
    scale = abs(np.polyval(den, 1j * math.sqrt(lo * hi)) / np.polyval(num, 1j * math.sqrt(lo * hi)))
    return control.tf(gain * scale * num, den)

"""Frozen, validated parameter sets of the study (Tables 1 and 2 of Kim & Suh, 2020).

The numbers live in human-readable TOML files under the repository's ``data/``; the
package ships the same files (``dostudy/models/data/``, links to them in the source tree,
copied into a built wheel), so an installed ``dostudy`` reads them through
:mod:`importlib.resources`.  Frozen dataclasses check every value.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import InvalidParameterError
from ..validation import check_finite, check_positive

__all__ = [
    "PACKAGE_DATA",
    "HDDParameters",
    "WeightSpec",
    "load_hdd_parameters",
    "load_weight_specs",
]

#: The data files shipped inside the package (Tables 1 and 2).
PACKAGE_DATA = resources.files("dostudy.models") / "data"


@dataclass(frozen=True)
class HDDParameters:
    """HDD voice-coil-motor model of Table 1 / eqs. (24)-(26).

    Attributes
    ----------
    torque_constant : float
        ``K_t`` [N m/A].
    inertia : float
        ``J_m`` [kg m^2].
    damping_coefficient : float
        ``B_d`` [N s/m].
    spring_coefficient : float
        ``K_s`` [N/m].
    resonance_frequency_hz : float
        ``omega_n / 2 pi`` [Hz].
    damping_ratio : float
        ``zeta_n`` [-], in (0, 1).
    """

    torque_constant: float
    inertia: float
    damping_coefficient: float
    spring_coefficient: float
    resonance_frequency_hz: float
    damping_ratio: float

    def __post_init__(self) -> None:
        for name in ("torque_constant", "inertia", "resonance_frequency_hz"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("damping_coefficient", "spring_coefficient"):
            v = check_finite(name, getattr(self, name))
            if v < 0:
                raise InvalidParameterError(f"{name} must be >= 0, got {v!r}")
            object.__setattr__(self, name, v)
        z = check_finite("damping_ratio", self.damping_ratio)
        if not 0.0 < z < 1.0:
            raise InvalidParameterError(
                f"damping_ratio must lie in (0, 1) for a lightly damped resonance, got {z!r}"
            )
        object.__setattr__(self, "damping_ratio", z)

    @property
    def resonance_frequency(self) -> float:
        """``omega_n`` [rad/s]."""
        return 2.0 * math.pi * self.resonance_frequency_hz


@dataclass(frozen=True)
class WeightSpec:
    """Parameters of the weight of eq. (2).

    Attributes
    ----------
    M_db : float
        High-frequency level of ``|W^-1|`` [dB] (``|W(j inf)| = 1/M``).
    A_db : float
        Low-frequency level of ``|W^-1|`` [dB] (``|W(0)| = 1/A``).
    wb_hz : float
        Bandwidth ``omega_B*`` [Hz].
    n : int
        Order, ``n >= 1``.
    """

    M_db: float
    A_db: float
    wb_hz: float
    n: int = 1

    def __post_init__(self) -> None:
        m = check_finite("M_db", self.M_db)
        a = check_finite("A_db", self.A_db)
        wb = check_positive("wb_hz", self.wb_hz)
        if m == a:
            raise InvalidParameterError(
                f"M_db == A_db == {m} gives a constant weight; choose M != A (eq. 2)"
            )
        if isinstance(self.n, bool) or int(self.n) != self.n or int(self.n) < 1:
            raise InvalidParameterError(f"weight order n must be an integer >= 1, got {self.n!r}")
        object.__setattr__(self, "M_db", m)
        object.__setattr__(self, "A_db", a)
        object.__setattr__(self, "wb_hz", wb)
        object.__setattr__(self, "n", int(self.n))


def _read_toml(path, default: str) -> dict:
    source = Path(path) if path is not None else PACKAGE_DATA / default
    try:
        with source.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as exc:
        raise InvalidParameterError(
            f"parameter file {str(source)!r} not found: give an existing TOML path"
        ) from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError(f"parameter file {str(source)!r} is not valid TOML: {exc}") from exc


def _section(raw: dict, name: str, source: str) -> dict:
    if name not in raw or not isinstance(raw[name], dict):
        raise InvalidParameterError(f"{source} has no [{name}] table; see data/{source} for the layout")
    return raw[name]


def load_hdd_parameters(path: str | Path | None = None) -> HDDParameters:
    """Read Table 1 from the shipped ``hdd_table1.toml`` (or ``path``).

    Examples
    --------
    >>> round(load_hdd_parameters().resonance_frequency_hz)
    5930
    """
    raw = _read_toml(path, "hdd_table1.toml")
    return HDDParameters(**_section(raw, "plant", "hdd_table1.toml"))


def load_weight_specs(path: str | Path | None = None) -> tuple[WeightSpec, WeightSpec]:
    """Read Table 2 from the shipped ``weights_table2.toml`` (or ``path``): ``(W1, W2)`` specs."""
    raw = _read_toml(path, "weights_table2.toml")
    return (WeightSpec(**_section(raw, "W1", "weights_table2.toml")),
            WeightSpec(**_section(raw, "W2", "weights_table2.toml")))

"""Reading one TOML table of a design configuration: typed accessors whose errors name the field.

Private helper of :mod:`dostudy.app.config` (split off to keep that module short): every
accessor checks the type and the range of one value and raises :class:`ConfigError` with
``[section].key``, what was expected, what was found and the file name.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from ..errors import InvalidParameterError

__all__ = ["ConfigError", "Table", "read_toml"]

_REQUIRED = object()


class ConfigError(InvalidParameterError):
    """A design configuration that cannot be used; the message names the field and the file."""


def read_toml(path) -> dict:
    """The contents of a TOML configuration file; :class:`ConfigError` if missing or not valid TOML."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"configuration file not found: {str(p)!r}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc} ({p.name})") from None


class Table:
    """One TOML table with typed, validated accessors that name ``[section].key (file)`` on error.

    Parameters
    ----------
    section : str
        The table's name (``"weights"``).
    raw : dict
        Its contents as :mod:`tomllib` read them.
    file : str
        The file name quoted in every message.
    allowed : tuple of str
        The keys the table may hold; any other raises at construction, listing these.

    Each accessor ``number``, ``integer``, ``choice``, ``string``, ``numbers``, ``pair``,
    ``polynomial``, ``matrix`` takes the key and, where it has one, the default (a missing key
    without default is an error) and returns the checked value.
    """

    def __init__(self, section: str, raw, file: str, allowed: tuple[str, ...]):
        self.section, self.file = section, file
        if not isinstance(raw, dict):
            self.fail(f"[{section}] must be a table (a [{section}] header), got {type(raw).__name__}")
        self.raw = raw
        unknown = sorted(set(raw) - set(allowed))
        if unknown:
            self.fail(f"[{section}] has unknown key(s) {', '.join(map(repr, unknown))}; "
                      f"allowed: {', '.join(allowed)}")

    def fail(self, message: str):
        """Raise :class:`ConfigError` with ``message`` and the file name."""
        raise ConfigError(f"{message} ({self.file})")

    def field(self, key: str) -> str:
        return f"[{self.section}].{key}"

    def has(self, key: str) -> bool:
        return key in self.raw

    def _get(self, key, default):
        if key in self.raw:
            return self.raw[key]
        if default is _REQUIRED:
            self.fail(f"{self.field(key)} is required")
        return default

    def number(self, key, default=_REQUIRED, *, positive=False, nonnegative=False, below=None):
        """A finite int or float (not a bool) as float, optionally ``> 0``, ``>= 0`` or ``< below``."""
        v = self._get(key, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"{self.field(key)} must be a number, got {v!r} ({type(v).__name__})")
        v = float(v)
        if not math.isfinite(v):
            self.fail(f"{self.field(key)} must be finite, got {v!r}")
        if positive and not v > 0:
            self.fail(f"{self.field(key)} must be > 0, got {v:g}")
        if nonnegative and v < 0:
            self.fail(f"{self.field(key)} must be >= 0, got {v:g}")
        if below is not None and not v < below:
            self.fail(f"{self.field(key)} must be < {below:g}, got {v:g}")
        return v

    def integer(self, key, default=_REQUIRED, *, minimum=1) -> int:
        """An integer (not a bool) ``>= minimum``."""
        v = self._get(key, default)
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(f"{self.field(key)} must be an integer, got {v!r} ({type(v).__name__})")
        if v < minimum:
            self.fail(f"{self.field(key)} must be >= {minimum}, got {v}")
        return int(v)

    def choice(self, key, choices, default=_REQUIRED) -> str:
        """One of the strings ``choices``."""
        v = self._get(key, default)
        if not isinstance(v, str) or v not in choices:
            self.fail(f"{self.field(key)} must be one of {', '.join(map(repr, choices))}, got {v!r}")
        return v

    def string(self, key, default=_REQUIRED) -> str:
        """A non-empty string."""
        v = self._get(key, default)
        if not isinstance(v, str) or not v:
            self.fail(f"{self.field(key)} must be a non-empty string, got {v!r}")
        return v

    def numbers(self, key, default=_REQUIRED, *, nonempty=True) -> tuple[float, ...]:
        """A list of finite numbers as a tuple of floats."""
        v = self._get(key, default)
        if not isinstance(v, list) or (nonempty and not v):
            what = "a non-empty list" if nonempty else "a list"
            self.fail(f"{self.field(key)} must be {what} of numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                self.fail(f"{self.field(key)}[{i}] must be a finite number, got {x!r}")
            out.append(float(x))
        return tuple(out)

    def pair(self, key, default) -> tuple[float, float]:
        """``[lo, hi]`` with ``0 < lo < hi``."""
        if key not in self.raw:
            return default
        v = self.numbers(key)
        if len(v) != 2 or not 0 < v[0] < v[1]:
            self.fail(f"{self.field(key)} must be [lo, hi] with 0 < lo < hi, got {self.raw[key]!r}")
        return v[0], v[1]

    def polynomial(self, key) -> tuple[float, ...]:
        """A coefficient list (descending powers), or a list of factor lists multiplied together."""
        v = self._get(key, _REQUIRED)
        factors = v if isinstance(v, list) and v and all(isinstance(f, list) for f in v) else [v]
        poly = np.array([1.0])
        for j, f in enumerate(factors):
            if not isinstance(f, list) or not f or any(
                isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in f
            ):
                where = self.field(key) + (f"[{j}]" if len(factors) > 1 else "")
                self.fail(f"{where} must be a non-empty list of finite numbers (descending powers of s "
                          f"or z), or a list of such factors, got {f!r}")
            poly = np.polymul(poly, np.asarray(f, dtype=float))
        if not np.any(poly != 0.0):
            self.fail(f"{self.field(key)} is the zero polynomial")
        return tuple(float(c) for c in np.trim_zeros(poly, "f"))

    def matrix(self, key, default=_REQUIRED) -> np.ndarray:
        """A list of equal-length rows of finite numbers as a 2-D float array."""
        v = self._get(key, default)
        rows = v if isinstance(v, list) else None
        if not rows or not all(isinstance(r, list) for r in rows) or len({len(r) for r in rows}) != 1:
            self.fail(f"{self.field(key)} must be a matrix: a list of rows of equal length, got {v!r}")
        try:
            M = np.array(rows, dtype=float)
        except (TypeError, ValueError):
            self.fail(f"{self.field(key)} must hold numbers only, got {v!r}")
        if not np.all(np.isfinite(M)) or any(isinstance(x, bool) for r in rows for x in r):
            self.fail(f"{self.field(key)} must hold finite numbers only, got {v!r}")
        return M

    def only(self, keys: tuple[str, ...], why: str) -> None:
        """Reject keys present in the table but not used by the chosen option ``why``."""
        extra = sorted(k for k in self.raw if k not in keys)
        if extra:
            self.fail(f"[{self.section}] key(s) {', '.join(map(repr, extra))} are not used with {why}; "
                      f"used: {', '.join(keys)}")

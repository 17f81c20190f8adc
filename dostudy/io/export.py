"""Export of a realized discrete-time filter (e.g. the DO ``C_DO`` after discretization).

* :func:`to_sos` -- a discrete SISO model -> second-order sections ``[b0 b1 b2 1 a1 a2]``
  (scipy's convention), float64, checked against the model on the unit circle;
* :func:`float32_sensitivity` -- how far the poles move when the coefficients are rounded to
  float32 (:class:`CoefficientSensitivity`);
* :func:`write_json` / :func:`read_json` -- coefficients in both precisions as exact decimal and
  hexadecimal strings, with a hash and the metadata;
* :func:`write_c_header` -- a self-contained C99 header: the coefficients, the number of
  sections, the sample time and a reference routine (direct form II transposed per section).

The model -> sections step (its rules and its accuracy check) is :mod:`.sos`.

File output is the business of this layer only (see :mod:`dostudy.io`).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ExportError, InvalidParameterError
from ..lti.sections import cascade_response
from ..validation import check_positive
from .sos import (
    SOS_FLOOR_FACTOR,
    SOS_RTOL,
    SOS_RTOL_MAX,
    SosAccuracy,
    sos_with_accuracy,
    to_sos,
    unit_circle_check_points,
)

__all__ = [
    "SOS_RTOL",
    "STABILITY_MARGIN",
    "C_TYPES",
    "CoefficientSensitivity",
    "SosFile",
    "to_sos",
    "float32_sensitivity",
    "coefficient_hash",
    "sos_with_accuracy",
    "SosAccuracy",
    "SOS_FLOOR_FACTOR",
    "SOS_RTOL_MAX",
    "write_json",
    "read_json",
    "write_c_header",
]

#: A float32 pole at ``|z| >= 1 - STABILITY_MARGIN`` is reported as too close to the unit circle.
STABILITY_MARGIN = 1e-6
#: C types of :func:`write_c_header` -> numpy dtype of the coefficients.
C_TYPES = {"double": np.float64, "float": np.float32}
#: Identifier of the JSON layout written by :func:`write_json`.
JSON_FORMAT = "dostudy.sos/1"
_CONVENTION = (
    "row i = [b0, b1, b2, a0, a1, a2] of H_i(z) = (b0 + b1 z^-1 + b2 z^-2) / (a0 + a1 z^-1 + a2 z^-2), "
    "a0 = 1; the filter is the cascade H_1 H_2 ... H_n, row 0 first"
)
_HASH_RULE = "sha256 of the row-major little-endian IEEE-754 bytes of the (n, 6) array"
_C_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


# ----------------------------------------------------------------------------- float32 sensitivity
@dataclass(frozen=True)
class CoefficientSensitivity:
    """What rounding the coefficients to float32 does to the poles and to the response.

    Attributes
    ----------
    max_pole_shift : float
        ``max |p32 - p64|`` over all poles, each float32 pole matched to its float64 pole within
        its section (dimensionless, in the z plane).
    section_pole_shift : tuple of float
        The same maximum, section by section.
    min_margin_float64, min_margin_float32 : float
        ``min (1 - |p|)`` over the poles of the float64 and of the float32 coefficients: the
        smallest distance to the unit circle, negative if a pole is outside it.
    outside_margin : bool
        Whether a float32 pole has ``|p| >= 1 - margin``.
    margin : float
        The margin of ``outside_margin`` (:data:`STABILITY_MARGIN` = 1e-6).
    response_error : float
        ``max |H32(z) - H64(z)| / max |H64(z)|`` on the unit circle: the relative gain error of
        the float32 coefficients (computed in float64, so without arithmetic rounding).
    """

    max_pole_shift: float
    section_pole_shift: tuple[float, ...]
    min_margin_float64: float
    min_margin_float32: float
    outside_margin: bool
    margin: float
    response_error: float


def _check_sos(sos) -> np.ndarray:
    arr = np.asarray(sos)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.shape[0] < 1:
        raise InvalidParameterError(
            f"sos must have the shape (n_sections, 6) with n_sections >= 1, got {arr.shape}; "
            "build it with to_sos"
        )
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError("sos contains NaN or inf")
    if np.any(arr[:, 3] != 1.0):
        raise InvalidParameterError(
            "every section needs a0 = 1 (scipy's normalization); divide the row by its a0"
        )
    return arr


def _section_poles(a1: float, a2: float) -> np.ndarray:
    return np.roots([1.0, a1, a2]) if a2 != 0.0 else np.array([-a1, 0.0], dtype=complex)


def _matched_shift(p64: np.ndarray, p32: np.ndarray) -> float:
    direct = np.max(np.abs(p32 - p64))
    swapped = np.max(np.abs(p32[::-1] - p64))
    return float(min(direct, swapped))


def float32_sensitivity(sos, *, margin: float = STABILITY_MARGIN) -> CoefficientSensitivity:
    """Pole and response changes when the sections ``sos`` are rounded to float32.

    The poles of each section are the roots of ``z^2 + a1 z + a2``, computed in float64 for the
    float64 coefficients and for ``sos.astype(float32)`` (widened exactly to float64).

    Parameters
    ----------
    sos : array_like
        Sections, shape ``(n, 6)``, ``a0 = 1`` (e.g. from :func:`to_sos`).
    margin : float
        Distance to the unit circle below which a float32 pole is flagged (default 1e-6).
    """
    sos = _check_sos(sos)
    margin = check_positive("margin", margin)
    sos32 = sos.astype(np.float32).astype(np.float64)
    shifts, p64_all, p32_all = [], [], []
    for r64, r32 in zip(sos, sos32, strict=True):
        p64, p32 = _section_poles(r64[4], r64[5]), _section_poles(r32[4], r32[5])
        shifts.append(_matched_shift(p64, p32))
        p64_all.append(p64)
        p32_all.append(p32)
    p64, p32 = np.concatenate(p64_all), np.concatenate(p32_all)
    z = unit_circle_check_points(p64)
    h64 = cascade_response(sos, z)
    h32 = cascade_response(sos32, z)
    ok = np.isfinite(h64) & np.isfinite(h32)
    peak = max(float(np.max(np.abs(h64[ok]))), 1e-300) if np.any(ok) else 1.0
    resp_err = float(np.max(np.abs(h32[ok] - h64[ok]))) / peak if np.any(ok) else math.inf
    m32 = float(np.min(1.0 - np.abs(p32)))
    return CoefficientSensitivity(
        max_pole_shift=float(max(shifts)),
        section_pole_shift=tuple(shifts),
        min_margin_float64=float(np.min(1.0 - np.abs(p64))),
        min_margin_float32=m32,
        outside_margin=bool(m32 <= margin),
        margin=margin,
        response_error=resp_err,
    )


# ----------------------------------------------------------------------------- JSON
def coefficient_hash(sos, dtype: str = "double") -> str:
    """SHA-256 (hex) of the coefficients in ``dtype`` ("double" or "float"), row-major little-endian."""
    np_type = _c_type(dtype)
    arr = _check_sos(sos).astype(np_type).astype(np.dtype(np_type).newbyteorder("<"))
    return hashlib.sha256(np.ascontiguousarray(arr).tobytes()).hexdigest()


def _c_type(dtype: str):
    if dtype not in C_TYPES:
        raise InvalidParameterError(f"unknown dtype {dtype!r}; use one of {tuple(C_TYPES)}")
    return C_TYPES[dtype]


def _strings(arr: np.ndarray) -> dict:
    # repr of a Python float is the shortest decimal that reads back to the same double; a float32
    # value is widened exactly to a double first, so its string reads back exactly as a double too
    return {
        "decimal": [[repr(float(v)) for v in row] for row in arr],
        "hex": [[float(v).hex() for v in row] for row in arr],
    }


@dataclass(frozen=True)
class SosFile:
    """Contents of a file written by :func:`write_json`.

    Attributes
    ----------
    sos : numpy.ndarray
        Float64 sections, bit-identical to those written.
    sos32 : numpy.ndarray
        Float32 sections (``sos.astype(float32)`` at writing), bit-identical.
    sample_time_s : float
        Sample time [s].
    meta : dict
        The metadata given to :func:`write_json`.
    """

    sos: np.ndarray
    sos32: np.ndarray
    sample_time_s: float
    meta: dict


def write_json(path, sos, meta: Mapping) -> Path:
    """Write the sections in float64 and float32 with their metadata to a JSON file.

    Each precision is stored twice, as shortest round-trip decimal strings (``repr``; a float32
    value as the decimal of its exact double) and as ``float.hex`` strings, with the SHA-256 of
    its bytes (:func:`coefficient_hash`).  :func:`read_json` checks all three agree.

    Parameters
    ----------
    path : str or pathlib.Path
        Output file (its folder is created).
    sos : array_like
        Sections, shape ``(n, 6)``, ``a0 = 1``.
    meta : mapping
        JSON-serializable metadata; ``"sample_time_s"`` [s] (> 0) is required, names (e.g.
        ``"name"``, ``"input"``, ``"output"``) are recommended.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    sos = _check_sos(sos)
    meta = dict(meta)
    if "sample_time_s" not in meta:
        raise InvalidParameterError("meta needs 'sample_time_s' [s], the rate the filter was designed for")
    dt = check_positive("meta['sample_time_s']", meta["sample_time_s"])
    meta["sample_time_s"] = dt
    try:
        json.dumps(meta, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(
            f"meta must be JSON-serializable (str, finite numbers, lists, dicts): {exc}"
        ) from exc
    doc = {
        "format": JSON_FORMAT,
        "convention": _CONVENTION,
        "hash_rule": _HASH_RULE,
        "n_sections": int(sos.shape[0]),
        "sample_time_s": dt,
        "meta": meta,
        "float64": {**_strings(sos), "sha256": coefficient_hash(sos, "double")},
        "float32": {
            **_strings(sos.astype(np.float32)),
            "sha256": coefficient_hash(sos, "float"),
        },
    }
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return p


def _parse(block: dict, np_type, what: str, path: Path) -> np.ndarray:
    dec = np.array([[float(s) for s in row] for row in block["decimal"]], dtype=np.float64)
    hx = np.array([[float.fromhex(s) for s in row] for row in block["hex"]], dtype=np.float64)
    if dec.shape != hx.shape or not np.array_equal(dec, hx):
        raise ExportError(f"{path}: the decimal and hex {what} coefficients differ; the file was edited")
    arr = dec.astype(np_type)
    if not np.array_equal(arr.astype(np.float64), dec):
        raise ExportError(f"{path}: the {what} coefficients are not exact {what} values; the file was edited")
    digest = hashlib.sha256(np.ascontiguousarray(arr.astype(np.dtype(np_type).newbyteorder("<"))).tobytes())
    if digest.hexdigest() != block["sha256"]:
        raise ExportError(f"{path}: the {what} coefficients do not match their sha256; the file is corrupt")
    return arr


def read_json(path) -> SosFile:
    """Read a file written by :func:`write_json`, checking its strings and hashes.

    Raises
    ------
    ExportError
        Missing file, not this format, or coefficients that disagree with their hash or with
        each other.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ExportError(f"cannot read the filter file {p}: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != JSON_FORMAT:
        raise ExportError(f"{p} is not a {JSON_FORMAT} file; write it with dostudy.io.export.write_json")
    try:
        sos = _parse(doc["float64"], np.float64, "float64", p)
        sos32 = _parse(doc["float32"], np.float32, "float32", p)
        dt, meta = float(doc["sample_time_s"]), dict(doc["meta"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ExportError(f"{p}: missing or malformed entry ({exc}); rewrite it with write_json") from exc
    if not np.array_equal(sos.astype(np.float32), sos32):
        raise ExportError(f"{p}: the float32 coefficients are not the rounded float64 ones")
    return SosFile(sos, sos32, dt, meta)


# ----------------------------------------------------------------------------- C header
def _c_literal(value: float, dtype: str) -> str:
    """Shortest decimal C literal that reads back to exactly this value in ``dtype``.

    For ``float``, ``str(numpy.float32)`` is the shortest decimal that rounds to this float32,
    and the ``f`` suffix makes the compiler round it to float directly (not through double).
    """
    if dtype == "float":
        return f"{np.float32(value)!s}f"
    return repr(float(value))


def _c_header_text(sos: np.ndarray, name: str, dtype: str, dt: float) -> str:
    np_type = _c_type(dtype)
    coef = sos.astype(np_type)
    n = coef.shape[0]
    up = name.upper()
    rows = ",\n".join(
        "    {" + ", ".join(_c_literal(float(v), dtype) for v in row) + "}" for row in coef
    )
    return f"""\
/*
 * {name}.h -- second-order-section filter exported by dostudy.io.export (do not edit by hand).
 *
 * Sections: {n}, coefficients in {dtype} (C99, self-contained: every function is static inline).
 * Sample time: {dt!r} s.  SHA-256 of the coefficients ({_HASH_RULE}):
 *   {coefficient_hash(sos, dtype)}
 *
 * Section i is H_i(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) (scipy's sos
 * convention, row [b0, b1, b2, a0, a1, a2] with a0 = 1); the filter is H_0 H_1 ... H_{n - 1},
 * section 0 first, and equals scipy.signal.sosfilt(sos, x) up to rounding.
 *
 * Use:
 *   {name}_state st;
 *   {name}_init(&st);                  // zero state
 *   for (...) y = {name}_step(&st, x); // one sample in, one sample out
 */
#ifndef {up}_H
#define {up}_H

/** Number of second-order sections. */
#define {up}_N_SECTIONS {n}
/** Sample time [s] the filter was designed for. */
#define {up}_SAMPLE_TIME_S {dt!r}

/** Coefficients, one row [b0, b1, b2, a0 (= 1), a1, a2] per section. */
static const {dtype} {name}_sos[{up}_N_SECTIONS][6] = {{
{rows}
}};

/** Filter state: the two delay registers of each section (direct form II transposed). */
typedef struct {{
    {dtype} s[{up}_N_SECTIONS][2];
}} {name}_state;

/** Reset the state to zero (the filter's rest). */
static inline void {name}_init({name}_state *st)
{{
    int i;
    for (i = 0; i < {up}_N_SECTIONS; ++i) {{
        st->s[i][0] = 0;
        st->s[i][1] = 0;
    }}
}}

/** Filter one input sample x; returns the output sample. */
static inline {dtype} {name}_step({name}_state *st, {dtype} x)
{{
    int i;
    for (i = 0; i < {up}_N_SECTIONS; ++i) {{
        const {dtype} *c = {name}_sos[i];
        /* direct form II transposed: y = b0 x + s0; s0' = b1 x - a1 y + s1; s1' = b2 x - a2 y */
        const {dtype} y = c[0] * x + st->s[i][0];
        st->s[i][0] = c[1] * x - c[4] * y + st->s[i][1];
        st->s[i][1] = c[2] * x - c[5] * y;
        x = y; /* the output of this section is the input of the next */
    }}
    return x;
}}

#endif /* {up}_H */
"""


def write_c_header(path, sos, *, name: str, sample_time_s: float, dtype: str = "double") -> Path:
    """Write a self-contained C99 header with the sections and a reference filter routine.

    The header defines ``NAME_N_SECTIONS``, ``NAME_SAMPLE_TIME_S`` [s], the coefficient array
    ``NAME_sos`` (in ``dtype``, float32 values are ``sos.astype(float32)``), the state struct
    ``NAME_state`` and the ``static inline`` routines ``NAME_init(&st)`` and
    ``y = NAME_step(&st, x)`` (direct form II transposed per section, as
    :func:`scipy.signal.sosfilt`), with ``NAME`` upper-cased in the macros.

    Parameters
    ----------
    path : str or pathlib.Path
        Output file (its folder is created), conventionally ``NAME.h``.
    sos : array_like
        Float64 sections, shape ``(n, 6)``, ``a0 = 1`` (e.g. from :func:`to_sos`).
    name : str
        C identifier prefixing every symbol.
    sample_time_s : float
        Sample time [s].
    dtype : {"double", "float"}
        C type of the coefficients, the state and the arithmetic.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    sos = _check_sos(sos)
    _c_type(dtype)
    if not isinstance(name, str) or not _C_NAME.match(name):
        raise InvalidParameterError(f"name must be a C identifier ([A-Za-z_][A-Za-z0-9_]*), got {name!r}")
    dt = check_positive("sample_time_s", sample_time_s)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(_c_header_text(sos, name, dtype, dt), encoding="utf-8")
    return p

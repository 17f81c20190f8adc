"""The rules that grade the claims table: each status comes from one of these functions.

The rules (each named in the table's ``rule`` column by :data:`RULES`):

``rel``
    reproduced when within :data:`REL_TOL` (5 %) of the paper's value; partly when within a
    factor :data:`PARTLY_FACTOR` (2) and of the same sign; otherwise not reproduced.
``db``
    reproduced within :data:`DB_TOL` (1 dB); partly within :data:`DB_TOL_PARTLY` (6 dB, a
    factor 2 in amplitude); otherwise not reproduced.
``band``
    reproduced when each edge is within one-third octave (a factor :data:`BAND_FACTOR` =
    2^(1/3)) of the paper's edge; partly when each edge is within a factor 2; otherwise (or no
    band) not reproduced.  (An overlap alone is no longer "partly": 1 Hz-1.82 kHz against
    500 Hz-3 kHz has a lower edge 9 octaves off.)
``exact``
    reproduced when equal (an order).
``yes/no``
    a qualitative statement: reproduced when the measured answer is the paper's.
``readings``
    a qualitative statement that depends on how it is read (e.g. Proposition 2's "the same
    filter" at the same -3 dB frequency or at the same tau): reproduced when every stated
    reading gives the paper's answer, partly when some do, otherwise not reproduced.
``range``
    a statement about a frequency range below a band edge ("worse below the band"):
    reproduced when the effect reaches up to within a factor :data:`RANGE_FACTOR` (2) of the
    edge, partly when it exists only further below, otherwise not reproduced.
"""

from __future__ import annotations

import math

__all__ = [
    "STATUSES",
    "CHECK_STATUSES",
    "RULES",
    "REL_TOL",
    "PARTLY_FACTOR",
    "DB_TOL",
    "DB_TOL_PARTLY",
    "BAND_FACTOR",
    "RANGE_FACTOR",
    "status_rel",
    "status_db",
    "status_band",
    "status_exact",
    "status_yes_no",
    "status_readings",
    "status_range",
]

STATUSES = ("reproduced", "partly", "not reproduced")
CHECK_STATUSES = ("pass", "fail")
#: Tolerances of the rules.
REL_TOL = 0.05
PARTLY_FACTOR = 2.0
DB_TOL, DB_TOL_PARTLY = 1.0, 6.0
BAND_FACTOR = 2.0 ** (1.0 / 3.0)
#: The rules as named in column ``rule`` (each defined in the module docstring and on the claims page).
RULES = {
    "rel": "5 % / factor 2",
    "db": "1 dB / 6 dB",
    "band": "1/3 octave / factor 2",
    "exact": "exact",
    "yes/no": "yes/no",
    "readings": "every reading / some",
    "range": "up to the edge / below it",
}


def status_rel(value: float, target: float) -> str:
    """Rule ``rel`` (see the module docstring)."""
    if not (math.isfinite(value) and math.isfinite(target)) or target == 0:
        return STATUSES[2]
    if abs(value / target - 1.0) <= REL_TOL:
        return STATUSES[0]
    ratio = value / target
    if 1.0 / PARTLY_FACTOR <= ratio <= PARTLY_FACTOR:
        return STATUSES[1]
    return STATUSES[2]


def status_db(value: float, target: float) -> str:
    """Rule ``db``."""
    e = abs(value - target)
    return STATUSES[0] if e <= DB_TOL else STATUSES[1] if e <= DB_TOL_PARTLY else STATUSES[2]


def status_band(band, target) -> str:
    """Rule ``band``: ``band`` and ``target`` are ``(lo, hi)`` [Hz]; ``band`` may be None."""
    if band is None:
        return STATUSES[2]
    lo, hi = band
    tlo, thi = target
    worst = max(max(lo / tlo, tlo / lo), max(hi / thi, thi / hi))
    if worst <= BAND_FACTOR * (1 + 1e-12):
        return STATUSES[0]
    if worst <= 2.0:
        return STATUSES[1]
    return STATUSES[2]


def status_exact(value, target) -> str:
    """Rule ``exact``."""
    return STATUSES[0] if value == target else STATUSES[2]


#: How close below a band edge an effect must reach for the ``range`` rule (a factor) [-].
RANGE_FACTOR = 2.0


def status_readings(answers) -> str:
    """``readings`` rule: each element says whether one reading gives the paper's answer."""
    answers = [bool(a) for a in answers]
    if not answers:
        raise ValueError("status_readings needs at least one reading")
    if all(answers):
        return STATUSES[0]
    return STATUSES[1] if any(answers) else STATUSES[2]


def status_range(up_to_hz: float, edge_hz: float) -> str:
    """``range`` rule: an effect seen up to ``up_to_hz`` (0: nowhere) below a band edge [Hz]."""
    if not up_to_hz > 0:
        return STATUSES[2]
    return STATUSES[0] if up_to_hz * RANGE_FACTOR >= edge_hz else STATUSES[1]


def status_yes_no(measured: bool, paper: bool) -> str:
    """Rule ``yes/no``."""
    return STATUSES[0] if bool(measured) == bool(paper) else STATUSES[2]

"""Output of the study: figures (:mod:`.plotting`, matplotlib), recordings (:mod:`.recording`, rerun)
and exported filters (:mod:`.export`: second-order sections, JSON and a C header).

The only layer that imports matplotlib or rerun, and the only one that writes files; nothing in
dostudy imports it (the notebooks do).  The figure and recording modules are imported on their
own (``from dostudy.io import plotting``); the export names are re-exported here.
"""

from .export import (
    CoefficientSensitivity,
    SosFile,
    coefficient_hash,
    float32_sensitivity,
    read_json,
    to_sos,
    write_c_header,
    write_json,
)

__all__ = [
    "CoefficientSensitivity",
    "SosFile",
    "coefficient_hash",
    "float32_sensitivity",
    "read_json",
    "to_sos",
    "write_c_header",
    "write_json",
]

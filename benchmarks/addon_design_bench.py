"""Benchmark of the certified add-on DO design on the NSS benchmark (dostudy.studies.nss.improved).

Workload per parameter version: building the design problem (every case's lifted response, the
disturbance spectra and the perturbation responses on the 8192-point grid) and the design itself
(four frozen-denominator cone programs with the certificate and the sensitivity limit), i.e.
:func:`~dostudy.studies.nss.improved.design_problem` and
:func:`~dostudy.studies.nss.improved.improved_design`.  Reported: the median wall time of
``repeats`` runs of each stage; the peer in the same run is the evaluation of the reference
controller's stationary NRPE on every case (one Lyapunov solve per channel and case), the cost of
the check that every design must pass anyway.

Usage::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python benchmarks/addon_design_bench.py [--repeats R]

Writes ``data/benchmarks/addon_design.csv``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import pandas as pd

from dostudy.studies.nss import reference_design
from dostudy.studies.nss.disturbances import load_disturbance_parameters
from dostudy.studies.nss.evaluation import stationary_nrpe_3sigma
from dostudy.studies.nss.improved import design_problem, improved_design, realized_case_loops


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--versions", default="2,1")
    args = ap.parse_args()
    params = load_disturbance_parameters()
    rows = []
    for version in (int(v) for v in args.versions.split(",")):
        setup, design, peer = [], [], []
        for _ in range(args.repeats):
            design_problem.cache_clear()
            setup.append(_time(lambda v=version: design_problem(v)))
            design.append(_time(lambda v=version: improved_design(v)))
            ref = reference_design(version).slow_controller
            peer.append(_time(lambda v=version, k=ref: [stationary_nrpe_3sigma(c, params)
                                                        for c in realized_case_loops(k, v)]))
        row = {"version": version, "setup_s": statistics.median(setup), "design_s": statistics.median(design),
               "reference_check_s": statistics.median(peer), "repeats": args.repeats}
        row["total_s"] = row["setup_s"] + row["design_s"]
        row["total_over_check"] = row["total_s"] / row["reference_check_s"]
        rows.append(row)
        print(row, flush=True)
    out = Path("data/benchmarks")
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(out / "addon_design.csv", index=False)


if __name__ == "__main__":
    main()

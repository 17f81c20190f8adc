"""Benchmark of dostudy.simulation against control.forced_response (same run, same machine).

Workload: the HDD loop with the conventional DO (Butterworth Q at 1 kHz, parallel
structure), disturbance -> PES ``y``, seeded white disturbance at 200 kHz.  For each method
the median wall time of ``repeats`` runs is reported, together with the agreement with the
peer (FOH, which is python-control's input convention) on the same samples.

Usage::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/simulation_bench.py [--samples N] [--repeats R]

Writes ``data/benchmarks/simulation_bench.csv`` and ``.md``.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import control
import numpy as np
import pandas as pd
import scipy
from dostudy.modelling import hdd_models

from dostudy import loops, simulation

OUT = Path(__file__).resolve().parent.parent / "data" / "benchmarks"


def _median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--peer-repeats", type=int, default=3)
    ap.add_argument("--skip-proposed", action="store_true", help="only the conventional-DO loop")
    args = ap.parse_args()

    m = hdd_models()
    outer = loops.outer_loop(m.P_n, m.P_id)
    do = loops.conventional_do(m.P_n, bandwidth_hz=1000.0)
    workloads = {"conventional DO": loops.closed_loop(m.P_id, outer.C, do)}
    if not args.skip_proposed:
        from dostudy import analysis

        workloads["proposed DO"] = analysis.build_study().loops["proposed"]
    fs = simulation.DEFAULT_FS_HZ
    n = int(args.samples)
    d = simulation.random_disturbance(n, fs, seed=simulation.DEFAULT_SEED)
    t = np.arange(n) / fs
    rows = []
    for label, cl in workloads.items():
        rows += _bench(label, cl.transfer("y"), d, t, fs, n, args)
    _write(rows, n, fs)


def _bench(label, G, d, t, fs, n, args) -> list[dict]:
    loop = f"{label} ({G.nstates} states)"
    t_peer, y_peer = _median_time(lambda: control.forced_response(G, t, d).outputs, args.peer_repeats)
    scale = float(np.max(np.abs(y_peer)))
    rows = [
        dict(
            loop=loop,
            method="control.forced_response",
            hold="foh",
            samples=n,
            repeats=args.peer_repeats,
            median_s=t_peer,
            max_rel_diff_vs_peer=0.0,
            note="peer",
        )
    ]
    for method in ("schur", "sos"):
        for hold in ("zoh", "foh"):
            if method == "sos" and hold == "foh":
                continue  # sos starts from a zero filter state (see simulate)

            def run(method=method, hold=hold):
                return simulation.simulate(G, d, fs, hold=hold, method=method)[G.output_labels[0]]

            row = dict(loop=loop, method=f"dostudy.simulate[{method}]", hold=hold, samples=n)
            try:
                tm, y = _median_time(run, args.repeats)
            except simulation.SimulationError as exc:
                rows.append(
                    dict(
                        row,
                        repeats=0,
                        median_s=float("nan"),
                        max_rel_diff_vs_peer=float("nan"),
                        note=f"refused by its accuracy check: {exc}"[:100],
                    )
                )
                continue
            diff = float(np.max(np.abs(y - y_peer)) / scale) if hold == "foh" else float("nan")
            rows.append(
                dict(
                    row,
                    repeats=args.repeats,
                    median_s=tm,
                    max_rel_diff_vs_peer=diff,
                    note="" if hold == "foh" else "ZOH: not comparable with the FOH peer",
                )
            )
    return rows


def _write(rows, n, fs) -> None:
    df = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    df.to_csv(OUT / "simulation_bench.csv", index=False)
    env = (
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"control {control.__version__}, {platform.machine()}, OPENBLAS_NUM_THREADS=1"
    )
    lines = [
        "# Simulation benchmark",
        "",
        f"HDD loops, d -> y, {n} samples at {fs:.0f} Hz; {env}.",
        "",
        "| loop | method | hold | repeats | median time [s] | max diff vs peer (rel. to peak) | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        dtxt = "n.a." if np.isnan(r["max_rel_diff_vs_peer"]) else f"{r['max_rel_diff_vs_peer']:.1e}"
        ttxt = "n.a." if np.isnan(r["median_s"]) else f"{r['median_s']:.3f}"
        lines.append(
            f"| {r['loop']} | {r['method']} | {r['hold']} | {r['repeats']} | {ttxt} | {dtxt} | {r['note']} |"
        )
    (OUT / "simulation_bench.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

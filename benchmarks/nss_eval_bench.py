"""Benchmark of the NSS HDD benchmark evaluation (dostudy.studies.nss) against sample-by-sample peers.

Workload: the reference PID + notch design on every v2 case (18 models x 3 loop gains = 54),
1000 revolutions (220 001 PES samples per case): stability, margins, PES simulation and metrics,
i.e. :func:`dostudy.studies.nss.reference.evaluate_cases`.  Reported: the median wall time of
``repeats`` runs (disturbance generation included).

Peers, in the same run, on one case (v2 model 1, loop gain 1), extrapolated linearly to 54 cases
of 220 001 samples:

* ``simulate_multirate_direct``: the Simulink wiring stepped at Tu in plain Python (each block
  with its own state), run on ``--direct-samples`` PES samples;
* ``scipy.signal.dlsim`` of the lifted Ts closed loop, full length.

Both peers are also compared with the lifted simulation on the samples they computed.

Usage::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python benchmarks/nss_eval_bench.py [--repeats R]

Writes ``data/benchmarks/nss_eval.csv`` and ``.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import pandas as pd
import scipy
from scipy import signal

from dostudy.models.nss import nss_plants
from dostudy.studies.nss.disturbances import generate_disturbances
from dostudy.studies.nss.loop import build_case_loop, simulate_multirate_direct, simulate_pes
from dostudy.studies.nss.reference import evaluate_cases, reference_notch_chain, reference_pid

OUT = Path(__file__).resolve().parent.parent / "data" / "benchmarks"
N_CASES = 54


def _median_time(fn, repeats: int) -> tuple[float, list[float], object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--direct-samples", type=int, default=4000)
    args = ap.parse_args()

    median, times, res = _median_time(lambda: evaluate_cases(2, revolutions=1000), args.repeats)
    n_total = 1000 * 220 + 1

    plants = nss_plants(2)
    p = plants.params
    ks, kf = reference_pid(p.sample_time), reference_notch_chain(p.input_sample_time)
    kw = dict(sample_time=p.sample_time, input_sample_time=p.input_sample_time,
              input_delay=plants.input_delay, loop_gain=1.0, slow_controller=ks, fast_controller=kf)
    case = build_case_loop(plants.P_f, **kw)
    d = generate_disturbances(timing=p)
    d_out, force = np.append(d.output_disturbance, 0.0), np.append(d.force, [0.0, 0.0])
    t_lift, _, pes = _median_time(lambda: simulate_pes(case, d_out, force), args.repeats)

    nd = args.direct_samples
    def direct():
        return simulate_multirate_direct(plants.P_f, output_disturbance=d_out[:nd], force=force[: 2 * nd],
                                         **kw)

    t_direct, _, pes_direct = _median_time(direct, 1)
    cl = case.closed_loop
    W = np.vstack([d_out, force.reshape(-1, 2).T]).T
    t_dlsim, _, out = _median_time(lambda: signal.dlsim((cl.A, cl.B, cl.C[:1], cl.D[:1], cl.dt), W), 1)
    pes_dlsim = out[1][:, 0]
    peak = float(np.max(np.abs(pes)))
    rows = [
        {"method": "evaluate_cases (lifted, modal lfilter)", "scope": f"{N_CASES} cases x {n_total} samples",
         "repeats": args.repeats, "time_s": median, "time_54_cases_s": median,
         "max_diff_rel_peak": np.nan, "note": "runs [s]: " + ", ".join(f"{t:.2f}" for t in times)},
        {"method": "simulate_pes (one case)", "scope": f"1 case x {n_total} samples", "repeats": args.repeats,
         "time_s": t_lift, "time_54_cases_s": N_CASES * t_lift, "max_diff_rel_peak": 0.0,
         "note": "reference of the peers' differences"},
        {"method": "simulate_multirate_direct (Python loop at Tu)", "scope": f"1 case x {nd} samples",
         "repeats": 1, "time_s": t_direct, "time_54_cases_s": N_CASES * t_direct * n_total / nd,
         "max_diff_rel_peak": float(np.max(np.abs(pes_direct - pes[:nd])) / peak), "note": "extrapolated"},
        {"method": "scipy.signal.dlsim (lifted closed loop)", "scope": f"1 case x {n_total} samples",
         "repeats": 1, "time_s": t_dlsim, "time_54_cases_s": N_CASES * t_dlsim,
         "max_diff_rel_peak": float(np.max(np.abs(pes_dlsim - pes)) / peak), "note": "extrapolated"},
    ]
    df = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    df.to_csv(OUT / "nss_eval.csv", index=False)
    s = res.summary
    load = os.getloadavg()
    lines = [
        "# NSS HDD benchmark evaluation: timing",
        "",
        f"Reference PID + notch design, parameter version 2, {N_CASES} cases, 1000 revolutions; python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{platform.machine()}, {os.cpu_count()} cores, OPENBLAS_NUM_THREADS="
        f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, load average {load[0]:.2f} / {load[1]:.2f} "
        "(shared machine).",
        "",
        "| method | scope | repeats | median time [s] | extrapolated to 54 cases [s] "
        "| max diff (rel. to peak) | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        diff = "" if np.isnan(r["max_diff_rel_peak"]) else f"{r['max_diff_rel_peak']:.1e}"
        lines.append(f"| {r['method']} | {r['scope']} | {r['repeats']} | {r['time_s']:.3f} | "
                     f"{r['time_54_cases_s']:.1f} | {diff} | {r['note']} |")
    lines += ["", f"Result of the timed run (stable {int(s.loc['mean', 'n_stable'])}/{N_CASES}): mean NRPE "
              f"3 sigma {s.loc['mean', 'nrpe_3sigma']:.3f} %TP, worst {s.loc['worst', 'nrpe_3sigma']:.3f}; "
              f"mean RPEpp {s.loc['mean', 'rpe_pp']:.3f} %TP, worst {s.loc['worst', 'rpe_pp']:.3f}.", ""]
    (OUT / "nss_eval.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()

"""Wall-clock targets that the unit tests used to assert, measured here instead.

Run ``python benchmarks/wallclock_bench.py [--repeats N]``. Each case is the named unit test, run in
its own ``pytest`` process (one BLAS thread); the time is that process's wall time, its start-up
(about 3 s of imports) included, so a case meets its target when the median is below it. Writes
``data/benchmarks/wallclock.csv`` and ``wallclock.md`` (machine, load average, table).

A timed unit test fails on a loaded machine and passes on an idle one: a target is a measurement,
not a check of correctness (the tests keep every functional assertion).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "data" / "benchmarks"

#: (test node id, target [s], what it measures)
CASES = (
    ("tests/synthesis/test_riccati.py::TestRiccatiHinfsyn::test_singular_plant_refused_fast", 1.0,
     "a singular plant refused by the rank check before any solve"),
    ("tests/synthesis/test_riccati.py::TestRiccatiHinfsyn::test_ill_posed_plant_times_out", 6.0,
     "the sb10ad guard ends a call that does not return (timeout 2 s)"),
    ("tests/synthesis/test_hinfsyn.py::test_the_lmi_call_is_time_bounded", 5.0,
     "the guarded LMI child ended at its 0.01 s timeout"),
    ("tests/synthesis/test_lmi.py::test_24_state_regular_plant_matches_riccati", 120.0,
     "LMI synthesis of a 24-state regular plant"),
    ("tests/synthesis/test_lmi.py::test_48_state_plant", 60.0, "LMI synthesis of a 48-state plant"),
    ("tests/synthesis/test_nss_lmi.py", 30.0, "LMI synthesis of the NSS HDD problem (16 states)"),
    ("tests/cli/test_cli_nss.py::test_nss_run_succeeds_within_two_minutes", 120.0,
     "the README's NSS design command, end to end"),
)


def run_case(node: str) -> tuple[float, int]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", node], cwd=ROOT,
                       env=env, capture_output=True, text=True, check=False)
    return time.perf_counter() - t0, r.returncode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    rows = []
    load0 = os.getloadavg()
    for node, target, what in CASES:
        runs = [run_case(node) for _ in range(a.repeats)]
        times = [t for t, _ in runs]
        ok = all(rc == 0 for _, rc in runs)
        med = statistics.median(times)
        runs_s = " / ".join(f"{t:.1f}" for t in times)
        rows.append({"case": node, "what": what, "median_s": round(med, 2), "runs_s": runs_s,
                     "target_s": target, "meets_target": bool(med <= target), "test_passed": ok})
        verdict = "passed" if ok else "FAILED"
        print(f"{node}: median {med:.1f} s (target {target:g} s), test {verdict}", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "wallclock.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    load1 = os.getloadavg()
    lines = ["# Wall-clock targets (formerly asserted in unit tests)", "",
             f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the "
             f"end; {a.repeats} runs per case, each a fresh pytest process (about 3 s of start-up "
             "included).", "",
             "| case | what | median [s] | runs [s] | target [s] | meets target |",
             "|---|---|---|---|---|---|"]
    lines += [f"| `{r['case']}` | {r['what']} | {r['median_s']} | {r['runs_s']} | {r['target_s']:g} "
              f"| {'yes' if r['meets_target'] else 'no'} |" for r in rows]
    (OUT / "wallclock.md").write_text("\n".join(lines) + "\n")
    return 0 if all(r["test_passed"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Per-notebook (and per-cell) execution times of the study, measured, not asserted.

Each notebook of ``book/_toc.yml`` is executed with nbclient in its own folder, as
``tools/run_study.py`` does, but its outputs are **not** written back (the committed outputs stay
what nbval checks).  The recordings a notebook writes are rewritten in ``book/recordings/``.

Writes ``data/benchmarks/notebook_runtime.csv`` (``notebook``, ``seconds``, ``cells``,
``slowest_cell``, ``slowest_cell_seconds``), ``notebook_runtime_cells.csv`` (``notebook``,
``cell``, ``seconds``: every code cell) and ``notebook_runtime.md`` (the machine, its load before
and after, the revision, the table).  With ``--only`` the rows of the other notebooks are kept
from the previous run (their ``measured`` column says when).

Usage::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/notebook_runtime.py [--only NAME ...]
        [--timeout SECONDS] [--no-write]

Run it alone on the machine: the times are wall-clock.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "data" / "benchmarks"
sys.path.insert(0, str(ROOT / "tools"))

from run_study import StudyError, execute, notebooks_in_toc, select_notebooks  # noqa: E402

#: Target of issue 22 for one notebook on the 2-core reference machine [s].
NOTEBOOK_TARGET_S = 120.0


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _revision() -> str:
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "dostudy", "notebooks"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return rev + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _cell_seconds(cell) -> float | None:
    timing = cell.get("metadata", {}).get("execution", {})
    start, end = timing.get("iopub.execute_input"), timing.get("shell.execute_reply")
    if not (start and end):
        return None
    t0 = dt.datetime.fromisoformat(start.replace("Z", "+00:00"))
    t1 = dt.datetime.fromisoformat(end.replace("Z", "+00:00"))
    return (t1 - t0).total_seconds()


def time_notebook(path: Path, timeout: int) -> tuple[float, list[tuple[int, float]]]:
    """Execute ``path`` (outputs discarded); return (wall seconds, [(code cell index, seconds)])."""
    import nbformat

    nb = nbformat.read(path, as_version=4)
    wall = execute(nb, path, timeout, record_timing=True)
    cells = []
    for index, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            seconds = _cell_seconds(cell)
            if seconds is not None:
                cells.append((index, seconds))
    return wall, cells


def _read_rows(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _write_csv(path: Path, rows: list[dict], fields: list[str]) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", help="time only these notebooks (file name or stem)")
    ap.add_argument("--timeout", type=int, default=1800, help="per-cell time limit [s] (default %(default)s)")
    ap.add_argument("--no-write", action="store_true", help="print the times, write nothing")
    args = ap.parse_args(argv)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        notebooks = select_notebooks(args.only)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    load_before = os.getloadavg()
    stamp = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    revision = _revision()
    new_rows, new_cells = {}, {}
    for nb in notebooks:
        print(f"==> {nb.name} ...", flush=True)
        wall, cells = time_notebook(nb, args.timeout)
        slowest = max(cells, key=lambda c: c[1]) if cells else (-1, 0.0)
        new_rows[nb.name] = {
            "notebook": nb.name,
            "seconds": f"{wall:.1f}",
            "cells": len(cells),
            "slowest_cell": slowest[0],
            "slowest_cell_seconds": f"{slowest[1]:.1f}",
            "measured": f"{stamp} at {revision}",
        }
        new_cells[nb.name] = [{"notebook": nb.name, "cell": i, "seconds": f"{s:.2f}"} for i, s in cells]
        print(f"    {wall:.1f} s (slowest: cell {slowest[0]}, {slowest[1]:.1f} s)", flush=True)
    load_after = os.getloadavg()
    if args.no_write:
        return 0
    OUT.mkdir(parents=True, exist_ok=True)
    order = [nb.name for nb in notebooks_in_toc()]
    old = {r["notebook"]: r for r in _read_rows(OUT / "notebook_runtime.csv") if r["notebook"] in order}
    old.update(new_rows)
    rows = [old[name] for name in order if name in old]
    fields = ["notebook", "seconds", "cells", "slowest_cell", "slowest_cell_seconds", "measured"]
    _write_csv(OUT / "notebook_runtime.csv", rows, fields)
    old_cells = [r for r in _read_rows(OUT / "notebook_runtime_cells.csv") if r["notebook"] not in new_cells]
    cell_rows = sorted(
        old_cells + [r for rs in new_cells.values() for r in rs],
        key=lambda r: (order.index(r["notebook"]) if r["notebook"] in order else 99, int(r["cell"])),
    )
    _write_csv(OUT / "notebook_runtime_cells.csv", cell_rows, ["notebook", "cell", "seconds"])
    total = sum(float(r["seconds"]) for r in rows)
    over = [r["notebook"] for r in rows if float(r["seconds"]) > NOTEBOOK_TARGET_S]
    lines = [
        "# Notebook runtime",
        "",
        f"Written by `benchmarks/notebook_runtime.py` ({stamp}, revision {revision}).",
        f"Machine: {_cpu_model()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}.",
        f"Load average (1/5/15 min) before: {load_before[0]:.2f}/{load_before[1]:.2f}/{load_before[2]:.2f}, "
        f"after: {load_after[0]:.2f}/{load_after[1]:.2f}/{load_after[2]:.2f}.",
        "",
        "Wall-clock seconds of one nbclient execution of each notebook (kernel start included), its slowest",
        "code cell, and when the row was measured (rows not re-run keep their earlier measurement).",
        "",
        "| notebook | seconds | code cells | slowest cell | its seconds | measured |",
        "|---|---:|---:|---:|---:|---|",
    ]
    lines += [
        f"| {r['notebook']} | {r['seconds']} | {r['cells']} | {r['slowest_cell']} | "
        f"{r['slowest_cell_seconds']} | {r['measured']} |"
        for r in rows
    ]
    lines += [
        "",
        f"Total: {total:.0f} s. Over the {NOTEBOOK_TARGET_S:.0f} s target of one notebook: "
        + (", ".join(over) if over else "none")
        + ".",
        "",
    ]
    (OUT / "notebook_runtime.md").write_text("\n".join(lines))
    print(f"wrote {OUT / 'notebook_runtime.csv'} (total {total:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Run the study: execute the book's notebooks in order, in place, with progress lines.

The order is the order of the notebook entries in ``book/_toc.yml``.  Each notebook is
executed with nbclient in its own folder (``notebooks/``), its outputs are written back
to the ``.ipynb`` (the committed outputs that nbval checks and the book renders), and the
recordings it declares with ``{rerun-viewer} NAME.rrd`` in a markdown cell must exist and
be newer than the run's start, or the run fails.

Usage::

    .venv/bin/python tools/run_study.py [--only NAME ...] [--timeout SECONDS] [--list]
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
RECORDINGS = BOOK / "recordings"

#: ``{rerun-viewer} NAME.rrd`` at the start of a MyST directive fence.
VIEWER_DIRECTIVE = re.compile(r"^(`{3,}|:{3,})\{rerun-viewer\}\s+(\S+)\s*$", re.MULTILINE)


class StudyError(RuntimeError):
    """A notebook failed, is missing, or did not write a recording it declares."""


def notebooks_in_toc(toc_path: Path = BOOK / "_toc.yml") -> list[Path]:
    """Notebook files listed in the table of contents, in reading order.

    Entries are ``file:`` values relative to ``book/``; an entry is a notebook when
    ``<entry>.ipynb`` exists (``book/notebooks`` links to ``notebooks/``).

    Raises
    ------
    StudyError
        If the toc cannot be read or lists a ``notebooks/...`` entry with no notebook.
    """
    import yaml

    try:
        toc = yaml.safe_load(Path(toc_path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise StudyError(f"cannot read {toc_path}: {exc}") from exc
    files: list[str] = []

    def walk(node) -> None:
        if isinstance(node, dict):
            if "file" in node:
                files.append(str(node["file"]))
            for key in ("parts", "chapters", "sections"):
                for child in node.get(key, []) or []:
                    walk(child)
        elif isinstance(node, list):
            for child in node:
                walk(child)

    walk(toc)
    book_dir = Path(toc_path).parent
    out = []
    for entry in files:
        stem = entry[:-6] if entry.endswith(".ipynb") else entry
        nb = book_dir / f"{stem}.ipynb"
        if nb.is_file():
            out.append(nb.resolve())
        elif stem.startswith("notebooks/"):
            raise StudyError(f"{toc_path} lists {entry!r} but {nb} does not exist")
    return out


def select_notebooks(only=None) -> list[Path]:
    """The notebooks of the toc, or those of them named in ``only`` (file names or stems).

    Raises
    ------
    StudyError
        A name of ``only`` is not in the toc.
    """
    notebooks = notebooks_in_toc()
    if not only:
        return notebooks
    wanted = {Path(n).stem for n in only}
    unknown = wanted - {nb.stem for nb in notebooks}
    if unknown:
        raise StudyError(f"not in book/_toc.yml: {sorted(unknown)}")
    return [nb for nb in notebooks if nb.stem in wanted]


def declared_recordings(nb) -> list[str]:
    """Recording names a notebook declares with ``{rerun-viewer} NAME.rrd`` in markdown cells."""
    names: list[str] = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            names += [m.group(2) for m in VIEWER_DIRECTIVE.finditer(cell.source)]
    return names


def execute(nb, path: Path, timeout: int, *, record_timing: bool = False) -> float:
    """Execute the notebook ``nb`` (read from ``path``) in its folder, in memory; return the seconds.

    With ``record_timing`` each code cell's metadata gets nbclient's execution timestamps.

    Raises
    ------
    StudyError
        If a cell raises or runs longer than ``timeout`` seconds.
    """
    import nbclient
    from nbclient.exceptions import CellExecutionError

    client = nbclient.NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
        record_timing=record_timing,
    )
    t0 = time.perf_counter()
    try:
        client.execute()
    except CellExecutionError as exc:
        raise StudyError(f"{path.name} failed:\n{exc}") from exc
    except TimeoutError as exc:
        raise StudyError(f"{path.name}: a cell ran longer than {timeout} s ({exc})") from exc
    return time.perf_counter() - t0


def run_notebook(path: Path, timeout: int, recordings_dir: Path = RECORDINGS) -> tuple[float, list[str]]:
    """Execute ``path`` in place; return (seconds, declared recordings).

    Raises
    ------
    StudyError
        If a cell raises, or a declared recording was not (re)written by this run.
    """
    import nbformat

    nb = nbformat.read(path, as_version=4)
    names = declared_recordings(nb)
    start = time.time()
    elapsed = execute(nb, path, timeout)
    stale = [
        n
        for n in names
        if not (recordings_dir / n).is_file() or (recordings_dir / n).stat().st_mtime < start - 1
    ]
    if stale:
        raise StudyError(
            f"{path.name} declares recordings it did not write in this run: {stale} "
            f"(expected in {recordings_dir})"
        )
    nbformat.write(nb, path)
    return elapsed, names


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Execute the study's notebooks in order, in place.")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these notebooks (file name or stem)")
    ap.add_argument("--timeout", type=int, default=900, help="per-cell time limit [s] (default %(default)s)")
    ap.add_argument("--list", action="store_true", help="print the notebooks in order and exit")
    args = ap.parse_args(argv)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        notebooks = select_notebooks(args.only)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.list:
        for nb in notebooks:
            print(nb.relative_to(ROOT))
        return 0
    if not notebooks:
        print("error: book/_toc.yml lists no notebooks", file=sys.stderr)
        return 2
    total0 = time.perf_counter()
    for i, nb in enumerate(notebooks, 1):
        label = f"[{i}/{len(notebooks)}] {nb.relative_to(ROOT)}"
        print(f"==> {label} ...", flush=True)
        try:
            elapsed, recs = run_notebook(nb, args.timeout)
        except StudyError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        rec_txt = f", recordings: {', '.join(recs)}" if recs else ""
        print(f"    ok in {elapsed:.1f} s{rec_txt}", flush=True)
    print(f"==> study: {len(notebooks)} notebook(s) in {time.perf_counter() - total0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

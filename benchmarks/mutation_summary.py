"""Mutation-testing summary: mutmut's results for the core modules -> data/benchmarks/mutation.{csv,md}.

Usage (from the repository root; ``make mutate`` runs the three steps)::

    python benchmarks/mutation_summary.py generate               # write mutants/ only (no test runs)
    python benchmarks/mutation_summary.py sample SPEC [--offset J] [--only GLOB] [--pending]
    python benchmarks/mutation_summary.py summary [--sample SPEC] [--offset J] [--only GLOB]
                                          [--command "..."] [--wall-seconds S]

``generate`` asks mutmut 3 (pinned in environment.txt) to write the mutated copy of the
package to ``mutants/`` with its ``.meta`` files, exactly as the first step of ``mutmut run``
does, so that ``sample`` can list the mutants before any test has run.

``SPEC`` chooses a reproducible sample: ``1`` (every mutant), ``K`` (every K-th mutant of each
file) or ``GLOB=K,GLOB=K,...`` (per file, the first glob that matches the file's path sets its
K; a file that no glob matches is not sampled; ``*=K`` is a catch-all). Within a file the
mutants are taken in mutmut's own order (the functions in file order, then mutmut's numbering)
and the ones with ``index % K == J`` are kept. The sample depends only on the sources and the
mutmut version. ``--pending`` lists only the sampled mutants that have no result yet (mutmut
re-runs every mutant named on its command line; results of a changed function are reset by
mutmut itself). ``sample`` prints nothing for a full sample (then ``mutmut run`` takes every
pending mutant itself).

The summary reads ``mutants/**/*.py.meta`` (mutmut's exit code per mutant) and writes one row
per core file (``only_mutate`` in ``[tool.mutmut]`` of pyproject.toml), per folder, per package
and in total: ``mutants`` counts the sampled mutants that were run, ``score = (killed + timeout)
/ (mutants - skipped)`` (mutmut's own formula; ``no_tests`` and ``suspicious`` count against
it). Surviving mutants reviewed by hand are classified in ``benchmarks/mutation_notes.toml``
(``equivalent``: cannot change behaviour; ``killed``: a new test kills it, named; ``left``: kept,
with the reason); ``mutation.md`` lists every survivor with its diff and note. Equivalent
mutants are reported apart from the score: the ``equivalent`` column and
``score_excl_equivalent`` (equivalent survivors removed from the denominator).
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import fnmatch
import json
import math
import os
import sys
import tomllib
from collections import OrderedDict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "data" / "benchmarks"
NOTES = ROOT / "benchmarks" / "mutation_notes.toml"

# mutmut 3.8.1's exit-code -> status table (mutmut/stats.py), folded into the CSV columns
STATUS = {
    1: "killed",
    3: "killed",
    37: "killed",  # caught by a type check (none is configured here)
    0: "survived",
    5: "no_tests",
    33: "no_tests",
    34: "skipped",
    35: "suspicious",
    36: "timeout",
    -24: "timeout",
    24: "timeout",
    152: "timeout",
    255: "timeout",
    None: "not_checked",
}
COLUMNS = ["killed", "survived", "timeout", "suspicious", "skipped", "no_tests"]
FIELDS = ["module", "mutants", *COLUMNS, "score", "equivalent", "score_excl_equivalent", "every", "generated"]


def _config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]


def core_files() -> list[str]:
    """The mutated files, in path order (``only_mutate`` minus ``do_not_mutate``)."""
    cfg = _config()
    out = []
    for src in cfg["source_paths"]:
        for p in sorted((ROOT / src).rglob("*.py")):
            rel = p.relative_to(ROOT).as_posix()
            if any(fnmatch.fnmatch(rel, pat) for pat in cfg.get("only_mutate", ["*"])) and not any(
                fnmatch.fnmatch(rel, pat) for pat in cfg.get("do_not_mutate", [])
            ):
                out.append(rel)
    return out


def load_results() -> OrderedDict[str, OrderedDict[str, int | None]]:
    """``{file: {mutant name: exit code}}`` from mutmut's ``.meta`` files, in mutmut's order."""
    out: OrderedDict[str, OrderedDict[str, int | None]] = OrderedDict()
    for rel in core_files():
        meta = ROOT / "mutants" / (rel + ".meta")
        if not meta.exists():
            raise SystemExit(f"{meta} is missing: run `mutmut run` (or `{sys.argv[0]} generate`) first")
        out[rel] = OrderedDict(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def parse_spec(spec: str) -> list[tuple[str, int]]:
    """``"10"`` -> ``[("*", 10)]``; ``"a/*=40,*=10"`` -> ``[("a/*", 40), ("*", 10)]``."""
    spec = (spec or "1").strip()
    if "=" not in spec:
        return [("*", int(spec))]
    rules = []
    for part in spec.split(","):
        pat, _, k = part.strip().rpartition("=")
        rules.append((pat, int(k)))
    return rules


def every_for(path: str, rules: list[tuple[str, int]]) -> int | None:
    for pat, k in rules:
        if fnmatch.fnmatch(path, pat):
            return k
    return None


def sample(spec: str, offset: int = 0, only: str = "", results=None) -> list[str]:
    """The sampled mutant names (see the module docstring)."""
    rules = parse_spec(spec)
    names = []
    for path, keys in (results or load_results()).items():
        k = every_for(path, rules)
        if k is None:
            continue
        names += [
            m for i, m in enumerate(keys) if i % k == offset % k and (not only or fnmatch.fnmatch(m, only))
        ]
    return names


def is_full(spec: str) -> bool:
    return parse_spec(spec) == [("*", 1)]


def sample_arguments(spec: str, offset: int = 0, only: str = "", pending: bool = False) -> list[str]:
    """The mutant-name arguments of ``mutmut run``: none for a full sample (mutmut runs every
    pending mutant itself), the glob alone for ``only`` without sampling, else the names."""
    if is_full(spec):
        return [only] if only else []
    results = load_results()
    names = sample(spec, offset, only, results)
    if pending:
        code = {m: c for r in results.values() for m, c in r.items()}
        names = [m for m in names if code[m] is None]
    return names


def generate() -> None:
    """The mutant-generation step of ``mutmut run`` alone (mutmut 3.8.1 internals)."""
    os.chdir(ROOT)
    from mutmut.__main__ import create_mutants
    from mutmut.utils.file_utils import copy_also_copy_files, copy_src_dir

    Path("mutants").mkdir(exist_ok=True)
    copy_src_dir()
    copy_also_copy_files()
    stats = create_mutants(1)
    print(f"mutants/: {stats.mutated} files mutated, {stats.ignored} copied, {stats.unmodified} unchanged")


def _diff(name: str, path: str) -> list[str]:
    """The changed lines of one mutant (``mutmut show`` without the context lines)."""
    os.chdir(ROOT)
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    diff = get_diff_for_mutant(name, path=path)
    return [ln for ln in diff.splitlines() if ln[:1] in "+-" and not ln.startswith(("+++", "---"))]


def _score(row: dict, equivalent: int = 0) -> float:
    den = row["mutants"] - row["skipped"] - equivalent
    return (row["killed"] + row["timeout"]) / den if den > 0 else math.nan


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:.1f} %"


def summarize(spec: str, offset: int, only: str, command: str, wall_seconds: float | None,
              stem: str = "mutation") -> None:
    """Write ``data/benchmarks/{stem}.{csv,md}`` for the sampled files (``stem`` other than
    ``mutation`` keeps a separate sample's summary, its report text under ``report_{stem}`` of the
    notes file, beside the first one)."""
    from importlib.metadata import version

    import mutmut  # noqa: F401 (the version below is mutmut's)

    all_results = load_results()
    rules = parse_spec(spec)
    chosen = set(sample(spec, offset, only, all_results))
    notes_doc = tomllib.loads(NOTES.read_text()) if NOTES.exists() else {}
    notes = notes_doc.get("mutant", {})

    def make_row(module: str, paths: list[str]) -> dict:
        codes = [c for p in paths for m, c in all_results[p].items() if m in chosen]
        row = dict.fromkeys(COLUMNS + ["not_checked"], 0)
        for c in codes:
            row[STATUS.get(c, "suspicious")] += 1
        row["mutants"] = len(codes) - row["not_checked"]
        row["equivalent"] = sum(
            1
            for p in paths
            for m, c in all_results[p].items()
            if m in chosen and STATUS.get(c) == "survived" and notes.get(m, {}).get("class") == "equivalent"
        )
        row["score"] = _score(row)
        row["score_excl_equivalent"] = _score(row, row["equivalent"])
        ks = sorted({every_for(p, rules) for p in paths} - {None})
        row["every"] = "/".join(str(k) for k in ks) if ks else "-"
        row["generated"] = sum(len(all_results[p]) for p in paths)
        row["module"] = module
        return row

    files = [p for p in all_results if every_for(p, rules) is not None]
    folders: OrderedDict[str, list[str]] = OrderedDict()
    for p in files:
        folders.setdefault(p.rsplit("/", 1)[0] + "/", []).append(p)
    packages: OrderedDict[str, list[str]] = OrderedDict()
    for p in files:
        packages.setdefault("/".join(p.split("/")[:2]) + "/", []).append(p)
    rows = []
    for folder, paths in folders.items():
        rows += [make_row(p, [p]) for p in paths]
        if len(paths) > 1:
            rows.append(make_row(folder, paths))
    # a package with sub-folders (synthesis/ with synthesis/lmi/) gets a row of its own
    rows += [make_row(k + " (package)", v) for k, v in packages.items() if v != folders.get(k)]
    rows.append(make_row("total (core)", files))

    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / f"{stem}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.4f}" if isinstance(r[k], float) else r[k]) for k in FIELDS})

    def md_row(r: dict) -> str:
        cells = [f"`{r['module']}`" if r["module"].endswith(".py") else f"**{r['module']}**", r["mutants"]]
        cells += [r[c] for c in COLUMNS]
        cells += [_pct(r["score"]), r["equivalent"], _pct(r["score_excl_equivalent"])]
        cells += [r["every"], r["generated"]]
        return "| " + " | ".join(str(c) for c in cells) + " |"

    sample_text = (
        "all mutants"
        if is_full(spec)
        else "every K-th mutant of each file, K per file as in the `every` column (index % K == "
        f"{offset} in mutmut's order); sample spec `{spec}`; the list: "
        f"`python benchmarks/mutation_summary.py sample '{spec}' --offset {offset}`"
    ) + (f", names matching `{only}`" if only else "")
    lines = [
        "# Mutation score of the core modules",
        "",
        "Written by `benchmarks/mutation_summary.py` from mutmut's results (`make mutate`; configuration",
        "in `[tool.mutmut]` of `pyproject.toml`; not part of `make test` / CI).",
        "",
        f"- date: {dt.date.today().isoformat()}",
        f"- mutmut: {version('mutmut')} (one worker: `--max-children 1`), `HYPOTHESIS_PROFILE=ci`",
        f"- command: `{command}`",
        f"- sample: {sample_text}",
    ]
    if wall_seconds is not None:
        lines.append(f"- wall time of the last `mutmut run`: {wall_seconds / 60:.1f} min")
    lines += [
        "- score = (killed + timeout) / (mutants - skipped); `mutants` = sampled mutants that were run,",
        "  `generated` = all mutants of the file; `score excl. equivalent` also removes the survivors",
        "  classified `equivalent` below from the denominator.",
        "",
        "| module | mutants | killed | survived | timeout | suspicious | skipped | no tests | score"
        " | equivalent | score excl. equivalent | every | generated |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *(md_row(r) for r in rows),
        "",
    ]
    report = notes_doc.get("report" if stem == "mutation" else f"report_{stem}")
    if report:
        lines += [report.rstrip(), ""]
    lines += [
        "## Surviving mutants of the sample",
        "",
        "Every sampled mutant that survives now or survived a run before its new test, with its",
        "classification from `benchmarks/mutation_notes.toml`: **equivalent** (cannot change",
        "behaviour), **killed** (by the named new test; the status in brackets is mutmut's current",
        "one), **left** (kept, with the reason), **not reviewed** (no note yet).",
        "",
    ]
    counts: dict[str, int] = {}
    listed = []
    for path in files:
        surv = [
            m
            for m, c in all_results[path].items()
            if m in chosen and (STATUS.get(c) in ("survived", "no_tests", "suspicious") or m in notes)
        ]
        if not surv:
            continue
        lines += [f"### `{path}`", ""]
        for m in surv:
            n = notes.get(m, {})
            cls = n.get("class", "not reviewed")
            counts[cls] = counts.get(cls, 0) + 1
            listed.append(m)
            text = f" -- {n['note']}" if n.get("note") else ""
            lines.append(f"- `{m}` ({STATUS.get(all_results[path][m])}): **{cls}**{text}")
            try:
                d = _diff(m, path)
            except Exception as e:  # noqa: BLE001 (a missing diff must not lose the summary)
                d = [f"(no diff: {e})"]
            lines += ["  ```diff", *("  " + ln for ln in d), "  ```"]
        lines.append("")
    at = lines.index("## Surviving mutants of the sample") + 7
    by_class = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    lines.insert(at, f"{len(listed)} mutants: {by_class}.\n")
    (OUT / f"{stem}.md").write_text("\n".join(lines))
    print(f"wrote {OUT / f'{stem}.csv'} and {OUT / f'{stem}.md'}")
    print(md_row(rows[-1]))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", nargs="?", default="summary", choices=["summary", "generate", "sample"])
    ap.add_argument("spec", nargs="?", default=None, help="sample spec of `sample` (see the docstring)")
    ap.add_argument("--sample", default="1", help="sample spec of `summary`")
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--only", default="", help="a glob of mutant names (e.g. 'dostudy.lti.*')")
    ap.add_argument("--pending", action="store_true", help="`sample`: only mutants without a result")
    ap.add_argument("--command", default="make mutate")
    ap.add_argument("--wall-seconds", type=float, default=None)
    ap.add_argument("--stem", default="mutation", help="`summary`: write data/benchmarks/STEM.{csv,md}")
    a = ap.parse_args(argv)
    if a.action == "generate":
        generate()
    elif a.action == "sample":
        print("\n".join(sample_arguments(a.spec or "1", a.offset, a.only, a.pending)))
    else:
        summarize(a.sample, a.offset, a.only, a.command, a.wall_seconds, a.stem)


if __name__ == "__main__":
    main()

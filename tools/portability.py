#!/usr/bin/env python
"""Run the study's checks under other OpenBLAS kernels: the numbers it pins must not move.

The numpy/scipy wheels carry OpenBLAS built ``DYNAMIC_ARCH``: ``OPENBLAS_CORETYPE`` forces another
kernel on the same machine, which rounds differently (other blocking, FMA or not). A number that
changes under another kernel would change on another CPU. ``SkylakeX`` needs AVX-512; without it
the process dies without a word, so every kernel is first probed in a subprocess and skipped when
the probe does not answer.

Usage::

    .venv/bin/python tools/portability.py [--kernels K,K,...] [--notebooks] [--readme] [--only NB ...]

``--notebooks``: nbval over the committed notebooks (as ``make nbval``) under each kernel;
``--readme``: the README's design commands, verbatim, under each kernel. Neither: both. The exit
status is non-zero when any run fails; the kernels skipped are named.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The kernels tried by default: "" is the one OpenBLAS picks for this CPU.
KERNELS = ("", "Haswell", "Sandybridge", "Prescott", "SkylakeX")
_PROBE = "import numpy as np; a = np.ones((64, 64)); print('ok', float((a @ a).sum()))"
#: ``python -m dostudy design CONFIG --out DIR`` lines of the README (the commands a user copies).
README_COMMAND = re.compile(r"^(python -m dostudy design (\S+\.toml)(?: --out \S+)?)", re.MULTILINE)


def kernel_env(kernel: str) -> dict:
    """The environment of a run under ``kernel`` ("" = the default), one BLAS thread."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    env.pop("OPENBLAS_CORETYPE", None)
    if kernel:
        env["OPENBLAS_CORETYPE"] = kernel
    return env


def usable(kernel: str, python: str = sys.executable) -> bool:
    """Whether a process under ``kernel`` runs a matrix product and answers (SkylakeX may die silently)."""
    try:
        out = subprocess.run([python, "-c", _PROBE], env=kernel_env(kernel), capture_output=True,
                             text=True, timeout=60, check=False)
    except subprocess.TimeoutExpired:
        return False
    return out.returncode == 0 and out.stdout.startswith("ok 262144.0")


def usable_kernels(kernels=KERNELS) -> tuple[list[str], list[str]]:
    """``(usable, skipped)`` among ``kernels``."""
    ok, skipped = [], []
    for k in kernels:
        (ok if usable(k) else skipped).append(k)
    return ok, skipped


def readme_commands(readme: Path = ROOT / "README.md") -> list[str]:
    """The README's design commands, as written (``python -m dostudy design ...``)."""
    return [m.group(1) for m in README_COMMAND.finditer(readme.read_text())]


def run_readme_command(command: str, kernel: str, out_dir: Path) -> subprocess.CompletedProcess:
    """One README command under ``kernel``, its ``--out`` redirected into ``out_dir``."""
    args = command.split()
    if "--out" in args:
        args[args.index("--out") + 1] = str(out_dir)
    else:
        args += ["--out", str(out_dir)]
    args[0] = sys.executable
    env = kernel_env(kernel)
    env["PYTHONPATH"] = str(ROOT)
    return subprocess.run(args + ["--quiet"], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600, check=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kernels", default=",".join(k or "default" for k in KERNELS))
    ap.add_argument("--notebooks", action="store_true")
    ap.add_argument("--readme", action="store_true")
    ap.add_argument("--only", nargs="*", default=None,
                    help="notebooks to check (file names in notebooks/; default: all)")
    a = ap.parse_args(argv)
    both = not (a.notebooks or a.readme)
    wanted = ["" if k == "default" else k for k in a.kernels.split(",") if k]
    kernels, skipped = usable_kernels(wanted)
    for k in skipped:
        print(f"==> kernel {k or 'default'}: skipped (the probe process did not answer: not supported here)")
    failures = []
    for k in kernels:
        name = k or "default"
        if a.readme or both:
            for cmd in readme_commands():
                with tempfile.TemporaryDirectory() as tmp:
                    r = run_readme_command(cmd, k, Path(tmp) / "out")
                print(f"==> [{name}] {cmd}: exit {r.returncode} {r.stdout.strip().splitlines()[:1]}")
                if r.returncode != 0:
                    failures.append(f"{name}: {cmd}: {r.stderr.strip()[-400:]}")
        if a.notebooks or both:
            print(f"==> [{name}] nbval against the committed outputs", flush=True)
            targets = [f"notebooks/{n}" for n in a.only] if a.only else ["notebooks/"]
            # the recordings of a run under another kernel go to a scratch folder: the book's
            # recordings (and the tests that read them back) stay those of the default run
            with tempfile.TemporaryDirectory() as rec_dir:
                env = dict(kernel_env(k), DOSTUDY_RECORDINGS_DIR=rec_dir)
                r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--nbval",
                                    *targets, "--nbval-sanitize-with", "tools/nbval_sanitize.cfg"],
                                   cwd=ROOT, env=env, check=False)
            if r.returncode != 0:
                failures.append(f"{name}: nbval exit {r.returncode}")
    for f in failures:
        print("FAILED", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

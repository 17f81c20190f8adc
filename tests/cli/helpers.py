"""Helpers of the command-line tests: run ``python -m dostudy`` in a subprocess, read its report."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "data"
PAPER = DATA / "design_hdd_paper.toml"
SAMPLED = DATA / "design_hdd_sampled.toml"


def run_cli(*args: str, cwd: Path, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """``python -m dostudy *args`` with this interpreter and this source tree, output captured."""
    env = dict(os.environ, PYTHONPATH=str(REPO), OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "dostudy", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout, check=False)


def reported_gamma(report: str) -> float:
    """The gamma printed in a report.md."""
    m = re.search(r"γ = ([0-9.eE+-]+) \(verified", report)
    assert m, "report.md states no gamma"
    return float(m.group(1))


def reported_theorem1(report: str) -> bool:
    """The Theorem-1 verdict of a report.md (True: stable)."""
    pattern = r"Theorem 1 \(recomputed\): the loop of P = P_id P_n\^-1 and Q is \*\*(stable|UNSTABLE)\*\*"
    m = re.search(pattern, report)
    assert m, "report.md states no Theorem-1 verdict"
    return m.group(1) == "stable"

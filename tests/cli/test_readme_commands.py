"""The README's design commands, verbatim, under the default and other OpenBLAS kernels.

A user copies these lines; they must run on every CPU. Another OpenBLAS kernel on this machine
rounds as another CPU would (``tools/portability.py``); ``make portability`` runs them under every
kernel the CPU supports, the unit tests under the default and ``Sandybridge`` (set
``DOSTUDY_TEST_KERNELS=default,Haswell,...`` for others).
"""

from __future__ import annotations

import os

import pytest

from tools.portability import readme_commands, run_readme_command, usable

KERNELS = [k for k in os.environ.get("DOSTUDY_TEST_KERNELS", "default,Sandybridge").split(",") if k]
COMMANDS = readme_commands()


def test_the_readme_lists_the_three_design_commands():
    assert [c.split()[4] for c in COMMANDS] == [
        "data/design_hdd_paper.toml", "data/design_hdd_sampled.toml", "data/design_nss_v2.toml"]


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("command", COMMANDS, ids=[c.split()[4].split("/")[-1] for c in COMMANDS])
def test_readme_design_command_runs(command, kernel, tmp_path):
    k = "" if kernel == "default" else kernel
    if k and not usable(k):
        pytest.skip(f"OpenBLAS kernel {kernel} is not supported by this CPU")
    r = run_readme_command(command, k, tmp_path / "out")
    assert r.returncode == 0, f"{command} under {kernel}: exit {r.returncode}\n{r.stderr[-2000:]}"
    assert "Theorem 1: stable" in r.stdout
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"report.md", "summary.json"} <= written

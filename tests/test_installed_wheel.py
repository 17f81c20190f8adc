"""The built wheel works on its own, installed outside the repository.

The repository's own venv has ``dostudy`` as an *editable* install (a ``.pth`` file that
installs a finder mapping ``dostudy`` to ``/work/main/dostudy``), and the package data
(``dostudy/models/data/*.toml``) are symlinks into the repository's ``data/`` in the source
tree.  Both would hide a broken wheel.  So:

1. the wheel is built (``pip wheel --no-deps --no-build-isolation``, the venv's setuptools, no
   index) from a copy of the build inputs in a temporary directory (``pyproject.toml``,
   ``README.md``, ``dostudy/``, ``data/``; the symlinks are copied as symlinks and resolve
   inside the copy), so the build leaves no ``build/`` or ``*.egg-info`` in the repository;
2. it is installed with ``--no-deps`` into a fresh venv created *without* system site
   packages; the dependencies (numpy, scipy, control, cvxpy, ...) come from the main venv's
   site-packages, added by a plain path line in a ``.pth`` file of the fresh venv.  A path line
   only appends the directory to ``sys.path``: the ``.pth`` files *inside* it (among them the
   editable finder of ``dostudy``) are not processed;
3. the check runs as ``python -I`` (no ``PYTHONPATH``, no user site, no script directory on the
   path) with the working directory outside the repository, and reports what it imported.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
#: What the build needs (those that exist are copied; dostudy/ and data/ always).
BUILD_FILES = ("pyproject.toml", "README.md", "setup.py", "setup.cfg", "MANIFEST.in", "LICENSE")
BUILD_DIRS = ("dostudy", "data")
#: Package data: file in the wheel -> source of truth in the repository.
PACKAGE_DATA = {
    "dostudy/models/data/hdd_table1.toml": REPO / "data" / "hdd_table1.toml",
    "dostudy/models/data/weights_table2.toml": REPO / "data" / "weights_table2.toml",
    "dostudy/models/data/nss_hdd_v2.toml": REPO / "data" / "nss_hdd_v2.toml",
    "dostudy/models/data/nss_hdd_v1.toml": REPO / "data" / "nss_hdd_v1.toml",
}
TIMEOUT_S = 600

CHECK = r"""
import json, sys
from pathlib import Path

import dostudy
from dostudy.models import hdd_models, load_hdd_parameters, table2_weights
from dostudy.models.params import PACKAGE_DATA
from dostudy.synthesis import design_q

table1 = Path(str(PACKAGE_DATA / "hdd_table1.toml"))
m = hdd_models()
W1, W2 = table2_weights()
qd = design_q(m.P_id, m.P_n, W1, W2)
print(json.dumps({
    "dostudy_file": dostudy.__file__,
    "module_files": sorted({mod.__file__ for name, mod in list(sys.modules.items())
                            if (name == "dostudy" or name.startswith("dostudy."))
                            and getattr(mod, "__file__", None)}),
    "table1_path": str(table1),
    "table1_is_symlink": table1.is_symlink(),
    "table1_text": table1.read_text(),
    "resonance_frequency_hz": load_hdd_parameters().resonance_frequency_hz,
    "q_order": qd.Q.nstates,
    "gamma": qd.gamma,
    "meta_path": [type(f).__name__ if not isinstance(f, type) else f.__name__ for f in sys.meta_path],
    "sys_path": sys.path,
}))
"""


def _run(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, **kwargs)
    assert proc.returncode == 0, (
        f"command failed ({proc.returncode}): {' '.join(map(str, cmd))}\n"
        f"--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
    )
    return proc


def _is_relative_to(path: str | Path, root: Path) -> bool:
    return Path(path).resolve().is_relative_to(root.resolve())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel of the repository, built from a copy of its build inputs."""
    src = tmp_path_factory.mktemp("wheel_src")
    for name in BUILD_FILES:
        if (REPO / name).exists():
            shutil.copy2(REPO / name, src / name)
    for name in BUILD_DIRS:
        shutil.copytree(
            REPO / name, src / name, symlinks=True, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
        )
    out = tmp_path_factory.mktemp("wheel_out")
    pip_wheel = ["pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q", "-w", str(out)]
    _run([sys.executable, "-m", *pip_wheel, str(src)], cwd=src)
    wheels = sorted(out.glob("dostudy-*.whl"))
    assert len(wheels) == 1, f"expected one dostudy wheel in {out}, got {wheels}"
    return wheels[0]


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> tuple[Path, Path]:
    """``(venv, python)``: a fresh venv with only the wheel installed (dependencies by path)."""
    venv = tmp_path_factory.mktemp("venv") / "env"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    python = venv / "bin" / "python"
    pip_install = ["pip", "--python", str(python), "install", "-q", "--no-deps", "--no-index"]
    _run([sys.executable, "-m", *pip_install, str(wheel)])
    purelib = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site_packages = Path(_run([str(python), "-I", "-c", purelib]).stdout.strip())
    assert _is_relative_to(site_packages, venv)
    # the dependencies, from the main venv: plain path lines (its .pth files are not run)
    deps = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    assert not any(_is_relative_to(d, REPO / "dostudy") for d in deps)
    (site_packages / "zz_main_venv_dependencies.pth").write_text("".join(f"{d}\n" for d in deps))
    return venv, python


def test_wheel_ships_the_package_data_as_real_files(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        missing = [name for name in PACKAGE_DATA if name not in names]
        assert not missing, (
            f"the wheel {wheel.name} lacks the package data {missing}; "
            'pyproject.toml needs [tool.setuptools.package-data] "dostudy.models" = ["data/*.toml"]'
        )
        for name, source in PACKAGE_DATA.items():
            info = zf.getinfo(name)
            mode = info.external_attr >> 16
            assert mode == 0 or (mode & 0o170000) == 0o100000, (
                f"{name} is not a regular file (mode {oct(mode)})"
            )
            assert zf.read(name) == source.read_bytes(), f"{name} in the wheel differs from {source}"


def test_installed_wheel_runs_outside_the_repository(installed, tmp_path):
    venv, python = installed
    workdir = tmp_path / "elsewhere"
    workdir.mkdir()
    script = workdir / "check_installed.py"
    script.write_text(CHECK)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "COVERAGE", "VIRTUAL_ENV"))}
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = _run([str(python), "-I", str(script)], cwd=workdir, env=env)
    out = json.loads(proc.stdout.strip().splitlines()[-1])

    # dostudy, and every submodule, comes from the installed wheel, not the repository
    assert not _is_relative_to(out["dostudy_file"], REPO), out["dostudy_file"]
    assert _is_relative_to(out["dostudy_file"], venv), out["dostudy_file"]
    from_elsewhere = [f for f in out["module_files"] if not _is_relative_to(f, venv)]
    assert not from_elsewhere, f"dostudy modules not from the installed wheel: {from_elsewhere}"
    assert not any("editable" in name.lower() for name in out["meta_path"]), out["meta_path"]
    assert str(REPO) not in out["sys_path"] and str(REPO / "dostudy") not in out["sys_path"]

    # Table 1 is read from the installed package data: a real file with the repository's content
    assert _is_relative_to(out["table1_path"], venv) and not out["table1_is_symlink"], out["table1_path"]
    assert out["table1_text"] == (REPO / "data" / "hdd_table1.toml").read_text()
    assert out["resonance_frequency_hz"] == 5930.0

    # and the installed package designs the HDD Q filter (Section 4)
    assert out["q_order"] == 6
    assert out["gamma"] == pytest.approx(3.09, abs=0.01)

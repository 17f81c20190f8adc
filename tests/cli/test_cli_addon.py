"""The certified add-on DO through ``python -m dostudy design data/design_nss_v1_improved.toml``.

The exported filter is checked independently of the run: its second-order sections, run through
scipy and realized here, are added to the reference PID, every case's lifted loop is rebuilt with
that controller, and its eigenvalues and stationary NRPE are compared with the command's summary.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.app.addon import load_addon_config
from dostudy.app.tables import ConfigError
from dostudy.io.export import read_json
from dostudy.lti.realize import minimal_realization
from dostudy.studies.nss.disturbances import load_disturbance_parameters
from dostudy.studies.nss.evaluation import stationary_nrpe_3sigma
from dostudy.studies.nss.improved import realized_case_loops
from dostudy.studies.nss.reference import reference_pid
from tests.cli.helpers import DATA, run_cli

V1 = DATA / "design_nss_v1_improved.toml"


@pytest.fixture(scope="module")
def v1_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("addon_v1")
    proc = run_cli("design", str(V1), "--out", str(out), "--quiet", cwd=out, timeout=900)
    return proc, out


def test_the_v1_design_certifies_every_case_and_exports(v1_run):
    proc, out = v1_run
    assert proc.returncode == 0, proc.stderr
    assert "certified" in proc.stdout and "30/30 cases stable" in proc.stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["certified"] and s["stable_cases"] == s["cases"] == 30
    assert s["nrpe_3sigma_worst"] < s["reference_nrpe_3sigma_worst"]
    assert s["nrpe_3sigma_nominal"] < s["reference_nrpe_3sigma_nominal"]
    assert (out / "c_do_nss_v1_improved.h").exists()


def test_the_exported_filter_rebuilds_the_certified_loops(v1_run):
    _, out = v1_run
    s = json.loads((out / "summary.json").read_text())
    f = read_json(out / "c_do_nss_v1_improved.json")
    ts = f.meta["sample_time_s"]
    # the cascade of sections, each realized on its own (one polynomial of this order would not be exact)
    c_do = control.ss([], [], [], [[1.0]], ts)
    for row in f.sos:
        c_do = control.series(c_do, control.ss(control.tf(row[:3], row[3:], ts)))
    # C_DO carries the PID's integrator: in parallel, one integrator is the controller implemented
    K = minimal_realization(control.ss(control.parallel(control.ss(reference_pid(ts)), c_do)), 1e-8)
    assert int(np.sum(np.abs(np.linalg.eigvals(np.asarray(K.A)) - 1.0) < 1e-6)) == 1
    loops = realized_case_loops(K, 1)
    assert all(c.stable for c in loops)
    params = load_disturbance_parameters()
    nrpe = [stationary_nrpe_3sigma(c, params) for c in loops]
    assert_allclose(nrpe[0], s["nrpe_3sigma_nominal"], rtol=1e-4)
    assert_allclose(max(nrpe), s["nrpe_3sigma_worst"], rtol=1e-4)


def test_bad_addon_configurations_are_rejected(tmp_path):
    cases = {
        "version = 3": "must be 1 or 2",
        "version = 2\n[addon]\ntaps = 0": "taps",
        "version = 2\n[addon]\nbogus = 1": "unknown key",
        "version = 2\n[addon]\ncertificate_margin = 1.5": "certificate_margin",
        "version = 2\n[addon]\nobjective = 'h3'": "objective",
    }
    for body, message in cases.items():
        p = tmp_path / "bad.toml"
        extra = "" if "[addon]" in body else "\n[addon]\n"
        p.write_text(f"[plant]\nform = 'nss'\n{body}{extra}\n")
        with pytest.raises(ConfigError, match=message):
            load_addon_config(p)
    p = tmp_path / "bad.toml"
    p.write_text("[plant]\nform = 'nss'\nversion = 2\n[addon]\n[weights]\n")
    proc = run_cli("design", str(p), cwd=tmp_path, timeout=120)
    assert proc.returncode == 2 and "unknown section" in proc.stderr

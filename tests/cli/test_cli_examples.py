"""The two example configurations run end to end through ``python -m dostudy design`` (subprocess).

What the command reports is compared with the library called directly: gamma and the Theorem-1
verdict with :func:`dostudy.synthesis.design_q` on the paper's models, the outer loop's margins
with :func:`dostudy.servo.outer.outer_loop`, and, for the sampled design, the loop poles, the
recorded responses and the exported second-order sections with a discrete DO assembled here.
The paper's design runs the eq. (23) compensator search (the study's small grid, about 10 s).
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from dostudy.app.config import load_config
from dostudy.do import do_controller
from dostudy.do.metric import nyquist_metrics
from dostudy.io.export import read_json
from dostudy.io.recording import read_recording
from dostudy.lti.discrete import spectral_radius
from dostudy.lti.freqresp import freqresp
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models import hdd_models, table2_weights
from dostudy.servo.outer import outer_loop
from dostudy.synthesis import design_q
from tests.cli.helpers import PAPER, SAMPLED, reported_gamma, reported_theorem1, run_cli

DT = 37.88e-6  # [s] the sampled example's sample time (26.4 kHz)
DELAY = 10e-6  # [s] its input delay


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    proc = run_cli("design", str(PAPER), "--out", str(out), cwd=out)
    return proc, out


@pytest.fixture(scope="module")
def sampled(tmp_path_factory):
    out = tmp_path_factory.mktemp("sampled")
    proc = run_cli("design", str(SAMPLED), "--out", str(out), "--quiet", cwd=out)
    return proc, out


@pytest.fixture(scope="module")
def direct_sampled():
    """The sampled example built from the library directly: Q, the DO in z and the loop models."""
    m = hdd_models()
    W1, W2 = table2_weights()
    qd = design_q(m.P_id, m.P_n, W1, W2, dt=DT, delay=DELAY, inverse_model="allpass")
    Pn_d, Pid_d = zoh_with_delay(m.P_n, DT, DELAY), zoh_with_delay(m.P_id, DT, DELAY)
    do = do_controller(qd, Pn_d, degree_rule="proper")
    ol = outer_loop(m.P_n, m.P_id, crossover_hz=960.0)
    C = control.sample_system(control.ss(ol.C), DT, method="tustin", prewarp_frequency=2 * math.pi * 960.0)
    return qd, do, Pid_d, C


def test_the_example_plants_are_table_1():
    # the TOML has no arithmetic: its coefficients must be the products of Table 1 to rounding
    m = hdd_models()
    w = 2 * np.pi * np.geomspace(1.0, 1e5, 300)
    for path in (PAPER, SAMPLED):
        cfg = load_config(path)
        assert_allclose(freqresp(cfg.plant.model, w), freqresp(m.P_id, w), rtol=1e-13, atol=0)
        assert_allclose(freqresp(cfg.nominal.model, w), freqresp(m.P_n, w), rtol=1e-13, atol=0)


def test_paper_run_succeeds_and_reports_progress(paper):
    proc, out = paper
    assert proc.returncode == 0, proc.stderr
    for stage in ("Q design", "outer controller", "compensator", "disturbance observer", "checks", "report"):
        assert f"[dostudy design] {stage} done in" in proc.stderr
    assert "Traceback" not in proc.stderr
    for name in ("report.md", "report.html", "design.rrd", "summary.json", "figures/q_cdo.png",
                 "figures/sensitivity.png"):
        assert (out / name).is_file(), name


def test_paper_report_states_the_library_gamma_and_theorem1(paper):
    _, out = paper
    report = (out / "report.md").read_text(encoding="utf-8")
    m = hdd_models()
    W1, W2 = table2_weights()
    qd = design_q(m.P_id, m.P_n, W1, W2)
    # the report prints 8 significant digits
    assert_allclose(reported_gamma(report), qd.gamma, rtol=1e-7, atol=0)
    assert reported_theorem1(report) is bool(qd.theorem1.stable)
    summary = json.loads((out / "summary.json").read_text())
    assert_allclose(summary["gamma"], qd.gamma, rtol=1e-9, atol=0)
    assert summary["model_type"] == "MP_STRICTLY_PROPER"
    # the HTML says the same and embeds its figures
    page = (out / "report.html").read_text(encoding="utf-8")
    assert f"γ = {reported_gamma(report):.8g}" in page and page.count("data:image/png;base64,") == 2


def test_paper_outer_loop_margins_are_the_library_ones(paper):
    _, out = paper
    summary = json.loads((out / "summary.json").read_text())
    m = hdd_models()
    ol = outer_loop(m.P_n, m.P_id, crossover_hz=960.0)
    met = nyquist_metrics(control.series(ol.C, control.ss(m.P_id)))
    no_do = summary["loops"]["no_do"]
    assert no_do["stable"] and summary["loops"]["with_do"]["stable"]
    assert_allclose([no_do["r1"], no_do["gm_db"], no_do["pm_deg"]], [met.r1, met.gm_db, met.pm], rtol=1e-9)
    assert_allclose(no_do["crossover_hz"], 960.0, rtol=1e-3)


def test_paper_continuous_design_skips_the_export_and_says_why(paper):
    _, out = paper
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "skipped: a continuous design without [sampling]" in report
    assert not list(out.glob("*.h"))
    assert [p.name for p in out.glob("*.json")] == ["summary.json"]


def test_sampled_run_is_quiet_and_matches_the_library(sampled, direct_sampled):
    proc, out = sampled
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # --quiet: no progress lines
    qd, do, Pid_d, C = direct_sampled
    report = (out / "report.md").read_text(encoding="utf-8")
    assert_allclose(reported_gamma(report), qd.gamma, rtol=1e-7, atol=0)
    assert reported_theorem1(report) is bool(qd.theorem1.stable)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model_type_z"] == "NMP_STRICTLY_PROPER"
    assert_allclose(summary["theorem1"]["spectral_radius"], qd.theorem1.spectral_radius, rtol=1e-9)
    # the rebuilt sampled loop: |z| < 1, the same spectral radius as the loop closed here
    for key, C_tot in (("no_do", control.ss(C)), ("with_do", control.parallel(control.ss(C), do.C_DO))):
        rho = spectral_radius(np.asarray(control.feedback(Pid_d, C_tot).A))
        assert rho < 1.0
        assert_allclose(summary["loops"][key]["pole_measure"], rho, rtol=1e-9)


def test_sampled_export_reproduces_the_c_do(sampled, direct_sampled):
    _, out = sampled
    _, do, _, _ = direct_sampled
    f = read_json(out / "hdd_c_do_26k4.json")
    assert_allclose(f.sample_time_s, DT, rtol=0, atol=0)
    w = np.geomspace(1.0, 0.999 * np.pi / DT, 500)  # [rad/s]
    _, h = signal.sosfreqz(f.sos, worN=w * DT)
    ref = freqresp(do.C_DO, w)
    assert_allclose(h, ref, rtol=0, atol=1e-8 * np.max(np.abs(ref)))
    header = (out / "hdd_c_do_26k4.h").read_text()
    assert f"#define HDD_C_DO_26K4_N_SECTIONS {f.sos.shape[0]}" in header


def test_sampled_recording_holds_the_responses(sampled, direct_sampled):
    _, out = sampled
    _, do, Pid_d, C = direct_sampled
    rec = read_recording(out / "design.rrd")
    f = np.geomspace(1.0, 0.999 * 0.5 / DT, 600)  # the documented default grid of a discrete design
    w = 2 * np.pi * f
    assert_allclose(rec["filters/C_DO/magnitude_db"].values, 20 * np.log10(np.abs(freqresp(do.C_DO, w))),
                    rtol=0, atol=1e-9)
    L = freqresp(Pid_d, w) * (freqresp(C, w) + freqresp(do.C_DO, w))
    assert_allclose(rec["sensitivity/u_Pin_over_d/proposed_do/magnitude_db"].values,
                    -20 * np.log10(np.abs(1 + L)), rtol=0, atol=1e-9)

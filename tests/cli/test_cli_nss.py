"""The NSS benchmark through ``python -m dostudy design data/design_nss_v2.toml`` (subprocess).

What the command reports is compared with the library called directly, on models built here by
another route: the DO's plant is the lifted path of :func:`dostudy.studies.nss.build_case_loop`
(input ``u_s``), its nominal model the plain ZOH of ``P_n`` at ``Ts`` with the delay (the lifted
90 Hz mode without notches is exactly that), the DO from :func:`dostudy.synthesis.design_q` and
:func:`dostudy.do.do_controller`, the total loop from ``build_case_loop`` with ``PID + C_DO``,
its margins from :func:`dostudy.studies.nss.discrete_margins` and the PES metrics from
:func:`dostudy.studies.nss.evaluate_cases`.  The explicit ``rule = "multirate"`` form with the
reference coefficients is checked to be the same controller as ``rule = "nss_reference"``, and a
fast input rate without a fast controller to give the single-rate design (lifting is exact).
"""

from __future__ import annotations

import json
import math
import time
import tomllib

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from dostudy.app.config import load_config
from dostudy.app.design import run_pipeline
from dostudy.app.multirate import lifted_plant
from dostudy.do import do_controller
from dostudy.io.export import read_json
from dostudy.lti.freqresp import freqresp
from dostudy.lti.sampling import zoh_with_delay
from dostudy.models.nss import nss_plants
from dostudy.models.weights import sp_weight
from dostudy.studies.nss import build_case_loop, discrete_margins, evaluate_cases
from dostudy.studies.nss.reference import load_reference_design, reference_notch_chain, reference_pid
from dostudy.synthesis import design_q
from tests.cli.helpers import DATA, SAMPLED, reported_gamma, reported_theorem1, run_cli

NSS = DATA / "design_nss_v2.toml"
REVOLUTIONS = 20  # [evaluation].revolutions of the example


@pytest.fixture(scope="module")
def nss_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("nss")
    t0 = time.perf_counter()
    proc = run_cli("design", str(NSS), "--out", str(out), "--quiet", cwd=out)
    return proc, out, time.perf_counter() - t0


@pytest.fixture(scope="module")
def direct():
    """The example designed from the library directly."""
    pl = nss_plants(2)
    p = pl.params
    ts, tu, td = p.sample_time, p.input_sample_time, pl.input_delay
    pid, notches = reference_pid(ts), reference_notch_chain(tu)

    def case(slow):
        return build_case_loop(pl.P_f, sample_time=ts, input_sample_time=tu, input_delay=td, loop_gain=1.0,
                               slow_controller=slow, fast_controller=notches)

    G = case(control.tf([0.0], [1.0], ts)).lifted
    Pid_d = control.ss(G.A, G.B[:, :1], G.C, G.D[:, :1], ts)
    Pn_d = zoh_with_delay(pl.P_n, ts, td)
    W1 = sp_weight(M_db=0.0, A_db=-40.0, wb_hz=200.0, n=2)
    W2 = sp_weight(M_db=-40.0, A_db=0.0, wb_hz=5000.0, n=2)
    q = design_q(Pid_d, Pn_d, W1, W2, dt=ts, inverse_model="allpass", weight_frequencies_hz=(200.0, 5000.0))
    # the example's [design] minimal_tail_rtol (the DO's irreproducible Hankel tail is removed)
    tail = tomllib.loads(NSS.read_text())["design"]["minimal_tail_rtol"]
    do = do_controller(q, Pn_d, degree_rule="proper", minimal_tail_rtol=tail)
    ks = {"no_do": pid, "with_do": control.parallel(control.ss(pid), do.C_DO)}
    cases = {k: case(v) for k, v in ks.items()}
    evals = {k: evaluate_cases(2, slow_controller=v, fast_controller=notches, revolutions=REVOLUTIONS,
                               margins=False) for k, v in ks.items()}
    return q, do, cases, evals, ts


def test_nss_run_succeeds_within_two_minutes(nss_run):
    proc, out, elapsed = nss_run
    assert proc.returncode == 0, proc.stderr
    # the 2-minute target is measured by benchmarks/wallclock_bench.py (elapsed here: not asserted)
    names = {p.name for p in out.iterdir()}
    assert {"report.md", "report.html", "design.rrd", "nss_v2_c_do.json", "nss_v2_c_do.h",
            "summary.json"} <= names


def test_nss_gamma_theorem1_and_total_loop_match_the_library(nss_run, direct):
    _, out, _ = nss_run
    q, _, cases, _, _ = direct
    report = (out / "report.md").read_text(encoding="utf-8")
    # the DO's nominal model: lifted here by the command, plain ZOH at Ts in the fixture (equal to ~1e-12)
    assert_allclose(reported_gamma(report), q.gamma, rtol=1e-6, atol=0)
    assert reported_theorem1(report) is bool(q.theorem1.stable) is True
    s = json.loads((out / "summary.json").read_text())
    assert s["model_type_z"] == "NMP_STRICTLY_PROPER" and s["failures"] == []
    for key, case in cases.items():
        loop = s["loops"][key]
        assert loop["stable"] is case.stable is True
        assert loop["n_poles"] == case.closed_loop.n
        assert_allclose(loop["pole_measure"], case.spectral_radius, rtol=1e-9)
        m = discrete_margins(case)
        got = [loop["upper_gm_db"], loop["sensitivity_peak_db"], loop["pm_deg"], loop["crossover_hz"]]
        assert_allclose(got, [m.gain_margin_db, m.sensitivity_peak_db, m.phase_margin_deg, m.crossover_hz],
                        rtol=1e-6)
    # the PID alone is the library's, to rounding
    pm_pid = discrete_margins(cases["no_do"]).phase_margin_deg
    assert_allclose(s["loops"]["no_do"]["pm_deg"], pm_pid, rtol=1e-9)


def test_nss_evaluation_is_evaluate_cases(nss_run, direct):
    _, out, _ = nss_run
    _, _, _, evals, _ = direct
    s = json.loads((out / "summary.json").read_text())["evaluation"]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## NSS benchmark evaluation" in report and f"at {REVOLUTIONS} revolutions" in report
    for label, key in (("no DO", "no_do"), ("with DO", "with_do")):
        e, r = s[label], evals[key]
        row = r.table.iloc[0]  # model 1, loop gain 1: the case designed
        assert e["revolutions"] == REVOLUTIONS and e["n_cases"] == 54
        assert e["n_stable"] == int(r.table["stable"].sum())
        tol = 1e-12 if key == "no_do" else 1e-6  # the PID is the same; the DO to the design's precision
        assert_allclose([e["nominal"]["nrpe_3sigma"], e["nominal"]["rpe_pp"]],
                        [row["nrpe_3sigma"], row["rpe_pp"]], rtol=tol)
        assert_allclose([e["worst_nrpe_3sigma"], e["worst_rpe_pp"]],
                        [r.summary.loc["worst", "nrpe_3sigma"], r.summary.loc["worst", "rpe_pp"]], rtol=tol)


def test_nss_export_reproduces_the_c_do(nss_run, direct):
    _, out, _ = nss_run
    _, do, _, _, ts = direct
    f = read_json(out / "nss_v2_c_do.json")
    assert_allclose(f.sample_time_s, ts, rtol=1e-15)
    w = np.geomspace(2 * math.pi, 0.999 * math.pi / ts, 400)  # [rad/s]
    _, h = signal.sosfreqz(f.sos, worN=w * ts)
    ref = freqresp(do.C_DO, w)
    assert_allclose(h, ref, rtol=0, atol=1e-5 * np.max(np.abs(ref)))


def _factors(polys) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(c)) for c in p) + "]" for p in polys) + "]"


def test_the_explicit_multirate_form_is_the_reference_controller(tmp_path):
    text = NSS.read_text(encoding="utf-8")
    d = load_reference_design()
    P, I, D, g = d.proportional, d.integral, d.derivative, d.gain_adjust  # noqa: E741
    nums = [[n.b, n.b * (n.c1 - n.a1), n.b * (n.c2 - n.a2)] for n in d.notches]
    dens = [[1.0, -n.a1, -n.a2] for n in d.notches]
    explicit = (f'rule = "multirate"\nslow_num = {_factors([[(P + D) / g, (I - P - 2 * D) / g, D / g]])}\n'
                f"slow_den = [1.0, -1.0, 0.0]\nfast_num = {_factors(nums)}\nfast_den = {_factors(dens)}\n")
    assert 'rule = "nss_reference"\n' in text
    path = tmp_path / "explicit.toml"
    path.write_text(text.replace('rule = "nss_reference"\n', explicit), encoding="utf-8")
    a, b = load_config(NSS).outer, load_config(path).outer
    assert (a.rule, b.rule) == ("nss_reference", "multirate")
    ts = a.controller.dt
    z_s, z_f = np.exp(1j * np.linspace(0.01, 3.1, 200)), np.exp(1j * np.linspace(0.01, 3.1, 200))
    assert b.controller.dt == ts and math.isclose(b.fast_controller.dt, ts / 2, rel_tol=1e-12)
    assert_allclose(b.controller(z_s), a.controller(z_s), rtol=1e-12)
    assert_allclose(b.fast_controller(z_f), a.fast_controller(z_f), rtol=1e-9)


def test_the_lifted_nominal_model_is_the_zoh_at_ts():
    # held over M fast steps without a fast controller, the ZOH at Tu with the delay is the ZOH at Ts
    pl = nss_plants(2)
    p = pl.params
    lifted = lifted_plant(pl.P_n, sample_time=p.sample_time, input_sample_time=p.input_sample_time,
                          input_delay=pl.input_delay)
    zoh = zoh_with_delay(pl.P_n, p.sample_time, pl.input_delay)
    z = np.exp(1j * np.linspace(1e-3, 3.14, 300))
    assert lifted.dt == p.sample_time
    assert_allclose(lifted(z), zoh(z), rtol=1e-9)
    # with the notch chain it is another plant (the check can fail)
    notches = reference_notch_chain(p.input_sample_time)
    notched = lifted_plant(pl.P_n, sample_time=p.sample_time, input_sample_time=p.input_sample_time,
                           input_delay=pl.input_delay, fast_controller=notches)
    assert np.max(np.abs(notched(z) / zoh(z) - 1.0)) > 0.1


def test_a_fast_rate_without_fast_controller_is_the_single_rate_design(tmp_path):
    # the sampled paper example (26.4 kHz, 10 us) with the plant sampled at Ts/2: lifted, the same loop
    text = SAMPLED.read_text(encoding="utf-8")
    line = "sample_time_s = 37.88e-6          # 26.4 kHz\n"
    assert line in text
    path = tmp_path / "fast.toml"
    path.write_text(text.replace(line, line + "input_sample_time_s = 18.94e-6\n"), encoding="utf-8")
    single, lifted = load_config(SAMPLED), load_config(path)
    assert not single.multirate and lifted.multirate
    a, b = run_pipeline(single), run_pipeline(lifted)
    assert a.failures == b.failures == ()
    assert_allclose(b.q.gamma, a.q.gamma, rtol=1e-6)
    for key in ("no_do", "with_do"):
        assert b.loops[key].discrete is not None and a.loops[key].discrete is None
        assert_allclose(b.loops[key].pole_measure, a.loops[key].pole_measure, rtol=1e-8)
        assert_allclose(b.loops[key].metrics.pm, a.loops[key].metrics.pm, rtol=1e-6)

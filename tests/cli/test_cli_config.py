"""The design configuration: every class of bad file gets exit code 2 and a message naming the field.

Most cases call :func:`dostudy.app.run.run_design` in-process (the configuration is rejected before
any design, so each takes milliseconds); one runs the real command in a subprocess to show the exit
code and the absence of a traceback.  The forms of a model (modes, transfer function, state space)
are checked against each other, and a continuous design with a ``[sampling]`` rate runs end to end
to show the Tustin export.
"""

from __future__ import annotations

import io
import math
import re

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from dostudy.app.config import ConfigError, load_config
from dostudy.app.run import EXIT_CONFIG_ERROR, EXIT_DESIGN_FAILURE, EXIT_OK, run_design
from dostudy.do import CompensatorSpec, do_controller
from dostudy.errors import InvalidParameterError
from dostudy.io.export import read_json
from dostudy.lti.freqresp import freqresp
from dostudy.models import hdd_models, table2_weights
from dostudy.synthesis import design_q
from tests.cli.helpers import SAMPLED, reported_gamma, run_cli

# A small valid configuration (the paper's plant, weights and outer loop), edited per case.
BASE = """
[plant]
form = "tf"
num = [[17586.025049439682], [1388254607.2154684]]
den = [[1.0, 439.8154251812788, 193444.2979564931], [1.0, 2980.7431097259955, 1388254607.2154684]]

[nominal]
form = "tf"
num = [17586.025049439682]
den = [1.0, 439.8154251812788, 193444.2979564931]

[weights]
w1_cutoff_hz = 1000.0
w1_dc_db = -40.0
w1_hf_db = 0.0
w1_order = 2
w2_cutoff_hz = 7000.0
w2_dc_db = 0.0
w2_hf_db = -40.0
w2_order = 2

[compensator]
mode = "fixed"
complex_poles = [[8000.0, 0.5]]

[outer]
rule = "observer"
crossover_hz = 960.0
"""

#: The nominal model's coefficients in BASE.
NOMINAL = "num = [17586.025049439682]\nden = [1.0, 439.8154251812788, 193444.2979564931]"

SAMPLING = """
[sampling]
sample_time_s = 37.88e-6
input_delay_s = 10.0e-6
"""


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new)


def drop_section(text: str, name: str) -> str:
    return re.sub(rf"\n\[{name}\]\n(?:[^\[\n][^\n]*\n)*", "\n", text)


EXPLICIT_Z = 'rule = "explicit"\ndomain = "z"\nnum = [0.5]\nden = [1.0, -0.5]'

#: (case, configuration text, what the message must contain)
BAD = [
    ("missing section", drop_section(BASE, "weights"), "missing section [weights]"),
    ("missing key", edit(BASE, "w2_cutoff_hz = 7000.0\n", ""), "[weights].w2_cutoff_hz is required"),
    ("wrong type", edit(BASE, "crossover_hz = 960.0", 'crossover_hz = "fast"'),
     "[outer].crossover_hz must be a number, got 'fast' (str)"),
    ("wrong type in a list", edit(BASE, "num = [17586.025049439682]\n", 'num = [1.0, "a"]\n'),
     "[nominal].num must be a non-empty list of finite numbers"),
    ("wrong type: bool", edit(BASE, "w1_order = 2", "w1_order = true"),
     "[weights].w1_order must be an integer"),
    ("negative cutoff", edit(BASE, "w1_cutoff_hz = 1000.0", "w1_cutoff_hz = -3"),
     "[weights].w1_cutoff_hz must be > 0, got -3 (bad.toml)"),
    ("zero crossover", edit(BASE, "crossover_hz = 960.0", "crossover_hz = 0"),
     "[outer].crossover_hz must be > 0"),
    ("negative delay", BASE + SAMPLING.replace("10.0e-6", "-1e-6"), "[sampling].input_delay_s must be >= 0"),
    ("tail bound too large", BASE + "\n[design]\nminimal_tail_rtol = 0.5\n",
     "[design].minimal_tail_rtol must be < 0.01, got 0.5"),
    ("tail bound negative", BASE + "\n[design]\nminimal_tail_rtol = -1e-6\n",
     "[design].minimal_tail_rtol must be > 0"),
    ("unknown key", edit(BASE, "w1_cutoff_hz", "w1_cutof_hz"),
     "[weights] has unknown key(s) 'w1_cutof_hz'; allowed: w1_cutoff_hz"),
    ("unknown section", BASE + "\n[plnat]\nform = 'tf'\n", "unknown section(s) [plnat]; allowed: [plant]"),
    ("key of another form", edit(BASE, 'form = "tf"\nnum = [[', 'form = "tf"\nA = [[1.0]]\nnum = [['),
     "[plant] key(s) 'A' are not used with form = 'tf'"),
    ("unknown choice", edit(BASE, 'rule = "observer"', 'rule = "lqg"'), "[outer].rule must be one of"),
    ("first_mode without modes", edit(BASE, 'form = "tf"\n' + NOMINAL, 'form = "first_mode"'),
     "[nominal].form = 'first_mode' needs [plant].form = 'modes'"),
    ("improper plant", edit(BASE, "num = [17586.025049439682]\n", "num = [1.0, 0.0, 0.0, 0.0]\n"),
     "[nominal].num has degree 3 > degree 2 of den"),
    ("W1 not low-pass", edit(BASE, "w1_dc_db = -40.0", "w1_dc_db = 10.0"), "[weights].w1_dc_db must be <"),
    ("mismatched time base: z controller, continuous design",
     edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', EXPLICIT_Z), "[outer].domain = 'z'"),
    ("mismatched time base: two sample times",
     edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', EXPLICIT_Z + "\nsample_time_s = 1e-5") + SAMPLING,
     "[outer].sample_time_s = 1e-05 s differs from [sampling].sample_time_s = 3.788e-05 s"),
    ("mismatched time base: delay on a continuous design",
     BASE + SAMPLING + 'design = "continuous"\n',
     "[sampling].input_delay_s = 1e-05 s needs design = 'discrete'"),
    ("search in z",
     edit(BASE, 'mode = "fixed"\ncomplex_poles = [[8000.0, 0.5]]', 'mode = "search"') + SAMPLING,
     "[compensator].mode = 'search' is not supported for a discrete design"),
    ("invalid TOML", BASE + "\n[outer\n", "not valid TOML"),
]


#: A small valid configuration on the NSS benchmark (the example data/design_nss_v2.toml, abridged).
NSS_BASE = """
[plant]
form = "nss"
version = 2
model = 1

[nominal]
form = "first_mode"

[weights]
w1_cutoff_hz = 200.0
w1_dc_db = -40.0
w1_hf_db = 0.0
w2_cutoff_hz = 5000.0
w2_dc_db = 0.0
w2_hf_db = -40.0

[sampling]
sample_time_s = 3.787878787878788e-5
input_sample_time_s = 1.893939393939394e-5
input_delay_s = 1.0e-5

[design]
inverse_model = "allpass"

[outer]
rule = "nss_reference"

[evaluation]
revolutions = 3
"""

MULTIRATE = ('rule = "multirate"\nslow_num = [0.1, -0.09]\nslow_den = [1.0, -1.0]\nfast_num = [1.0]\n'
             "fast_den = [1.0]")
TU_HALF = "input_sample_time_s = 1.894e-5\n"

BAD += [
    ("nss: unknown version", edit(NSS_BASE, "version = 2", "version = 3"), "[plant].version must be 1 or 2"),
    ("nss: model out of range", edit(NSS_BASE, "model = 1", "model = 19"), "[plant].model must be 1 .. 18"),
    ("nss: model zero", edit(NSS_BASE, "model = 1", "model = 0"), "[plant].model must be >= 1"),
    ("nss: negative loop gain", edit(NSS_BASE, "model = 1", "model = 1\nloop_gain = -1.0"),
     "[plant].loop_gain must be > 0"),
    ("nss: key of another form", edit(NSS_BASE, "model = 1", "model = 1\ngain_scale = 2.0"),
     "[plant] key(s) 'gain_scale' are not used with form = 'nss'"),
    ("nss: not a nominal form", edit(NSS_BASE, 'form = "first_mode"', 'form = "nss"'),
     "[nominal].form must be one of 'modes', 'tf', 'ss'"),
    ("nss: without sampling", drop_section(NSS_BASE, "sampling"),
     "[plant].form = 'nss' is a sampled benchmark"),
    ("nss: wrong input delay", edit(NSS_BASE, "input_delay_s = 1.0e-5", "input_delay_s = 2.0e-5"),
     "[sampling].input_delay_s = 2e-05 s differs from the NSS benchmark's Td = 1e-05 s"),
    ("nss: wrong fast rate", edit(NSS_BASE, "input_sample_time_s = 1.893939393939394e-5",
                                  "input_sample_time_s = 1.2626262626262626e-5"),  # Ts/3
     "[sampling].input_sample_time_s = 1.262626263e-05 s differs from the NSS benchmark's Tu"),
    ("nss: single rate", edit(NSS_BASE, "input_sample_time_s = 1.893939393939394e-5\n", ""),
     "[sampling].input_sample_time_s = 3.787878788e-05 s differs from the NSS benchmark's Tu"),
    ("fast rate not dividing the sample time", BASE + SAMPLING + "input_sample_time_s = 1.5e-5\n",
     "[sampling].input_sample_time_s = 1.5e-05 s must divide sample_time_s"),
    ("fast rate on a continuous design", BASE + SAMPLING.replace("input_delay_s = 10.0e-6\n", "")
     + 'design = "continuous"\ninput_sample_time_s = 1.894e-5\n',
     "[sampling].input_sample_time_s (a fast input rate) needs design = 'discrete'"),
    ("multirate without sampling", edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', MULTIRATE),
     "[outer].rule = 'multirate' (a multirate controller in z) needs a discrete design"),
    ("multirate: missing fast controller",
     edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', MULTIRATE.split("\nfast_num")[0]) + SAMPLING
     + TU_HALF, "[outer].fast_num is required"),
    ("multirate: improper slow controller",
     edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', MULTIRATE.replace("slow_den = [1.0, -1.0]",
                                                                              "slow_den = [1.0]")) + SAMPLING
     + TU_HALF, "[outer].slow_num has a higher degree than slow_den"),
    ("nss_reference: key of another rule", edit(NSS_BASE, 'rule = "nss_reference"',
                                                'rule = "nss_reference"\nslow_num = [1.0]'),
     "[outer] key(s) 'slow_num' are not used with rule = 'nss_reference'"),
    ("nss_reference: missing file", edit(NSS_BASE, 'rule = "nss_reference"',
                                         'rule = "nss_reference"\nfile = "no_such_controller.toml"'),
     "[outer].file: "),
    ("nss_reference: notches at another rate",
     edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', 'rule = "nss_reference"') + SAMPLING
     + "input_sample_time_s = 1.2626666666666667e-05\n",
     "[outer].rule = 'nss_reference' runs its notches at Ts/2"),
    ("evaluation without the benchmark", BASE + "\n[evaluation]\nrevolutions = 3\n",
     "[evaluation] runs the NSS benchmark's PES evaluation: it needs [plant].form = 'nss'"),
    ("evaluation: zero revolutions", edit(NSS_BASE, "revolutions = 3", "revolutions = 0"),
     "[evaluation].revolutions must be >= 1"),
    ("evaluation: unknown executor",
     edit(NSS_BASE, "revolutions = 3", 'revolutions = 3\nexecutor = "threads"'),
     "[evaluation].executor must be one of 'process', 'serial', 'dask'"),
]


@pytest.mark.parametrize(("case", "text", "expected"), BAD, ids=[c for c, _, _ in BAD])
def test_bad_config_exits_2_and_names_the_field(tmp_path, case, text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    err = io.StringIO()
    code = run_design(path, tmp_path / "out", quiet=True, stdout=io.StringIO(), stderr=err)
    message = err.getvalue()
    assert code == EXIT_CONFIG_ERROR, message
    assert message.startswith("ConfigError: ") and expected in message, message
    assert "(bad.toml)" in message and "Traceback" not in message
    assert not (tmp_path / "out").exists()  # nothing designed, nothing written


def test_missing_file_is_a_config_error(tmp_path):
    err = io.StringIO()
    assert run_design(tmp_path / "nope.toml", quiet=True, stderr=err) == EXIT_CONFIG_ERROR
    assert "configuration file not found" in err.getvalue()


def test_the_command_exits_2_without_traceback(tmp_path):
    path = tmp_path / "design.toml"
    path.write_text(edit(BASE, "w1_cutoff_hz = 1000.0", "w1_cutoff_hz = -3"), encoding="utf-8")
    proc = run_cli("design", str(path), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "ConfigError: [weights].w1_cutoff_hz must be > 0, got -3 (design.toml)"


def test_a_failing_stage_exits_1_and_names_it(tmp_path):
    # P_n of relative degree 5 against P_id of relative degree 4: P_id P_n^-1 is improper
    path = tmp_path / "improper.toml"
    fifth_order = "num = [1.0]\nden = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"
    path.write_text(edit(BASE, NOMINAL, fifth_order), encoding="utf-8")
    err = io.StringIO()
    code = run_design(path, tmp_path / "out", quiet=True, stdout=io.StringIO(), stderr=err)
    assert code == EXIT_DESIGN_FAILURE
    assert err.getvalue().startswith("DesignFailure: design failed at stage 'Q design': ")


def test_an_unstable_loop_exits_1_and_still_writes_the_report(tmp_path):
    # positive feedback of gain 100 around P_id (DC gain 0.09): the loop without DO is unstable
    path = tmp_path / "unstable.toml"
    explicit = 'rule = "explicit"\nnum = [-100.0]\nden = [1.0]'
    path.write_text(edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', explicit), encoding="utf-8")
    err = io.StringIO()
    code = run_design(path, tmp_path / "out", quiet=True, stdout=io.StringIO(), stderr=err)
    assert code == EXIT_DESIGN_FAILURE
    assert "stage 'checks'" in err.getvalue() and "total loop (no DO)" in err.getvalue()
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "**Verdict: FAILED: total loop (no DO)" in report and "| no DO | UNSTABLE |" in report


def test_the_three_forms_build_the_same_models(tmp_path):
    m = hdd_models()
    w = 2 * np.pi * np.geomspace(1.0, 1e5, 200)
    ss = control.ss(m.P_id)

    def rows(M):
        row = lambda r: "[" + ", ".join(repr(float(x)) for x in r) + "]"  # noqa: E731
        return "[" + ", ".join(row(r) for r in np.atleast_2d(M)) + "]"

    text = edit(BASE, 'form = "tf"\nnum = [[17586.025049439682], [1388254607.2154684]]\n'
                      "den = [[1.0, 439.8154251812788, 193444.2979564931], [1.0, 2980.7431097259955, "
                      "1388254607.2154684]]",
                f'form = "ss"\nA = {rows(ss.A)}\nB = {rows(ss.B)}\nC = {rows(ss.C)}\nD = {rows(ss.D)}')
    (tmp_path / "ss.toml").write_text(text, encoding="utf-8")
    cfg = load_config(tmp_path / "ss.toml")
    assert_allclose(freqresp(cfg.plant.model, w), freqresp(m.P_id, w), rtol=1e-10)
    # modes: gain_scale * sum gain_i / (s^2 + 2 zeta_i w_i s + w_i^2); first_mode = the first term
    modes = edit(text, text[text.index('form = "ss"'):text.index("\n[nominal]")],
                 'form = "modes"\nfrequency_hz = [70.0, 5930.0]\ndamping = [0.5, 0.04]\ngain = [1.0, -0.02]\n'
                 "gain_scale = 17586.0\n")
    modes = edit(modes, 'form = "tf"\n' + NOMINAL, 'form = "first_mode"')
    (tmp_path / "modes.toml").write_text(modes, encoding="utf-8")
    cfg = load_config(tmp_path / "modes.toml")
    s = 1j * w
    w1, w2 = 2 * np.pi * 70.0, 2 * np.pi * 5930.0
    first = 17586.0 / (s**2 + 2 * 0.5 * w1 * s + w1**2)
    assert_allclose(freqresp(cfg.nominal.model, w), first, rtol=1e-10)
    assert_allclose(freqresp(cfg.plant.model, w), first - 0.02 * 17586.0 / (s**2 + 2 * 0.04 * w2 * s + w2**2),
                    rtol=1e-9)


def test_continuous_design_with_a_rate_exports_the_tustin_c_do(tmp_path):
    path = tmp_path / "rate.toml"
    rate = '\n[sampling]\nsample_time_s = 1.0e-5\ndesign = "continuous"\n\n[output]\nname = "cdo"\n'
    path.write_text(BASE + rate, encoding="utf-8")
    code = run_design(path, tmp_path / "out", quiet=True, stdout=io.StringIO(), stderr=io.StringIO())
    assert code == EXIT_OK
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    m = hdd_models()
    W1, W2 = table2_weights()
    qd = design_q(m.P_id, m.P_n, W1, W2)
    assert_allclose(reported_gamma(report), qd.gamma, rtol=1e-7)
    do = do_controller(qd, m.P_n, compensator=CompensatorSpec(complex_poles=((2 * math.pi * 8000.0, 0.5),)))
    ref_d = control.sample_system(do.C_DO, 1e-5, method="tustin")
    f = read_json(tmp_path / "out" / "cdo.json")
    w = np.geomspace(1.0, 0.999 * np.pi / 1e-5, 400)
    _, h = signal.sosfreqz(f.sos, worN=w * 1e-5)
    ref = freqresp(ref_d, w)
    assert_allclose(h, ref, rtol=0, atol=1e-8 * np.max(np.abs(ref)))


def test_config_error_is_an_invalid_parameter_error():
    from dostudy.errors import InvalidParameterError

    assert issubclass(ConfigError, InvalidParameterError)


def test_explicit_weights_equal_the_eq2_parameters(tmp_path):
    W1, W2 = table2_weights()
    n1, d1 = (list(map(float, c[0][0])) for c in (W1.num, W1.den))
    n2, d2 = (list(map(float, c[0][0])) for c in (W2.num, W2.den))
    block = BASE[BASE.index("[weights]"):BASE.index("[compensator]")]
    text = edit(BASE, block, f"[weights]\nw1_num = {n1}\nw1_den = {d1}\nw2_num = {n2}\nw2_den = {d2}\n\n")
    (tmp_path / "w.toml").write_text(text, encoding="utf-8")
    cfg = load_config(tmp_path / "w.toml")
    w = 2 * np.pi * np.geomspace(1.0, 1e6, 200)
    assert_allclose(freqresp(cfg.weights.W1, w), freqresp(W1, w), rtol=1e-12)
    assert_allclose(freqresp(cfg.weights.W2, w), freqresp(W2, w), rtol=1e-12)
    both = edit(text, "w1_num", "w1_cutoff_hz = 1000.0\nw1_num")
    (tmp_path / "both.toml").write_text(both, encoding="utf-8")
    with pytest.raises(ConfigError, match=r"gives w1 both as w1_num/w1_den and as eq. \(2\) parameters"):
        load_config(tmp_path / "both.toml")


def test_an_explicit_discrete_outer_controller_closes_the_sampled_loop(tmp_path):
    # the [outer] schema the NSS benchmark needs: a controller in z at the design's sample time
    from dostudy.app.design import run_pipeline
    from dostudy.lti.sampling import zoh_with_delay
    from dostudy.servo.outer import outer_loop

    dt = 37.88e-6
    m = hdd_models()
    C = outer_loop(m.P_n, m.P_id, crossover_hz=960.0).C  # eq. (28), given to the command as C(z)
    Cd = control.tf(control.sample_system(control.ss(C), dt, method="tustin",
                                          prewarp_frequency=2 * math.pi * 960.0))
    num, den = (list(map(float, c[0][0])) for c in (Cd.num, Cd.den))
    explicit = f'rule = "explicit"\ndomain = "z"\nnum = {num}\nden = {den}\nsample_time_s = {dt!r}'
    text = edit(BASE, 'rule = "observer"\ncrossover_hz = 960.0', explicit)
    text = edit(text, 'mode = "fixed"\ncomplex_poles = [[8000.0, 0.5]]', 'mode = "none"')
    text = text + SAMPLING + '\n[design]\ninverse_model = "allpass"\n'
    (tmp_path / "z.toml").write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    code = run_design(tmp_path / "z.toml", out, quiet=True, stdout=io.StringIO(), stderr=io.StringIO())
    summary = __import__("json").loads((out / "summary.json").read_text())
    # the loop without DO closed here from the same pieces: P_id,d and the given C(z)
    rho = np.max(np.abs(control.feedback(zoh_with_delay(m.P_id, dt, 10e-6), Cd).poles()))
    assert_allclose(summary["loops"]["no_do"]["pole_measure"], rho, rtol=1e-8)
    assert code == EXIT_OK and rho < 1.0 and summary["loops"]["with_do"]["stable"]
    # the same controller as the observer rule of the sampled example: the same loop with DO
    ref = run_pipeline(load_config(SAMPLED)).loops["with_do"]
    got = summary["loops"]["with_do"]
    assert_allclose([got["pole_measure"], got["r1"], got["gm_db"], got["pm_deg"]],
                    [ref.pole_measure, ref.metrics.r1, ref.metrics.gm_db, ref.metrics.pm], rtol=1e-6)


def test_the_renderers_refuse_a_block_of_unknown_kind(tmp_path):
    # a block the renderers do not know would vanish from the report without a word
    from dostudy.app.report import BLOCK_KINDS, render_html, render_markdown

    blocks = [("h", 1, "title"), ("p", "text"), ("ul", ["a", "b"]), ("table", ["x", "y"], [["1", "2"]])]
    md, page = render_markdown(blocks, tmp_path), render_html(blocks, "t")
    assert "| x | y |" in md and "- a" in md and "<table>" in page and "<li>b</li>" in page
    for bad in ("TABLE", "paragraph"):
        with pytest.raises(InvalidParameterError, match=f"unknown report block kind '{bad}'"):
            render_markdown([*blocks, (bad, "x")], tmp_path)
        with pytest.raises(InvalidParameterError, match=str(BLOCK_KINDS[0])):
            render_html([(bad, "x"), *blocks], "t")

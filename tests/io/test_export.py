"""Filter export: sections against the model, the C header compiled and run against sosfilt, JSON round trip.

Two filters: a synthetic 8th-order low-pass with a lightly damped resonance (ZOH at
dt = 37.88 us, 26.4 kHz) and the paper's DO (``design_q`` with the defaults on the HDD models,
``do_controller`` with the 8 kHz, zeta = 0.5 compensator stand-in of tests/do/test_observer.py
rather than the optimized one of eq. 23, which takes minutes), Tustin at 100 kHz.
"""

from __future__ import annotations

import math
import shutil
import subprocess

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from dostudy.errors import ExportError, ImproperModelError, InvalidParameterError, ModelError, NotSISOError
from dostudy.io.export import float32_sensitivity, read_json, to_sos, write_c_header, write_json
from dostudy.lti.sections import cascade_response

U32 = 2.0**-24  # unit roundoff of float32
N_SAMPLES = 2000

C_PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include "filt.h"

/* usage: prog input.txt output.txt -- input: one hex float per line; output: the coefficients
   (row by row) then one output sample per line, all as exact hex floats (%a) */
int main(int argc, char **argv)
{
    char line[128];
    int i, j;
    filt_state st;
    FILE *in, *out;
    if (argc != 3) return 2;
    in = fopen(argv[1], "r");
    out = fopen(argv[2], "w");
    if (in == NULL || out == NULL) return 3;
    for (i = 0; i < FILT_N_SECTIONS; ++i)
        for (j = 0; j < 6; ++j) fprintf(out, "%a\n", (double)filt_sos[i][j]);
    filt_init(&st);
    while (fgets(line, sizeof line, in) != NULL) {
        double x = strtod(line, NULL);
        fprintf(out, "%a\n", (double)filt_step(&st, (REAL)x));
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 4;
}
"""


def synthetic_filter() -> control.TransferFunction:
    """Low-pass (4th-order Butterworth-like, 2 kHz) x resonance (4 kHz, zeta 0.02) x notch pair, ZOH."""
    wl, wr, wn = 2 * math.pi * 2000, 2 * math.pi * 4000, 2 * math.pi * 1500
    G = (
        control.tf([wr**2], [1, 2 * 0.02 * wr, wr**2])
        * control.tf([1, 2 * 0.05 * wn, wn**2], [1, 2 * 0.3 * wn, wn**2])
        * control.tf([wl**4], [1, 2.613 * wl, 3.414 * wl**2, 2.613 * wl**3, wl**4])
    )
    return control.sample_system(G, 37.88e-6, method="zoh")


def paper_do() -> control.StateSpace:
    from dostudy.do import CompensatorSpec, do_controller
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import design_q

    m = hdd_models()
    W1, W2 = table2_weights()
    qd = design_q(m.P_id, m.P_n, W1, W2)
    do = do_controller(qd, m.P_n, compensator=CompensatorSpec(complex_poles=((2 * math.pi * 8000, 0.5),)))
    return control.sample_system(do.C_DO, 1e-5, method="tustin")


@pytest.fixture(scope="module", params=["synthetic", "paper_do"])
def filt(request):
    sys_d = synthetic_filter() if request.param == "synthetic" else paper_do()
    return request.param, sys_d, to_sos(sys_d)


def test_sections_reproduce_the_model(filt):
    _, sys_d, sos = filt
    assert sos.dtype == np.float64 and sos.shape[1] == 6
    assert_array_equal(sos[:, 3], 1.0)
    w = np.linspace(1e-3, np.pi, 1500)
    ref = np.asarray(sys_d(np.exp(1j * w)), dtype=complex).ravel()  # python-control's own evaluation
    _, h = signal.sosfreqz(sos, worN=w)
    peak = float(np.max(np.abs(ref)))
    assert_allclose(h, ref, rtol=0, atol=1e-9 * peak)
    # the L-infinity rule: every partial cascade but the full one has peak gain 1 (on the check grid)
    z = np.exp(1j * np.linspace(1e-4, np.pi, 4000))
    for i in range(1, sos.shape[0]):
        assert float(np.max(np.abs(cascade_response(sos[:i], z)))) <= 1.0 + 1e-3


def test_float32_sensitivity(filt):
    name, _, sos = filt
    s = float32_sensitivity(sos)
    assert len(s.section_pole_shift) == sos.shape[0]
    assert not s.outside_margin and s.min_margin_float32 > 1e-3
    # float32 coefficients: a few float32 ulps times the pole sensitivity (measured 6e-8 and 4e-7)
    assert 0 < s.max_pole_shift < 1e-5
    assert abs(s.min_margin_float32 - s.min_margin_float64) <= s.max_pole_shift
    assert 0 < s.response_error < 1e-4


def _signal(dt: float) -> np.ndarray:
    """Chirp from 10 Hz to 0.45 fs plus seeded noise, rounded to float32-exact values."""
    t = np.arange(N_SAMPLES) * dt
    x = signal.chirp(t, f0=10.0, t1=t[-1], f1=0.45 / dt, method="logarithmic")
    x = x + 0.1 * np.random.default_rng(7).standard_normal(N_SAMPLES)
    return x.astype(np.float32).astype(np.float64)


def _run_c(tmp_path, sos, dt, dtype, x) -> tuple[np.ndarray, np.ndarray]:
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no system C compiler (cc) on PATH: the exported header cannot be compiled here")
    write_c_header(tmp_path / "filt.h", sos, name="filt", sample_time_s=dt, dtype=dtype)
    src = tmp_path / "prog.c"
    src.write_text(f"#define REAL {dtype}\n" + C_PROGRAM, encoding="utf-8")
    exe = tmp_path / "prog"
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-ffp-contract=off"]
    build = [cc, *flags, str(src), "-o", str(exe), "-lm"]
    subprocess.run(build, check=True, capture_output=True, timeout=120)
    (tmp_path / "x.txt").write_text("".join(f"{float(v).hex()}\n" for v in x), encoding="utf-8")
    subprocess.run([str(exe), str(tmp_path / "x.txt"), str(tmp_path / "y.txt")], check=True, timeout=60)
    vals = np.array([float.fromhex(s) for s in (tmp_path / "y.txt").read_text().split()])
    n = 6 * sos.shape[0]
    return vals[:n].reshape(-1, 6), vals[n:]


def _roundoff_bound(sos: np.ndarray, x: np.ndarray) -> float:
    """First-order worst-case bound of the float32 arithmetic error of DF2T, absolute.

    In section ``i`` each step rounds ``y = b0 x + s0`` (2 operations), ``s0' = b1 x - a1 y + s1``
    (4) and ``s1' = b2 x - a2 y`` (3); an operation count ``k`` gives ``|err| <= k u sum|terms|``.
    These errors re-enter through the section's own poles and the later sections: their gain
    to the output is at most the l1 norm of the impulse response of ``(1/A_i) H_{i+1} ... H_n``.
    """
    total = 0.0
    imp = np.zeros(40_000)
    imp[0] = 1.0
    for i, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        xi = signal.sosfilt(sos[:i], x) if i else x
        yi = signal.sosfilt(sos[i : i + 1], xi)
        s1 = np.concatenate([[0.0], b2 * xi[:-1] - a2 * yi[:-1]])
        s0 = yi - b0 * xi
        step = (
            2 * np.max(np.abs(b0 * xi) + np.abs(s0))
            + 4 * np.max(np.abs(b1 * xi) + np.abs(a1 * yi) + np.abs(s1))
            + 3 * np.max(np.abs(b2 * xi) + np.abs(a2 * yi))
        )
        g = signal.sosfilt(np.vstack([[1.0, 0.0, 0.0, 1.0, a1, a2], sos[i + 1 :]]), imp)
        total += U32 * step * float(np.sum(np.abs(g)))
    return total


@pytest.mark.parametrize("dtype", ["double", "float"])
def test_c_header_matches_sosfilt(filt, dtype, tmp_path):
    name, sys_d, sos = filt
    x = _signal(float(sys_d.dt))
    coef, y = _run_c(tmp_path, sos, float(sys_d.dt), dtype, x)
    # the compiled coefficients are exactly sos (double) or sos.astype(float32) (float), in order
    assert_array_equal(coef, sos if dtype == "double" else sos.astype(np.float32).astype(np.float64))
    ref = signal.sosfilt(sos, x)
    peak = float(np.max(np.abs(ref)))
    err = float(np.max(np.abs(y - ref))) / peak
    if dtype == "double":
        assert err <= 1e-12, f"{name}: double header differs from sosfilt by {err:.2e} (relative to the peak)"
        return
    # float: the coefficient rounding (exact effect on this signal, computed in float64) plus the
    # worst-case first-order bound of the float32 arithmetic; a factor 2 covers the neglected
    # second-order terms (products of the two errors, each ~1e-5 here)
    e_coef = float(np.max(np.abs(signal.sosfilt(coef, x) - ref))) / peak
    bound = 2.0 * (e_coef + _roundoff_bound(sos, x) / peak)
    assert err <= bound, f"{name}: float error {err:.2e} > bound {bound:.2e} (coefficients {e_coef:.2e})"
    assert err <= 1e-3, f"{name}: float header error {err:.2e}"


def test_json_round_trip_is_bit_exact(filt, tmp_path):
    name, sys_d, sos = filt
    meta = {"sample_time_s": float(sys_d.dt), "name": name, "input": "y", "output": "d_hat"}
    p = write_json(tmp_path / "sub" / f"{name}.json", sos, meta)
    back = read_json(p)
    assert back.sos.dtype == np.float64 and back.sos32.dtype == np.float32
    assert back.sos.tobytes() == sos.tobytes()
    assert back.sos32.tobytes() == sos.astype(np.float32).tobytes()
    assert back.sample_time_s == float(sys_d.dt) and back.meta == meta
    # an edited coefficient is caught
    text = p.read_text()
    first = repr(float(sos[0, 0]))
    p.write_text(text.replace(f'"{first}"', f'"{float(sos[0, 0]) * (1 + 1e-15)!r}"', 1))
    with pytest.raises(ExportError, match="differ|sha256"):
        read_json(p)


def test_to_sos_rejects_what_cannot_be_exported():
    G = control.tf([1.0], [1.0, 1.0])
    with pytest.raises(ModelError, match="discrete-time"):
        to_sos(G)
    with pytest.raises(ModelError, match="numeric sample time"):
        to_sos(control.tf([1.0], [1.0, -0.5], True))
    with pytest.raises(ImproperModelError, match="improper"):
        to_sos(control.tf([1.0, 0.0, 0.0], [1.0, -0.5], 1e-3))
    with pytest.raises(NotSISOError):
        to_sos(control.ss(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.zeros((2, 2)), 1e-3))
    unstable = control.tf([1.0], [1.0, -1.2], 1e-3)
    with pytest.raises(ModelError, match="must be stable"):
        to_sos(unstable)
    sos = to_sos(unstable, allow_unstable=True)
    assert_allclose(sos, [[0.0, 1.0, 0.0, 1.0, -1.2, 0.0]], rtol=1e-12, atol=1e-12)
    assert_allclose(to_sos(control.ss([], [], [], [[2.5]], 1e-3)), [[2.5, 0, 0, 1, 0, 0]], rtol=0, atol=0)


def test_writers_reject_bad_input(tmp_path):
    sos = np.array([[0.5, 0.5, 0.0, 1.0, -0.2, 0.0]])
    with pytest.raises(InvalidParameterError, match="C identifier"):
        write_c_header(tmp_path / "a.h", sos, name="2bad", sample_time_s=1e-4)
    with pytest.raises(InvalidParameterError, match="dtype"):
        write_c_header(tmp_path / "a.h", sos, name="ok", sample_time_s=1e-4, dtype="half")
    with pytest.raises(InvalidParameterError, match="a0 = 1"):
        write_json(tmp_path / "a.json", sos * 2, {"sample_time_s": 1e-4})
    with pytest.raises(InvalidParameterError, match="sample_time_s"):
        write_json(tmp_path / "a.json", sos, {"name": "x"})
    with pytest.raises(ExportError, match="not a dostudy.sos"):
        (tmp_path / "b.json").write_text("{}")
        read_json(tmp_path / "b.json")

"""The notebooks' Rerun recordings: each declared file exists, is well formed, and a few of its
values agree with the library.

The recordings are build products of the notebooks (``book/recordings/*.rrd``, not committed):
``make test`` runs nbval, which executes the notebooks and writes them, before this file runs.
Run ``make study`` (or ``make nbval``) first when running pytest by hand.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
from numpy.testing import assert_allclose

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import run_study  # noqa: E402

from dostudy.io.recording import read_recording  # noqa: E402

RECORDINGS = ROOT / "book" / "recordings"
DECLARED = [
    (nb_path.stem, name)
    for nb_path in run_study.notebooks_in_toc()
    for name in run_study.declared_recordings(nbformat.read(nb_path, as_version=4))
]


def _read(name: str):
    path = RECORDINGS / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `make study` (or `make nbval`) to write the recordings")
    return read_recording(path)


def _db(sys_, f_hz):
    return 20 * np.log10(np.abs(np.array([complex(sys_(2j * np.pi * f)) for f in f_hz])))


def assert_within_index_rounding(values, curve, f_hz, atol=1e-6):
    """Each recorded value lies within the library curve's range over its timeline bin.

    The spectra timeline stores round(1000 log10 f), so a value computed at f is shown at a
    frequency up to half a milli-decade away: on a steep resonance flank that moves the curve by
    a tenth of a dB. The exact check is that the recorded value lies between the curve's values
    at the two ends of the bin (the curve is monotone over so short a bin).
    """
    lo = curve(f_hz * 10 ** (-0.0005))
    hi = curve(f_hz * 10 ** 0.0005)
    mid = curve(f_hz)
    low = np.minimum(np.minimum(lo, hi), mid) - atol
    high = np.maximum(np.maximum(lo, hi), mid) + atol
    bad = np.flatnonzero((values < low) | (values > high))
    assert bad.size == 0, f"{bad.size} values outside their bin, first at {f_hz[bad[0]]:.6g} Hz"


def test_every_notebook_declares_a_recording():
    stems = {stem for stem, _ in DECLARED}
    assert stems == {p.stem for p in run_study.notebooks_in_toc()}


@pytest.mark.parametrize("stem, name", DECLARED, ids=[n for _, n in DECLARED])
def test_declared_recording_is_well_formed(stem, name):
    rec = _read(name)
    assert rec.application_id == "dostudy"
    # fixed recording ids "<notebook stem>/<what>" keep the files reproducible
    assert rec.recording_id.startswith(stem + "/")
    assert rec.has_blueprint, "every recording carries its default blueprint"
    assert rec.series, "a recording without series"
    for entity, s in rec.series.items():
        assert s.values.size > 0 and np.all(np.isfinite(s.values)), entity
        assert np.all(np.diff(s.index) > 0), f"{entity}: timeline not strictly increasing"


def test_hdd_plant_spectra_match_the_models():
    from dostudy.models import hdd_models

    m = hdd_models()
    rec = _read("01_conventional_do_spectra.rrd")
    for entity, sys_ in (("plant/P_n/magnitude_db", m.P_n), ("plant/P_id/magnitude_db", m.P_id)):
        s = rec[entity]
        assert_within_index_rounding(s.values, lambda f, sys_=sys_: _db(sys_, f), s.frequency_hz)


def test_weight_spectra_match_table2():
    from dostudy.models import table2_weights

    W1, W2 = table2_weights()
    rec = _read("02_framework_spectra.rrd")
    for entity, W in (("weights/W1_inv/magnitude_db", W1), ("weights/W2_inv/magnitude_db", W2)):
        s = rec[entity]
        assert_within_index_rounding(s.values, lambda f, W=W: -_db(W, f), s.frequency_hz)


def test_allpass_factor_has_unit_gain():
    s = _read("03_allpass_inverse_spectra.rrd")["allpass/B_us_over_B_bar/magnitude_db"]
    assert_allclose(s.values, 0.0, rtol=0, atol=1e-6)


def test_hdd_outer_loop_and_sensitivity_match_the_library():
    from dostudy.models import hdd_models
    from dostudy.servo import outer_loop

    m = hdd_models()
    C = outer_loop(m.P_n, m.P_id).C
    rec = _read("05_hdd_application_loops.rrd")
    L = m.P_id * C

    def loop(f):
        return np.array([complex(L(2j * np.pi * fi)) for fi in f])

    s = rec["open_loop/P_id_C/magnitude_db"]
    assert_within_index_rounding(s.values, lambda f: 20 * np.log10(np.abs(loop(f))), s.frequency_hz)
    s = rec["sensitivity/u_Pin_over_d/none/magnitude_db"]
    assert_within_index_rounding(s.values, lambda f: -20 * np.log10(np.abs(1 + loop(f))), s.frequency_hz)


def test_fig9_disturbance_time_series_is_eq29():
    from dostudy.simulation import fig9_disturbance

    s = _read("05_hdd_application_time.rrd")["fig9_plant_input/d/current_A"]
    # times are stored as integer nanoseconds: |d'(t)| <= 2 pi (50 + 0.5*500 + 0.3*1000) < 3800 /s,
    # so the time quantization alone moves d by < 3.8e-6
    assert_allclose(s.values, fig9_disturbance(s.index), rtol=0, atol=4e-6)

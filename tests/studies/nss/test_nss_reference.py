"""Tests of dostudy.studies.nss.reference: the PID + notch design (sec. 7) and evaluate_cases (sec. 6).

Oracles: an independent reading of the benchmark's parameters (its computed notch zero
frequencies and depths, PID zeros and response at 1 kHz), python-control's series connection and
frequency response, single-case evaluations, and the exact stationary NRPE of every case.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, TimeBaseError
from dostudy.studies.nss.disturbances import generate_disturbances
from dostudy.studies.nss.evaluation import evaluate_pes, stationary_nrpe_3sigma
from dostudy.studies.nss.loop import simulate_pes
from dostudy.studies.nss.reference import (
    evaluate_cases,
    load_reference_design,
    notch_characteristics,
    notch_filter,
    reference_notch_chain,
    reference_pid,
)
from tests.studies.nss.conftest import make_case

TS = 60 / 7200 / 220
TC = TS / 2

# ``data/nss_hdd_benchmark.md`` sec. 7, column "zero freq. / notch min. (computed)"
FACTS_NOTCH = {"NF_4100": (4094, -10.0, 4103), "NF_5000": (5002, -20.0, 5002),
               "NF_8200": (8195, -20.0, 8200), "NF_12300": (12294, -20.0, 12300)}


@pytest.mark.parametrize("name", sorted(FACTS_NOTCH))
def test_notch_characteristics_match_the_facts_sheet(name):
    notch = next(n for n in load_reference_design().notches if n.name == name)
    c = notch_characteristics(notch, TC)
    zero_hz, min_db, min_hz = FACTS_NOTCH[name]
    assert_allclose(c["zero_hz"], zero_hz, atol=0.5)
    assert_allclose(c["min_db"], min_db, atol=0.05)
    assert_allclose(c["min_hz"], min_hz, atol=0.5)
    assert_allclose(c["dc_gain"], 1.0, atol=1e-4)
    # the closed-form numerator agrees with the state-space model's zeros
    zeros = np.sort_complex(control.ss2tf(notch_filter(notch, TC)).zeros())
    assert_allclose(np.max(np.abs(np.angle(zeros))) / (2 * math.pi * TC), c["zero_hz"], rtol=1e-9)


def test_notch_chain_is_the_product_of_the_four():
    chain = reference_notch_chain(TC)
    assert chain.nstates == 8 and chain.dt == TC
    z = np.exp(1j * np.linspace(0.01, 3.1, 200))
    prod = np.ones(z.shape, dtype=complex)
    for n in load_reference_design().notches:
        prod *= notch_filter(n, TC)(z)
    assert_allclose(chain(z), prod, rtol=1e-10)


def test_pid_matches_the_facts_sheet():
    pid = reference_pid(TS)
    num, den = pid.num[0][0], pid.den[0][0]
    assert_allclose(num * 1665, [72.0, -141.95, 70.0], rtol=1e-12)
    assert_allclose(den, [1.0, -1.0, 0.0], rtol=0)
    # that reading gives 5 decimals
    assert_allclose(np.sort_complex(pid.zeros()), [0.98576 - 0.02218j, 0.98576 + 0.02218j], atol=1e-5)
    c1k = pid(np.exp(2j * math.pi * 1000 * TS))
    assert_allclose(20 * math.log10(abs(c1k)), -39.9, atol=0.05)
    assert_allclose(math.degrees(np.angle(c1k)), 76.4, atol=0.05)
    with pytest.raises(InvalidParameterError, match="sample_time"):
        reference_pid(0.0)


def test_bad_design_files(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[pid]\nproportional = 2.0\n[notch]\nsample_time_ratio = 2\norder = []\n")
    with pytest.raises(InvalidParameterError, match="integral"):
        load_reference_design(f)
    f.write_text("[pid]\nproportional = 2.0\nintegral = 0.05\nderivative = 70.0\ngain_adjust = 0.0\n"
                 "[notch]\nsample_time_ratio = 2\norder = []\n")
    with pytest.raises(InvalidParameterError, match="gain_adjust"):
        load_reference_design(f)
    f.write_text("[pid]\nproportional = 2.0\nintegral = 0.05\nderivative = 70.0\ngain_adjust = 1.0\n"
                 "[notch]\nsample_time_ratio = 2\norder = ['NF_1']\n")
    with pytest.raises(InvalidParameterError, match="NF_1"):
        load_reference_design(f)


def test_evaluate_cases_order_and_single_case_agreement(plants_v2, controllers):
    res = evaluate_cases(2, revolutions=12, margins=False)
    t = res.table
    assert len(t) == 54 and res.revolutions == 12
    # evperf.m order: loop gain 1, 1.1, 0.9 outer, model 1..18 inner
    assert_allclose(t["loop_gain"].to_numpy(), np.repeat([1.0, 1.1, 0.9], 18), rtol=1e-15)
    assert_allclose(t["model"].to_numpy(), np.tile(np.arange(1, 19), 3), rtol=0)
    d = generate_disturbances(timing=plants_v2.params, revolutions=12)
    for model, gain in ((14, 1.1), (7, 0.9)):
        case = make_case(plants_v2, model, gain, controllers)
        pes = simulate_pes(case, np.append(d.output_disturbance, 0.0), np.append(d.force, [0, 0]))
        m = evaluate_pes(pes, TS)
        row = t[(t["model"] == model) & np.isclose(t["loop_gain"], gain)].iloc[0]
        assert_allclose([row["nrpe_3sigma"], row["rpe_pp"], row["tpe_pp"]],
                        [m.nrpe_3sigma, m.rpe_pp, m.tpe_pp], rtol=1e-12)
        assert_allclose(row["spectral_radius"], case.spectral_radius, rtol=1e-12)


def test_a_parallel_slow_controller_enters_as_the_sum(plants_v2, controllers):
    ks, _ = controllers
    # a "DO" branch of zero gain in parallel with the PID changes nothing ...
    zero_branch = control.tf([0.0, 0.0], [1.0, -0.5], TS)
    a = evaluate_cases(2, slow_controller=control.parallel(ks, zero_branch), revolutions=12).table
    b = evaluate_cases(2, revolutions=12).table
    cols = ["nrpe_3sigma", "rpe_pp", "crossover_hz", "phase_margin_deg", "gain_margin_db"]
    assert_allclose(a[cols].to_numpy(), b[cols].to_numpy(), rtol=1e-8)
    # ... and a slow controller at the wrong rate is refused
    with pytest.raises(TimeBaseError, match="slow_controller"):
        evaluate_cases(2, slow_controller=reference_pid(TC), revolutions=12)
    with pytest.raises(InvalidParameterError, match="seeds"):
        evaluate_cases(2, revolutions=12, seeds={"seed_wrong": 1})


def test_v1_every_case_stable_and_nrpe_near_its_exact_value(plants_v1, controllers, dist_params):
    res = evaluate_cases(1, revolutions=1000)
    t = res.table
    assert len(t) == 30 and t["stable"].all()
    for row in t.itertuples():
        case = make_case(plants_v1, row.model, row.loop_gain, controllers)
        exact = stationary_nrpe_3sigma(case, dist_params)
        # 6 % is beyond 4 Bartlett standard errors for every case (worst 2.8 %, v1 model 5 at 1.1)
        assert abs(row.nrpe_3sigma - exact) < 0.06 * exact, (row.model, row.loop_gain, row.nrpe_3sigma, exact)
    s = res.summary
    assert s.loc["mean", "nrpe_3sigma"] == pytest.approx(t["nrpe_3sigma"].mean(), rel=1e-12)
    assert s.loc["worst", "rpe_pp"] == pytest.approx(t["rpe_pp"].max(), rel=1e-12)
    assert s.loc["worst", "phase_margin_deg"] == pytest.approx(t["phase_margin_deg"].min(), rel=1e-12)
    assert int(s.loc["mean", "n_stable"]) == 30


def test_evaluate_cases_the_same_on_every_executor():
    # a small sweep (v1, 30 cases, 5 revolutions) in worker processes: the same table, float for float
    serial = evaluate_cases(1, revolutions=5)
    process = evaluate_cases(1, revolutions=5, executor="process", max_workers=2)
    pd.testing.assert_frame_equal(process.table, serial.table, check_exact=True)
    pd.testing.assert_frame_equal(process.summary, serial.summary, check_exact=True)
    assert serial.table["stable"].all() and serial.table["gain_margin_db"].notna().all()
    with pytest.raises(InvalidParameterError, match="executor"):
        evaluate_cases(1, revolutions=5, executor="threads")

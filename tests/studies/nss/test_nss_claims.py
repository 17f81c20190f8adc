"""The NSS benchmark's claims-page tables: display strings from a comparison's summary and answer."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pandas as pd
import pytest

from dostudy.errors import InvalidParameterError
from dostudy.studies.nss import claims


def _summary_row(**kw):
    row = dict(n_cases=54, n_stable=54, nrpe_mean=8.3, nrpe_worst=9.0, rpe_pp_mean=11.2, rpe_pp_worst=12.3,
               n_nrpe_improved=0, n_rpe_pp_improved=0, nrpe_change_pct=0.0, rpe_pp_change_pct=0.0,
               gm_min_db=2.11, pm_min_deg=45.4, s_peak_max_db=13.3)
    row.update(kw)
    return row


def _comparison(version=2, revolutions=1000, proposed_stable=54):
    summary = pd.DataFrame({
        "reference": _summary_row(),
        "proposed": _summary_row(n_stable=proposed_stable, nrpe_mean=8.77, n_nrpe_improved=12,
                                 n_rpe_pp_improved=11, nrpe_change_pct=4.94, rpe_pp_change_pct=2.4,
                                 gm_min_db=0.68, pm_min_deg=18.1, s_peak_max_db=22.5),
        "robust": _summary_row(gm_min_db=math.nan),
    }).T
    answer = {"stable_cases": f"{proposed_stable}/54", "nrpe_improved_cases": 12, "rpe_pp_improved_cases": 11,
              "nrpe_mean_change_pct": 4.94, "rpe_pp_mean_change_pct": 2.4, "gm_min_db": (2.11, 0.68),
              "pm_min_deg": (45.4, 18.1), "s_peak_max_db": (13.3, 22.5), "rejects": ["force", "flutter"],
              "amplifies": ["sensor_noise", "rro"], "improves_reference": False}
    return SimpleNamespace(version=version, revolutions=revolutions, summary=summary, answer=answer)


def test_benchmark_table_rows_and_display_strings():
    t = claims.benchmark_table(_comparison(), _comparison(version=1, revolutions=200))
    assert list(t.columns) == list(claims.BENCHMARK_COLUMNS)
    assert len(t) == 6 and list(t.version) == ["v2"] * 3 + ["v1"] * 3
    ref, prop, rob = (t.iloc[i] for i in range(3))
    assert ref["design"] == claims.DESIGN_LABELS["reference"]
    assert ref["better than reference (NRPE / RPEpp)"] == "–"
    assert prop["better than reference (NRPE / RPEpp)"] == "12 / 11"
    assert prop["mean change vs reference (NRPE / RPEpp) [%]"] == "+4.9 / +2.4"
    assert prop["NRPE 3σ mean [%TP]"] == "8.77" and prop["min GM [dB]"] == "0.68"
    assert rob["min GM [dB]"] == "–"  # a missing value is a dash, never NaN
    assert t.iloc[3]["revolutions"] == "200"
    assert not t.astype(str).apply(lambda c: c.str.contains("nan", case=False)).any().any()


def test_answer_table_and_verdict():
    a = claims.answer_table(_comparison(), _comparison(version=1, revolutions=200, proposed_stable=22))
    assert list(a.columns) == ["question", "v2 (1000 revolutions)", "v1 (200 revolutions)"]
    first = a.iloc[0]
    assert first["question"].startswith("does the proposed DO improve")
    assert first["v2 (1000 revolutions)"] == "no"
    rows = a.set_index("question")
    assert rows.loc["stable cases with the proposed DO", "v1 (200 revolutions)"] == "22/54"
    assert rows.loc["worst gain margin, reference → proposed", "v2 (1000 revolutions)"] == "2.11 → 0.68 dB"
    assert rows.loc["disturbances it amplifies (mean 1σ contribution up)", "v2 (1000 revolutions)"] == \
        "sensor noise, RRO"
    v = claims.verdict(_comparison())
    assert v.startswith("v2: does the paper's DO improve the reference design? no.") and "12 / 11 of 54" in v


def test_write_benchmark_results(tmp_path):
    out = claims.write_benchmark_results(tmp_path / "results", _comparison())
    assert sorted(p.name for p in out.values()) == ["nss_answer.csv", "nss_benchmark.csv"]
    back = pd.read_csv(out["benchmark"], dtype=str, keep_default_na=False)
    assert list(back.columns) == list(claims.BENCHMARK_COLUMNS) and len(back) == 3


def test_rejects_a_comparison_without_reference():
    bad = _comparison()
    bad.summary = bad.summary.drop(index="reference")
    with pytest.raises(InvalidParameterError, match="reference"):
        claims.benchmark_table(bad)
    with pytest.raises(InvalidParameterError):
        claims.answer_table()


def _certified_comparison(version=2, revolutions=1000):
    c = _comparison(version, revolutions)
    c.summary = c.summary.rename(index={"proposed": "certified_do"})
    c.answer = dict(c.answer, improves_reference=True, gm_min_db=(2.11, 3.5))
    c.answer_design = "certified_do"
    return c


def test_answer_table_names_the_design_it_answers_for():
    a = claims.answer_table(_certified_comparison(), _certified_comparison(1, 200)).set_index("question")
    question = "does the certified add-on DO improve the reference design?"
    assert a.index[0] == question and a.loc[question, "v2 (1000 revolutions)"] == "yes"
    gm = a.loc["worst gain margin, reference → certified add-on DO", "v1 (200 revolutions)"]
    assert gm == "2.11 → 3.50 dB"
    assert claims.verdict(_certified_comparison()).startswith("v2: does the certified add-on DO improve")
    t = claims.benchmark_table(_certified_comparison())
    assert t.iloc[1]["design"] == claims.DESIGN_LABELS["certified_do"]
    # two designs' answers do not share one table's questions
    with pytest.raises(InvalidParameterError, match="one table per design"):
        claims.answer_table(_comparison(), _certified_comparison())


def test_write_benchmark_results_under_a_stem(tmp_path):
    out = claims.write_benchmark_results(tmp_path, _certified_comparison(), stem="nss_improved")
    assert sorted(p.name for p in out.values()) == ["nss_improved_answer.csv", "nss_improved_benchmark.csv"]
    with pytest.raises(InvalidParameterError, match="stem"):
        claims.write_benchmark_results(tmp_path, _certified_comparison(), stem="../x")

"""Tests of dostudy.studies.hdd.claims: the claims table graded by stated rules."""

import pandas as pd
import pytest

from dostudy.errors import InvalidParameterError
from dostudy.studies.hdd import claim_rules, claims

REQUIRED = [
    "|W1^-1| at 10 Hz",
    "|W2^-1| cutoff (-3 dB)",
    "|W2^-1| at 100 kHz",
    "order of Q",
    "order of the DO",
    "u_Pin/d improved",
    "y/d improved",
    "y/d slightly worse below the band",
    "accumulated PES improvement",
    "gamma of the LMI design",
    "the disturbance is clearly reduced in the time response",
    "a conventional DO does not guarantee stability",
    "Q stabilizes the fictitious plant (the Q loop)",
    "the stability guarantee covers the realized DO loop (every compensator)",
    "compensator poles farther from the origin: a more stable DO",
    "complex poles lose less margin than real poles",
]
CHECKS = [
    "outer-loop crossover of P_id C",
    "gamma: the LMI design against the Riccati reference",
    "every servo loop internally stable (no DO, conventional, proposed; full interconnection)",
    "the study's Q is realizable by the stated rule",
    "Q(0) and the residual bound at DC",
]


@pytest.fixture(scope="module")
def table():
    return claims.claims_table(pes_duration_s=0.5)


def test_columns_rows_no_nan(table):
    assert list(table.columns) == list(claims.COLUMNS)
    kinds = dict(zip(table["claim"], table["kind"], strict=True))
    for c in REQUIRED:
        assert kinds.get(c) == "claim", c
    for c in CHECKS:
        assert kinds.get(c) == "check", c
    assert not table.isna().any().any()
    assert set(table.loc[table["kind"] == "claim", "status"]) <= set(claim_rules.STATUSES)
    assert set(table.loc[table["kind"] == "check", "status"]) <= set(claim_rules.CHECK_STATUSES)
    assert (table["note"].str.len() > 0).all() and (table["source"].str.len() > 0).all()
    assert (table["rule"].str.len() > 0).all()
    assert table["where"].str.startswith("notebooks/").all()
    assert table["id"].is_unique
    for v in table["reproduced_value"]:
        assert "nan" not in v.lower() and "inf" not in v.lower()


def test_statuses_follow_the_rules_of_the_rows(table):
    # every claim's status is what its rule gives: recomputed here from the rule text's thresholds
    st = dict(zip(table["claim"], table["status"], strict=True))
    assert st["order of Q"] == "reproduced" and st["order of the DO"] == "reproduced"
    assert st["|W1^-1| at 10 Hz"] == "reproduced"
    # against the conventional DO at equal r1 the band starts near DC, 8 octaves below 500 Hz
    assert st["u_Pin/d improved"] == "not reproduced"
    # about 60 % against 10.8 % is far beyond a factor 2: not "partly"
    assert st["accumulated PES improvement"] == "not reproduced"
    assert st["the stability guarantee covers the realized DO loop (every compensator)"] == "not reproduced"
    assert all(table.loc[table["kind"] == "check", "status"] == "pass")


def test_rules():
    assert claim_rules.status_db(-39.5, -40.0) == "reproduced"
    assert claim_rules.status_db(-36.0, -40.0) == "partly"
    assert claim_rules.status_db(-30.0, -40.0) == "not reproduced"
    assert claim_rules.status_rel(10.3, 10.8) == "reproduced"
    assert claim_rules.status_rel(20.0, 10.8) == "partly"
    assert claim_rules.status_rel(61.8, 10.8) == "not reproduced"
    assert claim_rules.status_rel(-10.8, 10.8) == "not reproduced"
    assert claim_rules.status_band((480.0, 3100.0), (500.0, 3000.0)) == "reproduced"
    assert claim_rules.status_band((600.0, 3700.0), (500.0, 3000.0)) == "reproduced"  # within 2^(1/3)
    assert claim_rules.status_band((800.0, 3000.0), (500.0, 3000.0)) == "partly"
    assert claim_rules.status_band((1.0, 1800.0), (500.0, 3000.0)) == "not reproduced"
    assert claim_rules.status_band(None, (500.0, 3000.0)) == "not reproduced"
    assert claim_rules.status_exact(6, 6) == "reproduced"
    assert claim_rules.status_exact(7, 6) == "not reproduced"
    assert claim_rules.status_yes_no(True, True) == "reproduced"
    assert claim_rules.status_yes_no(False, True) == "not reproduced"


def test_summary_counts(table):
    s = claims.summary(table)
    n = int((table["kind"] == "claim").sum())
    assert s.startswith(f"{n} claims of the paper: reproduced ")
    assert "checks of the study: pass" in s


def test_write_claims_roundtrip(tmp_path):
    p = claims.write_claims(tmp_path / "c.csv", pes_duration_s=0.5)
    df = pd.read_csv(p, keep_default_na=False)
    assert list(df.columns) == list(claims.COLUMNS)
    assert not (df == "").all(axis=1).any()


def test_bad_interpretation():
    with pytest.raises(InvalidParameterError):
        claims.claims_table(reference="paper")


def test_status_readings_grades_by_how_many_readings_agree():
    assert claim_rules.status_readings([True, True]) == "reproduced"
    assert claim_rules.status_readings([True, False]) == "partly"  # C13: same tau yes, same -3 dB no
    assert claim_rules.status_readings([False, False]) == "not reproduced"
    with pytest.raises(ValueError, match="at least one"):
        claim_rules.status_readings([])


def test_status_range_needs_the_effect_near_the_edge():
    edge = 430.0
    assert claim_rules.status_range(300.0, edge) == "reproduced"  # within a factor 2 below the edge
    assert claim_rules.status_range(edge / claim_rules.RANGE_FACTOR, edge) == "reproduced"
    assert claim_rules.status_range(1.22, edge) == "partly"  # C16: worse only far below the paper's edge
    assert claim_rules.status_range(0.0, edge) == "not reproduced"

"""Tests of dostudy.studies.hdd.claims: the claims table."""

import pandas as pd
import pytest

from dostudy.errors import InvalidParameterError
from dostudy.studies.hdd import claims

REQUIRED = [
    "|W1^-1| at 10 Hz",
    "|W2^-1| cutoff (-3 dB)",
    "|W2^-1| at 100 kHz",
    "outer-loop crossover of P_id C",
    "order of Q",
    "order of the DO",
    "u_Pin/d improved",
    "y/d improved",
    "y/d slightly worse below 430 Hz",
    "accumulated PES improvement",
    "gamma (LMI)",
    "gamma: LMI confirmed by Riccati",
    "conventional DO can destabilize the real loop (Section 2.1)",
]


@pytest.fixture(scope="module")
def table():
    return claims.claims_table(pes_duration_s=0.5)


def test_columns_rows_no_nan(table):
    assert list(table.columns) == list(claims.COLUMNS)
    for c in REQUIRED:
        assert c in set(table["claim"]), c
    assert not table.isna().any().any()
    assert set(table["status"]) <= set(claims.STATUSES)
    assert (table["note"].str.len() > 0).all()
    for v in table["reproduced_value"]:
        assert "nan" not in v.lower() and "inf" not in v.lower()


def test_known_reproduced_rows(table):
    st = dict(zip(table["claim"], table["status"], strict=True))
    assert st["outer-loop crossover of P_id C"] == "reproduced"
    assert st["order of Q"] == "reproduced"
    assert st["|W1^-1| at 10 Hz"] == "reproduced"


def test_status_rules():
    assert claims._status_db(-39.5, -40.0) == "reproduced"
    assert claims._status_db(-38.0, -40.0) == "partly"
    assert claims._status_db(-30.0, -40.0) == "not reproduced"
    assert claims._status_band((480.0, 3100.0), (500.0, 3000.0)) == "reproduced"
    assert claims._status_band((1.0, 1800.0), (500.0, 3000.0)) == "partly"
    assert claims._status_band((5000.0, 9000.0), (500.0, 3000.0)) == "not reproduced"
    assert claims._status_band(None, (500.0, 3000.0)) == "not reproduced"


def test_write_claims_roundtrip(tmp_path):
    p = claims.write_claims(tmp_path / "c.csv", pes_duration_s=0.5)
    df = pd.read_csv(p, keep_default_na=False)
    assert list(df.columns) == list(claims.COLUMNS)
    assert not (df == "").all(axis=1).any()


def test_bad_interpretation():
    with pytest.raises(InvalidParameterError):
        claims.claims_table(reference="paper")

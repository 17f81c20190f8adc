"""Tests of dostudy.models.params: Tables 1 and 2 as frozen, validated parameter sets."""

import pytest

from dostudy.errors import InvalidParameterError
from dostudy.models.params import PACKAGE_DATA, HDDParameters, load_hdd_parameters, load_weight_specs


def test_table1_file_is_read():
    p = load_hdd_parameters()
    assert p.torque_constant == 0.053356 and p.inertia == 30.34e-7 and p.damping_ratio == 0.04


def test_package_data_holds_the_tables():
    # the defaults are the files shipped in the package (read through importlib.resources)
    assert (PACKAGE_DATA / "hdd_table1.toml").is_file() and (PACKAGE_DATA / "weights_table2.toml").is_file()
    assert load_hdd_parameters(PACKAGE_DATA / "hdd_table1.toml") == load_hdd_parameters()
    assert load_weight_specs(PACKAGE_DATA / "weights_table2.toml") == load_weight_specs()


@pytest.mark.parametrize(
    "field, value",
    [("inertia", 0.0), ("inertia", -1.0), ("damping_ratio", 1.5), ("torque_constant", float("nan")),
     ("spring_coefficient", -0.1)],
)
def test_hdd_parameters_reject_non_physical(field, value):
    kw = dict(torque_constant=0.05, inertia=3e-6, damping_coefficient=1e-3, spring_coefficient=0.5,
              resonance_frequency_hz=5930.0, damping_ratio=0.04)
    kw[field] = value
    with pytest.raises(InvalidParameterError):
        HDDParameters(**kw)

"""Shared objects of the NSS benchmark tests: plants, reference controllers, one realization."""

from __future__ import annotations

import numpy as np
import pytest

from dostudy.models.nss import nss_plants
from dostudy.studies.nss.disturbances import generate_disturbances, load_disturbance_parameters
from dostudy.studies.nss.loop import build_case_loop
from dostudy.studies.nss.reference import reference_notch_chain, reference_pid


@pytest.fixture(scope="session")
def plants_v2():
    return nss_plants(2)


@pytest.fixture(scope="session")
def plants_v1():
    return nss_plants(1)


@pytest.fixture(scope="session")
def dist_params():
    return load_disturbance_parameters()


@pytest.fixture(scope="session")
def controllers(plants_v2):
    p = plants_v2.params
    return reference_pid(p.sample_time), reference_notch_chain(p.input_sample_time)


def make_case(plants, model: int, loop_gain: float, controllers):
    p = plants.params
    ks, kf = controllers
    return build_case_loop(plants.P_pert[model - 1], sample_time=p.sample_time,
                           input_sample_time=p.input_sample_time, input_delay=plants.input_delay,
                           loop_gain=loop_gain, slow_controller=ks, fast_controller=kf)


@pytest.fixture(scope="session")
def nominal_case(plants_v2, controllers):
    return make_case(plants_v2, 1, 1.0, controllers)


@pytest.fixture(scope="session")
def full_disturbances(plants_v2, dist_params):
    """The benchmark's 1000 revolutions with the default seeds, padded to t = N Ts as in Simulink."""
    d = generate_disturbances(dist_params, plants_v2.params)
    return d, np.append(d.output_disturbance, 0.0), np.append(d.force, [0.0, 0.0])

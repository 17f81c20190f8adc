"""Plant models and weights: classification (Definition 1, Table 3), eq. (15), the HDD plant, eq. (2).

* :mod:`.classify` -- stability, phase, properness, the Table 3 row, ``P_n = gain B_s B_us / A``
  (continuous and discrete time) and the sampling zeros of a discrete model;
* :mod:`.params` -- Tables 1 and 2 as frozen, validated parameter sets (shipped TOML files);
* :mod:`.hdd` -- the HDD models of eqs. (24)-(26);
* :mod:`.nss` -- the NSS HDD benchmark plants (versions 2 and 1, shipped TOML files);
* :mod:`.examples` -- random nominal models of every Table 3 type;
* :mod:`.weights` -- the weight of eq. (2) and the Table 2 pair.

Imports :mod:`dostudy.lti` only.
"""

from .classify import (
    IMAG_AXIS_TOL,
    Factorization,
    ModelClass,
    ModelType,
    Properness,
    SamplingZeros,
    classify,
    factorize,
    mirror_polynomial,
    mirrored_model,
    sampling_zeros,
)
from .examples import random_plant
from .hdd import HDDModels, hdd_models
from .nss import NSSParameters, NSSPlants, load_nss_parameters, nss_loop_gains, nss_mode_plant, nss_plants
from .params import PACKAGE_DATA, HDDParameters, WeightSpec, load_hdd_parameters, load_weight_specs
from .weights import sp_weight, table2_weights, weight_from_spec

__all__ = [
    "IMAG_AXIS_TOL",
    "Factorization",
    "ModelClass",
    "ModelType",
    "Properness",
    "classify",
    "factorize",
    "mirror_polynomial",
    "mirrored_model",
    "SamplingZeros",
    "sampling_zeros",
    "random_plant",
    "HDDModels",
    "hdd_models",
    "HDDParameters",
    "WeightSpec",
    "load_hdd_parameters",
    "load_weight_specs",
    "PACKAGE_DATA",
    "NSSParameters",
    "NSSPlants",
    "load_nss_parameters",
    "nss_loop_gains",
    "nss_mode_plant",
    "nss_plants",
    "sp_weight",
    "table2_weights",
    "weight_from_spec",
]

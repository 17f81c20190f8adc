"""The HDD models of Section 4 of Kim & Suh (2020): eqs. (24)-(26) with the parameters of Table 1."""

from __future__ import annotations

from dataclasses import dataclass

import control

from .params import HDDParameters, load_hdd_parameters

__all__ = ["HDDModels", "hdd_models"]


@dataclass(frozen=True)
class HDDModels:
    """The HDD models of eqs. (24)-(26): ``P_id = P_n P_r``."""

    P_id: control.TransferFunction
    P_n: control.TransferFunction
    P_r: control.TransferFunction
    params: HDDParameters


def hdd_models(params: HDDParameters | None = None) -> HDDModels:
    """Build ``P_n`` (eq. 25), ``P_r`` (eq. 26) and ``P_id = P_n P_r`` (eq. 24).

    Parameters
    ----------
    params : HDDParameters, optional
        Defaults to Table 1 (``data/hdd_table1.toml``, shipped with the package).

    Examples
    --------
    >>> from dostudy.models.hdd import hdd_models
    >>> m = hdd_models()                    # Table 1
    >>> round(m.params.resonance_frequency_hz), len(m.P_n.poles()), len(m.P_id.poles())
    (5930, 2, 4)
    """
    p = params if params is not None else load_hdd_parameters()
    Kt, Jm, Bd, Ks = p.torque_constant, p.inertia, p.damping_coefficient, p.spring_coefficient
    wn, zn = p.resonance_frequency, p.damping_ratio
    P_n = control.tf([Kt / Jm], [1.0, Bd / Jm, Ks / Jm])
    P_r = control.tf([wn**2], [1.0, 2.0 * zn * wn, wn**2])
    return HDDModels(P_id=P_n * P_r, P_n=P_n, P_r=P_r, params=p)

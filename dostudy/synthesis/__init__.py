"""H-infinity synthesis of the Q filter of Kim & Suh (2020): plant (eq. 12), LMI and Riccati, design.

* :mod:`.fictitious` -- the fictitious plant ``P_id P_n^-1`` (eq. 3) and its recorded cancellations;
* :mod:`.plant` -- the partitioned plant of
  eq. (12) (:class:`GeneralizedPlant`, with its own :meth:`~GeneralizedPlant.lft`);
* :mod:`.loop_shift` -- ``K (I - D22 K)^-1`` and ``Q/(1 - Q)`` (one home);
* :mod:`.lmi` -- the verified LMI route (the paper's, eq. 13), continuous (:func:`hinfsyn_lmi`) and
  discrete time (:func:`hinfsyn_lmi_discrete`);
* :mod:`.riccati` -- the SLICOT Riccati reference (optional, needs slycot);
* :mod:`.riccati_discrete` -- its discrete-time sibling (SLICOT ``sb10dd``);
* :mod:`.design` -- :func:`design_q`: the certified Q filter and Theorem 1.
* :mod:`.hinfsyn` -- :func:`hinfsyn`: one certified entry point, ``method`` "auto" / "riccati" / "lmi",
  for continuous- and discrete-time plants (both with a Riccati and an LMI route).

Imports :mod:`dostudy.lti` and :mod:`dostudy.models`.
"""

import importlib

from .design import QDesign, Theorem1Check, closed_loop_maps, design_q, theorem1_check
from .fictitious import factor_fictitious_plant, fictitious_plant
from .hinfsyn import SynthesisResult, hinfsyn
from .lmi import HinfSynResult, hinfsyn_lmi, hinfsyn_lmi_discrete
from .loop_shift import WELLPOSED_TOL, shift_controller, shifted_q, unshift_controller
from .plant import GeneralizedPlant, check_detectable, check_stabilizable, generalized_plant

__all__ = [
    "GeneralizedPlant",
    "check_detectable",
    "check_stabilizable",
    "fictitious_plant",
    "factor_fictitious_plant",
    "generalized_plant",
    "HinfSynResult",
    "hinfsyn_lmi",
    "hinfsyn_lmi_discrete",
    "WELLPOSED_TOL",
    "shift_controller",
    "shifted_q",
    "unshift_controller",
    "QDesign",
    "Theorem1Check",
    "closed_loop_maps",
    "design_q",
    "theorem1_check",
    "hinfsyn",
    "SynthesisResult",
]


def __getattr__(name):
    # dunder lookups (doctest's __wrapped__, copy's __deepcopy__, ...) never mean a Riccati name,
    # and answering them by importing would recurse through the import machinery
    if name.startswith("__"):
        raise AttributeError(f"module 'dostudy.synthesis' has no attribute {name!r}")
    # optional Riccati reference (absent or failing import is not fatal)
    try:
        _riccati = importlib.import_module(f"{__name__}.riccati")
    except Exception as exc:  # noqa: BLE001 - an optional module may fail for any reason
        raise AttributeError(
            f"dostudy.synthesis has no attribute {name!r} (riccati unavailable: {exc})"
        ) from None
    if name == "riccati":
        return _riccati
    if hasattr(_riccati, name):
        return getattr(_riccati, name)
    # import_module, not "from . import": the latter asks this __getattr__ for the submodule
    # first and recursed while the submodule was not yet an attribute
    _riccati_discrete = importlib.import_module(f"{__name__}.riccati_discrete")

    if name == "riccati_discrete":
        return _riccati_discrete
    if name in _riccati_discrete.__all__:
        return getattr(_riccati_discrete, name)
    raise AttributeError(f"module 'dostudy.synthesis' has no attribute {name!r}")

"""The command-line application: ``python -m dostudy design CONFIG.toml`` ("design your own plant").

The top layer of the package (above :mod:`dostudy.io`, the only layer allowed to import it):

* :mod:`.config` -- the documented, frozen, validated TOML configuration (:class:`ConfigError`),
  with its helpers :mod:`.tables`, :mod:`.config_compensator` and :mod:`.config_multirate` (the
  NSS benchmark plant, multirate outer controllers, ``[evaluation]``);
* :mod:`.design` -- the pipeline: the HDD study's stages (:mod:`dostudy.studies.hdd.pipeline`) for
  any plant, continuous or discrete, and the independent checks; :mod:`.multirate` -- the lifted
  loop of a multirate design (the DO's Ts-rate plant, the total-loop check, the evaluation);
* :mod:`.report` -- the artefacts: report (Markdown + HTML), recording and filter export, all
  through :mod:`dostudy.io`;
* :mod:`.run` -- one run with the command's exit codes; ``dostudy/__main__.py`` only parses the
  arguments and calls it.
"""

from .config import ConfigError, DesignConfig, load_config
from .design import DesignFailure, DesignResult, run_pipeline
from .run import run_design

__all__ = ["ConfigError", "DesignConfig", "DesignFailure", "DesignResult", "load_config", "run_pipeline",
           "run_design"]

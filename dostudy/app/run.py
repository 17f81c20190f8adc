"""One design run: configuration -> pipeline -> artefacts, with the exit codes of the command.

Exit codes of :func:`run_design` (and of ``python -m dostudy design``):

* ``0`` -- the design passed every check and its artefacts are written;
* ``1`` -- a design failure: a stage raised, or a check failed (Theorem 1 recomputed, the total
  loop's poles, the agreement of the pole and Nyquist verdicts); the message on stderr names the
  stage and the reason (after a failed check the report is still written, to show why);
* ``2`` -- a configuration error (:class:`~dostudy.app.config.ConfigError`): the message names the
  field and the file; nothing is designed.

No traceback is printed for these; any other exception is a bug and propagates.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .addon import is_addon_config, run_addon_design
from .config import ConfigError, load_config
from .design import DesignFailure, Stages, run_pipeline
from .report import write_artefacts

__all__ = ["EXIT_OK", "EXIT_DESIGN_FAILURE", "EXIT_CONFIG_ERROR", "run_design"]

EXIT_OK, EXIT_DESIGN_FAILURE, EXIT_CONFIG_ERROR = 0, 1, 2


def run_design(config_path, out_dir=None, *, quiet: bool = False, stdout=None, stderr=None) -> int:
    """Read a configuration, run the design and write its artefacts.

    Parameters
    ----------
    config_path : str or pathlib.Path
        The TOML configuration (see :mod:`dostudy.app.config`).
    out_dir : str or pathlib.Path, optional
        Output folder; default ``[output].directory`` of the configuration.
    quiet : bool
        Silence the progress lines (stage name and elapsed time [s]) on stderr.
    stdout, stderr : file, optional
        Where the result lines and the messages go (default ``sys.stdout`` / ``sys.stderr``).

    Returns
    -------
    int
        The exit code (module docstring).
    """
    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr

    def progress(line: str) -> None:
        print(f"[dostudy design] {line}", file=stderr, flush=True)

    if is_addon_config(config_path):
        return _run_addon(config_path, out_dir, None if quiet else progress, stdout, stderr)
    try:
        cfg = load_config(config_path)
    except ConfigError as exc:
        print(f"ConfigError: {exc}", file=stderr)
        return EXIT_CONFIG_ERROR
    out = Path(out_dir) if out_dir is not None else cfg.output.directory
    try:
        res = run_pipeline(cfg, None if quiet else progress)
        written = write_artefacts(res, out, Stages(None if quiet else progress))
    except DesignFailure as exc:
        print(f"DesignFailure: {exc}", file=stderr)
        return EXIT_DESIGN_FAILURE
    with_do = res.loops["with_do"]
    print(f"gamma = {res.q.gamma:.8g}; Theorem 1: {'stable' if res.theorem1.stable else 'UNSTABLE'}; "
          f"total loop with DO: {'stable' if with_do.stable else 'UNSTABLE'}, r1 = {with_do.metrics.r1:.4g}, "
          f"GM = {with_do.metrics.gm_db:.4g} dB, PM = {with_do.metrics.pm:.4g} deg", file=stdout)
    print(f"written to {out}: {', '.join(sorted(p.name for p in written.values()))}", file=stdout)
    if res.failures:
        print(f"DesignFailure: design failed at stage 'checks': {'; '.join(res.failures)} "
              f"(the report in {out} shows the details)", file=stderr)
        return EXIT_DESIGN_FAILURE
    return EXIT_OK


def _run_addon(config_path, out_dir, progress, stdout, stderr) -> int:
    """The ``[addon]`` route (:mod:`dostudy.app.addon`): exit 1 unless certified and every case stable."""
    try:
        summary, files = run_addon_design(config_path, out_dir, progress=progress)
    except ConfigError as exc:
        print(f"ConfigError: {exc}", file=stderr)
        return EXIT_CONFIG_ERROR
    s = summary
    print(f"add-on DO on v{s['version']} ({s['objective']}): certificate max Re(Q H) = "
          f"{s['certificate_value']:.4f} ({'certified' if s['certified'] else 'NOT certified'}); "
          f"{s['stable_cases']}/{s['cases']} cases stable; stationary NRPE 3 sigma nominal "
          f"{s['nrpe_3sigma_nominal']:.2f} %TP (reference {s['reference_nrpe_3sigma_nominal']:.2f}), worst "
          f"{s['nrpe_3sigma_worst']:.2f} (reference {s['reference_nrpe_3sigma_worst']:.2f}); "
          f"C_DO order {s['c_do_order']}", file=stdout)
    folder = files["json"].parent
    print(f"written to {folder}: {', '.join(sorted(p.name for p in files.values()))}", file=stdout)
    if not (s["certified"] and s["stable_cases"] == s["cases"]):
        print("DesignFailure: the add-on is not certified on every case (see summary.json)", file=stderr)
        return EXIT_DESIGN_FAILURE
    return EXIT_OK

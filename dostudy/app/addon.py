"""``python -m dostudy design`` for a configuration with an ``[addon]`` section: the certified add-on DO.

The file has three sections::

    [plant]   form = "nss", version = 1 or 2       the benchmark's plants (every case is designed for)
    [addon]   objective, taps, nominal_weight,     the choices of
              certificate_margin, sensitivity_peak_db, q_reduction_rtol, basis_pole
                                                   :class:`~dostudy.studies.nss.config.ImprovedDOConfig`
    [output]  directory, name                      where the filter goes

The run designs the add-on on the version's own nominal model and every case
(:func:`~dostudy.studies.nss.improved.improved_design`), re-checks the certificate of the delivered
``Q`` on a finer grid and every case's rebuilt closed loop (eigenvalues, stationary NRPE 3 sigma),
and writes ``C_DO`` in the export convention of the other designs (input: the plant output ``y``
[track]; output: ``d_hat`` [A], subtracted from the plant input; at ``Ts``) as SOS JSON and a C
header, with ``summary.json`` holding the numbers.  Exit codes as :mod:`dostudy.app.run`.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import control
import numpy as np

from ..io import export
from ..lti.realize import minimal_realization
from ..studies.nss.config import IMPROVED_DO_CONFIG, ImprovedDOConfig
from ..studies.nss.designs import reference_design
from ..studies.nss.disturbances import load_disturbance_parameters
from ..studies.nss.evaluation import stationary_nrpe_3sigma
from ..studies.nss.improved import certify_on_cases, improved_design, realized_case_loops
from .tables import ConfigError, Table, read_toml

__all__ = ["AddOnConfig", "load_addon_config", "run_addon_design", "ADDON_SECTIONS"]

ADDON_SECTIONS = ("plant", "addon", "output")
ADDON_KEYS = (
    "objective",
    "taps",
    "nominal_weight",
    "certificate_margin",
    "sensitivity_peak_db",
    "q_reduction_rtol",
    "basis_pole",
)
#: Relative response change allowed when ``K(Q) - K0`` is reduced to a minimal realization [-].
EXPORT_MINIMAL_RTOL = 1e-8


@dataclass(frozen=True)
class AddOnConfig:
    """A validated add-on design configuration."""

    path: Path
    version: int
    objective: str
    study: ImprovedDOConfig
    directory: Path
    name: str


def load_addon_config(path) -> AddOnConfig:
    """Read and validate an ``[addon]`` configuration (module docstring); raise :class:`ConfigError`."""
    p = Path(path)
    raw = read_toml(p)
    unknown = sorted(set(raw) - set(ADDON_SECTIONS))
    if unknown:
        raise ConfigError(
            f"unknown section(s) {', '.join(f'[{u}]' for u in unknown)} with [addon]; "
            f"allowed: {', '.join(ADDON_SECTIONS)} ({p.name})"
        )
    plant = Table("plant", raw.get("plant", {}), p.name, ("form", "version"))
    if plant.choice("form", ("nss",)) != "nss":  # pragma: no cover - choice already restricts
        plant.fail("[plant].form must be 'nss'")
    version = plant.integer("version")
    if version not in (1, 2):
        plant.fail(f"[plant].version must be 1 or 2 (the benchmark's parameter versions), got {version}")
    a = Table("addon", raw.get("addon", {}), p.name, ADDON_KEYS)
    d = IMPROVED_DO_CONFIG
    objective = a.choice("objective", ("h2", "hinf"), "h2")
    try:
        study = replace(
            d,
            taps=a.integer("taps", d.taps),
            nominal_weight=a.number("nominal_weight", d.nominal_weight, nonnegative=True),
            certificate_margin=a.number("certificate_margin", d.certificate_margin, positive=True),
            sensitivity_peak_db=a.number("sensitivity_peak_db", d.sensitivity_peak_db, positive=True),
            q_reduction_rtol=a.number("q_reduction_rtol", d.q_reduction_rtol, positive=True),
            basis_pole=a.number("basis_pole", d.basis_pole),
        )
    except ConfigError:  # a Table accessor's message already names the field
        raise
    except ValueError as exc:
        raise ConfigError(f"[addon]: {exc} ({p.name})") from None
    out = Table("output", raw.get("output", {}), p.name, ("directory", "name"))
    directory = Path(out.raw.get("directory", f"out/nss_v{version}_improved"))
    name = str(out.raw.get("name", f"c_do_nss_v{version}_improved"))
    if not name.isidentifier():
        out.fail(f"[output].name must be a C identifier (letters, digits, underscore), got {name!r}")
    return AddOnConfig(p, version, objective, study, directory, name)


def _export_model(C_DO: control.StateSpace) -> control.StateSpace:
    """``K(Q) - K0`` without the copy of ``K0`` the difference carries (minimal when exact)."""
    return minimal_realization(control.ss(C_DO), EXPORT_MINIMAL_RTOL)


def run_addon_design(config_path, out_dir=None, *, progress=None) -> tuple[dict, dict[str, Path]]:
    """Design, check and export; returns ``(summary, files)``.  ``progress(line)`` reports the stages."""
    say = progress or (lambda line: None)
    cfg = load_addon_config(config_path)
    out = Path(out_dir) if out_dir is not None else cfg.directory
    say(f"designing the add-on on v{cfg.version} ({cfg.objective})")
    design, addon = improved_design(cfg.version, config=cfg.study, objective=cfg.objective)
    Q = design.info["Q"]
    say("checking the certificate and every rebuilt loop")
    cert = certify_on_cases(Q, cfg.version, points=cfg.study.check_points)
    params = load_disturbance_parameters()
    loops = realized_case_loops(design.slow_controller, cfg.version)
    stable = [c.stable for c in loops]
    nrpe = [stationary_nrpe_3sigma(c, params) if c.stable else math.nan for c in loops]
    ref = [
        stationary_nrpe_3sigma(c, params)
        for c in realized_case_loops(reference_design(cfg.version).slow_controller, cfg.version)
    ]
    model = _export_model(design.C_DO)
    sos = export.to_sos(model, allow_unstable=True)
    dt = float(model.dt)
    poles = np.linalg.eigvals(np.asarray(model.A, dtype=float)) if model.nstates else np.zeros(0)
    summary = {
        "version": cfg.version,
        "objective": cfg.objective,
        "q_order": int(Q.nstates),
        "c_do_order": int(model.nstates),
        "c_do_poles_on_unit_circle": int(np.sum(np.abs(np.abs(poles) - 1) < 1e-9)),
        "certified": bool(cert.certified),
        "certificate_value": float(cert.certificate_value.max()),
        "check_points": cert.points,
        "sensitivity_peak_db_worst": float(cert.sensitivity_peak_db.max()),
        "cases": len(loops),
        "stable_cases": int(sum(stable)),
        # an unstable case has no NRPE: JSON null (json.dumps would write the invalid NaN)
        "nrpe_3sigma_nominal": None if math.isnan(nrpe[0]) else nrpe[0],
        "nrpe_3sigma_worst": None if all(map(math.isnan, nrpe)) else float(np.nanmax(nrpe)),
        "reference_nrpe_3sigma_nominal": ref[0],
        "reference_nrpe_3sigma_worst": float(max(ref)),
    }
    out.mkdir(parents=True, exist_ok=True)
    meta = {
        "name": cfg.name,
        "input": "y (plant output) [track]",
        "output": "d_hat [A] (subtracted from the plant input)",
        "sample_time_s": dt,
        "config": cfg.path.name,
        "what": "certified disturbance-aware add-on DO (dostudy.studies.nss.improved): C_DO = K(Q) - PID",
    }
    files = {
        "json": export.write_json(out / f"{cfg.name}.json", sos, meta),
        "header": export.write_c_header(out / f"{cfg.name}.h", sos, name=cfg.name, sample_time_s=dt),
    }
    files["summary"] = out / "summary.json"
    files["summary"].write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary, files


def is_addon_config(path) -> bool:
    """Whether ``path`` is a readable TOML file with an ``[addon]`` section."""
    try:
        with Path(path).open("rb") as fh:
            return "addon" in tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError):
        return False

"""The artefacts of ``python -m dostudy design``: report (Markdown + HTML), recording, filter export.

Written into the output folder (:class:`~dostudy.app.config.OutputConfig`)::

    report.md, report.html   plant summary, model type, gamma, the Theorem-1 check, the margins
                             table, figures (report.md links figures/*.png, report.html embeds them)
    figures/q_cdo.png        Bode of Q and C_DO
    figures/sensitivity.png  |S| = |1/(1 + L)| without and with the DO
    design.rrd               Rerun recording of the same frequency responses
    <name>.json, <name>.h    second-order sections of the discrete C_DO (when there is one)
    summary.json             the reported numbers, machine-readable

Every figure, recording and file format goes through :mod:`dostudy.io` (``plotting``, ``recording``,
``export``); this module only arranges what they produce.  The report is built once as a list
of blocks and rendered twice, so the Markdown and the HTML always say the same.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np

from ..errors import InvalidParameterError
from ..io import export, plotting, recording
from .design import DesignResult

__all__ = ["write_artefacts", "report_blocks", "render_markdown", "render_html", "summary"]

APPLICATION_ID = "dostudy"


def _hz_roots(roots) -> list[str]:
    """``"f Hz (zeta z)"`` per root of the upper half plane (real roots: ``"real, f Hz"``)."""
    out = []
    for r in sorted(np.asarray(roots, dtype=complex), key=lambda x: abs(x)):
        if r.imag < -1e-12 * max(1.0, abs(r)):
            continue
        f = abs(r) / (2 * math.pi)
        out.append(f"real {r.real / (2 * math.pi):.4g} Hz" if abs(r.imag) <= 1e-12 * max(1.0, abs(r))
                   else f"{f:.4g} Hz (zeta {-r.real / abs(r):.3g})")
    return out


def _fmt(x: float, digits: int = 4) -> str:
    return "inf" if math.isinf(x) else "nan" if math.isnan(x) else f"{x:.{digits}g}"


def _num(x) -> float | None:
    """A JSON number, ``None`` for inf and nan (JSON has neither)."""
    x = float(x)
    return x if math.isfinite(x) else None


def summary(res: DesignResult) -> dict:
    """The reported numbers (also written as ``summary.json``)."""
    q, th = res.q, res.theorem1
    loops = {
        k: {"stable": lc.stable, "pole_measure": _num(lc.pole_measure), "n_poles": lc.n_poles,
            "r1": _num(lc.metrics.r1), "gm_db": _num(lc.metrics.gm_db), "pm_deg": _num(lc.metrics.pm),
            "crossover_hz": _num(lc.crossover_hz), "gm_hz": _num(lc.gm_hz), "agrees": lc.agrees,
            **({} if lc.discrete is None else {
                "upper_gm_db": _num(lc.discrete.gain_margin_db),
                "sensitivity_peak_db": _num(lc.discrete.sensitivity_peak_db)})}
        for k, lc in res.loops.items()
    }
    return {
        "config": str(res.config.path), "dt_s": res.dt, "gamma": float(q.gamma),
        "objective_gamma": float(q.objective_gamma), "q_order": int(q.Q.nstates),
        "q_stable": bool(q.q_stable),
        "model_type": res.nominal_type.name,
        "model_type_z": res.nominal_type_z.name if res.nominal_type_z is not None else None,
        "theorem1": {"stable": bool(th.stable), "spectral_abscissa": _num(th.spectral_abscissa),
                     "spectral_radius": _num(th.spectral_radius),
                     "design_q_verdict": bool(q.theorem1.stable)},
        "do_order": int(res.do.order), "loops": loops, "failures": list(res.failures),
        "timings_s": {name: t for name, t in res.timings},
        "evaluation": _evaluation_summary(res),
    }


def _evaluation_summary(res: DesignResult) -> dict | None:
    """``label -> {"revolutions", "nominal", "n_cases", "n_stable", "worst_nrpe_3sigma", "worst_rpe_pp"}``.

    ``nominal`` is the configured case (``None`` when its loop gain is not one of the benchmark's).
    """
    if res.evaluation is None:
        return None
    out = {}
    for label, ev in res.evaluation.items():
        r, nom = ev["results"], ev["nominal"]
        worst = r.summary.loc["worst"]
        if nom is not None:
            nom = {"model": int(nom["model"]), "loop_gain": float(nom["loop_gain"]),
                   "stable": bool(nom["stable"]), "nrpe_3sigma": _num(nom["nrpe_3sigma"]),
                   "rpe_pp": _num(nom["rpe_pp"])}
        out[label] = {"revolutions": int(r.revolutions), "nominal": nom, "n_cases": int(len(r.table)),
                      "n_stable": int(r.table["stable"].sum()),
                      "worst_nrpe_3sigma": _num(worst["nrpe_3sigma"]), "worst_rpe_pp": _num(worst["rpe_pp"])}
    return out


def report_blocks(res: DesignResult, figures: dict[str, Path], export_lines: list[str]) -> list[tuple]:
    """The report as blocks ``("h", level, text)``, ``("p", text)``, ``("ul", [items])``,
    ``("table", header, rows)`` and ``("img", caption, path)``."""
    cfg, q, th, do = res.config, res.q, res.theorem1, res.do
    disc = res.dt > 0
    b: list[tuple] = [("h", 1, f"DO design report: {cfg.path.name}")]
    verdict = "all checks passed" if not res.failures else "FAILED: " + "; ".join(res.failures)
    b.append(("p", f"**Verdict: {verdict}.**"))
    if disc:
        s = cfg.sampling
        b.append(("p", f"Discrete-time design at dt = {res.dt:g} s ({1 / res.dt:.6g} Hz), input delay "
                       f"{s.input_delay_s:g} s ({s.input_delay_s / res.dt:.3g} samples), weights by "
                       f"{s.weight_rule}."))
        if cfg.multirate:
            tu = s.fast_sample_time_s
            b.append(("p", f"Multirate loop: the slow controller K_s = C (+ C_DO) at Ts = {res.dt:g} s, held "
                           f"over M = {round(res.dt / tu)} fast steps of Tu = {tu:g} s, the fast controller "
                           f"K_f at Tu ({'given' if cfg.outer.fast_controller is not None else 'none: 1'}), "
                           f"the plant sampled at Tu (ZOH with the {s.input_delay_s:g} s delay). The DO is "
                           "designed on the lifted Ts-rate plant u_s -> y that K_s sees (K_f, loop gain "
                           "and plant over M steps); P_n is sampled the same way without K_f."))
    else:
        b.append(("p", "Continuous-time design."))
    b.append(("h", 2, "Plant"))
    b.append(("ul", [
        f"identified plant P_id: {cfg.plant.description}; poles: {', '.join(_hz_roots(res.P_id.poles()))}",
        f"nominal model P_n: {cfg.nominal.description}; poles: {', '.join(_hz_roots(res.P_n.poles()))}",
        f"model type of P_n (Table 3): **{res.nominal_type.value}** ({res.nominal_type.name})"
        + (f"; sampled P_n,d: **{res.nominal_type_z.value}** ({res.nominal_type_z.name})" if disc else ""),
        *cfg.weights.text,
    ]))
    b.append(("h", 2, "Q filter and Theorem 1"))
    measure = (f"spectral radius max|z| = {th.spectral_radius:.8g}" if disc
               else f"spectral abscissa max Re p = {th.spectral_abscissa:.6g} rad/s")
    b.append(("ul", [
        f"γ = {q.gamma:.8g} (verified H-infinity norm of eq. 12 with Q); objective recomputed: "
        f"{q.objective_gamma:.8g}",
        f"Q: order {q.Q.nstates}, {'stable' if q.q_stable else 'UNSTABLE'}; inverse model {q.inverse_model}"
        + ("; stable-Q preference fell back to the unconstrained design" if q.stable_q_fallback else ""),
        "Theorem 1 (recomputed): the loop of P = P_id P_n^-1 and Q is "
        f"**{'stable' if th.stable else 'UNSTABLE'}** ({th.poles.size} poles, {measure}); "
        f"design_q's own check: {'stable' if q.theorem1.stable else 'UNSTABLE'}",
    ]))
    b.append(("h", 2, "Compensator, DO and outer controller"))
    items = [f"compensator: {res.compensator_note}"]
    if res.compensator_tf is not None:
        items.append("compensator poles: " + ", ".join(_hz_roots(res.compensator_tf.poles())))
    items += [f"DO (Table 3): {do.minimally_required}; C_DO of order {do.order}"
              + (f" ({'; '.join(do.notes)})" if do.notes else "")]
    o = cfg.outer
    if res.outer is not None:
        items.append(f"outer controller: eq. (28), crossover of P_id C {res.outer.crossover_hz:.5g} Hz "
                     f"(target {o.crossover_hz:g} Hz), regulator poles at {res.outer.regulator_wn_hz:.5g} Hz"
                     + ("; Tustin-discretized, prewarped at the crossover" if disc else ""))
    elif o.fast_controller is not None:
        src = o.file or "data/nss_reference_controller.toml"
        what = (f"the NSS benchmark's reference design (PID at Ts, notches at Tu), from {src}"
                if o.rule == "nss_reference" else "multirate, slow num/den at Ts and fast num/den at Tu")
        items.append(f"outer controller: {what}")
    else:
        items.append(f"outer controller: explicit, given in {o.domain}"
                     + ("; Tustin-discretized" if disc and o.domain == "s" else ""))
    b.append(("ul", items))
    b.append(("h", 2, "Total loop"))
    if cfg.multirate:
        b.append(("p", "The whole lifted loop at Ts (dostudy.studies.nss.build_case_loop): poles are the "
                       "eigenvalues of every state (plant, delay, K_f, K_s, DO); margins of L = K_s G at "
                       "Ts, broken at the slow controller's output (G: the lifted u_s -> y; discrete "
                       "margin engine on the unit circle)."))
    else:
        b.append(("p", "Loop broken at the plant input, L = P_id (C + C_DO) (negative feedback); poles of "
                       "the interconnection of every state" + (" in z (rebuilt loop)" if disc else "") + "."))
    rows = []
    for lc in res.loops.values():
        m = lc.metrics
        rows.append([lc.label, "stable" if lc.stable else "UNSTABLE",
                     (f"max |z| = {lc.pole_measure:.6g}" if disc
                      else f"max Re p = {lc.pole_measure:.6g} rad/s"),
                     str(lc.n_poles), _fmt(m.r1), f"{_fmt(m.gm_db)} dB at {_fmt(lc.gm_hz)} Hz",
                     f"{_fmt(m.pm)}", _fmt(lc.crossover_hz), "yes" if lc.agrees else "NO"])
    b.append(("table", ["loop", "closed loop", "poles", "n", "r1", "GM", "PM [deg]", "crossover [Hz]",
                        "Nyquist agrees"], rows))
    disc_rows = [[lc.label, f"{_fmt(lc.discrete.gain_margin_db)} dB at {_fmt(lc.discrete.gain_margin_hz)} Hz",
                  f"{_fmt(lc.discrete.sensitivity_peak_db)} dB at {_fmt(lc.discrete.sensitivity_peak_hz)} Hz"]
                 for lc in res.loops.values() if lc.discrete is not None]
    if disc_rows:
        b.append(("table", ["loop", "upper gain margin", "sensitivity peak (H-infinity norm of S)"],
                  disc_rows))
    if res.evaluation is not None:
        b += _evaluation_blocks(res)
    b.append(("h", 2, "Figures"))
    for caption, path in figures.items():
        b.append(("img", caption, path))
    b.append(("h", 2, "Exported filter"))
    b.append(("ul", [f"C_DO: {res.export_note}", *export_lines]))
    b.append(("h", 2, "Run"))
    b.append(("table", ["stage", "time [s]"], [[n, f"{t:.2f}"] for n, t in res.timings]))
    return b


def _evaluation_blocks(res: DesignResult) -> list[tuple]:
    """The benchmark's PES evaluation without and with the DO (``[evaluation]``)."""
    ev = _evaluation_summary(res)
    bp = res.config.plant.benchmark

    def val(x):
        return _fmt(math.nan if x is None else x)

    rows = []
    for label, e in ev.items():
        nom = e["nominal"]
        case = (["not among the cases", "", ""] if nom is None else
                ["stable" if nom["stable"] else "UNSTABLE", val(nom["nrpe_3sigma"]), val(nom["rpe_pp"])])
        rows.append([label, *case, f"{e['n_stable']} / {e['n_cases']}", val(e["worst_nrpe_3sigma"]),
                     val(e["worst_rpe_pp"])])
    revs = next(iter(ev.values()))["revolutions"]
    return [("h", 2, "NSS benchmark evaluation"),
            ("p", f"dostudy.studies.nss.evaluate_cases at {revs} revolutions (the benchmark: 1000), every "
                  f"case of version {bp.version}; the case designed is model {bp.model} at loop gain "
                  f"{bp.loop_gain:g}. NRPE 3 sigma and RPEpp in % of the track pitch; worst over the stable "
                  "cases."),
            ("table", ["K_s", "case", "NRPE 3σ [%TP]", "RPEpp [%TP]", "stable cases", "worst NRPE 3σ",
                       "worst RPEpp"], rows)]


#: The block kinds of :func:`report_blocks`, as the renderers read them.
BLOCK_KINDS = ("h", "p", "ul", "table", "img")


def _unknown_block(kind) -> InvalidParameterError:
    # a block of another kind would otherwise vanish from the report without a word
    return InvalidParameterError(f"unknown report block kind {kind!r}; the renderers know {BLOCK_KINDS}")


def render_markdown(blocks, base: Path) -> str:
    """Markdown of :func:`report_blocks` (images linked relative to ``base``)."""
    out = []
    for blk in blocks:
        kind = blk[0]
        if kind == "h":
            out.append("#" * blk[1] + " " + blk[2])
        elif kind == "p":
            out.append(blk[1])
        elif kind == "ul":
            out.append("\n".join(f"- {x}" for x in blk[1]))
        elif kind == "table":
            cells = [[c.replace("|", "\\|") for c in r] for r in blk[2]]  # a | inside a cell is escaped
            out.append("\n".join(["| " + " | ".join(blk[1]) + " |", "|" + "---|" * len(blk[1])]
                                 + ["| " + " | ".join(r) + " |" for r in cells]))
        elif kind == "img":
            out.append(f"![{blk[1]}]({blk[2].relative_to(base).as_posix()})\n\n*{blk[1]}*")
        else:
            raise _unknown_block(kind)
    return "\n\n".join(out) + "\n"


def _inline(text: str) -> str:
    esc = html.escape(text)
    parts = esc.split("**")
    return "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(parts))


def render_html(blocks, title: str) -> str:
    """Self-contained HTML of :func:`report_blocks` (PNG figures embedded as data URIs)."""
    body = []
    for blk in blocks:
        kind = blk[0]
        if kind == "h":
            body.append(f"<h{blk[1]}>{_inline(blk[2])}</h{blk[1]}>")
        elif kind == "p":
            body.append(f"<p>{_inline(blk[1])}</p>")
        elif kind == "ul":
            body.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in blk[1]) + "</ul>")
        elif kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in blk[1])
            rows = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in blk[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "img":
            data = base64.b64encode(Path(blk[2]).read_bytes()).decode("ascii")
            body.append(f'<figure><img alt="{html.escape(blk[1])}" src="data:image/png;base64,{data}">'
                        f"<figcaption>{_inline(blk[1])}</figcaption></figure>")
        else:
            raise _unknown_block(kind)
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse}td,th{border:1px solid #999;padding:.2em .5em}"
             "img{max-width:100%}")
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}"
            f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def _figures(res: DesignResult, folder: Path) -> dict[str, Path]:
    f, r = res.freq_hz, res.responses
    folder.mkdir(parents=True, exist_ok=True)
    domain = "z = e^{j 2 pi f dt}" if res.dt > 0 else "s = j 2 pi f"
    figs = {
        f"Bode diagram of Q and C_DO ({domain})": (
            "q_cdo.png", plotting.bode_figure({"Q": r["Q"], "C_DO": r["C_DO"]}, f, title="Q and C_DO")),
        f"Sensitivity |1/(1 + L)| without and with the DO ({domain})": (
            "sensitivity.png", plotting.bode_figure({"no DO": r["S_no_do"], "proposed DO": r["S_with_do"]}, f,
                                                    phase=False, title="sensitivity u_Pin/d")),
    }
    out = {}
    for caption, (name, fig) in figs.items():
        path = folder / name
        fig.savefig(path, format="png", dpi=110)
        out[caption] = path
    return out


def _recording(res: DesignResult, path: Path) -> Path:
    r = res.responses
    return recording.write_bode(
        path, APPLICATION_ID, f"design/{res.config.output.name}",
        {"filters/Q": r["Q"], "filters/C_DO": r["C_DO"], "filters/outer_C": r["C"],
         "sensitivity/u_Pin_over_d/no_do": r["S_no_do"],
         "sensitivity/u_Pin_over_d/proposed_do": r["S_with_do"]},
        res.freq_hz)


def _export(res: DesignResult, folder: Path) -> tuple[list[str], dict[str, Path]]:
    model = res.export_model
    dt = float(model.dt)
    name = res.config.output.name
    sos = export.to_sos(model)
    sens = export.float32_sensitivity(sos)
    meta = {"name": name, "input": "y (plant output)", "output": "d_hat (subtracted from the plant input)",
            "sample_time_s": dt, "config": res.config.path.name, "gamma": float(res.q.gamma),
            "what": res.export_note}
    files = {"json": export.write_json(folder / f"{name}.json", sos, meta),
             "header": export.write_c_header(folder / f"{name}.h", sos, name=name, sample_time_s=dt)}
    lines = [f"{sos.shape[0]} second-order sections at dt = {dt:g} s: `{files['json'].name}` (float64 and "
             f"float32, with hashes), `{files['header'].name}` (C99)",
             f"float32 coefficients: largest pole shift {sens.max_pole_shift:.3g}, smallest distance to the "
             f"unit circle {sens.min_margin_float32:.3g}, response error {sens.response_error:.3g}"]
    return lines, files


def write_artefacts(res: DesignResult, out_dir: Path, stage) -> dict[str, Path]:
    """Write the artefacts listed in ``[output].artefacts`` into ``out_dir``.

    Parameters
    ----------
    res : DesignResult
    out_dir : pathlib.Path
        Output folder (created).
    stage : callable
        ``stage(name, fn)`` runner of :mod:`dostudy.app.design` (progress and failure reporting).

    Returns
    -------
    dict
        Artefact name -> written path.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    arts = res.config.output.artefacts
    written: dict[str, Path] = {}
    export_lines: list[str] = []
    if "export" in arts and res.export_model is not None:
        export_lines, files = stage("export", lambda: _export(res, out_dir))
        written.update(files)
    elif "export" not in arts:
        export_lines = ["not written: 'export' is not in [output].artefacts"]
    if "recording" in arts:
        written["recording"] = stage("recording", lambda: _recording(res, out_dir / "design.rrd"))
    if "report" in arts:
        def report():
            figs = _figures(res, out_dir / "figures")
            blocks = report_blocks(res, figs, export_lines)
            md = out_dir / "report.md"
            md.write_text(render_markdown(blocks, out_dir), encoding="utf-8")
            page = out_dir / "report.html"
            page.write_text(render_html(blocks, f"DO design: {res.config.path.name}"), encoding="utf-8")
            return md, page

        written["report.md"], written["report.html"] = stage("report", report)
    path = out_dir / "summary.json"
    path.write_text(json.dumps(summary(res), indent=1) + "\n", encoding="utf-8")
    written["summary"] = path
    return written

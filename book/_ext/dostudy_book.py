"""Sphinx extension of the dostudy book: embedded Rerun viewers and the claims table.

Directives (usable in MyST markdown cells of notebooks and in ``.md`` pages):

``rerun-viewer``
    Shows one recording of ``book/recordings/``: a still image of it (drawn by matplotlib
    from the recording's own data and layout, :func:`dostudy.io.plotting.recording_figure`,
    when the build finishes) and a button "Open the interactive viewer (≈N MB download)" that
    replaces the image by the Rerun web viewer staged under ``<html root>/rerun-viewer/`` (by
    ``tools/stage_viewer.py``), so the 43 MB viewer loads only when a reader asks for it; plus
    a download link.  The iframe's ``?url=`` is made absolute in the browser from
    ``window.location`` (the viewer silently loads nothing from a relative url).  Opened from
    disk (``file://``) the button is disabled and says that the viewer needs a local HTTP
    server; the still image stays::

        ```{rerun-viewer} 00_pipeline_check_bode.rrd
        :caption: Bode magnitude and phase of P_id, P_n and P_r.
        :height: 560
        ```

    A missing recording, an unstaged/mismatched viewer or a still image that cannot be drawn
    is a Sphinx warning, so ``jupyter-book build -W`` fails and says which command to run.
    Referenced recordings are copied to ``<html root>/recordings/`` when the build finishes,
    each with its still image ``<stem>.preview.png`` drawn from the copied file.

``claims-table``
    A ``csv-table`` of ``data/results/claims.csv`` (path relative to the page) with the
    first row as header.  While ``dostudy_claims_required`` is false, a missing file shows
    a visible note instead of failing the build.
"""

from __future__ import annotations

import csv
import html
import importlib.metadata
import re
import shutil
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.parsers.rst.directives.tables import CSVTable
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

#: Folder of the staged viewer under the HTML root (and under ``book/_extra``).
VIEWER_DIR = "rerun-viewer"
#: Folder of the recordings under the HTML root.
RECORDINGS_URL_DIR = "recordings"
#: Files that make a staged viewer.
VIEWER_FILES = ("index.html", "re_viewer.js", "re_viewer_bg.wasm")
_NAME = re.compile(r"^[A-Za-z0-9_.\-]+\.rrd$")

#: Suffix of the still image of a recording ``<stem>.rrd``: ``<stem>.preview.png``.
PREVIEW_SUFFIX = ".preview.png"
#: Resolution of the still images [dpi] (a 7.5 inch wide figure: 825 px).
PREVIEW_DPI = 110

# The page holds a still image and a button; this script (run where the button is parsed)
# makes the button replace the image by the viewer's iframe, whose urls it builds absolute
# from the page's own location.  Nothing of the viewer is fetched before the click.
_EMBED_SCRIPT = (
    "(function(){var b=document.currentScript.previousElementSibling;"
    "var fig=b.closest('figure');var here=window.location.href;"
    # opened from disk the wasm viewer cannot fetch anything and stays on its loading screen
    # without a word: say why and what to run instead (the still image stays)
    "if(window.location.protocol==='file:'){b.disabled=true;var m=document.createElement('p');"
    "var c=function(t){var e=document.createElement('code');e.textContent=t;return e;};"
    "m.className='rerun-file-warning';m.append('The interactive Rerun viewer needs the book "
    "served over HTTP (a page opened from disk cannot load it): run ',"
    "c('python -m http.server --directory book/_build/html 8000'),' and open ',"
    "c('http://127.0.0.1:8000/'),', or open the recording with the download link below. "
    "The image above shows the same data.');b.after(m);return;}"
    "b.addEventListener('click',function(){var f=document.createElement('iframe');"
    "f.className='rerun-viewer';f.title=b.getAttribute('data-title');"
    "f.setAttribute('data-recording',b.getAttribute('data-recording'));"
    "f.setAttribute('allow','fullscreen');f.width='100%';f.height=b.getAttribute('data-height');"
    "f.style.cssText='border:1px solid #8884;border-radius:4px';"
    "var v=new URL(b.getAttribute('data-viewer'),here);"
    "v.searchParams.append('url',new URL(b.getAttribute('data-recording'),here).href);"
    "v.searchParams.set('hide_welcome_screen','1');"
    "v.searchParams.set('persist','0');"
    "v.searchParams.set('theme','light');"
    "f.src=v.href;var img=fig.querySelector('img.rerun-preview');"
    "if(img){img.replaceWith(f);}else{b.before(f);}b.remove();});})();"
)


#: The key every caption of a spectrum viewer carries: the viewer has no logarithmic axis.
FREQUENCY_KEY = (
    "Frequency axis: the timeline log10_f_Hz_x1000 is 1000 log10(f / 1 Hz), "
    "so 1000 = 10 Hz, 2000 = 100 Hz, 3000 = 1 kHz, 4000 = 10 kHz, 5000 = 100 kHz."
)


def _read(rec: Path):
    """The recording's contents, or ``None`` if it cannot be read (reported when the image is drawn)."""
    try:
        from dostudy.io.recording import read_recording

        return read_recording(rec)
    except Exception:  # noqa: BLE001 - the still image reports what is wrong with the file
        return None


def _timeline_key(contents) -> str:
    """:data:`FREQUENCY_KEY` when the recording logs on the log-frequency timeline."""
    from dostudy.io.recording import LOG_FREQUENCY_TIMELINE

    if contents is not None and any(s.timeline == LOG_FREQUENCY_TIMELINE for s in contents.series.values()):
        return FREQUENCY_KEY
    return ""


def _preview_alt(name: str, contents) -> str:
    views = getattr(getattr(contents, "layout", None), "views", ())
    what = "; ".join(v.title for v in views)
    return f"Still image of the recording {name}" + (f": {what}" if what else "")


def viewer_megabytes(viewer_dir: Path) -> float:
    """Size of the staged viewer's files [MB = 10^6 bytes] (the wasm is about 43 MB)."""
    return sum((viewer_dir / f).stat().st_size for f in VIEWER_FILES if (viewer_dir / f).is_file()) / 1e6


def open_button_text(megabytes: float) -> str:
    """The button label, e.g. ``"Open the interactive viewer (≈43 MB download)"``."""
    size = f"≈{megabytes:.0f} MB" if megabytes >= 1.0 else "<1 MB"
    return f"Open the interactive viewer ({size} download)"


def preview_name(name: str) -> str:
    """File name of the still image of recording ``name``: ``<stem>.preview.png``."""
    return name[: -len(".rrd")] + PREVIEW_SUFFIX


def write_preview(rec: Path, out: Path, dpi: int = PREVIEW_DPI) -> Path:
    """Draw the still image of recording ``rec`` from its own data into ``out`` (PNG); returns ``out``."""
    from dostudy.io.plotting import recording_figure
    from dostudy.io.recording import read_recording

    fig = recording_figure(read_recording(rec))
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, format="png", dpi=dpi)
    tmp.replace(out)
    return out


def staged_viewer_problem(extra_dir: Path) -> str | None:
    """Why the viewer staged in ``extra_dir/rerun-viewer`` is unusable, or ``None`` if it is fine."""
    vdir = extra_dir / VIEWER_DIR
    missing = [f for f in VIEWER_FILES if not (vdir / f).is_file()]
    if missing:
        return f"the Rerun web viewer is not staged ({', '.join(missing)} missing in {vdir})"
    version_file = vdir / "VERSION"
    staged = version_file.read_text().strip() if version_file.is_file() else "unknown"
    try:
        installed = importlib.metadata.version("rerun-sdk")
    except importlib.metadata.PackageNotFoundError:
        return "rerun-sdk is not installed, so the staged viewer cannot be checked"
    if staged != installed:
        return f"the staged Rerun viewer is version {staged} but rerun-sdk {installed} is installed"
    return None


def _env_recordings(env) -> dict[str, set[str]]:
    if not hasattr(env, "dostudy_recordings"):
        env.dostudy_recordings = {}
    return env.dostudy_recordings


class RerunViewer(SphinxDirective):
    """``{rerun-viewer} NAME.rrd`` with options ``:caption:`` and ``:height:`` [px]."""

    required_arguments = 1
    optional_arguments = 0
    final_argument_whitespace = False
    has_content = False
    option_spec = {
        "caption": directives.unchanged,
        "height": directives.positive_int,
    }

    def run(self):
        name = self.arguments[0].strip()
        if not _NAME.match(name):
            logger.warning(
                f"rerun-viewer: {name!r} must be a bare file name ending in .rrd (a file in book/recordings)",
                location=self.get_location(),
            )
            return []
        srcdir = Path(self.env.srcdir)
        rec_dir = srcdir / self.config.dostudy_recordings_dir
        rec = rec_dir / name
        if not rec.is_file():
            logger.warning(
                f"rerun-viewer: recording {rec} does not exist: run the notebook that writes it "
                "(`make book`, or `.venv/bin/python tools/run_study.py`)",
                location=self.get_location(),
            )
            return []
        problem = staged_viewer_problem(srcdir / self.config.dostudy_extra_dir)
        if problem:
            logger.warning(
                f"rerun-viewer: {problem}: run `.venv/bin/python tools/stage_viewer.py`",
                location=self.get_location(),
            )
            return []
        self.env.note_dependency(str(rec))
        _env_recordings(self.env).setdefault(self.env.docname, set()).add(name)

        up = "../" * self.env.docname.count("/")
        height = self.options.get("height", self.config.dostudy_viewer_height)
        caption = self.options.get("caption", "")
        esc_name = html.escape(name)
        rec_url = f"{up}{RECORDINGS_URL_DIR}/{esc_name}"
        png_url = f"{up}{RECORDINGS_URL_DIR}/{html.escape(preview_name(name))}"
        contents = _read(rec)
        key = _timeline_key(contents)
        if key:
            caption = f"{caption} {key}".strip()
        viewer_dir = srcdir / self.config.dostudy_extra_dir / VIEWER_DIR
        viewer_mb, rec_mb = viewer_megabytes(viewer_dir), rec.stat().st_size / 1e6
        detail = f"the viewer ({viewer_mb:.1f} MB) and the recording ({rec_mb:.1f} MB) load only on click"
        label = html.escape(open_button_text(viewer_mb + rec_mb))
        markup = (
            f'<figure class="rerun-embed" data-recording-name="{esc_name}">\n'
            f'<img class="rerun-preview" src="{png_url}" alt="{html.escape(_preview_alt(name, contents))}" '
            f'loading="lazy">\n'
            f'<button type="button" class="rerun-open" title="{html.escape(detail)}" '
            f'data-title="Rerun viewer: {esc_name}" data-viewer="{up}{VIEWER_DIR}/index.html" '
            f'data-recording="{rec_url}" data-height="{int(height)}">{label}</button>'
            f"<script>{_EMBED_SCRIPT}</script>\n"
            f"<figcaption>{html.escape(caption)} "
            f'<a class="rerun-download" href="{rec_url}" download>Download {esc_name}</a> '
            f"(open it locally with <code>rerun {esc_name} --web-viewer</code>).</figcaption>\n"
            f"</figure>\n"
        )
        return [nodes.raw("", markup, format="html")]


# the status second: on a narrow screen the table scrolls sideways and the verdict stays in view
_CLAIM_HEADERS = {
    "id": "id", "status": "status", "source": "source", "claim": "claim", "paper_value": "paper",
    "reproduced_value": "reproduced", "rule": "rule", "note": "note",
    "where": "computed in",
}


def _read_claims(env, lineno, argument):
    """``(csv path, rows)`` of the claims file named by a directive argument, or ``(path, None)``."""
    source_dir = Path(env.srcdir) / Path(env.docname).parent
    csv_path = (source_dir / argument).resolve()
    if not csv_path.is_file():
        return csv_path, None
    env.note_dependency(str(csv_path))
    with open(csv_path, newline="") as fh:
        return csv_path, list(csv.DictReader(fh))


def _missing_claims(env, lineno, csv_path):
    msg = (
        f"claims: {csv_path} does not exist yet: it is written by the study's notebooks (`make book`)"
    )
    if env.config.dostudy_claims_required:
        logger.warning(msg, location=(env.docname, lineno))
        return []
    note = nodes.warning()
    note += nodes.paragraph(text=f"{csv_path.name} has not been produced yet: run `make book`.")
    return [note]


def _rst_text(text: str) -> str:
    """``text`` with the characters reStructuredText would read as markup escaped."""
    for ch in ("\\", "*", "`", "|", "_"):
        text = text.replace(ch, "\\" + ch)
    return text


class ClaimsTable(CSVTable):
    """``{claims-table} PATH.csv`` with option ``:kind: claim|check``: the rows of one kind.

    For the claims file's own columns the table is compact (seven columns): the row's ``note``
    is set under its claim in italics and its ``id`` links to ``where`` (a page path and
    section anchor relative to the book root, the cell that computed the row).  Other CSV
    files are shown as they are, a ``where`` column becoming a link.
    """

    required_arguments = 1
    optional_arguments = 0
    has_content = False
    option_spec = {"widths": directives.unchanged, "class": directives.class_option,
                   "kind": directives.unchanged}

    def run(self):
        env = self.state.document.settings.env
        csv_path, rows = _read_claims(env, self.lineno, self.arguments[0])
        if rows is None:
            return _missing_claims(env, self.lineno, csv_path)
        kind = self.options.pop("kind", None)
        if kind is not None:
            rows = [r for r in rows if r.get("kind") == kind]
        compact = bool(rows) and "kind" in rows[0]
        if compact:
            # seven columns that fit the page: the note goes under the claim (in italics) and
            # the id links to the cell that computed the row (the "where" column)
            cols = [c for c in _CLAIM_HEADERS if c in rows[0] and c not in ("note", "where")]
        else:  # a table without the claims module's columns: shown as it is
            cols = list(rows[0]) if rows else []
        up = "../" * env.docname.count("/")
        out = Path(env.app.doctreedir) / "dostudy-claims" / f"{env.docname.replace('/', '_')}-{kind}.csv"
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([_CLAIM_HEADERS.get(c, c) for c in cols])
            for r in rows:
                cells = []
                for c in cols:
                    v = r.get(c, "")
                    if c == "where" and v:
                        page, _, anchor = v.partition("#")
                        label = Path(page).stem.replace("_", " ")
                        if anchor:
                            label += ", " + anchor.replace("-", " ")
                        v = f"`{label} <{up}{v}>`__"
                    if compact and c == "claim" and r.get("note"):
                        v = f"{_rst_text(v)}\n\n*{_rst_text(r['note'])}*"
                    cells.append(v)
                w.writerow(cells)
        self.options["file"] = str(out)
        self.options["header-rows"] = 1
        self.options.setdefault("class", ["dostudy-claims"])
        self.arguments = []  # csv-table takes the title as argument; the caption is the page
        result = super().run()
        if compact:
            # the id becomes a link to the cell that computed the row; built as a docutils
            # reference (not markup in the CSV) so that it works under MyST and reST alike
            where = {r["id"]: r.get("where", "") for r in rows}
            for table in result:
                for body in table.findall(nodes.tbody):
                    for row in body.findall(nodes.row):
                        first = next(iter(row.findall(nodes.entry)), None)
                        para = next(iter(first.findall(nodes.paragraph)), None) if first else None
                        rid = para.astext() if para is not None else ""
                        if where.get(rid):
                            para.children = []
                            para += nodes.reference(rid, rid, refuri=f"{up}{where[rid]}")
        return result


class ClaimsSummary(SphinxDirective):
    """``{claims-summary} PATH.csv``: the counts of claims and checks by status."""

    required_arguments = 1
    has_content = False

    def run(self):
        env = self.state.document.settings.env
        csv_path, rows = _read_claims(env, self.lineno, self.arguments[0])
        if rows is None:
            return _missing_claims(env, self.lineno, csv_path)
        items = nodes.bullet_list()
        groups = (("claim", "claims of the paper", ("reproduced", "partly", "not reproduced")),
                  ("check", "checks of the study", ("pass", "fail")))
        for kind, label, statuses in groups:
            sel = [r for r in rows if r.get("kind") == kind]
            counts = ", ".join(f"{s} {sum(r['status'] == s for r in sel)}" for s in statuses)
            item = nodes.list_item()
            item += nodes.paragraph(text=f"{len(sel)} {label}: {counts}")
            items += item
        return [items]


def _purge(app, env, docname):
    _env_recordings(env).pop(docname, None)


def _merge(app, env, docnames, other):
    mine = _env_recordings(env)
    for doc, names in _env_recordings(other).items():
        if doc in docnames:
            mine.setdefault(doc, set()).update(names)


def _copy_recordings(app, exc):
    if exc is not None or app.builder.format != "html":
        return
    src = Path(app.srcdir) / app.config.dostudy_recordings_dir
    out = Path(app.outdir) / RECORDINGS_URL_DIR
    names = sorted({n for ns in _env_recordings(app.env).values() for n in ns})
    if names:
        out.mkdir(parents=True, exist_ok=True)
    for n in names:
        shutil.copy2(src / n, out / n)
        try:  # the still image is drawn from the very file the page serves
            write_preview(out / n, out / preview_name(n))
        except Exception as exc:  # noqa: BLE001 - any failure is a warning that fails the -W build
            logger.warning(
                f"rerun-viewer: could not draw the still image of {n}: {type(exc).__name__}: {exc}"
            )
    logger.info(f"dostudy_book: copied {len(names)} recording(s) and drew their still images in {out}")


def _clean_scripts(app, pagename, templatename, context, doctree):
    """Drop sphinx-thebe's scripts (this static book has no live kernels, and their inline
    config names a CDN) and de-duplicate inline scripts: jupyter-book 1 registers
    sphinx-thebe's ``const THEBE_JS_URL`` twice, a JavaScript error on every page."""
    if not app.config.dostudy_clean_scripts or "script_files" not in context:
        return
    seen: set[tuple[str, str]] = set()
    kept = []
    for js in context["script_files"]:
        filename = str(getattr(js, "filename", js) or "")
        body = str(getattr(js, "attributes", {}).get("body", ""))
        if "sphinx-thebe" in filename or "THEBE_JS_URL" in body:
            continue
        key = (filename, body)
        if key in seen:
            continue
        seen.add(key)
        kept.append(js)
    context["script_files"][:] = kept


def _add_extra_path(app, config):
    """Copy the staged viewer folder (``dostudy_extra_dir``) through ``html_extra_path``, when it exists
    (a missing viewer is reported by the ``rerun-viewer`` directive that needs it)."""
    staged = (Path(app.confdir) / config.dostudy_extra_dir).is_dir()
    if staged and config.dostudy_extra_dir not in config.html_extra_path:
        config.html_extra_path = [*config.html_extra_path, config.dostudy_extra_dir]


def setup(app):
    # MathJax on every page, not only on pages whose body has math: the navigation shows
    # page titles such as "$H_\\infty$ design" on every page, and they must be typeset too.
    app.set_html_assets_policy("always")
    app.add_config_value("dostudy_recordings_dir", "recordings", "env")
    app.add_config_value("dostudy_extra_dir", "_extra", "env")
    app.add_config_value("dostudy_viewer_height", 560, "env")
    app.add_config_value("dostudy_claims_required", True, "env")
    app.add_config_value("dostudy_clean_scripts", True, "html")
    app.add_directive("rerun-viewer", RerunViewer)
    app.add_directive("claims-table", ClaimsTable)
    app.add_directive("claims-summary", ClaimsSummary)
    app.connect("config-inited", _add_extra_path)
    app.connect("env-purge-doc", _purge)
    app.connect("env-merge-info", _merge)
    app.connect("build-finished", _copy_recordings)
    app.connect("html-page-context", _clean_scripts)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}

"""Tests of the book tooling: tools/*.py, tools/nbval_sanitize.cfg, book/_ext/dostudy_book.py,
and the hygiene of the committed notebooks (executed, in the toc, recordings declared)."""

from __future__ import annotations

import configparser
import importlib.metadata
import io
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import check_book  # noqa: E402
import dostudy_book  # noqa: E402
import run_study  # noqa: E402

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


# --- the committed notebooks and the table of contents ---------------------------------


def test_toc_lists_every_notebook_and_only_existing_ones():
    in_toc = run_study.notebooks_in_toc()
    assert in_toc, "book/_toc.yml lists no notebook"
    assert sorted(p.name for p in in_toc) == sorted(p.name for p in NOTEBOOKS)
    assert all(p.is_file() for p in in_toc)


def test_toc_with_a_missing_notebook_is_an_error(tmp_path):
    (tmp_path / "_toc.yml").write_text(
        "format: jb-book\nroot: intro\nchapters:\n  - file: notebooks/99_missing\n"
    )
    with pytest.raises(run_study.StudyError, match="99_missing"):
        run_study.notebooks_in_toc(tmp_path / "_toc.yml")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_is_executed_in_order_without_errors(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "a notebook of the study has code"
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1)), (
        f"{path.name}: run it top to bottom with tools/run_study.py before committing"
    )
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not errors, f"{path.name} has error outputs"
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_declared_recordings_are_named_after_their_notebook(path):
    names = run_study.declared_recordings(nbformat.read(path, as_version=4))
    assert len(names) == len(set(names)), f"{path.name} declares a recording twice"
    for n in names:
        assert n.startswith(path.stem + "_") and n.endswith(".rrd"), (
            f"{path.name}: recording {n!r} should be named '{path.stem}_<what>.rrd'"
        )


def test_declared_recordings_parses_both_fences_and_ignores_code():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("text\n\n```{rerun-viewer} a_x.rrd\n:caption: c\n```\n"),
        nbformat.v4.new_markdown_cell(":::{rerun-viewer} a_y.rrd\n:::\n````{rerun-viewer}   a_z.rrd  \n````"),
        nbformat.v4.new_code_cell("'```{rerun-viewer} not_me.rrd'"),
        nbformat.v4.new_markdown_cell("inline `{rerun-viewer} nor_me.rrd` is not a directive"),
    ]
    assert run_study.declared_recordings(nb) == ["a_x.rrd", "a_y.rrd", "a_z.rrd"]


# --- running notebooks --------------------------------------------------------------------


def _write_notebook(path: Path, code: str, declared: str | None) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(code)]
    if declared:
        nb.cells.append(nbformat.v4.new_markdown_cell(f"```{{rerun-viewer}} {declared}\n```"))
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)


def test_run_notebook_executes_in_place_and_checks_recordings(tmp_path, monkeypatch):
    rec_dir = tmp_path / "recordings"
    monkeypatch.setenv("DOSTUDY_RECORDINGS_DIR", str(rec_dir))
    nb_path = tmp_path / "07_demo.ipynb"
    code = textwrap.dedent(
        """
        from dostudy.io.book import recording_path
        from dostudy.io import recording
        p = recording.write_time_series(recording_path("07_demo_ts.rrd"), "t", "07/ts",
                                        {{"x/y": ([0.0, 1.0], [2.0, 3.0])}})
        print(p.name, 6 * 7)
        """
    ).format(root=str(ROOT))
    _write_notebook(nb_path, code, "07_demo_ts.rrd")
    seconds, names = run_study.run_notebook(nb_path, timeout=120, recordings_dir=rec_dir)
    assert names == ["07_demo_ts.rrd"] and seconds > 0
    out = nbformat.read(nb_path, as_version=4).cells[0]
    assert out.execution_count == 1
    assert out.outputs[0]["text"] == "07_demo_ts.rrd 42\n"
    assert (rec_dir / "07_demo_ts.rrd").is_file()


def test_run_notebook_fails_on_an_undeclared_write_or_an_error(tmp_path, monkeypatch):
    rec_dir = tmp_path / "recordings"
    rec_dir.mkdir()
    monkeypatch.setenv("DOSTUDY_RECORDINGS_DIR", str(rec_dir))
    nb_path = tmp_path / "08_lazy.ipynb"
    _write_notebook(nb_path, "x = 1", "08_lazy_missing.rrd")
    with pytest.raises(run_study.StudyError, match="did not write"):
        run_study.run_notebook(nb_path, timeout=120, recordings_dir=rec_dir)
    _write_notebook(nb_path, "raise ValueError('boom')", None)
    before = nb_path.read_text()
    with pytest.raises(run_study.StudyError, match="boom"):
        run_study.run_notebook(nb_path, timeout=120, recordings_dir=rec_dir)
    assert nb_path.read_text() == before, "a failed run must not overwrite the notebook"


# --- nbval sanitizing ---------------------------------------------------------------------


def _sanitize(text: str) -> str:
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "tools" / "nbval_sanitize.cfg")
    for section in cfg.sections():
        text = re.sub(cfg[section]["regex"], cfg[section]["replace"], text)
    return text


@pytest.mark.parametrize(
    ("raw", "clean"),
    [
        ("<IPython.lib.display.IFrame at 0x7f3a2b1c9d90>", "<IPython.lib.display.IFrame object>"),
        ("<rerun.RecordingStream object at 0x7f00aa11bb22>", "<rerun.RecordingStream object>"),
        ("synthesis took 1.234 s", "synthesis took TIME"),
        ("elapsed: 12 ms", "elapsed TIME"),
        ("/work/main/book/recordings/x.rrd", "PATH/book/recordings/x.rrd"),
        ("/tmp/ci-clone/notebooks/a.ipynb", "PATH/notebooks/a.ipynb"),
    ],
)
def test_sanitize_removes_volatile_text(raw, clean):
    assert _sanitize(raw) == clean


@pytest.mark.parametrize(
    "result",
    [
        "gamma = 1.0234, DC gain -20.83 dB",
        "peak 1.882 at t = 0.084 ms",
        "settles in 2.5 ms",
        "resonance f_n = 5930.0 Hz, zeta_n = 0.040",
        "seed 0x1f",
    ],
)
def test_sanitize_keeps_results(result):
    assert _sanitize(result) == result


# --- the Sphinx extension -----------------------------------------------------------------


def _sphinx_build(src: Path, files: dict[str, str], conf_extra: str = "") -> tuple[Path, str]:
    """Build ``files`` with the extension in a fresh sphinx-build process; return (html dir, warnings)."""
    src.mkdir(parents=True, exist_ok=True)
    (src / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'book' / '_ext')!r})\n"
        "extensions = ['dostudy_book']\n"
        f"exclude_patterns = ['_build', '_extra', 'recordings']\n{conf_extra}\n"
    )
    for name, text in files.items():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(text)
    out = src / "_build" / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-b", "html", "-q", "--no-color", str(src), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc.stderr


def _stage_fake_viewer(src: Path, version: str) -> None:
    vdir = src / "_extra" / "rerun-viewer"
    vdir.mkdir(parents=True)
    for f in dostudy_book.VIEWER_FILES:
        (vdir / f).write_text("x")
    (vdir / "VERSION").write_text(version + "\n")


def _spectra_recording(path: Path) -> Path:
    from dostudy.io import recording

    f = np.geomspace(10.0, 1e5, 60)
    designs = ("none", "proposed")
    return recording.write_spectra(path, "dostudy", "01_a/bode", {
        f"sens/u_over_d/{k}/magnitude_db": (f, np.log10(f) * (j + 1)) for j, k in enumerate(designs)
    })


def test_rerun_viewer_directive_embeds_a_still_image_and_a_button(tmp_path):
    _stage_fake_viewer(tmp_path, importlib.metadata.version("rerun-sdk"))
    (tmp_path / "recordings").mkdir()
    rec = _spectra_recording(tmp_path / "recordings" / "01_a_bode.rrd")
    index = "Top\n===\n\n.. toctree::\n\n   sub/page\n\n.. rerun-viewer:: 01_a_bode.rrd\n   :caption: Bode\n"
    page = "Sub\n===\n\n.. rerun-viewer:: 01_a_bode.rrd\n   :height: 300\n"
    out, warnings = _sphinx_build(tmp_path, {"index.rst": index, "sub/page.rst": page})
    assert "WARNING" not in warnings, warnings
    top = (out / "index.html").read_text()
    # nothing of the viewer on the page until the button is clicked: no iframe in the markup
    assert "<iframe" not in top
    assert 'class="rerun-open"' in top and 'data-viewer="rerun-viewer/index.html"' in top
    assert 'data-recording="recordings/01_a_bode.rrd"' in top
    assert ">Open the interactive viewer (&lt;1 MB download)</button>" in top  # the fake viewer is tiny
    assert "new URL(b.getAttribute('data-recording'),here).href" in top  # absolute, from window.location
    assert "addEventListener('click'" in top and "theme','light'" in top
    assert '<img class="rerun-preview" src="recordings/01_a_bode.preview.png"' in top
    assert 'alt="Still image of the recording 01_a_bode.rrd: sens |u/d| [dB]"' in top
    assert 'href="recordings/01_a_bode.rrd" download' in top and "Bode" in top
    assert "mathjax" in top.lower(), "MathJax must load on pages without math too (math in the navigation)"
    sub = (out / "sub" / "page.html").read_text()
    assert 'data-recording="../recordings/01_a_bode.rrd"' in sub and 'data-height="300"' in sub
    assert 'src="../recordings/01_a_bode.preview.png"' in sub
    assert (out / "recordings" / "01_a_bode.rrd").read_bytes() == rec.read_bytes()
    png = (out / "recordings" / "01_a_bode.preview.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and check_book.ink_fraction(png) > check_book.MIN_INK_FRACTION
    assert (out / "rerun-viewer" / "index.html").is_file()


def test_the_button_states_the_download_size():
    assert dostudy_book.open_button_text(43.4) == "Open the interactive viewer (≈43 MB download)"
    assert dostudy_book.open_button_text(0.2) == "Open the interactive viewer (<1 MB download)"
    assert check_book.OPEN_BUTTON.match(dostudy_book.open_button_text(46.7))
    assert dostudy_book.preview_name("05_x_time.rrd") == "05_x_time" + check_book.PREVIEW_SUFFIX


def test_a_recording_whose_still_image_cannot_be_drawn_is_a_warning(tmp_path):
    _stage_fake_viewer(tmp_path, importlib.metadata.version("rerun-sdk"))
    (tmp_path / "recordings").mkdir()
    (tmp_path / "recordings" / "01_a_junk.rrd").write_bytes(b"not a recording")
    _, warnings = _sphinx_build(tmp_path, {"index.rst": "T\n=\n\n.. rerun-viewer:: 01_a_junk.rrd\n"})
    assert "could not draw the still image of 01_a_junk.rrd" in warnings


def test_rerun_viewer_caption_keys_spectra_and_warns_from_disk(tmp_path):
    # a spectrum recording gets the decade key of its log-frequency timeline in the caption; a
    # time series does not; the embed script replaces the viewer by a message under file://
    from dostudy.io import recording

    _stage_fake_viewer(tmp_path, importlib.metadata.version("rerun-sdk"))
    rec_dir = tmp_path / "recordings"
    rec_dir.mkdir()
    f = np.geomspace(10.0, 1e5, 50)
    recording.write_spectra(rec_dir / "01_a_spectra.rrd", "dostudy", "01_a/spectra",
                            {"g/x/magnitude_db": (f, np.zeros_like(f))})
    t = np.linspace(0.0, 1.0, 50)
    recording.write_time_series(rec_dir / "01_a_time.rrd", "dostudy", "01_a/time", {"g/x/y": (t, t)})
    index = ("Top\n===\n\n.. rerun-viewer:: 01_a_spectra.rrd\n   :caption: Spectra.\n\n"
             ".. rerun-viewer:: 01_a_time.rrd\n   :caption: Time.\n")
    out, warnings = _sphinx_build(tmp_path, {"index.rst": index})
    assert "WARNING" not in warnings, warnings
    top = (out / "index.html").read_text()
    figures = top.split('<figure class="rerun-embed"')[1:]
    assert len(figures) == 2
    assert dostudy_book.FREQUENCY_KEY in figures[0] and "5000 = 100 kHz" in figures[0]
    assert dostudy_book.FREQUENCY_KEY not in figures[1]
    assert "window.location.protocol==='file:'" in top and "needs the book served over" in top
    assert "b.disabled=true" in top, "from disk the button is disabled and the message says why"


def test_rerun_viewer_directive_warns_on_missing_recording_or_viewer(tmp_path):
    _stage_fake_viewer(tmp_path, "0.0.1")
    (tmp_path / "recordings").mkdir()
    (tmp_path / "recordings" / "x_ok.rrd").write_bytes(b"r")
    text = (
        "T\n=\n\n.. rerun-viewer:: x_missing.rrd\n\n.. rerun-viewer:: x_ok.rrd\n\n"
        ".. rerun-viewer:: ../evil.rrd\n"
    )
    _, warnings = _sphinx_build(tmp_path, {"index.rst": text})
    assert "x_missing.rrd does not exist" in warnings
    assert "staged Rerun viewer is version 0.0.1" in warnings
    assert "bare file name" in warnings


def test_claims_table_renders_csv_or_warns(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "claims.csv").write_text("claim,paper,study,holds\nC1,1.0,1.02,yes\n")
    text = "T\n=\n\n.. claims-table:: data/claims.csv\n"
    out, warnings = _sphinx_build(tmp_path, {"index.rst": text})
    assert "WARNING" not in warnings, warnings
    html = (out / "index.html").read_text()
    assert "<th" in html and "claim" in html and "1.02" in html
    missing = "T\n=\n\n.. claims-table:: data/none.csv\n"
    _, warnings = _sphinx_build(tmp_path / "r", {"index.rst": missing})
    assert "none.csv does not exist yet" in warnings
    out, warnings = _sphinx_build(tmp_path / "o", {"index.rst": missing}, "dostudy_claims_required = False")
    assert "WARNING" not in warnings
    assert "has not been produced yet" in (out / "index.html").read_text()


def test_claims_tables_split_by_kind_with_links_and_counts(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "claims.csv").write_text(
        "id,kind,source,claim,paper_value,reproduced_value,rule,status,note,where\n"
        "C1,claim,Sec. 4,a band,1 kHz,1.1 kHz,r,reproduced,n,notebooks/05_x.html#sec-a\n"
        "C2,claim,Fig. 9,b,yes,no,r,not reproduced,n,notebooks/05_x.html#sec-b\n"
        "K1,check,ours,c,yes,yes,r,pass,n,notebooks/02_y.html\n"
    )
    text = ("T\n=\n\n.. claims-summary:: data/claims.csv\n\n"
            ".. claims-table:: data/claims.csv\n   :kind: claim\n\n"
            "S\n-\n\n.. claims-table:: data/claims.csv\n   :kind: check\n")
    out, warnings = _sphinx_build(tmp_path, {"index.rst": text})
    assert "WARNING" not in warnings, warnings
    html = (out / "index.html").read_text()
    tables = html.split("<table")[1:]
    assert len(tables) == 2
    assert "a band" in tables[0] and "K1" not in tables[0]
    assert "K1" in tables[1] and "a band" not in tables[1]
    assert 'href="notebooks/05_x.html#sec-a"' in tables[0]
    assert "2 claims of the paper: reproduced 1, partly 0, not reproduced 1" in html
    assert "1 checks of the study: pass 1, fail 0" in html


def test_staged_viewer_problem(tmp_path):
    assert "not staged" in dostudy_book.staged_viewer_problem(tmp_path)
    _stage_fake_viewer(tmp_path, importlib.metadata.version("rerun-sdk"))
    assert dostudy_book.staged_viewer_problem(tmp_path / "_extra") is None


# --- the headless check's building blocks --------------------------------------------------


@pytest.mark.parametrize(
    ("snippet", "n_remote"),
    [
        ('<script src="https://cdn.example.org/mathjax.js"></script>', 1),
        ('<link rel="stylesheet" href="//fonts.example.org/a.css">', 1),
        ('<img src="http://example.org/a.png">', 1),
        ('<a href="https://doi.org/10.3390/math8091434">doi</a>', 0),
        (
            '<script src="_static/mathjax/tex-chtml.js"></script>'
            '<link rel="stylesheet" href="_static/a.css">',
            0,
        ),
        ('<link rel="canonical" href="https://example.org/page.html">', 0),
    ],
)
def test_remote_references(snippet, n_remote):
    assert len(check_book.remote_references(snippet)) == n_remote


_OUT = '<div class="cell_output docutils container">{}</div>'


@pytest.mark.parametrize(
    ("snippet", "n_images", "n_bare"),
    [
        # a MyST figure with its caption (myst-nb's rendering of mystnb.figure metadata)
        (_OUT.format('<figure id="fig-a"><img src="a.png"><figcaption><p>W</p></figcaption></figure>'), 1, 0),
        (_OUT.format('<img src="b.png" alt="">'), 1, 1),  # a bare output image
        (_OUT.format('<figure><img src="c.png"></figure>'), 1, 1),  # a figure without caption
        ('<figure><img src="d.png"></figure>', 0, 0),  # not a notebook output (e.g. a diagram)
        (_OUT.format('<p>t<br></p><img src="e.png"><figure><img src="f.png"><figcaption>x</figcaption>'
                     "</figure>"), 2, 1),
    ],
)
def test_uncaptioned_figures(snippet, n_images, n_bare):
    n, bare = check_book.uncaptioned_figures(snippet)
    assert (n, len(bare)) == (n_images, n_bare)


def _png(rgb: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb.astype(np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def test_coloured_fraction_tells_a_plot_from_the_loading_screen():
    loading = np.full((200, 300, 3), (13, 16, 17))
    loading[90:110, 100:200] = (202, 216, 222)  # grey "Loading..." text
    assert check_book.coloured_fraction(_png(loading)) == 0.0
    plot = loading.copy()
    plot[150, :, :] = (31, 119, 180)  # one blue line across
    assert check_book.coloured_fraction(_png(plot)) >= check_book.MIN_COLOURED_FRACTION


def test_content_pages_skip_redirects_and_assets(tmp_path):
    (tmp_path / "index.html").write_text('<meta http-equiv="Refresh" content="0; url=intro.html" />')
    (tmp_path / "intro.html").write_text("<html></html>")
    (tmp_path / "search.html").write_text("<html></html>")
    (tmp_path / "rerun-viewer").mkdir()
    (tmp_path / "rerun-viewer" / "index.html").write_text("<html></html>")
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "a.html").write_text("<html></html>")
    assert [p.relative_to(tmp_path).as_posix() for p in check_book.content_pages(tmp_path)] == [
        "intro.html",
        "notebooks/a.html",
    ]


def test_local_server_serves_wasm_with_its_mime_type(tmp_path):
    import urllib.request

    (tmp_path / "a.wasm").write_bytes(b"\0asm\1\0\0\0")
    with check_book.serve(tmp_path) as base:
        assert base.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(base + "a.wasm", timeout=10) as resp:
            assert resp.headers["Content-Type"] == "application/wasm"
            assert resp.read() == b"\0asm\1\0\0\0"


# --- staging the bundled viewer (real: starts the SDK's own viewer server) ----------------


def test_stage_viewer_copies_the_sdk_viewer_offline_clean(tmp_path):
    dest = tmp_path / "rerun-viewer"
    cmd = [sys.executable, str(ROOT / "tools" / "stage_viewer.py"), "--dest", str(dest)]
    first = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=True)
    assert "staged" in first.stdout
    assert (dest / "re_viewer_bg.wasm").read_bytes()[:4] == b"\0asm"
    assert (dest / "re_viewer_bg.wasm").stat().st_size > 10 * 2**20
    assert (dest / "VERSION").read_text().strip() == importlib.metadata.version("rerun-sdk")
    index = (dest / "index.html").read_text()
    assert check_book.remote_references(index) == []
    assert '<script src="re_viewer.js"></script>' in index
    assert dostudy_book.staged_viewer_problem(tmp_path) is None
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=True)
    assert "already staged" in again.stdout


def test_claims_table_is_compact_note_under_claim_id_linked(tmp_path):
    # seven columns: the note (with RST-like characters, kept literal) under the claim, the id a link
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "claims.csv").write_text(
        "id,kind,source,claim,paper_value,reproduced_value,rule,status,note,where\n"
        "C1,claim,Sec. 4,|W1^-1| at 10 Hz,1 kHz,1.1 kHz,r,reproduced,"
        '"the *map* `w_1`",notebooks/05_x.html#sec-a\n'
    )
    # the book's pages are MyST markdown, where reST link markup in a cell would show as code:
    # both parsers must give the same table
    rst = "T\n=\n\n.. claims-table:: data/claims.csv\n   :kind: claim\n"
    md = "# T\n\n```{claims-table} data/claims.csv\n:kind: claim\n```\n"
    csv_text = (tmp_path / "data" / "claims.csv").read_text()
    for name, text, conf in (("index.rst", rst, ""), ("index.md", md, "extensions.append('myst_parser')")):
        src = tmp_path / name.replace(".", "_")
        (src / "data").mkdir(parents=True)
        (src / "data" / "claims.csv").write_text(csv_text)
        out, warnings = _sphinx_build(src, {name: text}, conf)
        assert "WARNING" not in warnings and "ERROR" not in warnings, (name, warnings)
        table = (out / "index.html").read_text().split("<table", 1)[1].split("</table>", 1)[0]
        assert table.count("<th class") == 7, name
        head = table.split("</thead>")[0]
        assert "note" not in head and "computed in" not in head, name
        assert '<a class="reference external" href="notebooks/05_x.html#sec-a">C1</a>' in table, name
        assert "<em>the *map* `w_1`</em>" in table, name
        assert "|W1^-1| at 10 Hz" in table and "<code" not in table, name

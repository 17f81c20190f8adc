#!/usr/bin/env python
"""Landing-page assets of the book: thumbnails, block diagrams, the figure map, the headline rows.

Run before ``jupyter-book build`` (``make book-html``); it writes, under ``book/_static/``:

``figures/block_diagram_<kind>.svg``
    The block diagrams of :mod:`dostudy.io.diagrams` (the paper's Figures 1 and 2 redrawn, the
    study's two DO wirings), for pages to include.
``thumbs/<key>.png``
    A downscaled copy of one committed image output of a notebook for each item of
    :data:`PAPER_ITEMS` that has one.  An item names its notebook and a text of the *heading*
    of the section that shows it (e.g. ``"(Figure 8)"``), not a cell index, so inserting a cell
    does not move it; its thumbnail is the ``image``-th PNG output of the code cells of that
    section (up to the next heading of any level).
``thumbs/figure_map.md``
    The table "paper figure/table -> book section" (raw HTML, links to each section's anchor,
    which is computed from the heading as docutils does) that ``book/intro.md`` includes.
``thumbs/headline.md``
    The rows of ``data/results/claims.csv`` named in :data:`HEADLINE_ROWS` (the numbers of the
    landing page's headline, computed by the study, not typed), after checking that every claim
    the headline sentences of ``book/intro.md`` rely on still has the status they state
    (:data:`HEADLINE_STATUS`).
``thumbs/extensions.md``
    One row per extension of :data:`EXTENSIONS` and benchmark version: the answer to "does this
    DO improve the reference design?" with its stable cases, mean change and worst gain margin,
    read from the answer table the extension's notebook writes (``data/results/*_answer.csv``).

Every problem (a notebook, a heading or an image that is not there, an ambiguous heading, a
claim whose status changed) raises :class:`dostudy.errors.BookError`: the build stops and says
what to change.  Files are rewritten only when their bytes change.

Usage::

    .venv/bin/python tools/thumbnails.py [--root REPO]
"""

from __future__ import annotations

import argparse
import base64
import csv
import html
import io
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repository root on sys.path
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dostudy.errors import BookError  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
#: Thumbnails are at most this many pixels wide/high (shown at half size: sharp on HiDPI).
THUMB_BOX = (400, 300)
#: Displayed box [CSS px] of a thumbnail in the figure map.
DISPLAY_BOX = (200, 150)


@dataclass(frozen=True)
class PaperItem:
    """One figure or table of the paper and the book section that reproduces it.

    ``heading`` is a text that exactly one heading of ``notebook`` contains; ``image`` is the
    index of the PNG output of that section to use as thumbnail (``None``: no thumbnail);
    ``diagram`` names a :data:`dostudy.io.diagrams.DIAGRAM_KINDS` drawing used instead.
    """

    key: str
    paper: str
    what: str  # markdown: ``$...$`` is inline math
    notebook: str
    heading: str
    image: int | None = 0
    diagram: str | None = None


#: The paper's Figures 1-11 and Tables 1-3, in the paper's order.
PAPER_ITEMS: tuple[PaperItem, ...] = (
    PaperItem("fig01", "Figure 1", "conventional DO structure (inner loop)", "01_conventional_do",
              "The conventional DO (Figure 1", image=None, diagram="figure1"),
    PaperItem("fig02", "Figure 2", "framework of the Q design (generalized plant)", "02_framework",
              "The generalized plant (eqs. 6", image=None, diagram="figure2"),
    PaperItem("fig03", "Figure 3", "Nyquist plot with the circles $r_1$ and $r_2$", "04_compensator_metric",
              "(eq. 22, Figure 3)"),
    PaperItem("fig04", "Figure 4", "measured, identified and nominal models", "01_conventional_do",
              "Figure 4)"),
    PaperItem("fig05", "Figure 5", "outer open loop $P_{id}\\, C$", "01_conventional_do",
              "(eq. 28, Figure 5)"),
    PaperItem("fig06", "Figure 6", "inverse weights $|W_1^{-1}|$, $|W_2^{-1}|$", "02_framework",
              "(eq. 2, Table 2, Figure 6)"),
    PaperItem("fig07", "Figure 7", "designed open loops", "05_hdd_application", "(Figure 7)"),
    PaperItem("fig08", "Figure 8", "sensitivity $u_{P_{in}}/d$", "05_hdd_application", "(Figure 8)"),
    PaperItem("fig09", "Figure 9", "time responses to $d(t)$", "05_hdd_application", "(Figure 9)"),
    PaperItem("fig10", "Figure 10", "torque transfer $y/d$", "05_hdd_application", "(Figure 10)"),
    PaperItem("fig11", "Figure 11", "PES spectrum and accumulated PES", "05_hdd_application",
              "(Figure 11)"),
    PaperItem("tab01", "Table 1", "HDD parameters", "01_conventional_do", "(Table 1,", image=None),
    PaperItem("tab02", "Table 2", "weight parameters", "02_framework", "(eq. 2, Table 2,", image=None),
    PaperItem("tab03", "Table 3", "complete solutions by model type", "06_complete_solutions",
              "Design and realization", image=None),
)

#: Claims the headline sentences of ``book/intro.md`` rely on, with the status they state.
HEADLINE_STATUS: dict[str, str] = {
    "C7": "reproduced",
    "C8": "reproduced",
    "C9": "reproduced",
    "C11": "reproduced",
    "C17": "reproduced",
    "C5": "not reproduced",
    "C10": "not reproduced",
    "C14": "not reproduced",
    "C15": "not reproduced",
    "C18": "not reproduced",
    "K3": "pass",
}
#: Rows of the claims file shown under the headline (their numbers are the study's).
HEADLINE_ROWS = ("C9", "C10", "C5", "C14", "C18", "K3")


@dataclass
class Section:
    """A heading of a notebook and the PNG outputs of the code cells below it (to the next heading)."""

    notebook: str
    level: int
    title: str  # the heading's markdown, without the leading #'s
    anchor: str
    cell: int
    images: list[bytes] = field(default_factory=list)


# --- notebooks -------------------------------------------------------------------------------


def heading_anchor(title: str) -> str:
    """The HTML id docutils gives a section titled ``title`` (markdown: ``$``, backticks dropped)."""
    from docutils.nodes import make_id

    text = re.sub(r"[`*$]", "", title)
    return make_id(" ".join(text.split()))


def _png(output: dict) -> bytes | None:
    data = output.get("data", {}).get("image/png")
    if data is None:
        return None
    if isinstance(data, list):
        data = "".join(data)
    return base64.b64decode(data)


def notebook_sections(path: Path) -> list[Section]:
    """The headings of the notebook ``path`` (markdown cells, outside code fences) and their images."""
    import nbformat

    if not path.is_file():
        raise BookError(f"notebook {path} does not exist")
    nb = nbformat.read(path, as_version=4)
    sections: list[Section] = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown":
            fence = None
            for line in cell.source.splitlines():
                m = re.match(r"\s*(`{3,}|~{3,}|:{3,})", line)
                if m:
                    mark = m.group(1)
                    if fence is None:
                        fence = mark[0] * len(mark)
                    elif mark.startswith(fence):
                        fence = None
                    continue
                h = re.match(r"(#{1,6})\s+(.+?)\s*#*\s*$", line) if fence is None else None
                if h:
                    title = h.group(2)
                    sections.append(Section(path.stem, len(h.group(1)), title, heading_anchor(title), i))
        elif cell.cell_type == "code" and sections:
            for out in cell.get("outputs", []):
                png = _png(out)
                if png is not None:
                    sections[-1].images.append(png)
    return sections


def find_section(item: PaperItem, notebooks_dir: Path) -> Section:
    """The one section of ``item.notebook`` whose heading contains ``item.heading``."""
    path = notebooks_dir / f"{item.notebook}.ipynb"
    sections = notebook_sections(path)
    hits = [s for s in sections if item.heading in s.title]
    if len(hits) != 1:
        found = "no heading" if not hits else f"{len(hits)} headings ({[s.title for s in hits]})"
        raise BookError(
            f"{item.paper}: {found} of {path.name} contains {item.heading!r}; the figure map in "
            "tools/thumbnails.py (PAPER_ITEMS) must name the text of exactly one heading"
        )
    hit = hits[0]
    anchors = [s.anchor for s in sections]
    if anchors.count(hit.anchor) > 1:
        raise BookError(f"{item.paper}: the anchor #{hit.anchor} of {path.name} is not unique")
    if item.image is not None and item.image >= len(hit.images):
        raise BookError(
            f"{item.paper}: the section {hit.title!r} of {path.name} has {len(hit.images)} image "
            f"output(s), image {item.image} was asked for: run the notebook (`make study`) or fix "
            "PAPER_ITEMS in tools/thumbnails.py"
        )
    return hit


# --- writing ---------------------------------------------------------------------------------


def _write_if_changed(path: Path, data: bytes) -> bool:
    if path.is_file() and path.read_bytes() == data:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
    return True


def thumbnail_png(png: bytes, box: tuple[int, int] = THUMB_BOX) -> bytes:
    """``png`` scaled down (never up) to fit ``box`` [px], as PNG bytes (deterministic)."""
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        im = im.convert("RGBA") if im.mode not in ("RGB", "RGBA") else im.copy()
    im.thumbnail(box, Image.Resampling.LANCZOS)
    buf = io.BytesIO()
    im.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def diagram_svg(kind: str) -> bytes:
    """The block diagram ``kind`` as SVG bytes (text as paths; no date, fixed ids)."""
    import matplotlib

    from dostudy.io.diagrams import block_diagram_figure

    with matplotlib.rc_context({"svg.hashsalt": "dostudy", "svg.fonttype": "path"}):
        fig = block_diagram_figure(kind)
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def diagram_path(kind: str, static_dir: Path) -> Path:
    """Where the SVG of the block diagram ``kind`` goes under ``book/_static``."""
    return static_dir / "figures" / f"block_diagram_{kind}.svg"


def write_diagrams(static_dir: Path) -> list[Path]:
    """Every block diagram of :data:`dostudy.io.diagrams.DIAGRAM_KINDS` as SVG; the paths."""
    from dostudy.io.diagrams import DIAGRAM_KINDS

    paths = []
    for kind in DIAGRAM_KINDS:
        p = diagram_path(kind, static_dir)
        _write_if_changed(p, diagram_svg(kind))
        paths.append(p)
    return paths


# --- the figure map --------------------------------------------------------------------------


def _inline_html(markdown: str) -> str:
    """A heading's markdown as HTML: ``$...$`` becomes MathJax inline math, backticks code."""
    out = []
    for k, part in enumerate(re.split(r"(\$[^$]+\$|`[^`]+`)", markdown)):
        if k % 2 == 0:
            out.append(html.escape(part.replace("*", "")))
        elif part.startswith("$"):
            out.append(f'<span class="math notranslate nohighlight">\\({html.escape(part[1:-1])}\\)</span>')
        else:
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
    return "".join(out)


def figure_map_html(rows: list[tuple[PaperItem, Section, str | None]]) -> str:
    """The raw-HTML table of ``(item, section, thumbnail src or None)`` rows (one HTML block)."""
    head = "<tr><th>paper</th><th>shows</th><th>book section</th><th>preview</th></tr>"
    lines = ['<table class="dostudy-figmap">', f"<thead>{head}</thead>", "<tbody>"]
    for item, sec, src in rows:
        href = f"notebooks/{item.notebook}.html#{sec.anchor}"
        page = item.notebook.split("_", 1)[0]
        where = f'<a href="{href}">{page} &middot; {_inline_html(sec.title)}</a>'
        if src is None:
            preview = '<span class="dostudy-figmap-none">printed in the section</span>'
        else:
            alt = html.escape(f"{item.paper} ({item.what.replace('$', '')}) as computed by the study")
            preview = f'<a href="{href}"><img src="{src}" alt="{alt}" loading="lazy"></a>'
        lines.append(
            f"<tr><td>{item.paper}</td><td>{_inline_html(item.what)}</td><td>{where}</td>"
            f'<td class="dostudy-figmap-thumb">{preview}</td></tr>'
        )
    lines += ["</tbody>", "</table>"]
    return "\n".join(lines) + "\n"


# --- the headline ----------------------------------------------------------------------------


def read_claims(csv_path: Path) -> dict[str, dict[str, str]]:
    """The rows of the claims file by ``id``."""
    if not csv_path.is_file():
        raise BookError(f"{csv_path} does not exist: it is written by the study's notebooks (`make study`)")
    with open(csv_path, newline="") as fh:
        return {r["id"]: r for r in csv.DictReader(fh)}


def check_headline(claims: dict[str, dict[str, str]], expected: dict[str, str] = HEADLINE_STATUS) -> None:
    """Raise :class:`BookError` unless every claim of ``expected`` has the stated status."""
    wrong = []
    for cid, status in expected.items():
        got = claims.get(cid, {}).get("status")
        if got != status:
            wrong.append(f"{cid} is {got!r} (the headline says {status!r})")
    if wrong:
        raise BookError(
            "the headline of book/intro.md no longer matches data/results/claims.csv: "
            + "; ".join(wrong)
            + ". Rewrite the headline sentences and HEADLINE_STATUS in tools/thumbnails.py"
        )


def headline_html(claims: dict[str, dict[str, str]], ids=HEADLINE_ROWS) -> str:
    """The raw-HTML table of the claims ``ids``: claim, paper, this study, status (linked)."""
    missing = [i for i in ids if i not in claims]
    if missing:
        raise BookError(f"headline rows {missing} are not in the claims file")
    head = "<tr><th>claim</th><th>paper</th><th>this study</th><th>status</th></tr>"
    lines = ['<table class="dostudy-headline">', f"<thead>{head}</thead>", "<tbody>"]
    for cid in ids:
        r = claims[cid]
        claim = html.escape(f"{cid}: {r['claim']} ({r['source']})")
        if r.get("where"):
            claim = f'<a href="{html.escape(r["where"])}">{claim}</a>'
        status = html.escape(r["status"])
        lines.append(
            f"<tr><td>{claim}</td><td>{html.escape(r['paper_value'])}</td>"
            f"<td>{html.escape(r['reproduced_value'])}</td>"
            f'<td class="dostudy-status-{status.replace(" ", "-")}">{status}</td></tr>'
        )
    lines += ["</tbody>", "</table>"]
    return "\n".join(lines) + "\n"


# --- the extensions --------------------------------------------------------------------------


@dataclass(frozen=True)
class Extension:
    """An extension of the paper on the landing page: its page and the answer table its notebook writes."""

    title: str
    page: str  # the HTML page, relative to the book's root
    answer_csv: str  # under data/results/


EXTENSIONS = (
    Extension("The paper's DO on the NSS HDD benchmark", "notebooks/08_nss_benchmark.html", "nss_answer.csv"),
    Extension(
        "A certified, disturbance-aware add-on DO on the NSS benchmark",
        "notebooks/09_improved_do.html",
        "nss_improved_answer.csv",
    ),
)

#: Rows of an answer table shown on the landing page: (question prefix, column title).
EXTENSION_ROWS = (
    ("does ", "improves the reference?"),
    ("stable cases with ", "stable cases"),
    ("mean change of NRPE", "mean change of NRPE 3σ / RPEpp"),
    ("worst gain margin, ", "worst gain margin, reference → DO"),
)


def read_answer(csv_path: Path) -> dict[str, dict[str, str]]:
    """An answer table (``question`` + one column per version) as ``{version column: {prefix: value}}``."""
    if not csv_path.is_file():
        raise BookError(f"{csv_path} does not exist: it is written by the study's notebooks (`make study`)")
    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "question" not in rows[0] or len(rows[0]) < 2:
        raise BookError(f"{csv_path} is not an answer table (a 'question' column and one column per version)")
    out: dict[str, dict[str, str]] = {c: {} for c in rows[0] if c != "question"}
    for prefix, _ in EXTENSION_ROWS:
        hits = [r for r in rows if r["question"].startswith(prefix)]
        if len(hits) != 1:
            raise BookError(f"{csv_path}: {len(hits)} questions start with {prefix!r} (expected one)")
        for col in out:
            out[col][prefix] = hits[0][col]
    return out


def extensions_html(results: Path, extensions=EXTENSIONS) -> str:
    """The raw-HTML table of the extensions' answers (one row per extension and version)."""
    head = "<tr><th>extension</th><th>version</th>" + "".join(
        f"<th>{html.escape(t)}</th>" for _, t in EXTENSION_ROWS
    ) + "</tr>"
    lines = ['<table class="dostudy-headline dostudy-extensions">', f"<thead>{head}</thead>", "<tbody>"]
    for ext in extensions:
        answer = read_answer(results / ext.answer_csv)
        for col, values in answer.items():
            title = f'<a href="{html.escape(ext.page)}">{html.escape(ext.title)}</a>'
            cells = "".join(f"<td>{html.escape(values[p])}</td>" for p, _ in EXTENSION_ROWS)
            lines.append(f"<tr><td>{title}</td><td>{html.escape(col)}</td>{cells}</tr>")
    lines += ["</tbody>", "</table>"]
    return "\n".join(lines) + "\n"


# --- all of it -------------------------------------------------------------------------------


def build_landing_assets(
    root: Path = REPO_ROOT, items: tuple[PaperItem, ...] = PAPER_ITEMS, extensions=EXTENSIONS
) -> list[Path]:
    """Write every asset of the module docstring for the repository at ``root``; the paths written to."""
    static = root / "book" / "_static"
    thumbs = static / "thumbs"
    written = write_diagrams(static)
    rows = []
    for item in items:
        sec = find_section(item, root / "notebooks")
        if item.diagram is not None:
            src = diagram_path(item.diagram, static).relative_to(root / "book").as_posix()
        elif item.image is not None:
            p = thumbs / f"{item.key}.png"
            _write_if_changed(p, thumbnail_png(sec.images[item.image]))
            written.append(p)
            src = p.relative_to(root / "book").as_posix()
        else:
            src = None
        rows.append((item, sec, src))
    fm = thumbs / "figure_map.md"
    _write_if_changed(fm, figure_map_html(rows).encode())
    claims = read_claims(root / "data" / "results" / "claims.csv")
    check_headline(claims)
    hl = thumbs / "headline.md"
    _write_if_changed(hl, headline_html(claims).encode())
    ex = thumbs / "extensions.md"
    _write_if_changed(ex, extensions_html(root / "data" / "results", extensions).encode())
    return [*written, fm, hl, ex]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--root", type=Path, default=REPO_ROOT, help="repository root (default: this one)")
    args = ap.parse_args(argv)
    try:
        paths = build_landing_assets(args.root)
    except BookError as exc:
        print(f"thumbnails: {exc}", file=sys.stderr)
        return 1
    print(f"thumbnails: {len(paths)} landing-page assets up to date under {args.root / 'book' / '_static'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

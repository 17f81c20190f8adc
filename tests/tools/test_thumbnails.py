"""Tests of tools/thumbnails.py: the landing page's previews, figure map and headline rows.

Oracles: hand-made notebooks (nbformat) with known headings and PNG outputs, the section anchors
that ``data/results/claims.csv`` links to (checked in the built book by tools/check_book.py), the
paper's list of figures and tables, and the claims file itself.
"""

from __future__ import annotations

import base64
import csv
import io
import re
import shutil
from pathlib import Path

import nbformat
import pytest
from PIL import Image

from dostudy.errors import BookError
from tools import thumbnails as T

ROOT = Path(__file__).resolve().parents[2]
CLAIMS = ROOT / "data" / "results" / "claims.csv"


def _png(w: int, h: int, colour=(200, 30, 30)) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (w, h), colour).save(buf, format="PNG")
    return buf.getvalue()


def _image_cell(*sizes) -> nbformat.NotebookNode:
    cell = nbformat.v4.new_code_cell("fig")
    cell.outputs = [
        nbformat.v4.new_output("display_data", data={"image/png": base64.b64encode(_png(*s)).decode()})
        for s in sizes
    ]
    return cell


def _notebook(path: Path, cells) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


@pytest.fixture
def nb_dir(tmp_path) -> Path:
    md = nbformat.v4.new_markdown_cell
    _notebook(tmp_path / "notebooks" / "05_demo.ipynb", [
        md("# A demo $H_\\infty$ page\n\nintro"),
        md("## Sensitivity $u_{P_{in}}/d$ (Figure 8)\n\n```python\n# not a heading\n```"),
        _image_cell((1600, 900)),
        _image_cell((300, 100), (50, 40)),
        md("text\n\n### Sub (Figure 9)"),
        _image_cell((800, 800)),
        md("## Table only (Table 2)"),
        nbformat.v4.new_code_cell("print(1)"),
        md("## Twice A\n\n## Twice B"),
    ])
    return tmp_path / "notebooks"


def test_sections_headings_images_and_fences(nb_dir):
    secs = T.notebook_sections(nb_dir / "05_demo.ipynb")
    assert [(s.level, s.title) for s in secs] == [
        (1, "A demo $H_\\infty$ page"),
        (2, "Sensitivity $u_{P_{in}}/d$ (Figure 8)"),
        (3, "Sub (Figure 9)"),
        (2, "Table only (Table 2)"),
        (2, "Twice A"),
        (2, "Twice B"),
    ]
    assert [len(s.images) for s in secs] == [0, 3, 1, 0, 0, 0]
    assert secs[1].anchor == "sensitivity-u-p-in-d-figure-8"
    with Image.open(io.BytesIO(secs[1].images[1])) as im:
        assert im.size == (300, 100)


@pytest.mark.parametrize(
    ("title", "anchor"),
    [
        ("The HDD models (Table 1, eqs. 24–26, Figure 4)", "the-hdd-models-table-1-eqs-2426-figure-4"),
        ("The compensator: maximizing M at α = 0.5 (eqs. 22–23)",
         "the-compensator-maximizing-m-at-0-5-eqs-2223"),
        ("What the norm guarantees: $\\gamma/|W_1|$, not $1/|W_1|$",
         "what-the-norm-guarantees-gamma-w-1-not-1-w-1"),
        ("The `structure` option", "the-structure-option"),
    ],
)
def test_heading_anchor_is_the_docutils_id(title, anchor):
    assert T.heading_anchor(title) == anchor


def test_every_claims_link_is_an_anchor_of_its_notebook():
    """The anchors claims.csv links to (checked in the built book) are computed the same way."""
    with open(CLAIMS, newline="") as fh:
        links = {r["where"] for r in csv.DictReader(fh) if "#" in r["where"]}
    assert links
    for link in sorted(links):
        page, anchor = link.split("#")
        stem = Path(page).stem
        anchors = {s.anchor for s in T.notebook_sections(ROOT / "notebooks" / f"{stem}.ipynb")}
        assert anchor in anchors, f"{link}: not among the headings of {stem}"


def test_find_section_picks_the_image(nb_dir):
    item = T.PaperItem("fig08", "Figure 8", "s", "05_demo", "(Figure 8)", image=2)
    sec = T.find_section(item, nb_dir)
    with Image.open(io.BytesIO(sec.images[item.image])) as im:
        assert im.size == (50, 40)


@pytest.mark.parametrize(
    ("item", "match"),
    [
        (T.PaperItem("f", "Figure 7", "s", "05_demo", "(Figure 7)"), "no heading of 05_demo.ipynb contains"),
        (T.PaperItem("f", "Figure 8", "s", "05_demo", "(Figure 8)", image=3), "has 3 image output"),
        (T.PaperItem("f", "Table 2", "s", "05_demo", "(Table 2)"), "has 0 image output"),
        (T.PaperItem("f", "Figure 9", "s", "05_demo", "Twice"), "2 headings"),
        (T.PaperItem("f", "Figure 9", "s", "06_gone", "x"), "06_gone.ipynb does not exist"),
    ],
)
def test_a_missing_target_fails_loudly(nb_dir, item, match):
    with pytest.raises(BookError, match=match):
        T.find_section(item, nb_dir)


def test_a_table_without_thumbnail_needs_only_its_heading(nb_dir):
    item = T.PaperItem("t", "Table 2", "s", "05_demo", "(Table 2)", image=None)
    assert T.find_section(item, nb_dir).anchor == "table-only-table-2"


def test_thumbnail_fits_the_box_and_never_upscales():
    with Image.open(io.BytesIO(T.thumbnail_png(_png(1600, 900)))) as im:
        assert im.size == (400, 225)
    with Image.open(io.BytesIO(T.thumbnail_png(_png(600, 1200)))) as im:
        assert im.size == (150, 300)
    with Image.open(io.BytesIO(T.thumbnail_png(_png(120, 80)))) as im:
        assert im.size == (120, 80)
    assert T.thumbnail_png(_png(1600, 900)) == T.thumbnail_png(_png(1600, 900))


def test_the_map_covers_every_figure_and_table_of_the_paper():
    papers = [i.paper for i in T.PAPER_ITEMS]
    assert papers == [f"Figure {k}" for k in range(1, 12)] + [f"Table {k}" for k in range(1, 4)]
    assert len({i.key for i in T.PAPER_ITEMS}) == len(T.PAPER_ITEMS)


def test_every_item_resolves_in_the_committed_notebooks():
    from dostudy.io.diagrams import DIAGRAM_KINDS

    for item in T.PAPER_ITEMS:
        sec = T.find_section(item, ROOT / "notebooks")  # raises on a missing heading or image
        assert item.diagram is None or item.diagram in DIAGRAM_KINDS
        if item.paper.startswith("Figure") and item.diagram is None:
            assert item.image is not None and sec.images, item


def _claims_file(path: Path, statuses: dict[str, str]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["id", "kind", "source", "claim", "paper_value", "reproduced_value", "rule", "status",
                    "note", "where"])
        for cid, st in statuses.items():
            w.writerow([cid, "claim", "Sec. 4", f"claim <{cid}>", "1 kHz", "2 kHz", "r", st, "n",
                        "notebooks/05_demo.html#sec"])
    return path


def test_headline_check_and_rows(tmp_path):
    good = T.read_claims(_claims_file(tmp_path / "ok.csv", dict(T.HEADLINE_STATUS)))
    T.check_headline(good)
    changed = dict(T.HEADLINE_STATUS, C10="reproduced")
    with pytest.raises(BookError, match=r"C10 is 'reproduced' \(the headline says 'not reproduced'\)"):
        T.check_headline(T.read_claims(_claims_file(tmp_path / "bad.csv", changed)))
    gone = {k: v for k, v in T.HEADLINE_STATUS.items() if k != "C9"}
    with pytest.raises(BookError, match="C9 is None"):
        T.check_headline(T.read_claims(_claims_file(tmp_path / "gone.csv", gone)))
    with pytest.raises(BookError, match="does not exist"):
        T.read_claims(tmp_path / "none.csv")
    table = T.headline_html(good)
    assert table.count("<tr>") == 1 + len(T.HEADLINE_ROWS)
    assert "claim &lt;C9&gt;" in table and 'href="notebooks/05_demo.html#sec"' in table
    assert "\n\n" not in table  # one raw-HTML block for MyST


def _answer_file(path: Path, *, drop: str | None = None) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [
        ("does the demo DO improve the reference design?", "yes", "no"),
        ("stable cases with the demo DO", "54/54", "22/30"),
        ("cases with a lower NRPE 3σ / RPEpp", "50 / 40 of 54", "1 / 2 of 30"),
        ("mean change of NRPE 3σ / RPEpp (stable cases)", "-12.9 % / -15.8 %", "+3.1 % / +3.4 %"),
        ("worst gain margin, reference → demo DO", "2.11 → 3.50 dB", "0.35 → 0.14 dB"),
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["question", "v2 (1000 revolutions)", "v1 (200 revolutions)"])
        w.writerows(r for r in rows if drop is None or not r[0].startswith(drop))
    return path


def test_extensions_table_reads_the_answer_tables(tmp_path):
    _answer_file(tmp_path / "a_answer.csv")
    exts = (T.Extension("A <demo>", "notebooks/09_x.html", "a_answer.csv"),)
    table = T.extensions_html(tmp_path, exts)
    assert table.count("<tr>") == 1 + 2 and "\n\n" not in table
    assert '<a href="notebooks/09_x.html">A &lt;demo&gt;</a>' in table
    assert "<td>v2 (1000 revolutions)</td><td>yes</td><td>54/54</td><td>-12.9 % / -15.8 %</td>" in table
    assert "<td>0.35 → 0.14 dB</td>" in table
    _answer_file(tmp_path / "b_answer.csv", drop="worst gain margin")
    with pytest.raises(BookError, match="0 questions start with 'worst gain margin, '"):
        T.extensions_html(tmp_path, (T.Extension("B", "b.html", "b_answer.csv"),))
    with pytest.raises(BookError, match="does not exist"):
        T.extensions_html(tmp_path, (T.Extension("C", "c.html", "missing_answer.csv"),))


def test_the_real_extensions_table_builds():
    table = T.extensions_html(ROOT / "data" / "results")
    assert table.count("<tr>") == 1 + 2 * len(T.EXTENSIONS)


def test_the_real_headline_holds():
    T.check_headline(T.read_claims(CLAIMS))


def test_intro_cites_exactly_the_checked_claims():
    intro = (ROOT / "book" / "intro.md").read_text()
    para = intro.split("**Headline.**", 1)[1].split("\n\n", 1)[0]
    assert set(re.findall(r"\b[CK]\d+\b", para)) == set(T.HEADLINE_STATUS)
    assert "```{include} _static/thumbs/headline.md" in intro
    assert "```{include} _static/thumbs/figure_map.md" in intro
    assert "```{include} _static/thumbs/extensions.md" in intro
    assert "```{claims-summary} ../data/results/claims.csv" in intro


def test_build_writes_every_asset_once(tmp_path, nb_dir):
    root = tmp_path
    (root / "book").mkdir()
    _claims_file(root / "data" / "results" / "claims.csv", dict(T.HEADLINE_STATUS))
    items = (
        T.PaperItem("fig01", "Figure 1", "DO", "05_demo", "(Figure 8)", image=None, diagram="figure1"),
        T.PaperItem("fig08", "Figure 8", "sens", "05_demo", "(Figure 8)"),
        T.PaperItem("fig09", "Figure 9", "time", "05_demo", "Sub (Figure 9)"),
        T.PaperItem("tab02", "Table 2", "w", "05_demo", "(Table 2)", image=None),
    )
    _answer_file(root / "data" / "results" / "demo_answer.csv")
    exts = (T.Extension("Demo", "notebooks/05_demo.html", "demo_answer.csv"),)
    paths = T.build_landing_assets(root, items, exts)
    static = root / "book" / "_static"
    assert {p.relative_to(static).as_posix() for p in paths} >= {
        "figures/block_diagram_figure1.svg", "figures/block_diagram_figure2.svg",
        "figures/block_diagram_parallel.svg", "figures/block_diagram_conventional.svg",
        "thumbs/fig08.png", "thumbs/fig09.png", "thumbs/figure_map.md", "thumbs/headline.md",
        "thumbs/extensions.md",
    }
    fmap = (static / "thumbs" / "figure_map.md").read_text()
    assert "\n\n" not in fmap
    assert fmap.count("<tr>") == 1 + len(items)
    assert 'href="notebooks/05_demo.html#sensitivity-u-p-in-d-figure-8"' in fmap
    assert '<span class="math notranslate nohighlight">\\(u_{P_{in}}/d\\)</span>' in fmap
    for src in re.findall(r'<img src="([^"]+)"', fmap):
        assert (root / "book" / src).is_file(), src
    assert "printed in the section" in fmap
    svg = (static / "figures" / "block_diagram_figure1.svg").read_text()
    assert svg.startswith("<?xml") and "<dc:date>" not in svg
    # a second run changes nothing (files are rewritten only when their bytes change)
    stamps = {p: p.stat().st_mtime_ns for p in paths}
    assert T.diagram_svg("figure2") == (static / "figures" / "block_diagram_figure2.svg").read_bytes()
    T.build_landing_assets(root, items, exts)
    assert {p: p.stat().st_mtime_ns for p in paths} == stamps


def test_main_reports_a_missing_target(tmp_path, capsys):
    (tmp_path / "book").mkdir()
    shutil.copytree(ROOT / "data" / "results", tmp_path / "data" / "results")
    _notebook(tmp_path / "notebooks" / "01_conventional_do.ipynb", [nbformat.v4.new_markdown_cell("# t")])
    assert T.main(["--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "Figure 1" in err and "PAPER_ITEMS" in err

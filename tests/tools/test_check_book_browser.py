"""tools/check_book.py in a real headless Chromium, on pages made to fail.

A book check once passed a page whose central equation rendered as a red MathJax error; these
tests build a tiny Sphinx site with offline MathJax (the book's own extension) holding exactly
that defect, and text that runs off its box, and require the check to report both.  They need
Debian's chromium: ``make test`` installs it first and sets ``DOSTUDY_REQUIRE_BROWSER=1``, so in
CI a missing browser is a failure, not a skip.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import check_book  # noqa: E402

CHROMIUM = Path(check_book.DEFAULT_CHROMIUM)


def _need_browser() -> None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        ok = False
    else:
        ok = CHROMIUM.is_file()
    if not ok:
        if os.environ.get("DOSTUDY_REQUIRE_BROWSER") == "1":
            pytest.fail(f"DOSTUDY_REQUIRE_BROWSER=1 but no browser at {CHROMIUM} / no playwright")
        pytest.skip(f"no browser at {CHROMIUM}")


GOOD = r"""
Good page
=========

.. math::
   :nowrap:

   \begin{equation}
   \begin{aligned} a &= b \\ c &= d \end{aligned}
   \tag{12}
   \end{equation}

A short line.

.. code-block:: text

   short
"""

# Sphinx wraps multi-line display math in \begin{split}; \tag is not allowed there (the defect
# of the book's eq. 12); and one code line far wider than the page
BROKEN = r"""
Broken page
===========

.. math::

   \begin{aligned} a &= b \\ c &= d \end{aligned} \tag{12}

.. math::
   :nowrap:

   \begin{equation*}
   """ + " + ".join(f"a_{{{k}}} x^{{{k}}}" for k in range(80)) + r"""
   \end{equation*}

.. code-block:: text

   """ + "x" * 600 + "\n"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    _need_browser()
    src = tmp_path_factory.mktemp("site")
    (src / "conf.py").write_text("extensions = ['sphinx-mathjax-offline']\nexclude_patterns = ['_build']\n"
                                 "root_doc = 'index'\n")
    (src / "index.rst").write_text("Index\n=====\n\n.. toctree::\n\n   good\n   broken\n")
    (src / "good.rst").write_text(GOOD)
    (src / "broken.rst").write_text(BROKEN)
    out = src / "_build" / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-q", str(src), str(out)],
                          capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr
    reports = check_book.browser_check(out, src / "shots", str(CHROMIUM), timeout_s=30.0)
    return {r.page: r for r in reports}


def test_the_broken_equation_and_the_overflow_are_reported(site):
    rep = site["broken.html"]
    text = " | ".join(rep.problems)
    assert "MathJax error" in text and "tag" in text.lower(), rep.problems
    assert "runs off its box" in text, rep.problems
    assert "pre: xxxx" in text and "display math" in text, rep.problems


def test_a_correct_page_passes(site):
    rep = site["good.html"]
    assert rep.problems == [], rep.problems
    assert any("typeset" in n for n in rep.notes)


# --- embedded recordings: still image, click to load, file:// -----------------------------
#
# A tiny book with the book's own extension and one real recording; the staged viewer is a fake
# with the wasm viewer's JavaScript surface (window._handle.viewer_state / has_panicked) that
# fetches the recording and paints a line, so that the checks run in seconds.  Each defect page is
# the good page with one thing broken, and the check must name exactly that.

_FAKE_VIEWER = """<!doctype html><html><body style="margin:0;background:#fff">
<canvas id="c" width="640" height="260"></canvas>
<script>
(async function () {
  const url = new URL(window.location.href).searchParams.get("url");
  await (await fetch(url)).arrayBuffer();
  const g = document.getElementById("c").getContext("2d");
  g.strokeStyle = "#d62728"; g.lineWidth = 4; g.beginPath(); g.moveTo(0, 220); g.lineTo(640, 30); g.stroke();
  const state = new TextEncoder().encode("... Recording:dostudy_test:t/spectra ...");
  window._handle = {viewer_state: () => state, has_panicked: () => false, panic_message: () => ""};
})();
</script></body></html>
"""

_BUTTON_AND_SCRIPT = r'<button type="button" class="rerun-open".*?</script>'


@pytest.fixture(scope="module")
def embed_site(tmp_path_factory):
    import importlib.metadata
    import re
    import shutil

    import numpy as np
    from PIL import Image

    from dostudy.io import recording

    _need_browser()
    src = tmp_path_factory.mktemp("embeds")
    (src / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'book' / '_ext')!r})\n"
        "extensions = ['dostudy_book', 'sphinx-mathjax-offline']\n"
        "exclude_patterns = ['_build', '_extra', 'recordings']\n"
    )
    vdir = src / "_extra" / "rerun-viewer"
    vdir.mkdir(parents=True)
    (vdir / "index.html").write_text(_FAKE_VIEWER)
    (vdir / "re_viewer.js").write_text("// fake")
    (vdir / "re_viewer_bg.wasm").write_bytes(b"\0asm\1\0\0\0")
    (vdir / "VERSION").write_text(importlib.metadata.version("rerun-sdk") + "\n")
    f = np.geomspace(10.0, 1e5, 200)
    recording.write_spectra(src / "recordings" / "t_spectra.rrd", "dostudy_test", "t/spectra", {
        f"s/u_over_d/{k}/magnitude_db": (f, np.log10(f) * (j + 1)) for j, k in enumerate(("none", "proposed"))
    })
    (src / "index.rst").write_text("Index\n=====\n\n.. toctree::\n\n   good\n")
    (src / "good.rst").write_text("Good\n====\n\n.. rerun-viewer:: t_spectra.rrd\n   :height: 300\n")
    out = src / "_build" / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-q", str(src), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    good = (out / "good.html").read_text()
    rec_dir = out / "recordings"

    def variant(name, text):
        assert text != good, f"{name}: the defect was not planted"
        (out / name).write_text(text)

    # the old markup: the viewer's iframe on the page, loading with the page
    eager = ('<iframe class="rerun-viewer" data-recording="recordings/t_spectra.rrd" '
             'src="rerun-viewer/index.html?url=recordings/t_spectra.rrd"></iframe>')
    variant("eager.html", re.sub(_BUTTON_AND_SCRIPT, eager, good, flags=re.DOTALL))
    # a blank still image (of an identical recording under another name)
    shutil.copy(rec_dir / "t_spectra.rrd", rec_dir / "u_spectra.rrd")
    Image.new("RGB", (800, 400), "white").save(rec_dir / "u_spectra.preview.png")
    variant("blank.html", good.replace("t_spectra", "u_spectra"))
    # the still image of another recording
    shutil.copy(rec_dir / "t_spectra.preview.png", rec_dir / "v_other.preview.png")
    variant("wrongimg.html", good.replace("t_spectra.preview.png", "v_other.preview.png"))
    # a button that does nothing (and, from disk, says nothing)
    variant("dead.html", re.sub(r"<script>\(function\(\)\{var b=.*?</script>", "<script></script>", good,
                                flags=re.DOTALL))
    # a script that does not notice file://
    variant("nofile.html", good.replace("protocol==='file:'", "protocol==='x:'"))
    # a button that does not say what clicking costs
    variant("label.html", good.replace(">Open the interactive viewer (", ">Open the viewer ("))
    # no button at all, no still image, a still image that does not load
    variant("nobutton.html", re.sub(_BUTTON_AND_SCRIPT, "", good, flags=re.DOTALL))
    variant("noimg.html", re.sub(r'<img class="rerun-preview"[^>]*>', "", good))
    variant("brokenimg.html", good.replace('src="recordings/t_spectra.preview.png"',
                                           'src="missing/t_spectra.preview.png"'))
    reports = check_book.browser_check(out, src / "shots", str(CHROMIUM), timeout_s=20.0)
    return {r.page: r for r in reports}


def test_a_correct_embed_passes_over_http_and_from_disk(embed_site):
    rep = embed_site["good.html"]
    assert rep.problems == [], rep.problems
    assert any("opened on click" in n and "dostudy_test:t/spectra" in n for n in rep.notes), rep.notes
    disk = embed_site["good.html (file://)"]
    assert disk.problems == [], disk.problems
    assert any("local-server note" in n for n in disk.notes)


@pytest.mark.parametrize(
    ("page", "expected"),
    [
        ("eager.html", ["downloaded before any click", "loaded without a click"]),
        ("blank.html", ["is blank"]),
        ("wrongimg.html", ["not the recording's t_spectra.preview.png"]),
        ("dead.html", ["clicking the button did not open the viewer"]),
        ("label.html", ["the button says 'Open the viewer"]),
        ("nobutton.html", ["no button to open the viewer"]),
        ("noimg.html", ["no still image"]),
        ("brokenimg.html", ["still image http", "did not load"]),
        ("eager.html (file://)", ["from disk a viewer iframe is on the page"]),
    ],
)
def test_each_planted_embed_defect_is_reported(embed_site, page, expected):
    text = " | ".join(embed_site[page].problems)
    for e in expected:
        assert e in text, embed_site[page].problems


def test_the_defects_only_over_http_or_only_from_disk(embed_site):
    # a page whose viewer opens over HTTP but that does not tell a reader from disk what to do
    assert embed_site["nofile.html"].problems == [], embed_site["nofile.html"].problems
    text = " | ".join(embed_site["nofile.html (file://)"].problems)
    assert "button to open the viewer is not disabled" in text and "needs a local HTTP server" in text
    text = " | ".join(embed_site["dead.html (file://)"].problems)
    assert "needs a local HTTP server" in text
    assert embed_site["blank.html (file://)"].problems and "is blank" in embed_site["blank.html (file://)"].problems[0]

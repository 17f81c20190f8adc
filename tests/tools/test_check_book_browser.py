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

"""Tests of tools/viewer.py: the offline edits of the bundled Rerun web viewer (book tooling)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from dostudy.errors import RecordingError
from tools.viewer import VIEWER_FILES, patch_viewer_index

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "book" / "_ext"))

import dostudy_book  # noqa: E402

_FAKE_INDEX = """<html><head>
    <link rel="icon" href="favicon.ico" sizes="16x16 32x32 48x48" />
    <link rel="apple-touch-icon" href="apple-touch-icon.png" />

    <link rel="preconnect" href="https://fonts.googleapis.com" />
    <link rel="preconnect" href="https://fonts.gstatic.com" crossorigin />
    <link
      href="https://fonts.googleapis.com/css2?family=Inter:wght@100;500&display=swap"
      rel="stylesheet"
    />
</head><body><script>
      delete WebAssembly.instantiateStreaming;
</script><script>
      if (window.location.hostname == "app.rerun.io") {
        const script = document.createElement("script");
        script.src = "https://example.invalid/script.js";
        document.body.appendChild(script);
      }
      const options = { enable_history: true, };
</script></body></html>"""


def test_patch_viewer_index_makes_it_offline():
    out = patch_viewer_index(_FAKE_INDEX)
    assert "https://" not in out
    assert "check_for_updates_on_startup: false" in out
    assert "window.fetch = function" in out
    assert 'href="favicon.ico"' in out


def test_patch_viewer_index_fails_loudly_on_a_changed_bundle():
    with pytest.raises(RecordingError, match="expected once"):
        patch_viewer_index(_FAKE_INDEX.replace("enable_history: true,", ""))


def test_viewer_files_are_those_the_book_extension_expects():
    # the staged viewer holds every file the Sphinx extension checks for
    assert set(dostudy_book.VIEWER_FILES) <= set(VIEWER_FILES)

#!/usr/bin/env python
"""Stage the Rerun web viewer bundled with the installed rerun-sdk for the book.

Copies index.html (made offline-clean), re_viewer.js, re_viewer_bg.wasm and favicon.ico
into ``book/_extra/rerun-viewer/`` (``html_extra_path`` of the book) with a VERSION file.
Skips the copy when the staged viewer already matches the installed rerun-sdk.

Usage::

    .venv/bin/python tools/stage_viewer.py [--dest DIR] [--force]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DEST = ROOT / "book" / "_extra" / "rerun-viewer"


def is_current(dest: Path) -> bool:
    """True when ``dest`` holds every viewer file and its VERSION equals the installed rerun-sdk."""
    from viewer import VIEWER_FILES  # tools/viewer.py (this script runs from tools/)

    version = dest / "VERSION"
    if not version.is_file() or any(not (dest / f).is_file() for f in VIEWER_FILES):
        return False
    return version.read_text().strip() == importlib.metadata.version("rerun-sdk")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--dest", type=Path, default=DEFAULT_DEST, help="target folder (default: %(default)s)")
    ap.add_argument("--force", action="store_true", help="copy even if the staged viewer is current")
    args = ap.parse_args(argv)
    if not args.force and is_current(args.dest):
        version = importlib.metadata.version("rerun-sdk")
        print(f"==> rerun viewer: already staged in {args.dest} (rerun-sdk {version})")
        return 0
    from viewer import stage_web_viewer

    t0 = time.perf_counter()
    out = stage_web_viewer(args.dest)
    size = sum(p.stat().st_size for p in out.iterdir()) / 2**20
    print(f"==> rerun viewer: staged {size:.1f} MiB in {out} ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

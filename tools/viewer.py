"""Stage the Rerun web viewer bundled in rerun-sdk for the static book (book tooling, not the package).

Copies ``index.html``, ``re_viewer.js``, ``re_viewer_bg.wasm`` and the icon from the installed
rerun-sdk and edits ``index.html`` so that it needs nothing from the internet (see
``tools/README.md``).  Used by ``tools/stage_viewer.py`` and the book extension.
"""

from __future__ import annotations

import math
import os
import re
import socket
import time
import urllib.error
import urllib.request
from pathlib import Path

from dostudy.errors import InvalidParameterError, OptionalDependencyError, RecordingError

try:
    import rerun as rr
except ImportError:  # pragma: no cover - exercised only without rerun-sdk
    rr = None

__all__ = ["VIEWER_FILES", "patch_viewer_index", "stage_web_viewer"]


def _require_rerun() -> None:
    if rr is None:
        raise OptionalDependencyError("staging the web viewer needs rerun-sdk: pip install rerun-sdk")


#: Files of the bundled web viewer that a static page needs (the wasm is about 43 MB).
VIEWER_FILES = ("index.html", "re_viewer.js", "re_viewer_bg.wasm", "favicon.ico")

# Edits that make the bundled index.html work offline: it links web fonts from a CDN,
# an icon that the bundle does not contain, and (on app.rerun.io only) an analytics
# script.  Each pattern must match exactly once, so a changed bundle fails loudly.
_VIEWER_PATCHES = (
    (
        "Google Fonts preconnect links",
        r'\s*<link rel="preconnect" href="https://fonts\.googleapis\.com" />'
        r'\s*<link rel="preconnect" href="https://fonts\.gstatic\.com" crossorigin />',
        "",
    ),
    (
        "Google Fonts stylesheet",
        r'\s*<link\s+href="https://fonts\.googleapis\.com/css2[^"]*"\s+rel="stylesheet"\s*/>',
        "",
    ),
    ("missing apple-touch-icon link", r'\s*<link rel="apple-touch-icon" href="apple-touch-icon\.png" />', ""),
    (
        "same-origin fetch guard",
        r"(delete WebAssembly\.instantiateStreaming;)",
        r"""\1

      // dostudy: the book is offline and the viewer only needs the server it came from,
      // so requests to other origins (usage analytics, update check) fail at once.
      (function () {
        const ownFetch = window.fetch.bind(window);
        window.fetch = function (input, init) {
          const target = new URL(input instanceof Request ? input.url : String(input), window.location.href);
          if (target.origin !== window.location.origin) {
            return Promise.reject(new TypeError("offline viewer: blocked request to " + target.origin));
          }
          return ownFetch(input, init);
        };
      })();""",
    ),
    (
        "update check option",
        r"(enable_history: true,)",
        r"\1\n          check_for_updates_on_startup: false,",
    ),
    (
        "app.rerun.io analytics snippet",
        r'if \(window\.location\.hostname == "app\.rerun\.io"\) \{.*?'
        r"document\.body\.appendChild\(script\);\s*\}",
        "/* analytics snippet of app.rerun.io removed by dostudy tools/viewer.py */",
    ),
)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _fetch(url: str, timeout: float) -> bytes:
    with urllib.request.urlopen(url, timeout=timeout) as resp:  # noqa: S310 - localhost only
        data = resp.read()
        expected = resp.headers.get("content-length")
    if expected is not None and int(expected) != len(data):
        raise RecordingError(f"short read of {url}: {len(data)} of {expected} bytes")
    return data


def patch_viewer_index(text: str) -> str:
    """Apply the offline edits to the bundled viewer's ``index.html`` (see ``_VIEWER_PATCHES``).

    Raises
    ------
    RecordingError
        If a pattern does not match exactly once (the bundle changed: review the edits).
    """
    for what, pattern, repl in _VIEWER_PATCHES:
        text, n = re.subn(pattern, repl, text, flags=re.DOTALL)
        if n != 1:
            raise RecordingError(
                f"the bundled viewer index.html matched the '{what}' edit {n} times (expected once): "
                "the rerun-sdk bundle changed; review tools/viewer.py _VIEWER_PATCHES"
            )
    leftover = re.findall(r'(?:src|href)="(https?://[^"]+)"', text)
    if leftover:
        raise RecordingError(f"the patched viewer index.html still loads remote resources: {leftover}")
    return text


def stage_web_viewer(dest, *, timeout_s: float = 60.0) -> Path:
    """Copy the web viewer bundled in the installed rerun-sdk into ``dest`` for static hosting.

    The SDK embeds the viewer in its native library and serves it over HTTP; this starts
    that server on a free localhost port (``rerun.serve_web_viewer``), downloads
    :data:`VIEWER_FILES`, makes ``index.html`` offline-clean (:func:`patch_viewer_index`)
    and writes ``VERSION`` with the SDK version (the viewer must match the SDK that wrote
    the recordings).  Open it as ``dest/index.html?url=<absolute .rrd url>``.

    Parameters
    ----------
    dest : str or Path
        Target folder, created if missing, e.g. ``book/_extra/rerun-viewer``.
    timeout_s : float, default 60
        Time limit [s] for the server to come up and for each download.

    Returns
    -------
    Path
        ``dest``.

    Raises
    ------
    RecordingError
        If the server does not answer in time or a file is missing or malformed.
    """
    _require_rerun()
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
        raise InvalidParameterError(f"timeout_s must be a positive number of seconds, got {timeout_s!r}")
    out = Path(dest)
    out.mkdir(parents=True, exist_ok=True)
    port = _free_port()
    rr.serve_web_viewer(web_port=port, open_browser=False)
    base = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            index = _fetch(base + "index.html", timeout_s)
            break
        except (urllib.error.URLError, ConnectionError, OSError) as exc:
            if time.monotonic() > deadline:
                raise RecordingError(f"the rerun web-viewer server on {base} did not answer: {exc}") from exc
            time.sleep(0.2)
    files = {"index.html": patch_viewer_index(index.decode("utf-8")).encode("utf-8")}
    for name in VIEWER_FILES[1:]:
        try:
            files[name] = _fetch(base + name, timeout_s)
        except urllib.error.URLError as exc:
            raise RecordingError(f"the bundled web viewer has no {name}: {exc}") from exc
    if files["re_viewer_bg.wasm"][:4] != b"\0asm":
        raise RecordingError("re_viewer_bg.wasm from the bundled viewer is not a WebAssembly module")
    for name, data in files.items():
        tmp = out / f".{name}.tmp"
        tmp.write_bytes(data)
        os.replace(tmp, out / name)
    (out / "VERSION").write_text(rr.__version__ + "\n")
    return out

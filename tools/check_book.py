#!/usr/bin/env python
"""Headless-Chromium check of the built book (``book/_build/html``).

Serves the HTML on 127.0.0.1 (a random free port), opens every content page in headless
Debian Chromium through Playwright (``executable_path=/usr/bin/chromium``; Playwright never
downloads a browser here) with a fresh profile, and checks:

1. no ``<script src>``, ``<link href>`` (stylesheet/preload), ``<img src>`` or ``<iframe src>``
   points off this machine, in any built HTML page and in the staged viewer's index.html;
   the browser blocks and reports every request that is not to 127.0.0.1;
2. MathJax typeset every math element (``mjx-container`` inside each ``.math`` element,
   no raw ``$$``, ``\\[`` or ``\\(`` left in them) *without an error*: a formula MathJax cannot
   render becomes an ``mjx-merror`` element with red text (e.g. "\\tag not allowed in split
   environment") and does not raise anywhere, so every ``mjx-merror`` is a problem;
2b. no text runs off its box: a ``pre`` (code cell, output) whose content is wider than the box
   (``scrollWidth > clientWidth``), or a table wider than its column that no scrolling
   container holds, is a problem (at the 1280 px viewport);
3. every ``<img>`` loaded (``naturalWidth > 0``);
4. every embedded recording (``figure.rerun-embed``) shows its still image
   ``<stem>.preview.png`` (loaded, not blank) and a button "Open the interactive viewer
   (≈N MB download)"; nothing of the viewer (``rerun-viewer/``) was requested before a click;
   clicking the button opens the viewer's iframe, which has an absolute ``?url=`` to its
   recording, the recording was fetched with HTTP 200 and its full size, the viewer started
   (``window._handle``), did not panic, and, after a real wait, its screenshot is not the
   loading screen (enough coloured plot pixels); screenshots go to ``book/_build/screenshots/``;
5. every page with an embedded recording, opened from disk (``file://``), keeps the still
   image, opens no viewer, disables the button and says that a local HTTP server is needed.

Usage::

    .venv/bin/python tools/check_book.py [--html DIR] [--out DIR] [--timeout S] [--chromium PATH]

Exit status 0 when every check passes, 1 otherwise (2 on a set-up problem).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import html.parser
import http.server
import io
import re
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import parse_qs, unquote, urlparse

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_HTML = ROOT / "book" / "_build" / "html"
DEFAULT_CHROMIUM = "/usr/bin/chromium"
#: Chromium flags for a headless, offline, reproducible run.
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--enable-unsafe-swiftshader",
)
#: Pages that Sphinx generates and that hold no content to check.
SKIP_PAGES = {"genindex.html", "search.html", "py-modindex.html"}
#: Minimum share of strongly coloured pixels in a viewer screenshot (plot lines); the
#: loading screen is grey text on a dark background and has none.
MIN_COLOURED_FRACTION = 2e-4
#: Minimum share of pixels of a still image that differ from its background (lines, text).
MIN_INK_FRACTION = 0.01
#: The label of the button that loads a viewer (book/_ext/dostudy_book.py open_button_text).
OPEN_BUTTON = re.compile(r"^Open the interactive viewer \((≈\d+|<1) MB download\)$")
#: The still image of recording <stem>.rrd (book/_ext/dostudy_book.py PREVIEW_SUFFIX).
PREVIEW_SUFFIX = ".preview.png"


# ---------------------------------------------------------------------------
# Static checks (no browser)
# ---------------------------------------------------------------------------


class _RemoteRefs(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.remote: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        url = None
        if tag in ("script", "img", "iframe", "source", "video", "audio", "embed"):
            url = a.get("src")
        elif tag == "link" and (a.get("rel") or "").lower() not in ("canonical", "alternate"):
            url = a.get("href")
        if url and urlparse(url).scheme in ("http", "https") or (url or "").startswith("//"):
            self.remote.append(f"<{tag}> {url}")


def remote_references(html_text: str) -> list[str]:
    """``<script>/<link>/<img>/<iframe>`` references of a page that load from another host."""
    p = _RemoteRefs()
    p.feed(html_text)
    return p.remote


_VOID_TAGS = frozenset(
    ("area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr")
)


class _Figures(html.parser.HTMLParser):
    """Images in notebook outputs (``div.cell_output``) and whether a ``<figure>`` captions them."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[tuple[str, bool]] = []  # (tag, is a cell output)
        self.figures: list[dict] = []  # open <figure>s: their images and whether a caption was seen
        self.uncaptioned: list[str] = []
        self.n_images = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            if any(out for _, out in self.stack):
                self.n_images += 1
                src = (a.get("src") or "")[:60]
                if self.figures:
                    self.figures[-1]["imgs"].append(src)
                else:
                    self.uncaptioned.append(src)
            return
        if tag == "figure":
            self.figures.append({"imgs": [], "caption": False})
        elif tag == "figcaption" and self.figures:
            self.figures[-1]["caption"] = True
        if tag not in _VOID_TAGS:
            self.stack.append((tag, "cell_output" in (a.get("class") or "").split()))

    def handle_endtag(self, tag):
        if tag in _VOID_TAGS:
            return
        while self.stack:  # close up to the matching tag (Sphinx's HTML is well formed)
            t, _ = self.stack.pop()
            if t == tag:
                break
        if tag == "figure" and self.figures:
            f = self.figures.pop()
            if not f["caption"]:
                self.uncaptioned += f["imgs"]


def uncaptioned_figures(html_text: str) -> tuple[int, list[str]]:
    """``(images in notebook outputs, the sources of those without a figure caption)``."""
    p = _Figures()
    p.feed(html_text)
    return p.n_images, p.uncaptioned


def static_check(html_dir: Path) -> list[str]:
    """Problems found without a browser: remote assets in any built page or the viewer, and
    notebook figures without a caption (a MyST figure: ``mystnb.figure`` cell metadata)."""
    problems = []
    for page in sorted(html_dir.rglob("*.html")):
        if "_static" in page.parts:
            continue
        text = page.read_text(errors="replace")
        refs = remote_references(text)
        problems += [f"{page.relative_to(html_dir)}: loads a remote resource {r}" for r in refs]
        _, bare = uncaptioned_figures(text)
        if bare:
            problems.append(
                f"{page.relative_to(html_dir)}: {len(bare)} notebook figure(s) without a caption "
                f"(add mystnb.figure caption metadata to the cell): {bare[:3]}"
            )
    return problems


_REDIRECT = re.compile(r"\s*<meta http-equiv=\"Refresh\"", re.IGNORECASE)


def content_pages(html_dir: Path) -> list[Path]:
    """Built pages to open: every ``*.html`` except Sphinx's index/search pages and the viewer."""
    pages = []
    for page in sorted(html_dir.rglob("*.html")):
        rel = page.relative_to(html_dir)
        if rel.parts[0] in ("_static", "_sources", "rerun-viewer", "_images") or rel.name in SKIP_PAGES:
            continue
        if _REDIRECT.match(page.read_text(errors="replace")):
            continue  # jupyter-book's index.html only redirects to the root page
        pages.append(page)
    return pages


# ---------------------------------------------------------------------------
# Local server
# ---------------------------------------------------------------------------


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".rrd": "application/octet-stream",
        ".js": "text/javascript",
    }

    def log_message(self, format, *args):  # noqa: A002 - signature of the base class
        pass


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        if isinstance(sys.exc_info()[1], ConnectionError):
            return  # the browser closed a connection early (e.g. the page moved on)
        super().handle_error(request, client_address)


@contextlib.contextmanager
def serve(directory: Path):
    """Serve ``directory`` on ``http://127.0.0.1:<free port>/`` for the duration of the block."""
    handler = functools.partial(_QuietHandler, directory=str(directory))
    server = _Server(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


# ---------------------------------------------------------------------------
# Screenshot analysis
# ---------------------------------------------------------------------------


def coloured_fraction(png_bytes: bytes) -> float:
    """Share of pixels whose HSV saturation and value both exceed 0.35 (plot lines, not text)."""
    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png_bytes)).convert("RGB"), dtype=float) / 255.0
    mx, mn = img.max(axis=2), img.min(axis=2)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-9), 0.0)
    return float(np.mean((sat > 0.35) & (mx > 0.35)))


def ink_fraction(png_bytes: bytes) -> float:
    """Share of pixels that differ from the image's most common colour (its background) by > 40/255."""
    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png_bytes)).convert("RGB"), dtype=np.int16)
    flat = img.reshape(-1, 3)
    colours, counts = np.unique(flat, axis=0, return_counts=True)
    background = colours[np.argmax(counts)]
    return float(np.mean(np.abs(flat - background).max(axis=1) > 40))


# ---------------------------------------------------------------------------
# Browser checks
# ---------------------------------------------------------------------------


@dataclass
class PageReport:
    page: str
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


_MATH_JS = """() => {
  const maths = Array.from(document.querySelectorAll('div.math, span.math'));
  const untypeset = maths.filter(m => !m.querySelector('mjx-container')).length;
  const raw = maths.filter(m => {
    const t = Array.from(m.childNodes).filter(n => n.nodeType === 3).map(n => n.textContent).join('');
    return t.includes('$$') || t.includes('\\\\[') || t.includes('\\\\(');
  }).length;
  const errs = Array.from(document.querySelectorAll('mjx-merror'));
  return {n: maths.length, untypeset: untypeset, raw: raw,
          containers: document.querySelectorAll('mjx-container').length,
          errors: errs.map(e => (e.getAttribute('data-mjx-error') || e.textContent || '').slice(0, 120))};
}"""

_OVERFLOW_JS = """() => {
  const out = [];
  const scrolls = el => {
    for (let a = el.parentElement; a; a = a.parentElement) {
      const ox = getComputedStyle(a).overflowX;
      if ((ox === 'auto' || ox === 'scroll') && a.clientWidth < el.scrollWidth + 1) return true;
      if (a.tagName === 'MAIN' || a.tagName === 'BODY') return false;
    }
    return false;
  };
  for (const p of document.querySelectorAll('pre')) {
    if (p.offsetParent === null) continue;  // hidden (e.g. collapsed)
    if (p.scrollWidth > p.clientWidth + 1)
      out.push('pre: ' + p.textContent.trim().split('\\n')[0].slice(0, 60));
  }
  for (const m of document.querySelectorAll('mjx-container[display="true"]')) {
    if (m.offsetParent === null || !m.firstElementChild) continue;
    const box = m.parentElement.getBoundingClientRect();
    const r = m.firstElementChild.getBoundingClientRect();
    // overflow to the left is never reachable, even in a scrolling box (a centred formula
    // wider than its column loses its beginning); to the right it is, if the box scrolls
    if (r.left < box.left - 1 || (r.right > box.right + 1 && !scrolls(m.firstElementChild)))
      out.push('display math: ' + (m.getAttribute('aria-label') || m.textContent).slice(0, 60));
  }
  for (const t of document.querySelectorAll('table')) {
    if (t.offsetParent === null) continue;
    const box = t.parentElement;
    const ox = getComputedStyle(t).overflowX;
    if ((ox === 'auto' || ox === 'scroll') && t.clientWidth <= box.clientWidth + 1) continue;
    if (t.scrollWidth > box.clientWidth + 1 && !scrolls(t))
      out.push('table: ' + t.textContent.trim().replace(/\\s+/g, ' ').slice(0, 60));
  }
  return out;
}"""

_IMG_JS = """() => Array.from(document.images).map(i => ({src: i.currentSrc || i.src,
  ok: i.complete && i.naturalWidth > 0}))"""


def _check_math(page, rep: PageReport, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        m = page.evaluate(_MATH_JS)
        if m["n"] == 0 or (m["untypeset"] == 0 and m["raw"] == 0) or time.monotonic() > deadline:
            break
        page.wait_for_timeout(250)
    if m["n"] and (m["untypeset"] or m["raw"]):
        rep.problems.append(
            f"MathJax: {m['untypeset']} of {m['n']} math elements not typeset, {m['raw']} raw"
        )
    if m.get("errors"):
        rep.problems.append(f"MathJax error in {len(m['errors'])} formula(s): {m['errors'][:3]}")
    elif m["n"] and not (m["untypeset"] or m["raw"]):
        rep.notes.append(f"math {m['n']} typeset ({m['containers']} mjx-container)")


def _check_overflow(page, rep: PageReport) -> None:
    over = page.evaluate(_OVERFLOW_JS)
    if over:
        rep.problems.append(f"text runs off its box in {len(over)} element(s): {over[:4]}")


def _check_images(page, rep: PageReport) -> None:
    for img in page.locator("img").all():
        with contextlib.suppress(Exception):
            img.scroll_into_view_if_needed(timeout=5000)
    page.wait_for_timeout(200)
    imgs = page.evaluate(_IMG_JS)
    bad = [i["src"] for i in imgs if not i["ok"]]
    if bad:
        rep.problems.append(f"{len(bad)} image(s) did not load: {bad}")
    elif imgs:
        rep.notes.append(f"images {len(imgs)} loaded")


_EMBEDS_JS = """() => Array.from(document.querySelectorAll('figure.rerun-embed')).map(f => {
  const img = f.querySelector('img.rerun-preview');
  const b = f.querySelector('button.rerun-open');
  const fr = f.querySelector('iframe');
  const warn = f.querySelector('.rerun-file-warning');
  return {name: f.getAttribute('data-recording-name') || '',
          img: img ? {src: img.currentSrc || img.src, ok: img.complete && img.naturalWidth > 0} : null,
          button: b ? {text: b.textContent.trim(), disabled: b.disabled} : null,
          iframe: fr ? (fr.getAttribute('src') || '') : null,
          warning: warn ? warn.textContent : null};
})"""


def _local_file(html_dir: Path, base: str, url: str) -> Path | None:
    """The built file a url of the local server (or a file:// url) stands for."""
    if url.startswith("file://"):
        return Path(unquote(urlparse(url).path))
    if base and url.startswith(base):
        return html_dir / unquote(urlparse(url).path).lstrip("/")
    return None


def _check_preview(rep: PageReport, tag: str, info: dict, html_dir: Path, base: str) -> None:
    img = info["img"]
    if img is None:
        rep.problems.append(f"{tag}: no still image (img.rerun-preview) of the recording")
        return
    want = Path(info["name"]).stem + PREVIEW_SUFFIX
    if Path(urlparse(img["src"]).path).name != want:
        rep.problems.append(f"{tag}: the still image is {img['src']!r}, not the recording's {want}")
    if not img["ok"]:
        rep.problems.append(f"{tag}: the still image {img['src']} did not load")
        return
    f = _local_file(html_dir, base, img["src"])
    if f is None or not f.is_file():
        rep.problems.append(f"{tag}: the still image {img['src']} is not a file of the book")
        return
    ink = ink_fraction(f.read_bytes())
    if ink < MIN_INK_FRACTION:
        rep.problems.append(f"{tag}: the still image {f.name} is blank (ink fraction {ink:.1e})")


def _check_embeds(
    page, rep: PageReport, base: str, html_dir: Path, shots: Path, responses: dict, requests: list,
    timeout_s: float,
) -> None:
    """Check 4 of the module docstring on every ``figure.rerun-embed`` of the page."""
    early = sorted({u for u in requests if u.startswith(base + "rerun-viewer/")})
    if early:
        rep.problems.append(f"the viewer was downloaded before any click: {early[:3]}")
    figures = page.locator("figure.rerun-embed")
    infos = page.evaluate(_EMBEDS_JS)
    for k, info in enumerate(infos):
        tag = f"viewer {info['name'] or k}"
        fig = figures.nth(k)
        with contextlib.suppress(Exception):
            fig.scroll_into_view_if_needed(timeout=10000)
        _check_preview(rep, tag, info, html_dir, base)
        if info["iframe"]:
            rep.problems.append(f"{tag}: the viewer is loaded without a click: {info['iframe'][:80]!r}")
        elif info["button"] is None:
            rep.problems.append(f"{tag}: no button to open the viewer (button.rerun-open)")
            continue
        if info["button"] is not None:
            if not OPEN_BUTTON.match(info["button"]["text"]):
                rep.problems.append(
                    f"{tag}: the button says {info['button']['text']!r}, "
                    "not 'Open the interactive viewer (≈N MB download)'"
                )
            fig.locator("button.rerun-open").click(timeout=10000)
        frame_el = fig.locator("iframe.rerun-viewer")
        try:
            frame_el.wait_for(state="attached", timeout=min(10.0, timeout_s) * 1000)
        except Exception:  # playwright TimeoutError
            rep.problems.append(f"{tag}: clicking the button did not open the viewer")
            continue
        _check_iframe(page, rep, frame_el, tag, base, html_dir, shots, responses, timeout_s)


def _check_iframe(
    page, rep: PageReport, el, tag: str, base: str, html_dir: Path, shots: Path, responses: dict,
    timeout_s: float,
) -> None:
    """The opened viewer: absolute url, the recording fetched whole, started, listed, painted."""
    el.scroll_into_view_if_needed(timeout=10000)
    src = el.get_attribute("src") or ""
    name = Path(el.get_attribute("data-recording") or "unknown").name
    urls = parse_qs(urlparse(src).query).get("url", [])
    if not src.startswith(base) or len(urls) != 1 or not urls[0].startswith(base):
        rep.problems.append(f"{tag}: iframe src/url not absolute on this server: {src!r}")
        return
    rec_file = html_dir / urlparse(urls[0]).path.lstrip("/")
    frame = el.element_handle().content_frame()
    if frame is None:
        rep.problems.append(f"{tag}: iframe has no frame")
        return
    try:
        frame.wait_for_function("() => window._handle !== undefined", timeout=timeout_s * 1000)
    except Exception as exc:  # playwright TimeoutError
        rep.problems.append(f"{tag}: viewer did not start within {timeout_s:.0f} s ({type(exc).__name__})")
        return
    deadline = time.monotonic() + timeout_s
    while urls[0] not in responses and time.monotonic() < deadline:
        page.wait_for_timeout(250)
    status, size = responses.get(urls[0], (None, None))
    if status != 200:
        rep.problems.append(f"{tag}: recording {urls[0]} fetched with status {status}")
        return
    if rec_file.is_file() and size is not None and size != rec_file.stat().st_size:
        rep.problems.append(f"{tag}: fetched {size} bytes of {rec_file.stat().st_size}")
    expected = _recording_identity(rec_file)
    if expected is None:
        rep.problems.append(f"{tag}: {rec_file} is not a readable recording")
        return
    state_js = "() => new TextDecoder('latin1').decode(window._handle.viewer_state())"
    loaded = False
    while time.monotonic() < deadline:
        with contextlib.suppress(Exception):
            if expected in frame.evaluate(state_js):
                loaded = True
                break
        page.wait_for_timeout(500)
    if not loaded:
        rep.problems.append(f"{tag}: the viewer never listed recording {expected!r}")
        return
    # Real wait for the wasm viewer to ingest the data and paint; then look at it.
    frac, png = 0.0, b""
    for _ in range(int(timeout_s / 2) + 1):
        page.wait_for_timeout(2000)
        png = el.screenshot(timeout=30000)
        frac = coloured_fraction(png)
        if frac >= MIN_COLOURED_FRACTION:
            break
    shot = shots / f"{Path(rep.page).stem}__{Path(name).stem}.png"
    shot.write_bytes(png)
    if frame.evaluate("() => window._handle.has_panicked()"):
        msg = frame.evaluate("() => window._handle.panic_message()")
        rep.problems.append(f"{tag}: viewer panicked: {msg}")
    elif frac < MIN_COLOURED_FRACTION:
        rep.problems.append(
            f"{tag}: screenshot looks like the loading/empty screen "
            f"(coloured fraction {frac:.1e}); see {shot}"
        )
    else:
        rep.notes.append(f"{tag} opened on click, loaded {expected} and rendered (coloured fraction "
                         f"{frac:.3f}, {shot.name})")


def file_protocol_check(ctx, page_path: Path, html_dir: Path) -> PageReport:
    """Check 5: the page opened from disk keeps its still images and says that it needs a server."""
    rel = page_path.relative_to(html_dir).as_posix()
    rep = PageReport(f"{rel} (file://)")
    page = ctx.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(page_path.resolve().as_uri(), wait_until="load", timeout=60000)
        for img in page.locator("figure.rerun-embed img.rerun-preview").all():
            with contextlib.suppress(Exception):
                img.scroll_into_view_if_needed(timeout=5000)
        page.wait_for_timeout(300)
        infos = page.evaluate(_EMBEDS_JS)
    finally:
        page.close()
    for k, info in enumerate(infos):
        tag = f"viewer {info['name'] or k}"
        _check_preview(rep, tag, info, html_dir, "")
        if info["iframe"] is not None:
            rep.problems.append(f"{tag}: from disk a viewer iframe is on the page (it cannot load there)")
        if info["button"] is not None and not info["button"]["disabled"]:
            rep.problems.append(f"{tag}: from disk the button to open the viewer is not disabled")
        if not info["warning"] or "http.server" not in info["warning"]:
            rep.problems.append(f"{tag}: from disk nothing says that the viewer needs a local HTTP server")
    if errors:
        rep.problems.append(f"JavaScript errors on the page: {errors}")
    if infos and not rep.problems:
        rep.notes.append(f"{len(infos)} still image(s) kept and the local-server note shown")
    return rep


def _recording_identity(rec_file: Path) -> str | None:
    """``Recording:<application_id>:<recording_id>`` as the viewer names a loaded recording."""
    from dostudy.errors import RecordingError
    from dostudy.io.recording import read_recording

    try:
        c = read_recording(rec_file)
    except RecordingError:
        return None
    return f"Recording:{c.application_id}:{c.recording_id}"


def _check_page(ctx, base: str, rel: str, html_dir: Path, shots: Path, blocked: list, timeout_s: float):
    """Open one page in a new tab and run every check on it; returns its PageReport."""
    rep = PageReport(rel)
    t_page = time.perf_counter()
    page = ctx.new_page()
    responses: dict[str, tuple[int, int | None]] = {}
    requests: list[str] = []
    errors: list[str] = []
    page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
    page.on("request", lambda r, requests=requests: requests.append(r.url))

    def on_response(resp, responses=responses):
        with contextlib.suppress(Exception):
            responses[resp.url] = (
                resp.status,
                len(resp.body()) if resp.url.endswith(".rrd") else None,
            )

    page.on("response", on_response)
    n_blocked = len(blocked)
    try:
        page.goto(base + rel, wait_until="load", timeout=timeout_s * 1000)
        _check_math(page, rep, timeout_s)
        _check_overflow(page, rep)
        _check_images(page, rep)
        _check_embeds(page, rep, base, html_dir, shots, responses, requests, timeout_s)
        page.evaluate("() => window.scrollTo(0, 0)")
        page.screenshot(path=str(shots / f"{Path(rel).stem}.png"), full_page=True)
    finally:
        page.close()
    if errors:
        rep.problems.append(f"JavaScript errors on the page: {errors}")
    if len(blocked) > n_blocked:
        rep.problems.append(f"requests off this machine (blocked): {blocked[n_blocked:]}")
    rep.notes.append(f"{time.perf_counter() - t_page:.1f} s")
    return rep


def browser_check(html_dir: Path, shots: Path, chromium: str, timeout_s: float) -> list[PageReport]:
    """Open every content page in headless Chromium and run the checks of the module docstring."""
    from playwright.sync_api import sync_playwright

    shots.mkdir(parents=True, exist_ok=True)
    reports = []
    with serve(html_dir) as base, sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
        ctx = pw.chromium.launch_persistent_context(
            profile,
            executable_path=chromium,
            headless=True,
            args=list(CHROMIUM_FLAGS),
            viewport={"width": 1280, "height": 900},
            service_workers="block",
        )
        blocked: list[str] = []

        def route(r):
            if r.request.url.startswith((base, "data:", "blob:", "about:", "file:")):
                r.continue_()
            else:
                blocked.append(r.request.url)
                r.abort()

        ctx.route("**/*", route)
        try:
            for page_path in content_pages(html_dir):
                rel = page_path.relative_to(html_dir).as_posix()
                # A browser-level timeout (e.g. an element that never becomes "stable" while the
                # wasm viewer lays out on a loaded machine) is retried once on a fresh page; a
                # second failure is reported as a failed page, not as a crash of the whole check.
                for attempt in (1, 2):
                    try:
                        rep = _check_page(ctx, base, rel, html_dir, shots, blocked, timeout_s)
                        break
                    except Exception as exc:  # playwright Error / TimeoutError
                        rep = PageReport(rel)
                        rep.problems.append(
                            f"browser error on attempt {attempt}: {type(exc).__name__}: {exc}".splitlines()[0]
                        )
                reports.append(rep)
            for page_path in content_pages(html_dir):
                if 'class="rerun-embed"' in page_path.read_text(errors="replace"):
                    try:
                        reports.append(file_protocol_check(ctx, page_path, html_dir))
                    except Exception as exc:  # playwright Error / TimeoutError
                        rep = PageReport(f"{page_path.relative_to(html_dir).as_posix()} (file://)")
                        rep.problems.append(f"browser error: {type(exc).__name__}: {exc}".splitlines()[0])
                        reports.append(rep)
        finally:
            ctx.close()
    return reports


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Headless-Chromium check of the built book.")
    ap.add_argument("--html", type=Path, default=DEFAULT_HTML, help="built HTML (default: %(default)s)")
    ap.add_argument(
        "--out", type=Path, default=None, help="screenshots folder (default: <html>/../screenshots)"
    )
    ap.add_argument(
        "--timeout", type=float, default=90.0, help="per-wait time limit [s] (default %(default)s)"
    )
    ap.add_argument("--chromium", default=DEFAULT_CHROMIUM, help="browser binary (default %(default)s)")
    args = ap.parse_args(argv)
    html_dir = args.html.resolve()
    if not (html_dir / "index.html").is_file():
        print(f"error: {html_dir}/index.html not found: build the book first (make book)", file=sys.stderr)
        return 2
    if not Path(args.chromium).is_file():
        print(f"error: no browser at {args.chromium}: apt-get install -y chromium", file=sys.stderr)
        return 2
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        print(
            "error: the Python package playwright is missing: .venv/bin/pip install playwright==1.65.2 "
            "(it drives /usr/bin/chromium; it needs no browser download)",
            file=sys.stderr,
        )
        return 2
    shots = args.out or html_dir.parent / "screenshots"
    t0 = time.perf_counter()
    problems = static_check(html_dir)
    for p in problems:
        print(f"FAIL static: {p}")
    reports = browser_check(html_dir, shots, args.chromium, args.timeout)
    n_fail = len(problems)
    for rep in reports:
        status = "FAIL" if rep.problems else "ok"
        print(
            f"{status:4s} {rep.page}: "
            + "; ".join(rep.problems or rep.notes or ["no math, images or viewers"])
        )
        n_fail += len(rep.problems)
    print(
        f"==> book check: {len(reports)} page(s), {n_fail} problem(s), screenshots in {shots} "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main())

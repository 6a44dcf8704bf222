"""Checks the built documentation site as a reader would see it.

    python scripts/check_site.py SITE_DIR PAGE [PAGE ...] [--screenshots DIR]

Two checks, and the exit status is 1 when either finds a problem:

* Every HTML page under SITE_DIR (not only the PAGEs): each relative ``href`` / ``src`` must
  name a file of the tree, and each ``#anchor`` an ``id`` (or ``<a name>``) of its target page;
  and no page's text may show reStructuredText markup left unrendered (a double backquote or
  a ``:role:`` outside code, as a malformed docstring leaves it).
* Each PAGE (a path relative to SITE_DIR), served over http://127.0.0.1 by Python's
  http.server (the theme's scripts fail on file:// URLs) and opened in headless Chromium,
  driven through its DevTools protocol on a pipe (``--remote-debugging-pipe``: no port, no
  websocket client): a JavaScript exception or ``console.error``, a failed or >= 400
  request, an image that did not decode, a request to any other host (the site must be
  self-contained; other hosts are unresolvable for the browser), or a main article with no
  text is a problem. Its screenshot is saved in DIR (default: none).

CHROMIUM names the browser (default /usr/bin/chromium).
"""

from __future__ import annotations

import argparse
import base64
import functools
import html.parser
import http.server
import json
import os
import re
import select
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
from pathlib import Path
from typing import Any, Iterator

# The attributes that name another resource of the tree.
LINK_ATTRS = {("a", "href"), ("link", "href"), ("img", "src"), ("script", "src"),
              ("iframe", "src"), ("source", "src"), ("video", "src"), ("audio", "src")}
# The element whose text is what the page says (pydata-sphinx-theme's article, else <main>,
# else the body): navigation text alone does not make a page that renders.
MAIN_TEXT_JS = """(() => {
  const el = document.querySelector('article') || document.querySelector('main')
    || document.body;
  return el ? el.innerText.trim().length : 0;
})()"""
BROKEN_IMAGES_JS = """Array.from(document.images)
  .filter(i => i.complete && i.naturalWidth === 0).map(i => i.currentSrc || i.src)"""
# How long a page may take to load, and how long the network must stay quiet after the load
# event before the page counts as settled (late scripts, images, fonts).
LOAD_TIMEOUT_S = 30.0
QUIET_S = 0.5


# --- static check: every relative link and anchor of every page resolves ---------------------


# Text that only unrendered reStructuredText leaves on a page.
UNRENDERED = re.compile(r"``|:(?:func|class|meth|mod|data|attr|obj|doc|ref):`")
# Elements whose text is code, not prose.
CODE_TAGS = {"script", "style", "pre", "code", "kbd", "samp", "textarea"}


class _Refs(html.parser.HTMLParser):
    """The resources a page names, the anchors it defines and its prose text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.refs: list[str] = []
        self.ids: set[str] = set()
        self.text: list[str] = []
        self._code_depth = 0

    def handle_endtag(self, tag: str) -> None:
        if tag in CODE_TAGS and self._code_depth:
            self._code_depth -= 1

    def handle_data(self, data: str) -> None:
        if not self._code_depth:
            self.text.append(data)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in CODE_TAGS:
            self._code_depth += 1
        for name, value in attrs:
            if value is None:
                continue
            if name == "id" or (tag == "a" and name == "name"):
                self.ids.add(value)
            elif (tag, name) in LINK_ATTRS:
                self.refs.append(value)


@functools.lru_cache(maxsize=None)
def _parse(path: Path) -> _Refs:
    parser = _Refs()
    parser.feed(path.read_text(encoding="utf-8", errors="replace"))
    return parser


def _is_external(ref: str) -> bool:
    """A URL with a scheme (http:, mailto:, data:, javascript:, …) or a network path (//)."""
    return ref.startswith("//") or bool(urllib.parse.urlsplit(ref).scheme)


def _under(rel: str, dirs: tuple[str, ...]) -> bool:
    return any(rel.startswith(d.rstrip("/") + "/") for d in dirs)


def pages(root: Path) -> list[Path]:
    """The site's HTML pages (not the theme's templates under _static/)."""
    return [p for p in sorted(root.rglob("*.html"))
            if not _under(p.relative_to(root).as_posix(), ("_static",))]


def broken_links(root: Path, foreign: tuple[str, ...] = ()) -> list[tuple[str, str, str]]:
    """(page, reference, reason) for every relative reference of every HTML page under `root`
    that does not resolve: no such file, or no element with that anchor's id. Pages under a
    `foreign` directory (another tool's tree, such as rustdoc's, whose anchors its scripts
    make) have their files checked, not their anchors."""
    root = root.resolve()
    bad = []
    for page in pages(root):
        rel = page.relative_to(root).as_posix()
        for ref in _parse(page).refs:
            if not ref or _is_external(ref):
                continue
            parts = urllib.parse.urlsplit(ref)
            path = urllib.parse.unquote(parts.path)
            target = (page.parent / path).resolve() if path else page
            if path.endswith("/") or target.is_dir():
                target = target / "index.html"
            if not target.is_relative_to(root):
                bad.append((rel, ref, "points outside the site"))
            elif not target.is_file():
                bad.append((rel, ref, "no such file"))
            elif (parts.fragment and target.suffix == ".html"
                  and not _under(target.relative_to(root).as_posix(), foreign)):
                # The browser matches the fragment as written, then percent-decoded.
                anchor = urllib.parse.unquote(parts.fragment)
                ids = _parse(target).ids
                if parts.fragment not in ids and anchor not in ids:
                    bad.append((rel, ref, f"no anchor #{anchor} in {target.relative_to(root)}"))
    return bad


def unrendered_markup(root: Path, foreign: tuple[str, ...] = ()) -> list[tuple[str, str]]:
    """(page, excerpt) for each piece of unrendered reStructuredText in the prose of a page
    under `root` (not in code; pages under a `foreign` directory are another tool's)."""
    root = root.resolve()
    bad = []
    for page in pages(root):
        rel = page.relative_to(root).as_posix()
        if _under(rel, foreign):
            continue
        text = "".join(_parse(page).text)
        for m in UNRENDERED.finditer(text):
            excerpt = " ".join(text[max(0, m.start() - 30):m.end() + 30].split())
            bad.append((rel, excerpt))
    return bad


# --- the browser: Chromium's DevTools protocol on a pipe -------------------------------------


class Browser:
    """Headless Chromium driven over ``--remote-debugging-pipe``: messages are JSON texts ended
    by a NUL byte, written to the browser's fd 3 and read from its fd 4."""

    def __init__(self, exe: str, size: tuple[int, int] = (1280, 900)) -> None:
        self._profile = tempfile.TemporaryDirectory(prefix="check-site-")
        to_r, self._to_w = os.pipe()
        self._from_r, from_w = os.pipe()

        def child_fds() -> None:
            # dup first: dup2 onto the same number would keep the pipe's close-on-exec flag.
            a, b = os.dup(to_r), os.dup(from_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._log = open(Path(self._profile.name) / "stderr.log", "wb")
        self._proc = subprocess.Popen(
            [exe, "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
             "--disable-dev-shm-usage", "--no-first-run", "--no-default-browser-check",
             "--disable-background-networking", "--disable-extensions",
             "--disable-component-update", "--mute-audio", "--hide-scrollbars",
             # Only the local server resolves: a page that needs the network fails here as
             # it would for a reader offline, whatever this machine's network.
             "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
             f"--window-size={size[0]},{size[1]}",
             f"--user-data-dir={self._profile.name}", "about:blank"],
            preexec_fn=child_fds, close_fds=False, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=self._log)
        os.close(to_r)
        os.close(from_w)
        self._buf = b""
        self._next_id = 0
        self._events: list[dict[str, Any]] = []

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout=5)
        except (OSError, RuntimeError):
            pass
        try:
            self._proc.wait(10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        os.close(self._to_w)
        os.close(self._from_r)
        self._log.close()
        self._profile.cleanup()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read(self, timeout: float) -> dict[str, Any] | None:
        """The next message, or None when none came within `timeout` seconds."""
        end = time.monotonic() + timeout
        while b"\0" not in self._buf:
            ready, _, _ = select.select([self._from_r], [], [], max(0.0, end - time.monotonic()))
            if not ready:
                return None
            chunk = os.read(self._from_r, 1 << 20)
            if not chunk:
                raise RuntimeError(f"chromium exited (status {self._proc.poll()})")
            self._buf += chunk
        msg, _, self._buf = self._buf.partition(b"\0")
        out: dict[str, Any] = json.loads(msg)
        return out

    def call(self, method: str, params: dict[str, Any] | None = None,
             session: str | None = None, timeout: float = LOAD_TIMEOUT_S) -> dict[str, Any]:
        """Sends a command and returns its result; the events that arrive meanwhile are kept
        for :meth:`events`."""
        self._next_id += 1
        msg: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_w, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + timeout
        while True:
            reply = self._read(max(0.0, end - time.monotonic()))
            if reply is None:
                raise RuntimeError(f"chromium did not answer {method} within {timeout} s")
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                result: dict[str, Any] = reply.get("result", {})
                return result
            self._events.append(reply)

    def events(self, timeout: float) -> Iterator[dict[str, Any]]:
        """The kept events, then those that arrive until none has come for `timeout` s."""
        while self._events:
            yield self._events.pop(0)
        while (msg := self._read(timeout)) is not None:
            yield msg

    def visit(self, url: str, screenshot: Path | None) -> list[str]:
        """Opens `url` in a new tab and returns the problems a reader would meet there."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget",
                            {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page", "Network"):
            self.call(f"{domain}.enable", session=session)
        origin = urllib.parse.urlsplit(url).netloc
        problems: list[str] = []
        pending: dict[str, str] = {}
        loaded = False
        self.call("Page.navigate", {"url": url}, session=session)
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        while time.monotonic() < deadline:
            # A round ends when no event has come for QUIET_S (or at the deadline).
            for ev in self.events(QUIET_S):
                if ev.get("sessionId") == session:
                    problems.extend(_problem(ev, origin, pending))
                    loaded = loaded or ev.get("method") == "Page.loadEventFired"
                if time.monotonic() >= deadline:
                    break
            if loaded and not pending:
                break
        else:
            problems.append(f"did not settle within {LOAD_TIMEOUT_S} s "
                            f"(loaded: {loaded}; pending: {sorted(pending.values())})")

        def evaluate(expr: str) -> Any:
            return self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True},
                             session=session)["result"].get("value")

        if not evaluate(MAIN_TEXT_JS):
            problems.append("renders no text")
        for src in evaluate(BROKEN_IMAGES_JS) or []:
            problems.append(f"image did not load: {src}")
        if screenshot is not None:
            shot = self.call("Page.captureScreenshot", {"format": "png"}, session=session)
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            screenshot.write_bytes(base64.b64decode(shot["data"]))
        # The events of the page's last moments (errors of the evaluation above included).
        for ev in self.events(0.0):
            if ev.get("sessionId") == session:
                problems.extend(_problem(ev, origin, pending))
        self.call("Target.closeTarget", {"targetId": target})
        return problems


def _problem(ev: dict[str, Any], origin: str, pending: dict[str, str]) -> list[str]:
    """The problems one DevTools event reports (and the bookkeeping of pending requests)."""
    method, p = ev.get("method"), ev.get("params", {})
    if method == "Runtime.exceptionThrown":
        d = p["exceptionDetails"]
        text = d.get("exception", {}).get("description") or d.get("text", "")
        return [f"JavaScript exception: {text.splitlines()[0] if text else '?'} "
                f"({d.get('url', '')}:{d.get('lineNumber', 0) + 1})"]
    if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
        args = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
        return [f"console.{p['type']}: {args}"]
    if method == "Log.entryAdded" and p["entry"].get("level") == "error":
        e = p["entry"]
        return [f"console error ({e.get('source')}): {e.get('text')} {e.get('url', '')}".rstrip()]
    if method == "Network.requestWillBeSent":
        req_url = p["request"]["url"]
        if urllib.parse.urlsplit(req_url).scheme in ("http", "https"):
            pending[p["requestId"]] = req_url
            if urllib.parse.urlsplit(req_url).netloc != origin:
                return [f"request to another host (the site must be self-contained): {req_url}"]
    elif method == "Network.responseReceived":
        status = p["response"].get("status", 0)
        if status >= 400:
            return [f"HTTP {status}: {p['response'].get('url')}"]
    elif method == "Network.loadingFinished":
        pending.pop(p["requestId"], None)
    elif method == "Network.loadingFailed":
        req_url = pending.pop(p["requestId"], "?")
        if not p.get("canceled"):
            return [f"request failed ({p.get('errorText')}): {req_url}"]
    return []


# --- serving the tree ------------------------------------------------------------------------


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass

    def send_error(self, code: int, message: str | None = None,
                   explain: str | None = None) -> None:
        # The browser asks for /favicon.ico on its own; a site without one is not broken for
        # a reader (the tab shows no icon), so that one request gets an empty answer.
        if code == 404 and urllib.parse.urlsplit(self.path).path == "/favicon.ico":
            self.send_response(204)
            self.end_headers()
            return
        super().send_error(code, message, explain)


class Server:
    """The site over http://127.0.0.1 on a free port, in a thread."""

    def __init__(self, root: Path) -> None:
        handler = functools.partial(_Quiet, directory=str(root))
        self._httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self._httpd.server_address[1]}/"
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)
        self._thread.start()

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *exc: object) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()


def check_pages(root: Path, pages: list[str], screenshots: Path | None,
                chromium: str) -> list[tuple[str, str]]:
    """(page, problem) for each problem a reader meets on `pages` (paths under `root`)."""
    bad = []
    with Server(root) as server, Browser(chromium) as browser:
        for page in pages:
            shot = screenshots / (page.replace("/", "__").removesuffix(".html") + ".png") \
                if screenshots else None
            for problem in browser.visit(server.url + page, shot):
                bad.append((page, problem))
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site", type=Path)
    ap.add_argument("pages", nargs="+", help="pages to open in the browser (relative paths)")
    ap.add_argument("--screenshots", type=Path)
    ap.add_argument("--foreign", action="append", default=[],
                    help="a directory of another tool's pages: their files checked, not anchors")
    args = ap.parse_args(argv)
    root = args.site.resolve()
    n_pages = len(pages(root))
    links = broken_links(root, tuple(args.foreign))
    for page, ref, reason in links:
        print(f"{page}: broken link {ref!r}: {reason}")
    markup = unrendered_markup(root, tuple(args.foreign))
    for page, excerpt in markup:
        print(f"{page}: unrendered markup: {excerpt!r}")
    missing = [p for p in args.pages if not (root / p).is_file()]
    for p in missing:
        print(f"{p}: no such page to open")
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    seen = check_pages(root, [p for p in args.pages if p not in missing], args.screenshots,
                       chromium)
    for page, problem in seen:
        print(f"{page}: {problem}")
    print(f"check_site: {n_pages} pages' links checked, {len(args.pages)} opened in Chromium; "
          f"{len(links) + len(markup) + len(missing) + len(seen)} problems")
    return 1 if links or markup or missing or seen else 0


if __name__ == "__main__":
    sys.exit(main())

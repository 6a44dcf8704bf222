"""scripts/check_site.py, the documentation site's reader check, finds what it is there to
find: on a tiny synthetic site, a broken link, a missing anchor, a missing image, a JavaScript
exception, a console error, a request to another host and a page with no text are each
reported, and so is reStructuredText left unrendered in a page's prose; a clean page is not."""

import importlib.util
import os
import pathlib
import struct
import zlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("check_site", ROOT / "scripts" / "check_site.py")
check_site = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_site)

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def _png():
    """A valid 1x1 PNG (so that only the missing image fails to decode)."""
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00\xff\x00\x00")) + chunk(b"IEND", b""))


PAGES = {
    # Every kind of good reference: a file, an anchor in it, a local anchor, a directory's
    # index, an image, an external URL (not followed), a data: URL.
    "index.html": '<html><body><article><h1 id="top">Title</h1>'
                  '<a href="sub/good.html#here">a</a> <a href="#top">b</a> <a href="sub/">c</a>'
                  '<img src="ok.png"> <a href="https://example.org/x.html">d</a>'
                  '<img src="data:image/gif;base64,R0lGODlhAQABAIAAAAAAAP///yH5BAEAAAAALAAAAAABAAEAAAIBRAA7">'
                  '</article></body></html>',
    "sub/index.html": "<html><body><p>the sub index</p></body></html>",
    "sub/good.html": '<html><body><p id="here">text</p><a href="../index.html#top">up</a>'
                     "</body></html>",
    "sub/links.html": '<html><body><p>text</p><a href="../missing.html">1</a>'
                      '<a href="../index.html#nowhere">2</a><a href="#nor-here">3</a>'
                      '<a href="../../outside.html">4</a></body></html>',
    "image.html": '<html><body><p>text</p><img src="img/none.png"></body></html>',
    "exception.html": "<html><body><p>text</p><script>notAFunction();</script></body></html>",
    "console.html": '<html><body><p>text</p><script>console.error("it broke")</script>'
                    "</body></html>",
    "remote.html": '<html><body><p>text</p><script src="https://cdn.example.org/x.js"></script>'
                   "</body></html>",
    "empty.html": "<html><body><nav>navigation only</nav><article>  </article></body></html>",
    # Unrendered reStructuredText in prose is reported; the same text as code is not.
    "markup.html": "<html><body><p>see ``eigenvalues()`` and :func:`evolve`</p>"
                   "<pre>``kept``</pre><code>:func:`kept`</code><script>'``'</script>"
                   "</body></html>",
}


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    root = tmp_path_factory.mktemp("site")
    for rel, text in PAGES.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text, encoding="utf-8")
    (root / "ok.png").write_bytes(_png())
    return root


def test_unrendered_markup_in_prose_is_found(site):
    found = check_site.unrendered_markup(site)
    # Both backquote pairs and the role, in the prose only (nothing of the code's "kept").
    assert [page for page, _ in found] == ["markup.html"] * 3
    assert all("kept" not in excerpt and "eigenvalues" in excerpt for _, excerpt in found)


def test_every_broken_reference_of_every_page_is_found(site):
    assert sorted(check_site.broken_links(site)) == [
        ("image.html", "img/none.png", "no such file"),
        ("sub/links.html", "#nor-here", "no anchor #nor-here in sub/links.html"),
        ("sub/links.html", "../../outside.html", "points outside the site"),
        ("sub/links.html", "../index.html#nowhere", "no anchor #nowhere in index.html"),
        ("sub/links.html", "../missing.html", "no such file"),
    ]


@pytest.fixture(scope="module")
def seen(site, tmp_path_factory):
    """What the browser reports on each page, by page (one browser for all of them)."""
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip(f"no Chromium at {CHROMIUM} (set CHROMIUM)")
    shots = tmp_path_factory.mktemp("shots")
    pages = ["index.html", "image.html", "exception.html", "console.html", "remote.html",
             "empty.html"]
    found = {p: [] for p in pages}
    for page, problem in check_site.check_pages(site, pages, shots, CHROMIUM):
        found[page].append(problem)
    found["shots"] = sorted(p.name for p in shots.iterdir())
    return found


def test_a_clean_page_has_no_problem_and_its_screenshot(seen):
    assert seen["index.html"] == []
    assert seen["shots"] == sorted(["index.png", "image.png", "exception.png", "console.png",
                                    "remote.png", "empty.png"])


def test_a_missing_image_is_reported(seen):
    assert any(p.startswith("image did not load: ") and p.endswith("/img/none.png")
               for p in seen["image.html"]), seen["image.html"]
    assert any(p.startswith("HTTP 404: ") for p in seen["image.html"]), seen["image.html"]


def test_a_javascript_exception_is_reported(seen):
    assert any(p.startswith("JavaScript exception: ReferenceError: notAFunction")
               for p in seen["exception.html"]), seen["exception.html"]


def test_a_console_error_is_reported(seen):
    assert "console.error: it broke" in seen["console.html"]


def test_a_request_to_another_host_is_reported(seen):
    assert any(p.startswith("request to another host") and "cdn.example.org" in p
               for p in seen["remote.html"]), seen["remote.html"]


def test_a_page_with_no_text_is_reported(seen):
    # Its navigation has text; its article has none.
    assert seen["empty.html"] == ["renders no text"]
    for page in ("image.html", "exception.html", "console.html", "remote.html"):
        assert "renders no text" not in seen[page]


def test_main_fails_on_a_broken_site_and_names_the_page(site, capsys):
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip(f"no Chromium at {CHROMIUM}")
    assert check_site.main([str(site), "index.html"]) == 1   # the static check still fails
    out = capsys.readouterr().out
    assert "sub/links.html: broken link '../missing.html': no such file" in out

"""Every relative link of README.md, ARCHITECTURE.md and docs/*.md resolves: the file exists
and, for a link with #anchor, the target has a heading with that anchor (GitHub's rule:
lower case, punctuation dropped, spaces to hyphens, repeats numbered -1, -2, …). Links
inside code (fenced blocks, `inline`) are not links; http(s) and mailto are not checked."""

import pathlib
import re
import unicodedata

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = sorted([ROOT / "README.md", ROOT / "ARCHITECTURE.md", *(ROOT / "docs").glob("*.md")])

LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.S | re.M)
INLINE_CODE = re.compile(r"(`+)(?:(?!\1).)+?\1", re.S)


def prose(text):
    """The text without fenced code blocks and inline code spans."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def slug(heading):
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"<[^>]+>", "", heading)              # inline HTML
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # links keep their text
    text = text.replace("`", "").strip().lower()
    kept = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LNM")
    return kept.replace(" ", "-")


def anchors(path):
    """The anchors of a Markdown file's headings (ATX headings outside code blocks)."""
    seen, out = {}, set()
    for line in FENCE.sub("", path.read_text(encoding="utf-8")).splitlines():
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def broken_links(page):
    """(target, reason) for every relative link of `page` that does not resolve."""
    bad = []
    for target in LINK.findall(prose(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):   # http:, https:, mailto:, …
            continue
        path_part, _, anchor = target.partition("#")
        dest = (page.parent / path_part).resolve() if path_part else page
        if not dest.exists():
            bad.append((target, "no such file"))
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append((target, f"no heading with anchor #{anchor} in {dest.name}"))
    return bad


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    assert broken_links(page) == []


def test_the_readme_links_the_maintainer_pages():
    targets = set(LINK.findall(prose((ROOT / "README.md").read_text(encoding="utf-8"))))
    for page in ("docs/contract.md", "ARCHITECTURE.md", "docs/performance.md", "docs/tried.md"):
        assert page in targets, f"README.md links {page}"


def test_the_checker_finds_broken_links(tmp_path):
    # The checker itself: a missing file, a missing anchor and a missing local anchor are
    # reported; a good file link, a good anchor, a URL and a link inside code are not.
    (tmp_path / "other.md").write_text("# A title: with `code`, punctuation!\n\n## Again\n"
                                       "## Again\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text(
        "# Here\n"
        "[ok](other.md) [ok](other.md#a-title-with-code-punctuation) [ok](other.md#again-1)\n"
        "[ok](#here) [url](https://example.org/x.md) `[code](missing.md)`\n"
        "```\n[fenced](missing-too.md)\n```\n"
        "[bad](missing.md) [bad](other.md#nowhere) [bad](#nowhere) ![bad](img/none.png)\n",
        encoding="utf-8")
    assert broken_links(page) == [
        ("missing.md", "no such file"),
        ("other.md#nowhere", "no heading with anchor #nowhere in other.md"),
        ("#nowhere", "no heading with anchor #nowhere in page.md"),
        ("img/none.png", "no such file"),
    ]


@pytest.mark.parametrize("page", sorted((ROOT / "docs").glob("*.md")), ids=lambda p: p.name)
def test_guide_links_stay_inside_docs(page):
    # The documentation site is built from docs/ alone (scripts/docs.sh): a link out of it
    # (../tests/…) would be a broken or downloaded file there. Name such files as code paths.
    docs = (ROOT / "docs").resolve()
    outside = []
    for target in LINK.findall(prose(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):
            continue
        path_part = target.partition("#")[0]
        if path_part and not (page.parent / path_part).resolve().is_relative_to(docs):
            outside.append(target)
    assert outside == []

"""Check the relative links of the repository's Markdown pages: every ``[text](target)`` whose
target is not a URL must name a file (or folder) of the checkout, and a ``#anchor`` on a Markdown
target (or on the page itself) must be one of that page's headings, slugged as GitHub and the
docs site (``toc`` with its default slugify) both do for these headings.

    python docs/check_links.py          # exit 1 and list the broken links, else print a count

The pages checked are ``PAGES`` (the README, the changelog, docs/ and the validation READMEs);
links inside fenced or indented code blocks and inline code are not links. A link to a page the
site's build generates (``GENERATED``: the spec reference, the registry, the API pages, which
docs/gen_reference.py writes at build time and the checkout does not hold) is a link to a page.
"""

import re
import sys
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", "CHANGELOG.md", "docs/**/*.md", "validation/**/README.md"]
# the pages of docs/ that the build generates (docs/gen_reference.py; a test keeps the two in step)
GENERATED = ["docs/reference/spec.md", "docs/reference/registry.md", "docs/api/taichi_dem.md", "docs/api/analysis.md"]

_FENCE = re.compile(r"^(\s*)(```|~~~)")
_INLINE_CODE = re.compile(r"(`+).+?\1")
_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")
_HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")


def pages(root: Path = ROOT) -> list[Path]:
    """The Markdown files whose links are checked, sorted."""
    found = {p for pattern in PAGES for p in root.glob(pattern) if p.is_file()}
    return sorted(found)


def prose_lines(text: str):
    """(line number, line) of the lines outside fenced and indented code blocks."""
    fence = None
    indented = False
    previous_blank = True
    for number, line in enumerate(text.splitlines(), 1):
        match = _FENCE.match(line)
        if fence is not None:
            if match and match.group(2) == fence:
                fence = None
            continue
        if match:
            fence = match.group(2)
            continue
        if indented and (not line.strip() or line.startswith("    ")):
            continue  # an indented code block goes on while its lines stay indented or blank
        indented = previous_blank and line.startswith("    ") and bool(line.strip())
        previous_blank = not line.strip()
        if indented:
            continue
        yield number, line


def links(text: str):
    """(line number, target) of every Markdown link and image in the prose of ``text``."""
    for number, line in prose_lines(text):
        for match in _LINK.finditer(_INLINE_CODE.sub("", line)):
            yield number, match.group(1)


def is_relative(target: str) -> bool:
    """A link into the checkout (not a URL, not an absolute path)."""
    return not (_SCHEME.match(target) or target.startswith("//") or target.startswith("/"))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to '-'."""
    text = re.sub(r"`([^`]*)`", r"\1", heading)
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"[*_]{1,3}([^*_]+)[*_]{1,3}", r"\1", text)
    text = unicodedata.normalize("NFKC", text).strip().lower()
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """The heading anchors of a Markdown file (repeated headings get -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    out = set()
    for _, line in prose_lines(path.read_text(encoding="utf-8")):
        match = _HEADING.match(line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        out.add(base if count == 0 else f"{base}-{count}")
    return out


def check(root: Path = ROOT) -> tuple[list[str], int]:
    """(the broken links as 'file:line: target (why)', the number of relative links checked)."""
    errors = []
    checked = 0
    for page in pages(root):
        for number, target in links(page.read_text(encoding="utf-8")):
            if not is_relative(target):
                continue
            checked += 1
            path_part, _, anchor = target.partition("#")
            where = f"{page.relative_to(root)}:{number}: {target}"
            resolved = (page.parent / path_part).resolve() if path_part else page
            if any(resolved == (root / g).resolve() for g in GENERATED):
                continue  # made by the build; its anchors are not checked here
            if not resolved.exists():
                errors.append(f"{where} (no such file)")
                continue
            try:
                resolved.relative_to(root)
            except ValueError:
                errors.append(f"{where} (outside the repository)")
                continue
            if anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
                errors.append(f"{where} (no heading with anchor #{anchor})")
    return errors, checked


def main() -> int:
    errors, checked = check()
    for error in errors:
        print(error)
    print(f"check_links: {checked} relative links in {len(pages())} pages, {len(errors)} broken")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

"""The code, the registry and the reference pages cite only files the repository holds: a
path into the checkout's own folders (docs/..., taichi_dem/..., benchmarks/..., ...) written in
a module, a spec or a reference page names a file that exists, and nothing cites the
development notes kept outside the repository. The changelog is history and the tests' own
examples are not citations: both are left out."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP = ("docs", "taichi_dem", "analysis", "benchmarks", "validation", "registry", "notebooks", "results", "tests")
CITED = re.compile(r"(?<![\w./<>-])((?:%s)/[\w./-]*\w\.(?:md|py|json|sh|ipynb))" % "|".join(TOP))
OUTSIDE = re.compile(r"\b(?:PHYSICS|DESIGN)\.md\b|\.\./shared/")
SCANNED = (".py", ".json", ".md", ".sh", ".toml", ".yml")


def tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [ROOT / f for f in out.splitlines()
            if f.endswith(SCANNED) and not f.startswith(("results/", "tests/")) and f != "CHANGELOG.md"]


def generated() -> set[str]:
    """The pages the site's build writes (docs/check_links.py's GENERATED)."""
    text = (ROOT / "docs" / "check_links.py").read_text()
    return set(re.findall(r'"(docs/[\w/.-]+\.md)"', text.split("GENERATED = ")[1].split("\n")[0]))


def exists(cited: str) -> bool:
    """A file of the checkout (registry/ is the package's), a page the build generates, or an
    example a user writes (ENTRY, NAME, my_...), which is not a citation."""
    return bool((ROOT / cited).exists() or (ROOT / "taichi_dem" / cited).exists() or cited in generated()
                or re.search(r"[A-Z]{3,}|/my_", cited))


def test_nothing_cites_the_notes_outside_the_repository():
    hits = [f"{p.relative_to(ROOT)}:{n}" for p in tracked() if p.is_file()
            for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1) if OUTSIDE.search(line)]
    assert not hits, "cites files outside the repository: " + ", ".join(hits)


def test_every_cited_file_of_the_checkout_exists():
    missing = sorted({f"{p.relative_to(ROOT)}: {m}" for p in tracked() if p.is_file()
                      for m in CITED.findall(p.read_text(errors="replace")) if not exists(m)})
    assert not missing, "cites files the repository does not hold:\n" + "\n".join(missing)


def test_the_scan_finds_a_missing_file():
    assert CITED.findall("see taichi_dem/drive.py and docs/MODEL.md") == ["taichi_dem/drive.py", "docs/MODEL.md"]
    assert not exists("taichi_dem/drive.py") and exists("docs/MODEL.md") and exists("docs/reference/spec.md")

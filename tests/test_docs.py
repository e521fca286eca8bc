"""The documentation site: the spec reference lists every field of registry/schema.json, the
registry page every entry, the Markdown pages' relative links resolve, and (where MkDocs and its
plugins are installed: the ``docs`` extra) ``mkdocs build --strict`` succeeds."""

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "registry" / "schema.json"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gen = _module("gen_reference")
check_links = _module("check_links")


def schema_paths(schema: dict) -> tuple[set[str], set[str]]:
    """(every property of the schema as a dotted path, followed through $ref and anyOf: [$ref, null];
    the paths that are nested models), written here apart from the generator so that the test checks it."""
    defs = schema["$defs"]
    out, sections = set(), set()

    def refs(node):
        for option in [node, *node.get("anyOf", []), *node.get("allOf", [])]:
            if "$ref" in option:
                yield defs[option["$ref"].split("/")[-1]]

    def walk(node, prefix):
        for name, child in node.get("properties", {}).items():
            out.add(prefix + name)
            for model in refs(child):
                sections.add(prefix + name)
                walk(model, prefix + name + ".")

    walk(schema, "")
    return out, sections


def test_spec_reference_lists_every_schema_field():
    schema = json.loads(SCHEMA.read_text())
    page = gen.spec_reference(schema)
    rows = set(re.findall(r"^\| `([^`]+)` \|", page, re.M))
    expected, sections = schema_paths(schema)
    assert len(expected) > 70
    assert not expected - rows, f"fields of registry/schema.json missing from the spec reference: {expected - rows}"
    assert not rows - expected, f"spec reference rows that are no schema field: {rows - expected}"
    headings = set(re.findall(r"^#+ `([^`]+)`$", page, re.M))
    assert {"particles", "friction", "friction.particle_particle", "vibration", "output"} <= sections
    assert sections == headings, f"nested sections without their own heading: {sections - headings}"


def test_spec_reference_units_defaults_constraints():
    page = gen.spec_reference(json.loads(SCHEMA.read_text()))
    row = {m.group(1): m.group(0) for m in re.finditer(r"^\| `([^`]+)` \|.*$", page, re.M)}
    assert "| m |" in row["particles.diameter"] and "required" in row["particles.diameter"]
    assert "> 0" in row["particles.diameter"]
    assert "`9.81`" in row["gravity"] and "m/s^2" in row["gravity"]
    assert '`"viscoelastic"`, `"constant_restitution"`' in row["contact.damping"]
    assert "dimensionless" in row["friction.particle_particle.sliding"]


def test_registry_page_lists_every_entry():
    page = gen.registry_page()
    entries = gen.registry_entries()
    assert len(entries) > 10
    for path in entries:
        data = json.loads(path.read_text())
        assert f"`{data['name']}`" in page, path
        assert f"`registry/{path.relative_to(gen.REGISTRY).as_posix()}`" in page, path
    assert "| `quick_baseline` | `registry/quick/quick_baseline.json` |" in page
    assert "| 5,000 | 3 |" in page  # quick_baseline's particles and periods


def test_relative_links_resolve():
    errors, checked = check_links.check()
    assert checked > 10
    assert not errors, "broken links:\n" + "\n".join(errors)


def test_link_check_knows_the_generated_pages():
    generated = {"docs/" + site for site in gen.generated_pages() if site.startswith(("reference/", "api/"))}
    assert generated == set(check_links.GENERATED)


def test_link_check_finds_broken_links(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "A.md").write_text("# A page\n\n## Second `part`\n")
    (tmp_path / "README.md").write_text(
        "[ok](docs/A.md) [ok anchor](docs/A.md#second-part) [url](https://example.org/x.md)\n"
        "[missing](docs/B.md) [bad anchor](docs/A.md#nope) `[code](docs/C.md)`\n\n"
        "```\n[fenced](docs/D.md)\n```\n\n    [indented](docs/E.md)\n")
    errors, checked = check_links.check(tmp_path)
    assert checked == 4
    assert [e.split(": ", 1)[1] for e in errors] == ["docs/B.md (no such file)",
                                                      "docs/A.md#nope (no heading with anchor #nope)"]


def test_readme_links_rewritten_for_the_site():
    text = "[m](docs/MODEL.md) [l](LICENSE) [f](docs/figures/x.png) [w](https://a.b/docs/c.md)\n```\n[c](docs/X.md)\n```\n"
    out = gen.rewrite_links(text, "README.md")
    assert out == "[m](MODEL.md) [l](LICENSE) [f](figures/x.png) [w](https://a.b/docs/c.md)\n```\n[c](docs/X.md)\n```\n"
    assert gen.rewrite_links("[d](../validation/damping/README.md)", "docs/CROSSCHECK.md") == \
        "[d](validation/damping/README.md)"


def test_site_builds_strict(tmp_path):
    for name in ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(name.split(".")[0]) is None or (
                "." in name and importlib.util.find_spec(name) is None):
            pytest.skip(f"{name} is not installed (the docs extra: pip install -e '.[docs]')")
    out = tmp_path / "site"
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                             "-d", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300,
                            env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert result.returncode == 0, result.stdout + result.stderr
    for page in ["index.html", "tutorial.html", "MODEL.html", "RESULTS.html", "CROSSCHECK.html", "EXTENDING.html",
                 "reference/spec.html", "reference/registry.html", "reference/commands.html",
                 "reference/outputs.html", "explanation/performance.html", "howto/gpu.html",
                 "api/taichi_dem.html", "api/analysis.html"]:
        assert (out / page).is_file(), page
    spec_page = (out / "reference" / "spec.html").read_text()
    assert "particles.diameter" in spec_page
    api = (out / "api" / "analysis.html").read_text()
    assert 'id="analysis.load.load_run"' in api


def test_the_site_is_arranged_for_learning():
    """The nav's four parts, in order (tutorial, how-to guides, reference, explanation), each
    page of the nav a file of docs/ or one the build generates, and a short front page."""
    nav = (ROOT / "mkdocs.yml").read_text().split("\nnav:\n", 1)[1]
    parts = re.findall(r"^  - ([^:]+):", nav, re.M)
    assert parts == ["Home", "Tutorial", "How-to guides", "Reference", "Explanation"], parts
    generated = set(gen.generated_pages())
    for page in re.findall(r":\s+(\S+\.md)\s*$", nav, re.M):
        assert page in generated or (ROOT / "docs" / page).is_file(), page
    for page in ["MODEL.md", "RESULTS.md", "CROSSCHECK.md", "EXTENDING.md", "reference/spec.md", "tutorial.md"]:
        assert f" {page}\n" in nav, page
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150


# machine-local paths and work-log wording that a reader of a clean clone cannot use
_ROOTS = "|".join("/" + name + "/" for name in ("work", "root"))  # written in pieces: not a path itself
_LOCAL = re.compile(_ROOTS + r"|/home/\w|runcode|other engineer|last session|\bhelper\b", re.I)


def test_no_machine_local_paths_in_docs():
    files = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").rglob("*")),
             *sorted((ROOT / "validation").rglob("*"))]
    found = []
    for path in files:
        rel = path.relative_to(ROOT).as_posix()
        if not path.is_file() or path.suffix not in {".md", ".py", ".sh", ""}:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if _LOCAL.search(line):
                found.append(f"{rel}:{number}: {line.strip()}")
    assert not found, "machine-local paths or work-log wording:\n" + "\n".join(found)


def test_lists_normalized_for_python_markdown():
    text = "Para:\n* a\n  * nested\n    more\n\n      code in the item\n\nAfter.\n\n  not a list\n"
    assert gen.normalize_lists(text) == ("Para:\n\n* a\n    * nested\n        more\n\n        code in the item\n\n"
                                         "After.\n\n  not a list\n")

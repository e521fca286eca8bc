"""The generated pages of the documentation site, and the MkDocs hook that adds them at build time
(mkdocs.yml: ``hooks: [docs/gen_reference.py]``); nothing here is written into the checkout.

* ``reference/spec.md``: every field of a run spec from ``registry/schema.json`` (which
  ``python -m taichi_dem.schema`` generates from the pydantic models of the spec);
* ``reference/registry.md``: every registry entry (``registry/**/*.json`` but the schema);
* ``api/<page>.md``: the API reference from docstrings, one ``::: module`` block (mkdocstrings)
  per module of ``API_MODULES``, the one list of documented modules;
* ``index.md``, ``changelog.md``, ``validation/*/README.md``: the README, the changelog and the
  validation READMEs, which live outside docs/; their relative links, and those of docs/ pages
  into the rest of the checkout, are rewritten to the site's layout, and the non-Markdown
  files they link (LICENSE, CITATION.cff) are copied into the site.

    python docs/gen_reference.py spec|registry|api   # print one generated page (no MkDocs needed)
"""

import json
import posixpath
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REGISTRY = ROOT / "taichi_dem" / "registry"  # registry/ is a link to it
SCHEMA = REGISTRY / "schema.json"
sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_links  # noqa: E402  (docs/check_links.py, beside this file)

# The modules of the API reference: page (api/<page>.md) -> (title, modules), and the module of
# the spec's pydantic models that the spec reference names. The one place that names modules:
# after a module moves, change its dotted path here.
SPEC_MODULE = "taichi_dem.model.spec"
API_MODULES: dict[str, tuple[str, list[str]]] = {
    "taichi_dem": ("taichi_dem: the package and its commands", [
        "taichi_dem",
        "taichi_dem.model.spec",
        "taichi_dem.engine.core",
        "taichi_dem.apps.run",
        "taichi_dem.apps.collide",
        "taichi_dem.apps.sweep",
        "taichi_dem.apps.sweep_spec",
        "taichi_dem.apps.catalog",
        "taichi_dem.apps.cost",
        "taichi_dem.apps.calibrate",
        "taichi_dem.recording.variables",
        "taichi_dem.apps.schema",
    ]),
    "analysis": ("analysis: reading and analysing run directories", [
        "analysis",
        "analysis.load",
        "analysis.heights",
        "analysis.rise",
        "analysis.stages",
        "analysis.phases",
        "analysis.tracers",
        "analysis.profiles",
        "analysis.flow",
        "analysis.chains",
        "analysis.ensemble",
        "analysis.ladder",
        "analysis.digest",
        "analysis.run_page",
        "analysis.sweep",
        "analysis.tables",
        "analysis.figures",
        "analysis.report",
        "analysis.animate",
        "analysis.export",
    ]),
}

# Markdown files outside docs/ that become pages: repository path -> site path.
OUTSIDE_PAGES = {
    "README.md": "index.md",
    "CHANGELOG.md": "changelog.md",
    "validation/damping/README.md": "validation/damping/README.md",
    "validation/lammps/README.md": "validation/lammps/README.md",
    "validation/liggghts/README.md": "validation/liggghts/README.md",
    "results/README.md": "results/README.md",
}

_UNIT = re.compile(r"\s*\[([^\[\]]+)\]")
_CONSTRAINTS = [("minimum", "≥ {}"), ("exclusiveMinimum", "> {}"), ("maximum", "≤ {}"),
                ("exclusiveMaximum", "< {}"), ("minLength", "length ≥ {}"), ("maxLength", "length ≤ {}"),
                ("minItems", "≥ {} items"), ("maxItems", "≤ {} items"), ("pattern", "matches `{}`")]


# ---------------------------------------------------------------------------------------------
# the spec reference


def _ref(node: dict, defs: dict) -> tuple[str | None, bool]:
    """(the $defs name a property refers to, whether null is also allowed), or (None, False)."""
    if "$ref" in node:
        return node["$ref"].rsplit("/", 1)[-1], False
    options = node.get("anyOf", [])
    refs = [o["$ref"].rsplit("/", 1)[-1] for o in options if "$ref" in o]
    if len(refs) == 1 and all("$ref" in o or o.get("type") == "null" for o in options):
        return refs[0], any(o.get("type") == "null" for o in options)
    return None, False


def field_paths(schema: dict) -> list[str]:
    """Every field of the schema as a dotted path, sections included (``friction``,
    ``friction.particle_particle``, ``friction.particle_particle.sliding``, ...)."""
    defs = schema.get("$defs", {})
    out = []

    def walk(properties: dict, prefix: str) -> None:
        for name, node in properties.items():
            out.append(prefix + name)
            target, _ = _ref(node, defs)
            if target:
                walk(defs[target].get("properties", {}), prefix + name + ".")

    walk(schema.get("properties", {}), "")
    return out


def _type(node: dict) -> str:
    if "const" in node:
        return f"{node.get('type', 'value')} (constant)"
    if "enum" in node:
        return node.get("type", "value")
    if "anyOf" in node:
        kinds = [_type(o) for o in node["anyOf"]]
        return " or ".join(dict.fromkeys(kinds))
    kind = node.get("type", "any")
    if kind == "array":
        return f"array of {_type(node.get('items', {}))}"
    return "null" if kind == "null" else kind


def _constraints(node: dict) -> str:
    parts = []
    if "enum" in node:
        parts.append("one of " + ", ".join(f"`{json.dumps(v)}`" for v in node["enum"]))
    if "const" in node:
        parts.append(f"always `{json.dumps(node['const'])}`")
    for key, form in _CONSTRAINTS:
        if key in node:
            parts.append(form.format(node[key]))
    for option in node.get("anyOf", []):
        inner = _constraints(option)
        if inner:
            parts.append(f"{option.get('type', '')}: {inner}".strip())
    if "items" in node:
        inner = _constraints(node["items"])
        if inner:
            parts.append(f"items {inner}")
    return "; ".join(parts)


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _default(node: dict, required: bool) -> str:
    if required:
        return "required"
    if "default" not in node:
        return ""
    value = node["default"]
    if isinstance(value, (dict, list)) and len(json.dumps(value)) > 40:
        return "see the section" if isinstance(value, dict) else f"`{json.dumps(value)}`"
    return f"`{json.dumps(value)}`"


def _unit(description: str) -> tuple[str, str]:
    """(the unit in the description's '[...]', the description without it); ('', text) if none."""
    match = _UNIT.search(description)
    if not match:
        return "", description
    unit = "dimensionless" if match.group(1).strip() == "-" else match.group(1)
    return unit, (description[:match.start()] + description[match.end():]).strip()


def spec_reference(schema: dict) -> str:
    """The Markdown page of every field of the run spec's JSON schema, a section per nested model."""
    defs = schema.get("$defs", {})
    lines = [
        "# Spec reference",
        "",
        "Every field of a run spec (the JSON files of `registry/`), generated when the site is built "
        "from `registry/schema.json`, the JSON Schema that `python -m taichi_dem.schema` writes from "
        "the spec's pydantic models (`" + SPEC_MODULE + "`). A field's path is how `--set` names it "
        "(`--set vibration.periods=2`).",
        "",
        "The **unit** is read from the field's description, where the models state it in brackets "
        "(`[m]`, `[Pa]`; `[-]` is dimensionless); a field without one is a count, a choice, a flag or "
        "a quantity whose description names its unit in words (\"in particle diameters\", \"in "
        "periods\"). **Default** is the value a spec that leaves the field out gets; *required* fields "
        "have none. **Constraints** are the schema's (`minimum`, `exclusiveMinimum`, `enum`, ...); "
        "the models check some further relations between fields that a schema cannot state "
        "(docs/MODEL.md and the descriptions say which).",
        "",
    ]
    top = schema.get("properties", {})
    required = set(schema.get("required", []))
    lines += _table(top, required, "")
    for name, node in top.items():
        _section(name, node, name in required, defs, lines, level=2)
    return "\n".join(lines) + "\n"


def _table(properties: dict, required: set, prefix: str) -> list[str]:
    rows = ["| Field | Type | Unit | Default | Constraints | Description |", "|---|---|---|---|---|---|"]
    for name, node in properties.items():
        target, nullable = _ref(node, {})
        description = node.get("description", "")
        if target:
            kind = f"section `{target}`" + (" or null" if nullable else "")
            description = description or f"the `{prefix}{name}` section, below"
        else:
            kind = _type(node)
        unit, text = _unit(description)
        rows.append(f"| `{prefix}{name}` | {_cell(kind)} | {_cell(unit)} | {_cell(_default(node, name in required))} "
                    f"| {_cell(_constraints(node))} | {_cell(text)} |")
    return rows + [""]


def _section(path: str, node: dict, required: bool, defs: dict, lines: list[str], level: int) -> None:
    target, nullable = _ref(node, defs)
    if not target:
        return
    model = defs[target]
    lines.append(f"{'#' * min(level, 6)} `{path}`")
    lines.append("")
    if required:
        status = "Required."
    elif nullable:
        status = "Optional (default `null`: no such part)."
    else:
        status = "Optional; left out, every field takes its default."
    description = " ".join(model.get("description", "").split())
    lines.append(f"{description} {status} (Model `{target}`.)".strip())
    lines.append("")
    properties = model.get("properties", {})
    lines += _table(properties, set(model.get("required", [])), path + ".")
    for name, child in properties.items():
        _section(f"{path}.{name}", child, name in set(model.get("required", [])), defs, lines, level + 1)


# ---------------------------------------------------------------------------------------------
# the registry page


def registry_entries(root: Path = REGISTRY) -> list[Path]:
    """Every registry entry, sorted: registry/**/*.json but the schema."""
    return sorted(p for p in root.rglob("*.json") if p.name != "schema.json")


def _get(data: dict, dotted: str):
    for key in dotted.split("."):
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def _number(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return f"{value:,}" if isinstance(value, int) else str(value)


def registry_page(root: Path = REGISTRY) -> str:
    """The Markdown page listing every registry entry: runs (name, description, particles,
    periods) and sweeps (their base, settings and axes)."""
    runs, sweeps = [], []
    for path in registry_entries(root):
        data = json.loads(path.read_text(encoding="utf-8"))
        rel = path.relative_to(root.parent).as_posix()
        if "base" in data and "axes" in data:
            base = json.loads((path.parent / data["base"]).read_text(encoding="utf-8"))
            settings = data.get("set", {})
            count = settings.get("particles.count", _get(base, "particles.count"))
            periods = settings.get("vibration.periods", _get(base, "vibration.periods"))
            axes = "; ".join(f"`{k}` = {', '.join(map(str, v))}" for k, v in data["axes"].items())
            n = 1
            for values in data["axes"].values():
                n *= len(values)
            sweeps.append(f"| `{_cell(data.get('name', path.stem))}` | `{rel}` | {_cell(data.get('description', ''))} "
                          f"| `{data['base']}` | {_number(count)} | {_number(periods)} | {_cell(axes)} ({n} runs) |")
        else:
            runs.append(f"| `{_cell(data.get('name', path.stem))}` | `{rel}` | {_cell(data.get('description', ''))} "
                        f"| {_number(_get(data, 'particles.count'))} | {_number(_get(data, 'vibration.periods'))} |")
    lines = [
        "# Registry",
        "",
        "The registry's entries (`registry/**/*.json`), generated when the site is built. A run entry is "
        "a run spec (its fields: the [spec reference](spec.md)); run one with "
        "`python -m taichi_dem.run registry/<file>.json` from the checkout, overriding fields with "
        "`--set`. Particles is `particles.count`, periods `vibration.periods` (— where the entry has "
        "no vibration: a bed only).",
        "",
        f"## Runs ({len(runs)})",
        "",
        "| Name | File | Description | Particles | Periods |",
        "|---|---|---|---|---|",
        *runs,
        "",
    ]
    if sweeps:
        lines += [
            f"## Sweeps ({len(sweeps)})",
            "",
            "A sweep entry names a base run entry, settings for every run, and axes whose values it "
            "crosses (`python -m taichi_dem.sweep registry/sweeps/<file>.json`). Particles and periods "
            "are the base's after the settings.",
            "",
            "| Name | File | Description | Base | Particles | Periods | Axes |",
            "|---|---|---|---|---|---|---|",
            *sweeps,
            "",
        ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# the API reference


def api_pages() -> dict[str, str]:
    """site path -> Markdown of each API page, from ``API_MODULES``."""
    out = {}
    for page, (title, modules) in API_MODULES.items():
        lines = [f"# {title}", "",
                 "Generated from the docstrings when the site is built (mkdocstrings, read statically: "
                 "nothing is imported). Modules: " + ", ".join(f"`{m}`" for m in modules) + ".", ""]
        for module in modules:
            lines += [f"::: {module}"]
            if module == page:  # the package itself: its docstring; its names are documented in their modules
                lines += ["    options:", "      members: false"]
            lines += [""]
        out[f"api/{page}.md"] = "\n".join(lines)
    return out


# ---------------------------------------------------------------------------------------------
# links of pages that live outside docs/


def site_path(repo_path: str) -> str:
    """Where a file of the checkout is in the site: docs/X at X, the outside pages as
    ``OUTSIDE_PAGES`` says, any other file at its repository path."""
    if repo_path in OUTSIDE_PAGES:
        return OUTSIDE_PAGES[repo_path]
    if repo_path.startswith("docs/"):
        return repo_path[len("docs/"):]
    return repo_path


def rewrite_links(markdown: str, repo_path: str) -> str:
    """The page's relative links, written for its place in the site (``site_path(repo_path)``)."""
    here = posixpath.dirname(repo_path)
    page_dir = posixpath.dirname(site_path(repo_path))

    def fix(target: str) -> str:
        if not check_links.is_relative(target) or target.startswith("#"):
            return target
        path, hash_, anchor = target.partition("#")
        repo_target = posixpath.normpath(posixpath.join(here, path))
        new = posixpath.relpath(site_path(repo_target), page_dir or ".")
        return new + hash_ + anchor

    out = []
    fence = None
    for line in markdown.splitlines(keepends=True):
        match = check_links._FENCE.match(line)
        if fence is not None or match:
            if fence is None:
                fence = match.group(2)
            elif match and match.group(2) == fence:
                fence = None
            out.append(line)
            continue
        out.append(check_links._LINK.sub(lambda m: m.string[m.start():m.start(1)] + fix(m.group(1))
                                         + m.string[m.end(1):m.end()], line))
    return "".join(out)


def linked_outside_files() -> set[str]:
    """Repository paths of the non-page files outside docs/ that the site's pages link."""
    sources = [p for p in check_links.pages(ROOT)]
    found = set()
    for page in sources:
        rel = page.relative_to(ROOT).as_posix()
        if rel not in OUTSIDE_PAGES and not rel.startswith("docs/"):
            continue
        for _, target in check_links.links(page.read_text(encoding="utf-8")):
            if not check_links.is_relative(target) or target.startswith("#"):
                continue
            repo_target = posixpath.normpath(posixpath.join(posixpath.dirname(rel), target.partition("#")[0]))
            if (not repo_target.startswith("docs/") and repo_target not in OUTSIDE_PAGES
                    and (ROOT / repo_target).is_file()):
                found.add(repo_target)
    return found


_ITEM = re.compile(r"^( *)([*+-]|\d+[.)])\s")


def normalize_lists(markdown: str) -> str:
    """The pages' lists as Python-Markdown reads them: GitHub nests a list item under one whose
    text starts 2 or 3 columns in, Python-Markdown only at 4, and GitHub starts a list right after
    a paragraph line, Python-Markdown only after a blank line. So, inside a list, an indent of n
    columns becomes 4 ceil(n/3) (2, 3 -> 4; 4, 5, 6 -> 8), a fenced block moving with its fence;
    and a list that follows a paragraph line gets a blank line before it."""
    out = []
    in_list = False
    previous = ""  # the previous line as written
    fence = None  # (marker, shift) of an open fenced block
    for line in markdown.splitlines():
        stripped = line.lstrip(" ")
        indent = len(line) - len(stripped)
        if fence is not None:
            marker, shift = fence
            if stripped.startswith(marker):
                fence = None
            out.append(" " * shift + line if shift > 0 and line.strip() else line)
            previous = line
            continue
        item = _ITEM.match(line)
        if not in_list and item and indent <= 3:
            if previous.strip() and not previous.lstrip().startswith(("#", "|", ">")) and not _ITEM.match(previous):
                out.append("")
            in_list = True
        elif in_list and line.strip() and indent == 0 and not item and not previous.strip():
            in_list = False
        new_indent = 4 * -(-indent // 3) if in_list and indent > 0 else indent
        if stripped.startswith(("```", "~~~")):
            fence = (stripped[:3], new_indent - indent)
        out.append(" " * new_indent + stripped if line.strip() else line)
        previous = line
    return "\n".join(out) + ("\n" if markdown.endswith("\n") else "")


# ---------------------------------------------------------------------------------------------
# the MkDocs hook

_SOURCES: dict[str, str] = {}  # site path -> repository path of every page that comes from the checkout


def generated_pages() -> dict[str, str]:
    """site path -> Markdown of every generated page."""
    pages = {
        "reference/spec.md": spec_reference(json.loads(SCHEMA.read_text(encoding="utf-8"))),
        "reference/registry.md": registry_page(),
        **api_pages(),
    }
    for repo_path, site in OUTSIDE_PAGES.items():
        pages[site] = (ROOT / repo_path).read_text(encoding="utf-8")
    return pages


def on_files(files, config):
    from mkdocs.structure.files import File

    for site, content in generated_pages().items():
        if files.get_file_from_path(site) is not None:
            files.remove(files.get_file_from_path(site))
        files.append(File.generated(config, site, content=content))
    for repo_path in sorted(linked_outside_files()):
        files.append(File.generated(config, site_path(repo_path), abs_src_path=str(ROOT / repo_path)))
    _SOURCES.clear()
    _SOURCES.update({site: repo for repo, site in OUTSIDE_PAGES.items()})
    return files


def on_page_markdown(markdown, page, config, files):
    site = page.file.src_uri
    repo_path = _SOURCES.get(site, "docs/" + site if not page.file.generated_by else None)
    if repo_path is None:
        return markdown
    return normalize_lists(rewrite_links(markdown, repo_path))


def main(argv: list[str]) -> int:
    what = argv[0] if argv else "spec"
    if what == "spec":
        print(spec_reference(json.loads(SCHEMA.read_text(encoding="utf-8"))))
    elif what == "registry":
        print(registry_page())
    elif what == "api":
        print("\n".join(api_pages().values()))
    else:
        print(__doc__)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

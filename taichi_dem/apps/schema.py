"""``python -m taichi_dem.schema [PATH] [--check]`` writes the JSON Schema of a run spec
(default ``registry/schema.json``), so that editors validate registry entries; ``--check``
only compares the file with the schema of the code."""

import json
import sys
from pathlib import Path

from ..model.spec import SCHEMA_KEY, RunSpec
from .cli import make_parser

DEFAULT = Path(__file__).resolve().parents[1] / "registry" / "schema.json"


def schema_text() -> str:
    schema = RunSpec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "taichi_dem run spec"
    # an entry may name its schema for editors; load_spec ignores it (top level only)
    schema["properties"][SCHEMA_KEY] = {"type": "string", "title": "JSON Schema of this file",
                                        "description": "path or URL of this schema, for editors; ignored by "
                                                       "taichi_dem (not part of the spec or its hash)"}
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def parse(argv):
    p = make_parser(
        "taichi_dem.schema", "schema",
        "Write the JSON Schema (draft 2020-12) of a run spec, generated from the pydantic\n"
        "models of taichi_dem.model.spec, so that editors validate registry entries that name it\n"
        'with "$schema". With --check, write nothing and only say whether the file is current.',
        examples=[("", "regenerate registry/schema.json"),
                  ("--check", "exit 1 if registry/schema.json differs from the code's schema"),
                  ("/tmp/schema.json", "write the schema elsewhere")],
        exit_codes=[(0, "written (or, with --check, current)"),
                    (1, "--check: the file is missing or stale (regenerate it without --check)"),
                    (2, "bad usage, or the file cannot be written")])
    p.add_argument("path", nargs="?", type=Path, default=DEFAULT,
                   help=f"where to write the schema (default {DEFAULT.parent.name}/{DEFAULT.name} of this checkout)")
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 if PATH is not the current schema")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse(argv)
    text = schema_text()
    if args.check:
        current = args.path.is_file() and args.path.read_text() == text
        print(f"{args.path}: {'current' if current else 'stale: run python -m taichi_dem.schema'}",
              file=sys.stdout if current else sys.stderr)
        return 0 if current else 1
    try:
        args.path.write_text(text)
    except OSError as err:
        print(f"error: {args.path}: cannot write: {err.strerror}", file=sys.stderr)
        return 2
    print(f"wrote {args.path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``python -m taichi_dem.schema [PATH]`` writes the JSON Schema of a run spec
(default ``registry/schema.json``), so that editors validate registry entries."""

import json
import sys
from pathlib import Path

from .spec import RunSpec

DEFAULT = Path(__file__).resolve().parents[1] / "registry" / "schema.json"


def schema_text() -> str:
    schema = RunSpec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "taichi_dem run spec"
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else DEFAULT
    path.write_text(schema_text())
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

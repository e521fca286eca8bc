"""The registry that ships inside the package (``taichi_dem/registry/``, read with
importlib.resources; a checkout's ``registry/`` is a link to it): every entry by name, and a
spec argument resolved as a file or as an entry's name, from any directory."""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from ..model.spec import SpecError

SCHEMA_NAME = "schema.json"


def registry_dir() -> Path:
    """The packaged registry's folder."""
    return Path(str(files("taichi_dem").joinpath("registry")))


def schema_path() -> Path:
    """The packaged JSON schema of a run spec."""
    return registry_dir() / SCHEMA_NAME


@dataclass(frozen=True)
class Entry:
    """One registry file: its ``name`` field, its key (the path below the registry without
    ``.json``, e.g. ``deep/baseline``) and its parsed JSON."""

    name: str
    key: str
    path: Path
    data: dict

    @property
    def is_sweep(self) -> bool:
        return "axes" in self.data

    @property
    def description(self) -> str:
        return self.data.get("description", "")


def entries() -> list[Entry]:
    """Every entry of the packaged registry (run specs and sweeps), in key order."""
    root = registry_dir()
    out = []
    for path in sorted(root.rglob("*.json")):
        if path.name == SCHEMA_NAME:
            continue
        data = json.loads(path.read_text())
        key = path.relative_to(root).with_suffix("").as_posix()
        out.append(Entry(data.get("name", key), key, path, data))
    return out


def find(name: str) -> Entry:
    """The entry called ``name`` (its ``name`` field or its key, with or without ``.json``, with
    or without a leading ``registry/``); SpecError naming the closest names if there is none."""
    key = name.removeprefix("registry/").removesuffix(".json")
    known = entries()
    for entry in known:
        if key in (entry.name, entry.key):
            return entry
    names = [e.name for e in known] + [e.key for e in known]
    close = difflib.get_close_matches(key, names, n=3)
    hint = f" (closest: {', '.join(close)})" if close else ""
    raise SpecError(f"{name}: no such file, and no registry entry of that name{hint}; "
                    "`taichi-dem registry list` lists them")


def resolve(spec: str) -> Path:
    """A spec argument as a file: an existing file as given, else the registry entry it names
    (so ``registry/quick/quick_baseline.json`` and ``quick_baseline`` work from any directory)."""
    path = Path(spec)
    if path.is_file():
        return path
    if path.exists():
        raise SpecError(f"{spec}: not a file")
    return find(spec).path


def copy(name: str, dest: Path) -> Path:
    """Write entry ``name`` to ``dest`` as the start of a new experiment, its ``$schema``
    pointing at the packaged schema; refuses to overwrite an existing file."""
    entry = find(name)
    if dest.exists():
        raise SpecError(f"{dest}: already exists (nothing written); choose another name")
    data = {"$schema": schema_path().as_uri(), **{k: v for k, v in entry.data.items() if k != "$schema"}}
    if entry.is_sweep:  # a sweep's base is relative to its own file: make it absolute
        data["base"] = str((entry.path.parent / data["base"]).resolve())
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(dest)
    return dest

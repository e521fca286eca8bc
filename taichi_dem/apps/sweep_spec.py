"""Sweep specs (``registry/sweeps/*.json``): a base entry plus axes, expanded into concrete
runs, each validated as a run spec and named by a stable id derived from its resolved spec.

    {"name": "tube_diameter_quick", "base": "../quick/quick_baseline.json",
     "set": {"vibration.periods": 2},
     "axes": {"tube.inner_diameter": [0.006, 0.008, 0.010]}}

``base`` is a path relative to the sweep file; ``set`` holds overrides common to all runs;
``axes`` maps dotted spec paths to value lists, expanded as a Cartesian product.
"""

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..model.spec import RunSpec, SpecError, apply_overrides, read_json, validate_spec


class SweepSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    base: str = Field(description="run spec the sweep starts from, relative to the sweep file")
    set: dict[str, Any] = Field(default_factory=dict, description="overrides common to every run")
    axes: dict[str, list[Any]] = Field(description="dotted spec path -> values (Cartesian product)")

    @field_validator("axes")
    @classmethod
    def _axes_not_empty(cls, axes):
        if not axes:
            raise ValueError("at least one axis is needed")
        for key, values in axes.items():
            if not values:
                raise ValueError(f"axis '{key}' has no values")
            if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
                raise ValueError(f"axis '{key}' repeats a value")
        return axes


@dataclass(frozen=True)
class SweepRun:
    run_id: str
    point: dict  # axis -> value
    spec: RunSpec


def _override(key: str, value) -> str:
    return f"{key}={json.dumps(value)}"


def run_id(sweep_name: str, spec: RunSpec) -> str:
    """Stable id: the sweep name and a hash of the resolved spec (name field excluded)."""
    data = spec.model_dump(mode="json", exclude={"name"})
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]
    return f"{sweep_name}-{digest}"


def load_sweep_spec(path) -> tuple[SweepSpec, list[SweepRun]]:
    """Read a sweep file and expand it; any invalid run is a SpecError naming the axis
    values that produced it, raised before anything runs."""
    path = Path(path)
    data = read_json(path)
    sweep = validate_spec(data, str(path), SweepSpec)
    base_path = (path.parent / sweep.base).resolve()
    base = read_json(base_path)
    common = [_override(k, v) for k, v in sweep.set.items()]
    keys = list(sweep.axes)
    runs, errors = [], []
    for values in itertools.product(*(sweep.axes[k] for k in keys)):
        point = dict(zip(keys, values))
        label = ", ".join(f"{k}={json.dumps(v)}" for k, v in point.items())
        try:
            merged = apply_overrides(base, common + [_override(k, v) for k, v in point.items()])
            spec = validate_spec(merged, f"{path} [{label}]")
            spec.require_system()
        except SpecError as err:
            errors.append(str(err))
            continue
        rid = run_id(sweep.name, spec)
        runs.append(SweepRun(rid, point, spec.model_copy(update={"name": rid})))
    if errors:
        raise SpecError("\n".join(errors))
    return sweep, runs

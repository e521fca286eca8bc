"""taichi_dem: a Discrete Element Method engine on Taichi for vibration-induced
granular capillarity (the model: docs/MODEL.md).

The public API, imported on first use (``import taichi_dem`` itself loads neither Taichi nor
pydantic)::

    from taichi_dem import load_spec, RunSpec, Engine, run

    spec = load_spec("registry/quick/quick_baseline.json", ["vibration.periods=1"])  # a RunSpec
    code = run("registry/quick/quick_baseline.json", "runs/q", overrides=["vibration.periods=1"])

``load_spec`` and ``RunSpec`` (taichi_dem.model.spec) read and validate a run spec;
``Engine`` (taichi_dem.engine.core) is the DEM engine, built for a spec's system by
taichi_dem.experiment.system.build_engine; ``run`` (taichi_dem.apps.run) is
``python -m taichi_dem.run`` as a function returning its exit code.

The sub-packages are the floors of the code, each importing only those below it
(tests/test_layers.py): ``model`` (the spec and its physics, no Taichi) <- ``engine`` (the
DEM on Taichi) <- ``recording`` (observables, variable table, writers, run directory) <-
``experiment`` (the silo-tube system and its initial bed) <- ``apps`` (the command lines).
The modules taichi_dem/run.py, collide.py, sweep.py, schema.py, variables.py and __main__.py
are only the entry points of the documented commands.
"""

import re
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _installed_version
from pathlib import Path


def _version() -> str:
    """The installed distribution's version; in a source tree never installed, pyproject.toml's."""
    try:
        return _installed_version("taichi_dem")
    except PackageNotFoundError:
        pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
        found = re.search(r'^version\s*=\s*"([^"]+)"', pyproject.read_text(), re.M) if pyproject.is_file() else None
        return found.group(1) if found else "0+unknown"


__version__ = _version()  # the one static version is pyproject.toml's [project] version

_API = {"load_spec": "taichi_dem.model.spec", "RunSpec": "taichi_dem.model.spec",
        "Engine": "taichi_dem.engine.core", "run": "taichi_dem.apps.run"}
__all__ = ["__version__", *_API]


def __getattr__(name: str):
    """The public API on first use (PEP 562), so that ``import taichi_dem`` stays light."""
    if name in _API:
        import importlib

        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'taichi_dem' has no attribute {name!r}")

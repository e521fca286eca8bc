"""The floors of the code: imports only run downward, and Taichi stays out of the model and
the analysis. The imports are read from the source (ast), nothing is imported, so a lazy
import inside a function counts as much as one at the top of a module.

taichi_dem's sub-packages, from the bottom: model <- engine <- recording <- experiment <- apps
(each may import those before it in LAYERS); the top-level modules (taichi_dem/__init__.py
and the entry shims run.py, collide.py, ...) may import any of them, and every sub-package may
take ``__version__`` from the top. analysis/ sits above taichi_dem; taichi_dem never imports it.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "taichi_dem"
LAYERS = ("model", "engine", "recording", "experiment", "apps")  # bottom first
NO_TAICHI = ("taichi_dem.model", "analysis")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, text: str):
    """(line, imported module, names) of every import in the file, relative ones resolved."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(text, filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, []
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            names = [a.name for a in node.names]
            # ``from taichi_dem.engine import backend``: the module imported is taichi_dem.engine.backend
            if target.count(".") == 1 and target.split(".")[1] in LAYERS:
                for n in names:
                    yield node.lineno, f"{target}.{n}", []
            else:
                yield node.lineno, target, names


def floor(module: str) -> int | None:
    """The layer index of a taichi_dem module; None for the top-level modules."""
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def sources(*roots):
    for root in roots:
        yield from sorted((ROOT / root).rglob("*.py"))


def violations(extra: dict | None = None) -> list[str]:
    """Every import that breaks the rules, in the sources and in ``extra`` ({path: text})."""
    files = {path: path.read_text() for path in sources("taichi_dem", "analysis")} | (extra or {})
    found = []
    for path, text in files.items():
        here = module_name(path)
        for line, target, names in imports(path, text):
            where = f"{path.relative_to(ROOT)}:{line}: {here} imports {target}"
            if target.split(".")[0] == "taichi" and here.startswith(NO_TAICHI):
                found.append(f"{where} (no Taichi in {', '.join(NO_TAICHI)})")
            if not here.startswith("taichi_dem"):
                continue
            if target.split(".")[0] == "analysis":
                found.append(f"{where} (taichi_dem never imports analysis)")
            if not target.startswith("taichi_dem"):
                continue
            mine, theirs = floor(here), floor(target)
            if mine is None:  # the top-level modules: the entry points, above every floor
                continue
            if target == "taichi_dem":
                if set(names) - {"__version__"}:
                    found.append(f"{where} {names} (from the top, only __version__)")
            elif theirs is None:
                found.append(f"{where} (a top-level entry module, above every floor)")
            elif theirs > mine:
                found.append(f"{where} (upward: {LAYERS[mine]} may import only {', '.join(LAYERS[:mine + 1])})")
    return found


def test_every_module_is_in_a_floor():
    """No module of taichi_dem outside the sub-packages but the package's own and the entry shims."""
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert top == ["__init__.py", "__main__.py", "collide.py", "run.py", "schema.py", "sweep.py", "variables.py"]
    assert sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()) == sorted(LAYERS)
    for layer in LAYERS:
        assert ast.get_docstring(ast.parse((PACKAGE / layer / "__init__.py").read_text())), layer


def test_imports_run_downward():
    found = violations()
    assert not found, "imports against the floors:\n" + "\n".join(found)


def test_the_checker_sees_an_upward_import():
    """The test itself: an engine module importing the recording, a model module importing
    Taichi, both lazily, are found (probe modules that exist only in this test)."""
    found = violations({PACKAGE / "engine" / "_probe.py": "def f():\n    from ..recording import rundir\n",
                        PACKAGE / "model" / "_probe.py": "def f():\n    import taichi as ti\n",
                        ROOT / "analysis" / "_probe.py": "import taichi\n"})
    assert any("engine._probe imports taichi_dem.recording.rundir (upward" in v for v in found)
    assert any("model._probe imports taichi (no Taichi" in v for v in found)
    assert any("analysis._probe imports taichi (no Taichi" in v for v in found)


@pytest.mark.parametrize("shim", ["run", "collide", "sweep", "schema"])
def test_entry_shims_only_call_the_app(shim):
    """taichi_dem/<shim>.py: the documented ``python -m taichi_dem.<shim>``, nothing else."""
    text = (PACKAGE / f"{shim}.py").read_text()
    assert f"from taichi_dem.apps.{shim} import main" in text and len(text.splitlines()) <= 8


def test_analysis_reads_an_old_run_without_taichi():
    """An old run's walls (no walls.json) from its spec, with Taichi made unimportable."""
    code = ("import sys; sys.modules['taichi'] = None\n"
            "import json, analysis.load as load\n"
            "from taichi_dem.experiment.silo import wall_outlines\n"
            "from taichi_dem.model.spec import load_spec\n"
            "spec = load_spec('registry/quick/quick_baseline.json')\n"
            "walls = wall_outlines(spec)\n"
            "assert [w['kind'] for w in walls] == ['PlaneWall', 'CylinderWall', 'AnnulusWall'], walls\n"
            "assert [w['moves'] for w in walls] == [False, False, True]\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_public_api_at_the_top_and_import_stays_light():
    """``import taichi_dem`` loads neither Taichi nor pydantic; the four names load on use."""
    code = ("import sys, taichi_dem\n"
            "assert 'taichi' not in sys.modules and 'pydantic' not in sys.modules, 'heavy import'\n"
            "from taichi_dem import load_spec, RunSpec\n"
            "assert 'taichi' not in sys.modules\n"
            "spec = load_spec('registry/quick/quick_baseline.json', ['vibration.periods=1'])\n"
            "assert isinstance(spec, RunSpec) and spec.vibration.periods == 1\n"
            "from taichi_dem import Engine, run\n"
            "from taichi_dem.apps.run import run as app_run\n"
            "from taichi_dem.engine.core import Engine as core_engine\n"
            "assert run is app_run and Engine is core_engine\n"
            "assert run('registry/quick/quick_baseline.json', overrides=['vibration.periods=-1']) == 2\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr

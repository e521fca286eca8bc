"""Packaging and the command lines: one version, extras, the taichi-dem dispatcher, --help and
--version of every command, the schema CLI, and registry entries that name their JSON Schema."""

import json
import os
import re
import subprocess
import sys

import pytest

import taichi_dem
from taichi_dem.apps import main as dispatcher
from taichi_dem.apps.schema import schema_text
from taichi_dem.apps.sweep_spec import run_id
from taichi_dem.experiment.filling import cache_key
from taichi_dem.model.spec import SCHEMA_KEY, RunSpec, SpecError, load_spec, validate_spec

from conftest import REGISTRY, ROOT

MODULES = {"run": "taichi_dem.run", "collide": "taichi_dem.collide", "sweep": "taichi_dem.sweep",
           "report": "analysis.report", "schema": "taichi_dem.schema", "export": "analysis.export",
           "animate": "analysis.animate"}
SCHEMA = REGISTRY / "schema.json"


def pyproject_version() -> str:
    return re.search(r'^version\s*=\s*"([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M).group(1)


def python_m(*args, cwd=ROOT):
    """``python -m ARGS`` with this checkout first on sys.path, whatever the cwd."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=120)


def help_entries(text: str, section: str) -> dict:
    """Argument -> its help text (empty when it has none) in one section of argparse's --help."""
    body = text.split(f"\n{section}\n", 1)[1].split("\n\n", 1)[0]
    entries = re.split(r"\n(?=  \S)", body)
    return {e.split()[0].rstrip(","):
            " ".join(re.split(r"\s{2,}", e.strip(), maxsplit=1)[1:]) for e in entries}


def registry_entries():
    return sorted(p for p in REGISTRY.rglob("*.json") if p.name != "schema.json" and "sweeps" not in p.parts)


# --- one version, core dependencies, extras -------------------------------------------------

def test_one_version():
    assert taichi_dem.__version__ == pyproject_version()
    assert re.search(r"^version: (\S+)$", (ROOT / "CITATION.cff").read_text(), re.M).group(1) == pyproject_version()
    assert not re.search(r"__version__\s*=\s*['\"]", (ROOT / "taichi_dem" / "__init__.py").read_text())


def test_core_dependencies_and_extras():
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = " ".join(project["dependencies"])
    for extra_only in ("pytest", "nbclient", "nbformat", "ipykernel", "dask", "jsonschema", "ruff"):
        assert extra_only not in core
    extras = project["optional-dependencies"]
    assert {"test", "notebooks", "sweep", "all"} <= set(extras)
    assert any(d.startswith("dask[distributed]") for d in extras["sweep"])
    for need in ("pytest", "jsonschema", "ruff", "nbclient", "ipykernel", "dask[distributed]"):
        assert any(d.startswith(need) for d in extras["test"]), need
    assert project["scripts"]["taichi-dem"] == "taichi_dem.apps.main:main"


def test_readme_set_up_commands_are_what_ci_runs():
    readme = (ROOT / "README.md").read_text()
    install, test = re.search(r"\n    (python -m pip install .+?) && .+\n    (python -m pytest.*)\n", readme).groups()
    assert '".[all]"' in install
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert any(line.replace(" --quiet", "") == install for line in ci), install  # the same extras
    assert test in ci


# --- --version and --help --------------------------------------------------------------------

@pytest.mark.parametrize("command", MODULES)
def test_version_of_every_command(command):
    expected = f"taichi_dem {pyproject_version()}"
    out = python_m(MODULES[command], "--version")
    assert out.returncode == 0 and out.stdout.strip() == expected, out.stderr
    out = python_m("taichi_dem", command, "--version")
    assert out.returncode == 0 and out.stdout.strip() == expected, out.stderr


@pytest.mark.parametrize("command", MODULES)
def test_help_has_examples_and_exit_codes(command, tmp_path):
    out = python_m(MODULES[command], "--help", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert text.count("usage:") == 1 and "``" not in text
    assert f"usage: python -m {MODULES[command]}" in text
    assert "examples:" in text and "exit codes:" in text and re.search(r"^  0  ", text, re.M)
    assert re.search(r"^  2  ", text, re.M)
    assert len(re.findall(rf"^  python -m {re.escape(MODULES[command])}", text, re.M)) >= 2
    for section in ("positional arguments:", "options:"):
        for name, help_ in help_entries(text, section).items():
            assert help_, f"{command}: {name} has no help text"
    assert list(tmp_path.iterdir()) == []  # --help writes nothing


def test_dispatcher_names_itself_in_help():
    out = python_m("taichi_dem", "run", "--help")
    assert out.returncode == 0 and "usage: taichi-dem run" in out.stdout and "  taichi-dem run registry/" in out.stdout


def test_dispatcher_usage_unknown_and_unavailable_commands(capsys):
    assert dispatcher.main(["--help"]) == 0
    help_text = capsys.readouterr().out
    for command in MODULES:
        assert f"\n  {command} " in help_text
    assert dispatcher.main([]) == 2
    assert dispatcher.main(["frobnicate"]) == 2
    assert "unknown command 'frobnicate'" in capsys.readouterr().err


def test_partner_and_quiet_explained():
    cases = (("taichi_dem.collide", "--partner", "wall"), ("taichi_dem.run", "-q", "progress"),
             ("taichi_dem.run", "-v", "progress"),
             ("taichi_dem.sweep", "--quiet", "progress"))
    for module, option, words in cases:
        assert words in help_entries(python_m(module, "--help").stdout, "options:")[option], (module, option)


# --- the schema CLI ------------------------------------------------------------------------

def test_schema_help_writes_no_file(tmp_path):
    out = python_m("taichi_dem.schema", "--help", cwd=tmp_path)
    assert out.returncode == 0 and "usage:" in out.stdout
    assert not (tmp_path / "--help").exists() and list(tmp_path.iterdir()) == []


def test_schema_write_and_check(tmp_path):
    assert python_m("taichi_dem.schema", "--check").returncode == 0  # the shipped file is current
    target = tmp_path / "schema.json"
    assert python_m("taichi_dem.schema", "--check", str(target)).returncode == 1  # missing
    out = python_m("taichi_dem.schema", str(target))
    assert out.returncode == 0 and target.read_text() == schema_text()
    assert python_m("taichi_dem.schema", "--check", str(target)).returncode == 0
    target.write_text(target.read_text().replace('"title"', '"titel"', 1))
    stale = python_m("taichi_dem.schema", "--check", str(target))
    assert stale.returncode == 1 and "stale" in stale.stderr
    assert python_m("taichi_dem.schema", "--bogus").returncode == 2


# --- registry entries and their JSON Schema ---------------------------------------------------

@pytest.fixture(scope="module")
def validator():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", registry_entries(), ids=lambda p: str(p.relative_to(REGISTRY)))
def test_every_entry_names_its_schema_and_validates(path, validator):
    data = json.loads(path.read_text())
    assert (path.parent / data[SCHEMA_KEY]).resolve() == SCHEMA.resolve()  # relative to the entry's folder
    errors = [e.message for e in validator.iter_errors(data)]
    assert not errors, errors
    load_spec(path).require_system()  # and with pydantic
    RunSpec.model_validate(data)


UNKNOWN = {"top level": lambda d: d.update(colour="red"),
           "in a section": lambda d: d["particles"].update(colour="red"),
           "$schema in a section": lambda d: d["particles"].update({SCHEMA_KEY: "../schema.json"}),
           "$schema not a string": lambda d: d.update({SCHEMA_KEY: 3})}


@pytest.mark.parametrize("case", UNKNOWN)
def test_unknown_keys_refused_by_both(case, validator):
    data = json.loads((REGISTRY / "quick" / "quick_baseline.json").read_text())
    UNKNOWN[case](data)
    assert list(validator.iter_errors(data))
    with pytest.raises(SpecError, match="unknown key|must be a string"):
        validate_spec(data, "entry.json")


def test_schema_key_is_hash_neutral(tmp_path):
    source = REGISTRY / "quick" / "quick_baseline.json"
    data = json.loads(source.read_text())
    assert SCHEMA_KEY in data
    without = tmp_path / "without.json"
    without.write_text(json.dumps({k: v for k, v in data.items() if k != SCHEMA_KEY}))
    a, b = load_spec(source), load_spec(without)
    assert a.model_dump(mode="json") == b.model_dump(mode="json")  # the run directory's spec.json
    assert SCHEMA_KEY not in a.model_dump(mode="json")
    assert cache_key(a) == cache_key(b)  # the packing cache
    assert run_id("s", a) == run_id("s", b)  # a sweep run's id


# --- the sweep extra -------------------------------------------------------------------------

def test_sweep_without_dask_names_the_extra(tmp_path, monkeypatch, capsys):
    from taichi_dem.apps import sweep

    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    with pytest.raises(SystemExit) as exit_:
        sweep.main([str(REGISTRY / "sweeps" / "tube_diameter_quick.json"), "--out", str(tmp_path / "s")])
    assert exit_.value.code == 2
    assert "taichi_dem[sweep]" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()

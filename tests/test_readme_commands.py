"""Every command the README and the documentation's reference and how-to pages show runs: its
module (or ``taichi-dem`` subcommand) exists and answers ``--help``, and every concrete run of a
spec passes ``--dry-run`` (the spec, its overrides and filling.file checked, nothing run).
Commands that need data name it (a run directory the README's main job or a sweep writes); runs
that continue a run directory (``--resume``, ``--extend``) or ask for a GPU are left to the
tests of those (the tutorial's commands run in tests/test_tutorial.py)."""

import re
import shlex
import subprocess
import sys

import pytest

from taichi_dem.apps.main import COMMANDS

from conftest import ROOT

PLACEHOLDER = re.compile(r"\b[A-Z][A-Z_]+\b|\[|\|")  # SPEC.json, RUN_DIR, [--out DIR], cpu|gpu


PAGES = ["README.md", "docs/reference/commands.md", "docs/howto/*.md"]  # the tutorial: tests/test_tutorial.py


def readme_commands(pages=("README.md",)) -> list[list[str]]:
    """The pages' indented command lines of taichi_dem (python -m MODULE or taichi-dem
    COMMAND), after ``&&`` and before a ``#`` comment, as python -m argument lists."""
    out = []
    lines = [line for pattern in pages for page in sorted(ROOT.glob(pattern))
             for line in page.read_text().splitlines()]
    for line in lines:
        if not line.startswith("    "):
            continue
        for part in line.split("#")[0].split("&&"):
            words = shlex.split(part.strip()) if part.strip() else []
            if words[:1] == ["taichi-dem"] and len(words) > 1 and words[1] in COMMANDS:
                out.append([COMMANDS[words[1]][0], *words[2:]])
            elif words[:2] == ["python", "-m"] and len(words) > 2 and words[2].split(".")[0] in ("taichi_dem",
                                                                                              "analysis"):
                out.append(words[2:])
    return out


COMMAND_LINES = readme_commands(PAGES)


def test_the_readme_shows_the_main_job_and_the_package_commands():
    readme = readme_commands()
    modules = {c[0] for c in readme}
    assert {"taichi_dem.run", "taichi_dem.apps.run", "taichi_dem.apps.registry_command", "analysis.report"} <= modules
    assert ["taichi_dem.run", "quick_deep"] in readme


def test_the_reference_pages_show_every_command():
    from taichi_dem.apps.main import COMMANDS

    modules = {c[0] for c in readme_commands(["docs/reference/commands.md"])}
    missing = {name for name, (module, _) in COMMANDS.items() if module and module not in modules
               and module.replace("taichi_dem.apps.", "taichi_dem.") not in modules}
    assert not missing, f"docs/reference/commands.md shows no command line of {missing}"


@pytest.mark.parametrize("module", sorted({c[0] for c in COMMAND_LINES}))
def test_every_readme_command_answers_help(module):
    res = subprocess.run([sys.executable, "-m", module, "--help"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0 and "usage:" in res.stdout, (module, res.stderr[-500:])


RUNS = [c for c in COMMAND_LINES if c[0] in ("taichi_dem.run", "taichi_dem.apps.run")
        and not PLACEHOLDER.search(" ".join(c[1:])) and not {"--dry-run", "--resume", "--extend", "--arch"} & set(c)]


@pytest.mark.parametrize("argv", RUNS, ids=[" ".join(c[1:]) for c in RUNS])
def test_every_readme_run_passes_its_dry_run(argv, tmp_path):
    res = subprocess.run([sys.executable, "-m", *argv, "--dry-run", "--cache", str(tmp_path)], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "estimated wall time" in res.stdout, res.stderr[-500:]
    assert list(tmp_path.iterdir()) == []  # a dry run writes nothing

"""The tutorial (docs/tutorial.md) runs: its ```bash and ```python blocks, in order, in one
temporary directory, each failing the test if it fails, so that the page cannot go stale.

They run at a reduced size, the one change made to them (``reduce_line``, ``reduce_sweep``):
every ``taichi_dem.run`` command line gets the ``REDUCED`` overrides (coarser and fewer grains,
the tube allowed to leave the shallower bed), and every number of periods (the spec's
``vibration.periods``, ``--set vibration.periods=N``, ``--extend N``, a sweep file's ``set``) and
are scaled by ``PERIOD_SCALE``, with a checkpoint at every sample; a sweep file the page writes gets the
same overrides in its ``set``. The install line (``pip install``) is skipped: the suite runs in
the installed checkout. The filling cache is the session's (conftest ``cache_dir``)."""

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"
SPEC = "quick_deep"  # the one spec the tutorial runs
SPEC_PERIODS = json.loads((ROOT / "registry" / "quick" / "quick_deep.json").read_text())["vibration"]["periods"]
PERIOD_SCALE = 0.04  # 5 periods -> 0.2 (10 samples), --extend 7 -> 0.28, a 2-period sweep -> 0.08
REDUCED = {"particles.diameter": 0.0025, "particles.count": 900, "tube.may_leave_bed": True, "output.tracers": 3,
           "output.checkpoint_every_periods": 0.02, "filling.settle_velocity": 0.01}  # a checkpoint per sample
RUN_COMMANDS = (["python", "-m", "taichi_dem.run"], ["taichi-dem", "run"])
_BLOCK = re.compile(r"^```(bash|python)\n(.*?)^```$", re.M | re.S)
_HEREDOC = re.compile(r"(cat > (\S+) <<'EOF'\n)(.*?)(\nEOF\n)", re.S)


def blocks(text: str) -> list[tuple[str, str]]:
    """(language, code) of the page's bash and python blocks, in order."""
    return [(m.group(1), m.group(2)) for m in _BLOCK.finditer(text)]


def _periods(value: float) -> str:
    return f"{round(float(value) * PERIOD_SCALE, 6):g}"


def reduce_line(line: str) -> str:
    """A command line of the page at the reduced size; lines that run nothing are kept."""
    body, background = line.rstrip(), ""
    if body.endswith("&"):
        body, background = body[:-1].rstrip(), " &"
    words = shlex.split(body) if body and not body.startswith("#") else []
    start = next((len(c) for c in RUN_COMMANDS if words[:len(c)] == c), None)
    if start is None:
        return line
    assert words[start] == SPEC, f"the tutorial runs {SPEC} only: {line}"
    out, has_periods = words[:start + 1], False
    rest = iter(words[start + 1:])
    for word in rest:
        if word == "--extend":
            out += [word, _periods(next(rest))]
        elif word == "--set":
            key, value = next(rest).split("=", 1)
            if key == "vibration.periods":
                value, has_periods = _periods(value), True
            out += [word, f"{key}={value}"]
        else:
            out.append(word)
    if not has_periods:
        out += ["--set", f"vibration.periods={_periods(SPEC_PERIODS)}"]
    for key, value in REDUCED.items():
        out += ["--set", f"{key}={json.dumps(value)}"]
    return shlex.join(out) + background


def reduce_sweep(text: str) -> str:
    """A sweep file the page writes (a here-document with ``axes``), at the reduced size."""
    sweep = json.loads(text)
    settings = dict(sweep.get("set", {}))
    settings["vibration.periods"] = float(_periods(settings.get("vibration.periods", SPEC_PERIODS)))
    sweep["set"] = {**settings, **REDUCED}
    return json.dumps(sweep)


def reduce_bash(code: str) -> str:
    def heredoc(m):
        body = m.group(3)
        return m.group(1) + (reduce_sweep(body) if '"axes"' in body else body) + m.group(4)

    code = _HEREDOC.sub(heredoc, code + "\n")
    lines = [line for line in code.splitlines() if not line.lstrip().startswith("python -m pip install")]
    return "\n".join(reduce_line(line) for line in lines) + "\n"


def test_the_reduction_keeps_the_commands_and_scales_the_periods():
    assert reduce_line("python -m taichi_dem.run quick_deep --extend 7") == (
        "python -m taichi_dem.run quick_deep --extend 0.28 --set vibration.periods=0.2"
        " --set particles.diameter=0.0025 --set particles.count=900 --set tube.may_leave_bed=true"
        " --set output.tracers=3 --set output.checkpoint_every_periods=0.02 --set filling.settle_velocity=0.01")
    assert reduce_line("python -m taichi_dem.run quick_deep --out runs/x &").endswith(" &")
    assert reduce_line("ls runs/quick_deep") == "ls runs/quick_deep"
    sweep = json.loads(reduce_sweep('{"name": "s", "base": "b.json", "set": {"vibration.periods": 2}, "axes": {}}'))
    assert sweep["set"]["vibration.periods"] == 0.08 and sweep["set"]["particles.count"] == 900
    found = blocks(TUTORIAL.read_text())
    assert [lang for lang, _ in found].count("python") >= 2 and len(found) >= 8
    text = "\n".join(code for _, code in found)
    for needed in ("taichi_dem.run quick_deep\n", "analysis.report", "controls.frictionless_silo",
                   "--set vibration.frequency", "taichi_dem.sweep", "--resume", "--extend", "xr.open_dataset"):
        assert needed in text, needed


def test_the_tutorial_runs(tmp_path, cache_dir):
    env = {**os.environ, "TAICHI_DEM_CACHE": str(cache_dir), "MPLBACKEND": "Agg",
           "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])}
    for number, (lang, code) in enumerate(blocks(TUTORIAL.read_text()), 1):
        if lang == "bash":
            script = reduce_bash(code)
            if shutil.which("taichi-dem", path=env["PATH"]) is None:  # a checkout not installed
                script = script.replace("taichi-dem ", f"{shlex.quote(sys.executable)} -m taichi_dem ")
            cmd = ["bash", "-e", "-c", script]
        else:
            script = code
            cmd = [sys.executable, "-c", script]
        res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, (f"tutorial block {number} ({lang}) failed, exit {res.returncode}:\n{script}\n"
                                     f"--- stdout\n{res.stdout[-2000:]}\n--- stderr\n{res.stderr[-3000:]}")
    assert (tmp_path / "runs" / "quick_deep" / "report" / "summary.json").is_file()
    assert (tmp_path / "runs" / "compare" / "comparison_rise.png").is_file()
    assert json.loads((tmp_path / "runs" / "quick_deep_stopped" / "status.json").read_text())["state"] == "complete"
    history = [json.loads(line)["event"] for line in
               (tmp_path / "runs" / "quick_deep_stopped" / "history.jsonl").read_text().splitlines()]
    assert history == ["start", "resume"], history  # it was stopped, then resumed
    sweep = json.loads((tmp_path / "runs" / "sweeps" / "amplitude" / "sweep.json").read_text())
    assert len(sweep["runs"]) == 2
    assert (tmp_path / "runs" / "sweeps" / "amplitude" / "report" / "sweep_vibration.amplitude.png").is_file()

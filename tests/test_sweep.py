"""Sweeps on dask.distributed: expansion, a 2x2 sweep on a LocalCluster, skip on rerun,
resume of an interrupted run, invalid values rejected before anything runs."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import analysis as an
from taichi_dem.apps.sweep_spec import load_sweep_spec
from taichi_dem.model.spec import SpecError

from conftest import REGISTRY, ROOT, TINY, run_cli


def write_sweep(tmp_path, axes, **extra):
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps({"name": "tiny_sweep", "base": str(TINY), "set": {"vibration.periods": 0.2},
                                "axes": axes, **extra}))
    return path


def run_sweep(path, out, *args):
    return subprocess.run([sys.executable, "-m", "taichi_dem.sweep", str(path), "--out", str(out), "--workers", "2",
                           "--quiet", *args], capture_output=True, text=True, cwd=ROOT, timeout=1200)


def test_expansion_and_stable_ids(tmp_path):
    path = write_sweep(tmp_path, {"vibration.amplitude": [0.002, 0.003], "vibration.frequency": [8.0, 10.0]})
    sweep, runs = load_sweep_spec(path)
    assert len(runs) == 4 and len({r.run_id for r in runs}) == 4
    assert {(r.spec.vibration.amplitude, r.spec.vibration.frequency) for r in runs} == {
        (0.002, 8.0), (0.002, 10.0), (0.003, 8.0), (0.003, 10.0)}
    assert [r.run_id for r in load_sweep_spec(path)[1]] == [r.run_id for r in runs]  # stable
    _, example = load_sweep_spec(REGISTRY / "sweeps" / "tube_diameter_quick.json")
    assert [r.spec.tube.inner_diameter for r in example] == [0.006, 0.008, 0.010]


@pytest.mark.parametrize("axes, needle", [
    ({"tube.inner_diameter": [0.006, 0.013]}, "tube.inner_diameter=0.013"),
    ({"material.restitution": [0.5, 1.5]}, "material.restitution"),
    ({"tube.colour": [1]}, "tube.colour"),
    ({"vibration.amplitude": []}, "no values"),
])
def test_invalid_axis_value_rejected_before_anything_runs(tmp_path, axes, needle):
    with pytest.raises(SpecError, match="."):
        load_sweep_spec(write_sweep(tmp_path, axes))
    out = tmp_path / "out"
    res = run_sweep(write_sweep(tmp_path, axes), out)
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not out.exists()


def test_two_by_two_sweep_runs_skips_and_resumes(tmp_path, cache_dir):
    path = write_sweep(tmp_path, {"vibration.amplitude": [0.002, 0.003], "vibration.frequency": [8.0, 10.0]})
    sweep, runs = load_sweep_spec(path)
    out = tmp_path / "out"
    # interrupt one run by hand (kill -9 after its first checkpoint) before the sweep starts
    victim = runs[0]
    spec_file = tmp_path / "victim.json"
    spec_file.write_text(json.dumps(victim.spec.model_dump(mode="json")))
    proc = run_cli("--out", str(out / victim.run_id), spec=spec_file, wait=False)
    deadline = time.time() + 600
    while not (out / victim.run_id / "checkpoint.npz").exists():
        assert proc.poll() is None and time.time() < deadline, proc.stderr.read() if proc.poll() is not None else ""
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()

    res = run_sweep(path, out)
    assert res.returncode == 0, res.stderr
    index = json.loads((out / "sweep.json").read_text())
    actions = {r["run_id"]: r["action"] for r in index["runs"]}
    assert all(r["state"] == "complete" for r in index["runs"])
    assert actions[victim.run_id] == "resumed"
    assert sorted(actions.values()) == ["ran", "ran", "ran", "resumed"]

    again = run_sweep(path, out)
    assert again.returncode == 0
    assert {r["action"] for r in json.loads((out / "sweep.json").read_text())["runs"]} == {"skipped"}

    ds = an.load_sweep(out)
    assert ds.capillary_rise.dims == ("time", "vibration.amplitude", "vibration.frequency") or \
        set(ds.capillary_rise.dims) == {"time", "vibration.amplitude", "vibration.frequency"}
    assert ds.capillary_rise.chunks is not None  # lazy, dask-backed
    rise = an.final_rise(ds, 0.1).compute()
    assert rise.shape == (2, 2) and np.isfinite(rise).all()
    # the tube's motion is the one each point asked for
    amp = ds.tube_z.sel({"vibration.frequency": 10.0}).max("time").compute()
    np.testing.assert_allclose(amp, [0.002, 0.003], rtol=0.05)

    from analysis.report import main as report_main
    assert report_main([str(out)]) == 0
    assert (out / "report" / "sweep_vibration.amplitude.png").exists()

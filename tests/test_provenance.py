"""Provenance of a run: append-only history, file attributes, checkpoint format, packing
cache key, the run log and its summary, and extending a complete run (taichi_dem/apps/run.py)."""

import json
import shutil

import netCDF4
import numpy as np
from test_run import read_all

from taichi_dem.experiment import filling
from taichi_dem.model.spec import load_spec
from taichi_dem.recording.rundir import OLDEST_FORMAT, read_history

from conftest import PERIODS, TINY, run_cli


def test_extend_equals_the_run_asked_for_the_longer_duration(tiny_run, tmp_path):
    out = tmp_path / "short"
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.2")
    assert res.returncode == 0, res.stderr
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.2", "--extend", "0.2")
    assert res.returncode == 2 and "already has 0.2 periods" in res.stderr
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.2", "--set", "material.restitution=0.6",
                  "--extend", "0.4")
    assert res.returncode == 2 and "only vibration.periods may change" in res.stderr
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.2", "--extend", "0.4")
    assert res.returncode == 0, res.stderr
    a, b = read_all(tiny_run), read_all(out)
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), key  # bitwise, snapshots included
    assert [e["event"] for e in read_history(out)] == ["start", "extend"]
    assert json.loads((out / "spec.json").read_text())["vibration"]["periods"] == 0.4
    with netCDF4.Dataset(out / "timeseries.nc") as ds:
        lines = ds.history.splitlines()
    assert len(lines) == 2 and "start:" in lines[0] and "extend:" in lines[1] and "--extend 0.4" in lines[1]


def test_files_say_what_made_them(tiny_run):
    entry = read_history(tiny_run)[0]
    assert entry["event"] == "start" and entry["taichi_dem"] and entry["host"] and entry["backend"] == "cpu"
    assert "git_commit" in entry and "git_dirty" in entry
    for name in ("timeseries", "tracers", "profiles", "snapshots"):
        with netCDF4.Dataset(tiny_run / f"{name}.nc") as ds:
            assert ds.source.startswith(f"taichi_dem {entry['taichi_dem']}")
            assert "PhysRevLett.118.218001" in ds.references
            assert "start:" in ds.history
    with netCDF4.Dataset(tiny_run / "tracers.nc") as ds:
        assert ds.featureType == "trajectory" and ds["tracer"].cf_role == "trajectory_id"


def test_run_log_keeps_events_and_ends_with_the_summary(tiny_run):
    log = (tiny_run / "run.log").read_text()
    assert "start: tiny on cpu" in log and "checkpoint at sample 3" in log
    assert "filling:" in log  # poured and cached, or the cache hit
    assert log.count("pouring: t =") <= 1  # one progress line per phase, not one per 2 ms
    tail = log.strip().splitlines()[-3:]
    assert tail[0].split(" ", 1)[1].startswith("complete: 0.4 periods") and "mean capillary rise" in tail[0]
    assert "timeseries.nc" in tail[1] and str(tiny_run) in tail[1]
    assert tail[2].endswith(f"next: python -m analysis.report {tiny_run} --out {tiny_run / 'report'}")


def test_a_checkpoint_of_another_format_is_refused(tiny_run, tmp_path):
    out = tmp_path / "old"
    shutil.copytree(tiny_run, out)
    with np.load(out / "checkpoint.npz") as z:
        state = dict(z)
    state["checkpoint_format"] = np.int64(OLDEST_FORMAT - 1)
    np.savez(out / "checkpoint.npz", **state)
    (out / "status.json").write_text(json.dumps({"state": "running"}))
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 2 and f"checkpoint format {OLDEST_FORMAT - 1}" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_a_packing_cached_by_code_with_another_particle_record_is_not_reused(monkeypatch):
    """A per-particle quantity added within one version (docs/EXTENDING.md): the cached
    packing, which lacks it, has another key, so the bed is poured again, not restored."""
    from taichi_dem.engine import state

    spec = load_spec(TINY)
    key = filling.cache_key(spec)
    monkeypatch.setattr(state, "PARTICLE_FIELDS", (*state.PARTICLE_FIELDS, state.ParticleField("path", 1, "m", "p")))
    assert filling.cache_key(spec) != key


def test_another_code_version_does_not_reuse_a_cached_packing(monkeypatch):
    spec = load_spec(TINY)
    key = filling.cache_key(spec)
    monkeypatch.setattr(filling, "__version__", "9.9.9")
    assert filling.cache_key(spec) != key

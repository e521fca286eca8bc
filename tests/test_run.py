"""The run pipeline end to end on a tiny system (tests/data/tiny.json): registry, filling,
outputs, kill -9 + --resume, bad input and faults."""

import json
import signal
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr

from taichi_dem.apps.schema import schema_text
from taichi_dem.experiment.filling import cache_key
from taichi_dem.experiment.system import Geometry, domain, walls
from taichi_dem.model.constants import derive
from taichi_dem.model.spec import load_spec
from taichi_dem.recording import variables
from taichi_dem.recording.rundir import read_history

from conftest import PERIODS, REGISTRY, TINY, edited_spec, run_cli

FILES = tuple(variables.FILES)  # the tiny spec asks for every optional file


def registry_entries():
    """Run specs: everything but the schema and the sweep specs (tests/test_sweep.py)."""
    return sorted(p for p in REGISTRY.rglob("*.json") if p.name != "schema.json" and "sweeps" not in p.parts)


def test_every_registry_entry_validates():
    names = set()
    for path in registry_entries() + [TINY]:
        spec = load_spec(path)
        spec.require_system()
        names.add(spec.name)
    assert {"paper_baseline", "frictionless_silo", "periodic_boundary", "quick_baseline",
            "quick_frictionless_silo", "quick_periodic_boundary"} <= names


@pytest.mark.parametrize("setting, floor_free, side_free", [
    ("none", False, False), ("side", False, True), ("floor", True, False), ("both", True, True),
    ("true", True, True), ("false", False, False), ("all", True, True)])
def test_frictionless_silo_splits_side_wall_and_floor(setting, floor_free, side_free):
    spec = load_spec(REGISTRY / "paper_baseline.json", [f"controls.frictionless_silo={setting}"])
    c = derive(spec)
    floor, side, tube = walls(spec, c, Geometry.of(spec), vibrating=True)
    assert ((floor.mu_s, floor.mu_r) == (0, 0)) == floor_free
    assert ((side.mu_s, side.mu_r) == (0, 0)) == side_free
    tube_mu = (0, 0) if setting == "all" else (c.mu_s_pw, c.mu_r_pw)  # all: the null control
    assert (tube.mu_s, tube.mu_r) == tube_mu


def test_frictionless_fill_pours_against_the_controls_walls():
    """controls.frictionless_fill: the walls are frictionless while the bed is made too, and
    the packing's cache key (shared by baseline and control otherwise) tells the two apart."""
    base = load_spec(REGISTRY / "frictionless_silo.json")
    own = load_spec(REGISTRY / "frictionless_silo.json", ["controls.frictionless_fill=true"])
    c = derive(own)
    floor, side, tube = walls(own, c, Geometry.of(own), vibrating=False)
    assert (floor.mu_s, floor.mu_r, side.mu_s, side.mu_r) == (0, 0, 0, 0)
    assert (tube.mu_s, tube.mu_r) == (c.mu_s_pw, c.mu_r_pw)
    assert all(w.mu_s > 0 for w in walls(base, c, Geometry.of(base), vibrating=False))
    baseline = load_spec(REGISTRY / "paper_baseline.json")
    assert cache_key(base) == cache_key(baseline) != cache_key(own)


def test_schema_file_is_current():
    assert (REGISTRY / "schema.json").read_text() == schema_text(), "run: python -m taichi_dem.schema"


def test_controls_are_toggles_of_the_same_system():
    base = load_spec(REGISTRY / "paper_baseline.json")
    c = derive(base)
    for name, check in (("frictionless_silo", "friction"), ("periodic_boundary", "periodic")):
        spec = load_spec(REGISTRY / f"{name}.json")
        assert spec.model_dump(exclude={"name", "description", "controls"}) == \
            base.model_dump(exclude={"name", "description", "controls"})
        ws = walls(spec, c, Geometry.of(spec), vibrating=True)
        if check == "friction":
            filling = walls(spec, c, Geometry.of(spec), vibrating=False)  # frictional while filling
            assert all((w.mu_s, w.mu_r) == (c.mu_s_pw, c.mu_r_pw) for w in filling)
            bottom, side, tube = ws
            assert (bottom.mu_s, bottom.mu_r, side.mu_s, side.mu_r) == (0, 0, 0, 0)
            assert (tube.mu_s, tube.mu_r) == (c.mu_s_pw, c.mu_r_pw)
        else:
            assert len(ws) == 2  # bottom and tube; no side wall
            assert domain(Geometry.of(spec), 6e-4).periodic == (True, True, False)


def test_filling_levels_both_surfaces(tiny_run):
    ts = xr.open_dataset(tiny_run / "timeseries.nc")
    d = load_spec(TINY).particles.diameter
    first = ts.isel(time=0)
    assert abs(float(first.capillary_rise)) < d  # levelled: same height inside and out
    assert float(first.column_height) > load_spec(TINY).tube.bottom + 2 * d  # the tube is filled
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    assert snaps.sizes["particle"] == load_spec(TINY).particles.count


def test_run_writes_documented_outputs(tiny_run):
    spec = json.loads((tiny_run / "spec.json").read_text())
    assert spec["output"]["samples_per_period"] == 50 and spec["vibration"]["periods"] == 0.4
    assert {"taichi_dem", "taichi", "numpy", "python", "git_commit", "device"} <= set(
        json.loads((tiny_run / "versions.json").read_text()))
    assert json.loads((tiny_run / "status.json").read_text())["state"] == "complete"
    sizes = {"timeseries": {"time": 21}, "tracers": {"time": 21, "tracer": 3},
             "profiles": {"period": 0, "r2": 2},
             "snapshots": {"snapshot": 5, "particle": 1000},  # t/T = 0, .1, .2, .3, .4
             "fields": {"period": 0, "r": 5, "z": 50, "z_tube": 55},
             "frames": {"frame": 5}, "contacts": {"snapshot": 5}}  # ten frames per period
    for name in FILES:
        ds = xr.open_dataset(tiny_run / f"{name}.nc")
        for dim, size in sizes[name].items():
            assert ds.sizes[dim] == size, (name, dim)
            assert dim in ds.coords
        for var in ds.variables.values():
            assert var.attrs.get("units") and var.attrs.get("long_name"), (name, var.name)
    ts = xr.open_dataset(tiny_run / "timeseries.nc")
    for var in ("tube_z", "tube_vz", "column_height", "bed_height", "capillary_rise", "tube_mean_vz",
                "kinetic_energy", "contacts"):
        assert np.isfinite(ts[var]).all(), var
    vib = load_spec(TINY).vibration
    np.testing.assert_allclose(ts.tube_z, vib.amplitude * np.sin(2 * np.pi * vib.frequency * ts.time), atol=1e-15)
    tr = xr.open_dataset(tiny_run / "tracers.nc")
    assert np.all(np.diff(tr.tracer_z0.values) > 0)  # bottom to top
    np.testing.assert_array_equal(tr.z.isel(time=0), tr.tracer_z0)
    assert (tr.tracer_set == 0).all() and (tr.tracer_period == 0.0).all()  # one set, chosen at t = 0
    pr = xr.open_dataset(tiny_run / "profiles.nc")  # bins of equal width in r, area-weighted centres
    edges = np.linspace(0.0, 1.0, 3) * (1.0 - 0.5 * load_spec(TINY).particles.diameter / 0.003)
    np.testing.assert_allclose(pr.r2, 0.5 * (edges[:-1] ** 2 + edges[1:] ** 2))


def test_profiles_are_written_once_per_period(analysis_run):
    pr = xr.open_dataset(analysis_run / "profiles.nc")
    assert pr.sizes["period"] == 1 and pr.samples.sum() > 0
    assert np.isfinite(pr.mean_vz).all()


def read_all(run_dir):
    out = {}
    for name in FILES:
        with netCDF4.Dataset(run_dir / f"{name}.nc") as ds:
            for var in ds.variables:
                out[f"{name}/{var}"] = np.asarray(ds[var][:])
    return out


def test_kill9_then_resume_equals_uninterrupted(tiny_run, tmp_path):
    out = tmp_path / "killed"
    proc = run_cli("--out", str(out), "--set", PERIODS, wait=False)
    deadline = time.time() + 600
    while not (out / "checkpoint.npz").exists():
        assert proc.poll() is None, proc.stderr.read()
        assert time.time() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert json.loads((out / "status.json").read_text())["state"] == "running", "finished before the kill"
    res = run_cli("--out", str(out), "--set", PERIODS)
    assert res.returncode == 2 and "--resume" in res.stderr  # not without --resume
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.5", "--resume")
    assert res.returncode == 2 and "spec differs" in res.stderr  # a resume keeps its spec
    versions = (out / "versions.json").read_text()
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    assert [e["event"] for e in read_history(out)] == ["start", "resume"]  # appended, not rewritten
    assert (out / "versions.json").read_text() == versions  # the start's code, kept
    a, b = read_all(tiny_run), read_all(out)
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), key  # no duplicated, no missing samples; bitwise


def test_complete_run_is_not_overwritten_without_force(tiny_run):
    before = {p.name: p.stat().st_mtime_ns for p in tiny_run.iterdir()}
    res = run_cli("--out", str(tiny_run), "--set", PERIODS)
    assert res.returncode == 2 and "--force" in res.stderr and "Traceback" not in res.stderr
    assert {p.name: p.stat().st_mtime_ns for p in tiny_run.iterdir()} == before
    # a requeued job's --resume of the complete run: nothing to do, exit 0, nothing touched
    res = run_cli("--out", str(tiny_run), "--set", PERIODS, "--resume")
    assert res.returncode == 0 and "complete, nothing to resume" in res.stderr, res.stderr
    assert {p.name: p.stat().st_mtime_ns for p in tiny_run.iterdir()} == before


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d["tube"].update(colour=1), "tube.colour"),
    (lambda d: d["tube"].update(inner_diameter=0.012), "tube.inner_diameter"),
    (lambda d: d["particles"].update(count=50), "particles.count"),
    (lambda d: d["vibration"].update(amplitude=0.02), "vibration.amplitude"),
    (lambda d: d.pop("tube"), "tube"),
    (lambda d: d["output"].update(samples_per_period=10), "output.samples_per_period"),
])
def test_bad_input_one_message_exit_2(tmp_path, edit, needle):
    res = run_cli("--out", str(tmp_path / "r"), spec=edited_spec(tmp_path, TINY, edit))
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1
    assert not (tmp_path / "r").exists()


def test_malformed_json_exit_2(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{")
    res = run_cli(spec=path)
    assert res.returncode == 2 and "malformed JSON" in res.stderr and "Traceback" not in res.stderr


def test_contact_overflow_fails_the_run_with_reason(tmp_path, cache_dir):
    out = tmp_path / "overflow"
    res = run_cli("--out", str(out), "--set", "numerics.contact_capacity=4")
    assert res.returncode == 1 and "contact_capacity" in res.stderr and "Traceback" not in res.stderr
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "failed" and "contact_capacity" in status["reason"]


def test_periodic_control_runs_and_keeps_particles_in_the_cell(tmp_path, cache_dir):
    out = tmp_path / "periodic"
    res = run_cli("--out", str(out), "--set", "controls.periodic_lateral=true", "--set", "vibration.periods=0.1")
    assert res.returncode == 0, res.stderr
    sn = xr.open_dataset(out / "snapshots.nc")
    half = Geometry.of(load_spec(TINY, ["controls.periodic_lateral=true"])).half_width
    assert sn.sizes["particle"] == 1000
    assert float(np.abs(sn.x).max()) <= half and float(np.abs(sn.y).max()) <= half
    # particles outside the silo's circle exist: the side wall is gone
    assert float(np.hypot(sn.x, sn.y).max()) > 0.5 * load_spec(TINY).silo.diameter


def test_outputs_readable_while_the_run_writes(tmp_path, cache_dir):
    """A reader holding the files open must not make the run fail."""
    out = tmp_path / "busy"
    proc = run_cli("--out", str(out), "--set", PERIODS, wait=False)
    opened, deadline = [], time.time() + 600
    while proc.poll() is None and time.time() < deadline:
        if (out / "timeseries.nc").exists():
            try:
                opened.append(xr.open_dataset(out / "timeseries.nc"))  # kept open on purpose
                n = opened[-1].sizes["time"]
            except (OSError, KeyError, ValueError):
                n = None
            if n:
                float(opened[-1].column_height[n - 1])
        time.sleep(0.05)
    assert proc.wait() == 0, proc.stderr.read()
    assert len(opened) > 3
    for ds in opened:
        ds.close()
    assert json.loads((out / "status.json").read_text())["state"] == "complete"


def test_thread_count_does_not_change_the_result(tiny_run, tmp_path):
    """One thread (pouring its own packing) against the session's run on two threads."""
    out = tmp_path / "one_thread"
    env_cache = tmp_path / "own-cache"
    res = run_cli("--out", str(out), "--set", PERIODS, "--threads", "1", "--cache", str(env_cache))
    assert res.returncode == 0, res.stderr
    a, b = read_all(tiny_run), read_all(out)
    for key in a:
        assert np.array_equal(a[key], b[key]), key

"""The registry inside the package (catalog, ``taichi-dem registry``), and the cost of a run
before it starts (cost.py, ``--dry-run``)."""

import json
import subprocess
import sys

import pytest

from taichi_dem.apps import catalog, cost
from taichi_dem.model.spec import SpecError, load_spec

from conftest import ROOT, TINY


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "taichi_dem", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def test_every_registry_file_is_an_entry_found_by_name_key_or_checkout_path(tmp_path):
    files = sorted(p for p in (ROOT / "taichi_dem" / "registry").rglob("*.json") if p.name != "schema.json")
    found = catalog.entries()
    assert [e.path.resolve() for e in found] == [p.resolve() for p in files]
    assert len({e.name for e in found}) == len(found)  # names are unique
    for e in found:
        assert catalog.find(e.name) == e == catalog.find(e.key) == catalog.find(f"registry/{e.key}.json")
    assert (ROOT / "registry").resolve() == catalog.registry_dir().resolve()  # the checkout's link
    with pytest.raises(SpecError, match=r"quick_baselin: no such file.*closest: quick_baseline"):
        catalog.resolve("quick_baselin")
    mine = tmp_path / "quick_baseline"  # a file of that name wins over the entry
    mine.write_text("{}")
    assert catalog.resolve(str(mine)) == mine


def test_copy_points_at_the_packaged_schema_loads_and_never_overwrites(tmp_path):
    dest = catalog.copy("deep_baseline", tmp_path / "mine.json")
    data = json.loads(dest.read_text())
    assert data["$schema"] == catalog.schema_path().as_uri() and catalog.schema_path().is_file()
    assert load_spec(dest).model_dump() == load_spec(catalog.find("deep_baseline").path).model_dump()
    dest.write_text("kept")
    with pytest.raises(SpecError, match="already exists"):
        catalog.copy("quick_baseline", dest)
    assert dest.read_text() == "kept"
    sweep = json.loads(catalog.copy("tube_diameter_quick", tmp_path / "sweep.json").read_text())
    assert (tmp_path / sweep["base"]).is_file()  # made absolute: the copy runs from anywhere


def test_registry_commands_from_an_empty_directory(tmp_path):
    res = cli("registry", "list", "--cache", str(tmp_path / "cache"), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for e in catalog.entries():
        assert e.name in res.stdout
    assert "paper_baseline" in res.stdout and "200,000" in res.stdout and "unknown" in res.stdout
    res = cli("registry", "show", "quick_baseline", cwd=tmp_path)
    assert res.returncode == 0 and json.loads(res.stdout)["name"] == "quick_baseline"
    res = cli("registry", "copy", "nosuch", "x.json", cwd=tmp_path)
    assert res.returncode == 2 and "no registry entry" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x.json").exists()


def test_dry_run_checks_and_prints_the_cost_and_writes_nothing(tmp_path):
    cache = tmp_path / "cache"
    res = subprocess.run([sys.executable, "-m", "taichi_dem.run", "quick_baseline", "--dry-run", "--cache",
                          str(cache), "--out", str(tmp_path / "out")], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "5,000 particles, 3 periods, 72,750 steps" in res.stdout and "snapshots.nc" in res.stdout
    assert "estimated wall time: unknown (no rate measured yet" in res.stdout
    assert not (tmp_path / "out").exists() and not cache.exists()
    bad = subprocess.run([sys.executable, "-m", "taichi_dem.run", str(TINY), "--dry-run", "--set",
                          "filling.method=file", "--set", f"filling.file={tmp_path / 'missing.csv'}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "filling.file: cannot read" in bad.stderr and "Traceback" not in bad.stderr


def test_measure_times_a_dense_bed_records_it_and_estimates_from_it(tmp_path):
    """On a machine with no rate yet, ``--dry-run --measure`` gives an estimate: the tiny
    spec's system as a dense bed, timed, its record in rates.json the only file written; the
    estimate is its steps at that rate plus its start-up (the pour unknown: none measured)."""
    cache = tmp_path / "cache"
    res = subprocess.run([sys.executable, "-m", "taichi_dem.run", str(TINY), "--dry-run", "--measure", "--threads",
                          "1", "--cache", str(cache)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "measured: " in res.stdout and "Starting on arch" not in res.stdout  # Taichi's start on stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["cache", cost.RATES]
    (rec,) = json.loads((cache / cost.RATES).read_text())
    spec = load_spec(TINY)
    assert rec["source"] == cost.DENSE_BED and rec["particles"] == spec.particles.count and rec["threads"] == 1
    assert rec["particle_steps_per_s"] > 0 and rec["startup_s"] > 0
    plan = cost.Plan.of(spec)
    est = plan.particles * plan.steps / rec["particle_steps_per_s"] + rec["startup_s"]
    assert f"estimated wall time: {cost.duration(est)} (" in res.stdout and "(a dense bed, --measure)" in res.stdout
    assert "the pour not included" in res.stdout
    bad = subprocess.run([sys.executable, "-m", "taichi_dem.run", str(TINY), "--measure"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "--measure: only with --dry-run" in bad.stderr and "Traceback" not in bad.stderr


def test_estimate_uses_this_machines_nearest_record_and_warns_past_a_day(tmp_path):
    spec = load_spec(catalog.find("paper_baseline").path)
    plan = cost.Plan.of(spec)
    assert plan.steps == 3_395_000 and plan.particles == 200_000
    key = cost.machine_key("cpu", 2, "float64")
    assert cost.estimate(spec, plan, key, tmp_path, poured=True).seconds is None
    cost.record_rate(tmp_path, {**key, "threads": 1}, 200_000, 1, 1.0, None)    # another thread count only:
    guide = cost.estimate(spec, plan, key, tmp_path, poured=True)               # used, and said to be
    assert guide.seconds == pytest.approx(3_395_000 / 1.0) and "measured with 1 threads, none yet with 2" in guide.how
    cost.record_rate(tmp_path, key, 5_000, 1_000, 1.0, pour_seconds=50.0)       # 5e6 particle-steps/s
    cost.record_rate(tmp_path, key, 100_000, 100, 10.0, pour_seconds=None)      # 1e6: nearer 200,000
    est = cost.estimate(spec, plan, key, tmp_path, poured=False)
    assert est.seconds == pytest.approx(200_000 * 3_395_000 / 1e6 + 200_000 * 50.0 / 5_000)
    assert "1e+06 particle-steps/s measured on 100,000" in est.how
    assert cost.estimate(spec, plan, key, tmp_path, poured=True).seconds == pytest.approx(679_000)
    assert cost.duration(157.4) == "2 min 37 s" and cost.duration(30) == "30 s"
    cost.record_rate(tmp_path, key, 150_000, 100, 10.0, None, startup_seconds=40.0)  # 1.5e6, its start-up
    est = cost.estimate(spec, plan, key, tmp_path, poured=True)
    assert est.seconds == pytest.approx(200_000 * 3_395_000 / 1.5e6 + 40.0) and "40 s of start-up" in est.how
    warning = cost.long_run_warning(spec, "cpu", 2, tmp_path)
    assert warning and "days" in warning and "--resume" in warning
    dense = cost.estimate(spec, plan, key, tmp_path / "dense", poured=True)
    assert dense.seconds is None
    cost.record_rate(tmp_path / "dense", key, 200_000, 100, 10.0, None, source=cost.DENSE_BED)  # 2e6
    cost.record_rate(tmp_path / "dense", key, 200_000, 100, 5.0, None, source=cost.DENSE_BED)   # 4e6, newer
    assert "4e+06 particle-steps/s measured on 200,000 particles (a dense bed, --measure)" in \
        cost.estimate(spec, plan, key, tmp_path / "dense", poured=True).how  # the newest of its kind
    cost.record_rate(tmp_path / "dense", key, 200_000, 100, 20.0, None)  # a run's 1e6 at the same count wins
    assert cost.estimate(spec, plan, key, tmp_path / "dense", poured=True).seconds == pytest.approx(679_000)
    (tmp_path / cost.RATES).write_text("not json")  # a damaged record is no estimate, not a failure
    assert cost.estimate(spec, plan, key, tmp_path, poured=True).seconds is None


def test_disk_estimate_matches_a_written_run(analysis_run):
    spec = load_spec(analysis_run / "spec.json")
    plan = cost.Plan.of(spec)
    disk = cost.disk_bytes(spec, plan, cost.slots_per_particle("cpu"))
    for name, within in (("snapshots.nc", 1.5), ("timeseries.nc", 3.0), ("tracers.nc", 3.0)):  # small files:
        written = (analysis_run / name).stat().st_size  # HDF5's chunks and metadata dominate
        assert written / within < disk[name] < written * within, (name, disk[name], written)
    checkpoint = (analysis_run / "checkpoint.npz").stat().st_size  # the particle state and slots, counted
    assert checkpoint / 1.5 < disk["checkpoint.npz (x 2)"] / 2 < checkpoint, checkpoint  # from the layout

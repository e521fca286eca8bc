"""Damaged files and concurrent processes (README, Reliability): one writer per run
directory, checkpoints that fall back to the previous one, a packing cache that heals,
SIGTERM and a full disk, each ending in one message and a run that can go on."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
from test_run import read_all

from taichi_dem.experiment.filling import cache_key
from taichi_dem.model.spec import load_spec
from taichi_dem.recording.atomic import load_arrays
from taichi_dem.recording.lock import DirLock, Locked, holder_alive, read_holder
from taichi_dem.recording.rundir import read_history

from conftest import PERIODS, ROOT, TINY, run_cli


def wait_for(path, proc, deadline=600):
    end = time.time() + deadline
    while not path.exists():
        assert proc.poll() is None, proc.stderr.read()
        assert time.time() < end
        time.sleep(0.02)


def dead_pid() -> int:
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(proc.stdout)


def killed_after_last_checkpoint(tiny_run, out):
    """A copy of the complete run as a kill -9 after its last checkpoint leaves it: status
    running, the lock's record naming the dead process."""
    shutil.copytree(tiny_run, out)
    (out / "status.json").write_text(json.dumps({"state": "running"}))
    pid = dead_pid()
    (out / "run.lock").write_text(json.dumps({"pid": pid, "host": os.uname().nodename, "started": "earlier"}))
    return pid


def flip_middle_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(data))


def truncate_to_half(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def assert_equal_outputs(a, b):
    a, b = read_all(a), read_all(b)
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def test_a_second_process_is_refused_and_the_first_completes(tiny_run, tmp_path):
    out = tmp_path / "busy"
    first = run_cli("--out", str(out), "--set", PERIODS, wait=False)
    wait_for(out / "checkpoint.npz", first)
    first.send_signal(signal.SIGSTOP)  # hold it mid-run, its lock held
    try:
        for flag in ("--resume", "--force"):
            res = run_cli("--out", str(out), "--set", PERIODS, flag)
            assert res.returncode == 2 and f"in use by PID {first.pid}" in res.stderr, res.stderr
            assert "Traceback" not in res.stderr
    finally:
        first.send_signal(signal.SIGCONT)
    assert first.wait() == 0, first.stderr.read()
    assert_equal_outputs(tiny_run, out)  # as if alone
    assert read_holder(out / "run.lock") is None  # released: the record emptied


def test_the_lock_names_a_live_holder_and_takes_over_a_dead_ones(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from taichi_dem.recording.lock import DirLock; "
                               f"DirLock({str(tmp_path)!r}).acquire(); print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(Locked, match=f"in use by PID {holder.pid} on host"):
            DirLock(tmp_path).acquire()
        assert holder_alive(read_holder(tmp_path / "run.lock"))
    finally:
        holder.kill()
        holder.wait()
    lock = DirLock(tmp_path)  # the OS released the dead holder's lock; its record is left
    stale = lock.acquire()
    assert stale["pid"] == holder.pid and holder_alive(stale) is False
    assert read_holder(tmp_path / "run.lock")["pid"] == os.getpid()
    lock.release()


@pytest.mark.parametrize("damage", [truncate_to_half, flip_middle_byte])
def test_a_damaged_checkpoint_resumes_from_the_previous_one(tiny_run, tmp_path, damage):
    out = tmp_path / "damaged"
    pid = killed_after_last_checkpoint(tiny_run, out)
    damage(out / "checkpoint.npz")
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    warning = f"{out / 'checkpoint.npz'}: damaged"
    assert warning in res.stderr and "continuing from the previous checkpoint" in res.stderr, res.stderr
    log = (out / "run.log").read_text()
    assert warning in log and f"took over the lock of PID {pid}" in log
    assert (out / "checkpoint.npz.damaged").exists()
    assert_equal_outputs(tiny_run, out)


def test_no_usable_checkpoint_exits_2_naming_both(tiny_run, tmp_path):
    out = tmp_path / "both"
    killed_after_last_checkpoint(tiny_run, out)
    truncate_to_half(out / "checkpoint.npz")
    flip_middle_byte(out / "checkpoint.prev.npz")
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert "checkpoint.npz: damaged" in res.stderr and "checkpoint.prev.npz: damaged" in res.stderr
    assert "--force" in res.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


@pytest.mark.parametrize("name, damage, needle", [
    ("spec.json", lambda p: p.write_text("{"), "spec.json: cannot read"),
    ("timeseries.nc", truncate_to_half, "timeseries.nc: damaged"),
])
def test_a_damaged_run_file_on_resume_exits_2_naming_it(tiny_run, tmp_path, name, damage, needle):
    out = tmp_path / "file"
    killed_after_last_checkpoint(tiny_run, out)
    damage(out / name)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_a_damaged_cache_entry_is_moved_aside_and_poured_again(tmp_path, cache_dir, tiny_run):
    spec = load_spec(TINY)
    entry = f"fill-{cache_key(spec)}.npz"
    own = tmp_path / "cache"
    own.mkdir()
    shutil.copy(cache_dir / entry, own / entry)
    flip_middle_byte(own / entry)
    out = tmp_path / "healed"
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.02", "--cache", str(own))
    assert res.returncode == 0, res.stderr
    moved = f"{own / entry}: damaged"
    assert moved in res.stderr and f"moved aside to {own / entry}.damaged" in res.stderr, res.stderr
    assert moved in (out / "run.log").read_text() and (own / f"{entry}.damaged").exists()
    poured, original = load_arrays(own / entry), load_arrays(cache_dir / entry)  # verified
    assert np.array_equal(poured["x"], original["x"])  # the same bed


def _can_mount_tmpfs(tmp_path) -> bool:
    probe = tmp_path / "probe"
    probe.mkdir()
    res = subprocess.run(["unshare", "-m", "sh", "-c", f"mount -t tmpfs -o size=64k tmpfs {probe}"],
                         capture_output=True)
    return res.returncode == 0


def run_on_small_disk(tmp_path, size_kb: int, name: str):
    """The tiny run on a tmpfs of ``size_kb`` KiB in a mount namespace of its own; the run
    directory is copied out after it ends. Returns the result and the copy."""
    disk, after = tmp_path / f"disk-{name}", tmp_path / f"after-{name}"
    disk.mkdir()
    after.mkdir()
    cmd = [sys.executable, "-m", "taichi_dem.run", str(TINY), "--quiet", "--out", str(disk / "run"), "--set", PERIODS,
           "--no-preflight"]  # the disk filling as the run goes (the preflight would refuse it: test_preflight.py)
    script = (f"mount -t tmpfs -o size={size_kb}k tmpfs {disk} && {{ {' '.join(cmd)}; rc=$?; "
              f"cp -a {disk / 'run'} {after}; exit $rc; }}")
    res = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, cwd=ROOT,
                         timeout=900)
    return res, after / "run"


def test_a_full_disk_ends_in_one_message_and_readable_outputs(tiny_run, tmp_path):
    if shutil.which("unshare") is None or not _can_mount_tmpfs(tmp_path):
        pytest.skip("needs a mount namespace (unshare -m) to mount a small tmpfs")
    ckpt = (tiny_run / "checkpoint.npz").stat().st_size
    outputs = sum(p.stat().st_size for p in tiny_run.glob("*.nc"))
    # room for the start, a checkpoint, half the outputs and the reserve (2 checkpoints + 1 MiB)
    res, run = run_on_small_disk(tmp_path, (3 * ckpt + (1 << 20) + outputs // 2) // 1024, "filling")
    errors = [line for line in res.stderr.splitlines() if line.startswith("error:")]
    assert res.returncode == 1 and len(errors) == 1 and "nearly full" in errors[0], res.stderr
    assert "Traceback" not in res.stderr
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "failed" and "nearly full" in status["reason"]
    for path in run.glob("*.nc"):
        with xr.open_dataset(path) as ds:
            ds.load()  # every output written before it is whole
    assert load_arrays(run / "checkpoint.npz")["sample"] > 0
    # a disk too small for the start: every write fails, the error handler's own included
    res, run = run_on_small_disk(tmp_path, 64, "full")
    errors = [line for line in res.stderr.splitlines() if line.startswith("error:")]
    assert res.returncode == 1 and len(errors) == 1 and "no space left" in errors[0], res.stderr
    assert "Traceback" not in res.stderr


def test_sigterm_checkpoints_and_resume_equals_uninterrupted(tiny_run, tmp_path):
    out = tmp_path / "terminated"
    proc = run_cli("--out", str(out), "--set", PERIODS, wait=False)
    wait_for(out / "checkpoint.npz", proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 1, err
    lines = [line for line in err.splitlines() if not line.startswith("[Taichi]")]
    assert len(lines) == 1 and lines[0].startswith("interrupted by SIGTERM after sample"), err
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "interrupted" and "--resume" in status["reason"]
    assert read_holder(out / "run.lock") is None
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    assert [e["event"] for e in read_history(out)] == ["start", "resume"]
    assert_equal_outputs(tiny_run, out)


def test_a_sweep_leaves_a_locked_run_alone_and_refuses_a_second_sweep(tmp_path):
    pytest.importorskip("dask.distributed")
    from taichi_dem.apps.sweep import execute_run

    run_dir = tmp_path / "sweep" / "run-a"
    lock = DirLock(run_dir)
    lock.acquire()
    try:
        res = execute_run(json.dumps({}), str(run_dir), 1, None)
    finally:
        lock.release()
    assert res["state"] == "locked" and f"in use by PID {os.getpid()}" in res["reason"]
    assert sorted(p.name for p in run_dir.iterdir()) == ["run.lock"]  # nothing started
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps({"name": "s", "base": str(TINY), "axes": {"vibration.amplitude": [0.002]}}))
    lock = DirLock(tmp_path / "sweep", "sweep.lock")
    lock.acquire()
    try:
        res = subprocess.run([sys.executable, "-m", "taichi_dem.sweep", str(sweep), "--out", str(tmp_path / "sweep"),
                              "--quiet"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    finally:
        lock.release()
    assert res.returncode == 2 and f"in use by PID {os.getpid()}" in res.stderr and "Traceback" not in res.stderr


def test_analysis_does_not_report_a_dead_run_as_running(tiny_run, tmp_path):
    """After a kill -9 status.json still says running; the analysis (load_run, the report's
    summary) says the run stopped, naming the remedy, and leaves a live run's state alone."""
    import analysis as an  # noqa: PLC0415

    out = tmp_path / "killed"
    killed_after_last_checkpoint(tiny_run, out)
    state = an.load_run(out).status["state"]
    assert state.startswith("stopped") and "--resume" in state, state
    assert json.loads((out / "status.json").read_text())["state"] == "running"  # the file untouched
    (out / "run.lock").write_text(json.dumps({"pid": os.getpid(), "host": os.uname().nodename, "started": "now"}))
    assert an.load_run(out).status["state"] == "running"  # a live holder: running it is

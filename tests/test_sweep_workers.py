"""A sweep survives a lost scheduler and a lost worker (issue 46): the sweep process killed
mid-run, started again, skips the complete run (its files untouched) and resumes the other;
the worker running that run killed in turn, Dask retries the task on a worker that resumes
it from its last checkpoint; the run's outputs equal an uninterrupted run's bit for bit
(benchmarks/bitwise_runs.py)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from taichi_dem.apps.sweep_spec import load_sweep_spec
from taichi_dem.recording.lock import DirLock, Locked, read_holder
from taichi_dem.recording.rundir import read_history, read_status

from conftest import ROOT, TINY, run_cli

pytest.importorskip("dask.distributed")
sys.path.insert(0, str(ROOT / "benchmarks"))
import bitwise_runs  # noqa: E402

TIMEOUT = 1800  # s, for each wait (a loaded machine is slow): the test fails rather than hangs


def start_sweep(path, out):
    return subprocess.Popen([sys.executable, "-m", "taichi_dem.sweep", str(path), "--out", str(out), "--workers", "2",
                             "--quiet"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(what, cond, *procs):
    deadline = time.time() + TIMEOUT
    while not cond():
        for p in procs:
            assert p.poll() is None, f"{what}: process ended ({p.returncode}): {p.stderr.read()}"
        assert time.time() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def complete(run_dir):
    try:
        return (read_status(run_dir) or {}).get("state") == "complete"
    except Exception:  # being replaced
        return False


def mtime(path):
    try:
        return path.stat().st_mtime_ns
    except FileNotFoundError:
        return None


def lock_free(run_dir):
    lock = DirLock(run_dir)
    try:
        lock.acquire(claim=False)
    except Locked:
        return False
    lock.release()
    return True


def parent_of(pid):
    with open(f"/proc/{pid}/stat") as f:
        return int(f.read().rsplit(")", 1)[1].split()[1])


@pytest.mark.slow  # its idle wall time is not measured yet (37 min on two loaded cores at nice 19)
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the run dies with its worker on Linux only")
def test_sweep_survives_a_killed_scheduler_and_a_killed_worker(tmp_path, cache_dir):
    sweep_file = tmp_path / "sweep.json"
    # two points of different lengths: the short run completes while the long one runs
    sweep_file.write_text(json.dumps({"name": "lost_worker", "base": str(TINY),
                                      "axes": {"vibration.periods": [0.1, 0.2]}}))
    _, runs = load_sweep_spec(sweep_file)
    short, long = sorted(runs, key=lambda r: r.spec.vibration.periods)
    out = tmp_path / "out"
    s_dir, l_dir = out / short.run_id, out / long.run_id
    ref_spec = tmp_path / "reference.json"  # the long point, uninterrupted, for the comparison
    ref_spec.write_text(json.dumps(long.spec.model_dump(mode="json")))
    ref = run_cli("--out", str(tmp_path / "reference"), spec=ref_spec, wait=False)
    procs = [ref]
    try:
        # 1. the scheduler dies: the whole sweep process killed, its runs with it
        sweep = start_sweep(sweep_file, out)
        procs.append(sweep)
        wait_for("the short run complete, the long one checkpointed",
                 lambda: complete(s_dir) and (l_dir / "checkpoint.npz").exists(), sweep)
        os.kill(sweep.pid, signal.SIGKILL)
        sweep.wait()
        wait_for("the runs' locks released (their processes gone with the sweep)",
                 lambda: lock_free(l_dir) and lock_free(s_dir))
        assert not complete(l_dir)
        before = {p: mtime(p) for p in s_dir.iterdir()}
        ckpt = mtime(l_dir / "checkpoint.npz")

        # 2. the sweep again; the worker running the long run killed after its next checkpoint
        sweep = start_sweep(sweep_file, out)
        procs.append(sweep)
        holder = {}
        wait_for("a checkpoint of the resumed run", lambda: mtime(l_dir / "checkpoint.npz") not in (ckpt, None)
                 and holder.update(read_holder(l_dir / "run.lock") or {}) is None and "pid" in holder, sweep)
        assert not complete(l_dir)
        worker = parent_of(holder["pid"])  # the run's process is a child of the worker's
        assert worker not in (sweep.pid, os.getpid())
        os.kill(worker, signal.SIGKILL)
        _, err = sweep.communicate(timeout=TIMEOUT)
        assert sweep.returncode == 0, err

        index = {r["run_id"]: r for r in json.loads((out / "sweep.json").read_text())["runs"]}
        assert index[short.run_id]["action"] == "skipped" and index[long.run_id]["action"] == "resumed"
        assert all(r["state"] == "complete" for r in index.values())
        assert {p: mtime(p) for p in s_dir.iterdir()} == before  # the complete run untouched
        assert [e["event"] for e in read_history(l_dir)] == ["start", "resume", "resume"]

        _, err = ref.communicate(timeout=TIMEOUT)
        assert ref.returncode == 0, err
        assert bitwise_runs.main([str(tmp_path / "reference"), str(l_dir)]) == 0
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()

"""Runs that share a filling cache: two processes asking for one cache key
at once → one pours, the other waits for its entry (and says so), and both start from
bitwise the same bed; a waiter whose pourer dies takes the lock over and pours itself; a
lock left by a dead process is taken over at once; a cache that cannot be locked is used
without a lock."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

from taichi_dem.experiment.filling import cache_key, lock_path, pour_lock
from taichi_dem.recording.lock import DirLock, read_holder

from conftest import ROOT, TINY, load_spec, run_cli

PERIODS = "vibration.periods=0.06"  # 3 samples, one checkpoint


def _wait_for(check, what: str, timeout: float = 300.0, procs=()):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if check():
            return
        for p in procs:
            if p.poll() is not None:
                raise AssertionError(f"{what}: process {p.pid} ended first ({p.returncode}): {p.stderr.read()[-2000:]}")
        time.sleep(0.2)
    raise AssertionError(f"{what}: not within {timeout} s")


def _log(run_dir):
    try:
        return (run_dir / "run.log").read_text()
    except OSError:
        return ""


def _entry(cache):
    return cache / f"fill-{cache_key(load_spec(TINY, [PERIODS]))}.npz"


# the first run: its pour waits (before settling) until the second run's log says it waits
HOLD_UNTIL_WAITED = """
import sys, time
from pathlib import Path
import taichi_dem.experiment.filling as filling
other_log, argv = Path(sys.argv[1]), sys.argv[2:]
settle = filling.settle
def held(*args, **kw):
    t0 = time.time()
    while time.time() - t0 < 300 and "waiting for" not in (other_log.read_text() if other_log.exists() else ""):
        time.sleep(0.2)
    filling.settle = settle
    return settle(*args, **kw)
filling.settle = held
from taichi_dem.apps.run import main
sys.exit(main(argv))
"""


def test_two_runs_on_one_cache_pour_once_and_start_from_bitwise_the_same_bed(tmp_path):
    cache, a, b = tmp_path / "cache", tmp_path / "a", tmp_path / "b"
    lock = lock_path(_entry(cache))
    first = subprocess.Popen([sys.executable, "-c", HOLD_UNTIL_WAITED, str(b / "run.log"), str(TINY), "--quiet",
                              "--out", str(a), "--cache", str(cache), "--set", PERIODS],
                             cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: (read_holder(lock) or {}).get("pid") == first.pid, "the first run holds the pour's lock",
                  procs=[first])
        second = run_cli("--out", str(b), "--cache", str(cache), "--set", PERIODS, wait=False)
        out_b, err_b = second.communicate(timeout=900)
        out_a, err_a = first.communicate(timeout=900)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 0, err_a[-2000:]
    assert second.returncode == 0, err_b[-2000:]
    log_a, log_b = _log(a), _log(b)
    assert "packing cached as" in log_a and "inserting" in log_a
    assert f"waiting for PID {first.pid} on host" in log_b, log_b
    assert "written while this run waited" in log_b and "inserting" not in log_b and "cached as" not in log_b
    assert read_holder(lock) is None  # released, its record emptied
    res = subprocess.run([sys.executable, "benchmarks/bitwise_runs.py", str(a), str(b)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "all identical" in res.stdout, res.stdout
    assert "checkpoint.npz: identical" in res.stdout and "timeseries.nc: identical" in res.stdout


# holds the pour's lock of a cache entry as a pourer does, until it is killed
HOLDER = """
import sys, time
from taichi_dem.recording.lock import DirLock
DirLock(sys.argv[1], sys.argv[2]).acquire()
print("held", flush=True)
time.sleep(900)
"""


def test_a_waiting_run_pours_the_bed_itself_when_the_pourer_is_killed(tmp_path):
    cache, out = tmp_path / "cache", tmp_path / "run"
    lock = lock_path(_entry(cache))
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(cache), lock.name], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        run = run_cli("--out", str(out), "--cache", str(cache), "--set", PERIODS, wait=False)
        _wait_for(lambda: f"waiting for PID {holder.pid}" in _log(out), "the run says it waits", procs=[run])
        status = json.loads((out / "status.json").read_text())
        assert status["state"] == "running" and f"PID {holder.pid}" in status["waiting_for"]
        os.kill(holder.pid, signal.SIGKILL)  # the pourer dies; its flock dies with it
        holder.wait(timeout=30)
        _, err = run.communicate(timeout=900)
    finally:
        if holder.poll() is None:
            holder.kill()
    assert run.returncode == 0, err[-2000:]
    log = _log(out)
    assert f"PID {holder.pid} on host" in log and "is gone (killed or crashed)" in log and "pouring it here" in log
    assert "packing cached as" in log and _entry(cache).exists()
    assert json.loads((out / "status.json").read_text())["state"] == "complete"


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_lock_left_by_a_dead_process_is_taken_over_at_once(tmp_path):
    import platform

    entry = tmp_path / "fill-0123.npz"
    pid = _dead_pid()
    lock_path(entry).write_text(json.dumps({"pid": pid, "host": platform.node(), "started": "earlier"}))
    heard = []
    t0 = time.monotonic()
    with pour_lock(entry, progress=lambda text, transient=False: heard.append(text)) as stale:
        assert stale["pid"] == pid
        assert read_holder(lock_path(entry))["pid"] == os.getpid()
    assert time.monotonic() - t0 < 5 and not any("waiting" in t for t in heard)
    assert read_holder(lock_path(entry)) is None


def test_a_waiter_says_so_and_takes_the_lock_when_the_holder_lets_go(tmp_path):
    entry = tmp_path / "fill-0123.npz"
    other = DirLock(tmp_path, lock_path(entry).name)
    other.acquire()  # flock: a second open file of the same process conflicts like another process
    heard, waited = [], []
    release = threading.Timer(1.5, other.release)
    release.start()
    t0 = time.monotonic()
    with pour_lock(entry, progress=lambda text, transient=False: heard.append(text), waiting=waited.append) as stale:
        assert stale is None  # released cleanly: no dead holder
    assert time.monotonic() - t0 >= 1.0
    assert heard and f"waiting for PID {os.getpid()}" in heard[0] and waited and str(os.getpid()) in waited[0]
    assert any("waited" in t for t in heard)


def test_a_cache_that_cannot_be_locked_is_used_without_a_lock(tmp_path):
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("")
    warned = []
    with pour_lock(blocker / "fill-0123.npz", warn=warned.append) as stale:
        assert stale is None
    assert warned and "pouring without it" in warned[0]

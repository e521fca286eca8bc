"""``python -m taichi_dem.sweep SWEEP.json [--scheduler ADDRESS] [--workers N] [--out DIR]
[--threads T]`` — run the expanded runs of a sweep on dask.distributed.

Without ``--scheduler`` a LocalCluster starts with ``--workers`` worker processes (default:
one per core, each run on ``--threads`` threads, default 1); with it, the runs go to that
scheduler — any Dask cluster, e.g. one made by dask-jobqueue on SLURM or PBS (docs/howto/dask-cluster.md).
Each run is ``python -m taichi_dem.run`` in a subprocess on a worker, writing to
``OUT/<run id>``: a complete run is skipped, an interrupted one (checkpoint present) is
resumed, a failed one is reported with its reason without stopping the others; one held by
another process (its run lock, taichi_dem/recording/lock.py) is left alone and reported. A second
sweep on the same ``OUT`` is refused (exit 2): ``OUT/sweep.lock``.
A worker that dies mid-run takes its run's process with it (Linux: PR_SET_PDEATHSIG), so the
run's lock is released; Dask retries the task on another worker (up to
``distributed.scheduler.allowed-failures`` times), which resumes the run from its last
checkpoint. A sweep started again after its own process died skips the complete runs and
resumes the others.
``OUT/sweep.json`` lists every run with its axis values and state.
"""

import json
import sys
import time
from pathlib import Path

from ..model.spec import SpecError
from .catalog import resolve
from .cli import fail, make_parser
from .sweep_spec import load_sweep_spec

LOCK_GRACE_S = 5.0  # how long a run's lock held by another process is waited for before it is left alone


def _die_with_parent(platform: str):
    """A preexec_fn that makes the run's process die (SIGKILL) when the worker thread that
    started it ends, however it ends: a worker killed mid-run must not leave its run going
    on, holding the run's lock, while Dask retries the task elsewhere. Linux only (prctl
    PR_SET_PDEATHSIG); elsewhere None (the run outlives a killed worker)."""
    if not platform.startswith("linux"):
        return None
    import ctypes
    import os
    import signal

    prctl = ctypes.CDLL(None, use_errno=True).prctl  # looked up here: the child only calls it
    parent = os.getpid()

    def set_pdeathsig():
        prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the worker died before the prctl took effect
            os._exit(1)

    return set_pdeathsig


def execute_run(spec_json: str, run_dir: str, threads: int, cache: str | None) -> dict:
    """Run (or skip, or resume) one run in a subprocess; runs on a Dask worker. The decision
    is taken under the run's lock, which the run itself then takes; a run held by another
    process is left alone ("locked")."""
    import subprocess as _sp
    import sys as _sys
    import time as _time
    from pathlib import Path as _Path

    from taichi_dem.recording.atomic import DamagedFile
    from taichi_dem.recording.lock import DirLock, Locked
    from taichi_dem.recording.rundir import has_checkpoint, read_status

    out = _Path(run_dir)
    lock = DirLock(out)
    deadline = _time.monotonic() + LOCK_GRACE_S
    while True:
        try:
            lock.acquire(claim=False)  # a look: the run records itself
            break
        except Locked as err:
            # a run whose worker just died may still be exiting (its lock not yet released)
            if _time.monotonic() >= deadline:
                return {"run_dir": run_dir, "action": "left alone", "state": "locked", "reason": str(err)}
            _time.sleep(0.1)
    try:
        try:
            status = read_status(out)
        except DamagedFile:
            status = {"state": "unknown"}
        if status and status.get("state") == "complete":
            return {"run_dir": run_dir, "action": "skipped", "state": "complete"}
        spec_file = out.parent / f"{out.name}.spec.json"
        spec_file.write_text(spec_json)
        resume = status is not None and has_checkpoint(out)
    finally:
        lock.release()
    cmd = [_sys.executable, "-m", "taichi_dem.run", str(spec_file), "--out", str(out), "--quiet",
           "--threads", str(threads)]
    cmd += ["--resume"] if resume else (["--force"] if status is not None else [])
    if cache:
        cmd += ["--cache", cache]
    res = _sp.run(cmd, capture_output=True, text=True, preexec_fn=_die_with_parent(_sys.platform))
    try:
        status = read_status(out) or {}
    except DamagedFile:
        status = {}
    reason = status.get("reason") or (res.stderr.strip().splitlines() or ["no output"])[-1]
    return {"run_dir": run_dir, "action": "resumed" if resume else "ran",
            "state": status.get("state", "failed"), "returncode": res.returncode,
            **({} if res.returncode == 0 else {"reason": reason})}


def parse(argv):
    p = make_parser(
        "taichi_dem.sweep", "sweep",
        "Expand a sweep file (a base entry, common overrides and axes) into runs, validate\n"
        "every run before anything starts, and run each as `run` on a dask.distributed\n"
        "worker in OUT/<run id>. A complete run is skipped, an interrupted one resumed from\n"
        "its checkpoint, a failed one reported without stopping the others; OUT/sweep.json\n"
        "lists every run. Needs the extra: pip install \"taichi_dem[sweep]\".",
        examples=[
            ("registry/sweeps/tube_diameter_quick.json --workers 2",
             "a LocalCluster of 2 workers, one thread per run, into runs/sweeps/tube_diameter_quick"),
            ("registry/sweeps/my_sweep.json --scheduler tcp://10.0.0.5:8786 --out /scratch/me/sweep",
             "the runs on a running Dask cluster (e.g. dask-jobqueue on SLURM)"),
        ],
        exit_codes=[(0, "every run complete"),
                    (1, "at least one run failed (OUT/sweep.json gives the reason of each)"),
                    (2, "bad input (the sweep file or an expanded run; nothing ran) or dask.distributed "
                        "not installed")])
    p.add_argument("sweep", help="sweep spec (see registry/sweeps/)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core)")
    p.add_argument("--threads", type=int, default=1, help="CPU threads per run (default 1)")
    p.add_argument("--out", type=Path, help="sweep directory (default runs/sweeps/<name>)")
    p.add_argument("--cache", help="filling cache shared by the runs")
    p.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
    return p.parse_args(argv)


def write_index(out: Path, sweep, runs, results: dict) -> None:
    index = {"name": sweep.name, "description": sweep.description, "axes": list(sweep.axes),
             "runs": [{"run_id": r.run_id, "point": r.point, **results.get(r.run_id, {"state": "pending"})}
                      for r in runs]}
    tmp = out / "sweep.json.tmp"
    tmp.write_text(json.dumps(index, indent=2))
    tmp.replace(out / "sweep.json")


def run_progress(out: Path, run_id: str) -> str:
    from ..recording.atomic import DamagedFile
    from ..recording.rundir import read_status, run_state

    try:
        st = read_status(out / run_id)
    except DamagedFile:
        st = None
    if st is None:
        return "queued"
    state = run_state(out / run_id)
    if state == "running" and "progress" in st:
        return f"{state} {100 * st['progress']:.0f}%"
    return f"{state} ({st.get('phase', '')})"


def main(argv=None) -> int:
    args = parse(argv)
    try:
        sweep, runs = load_sweep_spec(resolve(args.sweep))
    except SpecError as err:
        fail(str(err))
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        fail('sweeps need dask.distributed, an optional dependency: pip install "taichi_dem[sweep]"')
    out = args.out or Path("runs") / "sweeps" / sweep.name
    from ..recording.lock import DirLock, Locked

    lock = DirLock(out, "sweep.lock")
    try:
        lock.acquire()
    except Locked as err:
        fail(f"--out {err}")
    except OSError as err:
        fail(f"--out {out}: cannot take the sweep's lock ({err.strerror or err})")
    try:
        return run_all(args, sweep, runs, out)
    finally:
        lock.release()


def run_all(args, sweep, runs, out: Path) -> int:
    """The runs on the cluster; the index and the progress as they finish."""
    from dask.distributed import Client, LocalCluster, as_completed

    if args.scheduler:
        client = Client(args.scheduler)
    else:
        import os
        n = args.workers or os.cpu_count() or 1
        client = Client(LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None))
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    log(f"sweep {sweep.name}: {len(runs)} runs on {client.scheduler_info().get('address', args.scheduler)} "
        f"({len(client.scheduler_info()['workers'])} workers)")
    results: dict = {}
    write_index(out, sweep, runs, results)
    futures = {client.submit(execute_run, json.dumps(r.spec.model_dump(mode="json")), str((out / r.run_id).resolve()),
                             args.threads, args.cache, key=f"run-{r.run_id}", pure=False): r for r in runs}
    pending = set(futures)
    t0 = time.time()
    last = 0.0
    for fut in as_completed(list(futures)):
        r = futures[fut]
        pending.discard(fut)
        try:
            res = fut.result()
        except Exception as err:  # the worker itself failed: report, go on
            reason = f"{type(err).__name__}: {err}"
            if type(err).__name__ == "KilledWorker":  # lost more workers than allowed-failures allows
                reason += "; start the sweep again to resume it from its checkpoint"
            res = {"state": "failed", "action": "ran", "reason": reason}
        results[r.run_id] = {k: v for k, v in res.items() if k != "run_dir"}
        write_index(out, sweep, runs, results)
        point = ", ".join(f"{k}={v}" for k, v in r.point.items())
        msg = f"[{len(results)}/{len(runs)}] {r.run_id} ({point}): {res['action']}, {res['state']}"
        log(msg + (f": {res['reason']}" if res.get("reason") else ""))
        if pending and not args.quiet and time.time() - last > 5:
            log("  running: " + "; ".join(f"{futures[f].run_id} {run_progress(out, futures[f].run_id)}"
                                          for f in pending))
            last = time.time()
    client.close()
    failed = [k for k, v in results.items() if v["state"] != "complete"]
    log(f"sweep {sweep.name}: {len(runs) - len(failed)} complete, {len(failed)} failed, {time.time() - t0:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""``python -m taichi_dem.run SPEC.json [--out DIR] [--arch cpu|gpu|auto] [--resume] [--force]
[--set key=value ...]`` — the vibrated-tube run: fill (or reuse the cached packing), vibrate
the tube for ``vibration.periods`` periods, write NetCDF outputs and checkpoints.

One process writes a run directory at a time (taichi_dem/recording/lock.py); SIGTERM and SIGINT
finish the current sample, write a checkpoint and leave the status ``interrupted``.

Before it locks, allocates, pours or writes anything, the run compares its estimated peak
memory and disk with what the machine has (preflight.py) and refuses one that does not fit
(exit 2, one message); ``--no-preflight`` overrides it.

Exit codes: 0 complete, 1 the run failed or was interrupted (status.json says why; outputs
are kept), 2 bad input, a run directory it will not touch or cannot continue, or a run this
machine cannot hold.
"""

import contextlib
import errno
import json
import math
import re
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from ..model.spec import SpecError
from .cli import add_spec_arguments, fail, load_or_exit, make_parser, stdout_to_stderr


def parse(argv):
    p = make_parser(
        "taichi_dem.run", "run",
        "The vibrated-tube run: build the initial bed (or reuse the cached packing), vibrate\n"
        "the tube for vibration.periods periods, and write NetCDF outputs, checkpoints and\n"
        "status.json into the run directory. A progress bar on stderr shows samples,\n"
        "period, simulated time, steps/s, the current rise and the ETA.",
        examples=[
            ("registry/quick/quick_baseline.json", "the reduced baseline (3 periods) into runs/quick_baseline"),
            ("registry/quick/quick_baseline.json --resume", "continue an interrupted run from its last checkpoint"),
            ("registry/quick/quick_baseline.json --extend 6", "continue the complete 3-period run to 6 periods"),
            ("registry/deep/baseline.json --out runs/deep --threads 2 --set vibration.periods=5",
             "the deep case for 5 periods on 2 threads"),
            ("paper_baseline --dry-run --measure",
             "the paper system's cost on this machine before any run of it: a dense bed timed, then the estimate"),
        ],
        exit_codes=[(0, "the run is complete"),
                    (1, "the run failed or was interrupted (NaN, a particle leaving the domain, contact-slot "
                        "overflow, a bed that does not settle, a full disk; SIGTERM or SIGINT: the current "
                        "sample is finished and checkpointed; status.json says why, the outputs are kept)"),
                    (2, "bad input: the spec, a --set override, or the run directory: held by another "
                        "process (named), not a run, a complete run, or with no usable checkpoint or a "
                        "damaged output to continue from (named; the run's outputs are left as they were); "
                        "or a run this machine cannot hold (the preflight: its estimated peak memory or disk "
                        "against what the machine has, both named; nothing written)")])
    add_spec_arguments(p)
    p.add_argument("--out", type=Path, help="run directory (default runs/<spec name>)")
    p.add_argument("--arch", choices=("cpu", "cuda", "vulkan", "gpu", "auto"),
                   help="backend (default: numerics.arch): gpu = CUDA, else a Vulkan GPU; auto = a GPU, else the CPU")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--extend", type=float, metavar="PERIODS",
                   help="continue a complete run (same spec but vibration.periods) to PERIODS periods in all; "
                        "the result equals a run asked for PERIODS from the start")
    p.add_argument("--force", action="store_true", help="overwrite an existing run directory")
    p.add_argument("--dry-run", action="store_true",
                   help="check everything (the spec, filling.file) and print what the run will cost: particles, "
                        "steps, memory, disk per output file, and the wall time at the rate this machine measured "
                        "on its earlier runs; run nothing, write nothing")
    p.add_argument("--measure", action="store_true",
                   help="with --dry-run: first time a few hundred steps of the spec's system as a dense bed on this "
                        "machine (about a minute more for compiling), record the rate in the cache's rates.json "
                        "(the only file of taichi_dem's written; Taichi caches its compiled kernels) and estimate "
                        "from it")
    p.add_argument("--no-preflight", action="store_true",
                   help="start the run even if its estimated peak memory or disk (as --dry-run prints them) "
                        "exceeds what this machine has, and leave out the check at each checkpoint that the "
                        "disk holds what the rest of the run will write")
    p.add_argument("--cache", type=Path, help="filling cache (default $TAICHI_DEM_CACHE or ~/.cache/taichi_dem)")
    p.add_argument("--threads", type=int, help="CPU threads (default: numerics.cpu_threads, else all cores)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar or progress lines: warnings and errors only on stderr (run.log keeps every "
                        "event)")
    p.add_argument("-v", "--verbose", action="store_true", help="every progress update as a line of its own")
    return p.parse_args(argv)


def measure_here(spec, arch: str, threads: int | None, cache: Path) -> str:
    """``--dry-run --measure``: this machine's rate on the spec's system as a dense bed
    (calibrate.py), printed and recorded in the cache's rates.json; returns the backend."""
    from ..engine import backend
    from ..engine.neighbors import ContactOverflowError, DomainError
    from .calibrate import measure
    from .cost import DENSE_BED, machine_key, record_rate

    try:
        with stdout_to_stderr():
            used = backend.init(arch, threads)
            got = measure(spec)
    except backend.BackendError as err:
        fail(str(err))
    except (ContactOverflowError, DomainError, ValueError) as err:
        fail(f"--measure: the dense bed could not be stepped: {err}", code=1)
    print(f"measured: {got['steps_per_s']:.3g} steps/s, {got['particle_steps_per_s']:.3g} particle-steps/s over "
          f"{got['steps']} steps of a dense bed of {got['particles']:,} particles "
          f"(coordination {got['coordination']:.1f}), {got['startup_s']:.0f} s of start-up")
    try:
        record_rate(cache, machine_key(used, threads, spec.numerics.precision), got["particles"], got["steps"],
                    got["seconds"], None, got["startup_s"], source=DENSE_BED)
    except OSError as err:
        print(f"warning: could not record the rate in the cache ({err})", file=sys.stderr)
    return used


def _foreign(run_dir: Path) -> bool:
    """A directory with content that is not a run's."""
    from ..recording.lock import RUN_LOCK
    from ..recording.rundir import STATUS

    return run_dir.is_dir() and not (run_dir / STATUS).exists() and any(p.name != RUN_LOCK for p in run_dir.iterdir())


def lock_dir(run_dir: Path, force: bool, extend: bool):
    """Take the run directory's lock before anything is written (exit 2 naming the holder),
    not yet recorded in it (a refusal leaves the directory as it was); returns the lock and
    the record of a dead holder it took over (None if none)."""
    from ..recording.lock import RUN_LOCK, DirLock, Locked

    if not (run_dir / RUN_LOCK).exists():  # no lock file is left in a directory that is not a run's
        if extend and not run_dir.exists():
            fail(f"--extend: {run_dir} holds no complete run")
        if _foreign(run_dir) and not force:
            fail(f"--out {run_dir}: directory exists and does not hold a run; use --force to overwrite")
    lock = DirLock(run_dir)
    try:
        return lock, lock.acquire(claim=False)
    except Locked as err:
        fail(f"--out {err}")
    except OSError as err:
        fail(f"--out {run_dir}: cannot take the run directory's lock ({err.strerror or err})")


def prepare_dir(run_dir: Path, resume: bool, force: bool, extend: bool = False, stale: dict | None = None):
    """Check the run directory (locked by this process; ``stale``: the record of a dead
    holder it took over); returns the checkpoint (rundir.Checkpoint) to continue from when a
    resume or an extension applies, else None."""
    from ..recording.atomic import DamagedFile
    from ..recording.lock import describe
    from ..recording.rundir import clear, read_status

    try:
        status = read_status(run_dir)
        state = None if status is None else status["state"]
    except DamagedFile as err:
        status, state = {"state": "unknown"}, f"state unknown: {err}"
    if state == "running":  # this process holds the lock: the one that wrote it is gone
        state = (f"running when its process, {describe(stale)}, stopped: killed or crashed" if stale
                 else "running, but no process holds its lock")
    if extend:
        if status is None or status["state"] != "complete":
            fail(f"--extend: {run_dir} holds no complete run" + ("" if status is None else f" ({state}; use --resume)"))
        ckpt = _checkpoint(run_dir, "--extend")
        if ckpt is None:
            fail(f"--extend: {run_dir} has no final checkpoint (written by taichi_dem before 0.2)")
        return ckpt
    if status is None and _foreign(run_dir) and not force:
        fail(f"--out {run_dir}: directory exists and does not hold a run; use --force to overwrite")
    if status is not None:
        if force:
            clear(run_dir)
        elif status["state"] == "complete" and resume:  # a requeued job: its work is done
            print(f"{run_dir}: complete, nothing to resume (--extend N runs it N periods longer, --force "
                  "overwrites it)", file=sys.stderr)
            sys.exit(0)
        elif status["state"] == "complete":
            fail(f"--out {run_dir}: holds a complete run; use --resume (nothing to do), --extend or --force")
        elif not resume:
            fail(f"--out {run_dir}: holds an unfinished run ({state}); use --resume or --force")
        else:
            ckpt = _checkpoint(run_dir, "--resume")
            if ckpt is not None:
                return ckpt
            clear(run_dir)  # no checkpoint yet: nothing to keep
    return None


def _checkpoint(run_dir: Path, flag: str):
    from ..recording.rundir import CheckpointError, load_checkpoint

    try:
        return load_checkpoint(run_dir)
    except CheckpointError as err:
        fail(f"{flag}: {err}")


def stored_spec(run_dir: Path, flag: str) -> dict:
    """The spec.json of the run in ``run_dir`` (exit 2 if it cannot be read)."""
    path = run_dir / "spec.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        fail(f"{flag}: {path}: cannot read the spec the run started with ({type(err).__name__}: {err}); "
             f"start the run again with --force")


class DiskFull(RuntimeError):
    """Less free space where the run writes than it keeps in reserve."""


RESERVE_MARGIN = 1 << 20  # bytes kept free beyond twice a checkpoint


class Schedule:
    """Steps per sample, per period, and the sample indices of profiles, snapshots, checkpoints."""

    def __init__(self, spec, dt_max: float):
        out, vib = spec.output, spec.vibration
        period = 1.0 / vib.frequency
        self.per_sample = max(1, math.ceil(period / dt_max / out.samples_per_period))
        self.samples_per_period = out.samples_per_period
        self.dt = period / (self.per_sample * out.samples_per_period)  # <= dt of the spec
        self.total = int(round(vib.periods * out.samples_per_period))
        self.snapshot_every = max(1, int(round(out.snapshot_every_periods * out.samples_per_period)))
        self.checkpoint_every = max(1, int(round(out.checkpoint_every_periods * out.samples_per_period)))


def main(argv=None) -> int:
    args = parse(argv)
    spec = load_or_exit(args)
    from ..experiment.filling import FillError, check_inputs

    try:
        spec.require_system()
        check_inputs(spec)
    except (SpecError, FillError) as err:
        fail(f"{args.spec}: {err}")
    if args.measure and not args.dry_run:
        fail("--measure: only with --dry-run")
    if args.dry_run:
        from .cost import report, resolved

        arch, threads = args.arch or spec.numerics.arch, args.threads or spec.numerics.cpu_threads
        arch = measure_here(spec, arch, threads, cache_of(args)) if args.measure else resolved(arch)
        print(report(spec, arch, threads, cache_of(args))[0])
        from . import preflight

        want = preflight.need(spec, arch, args.out or Path("runs") / spec.name, cache_of(args))
        print("\n".join(preflight.summary(want, preflight.have(arch, want))))
        return 0
    from ..engine import backend
    from .interrupt import Interrupted, Signals

    try:
        arch = backend.choose(args.arch or spec.numerics.arch)[0]
    except backend.BackendError as err:
        fail(str(err))
    run_dir = args.out or Path("runs") / spec.name
    extend = args.extend is not None
    if extend and (args.resume or args.force):
        fail("--extend: not with --resume or --force")
    if not args.no_preflight:
        check_fits(spec, arch, run_dir, args)
    with Signals() as signals:
        lock = None
        try:
            lock, stale = lock_dir(run_dir, args.force, extend)
            ckpt = prepare_dir(run_dir, args.resume, args.force, extend, stale)
            changes = {}
            if ckpt is not None:
                spec, defaults = continued_spec(spec, run_dir, args)
                changes = {"spec_defaults": defaults, "layout_changes": checked_layout(spec, run_dir, ckpt, args)}
            lock.claim()
            with stdout_to_stderr():
                return execute(spec, run_dir, "extend" if extend else "resume" if ckpt else "start", args,
                               ckpt, stale, signals, {k: v for k, v in changes.items() if v})
        except Interrupted as err:
            fail(f"interrupted by {err.name}", code=1)
        finally:
            if lock is not None:
                lock.release()


def run(spec, out=None, *, overrides=(), resume: bool = False, extend: float | None = None, force: bool = False,
        cache=None, arch: str | None = None, threads: int | None = None, quiet: bool = True,
        preflight: bool = True) -> int:
    """The run command as a function (``from taichi_dem import run``): ``run(SPEC, OUT,
    overrides=["vibration.periods=1"])`` does what ``python -m taichi_dem.run SPEC --out OUT
    --set vibration.periods=1 -q`` does and returns its exit code (2 for bad input);
    ``preflight=False`` is ``--no-preflight``."""
    argv = [str(spec)] + (["--out", str(out)] if out is not None else [])
    for text in overrides:
        argv += ["--set", text]
    argv += ["--resume"] * resume + ["--force"] * force + ["-q"] * quiet + ["--no-preflight"] * (not preflight)
    for flag, value in (("--extend", extend), ("--cache", cache), ("--arch", arch), ("--threads", threads)):
        if value is not None:
            argv += [flag, str(value)]
    try:
        return main(argv)
    except SystemExit as err:  # the command line's clean errors
        return err.code if isinstance(err.code, int) else 1


def check_fits(spec, arch: str, run_dir: Path, args) -> None:
    """The preflight (preflight.py), before anything is locked, allocated, poured or
    written: exit 2 with one message if the run's estimated peak memory or disk exceeds
    what this machine has. A resume or an extension counts the run's engine only and what
    its files still lack; a --force start counts the files it deletes as free."""
    from ..recording.rundir import CHECKPOINT, PREVIOUS, STATUS
    from . import preflight

    continued = (args.resume or args.extend is not None) and any((run_dir / f).exists() for f in (CHECKPOINT, PREVIOUS))
    if args.extend is not None:
        spec = spec.model_copy(update={"vibration": spec.vibration.model_copy(update={"periods": args.extend})})
    frees = sum(preflight.files_in(run_dir).values()) if args.force and (run_dir / STATUS).exists() else 0
    try:
        want = preflight.need(spec, arch, run_dir, cache_of(args), continued)
        problems = preflight.shortfalls(want, preflight.have(arch, want, frees))
    except OSError as err:  # a figure that cannot be read: say so, do not refuse
        print(f"warning: preflight: could not compare the run's needs with this machine ({err})", file=sys.stderr)
        return
    if problems:
        fail(preflight.refusal(problems))


def cache_of(args) -> Path:
    """The filling cache of the command line: --cache, else $TAICHI_DEM_CACHE or ~/.cache/taichi_dem."""
    from ..experiment.filling import default_cache_dir

    return Path(args.cache or default_cache_dir())


def continued_spec(spec, run_dir: Path, args):
    """The spec of a resume (the run's own, exit 2 if it differs) or an extension (the run's,
    with the new vibration.periods), and the fields that the run's spec.json lacks (a run
    made before they existed), which take their defaults (spec.with_defaults): {dotted
    name: value}. A field the run's spec holds must be as the current spec has it."""
    from ..model.spec import with_defaults

    extend = args.extend is not None
    flag = "--extend" if extend else "--resume"
    stored = stored_spec(run_dir, flag)
    if extend:
        before = stored["vibration"]["periods"]
        if not args.extend > before:
            fail(f"--extend {args.extend:g}: the run in {run_dir} already has {before:g} periods")
        stored["vibration"]["periods"] = args.extend
        spec = spec.model_copy(update={"vibration": spec.vibration.model_copy(update={"periods": args.extend})})
    mine = spec.model_dump(mode="json")
    defaults = {}
    if stored != mine:
        try:
            stored, defaults = with_defaults(stored)
        except SpecError:
            pass  # a field this version no longer knows: named as a section that differs
    if stored != mine:
        changed = sorted(k for k in stored.keys() | mine.keys() if stored.get(k) != mine.get(k))
        fail(f"{flag}: the spec differs from the one the run in {run_dir} started with "
             f"(sections: {', '.join(changed)}){'; only vibration.periods may change' if extend else ''}")
    return spec, defaults


def checked_layout(spec, run_dir: Path, ckpt, args) -> list[str]:
    """The layout of the checkpoint ``ckpt`` against this code's for ``spec``
    (recording/layout.py): exit 2 naming what changed where this code cannot continue the
    run; the changes it can continue across (an output variable added, a dtype the file's
    own holds), for the history."""
    from ..experiment.system import checkpoint_layout
    from ..recording.layout import changes
    from ..recording.rundir import CheckpointError, stored_layout

    flag = "--extend" if args.extend is not None else "--resume"
    try:
        stored = stored_layout(ckpt, run_dir)
    except CheckpointError as err:
        fail(f"{flag}: {err}; start the run again with --force")
    refused, accepted = changes(stored, checkpoint_layout(spec))
    if refused:
        made = str(ckpt.state.get("code_version", "an earlier version"))
        fail(f"{flag}: {ckpt.path}: this code cannot continue the run from it, its layout (written by taichi_dem "
             f"{made}) differs from this code's: {'; '.join(refused)}; continue the run with the code that wrote it "
             f"(history.jsonl names its commit) or start it again with --force")
    return accepted


def execute(spec, run_dir: Path, event: str, args, ckpt, stale, signals, changes: dict | None = None) -> int:
    """The run in named steps (``VibratedRun``), under the one error policy (``_failure``).
    ``event``: start, resume or extend (the last two continue from ``ckpt``, a
    rundir.Checkpoint); ``stale``: the record of a dead process whose lock was taken over;
    ``signals``: the interrupt.Signals in force; ``changes``: what a continuation carries
    over (``spec_defaults``: the fields the run's spec lacked, ``layout_changes``: the
    checkpoint layout's accepted changes), recorded in its history entry and its log."""
    from ..engine import backend
    from ..recording.atomic import set_aside
    from ..recording.lock import describe
    from ..recording.rundir import append_history, versions, write_json, write_status
    from ..recording.runlog import NORMAL, QUIET, VERBOSE, RunLog

    log = RunLog(run_dir, QUIET if args.quiet else VERBOSE if args.verbose else NORMAL)
    device = args.arch or spec.numerics.arch
    try:
        if stale:
            log.warn(f"took over the lock of {describe(stale)}: that process is gone (killed or crashed)")
        for bad in ckpt.skipped if ckpt else ():  # moved aside: the next checkpoint keeps the good one as previous
            where = set_aside(bad.path) if bad.path.exists() else "not there"
            log.warn(f"{bad}: {where}; continuing from the previous checkpoint {ckpt.path}")
        device = backend.init(device, args.threads or spec.numerics.cpu_threads)
        write_json(run_dir / "spec.json", spec.model_dump(mode="json"))
        code, where = versions(), {"device": device, "device_name": backend.device_name()}
        if event == "start":
            write_json(run_dir / "versions.json", {**code, **where})
        changes = changes or {}
        entry = append_history(run_dir, event, code, backend=device, device_name=where["device_name"],
                               periods=spec.vibration.periods, **changes)
        log.event(f"{event}: {spec.name} on {device} ({backend.device_name()}), {spec.vibration.periods:g} periods, "
                  f"into {run_dir}")
        if changes.get("spec_defaults"):
            log.event("fields the run's spec.json lacks (added since the run began) take their defaults: "
                      + ", ".join(f"{k} = {v}" for k, v in changes["spec_defaults"].items()))
        for change in changes.get("layout_changes", ()):
            log.event(f"continued across a layout change: {change}")
        write_status(run_dir, "running", device=device, phase="filling")
        if event == "start":
            from .cost import long_run_warning

            warning = long_run_warning(spec, device, args.threads or spec.numerics.cpu_threads, cache_of(args))
            if warning:
                log.warn(warning)
        run = VibratedRun(spec, run_dir, device, args, log, signals)
        run.prepare()
        if event == "start":
            run.start(cache_of(args))
        else:
            run.restore(ckpt)
        run.open_files(entry)
        run.sample_loop()
        run.finish()
    except BaseException as err:  # noqa: BLE001 - every failure is reported by one policy
        return _failure(err, run_dir, device, spec, log)
    return 0


def _disk_full(err: BaseException, run_dir: Path) -> bool:
    """The error came of a full disk: ENOSPC or EDQUOT in its chain, or (NetCDF says only
    "HDF error") less than 1 MiB left where the run writes."""
    seen = err
    while seen is not None:
        if isinstance(seen, OSError) and seen.errno in (errno.ENOSPC, errno.EDQUOT):
            return True
        seen = seen.__cause__ or seen.__context__
    try:
        return shutil.disk_usage(run_dir).free < 1 << 20
    except OSError:
        return False


_OUT_OF_MEMORY = re.compile(r"out of (device |host |cuda )?memory|alloc|cannot allocate|insufficient memory", re.I)


def _out_of_memory(err: BaseException) -> bool:
    """The error came of memory that could not be had: a MemoryError, or a RuntimeError
    (Taichi's, when it cannot allocate a field) that says so, in its chain."""
    seen = err
    while seen is not None:
        if isinstance(seen, MemoryError) or (isinstance(seen, RuntimeError) and _OUT_OF_MEMORY.search(str(seen))):
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _keep_traceback(err: BaseException, run_dir: Path) -> str:
    """``err``'s traceback written to RUN_DIR/traceback.txt; the words that say where."""
    import traceback

    path = run_dir / "traceback.txt"
    try:
        path.write_text("".join(traceback.format_exception(err)))
        return f"traceback in {path}"
    except OSError as why:
        return f"no traceback: {path} could not be written ({why.strerror or why})"


def _failure(err: BaseException, run_dir: Path, device: str, spec, log) -> int:
    """The error policy: one message (stderr and run.log), status.json says why, the outputs
    are kept; exit code 2 for a damaged file the run cannot continue from, else 1 (a
    non-Exception other than an interrupt is re-raised). Only a failure that --resume can
    mend (a signal, a full disk, an unexpected error) suggests it; memory that could not be
    allocated or a spec that cannot run say what to change instead. Nothing here raises for
    a file it cannot write (a full disk): that file is left as it was."""
    from ..engine.neighbors import ContactOverflowError, DomainError
    from ..experiment.filling import FillError
    from ..model.geometry import Geometry
    from ..recording.atomic import DamagedFile
    from ..recording.rundir import write_status
    from .interrupt import Interrupted

    state, code = "failed", 1
    if isinstance(err, Interrupted):
        state = "interrupted"
        reason = f"interrupted by {err.name}{err.where}; continue with --resume"
    elif isinstance(err, DamagedFile):
        reason, code = f"{err}: the run cannot continue from its checkpoint; start it again with --force", 2
    elif isinstance(err, DomainError):
        geo = Geometry.of(spec)
        reason = (f"{err}. The domain reaches z = {geo.top:.4g} m (silo.bottom + silo.height) and the tube's top "
                  f"z = {geo.tube_z_hi:.4g} m at rest (tube.bottom + tube.length): raise silo.height, and "
                  f"tube.length if the column reached the tube's top")
    elif isinstance(err, (ContactOverflowError, FillError)):
        reason = str(err)
    elif isinstance(err, DiskFull):
        reason = f"{err}; free some space, then continue with --resume"
    elif isinstance(err, Exception) and _disk_full(err, run_dir):
        reason = (f"no space left on the device of {run_dir} ({type(err).__name__}: {err}); free some space, "
                  f"then continue with --resume (from the last checkpoint; the output file being written when "
                  f"the disk filled may be damaged)")
    elif isinstance(err, Exception) and _out_of_memory(err):  # --resume would allocate the same
        reason = (f"out of memory: {type(err).__name__}: {err} ({_keep_traceback(err, run_dir)}); resuming would "
                  f"need the same memory: lower particles.count or run it on a machine with more memory "
                  f"(--dry-run prints the run's peak memory and what this machine has), then start it again "
                  f"with --force")
    elif isinstance(err, (SpecError, ValueError)):  # the spec as it is cannot run: --resume would meet it again
        reason = (f"{type(err).__name__}: {err} ({_keep_traceback(err, run_dir)}); the spec cannot run as it is: "
                  f"change it, then start the run again with --force")
    elif isinstance(err, Exception):  # anything else: keep the outputs, say why, keep the traceback
        reason = f"{type(err).__name__}: {err} ({_keep_traceback(err, run_dir)}; continue with --resume)"
    else:
        raise err
    with contextlib.suppress(OSError):
        write_status(run_dir, state, device=device, reason=reason)
    if state == "interrupted":
        log.alert(reason)
    else:
        log.error(f"run failed: {reason}")
    return code


class VibratedRun:
    """One run's steps: ``prepare`` (constants, engine, observer, the recorders of its output
    files, recorders.py), ``start`` (fill and the first sample) or ``restore`` (from the
    checkpoint), ``open_files`` (outputs, truncated to the checkpoint on resume),
    ``sample_loop`` (steps, each sample's records, checkpoints, progress), ``finish``."""

    def __init__(self, spec, run_dir: Path, device: str, args, log, signals):
        self.spec, self.run_dir, self.device, self.args, self.log = spec, run_dir, device, args, log
        self.signals = signals  # interrupt.Signals: a SIGTERM or SIGINT asked for in the sample loop
        self.ckpt = None
        self.ckpt_bytes = 0  # the size of a checkpoint: the last one written, or the state's arrays
        self.k_ckpt = 0  # the sample of the last checkpoint written or continued from (0: none yet)
        self.bed = {}
        self.obs = {}
        self.t_start = time.perf_counter()
        self.pour_seconds = None  # the pour's wall time, if this start poured
        self.loop_start = None  # (wall clock, engine steps) after the loop's first sample (kernels compiled)
        self._state, self._state_revision = None, None  # state_now's read and the engine revision it holds
        self.monitor = None  # health.Monitor of the sample loop: its record after each checkpoint

    def prepare(self) -> None:
        from ..experiment.silo import wall_outlines
        from ..experiment.system import Geometry, build_engine, checkpoint_layout
        from ..model.constants import derive
        from ..model.drive import Drive
        from ..recording.observables import Observer
        from ..recording.rundir import write_json
        from ..recording.variables import written
        from .recorders import RECORDERS

        spec = self.spec
        write_json(self.run_dir / "walls.json", {"walls": wall_outlines(spec)})
        consts0 = derive(spec)
        self.sched = Schedule(spec, consts0.dt)
        self.consts = derive(spec.model_copy(update={"numerics": spec.numerics.model_copy(
            update={"dt_fraction": consts0.t_col / self.sched.dt})}))
        self.geo = Geometry.of(spec)
        self.drive = Drive.of(spec.vibration)
        self.engine = build_engine(spec, consts=self.consts)
        self.bins = spec.profile_bin_count()
        self.observer = Observer(self.engine, self.geo, self.consts.radius, self.bins)
        names = written(spec.output)
        self.recorders = [cls(self) for cls in RECORDERS if cls.file in names]
        self.layout = checkpoint_layout(spec)  # what each checkpoint records of its arrays and the outputs

    def start(self, cache) -> None:
        """Fill (or reuse the cached packing), switch the vibration on, take sample 0's
        observables and choose the first tracers."""
        from ..experiment.filling import fill
        from ..experiment.system import set_vibration
        from ..recording.rundir import write_status

        def waiting(holder: str) -> None:  # another run on this cache pours the same bed
            write_status(self.run_dir, "running", device=self.device, phase="filling",
                         waiting_for=f"{holder}, pouring the same bed into the filling cache")

        made, t0 = {}, time.perf_counter()
        start = fill(self.spec, cache, progress=self.log, warn=self.log.warn, waiting=waiting, made=made)
        self.pour_seconds = time.perf_counter() - t0 - made["waited_s"] if made["poured"] else None
        self.bed = {k: float(v) for k, v in start.items() if k.startswith("bed_")}
        start = {**start, "steps": np.int64(0), "last_rebuild": np.int64(0)}
        self.ckpt_bytes = sum(np.asarray(v).nbytes for v in start.values())
        self.engine.restore(start)
        set_vibration(self.engine, self.spec, self.consts, on=True)
        self.engine.refresh_forces()
        first = self.observer.sample(self.geo.tube_z_lo)
        self.observer.take_profile()  # the sample that chose the tracers is not a profile sample
        for recorder in self.recorders:
            recorder.started(start, first)
        self.k0 = 0

    def restore(self, checkpoint) -> None:
        """Continue from ``checkpoint`` (rundir.Checkpoint): engine, sample index, and each
        recorder's part (profile sums, field sums, tracers, the last column height)."""
        from ..experiment.system import set_vibration

        self.ckpt = ckpt = checkpoint.state
        self.ckpt_bytes = checkpoint.path.stat().st_size
        set_vibration(self.engine, self.spec, self.consts, on=True)
        self.engine.restore(ckpt)
        for recorder in self.recorders:
            recorder.restored(ckpt)
        self.k0 = self.k_ckpt = int(ckpt["sample"])
        self.log.event(f"continuing from the checkpoint at sample {self.k0} "
                       f"(period {self.k0 / self.sched.samples_per_period:g}, {checkpoint.path.name})")

    def open_files(self, entry: dict) -> None:
        """The output files, one per recorder (recorders.py): created with their attributes
        (source, history, references) on a start, appended to (history gains a line; records
        after the checkpoint dropped) on a resume or an extension, which first checks that
        each is there, readable and reaches the checkpoint (atomic.DamagedFile if not).
        ``entry``: this event's line of history.jsonl."""
        from ..recording.atomic import DamagedFile
        from ..recording.observables import __doc__ as observables_doc
        from ..recording.rundir import REFERENCES, check_outputs, source_text
        from ..recording.writers import open_outputs

        resumed = entry["event"] != "start"
        line = f"{entry['time']} {entry['event']}: {' '.join(map(str, entry['command']))} ({source_text(entry)})"

        spec, geo, vib = self.spec, self.geo, self.spec.vibration
        attrs = {"title": f"taichi_dem run {spec.name}", "Conventions": "CF-1.8",
                 "observables": observables_doc, "period_s": 1.0 / vib.frequency, "dt_s": self.consts.dt,
                 "tube_inner_radius_m": geo.tube_r_in, "tube_outer_radius_m": geo.tube_r_out,
                 "lateral_reach_m": geo.lateral_reach, "regime": spec.regime(),
                 "filling_method": spec.filling.method, "vibration_start": vib.start,
                 "vibration_amplitude_m": vib.amplitude, "vibration_frequency_Hz": vib.frequency,
                 "gravity_m_s2": spec.gravity, "source": source_text(entry), "history": line,
                 "references": REFERENCES, **self.bed}
        names = [r.file for r in self.recorders]
        if resumed:
            kept = {r.file: r.kept(self.k0, self.ckpt) for r in self.recorders}
            for name, count in check_outputs(self.run_dir, names).items():
                if count < kept[name]:
                    raise DamagedFile(self.run_dir / f"{name}.nc", f"{count} records, fewer than the {kept[name]} "
                                      f"the checkpoint at sample {self.k0} follows")
        sizes, ranges = {}, {}
        for recorder in self.recorders:
            sizes.update(recorder.sizes())
            ranges.update(recorder.ranges())
        self.files = files = open_outputs(self.run_dir, names, sizes, attrs, ranges)
        if not resumed:
            for recorder in self.recorders:
                recorder.begin(files[recorder.file])
            self.record(0)
        else:  # drop whatever was written after the checkpoint
            for name, f in files.items():
                f.truncate(kept[name])
            for f in files.values():
                f.add_history(line)

    # -- one sample ---------------------------------------------------------------------
    def tube_lo(self) -> float:
        """z of the tube's lower end now."""
        return self.geo.tube_z_lo + self.drive.offset(self.engine.time)

    def state_now(self) -> dict:
        """engine.get_state() of the current state, read once however many recorders ask and
        read again after any change (a step, a restore, a rebuild, a force refresh)."""
        if self._state_revision != self.engine.revision:
            self._state, self._state_revision = self.engine.get_state(), self.engine.revision
        return self._state

    def record(self, k: int) -> None:
        """Every recorder's records of sample ``k`` (each writes what falls due there)."""
        for recorder in self.recorders:
            recorder.record(self.files[recorder.file], k)

    def checkpoint(self, k: int) -> None:
        from ..recording.rundir import CHECKPOINT, save_checkpoint

        state = {**self.state_now(), "sample": np.int64(k)}
        for recorder in self.recorders:
            state.update(recorder.state())
        save_checkpoint(self.run_dir, state, self.layout)
        self.ckpt_bytes, self.k_ckpt = (self.run_dir / CHECKPOINT).stat().st_size, k
        self.log.note(f"checkpoint at sample {k} (period {k / self.sched.samples_per_period:g})")

    def sample(self, k: int) -> None:
        """Step to sample ``k`` and write what falls due there: the recorders' records, the
        checkpoint, the status."""
        from ..recording.rundir import write_status

        sched = self.sched
        self.engine.step(sched.per_sample)
        self.record(k)
        checkpointed = k % sched.checkpoint_every == 0 or k == sched.total  # the last: for --extend
        if checkpointed:
            self.checkpoint(k)
        if k == sched.total:  # after the checkpoint, so that an extension drops what is written here
            for recorder in self.recorders:
                recorder.ended(self.files[recorder.file], k)
        if checkpointed and self.monitor is not None:
            from .health import line

            try:
                self.log.note(line(self.monitor.at(k)))
            except Exception as err:  # noqa: BLE001 - a measure of health never stops the run
                self.log.warn(f"the run's health is no longer measured ({type(err).__name__}: {err})")
                self.monitor = None
        if k % sched.samples_per_period == 0 or checkpointed:
            write_status(self.run_dir, "running", device=self.device, phase="vibrating", progress=k / sched.total,
                         **self.health())

    def health(self) -> dict:
        """status.json's ``health``: the monitor's last record (health.py), if it has one."""
        last = self.monitor.last if self.monitor is not None else None
        return {} if last is None else {"health": last}

    def check_stop(self, k: int) -> None:
        """After sample ``k``: stop (``stop``) for a SIGTERM or SIGINT asked for, or for a
        disk with less free space than twice a checkpoint and 1 MiB: enough for one more
        sample and a checkpoint, so that no output is left half-written; and after a
        checkpoint written here (unless --no-preflight), for a disk with less free space than
        that reserve and what the rest of the run will write (``rest_bytes``)."""
        from .interrupt import Interrupted

        k_text = f" after sample {k} (period {k / self.sched.samples_per_period:g})"
        if self.signals.requested:
            self.stop(k, Interrupted(self.signals.requested, f"{k_text}, checkpoint written"))
        free, reserve = shutil.disk_usage(self.run_dir).free, 2 * self.ckpt_bytes + RESERVE_MARGIN
        if free < reserve:
            self.stop(k, DiskFull(f"the disk of {self.run_dir} is nearly full: {free / 1e6:.1f} MB free, less than "
                                  f"the {reserve / 1e6:.1f} MB a run keeps in reserve (twice a checkpoint and 1 MiB) "
                                  f"so that no output is left half-written; stopped{k_text} with a checkpoint"))
        if k == self.k_ckpt and k > self.k0 and not getattr(self.args, "no_preflight", False):
            rest = self.rest_bytes(k)
            if free < reserve + rest:
                self.stop(k, DiskFull(f"the disk of {self.run_dir} has {free / 1e6:.1f} MB free, less than the rest "
                                      f"of the run will write ({rest / 1e6:.1f} MB of outputs after sample {k}, "
                                      f"estimated) and the {reserve / 1e6:.1f} MB a run keeps in reserve; "
                                      f"stopped{k_text} with a checkpoint (--no-preflight goes on until the disk "
                                      f"is nearly full)"))

    def rest_bytes(self, k: int) -> int:
        """What the outputs will gain after sample ``k``: the uncompressed files by the
        variable table (cost.output_bytes_after), each compressed one at the rate it has
        grown so far."""
        from ..recording.variables import COMPRESSED
        from .cost import output_bytes_after

        rest = output_bytes_after(self.spec, k, self.sched)
        for name in COMPRESSED:
            path = self.run_dir / f"{name}.nc"
            with contextlib.suppress(OSError):
                rest += int(path.stat().st_size * (self.sched.total - k) / k)
        return rest

    def stop(self, k: int, err: BaseException) -> None:
        """A checkpoint at sample ``k`` (unless it has one, or is the start), then ``err``."""
        if k != self.k_ckpt:
            self.checkpoint(k)
        raise err

    def sample_loop(self) -> None:
        """The samples from the one after the start (or the checkpoint) to the end, with a
        progress bar; a SIGTERM or SIGINT or a disk running full stops it after the current
        sample (``check_stop``)."""
        from tqdm import tqdm

        from ..recording.rundir import write_status

        sched, engine, vib = self.sched, self.engine, self.spec.vibration
        write_status(self.run_dir, "running", device=self.device, phase="vibrating")
        tty = sys.stderr.isatty()  # in a pipe or a log file: a line every 30 s, not one per sample
        bar = tqdm(total=sched.total, initial=self.k0, unit="sample", disable=self.args.quiet, file=sys.stderr,
                   mininterval=0.1 if tty else 30.0, maxinterval=10.0 if tty else 60.0,
                   bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} samples [{elapsed}<{remaining}] {postfix}")
        from .health import Monitor

        t_wall, s_wall = time.perf_counter(), engine.steps
        try:
            self.monitor = Monitor(self)
            self.monitor.begin(self.k0)
        except Exception as err:  # noqa: BLE001 - a measure of health never stops the run
            self.log.warn(f"the run's health is not measured ({type(err).__name__}: {err})")
        try:
            with self.signals.deferred():
                self.check_stop(self.k0)
                for k in range(self.k0 + 1, sched.total + 1):
                    self.sample(k)
                    if k == self.k0 + 1:  # the rate recorded for estimates: after the kernels compiled
                        self.loop_start = (time.perf_counter(), engine.steps)
                    rate = (engine.steps - s_wall) / max(time.perf_counter() - t_wall, 1e-9)
                    bar.set_postfix_str(f"period {k / sched.samples_per_period:.2f}/{vib.periods:g}, "
                                        f"t = {engine.time:.4f} s, {rate:.0f} steps/s, "
                                        f"rise {self.obs['capillary_rise'] * 1e3:.2f} mm")
                    bar.update(1)
                    if k < sched.total:
                        self.check_stop(k)
        finally:
            bar.close()

    def finish(self) -> None:
        """status.json complete, and the summary: where the outputs are, the final
        period-mean rise, the wall time, what to run next."""
        from ..recording.rundir import write_status
        from .recorders import Timeseries

        write_status(self.run_dir, "complete", device=self.device, steps=self.engine.steps,
                     simulated_time=self.engine.time, regime=self.spec.regime(), **self.health())
        per = self.sched.samples_per_period
        periods = self.sched.total / per
        rise = Timeseries.mean_of_last(self.files, "capillary_rise", per)
        wall = time.perf_counter() - self.t_start
        self.log.event(f"complete: {periods:g} periods ({self.engine.steps} steps) in {wall / 60:.1f} min wall time; "
                       f"mean capillary rise over the {'last period' if periods >= 1 else 'run'} "
                       f"{rise * 1e3:.2f} mm ({rise / (2 * self.consts.radius):.1f} d)")
        self.log.event(f"outputs: {', '.join(sorted(p.name for p in self.run_dir.glob('*.nc')))} and run.log in "
                       f"{self.run_dir}")
        self.log.event(f"next: python -m analysis.report {self.run_dir} --out {self.run_dir / 'report'}")
        self.record_rate()
        self.log.close()

    def record_rate(self) -> None:
        """This run's particle-steps/s (and pour) into the cache's rates.json, for the next
        estimate (cost.py); a cache that cannot be written is only a warning."""
        from .cost import machine_key, record_rate

        if self.loop_start is None:
            return
        t_wall, s_wall = self.loop_start
        key = machine_key(self.device, self.args.threads or self.spec.numerics.cpu_threads,
                          self.spec.numerics.precision)
        try:
            record_rate(cache_of(self.args), key, self.engine.n, self.engine.steps - s_wall,
                        time.perf_counter() - t_wall, self.pour_seconds,
                        t_wall - self.t_start - (self.pour_seconds or 0.0))
        except OSError as err:
            self.log.warn(f"could not record the run's rate in the cache ({err}); estimates will not know it")


if __name__ == "__main__":
    sys.exit(main())

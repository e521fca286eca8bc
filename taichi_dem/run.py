"""``python -m taichi_dem.run SPEC.json [--out DIR] [--arch cpu|gpu|auto] [--resume] [--force]
[--set key=value ...]`` — the vibrated-tube run: fill (or reuse the cached packing), vibrate
the tube for ``vibration.periods`` periods, write NetCDF outputs and checkpoints.

Exit codes: 0 complete, 1 the run failed (status.json says why; outputs are kept),
2 bad input.
"""

import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from .cli import add_spec_arguments, fail, load_or_exit, make_parser, stdout_to_stderr
from .spec import SpecError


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
            ("registry/deep/baseline.json --out runs/deep --threads 2 --set vibration.periods=5",
             "the deep case for 5 periods on 2 threads"),
        ],
        exit_codes=[(0, "the run is complete"),
                    (1, "the run failed or was interrupted (NaN, a particle leaving the domain, contact-slot "
                        "overflow, a bed that does not settle; status.json says why, the outputs are kept)"),
                    (2, "bad input: the spec, a --set override, or the run directory (nothing was written)")])
    add_spec_arguments(p)
    p.add_argument("--out", type=Path, help="run directory (default runs/<spec name>)")
    p.add_argument("--arch", choices=("cpu", "gpu", "auto"), help="backend (default: numerics.arch)")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--force", action="store_true", help="overwrite an existing run directory")
    p.add_argument("--cache", type=Path, help="filling cache (default $TAICHI_DEM_CACHE or ~/.cache/taichi_dem)")
    p.add_argument("--threads", type=int, help="CPU threads (default: numerics.cpu_threads, else all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    return p.parse_args(argv)


def prepare_dir(run_dir: Path, resume: bool, force: bool) -> bool:
    """Check the run directory; returns True when a resume applies."""
    from .rundir import load_checkpoint, read_status

    status = read_status(run_dir)
    if status is None and run_dir.exists() and any(run_dir.iterdir()) and not force:
        fail(f"--out {run_dir}: directory exists and does not hold a run; use --force to overwrite")
    if status is not None:
        if force:
            shutil.rmtree(run_dir)
        elif status["state"] == "complete":
            fail(f"--out {run_dir}: holds a complete run; use --force to overwrite it")
        elif not resume:
            fail(f"--out {run_dir}: holds an unfinished run ({status['state']}); use --resume or --force")
        elif load_checkpoint(run_dir) is not None:
            return True
        else:
            shutil.rmtree(run_dir)  # no checkpoint yet: nothing to keep
    run_dir.mkdir(parents=True, exist_ok=True)
    return False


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
    try:
        spec.require_system()
    except SpecError as err:
        fail(f"{args.spec}: {err}")
    run_dir = args.out or Path("runs") / spec.name
    resuming = prepare_dir(run_dir, args.resume, args.force)
    if resuming:
        stored = json.loads((run_dir / "spec.json").read_text())
        if stored != spec.model_dump(mode="json"):
            changed = sorted(k for k in stored if stored[k] != spec.model_dump(mode="json").get(k))
            fail(f"--resume: the spec differs from the one the run in {run_dir} started with "
                 f"(sections: {', '.join(changed)})")
    with stdout_to_stderr():
        return execute(spec, run_dir, resuming, args)


def execute(spec, run_dir: Path, resuming: bool, args) -> int:
    from tqdm import tqdm

    from . import backend
    from .rundir import load_checkpoint, save_checkpoint, versions, write_json, write_status

    arch = args.arch or spec.numerics.arch
    device = backend.init(arch, args.threads or spec.numerics.cpu_threads)
    from .constants import derive
    from .drive import Drive
    from .filling import FillError, fill
    from .neighbors import ContactOverflowError, DomainError
    from .observables import Observer, TracerSets
    from .observables import __doc__ as observables_doc
    from .system import Geometry, build_engine, set_vibration
    from .writers import open_outputs

    write_json(run_dir / "spec.json", spec.model_dump(mode="json"))
    write_json(run_dir / "versions.json", {**versions(), "device": device})
    consts0 = derive(spec)
    sched = Schedule(spec, consts0.dt)
    consts = derive(spec.model_copy(update={"numerics": spec.numerics.model_copy(
        update={"dt_fraction": consts0.t_col / sched.dt})}))
    geo = Geometry.of(spec)
    vib = spec.vibration
    drive = Drive.of(vib)
    write_status(run_dir, "running", device=device, phase="filling")
    log = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    try:
        ckpt = load_checkpoint(run_dir) if resuming else None
        engine = build_engine(spec, consts=consts)
        bins = spec.profile_bin_count()
        observer = Observer(engine, geo, consts.radius, bins)
        tracers = TracerSets(spec, sched, geo, 2 * consts.radius)
        bed = {}
        if ckpt is None:
            start = fill(spec, args.cache, progress=log)
            bed = {k: float(v) for k, v in start.items() if k.startswith("bed_")}
            start = {**start, "steps": np.int64(0), "last_rebuild": np.int64(0)}
            engine.restore(start)
            set_vibration(engine, spec, consts, on=True)
            engine.refresh_forces()
            first = observer.sample(geo.tube_z_lo)
            observer.take_profile()  # the sample that chose the tracers is not a profile sample
            tracers.choose_due(0, start["x"], geo.tube_z_lo, first["column_height"])
            k0 = 0
        else:
            set_vibration(engine, spec, consts, on=True)
            engine.restore(ckpt)
            observer.restore_profile(ckpt)
            tracers.restore(ckpt)
            k0 = int(ckpt["sample"])
            obs = {"column_height": float(ckpt.get("column_height", np.nan))}  # the sample before the next
        observer.set_tracers(tracers.ids)
        attrs = {"title": f"taichi_dem run {spec.name}", "Conventions": "CF-1.8",
                 "observables": observables_doc, "period_s": 1.0 / vib.frequency, "dt_s": consts.dt,
                 "tube_inner_radius_m": geo.tube_r_in, "tube_outer_radius_m": geo.tube_r_out,
                 "lateral_reach_m": geo.lateral_reach, "regime": spec.regime(),
                 "filling_method": spec.filling.method, "vibration_start": vib.start,
                 "vibration_amplitude_m": vib.amplitude, "vibration_frequency_Hz": vib.frequency, **bed}
        files = open_outputs(run_dir, tracers.size, bins, engine.n, attrs)
        if ckpt is None:
            files["tracers"].write_static(tracer=np.arange(tracers.size), **tracers.static())
            files["profiles"].write_static(r2=observer.r2_centres)
            files["snapshots"].write_static(particle=np.arange(engine.n), radius=engine.state.get()["radius"])
        else:  # drop whatever was written after the checkpoint
            files["timeseries"].truncate(k0 + 1)
            files["tracers"].truncate(k0 + 1)
            files["profiles"].truncate(k0 // sched.samples_per_period)
            files["snapshots"].truncate(int(ckpt["snapshots"]))

        def record(k):
            t = engine.time
            tube_lo = geo.tube_z_lo + drive.offset(t)
            obs = observer.sample(tube_lo)
            files["timeseries"].append(time=t, tube_z=tube_lo, tube_vz=drive.velocity(t), **obs)
            xv = observer.tracers()
            xv[tracers.ids < 0] = np.nan  # sets not chosen yet
            files["tracers"].append(time=t, **{k: xv[:, c] for c, k in enumerate(("x", "y", "z", "vx", "vy", "vz"))})
            return obs

        def snapshot():
            st = engine.state.get()
            files["snapshots"].append(snapshot=len(files["snapshots"]), time=engine.time, x=st["x"][:, 0], y=st["x"][:, 1], z=st["x"][:, 2],
                                      vx=st["v"][:, 0], vy=st["v"][:, 1], vz=st["v"][:, 2])

        if ckpt is None:
            obs = record(0)
            snapshot()
        write_status(run_dir, "running", device=device, phase="vibrating")
        bar = tqdm(total=sched.total, initial=k0, unit="sample", disable=args.quiet, file=sys.stderr,
                   bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} samples [{elapsed}<{remaining}] {postfix}")
        t_wall, s_wall = time.perf_counter(), engine.steps
        for k in range(k0 + 1, sched.total + 1):
            engine.step(sched.per_sample)
            if tracers.choose_due(k, lambda: engine.get_state()["x"], geo.tube_z_lo + drive.offset(engine.time),
                                  obs["column_height"]):
                observer.set_tracers(tracers.ids)
                files["tracers"].write_static(**tracers.static())
            obs = record(k)
            if k % sched.samples_per_period == 0:
                mean_vz, count = observer.take_profile()
                files["profiles"].append(period=k // sched.samples_per_period - 1,
                                         period_start=engine.time - 1.0 / vib.frequency, mean_vz=mean_vz, samples=count)
            if k % sched.snapshot_every == 0 or k == sched.total:
                snapshot()
            if k % sched.checkpoint_every == 0 and k < sched.total:
                save_checkpoint(run_dir, {**engine.get_state(), **observer.profile_state(),
                                          **tracers.state(), "sample": np.int64(k),
                                          "column_height": np.float64(obs["column_height"]),
                                          "snapshots": np.int64(len(files["snapshots"]))})
            if k % sched.samples_per_period == 0:
                write_status(run_dir, "running", device=device, phase="vibrating", progress=k / sched.total)
            rate = (engine.steps - s_wall) / max(time.perf_counter() - t_wall, 1e-9)
            bar.set_postfix_str(f"period {k / sched.samples_per_period:.2f}/{vib.periods:g}, "
                                f"t = {engine.time:.4f} s, {rate:.0f} steps/s, rise {obs['capillary_rise'] * 1e3:.2f} mm")
            bar.update(1)
        bar.close()
    except DomainError as err:
        err = (f"{err}. The domain reaches z = {geo.top:.4g} m (silo.bottom + silo.height) and the tube's top "
               f"z = {geo.tube_z_hi:.4g} m at rest (tube.bottom + tube.length): raise silo.height, and "
               f"tube.length if the column reached the tube's top")
        write_status(run_dir, "failed", device=device, reason=err)
        print(f"error: run failed: {err}", file=sys.stderr)
        return 1
    except (ContactOverflowError, FillError) as err:
        write_status(run_dir, "failed", device=device, reason=str(err))
        print(f"error: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        write_status(run_dir, "failed", device=device, reason="interrupted; continue with --resume")
        return 1
    except Exception as err:  # anything else: keep the outputs, say why, keep the traceback
        import traceback

        (run_dir / "traceback.txt").write_text(traceback.format_exc())
        reason = f"{type(err).__name__}: {err} (traceback in {run_dir / 'traceback.txt'}; continue with --resume)"
        write_status(run_dir, "failed", device=device, reason=reason)
        print(f"error: run failed: {reason}", file=sys.stderr)
        return 1
    write_status(run_dir, "complete", device=device, steps=engine.steps, simulated_time=engine.time,
                 regime=spec.regime())
    return 0


if __name__ == "__main__":
    sys.exit(main())

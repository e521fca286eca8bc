"""The cost of the flow outputs against the steps they ride on, in one process: a period of
steps of the deep baseline (its cached poured bed), against its 100 field samples, 20
animation frames (the slab gathered and appended to a frames.nc) and one contact network.
Medians of ``--repeats`` rounds; the ratios are what ``output.fields``, ``frames_per_period``
and ``contacts_in_snapshots`` add to a run.

    python benchmarks/flow_outputs_cost.py [--spec registry/deep/baseline.json] [--repeats 3]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from taichi_dem.engine import backend


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--spec", default="registry/deep/baseline.json")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--cache", type=Path, help="filling cache (default $TAICHI_DEM_CACHE or ~/.cache/taichi_dem)")
    args = p.parse_args()
    backend.init("cpu", args.threads)
    from taichi_dem.apps.run import Schedule
    from taichi_dem.experiment.filling import fill
    from taichi_dem.experiment.system import build_engine, set_vibration
    from taichi_dem.model.constants import derive
    from taichi_dem.model.drive import Drive
    from taichi_dem.model.geometry import Geometry
    from taichi_dem.model.spec import load_spec
    from taichi_dem.recording.contact_network import ContactNetwork
    from taichi_dem.recording.field_grid import FieldGrid
    from taichi_dem.recording.slab_frames import FrameSlab
    from taichi_dem.recording.writers import open_outputs

    spec = load_spec(args.spec)
    out = spec.output
    consts = derive(spec)
    sched = Schedule(spec, consts.dt)
    geo, drive = Geometry.of(spec), Drive.of(spec.vibration)
    start = fill(spec, args.cache)
    eng = build_engine(spec, consts=consts)
    eng.restore({**start, "steps": np.int64(0), "last_rebuild": np.int64(0)})
    set_vibration(eng, spec, consts, on=True)
    eng.refresh_forces()
    grid = FieldGrid(geo, consts.radius, out.field_bin_diameters, drive.highest, drive.lowest)
    slab = FrameSlab(eng.n, 0.5 * out.frame_slab_diameters * spec.particles.diameter)
    net = ContactNetwork(eng)
    frames_per_period = out.frames_per_period or 20
    tmp = Path(tempfile.mkdtemp())
    files = open_outputs(tmp, ["frames"], {}, {})
    st = eng.state
    rows = {"period of steps": [], "field samples": [], "frames": [], "contact network": []}
    grid.sample(st.x, st.v, st.n, geo.tube_z_lo, 0.0)  # compile everything once
    slab.take(st)
    net.take(eng.get_state())
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        eng.step(sched.per_sample * sched.samples_per_period)
        t1 = time.perf_counter()
        for _ in range(sched.samples_per_period):
            grid.sample(st.x, st.v, st.n, geo.tube_z_lo, 0.0)
        grid.take()
        t2 = time.perf_counter()
        for k in range(frames_per_period):
            f = slab.take(st)
            files["frames"].append(frame=k, time=eng.time, tube_z=0.0, slab_particles=len(f["id"]),
                                   **{f"slab_{name}": v for name, v in f.items()})
        t3 = time.perf_counter()
        net.take(eng.get_state())
        t4 = time.perf_counter()
        for key, dt in zip(rows, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            rows[key].append(dt)
    period = float(np.median(rows["period of steps"]))
    print(f"{spec.name}: {eng.n} particles, {sched.per_sample * sched.samples_per_period} steps per period, "
          f"{args.threads} threads, medians of {args.repeats}")
    print(f"{'':<34}{'seconds':>10}{'of a period':>13}")
    print(f"{'a period of steps':<34}{period:>10.3f}{1.0:>13.4f}")
    print(f"{f'{sched.samples_per_period} field samples + take':<34}{np.median(rows['field samples']):>10.4f}"
          f"{np.median(rows['field samples']) / period:>13.4f}")
    print(f"{f'{frames_per_period} frames (gather + append)':<34}{np.median(rows['frames']):>10.4f}"
          f"{np.median(rows['frames']) / period:>13.4f}")
    print(f"{'one contact network (per snapshot)':<34}{np.median(rows['contact network']):>10.4f}"
          f"{np.median(rows['contact network']) / period:>13.4f}")
    print(f"frames.nc: {(tmp / 'frames.nc').stat().st_size / args.repeats / 1e3:.0f} kB per period")


if __name__ == "__main__":
    main()

"""One prepared device check: correctness of a GPU backend (CUDA or Vulkan) against the
exact collision integral, then its throughput on the vibrated paper system, at both
precisions (numerics.precision float64 and mixed).

    python benchmarks/gpu_check.py [--arch gpu|cuda|vulkan] [--precision both] [--steps 2000] [--n 200000]

1. Single impacts through the engine's kernels (taichi_dem.experiment.impact) on this backend,
   compared with the exact collision integral (scipy, no engine): restitution at
   0.01-3 m/s, particle-particle and particle-wall, must agree within 0.5%, as on the CPU.
2. The paper system (registry/paper_baseline.json, dense bed, tube vibrating):
   particle-steps/s over ``--steps`` steps (ti.sync() before the clock stops), the
   neighbour rebuilds among them, and the cost of one rebuild and of one observables
   sample (a run takes ``output.samples_per_period`` samples per period).
Prints one JSON line per precision (with the device's name and the bytes per particle);
record them in benchmarks/RESULTS.md.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def check(spec, args, used, precision):
    """One precision: restitution against the exact integral, then the paper system's throughput."""
    import taichi as ti

    from taichi_dem.experiment.impact import collide
    from taichi_dem.model import theory
    from taichi_dem.model.constants import derive

    spec = spec.model_copy(update={"numerics": spec.numerics.model_copy(update={"precision": precision})})
    c = derive(spec)
    worst = 0.0
    for partner, rho, m_eff in (("particle", c.rho_pp, c.mass / 2), ("wall", c.rho_pw, c.mass)):
        for v in (0.01, 0.1, 1.0, 3.0):
            eps = collide(spec, partner, v)["restitution"]
            worst = max(worst, abs(eps / theory.exact_restitution(v, rho, m_eff, c.damping_normal) - 1))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from throughput import kernel_ms

    from taichi_dem.apps.calibrate import dense_system

    if args.n:
        spec = spec.model_copy(update={"particles": spec.particles.model_copy(update={"count": args.n})})
    from taichi_dem.experiment.system import Geometry
    from taichi_dem.recording.observables import Observer

    eng = dense_system(spec, c)
    eng.step(200)
    ti.sync()
    r0 = eng.nlist.rebuilds
    t0 = time.perf_counter()
    eng.step(args.steps)
    ti.sync()
    rate = args.steps / (time.perf_counter() - t0)
    rebuilds = eng.nlist.rebuilds - r0

    geo = Geometry.of(spec)
    obs = Observer(eng, geo, c.radius, spec.profile_bin_count())
    sample_ms = kernel_ms(lambda: obs.sample(geo.tube_z_lo), 3)
    rebuild_ms = kernel_ms(eng.rebuild, 3)
    n = spec.particles.count
    steps_per_period = 1.0 / spec.vibration.frequency / c.dt
    run_steps = spec.vibration.periods * steps_per_period
    run_s = run_steps / rate + spec.vibration.periods * spec.output.samples_per_period * sample_ms / 1e3
    from taichi_dem.engine import backend

    return {"backend": used, "device": backend.device_name(), "precision": precision,
            "restitution_worst_rel_error": float(worst), "restitution_ok": bool(worst < 5e-3),
            "particles": n, "bytes_per_particle": sum(eng.field_bytes().values()) / n,
            "steps_per_s": rate, "particle_steps_per_s": rate * n, "rebuilds_in_timed_steps": rebuilds,
            "rebuild_ms": rebuild_ms, "sample_ms": sample_ms, "paper_run_minutes": run_s / 60}


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--arch", default="gpu", help="cpu, cuda, vulkan, gpu (CUDA, else a Vulkan GPU), auto")
    p.add_argument("--precision", default="both", choices=("float64", "mixed", "both"))
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--n", type=int)
    args = p.parse_args(argv)
    from taichi_dem.engine import backend
    used = backend.init(args.arch)
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json")
    for precision in (("float64", "mixed") if args.precision == "both" else (args.precision,)):
        print(json.dumps(check(spec, args, used, precision)), flush=True)


if __name__ == "__main__":
    main()

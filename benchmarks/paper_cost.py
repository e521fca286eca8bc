"""Cost per period of a registry entry's vibrated system on this machine.

    python benchmarks/paper_cost.py registry/paper_baseline.json [--steps 200]

Builds the entry's system with its particle count as a dense FCC bed (spheres touching)
cut to the free space of silo and tube, vibrates the tube, times ``--steps`` steps after
a warm-up, and prints steps/s, particle-steps/s, contacts per particle and the projected
wall time per period and for the whole run. It measures the step cost of a dense bed,
not the physics.
"""

import argparse
import json
import math
import time

from taichi_dem.engine import backend


def dense_system(spec, consts):
    """The spec's system filled with a dense FCC bed (spheres touching), tube vibrating."""
    import numpy as np

    from taichi_dem.experiment.packing import fcc_block
    from taichi_dem.experiment.system import Geometry, build_engine

    n = spec.particles.count
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    half = geo.lateral_reach
    x = fcc_block(3 * n, d, (-half, -half), (half, half), geo.bottom, seed=spec.numerics.seed)
    r = np.hypot(x[:, 0], x[:, 1])
    free = ((r < geo.tube_r_in - d / 2) | (r > geo.tube_r_out + d / 2) | (x[:, 2] < geo.tube_z_lo - d / 2))
    if not geo.periodic:
        free &= r < geo.silo_radius - d / 2
    eng = build_engine(spec, consts=consts)
    eng.set_state(x[free][:n], consts=consts)
    return eng


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("spec")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--arch", default="cpu")
    args = p.parse_args(argv)
    used = backend.init(args.arch)
    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(args.spec)
    c = derive(spec)
    n = spec.particles.count
    eng = dense_system(spec, c)
    eng.step(200)
    t0 = time.perf_counter()
    eng.step(args.steps)
    rate = args.steps / (time.perf_counter() - t0)
    steps_per_period = 1.0 / spec.vibration.frequency / c.dt
    touching = eng.nlist.count.to_numpy().mean()
    out = {"spec": spec.name, "backend": used, "particles": n, "steps_per_s": rate,
           "neighbours_per_particle": float(touching),
           "particle_steps_per_s": rate * n, "steps_per_period": math.ceil(steps_per_period),
           "hours_per_period": steps_per_period / rate / 3600,
           "hours_whole_run": spec.vibration.periods * steps_per_period / rate / 3600}
    print(json.dumps(out))


if __name__ == "__main__":
    main()

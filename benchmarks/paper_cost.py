"""Cost per period of a registry entry's vibrated system on this machine.

    python benchmarks/paper_cost.py registry/paper_baseline.json [--steps 200]

Builds the entry's system with its particle count as a dense FCC bed (spheres touching)
cut to the free space of silo and tube (taichi_dem.apps.calibrate, as ``run --dry-run
--measure`` does), vibrates the tube, times ``--steps`` steps after a warm-up, and prints
steps/s, particle-steps/s, the coordination (contacts per particle) and the projected wall
time per period and for the whole run. It measures the step cost of a dense bed,
not the physics.
"""

import argparse
import json

from taichi_dem.apps.calibrate import measure
from taichi_dem.apps.cost import Plan
from taichi_dem.engine import backend


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("spec")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--arch", default="cpu")
    args = p.parse_args(argv)
    used = backend.init(args.arch)
    from taichi_dem.model.spec import load_spec

    spec = load_spec(args.spec)
    got = measure(spec, steps=args.steps, warmup=200)
    rate = got["steps_per_s"]
    plan = Plan.of(spec)  # the run's own schedule: whole samples per period
    steps_per_period = int(plan.steps) // spec.vibration.periods
    out = {"spec": spec.name, "backend": used, "particles": got["particles"], "steps_per_s": rate,
           "coordination": got["coordination"],
           "particle_steps_per_s": got["particle_steps_per_s"], "steps_per_period": steps_per_period,
           "hours_per_period": steps_per_period / rate / 3600,
           "hours_whole_run": plan.steps / rate / 3600}
    print(json.dumps(out))


if __name__ == "__main__":
    main()

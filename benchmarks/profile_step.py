"""Where a step's time goes, on the dense bed of benchmarks/throughput.py.

    python benchmarks/profile_step.py [--n 20000] [--repeats 300]

Times the parts of a step separately (ti.sync() around each block): the force evaluation
(contacts + walls + gravity) alone, the half kicks and drift alone, a neighbour rebuild, and
the whole step with the engine's Python loop (where forces, kicks and drift are one kernel);
reports the rebuild frequency of the bed and the share of each part.
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=300)
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from taichi_dem.engine import backend
    backend.init("cpu")

    from throughput import build_bed, kernel_ms

    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json")
    c = derive(spec)
    eng = build_bed(args.n, spec, c)
    eng.step(500)

    r0 = eng.nlist.rebuilds
    step = kernel_ms(lambda: eng.step(1), args.repeats)
    every = args.repeats / max(1, eng.nlist.rebuilds - r0)
    # kernels that do not move the particles first; the kicks (which do) last
    parts = {
        "forces": kernel_ms(lambda: eng.forces.compute(c.dt, eng.time, *eng.phase(eng.time)), args.repeats),
        "rebuild": kernel_ms(eng.rebuild, max(10, args.repeats // 10)),
        "kicks_drift": kernel_ms(lambda: eng.integrator.kicks_drift(0.0, 2), args.repeats),
    }
    per_step = {"forces": parts["forces"], "kicks_drift": parts["kicks_drift"],
                "rebuild_amortised": parts["rebuild"] / every}
    per_step["python_and_launch"] = max(0.0, step - sum(per_step.values()))
    out = {"n": args.n, "step_ms": step, "rebuild_every_steps": every, "kernel_ms": parts,
           "share_of_step": {k: v / step for k, v in per_step.items()}}
    for k, v in per_step.items():
        print(f"{k:>20}: {v:7.3f} ms/step ({100 * v / step:4.1f}%)", file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()

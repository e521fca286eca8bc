"""float64 against mixed precision on the same settled bed, in one process.

    python benchmarks/precision_check.py [--n 200000] [--steps 200] [--rounds 5] [--threads 2]

Builds the dense bed of benchmarks/throughput.py once in float64, settles it, and restores
the settled state into a second engine at ``numerics.precision = "mixed"``. Then, in
alternating rounds, times blocks of steps of each, and the force evaluation alone
(``ForceField.compute``: contacts, walls, gravity) of each. Prints medians, their ratios,
the bytes per particle of each engine's fields, and one JSON line.
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=200000)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--settle", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    from taichi_dem import backend

    used = backend.init("cpu", args.threads)
    from throughput import build_bed, kernel_ms

    from taichi_dem.constants import derive
    from taichi_dem.spec import load_spec

    engines = {}
    for precision in ("float64", "mixed"):
        spec = load_spec(ROOT / "registry" / "paper_baseline.json", [f"numerics.precision={precision}"])
        engines[precision] = build_bed(args.n, spec, derive(spec))
    engines["float64"].step(args.settle)
    settled = engines["float64"].get_state()
    engines["mixed"].restore(settled)
    dt = engines["float64"].dt
    steps = {k: [] for k in engines}
    forces = {k: [] for k in engines}
    for _ in range(args.rounds):
        for name, eng in engines.items():
            eng.step(10)
            t0 = time.perf_counter()
            eng.step(args.steps)
            steps[name].append(args.steps / (time.perf_counter() - t0))
            forces[name].append(kernel_ms(lambda e=eng: e.forces.compute(dt, e.time, *e.phase(e.time)), 20))
    med = {k: statistics.median(v) for k, v in steps.items()}
    fmed = {k: statistics.median(v) for k, v in forces.items()}
    size = {k: sum(e.field_bytes().values()) / args.n for k, e in engines.items()}
    for name in engines:
        print(f"{name:>8}: {med[name]:7.1f} steps/s (rounds {', '.join(f'{r:.1f}' for r in steps[name])}); "
              f"forces {fmed[name]:.2f} ms; {size[name]:.0f} B per particle")
    print(f"mixed / float64: steps {med['mixed'] / med['float64']:.3f}, forces {fmed['float64'] / fmed['mixed']:.3f}")
    print(json.dumps({"n": args.n, "backend": used, "threads": args.threads, "steps": args.steps,
                      "steps_per_s": med, "forces_ms": fmed, "bytes_per_particle": size,
                      "speedup_steps": med["mixed"] / med["float64"],
                      "speedup_forces": fmed["float64"] / fmed["mixed"]}))


if __name__ == "__main__":
    main()

"""Throughput of a settled dense bed of paper particles on one backend.

    python benchmarks/throughput.py [--n 20000] [--steps 1000] [--repeats 3] [--arch cpu]
                                    [--precision float64|mixed]

Builds an FCC bed of n particles (docs/MODEL.md §5 material, dt = t_col/30) in a square box
of plane walls, settles it under gravity, then times blocks of steps. Prints a table and
one JSON line (median over the repeats).
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


BOX_SIDE_D = 47  # box side in diameters, about the paper's silo cross-section


def bed_positions(n, spec, side_d=BOX_SIDE_D):
    """FCC bed of n spheres in a square box ``side_d`` diameters wide."""
    from taichi_dem.experiment.packing import fcc_block

    d = spec.particles.diameter
    side = side_d * d
    return fcc_block(n, d, (0.0, 0.0), (side, side), 0.0, spacing=1.0, jitter=0.01, seed=spec.numerics.seed), side


def build_bed(n, spec, consts, side_d=BOX_SIDE_D, law=None):
    """The FCC bed engine of ``n`` spheres in its box (``law``: a ContactLaw other than the spec's)."""
    from taichi_dem.engine.core import Engine
    from taichi_dem.engine.walls import PlaneWall

    d = spec.particles.diameter
    x, side = bed_positions(n, spec, side_d)
    top = x[:, 2].max() + 2 * d
    mu_s, mu_r = consts.mu_s_pw, consts.mu_r_pw
    walls = [PlaneWall((0, 0, 0), (0, 0, 1), mu_s, mu_r),
             PlaneWall((0, 0, 0), (1, 0, 0), mu_s, mu_r), PlaneWall((side, 0, 0), (-1, 0, 0), mu_s, mu_r),
             PlaneWall((0, 0, 0), (0, 1, 0), mu_s, mu_r), PlaneWall((0, side, 0), (0, -1, 0), mu_s, mu_r)]
    eng = Engine(consts, n, ([-d, -d, -d], [side + d, side + d, top + 2 * d]), walls,
                 skin=spec.numerics.skin_fraction * d, capacity=spec.numerics.contact_capacity,
                 law=law, precision=spec.numerics.precision)
    eng.set_state(x, consts=consts)
    return eng


def kernel_ms(f, reps):
    """Milliseconds per call of ``f`` (after one warm-up call), the device synchronised
    before the clock starts and stops."""
    import taichi as ti

    f()
    ti.sync()
    t0 = time.perf_counter()
    for _ in range(reps):
        f()
    ti.sync()
    return (time.perf_counter() - t0) / reps * 1e3


def contacts_per_particle(eng):
    """Touching pairs per particle (each pair once)."""
    return float(eng.contact_counts().sum() / 2 / eng.n)


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--settle", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--precision", default="float64", choices=("float64", "mixed"))
    args = parser.parse_args(argv)

    from taichi_dem.engine import backend
    used = backend.init(args.arch, args.threads)
    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json", [f"numerics.precision={args.precision}"])
    consts = derive(spec)
    eng = build_bed(args.n, spec, consts)
    t0 = time.perf_counter()
    eng.step(args.settle)
    settle_s = time.perf_counter() - t0
    counts = eng.nlist.count.to_numpy()
    rates = []
    for _ in range(args.repeats):
        r0 = eng.nlist.rebuilds
        t0 = time.perf_counter()
        eng.step(args.steps)
        elapsed = time.perf_counter() - t0
        rates.append(args.steps / elapsed)
        print(f"  {args.steps} steps in {elapsed:.2f} s: {rates[-1]:.1f} steps/s, "
              f"{rates[-1] * args.n / 1e6:.2f} M particle-steps/s, {eng.nlist.rebuilds - r0} rebuilds",
              file=sys.stderr)
    ke = 0.5 * (eng.state.get()["mass"] * (eng.state.get()["v"] ** 2).sum(axis=1)).sum()
    med = statistics.median(rates)
    result = {"n": args.n, "backend": used, "threads": args.threads, "steps": args.steps,
              "steps_per_s": med, "particle_steps_per_s": med * args.n,
              "half_list_pairs_per_particle": float(np.mean(counts)), "settle_seconds": settle_s,  # pairs once each
              "kinetic_energy_J": float(ke), "precision": args.precision,
              "bytes_per_particle": sum(eng.field_bytes().values()) / args.n}
    print(f"{'particles':>10} {'backend':>8} {'steps/s':>10} {'M p-steps/s':>12} {'pairs/p':>7}")
    print(f"{args.n:>10} {used:>8} {med:>10.1f} {med * args.n / 1e6:>12.2f} {np.mean(counts):>7.2f}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()

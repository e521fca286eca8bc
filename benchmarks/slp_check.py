"""Does handling a fixed group of contacts per iteration in straight-line code pay on the CPU?

    python benchmarks/slp_check.py [--n 20000] [--group 4] [--steps 300] [--rounds 3] [--threads 2]
                                   [--precision float64|mixed]

The half list's pair loop (taichi_dem/engine/forces.py ``slab_pairs``, the method meant to be
replaced) walks each particle's slots one at a time. The variant walks them in groups of
``--group`` slots, each group unrolled at compile time (``ti.static``) into straight-line
code, so that LLVM's SLP vectorizer may pack the group's independent pair computations into
vector instructions. Both run in one process on the same settled bed
(benchmarks/throughput.py), alternating, and must give the same forces (each pair's
arithmetic is unchanged; only the loop's shape differs). Prints the
median steps/s of each and their ratio.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


def grouped_force_field(group: int):
    import taichi as ti

    from taichi_dem.engine.forces import ForceField

    @ti.data_oriented
    class GroupedForceField(ForceField):
        @ti.func
        def slab_pairs(self, slab, dt, inv_dt):
            f, t = ti.static(self.state.f, self.state.t)
            first, last = self.slab_range(slab)
            for k in range(first, last):
                i = self.nlist.cell_particles[k]
                force, torque = self.vec(0.0), self.vec(0.0)
                n = self.nlist.count[i]
                for g in range((n + group - 1) // group):
                    for u in ti.static(range(group)):
                        s = g * group + u
                        if s < n:
                            j, f_i, t_i, t_j = self.pair_force(i, s, dt, inv_dt)
                            force += f_i
                            torque += t_i
                            f[j] = ti.cast(f[j] - f_i, self.state.real)
                            t[j] = ti.cast(t[j] + t_j, self.state.real)
                f[i] = ti.cast(f[i] + force, self.state.real)
                t[i] = ti.cast(t[i] + torque, self.state.real)

    return GroupedForceField


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=20000)
    p.add_argument("--group", type=int, default=4)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--precision", default="float64", choices=("float64", "mixed"))
    args = p.parse_args(argv)
    from taichi_dem.engine import backend

    backend.init("cpu", args.threads)
    from throughput import build_bed

    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json", [f"numerics.precision={args.precision}"])
    c = derive(spec)
    plain = build_bed(args.n, spec, c)
    plain.step(1000)
    settled = plain.get_state()
    grouped = build_bed(args.n, spec, c)
    cls = grouped_force_field(args.group)
    old = grouped.forces
    grouped.forces = cls(old.state, old.nlist, old.walls, old.wall_kinds, old.law, old.pp_friction,
                         old.wall_history)
    grouped.forces.gravity[None] = old.gravity[None]
    grouped.integrator.forces = grouped.forces
    for eng in (plain, grouped):
        eng.restore(settled)
        eng.refresh_forces()
    same = np.array_equal(plain.state.get()["f"], grouped.state.get()["f"])
    rates = {"plain": [], f"group of {args.group}": []}
    for _ in range(args.rounds):
        for name, eng in zip(rates, (plain, grouped)):
            eng.step(20)
            t0 = time.perf_counter()
            eng.step(args.steps)
            rates[name].append(args.steps / (time.perf_counter() - t0))
    med = {k: statistics.median(v) for k, v in rates.items()}
    for k, v in rates.items():
        print(f"{k:>12}: {med[k]:7.1f} steps/s (rounds: {', '.join(f'{r:.1f}' for r in v)})")
    names = list(med)
    print(f"ratio grouped/plain: {med[names[1]] / med[names[0]]:.3f}; same forces at the start: {same}")


if __name__ == "__main__":
    main()

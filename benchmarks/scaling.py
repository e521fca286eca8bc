"""Cost per particle-step and memory per particle against N (dense FCC beds).

    python benchmarks/scaling.py [--n 10000 20000 50000 100000 200000] [--steps 300] [--bed box|layer]

``--bed box`` (default): the bed of benchmarks/throughput.py, a 47 d square box, so a larger
N makes a deeper, more compressed bed with more contacts per particle. ``--bed layer``: the
box widens as sqrt(N) so that every bed has the depth of the 20,000-particle box bed and the
same contacts per particle: the cost of the code alone.

Each N runs in its own process (fresh Taichi): the bed of benchmarks/throughput.py,
settled 500 steps, then ``--steps`` timed steps. Prints a table and one JSON line per N:
particle-steps/s, ns per particle-step, bytes per particle held in Taichi fields (exact,
by owner) and the process's peak resident memory per particle.
"""

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one(n, steps, bed):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from taichi_dem.engine import backend
    backend.init("cpu")
    from throughput import BOX_SIDE_D, build_bed, contacts_per_particle

    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json")
    consts = derive(spec)
    side_d = BOX_SIDE_D * (n / 20000) ** 0.5 if bed == "layer" else BOX_SIDE_D
    eng = build_bed(n, spec, consts, side_d)
    eng.step(500)
    r0 = eng.nlist.rebuilds
    t0 = time.perf_counter()
    eng.step(steps)
    rate = n * steps / (time.perf_counter() - t0)
    rebuilds = eng.nlist.rebuilds - r0
    fields = eng.field_bytes()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"n": n, "particle_steps_per_s": rate, "ns_per_particle_step": 1e9 / rate,
            "field_bytes_per_particle": sum(fields.values()) / n,
            "field_bytes_by_owner_per_particle": {k: v / n for k, v in fields.items()},
            "peak_rss_bytes_per_particle": peak / n,
            "half_list_pairs_per_particle": float(eng.nlist.count.to_numpy().mean()),  # each pair once
            "contacts_per_particle": contacts_per_particle(eng), "bed": bed, "box_side_d": side_d,
            "rebuilds": rebuilds, "slab_axis": "xyz"[eng.nlist.axes[2]], "slabs": eng.nlist.n_slabs}


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, nargs="+", default=[10000, 20000, 50000, 100000, 200000])
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--bed", choices=["box", "layer"], default="box")
    p.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(one(args.child, args.steps, args.bed)))
        return
    rows = []
    for n in args.n:
        res = subprocess.run([sys.executable, __file__, "--child", str(n), "--steps", str(args.steps),
                              "--bed", args.bed],
                             capture_output=True, text=True, check=True)
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"{n:>8} {r['particle_steps_per_s'] / 1e6:8.2f} M p-steps/s {r['ns_per_particle_step']:7.1f} ns "
              f"{r['field_bytes_per_particle']:7.0f} B fields {r['peak_rss_bytes_per_particle']:7.0f} B RSS "
              f"{r['contacts_per_particle']:5.2f} contacts/particle {r['rebuilds']:4d} rebuilds", file=sys.stderr)
    base = rows[0]["ns_per_particle_step"]
    for r in rows:
        r["cost_relative_to_smallest"] = r["ns_per_particle_step"] / base
        print(json.dumps(r))


if __name__ == "__main__":
    main()

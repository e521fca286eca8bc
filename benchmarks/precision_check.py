"""float64 against mixed precision on the same settled bed, in one process.

    python benchmarks/precision_check.py [--n 200000] [--steps 200] [--rounds 5] [--threads 2] [--law-share]

Builds the dense bed of benchmarks/throughput.py once in float64, settles it, and restores
the settled state into a second engine at ``numerics.precision = "mixed"``. Then, in
alternating rounds, times blocks of steps of each, and the force evaluation alone
(``ForceField.compute``: contacts, walls, gravity) of each. Prints medians, their ratios,
the bytes per particle of each engine's fields, and one JSON line.

``--law-share`` adds, for each precision, an engine whose contact law is a stand-in that
does almost nothing with its arguments (``NullLaw``): its force evaluation is everything
of the loop but the law (the slots, the geometry, the loads and stores). The difference is
the law's share of the force evaluation, the only part whose arithmetic the precision
changes; it bounds what a faster float32 law could gain.
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


def null_law(spec):
    """The spec's contact law with a stand-in ``force``: a product of its arguments, so that
    they are loaded and computed, and none of the law's arithmetic."""
    import taichi as ti

    from taichi_dem.engine.contact_law import ContactLaw

    @ti.data_oriented
    class NullLaw(ContactLaw):
        @ti.func
        def force(self, en, delta, vc, w_rel, r_eff, i_eff, hist, mu_s, mu_r, dt, inv_dt):
            z = en * (delta + vc.dot(w_rel) * r_eff * i_eff * mu_s * mu_r * dt * inv_dt)
            return z, z, z, hist

    return NullLaw.of(spec)


def build(n, precision, law_share):
    """The bed's engine at ``precision``, with the stand-in law if ``law_share``."""
    from throughput import build_bed

    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json", [f"numerics.precision={precision}"])
    return build_bed(n, spec, derive(spec), law=null_law(spec) if law_share else None)


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=200000)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--settle", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--law-share", action="store_true")
    args = p.parse_args(argv)
    from taichi_dem.engine import backend

    used = backend.init("cpu", args.threads)
    from throughput import kernel_ms

    precisions = ("float64", "mixed")
    engines = {p: build(args.n, p, False) for p in precisions}
    nulls = {p: build(args.n, p, True) for p in precisions} if args.law_share else {}
    engines["float64"].step(args.settle)
    settled = engines["float64"].get_state()
    for eng in [engines["mixed"], *nulls.values()]:
        eng.restore(settled)
    dt = engines["float64"].dt

    def forces_ms(e):
        return kernel_ms(lambda: e.forces.compute(dt, e.time, *e.phase(e.time)), 20)

    steps = {k: [] for k in engines}
    forces = {k: [] for k in engines}
    without_law = {k: [] for k in nulls}
    for _ in range(args.rounds):
        for name, eng in engines.items():
            eng.step(10)
            t0 = time.perf_counter()
            eng.step(args.steps)
            steps[name].append(args.steps / (time.perf_counter() - t0))
            forces[name].append(forces_ms(eng))
            if name in nulls:
                nulls[name].restore(eng.get_state())  # the same contacts as the real law's
                without_law[name].append(forces_ms(nulls[name]))
    med = {k: statistics.median(v) for k, v in steps.items()}
    fmed = {k: statistics.median(v) for k, v in forces.items()}
    nmed = {k: statistics.median(v) for k, v in without_law.items()}
    size = {k: sum(e.field_bytes().values()) / args.n for k, e in engines.items()}
    for name in engines:
        law = f"; without the law {nmed[name]:.2f} ms (law {1 - nmed[name] / fmed[name]:.0%})" if nulls else ""
        print(f"{name:>8}: {med[name]:7.1f} steps/s (rounds {', '.join(f'{r:.1f}' for r in steps[name])}); "
              f"forces {fmed[name]:.2f} ms{law}; {size[name]:.0f} B per particle")
    print(f"mixed / float64: steps {med['mixed'] / med['float64']:.3f}, forces {fmed['float64'] / fmed['mixed']:.3f}")
    if nulls:
        print(f"forces of float64 / forces of mixed without any law: {fmed['float64'] / nmed['mixed']:.3f} "
              "(the most a faster float32 law could give the force evaluation)")
    print(json.dumps({"n": args.n, "backend": used, "threads": args.threads, "steps": args.steps,
                      "steps_per_s": med, "forces_ms": fmed, "forces_without_law_ms": nmed,
                      "bytes_per_particle": size, "speedup_steps": med["mixed"] / med["float64"],
                      "speedup_forces": fmed["float64"] / fmed["mixed"]}))


if __name__ == "__main__":
    main()

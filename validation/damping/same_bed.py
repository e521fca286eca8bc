"""Start a run from another run's settled bed: copy a packing-cache entry (a settled state,
contact history included) to the cache entry of a spec that would otherwise pour and settle
its own, e.g. the same bed under another contact law (docs/CROSSCHECK.md, "The control").

    python validation/damping/same_bed.py SOURCE.npz SPEC [--set KEY=VALUE ...] [--cache DIR] [--history-width N]

The run of SPEC (with the same --set overrides and cache) then starts from SOURCE exactly:
its run.log says "the cached packing", and the bed is SOURCE's, settled under SOURCE's law.
Refused when SOURCE holds another number of particles or radius than SPEC. ``--history-width``
pads each contact's history with zero components for a law that keeps more of it (e.g. the
spring-dashpot rolling model's spring torque, which then starts unloaded); it never truncates.
"""

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from taichi_dem.experiment.filling import cache_key, default_cache_dir  # noqa: E402
from taichi_dem.model.spec import load_spec  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", type=Path, help="a packing-cache entry (fill-*.npz)")
    ap.add_argument("spec", help="the run spec to start from it")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="spec override, as in run")
    ap.add_argument("--cache", type=Path, default=None, help="cache directory (default as in run)")
    ap.add_argument("--history-width", type=int, default=None,
                    help="pad the contact histories with zero components to this width")
    args = ap.parse_args(argv)
    spec = load_spec(args.spec, args.set)
    with np.load(args.source) as d:
        n, radius = len(d["x"]), np.unique(d["radius"])
    if n != spec.particles.count or not np.allclose(radius, 0.5 * spec.particles.diameter, rtol=1e-12):
        raise SystemExit(f"{args.source}: {n} particles of radius {radius}, the spec asks for "
                         f"{spec.particles.count} of {0.5 * spec.particles.diameter}")
    target = Path(args.cache or default_cache_dir()) / f"fill-{cache_key(spec)}.npz"
    if target.exists():
        raise SystemExit(f"{target} exists: the spec has a cached bed of its own (delete it to replace it)")
    target.parent.mkdir(parents=True, exist_ok=True)
    if args.history_width is None:
        shutil.copyfile(args.source, target)
    else:
        with np.load(args.source) as d:
            state = {k: d[k] for k in d.files}
        for key in ("contact_history", "wall_history"):
            h = state[key]
            if h.shape[-1] > args.history_width:
                raise SystemExit(f"{args.source}: {key} has {h.shape[-1]} components, more than {args.history_width}")
            state[key] = np.concatenate([h, np.zeros(h.shape[:-1] + (args.history_width - h.shape[-1],))], axis=-1)
        np.savez(target, **state)
    print(f"{args.source} -> {target}")


if __name__ == "__main__":
    main()

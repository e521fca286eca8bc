"""``taichi-dem registry list|show|copy``: the run specs that ship with the package — list them
with their size and estimated cost on this machine, print one, or copy one as the start of
a new experiment."""

import json
import sys
from pathlib import Path

from ..model.spec import SpecError, validate_spec
from .catalog import copy, entries, find
from .cli import EXIT_BAD_INPUT, fail, make_parser


def parse(argv):
    p = make_parser(
        "taichi_dem.apps.registry_command", "registry",
        "The registry of run specs inside the package (taichi_dem/registry/): list the entries\n"
        "with their particles, periods and estimated wall time on this machine; show one;\n"
        "copy one to a file of your own, its $schema pointing at the packaged schema.",
        examples=[("list", "every entry: name, particles, periods, steps, estimated wall time"),
                  ("show quick_baseline", "the entry's JSON"),
                  ("copy deep_baseline my_experiment.json", "a starting point for a new experiment"),
                  ("list --threads 1", "the estimates for runs on one thread")],
        exit_codes=[(0, "done"), (2, "no such entry, or the destination exists")])
    sub = p.add_subparsers(dest="action", required=True)
    ls = sub.add_parser("list", help="the entries, their size and estimated cost")
    ls.add_argument("--threads", type=int, help="CPU threads the estimate assumes (default: each entry's)")
    ls.add_argument("--cache", type=Path, help="the filling cache whose rates.json holds this machine's rates")
    show = sub.add_parser("show", help="print an entry's JSON")
    show.add_argument("name")
    cp = sub.add_parser("copy", help="copy an entry to DEST as the start of a new experiment")
    cp.add_argument("name")
    cp.add_argument("dest", type=Path)
    return p.parse_args(argv)


def listing(threads, cache) -> str:
    """The entries as a table: name, particles, periods, steps, estimated wall time."""
    from ..experiment.filling import default_cache_dir
    from .cost import Plan, duration, estimate, machine_key, packing_cached, resolved

    cache = Path(cache or default_cache_dir())
    rows = [("name", "file", "particles", "periods", "steps", "estimate", "description")]
    for e in entries():
        if e.is_sweep:
            rows.append((e.name, e.key, "sweep", "", "", "", e.description))
            continue
        spec = validate_spec(dict(e.data), str(e.path))
        plan = Plan.of(spec)
        key = machine_key(resolved(spec.numerics.arch), threads or spec.numerics.cpu_threads,
                          spec.numerics.precision)
        est = estimate(spec, plan, key, cache, packing_cached(spec, cache))
        rows.append((e.name, e.key, f"{plan.particles:,}", f"{spec.vibration.periods:g}", f"{plan.steps:,}",
                     duration(est.seconds), e.description.split(":")[0].split(".")[0][:60]))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:6], widths)) + "  " + r[6] for r in rows]
    lines.append("\nestimate: at the rate this machine measured on its own complete runs (rates.json in the "
                 f"filling cache {cache}); 'unknown' until one has run here, e.g. taichi-dem run quick_baseline, "
                 "or until taichi-dem run NAME --dry-run --measure has timed NAME's system as a dense bed")
    return "\n".join(lines)


def main(argv=None) -> int:
    args = parse(argv)
    try:
        if args.action == "list":
            print(listing(args.threads, args.cache))
        elif args.action == "show":
            print(json.dumps(find(args.name).data, indent=2))
        else:
            dest = copy(args.name, args.dest)
            print(f"{dest}: a copy of {args.name}; edit it, then: taichi-dem run {dest}")
    except SpecError as err:
        fail(str(err), EXIT_BAD_INPUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())

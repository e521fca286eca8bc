"""``python -m taichi_dem.collide SPEC.json --partner particle|wall --vn V [--vt VT]
[--omega W] [--json] [--set key=value ...]`` — one impact through the engine's kernels.

Prints restitution, contact_time [s], max_overlap [m], vt_out [m/s] and omega_out [rad/s]
(definitions in ``taichi_dem.collision``); with ``--json`` one JSON object and nothing else
on stdout.
"""

import argparse
import json
import sys

from .cli import add_spec_arguments, fail, load_or_exit, stdout_to_stderr


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m taichi_dem.collide", description=__doc__.split("\n\n")[0])
    add_spec_arguments(parser)
    parser.add_argument("--partner", choices=("particle", "wall"), required=True)
    parser.add_argument("--vn", type=float, required=True, help="relative normal speed at first touch [m/s]")
    parser.add_argument("--vt", type=float, default=0.0, help="relative tangential speed at first touch [m/s]")
    parser.add_argument("--omega", type=float, default=0.0, help="initial spin about y [rad/s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    args = parser.parse_args(argv)
    spec = load_or_exit(args)
    if not args.vn > 0:
        fail(f"--vn: must be a positive speed, got {args.vn}")
    with stdout_to_stderr():
        from . import backend
        backend.init(spec.numerics.arch, spec.numerics.cpu_threads)
        from .collision import collide
        result = collide(spec, args.partner, args.vn, args.vt, args.omega)
    if args.json:
        print(json.dumps(result))
    else:
        width = max(len(k) for k in result)
        for key, value in result.items():
            print(f"{key:<{width}}  {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

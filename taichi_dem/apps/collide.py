"""``python -m taichi_dem.collide SPEC.json --partner particle|wall --vn V [--vt VT]
[--omega W] [--json] [--set key=value ...]`` — one impact through the engine's kernels.

Prints restitution, contact_time [s], max_overlap [m], vt_out [m/s] and omega_out [rad/s]
(definitions in ``taichi_dem.experiment.impact``); with ``--json`` one JSON object and nothing else
on stdout.
"""

import json
import sys

from .cli import add_spec_arguments, fail, load_or_exit, make_parser, stdout_to_stderr


def main(argv=None) -> int:
    parser = make_parser(
        "taichi_dem.collide", "collide",
        "One impact through the same kernels as a full run, gravity off: a sphere against a\n"
        "plane wall or two equal spheres, starting at first touch. Prints restitution,\n"
        "contact_time [s], max_overlap [m], vt_out [m/s], omega_out [rad/s] and\n"
        "max_friction_ratio (definitions in taichi_dem.experiment.impact).",
        examples=[
            ("registry/paper_baseline.json --partner wall --vn 1.0", "a head-on impact on a wall at 1 m/s"),
            ("registry/paper_baseline.json --partner particle --vn 0.5 --vt 2 --json",
             "an oblique impact of two spheres, one JSON object on stdout"),
            ("registry/paper_baseline.json --partner wall --vn 1 --set material.restitution=0.7",
             "the same spec with one field overridden"),
        ],
        exit_codes=[(0, "the impact ran; the results are on stdout"),
                    (2, "bad input: the spec, a --set override, or a speed; one message on stderr")])
    add_spec_arguments(parser)
    parser.add_argument("--partner", choices=("particle", "wall"), required=True,
                        help="what the sphere hits: a plane wall (infinite mass and radius) or an equal sphere")
    parser.add_argument("--vn", type=float, required=True, help="relative normal speed at first touch [m/s]")
    parser.add_argument("--vt", type=float, default=0.0, help="relative tangential speed at first touch [m/s]")
    parser.add_argument("--omega", type=float, default=0.0, help="initial spin about y [rad/s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    args = parser.parse_args(argv)
    spec = load_or_exit(args)
    if not args.vn > 0:
        fail(f"--vn: must be a positive speed, got {args.vn}")
    with stdout_to_stderr():
        from ..engine import backend
        try:
            backend.init(spec.numerics.arch, spec.numerics.cpu_threads)
        except backend.BackendError as err:
            fail(str(err))
        from ..experiment.impact import collide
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

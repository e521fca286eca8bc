"""``taichi-dem COMMAND [ARGS]``: one console script for every command line of taichi_dem.

Each command is the ``main(argv)`` of a module, also callable as ``python -m MODULE``; the
dispatcher only chooses the module and passes the remaining arguments on.
"""

import importlib
import sys

from . import cli

COMMANDS = {  # command -> (module, one line of help)
    "run": ("taichi_dem.apps.run", "the vibrated-tube run of a spec: fill, vibrate, write NetCDF outputs"),
    "collide": ("taichi_dem.apps.collide", "one impact (sphere-wall or sphere-sphere) through the engine's kernels"),
    "sweep": ("taichi_dem.apps.sweep", "the runs of a sweep file on dask.distributed (extra: taichi_dem[sweep])"),
    "status": ("taichi_dem.apps.status", "a run's state and health (memory, disk, steps/s, rebuilds, expected end); "
                                          "a table for a sweep"),
    "registry": ("taichi_dem.apps.registry_command", "the packaged run specs: list (with estimated cost), show, copy"),
    "report": ("analysis.report", "figures and summary.json of run or sweep directories"),
    "schema": ("taichi_dem.apps.schema", "write (or --check) registry/schema.json, the JSON Schema of a run spec"),
    "export": ("analysis.export", "a run's snapshots for ParaView (.pvd/.vtu, force chains) or OVITO (LAMMPS dump)"),
    "digest": ("analysis.digest", "a run's small files (time series, profiles, spec, log) to commit with its numbers"),
    "animate": ("analysis.animate", "a run's animation (MP4 or GIF) from its frames: the slab by v_z, H_c(t) beneath"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    lines = [f"usage: {cli.DISPATCHER} [-h] [--version] COMMAND [ARGS ...]", "",
             "Discrete Element Method on Taichi for vibration-induced granular capillarity.", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {what}" for name, (_, what) in COMMANDS.items()]
    lines += ["", f"{cli.DISPATCHER} COMMAND --help gives each command's options, examples and exit codes;",
              "each is also `python -m MODULE`, e.g. python -m taichi_dem.run.", "",
              "examples:",
              f"  {cli.DISPATCHER} registry list",
              f"  {cli.DISPATCHER} run quick_baseline --dry-run",
              f"  {cli.DISPATCHER} run registry/quick/quick_baseline.json",
              f"  {cli.DISPATCHER} report runs/quick_baseline",
              f"  {cli.DISPATCHER} collide registry/paper_baseline.json --partner wall --vn 1 --json", "",
              "exit codes: those of the command; 2 for an unknown command."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        sys.stderr.write(usage())
        return cli.EXIT_BAD_INPUT
    command, rest = argv[0], argv[1:]
    if command in ("-h", "--help"):
        sys.stdout.write(usage())
        return 0
    if command == "--version":
        print(cli.version_text())
        return 0
    if command not in COMMANDS:
        sys.stderr.write(usage())
        print(f"error: unknown command {command!r} (choose from {', '.join(COMMANDS)})", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    module, _ = COMMANDS[command]
    cli._via_dispatcher = True
    return importlib.import_module(module).main(rest)


if __name__ == "__main__":
    sys.exit(main())

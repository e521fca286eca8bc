"""``python -m analysis.digest RUN_DIR [RUN_DIR ...] --out DIR``: a run's small files, the
ones its measures come from, copied into DIR/<run directory's name> so that they can be
committed beside the results they carry.

A digest holds the time series (timeseries.nc: H_c, H_bed, the tube's grain count, every rise
measure of docs/MODEL.md §10.6), the radial profiles (profiles.nc), the resolved spec, the
status, the log (each period's wall time), the versions, the walls and the history of
invocations; not the snapshots, tracers, fields or checkpoints (tens to hundreds of MB). Every
table of ``analysis.ensemble`` and ``analysis.ladder`` and ``analysis.report``'s stages, steady
state and summary.json read a digest as they read its run, so that a number in docs/ can be
re-made from a clean clone after the run's directory is gone; the report leaves out the
figures whose files a digest lacks (the snapshot and the tracers) and says so.

A run still running is refused (its files change while they are copied). An existing digest
is left as it is if it holds the same files, and is replaced only with ``--replace`` (a run
continued since, e.g. with --resume); nothing else is overwritten.

Exit codes: 0 written (or already there), 2 bad input (not a run directory, still running,
a damaged status, a different digest already there).
"""

import filecmp
import shutil
import sys
from pathlib import Path

from taichi_dem.apps.cli import EXIT_BAD_INPUT, make_parser
from taichi_dem.recording.rundir import run_state

REQUIRED = ("timeseries.nc", "profiles.nc", "spec.json", "status.json", "run.log")
OPTIONAL = ("versions.json", "walls.json", "history.jsonl")


class DigestError(ValueError):
    """A run that cannot be digested, or a digest that would overwrite another."""


def digest_files(run_dir: Path) -> list[Path]:
    """The run's files a digest holds; DigestError if it is not a finished run directory."""
    missing = [name for name in REQUIRED if not (run_dir / name).is_file()]
    if missing:
        raise DigestError(f"{run_dir}: not a run directory with its outputs (missing {', '.join(missing)})")
    state = run_state(run_dir)
    if state == "running":
        raise DigestError(f"{run_dir}: still running; digest it when it has stopped")
    if state.startswith("unknown"):
        raise DigestError(f"{run_dir}: its status.json cannot be read: {state}")
    return [run_dir / n for n in REQUIRED] + [run_dir / n for n in OPTIONAL if (run_dir / n).is_file()]


def same_digest(files: list[Path], target: Path) -> bool:
    names = sorted(p.name for p in target.iterdir())
    return names == sorted(p.name for p in files) and all(
        filecmp.cmp(p, target / p.name, shallow=False) for p in files)


def write_digest(run_dir: Path, out: Path, replace: bool = False) -> tuple[Path, str]:
    """Copy the run's digest files into out/<run_dir's name>; (path, 'written' | 'replaced' |
    'already there'). The copy is made beside the target and renamed into place."""
    run_dir = Path(run_dir)
    files = digest_files(run_dir)
    target = Path(out) / run_dir.resolve().name
    if target.exists():
        if not target.is_dir():
            raise DigestError(f"{target}: exists and is not a directory")
        if same_digest(files, target):
            return target, "already there"
        if not replace:
            raise DigestError(f"{target}: a different digest is already there (pass --replace to replace it, "
                              "e.g. for a run continued since)")
    staging = target.with_name(f".{target.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    for p in files:
        shutil.copy2(p, staging / p.name)
    verb = "written"
    if target.exists():
        shutil.rmtree(target)
        verb = "replaced"
    staging.rename(target)
    return target, verb


def main(argv=None) -> int:
    p = make_parser(
        "analysis.digest", "digest",
        "Copy each run's small files (time series, profiles, spec, status, log, versions, walls,\n"
        "history: what every table and stage of the analysis reads) into OUT/<run's directory\n"
        "name>, to be committed beside the numbers they carry.",
        examples=[("runs/W_baseline_s0 --out results/runs", "results/runs/W_baseline_s0"),
                  ("runs/W_baseline_s0 --out results/runs --replace", "the same after the run was continued")],
        exit_codes=[(0, "written or already there"),
                    (2, "bad input: not a run directory, still running, a different digest there")])
    p.add_argument("runs", nargs="+", type=Path, help="run directories")
    p.add_argument("--out", type=Path, required=True, help="the folder that holds the digests")
    p.add_argument("--replace", action="store_true", help="replace a different digest of the same name")
    args = p.parse_args(argv)
    status = 0
    for run_dir in args.runs:
        try:
            target, verb = write_digest(run_dir, args.out, args.replace)
            print(f"{run_dir}: {verb} {target}")
        except (DigestError, OSError) as err:
            print(f"error: {err}", file=sys.stderr)
            status = EXIT_BAD_INPUT
    return status


if __name__ == "__main__":
    sys.exit(main())

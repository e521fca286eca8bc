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

A digest names no path of the machine that made it: its text files (run.log, history.jsonl,
the JSON files) and the NetCDF files' string attributes (``history``) are copied with every
absolute path of that machine rewritten, every other byte as it is (timestamps, numbers, the
"checkpoint at sample ..." lines ``analysis.ensemble`` reads):

* the run directory (the one digested, and those its run.log names: "into DIR") -> ``<run>``,
  e.g. ``<run>/report``;
* a checkout of taichi_dem (this one, and any path to a ``taichi_dem/*.py`` or a
  ``registry/**.json``) -> ``<repo>``, e.g. ``<repo>/registry/deep/wide_silo.json``;
* the home directory (``/root``, ``/home/USER``, ``/Users/USER``) -> ``~``, e.g. the packing
  cache ``~/.cache/taichi_dem/fill-0123456789abcdef.npz``;
* any other path under ``/tmp`` or ``/var/tmp`` -> ``<tmp>/...``, under ``/work``, ``/mnt``,
  ``/scratch``, ``/data`` or ``/srv`` -> ``<machine>/...``.

The longest of these prefixes wins; system paths (``/usr``, ``/etc``, ``/opt``, ``/dev``,
``/proc``, ...) are kept. The rewrite is idempotent (a placeholder starts no path), so that a
digest of an unchanged run is "already there". ``python -m analysis.digest --clean DIGEST ...``
rewrites digests made before it in place (a folder holding files a digest does not, such as a
run directory, is refused).

A run still running is refused (its files change while they are copied). An existing digest
is left as it is if it holds the same files, and is replaced only with ``--replace`` (a run
continued since, e.g. with --resume); nothing else is overwritten.

Exit codes: 0 written (or already there, or cleaned), 2 bad input (not a run directory, still
running, a damaged status, a different digest already there, a folder to clean that is not a
digest).
"""

import filecmp
import os
import re
import shutil
import sys
from pathlib import Path

from taichi_dem.apps.cli import EXIT_BAD_INPUT, make_parser
from taichi_dem.recording.rundir import run_state

REQUIRED = ("timeseries.nc", "profiles.nc", "spec.json", "status.json", "run.log")
OPTIONAL = ("versions.json", "walls.json", "history.jsonl")


class DigestError(ValueError):
    """A run that cannot be digested, or a digest that would overwrite another."""


# ---- the machine's paths, rewritten (the module docstring's convention) ----------------------

SYSTEM = ("/usr", "/etc", "/opt", "/dev", "/proc", "/sys", "/bin", "/sbin", "/lib", "/nix")  # kept
ROOTS = {"/tmp": "<tmp>", "/var/tmp": "<tmp>", **dict.fromkeys(("/work", "/mnt", "/scratch", "/data", "/srv"),
                                                                 "<machine>")}
_HOME = re.compile(r"/root(?=/|$)|/(?:home|Users)/[^/]+")
# an absolute path: a slash at the start, after a non-path character or after a JSON escape
# (\n, \t); it ends at white space, a quote, a bracket, a separator or a backslash. A slash
# after a placeholder (<run>/, ~/) starts none, so that the rewrite is idempotent.
_PATH = re.compile(r"(?:(?<=\\n)|(?<=\\t)|(?<![\w.~>$/\\]))/[A-Za-z_][^\s\"'<>,;:()\[\]{}|`\\]*")
# a file of a taichi_dem checkout: its package's modules, its registry's specs (registry/ is a
# link to taichi_dem/registry)
_IN_REPO = (re.compile(r"(.+)/taichi_dem/[\w/]+\.py$"), re.compile(r"(.+?)/(?:taichi_dem/)?registry/[\w/.-]+\.json$"))
_INTO = re.compile(r"^\S+ (?:start|resume|extend): .*, into (/.+)$", re.M)  # run.log: the run's directory
CHECKOUT = Path(__file__).resolve().parents[1]  # the checkout (or installation) digesting


def _forms(path) -> set[str]:
    """A directory as written and as resolved (a link, /private on macOS), without a trailing /."""
    p = Path(path).absolute()
    return {f for f in (str(p).rstrip("/"), str(p.resolve()).rstrip("/")) if f}


class PathRewrite:
    """Rewrites the absolute paths of a machine: ``runs`` become ``<run>``, this checkout and any
    path to a checkout's file ``<repo>``, the home directory ``~``, the rest under ``ROOTS``
    their root's placeholder; the longest prefix wins, system paths are kept."""

    def __init__(self, runs=()):
        home = os.path.expanduser("~").rstrip("/")
        self.known = [(d, "<run>") for r in runs for d in _forms(r)] + [(d, "<repo>") for d in _forms(CHECKOUT)]
        self.known += [(home, "~")] if home else []
        self.known += list(ROOTS.items())

    def path(self, p: str) -> str:
        """One absolute path rewritten; a system path, or one of no known kind, as it is."""
        if any(p == s or p.startswith(s + "/") for s in SYSTEM):
            return p
        known = self.known + [(m.group(1), "<repo>") for m in (r.match(p) for r in _IN_REPO) if m]
        if m := _HOME.match(p):
            known.append((m.group(0), "~"))
        hits = [(len(d), placeholder) for d, placeholder in known if p == d or p.startswith(d + "/")]
        if not hits:
            return p
        n, placeholder = max(hits)
        return placeholder + p[n:]

    def text(self, s: str) -> str:
        """Every absolute path in ``s`` rewritten (a full stop ending a sentence is no part of one)."""
        def one(m: re.Match) -> str:
            stem = m.group(0).rstrip(".")
            return self.path(stem) + m.group(0)[len(stem):]
        return _PATH.sub(one, s)


def _rewrite_netcdf(path: Path, rw: PathRewrite) -> bool:
    """The machine paths of the file's string attributes (global and each variable's) rewritten.
    The file is copied afresh, not changed in place (HDF5 keeps a replaced attribute's old bytes
    in the file): the same dimensions, variables (type, chunks, filters, their raw values as
    stored) and attributes, in order. True if an attribute changed (else the file is left as it
    is)."""
    import netCDF4

    def attrs(holder) -> dict:
        return {k: rw.text(v) if isinstance(v := holder.getncattr(k), str) else v
                for k in holder.ncattrs() if k != "_FillValue"}

    with netCDF4.Dataset(path) as src:
        if not any(rw.text(v) != v for h in [src, *src.variables.values()] for k in h.ncattrs()
                   if isinstance(v := h.getncattr(k), str)):
            return False
        partial = path.with_name(path.name + ".partial")
        try:
            with netCDF4.Dataset(partial, "w", format=src.data_model) as dst:
                dst.setncatts(attrs(src))
                for name, dim in src.dimensions.items():
                    dst.createDimension(name, None if dim.isunlimited() else len(dim))
                for name, var in src.variables.items():
                    var.set_auto_maskandscale(False)
                    chunks, filters = var.chunking(), var.filters()
                    out = dst.createVariable(
                        name, var.datatype, var.dimensions, endian=var.endian(),
                        fill_value=var.getncattr("_FillValue") if "_FillValue" in var.ncattrs() else None,
                        contiguous=chunks == "contiguous", chunksizes=None if chunks == "contiguous" else chunks,
                        zlib=filters["zlib"], complevel=filters["complevel"], shuffle=filters["shuffle"],
                        fletcher32=filters["fletcher32"])
                    out.set_auto_maskandscale(False)
                    out.setncatts(attrs(var))
                    if var.size:
                        out[...] = var[...]
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
    partial.replace(path)
    return True


def _rewrite_text(path: Path, rw: PathRewrite) -> bool:
    text = path.read_text(encoding="utf-8")
    new = rw.text(text)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


def clean_paths(folder: Path, run_dir=None) -> list[str]:
    """Rewrite the machine paths of every file in ``folder`` (a digest, or its staging copy) in
    place. The run's directories are ``run_dir`` (the run it is copied from) and those its log
    names (``into DIR``: moved since, or a digest cleaned in place). The names of the files
    changed."""
    folder = Path(folder)
    log = folder / "run.log"
    runs = _INTO.findall(log.read_text(encoding="utf-8")) if log.is_file() else []
    rw = PathRewrite([*runs, *([run_dir] if run_dir is not None else [])])
    return [p.name for p in sorted(folder.iterdir()) if p.is_file() and
            (_rewrite_netcdf(p, rw) if p.suffix == ".nc" else _rewrite_text(p, rw))]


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


def same_digest(a: Path, b: Path) -> bool:
    """Whether two folders hold the same files, byte for byte."""
    names = sorted(p.name for p in a.iterdir())
    return names == sorted(p.name for p in b.iterdir()) and all(
        filecmp.cmp(a / n, b / n, shallow=False) for n in names)


def write_digest(run_dir: Path, out: Path, replace: bool = False) -> tuple[Path, str]:
    """Copy the run's digest files into out/<run_dir's name>, their machine paths rewritten
    (``clean_paths``); (path, 'written' | 'replaced' | 'already there'). The copy is made beside
    the target and renamed into place."""
    run_dir = Path(run_dir)
    files = digest_files(run_dir)
    target = Path(out) / run_dir.resolve().name
    if target.exists() and not target.is_dir():
        raise DigestError(f"{target}: exists and is not a directory")
    staging = target.with_name(f".{target.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    for p in files:
        shutil.copy2(p, staging / p.name)
    clean_paths(staging, run_dir)
    verb = "written"
    if target.exists():
        same = same_digest(staging, target)
        if same or not replace:
            shutil.rmtree(staging)
            if same:
                return target, "already there"
            raise DigestError(f"{target}: a different digest is already there (pass --replace to replace it, "
                              "e.g. for a run continued since; --clean it first if it was made before "
                              "digests were cleaned)")
        shutil.rmtree(target)
        verb = "replaced"
    staging.rename(target)
    return target, verb


def clean_digest(folder: Path) -> list[str]:
    """``clean_paths`` of an existing digest, in place; DigestError if ``folder`` is not one
    (a run directory holds files a digest does not)."""
    folder = Path(folder)
    missing = [n for n in REQUIRED if not (folder / n).is_file()]
    if missing:
        raise DigestError(f"{folder}: not a digest (missing {', '.join(missing)})")
    extra = sorted(p.name for p in folder.iterdir() if p.name not in REQUIRED + OPTIONAL)
    if extra:
        raise DigestError(f"{folder}: not a digest (it holds {', '.join(extra)}: a run directory?)")
    return clean_paths(folder)


def main(argv=None) -> int:
    p = make_parser(
        "analysis.digest", "digest",
        "Copy each run's small files (time series, profiles, spec, status, log, versions, walls,\n"
        "history: what every table and stage of the analysis reads) into OUT/<run's directory\n"
        "name>, to be committed beside the numbers they carry; the machine's absolute paths in\n"
        "them rewritten (<run>, <repo>, ~, <tmp>, <machine>).",
        examples=[("runs/W_baseline_s0 --out results/runs", "results/runs/W_baseline_s0"),
                  ("runs/W_baseline_s0 --out results/runs --replace", "the same after the run was continued"),
                  ("--clean results/*/", "rewrite the machine paths of digests made before they were rewritten")],
        exit_codes=[(0, "written, already there or cleaned"),
                    (2, "bad input: not a run directory, still running, a different digest there, not a digest")])
    p.add_argument("runs", nargs="*", type=Path, help="run directories")
    p.add_argument("--out", type=Path, help="the folder that holds the digests (with run directories)")
    p.add_argument("--replace", action="store_true", help="replace a different digest of the same name")
    p.add_argument("--clean", nargs="+", type=Path, default=[], metavar="DIGEST",
                   help="rewrite the machine paths of existing digests in place")
    args = p.parse_args(argv)
    if args.runs and args.out is None:
        p.error("--out is required with run directories")
    if not args.runs and not args.clean:
        p.error("give run directories and --out, or --clean DIGEST ...")
    status = 0
    for run_dir in args.runs:
        try:
            target, verb = write_digest(run_dir, args.out, args.replace)
            print(f"{run_dir}: {verb} {target}")
        except (DigestError, OSError) as err:
            print(f"error: {err}", file=sys.stderr)
            status = EXIT_BAD_INPUT
    for folder in args.clean:
        try:
            changed = clean_digest(folder)
            print(f"{folder}: " + (f"cleaned {', '.join(changed)}" if changed else "already clean"))
        except (DigestError, OSError) as err:
            print(f"error: {err}", file=sys.stderr)
            status = EXIT_BAD_INPUT
    return status


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Our engine with one LAMMPS convention swapped in, to test whether it explains a
difference found by crosscheck.py (docs/CROSSCHECK.md). Nothing is patched: each variant is
a spec setting or a start state, run by the working tree's ``taichi_dem.run``.

    --slip lammps   Coulomb slip as LAMMPS's tangential mindlin / Luding's rule, the
                    sub-model ``contact.tangential = "history_lammps_slip"`` (docs/MODEL.md
                    Eq. 4b): on slip the spring holds the capped force minus the dashpot's.
    --slip ours     the unchanged law (a control: it must reproduce the reference run).
    --state NPZ     start the vibration from another settled state (x, v, w, e.g. the one
                    LAMMPS settled the same packing file into) with empty contact history.

The reference run's spec.json is run with the variant's override. Its settled bed comes from
a private copy of the filling cache (so both variants start from the reference run's state,
bit for bit, where the current code gives the reference run's bits), or with ``--state``
from NPZ (``filling.method = state``: the state as it is, contact history empty).

Example::

    nice -n 19 python3 validation/lammps/taichi_variant.py --slip lammps \\
        --ref $RUNS/deep_crosscheck_taichi --out $RUNS/deep_crosscheck_taichi_lmpslip
"""

import argparse
import os
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the working tree's taichi_dem

SLIP = {"ours": "history", "lammps": "history_lammps_slip"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--slip", choices=tuple(SLIP), required=True)
    ap.add_argument("--ref", required=True, help="the reference run folder (its spec.json is run)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scratch", default="/tmp/crosscheck_taichi_cache", help="the private filling cache")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="spec overrides passed on to taichi_dem.run (e.g. output.snapshot_every_periods=0.02)")
    ap.add_argument("--state", type=Path, default=None,
                    help="start from this npz (x, v, w) with empty contact history instead of the fill cache")
    args = ap.parse_args()
    spec_file = Path(args.ref) / "spec.json"
    overrides = [f"contact.tangential={SLIP[args.slip]}", *args.overrides]
    if args.state:
        overrides += ["filling.method=state", f"filling.file={args.state.resolve()}"]
    cache = Path(args.scratch)
    cache.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")
    from taichi_dem.experiment.filling import default_cache_dir
    for f in default_cache_dir().glob("fill-*.npz"):
        if not (cache / f.name).exists():
            shutil.copy2(f, cache / f.name)
    from taichi_dem.apps.run import main as run_main
    extra = [a for kv in overrides for a in ("--set", kv)]
    sys.exit(run_main([str(spec_file), "--out", args.out, "--threads", str(args.threads),
                       "--cache", str(cache), *extra]))


if __name__ == "__main__":
    main()

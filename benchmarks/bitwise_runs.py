"""Are two sets of run outputs the same bits? ``python benchmarks/bitwise_runs.py DIR_A DIR_B``

Pairs the files under DIR_A and DIR_B by their relative paths (run directories, a folder of
run directories, or filling caches) and compares every NetCDF file (``*.nc``: each variable's
dims, dtype, attributes and raw values, undecoded, byte for byte, so NaNs compare equal where
their bits do; the global attributes too, except those that name the code, the host or the
moment: ``source`` and ``history``) and every ``.npz`` file (checkpoints, packings: the same
arrays, each the same dtype, shape and bytes). Prints one line per file, identical or what
differs, and exits 1 on any difference or a file present on one side only (0 otherwise).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

VOLATILE_ATTRS = {"source", "history"}  # the commit and the command line, time and host of the run


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.hasobject:  # strings read back as objects: compare the values
        return bool(np.all(a == b))
    return np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def _same_attr(x, y) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return _same_array(np.asarray(x), np.asarray(y))
    return type(x) is type(y) and x == y


def compare_nc(a: Path, b: Path) -> list[str]:
    import xarray as xr

    diffs = []
    opts = dict(decode_cf=False, mask_and_scale=False, decode_times=False, cache=False)
    with xr.open_dataset(a, **opts) as da, xr.open_dataset(b, **opts) as db:
        if set(da.variables) != set(db.variables):
            diffs.append(f"variables {sorted(set(da.variables) ^ set(db.variables))} on one side only")
        for name in sorted(set(da.variables) & set(db.variables)):
            va, vb = da.variables[name], db.variables[name]
            if va.dims != vb.dims:
                diffs.append(f"{name}: dims {va.dims} != {vb.dims}")
            elif not _same_array(va.values, vb.values):
                diffs.append(f"{name}: values differ")
            keys = set(va.attrs) | set(vb.attrs)
            bad = [k for k in sorted(keys) if k not in va.attrs or k not in vb.attrs
                   or not _same_attr(va.attrs[k], vb.attrs[k])]
            if bad:
                diffs.append(f"{name}: attributes {bad} differ")
        keys = (set(da.attrs) | set(db.attrs)) - VOLATILE_ATTRS
        bad = [k for k in sorted(keys) if k not in da.attrs or k not in db.attrs
               or not _same_attr(da.attrs[k], db.attrs[k])]
        if bad:
            diffs.append(f"global attributes {bad} differ")
        if dict(da.sizes) != dict(db.sizes):
            diffs.append(f"dimensions {dict(da.sizes)} != {dict(db.sizes)}")
    return diffs


def compare_npz(a: Path, b: Path) -> list[str]:
    with np.load(a, allow_pickle=False) as za, np.load(b, allow_pickle=False) as zb:
        only = set(za.files) ^ set(zb.files)
        diffs = [f"arrays {sorted(only)} on one side only"] if only else []
        diffs += [f"{k}: differs" for k in sorted(set(za.files) & set(zb.files)) if not _same_array(za[k], zb[k])]
    return diffs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    args = p.parse_args(argv)
    pick = lambda root: {f.relative_to(root) for f in root.rglob("*") if f.suffix in (".nc", ".npz")}  # noqa: E731
    files_a, files_b = pick(args.a), pick(args.b)
    failed = False
    for rel in sorted(files_a | files_b):
        if rel not in files_a or rel not in files_b:
            print(f"{rel}: only under {args.a if rel in files_a else args.b}")
            failed = True
            continue
        diffs = (compare_nc if rel.suffix == ".nc" else compare_npz)(args.a / rel, args.b / rel)
        print(f"{rel}: {'identical' if not diffs else 'DIFFERENT: ' + '; '.join(diffs)}")
        failed |= bool(diffs)
    if not files_a | files_b:
        print("no .nc or .npz files found")
        return 1
    print("all identical" if not failed else "differences found")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

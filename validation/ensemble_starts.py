"""Starts of an ensemble from one settled bed, for two codes to run alike.

Each start is the bed (a taichi_dem state .npz: a packing-cache entry or a checkpoint) with
every grain's velocity perturbed by independent normal components of standard deviation
``--speed`` [m/s] (a few µm/s: below the settled bed's rms speed, enough for the runs to part
as independent pours would), seeded by the start's number, positions and spins unchanged.
taichi_dem starts from one with ``filling.method = "state"``, LIGGGHTS with
``validation/liggghts/control.py --state``: both from the same x, v, w, contact history
empty.

    python validation/ensemble_starts.py BED.npz --out DIR --starts 3 --speed 5e-6
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def perturbed(state: dict, speed: float, seed: int) -> dict:
    """``state`` with v + N(0, speed²) per component, drawn from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    v = state["v"] + rng.normal(0.0, speed, size=state["v"].shape)
    return {**state, "v": v}


def read_bed(path: Path) -> dict:
    """x, v, w, radius of a taichi_dem state .npz [SI]."""
    with np.load(path) as d:
        missing = [k for k in ("x", "v", "w", "radius") if k not in d.files]
        if missing:
            raise ValueError(f"{path}: not a taichi_dem state (no {', '.join(missing)})")
        return {k: np.asarray(d[k], dtype=np.float64) for k in ("x", "v", "w", "radius")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bed", type=Path, help="the settled bed: a taichi_dem state .npz")
    ap.add_argument("--out", type=Path, required=True, help="folder for start_<k>.npz and starts.json")
    ap.add_argument("--starts", type=int, default=3)
    ap.add_argument("--speed", type=float, default=5e-6, help="standard deviation of each velocity component [m/s]")
    args = ap.parse_args(argv)
    try:
        bed = read_bed(args.bed)
    except (OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    rms = float(np.sqrt((bed["v"] ** 2).sum(axis=1).mean()))
    for k in range(args.starts):
        np.savez(args.out / f"start_{k}.npz", **perturbed(bed, args.speed, k))
    (args.out / "starts.json").write_text(json.dumps(
        {"bed": args.bed.name, "starts": args.starts, "speed_m_s": args.speed, "seeds": list(range(args.starts)),
         "bed_rms_speed_m_s": rms, "particles": int(len(bed["x"]))}, indent=1) + "\n")
    print(f"wrote {args.starts} starts into {args.out} (bed rms speed {rms:.3g} m/s, perturbation {args.speed:g} m/s "
          "per component)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Our engine with one LAMMPS convention swapped in, to test whether it explains a
difference found by crosscheck.py (docs/CROSSCHECK.md).

The run uses a copy of taichi_dem at the commit that produced the reference run (read from
the run's versions.json and extracted with ``git archive`` into a scratch folder), so the
working tree, which others are editing, is neither used nor touched. The variant is applied
by replacing ``contact_force`` in the copy's ``forces`` module before any kernel compiles.
The names patched are those of the reference run's code, the flat layout before commit
9812687 (``taichi_dem.forces.contact_force``, ``taichi_dem.filling.fill``,
``taichi_dem.run.main``), not the working tree's; for a run made by later code this script
does not apply (the variant would be a contact sub-model there):

    --slip lammps   Coulomb slip as LAMMPS's tangential mindlin / Luding's rule: after the
                    cap the spring holds the capped force MINUS the damping term,
                    k_t xi = F_cap - gamma_t v_t, instead of ours, k_t xi = F_cap
                    (pair_granular.cpp:518, fix_wall_gran.cpp "history = -1/k (Fscrit fs/|fs|
                    + damp vtr)").
    --slip ours     the unchanged law (a control: it must reproduce the reference run).
    --state NPZ     start the vibration from another settled state (x, v, w, e.g. the one
                    LAMMPS settled the same packing file into) with empty contact history.

The settled packing is taken from a private copy of the filling cache, so both variants
start from the reference run's state, bit for bit. The run goes through the copy's own
``taichi_dem.run``, so its output files have the reference run's layout.

Example::

    nice -n 19 python3 validation/lammps/taichi_variant.py --slip lammps \\
        --ref /work/runs/deep_crosscheck_taichi --out /work/runs/deep_crosscheck_taichi_lmpslip
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def prepare_code(commit: str, where: Path) -> Path:
    where.mkdir(parents=True, exist_ok=True)
    if not (where / "taichi_dem" / "run.py").is_file():
        arch = subprocess.run(["git", "-C", str(REPO), "archive", commit, "taichi_dem"],
                              check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=arch, check=True)
    return where


def patch_slip_lammps() -> None:
    import taichi as ti

    import taichi_dem.contact_law as cl
    import taichi_dem.forces as forces

    vec3, tangent_history = cl.vec3, cl.tangent_history

    @ti.func
    def contact_force(en: vec3, delta: ti.f64, vc: vec3, w_rel: vec3, r_eff: ti.f64, i_eff: ti.f64,
                      xi: vec3, mu_s: ti.f64, mu_r: ti.f64, law: ti.template(), dt: ti.f64, inv_dt: ti.f64):
        root = ti.sqrt(r_eff * delta)
        stiff = law.hertz * root
        delta_dot = -vc.dot(en)
        fn_elastic = stiff * delta
        fn = ti.max(0.0, fn_elastic + 1.5 * law.a_n * stiff * delta_dot)
        vt = vc - vc.dot(en) * en
        xi_new = tangent_history(xi, en) + vt * dt
        kt = law.kt * root
        damp = (law.a_t * root) * vt
        ft = kt * xi_new + damp
        ft2 = ft.norm_sqr()
        cap = mu_s * fn
        if ft2 > cap * cap:
            ft = ft * (cap / ti.sqrt(ft2))
            xi_new = (ft - damp) / kt  # LAMMPS mindlin: the spring holds the capped force minus damping
        mr = vec3(0.0)
        w2 = w_rel.norm_sqr()
        if w2 > 0.0:
            m_roll = mu_r * fn_elastic * r_eff
            lim = i_eff * inv_dt
            if inv_dt > 0.0 and m_roll * m_roll >= lim * lim * w2:
                mr = -lim * w_rel
            else:
                mr = -(m_roll / ti.sqrt(w2)) * w_rel
        return -fn * en, ft, mr, xi_new

    forces.contact_force = contact_force
    cl.contact_force = contact_force


def patch_start_state(npz: str) -> None:
    """Start the vibration from the positions and velocities in ``npz`` (x, v, w; e.g. the
    state LAMMPS settled into) with all contact history empty, instead of the filling
    cache: what taichi_dem/filling.py's fill() does after its settling, without settling."""
    import numpy as np

    import taichi_dem.filling as filling

    def fill(spec, cache_dir=None, progress=None):
        from taichi_dem.constants import derive
        from taichi_dem.system import Geometry, build_engine
        with np.load(npz) as d:
            x, v, w = d["x"], d["v"], d["w"]
        consts = derive(spec)
        geo = Geometry.of(spec)
        eng = build_engine(spec, len(x), vibrating=False, consts=consts)
        eng.set_state(x, v, w, consts=consts)  # clears all contact history
        state = {**eng.get_state(), **filling.measure_bed(eng, spec, geo, consts)}
        if progress:
            progress("bed (from " + npz + "): " + ", ".join(
                f"{k[4:]} {float(val):.4g}" for k, val in state.items() if k.startswith("bed_")))
        return state

    filling.fill = fill


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--slip", choices=("ours", "lammps"), required=True)
    ap.add_argument("--ref", default="/work/runs/deep_crosscheck_taichi", help="the reference run folder")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scratch", default="/tmp/crosscheck_taichi_code")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="spec overrides passed on to taichi_dem.run (e.g. output.snapshot_every_periods=0.02)")
    ap.add_argument("--state", default=None,
                    help="start from this npz (x, v, w) with empty contact history instead of the fill cache")
    args = ap.parse_args()
    ref = Path(args.ref)
    commit = json.loads((ref / "versions.json").read_text())["git_commit"]
    code = prepare_code(commit, Path(args.scratch) / commit[:12])
    cache = Path(args.scratch) / "cache"
    cache.mkdir(parents=True, exist_ok=True)
    for f in Path(os.environ.get("TAICHI_DEM_CACHE", "/work/runs/cache")).glob("fill-*.npz"):
        if not (cache / f.name).exists():
            shutil.copy2(f, cache / f.name)
    sys.path.insert(0, str(code))
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")
    import taichi_dem  # noqa: F401  (the copy)
    assert Path(taichi_dem.__file__).resolve().is_relative_to(code.resolve()), taichi_dem.__file__
    if args.slip == "lammps":
        patch_slip_lammps()
    if args.state:
        patch_start_state(args.state)
    from taichi_dem.run import main as run_main
    extra = [a for kv in args.overrides for a in ("--set", kv)]
    sys.exit(run_main([str(ref / "spec.json"), "--out", args.out, "--threads", str(args.threads),
                       "--cache", str(cache), *extra]))


if __name__ == "__main__":
    main()

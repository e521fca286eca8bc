"""taichi_dem against LIGGGHTS 3.8 on the same settled dense bed, alternating, in one run.

    python benchmarks/compare_liggghts.py [--n 20000] [--steps 1000] [--pairs 3] [--ranks 2]

Both codes get the same FCC bed of paper particles (docs/MODEL.md §5 material, dt =
t_col/30) in a square box of plane walls (47 d wide), settle it for ``--settle`` steps,
then run ``--steps`` timed steps; this is repeated ``--pairs`` times, the codes
alternating. LIGGGHTS runs `pair gran model hertz tangential history rolling_friction cdt`
with ``--ranks`` MPI ranks; its time is its own "Loop time" of the timed run. taichi_dem runs
on ti.cpu with all cores. Prints a table and one JSON line with both throughputs and their
ratio (median of the pairs' ratios).

LIGGGHTS's Hertz model uses its own damping law (from the same ε) and one friction table
for particles and walls (here the particle-particle values), so the two runs do the same
amount of contact work but are not the same physics to the last digit.
"""

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

LIGGGHTS_INPUT = """\
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data bed.data
neighbor {skin} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {Y}
fix m2 all property/global poissonsRatio peratomtype {nu}
fix m3 all property/global coefficientRestitution peratomtypepair 1 {eps}
fix m4 all property/global coefficientFriction peratomtypepair 1 {mu_s}
fix m5 all property/global coefficientRollingFriction peratomtypepair 1 {mu_r}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {dt}
fix gravi all gravity {g} vector 0.0 0.0 -1.0
fix wz all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 zplane 0.0
fix wx0 all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 xplane 0.0
fix wx1 all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 xplane {side}
fix wy0 all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 yplane 0.0
fix wy1 all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 yplane {side}
fix integr all nve/sphere
thermo_style custom step atoms ke
thermo {thermo}
run {settle}
run {steps}
"""


def write_liggghts_case(folder: Path, x, spec, consts, side, settle, steps):
    d = spec.particles.diameter
    lines = ["LIGGGHTS data file written by taichi_dem benchmarks/compare_liggghts.py", "",
             f"{len(x)} atoms", "1 atom types", "",
             f"{-d} {side + d} xlo xhi", f"{-d} {side + d} ylo yhi", f"{-d} {x[:, 2].max() + 4 * d} zlo zhi",
             "", "Atoms", ""]
    lines += [f"{i + 1} 1 {d} {spec.particles.density} {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}"
              for i, p in enumerate(x)]
    (folder / "bed.data").write_text("\n".join(lines) + "\n")
    fr = spec.friction.particle_particle
    (folder / "in.bed").write_text(LIGGGHTS_INPUT.format(
        skin=spec.numerics.skin_fraction * d, Y=spec.material.youngs_modulus, nu=spec.material.poisson_ratio,
        eps=spec.material.restitution, mu_s=fr.sliding, mu_r=fr.rolling, dt=consts.dt, g=consts.gravity,
        side=side, thermo=max(settle, steps), settle=settle, steps=steps))


def run_liggghts(folder: Path, ranks: int) -> tuple[float, int]:
    """(loop time of the last run [s], atoms at the end)."""
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "liggghts", "-in", "in.bed",
           "-log", "log.liggghts", "-screen", "none"]
    subprocess.run(cmd, cwd=folder, check=True, capture_output=True, text=True, timeout=3600)
    log = (folder / "log.liggghts").read_text()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", log)
    atoms = re.findall(r"^\s*\d+\s+(\d+)\s+[0-9.eE+-]+\s*$", log, re.M)
    return float(loops[-1][0]), int(atoms[-1]) if atoms else -1


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=20000)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--settle", type=int, default=1000)
    p.add_argument("--pairs", type=int, default=3)
    p.add_argument("--ranks", type=int, default=2)
    args = p.parse_args(argv)
    if not shutil.which("liggghts"):
        sys.exit("liggghts not found: apt-get install --no-install-recommends liggghts")

    from taichi_dem.engine import backend
    backend.init("cpu")
    from throughput import bed_positions, build_bed

    from taichi_dem.model.constants import derive
    from taichi_dem.model.spec import load_spec

    spec = load_spec(ROOT / "registry" / "paper_baseline.json")
    consts = derive(spec)
    x, side = bed_positions(args.n, spec)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_liggghts_case(folder, x, spec, consts, side, args.settle, args.steps)
        for k in range(args.pairs):
            loop, atoms = run_liggghts(folder, args.ranks)
            lig = args.n * args.steps / loop
            eng = build_bed(args.n, spec, consts)
            eng.step(args.settle)
            t0 = time.perf_counter()
            eng.step(args.steps)
            ours = args.n * args.steps / (time.perf_counter() - t0)
            rows.append((lig, ours, atoms))
            print(f"pair {k + 1}: LIGGGHTS {lig / 1e6:.2f} M particle-steps/s ({atoms} atoms left), "
                  f"taichi_dem {ours / 1e6:.2f} M, ratio {ours / lig:.2f}", file=sys.stderr)
    ratios = [o / lig for lig, o, _ in rows]
    out = {"n": args.n, "steps": args.steps, "liggghts_ranks": args.ranks,
           "liggghts_particle_steps_per_s": statistics.median(r[0] for r in rows),
           "taichi_dem_particle_steps_per_s": statistics.median(r[1] for r in rows),
           "ratio_median_of_pairs": statistics.median(ratios)}
    print(f"{'code':>12} {'M particle-steps/s (median)':>28}")
    print(f"{'LIGGGHTS':>12} {out['liggghts_particle_steps_per_s'] / 1e6:>28.2f}")
    print(f"{'taichi_dem':>12} {out['taichi_dem_particle_steps_per_s'] / 1e6:>28.2f}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()

"""taichi_dem against LAMMPS on the vibrated deep case, same state, same law, one after the
other: ``python benchmarks/lammps_side_by_side.py STATE.npz --out DIR [--periods P]``.

Both codes start from the settled bed in STATE.npz (a fill-cache entry of the deep baseline,
x, v, w; every contact history empty) and vibrate it for P periods under the cross-check's
set-up (docs/CROSSCHECK.md: registry/deep/baseline.json with rolling friction off, LAMMPS's
``pair granular hertz/material ... damping viscoelastic``, the run in the tube's frame):
ours with 1 and 2 threads (``taichi_dem.run --threads N``), LAMMPS with 1 and 2 MPI ranks
(``mpirun -np N lmp``, the processor grid cut in x and y: ``processors * * 1``, since the
default cuts z and leaves one rank all the grains of the bed). Each code's rate is its loop
alone: ours the particle-steps/s the run records after its kernels compiled (the cache's
rates.json), LAMMPS's its ``Loop time`` of the vibration. Prints one table (steps/s,
particle-steps/s, µs per particle-step, and the ratio of the two codes at each count); run
it on an otherwise idle machine.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "validation" / "lammps"))  # crosscheck.py

NOROLL = ["friction.particle_particle.rolling=0", "friction.particle_wall.rolling=0"]


def ours(spec_file: Path, state: Path, out: Path, periods: float, threads: int) -> dict:
    """Our run of ``periods`` from ``state``, with ``threads``: its loop's rate."""
    from taichi_dem.apps.cost import read_rates

    sets = [*NOROLL, f"vibration.periods={periods}", "output.tracer_periods=[0]", "filling.method=state",
            f"filling.file={state.resolve()}"]
    cache = out / f"cache_t{threads}"  # for the rate the run records
    run_dir = out / f"ours_t{threads}"
    cmd = [sys.executable, "-m", "taichi_dem.run", str(spec_file), "--out", str(run_dir), "--threads", str(threads),
           "--cache", str(cache), "-q", "--force", *[a for kv in sets for a in ("--set", kv)]]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=REPO)
    wall = time.perf_counter() - t0
    rate = read_rates(cache)[-1]
    n = rate["particles"]
    steps = json.loads((run_dir / "status.json").read_text())["steps"]
    return {"code": "taichi_dem", "count": threads, "particles": n, "steps": steps, "wall_s": wall,
            "particle_steps_per_s": rate["particle_steps_per_s"], "run_dir": run_dir}


def lammps(run_spec: Path, state: Path, out: Path, periods: float, ranks: int) -> dict:
    """LAMMPS's run of ``periods`` from ``state`` with ``ranks`` MPI ranks: its loop's rate."""
    from crosscheck import loop_times

    work = out / f"lammps_np{ranks}"
    subprocess.run([sys.executable, str(REPO / "validation" / "lammps" / "crosscheck.py"), "write", "--spec",
                    str(run_spec), "--start", "state", "--state", str(state), "--out", str(work),
                    "--periods", str(periods)], check=True, cwd=REPO)
    if ranks > 1:  # LAMMPS's default grid cuts z, where the bed is all in the lower part: cut x and y instead
        script = work / "in.crosscheck"
        script.write_text(script.read_text().replace("read_data packing.data",
                                                     "processors * * 1\nread_data packing.data", 1))
    t0 = time.perf_counter()
    with open(work / "screen.txt", "w") as fh:
        subprocess.run(["mpirun", "--allow-run-as-root", "-np", str(ranks), "lmp", "-in", "in.crosscheck",
                        "-log", "log.lammps"], check=True, cwd=work, stdout=fh, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    seconds, steps, _cpu = max(loop_times(work / "log.lammps"), key=lambda loop: loop[1])  # the vibration
    with np.load(state) as d:
        n = len(d["x"])
    return {"code": "LAMMPS", "count": ranks, "particles": n, "steps": steps, "wall_s": wall,
            "particle_steps_per_s": n * steps / seconds}


def table(rows: list[dict]) -> str:
    lines = ["| code | threads / ranks | particles | steps | wall [s] | steps/s (loop) | particle-steps/s | "
             "µs per particle-step | taichi_dem / LAMMPS |", "|---|---|---|---|---|---|---|---|---|"]
    by = {(r["code"], r["count"]): r for r in rows}
    for r in rows:
        rate = r["particle_steps_per_s"]
        other = by.get(("LAMMPS", r["count"]))
        ratio = f"{rate / other['particle_steps_per_s']:.2f}" if r["code"] == "taichi_dem" and other else ""
        lines.append(f"| {r['code']} | {r['count']} | {r['particles']:,} | {r['steps']:,} | {r['wall_s']:.0f} | "
                     f"{rate / r['particles']:.0f} | {rate:,.0f} | {1e6 / rate:.3f} | {ratio} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("state", type=Path, help="the settled deep bed: a fill-cache entry (x, v, w)")
    ap.add_argument("--out", type=Path, required=True, help="a scratch folder for the four runs")
    ap.add_argument("--spec", type=Path, default=REPO / "taichi_dem" / "registry" / "deep" / "baseline.json")
    ap.add_argument("--periods", type=float, default=1.0)
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 2], help="threads and ranks")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for count in args.counts:
        mine = ours(args.spec, args.state, args.out, args.periods, count)
        rows.append(mine)
        rows.append(lammps(mine["run_dir"] / "spec.json", args.state, args.out, args.periods, count))
        print(table(rows), flush=True)
    (args.out / "side_by_side.md").write_text(table(rows) + "\n")
    print(f"wrote {args.out / 'side_by_side.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""The deep case's silo controls in LIGGGHTS 3.8, from our settled bed (validation/liggghts/README.md).

LIGGGHTS's ``model hertz tangential history`` (constant-restitution dashpot, tangential
damping on) on the settled bed of taichi_dem's fill cache, in the lab frame: the tube is an
STL mesh of the closed annulus moved by ``fix move/mesh ... wiggle``, the silo's side wall and
floor are primitive walls. The dump is analysed with validation/lammps/crosscheck.py's
``observables`` (frame "lab"), so OUT/liggghts_timeseries.csv has the columns and definitions
of crosscheck's lammps_timeseries.csv.

Subcommands::

    write    --out DIR [--spec S] [--state NPZ] [--periods P] [--silo-friction spec|on]
             tube.stl, packing.data, in.control, meta.json
    run      --out DIR          nice -n 19 liggghts (one process) in DIR -> dump.xyz, speed.json
    analyse  --out DIR          dump.xyz -> DIR/liggghts_timeseries.csv
    digest   --out DIR --to D   the analysed run's few kB for results/: liggghts_timeseries.csv,
                                meta.json (its input files named by file name only), speed.json
    all      write + run + analyse
    checks   --out DIR          (1) Hertz force of single grains on the walls, (2) head-on
                                impacts at 1 m/s, (3) a few steps of the production input
                                (LIGGGHTS warnings) -> DIR/checks.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import time as _time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "validation" / "lammps"))
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")
import crosscheck as cc  # noqa: E402  (observables, read_dump, Drive, geometry, constants, vibration_dt)

# where the runs are: $TAICHI_DEM_RUNS, default runs/ in the working directory (the checkout's
# runs/, ignored by git). The default spec is the stored spec of validation/damping/README.md's
# run A control (the deep control, rolling friction off, 8 periods); the default state is that
# spec's entry in taichi_dem's fill cache ($TAICHI_DEM_CACHE, default ~/.cache/taichi_dem),
# which the run A baseline poured (README.md, "Commands").
RUNS = Path(os.environ.get("TAICHI_DEM_RUNS", "runs"))
DEFAULT_SPEC = str(RUNS / "A_visco_control" / "spec.json")
# LIGGGHTS's nominal coefficientRestitution whose beta (normal_model_hertz.h, a linear-spring
# formula on a Hertz contact) gives an actual restitution of 0.5 (docs/MODEL.md §3b)
E_NOMINAL = 0.4363
# atom (material) types: grains, tube, silo side wall, silo floor
T_GRAIN, T_TUBE, T_SIDE, T_FLOOR = 1, 2, 3, 4
N_TYPES = 4

# the tube's mesh (README.md, "The tube mesh"). LIGGGHTS counts one contact for a grain that
# touches two neighbouring facets only if they are 'coplanar' (normals within CURVATURE_DEG);
# an edge between coplanar facets is inactive, one between non-coplanar facets active once.
# The inner face (concave for its grains, whose centres project into several facets) must
# therefore be coplanar, the outer face (convex: near an edge a grain projects into no facet,
# only an active edge holds it) must not be; and every triangle's smallest angle must exceed
# the curvature (fix mesh/surface) and 0.5 deg (the soft limit of surface_mesh_I.h).
N_IN = 256                   # inner face segments (facet angle 1.41 deg < CURVATURE_DEG)
N_OUT = 128                  # outer face segments (2.81 deg > CURVATURE_DEG)
CURVATURE_DEG = 1.6          # fix mesh/surface curvature [deg]
MIN_ANGLE_DEG = 1.65         # every triangle's smallest angle must exceed this
Z_FINE = 0.13                # the grains' reach on the tube, tube frame [m] (LAMMPS control: 0.091)
H_IN = 0.0033                # inner-face row height below Z_FINE [m]
H_OUT = 0.0075               # outer-face row height below Z_FINE [m]
N_TOP = 32                   # segments above Z_FINE (no grain gets there)
H_TOP = 0.025                # row height above Z_FINE [m]
H_TRANS = 0.003              # height of the rows that change the segment count [m]


# ----------------------------------------------------------------------------------------
# the tube as an STL mesh
# ----------------------------------------------------------------------------------------

def _ring(r: float, z: float, n: int, n_ref: int = N_IN) -> np.ndarray:
    """n points on a circle; angles as 2 pi j/n_ref with j = k n_ref/n, so that circles of
    different counts share bit-identical points."""
    step = n_ref // n
    a = 2.0 * math.pi * (np.arange(n) * step) / n_ref
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n, z)])


def _band(lo: np.ndarray, hi: np.ndarray) -> list:
    """Triangles between two closed polylines of equal count (quads split along a diagonal)."""
    n = len(lo)
    tris = []
    for k in range(n):
        k1 = (k + 1) % n
        tris.append((lo[k], lo[k1], hi[k1]))
        tris.append((lo[k], hi[k1], hi[k]))
    return tris


def _fan(fine: np.ndarray, coarse: np.ndarray) -> list:
    """Triangles between a closed polyline of m*n points and one of n points whose points are
    every m-th of the first's (in angle): fans from both coarse ends and one middle triangle."""
    n, m = len(coarse), len(fine) // len(coarse)
    s = m // 2
    tris = []
    for k in range(n):
        c0, c1 = coarse[k], coarse[(k + 1) % n]
        f = [fine[(m * k + j) % len(fine)] for j in range(m + 1)]
        tris += [(c0, f[j], f[j + 1]) for j in range(s)]
        tris.append((c0, f[s], c1))
        tris += [(c1, f[j], f[j + 1]) for j in range(s, m)]
    return tris


def _rows(z0: float, z1: float, hmax: float) -> np.ndarray:
    return np.linspace(z0, z1, int(math.ceil((z1 - z0) / hmax - 1e-9)) + 1)


def _face(r: float, z_lo: float, z_hi: float, n_low: int, h_low: float) -> list:
    """One cylinder face: n_low segments in rows <= h_low up to z_lo + Z_FINE, a row that
    goes to N_TOP segments, N_TOP segments in rows <= H_TOP above."""
    zf = z_lo + Z_FINE
    tris = []
    rows = _rows(z_lo, zf, h_low)
    for a, b in zip(rows[:-1], rows[1:]):
        tris += _band(_ring(r, a, n_low), _ring(r, b, n_low))
    tris += _fan(_ring(r, zf, n_low), _ring(r, zf + H_TRANS, N_TOP))
    rows = _rows(zf + H_TRANS, z_hi, H_TOP)
    for a, b in zip(rows[:-1], rows[1:]):
        tris += _band(_ring(r, a, N_TOP), _ring(r, b, N_TOP))
    return tris


def tube_triangles(geo: dict) -> np.ndarray:
    """(M, 3, 3) triangles of the closed annulus r_in..r_out, z_lo..z_hi (tube at rest)."""
    r_in, z_lo, z_hi = geo["r_in"], geo["z_lo"], geo["z_hi"]
    # outer face: vertices at r_out/sqrt(cos(pi/N)), so that the facets lie within
    # +-r_out(1-cos(pi/N))/2 = +-0.69 um of the cylinder r_out
    r_o = outer_vertex_radius(geo)
    tris = _face(r_in, z_lo, z_hi, N_IN, H_IN) + _face(r_o, z_lo, z_hi, N_OUT, H_OUT)
    tris += _fan(_ring(r_in, z_lo, N_IN), _ring(r_o, z_lo, N_OUT))      # bottom ring
    tris += _band(_ring(r_in, z_hi, N_TOP), _ring(r_o, z_hi, N_TOP))    # top ring
    return np.array(tris, dtype=float)


def outer_vertex_radius(geo: dict) -> float:
    return geo["r_out"] / math.sqrt(math.cos(math.pi / N_OUT))


def triangle_min_angles(tri: np.ndarray) -> np.ndarray:
    """Smallest interior angle of every triangle [deg]."""
    out = []
    for k in range(3):
        a = tri[:, (k + 1) % 3] - tri[:, k]
        b = tri[:, (k + 2) % 3] - tri[:, k]
        c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return np.min(out, axis=0)


def write_stl(path: Path, tri: np.ndarray, name: str = "tube") -> None:
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    with open(path, "w") as fh:
        fh.write(f"solid {name}\n")
        for t, nn in zip(tri, n):
            fh.write(f" facet normal {nn[0]:.9e} {nn[1]:.9e} {nn[2]:.9e}\n  outer loop\n")
            for p in t:
                fh.write(f"   vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
            fh.write("  endloop\n endfacet\n")
        fh.write(f"endsolid {name}\n")


# ----------------------------------------------------------------------------------------
# data file and input script
# ----------------------------------------------------------------------------------------

def write_data(path: Path, x, radius, density: float, box: list, v=None, w=None) -> None:
    """LIGGGHTS atom_style sphere data file ('id type diameter density x y z'), N_TYPES types,
    the grains of type T_GRAIN = 1 (crosscheck.py's writer)."""
    cc.write_data(path, x, radius, density, box, v, w, n_types=N_TYPES,
                  title="LIGGGHTS data file (validation/liggghts/control.py)", atoms="Atoms")


def materials(spec: dict, restitution: float = E_NOMINAL) -> dict:
    """Per-type Y, nu and per-pair e, mu (type 1 grains, 2 tube, 3 silo side, 4 floor)."""
    c = cc.constants(spec)
    mu = np.full((N_TYPES, N_TYPES), c["mu_s_pw"])
    mu[T_GRAIN - 1, T_GRAIN - 1] = c["mu_s_pp"]
    for t, wall in ((T_SIDE, "side"), (T_FLOOR, "floor")):
        m = cc.silo_friction(spec, wall, c)
        mu[T_GRAIN - 1, t - 1] = mu[t - 1, T_GRAIN - 1] = m
    return {"Y": [c["Y"]] * N_TYPES, "nu": [c["nu"]] * N_TYPES,
            "e": np.full((N_TYPES, N_TYPES), restitution).tolist(), "mu": mu.tolist()}


def _matrix(a) -> str:
    return " ".join(f"{v:.10g}" for row in a for v in row)


def model_keywords(limit_force: str) -> str:
    """The contact model of every pair and wall fix (tangential_damping on is LIGGGHTS's default)."""
    return "model hertz tangential history"


def settings_keywords(limit_force: str) -> str:
    """Model settings, after the wall's geometry (LIGGGHTS parses them last)."""
    return f"limitForce {limit_force}"


def liggghts_head(spec: dict, mat: dict, dt: float, data: str = "packing.data", limit_force: str = "on") -> list:
    c = cc.constants(spec)
    return [
        "# generated by validation/liggghts/control.py (README.md)",
        "atom_style sphere", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si",
        f"read_data {data}",
        f"neighbor {0.2 * 2 * c['R']:.10g} bin", "neigh_modify delay 0",
        "# material: one type per material/friction class (1 grains, 2 tube, 3 silo side, 4 floor)",
        f"fix m1 all property/global youngsModulus peratomtype {' '.join(f'{v:.10g}' for v in mat['Y'])}",
        f"fix m2 all property/global poissonsRatio peratomtype {' '.join(f'{v:.10g}' for v in mat['nu'])}",
        f"fix m3 all property/global coefficientRestitution peratomtypepair {N_TYPES} {_matrix(mat['e'])}",
        f"fix m4 all property/global coefficientFriction peratomtypepair {N_TYPES} {_matrix(mat['mu'])}",
        ("# Hertz, constant-restitution dashpot, tangential damping on (default), limitForce "
         f"{limit_force}, no rolling friction"),
        f"pair_style gran {model_keywords(limit_force)} {settings_keywords(limit_force)}",
        "pair_coeff * *",
        f"timestep {dt:.17g}",
    ]


def liggghts_walls(geo: dict, move: str | None = None, limit_force: str = "on") -> list:
    mk, sk = model_keywords(limit_force), settings_keywords(limit_force)
    out = [
        f"fix tube all mesh/surface file tube.stl type {T_TUBE} curvature {CURVATURE_DEG:g}",
        f"fix wtube all wall/gran {mk} mesh n_meshes 1 meshes tube {sk}",
        (f"fix wside all wall/gran {mk} primitive type {T_SIDE} "
         f"zcylinder {geo['silo_r']:.10g} 0. 0. {sk}"),
        (f"fix wfloor all wall/gran {mk} primitive type {T_FLOOR} "
         f"zplane {geo['bottom']:.10g} {sk}"),
    ]
    if move:
        out.append(move)
    return out


def production_input(spec: dict, mat: dict, drive, dt: float, n_steps: int, dump_every: int,
                     thermo_every: int, limit_force: str = "on") -> str:
    geo = cc.geometry(spec)
    if drive.start != "sine":
        raise SystemExit("liggghts: only the 'sine' start (z = A sin wt from the rest position) is a wiggle")
    out = liggghts_head(spec, mat, dt, limit_force=limit_force)
    out += liggghts_walls(geo, (f"fix move all move/mesh mesh tube wiggle amplitude 0. 0. {drive.A:.10g} "
                                f"period {drive.T:.17g}"), limit_force)
    out += [
        f"fix grav all gravity {spec['gravity']:.17g} vector 0. 0. -1.",
        "fix integr all nve/sphere",
        "thermo_style custom step time cpu ke atoms",
        f"thermo {thermo_every}",
        "thermo_modify lost error norm no flush yes",
        f"dump d all custom {dump_every} dump.xyz id x y z vz radius",
        'dump_modify d sort id format "%d %.12g %.12g %.12g %.12g %.12g"',
        f"run {n_steps}",
    ]
    return "\n".join(out) + "\n"


def box_of(geo: dict, drive, x: np.ndarray, pad: float) -> list:
    return [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
            geo["bottom"] - pad, max(geo["z_hi"] + drive.A, float(x[:, 2].max())) + 0.05]


def prepare(args) -> tuple[dict, dict, object]:
    spec = json.loads(Path(args.spec).read_text())
    spec["_source"] = str(args.spec)
    if getattr(args, "silo_friction", "spec") == "on":
        spec.setdefault("controls", {})["frictionless_silo"] = "none"
        spec["name"] = spec.get("name", "") + " [silo friction on: the baseline]"
    if getattr(args, "periods", None) is not None:
        spec["vibration"]["periods"] = args.periods
    c = cc.constants(spec)
    return spec, c, cc.Drive(spec["vibration"])


def cmd_write(args) -> Path:
    spec, c, drive = prepare(args)
    geo = cc.geometry(spec)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    st = cc.read_state_npz(args.state)
    tri = tube_triangles(geo)
    amin = triangle_min_angles(tri)
    if amin.min() < MIN_ANGLE_DEG:
        raise SystemExit(f"tube mesh: smallest angle {amin.min():.3f} deg < {MIN_ANGLE_DEG}")
    write_stl(out / "tube.stl", tri)
    write_data(out / "packing.data", st["x"], st["radius"], spec["particles"]["density"],
               box_of(geo, drive, st["x"], 2 * c["R"]), st["v"], st["w"])
    dt, per_sample, sps = cc.vibration_dt(spec, c)
    T = drive.T
    n_steps = int(round(spec["vibration"]["periods"] * T / dt))
    dump_every = per_sample * (sps // 50) if sps % 50 == 0 else max(1, int(round(T / 50 / dt)))
    thermo_every = max(1, int(round(T / 10 / dt)))
    mat = materials(spec, args.restitution)
    (out / "in.control").write_text(production_input(spec, mat, drive, dt, n_steps, dump_every, thermo_every,
                                                                 args.limit_force))
    meta = {"spec": spec, "constants": c, "dt": dt, "n_steps": n_steps, "dump_every": dump_every,
            "periods": spec["vibration"]["periods"], "source": str(args.state), "start_mode": "state",
            "n_particles": int(len(st["x"])), "drive_start": drive.start, "frame": "lab", "step0": 0,
            "code": "LIGGGHTS-PUBLIC 3.8.0 (Debian liggghts 3.8.0+repack1-9+b2), serial",
            "contact": "pair gran / wall/gran model hertz tangential history (defaults: tangential_damping on, "
                       "limitForce off), no rolling friction",
            "coefficientRestitution": args.restitution, "limitForce": args.limit_force, "materials": mat,
            "mesh": {"triangles": int(len(tri)), "n_in": N_IN, "n_out": N_OUT, "z_fine": Z_FINE,
                     "h_in": H_IN, "h_out": H_OUT, "n_top": N_TOP, "h_top": H_TOP, "h_trans": H_TRANS,
                     "curvature_deg": CURVATURE_DEG, "min_angle_deg": float(amin.min()),
                     "outer_vertex_radius": outer_vertex_radius(geo)}}
    (out / "meta.json").write_text(json.dumps(meta, indent=1, default=float))
    print(f"wrote {out}: tube.stl ({len(tri)} triangles, smallest angle {amin.min():.3f} deg), packing.data "
          f"({len(st['x'])} grains from {args.state}), in.control ({n_steps} steps of {dt:.10g} s, dump every "
          f"{dump_every}), meta.json; silo mu side/floor = {mat['mu'][0][T_SIDE - 1]:g}/{mat['mu'][0][T_FLOOR - 1]:g}")
    return out


# ----------------------------------------------------------------------------------------
# run and analyse
# ----------------------------------------------------------------------------------------

def run_liggghts(workdir: Path, infile: str = "in.control", log: str = "log.liggghts",
                 screen: str = "screen.txt") -> float:
    return cc.run_lammps(workdir, infile, log, screen, binary="liggghts")


def warnings_in(path: Path) -> list:
    return [ln.strip() for ln in path.read_text(errors="replace").splitlines()
            if re.search(r"warning|error|skewed|aspect ratio", ln, re.IGNORECASE)]


def cmd_run(args) -> None:
    out = Path(args.out)
    started = _time.strftime("%Y-%m-%dT%H:%M:%SZ", _time.gmtime())
    wall = run_liggghts(out)
    loops = cc.loop_times(out / "log.liggghts")
    meta = json.loads((out / "meta.json").read_text())
    steps = sum(s for _, s, _ in loops)
    secs = sum(t for t, _, _ in loops)
    speed = {"wall_s": wall, "started_utc": started, "loops": loops, "steps": steps,
             "us_per_particle_step": 1e6 * secs / max(1, steps * meta["n_particles"]),
             "warnings": warnings_in(out / "screen.txt")}
    (out / "speed.json").write_text(json.dumps(speed, indent=1))
    print(f"liggghts done in {wall:.1f} s wall; {steps} steps, {speed['us_per_particle_step']:.3f} us per "
          f"particle-step; {len(speed['warnings'])} warning lines")


def cmd_analyse(args) -> Path:
    return cc.dump_series(Path(args.out), "liggghts_timeseries.csv")  # meta.json's frame: "lab"


def cmd_digest(args) -> Path:
    """Copy what docs/CROSSCHECK.md's tables read from a finished run (the time series, its
    meta.json, the wall time) into ``--to``; the dump and the inputs stay behind. The machine's
    paths in meta.json (the state's and the spec's) become file names."""
    out, to = Path(args.out), Path(args.to)
    missing = [n for n in ("liggghts_timeseries.csv", "meta.json", "speed.json") if not (out / n).is_file()]
    if missing:
        raise SystemExit(f"{out}: not an analysed run (no {', '.join(missing)}); run and analyse it first")
    if to.exists():
        raise SystemExit(f"{to}: already there; remove it first")
    meta = json.loads((out / "meta.json").read_text())
    meta["source"] = Path(meta["source"]).name
    meta["spec"]["_source"] = Path(meta["spec"].get("_source", "spec.json")).name
    to.mkdir(parents=True)
    (to / "meta.json").write_text(json.dumps(meta, indent=1, default=float) + "\n")
    for name in ("liggghts_timeseries.csv", "speed.json"):
        (to / name).write_bytes((out / name).read_bytes())
    print(f"wrote {to}")
    return to


def cmd_all(args) -> None:
    cmd_write(args)
    cmd_run(args)
    cmd_analyse(args)


# ----------------------------------------------------------------------------------------
# checks
# ----------------------------------------------------------------------------------------

def _hertz(c: dict, delta: float) -> float:
    """k_n delta = 4/3 Y* sqrt(R delta) delta = rho_pw delta^1.5, Y* = Y/(2(1-nu^2)) (a flat wall, R_eff = R)."""
    return 4.0 / 3.0 * c["Y"] / (2.0 * (1.0 - c["nu"] ** 2)) * math.sqrt(c["R"]) * delta**1.5


def cmd_checks(args) -> None:
    spec, c, drive = prepare(args)
    geo = cc.geometry(spec)
    R = c["R"]
    base = Path(args.out)
    base.mkdir(parents=True, exist_ok=True)
    dt, _, _ = cc.vibration_dt(spec, c)
    mat = materials(spec, args.restitution)
    report = {}
    tri = tube_triangles(geo)
    write_stl(base / "tube.stl", tri)

    # (1) static forces at known overlaps, no gravity, no drive, 'run 0'
    n_in = N_IN
    a_in = geo["r_in"] * math.cos(math.pi / n_in)          # apothem of the inner facets
    r_o = outer_vertex_radius(geo)
    a_out = r_o * math.cos(math.pi / N_OUT)
    ph_in = 2 * math.pi / n_in
    ph_out = 2 * math.pi / N_OUT
    pad = 2 * R
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - pad, geo["z_hi"] + 0.05]
    lf = args.limit_force

    def at(phi, rho, z):
        return (rho * math.cos(phi), rho * math.sin(phi), z)

    def static_cases(d):  # name, position; the overlap with the polygonal wall is d in every case
        a_f = (0.3 - 0.5) * ph_in                          # inside inner facet 40, 0.3 of its width
        a_o = (0.3 - 0.5) * ph_out
        return [
            ("floor (primitive zplane)", at(0.3, 0.0072, geo["bottom"] + R - d)),
            ("silo side (primitive zcylinder, flat R_eff = R)", at(1.3, geo["silo_r"] - R + d, 0.05)),
            ("tube inner face, inside a facet", at(40.3 * ph_in, (a_in - R + d) / math.cos(a_f), 0.02 + 0.3 * H_IN)),
            ("tube inner face, on an edge between facets",
             at(200 * ph_in, (a_in - R + d) / math.cos(0.5 * ph_in), 0.02 + 0.7 * H_IN)),
            ("tube outer face, inside a facet", at(100.3 * ph_out, (a_out + R - d) / math.cos(a_o), 0.03)),
            ("tube outer face, on an edge (convex)", at(170 * ph_out, r_o + R - d, 0.035)),
            ("tube bottom ring (from below)", at(4.0, 0.5 * (geo["r_in"] + geo["r_out"]), geo["z_lo"] - R + d)),
        ]
    report["static"] = {}
    for d, tag in ((0.2 * R, "0.2R"), (1.0e-6, "1um")):
        cases = static_cases(d)
        work = base / f"static_{tag}"
        work.mkdir(exist_ok=True)
        write_stl(work / "tube.stl", tri)
        write_data(work / "packing.data", np.array([p for _, p in cases]), np.full(len(cases), R),
                   spec["particles"]["density"], box)
        lines = liggghts_head(spec, mat, dt, limit_force=lf) + liggghts_walls(geo, None, lf) + [
            "fix integr all nve/sphere",
            "dump d all custom 1 static.dump id x y z fx fy fz",
            'dump_modify d sort id format "%d %.12g %.12g %.12g %.12g %.12g %.12g"',
            "run 0"]
        (work / "in.static").write_text("\n".join(lines) + "\n")
        run_liggghts(work, "in.static", "log.static", "screen.static")
        _, arr = next(cc.read_dump(work / "static.dump"))
        rows = []
        ref = _hertz(c, d)
        print(f"(1) static forces at delta = {tag} = {d:.4g} m; 4/3 Y* sqrt(R delta) delta = {ref:.6g} N")
        for kk, (name, _) in enumerate(cases):
            fv = arr[kk, 4:7]
            fm = float(np.linalg.norm(fv))
            rows.append({"case": name, "delta": d, "F": fm, "F_ref": ref, "ratio": fm / ref, "F_vec": fv.tolist()})
            print(f"    {name:50s} |F| = {fm:.6g} N  ratio {fm / ref:.5f}")
        report["static"][tag] = rows
        report[f"static_{tag}_warnings"] = warnings_in(work / "screen.static")

    # (2) head-on impacts at 1 m/s: floor, tube's bottom ring (from below), a pair
    work = base / "impact"
    work.mkdir(exist_ok=True)
    write_stl(work / "tube.stl", tri)
    gap = 0.02 * R
    xs = [at(0.3, 0.0072, geo["bottom"] + R + gap), at(4.0, 0.5 * (geo["r_in"] + geo["r_out"]), geo["z_lo"] - R - gap),
          at(2.2, 0.0072, 0.1 + R + gap / 2), at(2.2, 0.0072, 0.1 - R - gap / 2)]
    vs = [(0, 0, -1.0), (0, 0, 1.0), (0, 0, -0.5), (0, 0, 0.5)]
    write_data(work / "packing.data", np.array(xs), np.full(4, R), spec["particles"]["density"], box,
               np.array(vs, dtype=float), np.zeros((4, 3)))
    n_imp = int(round(20 * c["t_col"] / dt))
    lines = liggghts_head(spec, mat, dt, limit_force=lf) + liggghts_walls(geo, None, lf) + [
        "fix integr all nve/sphere",
        f"dump d all custom {n_imp} impact.dump id vx vy vz omegax omegay omegaz",
        'dump_modify d sort id format "%d %.12g %.12g %.12g %.12g %.12g %.12g"',
        f"run {n_imp}"]
    (work / "in.impact").write_text("\n".join(lines) + "\n")
    run_liggghts(work, "in.impact", "log.impact", "screen.impact")
    frames = list(cc.read_dump(work / "impact.dump"))
    _, arr = frames[-1]
    e_floor = arr[0, 3] / 1.0
    e_ring = -arr[1, 3] / 1.0
    e_pair = (arr[0 + 2, 3] - arr[3, 3]) / 1.0
    report["impact"] = {"floor": e_floor, "tube_ring_mesh": e_ring, "pair": e_pair,
                        "steps": n_imp, "coefficientRestitution": args.restitution}
    print(f"(2) restitution at 1 m/s (coefficientRestitution {args.restitution}): floor {e_floor:.4f}, "
          f"tube ring (mesh) {e_ring:.4f}, pair {e_pair:.4f}")
    report["impact_warnings"] = warnings_in(work / "screen.impact")

    # (3) a few steps of the production input
    work = base / "production_steps"
    a2 = argparse.Namespace(**{**vars(args), "out": str(work)})
    cmd_write(a2)
    text = (work / "in.control").read_text()
    text = re.sub(r"^run \d+$", f"run {args.steps}", text, flags=re.M)
    (work / "in.control").write_text(text)
    wall = run_liggghts(work)
    w = warnings_in(work / "screen.txt")
    loops = cc.loop_times(work / "log.liggghts")
    report["production_steps"] = {"steps": args.steps, "wall_s": wall, "warnings": w, "loops": loops}
    print(f"(3) {args.steps} steps of the production input in {wall:.1f} s; warning lines: {w or 'none'}")
    (base / "checks.json").write_text(json.dumps(report, indent=1))
    print(f"wrote {base / 'checks.json'}")


def cmd_drivecheck(args) -> None:
    """One grain on the tube's top ring under a body force of 100 g (more than the drive's
    A w^2 = 4.9 g, so it never lifts off), one period: its z(t) - z(0) and v_z(t) against
    Drive.z(t), Drive.v(t) -- the wiggle's phase and amplitude, and the mesh velocity that
    the contact sees (a wrong wall velocity would make the dashpot drag the grain off)."""
    spec, c, drive = prepare(args)
    geo = cc.geometry(spec)
    R = c["R"]
    work = Path(args.out) / "drive"
    work.mkdir(parents=True, exist_ok=True)
    dt, per_sample, _ = cc.vibration_dt(spec, c)
    mat = materials(spec, args.restitution)
    write_stl(work / "tube.stl", tube_triangles(geo))
    g_test = 100.0 * spec["gravity"]
    delta0 = (c["m"] * g_test / c["rho_pw"]) ** (2.0 / 3.0)
    r_mid = 0.5 * (geo["r_in"] + geo["r_out"])
    x = np.array([[r_mid, 0.0, geo["z_hi"] + R - delta0]])
    pad = 2 * R
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - pad, geo["z_hi"] + 0.05]
    write_data(work / "packing.data", x, np.array([R]), spec["particles"]["density"], box,
               np.zeros((1, 3)), np.zeros((1, 3)))
    n = int(round(drive.T / dt))
    lf = args.limit_force
    lines = liggghts_head(spec, mat, dt, limit_force=lf) + liggghts_walls(
        geo, (f"fix move all move/mesh mesh tube wiggle amplitude 0. 0. {drive.A:.10g} period {drive.T:.17g}"), lf) + [
        f"fix grav all gravity {g_test:.17g} vector 0. 0. -1.",
        "fix integr all nve/sphere",
        f"dump d all custom {per_sample} drive.dump id x y z vz radius",
        'dump_modify d sort id format "%d %.12g %.12g %.12g %.12g %.12g"',
        f"run {n}"]
    (work / "in.drive").write_text("\n".join(lines) + "\n")
    wall = run_liggghts(work, "in.drive", "log.drive", "screen.drive")
    frames = list(cc.read_dump(work / "drive.dump"))
    t = np.array([s for s, _ in frames]) * dt
    z = np.array([a[0, 3] for _, a in frames])
    vz = np.array([a[0, 4] for _, a in frames])
    dz = (z - z[0]) - drive.z(t)
    dv = vz - drive.v(t)
    res = {"samples": len(t), "max_abs_dz_m": float(np.max(np.abs(dz))), "max_abs_dv_m_s": float(np.max(np.abs(dv))),
           "amplitude_fit_m": float(np.dot(z - z.mean(), np.sin(drive.w * t)) / np.dot(np.sin(drive.w * t),
                                                                                       np.sin(drive.w * t))),
           "z_grain_quarter_period_minus_z0": float(z[np.argmin(np.abs(t - 0.25 * drive.T))] - z[0]),
           "warnings": warnings_in(work / "screen.drive"), "wall_s": wall}
    (work / "drivecheck.json").write_text(json.dumps(res, indent=1))
    print(f"(4) grain riding the top ring for one period: max|z - z0 - A sin wt| = {res['max_abs_dz_m']:.3g} m, "
          f"max|v_z - A w cos wt| = {res['max_abs_dv_m_s']:.3g} m/s, z(T/4) - z(0) = "
          f"{res['z_grain_quarter_period_minus_z0']:.6g} m (A = {drive.A}); {wall:.0f} s")


# ----------------------------------------------------------------------------------------

def fill_cache_entry(spec_path: str) -> Path:
    """The fill-cache file of a spec, as ``python -m taichi_dem.run`` names it (the settled bed it
    pours once and reuses): ``$TAICHI_DEM_CACHE/fill-<cache_key(spec)>.npz``."""
    sys.path.insert(0, str(REPO))
    try:
        from taichi_dem.experiment.filling import cache_key, default_cache_dir  # noqa: PLC0415
        from taichi_dem.model.spec import load_spec  # noqa: PLC0415
    except ImportError:  # the flat layout of taichi_dem before its sub-packages
        from taichi_dem.filling import cache_key, default_cache_dir  # noqa: PLC0415
        from taichi_dem.spec import load_spec  # noqa: PLC0415
    path = default_cache_dir() / f"fill-{cache_key(load_spec(spec_path))}.npz"
    if not path.is_file():
        raise SystemExit(f"{path}: no settled bed of {spec_path} in the fill cache; run the spec's baseline "
                         "first (validation/damping/README.md, run A) or pass --state")
    return path


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("write", "run", "analyse", "digest", "all", "checks", "drivecheck"):
        p = sub.add_parser(name)
        p.add_argument("--out", required=True, help="work directory")
        p.add_argument("--spec", default=DEFAULT_SPEC, help="run spec JSON (the deep control)")
        p.add_argument("--state", default=None, help="taichi_dem state npz (x, v, w, radius); default: the "
                       "spec's entry in taichi_dem's fill cache ($TAICHI_DEM_CACHE or ~/.cache/taichi_dem)")
        p.add_argument("--periods", type=float, default=None, help="periods (default: the spec's)")
        p.add_argument("--silo-friction", choices=("spec", "on"), default="spec",
                       help="spec: the spec's controls.frictionless_silo; on: silo walls frictional (baseline)")
        p.add_argument("--restitution", type=float, default=E_NOMINAL, help="LIGGGHTS coefficientRestitution")
        p.add_argument("--limit-force", choices=("on", "off"), default="on",
                       help="LIGGGHTS limitForce: on = the normal force is never attractive (our law, README.md)")
        p.add_argument("--steps", type=int, default=200, help="checks: steps of the production input")
        if name == "digest":
            p.add_argument("--to", required=True, help="the digest's folder (e.g. results/NAME), new")
    args = ap.parse_args(argv)
    if args.state is None and args.cmd in ("write", "all"):
        args.state = str(fill_cache_entry(args.spec))
    {"write": cmd_write, "run": cmd_run, "analyse": cmd_analyse, "digest": cmd_digest, "all": cmd_all,
     "checks": cmd_checks, "drivecheck": cmd_drivecheck}[args.cmd](args)


if __name__ == "__main__":
    main()

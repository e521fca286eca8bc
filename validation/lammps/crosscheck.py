#!/usr/bin/env python3
"""Cross-check of taichi_dem against LAMMPS (GRANULAR package, Debian package ``lammps``).

Same packing, same contact law, same drive; compares the column height H_c(t), the outside
bed height and the tube grains' mean v_z. See validation/lammps/README.md for the parameter
mapping and docs/CROSSCHECK.md for the results.

Subcommands (each prints what it wrote)::

    params   [--spec S]                      the parameter mapping (our constants -> LAMMPS)
    write    --packing CSV --out DIR [...]    LAMMPS data file + input script
    run      --out DIR                        nice -n 19 lmp (serial) in DIR
    analyse  --out DIR                        dump -> DIR/lammps_timeseries.csv (our definitions)
    plot     --out DIR --taichi NC --fig PNG  both codes against t/T
    all      --packing CSV --out DIR ...      write + run + analyse (+ plot if --taichi exists)
    grid     --col 'TITLE;LABEL=PATH;...' ... --fig PNG   runs side by side (docs/figures/crosscheck_deep.png)
    walltest [--out DIR]                      single-particle checks of every wall (run 0)
    frametest --packing CSV                   tube frame vs lab frame with a simplified tube
    collisions                                oblique single impacts, LAMMPS vs our engine's kernels
    devpack  --out CSV [...]                  a small settled packing for development (LAMMPS)

How LAMMPS is driven (README.md explains why): the simulation runs in the TUBE's frame.
``fix wall/gran/region`` takes a moving region's wall velocity from that region's own
``move`` keyword; a ``region intersect`` (the only way to build a solid annulus) has none,
so a moving intersect tube would touch the grains with wall velocity 0 (walltest shows it).
In the tube frame the tube is at rest, the silo floor and side wall move by -z_tube(t)
(single regions with ``move``, whose velocity LAMMPS does pass to the contact), gravity
becomes g + a_tube(t) (``fix gravity`` with an equal-style variable) and every grain starts
with v_z = -v_tube(0). Positions and velocities are transformed back to the lab frame when
the dump is analysed.

Only numpy and matplotlib (and xarray/netCDF4 to read our time series) are needed; the
constants are computed here from the spec (docs/MODEL.md §2-4) and, where taichi_dem imports,
checked against taichi_dem.model.constants.derive.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time as _time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
HEX_PACKING_2D = math.pi / (2.0 * math.sqrt(3.0))  # as taichi_dem/recording/observables.py


def start_step(dump_every: int) -> int:
    """The LAMMPS step at t = 0: a multiple of the dump interval (dumps on the sample grid),
    after a 'run 0' one step earlier that primes the moving regions (lammps_input)."""
    return 1000 * dump_every

# Where the runs are: $TAICHI_DEM_RUNS, default runs/ in the working directory (the checkout's
# runs/, ignored by git); the defaults of --packing, --out and --taichi are in it (README.md).
RUNS = Path(os.environ.get("TAICHI_DEM_RUNS", "runs"))

DEEP_SPEC = REPO / "registry" / "deep" / "baseline.json"


# ----------------------------------------------------------------------------------------
# spec and constants (docs/MODEL.md §2-4, the same formulas as taichi_dem/model/constants.py)
# ----------------------------------------------------------------------------------------

def load_spec(path: str | None) -> dict:
    """The run spec at ``path`` (default registry/deep/baseline.json) as plain JSON, with
    ``_source`` naming the file."""
    path = DEEP_SPEC if path is None else path
    spec = json.loads(Path(path).read_text())
    spec["_source"] = str(path)
    return spec


sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from taichi_dem.model.constants import invert_pade as _invert_pade  # noqa: E402  (the Padé form in one place)


def constants(spec: dict) -> dict:
    """Our contact constants and their LAMMPS equivalents (README.md, 'Parameter mapping')."""
    p, mat, fr = spec["particles"], spec["material"], spec["friction"]
    Y, nu = mat["youngs_modulus"], mat["poisson_ratio"]
    R = 0.5 * p["diameter"]
    m = p["density"] * math.pi * p["diameter"] ** 3 / 6.0
    hf = 2.0 * Y / (3.0 * (1.0 - nu**2))  # rho = hf sqrt(R_eff)
    rho_pp = hf * math.sqrt(R / 2.0)
    m_pp = m / 2.0
    vref = mat.get("reference_velocity", 1.0)
    x = _invert_pade(mat["restitution"])
    beta = x**2 / vref**0.2
    a_n = 2.0 * beta / (3.0 * (rho_pp / m_pp) ** 0.4)
    a_t = a_n * Y / (1.0 - nu**2)  # = 3/2 A_n hf: the normal damping per unit a = sqrt(R_eff delta)
    g_mod = Y / (2.0 * (1.0 + nu))
    kt = 4.0 * g_mod / (2.0 - nu)
    t_col = 3.218 * (m_pp / rho_pp) ** 0.4 * vref ** -0.2
    dt = t_col / spec.get("numerics", {}).get("dt_fraction", 30.0)
    geo = geometry(spec)
    # LAMMPS radii of curvature of wall contacts (region_cylinder.cpp): -2 r on a cylinder's
    # inside, +2 r on its outside, 0 on planes and open-cylinder edges; R_eff = R rw/(R + rw).
    def curv(rw):
        return math.sqrt((R * rw / (R + rw)) / R)
    c = dict(
        R=R, m=m, Y=Y, nu=nu, hertz_factor=hf, rho_pp=rho_pp, rho_pw=hf * math.sqrt(R),
        A_n=a_n, A_t=a_t, G=g_mod, kt=kt, t_col=t_col, dt=dt,
        mu_s_pp=fr["particle_particle"]["sliding"], mu_s_pw=fr["particle_wall"]["sliding"],
        mu_r_pp=fr["particle_particle"].get("rolling", 0.0), mu_r_pw=fr["particle_wall"].get("rolling", 0.0),
        # pair_style granular: hertz/material E nu -> E_eff = E/(2(1-nu^2)) (mix_stiffnessE)
        E_pair=Y,
        # fix wall/gran (2022-01 source): normal_coeffs[0] = 4/3 E/(2(1-nu)) -- (1-nu), not
        # (1-nu^2) -- so E = Y/(1+nu) reproduces 4/3 Y/(2(1-nu^2)) = our rho_pw/sqrt(R)
        E_wall=Y / (1.0 + nu),
        # damping viscoelastic: eta_n = eta_n0 a m_eff; ours (3/2) A_n rho sqrt(delta) = A_t a
        eta_pp=a_t / m_pp, eta_pw=a_t / m,
        # tangential mindlin: k_t a with k_t given explicitly (= 8 G_eff, G_eff = G/(2(2-nu)))
        kt_lammps=kt,
        x_gammat=1.0,
        f_silo=curv(-2.0 * geo["silo_r"]), f_inner=curv(-2.0 * geo["r_in"]),
        f_outer=curv(2.0 * geo["r_out"]),
    )
    return c


def geometry(spec: dict) -> dict:
    s, t = spec["silo"], spec["tube"]
    r_in = 0.5 * t["inner_diameter"]
    return dict(silo_r=0.5 * s["diameter"], bottom=s["bottom"], top=s["bottom"] + s["height"],
                r_in=r_in, r_out=r_in + t["wall_thickness"], z_lo=t["bottom"],
                z_hi=t["bottom"] + t["length"])


def check_against_engine(spec_path: str | None, c: dict) -> str:
    """Compare with taichi_dem.model.constants.derive where the package imports (the script
    needs only numpy and matplotlib otherwise; a failure to import is reported, not fatal)."""
    try:
        sys.path.insert(0, str(REPO))
        from taichi_dem.model.constants import derive  # noqa: PLC0415
        from taichi_dem.model.spec import load_spec as ld  # noqa: PLC0415
        ours = derive(ld(str(spec_path or DEEP_SPEC)))
    except Exception as exc:  # noqa: BLE001
        return f"derive() not available ({type(exc).__name__}: {exc})"
    pairs = [("dt", ours.dt, c["dt"]), ("A_n", ours.damping_normal, c["A_n"]),
             ("A_t", ours.damping_tangential, c["A_t"]), ("kt", ours.kt_factor, c["kt"]),
             ("mass", ours.mass, c["m"])]
    worst = max(abs(a - b) / abs(a) for _, a, b in pairs)
    txt = ", ".join(f"{k}: {a:.6g} vs {b:.6g}" for k, a, b in pairs)
    return f"derive() agrees to {worst:.1e} relative ({txt})"


# ----------------------------------------------------------------------------------------
# the drive
# ----------------------------------------------------------------------------------------

class Drive:
    """z(t) = e(t) [a_sin sin wt + a_cos (1 - cos wt)], e = min(1, t/t_ramp) (as taichi_dem/model/drive.py)."""

    def __init__(self, vib: dict):
        self.A, self.f = vib["amplitude"], vib["frequency"]
        self.w = 2.0 * math.pi * self.f
        start = vib.get("start", "sine")
        self.start = start
        self.a_sin = self.A if start in ("sine", "ramp") else 0.0
        self.a_cos = self.A if start == "rest_lowest" else 0.0
        self.t_ramp = vib.get("ramp_periods", 1.0) / self.f if start == "ramp" else 0.0

    @property
    def T(self) -> float:
        return 1.0 / self.f

    def z(self, t):
        t = np.asarray(t, dtype=float)
        e = np.minimum(1.0, t / self.t_ramp) if self.t_ramp > 0 else 1.0
        return e * (self.a_sin * np.sin(self.w * t) + self.a_cos * (1.0 - np.cos(self.w * t)))

    def v(self, t):
        t = np.asarray(t, dtype=float)
        s = self.a_sin * np.sin(self.w * t) + self.a_cos * (1.0 - np.cos(self.w * t))
        ds = self.w * (self.a_sin * np.cos(self.w * t) + self.a_cos * np.sin(self.w * t))
        if self.t_ramp > 0:
            e = np.minimum(1.0, t / self.t_ramp)
            de = np.where(t < self.t_ramp, 1.0 / self.t_ramp, 0.0)
            return de * s + e * ds
        return ds

    def lammps_variables(self) -> list[str]:
        """Equal-style variables of the drive time v_tt: zt (tube displacement), vt (its
        velocity), at (its acceleration)."""
        A_s, A_c, w = f"{self.a_sin:.17g}", f"{self.a_cos:.17g}", f"{self.w:.17g}"
        s = f"({A_s}*sin({w}*v_tt)+{A_c}*(1.0-cos({w}*v_tt)))"
        ds = f"({w}*({A_s}*cos({w}*v_tt)+{A_c}*sin({w}*v_tt)))"
        dds = f"({w}*{w}*(-{A_s}*sin({w}*v_tt)+{A_c}*cos({w}*v_tt)))"
        if self.t_ramp > 0:
            tr = f"{self.t_ramp:.17g}"
            e = f"ternary(v_tt<{tr},v_tt/{tr},1.0)"
            de = f"ternary(v_tt<{tr},1.0/{tr},0.0)"
            z = f"{e}*{s}"
            v = f"{de}*{s}+{e}*{ds}"
            a = f"2.0*{de}*{ds}+{e}*{dds}"
        else:
            z, v, a = s, ds, dds
        return [f'variable zt equal "v_on*{z}"', f'variable vt equal "v_on*({v})"',
                f'variable at equal "v_on*({a})"']


# ----------------------------------------------------------------------------------------
# (a) data file and input script
# ----------------------------------------------------------------------------------------

def read_csv_packing(path) -> tuple[np.ndarray, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    names = [n.lower() for n in data.dtype.names]
    need = ["x", "y", "z", "radius"]
    if not all(k in names for k in need):
        raise SystemExit(f"{path}: header must hold x,y,z,radius (has {names})")
    cols = {n.lower(): data[n] for n in data.dtype.names}
    x = np.column_stack([cols["x"], cols["y"], cols["z"]]).astype(float)
    return x, np.asarray(cols["radius"], dtype=float)


def write_data(path: Path, x: np.ndarray, radius: np.ndarray, density: float, box: list,
               v: np.ndarray | None = None, w: np.ndarray | None = None, n_types: int = 1,
               title: str = "LAMMPS data file: taichi_dem packing (validation/lammps/crosscheck.py)",
               atoms: str = "Atoms # sphere") -> None:
    """atom_style sphere data file: 'id type diameter density x y z', every grain of type 1,
    ``n_types`` types declared (+ Velocities 'id vx vy vz wx wy wz' when v is given); LIGGGHTS
    reads it with ``atoms = "Atoms"``."""
    lines = [title, "", f"{len(x)} atoms", f"{n_types} atom types", "",
             f"{box[0]:.9g} {box[1]:.9g} xlo xhi", f"{box[2]:.9g} {box[3]:.9g} ylo yhi",
             f"{box[4]:.9g} {box[5]:.9g} zlo zhi", "", atoms, ""]
    for i, (p, r) in enumerate(zip(x, radius), start=1):
        lines.append(f"{i} 1 {2.0 * r:.17g} {density:.17g} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}")
    if v is not None:
        w = np.zeros_like(v) if w is None else w
        lines += ["", "Velocities", ""]
        for i, (a, b) in enumerate(zip(v, w), start=1):
            lines.append(f"{i} {a[0]:.17g} {a[1]:.17g} {a[2]:.17g} {b[0]:.17g} {b[1]:.17g} {b[2]:.17g}")
    path.write_text("\n".join(lines) + "\n")


def wall_fix(fid: str, region: str, c: dict, mu: float, scale: float = 1.0, group: str = "all") -> str:
    """One fix wall/gran/region with our particle-wall law; ``scale`` divides E, eta_n0 and
    k_t to undo LAMMPS's curvature of the region (README.md, 'Curved walls')."""
    return (f"fix {fid} {group} wall/gran/region granular hertz/material {c['E_wall'] / scale:.10g} "
            f"{c['eta_pw'] / scale:.10g} {c['nu']:.10g} tangential mindlin {c['kt_lammps'] / scale:.10g} "
            f"{c['x_gammat']:.10g} {mu:.10g} damping viscoelastic limit_damping region {region}")


def vibration_dt(spec: dict, c: dict) -> tuple[float, int, int]:
    """(dt, steps per sample, samples per period) of the vibrating run, as taichi_dem/apps/run.py's
    Schedule: a whole number of steps per sample, dt <= derive(spec).dt."""
    sps = spec.get("output", {}).get("samples_per_period", 50)
    T = 1.0 / spec["vibration"]["frequency"]
    per_sample = max(1, math.ceil(T / c["dt"] / sps))
    return T / (per_sample * sps), per_sample, sps


def settle_params(spec: dict, c: dict) -> dict:
    """taichi_dem/experiment/filling.py's settle(): chunks of 2 ms at derive(spec).dt; stop when the rms
    speed < filling.settle_velocity and t > 0.01 s; give up after filling.max_settle_time."""
    fill = spec.get("filling", {})
    return {"dt": c["dt"], "every": max(1, int(round(0.002 / c["dt"]))),
            "v_settle": fill.get("settle_velocity", 0.005), "t_min": 0.01,
            "max_steps": int(round(fill.get("max_settle_time", 1.0) / c["dt"]))}


def silo_friction(spec: dict, wall: str, c: dict) -> float:
    """μ_s of the silo's floor or side wall: 0 where the spec's ``controls.frictionless_silo``
    frees it (taichi_dem/experiment/system.py; the tube keeps μ_s of particle-wall contacts)."""
    off = spec.get("controls", {}).get("frictionless_silo", "none")
    if off == "all":
        raise SystemExit("crosscheck: the null control (frictionless_silo 'all', the tube too) is not set up")
    return 0.0 if off in (wall, "both") else c["mu_s_pw"]


def lammps_input(spec: dict, c: dict, drive: Drive, n_steps: int, dump_every: int,
                 thermo_every: int, tube_scale: str = "inner", edge: bool = True,
                 dump: str = "dump.xyz", static_test: bool = False, frame: str = "tube",
                 tube_model: str = "annulus", dt: float | None = None,
                 settle: dict | None = None) -> str:
    """The input script.

    frame = "tube" (the production setup, module docstring) or "lab" (silo at rest, tube
    regions with ``move``; with tube_model = "annulus" this reproduces the wall-velocity
    defect of a moving region intersect). tube_model = "annulus" (the solid annulus: region
    intersect + the inner-edge band) or "faces" (two open cylinders r_in and r_out, no rim:
    a simplified tube that single regions can express in both frames, used by frametest).
    Dumped z and v_z are in the chosen frame. ``dt``: the vibrating run's step (default
    derive(spec).dt). ``settle``: settle_params() to settle the packing first with the
    tube at rest (as taichi_dem does with a packing file), or None to start at once.
    """
    dt = c["dt"] if dt is None else dt
    geo = geometry(spec)
    g = spec["gravity"]
    eps = 1.0e-6 * c["R"]  # height of the open band that carries the tube's inner edge
    eta = 1.0e-9           # shrink of the quadrant that selects the grains below the bore
    scale_tube = {"inner": c["f_inner"], "none": 1.0}[tube_scale]
    tube_move = " move NULL NULL v_zt" if frame == "lab" else ""
    silo_move = " move NULL NULL v_ms" if frame == "tube" else ""
    out = [
        f"# generated by validation/lammps/crosscheck.py -- {frame} frame, tube '{tube_model}' (README.md)",
        "units si", "atom_style sphere", "boundary f f f", "newton on", "comm_modify vel yes",
        "read_data packing.data",
        f"neighbor {0.2 * 2 * c['R']:.10g} bin", "neigh_modify delay 0 every 1 check yes",
        f"timestep {dt:.17g}",
        "# drive time t = (step - step0) dt: -dt during a 'run 0' at step0 - 1 that primes the moving regions'",
        "# previous position (a region's velocity is (d_n - d_n-1)/dt, and 0 at step 0); the drive is",
        "# off (on = 0) while the packing settles",
        f"variable tt equal (step-{start_step(dump_every)})*{dt:.17g}",
        f"variable on equal {0 if settle else 1}",
        *drive.lammps_variables(),
        "variable ms equal -v_zt            # silo displacement in the tube frame",
        (f"variable gz equal {g:.17g}+v_at     # gravity + tube acceleration (fictitious force)"
         if frame == "tube" else f"variable gz equal {g:.17g}"),
        # pair: rolling friction off (no 'rolling' keyword = none), twisting none
        "pair_style granular",
        (f"pair_coeff * * hertz/material {c['E_pair']:.10g} {c['eta_pp']:.10g} {c['nu']:.10g} "
         f"tangential mindlin {c['kt_lammps']:.10g} {c['x_gammat']:.10g} {c['mu_s_pp']:.10g} "
         f"damping viscoelastic limit_damping"),
        "# silo floor and side wall: single regions (in the tube frame they move by -z_tube(t))",
        f"region floor plane 0 0 {geo['bottom']:.10g} 0 0 1 side in{silo_move} units box",
        (f"region side cylinder z 0 0 {geo['silo_r']:.10g} {geo['bottom'] - 0.05:.10g} "
         f"{geo['top'] + 0.5:.10g} side in open 1 open 2{silo_move} units box"),
        wall_fix("wfloor", "floor", c, silo_friction(spec, "floor", c)),
        wall_fix("wside", "side", c, silo_friction(spec, "side", c), c["f_silo"]),
    ]
    if tube_model == "annulus":
        out += [
            "# the tube: solid annulus = inside r_out AND outside r_in",
            (f"region tA cylinder z 0 0 {geo['r_out']:.10g} {geo['z_lo']:.10g} {geo['z_hi']:.10g} "
             f"side in{tube_move} units box"),
            (f"region tB cylinder z 0 0 {geo['r_in']:.10g} {geo['z_lo'] - 1.0:.10g} {geo['z_hi'] + 1.0:.10g} "
             f"side out{tube_move} units box"),
            "region tube intersect 2 tA tB side out",
            wall_fix("wtube", "tube", c, c["mu_s_pw"], scale_tube),
        ]
        if edge:
            out += [
                "# the inner lower edge, which region intersect misses (README.md): an open band at r_in",
                "# whose nearest point is the edge, for the grains in the quadrant r < r_in, z < z_lo only",
                (f"region eK cylinder z 0 0 {geo['r_in']:.10g} {geo['z_lo']:.10g} {geo['z_lo'] + eps:.10g} "
                 f"open 1 open 2{tube_move} units box"),
                (f"region eQ cylinder z 0 0 {geo['r_in'] - eta:.10g} {geo['z_lo'] - 1.0:.10g} "
                 f"{geo['z_lo'] - eta:.10g} side out{tube_move} units box"),
                "region edge intersect 2 eK eQ side out",
                wall_fix("wedge", "edge", c, c["mu_s_pw"]),
            ]
    elif tube_model == "faces":
        out += [
            "# simplified tube for the frame test: inner and outer faces as open cylinders, no rim",
            (f"region tin cylinder z 0 0 {geo['r_in']:.10g} {geo['z_lo']:.10g} {geo['z_hi']:.10g} "
             f"side in open 1 open 2{tube_move} units box"),
            (f"region tout cylinder z 0 0 {geo['r_out']:.10g} {geo['z_lo']:.10g} {geo['z_hi']:.10g} "
             f"side out open 1 open 2{tube_move} units box"),
            wall_fix("wtin", "tin", c, c["mu_s_pw"]),
            wall_fix("wtout", "tout", c, c["mu_s_pw"]),
        ]
    else:
        raise ValueError(tube_model)
    out += ["fix nve all nve/sphere",
            "thermo_style custom step time cpu v_zt v_vt ke atoms"]
    if not static_test:
        out += ["fix grav all gravity v_gz vector 0 0 -1"]
    if settle and not static_test:
        out += [
            "# settle the packing with the tube at rest (taichi_dem/experiment/filling.py settle())",
            f"timestep {settle['dt']:.17g}",
            "compute kin all ke",
            "variable vrms equal sqrt(2.0*c_kin/mass(all))",
            f"variable settled equal (v_vrms<{settle['v_settle']:.10g})&&(step*dt>{settle['t_min']:.10g})",
            f"thermo {settle['every']}",
            "thermo_style custom step time cpu v_vrms ke atoms",
            f"fix stop all halt {settle['every']} v_settled == 1 error continue",
            f"run {settle['max_steps']}",
            "unfix stop",
            'print "SETTLED at step $(step) t = $(step*dt:%.6f) s, rms speed $(v_vrms:%.4e) m/s"',
            "write_data settled.data",
            f"timestep {dt:.17g}",
            "variable on equal 1",
            "thermo_style custom step time cpu v_zt v_vt ke atoms",
        ]
    step0 = start_step(dump_every)
    out += [f"reset_timestep {step0 - 1}", "run 0 post no", f"reset_timestep {step0}"]
    if not static_test and frame == "tube":
        out += ["variable vzn atom vz-v_vt    # every grain starts with v_z - v_tube(0) in the tube frame",
                "velocity all set NULL NULL v_vzn units box"]
    out += [
        f"thermo {thermo_every}",
        "thermo_modify lost error norm no flush yes",
        f"dump d all custom {dump_every} {dump} id x y z vz radius",
        "dump_modify d sort id format float %.12g first yes",
        f"run {n_steps}",
    ]
    return "\n".join(out) + "\n"


def read_state_npz(path) -> dict:
    """x, v, w, radius of a taichi_dem state (the fill cache npz, Engine.get_state)."""
    with np.load(path) as d:
        return {k: np.asarray(d[k]) for k in ("x", "v", "w", "radius")}


def cmd_write(args) -> Path:
    spec = load_spec(args.spec)
    c = constants(spec)
    drive = Drive(spec["vibration"])
    geo = geometry(spec)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    v = w = None
    if args.start == "state":
        st = read_state_npz(args.state)
        x, radius, v, w = st["x"], st["radius"], st["v"], st["w"]
        source = str(args.state)
    else:
        x, radius = read_csv_packing(args.packing)
        source = str(args.packing)
    x = x.copy()
    x[:, 2] -= float(drive.z(0.0))  # tube frame (z_tube(0) = 0 for every start law)
    pad = 2.0 * c["R"]
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - drive.A - 2 * drive.a_cos - 2 * pad, max(geo["top"], x[:, 2].max() + 0.05) + 0.1]
    write_data(out / "packing.data", x, radius, spec["particles"]["density"], box, v, w)
    T = drive.T
    dt, per_sample, sps = vibration_dt(spec, c)
    if args.dt is not None:
        dt, per_sample = args.dt, None
    n_steps = int(round(args.periods * T / dt))
    if per_sample and sps % args.dumps_per_period == 0:
        dump_every = per_sample * (sps // args.dumps_per_period)  # on the run's sample grid
    else:
        dump_every = max(1, int(round(T / args.dumps_per_period / dt)))
    thermo_every = max(1, int(round(T / 10 / dt)))
    settle = settle_params(spec, c) if args.start == "settle" else None
    if settle and spec.get("controls", {}).get("frictionless_silo", "none") != "none":
        raise SystemExit("write: a frictionless-silo control starts from a settled state (--start state): "
                         "its walls would be frictionless while LAMMPS settles, ours are not")
    (out / "in.crosscheck").write_text(
        lammps_input(spec, c, drive, n_steps, dump_every, thermo_every, args.tube_scale, not args.no_edge,
                     dt=dt, settle=settle))
    meta = {"spec": spec, "constants": c, "dt": dt, "n_steps": n_steps, "dump_every": dump_every,
            "periods": args.periods, "source": source, "start_mode": args.start, "settle": settle,
            "n_particles": int(len(x)), "tube_scale": args.tube_scale, "edge": not args.no_edge,
            "drive_start": drive.start, "frame": "tube", "step0": start_step(dump_every),
            "engine_check": check_against_engine(args.spec, c)}
    (out / "meta.json").write_text(json.dumps(meta, indent=1, default=float))
    print(f"wrote {out / 'packing.data'} ({len(x)} particles from {source}), {out / 'in.crosscheck'}: "
          f"{'settle, then ' if settle else ''}{n_steps} steps of {dt:.9g} s, dump every {dump_every} steps")
    print(meta["engine_check"])
    return out


# ----------------------------------------------------------------------------------------
# (b) run
# ----------------------------------------------------------------------------------------

def run_lammps(workdir: Path, infile: str = "in.crosscheck", log: str = "log.lammps",
               screen: str = "screen.txt", binary: str = "lmp") -> float:
    """Run ``binary`` (lmp, or liggghts: validation/liggghts) on ``infile`` in ``workdir``,
    serial and at nice 19; its wall time [s]."""
    t0 = _time.time()
    with open(workdir / screen, "w") as fh:
        res = subprocess.run(["nice", "-n", "19", binary, "-in", infile, "-log", log],
                             cwd=workdir, stdout=fh, stderr=subprocess.STDOUT,
                             env={**os.environ, "OMP_NUM_THREADS": "1"})
    if res.returncode:
        raise SystemExit(f"{binary} failed ({res.returncode}); see {workdir / screen}")
    return _time.time() - t0


def cmd_run(args) -> None:
    out = Path(args.out)
    wall = run_lammps(out)
    meta = json.loads((out / "meta.json").read_text())
    loops = loop_times(out / "log.lammps")  # (seconds, steps, CPU use %) of every run
    steps = sum(s for _, s, _ in loops)
    secs = sum(t for t, _, _ in loops)
    speed = {"wall_s": wall, "loops": loops, "steps": steps,
             "us_per_particle_step": 1e6 * secs / max(1, steps * meta["n_particles"])}
    (out / "speed.json").write_text(json.dumps(speed, indent=1))
    print(f"lmp done in {wall:.1f} s wall; {steps} steps in {secs:.1f} s of loops "
          f"({speed['us_per_particle_step']:.3f} us per particle-step; CPU use "
          + ", ".join(f"{c:.0f}%" for _, s, c in loops if s) + ")")


def loop_times(log: Path) -> list:
    out, lines = [], log.read_text().splitlines()
    for k, line in enumerate(lines):
        if line.startswith("Loop time of"):
            w = line.split()
            cpu = next((float(x.split("%")[0]) for x in lines[k + 1:k + 4] if "% CPU use" in x), float("nan"))
            out.append((float(w[3]), int(w[8]), cpu))
    return out


# ----------------------------------------------------------------------------------------
# (c) observables, with the definitions of taichi_dem/recording/observables.py
# ----------------------------------------------------------------------------------------

def read_dump(path: Path):
    """Yield (step, array[N, 6] = id x y z vz radius) per frame of a 'dump custom' file."""
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(fh.readline())
            fh.readline()
            n = int(fh.readline())
            for _ in range(5):
                fh.readline()  # box bounds (4 lines) + ATOMS header
            lines = [fh.readline() for _ in range(n)]
            if not lines[-1].endswith("\n"):
                return  # a frame still being written
            arr = np.array("".join(lines).split(), dtype=float).reshape(n, -1)
            yield step, arr


def surface_hist(z: np.ndarray, layer: float, z0: float, dz: float, nz: int, radius: float) -> float:
    """Observer.surface of taichi_dem/recording/observables.py: histogram of bins dz from z0 (clamped),
    the level with layer/2 particles above it, interpolated inside its bin, plus one radius."""
    keep_above = 0.5 * layer
    if z.size <= keep_above:
        return float("nan")
    k = np.clip(np.floor((z - z0) / dz).astype(np.int64), 0, nz - 1)
    hist = np.bincount(k, minlength=nz)
    above = np.cumsum(hist[::-1])[::-1]
    kk = int(np.nonzero(above > keep_above)[0][-1])
    frac = (above[kk] - keep_above) / max(hist[kk], 1)
    return float(z0 + (kk + min(frac, 1.0)) * dz + radius)


def surface_sorted(z: np.ndarray, layer: float, radius: float) -> float:
    """The same level without a histogram: the z with layer/2 particles above it (linear
    between neighbours in the sorted list), plus one radius."""
    keep = 0.5 * layer
    if z.size <= keep:
        return float("nan")
    zs = np.sort(z)[::-1]
    i = int(math.floor(keep))
    f = keep - i
    zi = zs[i] if i + 1 >= zs.size else zs[i] + f * (zs[i + 1] - zs[i])
    return float(zi + radius)


def to_lab(arr: np.ndarray, t: float, drive: Drive, frame: str = "tube") -> tuple[np.ndarray, np.ndarray]:
    """Lab-frame z and v_z of a dump frame (columns id x y z vz ...)."""
    if frame == "lab":
        return arr[:, 3].copy(), arr[:, 4].copy()
    return arr[:, 3] + float(drive.z(t)), arr[:, 4] + float(drive.v(t))


def observables(arr: np.ndarray, t: float, spec: dict, drive: Drive, frame: str = "tube") -> dict:
    """One record in the lab frame (the dump holds z, v_z of ``frame``)."""
    geo = geometry(spec)
    R = float(np.mean(arr[:, 5]))
    x, y = arr[:, 1], arr[:, 2]
    z, vz = to_lab(arr, t, drive, frame)
    r = np.hypot(x, y)
    tube_lo = geo["z_lo"] + float(drive.z(t))
    core = r < geo["r_in"]                 # column region: the tube's core cylinder, any height
    inside = core & (z >= tube_lo)         # the tube's grains (mean v_z): above its lower end
    outside = r > geo["r_out"]
    disc = math.pi * R**2
    layer_in = HEX_PACKING_2D * math.pi * geo["r_in"] ** 2 / disc
    layer_out = HEX_PACKING_2D * (math.pi * geo["silo_r"] ** 2 - math.pi * geo["r_out"] ** 2) / disc
    z0, dz = geo["bottom"] - 2 * R, 0.25 * R
    nz = int(math.ceil((geo["top"] - z0) / dz)) + 1
    return {
        "time": t, "tube_z": float(drive.z(t)), "tube_vz": float(drive.v(t)),
        "column_height": surface_hist(z[core], layer_in, z0, dz, nz, R),
        "bed_height": surface_hist(z[outside], layer_out, z0, dz, nz, R),
        "column_height_above_end": surface_hist(z[inside], layer_in, z0, dz, nz, R),
        "column_height_sorted": surface_sorted(z[core], layer_in, R),
        "bed_height_sorted": surface_sorted(z[outside], layer_out, R),
        "tube_mean_vz": float(vz[inside].mean()) if inside.any() else float("nan"),
        "tube_particles": int(inside.sum()),
        "max_z": float(z.max()), "min_z": float(z.min()),
    }


def settled_state(data: Path, npz: Path) -> None:
    """The state LAMMPS settled into (its write_data file) as an npz of x, v, w, radius
    (sorted by atom id), for --start state or validation/lammps/taichi_variant.py --state."""
    lines = data.read_text().splitlines()
    n = int(next(ln.split()[0] for ln in lines if ln.strip().endswith("atoms")))

    def section(name):
        k = next(i for i, ln in enumerate(lines) if ln.startswith(name))
        a = np.array([[float(v) for v in ln.split()[:7]] for ln in lines[k + 2:k + 2 + n]])
        return a[np.argsort(a[:, 0])]
    atoms, vel = section("Atoms"), section("Velocities")
    np.savez(npz, x=atoms[:, 4:7], v=vel[:, 1:4], w=vel[:, 4:7], radius=0.5 * atoms[:, 2])


def cmd_analyse(args) -> Path:
    out = Path(args.out)
    if (out / "settled.data").is_file() and not (out / "settled_state.npz").is_file():
        settled_state(out / "settled.data", out / "settled_state.npz")
        print(f"wrote {out / 'settled_state.npz'} (the state LAMMPS settled into)")
    return dump_series(out, "lammps_timeseries.csv")


def dump_series(out: Path, name: str) -> Path:
    """The observables of every frame of OUT/dump.xyz (its meta.json: spec, dt, step0, frame)
    as the CSV OUT/name, one row per frame."""
    meta = json.loads((out / "meta.json").read_text())
    spec = meta["spec"]
    drive = Drive(spec["vibration"])
    dt = meta.get("dt", meta["constants"]["dt"])
    frame = meta.get("frame", "tube")
    step0 = meta["step0"]
    rows = [observables(arr, (step - step0) * dt, spec, drive, frame) for step, arr in read_dump(out / "dump.xyz")]
    keys = list(rows[0])
    path = out / name
    with open(path, "w") as fh:
        fh.write(",".join(keys) + "\n")
        for row in rows:
            fh.write(",".join(f"{row[k]:.10g}" for k in keys) + "\n")
    print(f"wrote {path} ({len(rows)} records, t/T up to {rows[-1]['time'] / drive.T:.3f})")
    return path


# ----------------------------------------------------------------------------------------
# (d) plot and numbers
# ----------------------------------------------------------------------------------------

def read_lammps_series(out: Path) -> dict:
    data = np.genfromtxt(out / "lammps_timeseries.csv", delimiter=",", names=True)
    return {k: np.asarray(data[k]) for k in data.dtype.names}


def read_taichi_series(nc: Path) -> dict:
    os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
    import xarray as xr  # noqa: PLC0415
    with xr.open_dataset(nc) as ds:
        return {k: np.asarray(ds[k].values) for k in
                ("time", "tube_z", "column_height", "bed_height", "tube_mean_vz") if k in ds}


def periods_begun(t, T: float) -> int:
    """The periods the times ``t`` reach into, the last one maybe not whole: ceil(t_max / T - 1e-9)
    (a series that ends within rounding of kT has begun k periods; analysis/arithmetic.py's
    tolerance, written out here: this script needs only numpy and matplotlib)."""
    return int(math.ceil(float(np.max(t)) / T - 1e-9))


def period_numbers(s: dict, T: float, period: int = 0) -> dict:
    t = s["time"]
    sel = (t >= period * T) & (t <= (period + 1) * T)
    if not sel.any():
        return {}
    tt = t[sel]
    hc, bed, vz = s["column_height"][sel], s["bed_height"][sel], s["tube_mean_vz"][sel]
    k = int(np.nanargmax(hc))

    def tmean(y):  # time mean over the period's samples (trapezoid; NaN samples left out)
        ok = np.isfinite(y)
        if ok.sum() < 2:
            return float("nan")
        return float(np.trapezoid(y[ok], tt[ok]) / (tt[ok][-1] - tt[ok][0]))
    return {"H_c_peak_mm": 1e3 * float(hc[k]), "t_peak_T": float(tt[k] / T),
            "H_c_min_mm": 1e3 * float(np.nanmin(hc)), "H_c_end_mm": 1e3 * float(hc[-1]),
            "H_c_mean_mm": 1e3 * tmean(hc), "bed_mean_mm": 1e3 * tmean(bed),
            "bed_min_mm": 1e3 * float(np.nanmin(bed)), "bed_max_mm": 1e3 * float(np.nanmax(bed)),
            "vz_mean_mm_s": 1e3 * tmean(vz), "vz_max_mm_s": 1e3 * float(np.nanmax(vz)),
            "vz_min_mm_s": 1e3 * float(np.nanmin(vz)), "samples": int(sel.sum())}


def cmd_plot(args) -> None:
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    out = Path(args.out)
    meta = json.loads((out / "meta.json").read_text())
    drive = Drive(meta["spec"]["vibration"])
    T = drive.T
    lam = read_lammps_series(out)
    tai = read_taichi_series(Path(args.taichi)) if args.taichi and Path(args.taichi).is_file() else None
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    tl = lam["time"] / T
    labels = ("LAMMPS (granular, tube frame)", "taichi_dem")
    axes[0].plot(tl, 1e3 * lam["column_height"], "C0-", label=labels[0])
    axes[1].plot(tl, 1e3 * lam["bed_height"], "C0-", label=labels[0])
    axes[2].plot(tl, 1e3 * lam["tube_mean_vz"], "C0-", label=labels[0])
    if tai is not None:
        tt = tai["time"] / T
        axes[0].plot(tt, 1e3 * tai["column_height"], "C3--", label=labels[1])
        axes[1].plot(tt, 1e3 * tai["bed_height"], "C3--", label=labels[1])
        axes[2].plot(tt, 1e3 * tai["tube_mean_vz"], "C3--", label=labels[1])
    styles = iter([("C2", "-."), ("C1", ":"), ("C4", "-"), ("C5", "--")])
    extras = {}
    for item in args.extra or []:
        label, path = item.split("=", 1)
        path = Path(path)
        extras[label] = read_lammps_series(path) if path.is_dir() else read_taichi_series(path)
        col, ls = next(styles)
        ex = extras[label]
        for ax, key in zip(axes, ("column_height", "bed_height", "tube_mean_vz")):
            ax.plot(ex["time"] / T, 1e3 * ex[key], color=col, ls=ls, lw=1.2, label=label)
    tfine = np.linspace(0, tl.max() * T, 400)
    axes[0].plot(tfine / T, 1e3 * drive.z(tfine), color="0.6", lw=0.8, label="tube's lower end")
    axes[2].plot(tfine / T, 1e3 * drive.v(tfine), color="0.6", lw=0.8, label="tube velocity")
    axes[0].set_ylabel("column height $H_c$ [mm]")
    axes[1].set_ylabel("outside bed height [mm]")
    axes[2].set_ylabel("tube grains' mean $v_z$ [mm/s]")
    axes[2].set_xlabel("$t/T$")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    n = meta["n_particles"]
    fig.suptitle(args.title or f"Cross-check, deep bed ({n} spheres, rolling friction off): LAMMPS vs taichi_dem",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(args.fig, dpi=130)
    print(f"wrote {args.fig}")
    numbers = {"lammps": {p: period_numbers(lam, T, p) for p in range(periods_begun(lam["time"], T))}}
    if tai is not None:
        numbers["taichi"] = {p: period_numbers(tai, T, p) for p in range(periods_begun(tai["time"], T))}
    for label, ex in extras.items():
        numbers[label] = {p: period_numbers(ex, T, p) for p in range(periods_begun(ex["time"], T))}
    numbers["lammps_t0"] = {k: float(lam[k][0]) for k in ("column_height", "bed_height")}
    if tai is not None:
        numbers["taichi_t0"] = {k: float(tai[k][0]) for k in ("column_height", "bed_height")}
    (out / f"numbers_{Path(args.fig).stem}.json").write_text(json.dumps(numbers, indent=1))
    print(json.dumps(numbers, indent=1))


def read_series(path: Path) -> dict:
    path = Path(path)
    return read_lammps_series(path) if path.is_dir() else read_taichi_series(path)


def cmd_grid(args) -> None:
    """Side-by-side columns of runs (each --col 'TITLE;LABEL=PATH;LABEL=PATH...'; PATH: a
    LAMMPS work folder or a taichi_dem timeseries.nc); rows H_c, bed, mean v_z."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    vib = load_spec(args.spec)["vibration"] if args.spec else {"amplitude": 0.01242, "frequency": 10.0}
    drive = Drive(vib)
    T = drive.T
    cols = [c.split(";") for c in args.col]
    fig, axes = plt.subplots(3, len(cols), figsize=(4.6 * len(cols), 9), sharex=True, sharey="row", squeeze=False)
    numbers = {}
    for j, (title, *runs) in enumerate(cols):
        other = iter(["C2", "C1", "C4"])
        for item in runs:
            label, path = item.split("=", 1)
            ser = read_series(Path(path))
            if "LAMMPS" in label and "taichi" not in label.split("(")[0]:
                col, ls = "C0", "-"
            elif label.startswith("taichi_dem") and "slip" not in label:
                col, ls = "C3", "--"
            else:
                col, ls = next(other), "-."
            for i, key in enumerate(("column_height", "bed_height", "tube_mean_vz")):
                axes[i, j].plot(ser["time"] / T, 1e3 * ser[key], color=col, ls=ls, lw=1.3, label=label)
            numbers[f"{title} | {label}"] = {p: period_numbers(ser, T, p) for p in range(periods_begun(ser["time"], T))}
        tf = np.linspace(0.0, 2.0 * T, 400)
        axes[0, j].plot(tf / T, 1e3 * drive.z(tf), color="0.6", lw=0.8, label="tube's lower end")
        axes[2, j].plot(tf / T, 1e3 * drive.v(tf), color="0.6", lw=0.8, label="tube velocity")
        axes[0, j].set_title(title, fontsize=9)
        axes[2, j].set_xlabel("$t/T$")
        for i in range(3):
            axes[i, j].grid(alpha=0.3)
        axes[0, j].legend(fontsize=7, loc="lower right")
    axes[0, 0].set_ylabel("column height $H_c$ [mm]")
    axes[1, 0].set_ylabel("outside bed height [mm]")
    axes[2, 0].set_ylabel("tube grains' mean $v_z$ [mm/s]")
    if args.title:
        fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(args.fig, dpi=120)
    print(f"wrote {args.fig}")
    if args.numbers:
        Path(args.numbers).write_text(json.dumps(numbers, indent=1))
        print(f"wrote {args.numbers}")


def cmd_all(args) -> None:
    cmd_write(args)
    cmd_run(args)
    cmd_analyse(args)
    if args.taichi and Path(args.taichi).is_file():
        cmd_plot(args)


# ----------------------------------------------------------------------------------------
# wall tests and a development packing
# ----------------------------------------------------------------------------------------

def _hertz_wall(c: dict, delta: float, r_eff: float | None = None) -> float:
    return c["hertz_factor"] * math.sqrt(r_eff or c["R"]) * delta**1.5


def cmd_walltest(args) -> None:
    """Single grains at known overlaps with every wall, no gravity, no drive, 'run 0':
    the normal force LAMMPS reports against rho_pw delta^1.5 (our law), and the wall
    velocity of a moving region intersect (lab frame) against a moving single region."""
    spec = load_spec(args.spec)
    spec = json.loads(json.dumps(spec))
    c = constants(spec)
    geo = geometry(spec)
    R = c["R"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    d = 0.2 * R  # the overlap we set up
    s2 = math.sqrt(0.5)
    cases = [  # name, x, z, expected overlap (0 = no contact), wall
        ("floor", 0.0065, geo["bottom"] + R - d, d),
        ("silo side", geo["silo_r"] - R + d, 0.01, d),
        ("tube inner face", geo["r_in"] - R + d, 0.02, d),
        ("tube outer face", geo["r_out"] + R - d, 0.02, d),
        ("tube rim (below)", 0.5 * (geo["r_in"] + geo["r_out"]), geo["z_lo"] - R + d, d),
        ("inner edge (r<r_in, z<z_lo, 45 deg)", geo["r_in"] - (R - d) * s2, geo["z_lo"] - (R - d) * s2, d),
        ("inner edge, r=r_in-0.3R, z=z_lo-0.3R", geo["r_in"] - 0.3 * R, geo["z_lo"] - 0.3 * R,
         R - math.hypot(0.3 * R, 0.3 * R)),
        ("outer edge (45 deg)", geo["r_out"] + (R - d) * s2, geo["z_lo"] - (R - d) * s2, d),
        ("bore, below the end, r=r_in-0.5R z=z_lo-0.9R", geo["r_in"] - 0.5 * R, geo["z_lo"] - 0.9 * R, 0.0),
        ("bore centre just above the end", 0.0, geo["z_lo"] + 0.1 * R, 0.0),
        ("below the bore, near the axis", 0.0025, geo["z_lo"] - 0.5 * R, 0.0),
        ("below the rim, r=r_in+0.05R z=z_lo-0.5R", geo["r_in"] + 0.05 * R, geo["z_lo"] - 0.5 * R, 0.5 * R),
        ("below the bore, r=r_in-0.05R z=z_lo-0.5R", geo["r_in"] - 0.05 * R, geo["z_lo"] - 0.5 * R,
         R - math.hypot(0.05 * R, 0.5 * R)),
    ]
    # place each grain at its own azimuth so that grains do not touch one another
    x = []
    for k, (_, rr, zz, _) in enumerate(cases):
        phi = 2 * math.pi * k / len(cases)
        x.append((rr * math.cos(phi), rr * math.sin(phi), zz))
    x = np.array(x)
    csv = out / "walltest.csv"
    with open(csv, "w") as fh:
        fh.write("x,y,z,radius\n")
        for p in x:
            fh.write(f"{p[0]:.17g},{p[1]:.17g},{p[2]:.17g},{R:.17g}\n")
    pad = 2 * R
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - 0.02, geo["top"] + 0.1]
    write_data(out / "packing.data", x, np.full(len(x), R), spec["particles"]["density"], box)
    still = Drive({"amplitude": 0.0, "frequency": spec["vibration"]["frequency"]})
    text = lammps_input(spec, c, still, 0, 1, 1, args.tube_scale, not args.no_edge, dump="walltest.dump",
                        static_test=True)
    text = text.replace("id x y z vz radius", "id x y z fx fy fz")
    (out / "in.walltest").write_text(text)
    run_lammps(out, "in.walltest", "log.walltest", "screen.walltest")
    step, arr = next(read_dump(out / "walltest.dump"))
    print(f"{'case':48s} {'|F| LAMMPS [N]':>15s} {'ours rho delta^1.5':>19s} {'ratio':>7s} "
          f"{'direction (r, z)':>17s}")
    rows = []
    for k, (name, _, _, dlt) in enumerate(cases):
        fv = arr[k, 4:7]
        f = float(np.linalg.norm(fv))
        ref = _hertz_wall(c, dlt) if dlt > 0 else 0.0
        ratio = f / ref if ref > 0 else float("nan")
        rr = math.hypot(arr[k, 1], arr[k, 2])
        fr = (fv[0] * arr[k, 1] + fv[1] * arr[k, 2]) / rr if rr > 0 else 0.0
        dr, dz = (fr / f, fv[2] / f) if f > 0 else (0.0, 0.0)
        rows.append((name, f, ref, ratio, dr, dz))
        print(f"{name:48s} {f:15.6g} {ref:19.6g} {ratio:7.4f}   ({dr:+.3f}, {dz:+.3f})")
    # the moving intersect in the lab frame: does the contact see the wall's velocity?
    lab = out / "lab_frame"
    lab.mkdir(exist_ok=True)
    xi = np.array([[geo["r_in"] - R + d, 0.0, 0.02]])
    write_data(lab / "packing.data", xi, np.array([R]), spec["particles"]["density"], box)
    vib = spec["vibration"]
    lines = [
        "units si", "atom_style sphere", "boundary f f f", "comm_modify vel yes", "read_data packing.data",
        "pair_style granular",
        f"pair_coeff * * hertz/material {c['E_pair']:.10g} {c['eta_pp']:.10g} {c['nu']:.10g} "
        f"tangential mindlin {c['kt']:.10g} 1.0 {c['mu_s_pp']} damping viscoelastic limit_damping",
        f"timestep {c['dt']:.17g}",
        f"variable zt equal {vib['amplitude']}*sin(2*PI*{vib['frequency']}*time)",
        f"region tA cylinder z 0 0 {geo['r_out']} {geo['z_lo']} {geo['z_hi']} side in move NULL NULL v_zt units box",
        f"region tB cylinder z 0 0 {geo['r_in']} {geo['z_lo'] - 1} {geo['z_hi'] + 1} side out "
        "move NULL NULL v_zt units box",
        "region tube intersect 2 tA tB side out",
        f"region bore cylinder z 0 0 {geo['r_in']} {geo['z_lo']} {geo['z_hi']} side in open 1 open 2 "
        "move NULL NULL v_zt units box",
        "group g1 id 1",
        wall_fix("wt", "tube", c, c["mu_s_pw"]),
        "fix nve all nve/sphere",
        "dump d all custom 1 lab.dump id x y z fx fy fz",
        "run 3",
        "unfix wt",
        "undump d",
        wall_fix("wb", "bore", c, c["mu_s_pw"]),
        "dump d2 all custom 1 lab2.dump id x y z fx fy fz",
        "run 3",
    ]
    (lab / "in.lab").write_text("\n".join(lines) + "\n")
    run_lammps(lab, "in.lab", "log.lab", "screen.lab")
    fz_int = [a[0, 6] for _, a in read_dump(lab / "lab.dump")]
    fz_one = [a[0, 6] for _, a in read_dump(lab / "lab2.dump")]
    print("moving tube, grain at rest against its inner face (lab frame), F_z per step [N]:")
    print("  region intersect (annulus): ", " ".join(f"{v:.3g}" for v in fz_int))
    print("  single open cylinder (bore):", " ".join(f"{v:.3g}" for v in fz_one))
    (out / "walltest.json").write_text(json.dumps({"cases": rows, "fz_intersect": fz_int,
                                                   "fz_single": fz_one}, indent=1))


def cmd_frametest(args) -> None:
    """The same packing and drive in the tube frame and in the lab frame, with a simplified
    tube (two open cylinders, no rim) that single moving regions can express in both; the
    lab-frame positions and velocities of all grains are compared frame by frame."""
    spec = load_spec(args.spec)
    c = constants(spec)
    drive = Drive(spec["vibration"])
    geo = geometry(spec)
    x, radius = read_csv_packing(args.packing)
    base = Path(args.out)
    T = drive.T
    n_steps = int(round(args.periods * T / c["dt"]))
    dump_every = max(1, int(round(T / args.dumps_per_period / c["dt"])))
    pad = 2.0 * c["R"]
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - drive.A - 2 * pad, geo["top"] + 0.1]
    frames = {}
    for frame in ("tube", "lab"):
        d = base / frame
        d.mkdir(parents=True, exist_ok=True)
        write_data(d / "packing.data", x, radius, spec["particles"]["density"], box)
        (d / "in.crosscheck").write_text(lammps_input(spec, c, drive, n_steps, dump_every, dump_every,
                                                      frame=frame, tube_model="faces"))
        wall = run_lammps(d)
        frames[frame] = list(read_dump(d / "dump.xyz"))
        print(f"{frame} frame: {wall:.1f} s")
    print(f"{'t/T':>6s} {'max|dz| [m]':>12s} {'max|dvz| [m/s]':>15s} {'dH_c [m]':>10s} {'d<vz> [m/s]':>12s}")
    rows = []
    for (s1, a1), (s2, a2) in zip(frames["tube"], frames["lab"]):
        t = (s1 - start_step(dump_every)) * c["dt"]
        z1, v1 = to_lab(a1, t, drive, "tube")
        z2, v2 = to_lab(a2, t, drive, "lab")
        o1 = observables(a1, t, spec, drive, "tube")
        o2 = observables(a2, t, spec, drive, "lab")
        row = (t / T, float(np.max(np.abs(z1 - z2))), float(np.max(np.abs(v1 - v2))),
               o1["column_height"] - o2["column_height"], o1["tube_mean_vz"] - o2["tube_mean_vz"])
        rows.append(row)
        print(f"{row[0]:6.3f} {row[1]:12.3e} {row[2]:15.3e} {row[3]:10.2e} {row[4]:12.2e}")
    (base / "frametest.json").write_text(json.dumps(rows, indent=1))


COLLISION_CASES = [  # (partner, vn, vt, omega): oblique impacts from sticking to sliding
    ("particle", 1.0, 0.0, 0.0), ("particle", 0.1, 0.0, 0.0),
    ("particle", 1.0, 0.2, 0.0), ("particle", 1.0, 1.0, 0.0), ("particle", 1.0, 3.0, 0.0),
    ("particle", 0.1, 0.02, 0.0), ("particle", 0.1, 0.1, 0.0), ("particle", 0.1, 0.3, 0.0),
    ("wall", 1.0, 0.0, 0.0), ("wall", 1.0, 0.2, 0.0), ("wall", 1.0, 1.0, 0.0), ("wall", 1.0, 3.0, 0.0),
    ("wall", 0.1, 0.02, 0.0), ("wall", 0.1, 0.1, 0.0), ("wall", 0.1, 0.3, 0.0),
]

_TAICHI_COLLIDE = r"""
import json, sys
sys.path.insert(0, {repo!r})
from taichi_dem.engine import backend
from taichi_dem.model.spec import load_spec
from taichi_dem.experiment.impact import collide
spec = load_spec({spec!r}, {overrides!r})
backend.init(spec.numerics.arch, 1)
out = [collide(spec, p, vn, vt, w) for p, vn, vt, w in {cases!r}]
print("JSON" + json.dumps(out))
"""


def cmd_collisions(args) -> None:
    """Single oblique impacts (pair and flat wall) in LAMMPS and in our engine's own kernels
    (taichi_dem.experiment.impact.collide, the calibration behind python -m taichi_dem.collide):
    normal restitution, tangential velocity and spin after the impact."""
    spec_path = args.collision_spec
    spec = json.loads(Path(spec_path).read_text())
    for k in ("particle_particle", "particle_wall"):
        spec["friction"][k]["rolling"] = 0.0
    c = constants(spec)
    R, dt = c["R"], c["dt"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    xs, vs, ws = [], [], []
    for k, (partner, vn, vt, w) in enumerate(COLLISION_CASES):
        y0 = 5e-3 * k  # cases side by side across the tangential motion (along x): no cross-talk
        if partner == "wall":
            xs.append((0.0, y0, R))
            vs.append((vt, 0.0, -vn))
            ws.append((0.0, w, 0.0))
        else:  # as taichi_dem/experiment/impact.py: touching at the contact point, upper one first
            z0 = 0.05
            xs += [(0.0, y0, z0 + R), (0.0, y0, z0 - R)]
            vs += [(0.5 * vt, 0.0, -0.5 * vn), (-0.5 * vt, 0.0, 0.5 * vn)]
            ws += [(0.0, w, 0.0), (0.0, w, 0.0)]
    xs, vs, ws = map(np.array, (xs, vs, ws))
    box = [-0.2, 0.2, -0.01, 5e-3 * len(COLLISION_CASES) + 0.01, -0.01, 0.2]
    write_data(out / "packing.data", xs, np.full(len(xs), R), spec["particles"]["density"], box, vs, ws)
    n_steps = int(round(50 * c["t_col"] * 0.1 ** -0.2 / dt))
    lines = [
        "units si", "atom_style sphere", "boundary f f f", "newton on", "comm_modify vel yes",
        "read_data packing.data", f"neighbor {0.4 * R:.6g} bin", "neigh_modify delay 0 every 1 check yes",
        f"timestep {dt:.17g}", "pair_style granular",
        (f"pair_coeff * * hertz/material {c['E_pair']:.10g} {c['eta_pp']:.10g} {c['nu']:.10g} "
         f"tangential mindlin {c['kt_lammps']:.10g} 1.0 {c['mu_s_pp']:.10g} damping viscoelastic limit_damping"),
        "region floor plane 0 0 0 0 0 1 side in units box",
        wall_fix("wfloor", "floor", c, c["mu_s_pw"]),
        "fix nve all nve/sphere",
        f"run {n_steps}",
        "write_dump all custom collisions.dump id vx vy vz omegax omegay omegaz modify sort id format float %.12g",
    ]
    (out / "in.collisions").write_text("\n".join(lines) + "\n")
    run_lammps(out, "in.collisions", "log.collisions", "screen.collisions")
    _, arr = next(read_dump(out / "collisions.dump"))
    lam, i = [], 0
    for partner, vn, vt, w in COLLISION_CASES:
        if partner == "wall":
            v, om = arr[i, 1:4], arr[i, 4:7]
            lam.append({"restitution": v[2] / vn, "vt_out": v[0], "omega_out": om[1]})
            i += 1
        else:
            v0, v1, om = arr[i, 1:4], arr[i + 1, 1:4], arr[i, 4:7]
            lam.append({"restitution": (v0[2] - v1[2]) / vn, "vt_out": v0[0] - v1[0], "omega_out": om[1]})
            i += 2
    ours = None
    if not args.no_taichi:
        code = _TAICHI_COLLIDE.format(repo=str(REPO), spec=str(spec_path),
                                      overrides=["friction.particle_particle.rolling=0",
                                                 "friction.particle_wall.rolling=0"],
                                      cases=COLLISION_CASES)
        res = subprocess.run(["nice", "-n", "19", sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, "TI_SKIP_VERSION_CHECK": "1"})
        line = [ln for ln in res.stdout.splitlines() if ln.startswith("JSON")]
        if line:
            ours = json.loads(line[-1][4:])
        else:
            print("taichi_dem collide failed:", res.stderr[-2000:])
    print(f"{'partner':8s} {'vn':>5s} {'vt':>5s} | {'e_n LMP':>8s} {'e_n ours':>8s} | {'vt_out LMP':>10s} "
          f"{'vt_out ours':>11s} | {'w_out LMP':>10s} {'w_out ours':>10s}")
    rows = []
    for k, (partner, vn, vt, w) in enumerate(COLLISION_CASES):
        a = lam[k]
        b = ours[k] if ours else {"restitution": float("nan"), "vt_out": float("nan"), "omega_out": float("nan")}
        rows.append({"partner": partner, "vn": vn, "vt": vt, "omega": w, "lammps": a,
                     "ours": {k2: b[k2] for k2 in ("restitution", "vt_out", "omega_out")}})
        print(f"{partner:8s} {vn:5.2f} {vt:5.2f} | {a['restitution']:8.4f} {b['restitution']:8.4f} | "
              f"{a['vt_out']:10.4f} {b['vt_out']:11.4f} | {a['omega_out']:10.2f} {b['omega_out']:10.2f}")
    (out / "collisions.json").write_text(json.dumps(rows, indent=1))


def cmd_devpack(args) -> None:
    """A small packing for development: jittered lattice in the silo (tube at rest), settled
    in LAMMPS with the same contact law (plus fix viscous to settle faster)."""
    spec = load_spec(args.spec)
    spec = json.loads(json.dumps(spec))
    spec["silo"]["bottom"] = args.floor
    c = constants(spec)
    geo = geometry(spec)
    R = c["R"]
    rng = np.random.default_rng(1)
    a = 2.2 * R
    pts = []
    zs = np.arange(geo["bottom"] + 1.2 * R, args.fill_top + args.loose, a)
    xs = np.arange(-geo["silo_r"] + 1.2 * R, geo["silo_r"] - 1.2 * R + 1e-12, a)
    for z in zs:
        for xx in xs:
            for yy in xs:
                r = math.hypot(xx, yy)
                if r > geo["silo_r"] - 1.2 * R:
                    continue
                if z > geo["z_lo"] - 1.2 * R and geo["r_in"] - 1.2 * R < r < geo["r_out"] + 1.2 * R:
                    continue
                pts.append((xx, yy, z))
    pts = np.array(pts) + rng.uniform(-0.08 * R, 0.08 * R, (len(pts), 3))
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    pad = 2 * R
    box = [-geo["silo_r"] - pad, geo["silo_r"] + pad, -geo["silo_r"] - pad, geo["silo_r"] + pad,
           geo["bottom"] - 0.02, geo["top"] + 0.1]
    write_data(work / "packing.data", pts, np.full(len(pts), R), spec["particles"]["density"], box)
    still = Drive({"amplitude": 0.0, "frequency": 10.0})
    n = int(round(args.settle / c["dt"]))
    text = lammps_input(spec, c, still, n, n, max(1, n // 10), "inner", True, dump="settled.dump")
    text = text.replace("fix nve all nve/sphere",
                        f"fix nve all nve/sphere\nfix visc all viscous {args.viscous * c['m']:.6g}")
    (work / "in.devpack").write_text(text)
    wall = run_lammps(work, "in.devpack", "log.devpack", "screen.devpack")
    frames = list(read_dump(work / "settled.dump"))
    _, arr = frames[-1]
    keep = arr[:, 3] < args.fill_top  # level the bed
    with open(args.out, "w") as fh:
        fh.write("x,y,z,radius\n")
        for row in arr[keep]:
            fh.write(f"{row[1]:.17g},{row[2]:.17g},{row[3]:.17g},{R:.17g}\n")
    print(f"{len(pts)} placed, {keep.sum()} kept below z = {args.fill_top} -> {args.out} ({wall:.0f} s)")


# ----------------------------------------------------------------------------------------

def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)

    def common(p, packing=False, out=True):
        p.add_argument("--spec", default=None, help="run spec JSON (default registry/deep/baseline.json)")
        if packing:
            p.add_argument("--packing", default=str(RUNS / "deep_packing.csv"),
                           help="CSV with header x,y,z,radius [m] (default $TAICHI_DEM_RUNS/deep_packing.csv)")
        if out:
            p.add_argument("--out", default=str(RUNS / "deep_crosscheck_lammps"),
                           help="work directory (default $TAICHI_DEM_RUNS/deep_crosscheck_lammps)")
        p.add_argument("--periods", type=float, default=2.0)
        p.add_argument("--dumps-per-period", type=int, default=50)
        p.add_argument("--tube-scale", choices=("inner", "none"), default="inner",
                       help="undo LAMMPS's curvature of the tube's inner face (README.md)")
        p.add_argument("--no-edge", action="store_true", help="leave out the inner-edge wall")
        p.add_argument("--taichi", default=str(RUNS / "deep_crosscheck_taichi" / "timeseries.nc"),
                       help="our run's time series (default $TAICHI_DEM_RUNS/deep_crosscheck_taichi/timeseries.nc)")
        p.add_argument("--start", choices=("settle", "state", "none"), default="settle",
                       help="settle: settle the CSV packing with the tube at rest first, as taichi_dem "
                            "does with a packing file (default); state: start from a taichi_dem state "
                            "(--state npz: x, v, w; LAMMPS's contact history empty); none: vibrate the "
                            "CSV packing at once")
        p.add_argument("--state", default=None, help="taichi_dem state npz (the fill cache) for --start state")
        p.add_argument("--dt", type=float, default=None,
                       help="time step of the vibration (default: as taichi_dem/apps/run.py, T / whole steps)")
        p.add_argument("--fig", default=str(REPO / "docs" / "figures" / "crosscheck_deep.png"))
        p.add_argument("--extra", action="append", metavar="LABEL=PATH",
                       help="plot: more runs (a LAMMPS work folder or a taichi_dem timeseries.nc)")
        p.add_argument("--title", default=None, help="plot: figure title")

    p = sub.add_parser("params")
    p.add_argument("--spec", default=None)
    for name in ("write", "all"):
        common(sub.add_parser(name), packing=True)
    for name in ("run", "analyse", "plot"):
        common(sub.add_parser(name))
    p = sub.add_parser("walltest")
    common(p)
    p.set_defaults(out="/tmp/crosscheck_walltest")
    p = sub.add_parser("grid")
    p.add_argument("--spec", default=None)
    p.add_argument("--col", action="append", required=True, metavar="TITLE;LABEL=PATH;...")
    p.add_argument("--fig", required=True)
    p.add_argument("--title", default=None)
    p.add_argument("--numbers", default=None, help="write the per-period numbers (JSON) here")
    p = sub.add_parser("collisions")
    p.add_argument("--collision-spec", default=str(REPO / "registry" / "reduced" / "baseline.json"),
                   help="a spec with the deep bed's material (d = 1.2 mm); rolling friction is set to 0")
    p.add_argument("--out", default="/tmp/crosscheck_collisions")
    p.add_argument("--no-taichi", action="store_true")
    p = sub.add_parser("frametest")
    common(p, packing=True)
    p.set_defaults(out="/tmp/crosscheck_frametest", periods=0.25)
    p = sub.add_parser("devpack")
    p.add_argument("--spec", default=None)
    p.add_argument("--out", required=True)
    p.add_argument("--work", default="/tmp/crosscheck_devpack")
    p.add_argument("--floor", type=float, default=-0.010, help="silo floor z [m] of the small system")
    p.add_argument("--fill-top", type=float, default=0.010, help="level of the bed [m]")
    p.add_argument("--loose", type=float, default=0.006, help="extra lattice height above the level [m]")
    p.add_argument("--settle", type=float, default=0.15, help="settling time [s]")
    p.add_argument("--viscous", type=float, default=20.0, help="fix viscous gamma / m [1/s]")
    args = ap.parse_args(argv)
    if args.cmd == "params":
        spec = load_spec(args.spec)
        c = constants(spec)
        print(f"spec: {spec['_source']}")
        print(json.dumps(c, indent=1))
        print(check_against_engine(args.spec, c))
        return
    {"write": cmd_write, "run": cmd_run, "analyse": cmd_analyse, "plot": cmd_plot, "all": cmd_all,
     "walltest": cmd_walltest, "devpack": cmd_devpack, "frametest": cmd_frametest,
     "collisions": cmd_collisions, "grid": cmd_grid}[args.cmd](args)


if __name__ == "__main__":
    main()

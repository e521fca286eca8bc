"""The one table of the run's output variables (no Taichi): for each file its dimensions,
and for each variable its dims, type, units, long_name and how it is computed.

The NetCDF writers create the files from it (writers.py), the observables' device
reductions are named after it (observables.py), and the output reference's table of
variables (docs/reference/outputs.md) is generated from it (``python -m taichi_dem.variables``
prints it; a test checks that the page holds exactly that text). A new output is one row
here, plus the code that computes it.
"""

from dataclasses import dataclass

# The free surface of a region (docs/MODEL.md §10), the one wording of its definition.
SURFACE = ("the z below which all but half a close-packed monolayer of the region's particles lie, "
           "plus one radius")
DEFINITIONS = {
    "column_height": f"surface: {SURFACE}; region: r < tube inner radius, at any height (below the tube's "
                     "end when the column sinks there)",
    "bed_height": "surface as for column_height; region: r > tube outer radius",
}

# file -> (record dimension, fixed dimensions and what sets their size)
FILES = {
    "timeseries": ("time", {}),
    "tracers": ("time", {"tracer": "tracer sets x output.tracers"}),
    "profiles": ("period", {"r2": "radial bins"}),
    "snapshots": ("snapshot", {"particle": "particles.count"}),
    "fields": ("period", {"r": "annuli of the grid", "z": "cells in z, lab frame", "z_tube": "cells in z, tube frame"}),
    "frames": ("frame", {"slab": None}),
    "contacts": ("snapshot", {"pair": None, "wall_contact": None}),
}
# files written only when the spec asks for them: file -> the output field that does
OPTIONAL = {"fields": "fields", "frames": "frames_per_period", "contacts": "contacts_in_snapshots"}
# files stored compressed (zlib): large, and mostly repeated or empty cells
COMPRESSED = {"fields", "frames", "contacts"}
# a dimension of size None is a ragged one (CF contiguous ragged array): unlimited, its
# records' lengths in a count variable on the record dimension with sample_dimension = it
# file -> its own global attributes (CF discrete sampling geometry of the tracers)
FILE_ATTRS = {"tracers": {"featureType": "trajectory"}}
# variables stored CF-packed (int16 with scale_factor and add_offset, read back as float32 by
# xarray and netCDF4): (file, variable) -> what sets its range, which the run gives at open
PACKED = {("frames", "slab_x"): "the lateral reach: |x| <= silo radius or half the periodic cell",
          ("frames", "slab_z"): "the domain: silo.bottom <= z <= silo.bottom + silo.height",
          ("frames", "slab_vz"): "|v_z| <= 10 A w, the tube's peak speed ten times (faster values are clipped "
                                 "and counted in the variable's clipped_values)"}
# (file, variable) -> attributes beyond units and long_name
VARIABLE_ATTRS = {("tracers", "tracer"): {"cf_role": "trajectory_id"},
                  ("frames", "slab_particles"): {"sample_dimension": "slab"},
                  ("contacts", "pairs"): {"sample_dimension": "pair"},
                  ("contacts", "wall_contacts"): {"sample_dimension": "wall_contact"}}


@dataclass(frozen=True)
class Variable:
    file: str
    name: str
    dims: tuple
    dtype: str  # "f8", "i8", "f4", "i4", or "i2" (CF-packed: PACKED)
    units: str
    long_name: str
    source: str  # how it is computed: "device" (a reduction or gather on the device) or "host"


def _vars(file, rows):
    return [Variable(file, *row) for row in rows]


_XYZ = [("x", "m", "x position"), ("y", "m", "y position"), ("z", "m", "z position"),
        ("vx", "m s-1", "x velocity"), ("vy", "m s-1", "y velocity"), ("vz", "m s-1", "z velocity")]

_SPIN = [("wx", "rad s-1", "x angular velocity"), ("wy", "rad s-1", "y angular velocity"),
         ("wz", "rad s-1", "z angular velocity")]

VARIABLES = (
    _vars("timeseries", [
        ("time", ("time",), "f8", "s", "simulated time since the vibration started", "host"),
        ("tube_z", ("time",), "f8", "m", "z of the tube's lower end", "host"),
        ("tube_vz", ("time",), "f8", "m s-1", "vertical velocity of the tube", "host"),
        ("column_height", ("time",), "f8", "m", "z of the free surface of the granular column inside the tube",
         "device"),
        ("bed_height", ("time",), "f8", "m", "z of the free surface of the bed outside the tube", "device"),
        ("capillary_rise", ("time",), "f8", "m", "column_height - bed_height", "host"),
        ("tube_mean_vz", ("time",), "f8", "m s-1", "mean vertical velocity of the particles inside the tube",
         "device"),
        ("kinetic_energy", ("time",), "f8", "J", "translational plus rotational kinetic energy of all particles",
         "device"),
        ("tube_particles", ("time",), "i8", "1", "number of particles inside the tube", "device"),
        ("bed_particles", ("time",), "i8", "1",
         "number of particles outside the tube (r > tube outer radius, at any height)", "device"),
        ("contacts", ("time",), "i8", "1", "number of particle-particle contacts", "device"),
    ])
    + _vars("tracers", [
        ("time", ("time",), "f8", "s", "simulated time since the vibration started", "host"),
        ("tracer", ("tracer",), "i8", "1", "tracer number, bottom to top", "host"),
        ("tracer_id", ("tracer",), "i8", "1", "particle index of the tracer", "host"),
        ("tracer_z0", ("tracer",), "f8", "m", "z of the tracer when its set was chosen", "host"),
        ("tracer_set", ("tracer",), "i8", "1",
         "tracer set of the tracer (sets are chosen at the periods tracer_set_period)", "host"),
        ("tracer_period", ("tracer",), "f8", "1", "period at whose start the tracer's set was chosen", "host"),
    ] + [(n, ("time", "tracer"), "f8", u, ln, "device") for n, u, ln in _XYZ])
    + _vars("profiles", [
        ("period", ("period",), "i8", "1", "period number (0 = first period of the vibration)", "host"),
        ("period_start", ("period",), "f8", "s", "start of the period over which the profile is averaged", "host"),
        ("r2", ("r2",), "f8", "1",
         "area-weighted bin centre of (r / R_tube)^2; bins of equal width in r, at least one diameter", "host"),
        ("mean_vz", ("period", "r2"), "f8", "m s-1",
         "mean vertical velocity of the tube's particles in the bin over the period", "device"),
        ("samples", ("period", "r2"), "i8", "1", "particle samples in the bin over the period", "device"),
    ])
    + _vars("snapshots", [
        ("snapshot", ("snapshot",), "i8", "1", "snapshot number", "host"),
        ("time", ("snapshot",), "f8", "s", "simulated time since the vibration started", "host"),
        ("particle", ("particle",), "i8", "1", "particle index", "host"),
        ("radius", ("particle",), "f8", "m", "particle radius", "host"),
    ] + [(n, ("snapshot", "particle"), "f8", u, ln, "device") for n, u, ln in _XYZ + _SPIN] + [
        ("contacts", ("snapshot", "particle"), "i8", "1", "particle-particle contacts of the particle", "host"),
    ])
    + _vars("fields", [
        ("period", ("period",), "i8", "1", "period number (0 = first period of the vibration)", "host"),
        ("period_start", ("period",), "f8", "s", "start of the period over which the fields are averaged", "host"),
        ("r", ("r",), "f8", "m", "distance of the cell's centre from the tube's axis (annuli of equal width)", "host"),
        ("z", ("z",), "f8", "m", "height of the cell's centre, lab frame", "host"),
        ("z_tube", ("z_tube",), "f8", "m", "height of the cell's centre above the tube's lower end, tube frame",
         "host"),
    ] + [(name + suffix, ("period", zdim, "r"), dtype, units, f"{text}, {frame}", "device")
         for suffix, zdim, frame, vz in (("", "z", "lab frame", ""), ("_tube_frame", "z_tube", "tube frame",
                                                                   " relative to the tube"))
         for name, dtype, units, text in (
             ("particle_samples", "i8", "1",
              "particles with their centre in the cell, summed over the period's samples"),
             ("occupied_samples", "i8", "1", "samples of the period at which the cell held a particle"),
             ("packing_fraction", "f8", "1", "solid volume fraction of the cell, mean over the period"),
             ("mean_vr", "f8", "m s-1", "mean radial velocity in the cell over the period"),
             ("mean_vtheta", "f8", "m s-1", "mean azimuthal velocity in the cell over the period"),
             ("mean_vz", "f8", "m s-1", f"mean vertical velocity{vz} in the cell over the period"),
             ("granular_temperature", "f8", "m2 s-2", "one third of the variance of the velocity about the cell's "
                                                    "mean at each sample (unbiased, n - 1), over the period"))])
    + _vars("frames", [
        ("frame", ("frame",), "i8", "1", "frame number", "host"),
        ("time", ("frame",), "f8", "s", "simulated time since the vibration started", "host"),
        ("tube_z", ("frame",), "f8", "m", "z of the tube's lower end", "host"),
        ("slab_particles", ("frame",), "i8", "1", "particles in the slab in the frame (its run of the slab dimension)",
         "device"),
        ("slab_id", ("slab",), "i4", "1", "particle index", "device"),
        ("slab_x", ("slab",), "i2", "m", "x position", "device"),
        ("slab_z", ("slab",), "i2", "m", "z position", "device"),
        ("slab_vz", ("slab",), "i2", "m s-1", "z velocity", "device"),
    ])
    + _vars("contacts", [
        ("snapshot", ("snapshot",), "i8", "1", "snapshot number (as in snapshots.nc)", "host"),
        ("time", ("snapshot",), "f8", "s", "simulated time since the vibration started", "host"),
        ("pairs", ("snapshot",), "i8", "1", "particle-particle contacts in the snapshot (its run of the pair "
                                           "dimension)", "host"),
        ("wall_contacts", ("snapshot",), "i8", "1", "particle-wall contacts in the snapshot (its run of the "
                                                   "wall_contact dimension)", "host"),
        ("pair_i", ("pair",), "i8", "1", "lower particle index of the pair", "host"),
        ("pair_j", ("pair",), "i8", "1", "higher particle index of the pair", "host"),
        ("pair_normal_force", ("pair",), "f8", "N", "magnitude of the contact's normal force", "device"),
        ("pair_tangential_force", ("pair",), "f8", "N", "magnitude of the contact's tangential force", "device"),
        ("wall_particle", ("wall_contact",), "i8", "1", "particle index", "host"),
        ("wall_index", ("wall_contact",), "i8", "1", "the wall's place in walls.json (0 = first)", "host"),
        ("wall_normal_force", ("wall_contact",), "f8", "N", "magnitude of the contact's normal force", "device"),
        ("wall_tangential_force", ("wall_contact",), "f8", "N", "magnitude of the contact's tangential force",
         "device"),
    ] + [(f"wall_point_{c}", ("wall_contact",), "f8", "m", f"{c} of the contact point on the particle's surface",
          "device") for c in "xyz"]
      + [(f"wall_force_{c}", ("wall_contact",), "f8", "N", f"{c} component of the contact's force on the particle",
          "device") for c in "xyz"])
)


def written(output) -> list:
    """The files a run writes: those of every run, and the optional ones its ``output``
    section (a spec's) asks for."""
    return [f for f in FILES if f not in OPTIONAL or getattr(output, OPTIONAL[f])]


def of_file(file: str) -> list:
    """The variables of one file, in the table's order."""
    return [v for v in VARIABLES if v.file == file]


def markdown() -> str:
    """The table of variables of docs/reference/outputs.md."""
    lines = ["| file | variable | dims | unit | meaning |", "|---|---|---|---|---|"]
    for file in FILES:
        for k, v in enumerate(of_file(file)):
            lines.append(f"| {file if k == 0 else ''} | `{v.name}` | {', '.join(v.dims)} | {v.units} | "
                         f"{v.long_name} |")
    lines.append("")
    lines += [f"`{name}`: {text}." for name, text in DEFINITIONS.items()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")

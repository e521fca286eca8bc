"""The one table of the run's output variables (no Taichi): for each file its dimensions,
and for each variable its dims, type, units, long_name and how it is computed.

The NetCDF writers create the files from it (writers.py), the observables' device
reductions are named after it (observables.py), and the README's table of variables is
generated from it (``python -m taichi_dem.variables`` prints it; a test checks the README
holds exactly that text). A new output is one row here, plus the code that computes it.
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
}
# file -> its own global attributes (CF discrete sampling geometry of the tracers)
FILE_ATTRS = {"tracers": {"featureType": "trajectory"}}
# (file, variable) -> attributes beyond units and long_name
VARIABLE_ATTRS = {("tracers", "tracer"): {"cf_role": "trajectory_id"}}


@dataclass(frozen=True)
class Variable:
    file: str
    name: str
    dims: tuple
    dtype: str  # "f8" or "i8"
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
)


def of_file(file: str) -> list:
    """The variables of one file, in the table's order."""
    return [v for v in VARIABLES if v.file == file]


def markdown() -> str:
    """The README's table of variables."""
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

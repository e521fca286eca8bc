"""Run specification: strict pydantic models for the JSON entries in ``registry/``.

Every model forbids unknown keys. All quantities are SI (m, kg, s, Pa); ratios are
dimensionless. ``load_spec`` reads a JSON file, applies ``--set dotted.key=value``
overrides and validates the result with the same models, raising :class:`SpecError`
with one message that names the file, the field and the reason.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .drive import Drive
from .geometry import Geometry

IMMERSION_DIAMETERS = 3  # the bed top must stay this many diameters above the tube's end
THROW_FACTOR = 2.0  # grains were seen to leave the column at 1.7 x the tube's peak speed


def thrown_height(drive: Drive, gravity: float, d: float) -> float:
    """Height a grain thrown up at THROW_FACTOR x the tube's peak speed reaches (at least 4 d)."""
    if gravity <= 0.0:
        return 4 * d
    return max(4 * d, (THROW_FACTOR * drive.peak_speed) ** 2 / (2.0 * gravity))


def max_profile_bins(geo: Geometry, d: float) -> int:
    """Radial-profile bins of at least one diameter across the disc centres reach, r <= r_in - d/2."""
    return max(1, int((geo.tube_r_in - 0.5 * d) // d))

SCHEMA_KEY = "$schema"  # an entry's top level may name its JSON Schema (for editors); not part of the spec


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Particles(_Strict):
    """Monodisperse spheres."""

    count: int = Field(gt=0, description="number of particles")
    diameter: float = Field(gt=0, description="particle diameter d_p [m]")
    density: float = Field(gt=0, description="material density [kg/m^3]")


class Material(_Strict):
    """Elastic and dissipative constants shared by particles and walls (docs/MODEL.md §2–4)."""

    youngs_modulus: float = Field(gt=0, description="Young's modulus Y [Pa]")
    poisson_ratio: float = Field(gt=-1.0, lt=0.5, description="Poisson's ratio nu [-]")
    restitution: float = Field(description="normal restitution coefficient eps at v_ref, in (0, 1]")
    reference_velocity: float = Field(
        default=1.0, gt=0, description="impact speed v_ref of eps and of t_col [m/s]"
    )

    @field_validator("restitution")
    @classmethod
    def _restitution_range(cls, value: float) -> float:
        if not 0.0 < value <= 1.0:
            raise ValueError(f"must lie in (0, 1], got {value}")
        return value


class ContactFriction(_Strict):
    """Coulomb sliding and rolling-resistance coefficients of one contact type."""

    sliding: float = Field(ge=0, description="sliding friction mu_s [-]")
    rolling: float = Field(ge=0, description="rolling friction mu_r [-]")


class Friction(_Strict):
    particle_particle: ContactFriction
    particle_wall: ContactFriction


class Contact(_Strict):
    """The contact law's sub-models (taichi_dem/engine/contact_models.py, docs/MODEL.md §2); the
    defaults are the paper's model."""

    normal: Literal["hertz"] = Field(default="hertz", description="elastic normal force: Hertz")
    damping: Literal["viscoelastic", "constant_restitution"] = Field(
        default="viscoelastic",
        description="normal damping: viscoelastic (Eq. 3; restitution at reference_velocity) or constant_restitution "
                    "(Eq. 3b, Tsuji's dashpot as in LIGGGHTS's hertz model; restitution at every speed)")
    tangential: Literal["history", "history_lammps_slip"] = Field(
        default="history",
        description="tangential force: Cundall-Strack spring with history, dashpot and Coulomb cap; on slip the "
                    "spring holds the capped force (history, Eq. 4) or the capped force minus the dashpot's "
                    "(history_lammps_slip, Eq. 4b, LAMMPS's tangential mindlin)")
    rolling: Literal["constant_torque", "spring_dashpot"] = Field(
        default="constant_torque",

            description="rolling resistance: constant directional torque (model A) or elastic-plastic spring-"
                        "dashpot (model C)")
    rolling_stiffness: float = Field(
        default=2.25, gt=0, description="spring_dashpot: k_r = rolling_stiffness k_n (mu_r R_eff)^2 [-]")
    rolling_damping: float = Field(
        default=0.0, ge=0, description="spring_dashpot: damping ratio eta_r of the rolling dashpot [-] (0: none)")


class Numerics(_Strict):
    """Time step, neighbour search and backend settings."""

    dt_fraction: float = Field(
        default=30.0, ge=10.0, description="dt = t_col / dt_fraction (docs/MODEL.md §4)"
    )
    skin_fraction: float = Field(
        default=0.1, gt=0, le=1.0, description="Verlet skin as a fraction of the diameter"
    )
    contact_capacity: int | None = Field(
        default=None, ge=4, le=128,
        description="neighbour/contact slots per particle; default 12 for the CPU's half list (settled "
                    "beds used at most 9) and 16 for the GPU's full list (at most 12)",
    )
    arch: Literal["cpu", "cuda", "vulkan", "gpu", "auto"] = Field(
        default="cpu",
        description="Taichi backend: cpu, cuda, vulkan (any Vulkan device, a software driver too), gpu (CUDA, "
                    "else a Vulkan GPU), auto (a GPU if there is one, else the CPU); a GPU backend that is not "
                    "there is an error")
    cpu_threads: int | None = Field(default=None, ge=1, description="CPU threads (None: all)")
    precision: Literal["float64", "mixed"] = Field(
        default="float64",
        description="float64, or mixed: velocities, forces, torques and contact history stored in float32 "
                    "(positions, radii, masses, inertias and all arithmetic in float64)",
    )
    seed: int = Field(default=0, ge=0, description="seed of every random choice of a run")


class Silo(_Strict):
    """Cylindrical silo with a flat bottom, axis along z through the origin."""

    diameter: float = Field(gt=0, description="inner diameter D [m]")
    bottom: float = Field(default=-0.03, description="z of the flat bottom [m]")
    height: float = Field(gt=0, description="height of the simulated domain above the bottom [m]")


class Tube(_Strict):
    """The vibrated tube: a solid annulus coaxial with the silo (docs/MODEL.md §5)."""

    inner_diameter: float = Field(gt=0, description="inner diameter d [m]")
    wall_thickness: float = Field(gt=0, description="wall thickness [m]")
    bottom: float = Field(default=0.0, description="z of the lower end at t = 0 [m]")
    length: float = Field(gt=0, description="length of the tube [m]")
    may_leave_bed: bool = Field(
        default=False,
        description="allow a bed whose estimated top is less than IMMERSION_DIAMETERS above the tube's "
                    "lower end at the top of its stroke (the shallow regime, not the paper's)",
    )


class Vibration(_Strict):
    """The tube's drive (taichi_dem/model/drive.py): z_tube(t) = bottom + A sin(2 pi f t) (Eq. 8,
    ``start = "sine"``), or from rest at its lowest position, or with the amplitude ramped."""

    amplitude: float = Field(ge=0, description="amplitude A [m]")
    frequency: float = Field(gt=0, description="frequency f [Hz]")
    periods: float = Field(gt=0, description="duration of the run in periods T = 1/f")
    start: Literal["sine", "rest_lowest", "ramp"] = Field(
        default="sine",
        description="sine: z = A sin(wt) (Eq. 8; the tube leaves z = 0 at speed A w); rest_lowest: "
                    "z = A (1 - cos wt) (at rest at its lowest position, z = 0, at t = 0); ramp: "
                    "z = A min(1, t / (ramp_periods T)) sin(wt) (from rest, amplitude ramped)",
    )
    ramp_periods: float = Field(default=1.0, gt=0,
        description="periods over which start = ramp grows the amplitude to A")


class Controls(_Strict):
    """The source's two control experiments (docs/MODEL.md §5), as toggles."""

    frictionless_silo: Literal["none", "side", "floor", "both", "all"] = Field(
        default="none",
        description="no sliding or rolling friction on the silo's side wall, its floor, or both "
                    "(control a; true means both, false none); all: the tube's too (the null control)",
    )
    periodic_lateral: bool = Field(default=False,
        description="periodic x, y boundaries (square cell of the silo's area) instead of the side wall")
    periodic_cell_side: float = Field(default=1.0, gt=0, le=10,
        description="periodic_lateral: the cell's side in units of the side of the square of the silo's area "
                    "(1: the silo's area; 2: four times it, twice the distance from the tube to its images)")
    frictionless_fill: bool = Field(default=False,
        description="pour and settle the bed with frictionless_silo's walls already frictionless (default: the "
                    "baseline's bed, the walls freed when the vibration starts)")

    @field_validator("frictionless_silo", mode="before")
    @classmethod
    def _frictionless_bool(cls, value):
        return {True: "both", False: "none"}.get(value, value) if isinstance(value, bool) else value

    @model_validator(mode="after")
    def _cell_side_periodic(self):
        if self.periodic_cell_side != 1.0 and not self.periodic_lateral:
            raise ValueError("periodic_cell_side: only with controls.periodic_lateral = true")
        return self


class Filling(_Strict):
    """The initial bed (tube at rest; taichi_dem/experiment/filling.py)."""

    method: Literal["random", "lattice", "file", "state"] = Field(
        default="random",
        description="random: random sequential insertion at insertion_fraction, poured; lattice: a "
                    "jittered staggered lattice, poured (settles into a crystal); file: the packing in "
                    "filling.file, settled; state: the positions and velocities (x, v, w) in filling.file, "
                    "an .npz (a packing-cache entry, a checkpoint, another code's settled state), started "
                    "from as they are: not settled, not levelled, every contact history empty",
    )
    insertion_fraction: float = Field(default=0.3, gt=0, le=0.35,
        description="solid fraction of the random insertion before pouring")
    extra_fraction: float = Field(default=0.15, ge=0, le=2,
        description="extra particles poured, then removed from the top to level the bed")
    lattice_spacing: float = Field(default=1.1, ge=1.0, le=2.0,
        description="spacing of the pouring lattice in diameters (method lattice)")
    file: str | None = Field(default=None,
        description="packing file of method file: a run's snapshots.nc (last snapshot), a CSV (x,y,z,radius) or a"
                    " LAMMPS data file (atom_style sphere)")
    file_format: Literal["auto", "netcdf", "csv", "lammps"] = Field(default="auto",
        description="format of filling.file (auto: by its suffix)")
    max_overlap: float = Field(default=0.05, gt=0, le=0.5,
        description="largest overlap allowed in filling.file, as a fraction of the diameter")
    level: bool = Field(default=True,
        description="level the bed: keep the particles.count lowest (a file may then hold more)")
    settle_velocity: float = Field(default=0.005, gt=0,
        description="settled when the rms particle speed is below this [m/s]")
    max_settle_time: float = Field(default=1.0, gt=0, description="give up settling after this simulated time [s]")

    @model_validator(mode="after")
    def _file_given(self):
        if self.method in ("file", "state") and not self.file:
            raise ValueError(f"filling.file: required with filling.method = {self.method}")
        return self


class Output(_Strict):
    """What the run records (docs/MODEL.md §10)."""

    samples_per_period: int = Field(default=50, ge=50, description="time-series samples per period")
    profile_bins: int | None = Field(default=None, ge=1,
        description="equal-width bins in r of the radial profiles, each at least one diameter wide (None: as many"
                    " as fit)")
    tracers: int = Field(default=5, ge=3, description="tracer particles per tracer set, bottom to top of the column")
    tracer_periods: list[float] = Field(default=[0.0], min_length=1,
        description="periods at whose start a tracer set is chosen across the column")
    snapshot_every_periods: float = Field(default=5.0, gt=0,
        description="full snapshots every this many periods (and at the end)")
    checkpoint_every_periods: float = Field(default=1.0, gt=0, description="checkpoints every this many periods")
    fields: bool = Field(default=True,
        description="coarse-grained (r, z) fields per period in fields.nc, lab and tube frame (docs/MODEL.md §10.3)")
    field_bin_diameters: float = Field(default=1.0, ge=0.25, le=20.0,
        description="height of the fields' cells and least width of their annuli, in particle diameters")
    frames_per_period: int = Field(default=0, ge=0,
        description="animation frames per period in frames.nc (a vertical slab of particles; 0: none); must "
                    "divide samples_per_period")
    frame_slab_diameters: float = Field(default=3.0, gt=0,
        description="thickness of the frames' slab |y| < half of it, in particle diameters")
    contacts_in_snapshots: bool = Field(default=False,
        description="the contact network (pairs, wall contacts, normal forces) at every snapshot, in contacts.nc")

    @model_validator(mode="after")
    def _frames_divide_samples(self):
        if self.frames_per_period and self.samples_per_period % self.frames_per_period:
            raise ValueError(f"frames_per_period = {self.frames_per_period} must divide samples_per_period = "
                             f"{self.samples_per_period} (frames are taken at samples)")
        return self


class RunSpec(_Strict):
    """A run. ``taichi_dem.collide`` needs particles, material, friction and numerics;
    ``taichi_dem.run`` also needs silo, tube and vibration."""

    name: str = Field(default="unnamed", min_length=1)
    description: str = ""
    particles: Particles
    material: Material
    friction: Friction
    contact: Contact = Contact()
    numerics: Numerics = Numerics()
    gravity: float = Field(default=9.81, ge=0, description="gravitational acceleration along -z [m/s^2]")
    silo: Silo | None = None
    tube: Tube | None = None
    vibration: Vibration | None = None
    controls: Controls = Controls()
    filling: Filling = Filling()
    output: Output = Output()

    @model_validator(mode="before")
    @classmethod
    def _drop_schema_key(cls, data):
        """Ignore a top-level "$schema": it names the file's schema, it is not a field (nor in the hash)."""
        if isinstance(data, dict) and SCHEMA_KEY in data:
            if not isinstance(data[SCHEMA_KEY], str):
                raise ValueError(f"{SCHEMA_KEY}: must be a string (the path or URL of the JSON Schema)")
            data = {k: v for k, v in data.items() if k != SCHEMA_KEY}
        return data

    @model_validator(mode="after")
    def _geometry_fits(self):
        d = self.particles.diameter
        if self.tube is not None and self.silo is not None:
            geo = Geometry.from_sections(self.silo, self.tube, self.controls.periodic_lateral,
                                         self.controls.periodic_cell_side)
            if geo.lateral_reach - geo.tube_r_out < d:
                raise ValueError(f"tube.inner_diameter/wall_thickness: the tube (outer radius {geo.tube_r_out:g} m) "
                                 f"leaves less than one particle diameter to the silo wall ({geo.lateral_reach:g} m)")
            if self.tube.inner_diameter < 2 * d:
                raise ValueError("tube.inner_diameter: must be at least two particle diameters")
            if self.tube.bottom <= self.silo.bottom + d:
                raise ValueError("tube.bottom: the tube's lower end must be above the silo bottom")
            level = self.estimated_bed_top()
            if level < self.tube.bottom + 2 * d:
                raise ValueError(f"particles.count: the bed (estimated top z = {level:g} m at solid "
                                 f"fraction 0.6) does not reach the tube's lower end (z = {self.tube.bottom:g} m)")
            bins = self.output.profile_bins
            fit = max_profile_bins(geo, d)
            if bins is not None and bins > fit:
                raise ValueError(f"output.profile_bins: {bins} bins would be narrower than one diameter; "
                                 f"at most {fit} fit in the tube")
            if self.vibration is not None:
                self._drive_fits(geo, level, d)
        return self

    def _drive_fits(self, geo: Geometry, level: float, d: float) -> None:
        drive = Drive.of(self.vibration)
        if self.tube.bottom - drive.lowest < self.silo.bottom + d:
            raise ValueError("vibration.amplitude: at its lowest the tube would come within one "
                             "particle diameter of the silo bottom")
        top_of_stroke = self.tube.bottom + drive.highest
        if not self.tube.may_leave_bed and level < top_of_stroke + IMMERSION_DIAMETERS * d:
            raise ValueError(f"particles.count: the bed (estimated top z = {level:.4g} m) is not "
                             f"{IMMERSION_DIAMETERS} diameters above the tube's lower end at the top of its "
                             f"stroke (z = {top_of_stroke:.4g} m), so the tube would leave the bed; add "
                             f"particles, or set tube.may_leave_bed = true for the shallow regime")
        need = geo.tube_z_hi + drive.highest + thrown_height(drive, self.gravity, d)
        if geo.top < need:
            raise ValueError(f"silo.height: the domain top (z = {geo.top:.4g} m) must reach z = {need:.4g} m: "
                             f"the tube's top at the top of its stroke (a column may climb that far) plus the "
                             f"height a grain thrown up from there at {THROW_FACTOR:g} x the tube's peak speed reaches")
        if any(p >= self.vibration.periods for p in self.output.tracer_periods):
            raise ValueError("output.tracer_periods: every tracer set must be chosen before the run ends")

    def profile_bin_count(self) -> int:
        """Bins of the radial profiles: output.profile_bins, or as many as fit."""
        return self.output.profile_bins or max_profile_bins(Geometry.of(self), self.particles.diameter)

    def regime(self) -> str:
        """'deep' when the bed top stays above the tube's end at the top of its stroke, else 'shallow'."""
        top_of_stroke = self.tube.bottom + Drive.of(self.vibration).highest
        deep = self.estimated_bed_top() >= top_of_stroke + IMMERSION_DIAMETERS * self.particles.diameter
        return "deep" if deep else "shallow"

    def estimated_bed_top(self) -> float:
        """z of the bed top for the particle count at solid fraction 0.6 (docs/MODEL.md §5)."""
        geo = Geometry.from_sections(self.silo, self.tube, self.controls.periodic_lateral,
                                     self.controls.periodic_cell_side)
        d = self.particles.diameter
        return geo.fill_height(self.particles.count * math.pi * d**3 / 6.0 / 0.6)

    def require_system(self) -> None:
        """Raise ValueError unless the sections of a full run are present."""
        for name in ("silo", "tube", "vibration"):
            if getattr(self, name) is None:
                raise SpecError(f"field '{name}': required for a run")


class SpecError(Exception):
    """A run spec that cannot be used; ``str()`` is the one message shown to the user."""


def _format_validation(source: str, err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        field = ".".join(str(p) for p in e["loc"]) or "(top level)"
        if not e["loc"] and e["msg"].startswith("Value error, "):
            field, _, rest = e["msg"][len("Value error, "):].partition(": ")
            lines.append(f"{source}: field '{field}': {rest}")
            continue
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "required field is missing"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        lines.append(f"{source}: field '{field}': {msg}")
    return "\n".join(lines)


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``dotted.key=value``; the value is read as JSON, else kept as a string."""
    if "=" not in text:
        raise SpecError(f"--set {text!r}: expected dotted.key=value")
    key, raw = text.split("=", 1)
    path = [p for p in key.strip().split(".")]
    if not all(path):
        raise SpecError(f"--set {text!r}: empty key component")
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw
    return path, value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a copy of ``data`` with each ``dotted.key=value`` set (creating sections)."""
    data = json.loads(json.dumps(data))
    for text in overrides:
        path, value = parse_override(text)
        node = data
        for part in path[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise SpecError(f"--set {text!r}: '{part}' is not a section")
            node = child
        node[path[-1]] = value
    return data


def validate_spec(data: dict, source: str = "spec", model: type[BaseModel] = RunSpec):
    """Validate a dict against ``model``; raise SpecError naming field and reason."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: the top level must be a JSON object")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise SpecError(_format_validation(source, err)) from None


def with_defaults(stored: dict, model: type[BaseModel] = RunSpec) -> tuple[dict, dict]:
    """A run's stored spec (its spec.json, the dump of an earlier version perhaps) with each
    field it lacks set to the default this version gives it, every field it holds as it is:
    (the completed dump, {dotted name of each field added: its value}). Only an absent field
    takes a default: a run made before the field existed ran as its default does. SpecError
    if the stored spec is not one this version accepts (a field it no longer knows)."""
    full = validate_spec(stored, "the run's spec.json", model).model_dump(mode="json")
    added = {}

    def complete(have: dict, default: dict, prefix: str) -> dict:
        out = dict(have)
        for key, value in default.items():
            if key not in have:
                out[key] = value
                added[prefix + key] = value
            elif isinstance(value, dict) and isinstance(have[key], dict):
                out[key] = complete(have[key], value, f"{prefix}{key}.")
        return out

    return complete(stored, full, ""), added


def read_json(path: str | Path) -> dict:
    """Read a JSON spec file, with SpecError for a missing file or malformed JSON."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise SpecError(f"{path}: cannot read: {err.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise SpecError(f"{path}: malformed JSON at line {err.lineno}, column {err.colno}: {err.msg}") from None


def load_spec(path: str | Path, overrides: list[str] | None = None, model: type[BaseModel] = RunSpec):
    """Read, override and validate a spec file."""
    data = apply_overrides(read_json(path), overrides or [])
    return validate_spec(data, str(path), model)

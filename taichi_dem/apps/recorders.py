"""The run's output files, one recorder each (docs/MODEL.md §10; the variables of each file
are its rows of recording/variables.py).

A recorder owns its file's cadence (which samples it writes), what it writes when the file
is created (static variables, attributes), its part of the checkpoint, what it takes back
from one, and how many of its records a resume or an extension keeps. The run
(run.py ``VibratedRun``) fills or restores the engine, then drives one loop over its
recorders, in the order of ``RECORDERS``:

- ``started(state, first)``: after the fill (``state``: the filled bed, ``first``: sample 0's
  observables); ``restored(ckpt)``: after a checkpoint was read back;
- ``begin(f)``: the file ``f`` (writers.RecordFile) is new;
- ``record(f, k)``: sample ``k`` (0 on a start, after ``begin``) has been stepped to;
- ``state()``: its arrays in the checkpoint; ``kept(k0, ckpt)``: its records up to and with
  the checkpoint at sample ``k0``;
- ``ended(f, k)``: after the last sample's checkpoint (a record written here is dropped by
  an extension, which continues from that checkpoint).

A new output file is its rows in recording/variables.py (and its entry of ``FILES``) and a
recorder here, listed in ``RECORDERS``; nothing in run.py. The files a spec asks for are
``variables.written(spec.output)``; a recorder of a file not written is not made.
"""

import math
from abc import ABC, abstractmethod

import numpy as np


class Recorder(ABC):
    """One output file's recorder (module docstring); the hooks do nothing by default, and
    every recorder says how many of its records a resume keeps (``kept``)."""

    file = ""  # its name in recording/variables.py FILES

    def __init__(self, run):
        self.run = run  # the VibratedRun: engine, observer, geometry, drive, schedule, spec

    def sizes(self) -> dict:
        """The sizes of its file's fixed dimensions."""
        return {}

    def ranges(self) -> dict:
        """(file, variable) -> (lo, hi) of its CF-packed variables (variables.PACKED)."""
        return {}

    def started(self, state: dict, first: dict) -> None:
        pass

    def restored(self, ckpt: dict) -> None:
        pass

    def begin(self, f) -> None:
        pass

    def record(self, f, k: int) -> None:
        pass

    def state(self) -> dict:
        return {}

    @abstractmethod
    def kept(self, k0: int, ckpt: dict) -> int:
        """Records up to and with the checkpoint at sample k0."""

    def ended(self, f, k: int) -> None:
        pass


class Tracers(Recorder):
    """tracers.nc: the tracer sets' positions and velocities at every sample; the sets are
    chosen when due (output.tracer_periods) from the column of the sample before."""

    file = "tracers"

    def __init__(self, run):
        from ..recording.observables import TracerSets

        super().__init__(run)
        self.sets = TracerSets(run.spec, run.sched, run.geo, 2 * run.consts.radius)

    def sizes(self) -> dict:
        return {"tracer": self.sets.size}

    def started(self, state, first):
        self.sets.choose_due(0, state["x"], self.run.geo.tube_z_lo, first["column_height"])
        self.run.observer.set_tracers(self.sets.ids)

    def restored(self, ckpt):
        self.sets.restore(ckpt)
        self.run.observer.set_tracers(self.sets.ids)

    def begin(self, f):
        f.write_static(tracer=np.arange(self.sets.size), **self.sets.static())

    def record(self, f, k):
        run = self.run
        if k > 0 and self.sets.choose_due(k, lambda: run.state_now()["x"], run.tube_lo(),
                                          run.obs["column_height"]):
            run.observer.set_tracers(self.sets.ids)
            f.write_static(**self.sets.static())
        xv = run.observer.tracers()
        xv[self.sets.ids < 0] = np.nan  # sets not chosen yet
        f.append(time=run.engine.time, **{name: xv[:, c] for c, name in enumerate(("x", "y", "z", "vx", "vy", "vz"))})

    def state(self):
        return self.sets.state()

    def kept(self, k0, ckpt):
        return k0 + 1


class Timeseries(Recorder):
    """timeseries.nc: the observables of every sample (they also accumulate the radial
    profile); the run's ``obs`` is the latest."""

    file = "timeseries"

    def record(self, f, k):
        run = self.run
        t, tube_lo = run.engine.time, run.tube_lo()
        run.obs = run.observer.sample(tube_lo)
        f.append(time=t, tube_z=tube_lo, tube_vz=run.drive.velocity(t), **run.obs)

    def state(self):
        return {"column_height": np.float64(self.run.obs["column_height"])}

    def restored(self, ckpt):
        self.run.obs = {"column_height": float(ckpt.get("column_height", np.nan))}  # the sample before the next

    def kept(self, k0, ckpt):
        return k0 + 1

    @classmethod
    def mean_of_last(cls, files: dict, name: str, count: int) -> float:
        """The mean of variable ``name`` over the file's last ``count`` records."""
        return float(np.mean(files[cls.file].read(name)[-count:]))


def period_record(run, k: int) -> dict | None:
    """The period that ends at sample k (its index and start time), or None."""
    per = run.sched.samples_per_period
    if k == 0 or k % per:
        return None
    return dict(period=k // per - 1, period_start=run.engine.time - 1.0 / run.spec.vibration.frequency)


class Profiles(Recorder):
    """profiles.nc: the period's mean v_z per radial bin (accumulated by the time series)."""

    file = "profiles"

    def sizes(self):
        return {"r2": self.run.bins}

    def begin(self, f):
        f.write_static(r2=self.run.observer.r2_centres)

    def record(self, f, k):
        period = period_record(self.run, k)
        if period:
            mean_vz, count = self.run.observer.take_profile()
            f.append(**period, mean_vz=mean_vz, samples=count)

    def state(self):
        return self.run.observer.profile_state()

    def restored(self, ckpt):
        self.run.observer.restore_profile(ckpt)

    def kept(self, k0, ckpt):
        return k0 // self.run.sched.samples_per_period


class Fields(Recorder):
    """fields.nc: the coarse-grained fields, accumulated at every sample after the start and
    written per period, in the lab and the tube frame."""

    file = "fields"

    def __init__(self, run):
        from ..recording.field_grid import FieldGrid

        super().__init__(run)
        self.grid = FieldGrid(run.geo, run.consts.radius, run.spec.output.field_bin_diameters, run.drive.highest,
                              run.drive.lowest)

    def sizes(self):
        return {"r": self.grid.nr, "z": self.grid.nz[0], "z_tube": self.grid.nz[1]}

    def begin(self, f):
        from ..recording.field_grid import __doc__ as fields_doc

        f.write_static(**self.grid.coordinates())
        f.set_attrs(coarse_graining=fields_doc, cell_width_r_m=self.grid.dr, cell_height_m=self.grid.dz)

    def record(self, f, k):
        if k == 0:
            return
        run = self.run
        st = run.engine.state
        self.grid.sample(st.x, st.v, st.n, run.tube_lo(), run.drive.velocity(run.engine.time))
        period = period_record(run, k)
        if period:
            grid = self.grid.take()
            f.append(**period, **{name + ("" if frame == "lab" else "_tube_frame"): val
                                  for frame, values in grid.items() for name, val in values.items()})

    def state(self):
        return self.grid.state()

    def restored(self, ckpt):
        self.grid.restore(ckpt)

    def kept(self, k0, ckpt):
        return k0 // self.run.sched.samples_per_period


class Frames(Recorder):
    """frames.nc: an animation frame (the particles of a slab through the axis) every
    samples_per_period / frames_per_period samples, CF-packed."""

    file = "frames"

    def __init__(self, run):
        from ..recording.slab_frames import FrameSlab

        super().__init__(run)
        out = run.spec.output
        self.slab = FrameSlab(run.engine.n, 0.5 * out.frame_slab_diameters * 2 * run.consts.radius)
        self.every = out.samples_per_period // max(out.frames_per_period, 1)

    def ranges(self):
        """x within the lateral reach, z within the domain, v_z within ten times the tube's peak speed."""
        geo, vib = self.run.geo, self.run.spec.vibration
        reach, v_max = geo.lateral_reach, 10.0 * vib.amplitude * 2.0 * math.pi * vib.frequency
        return {("frames", "slab_x"): (-reach, reach), ("frames", "slab_z"): (geo.bottom, geo.top),
                ("frames", "slab_vz"): (-v_max, v_max)}

    def begin(self, f):
        f.set_attrs(slab_half_width_m=self.slab.half_width)

    def record(self, f, k):
        if k % self.every == 0:
            run = self.run
            slab = self.slab.take(run.engine.state)
            f.append(frame=len(f), time=run.engine.time, tube_z=run.tube_lo(), slab_particles=len(slab["id"]),
                     **{f"slab_{name}": val for name, val in slab.items()})

    def kept(self, k0, ckpt):
        return k0 // self.every + 1


class OnSnapshots(Recorder):
    """A file written with every snapshot (output.snapshot_every_periods) and at the end,
    after the last checkpoint (so that an extension drops it): ``take(f)`` writes one."""

    @abstractmethod
    def take(self, f) -> None:
        """Write one record of the current state (``self.run.state_now()``)."""

    def record(self, f, k):
        if k % self.run.sched.snapshot_every == 0:
            self.take(f)

    def ended(self, f, k):
        if k % self.run.sched.snapshot_every:
            self.take(f)

    def kept(self, k0, ckpt):
        return int(ckpt["snapshots"])


class Snapshots(OnSnapshots):
    """snapshots.nc: every particle's state, with every snapshot."""

    file = "snapshots"

    def sizes(self):
        return {"particle": self.run.engine.n}

    def begin(self, f):
        f.write_static(particle=np.arange(self.run.engine.n), radius=self.run.engine.state.get()["radius"])

    def take(self, f):
        engine = self.run.engine
        st = self.run.state_now()
        f.append(snapshot=len(f), time=engine.time, x=st["x"][:, 0], y=st["x"][:, 1], z=st["x"][:, 2],
                 vx=st["v"][:, 0], vy=st["v"][:, 1], vz=st["v"][:, 2], wx=st["w"][:, 0], wy=st["w"][:, 1],
                 wz=st["w"][:, 2], contacts=engine.contact_counts(st))

    def state(self):
        return {"snapshots": np.int64(len(self.run.files[self.file]))}


class Contacts(OnSnapshots):
    """contacts.nc: the contact network (pairs and wall contacts, their forces) with every
    snapshot."""

    file = "contacts"

    def __init__(self, run):
        from ..recording.contact_network import ContactNetwork

        super().__init__(run)
        self.network = ContactNetwork(run.engine)

    def begin(self, f):
        from ..experiment.silo import wall_outlines

        f.set_attrs(walls=", ".join(w["kind"] for w in wall_outlines(self.run.spec)))

    def take(self, f):
        engine = self.run.engine
        net = self.network.take(self.run.state_now())
        vectors = {name: net.pop(name) for name in ("wall_point", "wall_force")}
        f.append(snapshot=len(f), time=engine.time, pairs=len(net["pair_i"]), wall_contacts=len(net["wall_particle"]),
                 **net, **{f"{name}_{c}": val[:, k] for name, val in vectors.items() for k, c in enumerate("xyz")})


# in the order the run drives them: the tracers choose from the sample before, the time
# series' observables accumulate the profile that profiles takes
RECORDERS = (Tracers, Timeseries, Profiles, Fields, Frames, Snapshots, Contacts)

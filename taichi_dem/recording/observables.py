"""Observables of the capillarity system, reduced on the device (docs/MODEL.md §10); their
names, units and files are the variable table's (variables.py).

Per sample: z-histograms of the particles in the tube's core cylinder (r < r_in, at any
height, so the column's surface is defined even when it sinks below the tube's lower end)
and outside the tube (r > r_out; its total is the outside bed's count, Eq. 30), kinetic
energy, contact count, mean vertical velocity of the particles inside the tube (r < r_in,
above its lower end), and sums for the radial profile of their v_z in equal-width bins of
r, each at least one diameter wide, spanning the disc that centres can reach, r <= r_in - R.
Only these small arrays move to the host. The reduction is parallel and still bitwise
reproducible: counts are integers (atomics in any order are exact), and the floating-point
sums are taken by fixed blocks of particles, each summed in slot order, then over the
blocks in order.

Free-surface height of a region (inside / outside the tube; variables.SURFACE): with n_layer
the number of spheres in one close-packed monolayer of the region's cross-section (packing
fraction 0.9069 in 2-D), the surface is the z below which all but n_layer/2 of the region's
particles lie, plus one radius. A few grains thrown up cannot move it. The column's
region reaches below the tube's end: while the column stands above the end this changes
nothing (only the top of the region sets the surface); when it sinks below, the column
height is the surface of the bed under the tube, never undefined.
"""

import math

import numpy as np
import taichi as ti

from ..engine.domain import min_image

HEX_PACKING_2D = math.pi / (2.0 * math.sqrt(3.0))
# the device's scalar sums, by name: slot in Observer.sums
SUMS = {name: k for k, name in enumerate(("kinetic_energy", "contacts", "tube_vz_sum", "tube_particles"))}


@ti.data_oriented
class Observer:
    BLOCK = 256  # particles per block of the reduction's floating-point sums

    def __init__(self, engine, geo, radius: float, profile_bins: int):
        self.engine, self.geo = engine, geo
        self.radius = radius
        self.z0 = geo.bottom - 2 * radius
        self.dz = 0.25 * radius
        self.nz = int(math.ceil((geo.top - self.z0) / self.dz)) + 1
        self.nbins = profile_bins
        self.r_max = geo.tube_r_in - radius  # reachable by centres
        edges = np.linspace(0.0, self.r_max, profile_bins + 1) / geo.tube_r_in
        self.r2_centres = 0.5 * (edges[:-1] ** 2 + edges[1:] ** 2)  # area-weighted centre of each bin
        self.hist_in = ti.field(ti.i32, self.nz)
        self.hist_out = ti.field(ti.i32, self.nz)
        self.sums = ti.field(ti.f64, len(SUMS))
        self.prof_sum = ti.field(ti.f64, profile_bins)
        self.prof_count = ti.field(ti.i32, profile_bins)
        self.contacts = ti.field(ti.i32, ())
        self.tube_count = ti.field(ti.i32, ())
        nblock = -(-engine.n // self.BLOCK)
        self.block_sums = ti.Vector.field(2, ti.f64, nblock)  # kinetic energy, sum v_z in tube
        self.block_profile = ti.field(ti.f64, (nblock, profile_bins))
        area_in = math.pi * geo.tube_r_in**2
        area_out = geo.cross_section - math.pi * geo.tube_r_out**2
        disc = math.pi * radius**2
        self.layer_in = HEX_PACKING_2D * area_in / disc
        self.layer_out = HEX_PACKING_2D * area_out / disc

    @ti.kernel
    def _reduce(self, tube_lo: ti.f64):
        st, nl = self.engine.state, self.engine.nlist
        x, v, w, radius, mass, inertia = ti.static(st.x, st.v, st.w, st.radius, st.mass, st.inertia)
        count, partner = ti.static(nl.count, nl.partner)
        r_in, r_out = ti.static(self.geo.tube_r_in, self.geo.tube_r_out)
        size, nblock, nbins = ti.static(self.BLOCK, self.block_sums.shape[0], self.nbins)
        for k in range(self.nz):
            self.hist_in[k] = 0
            self.hist_out[k] = 0
        for k in range(ti.static(len(SUMS))):
            self.sums[k] = 0.0
        self.contacts[None] = 0
        self.tube_count[None] = 0
        for i in range(st.n):  # the contacts: integers, so atomics in any order are exact
            touching = 0
            for s in range(count[i]):
                j = partner[i, s]
                if (ti.static(nl.half) or j > i) and min_image(x[j] - x[i], nl.period).norm() < radius[i] + radius[j]:
                    touching += 1
            ti.atomic_add(self.contacts[None], touching)
        for i in range(st.n):  # the counts, a particle each (no atomics inside a long inner loop:
            p = x[i]           # Taichi 1.7's Vulkan code loses them there)
            r, kz = self._place(p)
            if r < r_in:
                ti.atomic_add(self.hist_in[kz], 1)
                if p[2] >= tube_lo:
                    ti.atomic_add(self.tube_count[None], 1)
                    ti.atomic_add(self.prof_count[self._bin(r)], 1)
            elif r > r_out:
                ti.atomic_add(self.hist_out[kz], 1)
        for b in range(nblock):  # the float sums by blocks of particles, each summed in slot order
            ke, vz = 0.0, 0.0
            for q in range(nbins):
                self.block_profile[b, q] = 0.0
            for i in range(b * size, ti.min((b + 1) * size, st.n)):
                p = x[i]
                vi = v[i]
                ke += 0.5 * mass[i] * vi.norm_sqr() + 0.5 * inertia[i] * w[i].norm_sqr()
                r, _ = self._place(p)
                if r < r_in and p[2] >= tube_lo:
                    vz += vi[2]
                    self.block_profile[b, self._bin(r)] += vi[2]
            self.block_sums[b] = ti.Vector([ke, vz])
        ti.loop_config(serialize=True)  # the blocks' sums in block order: reproducible bits
        for b in range(nblock):
            self.sums[ti.static(SUMS["kinetic_energy"])] += self.block_sums[b][0]
            self.sums[ti.static(SUMS["tube_vz_sum"])] += self.block_sums[b][1]
            for q in range(nbins):
                self.prof_sum[q] += self.block_profile[b, q]
        self.sums[ti.static(SUMS["contacts"])] = ti.cast(self.contacts[None], ti.f64)
        self.sums[ti.static(SUMS["tube_particles"])] = ti.cast(self.tube_count[None], ti.f64)

    @ti.func
    def _place(self, p):
        """(distance from the axis, z-histogram bin) of a position."""
        r = ti.sqrt(p[0] * p[0] + p[1] * p[1])
        kz = ti.min(ti.max(ti.cast(ti.floor((p[2] - self.z0) / self.dz), ti.i32), 0), self.nz - 1)
        return r, kz

    @ti.func
    def _bin(self, r):
        """The radial-profile bin of a particle in the tube at distance r from the axis."""
        return ti.min(ti.cast(ti.floor(r / self.r_max * self.nbins), ti.i32), self.nbins - 1)

    def set_tracers(self, ids: np.ndarray) -> None:
        """Particle ids to gather (a negative id gathers particle 0; the caller masks it).
        The fields are made on the first call; later calls (a new set) only fill them."""
        ids = np.maximum(np.asarray(ids, dtype=np.int32), 0)
        if not hasattr(self, "tracer_ids"):
            self.tracer_ids = ti.field(ti.i32, len(ids))
            self.tracer_xv = ti.Vector.field(6, ti.f64, len(ids))
        self.tracer_ids.from_numpy(ids)

    @ti.kernel
    def _gather_tracers(self):
        x, v = ti.static(self.engine.state.x, self.engine.state.v)
        for k in self.tracer_ids:
            i = self.engine.state.where[self.tracer_ids[k]]
            self.tracer_xv[k] = ti.Vector([x[i][0], x[i][1], x[i][2], v[i][0], v[i][1], v[i][2]])

    def tracers(self) -> np.ndarray:
        """(n_tracers, 6): x, y, z, vx, vy, vz of the tracers, gathered on the device."""
        self._gather_tracers()
        return self.tracer_xv.to_numpy()

    def surface(self, hist: np.ndarray, layer: float) -> float:
        """z of a region's free surface from its histogram (module docstring)."""
        keep_above = 0.5 * layer
        total = hist.sum()
        if total <= keep_above:
            return float("nan")
        above = np.cumsum(hist[::-1])[::-1]  # particles at or above each bin
        k = int(np.nonzero(above > keep_above)[0][-1])
        # interpolate inside bin k
        frac = (above[k] - keep_above) / max(hist[k], 1)
        return float(self.z0 + (k + min(frac, 1.0)) * self.dz + self.radius)

    def sample(self, tube_lo: float) -> dict:
        """One time-series record (SI units); accumulates the radial profile."""
        self._reduce(tube_lo)
        sums = dict(zip(SUMS, self.sums.to_numpy()))
        hist_out = self.hist_out.to_numpy()
        column = self.surface(self.hist_in.to_numpy(), self.layer_in)
        bed = self.surface(hist_out, self.layer_out)
        n_tube = sums["tube_particles"]
        return {"column_height": column, "bed_height": bed, "capillary_rise": column - bed,
                "tube_mean_vz": sums["tube_vz_sum"] / n_tube if n_tube else float("nan"),
                "tube_particles": int(n_tube), "bed_particles": int(hist_out.sum()),
                "kinetic_energy": sums["kinetic_energy"], "contacts": int(sums["contacts"])}

    def take_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean v_z per (r/r_in)^2 bin since the last call, and the counts; then reset."""
        s, c = self.prof_sum.to_numpy(), self.prof_count.to_numpy()
        self.prof_sum.fill(0.0)
        self.prof_count.fill(0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(c > 0, s / np.maximum(c, 1), np.nan), c

    def profile_state(self) -> dict:
        return {"prof_sum": self.prof_sum.to_numpy(), "prof_count": self.prof_count.to_numpy()}

    def restore_profile(self, st: dict) -> None:
        self.prof_sum.from_numpy(st["prof_sum"])
        self.prof_count.from_numpy(st["prof_count"])


def choose_tracers(x: np.ndarray, geo, count: int, z_lo: float, column_top: float, diameter: float,
                   exclude=()) -> np.ndarray:
    """Ids of ``count`` particles near the tube axis (r < r_in/2) at heights evenly spaced
    from the tube's lower end ``z_lo`` to the column top (bottom, middle and top included),
    none of them in ``exclude``."""
    r = np.hypot(x[:, 0], x[:, 1])
    cand = np.nonzero((r < 0.5 * geo.tube_r_in) & (x[:, 2] > z_lo))[0]
    cand = cand[~np.isin(cand, np.asarray(exclude, dtype=np.int64))]
    if cand.size < count:
        raise ValueError("too few particles inside the tube to choose tracers")
    if not np.isfinite(column_top):  # not known (a checkpoint of an older version): the highest candidate
        column_top = float(x[cand, 2].max()) + diameter
    top = max(column_top - diameter, z_lo + 2 * diameter)
    targets = np.linspace(z_lo + diameter, top, count)
    chosen = []
    for zt in targets:
        order = cand[np.argsort(np.abs(x[cand, 2] - zt) + 1e-9 * r[cand])]
        chosen.append(next(i for i in order if i not in chosen))
    return np.array(chosen, dtype=np.int64)


class TracerSets:
    """Tracer sets chosen at the start of the periods ``output.tracer_periods``, each of
    ``output.tracers`` particles spanning the column at that moment (``choose_tracers``).
    Slots of sets not chosen yet hold id -1 (their records are NaN)."""

    def __init__(self, spec, sched, geo, diameter: float):
        self.geo, self.diameter, self.count = geo, diameter, spec.output.tracers
        self.periods = np.asarray(spec.output.tracer_periods, dtype=np.float64)
        self.samples = np.round(self.periods * sched.samples_per_period).astype(np.int64)
        self.size = self.count * len(self.periods)
        self.ids = np.full(self.size, -1, dtype=np.int64)
        self.z0 = np.full(self.size, np.nan)

    def choose_due(self, k: int, x, z_lo: float, column_top: float) -> bool:
        """Choose every set due at sample ``k``; ``x`` is the positions by id, or a callable
        giving them (called only when a set is due). True when a set was chosen."""
        due = np.nonzero(self.samples == k)[0]
        if due.size == 0:
            return False
        x = x() if callable(x) else x
        for s in due:
            ids = choose_tracers(x, self.geo, self.count, z_lo, column_top, self.diameter,
                                 exclude=self.ids[self.ids >= 0])
            self.ids[s * self.count:(s + 1) * self.count] = ids
            self.z0[s * self.count:(s + 1) * self.count] = x[ids, 2]
        return True

    def static(self) -> dict:
        """The tracers file's per-tracer variables."""
        return {"tracer_id": self.ids, "tracer_z0": self.z0,
                "tracer_set": np.repeat(np.arange(len(self.periods)), self.count),
                "tracer_period": np.repeat(self.periods, self.count)}

    def state(self) -> dict:
        return {"tracer_ids": self.ids, "tracer_z0": self.z0}

    def restore(self, st: dict) -> None:
        self.ids = np.asarray(st["tracer_ids"], dtype=np.int64).copy()
        self.z0 = np.asarray(st["tracer_z0"], dtype=np.float64).copy()


__all__ = ["Observer", "TracerSets", "choose_tracers"]

"""Observables of the capillarity system, reduced on the device (PHYSICS.md §7).

Per sample: z-histograms of the particles inside the tube (r < r_in, above the tube's
lower end) and outside it (r > r_out), kinetic energy, contact count, mean vertical
velocity in the tube, and sums for the radial profile of v_z against (r/r_in)^2 in equal-
area bins spanning the disc that centres can reach, r <= r_in - R. Only these small arrays
move to the host. The reduction is parallel and still bitwise reproducible: counts are
integers (atomics in any order are exact), and the floating-point sums are taken by fixed
blocks of particles, each summed in slot order, then over the blocks in order.

Free-surface height of a region (inside / outside the tube): with n_layer the number of
spheres in one close-packed monolayer of the region's cross-section (packing fraction
0.9069 in 2-D), the surface is the z below which all but n_layer/2 of the region's
particles lie, plus one radius. A few grains thrown up cannot move it.
"""

import math

import numpy as np
import taichi as ti

from .contact_law import vec3
from .domain import min_image

HEX_PACKING_2D = math.pi / (2.0 * math.sqrt(3.0))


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
        self.r2_max = ((geo.tube_r_in - radius) / geo.tube_r_in) ** 2  # reachable (r/r_in)^2
        self.r2_centres = (np.arange(profile_bins) + 0.5) / profile_bins * self.r2_max
        self.hist_in = ti.field(ti.i32, self.nz)
        self.hist_out = ti.field(ti.i32, self.nz)
        self.sums = ti.field(ti.f64, 4)  # kinetic energy, contacts, sum v_z in tube, n in tube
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
        for k in range(4):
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
        for b in range(nblock):  # the rest by blocks of particles, each summed in slot order
            ke, vz = 0.0, 0.0
            for q in range(nbins):
                self.block_profile[b, q] = 0.0
            for i in range(b * size, ti.min((b + 1) * size, st.n)):
                p = x[i]
                vi = v[i]
                ke += 0.5 * mass[i] * vi.norm_sqr() + 0.5 * inertia[i] * w[i].norm_sqr()
                r = ti.sqrt(p[0] * p[0] + p[1] * p[1])
                kz = ti.min(ti.max(ti.cast(ti.floor((p[2] - self.z0) / self.dz), ti.i32), 0), self.nz - 1)
                if r < r_in and p[2] >= tube_lo:
                    ti.atomic_add(self.hist_in[kz], 1)
                    ti.atomic_add(self.tube_count[None], 1)
                    vz += vi[2]
                    m = ti.min(ti.cast(ti.floor((r / r_in) ** 2 / self.r2_max * nbins), ti.i32), nbins - 1)
                    self.block_profile[b, m] += vi[2]
                    ti.atomic_add(self.prof_count[m], 1)
                elif r > r_out:
                    ti.atomic_add(self.hist_out[kz], 1)
            self.block_sums[b] = ti.Vector([ke, vz])
        ti.loop_config(serialize=True)  # the blocks' sums in block order: reproducible bits
        for b in range(nblock):
            self.sums[0] += self.block_sums[b][0]
            self.sums[2] += self.block_sums[b][1]
            for q in range(nbins):
                self.prof_sum[q] += self.block_profile[b, q]
        self.sums[1] = ti.cast(self.contacts[None], ti.f64)
        self.sums[3] = ti.cast(self.tube_count[None], ti.f64)

    def set_tracers(self, ids: np.ndarray) -> None:
        self.tracer_ids = ti.field(ti.i32, len(ids))
        self.tracer_ids.from_numpy(np.asarray(ids, dtype=np.int32))
        self.tracer_xv = ti.Vector.field(6, ti.f64, len(ids))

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
        sums = self.sums.to_numpy()
        column = self.surface(self.hist_in.to_numpy(), self.layer_in)
        bed = self.surface(self.hist_out.to_numpy(), self.layer_out)
        n_tube = sums[3]
        return {"column_height": column, "bed_height": bed, "capillary_rise": column - bed,
                "tube_mean_vz": sums[2] / n_tube if n_tube else float("nan"),
                "tube_particles": int(n_tube), "kinetic_energy": sums[0], "contacts": int(sums[1])}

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


def choose_tracers(x: np.ndarray, geo, count: int, column_top: float, diameter: float) -> np.ndarray:
    """Ids of ``count`` particles near the tube axis (r < r_in/2) at heights evenly spaced
    from the tube's lower end to the column top (bottom, middle and top included)."""
    r = np.hypot(x[:, 0], x[:, 1])
    cand = np.nonzero((r < 0.5 * geo.tube_r_in) & (x[:, 2] > geo.tube_z_lo))[0]
    if cand.size < count:
        raise ValueError("too few particles inside the tube to choose tracers")
    targets = np.linspace(geo.tube_z_lo + diameter, column_top - diameter, count)
    chosen = []
    for zt in targets:
        order = cand[np.argsort(np.abs(x[cand, 2] - zt) + 1e-9 * r[cand])]
        chosen.append(next(i for i in order if i not in chosen))
    return np.array(chosen, dtype=np.int64)


__all__ = ["Observer", "choose_tracers", "vec3"]

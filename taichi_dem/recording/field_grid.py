"""Coarse-grained fields on an azimuthally averaged (r, z) grid, reduced on the device
(docs/MODEL.md §10.3); their names, units and file are the variable table's (variables.py).

The coarse-graining is binning by centre: a particle counts, with its whole volume, in the
cell of its centre. Cells are annuli of equal width in r from the axis to the lateral
boundary (as many as fit with width >= ``output.field_bin_diameters`` d) and of exactly that
height in z, in two frames: the lab (z from the silo's floor) and the tube's (z_tube, the
height above the tube's lower end at the sample's instant; v_z relative to the tube).

Per sample, each cell's particle count and its sums of v_r, v_theta, v_z and |v|^2
(cylindrical components about the tube's axis) are taken on the device as 64-bit
fixed-point integers (unit 2^-40 of m/s or m^2/s^2), so the atomics add exactly, in any order:
for a given state the sums do not depend on the thread count or the order of the atomics.
They stay exact while a cell's sum at one sample is below 2^63 units (|v|^2 summed over the
cell under 8e6 m^2/s^2, far beyond any granular flow; a NaN stops the run before). The sample's sums then fold, cell by
cell, into the period's: counts, the samples at which the cell held a particle, velocity
sums, and the squared velocity fluctuation about the cell's own mean at that sample,
sum |v|^2 - |sum v|^2 / n. At the end of a period:

- packing fraction = (particle samples x particle volume) / (cell volume x samples),
- mean v_r, v_theta, v_z = velocity sum / particle samples (NaN in an empty cell),
- granular temperature = fluctuation sum / (3 x (particle samples - occupied samples))
  [m^2 s^-2]: the unbiased estimate of the fluctuations' variance (n - 1 per sample, as a
  single particle has no fluctuation about its own mean); NaN where no sample held two.

Only the grid moves to the host, once per period.
"""

import math

import numpy as np
import taichi as ti

FRAMES = ("lab", "tube")
QUANTUM = 2.0 ** -40  # fixed-point unit of the per-sample sums (m/s, m^2/s^2)
_N, _VR, _VT, _VZ, _V2 = range(5)  # the per-sample sums
_SUMS = ("vr", "vtheta", "vz", "fluct")  # the period's float sums


@ti.data_oriented
class FieldGrid:
    """The (frame, z, r) grid of one run. ``sample(x, v, n, tube_lo, tube_vz)`` bins one
    state (``x``, ``v``: Taichi vector fields of the first ``n`` particles); ``take()``
    returns the period's fields and starts the next period."""

    def __init__(self, geo, radius: float, bin_diameters: float, highest: float, lowest: float):
        width = bin_diameters * 2.0 * radius
        self.reach = geo.lateral_reach
        self.nr = max(1, int(math.floor(self.reach / width * (1 + 1e-12))))
        self.dr = self.reach / self.nr
        self.dz = width
        self.z0 = (geo.bottom, geo.bottom - (geo.tube_z_lo + highest))  # lowest edge, per frame
        top = (geo.top, geo.top - (geo.tube_z_lo - lowest))
        self.nz = tuple(int(math.ceil((t - z0) / width)) for t, z0 in zip(top, self.z0))
        self.particle_volume = 4.0 / 3.0 * math.pi * radius**3
        nzmax = max(self.nz)
        self.per_sample = ti.field(ti.i64, (2, nzmax, self.nr, 5))
        self.count = ti.field(ti.i64, (2, nzmax, self.nr))
        self.occupied = ti.field(ti.i64, (2, nzmax, self.nr))
        self.sums = ti.field(ti.f64, (2, nzmax, self.nr, len(_SUMS)))
        self.samples = 0

    def coordinates(self) -> dict:
        """Cell centres: r, z (lab) and z_tube (tube frame) [m]."""
        r = (np.arange(self.nr) + 0.5) * self.dr
        z, zt = ((np.arange(n) + 0.5) * self.dz + z0 for n, z0 in zip(self.nz, self.z0))
        return {"r": r, "z": z, "z_tube": zt}

    @ti.func
    def _fixed(self, value):
        return ti.cast(ti.floor(value / QUANTUM + 0.5), ti.i64)

    @ti.kernel
    def _bin(self, x: ti.template(), v: ti.template(), n: ti.i32, tube_lo: ti.f64, tube_vz: ti.f64):
        nr, dr, dz = ti.static(self.nr, self.dr, self.dz)
        for i in range(n):
            p = x[i]
            u = ti.cast(v[i], ti.f64)
            r = ti.sqrt(p[0] * p[0] + p[1] * p[1])
            vr, vt = 0.0, 0.0
            if r > 0.0:
                vr = (p[0] * u[0] + p[1] * u[1]) / r
                vt = (p[0] * u[1] - p[1] * u[0]) / r
            kr = ti.cast(ti.floor(r / dr), ti.i32)
            if kr < nr:  # beyond the lateral reach (the periodic cell's corners): not binned
                for f in ti.static(range(2)):
                    z, vz = p[2], u[2]
                    if ti.static(f == 1):
                        z -= tube_lo
                        vz -= tube_vz
                    kz = ti.cast(ti.floor((z - self.z0[f]) / dz), ti.i32)
                    if kz >= 0 and kz < self.nz[f]:
                        ti.atomic_add(self.per_sample[f, kz, kr, _N], 1)
                        ti.atomic_add(self.per_sample[f, kz, kr, _VR], self._fixed(vr))
                        ti.atomic_add(self.per_sample[f, kz, kr, _VT], self._fixed(vt))
                        ti.atomic_add(self.per_sample[f, kz, kr, _VZ], self._fixed(vz))
                        ti.atomic_add(self.per_sample[f, kz, kr, _V2], self._fixed(vr * vr + vt * vt + vz * vz))

    @ti.kernel
    def _fold(self):
        for f, kz, kr in self.count:
            m = self.per_sample[f, kz, kr, _N]
            if m > 0:
                vr = ti.cast(self.per_sample[f, kz, kr, _VR], ti.f64) * QUANTUM
                vt = ti.cast(self.per_sample[f, kz, kr, _VT], ti.f64) * QUANTUM
                vz = ti.cast(self.per_sample[f, kz, kr, _VZ], ti.f64) * QUANTUM
                v2 = ti.cast(self.per_sample[f, kz, kr, _V2], ti.f64) * QUANTUM
                self.count[f, kz, kr] += m
                self.occupied[f, kz, kr] += 1
                self.sums[f, kz, kr, 0] += vr
                self.sums[f, kz, kr, 1] += vt
                self.sums[f, kz, kr, 2] += vz
                self.sums[f, kz, kr, 3] += v2 - (vr * vr + vt * vt + vz * vz) / ti.cast(m, ti.f64)
                for q in ti.static(range(5)):
                    self.per_sample[f, kz, kr, q] = 0

    def sample(self, x, v, n: int, tube_lo: float, tube_vz: float) -> None:
        """Add one state to the period's sums (tube's lower end at ``tube_lo``, moving at ``tube_vz``)."""
        self._bin(x, v, n, tube_lo, tube_vz)
        self._fold()
        self.samples += 1

    def take(self) -> dict:
        """The period's fields, by frame ("lab", "tube"), each cropped to its own z range:
        particle_samples, occupied_samples, packing_fraction, mean_vr, mean_vtheta, mean_vz,
        granular_temperature (module docstring); then the sums restart."""
        count, occupied, sums = self.count.to_numpy(), self.occupied.to_numpy(), self.sums.to_numpy()
        edges = np.arange(self.nr + 1) * self.dr
        cell = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2) * self.dz
        out = {}
        for f, frame in enumerate(FRAMES):
            c = count[f, :self.nz[f]].astype(np.float64)
            dof = c - occupied[f, :self.nz[f]]
            s = sums[f, :self.nz[f]]
            with np.errstate(invalid="ignore", divide="ignore"):
                mean = s / c[..., None]
                out[frame] = {
                    "particle_samples": count[f, :self.nz[f]],
                    "occupied_samples": occupied[f, :self.nz[f]],
                    "packing_fraction": c * self.particle_volume / (cell * max(self.samples, 1)),
                    "mean_vr": mean[..., 0], "mean_vtheta": mean[..., 1], "mean_vz": mean[..., 2],
                    "granular_temperature": np.where(dof > 0, np.maximum(s[..., 3], 0.0) / (3.0 * dof), np.nan),
                }
        self.restore({"field_count": np.zeros_like(count), "field_occupied": np.zeros_like(count),
                      "field_sums": np.zeros_like(sums), "field_samples": 0})
        return out

    def state(self) -> dict:
        """The period's sums so far (for a checkpoint)."""
        return {"field_count": self.count.to_numpy(), "field_occupied": self.occupied.to_numpy(),
                "field_sums": self.sums.to_numpy(), "field_samples": np.int64(self.samples)}

    def restore(self, st: dict) -> None:
        self.count.from_numpy(np.asarray(st["field_count"], dtype=np.int64))
        self.occupied.from_numpy(np.asarray(st["field_occupied"], dtype=np.int64))
        self.sums.from_numpy(np.asarray(st["field_sums"], dtype=np.float64))
        self.samples = int(st["field_samples"])
        self.per_sample.fill(0)


__all__ = ["FRAMES", "FieldGrid"]

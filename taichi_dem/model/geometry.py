"""Derived sizes of the silo-tube system (docs/MODEL.md §5), in one place (pure Python: the
spec's checks use it as well as the engine)."""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Geometry:
    """Derived sizes of the system [m]."""

    silo_radius: float
    half_width: float  # periodic control: half the side of the square cell (of the silo's area x cell_side²)
    tube_r_in: float
    tube_r_out: float
    tube_z_lo: float
    tube_z_hi: float
    bottom: float
    top: float
    periodic: bool
    cell_side: float = 1.0  # periodic control: the cell's side over that of the square of the silo's area

    @classmethod
    def from_sections(cls, silo, tube, periodic: bool, cell_side: float = 1.0) -> "Geometry":
        r_in = 0.5 * tube.inner_diameter
        return cls(silo_radius=0.5 * silo.diameter,
                   half_width=0.5 * math.sqrt(math.pi / 4.0) * silo.diameter * cell_side,
                   tube_r_in=r_in, tube_r_out=r_in + tube.wall_thickness,
                   tube_z_lo=tube.bottom, tube_z_hi=tube.bottom + tube.length,
                   bottom=silo.bottom, top=silo.bottom + silo.height, periodic=periodic, cell_side=cell_side)

    @classmethod
    def of(cls, spec) -> "Geometry":
        spec.require_system()
        return cls.from_sections(spec.silo, spec.tube, spec.controls.periodic_lateral,
                                 spec.controls.periodic_cell_side)

    @property
    def lateral_reach(self) -> float:
        """Distance from the axis to the lateral boundary (silo wall or half the cell side)."""
        return self.half_width if self.periodic else self.silo_radius

    @property
    def cross_section(self) -> float:
        """Area of the silo's cross-section, or of the periodic cell (cell_side² times it) [m^2]."""
        area = math.pi * self.silo_radius**2
        return area * self.cell_side**2 if self.periodic else area

    def tube_wall_distance(self, p):
        """Signed distance [m] from centres ``p`` (k, 3; NumPy) to the tube's wall at rest: to
        the rectangle [r_in, r_out] x [z_lo, z_hi] in each centre's (r, z) half-plane, < 0
        inside the wall."""
        import numpy as np

        rho = np.hypot(p[:, 0], p[:, 1])
        dr = np.maximum(self.tube_r_in - rho, rho - self.tube_r_out)
        dz = np.maximum(self.tube_z_lo - p[:, 2], p[:, 2] - self.tube_z_hi)
        outside = (dr > 0) | (dz > 0)
        return np.where(outside, np.hypot(np.maximum(dr, 0), np.maximum(dz, 0)), np.maximum(dr, dz))

    def fill_height(self, volume: float, clearance: float = 0.0) -> float:
        """z up to which ``volume`` fills the silo from the floor, around the tube's wall above
        its lower end; with ``clearance`` > 0, the cross-section open to sphere centres that
        keep that distance from the side wall and the tube's wall [m]."""
        c = clearance
        side = (2 * self.half_width) ** 2 if self.periodic else math.pi * (self.silo_radius - c) ** 2
        wall = math.pi * ((self.tube_r_out + c) ** 2 - max(self.tube_r_in - c, 0.0) ** 2)
        below = (self.tube_z_lo - c - self.bottom) * side
        if volume <= below:
            return self.bottom + volume / side
        return self.tube_z_lo - c + (volume - below) / (side - wall)

"""Derived sizes of the silo-tube system (PHYSICS.md §5), in one place (pure Python: the
spec's checks use it as well as the engine)."""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Geometry:
    """Derived sizes of the system [m]."""

    silo_radius: float
    half_width: float  # periodic control: half the side of the square cell of the silo's area
    tube_r_in: float
    tube_r_out: float
    tube_z_lo: float
    tube_z_hi: float
    bottom: float
    top: float
    periodic: bool

    @classmethod
    def from_sections(cls, silo, tube, periodic: bool) -> "Geometry":
        r_in = 0.5 * tube.inner_diameter
        return cls(silo_radius=0.5 * silo.diameter,
                   half_width=0.5 * math.sqrt(math.pi / 4.0) * silo.diameter,
                   tube_r_in=r_in, tube_r_out=r_in + tube.wall_thickness,
                   tube_z_lo=tube.bottom, tube_z_hi=tube.bottom + tube.length,
                   bottom=silo.bottom, top=silo.bottom + silo.height, periodic=periodic)

    @classmethod
    def of(cls, spec) -> "Geometry":
        spec.require_system()
        return cls.from_sections(spec.silo, spec.tube, spec.controls.periodic_lateral)

    @property
    def lateral_reach(self) -> float:
        """Distance from the axis to the lateral boundary (silo wall or half the cell side)."""
        return self.half_width if self.periodic else self.silo_radius

    @property
    def cross_section(self) -> float:
        """Area of the silo's cross-section (the periodic cell has the same area) [m^2]."""
        return math.pi * self.silo_radius**2

    @property
    def tube_wall_area(self) -> float:
        return math.pi * (self.tube_r_out**2 - self.tube_r_in**2)

    def domain(self, diameter: float):
        """The engine's box: the silo (or periodic cell) with a margin of one diameter."""
        from .domain import Domain  # Taichi only when an engine is built

        if self.periodic:
            h = self.half_width
            return Domain((-h, -h, self.bottom - diameter), (h, h, self.top), (True, True, False))
        h = self.silo_radius + diameter
        return Domain((-h, -h, self.bottom - diameter), (h, h, self.top))

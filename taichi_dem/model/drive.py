"""The tube's drive (docs/MODEL.md §5, Eq. 8, and the start options of ``vibration.start``).

One law covers the three starts:

    z(t) = e(t) [a_sin sin(wt) + a_cos (1 - cos wt)],   e(t) = min(1, t / t_ramp)  (1 if no ramp)
    v(t) = e'(t) [a_sin sin(wt) + a_cos (1 - cos wt)] + e(t) w [a_sin cos(wt) + a_cos sin(wt)]

- ``sine`` (Eq. 8): a_sin = A, a_cos = 0, no ramp: the tube leaves its rest position at
  speed A w at t = 0.
- ``rest_lowest``: a_sin = 0, a_cos = A: at rest at its lowest position (z = 0, where it
  stood during filling) at t = 0; the stroke spans 0..2A.
- ``ramp``: a_sin = A, t_ramp = ``ramp_periods`` T: from rest, the amplitude grows linearly
  to A.

Pure Python: the spec's checks and the host use it; walls.py evaluates the same law on the
device from the same numbers and the host's phase (``phase``: sin wt, cos wt), so the
recorded tube position and the one the contacts see are the same to the bit.
"""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Drive:
    a_sin: float = 0.0  # [m]
    a_cos: float = 0.0  # [m]
    omega: float = 0.0  # [rad/s]
    t_ramp: float = 0.0  # [s]; 0: no ramp

    @classmethod
    def of(cls, vib) -> "Drive":
        omega = 2.0 * math.pi * vib.frequency
        if vib.start == "rest_lowest":
            return cls(a_cos=vib.amplitude, omega=omega)
        t_ramp = vib.ramp_periods / vib.frequency if vib.start == "ramp" else 0.0
        return cls(a_sin=vib.amplitude, omega=omega, t_ramp=t_ramp)

    def _envelope(self, t: float) -> tuple[float, float]:
        if self.t_ramp > 0.0 and t < self.t_ramp:
            return t / self.t_ramp, 1.0 / self.t_ramp
        return 1.0, 0.0

    def phase(self, t: float) -> tuple[float, float]:
        """(sin wt, cos wt): the device's wall motion takes these from the host."""
        wt = self.omega * t
        return math.sin(wt), math.cos(wt)

    def offset(self, t: float) -> float:
        """z displacement of the tube from its filling position at time t [m]."""
        e, _ = self._envelope(t)
        s, c = self.phase(t)
        return e * (self.a_sin * s + self.a_cos * (1.0 - c))

    def velocity(self, t: float) -> float:
        """dz/dt of the tube at time t [m/s]."""
        e, de = self._envelope(t)
        s, c = self.phase(t)
        shape = self.a_sin * s + self.a_cos * (1.0 - c)
        return de * shape + e * self.omega * (self.a_sin * c + self.a_cos * s)

    @property
    def highest(self) -> float:
        """Largest displacement of the tube above its filling position [m]."""
        return self.a_sin + 2.0 * self.a_cos

    @property
    def lowest(self) -> float:
        """Largest displacement below the filling position (a positive number) [m]."""
        return self.a_sin

    @property
    def peak_speed(self) -> float:
        """Largest tube speed once the amplitude is reached, A w [m/s]."""
        return (self.a_sin + self.a_cos) * self.omega

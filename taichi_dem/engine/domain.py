"""The simulation box: bounds, and periodic axes with the minimum-image convention."""

from dataclasses import dataclass

import numpy as np
import taichi as ti


@dataclass(frozen=True)
class Domain:
    """Axis-aligned box [lo, hi]; ``periodic`` flags the axes that wrap (x, y, z)."""

    lo: tuple
    hi: tuple
    periodic: tuple = (False, False, False)

    @property
    def period(self) -> tuple:
        """Box length along each periodic axis, 0 along the others."""
        return tuple(float(hi - lo) if p else 0.0 for lo, hi, p in zip(self.lo, self.hi, self.periodic))

    def wrap(self, x: np.ndarray) -> np.ndarray:
        x = np.array(x, dtype=np.float64)
        for k, length in enumerate(self.period):
            if length:
                x[:, k] = self.lo[k] + np.mod(x[:, k] - self.lo[k], length)
        return x


@ti.func
def min_image(d, period: ti.template()):
    """The separation ``d`` reduced to the nearest periodic image (compile-time periods)."""
    for k in ti.static(range(3)):
        if ti.static(period[k] > 0.0):
            d[k] -= period[k] * ti.round(d[k] / period[k])
    return d


@ti.func
def wrap_position(x, lo: ti.template(), period: ti.template()):
    for k in ti.static(range(3)):
        if ti.static(period[k] > 0.0):
            x[k] = lo[k] + (x[k] - lo[k]) - period[k] * ti.floor((x[k] - lo[k]) / period[k])
    return x

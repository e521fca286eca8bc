"""The engine of a spec's silo-tube system (docs/MODEL.md §5): its box, its walls
(taichi_dem/experiment/silo.py) and its contact law; the switch of the tube's drive at the
start of the vibration.
"""

from ..engine.contact_law import ContactLaw
from ..engine.core import Engine
from ..engine.domain import Domain
from ..model.constants import Constants, derive
from ..model.geometry import Geometry
from ..model.spec import RunSpec
from ..recording import layout
from .silo import wall_outlines, walls  # noqa: F401  (wall_outlines: for the callers of system)


def domain(geo: Geometry, diameter: float) -> Domain:
    """The engine's box: the silo (or periodic cell) with a margin of one diameter."""
    if geo.periodic:
        h = geo.half_width
        return Domain((-h, -h, geo.bottom - diameter), (h, h, geo.top), (True, True, False))
    h = geo.silo_radius + diameter
    return Domain((-h, -h, geo.bottom - diameter), (h, h, geo.top))


def build_engine(spec: RunSpec, n: int | None = None, vibrating: bool = True,
                 consts: Constants | None = None) -> Engine:
    """An engine for ``n`` particles (default: the spec's count) in the spec's system."""
    consts = consts or derive(spec)
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    return Engine(consts, n or spec.particles.count, domain(geo, d), walls(spec, consts, geo, vibrating),
                  skin=spec.numerics.skin_fraction * d, capacity=spec.numerics.contact_capacity,
                  law=ContactLaw.of(spec), precision=spec.numerics.precision)


def checkpoint_layout(spec: RunSpec) -> dict:
    """The layout that a checkpoint of a run of ``spec`` records (recording/layout.py): the
    engine's per-particle record, its contact law's history with the system's walls, and the
    variable table of the files the run writes."""
    return layout.current(spec, [type(w).__name__ for w in walls(spec, derive(spec), Geometry.of(spec), True)])


def set_vibration(engine: Engine, spec: RunSpec, consts: Constants, on: bool) -> None:
    """Switch the tube's motion (and the silo's friction control) for the run proper."""
    for k, wall in enumerate(walls(spec, consts, Geometry.of(spec), on)):
        engine.set_wall(k, wall)

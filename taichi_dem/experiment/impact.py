"""Single impacts through the engine's own kernels: two spheres head-on/oblique, or one
sphere against a plane wall (the calibration behind ``python -m taichi_dem.collide``).

Geometry: the impact normal is z. Wall: the plane z = 0, the sphere touching it at t = 0
with velocity (vt, 0, -vn) and spin (0, omega, 0) (omega R = vt is rolling). Two spheres:
touching at the origin at t = 0, the upper one moving (vt/2, 0, -vn/2), the lower one the
opposite, both spinning (0, omega, 0). Gravity is off. Reported: restitution -v_n'/v_n,
contact time and maximum overlap (both interpolated between steps: linear at the
separation crossing, parabolic at the peak), vt_out and omega_out (wall: the sphere's
tangential velocity and spin; two spheres: the relative tangential velocity of the centres
and the upper sphere's spin), and max_friction_ratio = max over steps of |F_t| / (mu_s |F_n|).
"""

import numpy as np

from ..engine.contact_law import ContactLaw
from ..engine.core import Engine
from ..engine.walls import PlaneWall
from ..model.constants import Constants, derive
from ..model.spec import RunSpec

_ENGINES: dict = {}


def _engine(partner: str, spec: RunSpec, consts: Constants) -> Engine:
    r = consts.radius
    key = (partner, r, spec.numerics.contact_capacity, spec.numerics.precision,
           tuple(spec.contact.model_dump().items()))
    if key not in _ENGINES:
        n = 2 if partner == "particle" else 1
        walls = [PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), consts.mu_s_pw, consts.mu_r_pw)] \
            if partner == "wall" else []
        _ENGINES[key] = Engine(consts, n, ([-200 * r] * 2 + [-10 * r], [200 * r] * 2 + [10 * r]),
                               walls, skin=spec.numerics.skin_fraction * 2 * r,
                               capacity=spec.numerics.contact_capacity, law=ContactLaw.of(spec),
                               precision=spec.numerics.precision)
    eng = _ENGINES[key]
    eng.set_constants(consts)
    if partner == "wall":
        eng.set_wall(0, PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), consts.mu_s_pw, consts.mu_r_pw))
    return eng


def collide(spec: RunSpec, partner: str, vn: float, vt: float = 0.0, omega: float = 0.0,
            max_collision_times: float = 50.0) -> dict:
    """Run one impact and return its measured quantities (see the module docstring)."""
    if partner not in ("particle", "wall"):
        raise ValueError(f"partner must be 'particle' or 'wall', not {partner!r}")
    if not vn > 0:
        raise ValueError(f"vn must be positive, got {vn}")
    consts = derive(spec.model_copy(update={"gravity": 0.0}))
    r = consts.radius
    eng = _engine(partner, spec, consts)
    if partner == "wall":
        x = np.array([[0.0, 0.0, r]])
        v = np.array([[vt, 0.0, -vn]])
        w = np.array([[0.0, omega, 0.0]])
        mu_s = consts.mu_s_pw
    else:
        x = np.array([[0.0, 0.0, r], [0.0, 0.0, -r]])
        v = np.array([[0.5 * vt, 0.0, -0.5 * vn], [-0.5 * vt, 0.0, 0.5 * vn]])
        w = np.array([[0.0, omega, 0.0], [0.0, omega, 0.0]])
        mu_s = consts.mu_s_pp
    eng.set_state(x, v, w, consts=consts)

    def overlap(xs):
        return r - xs[0, 2] if partner == "wall" else 2 * r - np.linalg.norm(xs[0] - xs[1])

    deltas = [0.0]
    ratio = 0.0
    t_limit = max_collision_times * consts.t_col * max(1.0, vn ** -0.2)
    while True:
        eng.step(1)
        xs = eng.state.x.to_numpy()
        d = overlap(xs)
        deltas.append(d)
        if d > 0:
            f = eng.state.f.to_numpy()[0]
            en = np.array([0.0, 0.0, 1.0]) if partner == "wall" else (xs[0] - xs[1]) / np.linalg.norm(xs[0] - xs[1])
            fn = abs(f @ en)
            ft = np.linalg.norm(f - (f @ en) * en)
            if ft > 0:
                ratio = max(ratio, np.inf if fn == 0 or mu_s == 0 else ft / (mu_s * fn))
        if d <= 0 and len(deltas) > 2:
            break
        if eng.time > t_limit:
            raise RuntimeError(f"the contact did not end within {t_limit:.3g} s")
    eng.step(2)  # free flight: velocities are final
    dt = eng.dt
    k = len(deltas) - 2  # last step in contact
    contact_time = dt * (k + deltas[k] / (deltas[k] - deltas[k + 1]))
    p = int(np.argmax(deltas))
    y0, y1, y2 = deltas[p - 1], deltas[p], deltas[p + 1]
    curv = y0 - 2 * y1 + y2
    max_overlap = y1 - 0.125 * (y2 - y0) ** 2 / curv if curv < 0 else y1
    st = eng.state.get()
    vel, spin = st["v"], st["w"]
    if partner == "wall":
        vn_out, vt_out = vel[0, 2], vel[0, 0]
    else:
        vn_out, vt_out = vel[0, 2] - vel[1, 2], vel[0, 0] - vel[1, 0]
    return {
        "partner": partner,
        "vn": vn,
        "vt": vt,
        "omega": omega,
        "restitution": float(vn_out / vn),
        "contact_time": float(contact_time),
        "max_overlap": float(max_overlap),
        "vt_out": float(vt_out),
        "omega_out": float(spin[0, 1]),
        "max_friction_ratio": float(ratio),
        "steps_in_contact": k,
        "dt": dt,
    }

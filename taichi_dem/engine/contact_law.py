"""The contact law (docs/MODEL.md §2): the four sub-models of contact_models.py put together
into the one Taichi function that every contact, particle or wall, calls.

The callers (forces.py) describe a contact by one record (``record_type``), the law runs the
sub-models on it in the order normal, damping, tangential, rolling, each reading the record
and writing its result into it, and returns the forces and the updated history.

The law's per-contact history is the sub-models' histories side by side, in that order (the
kinds that keep none take no room), an opaque vector of ``history_width`` components whose
signs under a swap of the partners are ``history_signs``.

The law computes in its type ``real`` (``numerics.precision``: float64, or float32 when
mixed), the type of its parameters, its record, its results and its stored history; the
callers give it the contact's geometry, computed in float64, rounded once to ``real``.
"""

import taichi as ti

from .contact_models import KINDS, MODELS
from .types import real as precision_type
from .types import vector


def history_layout(normal="hertz", damping="viscoelastic", tangential="history",
                   rolling="constant_torque") -> dict:
    """The per-contact history of the law of these sub-models, without building it (no Taichi
    fields): ``parts``, each sub-model that keeps a history -> [its name, its width], in the
    history's order, and ``width``, theirs together. A checkpoint records it
    (recording/layout.py)."""
    names = dict(normal=normal, damping=damping, tangential=tangential, rolling=rolling)
    parts = {kind: [names[kind], len(MODELS[kind][names[kind]].history)] for kind in KINDS
             if names[kind] in MODELS[kind] and MODELS[kind][names[kind]].history}  # as ContactLaw's
    return {"parts": parts, "width": sum(width for _, width in parts.values())}


def record_type(real):
    """The contact record that every sub-model reads (docs/MODEL.md §2), in the law's type.

    Set by the caller: ``en`` (unit normal from i to its partner), ``delta`` (overlap [m]),
    ``vc`` (the partner's surface velocity relative to i's at the contact point [m/s]),
    ``w_rel`` (ω_i − ω_j [1/s]), ``r_i``, ``r_j`` (radii [m]; r_j = 0 for a wall), ``r_eff``,
    ``m_eff``, ``i_eff`` (effective radius [m], mass [kg] and moment of inertia [kg m²] of
    the pair; a wall: i's own), ``mu_s``, ``mu_r`` (sliding and rolling friction), ``dt`` [s]
    and ``inv_dt`` (1/dt, or 0 where dt = 0: a force evaluation without a step).
    Set by the law: ``delta_dot`` (dδ/dt = −vc·en [m/s]) and ``fn`` (|F^n| = max(0, F^el + F^d)
    [N]). Set by the sub-models (contact_models.py): ``fn_elastic``, ``k_n``,
    ``contact_radius``, ``fn_damping``, ``ft``, ``mr``.
    """
    vec = vector(3, real)
    return ti.types.struct(
        en=vec, delta=real, vc=vec, w_rel=vec, r_i=real, r_j=real, r_eff=real, m_eff=real,
        i_eff=real, mu_s=real, mu_r=real, dt=real, inv_dt=real,
        delta_dot=real, fn=real,
        fn_elastic=real, k_n=real, contact_radius=real, fn_damping=real, ft=vec, mr=vec)


@ti.data_oriented
class ContactLaw:
    """The law of a spec's ``contact`` section (sub-model names), with its parameter struct."""

    def __init__(self, normal="hertz", damping="viscoelastic", tangential="history",
                 rolling="constant_torque", real=ti.f64):
        names = dict(normal=normal, damping=damping, tangential=tangential, rolling=rolling)
        for kind in KINDS:
            if names[kind] not in MODELS[kind]:
                raise ValueError(f"contact.{kind}: unknown sub-model {names[kind]!r} "
                                 f"(known: {', '.join(MODELS[kind])})")
        self.names = names
        self.models = tuple(MODELS[k][names[k]](real) for k in KINDS)
        self.coefficients = {}
        for model in self.models:
            self.coefficients.update(model.coefficients)
        self.widths = tuple(len(model.history) for model in self.models)  # of each one's history
        self.starts = tuple(sum(self.widths[:k]) for k in range(len(KINDS)))  # and where it starts
        self.history_signs = tuple(sign for model in self.models for sign in model.history)
        self.history_width = len(self.history_signs)
        self.real = real  # the law's arithmetic and history type (numerics.precision)
        self.vec = vector(3, real)
        self.record = record_type(real)
        self.history_type = vector(self.history_width, real)
        self.params = ti.types.struct(**{name: real for name in self.coefficients}).field(shape=())

    @classmethod
    def of(cls, spec) -> "ContactLaw":
        c = spec.contact
        return cls(c.normal, c.damping, c.tangential, c.rolling, precision_type(spec.numerics.precision))

    def set_constants(self, consts) -> None:
        """The coefficients from a ``Constants`` (constants.py derives every one)."""
        self.params[None] = {name: getattr(consts, attr) for name, attr in self.coefficients.items()}

    @ti.func
    def _part(self, h, start: ti.template(), width: ti.template()):
        """Components start … start + width − 1 of h; a zero 1-vector where width = 0."""
        if ti.static(width == 0):
            return ti.Vector([0.0], dt=self.real)
        else:
            return ti.Vector([h[start + c] for c in ti.static(range(width))], dt=self.real)

    @ti.func
    def force(self, c: ti.template(), hist):
        """Forces of one contact with overlap c.delta > 0 (docs/MODEL.md §2, Eqs. 3–6): the
        sub-models run on the record ``c`` (``record_type``, filled by the caller) with their
        parts of the history ``hist``. Returns (F^n on i, F^t on i, M^r on i, updated history).
        The torque of F^t about i's centre is the caller's (lever arm R_i en)."""
        p = self.params[None]
        c.delta_dot = -c.vc.dot(c.en)
        normal, damping, tangential, rolling = ti.static(self.models)
        n0, d0, t0, r0 = ti.static(self.starts)
        nw, dw, tw, rw = ti.static(self.widths)
        h_n = normal.apply(p, c, self._part(hist, n0, nw))
        h_d = damping.apply(p, c, self._part(hist, d0, dw))
        c.fn = ti.max(0, c.fn_elastic + c.fn_damping)  # never attractive
        h_t = tangential.apply(p, c, self._part(hist, t0, tw))
        h_r = rolling.apply(p, c, self._part(hist, r0, rw))
        new = ti.Vector([h_n[k] for k in ti.static(range(nw))] + [h_d[k] for k in ti.static(range(dw))]
                        + [h_t[k] for k in ti.static(range(tw))] + [h_r[k] for k in ti.static(range(rw))],
                        dt=self.real)
        return -c.fn * c.en, c.ft, c.mr, new

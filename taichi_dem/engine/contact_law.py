"""The contact law (docs/MODEL.md §2): the four sub-models of contact_models.py put together
into the one Taichi function that every contact, particle or wall, calls.

The law's per-contact history is the sub-models' histories side by side (tangential first,
then rolling), an opaque vector of ``history_width`` components whose signs under a swap of
the partners are ``history_signs``.

The law computes in its type ``real`` (``numerics.precision``: float64, or float32 when
mixed), the type of its parameters, arguments, results and stored history; the callers
(forces.py) give it the contact's geometry, computed in float64, rounded once to ``real``.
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
    parts = {kind: [names[kind], len(MODELS[kind][names[kind]].history)] for kind in ("tangential", "rolling")
             if names[kind] in MODELS[kind] and MODELS[kind][names[kind]].history}  # as ContactLaw's
    return {"parts": parts, "width": sum(width for _, width in parts.values())}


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
        self.normal, self.damping, self.tangential, self.rolling = (MODELS[k][names[k]](real) for k in KINDS)
        self.coefficients = {}
        for model in (self.normal, self.damping, self.tangential, self.rolling):
            self.coefficients.update(model.coefficients)
        self.tangential_width = len(self.tangential.history)
        self.rolling_width = len(self.rolling.history)
        self.history_signs = tuple(self.tangential.history) + tuple(self.rolling.history)
        self.history_width = len(self.history_signs)
        self.real = real  # the law's arithmetic and history type (numerics.precision)
        self.vec = vector(3, real)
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
        return ti.Vector([h[start + c] for c in ti.static(range(width))], dt=self.real)

    @ti.func
    def force(self, en, delta, vc, w_rel, r_eff, m_eff, i_eff, hist, mu_s, mu_r, dt, inv_dt):
        """Forces of one contact with overlap delta > 0 (docs/MODEL.md §2, Eqs. 3–6), every
        argument in the law's type ``real``.

        ``m_eff`` and ``i_eff`` are the effective mass and moment of inertia of the pair
        (m_i m_j/(m_i + m_j), I_i I_j/(I_i + I_j); a wall: m_i, I_i).
        ``inv_dt`` is 1/dt, or 0 where dt = 0 (a force evaluation without a step).
        Returns (F^n on i, F^t on i, M^r on i, updated history). The torque of F^t about
        i's centre is the caller's (lever arm R_i en).
        """
        p = self.params[None]
        fn_elastic, k_n, root = self.normal.force(p, delta, r_eff)
        delta_dot = -vc.dot(en)
        fn = ti.max(0, fn_elastic + self.damping.force(p, k_n, delta_dot, m_eff))  # never attractive
        tw, rw = ti.static(self.tangential_width, self.rolling_width)
        if ti.static(rw == 0):
            ft, xi = self.tangential.force(p, en, vc, root, fn, mu_s, hist, dt)
            mr, _ = self.rolling.torque(p, en, w_rel, fn_elastic, k_n, r_eff, i_eff, mu_r, hist, dt, inv_dt)
            return -fn * en, ft, mr, xi
        else:
            ft, xi = self.tangential.force(p, en, vc, root, fn, mu_s, self._part(hist, 0, tw), dt)
            mr, roll = self.rolling.torque(p, en, w_rel, fn_elastic, k_n, r_eff, i_eff, mu_r,
                                           self._part(hist, tw, rw), dt, inv_dt)
            new = ti.Vector([xi[c] for c in ti.static(range(tw))] + [roll[c] for c in ti.static(range(rw))],
                            dt=self.real)
            return -fn * en, ft, mr, new

"""What a pair function reads: its argument names, resolved once per force and pair group.

Both engines bind a pair function (:meth:`PairForce.pair
<sphlab.forces.base.PairForce.pair>`, a density model's ``pair``, a
``dt_pair``) to a :class:`Term`: which per-particle quantities of ``i`` and
``j`` it reads, which pair quantities, and the values of its parameters.
The NumPy engine then gathers arrays by these names; the numba engine writes
the same names into its generated loop.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..forces.base import DIRECTIONS, pair_arguments

#: pair quantities a pair function may read, with their units
PAIR_QUANTITIES = {
    "r": "m", "r2": "m^2", "W": "m^-d", "dWdr": "m^-(d+1)", "F": "m^-(d+2)",
    "vx": "m^2/s", "vn": "m/s", "xn": "m", "h": "m",
    "dx0": "m", "dx1": "m", "dx2": "m",
}
#: the components of x_ij among the pair quantities (0 beyond the particles' dimension)
SEPARATION = ("dx0", "dx1", "dx2")
#: per-particle quantities every scene has (besides scalar particle fields); v0..v2 are the velocity's
#: components (0 beyond the particles' dimension)
PARTICLE_QUANTITIES = ("m", "rho", "p", "c", "id", "v0", "v1", "v2")
#: pair quantities symmetric in i <-> j (a scalar sum over fluid–fluid pairs may read only these)
SYMMETRIC = ("r", "r2", "W", "dWdr", "F", "vx", "h")


@dataclass
class Term:
    """A pair function bound to its owner for one pair group.

    Attributes
    ----------
    owner : object
        The force or density model the function belongs to.
    fn : callable
        The elementwise pair function.
    args : tuple of str
        Its argument names, in order.
    kind : {"acc", "sum", "sum_j", "min", "sum_max"}
        ``"acc"``: returns coefficients of :attr:`along` (an acceleration);
        ``"sum"``: a scalar summed per particle (both particles of a
        fluid–fluid pair, ``j`` with ``i`` and ``j`` swapped); ``"sum_j"``:
        a scalar summed onto ``j`` only (the solid of a fluid–solid pair: a
        boundary's extrapolation); ``"min"`` and ``"sum_max"``: a time-step
        reduction.
    along : tuple of str
        Directions of an ``"acc"`` term.
    radius : float
        Pairs with ``r >= radius`` (m) are skipped.
    params : dict
        Parameter name → value (floats).
    ghost : bool
        Read ``v_j`` from the ``u_wall`` field (fluid–solid pairs of a viscous term).
    reaction : bool
        Give ``j`` the reaction (fluid–fluid pairs of an ``"acc"`` term) or the swapped sum (``"sum"``).
    derived : dict
        The owner's per-particle quantities the function reads (``particle_terms``): name →
        ``(function, arguments)``, each argument ``("q", quantity)`` or ``("v", number)``.
    """

    owner: object
    fn: object
    args: tuple
    kind: str
    group: str
    radius: float
    along: tuple = ()
    params: dict = field(default_factory=dict)
    ghost: bool = False
    reaction: bool = False
    derived: dict = field(default_factory=dict)

    def refresh(self) -> None:
        """Read the parameters' values from the owner again (at every evaluation: an edit between steps counts)."""
        for a in self.params:
            self.params[a] = float(_parameter(self.owner, a, self.group))

    @property
    def particle_args(self) -> list[tuple[str, str, str]]:
        """``(argument, quantity, side)`` of every per-particle argument (side ``"i"`` or ``"j"``)."""
        out = []
        for a in self.args:
            if a not in self.params and a not in PAIR_QUANTITIES:
                out.append((a, a[:-2], a[-1]))
        return out

    @property
    def pair_args(self) -> list[str]:
        return [a for a in self.args if a in PAIR_QUANTITIES]

    @property
    def sum_key(self) -> tuple:
        """Where the engines put the per-particle result of a ``"sum"``/``"sum_j"`` term (:func:`sum_key`)."""
        return sum_key(self.owner, self.fn)

    @property
    def label(self) -> str:
        return f"{type(self.owner).__name__}.{self.fn.__name__}[{self.group}]"


def sum_key(owner, fn) -> tuple:
    """The key of ``owner``'s pair function ``fn`` in the per-particle sums an engine returns: ``(owner, name)``."""
    return (owner, fn.__name__)


def _parameter(owner, name: str, group: str):
    getter = getattr(owner, "parameters", None)
    if getter is not None:
        table = getter(group)
        if name in table:
            return table[name]
    return getattr(owner, name, None)


def bind(owner, fn, kind: str, group: str, radius: float, particles, along: tuple = (),
         ghost: bool = False) -> Term:
    """Resolve the argument names of ``fn`` (see :mod:`sphlab.forces.base`) into a :class:`Term`.

    Raises
    ------
    ParameterError
        An argument is neither a particle quantity, a pair quantity nor a
        numeric parameter of ``owner``; or a direction is unknown.
    """
    args = pair_arguments(fn)
    fields = {k for k, a in particles.fields.items() if a.ndim == 1}
    params = {}
    derived = {}
    name = f"{type(owner).__name__}.{fn.__name__}"
    own = getattr(owner, "particle_terms", None) or {}
    for a in args:
        if a in PAIR_QUANTITIES:
            if a in ("vn", "xn") and "normal" not in particles.fields:
                raise ParameterError(f"{name} reads {a!r}, which needs a 'normal' field on the particles "
                                     "(see sphlab.particles.wall_layers)")
            continue
        if len(a) > 2 and a[-2:] in ("_i", "_j") and a[:-2] in own:
            if a[:-2] not in derived:
                derived[a[:-2]] = _particle_term(owner, a[:-2], own[a[:-2]], group, fields)
            continue
        if len(a) > 2 and a[-2:] in ("_i", "_j") and (a[:-2] in PARTICLE_QUANTITIES or a[:-2] in fields):
            continue
        v = _parameter(owner, a, group)
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            valid = ", ".join([f"{q}_i/{q}_j" for q in PARTICLE_QUANTITIES] + sorted(PAIR_QUANTITIES))
            raise ParameterError(f"{name} reads {a!r}, which is neither a particle quantity nor a pair quantity "
                                 f"({valid}, or a scalar particle field + _i/_j) nor a numeric attribute of the "
                                 f"{type(owner).__name__}")
        params[a] = float(v)
    for d in along:
        if d not in DIRECTIONS:
            raise ParameterError(f"{name}: unknown direction {d!r} in along; valid: {', '.join(DIRECTIONS)}")
    if "n" in along and "normal" not in particles.fields:
        raise ParameterError(f"{name} returns a coefficient of n_j, which needs a 'normal' field on the particles")
    if kind == "sum_j" and group != "fs":
        raise ParameterError(f"{name}: a sum onto j (kind 'sum_j') is for fluid–solid pairs (group 'fs'), "
                             f"not {group!r}")
    reaction = group == "ff" and kind in ("acc", "sum")
    if kind == "sum" and reaction:
        asym = [a for a in args if a in PAIR_QUANTITIES and a not in SYMMETRIC]
        if asym:
            raise ParameterError(f"{name}: a scalar pair sum over fluid–fluid pairs may read only the symmetric "
                                 f"pair quantities {', '.join(SYMMETRIC)}, not {', '.join(asym)}")
    if not radius > 0:       # inf: every pair of the group
        raise ParameterError(f"{name}: the pair radius must be a positive length (m), got {radius!r}")
    return Term(owner, fn, args, kind, group, float(radius), tuple(along), params, bool(ghost), reaction, derived)


def _particle_term(owner, q: str, fn, group: str, fields) -> tuple:
    """``(fn, arguments)`` of the per-particle quantity ``q`` of ``owner.particle_terms`` (see :class:`Term`)."""
    spec = []
    for a in pair_arguments(fn):
        if a in PARTICLE_QUANTITIES or a in fields:
            spec.append(("q", a))
            continue
        v = _parameter(owner, a, group)
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{type(owner).__name__}.particle_terms[{q!r}] reads {a!r}, which is neither a "
                                 f"particle quantity ({', '.join(PARTICLE_QUANTITIES)}, or a scalar particle "
                                 f"field) nor a numeric attribute of the {type(owner).__name__}")
        spec.append(("v", float(v)))
    return fn, tuple(spec)


def particle_quantity(ctx, q: str):
    """The per-particle array of quantity ``q`` (one of :data:`PARTICLE_QUANTITIES` or a scalar particle field)."""
    P = ctx.particles
    if q == "c":
        return ctx.c
    if q == "id":
        return np.arange(P.n, dtype=float)
    if q in ("v0", "v1", "v2"):
        k = int(q[1])
        return P.v[:, k] if k < P.dim else np.zeros(P.n)
    if q in ("m", "rho", "p"):
        return getattr(P, q)
    return P.fields[q]


def particle_values(term: Term, q: str, ctx) -> np.ndarray:
    """Per-particle values of ``q`` for ``term``: a quantity, or one of its owner's ``particle_terms``."""
    if q not in term.derived:
        return particle_quantity(ctx, q)
    fn, spec = term.derived[q]
    out = fn(*[particle_quantity(ctx, v) if k == "q" else v for k, v in spec])
    return np.broadcast_to(np.asarray(out, dtype=float), (ctx.particles.n,))


def swap(arg: str) -> str:
    """The argument that reads the other particle (``rho_i`` ↔ ``rho_j``); pair quantities are unchanged."""
    if arg.endswith("_i"):
        return arg[:-2] + "_j"
    if arg.endswith("_j"):
        return arg[:-2] + "_i"
    return arg


def boundary_terms(boundary, kernel, particles) -> list[Term]:
    """The :class:`Term` objects of a :class:`~sphlab.boundaries.Boundary`'s pair sums over the fluid–solid pairs
    (each summed onto the solid ``j``, inside the kernel's support).

    Raises
    ------
    ParameterError
        The boundary declares pair sums but not the ``"fs"`` group.
    """
    fns = tuple(boundary.pair_sums(particles))
    if fns and "fs" not in boundary.groups:
        raise ParameterError(f"{type(boundary).__name__} declares pair sums, which are over the fluid–solid pairs: "
                             "its groups must include 'fs'")
    return [bind(boundary, fn, "sum_j", "fs", kernel.support, particles) for fn in fns]


def force_terms(force, group: str, kernel, particles) -> list[Term]:
    """The :class:`Term` objects of one :class:`~sphlab.forces.base.PairForce` over ``group``."""
    radius = force.cutoff(kernel)
    ghost = bool(force.ghost_velocity) and group == "fs" and "u_wall" in particles.fields
    out = [bind(force, force.pair, "acc", group, radius, particles, tuple(force.along), ghost)]
    if force.dt_reduce is not None:
        out.append(bind(force, force.dt_pair, force.dt_reduce.value, group, radius, particles, (), ghost))
    return out

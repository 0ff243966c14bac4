"""The NumPy engine: pair functions evaluated on arrays of pairs, summed with a segment sum.

This is the path to read (and to step through in a debugger). For one pair
group it takes the pairs ``(i, j)`` inside the group's cut-off with their
separations ``x_ij`` (from :meth:`NeighbourSearch.geometry
<sphlab.neighbours.NeighbourSearch.geometry>`), and for each term:

1. keeps the pairs inside the term's radius (coincident pairs never count),
2. gathers what the pair function's argument names ask for (``rho_i`` is
   ``rho[i]``, ``W`` the kernel at ``r``, ``vx`` is ``v_ij·x_ij`` …),
3. calls the pair function once on those arrays, and
4. sums the result onto the particles with :func:`segment_sum` — the
   acceleration ``a_ij = A x_ij + B v_ij + C n_j`` onto ``i``, and over
   fluid–fluid pairs the reaction ``−(m_i/m_j) a_ij`` onto ``j``.

Only elementwise operations, gathers and :func:`segment_sum` are used, so the
same code can run on another array namespace; the NumPy-specific calls
(``np.add.reduceat``, ``np.bincount``) are inside :func:`segment_sum`, and
:func:`columns` is a faster form of ``xp.take(a, idx, axis=0)``.
"""
from __future__ import annotations

import numpy as np

from .terms import Term, force_terms, particle_quantity, particle_values, swap


def columns(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``a[idx]`` of an (n, d) array, gathered one contiguous column at a time (a row gather is several times slower)."""
    out = np.empty((a.shape[1], idx.size), dtype=a.dtype)      # column-major: each component contiguous
    for k in range(a.shape[1]):
        np.take(np.ascontiguousarray(a[:, k]), idx, out=out[k])
    return out.T


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of two (n, d) arrays, one component at a time."""
    out = a[:, 0] * b[:, 0]
    for k in range(1, a.shape[1]):
        out += a[:, k] * b[:, k]
    return out


def segment_sum(idx: np.ndarray, values, n: int, runs: tuple | None = None) -> np.ndarray:
    """``out[k] = Σ values[p]`` over the pairs ``p`` with ``idx[p] == k``, for ``k < n``.

    ``runs = (starts, rows)``: ``idx`` is sorted, its runs of equal values
    begin at ``starts`` and hold ``rows`` (the pairs' ``i``): then each run is
    one contiguous sum (``np.add.reduceat``, several times faster than
    ``np.bincount``, whose updates of one bin wait on each other).
    """
    values = np.broadcast_to(np.asarray(values, dtype=float), idx.shape)
    if runs is not None and idx.size:
        out = np.zeros(n)
        out[runs[1]] = np.add.reduceat(values, runs[0])
        return out
    return np.bincount(idx, weights=values, minlength=n)


class PairView:
    """The pairs of one group inside one radius, and every quantity a pair function may read (on first use)."""

    def __init__(self, ctx, pg, radius: float) -> None:
        r2 = np.asarray(pg.r2)
        keep = (r2 < radius * radius) & (r2 > 0.0)
        self.ctx = ctx
        self.i, self.j, self.dx, self.r2 = np.asarray(pg.i), np.asarray(pg.j), np.asarray(pg.dx), r2
        if not keep.all():                     # the common case keeps every pair: no copies then
            self.i, self.j, self.dx, self.r2 = self.i[keep], self.j[keep], self.dx[keep], r2[keep]
        self._cache: dict = {}
        # what depends on the positions only (r, W, F …) is kept on the pair group for the other evaluations
        # at the same positions (the density kick, then the forces, then the next step's density rate)
        self._geometry = pg.__dict__.setdefault("_view_geometry", {}).setdefault(radius, {})

    def __len__(self) -> int:
        return self.i.size

    @property
    def runs(self) -> tuple:
        """``(starts, rows)`` of the runs of the sorted ``i`` (for :func:`segment_sum`)."""
        if "runs" not in self._geometry:
            i = self.i
            starts = np.nonzero(np.concatenate(([True], i[1:] != i[:-1])))[0] if i.size else np.zeros(0, int)
            self._geometry["runs"] = (starts, i[starts])
        return self._geometry["runs"]

    def velocity_j(self, ghost: bool) -> np.ndarray:
        P = self.ctx.particles
        return P.fields["u_wall"] if ghost else P.v

    def gather_i(self, a: np.ndarray) -> np.ndarray:
        """``a[i]`` of a per-particle array: one value per run of the sorted ``i``, repeated over the run."""
        starts, rows = self.runs
        if "counts" not in self._geometry:
            self._geometry["counts"] = np.diff(np.concatenate((starts, [self.i.size])))
        return np.repeat(np.asarray(a).take(rows, axis=0), self._geometry["counts"], axis=0)

    def dv(self, ghost: bool) -> np.ndarray:
        key = ("dv", ghost)
        if key not in self._cache:
            self._cache[key] = self.gather_i(self.ctx.particles.v) - columns(self.velocity_j(ghost), self.j)
        return self._cache[key]

    def normal_j(self) -> np.ndarray:
        if "normal" not in self._geometry:
            self._geometry["normal"] = columns(self.ctx.particles.fields["normal"], self.j)
        return self._geometry["normal"]

    def get(self, name: str, ghost: bool = False, term: Term | None = None):
        """The array an argument ``name`` of ``term``'s pair function reads (see :mod:`sphlab.forces.base`)."""
        own = term is not None and name[:-2] in term.derived     # one of the owner's particle_terms
        key = (name, id(term.owner)) if own else (name, ghost if name in ("vx", "vn") else False)
        out = self._cache.get(key)
        if out is None and not own:
            out = self._geometry.get(name)
        if out is not None:
            return out
        kernel = self.ctx.kernel
        q2 = kernel.shape_functions_q2             # a shape in q² (the Gaussian): no √, no division
        ih2 = 1.0 / (kernel.h * kernel.h)
        if name == "r2":
            out = self.r2
        elif name == "r":
            out = np.sqrt(self.r2)
        elif name == "h":
            out = kernel.h
        elif name == "W" and q2:
            out = kernel.sigma * q2[0](self.r2 * ih2)
        elif name == "W":
            out = kernel.sigma * kernel.shape_functions[0](self.get("r") / kernel.h)
        elif name == "F" and q2:
            out = (kernel.sigma * ih2) * q2[1](self.r2 * ih2)
        elif name == "dWdr" and q2:
            out = self.get("F") * self.get("r")
        elif name == "dWdr":
            out = kernel.sigma / kernel.h * kernel.shape_functions[1](self.get("r") / kernel.h)
        elif name == "F":
            out = self.get("dWdr") / self.get("r")
        elif name == "vx":
            out = dot(self.dv(ghost), self.dx)
        elif name == "vn":
            out = dot(self.dv(ghost), self.normal_j())
        elif name == "xn":
            out = dot(self.dx, self.normal_j())
        else:                                  # a particle quantity: rho_i, m_j, ...
            a = particle_values(term, name[:-2], self.ctx) if own else particle_quantity(self.ctx, name[:-2])
            if name[:-2] == "m" and a.size and a.min() == a.max():
                out = float(a[0])              # equal masses: a number, no pair array
            elif name.endswith("_i"):
                out = self.gather_i(a)
            else:
                out = a.take(self.j)
        if name in ("r", "r2", "W", "dWdr", "F", "xn", "h"):
            self._geometry[name] = out
        else:
            self._cache[key] = out
        return out

    def direction(self, d: str, ghost: bool) -> np.ndarray:
        if d == "x":
            return self.dx
        if d == "v":
            return self.dv(ghost)
        return self.normal_j()


def call(term: Term, view: PairView, swapped: bool = False):
    """The pair function of ``term`` on the pairs of ``view`` (``swapped``: with ``i`` and ``j`` exchanged)."""
    args = []
    for a in term.args:
        if a in term.params:
            args.append(term.params[a])
        else:
            args.append(view.get(swap(a) if swapped else a, term.ghost, term))
    return term.fn(*args)


def acceleration(term: Term, view: PairView):
    """``a_ij`` (n_pairs, d) of an ``"acc"`` term."""
    coef = call(term, view)
    if len(term.along) == 1:
        coef = (coef,)
    a = 0.0
    for c, d in zip(coef, term.along):
        a = a + np.asarray(c, dtype=float)[..., None] * view.direction(d, term.ghost)
    return np.broadcast_to(a, view.dx.shape) if np.ndim(a) < 2 or a.shape != view.dx.shape else a


def evaluate(ctx, pg, terms, acc: np.ndarray | None, sums: dict, reduced: dict) -> None:
    """Run ``terms`` over the pair group ``pg``: accelerations into ``acc``, sums into ``sums[term.owner]``,
    time-step reductions into ``reduced[term.owner]``.

    The pair accelerations of all terms that read the same pairs are added
    first and summed onto the particles once (one segment sum per
    component and side, not one per term).
    """
    if pg is None or len(pg) == 0:
        return
    P = ctx.particles
    n = P.n
    views: dict[float, PairView] = {}
    pending: dict[float, list] = {}            # radius -> [Σ a_ij, Σ a_ij of the terms with a reaction on j]
    for t in terms:
        view = views.get(t.radius)
        if view is None:
            view = views[t.radius] = PairView(ctx, pg, t.radius)
        if len(view) == 0:
            continue
        i = view.i
        if t.kind == "acc":
            a = acceleration(t, view)
            total = pending.setdefault(t.radius, [0.0, 0.0])
            total[0] = total[0] + a
            if t.reaction:
                total[1] = total[1] + a
        elif t.kind == "sum":
            s = segment_sum(i, call(t, view), n, view.runs)
            if t.reaction:
                s += segment_sum(view.j, call(t, view, swapped=True), n)
            sums[t.owner] = sums[t.owner] + s if t.owner in sums else s
        elif t.kind == "min":
            v = float(np.min(call(t, view)))
            reduced[t.owner] = min(v, reduced.get(t.owner, np.inf))
        else:  # sum_max
            s = segment_sum(i, call(t, view), n, view.runs)
            prev = reduced.get((t.owner, "sums"))
            s = s if prev is None else prev + s
            reduced[(t.owner, "sums")] = s
            reduced[t.owner] = float(s.max())
    for radius, (a, a_react) in pending.items():
        view = views[radius]
        if not np.ndim(a_react):
            ratio = None
        elif P.m.size and P.m.min() == P.m.max():
            ratio = 1.0
        else:
            ratio = P.m[view.i] / P.m[view.j]
        for k in range(P.dim):
            acc[:, k] += segment_sum(view.i, a[:, k], n, view.runs)
            if ratio is not None:              # the reaction −(m_i/m_j) a_ij on j
                acc[:, k] -= segment_sum(view.j, ratio * a_react[:, k], n)


class NumpyEngine:
    """Evaluates the terms of a solver's pair groups with NumPy arrays (see the module notes)."""

    name = "numpy"

    def __init__(self, solver) -> None:
        self.solver = solver

    def run(self, ctx, group: str, terms, acc, sums, reduced) -> None:
        evaluate(ctx, ctx.group(group), terms, acc, sums, reduced)


def add_pair_force(ctx, force, acc: np.ndarray) -> None:
    """Add the acceleration of one :class:`~sphlab.forces.base.PairForce` on ``ctx``'s pairs (NumPy)."""
    for g in force.groups:
        pg = ctx.group(g)
        if pg is None or len(pg) == 0:
            continue
        terms = [t for t in force_terms(force, g, ctx.kernel, ctx.particles) if t.kind == "acc"]
        evaluate(ctx, pg, terms, acc, {}, {})


def pair_virial(ctx, force, pg):
    """``r_ij·F_ij`` (J; J/m in 2D) of a pair force over the fluid–fluid pairs of ``pg``: ``(k, w)``."""
    term = [t for t in force_terms(force, "ff", ctx.kernel, ctx.particles) if t.kind == "acc"][0]
    keep = np.nonzero((np.asarray(pg.r2) < term.radius ** 2) & (np.asarray(pg.r2) > 0.0))[0]
    view = PairView(ctx, pg, term.radius)
    return keep, ctx.particles.m[view.i] * dot(acceleration(term, view), view.dx)

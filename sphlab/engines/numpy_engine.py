"""The NumPy engine: pair functions evaluated on arrays of pairs, summed with a segment sum.

This is the path to read (and to step through in a debugger). For one pair
group it takes the pairs ``(i, j)`` inside the group's cut-off with their
separations ``x_ij`` (from :meth:`NeighbourSearch.geometry
<sphlab.neighbours.NeighbourSearch.geometry>`), and for each term:

1. keeps the pairs inside the term's radius (coincident pairs never count),
2. gathers what the pair function's argument names ask for (``rho_i`` is
   ``rho[i]``, ``W`` the kernel at ``r``, ``vx`` is ``v_ij·x_ij`` …),
3. calls the pair function on those arrays, and
4. sums the result onto the particles with :func:`scatter_add` — the
   acceleration ``a_ij = A x_ij + B v_ij + C n_j`` onto ``i``, and over
   fluid–fluid pairs the reaction ``−(m_i/m_j) a_ij`` onto ``j``.

The pairs are taken in blocks of :data:`BLOCK` (steps 2–4 once per block):
the temporaries of a pair function on a block stay in the processor's cache,
while on a whole group (hundreds of thousands of pairs) every operation
writes a fresh array of several MB that the allocator maps and the processor
faults in page by page (the 3 600-particle block's step is 1.9× faster in
blocks: ``benchmarks/numpy_blocks.py``). ``solver.engine.block = None``
evaluates each group in one piece.

Only elementwise operations, gathers and :func:`scatter_add` are used, so the
same code can run on another array namespace; the NumPy-specific calls
(``np.add.reduceat``, ``np.bincount``) are inside :func:`scatter_add`.
"""
from __future__ import annotations

import numpy as np

from .terms import SEPARATION, Term, force_terms, particle_quantity, particle_values, swap


def columns(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``a[idx].T`` of an (n, d) array: a (d, len(idx)) array, one contiguous row per component."""
    return a.T.take(idx, axis=1)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise dot product of two (d, n) arrays of pair vectors."""
    out = a[0] * b[0]
    for k in range(1, a.shape[0]):
        out += a[k] * b[k]
    return out


#: pairs per block (a float64 temporary of a block is 512 KiB)
BLOCK = 65536


def scatter_add(out: np.ndarray, idx: np.ndarray, values, runs: tuple | None = None, sign: float = 1.0) -> None:
    """``out[idx[p]] += sign * values[p]`` in place, summing repeated indices (``out`` 1D, or a column view).

    ``runs = (starts, rows)``: ``idx`` is sorted, its runs of equal values
    begin at ``starts`` and hold ``rows``: then each run is one contiguous sum
    (``np.add.reduceat``, several times faster than ``np.bincount``, whose
    updates of one bin wait on each other). Otherwise a ``np.bincount`` over
    the span of ``idx`` only.
    """
    if idx.size == 0:
        return
    values = np.broadcast_to(np.asarray(values, dtype=float), idx.shape)
    if runs is not None:
        sums = np.add.reduceat(values, runs[0])
        rows = runs[1]
    else:
        rows = slice(int(idx.min()), int(idx.max()) + 1)
        sums = np.bincount(idx - rows.start if rows.start else idx, weights=values, minlength=rows.stop - rows.start)
    if sign == 1.0:
        out[rows] += sums
    else:
        out[rows] += sign * sums


def segment_sum(idx: np.ndarray, values, n: int, runs: tuple | None = None) -> np.ndarray:
    """``out[k] = Σ values[p]`` over the pairs ``p`` with ``idx[p] == k``, for ``k < n`` (see :func:`scatter_add`)."""
    out = np.zeros(n)
    scatter_add(out, idx, values, runs)
    return out


def kept_pairs(pg, radius: float) -> dict:
    """The pairs of ``pg`` with ``0 < r < radius``: ``i``, ``j``, ``dx`` (d, n_pairs), ``r2``; once per geometry.

    Pair vectors are (d, n_pairs), each component one contiguous row (the
    neighbour search builds them so). What depends on the positions only
    (``r``, ``W``, ``F`` …) is kept here per block, for the other evaluations
    at the same positions (the density kick, the forces, the next step's
    density rate).
    """
    store = pg.__dict__.setdefault("_view_geometry", {})
    kept = store.get(radius)
    if kept is None:
        r2 = np.asarray(pg.r2)
        i, j, dx = np.asarray(pg.i), np.asarray(pg.j), np.asarray(pg.dx).T
        keep = (r2 < radius * radius) & (r2 > 0.0)
        if not keep.all():                     # the common case keeps every pair: no copies then
            keep = np.flatnonzero(keep)        # indices, then take: several times faster than a mask per array
            i, j, dx, r2 = i.take(keep), j.take(keep), dx.take(keep, axis=1), r2.take(keep)
        kept = store[radius] = {"i": i, "j": j, "dx": dx, "r2": r2, "blocks": {}}
    return kept


def velocity_state(ctx, kept: dict) -> object:
    """A token that stays the same object while the velocities (``v``, and ``u_wall`` if any) do not change.

    Compared value by value with a copy kept on ``kept`` (O(n), against the
    pairs' O(n_pairs)).
    """
    P = ctx.particles
    u = P.fields.get("u_wall")
    old = kept.get("velocity")
    if (old is not None and np.array_equal(old[1], P.v)
            and ((u is None and old[2] is None) or (u is not None and old[2] is not None and np.array_equal(old[2], u)))):
        return old[0]
    token = object()
    kept["velocity"] = (token, P.v.copy(), None if u is None else u.copy())
    return token


class PairView:
    """The pairs ``lo:hi`` of one group inside one radius, and every quantity a pair function may read
    (on first use)."""

    def __init__(self, ctx, pg, radius: float, lo: int = 0, hi: int | None = None, state: object = None,
                 shared: dict | None = None) -> None:
        kept = kept_pairs(pg, radius)
        part = slice(lo, hi)
        self.ctx = ctx
        # per-particle values (a force's particle_terms, the equal-mass test) once per evaluation, for all blocks
        self._shared = {} if shared is None else shared
        self.i, self.j, self.dx, self.r2 = kept["i"][part], kept["j"][part], kept["dx"][:, part], kept["r2"][part]
        self._cache: dict = {}
        self._geometry = kept["blocks"].setdefault((lo, hi), {})
        # v_ij and v_ij·x_ij are kept for the next evaluation on these positions while the velocities stay the
        # same (the density kick and the force loop of one step, LeapfrogKDK)
        state = velocity_state(ctx, kept) if state is None else state
        moving = self._geometry.setdefault("velocity", {})
        if moving.get("state") is not state:
            moving.clear()
            moving["state"] = state
        self._moving = moving

    def __len__(self) -> int:
        return self.i.size

    @property
    def runs(self) -> tuple:
        """``(starts, rows)`` of the runs of the sorted ``i`` (for :func:`scatter_add`)."""
        if "runs" not in self._geometry:
            i = self.i
            starts = np.nonzero(np.concatenate(([True], i[1:] != i[:-1])))[0] if i.size else np.zeros(0, int)
            self._geometry["runs"] = (starts, i[starts])
        return self._geometry["runs"]

    def velocity_j(self, ghost: bool) -> np.ndarray:
        P = self.ctx.particles
        return P.fields["u_wall"] if ghost else P.v

    def gather_i(self, a: np.ndarray) -> np.ndarray:
        """``a[i]`` of a per-particle array (``a[i].T`` of an (n, d) one): one value per run of the sorted
        ``i``, repeated over the run."""
        starts, rows = self.runs
        if "counts" not in self._geometry:
            self._geometry["counts"] = np.diff(np.concatenate((starts, [self.i.size])))
        a = np.asarray(a)
        return np.repeat(a.take(rows, axis=0).T, self._geometry["counts"], axis=a.ndim - 1)

    def dv(self, ghost: bool) -> np.ndarray:
        """``v_ij`` (d, n_pairs)."""
        key = ("dv", ghost)
        if key not in self._moving:
            self._moving[key] = self.gather_i(self.ctx.particles.v) - columns(self.velocity_j(ghost), self.j)
        return self._moving[key]

    def particle(self, q: str, term: Term | None = None, own: bool = False):
        """Per-particle values of ``q`` (of ``term``'s own ``particle_terms`` when ``own``); the masses as one
        number when they are all equal."""
        key = (q, id(term.owner) if own else None)
        if key not in self._shared:
            a = particle_values(term, q, self.ctx) if own else particle_quantity(self.ctx, q)
            self._shared[key] = float(a[0]) if q == "m" and a.size and a.min() == a.max() else a
        return self._shared[key]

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
            out = self._moving.get(key) if name in ("vx", "vn") else self._geometry.get(name)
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
        elif name == "F" and kernel.f_over_w is not None:      # one exponential for W and F (the Gaussian)
            out = (kernel.f_over_w * ih2) * self.get("W")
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
        elif name in ("id_i", "id_j") and not own:       # a particle's index: the pair's own indices
            out = (self.i if name == "id_i" else self.j).astype(float)
        elif name in SEPARATION:                         # a component of x_ij
            k = int(name[2])
            out = self.dx[k] if k < self.dx.shape[0] else 0.0
        else:                                  # a particle quantity: rho_i, m_j, ...
            a = self.particle(name[:-2], term, own)
            if np.ndim(a) == 0:
                out = a                        # equal masses: a number, no pair array
            elif name.endswith("_i"):
                out = self.gather_i(a)
            else:
                out = a.take(self.j)
        if name in ("r", "r2", "W", "dWdr", "F", "xn", "h", *SEPARATION):
            self._geometry[name] = out
        elif name in ("vx", "vn"):
            self._moving[key] = out
        else:
            self._cache[key] = out
        return out

    def direction(self, d: str, ghost: bool) -> np.ndarray:
        if d == "x":
            return self.dx
        if d == "v":
            return self.dv(ghost)
        return self.normal_j()


def arguments(term: Term, view: PairView, swapped: bool = False) -> list:
    """The values of ``term``'s arguments on the pairs of ``view`` (``swapped``: with ``i`` and ``j`` exchanged)."""
    return [term.params[a] if a in term.params else view.get(swap(a) if swapped else a, term.ghost, term)
            for a in term.args]


def call(term: Term, view: PairView, swapped: bool = False):
    """The pair function of ``term`` on the pairs of ``view`` (``swapped``: with ``i`` and ``j`` exchanged)."""
    return term.fn(*arguments(term, view, swapped))


def coefficients(term: Term, view: PairView) -> tuple:
    """The coefficients of an ``"acc"`` term, one per direction of ``term.along``."""
    coef = call(term, view)
    return (coef,) if len(term.along) == 1 else tuple(coef)


def acceleration(term: Term, view: PairView):
    """``a_ij`` (d, n_pairs) of an ``"acc"`` term."""
    a = 0.0
    for c, d in zip(coefficients(term, view), term.along):
        a = a + np.asarray(c, dtype=float) * view.direction(d, term.ghost)
    return np.broadcast_to(a, view.dx.shape) if np.ndim(a) < 2 or a.shape != view.dx.shape else a


def pair_sum(term: Term, view: PairView, out: np.ndarray) -> None:
    """Add a ``"sum"`` term onto ``out``: over ``i``, and with a reaction over ``j`` with ``i``, ``j`` swapped;
    a ``"sum_j"`` term over ``j`` only."""
    args = arguments(term, view)
    value = term.fn(*args)
    if term.kind == "sum_j":
        scatter_add(out, view.j, value)
        return
    scatter_add(out, view.i, value, view.runs)
    if term.reaction:
        swapped = arguments(term, view, swapped=True)
        # arguments that do not change under the swap (symmetric pair quantities, equal masses) give the same
        # values: sum them again rather than recompute
        same = all(x is y or (np.ndim(x) == 0 and np.ndim(y) == 0 and x == y) for x, y in zip(args, swapped))
        scatter_add(out, view.j, value if same else term.fn(*swapped))


def add_accelerations(terms, view: PairView, acc: np.ndarray) -> None:
    """Add the ``"acc"`` terms' ``a_ij`` of the pairs of ``view`` onto ``acc`` (and the reactions onto ``j``).

    Accelerations are linear in their coefficients: the coefficients of all
    terms along one direction are added first, and ``a_ij = A x_ij + B v_ij
    + C n_j`` is built and summed once per component (not once per term).
    """
    along: dict = {}                           # (direction, ghost) -> [Σ coefficients, Σ of the terms with a reaction]
    one_sided = False                          # a term that gives j no reaction
    for t in terms:
        for c, d in zip(coefficients(t, view), t.along):
            c = np.asarray(c, dtype=float)
            total = along.setdefault((d, t.ghost), [0.0, 0.0])
            total[0] = total[0] + c
            if t.reaction:
                total[1] = total[1] + c
            else:
                one_sided = True
    P = view.ctx.particles
    react = [(key, c[1]) for key, c in along.items() if np.ndim(c[1]) or c[1] != 0.0]
    m = view.particle("m") if react else None
    if not react:
        ratio = None
    elif np.ndim(m) == 0:
        ratio = 1.0
    else:
        ratio = m[view.i] / m[view.j]
    dirs = {key: view.direction(*key) for key in along}
    for k in range(P.dim):
        a = sum(c[0] * dirs[key][k] for key, c in along.items())
        scatter_add(acc[:, k], view.i, a, view.runs)
        if ratio is not None:                  # the reaction −(m_i/m_j) a_ij on j
            a_react = sum(c * dirs[key][k] for key, c in react) if one_sided else a
            scatter_add(acc[:, k], view.j, ratio * a_react if np.ndim(ratio) else a_react, sign=-1.0)


def blocks(n_pairs: int, block: int | None) -> list[tuple[int, int | None]]:
    """``(lo, hi)`` of the blocks of ``n_pairs`` pairs (one ``(0, None)`` when they fit in one)."""
    if block is None or n_pairs <= block:
        return [(0, None)]
    return [(lo, min(lo + block, n_pairs)) for lo in range(0, n_pairs, block)]


def evaluate(ctx, pg, terms, acc: np.ndarray | None, sums: dict, reduced: dict, block: int | None = BLOCK) -> None:
    """Run ``terms`` over the pair group ``pg``: accelerations into ``acc``, sums into ``sums[term.sum_key]``,
    time-step reductions into ``reduced[term.owner]``; the pairs in blocks of ``block`` (None: in one piece)."""
    if pg is None or len(pg) == 0:
        return
    n = ctx.particles.n
    shared: dict = {}                          # per-particle values, for every radius and block (PairView.particle)
    by_radius: dict[float, list] = {}
    for t in terms:
        by_radius.setdefault(t.radius, []).append(t)
    for radius, group in by_radius.items():
        n_pairs = kept_pairs(pg, radius)["i"].size
        if n_pairs == 0:
            continue
        forces = [t for t in group if t.kind == "acc"]
        per_term: dict[int, np.ndarray] = {}
        state = velocity_state(ctx, kept_pairs(pg, radius))
        for lo, hi in blocks(n_pairs, block):
            view = PairView(ctx, pg, radius, lo, hi, state, shared)
            for t in group:
                if t.kind in ("sum", "sum_j"):
                    out = sums.get(t.sum_key)
                    pair_sum(t, view, sums.setdefault(t.sum_key, np.zeros(n)) if out is None else out)
                elif t.kind == "min":
                    reduced[t.owner] = min(float(np.min(call(t, view))), reduced.get(t.owner, np.inf))
                elif t.kind == "sum_max":
                    scatter_add(per_term.setdefault(id(t), np.zeros(n)), view.i, call(t, view), view.runs)
            if forces:
                add_accelerations(forces, view, acc)
        for t in group:
            if t.kind == "sum_max":
                prev = reduced.get((t.owner, "sums"))
                s = per_term[id(t)] if prev is None else prev + per_term[id(t)]
                reduced[(t.owner, "sums")] = s
                reduced[t.owner] = float(s.max())


class NumpyEngine:
    """Evaluates the terms of a solver's pair groups with NumPy arrays (see the module notes)."""

    name = "numpy"

    def __init__(self, solver, block: int | None = BLOCK) -> None:
        self.solver = solver
        #: pairs per block (None: each group in one piece)
        self.block = block

    def run(self, ctx, group: str, terms, acc, sums, reduced) -> None:
        evaluate(ctx, ctx.group(group), terms, acc, sums, reduced, self.block)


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

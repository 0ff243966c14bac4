"""Neighbour search with Verlet lists, and the per-step pair geometry.

Pairs are grouped by the kinds of their two particles:

``"ff"``
    fluid–fluid pairs, each unordered pair once with ``i < j``.
``"fs"``
    fluid–solid pairs, ``i`` a fluid index and ``j`` a solid index (global
    indices: solids come after fluids in :class:`~sphlab.particles.Particles`).

Solid–solid pairs are never built. A group is searched only when something in
the scene asks for it. Lists are built with ``scipy.spatial.cKDTree`` out to
``cutoff + skin`` and kept until a particle has moved more than half the skin,
so most steps only recompute distances on the stored candidate pairs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .errors import ParameterError
from .validation import check_nonnegative, check_positive

GROUPS = ("ff", "fs")


@dataclass
class Domain:
    """Computational domain: optional periodic axes.

    Parameters
    ----------
    periodic : tuple of (lo, hi) or None per axis
        For each axis, ``None`` (open) or the periodic interval ``(lo, hi)`` in m.
    """

    periodic: tuple = ()

    def __post_init__(self) -> None:
        per = []
        for k, iv in enumerate(self.periodic):
            if iv is None:
                per.append(None)
                continue
            lo, hi = float(iv[0]), float(iv[1])
            if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
                raise ParameterError(f"periodic interval of axis {k} must have hi > lo, got {iv}")
            per.append((lo, hi))
        self.periodic = tuple(per)

    def lengths(self, dim: int) -> np.ndarray:
        """Period along each axis (0 for open axes)."""
        out = np.zeros(dim)
        for k, iv in enumerate(self.periodic[:dim]):
            if iv is not None:
                out[k] = iv[1] - iv[0]
        return out

    @property
    def is_periodic(self) -> bool:
        return any(iv is not None for iv in self.periodic)

    def wrap(self, x: np.ndarray) -> None:
        """Map positions back into the periodic intervals, in place."""
        for k, iv in enumerate(self.periodic[: x.shape[1]]):
            if iv is not None:
                lo, hi = iv
                x[:, k] = lo + np.mod(x[:, k] - lo, hi - lo)

    def minimum_image(self, dx: np.ndarray) -> None:
        """Replace separations by their nearest periodic image, in place."""
        for k, iv in enumerate(self.periodic[: dx.shape[1]]):
            if iv is not None:
                L = iv[1] - iv[0]
                dx[:, k] -= L * np.round(dx[:, k] / L)


class SortedIndex(np.ndarray):
    """An ``int`` index array known to be sorted ascending (a pair group's ``i``).

    It behaves exactly like the plain array; the scatter helpers of
    :mod:`sphlab._scatter` recognise it and sum each particle's contiguous
    run of pairs with ``np.add.reduceat`` instead of ``np.bincount``
    (≈ 5× faster on a sorted index, where bincount's consecutive updates of
    the same bin serialise). Arrays derived from it (slices, arithmetic) are
    *not* marked sorted.
    """

    def __new__(cls, a: np.ndarray) -> "SortedIndex":
        obj = np.asarray(a, dtype=np.intp).view(cls)
        obj._sorted = True
        obj._segments = None
        obj._counts = None
        return obj

    def __array_finalize__(self, obj) -> None:
        self._sorted = False
        self._segments = None
        self._counts = None

    def gather(self, a: np.ndarray) -> np.ndarray:
        """``a.take(self)`` for a 1D ``a``, as ``np.repeat`` of one value per run (≈ 2× faster)."""
        if not self._sorted:
            return np.asarray(a).take(self.view(np.ndarray))
        starts, rows = self.segments
        if self._counts is None:
            self._counts = np.diff(np.append(starts, self.size))
        return np.repeat(np.asarray(a).take(rows), self._counts)

    def compress_runs(self, keep: np.ndarray) -> "SortedIndex":
        """The entries where the boolean ``keep`` is true, as a SortedIndex whose runs are known.

        The runs follow from this index's runs (a count of kept entries per
        run), so the result needs no search for its run boundaries.
        """
        starts, rows = self.segments
        if starts.size == 0:
            return SortedIndex(self.view(np.ndarray)[keep])
        counts = np.add.reduceat(keep, starts, dtype=np.intp)
        nz = counts > 0
        if not nz.all():
            rows, counts = rows[nz], counts[nz]
        out = SortedIndex(np.repeat(rows, counts))
        new_starts = np.zeros(counts.size, dtype=np.intp)
        np.cumsum(counts[:-1], out=new_starts[1:])
        out._segments = (new_starts, rows)
        out._counts = counts
        return out

    def __reduce__(self):  # pickle as a plain array
        return (np.asarray, (np.asarray(self).copy(),))

    @property
    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """``(starts, values)``: first position and index value of each run of equal entries."""
        if self._segments is None:
            a = self.view(np.ndarray)
            if a.size == 0:
                self._segments = (np.zeros(0, np.intp), np.zeros(0, np.intp))
            else:
                starts = np.flatnonzero(a[1:] != a[:-1]) + 1
                starts = np.concatenate(([0], starts)).astype(np.intp)
                self._segments = (starts, a[starts])
        return self._segments



def index_dtype(n: int) -> np.dtype:
    """The integer type of particle indices: int32 below 2³¹ particles (half the memory of int64), else int64."""
    return np.dtype(np.int32 if n < 2 ** 31 - 1 else np.int64)


def sorted_pairs(i: np.ndarray, j: np.ndarray, n_j: int, offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(i, j + offset)`` (each ``j < n_j``) ordered by ``i``, then ``j``, as :func:`index_dtype` arrays.

    One sort of the key ``i·n_j + j`` (several times faster than a two-key ``lexsort``).
    """
    key = _pair_key(i, j, (int(i.max(initial=0)) + 1) * n_j, n_j)
    return _split_key(key, n_j, offset)


def _pair_key(i: np.ndarray, j: np.ndarray, bound: int, n_j: int) -> np.ndarray:
    """``i·n_j + j`` as int32 where every key is below 2³¹ (``bound``; half the sort time), else int64."""
    kt = np.int32 if bound < 2 ** 31 else np.int64
    key = np.multiply(i, n_j, dtype=kt, casting="unsafe")
    np.add(key, j, out=key, casting="unsafe")
    return key


def _split_key(key: np.ndarray, n_j: int, offset: int) -> tuple[np.ndarray, np.ndarray]:
    key.sort()
    idx = index_dtype(max(int(key[-1]) // n_j if key.size else 0, n_j + offset) + 1)
    si, sj = np.empty(key.size, idx), np.empty(key.size, idx)
    np.floor_divide(key, n_j, out=si, casting="unsafe")
    np.remainder(key, n_j, out=sj, casting="unsafe")
    if offset:
        sj += idx.type(offset)
    return si, sj


def _gaussian_factor(kernel, r2: np.ndarray, within_support: bool = False) -> np.ndarray:
    """``F = (dW/dr)/r = −2σ/h² e^{−r²/h²}`` of the Gaussian (∇_i W_ij = F·(x_i − x_j)), 0 beyond its support.

    Computed from ``r²`` (m²): no square root and no division by r; W = −h²/2 · F
    and dW/dr = F·r follow from it. ``within_support=True`` promises every
    ``r < support`` (a pair list cut at or inside the support) and skips the check.
    """
    e = np.multiply(r2, -1.0 / kernel.h ** 2)
    np.exp(e, out=e)
    if not within_support and r2.size and r2.max() >= kernel.support ** 2:  # a force reads beyond the support
        e = np.where(r2 < kernel.support ** 2, e, 0.0)
    e *= -2.0 * kernel.sigma / kernel.h ** 2
    return e


class PairGroup:
    """Geometry of one pair group for the current step.

    Quantities are computed once per step on first access and then shared by
    every force: ``i``, ``j`` (int arrays), ``dx = x_i − x_j`` (m), ``r`` (m),
    ``W`` (m^-d), ``dWdr`` and ``gradW`` = ∇_i W_ij (m^-(d+1)), and ``F`` =
    (dW/dr)/r (for the Gaussian all follow from one exponential).

    ``i`` is sorted ascending when the group comes from
    :class:`NeighbourSearch` (a :class:`SortedIndex`). ``dx`` and ``gradW``
    are stored column-major (each component contiguous), which makes the
    per-component scatters and products of the forces faster; their values
    and shapes (n_pairs, d) are those of the plain definition.
    """

    def __init__(self, name: str, i: np.ndarray, j: np.ndarray, dx: np.ndarray, r: np.ndarray | None, kernel,
                 r2: np.ndarray | None = None, cutoff: float | None = None) -> None:
        if r is None and r2 is None:
            raise ValueError("PairGroup needs r or r2")
        self.name = name
        self.i = i
        self.j = j
        self.dx = dx
        self._r = r
        self.kernel = kernel
        self._r2 = r2
        #: the radius (m) the pairs were cut at, if known (every r < cutoff)
        self.cutoff = cutoff
        self._W = None
        self._dWdr = None
        self._F = None
        self._gradW = None

    def __len__(self) -> int:
        return self.i.size

    @property
    def r(self) -> np.ndarray:
        """Pair distance ``|x_i − x_j|`` (m); taken from ``r²`` on first access (the Gaussian's terms need only r²)."""
        if self._r is None:
            self._r = np.sqrt(self._r2)
        return self._r

    @property
    def r2(self) -> np.ndarray:
        """``r²`` (m²) per pair (kept from the geometry when it was computed there)."""
        if self._r2 is None:
            self._r2 = self.r * self.r
        return self._r2

    def _gaussian(self) -> bool:
        from .kernels import Gaussian
        return type(self.kernel) is Gaussian

    def _kernel(self) -> None:
        dtype = self.r.dtype
        self._W = np.asarray(self.kernel.value(self.r)).astype(dtype, copy=False)
        self._dWdr = np.asarray(self.kernel.derivative(self.r)).astype(dtype, copy=False)

    @property
    def W(self) -> np.ndarray:
        if self._W is None:
            if self._gaussian():
                self._W = self.F * (-0.5 * self.kernel.h ** 2)
            else:
                self._kernel()
        return self._W

    @property
    def dWdr(self) -> np.ndarray:
        if self._dWdr is None:
            if self._gaussian():
                self._dWdr = self.F * self.r
            else:
                self._kernel()
        return self._dWdr

    @property
    def F(self) -> np.ndarray:
        """``(dW/dr)/r`` per pair (m^-(d+2)): ∇_i W_ij = F·dx; 0 for coincident particles."""
        if self._F is None:
            if self._gaussian():
                inside = self.cutoff is not None and self.cutoff <= self.kernel.support
                self._F = _gaussian_factor(self.kernel, self.r2, inside).astype(self.r2.dtype, copy=False)
            else:
                f = np.zeros_like(self.r)
                np.divide(self.dWdr, self.r, out=f, where=self.r > 0)
                self._F = f
        return self._F

    @property
    def gradW(self) -> np.ndarray:
        if self._gradW is None:
            f = self.F
            g = np.empty((self.dx.shape[1], len(self)), dtype=self.dx.dtype)
            for k in range(self.dx.shape[1]):
                np.multiply(self.dx[:, k], f, out=g[k])
            self._gradW = g.T
        return self._gradW

    def within(self, radius: float) -> np.ndarray:
        """Indices (into this group) of pairs closer than ``radius`` (m)."""
        return np.flatnonzero(self.r < radius)


class NeighbourSearch:
    """Verlet-list neighbour search over the requested pair groups.

    Parameters
    ----------
    cutoffs : dict[str, float]
        Interaction radius (m) per pair group (``"ff"``, ``"fs"``): pairs with
        r < cutoff are kept each step. Groups absent here are never searched.
    skin : float
        Verlet skin (m), >= 0: lists are built to ``cutoff + skin`` and
        rebuilt when the largest displacement since the last build exceeds
        ``skin / 2``.
    domain : Domain
        Periodicity.
    dtype : numpy dtype
        Precision of the per-step pair geometry (``float64``, or ``float32``
        to halve its memory traffic; positions and the candidate search stay
        float64). Can be changed between steps (``search.dtype = ...``).
    """

    def __init__(self, cutoffs: dict, skin: float, domain: Domain | None = None, dtype=np.float64) -> None:
        self.cutoffs = {}
        for g, c in cutoffs.items():
            if g not in GROUPS:
                raise ParameterError(f"unknown pair group {g!r}; valid: {', '.join(GROUPS)}")
            self.cutoffs[g] = check_positive(f"cutoff[{g}]", c, "m")
        self.skin = check_nonnegative("skin", skin, "m")
        self.domain = domain or Domain()
        self.dtype = dtype
        self.n_builds = 0
        self.n_updates = 0
        #: changes whenever the candidate lists do (a build or a load): what caches of them compare
        self.generation = 0
        self._ref_x: np.ndarray | None = None
        self._cand: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._sorted_cand: dict[str, tuple] = {}
        self._solid_tree = None
        self._solid_ref: np.ndarray | None = None

    # --- state for checkpoints -------------------------------------------------
    def state(self) -> dict[str, np.ndarray]:
        """Arrays that fully determine future pair lists (for bit-identical restarts)."""
        out = {"nb_counts": np.array([self.n_builds, self.n_updates])}
        if self._ref_x is not None:
            out["nb_ref_x"] = self._ref_x
        for g, (i, j) in self._cand.items():
            out[f"nb_{g}_i"] = i
            out[f"nb_{g}_j"] = j
        return out

    def load_state(self, arrays) -> None:
        self.generation += 1
        self.n_builds, self.n_updates = (int(v) for v in arrays["nb_counts"])
        self._ref_x = np.array(arrays["nb_ref_x"]) if "nb_ref_x" in arrays else None
        self._cand = {}
        for g in GROUPS:
            if f"nb_{g}_i" in arrays:
                self._cand[g] = (np.array(arrays[f"nb_{g}_i"]), np.array(arrays[f"nb_{g}_j"]))
        self._solid_tree = None

    # --- search ----------------------------------------------------------------
    def _tree(self, x: np.ndarray, origin: np.ndarray, box: np.ndarray | None):
        if box is None:
            return cKDTree(x)
        return cKDTree(np.clip(x - origin, 0.0, np.nextafter(box, 0)), boxsize=box)

    def _box(self, x_all: np.ndarray, radius: float):
        """Origin and boxsize for cKDTree (open axes get a box too large to wrap)."""
        if not self.domain.is_periodic:
            return np.zeros(x_all.shape[1]), None
        dim = x_all.shape[1]
        lo = x_all.min(axis=0)
        hi = x_all.max(axis=0)
        origin = lo - radius
        box = (hi - lo) + 4.0 * radius + 1e-12
        for k, iv in enumerate(self.domain.periodic[:dim]):
            if iv is not None:
                origin[k] = iv[0]
                box[k] = iv[1] - iv[0]
        return origin, box

    @property
    def groups(self) -> tuple:
        return tuple(g for g in GROUPS if g in self.cutoffs)

    @property
    def dtype(self) -> np.dtype:
        """Precision of the pair geometry (float64 or float32)."""
        return self._dtype

    @dtype.setter
    def dtype(self, value) -> None:
        dt = np.dtype(value)
        if dt not in (np.dtype(np.float64), np.dtype(np.float32)):
            raise ParameterError(f"dtype must be float64 or float32, got {dt}")
        self._dtype = dt

    def build(self, x: np.ndarray, n_fluid: int) -> None:
        """Rebuild the candidate pair lists of every group from positions ``x``."""
        groups = self.groups
        radius = max(self.cutoffs.values()) + self.skin
        x = np.array(x, dtype=float)
        self.domain.wrap(x)
        origin, box = self._box(x, radius)
        self._cand = {}
        xf = x[:n_fluid]
        tf = self._tree(xf, origin, box)
        if "ff" in groups:
            pairs = tf.query_pairs(self.cutoffs["ff"] + self.skin, output_type="ndarray")
            key = _pair_key(pairs[:, 0], pairs[:, 1], n_fluid * n_fluid, n_fluid)
            del pairs                          # the (m, 2) int64 array: freed before the sorted lists exist
            self._cand["ff"] = _split_key(key, n_fluid, 0)
        if "fs" in groups:
            xs = x[n_fluid:]
            if xs.shape[0] == 0:
                self._cand["fs"] = sorted_pairs(np.zeros(0, np.int64), np.zeros(0, np.int64), 1)
            else:
                # Fixed walls keep their tree between rebuilds: only the fluid is re-indexed.
                if (self._solid_tree is None or self._solid_ref is None or self._solid_ref.shape != xs.shape
                        or not np.array_equal(self._solid_ref, xs) or box is not None):
                    self._solid_tree = self._tree(xs, origin, box)
                    self._solid_ref = xs.copy()
                sdm = tf.sparse_distance_matrix(self._solid_tree, self.cutoffs["fs"] + self.skin,
                                                output_type="ndarray")
                self._cand["fs"] = sorted_pairs(sdm["i"], sdm["j"], xs.shape[0], n_fluid)
        self._ref_x = x.copy()
        self.n_builds += 1
        self.generation += 1

    def needs_rebuild(self, x: np.ndarray) -> bool:
        """True when the lists are missing or a particle moved more than skin/2."""
        if self._ref_x is None or self._ref_x.shape != x.shape or any(g not in self._cand for g in self.groups):
            return True
        d = x - self._ref_x
        self.domain.minimum_image(d)
        max2 = float(np.max(np.einsum("ij,ij->i", d, d))) if d.size else 0.0
        return 4.0 * max2 > self.skin ** 2

    def refresh(self, x: np.ndarray, n_fluid: int) -> bool:
        """Make the candidate lists valid for positions ``x`` (rebuild if needed); count one update.

        Returns True when the lists were rebuilt. Accelerated backends call
        this and then read :meth:`candidates` directly.
        """
        rebuilt = self.needs_rebuild(x)
        if rebuilt:
            self.build(x, n_fluid)
        self.n_updates += 1
        return rebuilt

    def candidates(self, group: str) -> tuple[np.ndarray, np.ndarray]:
        """The stored Verlet candidate pairs ``(i, j)`` of ``group`` (radius cutoff + skin)."""
        return self._cand[group]

    def geometry(self, x: np.ndarray, kernel, group: str) -> PairGroup:
        """Pair geometry of ``group`` at positions ``x`` from the stored candidates (r < cutoff kept).

        Separations are gathered per component from contiguous columns (a
        row gather ``x[i]`` of an (n, d) array is ~10× slower in NumPy), and
        stored column-major. With ``dtype=float32`` the separations are taken
        in float64 and rounded once, so only the pair quantities lose precision.
        """
        i, j = self._cand[group]
        d = x.shape[1]
        n = i.size
        dx = np.empty((d, n))
        cached = self._sorted_cand.get(group)
        if cached is None or cached[0] is not i:
            # a sorted view of the candidates' i, its runs found once per list rebuild; j as intp, which
            # NumPy's gathers take without converting the index each time
            cached = self._sorted_cand[group] = (i, SortedIndex(i), j.astype(np.intp))
        si, j = cached[1], cached[2]
        for k in range(d):
            xk = np.ascontiguousarray(x[:, k])
            np.subtract(si.gather(xk), xk.take(j), out=dx[k])
        if self.domain.is_periodic:
            self.domain.minimum_image(dx.T)
        r2 = dx[0] * dx[0]
        for k in range(1, d):
            r2 += dx[k] * dx[k]
        cutoff = self.cutoffs[group]
        keep = r2 < cutoff ** 2
        if keep.all():
            i = si
        else:
            idx = np.flatnonzero(keep)
            j, r2 = j.take(idx), r2.take(idx)
            dx = dx.take(idx, axis=1)  # one call for all components: faster than d takes
            i = si.compress_runs(keep)
        if self.dtype != np.float64:
            dx = dx.astype(self.dtype)
            r2 = r2.astype(self.dtype)
        return PairGroup(group, i, j, dx.T, None, kernel, r2=r2, cutoff=cutoff)

    def update(self, x: np.ndarray, n_fluid: int, kernel) -> dict[str, PairGroup]:
        """Pair geometry of the current positions for every group."""
        self.refresh(x, n_fluid)
        return {g: self.geometry(x, kernel, g) for g in self.groups}

    @property
    def rebuild_fraction(self) -> float:
        """Fraction of updates that needed a tree rebuild."""
        return self.n_builds / max(self.n_updates, 1)

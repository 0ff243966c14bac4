"""Speed-up of each NumPy-path optimisation on the reference block (and numba beside it).

The reference case: 3 600 fluid particles (60 × 60, L0 = 25 µm, jittered),
Gaussian kernel h = 3 L0 cut at 3h (≈ 220 neighbours), continuity density,
Tait EOS, pressure gradient + artificial viscosity, KDK leapfrog, fixed Δt.

Variants, cumulative from the implementation the project started with
(commit 61875e6: row gathers ``x[i] − x[j]``, ``einsum``, ``np.where``
kernels, ``(n_pairs, d)`` scatter temporaries, ``bincount`` everywhere);
the older states are re-created here by monkeypatching their functions
back in:

A  baseline
B  + pair geometry from contiguous per-component gathers, column-major
     ``dx``/``gradW``, one shared exponential for W and dW/dr
C  + scatters one component at a time, no ``(n_pairs, d)`` temporaries
D  + ``np.add.reduceat`` on the sorted ``i`` index; ``take`` row gathers in
     the force classes
G  + pair gathers shared by all terms of one evaluation
     (``StepContext.velocity_difference``: v_i − v_j per component, once;
     ``StepContext.pair_masses``: scalars when all masses are equal;
     ``StepContext.velocity_dot_separation``: v_ij·x_ij for continuity and AV), the
     Gaussian's ∇W factor without a division by r, ``min(v·r, 0)`` instead
     of ``np.where`` in the artificial viscosity
H  + pressure gradient and artificial viscosity fused into one scatter
     (:class:`~sphlab.forces.base.GradientForce`; the library default)
H32 H with float32 pair geometry (``solver.neighbours.dtype = float32``)
I  + ``r`` only when read (the Gaussian's terms use ``r²``),
     the compacted ``i`` keeps its runs (``SortedIndex.compress_runs``), the
     gradient scatter as ``(s·F)·dx`` without a ∇W array, the artificial
     viscosity with two passes fewer (−αh applied per particle); the default
I32 I with ``precision="float32"``: per-particle values are cast before the
     gathers, so every pair quantity is float32 (H32 gathered in float64)

(Levels B–H share today's ``NeighbourSearch.geometry``, whose i-side gathers
are ``np.repeat`` over the sorted runs; the force classes, kernel factor and
scatters are patched back for A–E.)

plus: D0 = D with ``skin = 0`` (no Verlet reuse: a tree rebuild every step),
E = D with float32 geometry, and the numba backend. Variants are timed
round-robin (one block of steps each per round) so that load on a shared
machine hits all of them alike; medians are quoted.

Run: ``python benchmarks/numpy_ladder.py [--rounds 7] [--steps 4] [--csv out.csv]``
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import sys
import time

import numpy as np

import sphlab
import sphlab._scatter as sc
import sphlab.boundaries as bnd_mod
import sphlab.context as ctx_mod
import sphlab.solver as solver_mod
import sphlab.density as dens_mod
import sphlab.forces.pressure as pres_mod
import sphlab.forces.viscosity as visc_mod
import sphlab.neighbours as nbm
from sphlab.bench import block_solver


# --- the implementation the project started with -----------------------------------------------

class _OldPairGroup(nbm.PairGroup):
    """PairGroup with the original kernel and gradient evaluation."""

    def _kernel(self):
        self._W = self.kernel.value(self.r)
        self._dWdr = self.kernel.derivative(self.r)

    @property
    def gradW(self):
        if self._gradW is None:
            with np.errstate(invalid="ignore", divide="ignore"):
                f = np.where(self.r > 0, self.dWdr / np.where(self.r > 0, self.r, 1.0), 0.0)
            self._gradW = self.dx * f[:, None]
        return self._gradW


def _old_geometry(self, x, kernel, group):
    i, j = self._cand[group]
    dx = x[i] - x[j]
    self.domain.minimum_image(dx)
    r2 = np.einsum("ij,ij->i", dx, dx)
    keep = np.flatnonzero(r2 < self.cutoffs[group] ** 2)
    return _OldPairGroup(group, i[keep], j[keep], dx[keep], np.sqrt(r2[keep]), kernel)


def _old_scatter_scalar(out, idx, values):
    if idx.size:
        out += np.bincount(idx, weights=values, minlength=out.shape[0])


def _old_scatter_vector(out, idx, values):
    if idx.size:
        n = out.shape[0]
        for k in range(out.shape[1]):
            out[:, k] += np.bincount(idx, weights=values[:, k], minlength=n)


def _old_scatter_pair_vector(out, i, j, f_ij, wi, wj):
    if wi is not None:
        _old_scatter_vector(out, i, f_ij * np.asarray(wi)[:, None])
    if wj is not None:
        _old_scatter_vector(out, j, f_ij * (-np.asarray(wj))[:, None])


def _bincount_only(out, idx, values, sign=1.0):
    sums = np.bincount(idx, weights=values, minlength=out.shape[0])
    if sign > 0:
        out += sums
    else:
        out -= sums


# --- the force classes as they were up to level D ----------------------------------------------

def _d_continuity(self, ctx):
    P = ctx.particles
    drho = np.zeros(P.n)
    for g in self.groups:
        pg = ctx.group(g)
        if pg is None or len(pg) == 0:
            continue
        i, j = pg.i, pg.j
        vdw = np.einsum("ij,ij->i", P.v.take(i, axis=0) - P.v.take(j, axis=0), pg.gradW)
        sc.scatter_scalar(drho, i, P.m[j] * vdw)
        if g == "ff":
            sc.scatter_scalar(drho, j, P.m[i] * vdw)
    drho[ctx.n_fluid:] = 0.0
    return drho


def _d_artificial(self, ctx, acc):
    P = ctx.particles
    h = ctx.kernel.h
    for g in self.groups:
        pg = ctx.group(g)
        if pg is None or len(pg) == 0:
            continue
        i, j = pg.i, pg.j
        vj = P.v.take(j, axis=0) if g == "ff" else ctx.wall_velocity().take(j, axis=0)
        vr = np.einsum("ij,ij->i", P.v.take(i, axis=0) - vj, pg.dx)
        mu = h * vr / (pg.r ** 2 + self.eps * h * h)
        cbar = 0.5 * (ctx.c[i] + ctx.c[j])
        rbar = 0.5 * (P.rho[i] + P.rho[j])
        pi = np.where(vr < 0.0, (-self.alpha * cbar * mu + self.beta * mu * mu) / rbar, 0.0)
        f = pi[:, None] * pg.gradW
        sc.scatter_pair_vector(acc, i, j, f, -P.m[j], -P.m[i] if g == "ff" else None)


def _d_pressure(self, ctx, acc):
    P = ctx.particles
    pr = P.p / P.rho ** 2
    for g in self.groups:
        pg = ctx.group(g)
        if pg is None or len(pg) == 0:
            continue
        i, j = pg.i, pg.j
        f = (pr[i] + pr[j])[:, None] * pg.gradW
        sc.scatter_pair_vector(acc, i, j, f, -P.m[j], -P.m[i] if g == "ff" else None)


def _d_kernel(self):
    """W and dW/dr from one shared exponential (levels B–E)."""
    from sphlab.kernels import Gaussian
    k, r = self.kernel, self.r
    if type(k) is Gaussian:
        q = r / k.h
        e = np.exp(-q * q)
        if q.size and q.max() >= k.q_max:
            e = np.where(q < k.q_max, e, 0.0)
        self._W, self._dWdr = k.sigma * e, (k.sigma / k.h) * (-2.0 * q * e)
    else:
        self._W, self._dWdr = k.value(r), k.derivative(r)


def _d_W(self):
    if self._W is None:
        self._kernel() if isinstance(self, _OldPairGroup) else _d_kernel(self)
    return self._W


def _d_dWdr(self):
    if self._dWdr is None:
        self._kernel() if isinstance(self, _OldPairGroup) else _d_kernel(self)
    return self._dWdr


def _d_F(self):
    """(dW/dr)/r by a division (levels B–E)."""
    if self._F is None:
        f = np.zeros_like(self.r)
        np.divide(self.dWdr, self.r, out=f, where=self.r > 0)
        self._F = f
    return self._F


# --- the state of level H -------------------------------------------------------

def _h_geometry(self, x, kernel, group):
    """Level-H geometry: r = sqrt(r²) eagerly, compacted i re-searched for its runs."""
    i, j = self._cand[group]
    d = x.shape[1]
    dx = np.empty((d, i.size))
    cached = self._sorted_cand.get(group)
    if cached is None or cached[0] is not i:
        cached = self._sorted_cand[group] = (i, nbm.SortedIndex(i))
    si = cached[1]
    for k in range(d):
        xk = np.ascontiguousarray(x[:, k])
        np.subtract(si.gather(xk), xk.take(j), out=dx[k])
    r2 = dx[0] * dx[0]
    for k in range(1, d):
        r2 += dx[k] * dx[k]
    keep = r2 < self.cutoffs[group] ** 2
    if not keep.all():
        idx = np.flatnonzero(keep)
        i, j, r2 = i.take(idx), j.take(idx), r2.take(idx)
        dx = dx.take(idx, axis=1)
    if self.dtype != np.float64:
        dx = dx.astype(self.dtype)
        r2 = r2.astype(self.dtype)
    return nbm.PairGroup(group, nbm.SortedIndex(i), j, dx.T, np.sqrt(r2), kernel, r2=r2)


def _h_F(self):
    """Level-H Gaussian factor: from r, q = r/h, with the support check."""
    from sphlab.kernels import Gaussian
    if self._F is None:
        if type(self.kernel) is Gaussian:
            k = self.kernel
            q = self.r / k.h
            e = q * q
            np.negative(e, out=e)
            np.exp(e, out=e)
            if q.size and q.max() >= k.q_max:
                e = np.where(q < k.q_max, e, 0.0)
            e *= -2.0 * k.sigma / k.h ** 2
            self._F = e.astype(self.r.dtype, copy=False)
        else:
            f = np.zeros_like(self.r)
            np.divide(self.dWdr, self.r, out=f, where=self.r > 0)
            self._F = f
    return self._F


def _h_scatter_gradient(out, pg, s, mi, mj, symmetric):
    if len(pg) == 0:
        return
    g = pg.gradW
    for k in range(out.shape[1]):
        fk = s * g[:, k]
        sc.scatter_weighted(out[:, k], pg.i, fk, mj, -1.0)
        if symmetric:
            sc.scatter_weighted(out[:, k], pg.j, fk, mi, 1.0)


def _h_av_coefficient(self, ctx, group, pg):
    P = ctx.particles
    h = ctx.kernel.h
    j = pg.j
    vr = np.minimum(ctx.velocity_dot_separation(pg, ghost=group != "ff"), 0.0)
    den = pg.r2 + self.eps * h * h
    mu = vr
    mu *= h
    mu /= den
    s = ctx.gather_i(pg, ctx.c)
    s += ctx.c.take(j)
    s *= -self.alpha
    if self.beta:
        s += (2.0 * self.beta) * mu
    s *= mu
    rbar = ctx.gather_i(pg, P.rho)
    rbar += P.rho.take(j)
    s /= rbar
    return s


def _h_gather_i(pg, a):
    i = pg.i
    return i.gather(a) if hasattr(i, "gather") else np.asarray(a).take(i)


def _h_gather_j(pg, a):
    return np.asarray(a).take(pg.j)


@contextlib.contextmanager
def patched(level: str):
    """Monkeypatch the library to the state of ladder ``level``."""
    saved = []

    def setattr_(obj, name, value):
        # a class attribute is saved as stored (a staticmethod stays one when it is put back)
        raw = obj.__dict__[name] if isinstance(obj, type) and name in obj.__dict__ else getattr(obj, name)
        saved.append((obj, name, raw))
        setattr(obj, name, value)
    try:
        if level == "A":
            setattr_(nbm.NeighbourSearch, "geometry", _old_geometry)
        if level in ("A", "B"):
            setattr_(sc, "scatter_pair_vector", _old_scatter_pair_vector)
            setattr_(sc, "scatter_scalar", _old_scatter_scalar)
            setattr_(bnd_mod, "scatter_scalar", _old_scatter_scalar)
            setattr_(bnd_mod, "scatter_vector", _old_scatter_vector)
        if level == "C":
            setattr_(sc, "_sum_into", _bincount_only)
        if level in ("A", "B", "C", "D", "D0", "E"):
            setattr_(nbm.PairGroup, "W", property(_d_W))
            setattr_(nbm.PairGroup, "dWdr", property(_d_dWdr))
            setattr_(nbm.PairGroup, "F", property(_d_F))
            setattr_(dens_mod.ContinuityDensity, "update", _d_continuity)
            setattr_(visc_mod.ArtificialViscosity, "accelerate", _d_artificial)
            setattr_(pres_mod.PressureGradient, "accelerate", _d_pressure)
        if level not in ("I", "I32", "N"):      # every level before I
            setattr_(nbm.NeighbourSearch, "geometry", _old_geometry if level == "A" else _h_geometry)
            setattr_(ctx_mod.StepContext, "gather_i", staticmethod(_h_gather_i))
            setattr_(ctx_mod.StepContext, "gather_j", staticmethod(_h_gather_j))
            setattr_(solver_mod, "scatter_gradient", _h_scatter_gradient)
            setattr_(sc, "scatter_gradient", _h_scatter_gradient)
            setattr_(visc_mod.ArtificialViscosity, "coefficient", _h_av_coefficient)
            if level in ("G", "H", "H32"):
                setattr_(nbm.PairGroup, "F", property(_h_F))
        yield
    finally:
        for obj, name, value in reversed(saved):
            setattr(obj, name, value)


VARIANTS = [
    ("A", "baseline (start of the project)", {}),
    ("B", "+ per-component gathers, column-major geometry, shared exp", {}),
    ("C", "+ scatters without (n_pairs, d) temporaries", {}),
    ("D", "+ reduceat on the sorted i index, take() row gathers", {}),
    ("D0", "D without Verlet reuse (skin = 0: rebuild every step)", {"skin": 0.0}),
    ("E", "D + float32 pair geometry", {"float32": True}),
    ("G", "+ shared per-evaluation gathers and v.x, Gaussian factor, min()", {"fuse": False}),
    ("H", "+ pressure and AV fused in one scatter", {}),
    ("H32", "H + float32 pair geometry", {"float32": True}),
    ("I", "+ r when read, runs kept, (s F) dx, leaner AV (default)", {}),
    ("I32", "I + float32 pair quantities end to end (precision='float32')", {"float32": True}),
]


def build(level: str, opts: dict, backend: str = "numpy"):
    s = block_solver(60, backend=backend)
    if "skin" in opts:
        s.neighbours.skin = opts["skin"]
    if opts.get("float32"):
        s.neighbours.dtype = np.float32
    # levels up to E predate the fused gradient forces
    s.fuse_gradient_forces = level not in ("A", "B", "C", "D", "D0", "E") and opts.get("fuse", True)
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=4, help="steps per timed block")
    ap.add_argument("--csv", default=None)
    ap.add_argument("--no-numba", action="store_true")
    args = ap.parse_args(argv)
    from sphlab.backends import numba_available
    variants = list(VARIANTS)
    if numba_available() and not args.no_numba:
        variants.append(("N", "numba backend (fused compiled passes)", {"backend": "numba"}))
    solvers = {}
    first = {}
    for level, _, opts in variants:
        with patched(level):
            s = build(level, opts, opts.get("backend", "numpy"))
            first[level] = s.derivatives()[0]
            s.run(n_steps=3)                       # warm-up (compilation, first tree)
        solvers[level] = s
    for level in first:                            # all variants compute the same accelerations
        err = np.abs(first[level] - first["D"]).max() / np.abs(first["D"]).max()
        assert err < (1e-5 if level in ("E", "H32", "I32") else 1e-12), (level, err)
    times = {level: [] for level, _, _ in variants}
    for _ in range(args.rounds):
        for level, _, opts in variants:
            with patched(level):
                s = solvers[level]
                t0 = time.perf_counter()
                s.run(n_steps=args.steps)
                times[level].append((time.perf_counter() - t0) / args.steps)
    med = {k: 1e3 * float(np.median(v)) for k, v in times.items()}
    base = med["A"]
    print(f"reference block: {solvers['A'].n_fluid} fluid particles, "
          f"{2 * len(solvers['D'].ctx.pairs['ff']) / solvers['D'].n_fluid:.0f} neighbours each; "
          f"median of {args.rounds} rounds x {args.steps} steps")
    print(f"{'':4}{'variant':<62}{'ms/step':>9}{'vs prev':>9}{'vs A':>7}")
    rows = []
    prev = None
    for level, label, _ in variants:
        ref = (prev if level in ("B", "C", "D", "G", "H", "I") else
               med["D"] if level in ("D0", "E") else med["H"] if level == "H32" else
               med["I"] if level in ("I32", "N") else None)
        step = "" if ref is None else f"{ref / med[level]:.2f}x"
        print(f"{level:<4}{label:<62}{med[level]:>9.2f}{step:>9}{base / med[level]:>6.2f}x")
        rows.append({"variant": level, "label": label, "ms_per_step": round(med[level], 3),
                     "speedup_vs_previous": None if ref is None else round(ref / med[level], 3),
                     "speedup_vs_baseline": round(base / med[level], 3)})
        if level in ("A", "B", "C", "D", "G", "H", "I"):
            prev = med[level]
    print("(vs prev: B-D, G, H, I against the variant before; D0/E against D; H32 against H; I32/N against I)")
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())

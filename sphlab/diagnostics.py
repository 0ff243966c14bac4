"""Diagnostics the solver runs on itself: the divergence checks after a step, the cohesion check at set-up."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError, ParameterTypeError
from .validation import check_int, check_positive, check_range, check_real

if TYPE_CHECKING:
    from .solver import Solver


class DivergenceCheck:
    """Cheap invariants checked after every (``every``-th) step.

    In this order (the first that fails is reported):

    1. finite fluid positions (m), velocities (m/s), densities and accelerations,
    2. fluid density ratio ρ/ρ0 inside ``rho_ratio``,
    3. fluid speed ``|v|`` below ``max_mach`` · c0,
    4. with ``penetration``: no liquid inside solids. A fluid particle ``i``
       fails when, for a solid ``j`` closer than one spacing ``s_j`` (from the
       solid's mass, ``s_j = (m_j/ρ0)^(1/d)``), it is closer than
       ``min_wall_distance · s_j`` or lies behind the plane through ``x_j``
       normal to the solid's ``normal`` field (i.e. more than half a spacing
       inside the wall face). It reads the ``"fs"`` pair group of the last
       evaluation, so it costs nothing when the scene has no fluid–solid pairs.
       A force that stands for a wall without solid particles (e.g.
       :class:`~sphlab.forces.planar_wall.PlanarWall`) reports its own
       penetrating particles through :meth:`Force.penetrating
       <sphlab.forces.base.Force.penetrating>`.

    Every check is a handful of vectorised reductions over the fluid (and the
    fluid–solid pairs); the full set costs well under 5 % of a step
    (``docs/stability.md``).

    Parameters
    ----------
    rho_ratio : (float, float)
        Allowed range of ρ/ρ0 for fluid particles, ``0 < lo < 1 < hi``.
    max_mach : float
        Largest allowed ``|v|/c0``.
    every : int
        Check every ``every`` steps (1 = every step).
    penetration : bool
        Also check that no liquid is inside a solid.
    min_wall_distance : float
        Fraction of the spacing below which a fluid–solid distance counts as
        penetration, in [0, 1).
    penetration_every : int
        The penetration check runs on every ``penetration_every``-th check
        only (penetration builds up over several steps; with a compiled
        backend the fluid–solid pair geometry is computed for this check alone).
    """

    def __init__(self, rho_ratio=(0.2, 5.0), max_mach: float = 1.0, every: int = 1,
                 penetration: bool = True, min_wall_distance: float = 0.25, penetration_every: int = 10) -> None:
        if isinstance(rho_ratio, (str, bytes)) or not hasattr(rho_ratio, "__len__") or len(rho_ratio) != 2:
            raise ParameterTypeError(f"rho_ratio must be a pair (lo, hi) of numbers, got {rho_ratio!r}")
        lo = check_real("rho_ratio[0]", rho_ratio[0])
        hi = check_real("rho_ratio[1]", rho_ratio[1])
        if not 0 < lo < 1 < hi:
            raise ParameterError(f"rho_ratio must satisfy 0 < lo < 1 < hi, got {tuple(rho_ratio)}")
        self.rho_ratio = (lo, hi)
        self.max_mach = check_positive("max_mach", max_mach)
        self.every = check_int("every", every, 1)
        if not isinstance(penetration, (bool, np.bool_)):
            raise ParameterTypeError(f"penetration must be True or False, got {penetration!r}")
        self.penetration = bool(penetration)
        self.min_wall_distance = check_range("min_wall_distance", min_wall_distance, 0.0, 1.0, hi_open=True)
        self.penetration_every = check_int("penetration_every", penetration_every, 1)

    def __repr__(self) -> str:
        return (f"DivergenceCheck(rho_ratio={self.rho_ratio}, max_mach={self.max_mach:g}, every={self.every}, "
                f"penetration={self.penetration})")

    def __call__(self, solver: "Solver") -> tuple[str, np.ndarray, str, str] | None:
        """The first violated invariant as ``(quantity, particles, detail, hint)``, or ``None``.

        The common case (nothing wrong) costs six NumPy reductions: NaN/inf
        propagate through sums, minima and maxima, so one comparison per
        quantity decides; only a failure runs the detailed diagnosis.
        """
        P = solver.particles
        nf = solver.n_fluid
        rho0 = solver.eos.rho0
        lo, hi = self.rho_ratio
        vmax = self.max_mach * solver.eos.c0
        rho = P.rho[:nf]
        v = P.v[:nf]
        ok = (math.isfinite(P.x[:nf].sum()) and (solver.acc is None or math.isfinite(solver.acc[:nf].sum()))
              and lo * rho0 <= rho.min() and rho.max() <= hi * rho0
              and np.einsum("ij,ij->i", v, v).max() <= vmax * vmax)
        if not ok:
            return self._diagnose(solver)
        if self.penetration and (solver.step_count // self.every) % self.penetration_every == 0:
            idx = self.wall_penetration(solver, self.min_wall_distance)
            if idx is not None and idx.size:
                return ("liquid inside solids", idx,
                        f"{idx.size} fluid particle(s) closer than {self.min_wall_distance:g} spacing to, "
                        "or behind the surface plane of, a solid particle",
                        "reduce the time step, or strengthen the wall (more layers, DummyWall, "
                        "a repulsive wall force)")
        return None

    def _diagnose(self, solver: "Solver") -> tuple[str, np.ndarray, str, str] | None:
        """The detailed, ordered checks (run only when the fast path found something)."""
        P = solver.particles
        nf = solver.n_fluid
        arrays = [("position", P.x[:nf]), ("velocity", P.v[:nf]), ("density", P.rho[:nf])]
        if solver.acc is not None:
            arrays.append(("acceleration", solver.acc[:nf]))
        for name, arr in arrays:
            bad = ~np.isfinite(arr)
            if bad.ndim > 1:
                bad = bad.any(axis=1)
            if bad.any():
                idx = np.flatnonzero(bad)
                return (f"finite {name}", idx, f"{idx.size} fluid particle(s) have NaN/inf {name}",
                        "reduce the time step")
        rho0 = solver.eos.rho0
        lo, hi = self.rho_ratio
        ratio = P.rho[:nf] / rho0
        rmin, rmax = float(ratio.min()), float(ratio.max())
        if rmin < lo or rmax > hi:
            idx = np.flatnonzero((ratio < lo) | (ratio > hi))
            hint = "reduce the time step or increase the sound speed c0"
            if solver.step_count <= 1:          # wrong from the start: no time step could have caused it
                hint = ("the densities are out of range from the first step: check the kernel's h against the "
                        "particle spacing (h = 1.3 L0 or 3 L0 for the Gaussian) and the masses (rho = sum m W)")
            return ("density ratio", idx, f"rho/rho0 spans [{rmin:.4g}, {rmax:.4g}], allowed [{lo:g}, {hi:g}]",
                    hint)
        vmax = self.max_mach * solver.eos.c0
        speed2 = np.einsum("ij,ij->i", P.v[:nf], P.v[:nf])
        idx = np.flatnonzero(speed2 > vmax * vmax)
        if idx.size:
            return ("speed", idx,
                    f"max |v| = {math.sqrt(float(speed2.max())):.4g} m/s exceeds {self.max_mach:g} c0 = {vmax:.4g} m/s",
                    "reduce the time step or increase the sound speed c0")
        return None   # a sum overflowed to inf on finite values: not a failure

    @staticmethod
    def wall_penetration(solver: "Solver", min_wall_distance: float = 0.25) -> np.ndarray | None:
        """Fluid particles inside solids (see :class:`DivergenceCheck`); ``None`` when not checkable.

        Uses the ``"fs"`` pair group of the solver's last evaluation and the solid
        ``normal`` field (if present; solids without normals get only the distance test).
        """
        own = [idx for idx in (f.penetrating(solver) for f in solver.forces) if idx is not None]
        by_pairs = DivergenceCheck._pair_penetration(solver, min_wall_distance)
        if not own:
            return by_pairs
        found = np.concatenate(own + ([] if by_pairs is None else [by_pairs])).astype(np.int64)
        return np.unique(found)

    @staticmethod
    def _pair_penetration(solver: "Solver", min_wall_distance: float) -> np.ndarray | None:
        ctx = solver.ctx
        fs = ctx.group("fs") if ctx is not None else None
        if fs is None or len(fs) == 0:
            return None
        P = solver.particles
        nf = solver.n_fluid
        cache = getattr(solver, "_wall_spacing", None)
        if cache is None or cache.shape != (P.n - nf,):
            cache = (P.m[nf:] / solver.eos.rho0) ** (1.0 / P.dim)
            solver._wall_spacing = cache
        smax = float(cache.max())
        k = np.flatnonzero(fs.r < smax)
        if k.size == 0:
            return np.zeros(0, np.int64)
        i, j, r = fs.i[k], fs.j[k], fs.r[k]
        s = cache[j - nf]
        near = r < s
        bad = near & (r < min_wall_distance * s)
        nrm = P.fields.get("normal")
        if nrm is not None and nrm.shape == P.x.shape:
            behind = np.einsum("ij,ij->i", fs.dx[k], nrm[j]) < 0.0
            bad |= near & behind
        return np.unique(i[bad])


def check_cohesion(forces) -> None:
    """Refuse a liquid pair force that asks for attraction (D > 0) but is no cohesion.

    A cohesion force (paper Eq. 13) repels at short range and attracts beyond.
    With ``h1 >= h2`` (scene parameters ``pair_k1 >= pair_k2``) the repulsion
    covers the attraction at every distance, and with a short attractive
    range the force attracts at short range and repels beyond (particles
    clump): either way the run would not simulate a liquid with surface
    tension, so it is refused.
    """
    from .forces.pairwise import PairwiseForce
    for f in forces:
        if not (isinstance(f, PairwiseForce) and f.alpha1 > 0 and f.D > 0):
            continue
        pot = f.potential
        r = np.linspace(1e-3, 0.999, 999) * pot.range
        force = -pot.du(r)
        tol = 1e-9 * float(np.max(np.abs(force)))
        what = ""
        if force[0] < -tol:
            what = "attracts at short range and repels beyond it (particles would clump)"
        elif not np.any(force < -tol):
            what = "repels at every distance (no cohesion)"
        if what:
            raise ParameterError(
                f"{type(f).__name__}: with {pot!r} the pair "
                f"force {what}; a cohesion repels at short range and attracts beyond: it needs h2 > h1 (scene "
                "parameters pair_k2 > pair_k1)")

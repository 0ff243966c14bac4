"""The per-step context handed to densities, boundaries and forces."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .eos import EquationOfState
from .kernels import Kernel
from .neighbours import PairGroup
from .particles import Particles


@dataclass
class StepContext:
    """Everything a force may read during one evaluation.

    Pair quantities several terms read — the masses ``m_i, m_j`` and the
    velocity differences ``v_i − v_j`` of a group — are gathered once per
    evaluation by :meth:`pair_masses` and :meth:`velocity_difference`.

    Attributes
    ----------
    particles : Particles
        Current state (fluids first, then solids).
    pairs : dict[str, PairGroup]
        Pair geometry of the groups some component asked for.
    kernel, eos : Kernel, EquationOfState
    t : float
        Simulated time (s) of this evaluation.
    n_fluid : int
        Fluid particles are ``0 .. n_fluid-1``.
    c : ndarray (n,)
        Local sound speed (m/s).
    cache : dict
        Scratch space valid for this evaluation (e.g. pair forces a
        measurement wants to read back).
    velocity : ndarray (n, d)
        The velocities (m/s) this evaluation saw, copied when the context is
        made: the integrator changes ``particles.v`` after the evaluation
        (kdk: the forces see v_{n+½}, the step ends at v_{n+1}), and a
        measurement of the exerted forces (the mechanical pressure) needs them.
    """

    particles: Particles
    pairs: dict[str, PairGroup]
    kernel: Kernel
    eos: EquationOfState
    t: float
    n_fluid: int
    c: np.ndarray | None = None
    cache: dict = field(default_factory=dict)
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.velocity is None:
            self.velocity = np.array(self.particles.v, copy=True)

    def group(self, name: str) -> PairGroup | None:
        """The pair group ``name`` or ``None`` when it was not built (e.g. no solids)."""
        return self.pairs.get(name)

    def groups(self, names):
        """Yield ``(name, PairGroup)`` for each of ``names`` that was built and holds pairs."""
        for g in names:
            pg = self.pairs.get(g)
            if pg is not None and len(pg):
                yield g, pg

    @property
    def fluid(self) -> slice:
        return slice(0, self.n_fluid)

    def pair_masses(self, pg: PairGroup):
        """``(m_i, m_j)`` of the pairs of ``pg`` in kg (per unit depth in 2D).

        Scalars when every particle has the same mass (the common case: no
        pair-length gather is needed), else arrays of the pair length.
        """
        key = ("masses", pg.name)
        out = self.cache.get(key)
        if out is None:
            m = self.particles.m
            if m.size and m.min() == m.max():
                out = (float(m[0]), float(m[0]))
            else:
                out = (m.take(pg.i), m.take(pg.j))
            self.cache[key] = out
        return out

    def velocity_difference(self, pg: PairGroup, ghost: bool = False) -> np.ndarray:
        """``v_i − v_j`` (m/s) of the pairs of ``pg``, shape (n_pairs, d), column-major.

        ``ghost=True`` uses :meth:`wall_velocity` for ``j`` (what viscous
        terms see at a wall). Gathered per component from contiguous columns
        and cached for this evaluation; :meth:`velocities_changed` drops the
        cache after the integrator changes the velocities.
        """
        key = ("dv", pg.name, bool(ghost))
        out = self.cache.get(key)
        if out is None:
            v = self.particles.v
            vj = self.wall_velocity() if ghost else v
            out = np.empty((v.shape[1], len(pg)), dtype=pg.dx.dtype)  # float32 geometry: float32 too
            for k in range(v.shape[1]):
                np.subtract(self.gather_i(pg, v[:, k]), self.gather_j(pg, vj[:, k]), out=out[k])
            out = out.T
            self.cache[key] = out
        return out

    def velocity_dot_separation(self, pg: PairGroup, ghost: bool = False) -> np.ndarray:
        """``(v_i − v_j)·(x_i − x_j)`` (m²/s) of the pairs of ``pg``, cached like :meth:`velocity_difference`.

        The continuity equation (Eq. 3: ``v_ij·∇_i W_ij = F_ij v_ij·x_ij``) and
        the artificial viscosity (Eq. 12's ``v_ij·r_ij``) both read it.
        """
        key = ("dv", pg.name, bool(ghost), "dot")
        out = self.cache.get(key)
        if out is None:
            dv = self.velocity_difference(pg, ghost)
            out = dv[:, 0] * pg.dx[:, 0]
            for k in range(1, dv.shape[1]):
                out += dv[:, k] * pg.dx[:, k]
            self.cache[key] = out
        return out

    @staticmethod
    def _in_pair_precision(pg: PairGroup, a) -> np.ndarray:
        """A per-particle float array in the pair geometry's precision (a no-op in float64)."""
        a = np.asarray(a)
        dt = pg.dx.dtype
        return a.astype(dt) if a.dtype != dt and a.dtype.kind == "f" else a

    @staticmethod
    def gather_i(pg: PairGroup, a: np.ndarray) -> np.ndarray:
        """``a[i]`` over the pairs of ``pg`` for a per-particle 1D ``a`` (fast path for a sorted ``i``).

        Float values come back in the pair precision (``float32`` geometry:
        the cast is made on the n particles, not on the pairs).
        """
        a = StepContext._in_pair_precision(pg, a)
        i = pg.i
        return i.gather(a) if hasattr(i, "gather") else a.take(i)

    @staticmethod
    def gather_j(pg: PairGroup, a: np.ndarray) -> np.ndarray:
        """``a[j]`` over the pairs of ``pg`` for a per-particle 1D ``a``, in the pair precision."""
        return StepContext._in_pair_precision(pg, a).take(pg.j)

    def velocities_changed(self) -> None:
        """Forget the cached velocity differences (call after changing ``particles.v``)."""
        for key in [k for k in self.cache if isinstance(k, tuple) and k and k[0] == "dv"]:
            del self.cache[key]

    def wall_velocity(self) -> np.ndarray:
        """Velocity solids show to viscous forces: the no-slip ghost velocity if a wall set it."""
        return self.particles.fields.get("u_wall", self.particles.v)

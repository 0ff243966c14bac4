"""Symmetric SPH pressure gradient (paper Eq. 9)."""
from __future__ import annotations

from .base import GradientForce


class PressureGradient(GradientForce):
    """Momentum-conserving pressure force, paper Eq. 9 (Monaghan 1992).

    ``dv_i/dt = −Σ_j m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W_ij``

    Parameters
    ----------
    solids : bool
        Include fluid–solid pairs (needs a wall treatment that gives solids a
        pressure, e.g. :class:`~sphlab.boundaries.DummyWall`). With the paper's
        repulsive-wall model, solids stay out of the pressure sum.
    """

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    def coefficient(self, ctx, group, pg):
        P = ctx.particles
        key = ("p/rho^2",)
        pr = ctx.cache.get(key)
        if pr is None:
            pr = ctx.cache[key] = P.p / P.rho ** 2
        s = ctx.gather_i(pg, pr)
        s += ctx.gather_j(pg, pr)
        return s

    def __repr__(self) -> str:
        return f"PressureGradient(solids={self.solids})"

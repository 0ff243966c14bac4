"""Symmetric SPH pressure gradient (paper Eq. 9)."""
from __future__ import annotations

from .base import PairForce


class PressureGradient(PairForce):
    """Momentum-conserving pressure force, paper Eq. 9 (Monaghan 1992).

    ``dv_i/dt = −Σ_j m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W_ij``,  ``∇_i W_ij = F_ij x_ij``

    Parameters
    ----------
    solids : bool
        Include fluid–solid pairs (needs a wall treatment that gives solids a
        pressure, e.g. :class:`~sphlab.boundaries.DummyWall`). With the paper's
        repulsive-wall model, solids stay out of the pressure sum.
    """

    along = ("x",)
    #: P/ρ² (Pa m^(2d)/kg²), once per particle rather than once per pair
    particle_terms = {"p_rho2": lambda p, rho: p / rho ** 2}

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @staticmethod
    def pair(m_j, p_rho2_i, p_rho2_j, F):
        return -m_j * (p_rho2_i + p_rho2_j) * F

    def __repr__(self) -> str:
        return f"PressureGradient(solids={self.solids})"

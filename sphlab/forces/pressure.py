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

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @staticmethod
    def pair(m_j, p_i, rho_i, p_j, rho_j, F):
        return -m_j * (p_i / rho_i ** 2 + p_j / rho_j ** 2) * F

    def __repr__(self) -> str:
        return f"PressureGradient(solids={self.solids})"

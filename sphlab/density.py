"""Density: summation (paper Eq. 8) or continuity (paper Eq. 3)."""
from __future__ import annotations

from abc import ABC

import numpy as np



class DensityModel(ABC):
    """How fluid densities are obtained each evaluation: a pair function summed per particle.

    The ``pair`` function is read like a force's (argument names declare
    what it reads, :mod:`sphlab.forces.base`) and returns a scalar; over
    fluid–fluid pairs ``j`` receives the same function with ``i`` and ``j``
    exchanged. Both engines evaluate it.
    """

    groups: tuple = ("ff",)
    #: True when ρ is a state variable advanced by the integrator
    evolves: bool = False

    @staticmethod
    def pair(*args):  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def self_term(self, particles, kernel) -> np.ndarray | None:
        """A per-particle part added to the pair sum (None: none)."""
        return None


class SummationDensity(DensityModel):
    """ρ_i = Σ_j m_j W_ij including the self term m_i W(0) (paper Eq. 8).

    Parameters
    ----------
    solids : bool
        Let solid (dummy) particles contribute their mass to the fluid's sum,
        which removes the density deficit of fluid next to a wall.
    """

    evolves = False

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @staticmethod
    def pair(m_j, W):
        return m_j * W

    def self_term(self, particles, kernel):
        return particles.m * kernel.w0()

    def __repr__(self) -> str:
        return f"SummationDensity(solids={self.solids})"


class ContinuityDensity(DensityModel):
    """dρ_i/dt = Σ_j m_j v_ij·∇_i W_ij (paper Eq. 3, SPH form), with ∇_i W_ij = F x_ij.

    Parameters
    ----------
    solids : bool
        Include fluid–solid pairs (solids with their own velocity).
    """

    evolves = True

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @staticmethod
    def pair(m_j, vx, F):
        return m_j * vx * F

    def __repr__(self) -> str:
        return f"ContinuityDensity(solids={self.solids})"


def make_density(name, solids: bool = False) -> DensityModel:
    """A density model by name (or a DensityModel instance, returned as is).

    ``"summation"``/``"continuity"``; the suffix ``"_solids"`` lets solid
    particles take part (e.g. ``"continuity_solids"``).
    """
    if isinstance(name, DensityModel):
        return name
    from .validation import check_choice
    check_choice("density", name, ("summation", "continuity", "summation_solids", "continuity_solids"))
    base, _, tail = name.partition("_")
    solids = solids or tail == "solids"
    return SummationDensity(solids) if base == "summation" else ContinuityDensity(solids)

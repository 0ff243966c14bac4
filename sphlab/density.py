"""Density: summation (paper Eq. 8) or continuity (paper Eq. 3)."""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ._scatter import scatter_weighted


class DensityModel(ABC):
    """How fluid densities are obtained each evaluation."""

    groups: tuple = ("ff",)
    #: True when ρ is a state variable advanced by the integrator
    evolves: bool = False

    @abstractmethod
    def update(self, ctx) -> np.ndarray | None:
        """Set ``ctx.particles.rho`` for fluids (summation) or return dρ/dt (continuity)."""


class SummationDensity(DensityModel):
    """ρ_i = Σ_j m_j W_ij including the self term (paper Eq. 8).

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

    def update(self, ctx):
        P = ctx.particles
        nf = ctx.n_fluid
        rho = np.zeros(P.n)
        rho[:nf] = P.m[:nf] * ctx.kernel.w0()
        for g, pg in ctx.groups(self.groups):
            mi, mj = ctx.pair_masses(pg)
            scatter_weighted(rho, pg.i, pg.W, mj, 1.0)
            if g == "ff":
                scatter_weighted(rho, pg.j, pg.W, mi, 1.0)
        P.rho[:nf] = rho[:nf]
        return None

    def __repr__(self) -> str:
        return f"SummationDensity(solids={self.solids})"


class ContinuityDensity(DensityModel):
    """dρ_i/dt = Σ_j m_j (v_i − v_j)·∇_i W_ij (paper Eq. 3, SPH form).

    Parameters
    ----------
    solids : bool
        Include fluid–solid pairs (solids with their own velocity).
    """

    evolves = True

    def __init__(self, solids: bool = False) -> None:
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    def update(self, ctx):
        P = ctx.particles
        drho = np.zeros(P.n)
        for g, pg in ctx.groups(self.groups):
            vdw = ctx.velocity_dot_separation(pg) * pg.F          # v_ij·∇_i W_ij = F v_ij·x_ij
            mi, mj = ctx.pair_masses(pg)
            scatter_weighted(drho, pg.i, vdw, mj, 1.0)
            if g == "ff":
                scatter_weighted(drho, pg.j, vdw, mi, 1.0)
        drho[ctx.n_fluid:] = 0.0
        return drho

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

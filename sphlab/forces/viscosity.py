"""Artificial (Monaghan) and laminar (Morris) viscosity."""
from __future__ import annotations

import numpy as np

from .._scatter import scatter_pair_weighted
from ..validation import check_nonnegative, check_positive
from .base import Force, GradientForce


class ArtificialViscosity(GradientForce):
    """Monaghan artificial viscosity, paper Eqs. 10–12.

    ``dv_i/dt = −Σ_j m_j Π_ij ∇_i W_ij`` with
    ``Π_ij = (−α c̄_ij μ_ij + β μ_ij²)/ρ̄_ij`` for ``v_ij·r_ij < 0`` (else 0),
    ``μ_ij = h v_ij·r_ij / (r_ij² + ε h²)``.

    Parameters
    ----------
    alpha, beta : float
        Linear and quadratic coefficients (the paper: α = 1, β = 0).
    eps : float
        Regularisation ε (0.01, paper Eq. 12).
    solids : bool
        Also act across fluid–solid pairs (using the wall's velocity).
    """

    def __init__(self, alpha: float = 1.0, beta: float = 0.0, eps: float = 0.01, solids: bool = False) -> None:
        self.alpha = check_nonnegative("alpha", alpha)
        self.beta = check_nonnegative("beta", beta)
        self.eps = check_positive("eps", eps)
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @property
    def active(self) -> bool:
        return self.alpha > 0 or self.beta > 0

    def coefficient(self, ctx, group, pg):
        P = ctx.particles
        h = ctx.kernel.h
        # only approaching pairs (v_ij·r_ij < 0) are damped: min(v·r, 0) makes the others 0
        m = np.minimum(ctx.velocity_dot_separation(pg, ghost=group != "ff"), 0.0)
        m /= pg.r2 + self.eps * h * h            # μ_ij / h (1/s)
        # Π = (−α c̄ μ + β μ²)/ρ̄ with c̄ = (c_i + c_j)/2, ρ̄ = (ρ_i + ρ_j)/2 and μ = h·m:
        # Π = m [−α h (c_i + c_j) + 2 β h² m] / (ρ_i + ρ_j); −α h is applied per particle, before the gathers
        ac = ctx.c * (-self.alpha * h)
        s = ctx.gather_i(pg, ac)
        s += ctx.gather_j(pg, ac)
        if self.beta:
            s += (2.0 * self.beta * h * h) * m
        s *= m
        rbar = ctx.gather_i(pg, P.rho)
        rbar += ctx.gather_j(pg, P.rho)          # 2 ρ̄_ij
        s /= rbar
        return s

    def timestep_limit(self, ctx):
        # Monaghan (1992): the AV acts like a kinematic viscosity ν ≈ α h c / 8.
        if self.alpha <= 0:
            return None
        nu = self.alpha * ctx.kernel.h * float(np.max(ctx.c[ctx.fluid])) / 8.0
        return 0.125 * ctx.kernel.h ** 2 / nu

    def __repr__(self) -> str:
        return f"ArtificialViscosity(alpha={self.alpha:g}, beta={self.beta:g}, solids={self.solids})"


class LaminarViscosity(Force):
    """Physical viscosity of Morris, Fox & Zhu (1997), Eq. 4's μ∇²v/ρ term.

    ``dv_i/dt = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (r_ij·∇_i W_ij)/(r_ij² + ε h²) · v_ij``

    Parameters
    ----------
    eta : float
        Dynamic viscosity η (Pa·s), the same for all particles.
    solids : bool
        Include fluid–solid pairs; solids show the velocity ``ctx.wall_velocity()``
        (the no-slip ghost velocity when a :class:`~sphlab.boundaries.DummyWall` is used).
    """

    def __init__(self, eta: float, solids: bool = False, eps: float = 0.01) -> None:
        self.eta = check_nonnegative("eta", eta, "Pa s")
        self.eps = check_positive("eps", eps)
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @property
    def active(self) -> bool:
        return self.eta > 0

    def accelerate(self, ctx, acc):
        P = ctx.particles
        h = ctx.kernel.h
        for g, pg in ctx.groups(self.groups):
            i, j = pg.i, pg.j
            rdw = pg.r2 * pg.F                       # r_ij·∇_i W_ij = F r²
            s = 2.0 * self.eta / (P.rho.take(i) * P.rho.take(j)) * rdw / (pg.r ** 2 + self.eps * h * h)
            f = s[:, None] * ctx.velocity_difference(pg, ghost=g != "ff")
            mi, mj = ctx.pair_masses(pg)
            scatter_pair_weighted(acc, pg, f, mi, mj, symmetric=g == "ff")

    def timestep_limit(self, ctx):
        rho0 = ctx.eos.rho0
        return 0.125 * ctx.kernel.h ** 2 * rho0 / self.eta

    def __repr__(self) -> str:
        return f"LaminarViscosity(eta={self.eta:g} Pa s, solids={self.solids})"

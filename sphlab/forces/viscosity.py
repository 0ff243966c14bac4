"""Artificial (Monaghan) and laminar (Morris) viscosity."""
from __future__ import annotations

import numpy as np

from .._scatter import scatter_pair_weighted
from ..validation import check_int, check_nonnegative, check_positive
from .base import Force, GradientForce


def av_shear_viscosity(alpha: float, h: float, c: float, rho0: float, dim: int = 2) -> float:
    """Shear viscosity η (Pa·s) of :class:`ArtificialViscosity` (β = 0) in the continuum limit.

    ``η = ρ0 α h c / (4 (d + 2))``: ρ0 α h c/16 in 2D, /20 in 3D. Monaghan's
    familiar ``ν = α h c/(2(d + 2))`` (α h c/8 in 2D; Monaghan 2005) is the
    viscosity of Π applied to *every* pair; Eq. 10 damps only approaching
    pairs (v_ij·r_ij < 0), which in a shear flow are the pairs of half the
    directions, so the shear stress — and η — halves (for any kernel: the
    kernel drops out of the continuum integral when ε → 0). Measured by
    Kolmogorov flow (``sphlab run kolmogorov --set alpha1=0``, docs/model.md §6d):
    within 4 % of this value.

    Parameters
    ----------
    alpha : float
        AV coefficient α, >= 0.
    h : float
        Smoothing length (m), > 0.
    c : float
        Sound speed (m/s), > 0.
    rho0 : float
        Density (kg/m^d), > 0.
    dim : int
        2 or 3.
    """
    d = check_int("dim", dim, 2, 3)
    return (check_positive("rho0", rho0, "kg/m^d") * check_nonnegative("alpha", alpha) * check_positive("h", h, "m")
            * check_positive("c", c, "m/s") / (4.0 * (d + 2)))


def av_alpha_for_viscosity(eta: float, h: float, c: float, rho0: float, dim: int = 2) -> float:
    """The AV coefficient α whose shear viscosity (:func:`av_shear_viscosity`) is ``eta`` (Pa·s, >= 0)."""
    return check_nonnegative("eta", eta, "Pa s") / av_shear_viscosity(1.0, h, c, rho0, dim)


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
        # ν = α h c/8, the viscosity of Π on every pair (twice the shear viscosity of the switched form,
        # av_shear_viscosity): a conservative bound, since a compression damps every approaching direction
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
        for g, pg in ctx.groups(self.groups):
            f = self._coefficient(ctx, pg)[:, None] * ctx.velocity_difference(pg, ghost=g != "ff")
            mi, mj = ctx.pair_masses(pg)
            scatter_pair_weighted(acc, pg, f, mi, mj, symmetric=g == "ff")

    def _coefficient(self, ctx, pg) -> np.ndarray:
        """``s_ij = (μ_i + μ_j)/(ρ_i ρ_j) · r_ij·∇_i W_ij / (r_ij² + ε h²)`` of the pairs of ``pg``."""
        P = ctx.particles
        h = ctx.kernel.h
        # r_ij·∇_i W_ij = F r²
        return 2.0 * self.eta / (P.rho.take(pg.i) * P.rho.take(pg.j)) * pg.r2 * pg.F / (pg.r2 + self.eps * h * h)

    def pair_virial(self, ctx, pg):
        # F_ij = m_i m_j s_ij v_ij is not central: r_ij·F_ij = m_i m_j s_ij (r_ij·v_ij), the viscous stress's share
        mi, mj = ctx.pair_masses(pg)
        return None, np.asarray(mi) * np.asarray(mj) * self._coefficient(ctx, pg) * ctx.velocity_dot_separation(pg)

    def timestep_limit(self, ctx):
        rho0 = ctx.eos.rho0
        return 0.125 * ctx.kernel.h ** 2 * rho0 / self.eta

    def __repr__(self) -> str:
        return f"LaminarViscosity(eta={self.eta:g} Pa s, solids={self.solids})"

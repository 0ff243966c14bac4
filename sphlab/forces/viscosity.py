"""Artificial (Monaghan) and laminar (Morris) viscosity."""
from __future__ import annotations

import numpy as np

from ..validation import check_int, check_nonnegative, check_positive
from .base import PairForce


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


class ArtificialViscosity(PairForce):
    """Monaghan artificial viscosity, paper Eqs. 10–12.

    ``dv_i/dt = −Σ_j m_j Π_ij ∇_i W_ij`` with
    ``Π_ij = (−α c̄_ij μ_ij + β μ_ij²)/ρ̄_ij`` for ``v_ij·x_ij < 0`` (else 0),
    ``μ_ij = h v_ij·x_ij / (r_ij² + ε h²)``, ``c̄``, ``ρ̄`` the pair means.

    Parameters
    ----------
    alpha, beta : float
        Linear and quadratic coefficients (the paper: α = 1, β = 0), >= 0.
    eps : float
        Regularisation ε (0.01, paper Eq. 12), > 0.
    solids : bool
        Also act across fluid–solid pairs (with the wall's ghost velocity).
    """

    along = ("x",)
    ghost_velocity = True

    def __init__(self, alpha: float = 1.0, beta: float = 0.0, eps: float = 0.01, solids: bool = False) -> None:
        self.alpha = check_nonnegative("alpha", alpha)
        self.beta = check_nonnegative("beta", beta)
        self.eps = check_positive("eps", eps)
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @property
    def active(self) -> bool:
        return self.alpha > 0 or self.beta > 0

    @staticmethod
    def pair(m_j, c_i, c_j, rho_i, rho_j, vx, r2, F, h, alpha, beta, eps):
        mu = h * np.minimum(vx, 0.0) / (r2 + eps * h * h)        # only approaching pairs are damped
        Pi = (-alpha * 0.5 * (c_i + c_j) * mu + beta * mu * mu) / (0.5 * (rho_i + rho_j))
        return -m_j * Pi * F

    def timestep_limit(self, ctx):
        # ν = α h c/8, the viscosity of Π on every pair (twice the shear viscosity of the switched form,
        # av_shear_viscosity): a conservative bound, since a compression damps every approaching direction
        if self.alpha <= 0:
            return None
        nu = self.alpha * ctx.kernel.h * float(np.max(ctx.c[ctx.fluid])) / 8.0
        return 0.125 * ctx.kernel.h ** 2 / nu

    def __repr__(self) -> str:
        return f"ArtificialViscosity(alpha={self.alpha:g}, beta={self.beta:g}, solids={self.solids})"


class LaminarViscosity(PairForce):
    """Physical viscosity of Morris, Fox & Zhu (1997), Eq. 4's μ∇²v/ρ term.

    ``dv_i/dt = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (x_ij·∇_i W_ij)/(r_ij² + ε h²) · v_ij``

    Parameters
    ----------
    eta : float
        Dynamic viscosity η (Pa·s), the same for all particles, >= 0.
    solids : bool
        Include fluid–solid pairs; solids show their ghost velocity ``u_wall``
        where a :class:`~sphlab.boundaries.DummyWall` sets one.
    eps : float
        Regularisation ε, > 0.
    """

    along = ("v",)
    ghost_velocity = True

    def __init__(self, eta: float, solids: bool = False, eps: float = 0.01) -> None:
        self.eta = check_nonnegative("eta", eta, "Pa s")
        self.eps = check_positive("eps", eps)
        self.solids = bool(solids)
        self.groups = ("ff", "fs") if self.solids else ("ff",)

    @property
    def active(self) -> bool:
        return self.eta > 0

    @staticmethod
    def pair(m_j, rho_i, rho_j, r2, F, h, eta, eps):
        # x_ij·∇_i W_ij = F r²
        return m_j * 2.0 * eta / (rho_i * rho_j) * F * r2 / (r2 + eps * h * h)

    def timestep_limit(self, ctx):
        return 0.125 * ctx.kernel.h ** 2 * ctx.eos.rho0 / self.eta

    def __repr__(self) -> str:
        return f"LaminarViscosity(eta={self.eta:g} Pa s, solids={self.solids})"

"""Interfacial viscous force between liquid and solid particles (paper Eqs. 16–19).

For a liquid particle ``i`` and each solid particle ``j`` with ``r_ij <= L0``:

``F_ij = −S · η* · Δv_t / (L0/2)``                                    (Eq. 19)

with ``S`` the liquid–solid contact area of the pair (``L0`` in 2D, per
unit depth; ``L0²`` in 3D), ``Δv_t`` the relative tangential velocity of
``i`` with respect to ``j`` — tangent to the local wall, i.e. with the
component along the solid's unit ``normal`` removed — and ``η*`` the
interfacial (apparent) viscosity. With a slip length ``L_s`` (Eq. 18):

``η* = η · L0 / (L0 + 2 L_s)``.

The force enters Eq. 20 as ``F_ij/m_i``; solids are not moved.

Units: η, η* in Pa·s, L0 and L_s in m, velocities in m/s, F in N/m (2D, per
unit depth) or N (3D), accelerations in m/s².
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..validation import check_nonnegative, check_positive
from .base import SUM_MAX, PairForce


def slip_to_eta_star(eta: float, L0: float, Ls: float) -> float:
    """Interfacial viscosity η* = η·L0/(L0 + 2 L_s) (paper Eq. 18), Pa·s.

    Parameters
    ----------
    eta : float
        Bulk dynamic viscosity η (Pa·s), >= 0.
    L0 : float
        Particle spacing (m), > 0.
    Ls : float
        Slip length (m), >= 0 (0: no slip, η* = η).
    """
    eta = check_nonnegative("eta", eta, "Pa s")
    L0 = check_positive("L0", L0, "m")
    Ls = check_nonnegative("Ls", Ls, "m")
    return eta * L0 / (L0 + 2.0 * Ls)


def eta_star_to_slip(eta: float, eta_star: float, L0: float) -> float:
    """Slip length L_s = L0 (η/η* − 1)/2 (m), the inverse of :func:`slip_to_eta_star`.

    Parameters
    ----------
    eta : float
        Bulk viscosity η (Pa·s), > 0.
    eta_star : float
        Interfacial viscosity η* (Pa·s), in (0, η] (η* > η would need a negative slip length).
    L0 : float
        Particle spacing (m), > 0.
    """
    eta = check_positive("eta", eta, "Pa s")
    eta_star = check_positive("eta_star", eta_star, "Pa s")
    L0 = check_positive("L0", L0, "m")
    if eta_star > eta:
        raise ParameterError(f"eta_star = {eta_star:g} Pa s exceeds eta = {eta:g} Pa s: that needs a negative "
                             f"slip length (valid range: (0, {eta:g}] Pa s)")
    return 0.5 * L0 * (eta / eta_star - 1.0)


def drag_rate(m_i, m_j, eta_star, L0, rho0, area_exp, S_scale):
    """Eq. 19's ``S_j η*/(L0/2)/m_i`` (1/s), with ``S_j = S_scale·(m_j/ρ0)^area_exp``: F_ij/m_i = −rate·Δv_t."""
    return S_scale * (m_j / rho0) ** area_exp * eta_star / (0.5 * L0) / m_i


class InterfacialViscosity(PairForce):
    """Interfacial viscous force of paper Eq. 19 on liquid particles next to solids.

    Parameters
    ----------
    eta_star : float
        Interfacial viscosity η* (Pa·s), >= 0. Table 1: 0.0006 … 0.009. With 0
        the force is inactive: the solver drops it and builds no pairs for it.
    L0 : float
        Liquid particle spacing (m), > 0: the interaction radius, the shear
        thickness ``L0/2`` and the contact area ``L0^(d−1)`` of Eq. 19.
    area_weighting : bool
        Scale each pair's contact area by the solid's own spacing,
        ``S_j = s_j^(d−1)`` with ``s_j = (m_j/ρ0)^(1/d)``, so that a wall
        sampled finer than ``L0`` exerts the same total shear (default True;
        for solids at spacing ``L0`` it is exactly Eq. 19).

    Notes
    -----
    The solids' velocities are ``particles.v`` (e.g. set by a
    :class:`~sphlab.boundaries.MovingWall`); each solid needs a unit
    ``normal`` field (:func:`~sphlab.particles.wall_layers` stores it).
    """

    groups = ("fs",)
    along = ("v", "n")
    dt_reduce = SUM_MAX

    def __init__(self, eta_star: float, L0: float, area_weighting: bool = True) -> None:
        self.eta_star = check_nonnegative("eta_star", eta_star, "Pa s")
        self.L0 = check_positive("L0", L0, "m")
        self.area_weighting = bool(area_weighting)
        # S_j = S_scale·(m_j/ρ0)^area_exp: s_j^(d−1) with s_j = (m_j/ρ0)^(1/d) (area weighting) or L0^(d−1)
        self.area_exp = 0.0
        self.S_scale = 1.0
        self.rho0 = 1.0

    @classmethod
    def from_slip_length(cls, eta: float, L0: float, Ls: float, **kw) -> "InterfacialViscosity":
        """Build with ``η* = η·L0/(L0 + 2 L_s)`` (Eq. 18)."""
        return cls(slip_to_eta_star(eta, L0, Ls), L0, **kw)

    @property
    def active(self) -> bool:
        return self.eta_star > 0

    @property
    def pair_cut(self) -> float:
        """Largest pair distance (m) the force acts on: L0, plus 1e-9 relative so that solids at
        exactly r = L0 (Eq. 19's "<=", e.g. a lattice) count whichever way r rounds."""
        return self.L0 * (1.0 + 1e-9)

    def cutoff(self, kernel) -> float:
        return self.pair_cut

    def setup(self, particles, kernel, eos) -> None:
        if particles.n_solid == 0:
            return
        nrm = particles.fields.get("normal")
        if nrm is None:
            raise ParameterError("InterfacialViscosity needs a 'normal' field on the solid particles "
                                 "(unit vector into the liquid; see sphlab.particles.wall_layers)")
        d = particles.dim
        solid = particles.is_solid
        nn = np.linalg.norm(np.asarray(nrm, dtype=float)[solid], axis=1)
        if np.any(np.abs(nn - 1.0) > 1e-6):
            raise ParameterError("the 'normal' field of every solid particle must be a unit vector")
        self.rho0 = float(eos.rho0)
        self.area_exp = (d - 1) / d if self.area_weighting else 0.0
        self.S_scale = 1.0 if self.area_weighting else self.L0 ** (d - 1)

    @staticmethod
    def pair(m_i, m_j, vn, eta_star, L0, rho0, area_exp, S_scale):
        # a_ij = −k Δv_t with Δv_t = v_ij − (v_ij·n_j) n_j: coefficients of v_ij and n_j
        k = drag_rate(m_i, m_j, eta_star, L0, rho0, area_exp, S_scale)
        return -k, k * vn

    @staticmethod
    def dt_pair(m_i, m_j, eta_star, L0, rho0, area_exp, S_scale):
        return drag_rate(m_i, m_j, eta_star, L0, rho0, area_exp, S_scale)

    def slip_pairs(self, ctx):
        """Liquid indices, solid indices and relative tangential velocities Δv_t (m/s) of Eq. 19's pairs.

        The pairs are the liquid–solid pairs with ``r <= L0``, whatever η* (also 0),
        so a measurement can read how fast the liquid slides along the wall; None
        when there are none.
        """
        fs = ctx.group("fs")
        if fs is None or len(fs) == 0:
            return None
        k = np.flatnonzero(fs.r <= self.pair_cut)             # Eq. 19: r <= L0 (robust to round-off)
        if k.size == 0:
            return None
        P = ctx.particles
        i, j = fs.i[k], fs.j[k]
        n = P.fields["normal"][j]
        dv = P.v[i] - P.v[j]
        return i, j, dv - np.einsum("ij,ij->i", dv, n)[:, None] * n

    def pair_forces(self, ctx):
        """Liquid indices, solid indices and forces on the liquid (N/m in 2D) of Eq. 19's pairs, or None."""
        pairs = self.slip_pairs(ctx)
        if pairs is None:
            return None
        i, j, dvt = pairs
        return i, j, -self.drag_coefficients(j, ctx.particles)[:, None] * dvt

    def contact_weights(self, j: np.ndarray, particles) -> np.ndarray:
        """Each pair's contact area ``S_j`` in units of ``L0^(d−1)`` (1 without ``area_weighting``)."""
        d = particles.dim
        return self.S_scale * (particles.m[j] / self.rho0) ** self.area_exp / self.L0 ** (d - 1)

    def unit_coefficient(self, dim: int) -> float:
        """Eq. 19's ``L0^(d−1) η*/(L0/2)`` for a pair of unit contact weight (N·s/m² in 2D, N·s/m in 3D)."""
        return self.L0 ** (dim - 1) * self.eta_star / (0.5 * self.L0)

    def drag_coefficients(self, j: np.ndarray, particles) -> np.ndarray:
        """Eq. 19's ``S_j η*/(L0/2)`` of pairs with solids ``j``: F = −coef·Δv_t (N·s/m² in 2D, N·s/m in 3D)."""
        return self.contact_weights(j, particles) * self.unit_coefficient(particles.dim)

    def timestep_limit(self, ctx):
        """Explicit drag stability ``Δt <= 0.5/k_max`` with k_max the largest summed drag rate of a particle (1/s)."""
        k = ctx.reduced(self)
        if not k:
            return None
        return 0.5 / k

    def __repr__(self) -> str:
        return f"InterfacialViscosity(eta_star={self.eta_star:g} Pa s, L0={self.L0:g} m)"

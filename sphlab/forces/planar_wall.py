"""A smooth planar wall: the lattice wall's adhesion and repulsion averaged along the wall.

A wall of solid particles (rows of spacing ``s`` at depths ``(k + 1/2)·s``
behind its face, as built by :func:`~sphlab.particles.wall_layers`) acts on
a liquid particle through the liquid–solid pair force (paper Eqs. 13–14,
strength α2) and the Monaghan–Kajtar repulsion. Both are sums over a
lattice, so a liquid particle sliding along the wall sees a *corrugated*
potential with the period ``s`` — the landscape that can pin a contact line
at the lattice sites.

:class:`PlanarWall` replaces each solid row by its lateral average: the
same particles smeared uniformly along the row (line density 1/s in 2D,
areal density 1/s² in 3D). The force on a liquid particle then depends only
on its distance ``d`` to the face and points along the wall normal,

``a_i = [α2·F_p(d)/m_i + 2 m_s/(m_i + m_s)·A_mk(d)]·n``,

with, summed over the rows at ``z_k = d + (k + 1/2)·s``,

* ``F_p(d) = Σ_k (1/s)·∫ −u'(r)·z_k/r dx`` (2D; ``r² = x² + z_k²``) and
  ``Σ_k (2π/s²)·z_k·u(z_k)`` (3D, exact: ``∫_z^∞ u'(r) dr = −u(z)``),
  ``u`` the pair potential of :class:`~sphlab.forces.pairwise.PairPotential`
  per unit α (N per unit α, i.e. 1/m);
* ``A_mk(d) = Σ_k (1/s)·∫ (K/β)·W(r/h_mk)/r²·z_k dx`` (2D) and
  ``Σ_k (2π/s²)·z_k·∫_{z_k} (K/β)·W(r/h_mk)/r dr`` (3D), ``W`` the
  un-normalised Wendland function of :mod:`~sphlab.forces.wall_repulsion`
  (m/s²).

The wall's mean adhesion energy per unit area — what sets Young's
equation — is that of the particle wall; only the corrugation is gone. It
is a numerical lever on the wall representation (``docs/model.md`` §6),
not a term of the paper. The wall is an infinite plane: a scene must keep
its liquid away from the edges of the solid it stands for.

Units: lengths in m, α2 in J, K in m²/s², accelerations in m/s².
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..validation import check_array, check_int, check_nonnegative, check_positive
from .base import Force
from .pairwise import Potential
from .wall_repulsion import WallRepulsion


def _row_average_2d(f, z: np.ndarray, radius: float, n: int) -> np.ndarray:
    """``∫ f(r)·z/r dx`` over a line at normal distance ``z`` (|z| <= radius), f given as f(r)."""
    out = np.zeros_like(z)
    t, w = np.polynomial.legendre.leggauss(n)
    for k, zk in enumerate(z):
        a = abs(zk)
        if a >= radius or a == 0.0:
            continue
        L = math.sqrt(radius * radius - a * a)
        # the integrand is even in x: twice the integral over [0, L]
        x = 0.5 * L * (t + 1.0)
        r = np.sqrt(x * x + a * a)
        out[k] = 2.0 * 0.5 * L * float(np.sum(w * f(r) * zk / r))
    return out


def _radial_tail(f, z: np.ndarray, radius: float, n: int) -> np.ndarray:
    """``∫_z^radius f(r) dr`` for each |z| (0 beyond ``radius``)."""
    out = np.zeros_like(z)
    t, w = np.polynomial.legendre.leggauss(n)
    for k, zk in enumerate(z):
        a = abs(zk)
        if a >= radius:
            continue
        r = a + 0.5 * (radius - a) * (t + 1.0)
        out[k] = 0.5 * (radius - a) * float(np.sum(w * f(r)))
    return out


class PlanarWall(Force):
    """Smooth planar wall: the lateral average of a solid lattice's α2 pair force and MK repulsion.

    Acts on every liquid particle within the force's range of the face (no
    pair search: the force needs no particle pairs at all).

    Parameters
    ----------
    point : array_like
        A point of the wall face (m), shape (d,).
    normal : array_like
        Unit normal of the face pointing into the liquid, shape (d,).
    alpha2 : float
        Liquid–solid pair strength α2 (J), >= 0 (paper Table 1: 5.69e-4).
    potential : Potential
        The pair potential ``u(r)`` per unit α (the one of the scene's
        :class:`~sphlab.forces.pairwise.PairwiseForce`).
    spacing : float
        Spacing ``s`` of the solid lattice this wall stands for (m), > 0.
    layers : int
        Number of solid rows behind the face (1–50).
    K : float
        Monaghan–Kajtar strength (m²/s²), >= 0 (0: no repulsion).
    h_mk : float
        Monaghan–Kajtar range parameter (m), > 0; the repulsion vanishes beyond ``2 h_mk``.
    beta : float
        Liquid-to-boundary spacing ratio β of the Monaghan–Kajtar force, > 0.
    solid_density : float, optional
        Density of the solid (kg/m^d) giving the solid particle mass
        ``ρ_s s^d`` of the Monaghan–Kajtar mass factor; default: the EOS
        reference density at :meth:`setup`.
    table_points : int
        Points of the tabulated force ``F(d)`` (linear interpolation).
    anchor_tag : int, optional
        Let the face follow the solid particles whose ``tag`` field equals
        this value (e.g. a moving substrate): at every evaluation the face
        lies ``s/2`` beyond the outermost of them along ``normal`` (the
        plane of a lattice's first row is ``s/2`` behind its face), and
        ``point`` is only the face's position before :meth:`setup`.

    Notes
    -----
    A liquid particle behind the plane of the first solid row (``d < −s/2``)
    is inside the wall: :meth:`penetrating` reports it to the solver's
    :class:`~sphlab.solver.DivergenceCheck`, and the force there is held at
    its value at ``d = −0.45 s`` (it still pushes outwards).
    """

    groups = ()

    def __init__(self, point, normal, alpha2: float, potential: Potential, spacing: float, layers: int,
                 K: float = 0.0, h_mk: float = 1.0, beta: float = 1.0, solid_density: float | None = None,
                 table_points: int = 1200, anchor_tag: int | None = None) -> None:
        self.point = np.asarray(check_array("point", point), dtype=float).ravel()
        n = np.asarray(check_array("normal", normal), dtype=float).ravel()
        if n.shape != self.point.shape:
            raise ParameterError(f"normal must have the shape of point {self.point.shape}, got {n.shape}")
        norm = float(np.linalg.norm(n))
        if not math.isclose(norm, 1.0, rel_tol=1e-6):
            raise ParameterError(f"normal must be a unit vector (length 1), got length {norm:g}")
        self.normal = n / norm
        self.alpha2 = check_nonnegative("alpha2", alpha2, "J")
        if not isinstance(potential, Potential):
            raise ParameterError(f"potential must be a pair Potential (PairPotential, QuarticPotential), got "
                                 f"{type(potential).__name__}")
        self.potential = potential
        self.spacing = check_positive("spacing", spacing, "m")
        self.layers = check_int("layers", layers, 1, 50)
        # the Monaghan–Kajtar force this wall averages: its checks and its radial law (one formula)
        self._mk = WallRepulsion(K, h_mk, beta)
        self.K, self.h_mk, self.beta = self._mk.K, self._mk.h_mk, self._mk.beta
        self.solid_density = None if solid_density is None else check_positive("solid_density", solid_density,
                                                                               "kg/m^d")
        self.table_points = check_int("table_points", table_points, 50, 100000)
        self._table = None
        self.anchor_tag = None if anchor_tag is None else check_int("anchor_tag", anchor_tag, 0, 2 ** 62)
        self._anchor = None

    # --- the averaged wall -------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return (self.alpha2 > 0 and self.potential.active) or self.K > 0

    @property
    def range(self) -> float:
        """Largest distance (m) from the face at which the wall acts."""
        r = max(self.potential.range if self.alpha2 > 0 else 0.0, 2.0 * self.h_mk if self.K > 0 else 0.0)
        return r - 0.5 * self.spacing

    def tabulate(self, dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(d, F_p, A_mk)``: distances (m), the pair part per unit α2 (N/J) and the MK part (m/s²).

        See the module notes for the integrals; ``A_mk`` is without the mass
        factor ``2 m_s/(m_i + m_s)``.
        """
        if dim not in (2, 3):
            raise ParameterError(f"PlanarWall supports 2D and 3D scenes, got dim = {dim}")
        s = self.spacing
        d = np.linspace(-0.45 * s, max(self.range, 0.0) + 1e-3 * s, self.table_points)
        rp = self.potential.range
        rm = 2.0 * self.h_mk
        pot = self.potential

        def fp(r):  # radial pair force per unit α (N/J): -u'(r)
            return -pot.du(r)

        amk = self._mk.radial  # MK acceleration along r̂ (m/s²) between equal masses: (K/β) W/r

        F = np.zeros_like(d)
        A = np.zeros_like(d)
        for k in range(self.layers):
            z = d + (k + 0.5) * s
            if dim == 2:
                if self.alpha2 > 0:
                    F += _row_average_2d(fp, z, rp, 200) / s
                if self.K > 0:
                    A += _row_average_2d(amk, z, rm, 200) / s
            else:
                if self.alpha2 > 0:
                    F += 2.0 * math.pi * z * np.where(np.abs(z) < rp, pot.u(np.abs(z)), 0.0) / s ** 2
                if self.K > 0:
                    A += 2.0 * math.pi * z * _radial_tail(amk, z, rm, 200) / s ** 2
        return d, F, A

    def setup(self, particles, kernel, eos) -> None:
        dim = particles.dim
        if self.point.size != dim:
            raise ParameterError(f"point must have {dim} components for a {dim}D scene, got {self.point.size}")
        if self.anchor_tag is not None:
            tag = particles.fields.get("tag")
            idx = np.flatnonzero(tag == self.anchor_tag) if tag is not None else np.zeros(0, dtype=np.intp)
            if idx.size == 0 or particles.is_fluid[idx].any():
                raise ParameterError(f"anchor_tag = {self.anchor_tag} must name solid particles of the scene "
                                     "(its 'tag' field); none carry it")
            self._anchor = idx
            self._follow(particles.x)
        d, F, A = self.tabulate(dim)
        rho_s = eos.rho0 if self.solid_density is None else self.solid_density
        self._m_s = rho_s * self.spacing ** dim
        self._table = (d, F, A)
        # stiffness per unit mass (1/s²) at and beyond each tabulated distance, for the time-step limit
        m = float(np.min(particles.m[particles.is_fluid]))
        a = self.alpha2 * F / m + 2.0 * self._m_s / (m + self._m_s) * A
        k = np.abs(np.gradient(a, d))
        self._stiff = np.maximum.accumulate(k[::-1])[::-1]

    def _follow(self, x: np.ndarray) -> None:
        """Move the face to ``s/2`` beyond the anchor particles' outermost position (no-op without an anchor)."""
        if self._anchor is not None:
            self.point = self.normal * (float(np.max(x[self._anchor] @ self.normal)) + 0.5 * self.spacing)

    def distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance (m) of positions ``x`` (n, d) from the face, positive on the liquid side."""
        return (x - self.point) @ self.normal

    def normal_acceleration(self, d: np.ndarray, m: np.ndarray) -> np.ndarray:
        """Acceleration (m/s²) along the normal of liquid particles of mass ``m`` at distances ``d``."""
        if self._table is None:
            raise ParameterError("PlanarWall.normal_acceleration needs setup() (the solver calls it)")
        td, F, A = self._table
        dc = np.clip(d, td[0], td[-1])
        out = self.alpha2 * np.interp(dc, td, F) / m
        if self.K > 0:
            out += 2.0 * self._m_s / (m + self._m_s) * np.interp(dc, td, A)
        return np.where(d < td[-1], out, 0.0)

    def accelerate(self, ctx, acc):
        P = ctx.particles
        self._follow(P.x)
        d = self.distance(P.x[:ctx.n_fluid])      # fluids come first
        idx = np.flatnonzero(d < self._table[0][-1])
        if idx.size == 0:
            return
        d = d[idx]
        a = self.normal_acceleration(d, P.m[idx])
        acc[idx] += a[:, None] * self.normal

    def penetrating(self, solver) -> np.ndarray:
        """Indices of liquid particles behind the plane of the wall's first solid row."""
        nf = solver.n_fluid
        self._follow(solver.particles.x)
        d = self.distance(solver.particles.x[:nf])
        return np.flatnonzero(d < -0.5 * self.spacing)

    def timestep_limit(self, ctx):
        """``1/sqrt(k)`` (s), k the largest force gradient per unit mass beyond the closest particle."""
        if self._table is None:
            return None
        d = self.distance(ctx.particles.x[:ctx.n_fluid])
        td = self._table[0]
        d = d[d < td[-1]]
        if d.size == 0:
            return None
        k = float(np.interp(float(d.min()), td, self._stiff))
        return 1.0 / math.sqrt(k) if k > 0 else None

    def __repr__(self) -> str:
        return (f"PlanarWall(normal={self.normal.tolist()}, alpha2={self.alpha2:g} J, spacing={self.spacing:g} m, "
                f"layers={self.layers}, K={self.K:g} m^2/s^2, h_mk={self.h_mk:g} m, beta={self.beta:g})")

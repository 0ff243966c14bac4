"""Pairwise inter-particle force for surface tension and wetting (paper Eqs. 13–15).

The pair potential of Li et al. (2018), as used by Bao et al.:

``U(r) = α_ij [C·W^e(r, h1) − D·W^e(r, h2)]``,  ``h1, h2 <= 0.5 h``  (Eq. 13)

``F_ij = −dU/dr · r̂_ij``, ``r̂_ij = (x_i − x_j)/|x_i − x_j|``            (Eq. 14)

with ``W^e`` the cubic spline of Eq. 15 (support ``2 h_k``). ``α_ij = α1`` for
liquid–liquid pairs and ``α2`` for liquid–solid pairs; the force acts on
liquid particles only (solids are never moved by it). The term enters the
momentum equation as ``Σ_j F_ij / m_i`` (Eq. 20).

Normalisation
-------------
The paper prints the spline's 1D/2D/3D normalisations (2/(3h), 10/(7π h²),
1/(π h³)) but uses α in joules. With the *un-normalised* shape ``w(q)``
(``w(0) = 1``) ``U`` is an energy (J; J/m per unit depth in 2D) and C, D are
pure numbers, so this is the default (``normalisation="none"``). The
normalised variants (``"1d"``, ``"2d"``, ``"3d"``: ``W^e = σ_d w / h_k^d``)
are available for comparison; C and D then carry units of m^d.

Units: α in J (J/m in 2D, per unit depth), h1, h2 in m, forces in N (N/m in
2D), accelerations in m/s².
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from ..errors import ParameterError
from ..kernels import cubic_dwdq, cubic_w
from ..validation import check_choice, check_nonnegative, check_positive
from .base import PairForce

_SIGMA = {"none": 1.0, "1d": 2.0 / 3.0, "2d": 10.0 / (7.0 * math.pi), "3d": 1.0 / math.pi}
_DIMS = {"none": 0, "1d": 1, "2d": 2, "3d": 3}

def spline_d2w(q: np.ndarray) -> np.ndarray:
    """Second derivative d²w/dq² of the un-normalised cubic spline (Eq. 15)."""
    q = np.asarray(q, dtype=float)
    return np.where(q <= 1.0, -3.0 + 4.5 * q, np.where(q < 2.0, 1.5 * (2.0 - q), 0.0))


class Potential(ABC):
    """A pair potential per unit α: ``u(r)``, its derivatives, and what a lattice of particles makes of it.

    A subclass gives :attr:`range` (m, no force beyond it), :meth:`u`, :meth:`du` and :meth:`d2u`; the
    zero-force distance, the lattice virial and the lattice stiffness (the time-step limit) follow from them.
    """

    @property
    @abstractmethod
    def range(self) -> float:
        """Largest r (m) with non-zero force."""

    @property
    @abstractmethod
    def active(self) -> bool:
        """False when the potential is zero everywhere."""

    @abstractmethod
    def u(self, r) -> np.ndarray:
        """u(r) per unit α."""

    @abstractmethod
    def du(self, r) -> np.ndarray:
        """du/dr per unit α (1/m with an un-normalised shape)."""

    @abstractmethod
    def d2u(self, r) -> np.ndarray:
        """d²u/dr² per unit α (1/m²)."""

    def zero_force_distance(self) -> float:
        """Distance (m) where the force changes from repulsive to attractive (nan if it never does)."""
        r = np.linspace(1e-6 * self.range, self.range, 4001)
        f = -self.du(r)
        s = np.flatnonzero((f[:-1] > 0) & (f[1:] <= 0))
        if s.size == 0:
            return float("nan")
        k = s[0]
        return float(r[k] - f[k] * (r[k + 1] - r[k]) / (f[k + 1] - f[k]))

    def lattice_virial(self, spacing: float, dim: int = 2) -> float:
        """Σ_j r_j·F(r_j) per unit α over a perfect square/cubic lattice (m·1/m = dimensionless).

        Positive: the lattice pushes outwards (net repulsion); ~0: the pair
        force alone holds the lattice at this spacing.
        """
        r = _lattice_distances(spacing, self.range, dim)
        return float(np.sum(-self.du(r) * r))

    def lattice_stiffness(self, spacing: float, dim: int = 2) -> float:
        """``Σ_j (|u''(r_j)| + (d−1) |u'(r_j)|/r_j)`` per unit α on a perfect lattice (1/m²).

        A Gershgorin bound on the pair force's contribution to the largest
        eigenvalue of the dynamical matrix, used for the time-step limit.
        """
        r = _lattice_distances(spacing, self.range, dim)
        return float(np.sum(np.abs(self.d2u(r)) + (dim - 1) * np.abs(self.du(r)) / r))


class PairPotential(Potential):
    """The scalar pair potential ``u(r) = C·W^e(r, h1) − D·W^e(r, h2)`` per unit α.

    Parameters
    ----------
    C, D : float
        Strengths of the short-range (repulsive) and long-range (attractive) terms, >= 0.
    h1, h2 : float
        Spline lengths (m), > 0; each term has support ``2 h_k``.
    normalisation : {"none", "1d", "2d", "3d"}
        Normalisation of ``W^e`` (see the module notes).
    """

    def __init__(self, C: float, D: float, h1: float, h2: float, normalisation: str = "none") -> None:
        self.C = check_nonnegative("C", C)
        self.D = check_nonnegative("D", D)
        self.h1 = check_positive("h1", h1, "m")
        self.h2 = check_positive("h2", h2, "m")
        self.normalisation = check_choice("normalisation", normalisation, tuple(_SIGMA))
        d = _DIMS[self.normalisation]
        s = _SIGMA[self.normalisation]
        #: the amplitudes ``C·σ/h1^d`` and ``D·σ/h2^d`` of the two spline terms (1 for ``normalisation="none"``)
        self.A1 = self.C * s / self.h1 ** d
        self.A2 = self.D * s / self.h2 ** d

    @property
    def range(self) -> float:
        """Largest r (m) with non-zero force: ``2·max(h1, h2)``."""
        return 2.0 * max(self.h1, self.h2)

    @property
    def active(self) -> bool:
        return self.C > 0 or self.D > 0

    def u(self, r) -> np.ndarray:
        """u(r) per unit α (dimensionless with ``normalisation="none"``)."""
        r = np.asarray(r, dtype=float)
        return self.A1 * cubic_w(r / self.h1) - self.A2 * cubic_w(r / self.h2)

    def du(self, r) -> np.ndarray:
        """du/dr per unit α (1/m)."""
        r = np.asarray(r, dtype=float)
        return potential_du(r, self.A1, self.A2, self.h1, self.h2)

    def d2u(self, r) -> np.ndarray:
        """d²u/dr² per unit α (1/m²)."""
        r = np.asarray(r, dtype=float)
        return (self.A1 / self.h1 ** 2) * spline_d2w(r / self.h1) - (self.A2 / self.h2 ** 2) * spline_d2w(r / self.h2)

    def __repr__(self) -> str:
        return (f"PairPotential(C={self.C:g}, D={self.D:g}, h1={self.h1:g} m, h2={self.h2:g} m, "
                f"normalisation={self.normalisation!r})")


def potential_du(r, A1, A2, h1, h2):
    """``du/dr`` of Eq. 13 per unit α (1/m): ``A1/h1·w'(r/h1) − A2/h2·w'(r/h2)``, ``w`` the spline of Eq. 15."""
    return A1 / h1 * cubic_dwdq(r / h1) - A2 / h2 * cubic_dwdq(r / h2)


def quartic_profile(q, k):
    """Whebell et al.'s force profile ``P(q) = (1 − q)² (1 + 2q − k q²)`` for q < 1 (0 beyond), dimensionless.

    ``P(0) = 1``, ``P'(0) = P(1) = P'(1) = 0``; ``k = (1 + 2 q0)/q0²`` puts its one zero at q0: repulsive
    below, attractive above.
    """
    return np.maximum(1.0 - q, 0.0) ** 2 * (1.0 + 2.0 * q - k * q * q)


class QuarticPotential(Potential):
    """The quartic pair force of Whebell et al. (2025) per unit α: ``−du/dr = (D/H)·P(r/H)``, r < H.

    ``P`` is :func:`quartic_profile` with its zero at ``r0``: the force is
    repulsive below r0, attractive from r0 to H and finite at r = 0 (Eq. 13's
    spline force vanishes there). The authors' liquid–liquid profile is
    ``r0/H = 0.275`` (``1 − 23.5q² + 43q³ − 20.5q⁴``).

    Parameters
    ----------
    D : float
        Strength (dimensionless), >= 0: the force at r = 0 is ``α D/H``.
    H : float
        Range (m), > 0.
    r0 : float
        Zero-force distance (m), in (0, H).
    """

    def __init__(self, D: float, H: float, r0: float) -> None:
        self.D = check_nonnegative("D", D)
        self.H = check_positive("H", H, "m")
        r0 = check_positive("r0", r0, "m")
        if not r0 < self.H:
            raise ParameterError(f"r0 = {r0:g} m is out of range; the quartic profile's zero lies inside its range "
                                 f"(valid range: (0, H) = (0, {self.H:g}) m)")
        self.r0 = r0
        q0 = r0 / self.H
        #: the q² coefficient of the profile's second factor, (1 + 2 q0)/q0²
        self.k = (1.0 + 2.0 * q0) / q0 ** 2

    @property
    def range(self) -> float:
        return self.H

    @property
    def active(self) -> bool:
        return self.D > 0

    def u(self, r) -> np.ndarray:
        q = np.minimum(np.asarray(r, dtype=float) / self.H, 1.0)
        k = self.k
        antiderivative = lambda x: x - (k + 3.0) * x ** 3 / 3.0 + (k + 1.0) * x ** 4 / 2.0 - k * x ** 5 / 5.0
        return self.D * (antiderivative(1.0) - antiderivative(q))      # u = ∫_r^H (D/H) P dr'

    def du(self, r) -> np.ndarray:
        return -self.D / self.H * quartic_profile(np.asarray(r, dtype=float) / self.H, self.k)

    def d2u(self, r) -> np.ndarray:
        q = np.asarray(r, dtype=float) / self.H
        k = self.k
        dP = np.where(q < 1.0, -2.0 * (k + 3.0) * q + 6.0 * (k + 1.0) * q * q - 4.0 * k * q ** 3, 0.0)
        return -self.D / self.H ** 2 * dP

    def __repr__(self) -> str:
        return f"QuarticPotential(D={self.D:g}, H={self.H:g} m, r0={self.r0:g} m)"


def _lattice_distances(spacing: float, radius: float, dim: int) -> np.ndarray:
    n = int(np.ceil(radius / spacing)) + 1
    ax = np.arange(-n, n + 1) * spacing
    g = np.meshgrid(*([ax] * dim), indexing="ij")
    r = np.sqrt(sum(x ** 2 for x in g)).ravel()
    return r[(r > 0) & (r < radius)]


class PairwiseForce(PairForce):
    """Pairwise cohesion/adhesion force of paper Eqs. 13–15 (Li et al. 2018).

    ``a_i += Σ_j F_ij/m_i`` with ``F_ij = −α_ij u'(r_ij) x_ij/r_ij``; for
    liquid–liquid pairs also ``a_j −= F_ij/m_j`` (Newton's third law); solids
    are not moved. ``α_ij`` is α1 over fluid–fluid pairs and α2 over
    fluid–solid pairs (:meth:`parameters`).

    Parameters
    ----------
    alpha1 : float
        Liquid–liquid strength α1 (J; J/m per unit depth in 2D), >= 0. Table 1: 5.42e-4.
    alpha2 : float
        Liquid–solid strength α2 (J), >= 0. Table 1: 5.69e-4. With α2 = 0 no
        fluid–solid pairs are requested.
    C, D : float
        Repulsive and attractive coefficients (>= 0; dimensionless for
        ``normalisation="none"``).
    h1, h2 : float
        Spline lengths of the two terms (m), > 0 and <= 0.5 h (paper Eq. 13).
    h : float, optional
        SPH smoothing length (m); when given, h1 and h2 are checked at once,
        otherwise at :meth:`setup` against the solver's kernel.
    normalisation : {"none", "1d", "2d", "3d"}
        Normalisation of the spline (default un-normalised, ``w(0) = 1``).
    dt_coefficient : float
        Coefficient c_t of the stiffness limit ``Δt <= c_t·sqrt(m/(α K))``
        (``K`` from :meth:`PairPotential.lattice_stiffness` at the particle
        spacing); 0 disables the limit. The default √2 is the leapfrog bound
        ``ω_max Δt < 2`` with the Gershgorin estimate ``ω_max² <= 2 α K/m``.

    Notes
    -----
    The force's radius is ``2·max(h1, h2)`` — not the kernel support — so a
    solver that builds fluid–solid pairs only for this force searches them
    only to that radius.
    """

    def __init__(self, alpha1: float, alpha2: float = 0.0, C: float = 1.0, D: float = 1.0,
                 h1: float = 1.0, h2: float = 1.0, h: float | None = None, normalisation: str = "none",
                 dt_coefficient: float = math.sqrt(2.0)) -> None:
        self.alpha1 = check_nonnegative("alpha1", alpha1, "J")
        self.alpha2 = check_nonnegative("alpha2", alpha2, "J")
        self.potential = PairPotential(C, D, h1, h2, normalisation)
        self.dt_coefficient = check_nonnegative("dt_coefficient", dt_coefficient)
        self.h = None
        if h is not None:
            self._check_h(check_positive("h", h, "m"))
        self.groups = ("ff", "fs") if self.alpha2 > 0 else ("ff",)
        self._stiffness = None

    @classmethod
    def from_ratios(cls, alpha1: float, alpha2: float, C: float, D: float, k1: float, k2: float, h: float,
                    **kw) -> "PairwiseForce":
        """Build with ``h1 = k1·h`` and ``h2 = k2·h`` (k1, k2 in (0, 0.5])."""
        h = check_positive("h", h, "m")
        return cls(alpha1, alpha2, C, D, check_positive("k1", k1) * h, check_positive("k2", k2) * h, h=h, **kw)

    # --- convenience -------------------------------------------------------
    @property
    def C(self) -> float:
        return self.potential.C

    @property
    def D(self) -> float:
        return self.potential.D

    @property
    def h1(self) -> float:
        return self.potential.h1

    @property
    def h2(self) -> float:
        return self.potential.h2

    def _check_h(self, h: float) -> None:
        for name, v in (("h1", self.h1), ("h2", self.h2)):
            if v > 0.5 * h * (1 + 1e-12):
                raise ParameterError(f"{name} = {v:g} m is out of range; paper Eq. 13 requires "
                                     f"{name} <= 0.5 h = {0.5 * h:g} m (valid range: (0, {0.5 * h:g}] m)")
        self.h = h

    @property
    def active(self) -> bool:
        return (self.alpha1 > 0 or self.alpha2 > 0) and (self.C > 0 or self.D > 0)

    def cutoff(self, kernel) -> float:
        return self.potential.range

    def setup(self, particles, kernel, eos) -> None:
        self._check_h(kernel.h)
        self._m_min = float(np.min(particles.m[particles.is_fluid]))
        self._spacing = particles.fluid_spacing(eos.rho0)
        self._stiffness = self.potential.lattice_stiffness(self._spacing, particles.dim)

    # --- the force ---------------------------------------------------------
    along = ("x",)

    def parameters(self, group: str) -> dict:
        """α of the pair function: α1 over fluid–fluid pairs, α2 over fluid–solid pairs (J)."""
        p = self.potential
        return {"alpha": self.alpha1 if group == "ff" else self.alpha2, "A1": p.A1, "A2": p.A2,
                "h1": p.h1, "h2": p.h2}

    @staticmethod
    def pair(m_i, r, alpha, A1, A2, h1, h2):
        # F_ij = −α u'(r) x_ij/r (Eq. 14); a_i = F_ij/m_i
        return -alpha * potential_du(r, A1, A2, h1, h2) / (r * m_i)

    def timestep_limit(self, ctx):
        """Stiffness limit ``c_t·sqrt(m_min/(α_max K))`` (s), or None when disabled."""
        if self.dt_coefficient <= 0 or self._stiffness is None or self._stiffness <= 0:
            return None
        a = max(self.alpha1, self.alpha2)
        return self.dt_coefficient * math.sqrt(self._m_min / (a * self._stiffness))

    def __repr__(self) -> str:
        return (f"PairwiseForce(alpha1={self.alpha1:g} J, alpha2={self.alpha2:g} J, C={self.C:g}, D={self.D:g}, "
                f"h1={self.h1:g} m, h2={self.h2:g} m, normalisation={self.potential.normalisation!r})")


class QuarticPairForce(PairwiseForce):
    """The pair force of Eq. 14 with Whebell et al. (2025)'s quartic profile in place of Eq. 13's splines.

    ``F_ij = α_ij (D/H) P(r/H) x_ij/r`` (:class:`QuarticPotential`; α1 over liquid–liquid pairs, α2 over
    liquid–solid ones, as :class:`PairwiseForce`). Its range H is not bound to ≤ h: with the kernel's support as
    its range (H = 3h) the bulk flows where Eq. 13's liquid is a solid, but a drop's outermost layer comes off the
    liquid below it (``docs/model.md`` §6g). Not the paper's profile.

    Parameters
    ----------
    alpha1, alpha2 : float
        Liquid–liquid and liquid–solid strengths (J; J/m per unit depth in 2D), >= 0.
    D : float
        Strength (dimensionless), >= 0.
    H : float
        Range (m), > 0.
    r0 : float
        Zero-force distance (m), in (0, H).
    dt_coefficient : float
        As :class:`PairwiseForce`.
    """

    def __init__(self, alpha1: float, alpha2: float = 0.0, D: float = 1.0, H: float = 1.0, r0: float = 0.5,
                 dt_coefficient: float = math.sqrt(2.0)) -> None:
        self.alpha1 = check_nonnegative("alpha1", alpha1, "J")
        self.alpha2 = check_nonnegative("alpha2", alpha2, "J")
        self.potential = QuarticPotential(D, H, r0)
        self.dt_coefficient = check_nonnegative("dt_coefficient", dt_coefficient)
        self.h = None
        self.groups = ("ff", "fs") if self.alpha2 > 0 else ("ff",)
        self._stiffness = None

    def _check_h(self, h: float) -> None:
        self.h = h

    @property
    def active(self) -> bool:
        return (self.alpha1 > 0 or self.alpha2 > 0) and self.potential.active

    def parameters(self, group: str) -> dict:
        """α of the pair function (α1 over fluid–fluid pairs, α2 over fluid–solid pairs, J), D, H (m), k."""
        p = self.potential
        return {"alpha": self.alpha1 if group == "ff" else self.alpha2, "D": p.D, "H": p.H, "k": p.k}

    @staticmethod
    def pair(m_i, r, alpha, D, H, k):
        # F_ij = α (D/H) P(r/H) x_ij/r: repulsive below r0, attractive from r0 to H; a_i = F_ij/m_i
        return alpha * D / H * quartic_profile(r / H, k) / (r * m_i)

    def __repr__(self) -> str:
        return f"QuarticPairForce(alpha1={self.alpha1:g} J, alpha2={self.alpha2:g} J, {self.potential!r})"


class RepulsiveCore(PairForce):
    """A short repulsive core between liquid particles (not in the paper): ``F_ij = s (1 − r/r_c)² x_ij/r``, r < r_c.

    Eq. 13's force and the Gaussian kernel's pressure force both vanish as
    r → 0, so a pair pushed past their maximum (a thermostat's kick, a soft
    liquid's collision) stays together; this force is largest at r = 0 and
    keeps particles apart (tutorial 06's core; ``docs/model.md`` §6f). Liquid–
    liquid pairs only; the reaction acts on ``j``.

    Parameters
    ----------
    s : float
        Strength (N/m per unit depth in 2D; N in 3D), >= 0: the force at r = 0.
    r_core : float
        Range r_c (m), > 0.
    dt_coefficient : float
        Coefficient of the stiffness limit ``Δt <= c_t·sqrt(m/(n K))``, K = 2 s/r_c
        the force's largest radial stiffness and n = π r_c²/L0² the neighbours
        inside the core; 0 disables it. Default √2 (the leapfrog bound, as
        :class:`PairwiseForce`).
    """

    groups = ("ff",)
    along = ("x",)

    def __init__(self, s: float, r_core: float, dt_coefficient: float = math.sqrt(2.0)) -> None:
        self.s = check_nonnegative("s", s, "N/m")
        self.r_core = check_positive("r_core", r_core, "m")
        self.dt_coefficient = check_nonnegative("dt_coefficient", dt_coefficient)
        self._m_min = self._spacing = None

    @property
    def active(self) -> bool:
        return self.s > 0

    def cutoff(self, kernel) -> float:
        return self.r_core

    def setup(self, particles, kernel, eos) -> None:
        self._m_min = float(np.min(particles.m[particles.is_fluid]))
        self._spacing = particles.fluid_spacing(eos.rho0)

    @staticmethod
    def pair(m_i, r, s, r_core):
        return s * (1.0 - r / r_core) ** 2 / (r * m_i)

    def timestep_limit(self, ctx):
        """``c_t·sqrt(m_min/(n K))`` (s), or None when disabled."""
        if self.dt_coefficient <= 0 or self.s <= 0 or self._m_min is None:
            return None
        n = max(1.0, math.pi * (self.r_core / self._spacing) ** 2)
        return self.dt_coefficient * math.sqrt(self._m_min / (n * 2.0 * self.s / self.r_core))

    def __repr__(self) -> str:
        return f"RepulsiveCore(s={self.s:g} N/m, r_core={self.r_core:g} m)"

"""Reference answers of tutorial 06 (write your own force), computed with sphlab itself.

Kept out of the check messages: a check says right or wrong and gives a hint,
never the number. Teachers can call these functions directly.

The reference force is the Tartakovsky–Meakin (2005) style cosine pair force
``F_ij = s cos(1.5 π r_ij / h_tm) r̂_ij`` for ``r_ij <= h_tm`` (zero beyond),
repulsive for ``r < h_tm/3`` (formulas.md). Units: s in N (N/m per unit depth
in 2D), lengths in m, accelerations in m/s².
"""
from __future__ import annotations

import numpy as np

from ..forces.base import PairForce

#: units of the strength s: a force per unit depth in 2D, a force in 3D
UNITS = {2: "N/m", 3: "N"}


class CosineForceReference(PairForce):
    """Tartakovsky–Meakin cosine pair force among liquid particles (Tartakovsky & Meakin 2005).

    ``F_ij = s cos(1.5 π r/h_tm) x_ij/r`` for ``r <= h_tm``; ``a_i += F_ij/m_i`` (and the
    engine gives ``j`` the reaction ``−F_ij/m_j``).

    Parameters
    ----------
    s : float
        Strength (N/m per unit depth in 2D, N in 3D), >= 0.
    h_tm : float
        Interaction range (m), > 0.
    r_cut : float, optional
        Pairs farther than this are left out (m); default ``h_tm``. (Only to
        recognise the mistake of a force without its cutoff.)
    """

    groups = ("ff",)
    along = ("x",)

    def __init__(self, s: float, h_tm: float, r_cut: float | None = None) -> None:
        self.s = float(s)
        self.h_tm = float(h_tm)
        self.r_cut = self.h_tm if r_cut is None else float(r_cut)

    @property
    def active(self) -> bool:
        return self.s != 0.0

    def cutoff(self, kernel) -> float:
        # pairs exactly at r = h_tm count (F = s cos(1.5 π) there): a hair beyond it
        return self.r_cut * (1.0 + 1e-12)

    @staticmethod
    def pair(m_i, r, s, h_tm):
        return s * np.cos(1.5 * np.pi * r / h_tm) / (r * m_i)


def zero_crossing(h_tm: float) -> float:
    """Distance (m) where the cosine force turns from repulsive to attractive: ``h_tm/3``."""
    return float(h_tm) / 3.0


def test_context(h_tm: float, n_side: int = 4, seed: int = 7):
    """A small jittered 2D liquid block whose pairs reach beyond ``h_tm``: ``StepContext`` for a force check.

    Spacing ``h_tm/3``; masses ``ρ0 L0²`` (ρ0 = 1000 kg/m³) varied by ±25 % so that a force divided by the
    wrong particle's mass shows; a Gaussian kernel of support ``1.5 h_tm`` so that a force left at the
    kernel's default cutoff reaches farther than ``h_tm``.
    """
    from ..context import StepContext
    from ..eos import TaitEOS
    from ..kernels import make_kernel
    from ..neighbours import NeighbourSearch
    from ..particles import Particles, jitter, lattice

    rng = np.random.default_rng(seed)
    L0 = float(h_tm) / 3.0
    x = jitter(lattice([0.0, 0.0], [n_side * L0, n_side * L0], L0), 0.3 * L0, rng)
    mass = 1000.0 * L0 ** 2 * (1.0 + 0.25 * rng.uniform(-1.0, 1.0, len(x)))
    P = Particles.create(x, mass=mass, rho0=1000.0)
    kernel = make_kernel("gaussian", 0.5 * float(h_tm), 2)          # support 3 h = 1.5 h_tm
    search = NeighbourSearch({"ff": kernel.support}, skin=0.0)
    search.refresh(P.x, P.n)
    return StepContext(particles=P, kernel=kernel, eos=TaitEOS(1000.0, 12.5), t=0.0, n_fluid=P.n,
                       neighbours=search)


class _NoInverseR(CosineForceReference):
    """The mistake ``s cos(...)/m_i``: the coefficient of x_ij, whose length is r, not divided by r."""

    @staticmethod
    def pair(m_i, r, s, h_tm):
        return s * np.cos(1.5 * np.pi * r / h_tm) / m_i


class _NoMass(CosineForceReference):
    """The mistake ``s cos(...)/r``: a force returned where an acceleration is due."""

    @staticmethod
    def pair(r, s, h_tm):
        return s * np.cos(1.5 * np.pi * r / h_tm) / r


class _MassJ(CosineForceReference):
    """The mistake ``s cos(...)/(r m_j)``: divided by the neighbour's mass."""

    @staticmethod
    def pair(m_j, r, s, h_tm):
        return s * np.cos(1.5 * np.pi * r / h_tm) / (r * m_j)


#: typical mistakes a check recognises (:func:`reference_acceleration`'s ``variant``)
VARIANTS = {None: CosineForceReference, "no_inverse_r": _NoInverseR, "no_mass": _NoMass, "mass_j": _MassJ}


def reference_acceleration(s: float, h_tm: float, ctx, r_cut: float | None = None,
                           variant: str | None = None) -> np.ndarray:
    """Acceleration (m/s²) of :class:`CosineForceReference` on ``ctx``, or of a mistake of :data:`VARIANTS`."""
    acc = np.zeros_like(ctx.particles.x)
    VARIANTS[variant](s, h_tm, r_cut).accelerate(ctx, acc)
    return acc


def buffered_acceleration(s: float, h_tm: float, ctx, newton3_first: bool = False,
                          newton3: bool = True) -> np.ndarray:
    """Acceleration (m/s²) that ``acc[i] += F/m_i; acc[j] -= F/m_j`` (NumPy fancy-index ``+=``) leaves.

    With repeated indices, ``acc[i] += v`` adds only one value per distinct index
    (the last one): the classic scatter bug. ``newton3_first`` puts the ``j``
    update first; ``newton3=False`` leaves it out.
    """
    P = ctx.particles
    ff = ctx.group("ff")
    k = ff.within(float(h_tm))
    i, j, r, dx = ff.i[k], ff.j[k], ff.r[k], ff.dx[k]
    f = dx * (float(s) * np.cos(1.5 * np.pi * r / float(h_tm)) / np.where(r > 0, r, 1.0))[:, None]
    acc = np.zeros_like(P.x)
    updates = [(i, f / P.m[i][:, None]), (j, -f / P.m[j][:, None])][: 2 if newton3 else 1]
    for idx, val in (updates[::-1] if newton3_first else updates):
        acc[idx] += val
    return acc

"""Repulsive boundary force of Monaghan & Kajtar (2009), keeping liquid out of solids.

Bao et al. (§2.3) add "repulsive boundary forces similar to those implemented
in Monaghan and Kajtar [37]" to the pairwise force so that liquid particles
do not penetrate the solid. The form used here is the one of PySPH's
``MonaghanKajtarBoundaryForce`` (formulas.md):

``a_i += (K/β) · W(r_ij)/r_ij² · 2 m_j/(m_i + m_j) · x_ij``

with ``x_ij = x_i − x_j`` (i liquid, j solid), ``q = r/h_mk`` and the
un-normalised Wendland function ``W = (1 + 5q/2 + 2q²)(2 − q)⁵`` for
``q < 2`` (``W(0) = 32``), ``β`` the ratio of the liquid spacing to the
boundary spacing. Units: K in m²/s², h_mk in m, accelerations in m/s².
"""
from __future__ import annotations

import math

import numpy as np

from ..validation import check_nonnegative, check_positive
from .base import MIN, PairForce


def mk_wendland(q):
    """``(1 + 2.5q + 2q²)(2 − q)⁵`` for q < 2, else 0 (dimensionless)."""
    t = np.maximum(2.0 - q, 0.0)
    return (1.0 + 2.5 * q + 2.0 * q * q) * t ** 5


class WallRepulsion(PairForce):
    """Monaghan–Kajtar (2009) repulsive wall force on liquid particles (acts on fluid–solid pairs).

    Parameters
    ----------
    K : float
        Strength (m²/s²), >= 0; Monaghan & Kajtar suggest ≈ 0.01 c0² (0 makes the force inactive).
    h_mk : float
        Range parameter (m), > 0; the force vanishes beyond ``2 h_mk``.
    beta : float
        Liquid-to-boundary particle spacing ratio β (dimensionless), > 0.

    Notes
    -----
    The force is singular like ``1/r`` as ``r → 0``: a liquid particle cannot
    be pushed through a solid particle. Its stiffness enters the time step
    through :meth:`timestep_limit`.
    """

    groups = ("fs",)
    along = ("x",)
    dt_reduce = MIN

    def __init__(self, K: float, h_mk: float, beta: float = 1.0) -> None:
        self.K = check_nonnegative("K", K, "m^2/s^2")
        self.h_mk = check_positive("h_mk", h_mk, "m")
        self.beta = check_positive("beta", beta)

    @classmethod
    def for_sound_speed(cls, c0: float, h_mk: float, beta: float = 1.0, factor: float = 0.01) -> "WallRepulsion":
        """``K = factor · c0²`` (Monaghan & Kajtar's suggestion ``factor = 0.01``)."""
        c0 = check_positive("c0", c0, "m/s")
        return cls(check_positive("factor", factor) * c0 * c0, h_mk, beta)

    @property
    def active(self) -> bool:
        return self.K > 0

    def cutoff(self, kernel) -> float:
        return 2.0 * self.h_mk

    @staticmethod
    def pair(m_i, m_j, r2, r, K, beta, h_mk):
        return (K / beta) * mk_wendland(r / h_mk) / r2 * (2.0 * m_j / (m_i + m_j))

    @staticmethod
    def dt_pair(r):
        # the closest liquid–solid distance: the stiffest point of the 1/r force
        return r

    def radial(self, r) -> np.ndarray:
        """``(K/β)·W(r/h_mk)/r`` (m/s²): the acceleration along ``r̂`` between equal masses (0 at r = 0)."""
        r = np.asarray(r, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(r > 0, (self.K / self.beta) * mk_wendland(r / self.h_mk) / np.where(r > 0, r, 1.0), 0.0)

    def accelerations(self, dx: np.ndarray, r: np.ndarray, mi, mj) -> np.ndarray:
        """Per-pair accelerations (m/s²) of liquid particles at ``dx = x_i − x_j``, ``r = |dx|`` (the pair function)."""
        return self.pair(mi, mj, r * r, r, self.K, self.beta, self.h_mk)[:, None] * dx

    def timestep_limit(self, ctx):
        """``0.25·sqrt(r_min/|a|(r_min))`` at the closest liquid–solid distance of the evaluation."""
        r = ctx.reduced(self)
        if r is None or not r > 0:
            return None
        a = 2.0 * float(self.radial(r))
        if a <= 0:
            return None
        return 0.25 * math.sqrt(r / a)

    def __repr__(self) -> str:
        return f"WallRepulsion(K={self.K:g} m^2/s^2, h_mk={self.h_mk:g} m, beta={self.beta:g})"

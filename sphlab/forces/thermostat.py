"""A pairwise (DPD) thermostat: a finite temperature for the pair-force liquid (not part of the paper's model)."""
from __future__ import annotations

import math

import numpy as np

from ..validation import check_int, check_nonnegative, check_positive
from .base import PairForce

def splitmix64(z):
    """SplitMix64's finaliser on unsigned 64-bit integers (wrapping arithmetic: arrays in NumPy, scalars in numba)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def pair_normal(a, b, key):
    """A standard-normal number of the unordered pair of particle indices (a, b) and a 53-bit ``key``.

    A counter-based generator: a hash of (min, max, key) (SplitMix64) gives two
    uniform numbers in (0, 1), Box–Muller one normal. The same pair and key give
    the same number in either order, on either engine and on any number of
    threads; another key gives an independent one.
    """
    lo = np.uint64(np.minimum(a, b))
    hi = np.uint64(np.maximum(a, b))
    z = splitmix64((hi * np.uint64(4294967296) + lo) ^ np.uint64(key))
    z2 = splitmix64(z ^ np.uint64(0x9E3779B97F4A7C15))
    u1 = ((z >> np.uint64(11)) + 0.5) * 1.1102230246251565e-16       # 2^-53
    u2 = ((z2 >> np.uint64(11)) + 0.5) * 1.1102230246251565e-16
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(6.283185307179586 * u2)


class DPDThermostat(PairForce):
    """Dissipative and random pair forces of dissipative particle dynamics (Groot & Warren 1997).

    For each fluid pair closer than ``r_c``, along ``e = x_ij/r`` with
    ``w = 1 − r/r_c``, the acceleration of ``i`` (and the opposite momentum on
    ``j``) is ::

        a_ij = [−κ w² (e·v_ij) + √(2κ) u w ξ_ij / √Δt] e

    with ``ξ_ij`` standard normal per pair and evaluation. The fluctuation–
    dissipation balance holds the relative motion of neighbours at the
    "temperature" ``k_B T/m = u²`` (u: the rms thermal speed per component,
    m/s) without touching the mean flow: the forces are central and conserve
    momentum (Galilean invariant, unlike a Langevin thermostat). Not part of
    the paper's model: Eq. 13's pair force makes a zero-temperature solid
    (docs/model.md §6d); a temperature is the one lever that melts such a
    solid.

    ``ξ_ij`` is :func:`pair_normal` of the two particles' indices and a key
    that the force's ``numpy.random.Generator`` draws once per evaluation, so
    the force is one pair function like every other (both engines, any thread
    count, the same numbers); the generator's state travels with a checkpoint,
    and a run restarted from one draws what the unbroken run draws. Δt is the
    time since the previous evaluation (one evaluation per step: ``euler``,
    ``kdk``); the first evaluation has no random part and draws no key, and
    one repeated at the same time draws the same ξ.

    Parameters
    ----------
    speed : float
        Thermal speed u (m/s), >= 0; 0 makes the force inactive.
    rate : float
        Pair friction rate κ (1/s), > 0.
    cutoff : float
        Range r_c (m), > 0.
    seed : int
        Seed of the ``numpy.random.Generator`` drawing the keys, >= 0.
    """

    groups = ("ff",)
    along = ("x",)

    def __init__(self, speed: float, rate: float, cutoff: float, seed: int = 0) -> None:
        self.speed = check_nonnegative("speed", speed, "m/s")
        self.rate = check_positive("rate", rate, "1/s")
        self.rc = check_positive("cutoff", cutoff, "m")
        self.seed = check_int("seed", seed, 0)
        self.rng = np.random.default_rng(self.seed)
        #: the time (s) of the latest evaluation; None before the first
        self.t_last: float | None = None
        #: the random part's scale √(2κ) u/√Δt (m/s² per unit ξ; 0: none) and the 53-bit key of this evaluation's ξ
        self.noise = 0.0
        self.key = 0.0

    @property
    def active(self) -> bool:
        return self.speed > 0

    def cutoff(self, kernel) -> float:
        return self.rc

    def prepare(self, ctx) -> None:
        t = float(ctx.t)
        if self.t_last is not None and t == self.t_last:
            return                                     # the same evaluation again: the same ξ
        dt = t - self.t_last if self.t_last is not None else 0.0
        self.noise = math.sqrt(2.0 * self.rate) * self.speed / math.sqrt(dt) if dt > 0 else 0.0
        if dt > 0:                                     # < 2^53: exact as a float
            self.key = float(self.rng.integers(0, 2 ** 53))
        self.t_last = t

    @staticmethod
    def pair(r, vx, id_i, id_j, rate, rc, noise, key):
        w = 1.0 - r / rc
        # e·v_ij = vx/r; the coefficient of x_ij is the one of e divided by r
        return (noise * w * pair_normal(id_i, id_j, key) - rate * w * w * vx / r) / r

    def pair_virial(self, ctx, pg):
        """The dissipative pairs' ``r_ij·F_ij = −m_i κ w² (e·v_ij) r`` (J; J/m in 2D).

        The random pairs' virial is left out: ξ is drawn independently of the
        configuration, so its mean is exactly zero and it adds only noise. The
        dissipative part has zero mean in a steady state too (Groot & Warren
        1997); it is returned so that a measurement can check that (the
        ``thermal`` drop, docs/model.md §6e: 0.1 ± 2 Pa against an artificial-
        viscosity pressure of 1.4 kPa).
        """
        near = np.flatnonzero(pg.r2 < self.rc * self.rc)
        i, j = np.asarray(pg.i)[near], np.asarray(pg.j)[near]
        w = 1.0 - np.sqrt(pg.r2[near]) / self.rc
        v = ctx.particles.v
        rv = np.einsum("ij,ij->i", pg.dx[near], v[i] - v[j])          # r_ij·v_ij = r (e·v_ij)
        return near, -ctx.particles.m[i] * self.rate * w * w * rv

    def timestep_limit(self, ctx):
        return 0.2 / self.rate

    def __repr__(self) -> str:
        return f"DPDThermostat(speed={self.speed:g} m/s, rate={self.rate:g} 1/s, cutoff={self.rc:g} m)"

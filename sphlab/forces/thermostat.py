"""A pairwise (DPD) thermostat: a finite temperature for the pair-force liquid (not part of the paper's model)."""
from __future__ import annotations

import math

import numpy as np

from ..validation import check_int, check_nonnegative, check_positive
from .base import Force


class DPDThermostat(Force):
    """Dissipative and random pair forces of dissipative particle dynamics (Groot & Warren 1997).

    For each fluid pair closer than ``r_c``, along ``e = r_ij/r_ij`` with
    ``w = 1 − r/r_c``, the acceleration of ``i`` (and the opposite momentum on
    ``j``) is ::

        a_ij = [−κ w² (e·v_ij) + √(2κ) u w ξ_ij / √Δt] e

    with ``ξ_ij`` standard normal per pair and step. The fluctuation–
    dissipation balance holds the relative motion of neighbours at the
    "temperature" ``k_B T/m = u²`` (u: the rms thermal speed per component,
    m/s) without touching the mean flow: the forces are central and conserve
    momentum (Galilean invariant, unlike a Langevin thermostat). Not part of
    the paper's model: Eq. 13's pair force makes a zero-temperature solid
    (docs/model.md §6d); a temperature is the one lever that melts such a
    solid. Δt is the time since the previous evaluation (one evaluation per
    step: ``euler``, ``kdk``); an evaluation repeated at the same time reuses
    its noise.

    Parameters
    ----------
    speed : float
        Thermal speed u (m/s), >= 0; 0 makes the force inactive.
    rate : float
        Pair friction rate κ (1/s), > 0.
    cutoff : float
        Range r_c (m), > 0.
    seed : int
        Seed of the ``numpy.random.Generator`` drawing ξ, >= 0.
    """

    groups = ("ff",)

    def __init__(self, speed: float, rate: float, cutoff: float, seed: int = 0) -> None:
        self.speed = check_nonnegative("speed", speed, "m/s")
        self.rate = check_positive("rate", rate, "1/s")
        self.rc = check_positive("cutoff", cutoff, "m")
        self.seed = check_int("seed", seed, 0)
        self.rng = np.random.default_rng(self.seed)
        self._last: tuple[float, np.ndarray] | None = None

    @property
    def active(self) -> bool:
        return self.speed > 0

    def cutoff(self, kernel) -> float:
        return self.rc

    def _near(self, pg):
        """Indices into ``pg`` of the pairs inside r_c, their ``i``, ``j``, ``r`` (m) and weight ``w = 1 − r/r_c``."""
        # the pair list is cut at the kernel support (3 h): keep the few pairs inside r_c
        near = np.flatnonzero(pg.r2 < self.rc * self.rc)
        r = np.sqrt(pg.r2[near])           # not pg.r: that would take the root of every pair in the list
        return near, np.asarray(pg.i)[near], np.asarray(pg.j)[near], r, 1.0 - r / self.rc

    def accelerate(self, ctx, acc):
        pg = ctx.group("ff")
        if pg is None or len(pg) == 0:
            return
        t = float(ctx.t)
        near, i, j, r, w = self._near(pg)
        e = pg.dx[near] / np.maximum(r, 1e-300)[:, None]
        v = ctx.particles.v
        ev = np.einsum("ij,ij->i", e, v[i] - v[j])
        last = self._last
        if last is not None and last[0] == t and last[1].shape == r.shape:
            xi = last[1]
        else:
            dt = t - last[0] if last is not None and t > last[0] else 0.0
            xi = self.rng.standard_normal(r.shape) / math.sqrt(dt) if dt > 0 else np.zeros_like(r)
            self._last = (t, xi)
        a = (-self.rate * w * w * ev + math.sqrt(2.0 * self.rate) * self.speed * w * xi)[:, None] * e
        m = ctx.particles.m
        # i gets a, j gets −(m_i/m_j) a: the pair's momentum is conserved for any masses
        from ..engines.numpy_engine import segment_sum
        ratio = m[i] / m[j]
        for k in range(acc.shape[1]):
            acc[:, k] += segment_sum(i, a[:, k], acc.shape[0]) - segment_sum(j, ratio * a[:, k], acc.shape[0])

    def pair_virial(self, ctx, pg):
        """The dissipative pairs' ``r_ij·F_ij = −m_i κ w² (e·v_ij) r`` (J; J/m in 2D).

        The random pairs' virial is left out: ξ is drawn independently of the
        configuration, so its mean is exactly zero and it adds only noise. The
        dissipative part has zero mean in a steady state too (Groot & Warren
        1997); it is returned so that a measurement can check that (the
        ``thermal`` drop, docs/model.md §6e: 0.1 ± 2 Pa against an artificial-
        viscosity pressure of 1.4 kPa).
        """
        near, i, j, r, w = self._near(pg)
        v = ctx.particles.v
        # r_ij·v_ij = r (e·v_ij)
        rv = np.einsum("ij,ij->i", pg.dx[near], v[i] - v[j])
        return near, -ctx.particles.m[i] * self.rate * w * w * rv

    def timestep_limit(self, ctx):
        return 0.2 / self.rate

    def __repr__(self) -> str:
        return f"DPDThermostat(speed={self.speed:g} m/s, rate={self.rate:g} 1/s, cutoff={self.rc:g} m)"

"""Boundaries: walls (fixed, moving), the dummy-particle wall treatment, periodicity.

Solid particles are never moved by forces. A :class:`Boundary` may

* prescribe the motion of solid particles (:meth:`Boundary.move`),
* give solids the fields a force reads (:meth:`Boundary.prepare`, called
  after the fluid pressure is known and before the forces), and
* declare periodic axes (:attr:`Boundary.periodic`).

The paper's repulsive wall force is a :class:`~sphlab.forces.base.Force`
(it adds accelerations); it plugs in beside these without changes here.
"""
from __future__ import annotations

from abc import ABC
from typing import Callable

import numpy as np

from .errors import ParameterError
from .particles import SOLID
from .validation import check_array, check_int, check_real


class Boundary(ABC):
    """Base class; every hook is optional."""

    groups: tuple = ()
    periodic: dict = {}

    def setup(self, particles, kernel, eos) -> None:
        """Validate against the particle set, once."""

    def move(self, particles, t0: float, t1: float) -> None:
        """Advance prescribed solid motion from time t0 to t1 (s)."""

    def prepare(self, ctx) -> None:
        """Set solid fields (pressure, density, ghost velocity) for this evaluation."""

    @property
    def moves(self) -> bool:
        """True when this boundary moves solid particles."""
        return False


def _selection(particles, select) -> np.ndarray:
    """Solid indices chosen by a boolean mask, an index array, or a ``tag`` value."""
    if isinstance(select, (int, np.integer)) and not isinstance(select, bool):
        tag = particles.fields.get("tag")
        if tag is None:
            raise ParameterError("select by tag needs a 'tag' field on the particles")
        idx = np.flatnonzero((tag == select) & (particles.kind == SOLID))
    else:
        sel = np.asarray(select)
        idx = np.flatnonzero(sel) if sel.dtype == bool else sel.astype(np.int64)
    if idx.size == 0:
        raise ParameterError("wall selection is empty")
    if np.any(particles.kind[idx] != SOLID):
        raise ParameterError("a wall selection may only contain solid particles")
    return idx


class MovingWall(Boundary):
    """Solid particles moving rigidly with a prescribed velocity ``v(t)`` (m/s).

    Parameters
    ----------
    select : int, bool mask or index array
        The wall's particles: a ``tag`` field value, or a mask/indices
        (global, i.e. after fluids-first sorting; a tag is safest).
    velocity : array-like (d,) or callable t -> (d,)
        Wall velocity (m/s); the paper's shifting substrate moves along y.
    t_stop : float, optional
        Time (s) after which the wall stops (e.g. travel / speed).
    """

    def __init__(self, select, velocity, t_stop: float | None = None) -> None:
        self.select = select
        if callable(velocity):
            self._vel: Callable = velocity
        else:
            v = check_array("velocity", np.atleast_1d(velocity))
            self._vel = lambda t, v=v: v
        self.t_stop = None if t_stop is None else check_real("t_stop", t_stop, "s")
        self.idx: np.ndarray | None = None

    @property
    def moves(self) -> bool:
        return True

    def velocity(self, t: float) -> np.ndarray:
        if self.t_stop is not None and t >= self.t_stop:
            return np.zeros_like(np.asarray(self._vel(0.0), dtype=float))
        return np.asarray(self._vel(t), dtype=float)

    def setup(self, particles, kernel, eos):
        self.idx = _selection(particles, self.select)
        if self.velocity(0.0).shape != (particles.dim,):
            raise ParameterError(f"velocity must have {particles.dim} components")
        particles.v[self.idx] = self.velocity(0.0)

    def move(self, particles, t0, t1):
        dt = t1 - t0
        if self.t_stop is not None and t0 < self.t_stop < t1:
            disp = self.velocity(0.5 * (t0 + self.t_stop)) * (self.t_stop - t0)
        else:
            disp = self.velocity(0.5 * (t0 + t1)) * dt
        particles.x[self.idx] += disp
        particles.v[self.idx] = self.velocity(t1)


class DummyWall(Boundary):
    """Dummy-particle wall of Adami, Hu & Adams (2012).

    Solids take the pressure extrapolated from the fluid,
    ``p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f (x_w − x_f) W_wf] / Σ_f W_wf``,
    the matching density ``ρ_w = EOS⁻¹(p_w)``, and, for viscous forces, the
    no-slip ghost velocity ``u_w = 2 v_w − Σ_f v_f W_wf / Σ_f W_wf``.
    Use it with ``PressureGradient(solids=True)`` (and optionally viscous
    forces with ``solids=True``) to make walls hold fluid.

    Parameters
    ----------
    gravity : array-like (d,)
        Body acceleration of the fluid (m/s²), for the hydrostatic term.
    no_slip : bool
        Provide the ghost velocity (field ``u_wall``).
    clamp_negative : bool
        Clip the extrapolated wall pressure at 0. Near a free surface the
        extrapolated pressure turns negative and the wall then *pulls* fluid
        into itself (a falling free surface along a wall can leak through it,
        as in a finely resolved dam break); a non-negative wall pressure only
        pushes. Off by default: a column at rest is more exact without it.
    """

    groups = ("fs",)

    def __init__(self, gravity=None, no_slip: bool = True, clamp_negative: bool = False) -> None:
        self.gravity = None if gravity is None else check_array("gravity", np.atleast_1d(gravity))
        self.no_slip = bool(no_slip)
        self.clamp_negative = bool(clamp_negative)

    def setup(self, particles, kernel, eos):
        if particles.n_solid == 0:
            raise ParameterError("DummyWall needs solid particles")
        g = np.zeros(particles.dim) if self.gravity is None else self.gravity
        if g.shape != (particles.dim,):
            raise ParameterError(f"gravity must have {particles.dim} components")
        self._g = g
        if self.no_slip:
            particles.fields.setdefault("u_wall", particles.v.copy())

    def prepare(self, ctx):
        from .engines.numpy_engine import segment_sum
        P = ctx.particles
        fs = ctx.group("fs")
        nf = ctx.n_fluid
        n = P.n
        sw = np.zeros(n)
        sp = np.zeros(n)
        pairs = fs is not None and len(fs) > 0
        if pairs:
            W = fs.W
            i, j = np.asarray(fs.i), fs.j
            sw = segment_sum(j, W, n)
            # x_w − x_f = −dx (dx = x_f − x_w in the fs group)
            gdx = -(np.asarray(fs.dx) @ self._g)
            sp = segment_sum(j, (P.p[i] + P.rho[i] * gdx) * W, n)
        solid = slice(nf, n)
        has = sw[solid] > 0
        ps = np.where(has, sp[solid] / np.where(has, sw[solid], 1.0), 0.0)
        if self.clamp_negative:
            ps = np.maximum(ps, 0.0)
        P.p[solid] = ps
        P.rho[solid] = ctx.eos.density(ps)
        if self.no_slip:
            sv = np.zeros((n, P.dim))
            if pairs:
                for k in range(P.dim):
                    sv[:, k] = segment_sum(j, P.v[i, k] * W, n)
            vt = np.where(has[:, None], sv[solid] / np.where(has, sw[solid], 1.0)[:, None], P.v[solid])
            P.fields["u_wall"][solid] = 2.0 * P.v[solid] - vt
            P.fields["u_wall"][:nf] = P.v[:nf]


class Periodic(Boundary):
    """A periodic axis ``axis`` with interval ``[lo, hi)`` (m)."""

    def __init__(self, axis: int, lo: float, hi: float) -> None:
        self.axis = check_int("axis", axis, 0, 2)
        lo = check_real("lo", lo, "m")
        hi = check_real("hi", hi, "m")
        if hi <= lo:
            raise ParameterError(f"periodic interval needs hi > lo, got [{lo}, {hi})")
        self.periodic = {self.axis: (lo, hi)}

    def setup(self, particles, kernel, eos):
        if self.axis >= particles.dim:
            raise ParameterError(f"axis must be < dim = {particles.dim}, got {self.axis}")
        lo, hi = self.periodic[self.axis]
        if hi - lo < 2 * kernel.support:
            raise ParameterError(f"periodic length {hi - lo:g} m must be >= 2 kernel supports "
                                 f"({2 * kernel.support:g} m)")

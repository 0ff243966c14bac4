"""Boundaries: walls (fixed, moving), the dummy-particle wall treatment, periodicity.

Solid particles are never moved by forces. A :class:`Boundary` may

* prescribe the motion of solid particles (:meth:`Boundary.move`),
* give solids the fields a force reads (:meth:`Boundary.prepare`, called
  after the fluid pressure is known and before the forces), from sums over
  the fluid neighbours of each solid that it declares as pair functions
  (:meth:`Boundary.pair_sums`: run by the solver's engine like a force's,
  read in ``prepare`` with ``ctx.pair_sum``), and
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

    def pair_sums(self, particles) -> tuple:
        """Pair functions summed onto the solid ``j`` of every fluid–solid pair before :meth:`prepare`.

        Each is read like a force's pair function (:mod:`sphlab.forces.base`:
        ``i`` the fluid particle, ``j`` the solid) and returns a scalar;
        ``prepare`` reads the per-particle sums with ``ctx.pair_sum(self, fn)``.
        Needs ``"fs"`` in :attr:`groups`. Default: none.
        """
        return ()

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

    def parameters(self, group: str) -> dict:
        """The body acceleration's components ``g0, g1, g2`` (m/s², 0 beyond the dimension) for the pair sums."""
        g = np.zeros(3)
        g[:self._g.size] = self._g
        return {"g0": g[0], "g1": g[1], "g2": g[2]}

    # the sums over the fluid neighbours f of each wall particle w (i = f, j = w; x_w − x_f = −x_ij)
    @staticmethod
    def weight(W):
        """Σ_f W_wf."""
        return W

    @staticmethod
    def pressure(p_i, rho_i, W, dx0, dx1, dx2, g0, g1, g2):
        """Σ_f [p_f + ρ_f g·(x_w − x_f)] W_wf (the wall's own acceleration is not subtracted: walls at rest)."""
        return (p_i - rho_i * (g0 * dx0 + g1 * dx1 + g2 * dx2)) * W

    @staticmethod
    def velocity0(v0_i, W):
        """Σ_f v_f W_wf, first component."""
        return v0_i * W

    @staticmethod
    def velocity1(v1_i, W):
        """Σ_f v_f W_wf, second component."""
        return v1_i * W

    @staticmethod
    def velocity2(v2_i, W):
        """Σ_f v_f W_wf, third component."""
        return v2_i * W

    def pair_sums(self, particles) -> tuple:
        sums = (self.weight, self.pressure)
        if self.no_slip:
            sums += (self.velocity0, self.velocity1, self.velocity2)[:particles.dim]
        return sums

    def prepare(self, ctx):
        P = ctx.particles
        nf, n = ctx.n_fluid, P.n
        solid = slice(nf, n)
        sw = ctx.pair_sum(self, self.weight)[solid]
        has = sw > 0
        inv = np.where(has, 1.0 / np.where(has, sw, 1.0), 0.0)
        ps = ctx.pair_sum(self, self.pressure)[solid] * inv
        if self.clamp_negative:
            ps = np.maximum(ps, 0.0)
        P.p[solid] = ps
        P.rho[solid] = ctx.eos.density(ps)
        if self.no_slip:
            velocity = (self.velocity0, self.velocity1, self.velocity2)[:P.dim]
            vt = np.stack([ctx.pair_sum(self, fn)[solid] * inv for fn in velocity], axis=1)
            vt = np.where(has[:, None], vt, P.v[solid])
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

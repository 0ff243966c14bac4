"""Time-step control (Morris, Fox & Zhu 1997; Monaghan 1992).

``Δt = safety · min(Δt_cfl, Δt_force, limits of the forces)`` with

* ``Δt_cfl = C_cfl · h / (c_max + |v|_max)``,
* ``Δt_force = C_f · sqrt(h / |a|_max)``,
* each force's own limit (viscous ``0.125 h²/ν``, capillary, pair stiffness …).

A fixed Δt (``TimeStep(fixed=dt)``, the scenes' ``dt`` parameter) may exceed
the computed limit by at most :data:`FIXED_DT_MAX_RATIO` (1.5, the smallest
stable factor measured in ``docs/stability.md``: the capillary scene fails at
2 ×). Above it the run is refused before its first step
(:class:`~sphlab.errors.ParameterError`), and a run whose limit falls below
``dt / FIXED_DT_MAX_RATIO`` later is stopped (:class:`TimeStepLimitExceeded`,
which :meth:`Solver.run <sphlab.solver.Solver.run>` reports as a divergence):
a result computed beyond a stated stability limit is not reported as a
result. Between 1 × and 1.5 × a warning is issued once.
"""
from __future__ import annotations

import warnings

import numpy as np

from .errors import ParameterError, SphlabError
from .validation import check_positive, check_range

#: the largest factor by which a fixed time step may exceed the computed stability limit
FIXED_DT_MAX_RATIO = 1.5


class TimeStepWarning(UserWarning):
    """A fixed Δt exceeds the computed stability limit."""


class TimeStepLimitExceeded(SphlabError, RuntimeError):
    """During a run, a fixed Δt exceeded ``max_ratio`` times the limit computed at the current state."""


class TimeStep:
    """Adaptive or fixed time step.

    Parameters
    ----------
    cfl : float
        Courant coefficient C_cfl (0.25).
    force : float
        Acceleration coefficient C_f (0.25).
    safety : float
        Factor in (0, 1] applied to the minimum of the limits.
    fixed : float, optional
        A fixed Δt (s); a warning is issued (once) when it exceeds the limit.
    dt_max : float, optional
        Upper bound (s) on the adaptive step.
    max_ratio : float or None
        The most a fixed Δt may exceed the computed limit (default
        :data:`FIXED_DT_MAX_RATIO` = 1.5): refused before the run
        (:meth:`check_fixed`), :class:`TimeStepLimitExceeded` during it.
        ``None``: warn only (the stress tests probe unstable steps on purpose).
    """

    def __init__(self, cfl: float = 0.25, force: float = 0.25, safety: float = 1.0,
                 fixed: float | None = None, dt_max: float | None = None,
                 max_ratio: float | None = FIXED_DT_MAX_RATIO) -> None:
        self.cfl = check_range("cfl", cfl, 0.0, 10.0, lo_open=True)
        self.force = check_range("force", force, 0.0, 10.0, lo_open=True)
        self.safety = check_range("safety", safety, 0.0, 10.0, lo_open=True)
        self.fixed = None if fixed is None else check_positive("dt", fixed, "s")
        self.dt_max = None if dt_max is None else check_positive("dt_max", dt_max, "s")
        self.max_ratio = None if max_ratio is None else check_range("max_ratio", max_ratio, 1.0, None)
        #: whether the warning of a fixed dt above the limit has been given (True silences it: a stress sweep)
        self.warned = False
        self.last_limits: dict[str, float] = {}

    def limit_of(self, lim: dict[str, float]) -> float:
        """The stable step (s) of the limits ``lim``: ``safety · min(lim)``, capped at ``dt_max``."""
        dt_lim = self.safety * min(lim.values())
        if self.dt_max is not None:
            dt_lim = min(dt_lim, self.dt_max)
        return dt_lim

    def check_fixed(self, dt_lim: float, lim: dict[str, float]) -> None:
        """``ParameterError`` when the fixed step exceeds ``max_ratio`` × ``dt_lim`` (before a run)."""
        msg = self._over(dt_lim, lim)
        if msg:
            raise ParameterError(f"{msg}: use dt <= {self.max_ratio * dt_lim:.3g} s or the adaptive step (dt = 0)")

    def _over(self, dt_lim: float, lim: dict[str, float]) -> str:
        if self.fixed is None or self.max_ratio is None or not (dt_lim > 0) or self.fixed <= self.max_ratio * dt_lim:
            return ""
        which = min(lim, key=lim.get)
        return (f"parameter 'dt' = {self.fixed:.3g} s is {self.fixed / dt_lim:.3g} x the computed stability limit "
                f"{dt_lim:.3g} s (binding: {which}); a fixed dt may exceed it by at most {self.max_ratio:g} x")

    def limits(self, ctx, acc: np.ndarray, forces) -> dict[str, float]:
        """Every stability limit (s) at the current state, by name."""
        f = ctx.fluid
        P = ctx.particles
        h = ctx.kernel.h
        vmax = float(np.sqrt(np.max(np.einsum("ij,ij->i", P.v[f], P.v[f])))) if ctx.n_fluid else 0.0
        cmax = float(np.max(ctx.c[f])) if ctx.n_fluid else ctx.eos.c0
        out = {"cfl": self.cfl * h / (cmax + vmax)}
        amax = float(np.sqrt(np.max(np.einsum("ij,ij->i", acc[f], acc[f])))) if ctx.n_fluid else 0.0
        if amax > 0:
            out["force"] = self.force * np.sqrt(h / amax)
        for fo in forces:
            lim = fo.timestep_limit(ctx)
            if lim is not None:
                out[fo.name] = float(lim)
        return out

    def __call__(self, ctx, acc, forces, limits: dict[str, float] | None = None) -> float:
        """The Δt (s) of the next step; ``limits`` replaces :meth:`limits` (a restored checkpoint's)."""
        lim = dict(limits) if limits is not None else self.limits(ctx, acc, forces)
        self.last_limits = lim
        dt_lim = self.limit_of(lim)
        if self.fixed is not None:
            over = self._over(dt_lim, lim)
            if over:
                raise TimeStepLimitExceeded(over)
            if self.fixed > dt_lim and not self.warned:
                which = min(lim, key=lim.get)
                warnings.warn(f"fixed dt = {self.fixed:.3g} s exceeds the computed limit {dt_lim:.3g} s "
                              f"(binding: {which}); the run may become unstable", TimeStepWarning, stacklevel=3)
                self.warned = True
            return self.fixed
        if not np.isfinite(dt_lim) or dt_lim <= 0:
            raise ParameterError(f"computed time step is not positive ({dt_lim}); limits: {lim}")
        return dt_lim

    def __repr__(self) -> str:
        return (f"TimeStep(cfl={self.cfl}, force={self.force}, safety={self.safety}, fixed={self.fixed}, "
                f"max_ratio={self.max_ratio})")

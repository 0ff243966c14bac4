"""The WCSPH solver: composes particles, kernel, EOS, density, forces,
boundaries, an integrator and a time-step controller.

One evaluation (:meth:`Solver.derivatives`) does, in order:

1. pair geometry of the groups some component needs (Verlet lists, once),
2. fluid density (summation) — or dρ/dt (continuity) at the end,
3. pressure from the EOS and the local sound speed,
4. boundaries' ``prepare`` (solid pressure / ghost velocity),
5. every active force adds its acceleration.

Nothing scene-specific lives here.
"""
from __future__ import annotations

import json
import math
import os
import signal
import time as _time
from typing import Callable, Iterable

import numpy as np

from .boundaries import Boundary
from .context import StepContext
from .density import DensityModel, make_density
from .eos import EquationOfState
from .errors import ParameterError, ParameterTypeError, SimulationDiverged, SphlabError
from ._scatter import scatter_gradient
from .forces.base import Force, GradientForce
from .integrators import Integrator, make_integrator
from .kernels import Kernel
from .neighbours import Domain, NeighbourSearch
from .particles import Particles
from .timestep import TimeStep
from .validation import check_int, check_nonnegative, check_positive, check_range, check_real


class DivergenceCheck:
    """Cheap invariants checked after every (``every``-th) step.

    In this order (the first that fails is reported):

    1. finite fluid positions (m), velocities (m/s), densities and accelerations,
    2. fluid density ratio ρ/ρ0 inside ``rho_ratio``,
    3. fluid speed ``|v|`` below ``max_mach`` · c0,
    4. with ``penetration``: no liquid inside solids. A fluid particle ``i``
       fails when, for a solid ``j`` closer than one spacing ``s_j`` (from the
       solid's mass, ``s_j = (m_j/ρ0)^(1/d)``), it is closer than
       ``min_wall_distance · s_j`` or lies behind the plane through ``x_j``
       normal to the solid's ``normal`` field (i.e. more than half a spacing
       inside the wall face). It reads the ``"fs"`` pair group of the last
       evaluation, so it costs nothing when the scene has no fluid–solid pairs.
       A force that stands for a wall without solid particles (e.g.
       :class:`~sphlab.forces.planar_wall.PlanarWall`) reports its own
       penetrating particles through :meth:`Force.penetrating
       <sphlab.forces.base.Force.penetrating>`.

    Every check is a handful of vectorised reductions over the fluid (and the
    fluid–solid pairs); the full set costs well under 5 % of a step
    (``docs/stability.md``).

    Parameters
    ----------
    rho_ratio : (float, float)
        Allowed range of ρ/ρ0 for fluid particles, ``0 < lo < 1 < hi``.
    max_mach : float
        Largest allowed ``|v|/c0``.
    every : int
        Check every ``every`` steps (1 = every step).
    penetration : bool
        Also check that no liquid is inside a solid.
    min_wall_distance : float
        Fraction of the spacing below which a fluid–solid distance counts as
        penetration, in [0, 1).
    penetration_every : int
        The penetration check runs on every ``penetration_every``-th check
        only (penetration builds up over several steps; with a compiled
        backend the fluid–solid pair geometry is computed for this check alone).
    """

    def __init__(self, rho_ratio=(0.2, 5.0), max_mach: float = 1.0, every: int = 1,
                 penetration: bool = True, min_wall_distance: float = 0.25, penetration_every: int = 10) -> None:
        if isinstance(rho_ratio, (str, bytes)) or not hasattr(rho_ratio, "__len__") or len(rho_ratio) != 2:
            raise ParameterTypeError(f"rho_ratio must be a pair (lo, hi) of numbers, got {rho_ratio!r}")
        lo = check_real("rho_ratio[0]", rho_ratio[0])
        hi = check_real("rho_ratio[1]", rho_ratio[1])
        if not 0 < lo < 1 < hi:
            raise ParameterError(f"rho_ratio must satisfy 0 < lo < 1 < hi, got {tuple(rho_ratio)}")
        self.rho_ratio = (lo, hi)
        self.max_mach = check_positive("max_mach", max_mach)
        self.every = check_int("every", every, 1)
        if not isinstance(penetration, (bool, np.bool_)):
            raise ParameterTypeError(f"penetration must be True or False, got {penetration!r}")
        self.penetration = bool(penetration)
        self.min_wall_distance = check_range("min_wall_distance", min_wall_distance, 0.0, 1.0, hi_open=True)
        self.penetration_every = check_int("penetration_every", penetration_every, 1)

    def __repr__(self) -> str:
        return (f"DivergenceCheck(rho_ratio={self.rho_ratio}, max_mach={self.max_mach:g}, every={self.every}, "
                f"penetration={self.penetration})")

    def __call__(self, solver: "Solver") -> tuple[str, np.ndarray, str, str] | None:
        """The first violated invariant as ``(quantity, particles, detail, hint)``, or ``None``.

        The common case (nothing wrong) costs six NumPy reductions: NaN/inf
        propagate through sums, minima and maxima, so one comparison per
        quantity decides; only a failure runs the detailed diagnosis.
        """
        P = solver.particles
        nf = solver.n_fluid
        rho0 = solver.eos.rho0
        lo, hi = self.rho_ratio
        vmax = self.max_mach * solver.eos.c0
        rho = P.rho[:nf]
        v = P.v[:nf]
        ok = (math.isfinite(P.x[:nf].sum()) and (solver.acc is None or math.isfinite(solver.acc[:nf].sum()))
              and lo * rho0 <= rho.min() and rho.max() <= hi * rho0
              and np.einsum("ij,ij->i", v, v).max() <= vmax * vmax)
        if not ok:
            return self._diagnose(solver)
        if self.penetration and (solver.step_count // self.every) % self.penetration_every == 0:
            idx = self.wall_penetration(solver, self.min_wall_distance)
            if idx is not None and idx.size:
                return ("liquid inside solids", idx,
                        f"{idx.size} fluid particle(s) closer than {self.min_wall_distance:g} spacing to, "
                        "or behind the surface plane of, a solid particle",
                        "reduce the time step, or strengthen the wall (more layers, DummyWall, "
                        "a repulsive wall force)")
        return None

    def _diagnose(self, solver: "Solver") -> tuple[str, np.ndarray, str, str] | None:
        """The detailed, ordered checks (run only when the fast path found something)."""
        P = solver.particles
        nf = solver.n_fluid
        arrays = [("position", P.x[:nf]), ("velocity", P.v[:nf]), ("density", P.rho[:nf])]
        if solver.acc is not None:
            arrays.append(("acceleration", solver.acc[:nf]))
        for name, arr in arrays:
            bad = ~np.isfinite(arr)
            if bad.ndim > 1:
                bad = bad.any(axis=1)
            if bad.any():
                idx = np.flatnonzero(bad)
                return (f"finite {name}", idx, f"{idx.size} fluid particle(s) have NaN/inf {name}",
                        "reduce the time step")
        rho0 = solver.eos.rho0
        lo, hi = self.rho_ratio
        ratio = P.rho[:nf] / rho0
        rmin, rmax = float(ratio.min()), float(ratio.max())
        if rmin < lo or rmax > hi:
            idx = np.flatnonzero((ratio < lo) | (ratio > hi))
            hint = "reduce the time step or increase the sound speed c0"
            if solver.step_count <= 1:          # wrong from the start: no time step could have caused it
                hint = ("the densities are out of range from the first step: check the kernel's h against the "
                        "particle spacing (h = 1.3 L0 or 3 L0 for the Gaussian) and the masses (rho = sum m W)")
            return ("density ratio", idx, f"rho/rho0 spans [{rmin:.4g}, {rmax:.4g}], allowed [{lo:g}, {hi:g}]",
                    hint)
        vmax = self.max_mach * solver.eos.c0
        speed2 = np.einsum("ij,ij->i", P.v[:nf], P.v[:nf])
        idx = np.flatnonzero(speed2 > vmax * vmax)
        if idx.size:
            return ("speed", idx,
                    f"max |v| = {math.sqrt(float(speed2.max())):.4g} m/s exceeds {self.max_mach:g} c0 = {vmax:.4g} m/s",
                    "reduce the time step or increase the sound speed c0")
        return None   # a sum overflowed to inf on finite values: not a failure

    @staticmethod
    def wall_penetration(solver: "Solver", min_wall_distance: float = 0.25) -> np.ndarray | None:
        """Fluid particles inside solids (see :class:`DivergenceCheck`); ``None`` when not checkable.

        Uses the ``"fs"`` pair group of the solver's last evaluation and the solid
        ``normal`` field (if present; solids without normals get only the distance test).
        """
        own = [idx for idx in (f.penetrating(solver) for f in solver.forces) if idx is not None]
        by_pairs = DivergenceCheck._pair_penetration(solver, min_wall_distance)
        if not own:
            return by_pairs
        found = np.concatenate(own + ([] if by_pairs is None else [by_pairs])).astype(np.int64)
        return np.unique(found)

    @staticmethod
    def _pair_penetration(solver: "Solver", min_wall_distance: float) -> np.ndarray | None:
        ctx = solver.ctx
        fs = ctx.group("fs") if ctx is not None else None
        if fs is None or len(fs) == 0:
            return None
        P = solver.particles
        nf = solver.n_fluid
        cache = getattr(solver, "_wall_spacing", None)
        if cache is None or cache.shape != (P.n - nf,):
            cache = (P.m[nf:] / solver.eos.rho0) ** (1.0 / P.dim)
            solver._wall_spacing = cache
        smax = float(cache.max())
        k = np.flatnonzero(fs.r < smax)
        if k.size == 0:
            return np.zeros(0, np.int64)
        i, j, r = fs.i[k], fs.j[k], fs.r[k]
        s = cache[j - nf]
        near = r < s
        bad = near & (r < min_wall_distance * s)
        nrm = P.fields.get("normal")
        if nrm is not None and nrm.shape == P.x.shape:
            behind = np.einsum("ij,ij->i", fs.dx[k], nrm[j]) < 0.0
            bad |= near & behind
        return np.unique(i[bad])


def _as_list(name: str, items, kind: type) -> list:
    """``items`` as a list: one ``kind`` instance is a list of one; something not iterable is refused."""
    if isinstance(items, kind):
        return [items]
    try:
        return list(items)
    except TypeError:
        raise ParameterTypeError(f"{name} must be a list of sphlab {kind.__name__} instances, got "
                                 f"{type(items).__name__}") from None


class Solver:
    """Weakly-compressible SPH solver.

    Parameters
    ----------
    particles : Particles
        Initial state; re-ordered fluids-first (a copy is kept internally).
    kernel : Kernel
    forces : iterable of Force
        Terms of the momentum equation; inactive ones (zero coefficient) are dropped.
    eos : EquationOfState
    boundaries : iterable of Boundary
    integrator : Integrator or str
        ``"kdk"`` (default), ``"euler"``, ``"pc"``.
    density : DensityModel or str
        ``"summation"`` (paper Eq. 8, default) or ``"continuity"`` (Eq. 3).
    timestep : TimeStep
        Adaptive by default; ``TimeStep(fixed=dt)`` for a fixed step.
    skin : float, optional
        Verlet skin (m); default 0.1 × kernel support.
    checks : DivergenceCheck or None
        Invariants checked each step; ``None`` disables them.
    t0 : float
        Start time (s).
    backend : {"auto", "numpy", "numba"}
        Who evaluates the forces (:mod:`sphlab.backends`): ``"numpy"`` the
        reference classes, ``"numba"`` fused compiled loops (the ``fast``
        extra), ``"auto"`` (default) numba when available. The resolved name
        is :attr:`backend`.
    precision : {"float64", "float32"}
        Precision of the per-step pair quantities (separations, kernel
        values, pair terms). ``"float32"`` is a NumPy-path option (≈ 1.3–1.4×
        faster on the reference block; accelerations within ~2e-7 of
        float64, ``tests/test_numpy_path.py``): separations are taken in
        float64 and rounded once, particle state and the per-particle sums
        stay float64. With ``backend="auto"`` it selects the NumPy path; the
        numba backend computes in float64 only.
    """

    def __init__(self, particles: Particles, kernel: Kernel, forces: Iterable[Force], eos: EquationOfState,
                 boundaries: Iterable[Boundary] = (), integrator: Integrator | str = "kdk",
                 density: DensityModel | str = "summation", timestep: TimeStep | None = None,
                 skin: float | None = None, checks: DivergenceCheck | None = DivergenceCheck(),
                 t0: float = 0.0, name: str = "sph", backend: str = "auto", precision: str = "float64") -> None:
        if not isinstance(particles, Particles):
            raise ParameterTypeError("particles must be a sphlab.Particles")
        if not isinstance(kernel, Kernel):
            raise ParameterTypeError("kernel must be a sphlab.kernels.Kernel (see sphlab.kernels.make_kernel)")
        if kernel.dim != particles.dim:
            raise ParameterError(f"kernel dim {kernel.dim} differs from particle dim {particles.dim}")
        if not isinstance(eos, EquationOfState):
            raise ParameterTypeError("eos must be a sphlab.eos.EquationOfState")
        self.name = name
        self.particles = particles.sorted_by_kind()
        self.n_fluid = self.particles.n_fluid
        if self.n_fluid == 0:
            raise ParameterError("the scene has no fluid particles")
        self.kernel = kernel
        self.eos = eos
        self.density = make_density(density)
        self.integrator = make_integrator(integrator)
        self.timestep = timestep or TimeStep()
        if not isinstance(self.timestep, TimeStep):
            raise ParameterTypeError("timestep must be a sphlab.timestep.TimeStep")
        self.checks = checks
        self.boundaries = _as_list("boundaries", boundaries, Boundary)
        for b in self.boundaries:
            if not isinstance(b, Boundary):
                raise ParameterTypeError(f"boundaries must be Boundary instances, got {type(b).__name__}")
        forces = _as_list("forces", forces, Force)
        for f in forces:
            if not isinstance(f, Force):
                raise ParameterTypeError(f"forces must be Force instances, got {type(f).__name__}")
        #: forces dropped at set-up because they are identically zero
        self.dropped_forces = [f for f in forces if not f.active]
        self.forces = [f for f in forces if f.active]
        #: NumPy path: add the coefficients of all :class:`GradientForce` terms (pressure,
        #: artificial viscosity) and scatter once per pair group (False: one scatter per force)
        self.fuse_gradient_forces = True

        # periodicity from the boundaries
        per = [None] * self.particles.dim
        for b in self.boundaries:
            for ax, iv in b.periodic.items():
                if ax >= self.particles.dim:
                    raise ParameterError(f"periodic axis {ax} >= dim {self.particles.dim}")
                per[ax] = iv
        self.domain = Domain(tuple(per))

        for comp in [*self.forces, *self.boundaries]:
            comp.setup(self.particles, kernel, eos)

        # pair groups and their radii: only what some component reads
        has_solids = self.particles.n_solid > 0
        cutoffs: dict[str, float] = {}

        def need(groups, radius):
            for g in groups:
                if g == "fs" and not has_solids:
                    continue
                cutoffs[g] = max(cutoffs.get(g, 0.0), radius)
        need(self.density.groups, kernel.support)
        for f in self.forces:
            need(f.groups, f.cutoff(kernel))
        for b in self.boundaries:
            need(b.groups, kernel.support)
        self.skin = 0.1 * kernel.support if skin is None else check_nonnegative("skin", skin, "m")
        from .validation import check_choice
        check_choice("precision", precision, ("float64", "float32"))
        if precision == "float32":
            if backend not in ("auto", "numpy"):
                raise ParameterError(f"precision='float32' is an option of the NumPy path; backend {backend!r} "
                                     "computes in float64 (use backend='numpy' or precision='float64')")
            backend = "numpy"
        self.neighbours = NeighbourSearch(cutoffs or {"ff": kernel.support}, self.skin, self.domain,
                                          dtype=np.float32 if precision == "float32" else np.float64)
        from .backends import make_engine
        #: the backend in use ("numpy" or "numba") and its engine (None for the NumPy reference)
        self.backend, self.engine = make_engine(self, backend)

        self.t = float(t0)
        self.step_count = 0
        self.dt = float("nan")
        self.acc: np.ndarray | None = None
        self.drho: np.ndarray | None = None
        self.ctx: StepContext | None = None
        self.last_good: dict | None = None
        self.wall_seconds = 0.0
        self._stop_requested = False
        self._init_fluid_density()

    # --- set-up ----------------------------------------------------------------
    def _init_fluid_density(self) -> None:
        """With summation density the initial ρ follows from positions at the first evaluation."""

    @property
    def groups(self) -> tuple:
        """Pair groups this solver builds."""
        return self.neighbours.groups

    # --- one evaluation ---------------------------------------------------------
    def derivatives(self, rho_kick: float = 0.0):
        """Accelerations (n, d) and dρ/dt (or None) at the current state.

        With continuity density and ``rho_kick > 0`` the density is first
        advanced by ``rho_kick · dρ/dt`` on the new geometry (see
        :mod:`sphlab.integrators`).
        """
        if self.engine is not None:
            return self.engine.derivatives(rho_kick)
        P = self.particles
        pairs = self.neighbours.update(P.x, self.n_fluid, self.kernel)
        ctx = StepContext(P, pairs, self.kernel, self.eos, self.t, self.n_fluid)
        drho = None
        f = slice(0, self.n_fluid)
        if not self.density.evolves:
            self.density.update(ctx)
        elif rho_kick:
            drho = self.density.update(ctx)
            P.rho[f] += rho_kick * drho[f]
        P.p[f] = self.eos.pressure(P.rho[f])
        ctx.c = self.eos.sound_speed(P.rho)
        for b in self.boundaries:
            b.prepare(ctx)
        acc = np.zeros_like(P.x)
        fused = self._gradient_forces() if self.fuse_gradient_forces else ()
        if fused:
            self._accelerate_gradient(ctx, fused, acc)
        for force in self.forces:
            if force not in fused:
                force.accelerate(ctx, acc)
        if self.density.evolves and drho is None:
            drho = self.density.update(ctx)
        acc[self.n_fluid:] = 0.0
        self.ctx = ctx
        return acc, drho

    def _gradient_forces(self) -> tuple:
        """The :class:`GradientForce` terms, fused when there are two or more.

        A subclass that overrides ``accelerate`` keeps its own method.
        """
        g = tuple(f for f in self.forces
                  if isinstance(f, GradientForce) and type(f).accelerate is GradientForce.accelerate)
        return g if len(g) > 1 else ()

    @staticmethod
    def _accelerate_gradient(ctx, forces, acc) -> None:
        """All gradient forces in one scatter per group: Σ_forces s_ij, then ``scatter_gradient``.

        Equal to calling each force's ``accelerate`` up to round-off (one
        scatter instead of one per force).
        """
        names = dict.fromkeys(g for f in forces for g in f.groups)
        for g, pg in ctx.groups(tuple(names)):
            s = None
            for f in forces:
                if g in f.groups:
                    c = f.coefficient(ctx, g, pg)
                    s = c if s is None else s + c
            mi, mj = ctx.pair_masses(pg)
            scatter_gradient(acc, pg, s, mi, mj, symmetric=g == "ff")

    def density_rate(self) -> np.ndarray:
        """dρ/dt on the last evaluation's pair geometry with the current velocities."""
        self.ctx.velocities_changed()
        return self.density.update(self.ctx)

    def advance_solids(self, t0: float, t1: float) -> None:
        for b in self.boundaries:
            b.move(self.particles, t0, t1)
        self.domain.wrap(self.particles.x)

    # --- stepping ---------------------------------------------------------------
    def _remember(self) -> None:
        """Copy the current particle arrays into the last-good buffer (re-used, no allocation)."""
        arrays = self.particles.arrays()
        buf = self.last_good
        fresh = buf is None or len(buf) != len(arrays) + 2
        if not fresh:
            for k, a in arrays.items():
                b = buf.get(k)
                if b is None or b.shape != a.shape or b.dtype != a.dtype:
                    fresh = True
                    break
                b[...] = a
        if fresh:
            self.last_good = buf = {k: a.copy() for k, a in arrays.items()}
        buf["t"] = self.t
        buf["step"] = self.step_count

    def step(self) -> float:
        """Advance one time step; return the Δt used (s).

        Raises
        ------
        SimulationDiverged
            When a :class:`DivergenceCheck` invariant fails after the step, or
            the state became non-finite inside it (NumPy/SciPy then fail on
            NaN positions; that is reported the same way).
        """
        if self.acc is None:
            self.acc, self.drho = self.derivatives()
        checks = self.checks
        if checks is not None and self.last_good is None:
            self._remember()
        dt = float("nan")
        try:
            pending = getattr(self, "_pending_limits", None)
            if pending is not None:
                # first step after load_state: the limits the uninterrupted run computed here
                self._pending_limits = None
                self.timestep.limits = lambda ctx, acc, forces, _lim=pending: dict(_lim)
                try:
                    dt = self.timestep(self.ctx, self.acc, self.forces)
                finally:
                    del self.timestep.limits
            else:
                dt = self.timestep(self.ctx, self.acc, self.forces)
            self._in_step = True
            self.integrator.step(self, dt)
        except (ValueError, FloatingPointError, ZeroDivisionError, OverflowError) as exc:
            # NumPy/SciPy (cKDTree) or the time-step controller failing on a non-finite state
            P, nf = self.particles, self.n_fluid
            with np.errstate(all="ignore"):
                bad = ~(np.isfinite(P.x[:nf]).all(axis=1) & np.isfinite(P.v[:nf]).all(axis=1)
                        & np.isfinite(P.rho[:nf]))
                if self.acc is not None:
                    bad |= ~np.isfinite(self.acc[:nf]).all(axis=1)
            if not bad.any():
                raise
            self.dt = dt
            self.step_count += 1
            self._diverged("finite state", np.flatnonzero(bad),
                           f"{int(bad.sum())} fluid particle(s) became NaN/inf "
                           f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})",
                           "reduce the time step", cause=exc)
        self.domain.wrap(self.particles.x)
        self.dt = dt
        self.step_count += 1
        self._in_step = False
        if checks is not None and self.step_count % checks.every == 0:
            bad = checks(self)
            if bad is not None:
                self._diverged(*bad)
            self._remember()
        return dt

    def _diverged(self, quantity: str, idx: np.ndarray, detail: str, hint: str,
                  cause: BaseException | None = None) -> None:
        """Write ``last_good.npz`` (and ``diverged.npz``) when an output dir is set; raise SimulationDiverged."""
        idx = np.asarray(idx, dtype=np.int64)
        self._in_step = False
        ts = self.timestep
        lim = ts.last_limits
        if lim:
            binding = min(lim, key=lim.get)
            dt_lim = ts.safety * min(lim.values())
            if ts.dt_max is not None:
                dt_lim = min(dt_lim, ts.dt_max)
            if ts.fixed is not None:
                suggestion = (f"{hint}: the fixed dt = {self.dt:.3g} s is {self.dt / dt_lim:.3g} x the limit "
                              f"computed at this step, {dt_lim:.3g} s (binding: {binding}); use dt <= "
                              f"{dt_lim:.3g} s or the adaptive step (dt = 0)")
            else:
                suggestion = (f"{hint}: the adaptive dt = {self.dt:.3g} s was at its limit (binding: {binding}); "
                              "try a smaller safety factor (dt_safety, e.g. 0.5) or check the parameters")
        else:
            suggestion = hint
        snap = None
        out_dir = getattr(self, "output_dir", None)
        if out_dir:
            from .io import write_arrays
            meta = {"quantity": quantity, "detail": detail, "failed_step": self.step_count, "failed_time": self.t}
            try:
                if self.last_good is not None:
                    snap = write_arrays(os.path.join(out_dir, "last_good.npz"),
                                        {k: np.asarray(v) for k, v in self.last_good.items()},
                                        kind="snapshot", meta=meta)
                write_arrays(os.path.join(out_dir, "diverged.npz"),
                             {**self.particles.arrays(), "t": np.array(self.t), "step": np.array(self.step_count)},
                             kind="snapshot", meta=meta)
            except OSError:  # never hide the divergence behind a write error
                pass
        msg = (f"simulation diverged at step {self.step_count} (t = {self.t:.6g} s): {quantity} check failed for "
               f"{idx.size} particle(s), e.g. {idx[:5].tolist()} ({detail}); {suggestion}")
        exc = SimulationDiverged(msg, step=self.step_count, time=self.t, quantity=quantity, particles=idx[:20],
                                 snapshot=snap, suggestion=suggestion)
        #: the failure, if the run diverged (checkpoint writers then keep the previous checkpoint)
        self.diverged = exc
        raise exc from cause

    def request_stop(self) -> None:
        """Ask :meth:`run` to stop after the current step (used by signal handlers)."""
        self._stop_requested = True

    def run(self, t_end: float | None = None, n_steps: int | None = None,
            callbacks: Iterable[Callable] = (), progress: bool | None = False,
            handle_signals: bool = False) -> "Solver":
        """Run until simulated time ``t_end`` (s) or for ``n_steps`` steps.

        Parameters
        ----------
        t_end : float, optional
            Stop when the simulated time reaches ``t_end`` (s).
        n_steps : int, optional
            Stop after this many steps.
        callbacks : iterable
            :class:`~sphlab.observers.Observer` objects or plain callables
            ``f(solver)`` (called every step).
        progress : bool or None
            Show a progress bar (``None``: inside a Jupyter kernel or when stderr is a terminal).
        handle_signals : bool
            On SIGINT/SIGTERM finish the current step, let observers write
            their final output (a :class:`~sphlab.observers.Checkpointer`
            writes a checkpoint) and raise :class:`~sphlab.errors.RunInterrupted`.
            A second signal interrupts at once (``KeyboardInterrupt``); no
            checkpoint is written from a half-done step.

        Raises
        ------
        SimulationDiverged
            A stability check failed (see :class:`DivergenceCheck`).
        RunInterrupted
            A signal stopped the run (only with ``handle_signals``).
        """
        if t_end is None and n_steps is None:
            raise ParameterError("run needs t_end (s) or n_steps")
        if t_end is not None:
            t_end = check_nonnegative("t_end", t_end, "s")
        if n_steps is not None:
            n_steps = check_int("n_steps", n_steps, 0)
        from .observers import as_observer, ProgressBar
        obs = [as_observer(c) for c in callbacks]
        if progress is None:
            progress = ProgressBar.enabled_by_default()
        if progress:
            obs.append(ProgressBar(t_end=t_end, n_steps=n_steps))
        old = {}
        received: list[int] = []
        if handle_signals:
            def _handler(signum, frame):
                if received:  # second signal: stop now
                    raise KeyboardInterrupt
                received.append(signum)
                self.request_stop()
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    old[sig] = signal.signal(sig, _handler)
                except ValueError:  # not the main thread
                    pass
        start_step = self.step_count
        t_wall = _time.perf_counter()
        self._stop_requested = False
        self.diverged = None
        try:
            if self.acc is None:
                self.acc, self.drho = self.derivatives()
            for o in obs:
                o.start(self)
            while True:
                if n_steps is not None and self.step_count - start_step >= n_steps:
                    break
                if t_end is not None and self.t >= t_end * (1 - 1e-12):
                    break
                if self._stop_requested:
                    break
                self.step()
                for o in obs:
                    o.maybe(self)
        finally:
            self.wall_seconds += _time.perf_counter() - t_wall
            for o in obs:
                try:
                    o.finish(self)
                except Exception:  # never mask the original error
                    if not _in_exception():
                        raise
            for sig, h in old.items():
                signal.signal(sig, h)
        if received:
            from .errors import RunInterrupted
            name = signal.Signals(received[0]).name
            raise RunInterrupted(f"stopped by {name} at step {self.step_count} (t = {self.t:.6g} s)",
                                 signum=received[0], step=self.step_count, time=self.t)
        return self

    # --- state ---------------------------------------------------------------
    def state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue this run bit-identically.

        Particle arrays and fields, time, step, last Δt, the cached
        derivatives, the neighbour-list state (reference positions and
        candidate pairs), the time-step limits the next step will use, and the
        state of any component's random generator.
        """
        out = {k: a.copy() for k, a in self.particles.arrays().items()}
        out["t"] = np.array(self.t)
        out["step"] = np.array(self.step_count)
        out["dt"] = np.array(self.dt)
        out["n_fluid"] = np.array(self.n_fluid)
        if self.acc is not None:
            out["acc"] = self.acc.copy()
        if self.drho is not None:
            out["drho"] = self.drho.copy()
        if self.acc is not None and self.ctx is not None:
            lim = self.timestep.limits(self.ctx, self.acc, self.forces)
            out["ts_limit_names"] = np.array(list(lim), dtype=str)
            out["ts_limit_values"] = np.array([float(v) for v in lim.values()], dtype=float)
        out["timestep_warned"] = np.array(self.timestep._warned)
        out["wall_seconds"] = np.array(self.wall_seconds)
        # components holding a numpy Generator as ``rng``: their state travels with the checkpoint
        owners = [c for c in (*self.forces, *self.boundaries, self.integrator, self.density, self.timestep)
                  if isinstance(getattr(c, "rng", None), np.random.Generator)]
        for k, c in enumerate(owners):
            out[f"rng_{k}"] = np.frombuffer(json.dumps(c.rng.bit_generator.state).encode(), dtype=np.uint8)
        out.update(self.neighbours.state())
        return out

    def load_state(self, arrays) -> None:
        """Restore :meth:`state` (a checkpoint) into this solver.

        Raises
        ------
        SnapshotError
            The arrays do not belong to this scene (particle count, dimension,
            kinds, missing or mis-shaped arrays).
        """
        from .errors import SnapshotError
        missing = [k for k in ("x", "v", "m", "rho", "p", "kind", "t", "step", "dt", "nb_counts") if k not in arrays]
        if missing:
            raise SnapshotError(f"checkpoint lacks the array(s) {missing}")
        # a NaN time would never reach t_end: the run loop would step forever
        for k, unit, what in (("t", "s", "a finite time >= 0"), ("dt", "s", "a finite time step >= 0"),
                              ("step", "", "a whole step count >= 0")):
            a = np.asarray(arrays[k])
            ok = a.shape == () and a.dtype.kind in "fiu" and np.isfinite(a) and a >= 0
            if ok and k == "step":
                ok = float(a) == int(a)
            if not ok:
                raise SnapshotError(f"checkpoint array {k!r} must be {what}{' ' + unit if unit else ''}, "
                                    f"got {a!r}")
        try:
            P = Particles.from_arrays(arrays)
        except SphlabError as exc:
            raise SnapshotError(f"checkpoint holds invalid particle arrays: {exc}") from None
        S = self.particles
        if P.n != S.n or P.dim != S.dim or not np.array_equal(P.kind, S.kind):
            raise SnapshotError(f"checkpoint holds {P.n} particles ({P.n_fluid} fluid) in {P.dim}D; this scene has "
                                f"{S.n} ({self.n_fluid} fluid) in {S.dim}D: it was written by another scene or "
                                "other parameters")
        if set(P.fields) != set(S.fields) or any(P.fields[k].shape != S.fields[k].shape for k in P.fields):
            raise SnapshotError(f"checkpoint particle fields {sorted(P.fields)} differ from this scene's "
                                f"{sorted(S.fields)}")
        for k in ("acc",):
            if k in arrays and np.shape(arrays[k]) != S.x.shape:
                raise SnapshotError(f"checkpoint array {k!r} has shape {np.shape(arrays[k])}, expected {S.x.shape}")
        if "drho" in arrays and np.shape(arrays["drho"]) != (S.n,):
            raise SnapshotError(f"checkpoint array 'drho' has shape {np.shape(arrays['drho'])}, expected {(S.n,)}")
        owners = [c for c in (*self.forces, *self.boundaries, self.integrator, self.density, self.timestep)
                  if isinstance(getattr(c, "rng", None), np.random.Generator)]
        if sum(1 for k in arrays if k.startswith("rng_")) != len(owners):
            raise SnapshotError("checkpoint random-generator states do not match this solver's components")

        def restore_particles():
            for k in ("x", "v", "m", "rho", "p"):
                getattr(S, k)[...] = getattr(P, k)
            for k, a in P.fields.items():
                S.fields[k][...] = a          # in place: components may hold references
        restore_particles()
        self.t = float(arrays["t"])
        self.step_count = int(arrays["step"])
        self.dt = float(arrays["dt"])
        self.acc = np.array(arrays["acc"]) if "acc" in arrays else None
        self.drho = np.array(arrays["drho"]) if "drho" in arrays else None
        self.timestep._warned = bool(arrays["timestep_warned"]) if "timestep_warned" in arrays else False
        self.wall_seconds = float(arrays["wall_seconds"]) if "wall_seconds" in arrays else 0.0
        for k, c in enumerate(owners):
            c.rng.bit_generator.state = json.loads(np.asarray(arrays[f"rng_{k}"]).tobytes().decode())
        self.neighbours.load_state(arrays)
        self.last_good = None
        self.diverged = None
        self._pending_limits = None
        if self.acc is not None:
            # Rebuild the evaluation context (pair geometry for the next step) without changing the
            # state: derivatives() rewrites densities, wall fields and may touch the neighbour lists.
            self.derivatives()
            restore_particles()
            self.neighbours.load_state(arrays)
            if "ts_limit_names" in arrays:
                self._pending_limits = dict(zip(np.asarray(arrays["ts_limit_names"]).tolist(),
                                                np.asarray(arrays["ts_limit_values"]).tolist()))

    def describe(self) -> str:
        """A readable summary of the composition."""
        lines = [f"Solver '{self.name}': {self.particles!r}", f"  kernel: {self.kernel!r}", f"  eos: {self.eos!r}",
                 f"  density: {self.density!r}", f"  integrator: {self.integrator!r}", f"  timestep: {self.timestep!r}",
                 f"  pair groups: " + ", ".join(f"{g} (r < {c:.3g} m)" for g, c in self.neighbours.cutoffs.items())]
        lines += [f"  force: {f!r}" for f in self.forces]
        lines += [f"  dropped (zero): {f!r}" for f in self.dropped_forces]
        lines += [f"  boundary: {type(b).__name__}" for b in self.boundaries]
        return "\n".join(lines)


def _in_exception() -> bool:
    import sys
    return sys.exc_info()[0] is not None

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

import math
import os
import signal
import time as _time
from typing import Callable, Iterable

import numpy as np

from .boundaries import Boundary
from .diagnostics import DivergenceCheck, check_cohesion
from .context import StepContext
from .engines.terms import sum_key
from .density import DensityModel, make_density
from .eos import EquationOfState
from .errors import ParameterError, ParameterTypeError, SimulationDiverged
from .forces.base import Force, PairForce
from .integrators import Integrator, make_integrator
from .kernels import Kernel
from .neighbours import Domain, NeighbourSearch
from .particles import Particles
from .timestep import TimeStep
from .validation import check_cost, check_int, check_nonnegative, check_real


#: the most steps :meth:`Solver.run` accepts to reach ``t_end`` at its initial time step (10⁸: about a day at 1 ms/step)
MAX_STEPS = 100_000_000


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
        Terms of the momentum equation; inactive ones (zero coefficient) are dropped. Fixed at construction:
        build another solver to add one.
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
        Which engine runs the pair functions (:mod:`sphlab.engines`): the
        NumPy engine, or the numba engine compiled from the same functions;
        ``"auto"`` (default) numba when available. The resolved name is
        :attr:`backend`.
    precision : {"float64", "float32"}
        Precision of the pair separations of the NumPy engine (``"float32"``
        halves their memory traffic; particle state and the per-particle sums
        stay float64). With ``backend="auto"`` it selects the NumPy engine;
        the numba engine computes in float64 only.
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
        #: the active forces, fixed here: the pair loops are built from them (a tuple: no append afterwards)
        self.forces = tuple(f for f in forces if f.active)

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
        check_cost(self.particles, max(cutoffs.values(), default=kernel.support) + self.skin,
                   n_groups=max(len(cutoffs), 1))
        check_cohesion(self.forces)
        self.neighbours = NeighbourSearch(cutoffs or {"ff": kernel.support}, self.skin, self.domain,
                                          dtype=np.float32 if precision == "float32" else np.float64)
        from .engines import make_engine
        from .engines.terms import bind, boundary_terms, force_terms
        #: pair terms per group: the density model's, then every pair force's (built once; see sphlab.engines)
        self.density_terms = {g: [bind(self.density, self.density.pair, "sum", g, kernel.support, self.particles)]
                              for g in self.density.groups if g in self.neighbours.groups}
        self.force_terms = {g: [t for f in self.forces if isinstance(f, PairForce) and g in f.groups
                                for t in force_terms(f, g, kernel, self.particles)]
                            for g in self.neighbours.groups}
        #: the boundaries' pair sums onto the solids (a dummy wall's extrapolation), per group
        sums = [t for b in self.boundaries for t in boundary_terms(b, kernel, self.particles)]
        self.boundary_terms = {"fs": sums} if sums and "fs" in self.neighbours.groups else {}
        #: the engine that runs the pair terms, and its name ("numpy" or "numba")
        self.engine = make_engine(self, backend)
        self.backend = self.engine.name

        self.t = check_real("t0", t0, "s")   # a NaN start time would never reach t_end: the run would not end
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
        P = self.particles
        nf = self.n_fluid
        f = slice(0, nf)
        self.neighbours.refresh(P.x, nf)
        ctx = StepContext(P, self.kernel, self.eos, self.t, nf, neighbours=self.neighbours)
        drho = None
        if not self.density.evolves:                       # summation density (Eq. 8): the first pair loop
            P.rho[f] = self._density_sum(ctx)[f]
        elif rho_kick:                                     # continuity, kicked on the new geometry
            drho = self._density_sum(ctx)
            P.rho[f] += rho_kick * drho[f]
        P.p[f] = self.eos.pressure(P.rho[f])
        ctx.c = self.eos.sound_speed(P.rho)
        for g, terms in self.boundary_terms.items():       # what the boundaries extrapolate onto the solids
            for t in terms:
                t.refresh()
            self.engine.run(ctx, g, terms, None, ctx.sums, {})
        for b in self.boundaries:
            b.prepare(ctx)
        for force in self.forces:
            force.prepare(ctx)
        for terms in self.force_terms.values():
            for t in terms:
                t.refresh()
        acc = np.zeros_like(P.x)
        sums: dict = {}
        fuse = self.density.evolves and drho is None       # continuity sums ride along the force loop
        for g in self.neighbours.groups:
            terms = self.force_terms.get(g, [])
            if fuse:
                terms = terms + self.density_terms.get(g, [])
            if terms:
                self.engine.run(ctx, g, terms, acc, sums, ctx.reductions)
        if fuse:
            drho = sums.get(sum_key(self.density, self.density.pair), np.zeros(P.n))
        for force in self.forces:
            if not isinstance(force, PairForce):
                force.accelerate(ctx, acc)
        acc[nf:] = 0.0
        if drho is not None:
            drho[nf:] = 0.0
        self.ctx = ctx
        return acc, drho

    def _density_sum(self, ctx) -> np.ndarray:
        """The density model's pair sum (plus its self term) over its groups, per particle."""
        sums: dict = {}
        for g, terms in self.density_terms.items():
            self.engine.run(ctx, g, terms, None, sums, {})
        out = sums.get(sum_key(self.density, self.density.pair))
        out = np.zeros(self.particles.n) if out is None else out
        own = self.density.self_term(self.particles, self.kernel)
        return out if own is None else out + own

    def density_rate(self) -> np.ndarray:
        """dρ/dt with the current velocities on the current positions (continuity density)."""
        drho = self._density_sum(self.ctx)
        drho[self.n_fluid:] = 0.0
        return drho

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
            # first step after load_state: the limits the uninterrupted run computed here
            pending, self._pending_limits = getattr(self, "_pending_limits", None), None
            dt = self.timestep(self.ctx, self.acc, self.forces, limits=pending)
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
        which = (f"for {idx.size} particle(s), e.g. {idx[:5].tolist()} ({detail})" if idx.size else f"({detail})")
        msg = (f"simulation diverged at step {self.step_count} (t = {self.t:.6g} s): {quantity} check failed "
               f"{which}; {suggestion}")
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
            handle_signals: bool = False, max_steps: int | None = MAX_STEPS) -> "Solver":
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
            The handlers stay installed until those final writes are done. A
            second signal interrupts at once (``KeyboardInterrupt``); no
            checkpoint is written from a half-done step.
        max_steps : int or None
            Refuse (``ParameterError``, before the first step) a run to ``t_end``
            that would take more steps than this at its initial time step
            (default :data:`MAX_STEPS`; ``None``: no bound).

        Before the first step the state must be finite (else
        ``SimulationDiverged``, quantity ``"finite state"``) and a fixed time
        step must not exceed the computed limit by more than the factor of
        ``sphlab.timestep.FIXED_DT_MAX_RATIO`` (else ``ParameterError``).

        Raises
        ------
        SimulationDiverged
            A stability check failed (see :class:`DivergenceCheck`), or a fixed
            time step exceeded its stated factor of the limit during the run.
        RunInterrupted
            A signal stopped the run (only with ``handle_signals``). When an
            observer's final output (the checkpoint) could not be written, the
            exception's ``output_error`` holds that error.
        Exception
            The error of an observer's :meth:`~sphlab.observers.Observer.finish`
            when the run itself succeeded (a final checkpoint that could not be
            written is never passed over in silence); when the run failed, its
            own error is raised with the observer's error attached as a note.
        """
        if t_end is None and n_steps is None:
            raise ParameterError("run needs t_end (s) or n_steps")
        if t_end is not None:
            t_end = check_nonnegative("t_end", t_end, "s")
        if n_steps is not None:
            n_steps = check_int("n_steps", n_steps, 0)
        if max_steps is not None:
            max_steps = check_int("max_steps", max_steps, 1)
        from .observers import as_observer, ProgressBar
        obs = [as_observer(c) for c in callbacks]
        if not math.isfinite(self.t):
            raise ParameterError(f"the solver's time t = {self.t} s is not finite; the run could never reach t_end")
        self._check_finite_start()
        if self.acc is None:
            self.acc, self.drho = self.derivatives()
        self._check_start_step(t_end, max_steps)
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
        from .timestep import TimeStepLimitExceeded
        start_step = self.step_count
        t_wall = _time.perf_counter()
        self._stop_requested = False
        self.diverged = None
        #: True once :meth:`run` has returned or raised (a caller's signal handler may then defer, not stop)
        self.run_finished = False
        failed: BaseException | None = None
        finish_errors: list[tuple[object, Exception]] = []
        try:
            for o in obs:
                o.start(self)
            while True:
                if n_steps is not None and self.step_count - start_step >= n_steps:
                    break
                if t_end is not None and self.t >= t_end * (1 - 1e-12):
                    break
                if self._stop_requested:
                    break
                t_before = self.t
                try:
                    self.step()
                except TimeStepLimitExceeded as exc:
                    self._diverged("time-step limit", np.arange(0), f"the fixed dt exceeds {self.timestep.max_ratio:g} "
                                   "x the limit computed at this step", "the result would break its stability limit",
                                   cause=exc)
                if t_end is not None and not self.t > t_before:
                    raise ParameterError(f"the time step {self.dt:.3g} s does not advance t = {t_before:.6g} s "
                                         "(below the float resolution); the run would never reach t_end")
                for o in obs:
                    o.maybe(self)
        except BaseException as exc:
            failed = exc
            raise
        finally:
            self.wall_seconds += _time.perf_counter() - t_wall
            for o in obs:      # the signal handlers stay installed: a first signal cannot cut these writes
                try:
                    o.finish(self)
                except Exception as exc:
                    finish_errors.append((o, exc))
            for sig, h in old.items():
                signal.signal(sig, h)
            if failed is not None:
                for o, exc in finish_errors:      # never mask the run's own error, never hide the second one
                    failed.add_note(f"also: {type(o).__name__}.finish failed: {type(exc).__name__}: {exc}")
            self.run_finished = True
        if received:
            from .errors import RunInterrupted
            name = signal.Signals(received[0]).name
            exc = RunInterrupted(f"stopped by {name} at step {self.step_count} (t = {self.t:.6g} s)",
                                 signum=received[0], step=self.step_count, time=self.t)
            #: the error of the final output (checkpoint), None when it was written
            exc.output_error = finish_errors[0][1] if finish_errors else None
            raise exc from exc.output_error
        if finish_errors:
            raise finish_errors[0][1]
        return self

    def _check_finite_start(self) -> None:
        """``SimulationDiverged`` (quantity ``"finite state"``) for NaN/inf positions, velocities or densities."""
        P, nf = self.particles, self.n_fluid
        with np.errstate(all="ignore"):
            bad = ~np.isfinite(P.x).all(axis=1)
            bad[:nf] |= ~(np.isfinite(P.v[:nf]).all(axis=1) & np.isfinite(P.rho[:nf]))
        if bad.any():
            idx = np.flatnonzero(bad)
            self._diverged("finite state", idx, f"{idx.size} particle(s) have NaN/inf positions, velocities or "
                           "densities before the run", "the state was set to non-finite values: reload a good "
                           "snapshot or rebuild the scene")

    def _check_start_step(self, t_end: float | None, max_steps: int | None) -> None:
        """Before the first step: a fixed dt within its factor of the limit, and a bounded step count."""
        if self.ctx is None or self.acc is None:
            return
        ts = self.timestep
        lim = ts.limits(self.ctx, self.acc, self.forces)
        if not lim:
            return
        dt_lim = ts.limit_of(lim)
        ts.check_fixed(dt_lim, lim)
        dt0 = ts.fixed if ts.fixed is not None else dt_lim
        if t_end is not None and max_steps is not None and math.isfinite(dt0) and dt0 > 0:
            est = (t_end - self.t) / dt0
            if est > max_steps:
                raise ParameterError(f"t_end = {t_end:.4g} s is about {est:.3g} steps of {dt0:.3g} s away "
                                     f"(t = {self.t:.4g} s); a run takes at most max_steps = {max_steps:.3g} steps: "
                                     "choose a smaller t_end")

    # --- state ---------------------------------------------------------------
    def state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue this run bit-identically (:func:`sphlab.checkpoint.solver_state`)."""
        from .checkpoint import solver_state
        return solver_state(self)

    def load_state(self, arrays) -> None:
        """Restore :meth:`state` (a checkpoint) into this solver (:func:`sphlab.checkpoint.load_solver_state`).

        Raises
        ------
        SnapshotError
            The arrays do not belong to this scene (particle count, dimension,
            kinds, missing or mis-shaped arrays).
        """
        from .checkpoint import load_solver_state
        load_solver_state(self, arrays)

    def describe(self) -> str:
        """A readable summary of the composition."""
        lines = [f"Solver '{self.name}': {self.particles!r}", f"  kernel: {self.kernel!r}", f"  eos: {self.eos!r}",
                 f"  density: {self.density!r}", f"  integrator: {self.integrator!r}", f"  timestep: {self.timestep!r}",
                 "  pair groups: " + ", ".join(f"{g} (r < {c:.3g} m)" for g, c in self.neighbours.cutoffs.items())]
        lines += [f"  force: {f!r}" for f in self.forces]
        lines += [f"  dropped (zero): {f!r}" for f in self.dropped_forces]
        lines += [f"  boundary: {type(b).__name__}" for b in self.boundaries]
        return "\n".join(lines)

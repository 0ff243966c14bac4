"""Checkpoint state of a solver: everything that continues a run bit-identically, and its restore."""
from __future__ import annotations

import json

import numpy as np

from .errors import SnapshotError, SphlabError
from .particles import Particles


def solver_state(solver) -> dict[str, np.ndarray]:
    """Everything needed to continue this run bit-identically.

    Particle arrays and fields, time, step, last Δt, the cached
    derivatives, the neighbour-list state (reference positions and
    candidate pairs), the time-step limits the next step will use, and the
    state of any component's random generator.
    """
    out = {k: a.copy() for k, a in solver.particles.arrays().items()}
    out["t"] = np.array(solver.t)
    out["step"] = np.array(solver.step_count)
    out["dt"] = np.array(solver.dt)
    out["n_fluid"] = np.array(solver.n_fluid)
    if solver.acc is not None:
        out["acc"] = solver.acc.copy()
    if solver.drho is not None:
        out["drho"] = solver.drho.copy()
    if solver.acc is not None and solver.ctx is not None:
        lim = solver.timestep.limits(solver.ctx, solver.acc, solver.forces)
        out["ts_limit_names"] = np.array(list(lim), dtype=str)
        out["ts_limit_values"] = np.array([float(v) for v in lim.values()], dtype=float)
    out["timestep_warned"] = np.array(solver.timestep.warned)
    out["wall_seconds"] = np.array(solver.wall_seconds)
    # components holding a numpy Generator as ``rng``: their state travels with the checkpoint
    owners = [c for c in (*solver.forces, *solver.boundaries, solver.integrator, solver.density, solver.timestep)
              if isinstance(getattr(c, "rng", None), np.random.Generator)]
    for k, c in enumerate(owners):
        out[f"rng_{k}"] = np.frombuffer(json.dumps(c.rng.bit_generator.state).encode(), dtype=np.uint8)
    out.update(solver.neighbours.state())
    return out

def load_solver_state(solver, arrays) -> None:
    """Restore :func:`solver_state` (a checkpoint) into ``solver``.

    Raises
    ------
    SnapshotError
        The arrays do not belong to this scene (particle count, dimension,
        kinds, missing or mis-shaped arrays).
    """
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
    S = solver.particles
    if P.n != S.n or P.dim != S.dim or not np.array_equal(P.kind, S.kind):
        raise SnapshotError(f"checkpoint holds {P.n} particles ({P.n_fluid} fluid) in {P.dim}D; this scene has "
                            f"{S.n} ({solver.n_fluid} fluid) in {S.dim}D: it was written by another scene or "
                            "other parameters")
    if set(P.fields) != set(S.fields) or any(P.fields[k].shape != S.fields[k].shape for k in P.fields):
        raise SnapshotError(f"checkpoint particle fields {sorted(P.fields)} differ from this scene's "
                            f"{sorted(S.fields)}")
    for k in ("acc",):
        if k in arrays and np.shape(arrays[k]) != S.x.shape:
            raise SnapshotError(f"checkpoint array {k!r} has shape {np.shape(arrays[k])}, expected {S.x.shape}")
    if "drho" in arrays and np.shape(arrays["drho"]) != (S.n,):
        raise SnapshotError(f"checkpoint array 'drho' has shape {np.shape(arrays['drho'])}, expected {(S.n,)}")
    owners = [c for c in (*solver.forces, *solver.boundaries, solver.integrator, solver.density, solver.timestep)
              if isinstance(getattr(c, "rng", None), np.random.Generator)]
    if sum(1 for k in arrays if k.startswith("rng_")) != len(owners):
        raise SnapshotError("checkpoint random-generator states do not match this solver's components")

    def restore_particles():
        for k in ("x", "v", "m", "rho", "p"):
            getattr(S, k)[...] = getattr(P, k)
        for k, a in P.fields.items():
            S.fields[k][...] = a          # in place: components may hold references
    restore_particles()
    solver.t = float(arrays["t"])
    solver.step_count = int(arrays["step"])
    solver.dt = float(arrays["dt"])
    solver.acc = np.array(arrays["acc"]) if "acc" in arrays else None
    solver.drho = np.array(arrays["drho"]) if "drho" in arrays else None
    solver.timestep.warned = bool(arrays["timestep_warned"]) if "timestep_warned" in arrays else False
    solver.wall_seconds = float(arrays["wall_seconds"]) if "wall_seconds" in arrays else 0.0
    for k, c in enumerate(owners):
        c.rng.bit_generator.state = json.loads(np.asarray(arrays[f"rng_{k}"]).tobytes().decode())
    solver.neighbours.load_state(arrays)
    solver.last_good = None
    solver.diverged = None
    solver._pending_limits = None
    if solver.acc is not None:
        # Rebuild the evaluation context (pair geometry for the next step) without changing the
        # state: derivatives() rewrites densities, wall fields and may touch the neighbour lists.
        solver.derivatives()
        restore_particles()
        solver.neighbours.load_state(arrays)
        if "ts_limit_names" in arrays:
            solver._pending_limits = dict(zip(np.asarray(arrays["ts_limit_names"]).tolist(),
                                            np.asarray(arrays["ts_limit_values"]).tolist()))

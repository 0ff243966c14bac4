"""Checkpoint/restart: a resumed run is bit-identical to an uninterrupted one.

Each case runs N steps straight, and N/2 steps + checkpoint + a *new* solver
+ load + N/2 steps, then compares every array of :meth:`Solver.state`
(particles, fields, derivatives, neighbour lists, time-step limits) with
``np.array_equal``. Small skins force Verlet-list rebuilds on both sides of
the checkpoint, so the neighbour-list state matters.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from sphlab import Solver, TimeStep, make_kernel
from sphlab.boundaries import DummyWall, Periodic
from sphlab.eos import TaitEOS
from sphlab.errors import SnapshotError
from sphlab.forces import ArtificialViscosity, Gravity, LaminarViscosity, PressureGradient
from sphlab.io import load_checkpoint, load_snapshot, read_arrays, read_checkpoint_meta, save_checkpoint
from sphlab.observers import Checkpointer
from sphlab.particles import Particles, box, jitter
from sphlab.scenes.hydrostatic import tank_walls

L0 = 0.02
RHO0 = 1000.0


def make_solver(integrator: str, density: str, walls: bool, fixed_dt: float | None = None,
                backend: str = "numpy", extra_forces=()) -> Solver:
    """A small, deterministic, moving configuration (jittered lattice, random velocities)."""
    rng = np.random.default_rng(7)
    kernel = make_kernel("wendland_c2", 1.3 * L0, 2)
    eos = TaitEOS(RHO0, 10.0)
    fluid = box([0.0, 0.0], [8 * L0, 8 * L0], L0, RHO0)
    fluid.x[:] = jitter(fluid.x, 0.1 * L0, rng)
    fluid.v[:] = rng.normal(0.0, 0.05, fluid.v.shape)
    g = np.array([0.0, -9.81])
    if walls:
        parts = [fluid, *tank_walls(8 * L0, 10 * L0, L0, 3, RHO0)]
        bnds = [DummyWall(gravity=g)]
    else:
        parts = [fluid]
        bnds = [Periodic(0, 0.0, 8 * L0)]
        g = np.array([0.0, 0.0])
    solid_flag = walls
    forces = [PressureGradient(solids=solid_flag), ArtificialViscosity(0.2, solids=solid_flag),
              LaminarViscosity(1e-3, solids=solid_flag), Gravity(g), *extra_forces]
    dens = density + ("_solids" if walls else "")
    return Solver(Particles.concatenate(parts), kernel, forces, eos, boundaries=bnds, integrator=integrator,
                  density=dens, timestep=TimeStep(fixed=fixed_dt), skin=0.02 * L0,
                  backend=backend)


def assert_same_state(a: dict, b: dict) -> None:
    skip = {"wall_seconds"}
    assert set(a) == set(b)
    for k in sorted(set(a) - skip):
        assert a[k].dtype == b[k].dtype, k
        assert np.array_equal(a[k], b[k]), f"array {k!r} differs after restart"


CASES = [(integ, dens, walls) for integ in ("kdk", "euler", "pc")
         for dens, walls in (("summation", False), ("continuity", False), ("continuity", True),
                             ("summation", True))]


@pytest.mark.parametrize("integrator,density,walls", CASES)
def test_restart_is_bit_identical(tmp_path, integrator, density, walls):
    n = 40
    straight = make_solver(integrator, density, walls)
    straight.run(n_steps=n)

    first = make_solver(integrator, density, walls)
    first.run(n_steps=n // 2)
    builds_half = first.neighbours.n_builds
    path = save_checkpoint(tmp_path / "checkpoint.npz", first)
    second = make_solver(integrator, density, walls)
    load_checkpoint(path, second)
    assert_same_state(first.state(), second.state())     # loading changes nothing
    second.run(n_steps=n - n // 2)

    assert second.neighbours.n_builds > builds_half > 1    # lists were rebuilt before and after
    assert second.step_count == straight.step_count == n
    assert_same_state(straight.state(), second.state())


def test_restart_is_bit_identical_default_backend(tmp_path):
    """The same with the default backend ("auto": the compiled one when available), as the CLI runs."""
    n = 30
    straight = make_solver("kdk", "continuity", True, backend="auto")
    straight.run(n_steps=n)
    first = make_solver("kdk", "continuity", True, backend="auto")
    first.run(n_steps=n // 2)
    second = make_solver("kdk", "continuity", True, backend="auto")
    load_checkpoint(save_checkpoint(tmp_path / "c.npz", first), second)
    second.run(n_steps=n - n // 2)
    assert second.backend == straight.backend
    assert_same_state(straight.state(), second.state())


@pytest.mark.parametrize("integrator", ["kdk", "pc"])
def test_restart_with_a_thermostat_is_bit_identical(tmp_path, integrator):
    """The DPD thermostat's noise continues across a checkpoint: its generator travels with it, and the
    evaluation that rebuilds the context at the checkpoint's time draws nothing (a zero time since the last)."""
    from sphlab.forces.thermostat import DPDThermostat

    def solver():
        return make_solver(integrator, "summation", False, extra_forces=[DPDThermostat(0.05, 50.0, 1.5 * L0, seed=11)])
    n = 30
    straight = solver()
    straight.run(n_steps=n)
    first = solver()
    first.run(n_steps=n // 2)
    second = solver()
    load_checkpoint(save_checkpoint(tmp_path / "c.npz", first), second)
    second.run(n_steps=n - n // 2)
    assert not np.array_equal(straight.particles.v, make_solver(integrator, "summation", False).run(n_steps=n)
                              .particles.v)                  # the thermostat acts
    assert_same_state(straight.state(), second.state())


def test_restart_with_fixed_dt_and_checkpointer(tmp_path):
    """The Checkpointer observer's periodic file restores the same state."""
    dt = 2e-4
    straight = make_solver("kdk", "continuity", True, fixed_dt=dt)
    straight.run(n_steps=30)
    first = make_solver("kdk", "continuity", True, fixed_dt=dt)
    ck = Checkpointer(tmp_path, every=10)
    first.run(n_steps=20, callbacks=[ck])
    assert ck.written == 2
    second = make_solver("kdk", "continuity", True, fixed_dt=dt)
    load_checkpoint(ck.path, second)
    assert second.step_count == 20
    second.run(n_steps=10)
    assert_same_state(straight.state(), second.state())


def test_resume_rejects_other_scene(tmp_path):
    a = make_solver("kdk", "continuity", True)
    a.run(n_steps=2)
    path = save_checkpoint(tmp_path / "ck.npz", a)
    other = make_solver("kdk", "continuity", False)          # no walls: another particle count
    with pytest.raises(SnapshotError, match="particles"):
        load_checkpoint(path, other)


def test_checkpoint_write_killed_midway_keeps_previous(tmp_path, monkeypatch):
    """A writer dying mid-write leaves the previous checkpoint intact and no temporary file."""
    import sphlab.io as sio
    s = make_solver("kdk", "continuity", True)
    s.run(n_steps=3)
    path = save_checkpoint(tmp_path / "checkpoint.npz", s)
    before = open(path, "rb").read()
    s.run(n_steps=3)

    real_savez = np.savez

    def dying_savez(fh, **arrays):
        real_savez(fh, **arrays)
        fh.flush()
        fh.truncate(fh.tell() // 2)                           # half a file on disk ...
        raise KeyboardInterrupt("killed during the write")    # ... and the process dies
    monkeypatch.setattr(sio.np, "savez", dying_savez)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(path, s)
    monkeypatch.undo()
    assert open(path, "rb").read() == before
    assert sorted(os.listdir(tmp_path)) == ["checkpoint.npz"]
    arrays, header = read_arrays(path, kind="checkpoint")
    assert int(arrays["step"]) == 3 and header["kind"] == "checkpoint"


def test_final_checkpoint_skipped_after_divergence(tmp_path):
    """A diverged run never overwrites the last good checkpoint with its broken state."""
    from sphlab.errors import SimulationDiverged
    s = make_solver("kdk", "continuity", True)
    ck = Checkpointer(tmp_path, every=5)
    s.run(n_steps=5, callbacks=[ck])
    s.timestep.fixed = 50 * s.timestep.last_limits["cfl"]
    s.timestep.max_ratio = None          # past the refusal factor on purpose: the run must blow up
    with pytest.raises(SimulationDiverged):
        s.run(n_steps=400, callbacks=[Checkpointer(tmp_path, every=1000)])
    arrays, _ = read_arrays(ck.path, kind="checkpoint")
    assert int(arrays["step"]) == 5
    assert all(np.all(np.isfinite(arrays[k])) for k in ("x", "v", "rho"))


# --- the CLI: SIGTERM writes a checkpoint; --resume continues bit-identically ---------------

SCENE = ["hydrostatic", "--set", "L0=0.02", "--set", "width=0.2", "--set", "height=0.2",
         "--set", "t_end=0.15", "--no-progress"]


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "sphlab.cli", "run", *args], capture_output=True, text=True,
                          timeout=120, **kw)


def test_sigterm_checkpoint_and_resume_match_uninterrupted(tmp_path):
    ref, run = tmp_path / "ref", tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "sphlab.cli", "run", *SCENE, "--out", str(run),
                             "--checkpoint-every", "10"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ck = run / "checkpoint.npz"
    deadline = time.monotonic() + 60
    while not ck.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.002)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "SIGTERM" in err and "--resume" in err
    assert not (run / "final.npz").exists()                       # it did not pretend to finish
    assert [f for f in os.listdir(run) if f.startswith(".tmp")] == []
    P, t, step, meta = load_snapshot(ck)
    assert 0 < t < 0.15 and step > 0 and meta["scene"] == "hydrostatic"
    assert np.all(np.isfinite(P.x)) and np.all(np.isfinite(P.v))

    res = _cli("hydrostatic", "--resume", str(run), "--no-progress")   # parameters come from the checkpoint
    assert res.returncode == 0, res.stderr
    res = _cli(*SCENE, "--out", str(ref))
    assert res.returncode == 0, res.stderr
    a, _ = read_arrays(ref / "final.npz")
    b, _ = read_arrays(run / "final.npz")
    assert set(a) == set(b)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_cli_resume_errors_exit_2(tmp_path):
    from sphlab.cli import main
    assert main(["run", "hydrostatic", "--resume", str(tmp_path / "nowhere")]) == 2
    (tmp_path / "checkpoint.npz").write_bytes(b"garbage")
    assert main(["run", "hydrostatic", "--resume", str(tmp_path)]) == 2
    assert main(["run", "hydrostatic", "--checkpoint-every", "10"]) == 2      # needs --out


def test_sigint_in_process_writes_checkpoint_and_raises(tmp_path):
    """SIGINT during Solver.run(handle_signals=True): the step finishes, a checkpoint is written, RunInterrupted."""
    from sphlab.errors import RunInterrupted
    s = make_solver("kdk", "continuity", True)
    ck = Checkpointer(tmp_path, every=1000)

    def interrupt(solver):
        if solver.step_count == 5:
            os.kill(os.getpid(), signal.SIGINT)
    # what the process had before the run (Python's default_int_handler, or SIG_IGN in a background job)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(RunInterrupted) as info:
        s.run(n_steps=50, callbacks=[interrupt, ck], handle_signals=True)
    assert info.value.signum == signal.SIGINT and info.value.step == 5
    assert signal.getsignal(signal.SIGINT) is before                          # handlers restored
    resumed = make_solver("kdk", "continuity", True)
    load_checkpoint(ck.path, resumed)
    assert_same_state(s.state(), resumed.state())


def test_cli_resume_with_other_particle_count_exits_2(tmp_path):
    from sphlab.cli import main
    out = str(tmp_path / "run")
    assert main(["run", *SCENE[:-3], "--set", "t_end=0.003", "--out", out, "--checkpoint-every", "5",
                 "--no-progress"]) == 0
    assert main(["run", "hydrostatic", "--resume", out, "--set", "L0=0.025", "--no-progress"]) == 2
    assert main(["run", "dambreak", "--resume", out, "--no-progress"]) == 2      # another scene's checkpoint


# --- a resumed scene measures over its whole history ------------------------------------------

@pytest.mark.parametrize("name, params, series", [
    ("dambreak", {"n_a": 8, "t_end": 0.15}, "series"),                    # a TimeSeries
    ("droplet", {"side": 3e-4, "damping": 0.0, "measure_start": 5e-5, "t_end": 2e-4,
                 "sample_every": 5}, None),                               # a list of samples
])
def test_resumed_scene_keeps_what_its_observers_recorded(tmp_path, name, params, series):
    from sphlab.scenes import get_scene
    cls = get_scene(name)
    ref = cls(**params)
    straight = ref.run()
    run = tmp_path / "run"
    first = cls(**params)
    first.run(out_dir=str(run), checkpoint_every=1000, t_end=0.5 * params["t_end"])   # stops halfway
    meta = read_checkpoint_meta(str(run / "checkpoint.npz"))
    assert meta["observers"] and meta["observers"][0]["state"]
    second = cls(**params)
    resumed = second.run(out_dir=str(run), resume=True)
    assert resumed.steps == straight.steps
    if series:
        a, b = getattr(first, series).data, getattr(second, series).data
        assert 0 < len(a["t"]) < len(b["t"])                 # the first half, then all of it
        assert b == getattr(ref, series).data
    else:
        assert 0 < len(first.recorder.samples) < len(second.recorder.samples) == len(ref.recorder.samples)
    number = lambda a: isinstance(a, (int, float)) and not isinstance(a, bool)   # noqa: E731
    for k, v in straight.measured.items():
        if number(v) or (isinstance(v, list) and v and all(number(a) for a in v)):
            assert resumed.measured[k] == pytest.approx(v, rel=1e-12, nan_ok=True), k
        else:                                  # strings, flags, None, the warnings: the same object
            assert resumed.measured[k] == v, k


def test_resume_refuses_other_observers(tmp_path):
    from sphlab.errors import SnapshotError
    from sphlab.observers import TimeSeries, restore_observers
    meta = {"observers": [{"type": "TimeSeries", "state": {"data": {"t": [0.0], "step": [0]}}}]}
    with pytest.raises(SnapshotError, match="kept observers"):
        restore_observers([], meta)
    ts = TimeSeries({"front": lambda s: 0.0})
    with pytest.raises(SnapshotError, match="front"):
        restore_observers([ts], meta)
    assert restore_observers([ts], {}) == 0

"""Fault injection: what happens after the input was accepted.

Each test reproduces one failure path (write errors, signals during the
final writes, over-limit time steps, hangs, sweeps under concurrency and
worker death, silent acceptance) on a tiny scene and checks that it now ends
with one clear line, the documented exit status and a consistent output
directory. Every case runs in a few seconds.
"""
from __future__ import annotations

import glob
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import sphlab.io as sio
from sphlab.cli import main
from sphlab.errors import ParameterError, ParameterTypeError, SimulationDiverged, SnapshotError
from sphlab.particles import Particles

#: a droplet of 100 particles, ~60 steps
TINY = ["--set", "side=2.5e-4", "--set", "t_end=5e-5", "--set", "measure_start=2e-5", "--set", "damp_start=0",
        "--set", "damp_end=1e-5"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(autouse=True)
def _numpy_backend(monkeypatch):
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")


def run_cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("sphlab: warning:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def env():
    e = dict(os.environ, SPHLAB_BACKEND="numpy", PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return e


def sphlab_cmd(*args) -> list[str]:
    return [sys.executable, "-m", "sphlab.cli", *args]


# --- 1. a failed final checkpoint ---------------------------------------------------------------------------

def _sigterm_at(monkeypatch, step: int):
    """Send this process SIGTERM once the solver has done ``step`` steps (as `kill` would mid-run)."""
    from sphlab.solver import Solver
    orig = Solver.step

    def step_then_signal(self):
        dt = orig(self)
        if self.step_count == step:
            os.kill(os.getpid(), signal.SIGTERM)
        return dt
    monkeypatch.setattr(Solver, "step", step_then_signal)


def _writes_fail_after(monkeypatch, n_ok: int):
    """Checkpoint writes succeed ``n_ok`` times, then fail as on a directory made immutable mid-run."""
    orig = sio.save_checkpoint
    calls = []

    def save(path, solver, meta=None):
        calls.append(solver.step_count)
        if len(calls) > n_ok:
            raise PermissionError(13, "Operation not permitted", path)
        return orig(path, solver, meta)
    monkeypatch.setattr(sio, "save_checkpoint", save)
    return calls


def test_final_checkpoint_failure_without_earlier_checkpoint_says_nothing_was_kept(tmp_path, capsys, monkeypatch):
    out = tmp_path / "D1"
    _sigterm_at(monkeypatch, 20)
    _writes_fail_after(monkeypatch, 0)
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])
    line = one_line(err)
    assert code == 4
    assert "stopped by SIGTERM at step 20" in line and "final checkpoint could not be written" in line
    assert "no checkpoint was kept" in line and "--resume" not in line
    assert not (out / "checkpoint.npz").exists()


def test_final_checkpoint_failure_names_the_checkpoint_on_disk_with_its_step(tmp_path, capsys, monkeypatch):
    out = tmp_path / "D1"
    _sigterm_at(monkeypatch, 27)
    calls = _writes_fail_after(monkeypatch, 2)         # steps 10 and 20 written, then the final one (27) fails
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out), "--checkpoint-every", "10"])
    line = one_line(err)
    assert code == 4
    assert calls == [10, 20, 27]
    step, t = sio.read_checkpoint_clock(str(out / "checkpoint.npz"))
    assert step == 20
    kept = line.split("; kept ")[1]
    assert kept.startswith(f"{out / 'checkpoint.npz'} at step 20 (t = {t:.6g} s)") and "--resume" in kept


def test_successful_sigterm_checkpoint_still_exits_143(tmp_path, capsys, monkeypatch):
    out = tmp_path / "D"
    _sigterm_at(monkeypatch, 15)
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])
    line = one_line(err)
    assert code == 143
    assert sio.read_checkpoint_clock(str(out / "checkpoint.npz"))[0] == 15
    assert "at step 15" in line and "--resume" in line


def test_finish_error_is_raised_by_solver_run_when_the_run_succeeded(tmp_path):
    from sphlab.observers import Observer
    from sphlab.scenes import get_scene

    class Fails(Observer):
        def finish(self, solver):
            raise OSError(28, "No space left on device")
    s = get_scene("droplet")(side=2.5e-4).build()
    with pytest.raises(OSError, match="No space left"):
        s.run(n_steps=2, callbacks=[Fails()])


# --- 2. output directory checked before the first step -------------------------------------------------------

@pytest.mark.parametrize("kind", ["file", "under_file", "proc", "empty", "readonly"])
def test_unwritable_out_is_one_line_exit_2_before_any_step(tmp_path, capsys, monkeypatch, kind):
    from sphlab.solver import Solver
    steps = []
    monkeypatch.setattr(Solver, "step", lambda self: steps.append(1))
    f = tmp_path / "afile"
    f.write_text("x")
    if kind == "readonly":
        d = tmp_path / "ro"
        d.mkdir()
        orig = os.open

        def ro_open(path, flags, *a, **k):   # a read-only file system (EROFS), also as root
            if str(path).startswith(str(d)) and flags & os.O_CREAT:
                raise OSError(30, "Read-only file system", path)
            return orig(path, flags, *a, **k)
        monkeypatch.setattr(os, "open", ro_open)
        out = str(d)
    else:
        out = {"file": str(f), "under_file": str(f / "sub"), "proc": "/proc/sphlab_no_such/x", "empty": ""}[kind]
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", out])
    line = one_line(err)
    assert code == 2 and line.startswith("sphlab: error: --out")
    assert steps == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a mode-0500 directory")
def test_permission_denied_out_is_refused(tmp_path, capsys):
    d = tmp_path / "locked"
    d.mkdir()
    d.chmod(0o500)
    try:
        code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(d)])
    finally:
        d.chmod(0o700)
    assert code == 2 and "cannot write there (PermissionError" in one_line(err)


def test_vtk_without_snapshots_is_refused(tmp_path, capsys):
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--vtk", "--out", str(tmp_path / "v")])
    assert code == 2 and "--snapshots" in one_line(err)


# --- 3. over-limit fixed dt ------------------------------------------------------------------------------------

def test_fixed_dt_far_above_the_limit_is_refused_before_the_run(tmp_path, capsys):
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--set", "dt=1.5e-5", "--out", str(tmp_path / "o")])
    line = one_line(err)
    assert code == 2
    assert "'dt'" in line and "computed stability limit" in line and "at most 1.5 x" in line
    assert not glob.glob(str(tmp_path / "o" / "*.npz"))        # nothing ran, nothing written


def _limit(s) -> float:
    if s.acc is None:
        s.acc, s.drho = s.derivatives()
    return s.timestep.limit_of(s.timestep.limits(s.ctx, s.acc, s.forces))


def test_fixed_dt_within_the_factor_runs_with_a_warning():
    from sphlab.scenes import get_scene
    s = get_scene("droplet")(side=2.5e-4).build()
    s.timestep.fixed = 1.1 * _limit(s)
    with pytest.warns(UserWarning, match="exceeds the computed limit"):
        s.run(n_steps=1)
    assert s.step_count == 1


def test_fixed_dt_that_outgrows_the_limit_during_the_run_stops_it(tmp_path):
    from sphlab.scenes import get_scene
    from sphlab.timestep import TimeStepLimitExceeded
    s = get_scene("droplet")(side=2.5e-4).build()
    s.timestep.fixed = 0.9 * _limit(s)
    orig = s.timestep.limits
    calls = []

    def limits(ctx, acc, forces):     # the limit falls to a third after the first step (as in a blow-up)
        calls.append(1)
        return {k: (v if len(calls) <= 2 else v / 3) for k, v in orig(ctx, acc, forces).items()}
    s.timestep.limits = limits
    s.output_dir = str(tmp_path)
    with pytest.raises(SimulationDiverged, match="time-step limit") as ei:
        s.run(n_steps=5)
    assert isinstance(ei.value.__cause__, TimeStepLimitExceeded)
    assert s.step_count == 1 and (tmp_path / "last_good.npz").exists()


# --- 5. loops a parameter could make unbounded -----------------------------------------------------------------

def test_huge_snapshot_count_is_refused(tmp_path, capsys):
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--snapshots", "1000000000000", "--out", str(tmp_path)])
    assert code == 2 and "--snapshots" in one_line(err)


def test_observer_due_ends_for_an_interval_below_float_resolution():
    from sphlab.observers import Observer

    class S:
        t, step_count = 1.0, 1
    o = Observer(interval=1e-300)
    o._next_t = 0.0
    t0 = time.perf_counter()
    assert o.due(S()) is True
    assert o._next_t > 1.0 and time.perf_counter() - t0 < 0.1
    o2 = Observer(interval=0.25)                 # the ordinary schedule is unchanged
    o2._next_t = 0.0
    S.t = 0.6
    assert o2.due(S()) and o2._next_t == 0.75


def test_t_end_1e300_is_refused_by_its_step_count(capsys):
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY[:2], "--set", "t_end=1e300"])
    line = one_line(err)
    assert code == 2 and "max_steps" in line and "t_end" in line


def test_nan_t0_is_refused():
    from sphlab.scenes import get_scene
    from sphlab.solver import Solver
    s = get_scene("droplet")(side=2.5e-4).build()
    with pytest.raises(ParameterError, match="t0"):
        Solver(s.particles, s.kernel, s.forces, s.eos, t0=float("nan"))


def test_a_particle_count_beyond_the_memory_estimate_is_refused_before_the_run(monkeypatch):
    import sphlab.validation as val
    from sphlab.scenes import get_scene
    monkeypatch.setattr(val, "available_memory", lambda: 2 * 10 ** 9)   # a 2 GB machine
    sc = get_scene("droplet")(side=0.05)                                  # 4e6 particles
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=r"400000\d particles need about .* GB for their neighbour lists"):
        sc.build()
    assert time.perf_counter() - t0 < 20


def test_neighbour_memory_estimate_scales_with_particles_and_radius():
    import sphlab.validation as val
    P = Particles.create(np.random.default_rng(0).random((5000, 2)), mass=1e-3, rho0=1000.0)   # v = 1e-6 m^2
    m1 = val.neighbour_memory(P, 0.01)
    assert m1 == pytest.approx(0.5 * 5000 * math.pi * 1e-4 / 1e-6 * val.PAIR_BYTES)
    assert val.neighbour_memory(P, 0.02) == pytest.approx(4 * m1)
    assert val.neighbour_memory(P, 10.0) == pytest.approx(0.5 * 5000 * 4999 * val.PAIR_BYTES)  # all pairs at most
    with pytest.raises(ParameterError, match="more than the"):
        val.check_cost(P, 0.01, memory=int(m1 / 2))
    assert val.check_cost(P, 0.01, memory=int(2 * m1)) == pytest.approx(m1)


# --- 6. resume and shutdown ------------------------------------------------------------------------------------

def test_resume_with_t_end_already_passed_is_refused(tmp_path, capsys, monkeypatch):
    out = tmp_path / "R"
    code, _, _ = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])
    assert code == 0
    before = (out / "result.json").read_bytes()
    code, _, err = run_cli(capsys, ["run", "droplet", "--resume", str(out), "--set", "t_end=3e-5"])
    line = one_line(err)
    assert code == 2 and "past" in line and "t_end" in line
    assert (out / "result.json").read_bytes() == before


def test_sigterm_during_the_final_writes_keeps_a_complete_result(tmp_path, capsys, monkeypatch):
    from sphlab.scenes.droplet import Droplet
    out = tmp_path / "W"
    orig = Droplet.measure

    def measure_then_signal(self, solver):
        os.kill(os.getpid(), signal.SIGTERM)         # arrives while the results are measured and written
        return orig(self, solver)
    monkeypatch.setattr(Droplet, "measure", measure_then_signal)
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])
    assert code == 143
    assert "SIGTERM received while the results were written" in one_line(err)
    res = json.loads((out / "result.json").read_text())
    assert res["steps"] > 0 and "gamma" in res
    assert sio.load_snapshot(str(out / "final.npz"))[2] == res["steps"]


def test_result_json_write_killed_midway_keeps_the_previous_file(tmp_path, monkeypatch):
    p = tmp_path / "result.json"
    sio.write_text_atomic(str(p), '{"old": 1}\n')

    def dies(fd):
        raise KeyboardInterrupt
    monkeypatch.setattr(os, "fsync", dies)
    with pytest.raises(KeyboardInterrupt):
        sio.write_text_atomic(str(p), '{"new": 2}\n')
    assert json.loads(p.read_text()) == {"old": 1}
    assert os.listdir(tmp_path) == ["result.json"]


def test_orphan_temporaries_of_dead_writers_are_cleaned(tmp_path, capsys):
    out = tmp_path / "T"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    orphan = out / f".tmp-checkpoint.npz-{dead.pid}-0123abcd.npz"
    alive = out / f".tmp-checkpoint.npz-{os.getpid()}-0123abcd.npz"
    orphan.write_bytes(b"x")
    alive.write_bytes(b"x")
    code, _, _ = run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])
    assert code == 0
    assert not orphan.exists() and alive.exists()


def test_corrupted_capillary_cache_says_it_is_a_cache(tmp_path):
    from sphlab.scenes import get_scene
    sc = get_scene("capillary")(cache=str(tmp_path))
    path = sc._cache_file("relaxed_x.npz")
    with open(path, "wb") as fh:
        fh.write(b"not an npz")
    with pytest.raises(SnapshotError) as ei:
        sc._cached_state("relaxed_x.npz", {}, lambda: pytest.fail("the cache file was not read"))
    msg = str(ei.value)
    assert "cache" in msg and path in msg and "delete" in msg and "\n" not in msg


def test_load_snapshot_reads_a_diverged_state_with_negative_density(tmp_path):
    from sphlab.scenes import get_scene
    s = get_scene("droplet")(side=2.5e-4).build()
    s.output_dir = str(tmp_path)
    s.particles.rho[3] = -5.0
    s.particles.v[4] = np.nan
    with pytest.raises(SimulationDiverged):
        s.run(n_steps=1)
    P, t, step, meta = sio.load_snapshot(str(tmp_path / "diverged.npz"))
    assert P.rho[3] == -5.0 and np.isnan(P.v[4]).all() and meta["quantity"]
    with pytest.raises(SnapshotError):
        sio.load_snapshot(str(tmp_path / "diverged.npz"), validate=True)


# --- 7. silent acceptance --------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv,words", [
    (["--set", "alpha1=1e-4", "--set", "alpha1=5e-4"], ["alpha1", "twice"]),
    (["--set", "seed=1_0"], ["'seed'", "'1_0'"]),
    (["--set", "alpha1=1_0e-4"], ["'alpha1'", "'1_0e-4'"]),
    (["--set", "pair_k1=0.5", "--set", "pair_k2=0.1"], ["pair_k2 > pair_k1", "attracts at short range"]),
    (["--set", "pair_k1=0.5", "--set", "pair_k2=0.5"], ["pair_k2 > pair_k1", "repels at every distance"]),
])
def test_silent_acceptance_is_refused(capsys, argv, words):
    code, _, err = run_cli(capsys, ["run", "droplet", *TINY, *argv])
    line = one_line(err)
    assert code == 2
    for w in words:
        assert w in line, (w, line)


def test_duplicate_set_on_resume_is_refused(tmp_path, capsys):
    out = tmp_path / "R"
    assert run_cli(capsys, ["run", "droplet", *TINY, "--out", str(out)])[0] == 0
    code, _, err = run_cli(capsys, ["run", "droplet", "--resume", str(out), "--set", "t_end=1e-4",
                                    "--set", "t_end=2e-4"])
    assert code == 2 and "twice" in one_line(err)


@pytest.mark.parametrize("kw,exc,words", [
    (dict(kind=0.7), ParameterError, "kind"),
    (dict(kind=True), ParameterTypeError, "kind"),
    (dict(kind=256), ParameterError, "kind"),
    (dict(x=np.array([[0.0, 1j], [1.0, 0.0]])), ParameterTypeError, "complex"),
    (dict(x=np.array([[True, False], [False, True]])), ParameterTypeError, "booleans"),
])
def test_particles_refuse_values_a_cast_would_change(kw, exc, words):
    x = kw.pop("x", np.array([[0.0, 0.0], [1.0, 0.0]]))
    with pytest.raises(exc, match=words):
        Particles.create(x, mass=1.0, rho0=1000.0, **kw)


def test_particles_refuse_a_fractional_kind_array_and_a_nan_normal():
    x = np.zeros((2, 2))
    with pytest.raises(ParameterError, match="kind"):
        Particles(x, x.copy(), np.ones(2), np.ones(2), np.zeros(2), np.array([0.0, 0.7]))
    nrm = np.array([[0.0, 1.0], [np.nan, 1.0]])
    with pytest.raises(ParameterError, match="normal"):
        Particles.create(np.array([[0.0, 0.0], [1.0, 0.0]]), mass=1.0, rho0=1000.0, kind=1, normal=nrm)


def test_nan_position_written_after_construction_is_a_finite_state_divergence():
    from sphlab.scenes import get_scene
    s = get_scene("droplet")(side=2.5e-4).build()
    s.particles.x[5, 0] = np.nan
    with pytest.raises(SimulationDiverged, match="finite state") as ei:
        s.run(n_steps=2)
    assert 5 in ei.value.particles.tolist()


def test_dca_on_deeply_nested_json_is_one_line(tmp_path, capsys):
    (tmp_path / "results.json").write_text("[" * 100_000 + "]" * 100_000)
    code, _, err = run_cli(capsys, ["dca", str(tmp_path)])
    line = one_line(err)
    assert code == 2 and "results.json" in line and "nested" in line


# --- 4. sweeps: concurrency, worker death, SIGTERM -------------------------------------------------------------

SWEEP = ["sweep", "hydrostatic", "--set", "L0=0.04"]


def _children(pid: int) -> set[int]:
    """Every descendant of ``pid`` (Linux /proc)."""
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(d))
    out, todo = set(), [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _worker_pids(out) -> dict[str, int]:
    pids = {}
    for f in glob.glob(os.path.join(str(out), "cases", "*.lock")):
        try:
            with open(f) as fh:
                info = json.load(fh)
        except (OSError, ValueError):
            continue
        if info.get("worker_pid") and info["worker_pid"] != info.get("pid"):
            pids[f] = info["worker_pid"]
    return pids


def _wait_for(cond, timeout: float):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    return cond()


def test_four_concurrent_sweeps_run_every_case_once_into_one_complete_table(tmp_path):
    out = tmp_path / "S"
    argv = sphlab_cmd(*SWEEP, "--set", "t_end=0.005", "--av_alpha", "0.1,0.2,0.3,0.4,0.5", "--out", str(out),
                      "--workers", "1")
    procs = [subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
             for _ in range(4)]
    outs = [p.communicate(timeout=240) for p in procs]
    logs = "".join(o + e for o, e in outs)
    assert [p.returncode for p in procs] == [0, 0, 0, 0], logs
    assert "Traceback" not in logs
    ran = [ln.split("]")[1].split(":")[0].strip() for ln in logs.splitlines() if ln.strip().startswith("[")]
    assert len(ran) == 5 and len(set(ran)) == 5, logs       # every case run once, by one of the sweeps
    table = json.loads((out / "results.json").read_text())
    assert sorted(r["params"]["av_alpha"] for r in table) == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert all(r["status"] == "ok" for r in table)
    assert not glob.glob(str(out / "cases" / "*.lock")) and not glob.glob(str(out / "cases" / ".tmp-*"))
    # a second sweep with another grid into the same directory: the table holds both grids
    r = subprocess.run(sphlab_cmd(*SWEEP, "--set", "t_end=0.005", "--av_alpha", "0.7", "--out", str(out),
                                  "--workers", "1"), capture_output=True, text=True, env=env(), timeout=120)
    assert r.returncode == 0, r.stderr
    assert len(json.loads((out / "results.json").read_text())) == 6
    assert len((out / "results.csv").read_text().strip().splitlines()) == 1 + 6


def test_a_claim_of_a_dead_process_is_taken_over_and_a_live_one_is_not(tmp_path):
    from sphlab.studies.sweep import Sweep, case_id
    sw = Sweep("hydrostatic", [{"av_alpha": 0.1}], str(tmp_path), base={"L0": 0.04, "t_end": 0.01}, scheduler="serial")
    (tmp_path / "cases").mkdir()
    cid = case_id("hydrostatic", sw.full_cases[0])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    import socket
    lock = tmp_path / "cases" / f"{cid}.lock"
    lock.write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    assert sw._claim(cid) and json.loads(lock.read_text())["pid"] == os.getpid()
    lock.write_text(json.dumps({"pid": os.getppid(), "host": socket.gethostname()}))
    assert not sw._claim(cid)


def test_a_worker_killed_with_sigkill_is_recorded_and_the_sweep_completes(tmp_path):
    out = tmp_path / "K"
    p = subprocess.Popen(sphlab_cmd(*SWEEP, "--set", "t_end=0.01", "--av_alpha", "0.1,0.2,0.3", "--out", str(out),
                                    "--workers", "2"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=env())
    pids = _wait_for(lambda: _worker_pids(out), 60)
    assert pids, "no worker appeared"
    victim = next(iter(pids.values()))
    os.kill(victim, signal.SIGKILL)
    o, e = p.communicate(timeout=180)
    assert p.returncode == 1, e                      # one case failed (its worker died), the rest ok
    assert "Traceback" not in e
    table = json.loads((out / "results.json").read_text())
    assert len(table) == 3
    died = [r for r in table if r["status"] == "failed"]
    assert len(died) == 1 and "WorkerDied" in died[0]["error"] and "SIGKILL" in died[0]["error"]
    assert sum(r["status"] == "ok" for r in table) == 2


def test_sigterm_stops_a_sweep_and_leaves_no_process_behind(tmp_path):
    out = tmp_path / "T"
    p = subprocess.Popen(sphlab_cmd(*SWEEP, "--set", "t_end=5", "--av_alpha", "0.1,0.2,0.3", "--out", str(out),
                                    "--workers", "2"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=env())
    assert _wait_for(lambda: len(_worker_pids(out)) == 2, 60), "the workers did not start"
    family = _children(p.pid)
    assert set(_worker_pids(out).values()) <= family
    p.send_signal(signal.SIGTERM)
    o, e = p.communicate(timeout=30)
    assert p.returncode == 143, e
    line = one_line(e.split("\n", 1)[1] if e.startswith("sweep ") else e)
    assert "stopped by SIGTERM" in line and "rerun the same command" in line
    assert _wait_for(lambda: not any(_alive(c) for c in family), 10), [c for c in family if _alive(c)]
    assert not glob.glob(str(out / "cases" / "*.lock"))
    assert json.loads((out / "results.json").read_text()) == []


# --- 8. the documented long-run figures are the committed data ---------------------------------------------------

def test_stability_doc_long_run_table_is_long_run_json():
    """docs/stability.md's long-run table quotes docs/stability/long_run.json, which its command writes."""
    import re
    doc = open(os.path.join(ROOT, "docs", "stability.md"), encoding="utf-8").read()
    section = doc[doc.index("### Long run"):doc.index("## 5.")]
    data = json.load(open(os.path.join(ROOT, "docs", "stability", "long_run.json")))
    steps = re.search(r"--long-steps (\d+) --out docs/stability", section).group(1)
    assert int(steps) == data["steps"] and f"{data['steps']} steps of the relaxed droplet" in section
    assert f"{data['n_particles']} particles" in section and f"{data['relax_steps']} steps first" in section
    assert f"from t = {1e3 * data['t_start']:.2g} ms to\n{1e3 * data['t_end']:.3g} ms" in section

    def cell(label: str) -> str:
        row = [ln for ln in section.splitlines() if ln.startswith(f"| {label}")]
        assert len(row) == 1, label
        return row[0].split("|")[2].strip()

    def number(text: str, k: int = 0) -> float:
        return float(re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)[k])

    def two(v: float) -> float:          # the table's precision: two significant digits
        return float(f"{v:.2g}")
    e = cell("energy drift")
    assert number(e, 0) == two(data["energy_drift_rel"]) and number(e, 1) == two(data["energy_max_dev_rel"])
    assert number(cell("largest kinetic energy")) == two(data["ke_max"])
    assert number(cell("largest momentum")) == two(data["momentum_max_rel"])
    assert number(cell("mass drift")) == data["mass_drift_rel"]
    assert number(cell("volume")) == two(data["volume_drift_rel"])
    assert number(cell("escaped particles")) == data["escaped_max"]
    assert number(cell("smallest fluid")) == two(data["min_r_L0_min"])
    assert cell("failures") == ("none" if not data["failure"] else data["failure"])

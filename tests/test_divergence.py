"""Divergence detection: cheap invariants, SimulationDiverged, the last good snapshot, CLI exit 3."""
from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

from sphlab import Solver, make_kernel
from sphlab.boundaries import DummyWall
from sphlab.eos import TaitEOS
from sphlab.errors import ParameterError, ParameterTypeError, SimulationDiverged, SphlabError
from sphlab.forces import PressureGradient
from sphlab.io import load_snapshot
from sphlab.particles import Particles, wall_layers
from sphlab.scenes import get_scene
from sphlab.solver import DivergenceCheck
from sphlab.timestep import TimeStepWarning

SMALL = dict(L0=0.02, width=0.2, height=0.2)


def hydrostatic(**kw) -> Solver:
    return get_scene("hydrostatic")(**SMALL, **kw).build()


def dt_limit(**kw) -> float:
    """The adaptive Δt the hydrostatic scene computes at its initial state (s)."""
    s = hydrostatic(**kw)
    s.run(n_steps=1)
    return s.dt


@pytest.mark.parametrize("integrator", ["kdk", "euler", "pc"])
def test_too_large_dt_raises_with_last_good_snapshot(tmp_path, integrator):
    limit = dt_limit(integrator=integrator)
    s = hydrostatic(integrator=integrator, dt=20 * limit)
    s.timestep.max_ratio = None          # past the refusal factor on purpose: the run must blow up
    s.output_dir = str(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        with pytest.raises(SimulationDiverged) as info:
            s.run(t_end=1.0)
    exc = info.value
    assert isinstance(exc, SphlabError)
    assert 0 < exc.step < 50 and exc.time == pytest.approx(exc.step * 20 * limit)
    assert exc.quantity in {"density ratio", "speed", "finite position", "finite velocity", "finite density",
                            "finite acceleration", "finite state", "liquid inside solids"}
    assert len(exc.particles) > 0 and np.all(exc.particles < s.n_fluid)
    msg = str(exc)
    assert f"step {exc.step}" in msg and exc.quantity in msg and "\n" not in msg
    assert "limit" in exc.suggestion and "dt <=" in exc.suggestion          # names the Δt limit exceeded
    # the last good snapshot: one step before the failure, loads, and is finite
    assert exc.snapshot == os.path.join(str(tmp_path), "last_good.npz")
    P, t, step, meta = load_snapshot(exc.snapshot)
    assert step == exc.step - 1 and t == pytest.approx(exc.time - 20 * limit)
    assert P.n == s.particles.n
    for a in (P.x, P.v, P.rho, P.p):
        assert np.all(np.isfinite(a))
    assert meta["quantity"] == exc.quantity
    assert os.path.isfile(tmp_path / "diverged.npz")
    assert s.diverged is exc


def test_stable_run_passes_every_check():
    """The hydrostatic column at its adaptive Δt trips no check (no false positives, penetration included)."""
    s = hydrostatic()
    s.run(n_steps=150)
    assert s.checks.penetration
    assert DivergenceCheck()(s) is None
    idx = DivergenceCheck.wall_penetration(s)
    assert idx is not None and idx.size == 0            # the check ran (fs pairs exist) and found nothing


def test_cli_exits_3_with_one_line(tmp_path, capsys, monkeypatch):
    from sphlab.cli import main
    from sphlab.timestep import TimeStep
    monkeypatch.setattr(TimeStep, "_over", lambda self, dt_lim, lim: "")   # let 20 x the limit run, to blow up
    limit = dt_limit()
    with warnings.catch_warnings():
        warnings.simplefilter("always", TimeStepWarning)
        rc = main(["run", "hydrostatic", *[f"--set={k}={v}" for k, v in SMALL.items()], "--set", f"dt={20 * limit}",
                   "--out", str(tmp_path), "--no-progress"])
    assert rc == 3
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("sphlab: warning: fixed dt")      # the Δt warning, one line
    err = lines[1]
    assert err.startswith("sphlab: simulation diverged at step") and "last_good.npz" in err and "limit" in err


def _one_particle_scene(y: float, x: float = 0.0):
    """One fluid particle at (x, y) (m) above a 3-layer floor whose face is y = 0; spacing 0.01 m."""
    L0 = 0.01
    floor = wall_layers([-0.1, -0.03], [0.1, 0.0], L0, [0, 1], 3, 1000.0)
    fluid = Particles.create(np.array([[x, y]]), mass=1000.0 * L0 ** 2, rho0=1000.0)
    kernel = make_kernel("wendland_c2", 1.3 * L0, 2)
    s = Solver(Particles.concatenate([fluid, floor]), kernel, [PressureGradient(solids=True)],
               TaitEOS(1000.0, 10.0), boundaries=[DummyWall()])
    s.acc, s.drho = s.derivatives()
    return s


@pytest.mark.parametrize("y,inside", [
    (0.005, False),      # resting L0/2 above the face (the first solid row is at y = -L0/2)
    (0.0005, False),     # just above the face
    (-0.001, False),     # 0.1 L0 inside the face, still 0.4 L0 in front of the first row: tolerated
    (-0.0055, True),     # behind the first row's plane
    (-0.012, True),      # between rows 1 and 2, nearer row 2 (behind row 1's plane)
    (-0.0048, True),     # right above a row-1 particle, 0.02 L0 from it: closer than 0.25 L0
])
def test_liquid_inside_solids(y, inside):
    s = _one_particle_scene(y, x=0.0003 if y != -0.0048 else 0.005)   # solid columns at x = ±0.005 m
    idx = DivergenceCheck.wall_penetration(s)
    assert (idx.size == 1) == inside
    bad = DivergenceCheck()(s)
    assert (bad is not None and bad[0] == "liquid inside solids") == inside
    assert DivergenceCheck(penetration=False)(s) is None


def test_nan_inside_the_step_is_a_divergence_not_a_scipy_error():
    s = hydrostatic()
    s.run(n_steps=2)
    s.particles.v[3] = np.nan                      # the next neighbour build sees NaN positions
    s.neighbours._ref_x = None                     # force a tree rebuild inside the step
    with pytest.raises(SimulationDiverged) as info:
        s.step()
    assert info.value.quantity in ("finite state", "finite position", "finite velocity")
    assert 3 in info.value.particles.tolist()


def test_checks_every_and_disabled():
    s = get_scene("hydrostatic")(**SMALL).build()
    s.checks = DivergenceCheck(every=5)
    s.run(n_steps=7)
    assert s.last_good["step"] == 5
    s.checks = None
    s.last_good = None
    s.run(n_steps=3)
    assert s.last_good is None


@pytest.mark.parametrize("kw,err", [({"rho_ratio": (1.2, 3)}, ParameterError), ({"rho_ratio": 0.5}, ParameterTypeError),
                                    ({"rho_ratio": (0.5, float("nan"))}, ParameterError),
                                    ({"max_mach": -1}, ParameterError), ({"every": 0}, ParameterError),
                                    ({"every": 1.5}, ParameterTypeError), ({"penetration": "yes"}, ParameterTypeError),
                                    ({"min_wall_distance": 1.0}, ParameterError)])
def test_divergence_check_validates(kw, err):
    with pytest.raises(err):
        DivergenceCheck(**kw)


def test_stress_sweep_finds_the_unstable_factor(tmp_path):
    """`sphlab stress` machinery: a tiny sweep separates a stable from a blown-up Δt and writes its outputs."""
    from sphlab.tools import stress
    runs = stress.sweep_scene("hydrostatic", ["kdk"], factors=[1.0, 25.0], n_ref=150)
    by_f = {r.factor: r for r in runs}
    assert by_f[1.0].stable and by_f[1.0].completed and by_f[1.0].steps == 150
    assert not by_f[25.0].stable and by_f[25.0].failure and by_f[25.0].steps <= 6
    assert by_f[1.0].penetrating == 0 and by_f[1.0].min_pair_distance > 0.5
    assert stress.largest_stable(runs) == {("hydrostatic", "kdk"): 1.0}
    csv_path = stress.write_csv(str(tmp_path / "s.csv"), runs)
    assert open(csv_path).read().count("\n") == 3
    png = stress.plot_stability_map(runs, str(tmp_path / "map.png"))
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    assert "| hydrostatic | kdk |" in stress.markdown_table(runs)


def test_stress_cli_validates(capsys):
    from sphlab.cli import main
    assert main(["stress", "--scenes", "nope", "--out", "/tmp/never-written"]) == 2
    assert main(["stress", "--factors", "0,1", "--out", "/tmp/never-written"]) == 2
    # 0 and an empty list fell back to the defaults silently
    assert main(["stress", "--n-ref", "0", "--out", "/tmp/never-written"]) == 2
    assert "--n-ref" in capsys.readouterr().err
    assert main(["stress", "--factors", ",", "--out", "/tmp/never-written"]) == 2
    assert "--factors" in capsys.readouterr().err


@pytest.mark.parametrize("h", [1e-9, 100.0])
def test_a_kernel_that_does_not_fit_the_spacing_is_named_in_the_first_step_diagnostic(h):
    """Densities out of range at step 1 come from the set-up, not the time step: the hint says h and mass."""
    import sphlab as S
    from sphlab.errors import SimulationDiverged
    from sphlab.forces import PressureGradient
    s = S.Solver(S.box([0, 0], [0.1, 0.1], 0.01, 1000.0), S.make_kernel("gaussian", h), [PressureGradient()],
                 S.TaitEOS(1000.0, 10.0))
    with pytest.raises(SimulationDiverged, match="kernel's h against the particle spacing") as exc:
        s.run(n_steps=3)
    assert exc.value.quantity == "density ratio"

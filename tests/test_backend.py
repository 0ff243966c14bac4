"""Backends (sphlab.backends): the numba engine against the NumPy reference classes.

Every built-in force, density model and the dummy wall, in 2D and 3D, with
and without solids, periodic or not: accelerations, dρ/dt, densities and
wall pressures of ``backend="numba"`` must equal ``backend="numpy"`` to
1e-10 relative (float64). Relative means: max |difference| over the particles
divided by max |reference| (a per-particle ratio is meaningless where
contributions cancel). Also: user forces beside accelerated built-ins, the
backend choice, and "only the work the scene needs" (groups never built,
forces dropped, fixed walls not re-searched).
"""
from __future__ import annotations

import numpy as np
import pytest

from sphlab import (DummyWall, MovingWall, Particles, Periodic, Solver, TaitEOS, TimeStep, box, jitter,
                    make_kernel, wall_layers)
from sphlab.backends import BACKENDS, LazyPairs, available_backends, numba_available, resolve_backend
from sphlab.density import ContinuityDensity, SummationDensity
from sphlab.errors import ParameterError
from sphlab.forces import ArtificialViscosity, Force, Gravity, LaminarViscosity, PressureGradient

try:
    from sphlab.forces.pairwise import PairwiseForce
except ImportError:  # pragma: no cover - written by another module
    PairwiseForce = None
try:
    from sphlab.forces.wall_repulsion import WallRepulsion
    from sphlab.forces.interfacial_viscosity import InterfacialViscosity
except ImportError:  # pragma: no cover
    WallRepulsion = InterfacialViscosity = None

RTOL = 1e-10
L0 = 1e-3
RHO0 = 1000.0


@pytest.fixture
def numba():
    return pytest.importorskip("numba")


def rel(a, b):
    """max |a − b| / max |b| (0 when both vanish)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.max(np.abs(b)) if b.size else 0.0
    diff = np.max(np.abs(a - b)) if b.size else 0.0
    return diff / scale if scale > 0 else diff


def scene(dim: int, solids: bool, seed: int = 3, n: int = 7, moving: bool = False) -> Particles:
    """A jittered fluid block with random velocities (and a floor of dummy particles), fluids first."""
    rng = np.random.default_rng(seed)
    hi = [n * L0] * dim
    fluid = box([0.0] * dim, hi, L0, RHO0)
    fluid.x[:] = jitter(fluid.x, 0.2 * L0, rng)
    fluid.v[:] = rng.normal(0.0, 0.05, fluid.v.shape)
    fluid.rho[:] = RHO0 * (1.0 + 0.01 * rng.standard_normal(fluid.n))
    parts = [fluid]
    if solids:
        lo = [-3 * L0] * dim
        top = [n * L0 + 3 * L0] * dim
        top[-1] = 0.0
        normal = [0.0] * dim
        normal[-1] = 1.0
        wall = wall_layers(lo, top, L0, normal, 3, RHO0)
        if moving:
            wall.fields["tag"] = np.full(wall.n, 7)
            fluid.fields["tag"] = np.zeros(fluid.n, dtype=int)
            wall.v[:, 0] = 0.02
        parts.append(wall)
    return Particles.concatenate(parts)


def pair(particles, forces_fn, density, boundaries_fn=lambda: (), kernel="cubic", h=1.3, periodic=False,
         dim=None):
    """The same solver twice: (numpy, numba)."""
    dim = particles.dim if dim is None else dim
    k = make_kernel(kernel, h * L0, dim)
    out = []
    for backend in ("numpy", "numba"):
        bnd = list(boundaries_fn())
        if periodic:
            bnd.append(Periodic(0, -0.5 * L0, particles.x[:, 0].max() + 0.5 * L0 + 0.3 * L0))
        dens = density() if callable(density) else density
        out.append(Solver(particles.copy(), k, forces_fn(), TaitEOS(RHO0, 10.0), boundaries=bnd, density=dens,
                          timestep=TimeStep(fixed=1e-5), checks=None, backend=backend))
    return out


def assert_same_evaluation(a: Solver, b: Solver, rho_kick: float = 0.0):
    acc_a, dr_a = a.derivatives(rho_kick)
    acc_b, dr_b = b.derivatives(rho_kick)
    assert b.backend == "numba" and a.backend == "numpy"
    assert np.abs(acc_a).max() > 0
    assert rel(acc_b, acc_a) < RTOL
    assert (dr_a is None) == (dr_b is None)
    if dr_a is not None:
        assert rel(dr_b, dr_a) < RTOL
        assert rel(b.density_rate(), a.density_rate()) < RTOL
    assert rel(b.particles.rho, a.particles.rho) < RTOL
    assert rel(b.particles.p, a.particles.p) < RTOL
    if "u_wall" in a.particles.fields:
        assert rel(b.particles.fields["u_wall"], a.particles.fields["u_wall"]) < RTOL
    return acc_a, acc_b


# --- backend choice ------------------------------------------------------------------------------

def test_backend_names_and_errors():
    assert BACKENDS == ("auto", "numpy", "numba")
    assert resolve_backend("numpy") == "numpy"
    assert "numpy" in available_backends()
    with pytest.raises(ParameterError, match="backend must be one of"):
        resolve_backend("cuda")
    P = scene(2, False)
    with pytest.raises(ParameterError, match="backend"):
        Solver(P, make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0), backend="fast")


def test_auto_falls_back_to_numpy_without_numba(monkeypatch):
    import sphlab.backends as be
    monkeypatch.setattr(be, "_NUMBA_OK", False)
    assert resolve_backend("auto") == "numpy"
    with pytest.raises(ParameterError, match="fast extra"):
        resolve_backend("numba")
    s = Solver(scene(2, False), make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0))
    assert s.backend == "numpy" and s.engine is None
    s.run(n_steps=2)


def test_environment_variable_chooses_the_auto_backend(monkeypatch):
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    assert resolve_backend("auto") == "numpy"
    monkeypatch.setenv("SPHLAB_BACKEND", "gpu")
    with pytest.raises(ParameterError, match="SPHLAB_BACKEND"):
        resolve_backend("auto")


def test_auto_picks_numba_when_installed(numba):
    assert resolve_backend("auto") == "numba"
    s = Solver(scene(2, False), make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0))
    assert s.backend == "numba" and s.engine is not None
    s2 = Solver(scene(2, False), make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0),
                backend="numpy")
    assert s2.backend == "numpy" and s2.engine is None


# --- equality, force by force --------------------------------------------------------------------

FORCES = {
    "pressure": lambda solids: [PressureGradient(solids=solids)],
    "artificial": lambda solids: [ArtificialViscosity(alpha=0.7, beta=0.4, solids=solids)],
    "laminar": lambda solids: [LaminarViscosity(eta=0.05, solids=solids)],
    "gravity": lambda solids: [Gravity([0.0, -9.81]), PressureGradient(solids=solids)],
    "all": lambda solids: [PressureGradient(solids=solids), ArtificialViscosity(1.0, 0.5, solids=solids),
                           LaminarViscosity(0.01, solids=solids)],
}


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("solids", [False, True])
@pytest.mark.parametrize("force", sorted(FORCES))
def test_forces_equal_numpy(numba, dim, solids, force):
    if force == "gravity" and dim == 3:
        forces = lambda: [Gravity([0.0, 0.0, -9.81]), PressureGradient(solids=solids)]  # noqa: E731
    else:
        forces = lambda: FORCES[force](solids)  # noqa: E731
    P = scene(dim, solids, n=7 if dim == 2 else 5)
    bnd = (lambda: [DummyWall(gravity=[0.0] * (dim - 1) + [-9.81])]) if solids else (lambda: ())
    a, b = pair(P, forces, "continuity_solids" if solids else "continuity", bnd)
    assert_same_evaluation(a, b, rho_kick=1e-5)
    assert_same_evaluation(a, b)
    assert [type(f) for f in b.engine.accelerated] == [type(f) for f in b.forces if not isinstance(f, Gravity)]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("model", ["summation", "continuity", "summation_solids", "continuity_solids"])
def test_density_models_equal_numpy(numba, dim, model):
    solids = model.endswith("solids")
    P = scene(dim, True, n=7 if dim == 2 else 5)
    a, b = pair(P, lambda: [PressureGradient(solids=True)], model,
                lambda: [DummyWall(gravity=[0.0] * (dim - 1) + [-9.81], no_slip=True)])
    assert isinstance(b.density.model, SummationDensity if model.startswith("summation") else ContinuityDensity)
    assert b.density.solids == solids
    assert_same_evaluation(a, b, rho_kick=1e-5 if model.startswith("continuity") else 0.0)


@pytest.mark.parametrize("kernel", ["gaussian", "cubic", "quintic", "wendland_c2", "wendland_c4"])
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_every_kernel_equal_numpy(numba, kernel, dim):
    h = 3.0 if kernel == "gaussian" else 1.3
    P = scene(dim, dim > 1, n={1: 30, 2: 9, 3: 5}[dim])
    bnd = (lambda: [DummyWall()]) if dim > 1 else (lambda: ())
    solids = dim > 1
    a, b = pair(P, lambda: FORCES["all"](solids), "summation_solids" if solids else "summation", bnd,
                kernel=kernel, h=h)
    assert_same_evaluation(a, b)


def test_periodic_domain_equal_numpy(numba):
    P = scene(2, True)
    a, b = pair(P, lambda: FORCES["all"](True), "continuity_solids", lambda: [DummyWall()], periodic=True)
    assert a.domain.is_periodic
    assert_same_evaluation(a, b, rho_kick=1e-5)


def test_moving_wall_and_several_steps_match(numba):
    P = scene(2, True, moving=True)
    a, b = pair(P, lambda: FORCES["all"](True) + [Gravity([0.0, -9.81])], "continuity_solids",
                lambda: [DummyWall(gravity=[0.0, -9.81]), MovingWall(7, [0.02, 0.0])])
    for s in (a, b):
        s.run(n_steps=8)
    # a few steps amplify round-off only mildly: the states still agree closely
    assert rel(b.particles.x - P.x[np.argsort(P.kind, kind="stable")],
               a.particles.x - P.x[np.argsort(P.kind, kind="stable")]) < 1e-8
    assert rel(b.particles.v, a.particles.v) < 1e-8
    assert rel(b.particles.rho, a.particles.rho) < 1e-10


@pytest.mark.skipif(PairwiseForce is None, reason="sphlab.forces.pairwise not available")
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha2", [0.0, 2e-7])
def test_pairwise_force_equal_numpy(numba, dim, alpha2):
    h = 3.0 * L0
    P = scene(dim, alpha2 > 0, n=8 if dim == 2 else 5)

    def forces():
        return [PressureGradient(), ArtificialViscosity(1.0),
                PairwiseForce(alpha1=2e-7, alpha2=alpha2, C=2.8, D=1.0, h1=0.3 * h, h2=0.5 * h, h=h)]
    a, b = pair(P, forces, "summation", kernel="gaussian", h=3.0)
    assert_same_evaluation(a, b)
    from sphlab.forces.pairwise import pair_virial_pressure
    va = pair_virial_pressure(a.ctx, a.particles, slice(None))
    vb = pair_virial_pressure(b.ctx, b.particles, slice(None))
    assert np.abs(va).max() > 0 and rel(vb, va) < RTOL
    ca, cb = a.ctx.cache["pairwise"], b.ctx.cache["pairwise"]
    assert "i" in cb
    np.testing.assert_array_equal(cb["i"], ca["i"])
    assert rel(cb["f"], ca["f"]) < RTOL


@pytest.mark.skipif(WallRepulsion is None or PairwiseForce is None, reason="paper forces not available")
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("moving", [False, True])
def test_paper_wall_forces_equal_numpy(numba, dim, moving):
    """Pairwise (α1, α2), Monaghan–Kajtar repulsion and the interfacial viscosity (Eqs. 13–19), all together."""
    h = 3.0 * L0
    P = scene(dim, True, n=8 if dim == 2 else 5, moving=moving)

    def forces():
        return [PressureGradient(), ArtificialViscosity(1.0),
                PairwiseForce(alpha1=2e-7, alpha2=2.1e-7, C=2.8, D=1.0, h1=0.3 * h, h2=0.5 * h, h=h),
                WallRepulsion(K=0.5, h_mk=L0), InterfacialViscosity(eta_star=0.003, L0=L0)]
    bnd = (lambda: [MovingWall(7, [0.02] + [0.0] * (dim - 1))]) if moving else (lambda: ())
    a, b = pair(P, forces, "summation", bnd, kernel="gaussian", h=3.0)
    assert [type(f).__name__ for f in b.engine.fallback] == []
    assert_same_evaluation(a, b)
    # the time-step limits these forces derive from their last evaluation agree too
    la = a.timestep.limits(a.ctx, a.derivatives()[0], a.forces)
    lb = b.timestep.limits(b.ctx, b.derivatives()[0], b.forces)
    assert set(la) == set(lb) and {"WallRepulsion", "InterfacialViscosity", "PairwiseForce"} <= set(la)
    for k in la:
        assert lb[k] == pytest.approx(la[k], rel=1e-12), k
    # each wall term alone changes the result (they are really evaluated)
    for drop in (3, 4):
        c, d = pair(P, lambda: [f for n, f in enumerate(forces()) if n != drop], "summation", bnd,
                    kernel="gaussian", h=3.0)
        assert rel(d.derivatives()[0], b.derivatives()[0]) > 1e-6


# --- user forces beside accelerated built-ins ---------------------------------------------------

class Drag(Force):
    """a_i −= k v_i (no pairs)."""

    groups = ()

    def __init__(self, k):
        self.k = k

    def accelerate(self, ctx, acc):
        acc[ctx.fluid] -= self.k * ctx.particles.v[ctx.fluid]


class PairSpring(Force):
    """A user pair force reading ctx.pairs: a_i += k Σ_j W_ij (x_i − x_j) (and the reaction)."""

    groups = ("ff",)

    def __init__(self, k):
        self.k = k

    def accelerate(self, ctx, acc):
        pg = ctx.group("ff")
        f = self.k * pg.W[:, None] * pg.dx
        np.add.at(acc, pg.i, f)
        np.add.at(acc, pg.j, -f)


class MyPressure(PressureGradient):
    """A subclass of a built-in: must run its own accelerate, never the compiled one."""

    def accelerate(self, ctx, acc):
        before = acc.copy()
        super().accelerate(ctx, acc)
        acc[:] = before + 0.5 * (acc - before)


def test_user_forces_run_beside_accelerated_builtins(numba):
    P = scene(2, True)

    def forces():
        return [PressureGradient(solids=True), Drag(3.0), ArtificialViscosity(1.0, solids=True),
                PairSpring(1e-9), MyPressure()]
    a, b = pair(P, forces, "summation_solids", lambda: [DummyWall()])
    eng = b.engine
    assert [type(f).__name__ for f in eng.accelerated] == ["PressureGradient", "ArtificialViscosity"]
    assert [type(f).__name__ for f in eng.fallback] == ["Drag", "PairSpring", "MyPressure"]
    acc_a, acc_b = assert_same_evaluation(a, b)
    assert isinstance(b.ctx.pairs, LazyPairs) and b.ctx.pairs.built == ("ff",)
    # the user terms matter: without them the result differs
    c, d = pair(P, lambda: [PressureGradient(solids=True), ArtificialViscosity(1.0, solids=True)],
                "summation_solids", lambda: [DummyWall()])
    assert rel(d.derivatives()[0], acc_b) > 1e-3


def test_second_instance_of_a_builtin_falls_back(numba):
    P = scene(2, False)
    a, b = pair(P, lambda: [LaminarViscosity(0.01), LaminarViscosity(0.03), PressureGradient()], "continuity")
    assert [type(f).__name__ for f in b.engine.fallback] == ["LaminarViscosity"]
    assert_same_evaluation(a, b)


def test_lazy_pairs_use_the_evaluation_positions(numba):
    P = scene(2, True)
    a, b = pair(P, lambda: FORCES["all"](True), "summation_solids", lambda: [DummyWall()])
    a.derivatives()
    b.derivatives()
    x_eval = b.particles.x.copy()
    b.particles.x[: b.n_fluid] += 0.1 * L0          # move after the evaluation
    ga, gb = a.ctx.group("fs"), b.ctx.group("fs")
    np.testing.assert_array_equal(gb.i, ga.i)
    assert rel(gb.dx, ga.dx) < 1e-14
    assert rel(gb.W, ga.W) < 1e-14
    b.particles.x[:] = x_eval


# --- only the work the scene needs ----------------------------------------------------------------

def test_unneeded_pair_groups_are_never_built():
    P = scene(2, False)
    k = make_kernel("cubic", 1.3 * L0, 2)
    # a solid-aware force in a scene without solids: no fluid–solid group
    s = Solver(P, k, [PressureGradient(solids=True), ArtificialViscosity(1.0, solids=True)], TaitEOS(RHO0, 10.0),
               backend="numpy")
    assert s.groups == ("ff",)
    # with solids, but no component reading them: still no fluid–solid group
    Pw = scene(2, True)
    s = Solver(Pw, k, [PressureGradient(), ArtificialViscosity(1.0)], TaitEOS(RHO0, 10.0), backend="numpy")
    assert s.groups == ("ff",)
    s.run(n_steps=2)
    assert "fs" not in s.ctx.pairs


def test_zero_coefficient_forces_are_dropped():
    P = scene(2, False)
    k = make_kernel("cubic", 1.3 * L0, 2)
    zero = [LaminarViscosity(0.0), ArtificialViscosity(0.0, 0.0), Gravity([0.0, 0.0])]
    s = Solver(P, k, [PressureGradient(), *zero], TaitEOS(RHO0, 10.0), backend="numpy")
    assert s.dropped_forces == zero
    assert [type(f) for f in s.forces] == [PressureGradient]


def test_fixed_walls_are_not_searched_again_on_rebuild():
    P = scene(2, True)
    k = make_kernel("cubic", 1.3 * L0, 2)
    s = Solver(P, k, [PressureGradient(solids=True)], TaitEOS(RHO0, 10.0), boundaries=[DummyWall()],
               density="summation_solids", backend="numpy", skin=0.0)
    s.derivatives()
    tree = s.neighbours._solid_tree
    assert tree is not None
    builds = s.neighbours.n_builds
    s.particles.x[: s.n_fluid] += 0.01 * L0               # skin 0: every move forces a rebuild
    s.derivatives()
    assert s.neighbours.n_builds == builds + 1
    assert s.neighbours._solid_tree is tree               # the wall's tree was kept
    # solid–solid pairs are never part of any group
    for g in s.ctx.pairs.values():
        assert np.all(g.i < s.n_fluid)


def test_result_does_not_depend_on_the_thread_count(numba):
    """Chunks are cut by the pair count only: 1 thread and all threads give bit-identical results."""
    from sphlab.backends.numba_backend import ThreadPolicy, chunk_count
    P = scene(2, True, n=40)                      # > 20 000 candidate pairs: several chunks
    k = make_kernel("gaussian", 3.0 * L0, 2)
    out = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        s = Solver(P.copy(), k, FORCES["all"](True), TaitEOS(RHO0, 10.0), boundaries=[DummyWall()],
                   density="continuity_solids", timestep=TimeStep(fixed=1e-5), checks=None, backend="numba")
        s.engine.threads = ThreadPolicy(threads)
        s.run(n_steps=3)
        out.append((s.particles.x.copy(), s.particles.v.copy(), s.particles.rho.copy()))
    assert chunk_count(len(s.neighbours.candidates("ff")[0])) > 1
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


@pytest.mark.skipif(InterfacialViscosity is None, reason="paper forces not available")
def test_interfacial_viscosity_pairs_at_exactly_L0_agree(numba):
    """Liquid rows exactly L0 above the solids (a lattice): Eq. 19's r <= L0 holds the same in both backends.

    r is computed from positions, so a pair at r = L0 lands a rounding error either side of L0; both
    backends count it (a tolerance of 1e-9 relative), as Eq. 19's "<=" intends.
    """
    y0 = 4.066351196e-3                                  # here every (y + L0) - y rounds to just above L0
    wall = wall_layers([0.0, y0 - 3 * L0], [12 * L0, y0], L0, [0.0, 1.0], 3, RHO0)
    fluid = Particles.create(wall.x[wall.x[:, 1] > y0 - L0] + [0.0, L0], mass=RHO0 * L0 ** 2, rho0=RHO0)
    rng = np.random.default_rng(5)
    fluid.v[:, 0] = rng.normal(0.0, 0.02, fluid.n)
    P = Particles.concatenate([fluid, wall])
    dy = P.x[:fluid.n, 1] - wall.x[wall.x[:, 1] > y0 - L0, 1]
    assert np.all(dy > L0)                               # the round-off the tolerance is for
    a, b = pair(P, lambda: [InterfacialViscosity(eta_star=0.003, L0=L0)], "summation")
    acc_a, acc_b = a.derivatives()[0], b.derivatives()[0]
    # each liquid particle has exactly one solid at r = L0 (the next are at sqrt(2) L0): the Eq. 19 drag
    expected = -(L0 * 0.003 / (0.5 * L0)) * fluid.v[:, 0] / fluid.m
    np.testing.assert_allclose(acc_a[:fluid.n, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(acc_b[:fluid.n, 0], expected, rtol=1e-12)

"""Engines (sphlab.engines): the numba engine, generated from the pair functions, against the NumPy engine.

Every pair-force class of the package (found by walking the PairForce
subclasses, so a new class without a case here fails), the density models,
every kernel, 1D/2D/3D, with and without solids, periodic or not:
accelerations, dρ/dt, densities and wall pressures of ``backend="numba"``
must equal ``backend="numpy"`` to 1e-10 relative (float64; max |difference|
over max |reference|). Also: a user's pair force gets the compiled path; an
edit of a built-in pair function changes what the default backend runs; the
result does not depend on the thread count.
"""
from __future__ import annotations

import numpy as np
import pytest

from sphlab import (DummyWall, MovingWall, Particles, Periodic, Solver, TaitEOS, TimeStep, box, jitter,
                    make_kernel, wall_layers)
from sphlab.engines import BACKENDS, available_backends, numba_available, resolve_backend
from sphlab.errors import ParameterError
from sphlab.forces import (ArtificialViscosity, Gravity, InterfacialViscosity, LaminarViscosity, PairwiseForce,
                           PressureGradient, QuarticPairForce, RepulsiveCore, WallRepulsion)
from sphlab.exercises._solutions_force import CosineForceReference
from sphlab.forces.base import PairForce
from sphlab.forces.thermostat import DPDThermostat


@pytest.fixture
def numba():
    return pytest.importorskip("numba")


RTOL = 1e-10
L0 = 1e-3
RHO0 = 1000.0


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



def all_subclasses(cls):
    out = set()
    for c in cls.__subclasses__():
        out |= {c} | all_subclasses(c)
    return out


#: one instance factory per pair-force class of the package (solids: whether the scene has a wall)
CASES = {
    PressureGradient: lambda solids, dim: PressureGradient(solids=solids),
    ArtificialViscosity: lambda solids, dim: ArtificialViscosity(alpha=0.7, beta=0.4, solids=solids),
    LaminarViscosity: lambda solids, dim: LaminarViscosity(eta=0.05, solids=solids),
    PairwiseForce: lambda solids, dim: PairwiseForce.from_ratios(1e-4, 2e-4 if solids else 0.0, C=1.0, D=1.2,
                                                                 k1=0.25, k2=0.5, h=1.3 * L0),
    WallRepulsion: lambda solids, dim: WallRepulsion(K=0.5, h_mk=0.6 * L0),
    InterfacialViscosity: lambda solids, dim: InterfacialViscosity(eta_star=0.003, L0=L0),
    CosineForceReference: lambda solids, dim: CosineForceReference(s=1e-3, h_tm=2.5 * L0),
    RepulsiveCore: lambda solids, dim: RepulsiveCore(s=0.05, r_core=1.3 * L0),
    QuarticPairForce: lambda solids, dim: QuarticPairForce(1e-4, 2e-4 if solids else 0.0, D=0.01, H=3.0 * L0,
                                                           r0=0.9 * L0),
    DPDThermostat: lambda solids, dim: _warm(DPDThermostat(0.05, 5e3, 1.5 * L0, seed=4)),
}


def _warm(thermostat):
    """A thermostat as after a step of 1e-5 s (its first evaluation has no random part): ξ is compared too."""
    thermostat.t_last = -1e-5
    return thermostat


class NeighbourDrag(PairForce):
    """A user's pair force written as the how-to writes one: a_i = −k Σ_j m_j W_ij v_ij."""

    along = ("v",)

    def __init__(self, k):
        self.k = k

    @staticmethod
    def pair(k, m_j, W):
        return -k * m_j * W


def test_every_pair_force_class_of_the_package_has_a_case():
    # public classes only: the exercise checks' private variants of a student's mistakes are not the package's forces
    package = {c for c in all_subclasses(PairForce) if c.__module__.startswith("sphlab.") and not c.__name__.startswith("_")}
    assert package == set(CASES), f"add a case for {sorted(c.__name__ for c in package ^ set(CASES))}"


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("solids", [False, True])
@pytest.mark.parametrize("force", sorted(list(CASES) + [NeighbourDrag], key=lambda c: c.__name__),
                         ids=lambda c: c.__name__)
def test_engines_agree_for_every_pair_force(numba, dim, solids, force):
    if force in (WallRepulsion, InterfacialViscosity) and not solids:
        pytest.skip("a wall force needs a wall")
    P = scene(dim, solids)
    make = (lambda s, d: NeighbourDrag(2.0)) if force is NeighbourDrag else CASES[force]
    forces = lambda: [make(solids, dim)] + ([PressureGradient(solids=True)] if solids else [])  # noqa: E731
    bnd = (lambda: [DummyWall(no_slip=True)]) if solids else (lambda: ())
    a, b = pair(P, forces, "summation_solids" if solids else "summation", bnd)
    acc_a, acc_b = assert_same_evaluation(a, b)
    if force is NeighbourDrag:       # the user's force is compiled into the loop, not run beside it
        assert any("term0_NeighbourDrag_pair(" in src for src in b.engine.sources.values())


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("model", ["summation", "continuity", "summation_solids", "continuity_solids"])
def test_density_models_agree(numba, dim, model):
    P = scene(dim, True)
    a, b = pair(P, lambda: [PressureGradient(solids=True), ArtificialViscosity(solids=True)], model,
                lambda: [DummyWall(gravity=[0.0] * (dim - 1) + [-9.81], no_slip=True)])
    assert_same_evaluation(a, b)
    if model.startswith("continuity"):
        assert_same_evaluation(a, b, rho_kick=1e-5)


@pytest.mark.parametrize("kernel, dim", [(k, 2) for k in ("gaussian", "cubic", "quintic", "wendland_c2", "wendland_c4")]
                         + [("wendland_c2", 1), ("wendland_c4", 1), ("gaussian", 3)])   # the Wendlands' own 1D shapes
def test_every_kernel_agrees(numba, kernel, dim):
    P = scene(dim, False)
    a, b = pair(P, lambda: [PressureGradient(), ArtificialViscosity(), LaminarViscosity(0.05)], "summation",
                kernel=kernel)
    assert_same_evaluation(a, b)


def test_periodic_moving_wall_several_steps_agree(numba):
    P = scene(2, True, moving=True)
    a, b = pair(P, lambda: [PressureGradient(solids=True), ArtificialViscosity(solids=True),
                            InterfacialViscosity(0.003, L0), WallRepulsion(0.5, 0.6 * L0), Gravity([0.0, -9.81])],
                "continuity_solids", lambda: [DummyWall(gravity=[0.0, -9.81]), MovingWall(7, [0.02, 0.0])],
                periodic=True)
    a.run(n_steps=5)
    b.run(n_steps=5)
    assert rel(b.particles.x, a.particles.x) < RTOL
    assert rel(b.particles.v, a.particles.v) < 1e-8
    # the pair-reduced time-step limits are the same numbers in both engines
    for f in a.forces:
        if isinstance(f, PairForce) and f.dt_reduce is not None:
            fb = b.forces[a.forces.index(f)]
            assert a.ctx.reduced(f) == pytest.approx(b.ctx.reduced(fb), rel=1e-12)


def test_editing_a_builtin_pair_function_changes_the_default_backend(monkeypatch):
    """A student's edit of Eq. 9 is what runs, whichever engine 'auto' picks."""
    P = scene(2, False)
    k = make_kernel("gaussian", 1.3 * L0, 2)

    def run():
        s = Solver(P.copy(), k, [PressureGradient()], TaitEOS(RHO0, 10.0), timestep=TimeStep(fixed=1e-6),
                   checks=None)
        s.run(n_steps=2)
        return s.particles.v.copy(), s.backend

    v0, backend = run()
    original = PressureGradient.pair

    def doubled(m_j, p_i, rho_i, p_j, rho_j, F):
        return -2.0 * m_j * (p_i / rho_i ** 2 + p_j / rho_j ** 2) * F

    monkeypatch.setattr(PressureGradient, "pair", staticmethod(doubled))
    v1, backend1 = run()
    assert backend1 == backend == resolve_backend("auto")
    dv0 = v0 - P.v
    dv1 = v1 - P.v
    assert rel(dv1, 2.0 * dv0) < 1e-3 and rel(dv1, dv0) > 0.5
    monkeypatch.setattr(PressureGradient, "pair", original)


def test_result_does_not_depend_on_the_thread_count(numba):
    """Chunks are cut by the pair count only: 1 thread and all threads give bit-identical results."""
    from sphlab.engines.numba_engine import chunk_count
    P = scene(2, True, n=40)                      # > 20 000 candidate pairs: several chunks
    k = make_kernel("gaussian", 3.0 * L0, 2)
    out = []
    top = numba.config.NUMBA_NUM_THREADS
    for threads in (1, top):
        s = Solver(P.copy(), k, [PressureGradient(solids=True), ArtificialViscosity(1.0, 0.5, solids=True)],
                   TaitEOS(RHO0, 10.0), boundaries=[DummyWall()], density="continuity_solids",
                   timestep=TimeStep(fixed=1e-5), checks=None, backend="numba")
        s.engine.threads = threads
        numba.set_num_threads(1)                  # the engine leaves numba's thread count as it found it
        s.run(n_steps=3)
        assert numba.get_num_threads() == 1
        numba.set_num_threads(top)
        out.append((s.particles.x.copy(), s.particles.v.copy(), s.particles.rho.copy()))
    assert chunk_count(len(s.neighbours.candidates("ff")[0])) > 1
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


def test_backend_names_and_errors(monkeypatch):
    assert BACKENDS == ("auto", "numpy", "numba")
    assert "numpy" in available_backends()
    with pytest.raises(ParameterError, match="backend must be one of"):
        resolve_backend("cuda")
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    assert resolve_backend("auto") == "numpy"
    monkeypatch.setenv("SPHLAB_BACKEND", "fortran")
    with pytest.raises(ParameterError, match="SPHLAB_BACKEND"):
        resolve_backend("auto")


def test_a_pair_function_reading_an_unknown_name_is_refused():
    class Bad(PairForce):
        @staticmethod
        def pair(m_j, temperature_k):
            return m_j * temperature_k

    P = scene(2, False)
    with pytest.raises(ParameterError, match="temperature_k"):
        Solver(P, make_kernel("cubic", 1.3 * L0, 2), [Bad()], TaitEOS(RHO0, 10.0), backend="numpy")


def test_unneeded_pair_groups_are_never_built():
    P = scene(2, True)
    s = Solver(P, make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0), backend="numpy")
    assert s.groups == ("ff",)


def test_interfacial_viscosity_pairs_at_exactly_L0_agree(numba):
    """Liquid rows exactly L0 above the solids (a lattice): Eq. 19's r <= L0 holds the same in both engines."""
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
    expected = -(L0 * 0.003 / (0.5 * L0)) * fluid.v[:, 0] / fluid.m
    np.testing.assert_allclose(acc_a[:fluid.n, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(acc_b[:fluid.n, 0], expected, rtol=1e-12)


def test_a_particle_term_reading_an_unknown_name_is_refused():
    class Bad(PairForce):
        particle_terms = {"q": lambda rho, temperature_k: rho * temperature_k}

        @staticmethod
        def pair(m_j, q_i, q_j, F):
            return m_j * (q_i + q_j) * F

    P = scene(2, False)
    with pytest.raises(ParameterError, match="temperature_k"):
        Solver(P, make_kernel("cubic", 1.3 * L0, 2), [Bad()], TaitEOS(RHO0, 10.0), backend="numpy")


def test_busy_cores_keep_the_loops_on_one_thread(numba, monkeypatch):
    """While the load average says the other cores are busy, no loop is timed (or run) in parallel."""
    from sphlab.engines import numba_engine
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only")
    monkeypatch.setattr(numba_engine, "_cores_busy", lambda threads, own=1.0: True)
    P = scene(2, False, n=40)                     # > 20 000 candidate pairs: several chunks
    s = Solver(P, make_kernel("gaussian", 3.0 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0),
               timestep=TimeStep(fixed=1e-5), checks=None, backend="numba")
    s.run(n_steps=1)
    parallel = []
    for key, (loop, serial, plan) in list(s.engine._loops.items()):
        s.engine._loops[key] = (lambda *a, _l=loop: (parallel.append(1), _l(*a))[1], serial, plan)
    s.run(n_steps=4)
    assert s.engine._timing and all(rec["best"] == 1 and not rec["probe"] for rec in s.engine._timing.values())
    assert not parallel
    assert set(s.engine.thread_choice().values()) == {1}


def test_thread_choice_reports_the_faster_count_after_the_probes(numba, monkeypatch):
    """With the cores free each loop is timed alternately on one and on all threads; ``thread_choice`` then names
    the count kept: all of them where the parallel calls took less than MARGIN of the serial ones, else one."""
    from sphlab.engines import numba_engine
    top = numba.config.NUMBA_NUM_THREADS
    if top < 2:
        pytest.skip("one thread only")
    monkeypatch.setattr(numba_engine, "_cores_busy", lambda threads, own=1.0: False)
    P = scene(2, False, n=40)
    s = Solver(P, make_kernel("gaussian", 3.0 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0),
               timestep=TimeStep(fixed=1e-5), checks=None, backend="numba")
    s.run(n_steps=1)
    eng = s.engine
    key = (id(next(iter(eng._loops.values()))[0]), False)
    for parallel_s, kept in ((1.0, top), (2.5, 1)):             # serial calls take 3 s: 1/3 < MARGIN < 2.5/3
        eng._timing.clear()
        assert eng.thread_choice() == {}
        for call in range(eng._probe_calls()):
            t = eng._choose_threads(key, top)
            assert eng.thread_choice() == {}                     # nothing chosen while probing
            # each count's first call (threads starting) is slow and left out; one later outlier moves no median
            warm = 100.0 if call < 2 else 0.0
            outlier = 2.0 if call == 3 and t == top else 0.0
            eng._record(key, t, warm + outlier + (parallel_s if t == top else 3.0))
        assert eng.thread_choice() == {("ff", False): kept}


def test_the_load_gate_leaves_out_this_processs_own_threads(monkeypatch):
    """The load average counts this process too: a load of 2 on two cores is busy when this process ran one
    thread (another job holds the other core) and free when it ran both (the load is its own)."""
    from sphlab.engines import numba_engine
    monkeypatch.setattr(numba_engine, "_load_average", lambda: 2.0)
    assert numba_engine._cores_busy(2, own=1.0)
    assert not numba_engine._cores_busy(2, own=2.0)
    assert numba_engine._cores_busy(2, own=1.4)              # the others hold 0.6 of a core: 0.4 is left
    assert not numba_engine._cores_busy(2, own=1.6)          # the others hold 0.4: more than half a core is free
    monkeypatch.setattr(numba_engine, "_load_average", lambda: None)
    assert not numba_engine._cores_busy(2)                    # no load average (Windows): the probe decides
    clock = {"wall": 0.0, "cpu": 0.0}
    monkeypatch.setattr(numba_engine.time, "monotonic", lambda: clock["wall"])
    monkeypatch.setattr(numba_engine.time, "process_time", lambda: clock["cpu"])
    own = numba_engine._OwnLoad()
    assert own.rate == 1.0                                     # before any measurement: one running thread
    for _ in range(10):                                        # ten minutes on both threads
        clock["wall"] += 60.0
        clock["cpu"] += 120.0
        rate = own.update()
    assert rate == pytest.approx(2.0, abs=1e-3)
    clock["wall"] += 60.0                                      # then a minute idle: the load's own decay
    assert own.update() == pytest.approx(rate * np.exp(-1.0), rel=1e-12)


def test_the_generated_loops_exp_matches_numpys(numba):
    """``np.exp`` in a generated loop (:func:`sphlab.engines.scalar_numpy.exp`, written out so that loops
    vectorise) is NumPy's to 1e-15 relative, with NumPy's inf, 0, NaN and subnormal results."""
    from sphlab.engines import scalar_numpy

    @numba.njit
    def apply(x, out):
        for k in range(x.size):
            out[k] = scalar_numpy.exp(x[k])

    rng = np.random.default_rng(3)
    x = np.concatenate([np.linspace(-760.0, 720.0, 400_001), rng.uniform(-30.0, 30.0, 200_000),
                        [0.0, -0.0, 1.0, np.log(2.0), 709.78, 709.79, -708.4, -745.13, -745.14,
                         np.inf, -np.inf, np.nan]])
    out = np.empty_like(x)
    apply(x, out)
    with np.errstate(over="ignore"):
        ref = np.exp(x)
    normal = np.isfinite(ref) & (ref >= np.finfo(float).tiny)
    assert np.max(np.abs(out[normal] - ref[normal]) / ref[normal]) < 1e-15
    sub = (ref > 0) & (ref < np.finfo(float).tiny)
    assert sub.any() and np.max(np.abs(out[sub] - ref[sub])) <= 2 * np.finfo(float).smallest_subnormal
    for special in (np.isnan, np.isposinf, lambda a: a == 0.0):
        assert np.array_equal(special(out), special(ref))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_numpy_engine_in_blocks_equals_one_piece(dim):
    # blocks of 7 pairs split each particle's run of pairs, the reactions and the time-step reductions across
    # blocks; every force of the package on a moving, periodic wall with unequal masses
    P = scene(dim, True, moving=True, n={1: 30, 2: 7, 3: 5}[dim])
    P.m[: P.n // 3] *= 1.3
    g = [0.0] * (dim - 1) + [-9.81]
    make = lambda: [CASES[c](True, dim) for c in CASES] + [NeighbourDrag(2.0), Gravity(g)]  # noqa: E731
    bnd = lambda: [DummyWall(gravity=g, no_slip=True), MovingWall(7, [0.02] + [0.0] * (dim - 1))]  # noqa: E731
    k = make_kernel("cubic", 1.3 * L0, dim)
    runs = []
    for block in (None, 7):
        s = Solver(P.copy(), k, make(), TaitEOS(RHO0, 10.0), boundaries=bnd(), density="continuity_solids",
                   timestep=TimeStep(fixed=1e-5), checks=None, backend="numpy")
        s.engine.block = block
        s.run(n_steps=4)
        runs.append(s)
    one, blocked = runs
    assert len(one.ctx.group("ff")) > 7 * 2
    assert rel(blocked.acc, one.acc) < 1e-12
    assert rel(blocked.particles.x, one.particles.x) < 1e-12
    assert rel(blocked.particles.rho, one.particles.rho) < 1e-12
    for f in one.forces:
        if isinstance(f, PairForce) and f.dt_reduce is not None:
            assert one.ctx.reduced(f) == pytest.approx(blocked.ctx.reduced(blocked.forces[one.forces.index(f)]),
                                                        rel=1e-12)


def test_numpy_engine_recomputes_v_ij_when_the_velocities_change():
    # v_ij is kept between evaluations on the same positions only while the velocities are the same
    P = scene(2, True, moving=True)
    k = make_kernel("cubic", 1.3 * L0, 2)

    def solver(particles):
        return Solver(particles, k, [PressureGradient(solids=True), ArtificialViscosity(solids=True),
                                     InterfacialViscosity(0.003, L0)], TaitEOS(RHO0, 10.0),
                      boundaries=[DummyWall(no_slip=True)], density="continuity_solids",
                      timestep=TimeStep(fixed=1e-5), checks=None, backend="numpy")

    s = solver(P.copy())
    _, before = s.derivatives()
    s.particles.v[:, 0] += np.linspace(0.0, 0.1, s.particles.n)     # a kick: the same positions, new velocities
    drho = s.density_rate()
    fresh = solver(s.particles.copy())
    fresh.derivatives()
    assert rel(drho, fresh.density_rate()) < 1e-14
    assert rel(drho, before) > 1e-3


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_parameter_changed_between_steps_takes_effect(backend):
    """A pair function's parameters are read from the force at every evaluation, on both engines."""
    if backend == "numba":
        pytest.importorskip("numba")
    P = scene(2, False)
    k = make_kernel("cubic", 1.3 * L0, 2)
    drag = NeighbourDrag(2.0)
    s = Solver(P.copy(), k, [drag], TaitEOS(RHO0, 10.0), timestep=TimeStep(fixed=1e-6), checks=None,
               backend=backend)
    acc, _ = s.derivatives()
    acc = acc.copy()
    drag.k = 6.0
    acc3, _ = s.derivatives()
    assert np.abs(acc).max() > 0 and rel(acc3, 3.0 * acc) < 1e-12


def test_user_force_benchmark_runs_and_its_engines_agree(numba, load_benchmark, capsys):
    """``benchmarks/user_force.py --json`` (one short round): its JSON line has the keys the docs quote, and the
    tutorial-06 force on the droplet gives the same accelerations on both engines (≤ 1e-10). Its timings are
    the benchmark's business, not this test's."""
    import json
    assert load_benchmark("user_force").main(["--json", "--rounds", "1", "--steps", "1"]) in (0, None)
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"numpy_ms", "numba_ms", "max_rel_diff", "speedup", "numba_chosen_threads"} <= set(out)
    assert out["numpy_ms"] > 0 and out["numba_ms"] > 0
    assert out["max_rel_diff"] <= 1e-10


def test_memory_stages_benchmark_reports_every_stage_of_each_engine(numba, load_benchmark):
    """benchmarks/memory_stages.py: a fresh process per engine, a peak after each stage that never falls, and
    the NumPy engine's process never loads numba."""
    bench = load_benchmark("memory_stages")
    nb, npy = bench.measure("numba", 4), bench.measure("numpy", 4)
    assert list(nb) == list(bench.STAGES)
    assert list(npy) == [s for s in bench.STAGES if not s.startswith("numba")]
    for stages in (nb, npy):
        peaks = [peak for peak, _ in stages.values()]
        assert all(b >= a for a, b in zip(peaks, peaks[1:])) and peaks[0] > 0
    assert nb["numba compiler ready"][0] > nb["numpy"][0]

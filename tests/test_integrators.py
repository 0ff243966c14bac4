"""Integrators and time-step control: conservation in a periodic box, order of accuracy, Δt limits."""
import warnings

import numpy as np
import pytest

from sphlab import Particles, Periodic, Solver, TaitEOS, TimeStep, jitter, lattice, make_integrator, make_kernel
from sphlab.errors import ParameterError
from sphlab.forces import ArtificialViscosity, Force, Gravity, LaminarViscosity, PressureGradient
from sphlab.timestep import TimeStepWarning

L0 = 1e-3
RHO0 = 1000.0
C0 = 10.0
N = 12                                    # 12 × 12 particles, periodic both ways


def periodic_box(seed=11, speed=1.0):
    rng = np.random.default_rng(seed)
    x = jitter(lattice([0.0, 0.0], [N * L0, N * L0], L0), 0.1 * L0, rng) % (N * L0)
    v = rng.normal(0.0, speed, size=x.shape)
    return Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0, v=v)


@pytest.mark.parametrize("density", ["summation", "continuity"])
@pytest.mark.parametrize("integrator", ["euler", "kdk", "pc"])
def test_periodic_box_conserves_momentum_and_mass(integrator, density):
    P = periodic_box()
    m0 = P.m.copy()
    p0 = P.momentum()
    scale = float(np.sum(P.m * np.linalg.norm(P.v, axis=1)))          # Σ m |v|
    x0 = P.x.copy()
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(), ArtificialViscosity(alpha=0.2)],
               TaitEOS(RHO0, C0), boundaries=[Periodic(0, 0.0, N * L0), Periodic(1, 0.0, N * L0)],
               integrator=integrator, density=density)
    ke0 = s.particles.kinetic_energy()
    drift = []
    s.run(n_steps=1000, callbacks=[lambda sv: drift.append(np.max(np.abs(sv.particles.momentum() - p0)))])
    assert s.step_count == 1000
    assert max(drift) / scale < 1e-10
    # mass: exactly (bit for bit)
    np.testing.assert_array_equal(s.particles.m, m0)
    assert s.particles.m.sum() == m0.sum()
    # the test is not vacuous: the flow did evolve (particles moved, AV dissipated energy)
    d = s.particles.x - x0
    s.domain.minimum_image(d)
    assert np.max(np.linalg.norm(d, axis=1)) > 0.5 * L0
    assert s.particles.kinetic_energy() < 0.9 * ke0


def test_conservation_with_the_numpy_reference_backend():
    P = periodic_box(seed=3)
    p0 = P.momentum()
    scale = float(np.sum(P.m * np.linalg.norm(P.v, axis=1)))
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(), ArtificialViscosity(alpha=0.2),
               LaminarViscosity(1e-3)], TaitEOS(RHO0, C0),
               boundaries=[Periodic(0, 0.0, N * L0), Periodic(1, 0.0, N * L0)], backend="numpy")
    s.run(n_steps=1000)
    assert np.max(np.abs(s.particles.momentum() - p0)) / scale < 1e-10


def test_uniform_gravity_adds_exactly_g_t_to_the_momentum():
    P = periodic_box(seed=4)
    p0 = P.momentum()
    M = P.m.sum()
    g = np.array([0.0, -9.81])
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(), ArtificialViscosity(0.2), Gravity(g)],
               TaitEOS(RHO0, C0), boundaries=[Periodic(0, 0.0, N * L0), Periodic(1, 0.0, N * L0)])
    s.run(n_steps=300)
    scale = float(np.sum(s.particles.m * np.linalg.norm(s.particles.v, axis=1)))
    assert np.max(np.abs(s.particles.momentum() - (p0 + M * g * s.t))) / scale < 1e-10


class Spring(Force):
    """Harmonic restoring force a = −ω² (x − x_c) (ω in rad/s): a test oscillator."""

    groups = ()

    def __init__(self, omega: float, centre) -> None:
        self.omega2 = float(omega) ** 2
        self.centre = np.asarray(centre, dtype=float)

    def accelerate(self, ctx, acc):
        f = ctx.fluid
        acc[f] -= self.omega2 * (ctx.particles.x[f] - self.centre)


def oscillator_error(integrator: str, dt: float, omega=2 * np.pi, amp=1e-3) -> float:
    """Largest position error over one period of x'' = −ω² x, started at rest at x = amp."""
    c = np.array([0.5, 0.5])
    P = Particles.create((c + [amp, 0.0])[None, :], mass=1e-3, rho0=RHO0)
    s = Solver(P, make_kernel("cubic", 1e-3, 2), [Spring(omega, c)], TaitEOS(RHO0, 1.0),
               integrator=integrator, timestep=TimeStep(fixed=dt, max_ratio=None), checks=None)
    err = []         # (one particle: the CFL limit of h/c means nothing here, the spring sets the accuracy)

    def record(sv):
        exact = c + amp * np.array([np.cos(omega * sv.t), 0.0])
        err.append(np.linalg.norm(sv.particles.x[0] - exact))
    s.run(n_steps=int(round(2 * np.pi / omega / dt)), callbacks=[record])
    return max(err)


@pytest.mark.parametrize("integrator,order", [("euler", 1), ("kdk", 2), ("pc", 2)])
def test_order_of_accuracy_on_a_harmonic_oscillator(integrator, order):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        e1 = oscillator_error(integrator, 1 / 200)
        e2 = oscillator_error(integrator, 1 / 400)
    ratio = e1 / e2
    assert ratio == pytest.approx(2.0 ** order, rel=0.1)


def test_adaptive_step_is_the_minimum_limit_times_safety():
    P = periodic_box(seed=2, speed=0.5)
    eta = 20.0
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(), LaminarViscosity(eta)],
               TaitEOS(RHO0, C0), boundaries=[Periodic(0, 0.0, N * L0), Periodic(1, 0.0, N * L0)],
               timestep=TimeStep(safety=0.8))
    acc, _ = s.derivatives()
    dt = s.timestep(s.ctx, acc, s.forces)
    h = 1.3 * L0
    Q = s.particles
    vmax = np.max(np.linalg.norm(Q.v, axis=1))
    cmax = np.max(s.eos.sound_speed(Q.rho))
    amax = np.max(np.linalg.norm(acc, axis=1))
    lim = s.timestep.last_limits
    assert lim["cfl"] == pytest.approx(0.25 * h / (cmax + vmax), rel=1e-12)
    assert lim["force"] == pytest.approx(0.25 * np.sqrt(h / amax), rel=1e-12)
    assert lim["LaminarViscosity"] == pytest.approx(0.125 * h * h * RHO0 / eta, rel=1e-12)
    assert dt == pytest.approx(0.8 * min(lim.values()), rel=1e-12)
    assert min(lim, key=lim.get) == "LaminarViscosity"         # η = 20 Pa s: the viscous limit binds


def test_fixed_step_above_the_limit_warns_once():
    P = periodic_box(seed=2, speed=0.1)
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, C0),
               boundaries=[Periodic(0, 0.0, N * L0), Periodic(1, 0.0, N * L0)],
               timestep=TimeStep(fixed=1e-4, max_ratio=None))         # warn only, no refusal
    with pytest.warns(TimeStepWarning, match="exceeds the computed limit") as rec:
        s.run(n_steps=3)
    assert len([w for w in rec if issubclass(w.category, TimeStepWarning)]) == 1
    assert s.dt == 1e-4


def test_bad_integrator_and_step():
    with pytest.raises(ParameterError) as exc:
        make_integrator("rk4")
    assert "integrator" in str(exc.value) and "kdk" in str(exc.value) and "euler" in str(exc.value)
    with pytest.raises(ParameterError, match="dt must be > 0"):
        TimeStep(fixed=0.0)
    with pytest.raises(ParameterError, match="safety"):
        TimeStep(safety=0.0)

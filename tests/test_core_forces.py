"""Forces (sphlab.forces): a user-written force, dropped zero forces, and each built-in term
against a direct double loop over particle pairs (paper Eqs. 9–12, Morris et al. 1997)."""
import numpy as np
import pytest

from sphlab import Particles, Solver, TaitEOS, TimeStep, box, jitter, make_kernel
from sphlab.errors import ParameterError
from sphlab.forces import ArtificialViscosity, Force, Gravity, LaminarViscosity, PressureGradient

BACKENDS = ["numpy", "auto"]          # the NumPy reference and the default (compiled when numba is present)
L0 = 1e-3
RHO0 = 1000.0


# --- a user's own force: ~20 lines -------------------------------------------------------

class LinearDrag(Force):
    """Linear drag ``dv_i/dt = −k v_i`` (k in 1/s): a free cloud decays as v0 e^(−k t)."""

    groups = ()                                   # reads no particle pairs

    def __init__(self, k: float) -> None:
        self.k = float(k)

    @property
    def active(self) -> bool:
        return self.k != 0.0

    def accelerate(self, ctx, acc):
        f = ctx.fluid
        acc[f] -= self.k * ctx.particles.v[f]

    def timestep_limit(self, ctx):
        return 0.1 / self.k                       # resolve the decay time 1/k


def drag_cloud(v0):
    P = box([0.0, 0.0], [6 * L0, 6 * L0], L0, RHO0, v=v0)
    return P


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("integrator", ["euler", "kdk", "pc"])
def test_custom_drag_force_gives_exponential_decay(integrator, backend):
    k = 50.0                                      # 1/s
    v0 = np.array([0.3, -0.2])                    # m/s
    dt = 1e-4                                     # s, k dt = 5e-3
    P = drag_cloud(v0)
    x0 = P.x.copy()
    s = Solver(P, make_kernel("cubic", 1.3 * L0, 2), [LinearDrag(k)], TaitEOS(RHO0, 2.0),
               integrator=integrator, timestep=TimeStep(fixed=dt), backend=backend)
    assert [f.name for f in s.forces] == ["LinearDrag"]
    s.derivatives()
    rho_start = s.particles.rho.copy()
    n = 400                                       # t = 0.04 s = 2 decay times
    s.run(n_steps=n)
    t = n * dt
    assert s.t == pytest.approx(t, rel=1e-12)
    a = k * dt
    # the exact discrete solutions of dv/dt = −k v for each scheme ...
    # (the leapfrog evaluates a(x_{n+1}, v_{n+1/2}) and reuses it for the next first kick, so a
    # velocity-dependent force sees v_{n+1/2}: v_{n+1/2} = (1 − a) v_{n−1/2}, v_n = (1 − a/2) v_{n−1/2})
    factor = {"euler": (1.0 - a) ** n,
              "kdk": (1.0 - 0.5 * a) ** 2 * (1.0 - a) ** (n - 1),
              "pc": (1.0 - a + 0.5 * a * a) ** n}[integrator]
    np.testing.assert_allclose(s.particles.v, np.tile(v0 * factor, (P.n, 1)), rtol=1e-10)
    # ... and the analytic one: v0 e^(−k t), x0 + v0 (1 − e^(−k t))/k (first-order error ≲ k t · k dt)
    v_exact = v0 * np.exp(-k * t)
    np.testing.assert_allclose(s.particles.v, np.tile(v_exact, (P.n, 1)), rtol=1e-2)
    disp = s.particles.x - x0
    np.testing.assert_allclose(disp, np.tile(v0 * (1 - np.exp(-k * t)) / k, (P.n, 1)), rtol=5e-3)
    # all particles move together: the (summation) density of the cloud is unchanged
    np.testing.assert_allclose(s.particles.rho, rho_start, rtol=1e-12)


def test_custom_force_time_step_limit_is_used():
    k = 50.0
    s = Solver(drag_cloud([0.3, 0.0]), make_kernel("cubic", 1.3 * L0, 2), [LinearDrag(k)], TaitEOS(RHO0, 1.0))
    s.run(n_steps=3)
    assert s.timestep.last_limits["LinearDrag"] == pytest.approx(0.1 / k)
    assert s.dt <= 0.1 / k


def test_zero_coefficient_forces_are_dropped_and_never_run():
    class Boom(LinearDrag):
        def accelerate(self, ctx, acc):
            raise AssertionError("a dropped force was evaluated")

    zero = [Gravity([0.0, 0.0]), ArtificialViscosity(alpha=0.0, beta=0.0, solids=True), LaminarViscosity(0.0),
            Boom(0.0)]
    kept = [PressureGradient(), Gravity([0.0, -9.81])]
    s = Solver(drag_cloud([0.0, 0.0]), make_kernel("gaussian", 1.3 * L0, 2), zero + kept, TaitEOS(RHO0, 10.0))
    assert s.dropped_forces == zero
    assert list(s.forces) == kept
    assert "dropped (zero)" in s.describe()
    s.run(n_steps=2)


def test_free_fall_is_exact_with_leapfrog():
    g = np.array([0.0, -9.81])
    P = box([0.0, 0.0], [3 * L0, 3 * L0], L0, RHO0)
    x0 = P.x.copy()
    s = Solver(P, make_kernel("cubic", 1.3 * L0, 2), [Gravity(g)], TaitEOS(RHO0, 2.0), integrator="kdk",
               timestep=TimeStep(fixed=1e-4))
    s.run(n_steps=100)
    t = s.t
    np.testing.assert_allclose(s.particles.x, x0 + 0.5 * g * t * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s.particles.v, np.tile(g * t, (P.n, 1)), rtol=1e-12)


def test_gravity_needs_matching_dimension():
    with pytest.raises(ParameterError, match="g must have 2 components"):
        Solver(drag_cloud([0.0, 0.0]), make_kernel("cubic", 1.3 * L0, 2), [Gravity([0.0, 0.0, -9.81])],
               TaitEOS(RHO0, 10.0))


# --- built-in terms against a direct pair loop -------------------------------------------

def disordered_fluid(seed=5):
    rng = np.random.default_rng(seed)
    x = jitter(box([0.0, 0.0], [8 * L0, 8 * L0], L0, RHO0).x, 0.2 * L0, rng)
    P = Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0, v=rng.normal(0.0, 0.5, size=x.shape))
    P.rho[:] = RHO0 * rng.uniform(0.99, 1.01, P.n)
    return P


def loop_reference(P, kernel, eos, term, alpha=0.5, beta=0.3, eps=0.01, eta=0.05):
    """Σ_j over every other particle within the support, written out literally."""
    n = P.n
    acc = np.zeros_like(P.x)
    p = eos.pressure(P.rho)
    c = eos.sound_speed(P.rho)
    h = kernel.h
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            dx = P.x[i] - P.x[j]
            r = np.linalg.norm(dx)
            if r >= kernel.support:
                continue
            gW = kernel.derivative(r) / r * dx
            vij = P.v[i] - P.v[j]
            if term == "pressure":        # Eq. 9
                acc[i] -= P.m[j] * (p[i] / P.rho[i] ** 2 + p[j] / P.rho[j] ** 2) * gW
            elif term == "av":            # Eqs. 10-12
                vr = vij @ dx
                if vr < 0:
                    mu = h * vr / (r * r + eps * h * h)
                    Pi = (-alpha * 0.5 * (c[i] + c[j]) * mu + beta * mu * mu) / (0.5 * (P.rho[i] + P.rho[j]))
                    acc[i] -= P.m[j] * Pi * gW
            elif term == "laminar":       # Morris, Fox & Zhu (1997)
                acc[i] += P.m[j] * 2 * eta / (P.rho[i] * P.rho[j]) * (dx @ gW) / (r * r + eps * h * h) * vij
    return acc


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("term", ["pressure", "av", "laminar"])
@pytest.mark.parametrize("kernel_name", ["gaussian", "wendland_c2"])
def test_builtin_force_equals_pair_loop(term, kernel_name, backend):
    P = disordered_fluid()
    kernel = make_kernel(kernel_name, 1.3 * L0, 2)
    eos = TaitEOS(RHO0, 10.0)
    force = {"pressure": PressureGradient(), "av": ArtificialViscosity(alpha=0.5, beta=0.3),
             "laminar": LaminarViscosity(eta=0.05)}[term]
    # continuity density: ρ stays as set for this one evaluation
    s = Solver(P, kernel, [force], eos, density="continuity", backend=backend)
    acc, _ = s.derivatives()
    ref = loop_reference(s.particles, kernel, eos, term)
    scale = np.max(np.abs(ref))
    assert scale > 0
    np.testing.assert_allclose(acc, ref, rtol=0, atol=1e-10 * scale)
    # pairwise antisymmetric: total force (momentum change) vanishes to round-off
    total = (s.particles.m[:, None] * acc).sum(axis=0)
    assert np.all(np.abs(total) < 1e-12 * np.sum(s.particles.m[:, None] * np.abs(acc), axis=0))


def test_pressure_pushes_a_compressed_pair_apart():
    x = np.array([[0.0, 0.0], [0.8 * L0, 0.0]])
    P = Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0)
    P.rho[:] = 1.01 * RHO0
    s = Solver(P, make_kernel("cubic", 1.3 * L0, 2), [PressureGradient()], TaitEOS(RHO0, 10.0),
               density="continuity", backend="numpy")
    acc, _ = s.derivatives()
    assert acc[0, 0] < 0 < acc[1, 0]
    assert acc[0, 0] == pytest.approx(-acc[1, 0], rel=1e-14)
    assert acc[0, 1] == 0.0 and acc[1, 1] == 0.0


@pytest.mark.parametrize("kw", [dict(alpha=-0.1), dict(beta=-1.0), dict(eps=0.0)])
def test_bad_av_coefficients(kw):
    with pytest.raises(ParameterError, match=list(kw)[0]):
        ArtificialViscosity(**kw)


def test_bad_viscosity():
    with pytest.raises(ParameterError, match="eta must be >= 0"):
        LaminarViscosity(-1e-3)


def test_solver_takes_one_force_or_boundary_as_a_list_of_one_and_refuses_what_is_neither():
    """``Solver(P, k, PressureGradient(), eos)`` raised "'PressureGradient' object is not iterable"."""
    from sphlab import Particles, Solver, TaitEOS, box, make_kernel
    from sphlab.boundaries import Periodic
    from sphlab.errors import ParameterTypeError
    from sphlab.forces import PressureGradient
    P = box([0.0, 0.0], [0.1, 0.1], 0.01, 1000.0)
    k = make_kernel("gaussian", 0.013)
    s = Solver(P, k, PressureGradient(), TaitEOS(1000.0, 10.0), boundaries=Periodic(0, 0.0, 0.1))
    assert [type(f).__name__ for f in s.forces] == ["PressureGradient"] and len(s.boundaries) == 1
    for bad in ({"forces": 3}, {"forces": [PressureGradient(), "gravity"]}, {"boundaries": 1.0}):
        kw = {"forces": [PressureGradient()], **bad}
        with pytest.raises(ParameterTypeError, match="forces|boundaries"):
            Solver(P, k, kw["forces"], TaitEOS(1000.0, 10.0), boundaries=kw.get("boundaries", ()))


@pytest.mark.parametrize("cls", ["TaitEOS", "LinearEOS"])
def test_an_eos_whose_stiffness_overflows_is_refused_naming_c0_and_rho0(cls):
    """c0 = 1e200 m/s raised a bare OverflowError from c0**2 (the scenes bound c0 and rho0; the API did not)."""
    import sphlab.eos as eos
    from sphlab.errors import ParameterError
    for rho0, c0 in ((1000.0, 1e200), (1e300, 1e10), (1e-300, 1e-200)):
        with pytest.raises(ParameterError, match=r"c0 = .* m/s, rho0 = .*physical size"):
            getattr(eos, cls)(rho0, c0)

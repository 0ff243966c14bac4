"""Mechanical (virial) pressure: the SPH pair forces return the EOS pressure, the AV's bulk viscosity, the pair force's own virial."""
import numpy as np
import pytest

from sphlab.eos import TaitEOS
from sphlab.errors import ParameterError
from sphlab.forces import ArtificialViscosity, PressureGradient
from sphlab.forces.pairwise import PairwiseForce
from sphlab.kernels import make_kernel
from sphlab.boundaries import Periodic
from sphlab.measure.virial import force_virials, mechanical_pressure
from sphlab.particles import Particles, lattice
from sphlab.scenes import get_scene
from sphlab.solver import Solver

L0, RHO0, C0 = 2.5e-5, 1000.0, 12.5


def _periodic_box(squeeze=1.0, n=24, forces=None, velocity=None):
    """A periodic square lattice of n×n particles of mass ρ0 L0² at spacing squeeze·L0 (ρ ≈ ρ0/squeeze²)."""
    a = squeeze * L0
    L = n * a
    x = lattice([0.0, 0.0], [L, L], a)
    P = Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0)
    if velocity is not None:
        P.v[:] = velocity(x - 0.5 * L)
    kernel = make_kernel("gaussian", 3 * L0, 2)
    s = Solver(P, kernel, forces or [PressureGradient()], TaitEOS(RHO0, C0, 7.0),
               boundaries=[Periodic(0, 0.0, L), Periodic(1, 0.0, L)], density="summation", backend="numpy")
    s.acc, _ = s.derivatives()
    return s


def test_pressure_gradient_virial_is_the_eos_pressure_of_a_uniform_state():
    """Σ_j V_j r|W'| = d (a kernel moment): the virial of Eq. 9 over a compressed lattice is its Tait pressure."""
    s = _periodic_box(squeeze=0.99)
    mp = mechanical_pressure(s, np.ones(s.n_fluid, bool))
    p_eos = float(np.mean(s.particles.p))
    assert p_eos > 1000.0                                           # ≈ 0.15 B: a real compression
    assert mp["p_PressureGradient"] == pytest.approx(p_eos, rel=2e-3)
    assert mp["p_kinetic"] == 0.0 and mp["p"] == pytest.approx(mp["p_PressureGradient"])


def test_artificial_viscosity_virial_is_its_bulk_pressure_under_compression():
    """v = −ε x (uniform compression): every pair approaches and Π's virial is ½ ρ α h c ε (1 − O(ε_AV h²/r²)).

    From Eq. 10 with β = 0: Π_ij = α h c ε r²/(ρ (r² + 0.01 h²)); Eq. 9's coefficient is 2p/ρ² for a
    uniform p, so by the same kernel moment (Σ_j V_j r|W'| = d) P_AV = ½ ρ² Π = ½ ρ α h c ε ⟨r²/(r² + 0.01 h²)⟩,
    the bracket 0.99-1 over the kernel's pairs (measured 0.989).
    """
    eps = 50.0                                                       # 1/s
    s = _periodic_box(forces=[PressureGradient(), ArtificialViscosity(1.0)], velocity=lambda x: -eps * x, n=40)
    # the periodic image of the linear field jumps at the box edge: keep particles well inside
    x = s.particles.x - 0.5 * 40 * L0
    inner = np.all(np.abs(x) < 10 * L0, axis=1)
    mp = mechanical_pressure(s, inner)
    expected = 0.5 * RHO0 * 1.0 * 3 * L0 * C0 * eps
    assert mp["p_ArtificialViscosity"] == pytest.approx(expected, rel=0.02)
    # expansion: no pair approaches, no AV pressure
    s2 = _periodic_box(forces=[PressureGradient(), ArtificialViscosity(1.0)], velocity=lambda x: eps * x, n=40)
    assert abs(mechanical_pressure(s2, inner)["p_ArtificialViscosity"]) < 1e-9 * expected


def test_pair_force_virial_matches_the_forces_own_record():
    """force_virials reads the last evaluation's pairs and velocities: it gives the virial PairwiseForce stored in
    its step; a fresh pair search (the path taken when the state moved since that evaluation) gives the same
    velocity-independent terms, and the same AV term once given the evaluation's velocities."""
    sc = get_scene("droplet")(side=5e-4, L0=5e-5, t_end=2e-5, damping=0.0, measure_start=1e-5)
    sc.run()
    s = sc.solver
    vir = force_virials(s)
    # the pair force's own law, summed by hand over the fluid pairs: ½ Σ_j r·F with F = −α1 u'(r) r̂
    pw = next(f for f in s.forces if isinstance(f, PairwiseForce))
    pg = s.ctx.group("ff")
    r = np.sqrt(pg.r2)
    w = np.where(r < pw.potential.range, -pw.alpha1 * pw.potential.du(r) * r, 0.0)
    stored = 0.5 * (np.bincount(pg.i, w, s.n_fluid) + np.bincount(pg.j, w, s.n_fluid))
    assert np.allclose(vir["PairwiseForce"], stored, rtol=1e-9, atol=1e-12 * np.abs(stored).max())
    assert set(vir) == {"PressureGradient", "ArtificialViscosity", "PairwiseForce"}
    s.ctx.t = s.t - 1e-9                                             # as if the state had moved on
    fresh = force_virials(s)                                         # ... at the current velocities v_{n+1}
    for name in ("PressureGradient", "PairwiseForce"):
        assert np.allclose(fresh[name], vir[name], rtol=1e-9, atol=1e-12 * np.abs(vir[name]).max()), name
    # the AV is read with the velocities its evaluation saw (kdk: v_{n+1/2}), not the end-of-step ones
    av = vir["ArtificialViscosity"]
    assert not np.allclose(fresh["ArtificialViscosity"], av, rtol=1e-3)
    v_end = s.particles.v.copy()
    s.particles.v[...] = s.ctx.velocity
    at_half = force_virials(s)["ArtificialViscosity"]
    s.particles.v[...] = v_end
    assert np.allclose(at_half, av, rtol=1e-9, atol=1e-12 * np.abs(av).max())
    assert np.array_equal(s.particles.v, v_end)                     # the measurement leaves the state alone


def test_every_fluid_pair_force_declares_its_virial_or_is_named():
    """A user's pair force with a ``pair_virial`` is summed; one without is left out with a warning naming it."""
    from sphlab.forces.base import Force

    class Spring(Force):                                            # F_ij = −k r_ij on every pair in the support
        k = 1e-3

        def accelerate(self, ctx, acc):
            pass

        def pair_virial(self, ctx, pg):
            return None, -self.k * pg.r2

    class Silent(Spring):
        def pair_virial(self, ctx, pg):
            return Force.pair_virial(self, ctx, pg)

    s = _periodic_box(n=20, forces=[PressureGradient(), Spring()])
    pg = s.ctx.group("ff")
    mp = mechanical_pressure(s, np.ones(s.n_fluid, bool))
    V = float(np.sum(s.particles.m / s.particles.rho))
    assert mp["p_Spring"] == pytest.approx(-Spring.k * float(pg.r2.sum()) / (2 * V), rel=1e-12)
    s2 = _periodic_box(n=20, forces=[PressureGradient(), Silent()])
    with pytest.warns(UserWarning, match="Silent"):
        vir = force_virials(s2)
    assert set(vir) == {"PressureGradient"}


def test_thermostat_virial_has_zero_mean():
    """The DPD thermostat's dissipative pairs' virial averages to zero in a thermostatted steady state (Groot &
    Warren 1997), against a kinetic pressure ρ u² it sustains: the reason the mechanical pressure may ignore it."""
    from sphlab.forces.thermostat import DPDThermostat
    u = 0.5
    s = _periodic_box(n=20, forces=[PressureGradient(), DPDThermostat(u, 1e5, 2 * L0, seed=3)])
    every = np.ones(s.n_fluid, bool)
    s.run(t_end=5e-5)                                                # equilibrate: κ⁻¹ = 10 µs
    p_dpd, p_kin = [], []
    for _ in range(300):
        s.step()
        mp = mechanical_pressure(s, every)
        p_dpd.append(mp["p_DPDThermostat"])
        p_kin.append(mp["p_kinetic"])
    p_dpd, p_kin = np.array(p_dpd), np.array(p_kin)
    assert np.mean(p_kin) > 0.5 * RHO0 * u ** 2                     # the box is hot (ρ u² = 250 Pa)
    assert np.std(p_dpd) > 0.05 * np.mean(p_kin)                     # the term is not trivially zero sample by sample
    from sphlab.measure.stats import block_sem
    assert abs(np.mean(p_dpd)) < max(4 * block_sem(p_dpd), 0.01 * np.mean(p_kin))


def test_mechanical_and_eos_bulk_pressures_agree_for_a_drop_at_rest():
    """Without a thermostat the two Young–Laplace readings of the calibration drop agree (docs/model.md §6e)."""
    from sphlab.studies.calibrate import DROPLET_PRESET
    eos = get_scene("droplet")(**{**DROPLET_PRESET, "pressure": "eos"}).run().measured
    mech = get_scene("droplet")(**{**DROPLET_PRESET, "pressure": "mechanical"}).run().measured
    assert mech["pressure_method"] == "mechanical" and eos["pressure_method"] == "eos"
    assert mech["p_sph"] == pytest.approx(eos["p_eos"], rel=2e-3)        # measured 680.34 vs 680.15 Pa
    assert abs(mech["p_av"]) < 0.02 * eos["pressure"]                    # the residual motion's: 4 Pa of 396
    assert mech["gamma"] == pytest.approx(eos["gamma"], rel=0.02)        # 0.2916 vs 0.2886 N/m


def test_bad_input():
    s = _periodic_box(n=20)
    with pytest.raises(ParameterError, match="mask"):
        mechanical_pressure(s, np.ones(3, bool))
    with pytest.raises(ParameterError, match="mask"):
        mechanical_pressure(s, np.zeros(s.n_fluid, bool))
    with pytest.raises(ParameterError, match="pressure"):
        get_scene("droplet")(pressure="virial")


def test_pressure_profile_of_a_drop_is_flat_in_its_bulk_and_reads_the_bulk_pressure():
    """PressureProfile over the calibration drop: below 6.5 h its volume mean is the drop's own bulk pressure, the
    bulk is flat (measured: no 1 L0 bin of its 7, each of >= 10 particles, more than 11 % off; the bound is 15 %),
    and the surface bins carry the ripple of §4."""
    from sphlab.studies.calibrate import DROPLET_PRESET
    from sphlab.measure.virial import PressureProfile
    from sphlab.scenes.droplet import Droplet

    class Profiled(Droplet):
        def observers(self, solver):
            self.profile = PressureProfile(self.p.L0, self.p.measure_start, self.p.sample_every, n_bins=40)
            return super().observers(solver) + [self.profile]

    sc = Profiled(**{**DROPLET_PRESET, "pressure": "mechanical"})
    m = sc.run().measured
    prof = sc.profile.profile()
    assert sc.profile.samples == m["n_samples"]
    depth = sc.p.bulk_depth * sc.h
    deep = (prof["depth"] > depth + L0) & (prof["n"] > 5)
    w = prof["n"][deep]
    bulk = float(np.sum(prof["p"][deep] * w) / np.sum(w))
    assert bulk == pytest.approx(m["pressure"], rel=0.03)           # the same particles, binned
    assert deep.sum() >= 5 and np.all(np.abs(prof["p"][deep] - bulk) < 0.15 * bulk)   # flat within 15 % a bin
    surface = prof["depth"] < 4 * L0
    assert np.max(np.abs(prof["p"][surface])) > 5 * bulk            # the summation-density skin
    with pytest.raises(ParameterError, match="samples"):
        PressureProfile(L0, t_start=1.0).profile()
    with pytest.raises(ParameterError, match="velocities"):
        force_virials(sc.solver, velocities="midpoint")

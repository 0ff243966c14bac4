"""The DPD thermostat: equipartition, momentum conservation, input checks."""
import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.forces.thermostat import DPDThermostat
from sphlab.scenes import get_scene

Kolmogorov = get_scene("kolmogorov")


def test_thermostat_holds_the_liquid_at_its_temperature_and_conserves_momentum():
    """SPH liquid without AV (conservative forces only): the velocity variance per component reaches u²."""
    sc = Kolmogorov(stress=0.0, alpha1=0.0, av_alpha=0.0, thermal_speed=0.5, n=24, t_end=1e-3, measure_start=5e-4)
    sc.run()
    P = sc.solver.particles
    v = P.v[:sc.solver.n_fluid]
    # the variance per component, u^2 = 0.25 m^2/s^2: measured 0.269 (+7.7 %; the sampling error over the
    # 1152 components of one snapshot is sqrt(2/1152) = 4 %)
    assert np.mean(v ** 2) == pytest.approx(0.25, rel=0.12)
    # central pair forces: the total momentum stays at its start value (zero) to round-off
    assert np.abs((P.m[:sc.solver.n_fluid, None] * v).sum(axis=0)).max() < 1e-10 * P.m[0] * v.shape[0]


def test_thermostat_is_inactive_at_zero_speed_and_checks_input():
    assert not DPDThermostat(0.0, 1e5, 5e-5).active
    with pytest.raises(ParameterError, match="rate"):
        DPDThermostat(0.5, 0.0, 5e-5)
    with pytest.raises(ParameterError, match="cutoff"):
        DPDThermostat(0.5, 1e5, -1.0)
    with pytest.raises(ParameterError, match="speed"):
        DPDThermostat(-0.5, 1e5, 5e-5)
    with pytest.raises(ParameterError, match="thermal_speed"):
        Kolmogorov(thermal_speed=-1.0)


def test_thermostat_melts_the_pair_force_solid():
    """At 30 Pa the standard liquid is an elastic solid; at a thermal speed of 1 m/s it flows (docs/model.md §6d).

    The hot box's mode is noisy: a 3.8 ms window resolves it (U − 2 standard errors above the threshold) at
    the default seed and at seeds 2, 3, 4 (U = 0.028 ± 0.004 … 0.045 ± 0.003 m/s; `sphlab run kolmogorov --set
    thermal_speed=1 --set stress=30 --set n=24 --set t_end=5e-3 --set measure_start=1.2e-3 --set seed=S --json`);
    a 2.3 ms window (`--set t_end=3.5e-3`) did not at the default seed (0.027 ± 0.009).
    """
    from sphlab.studies.rheology import is_flowing
    box = dict(stress=30.0, n=24, t_end=5e-3, measure_start=1.2e-3)
    cold = Kolmogorov(**box).run().measured
    hot = Kolmogorov(thermal_speed=1.0, **box).run().measured
    assert not is_flowing(cold) and is_flowing(hot)


def test_bulk_pressure_has_the_kinetic_term():
    """P_kin = Σ m |v − v̄|² / (d V) over the bulk particles: the thermal pressure of a drop under a thermostat."""
    from types import SimpleNamespace

    from sphlab.eos import TaitEOS
    from sphlab.particles import Particles, lattice
    from sphlab.scenes.droplet import bulk_pressure
    rng = np.random.default_rng(5)
    L0 = 2.5e-5
    x = lattice([-20 * L0, -20 * L0], [20 * L0, 20 * L0], L0)
    P = Particles.create(x, mass=1000.0 * L0 ** 2, rho0=1000.0)
    P.v[:] = 0.3 * rng.standard_normal(P.v.shape) + [0.1, -0.2]
    solver = SimpleNamespace(particles=P, n_fluid=P.n, ctx=None, forces=[], eos=TaitEOS(1000.0, 12.5))
    out = bulk_pressure(solver, [0.0, 0.0], 20 * L0, 10 * L0)
    m = np.linalg.norm(x, axis=1) < 10 * L0
    dv = P.v[m] - P.v[m].mean(axis=0)
    assert out["p_kinetic"] == pytest.approx(np.sum(P.m[m] * np.sum(dv * dv, axis=1)) / (2 * m.sum() * L0 ** 2))
    assert out["p_kinetic"] == pytest.approx(1000.0 * 0.3 ** 2, rel=0.25)
    assert out["p"] == pytest.approx(out["p_eos"] + out["p_kinetic"])


def test_capillary_thermostat_option_and_its_relaxed_start_key():
    from sphlab.kernels import make_kernel
    cls = get_scene("capillary")
    cold, hot = cls(preset="tiny"), cls(preset="tiny", thermal_speed=0.7)
    k = make_kernel("gaussian", hot.p.h_factor * hot.p.L0, 2)
    assert not any(isinstance(f, DPDThermostat) for f in cold.forces(k))
    assert any(isinstance(f, DPDThermostat) for f in hot.forces(k, relax=True))
    # the thermostat relaxes its own start; its rate and range do not key a cold start
    assert cold.state_key() != hot.state_key()
    assert cold.state_key() == cls(preset="tiny", thermostat_rate=5e4).state_key()


@pytest.mark.slow
def test_thermal_model_flows_at_5_pa_within_the_rheometers_resolution():
    """The shipped thermal model (0.5 m/s) flows at 5 Pa, resolved (U − 2 standard errors above the threshold)
    in the 40 L0 box over a 10 ms window; its apparent viscosity is 0.12–0.17 Pa s at seeds 1 and 2
    (docs/model.md §6d); this is seed 3 (at 2.5 Pa seed 3 is unresolved). ≈ 3.5 min."""
    from sphlab.studies.rheology import flow_state
    m = Kolmogorov(wetting_model="thermal", stress=5.0, seed=3, t_end=12e-3, measure_start=2e-3).run().measured
    assert flow_state(m) == "flowing", (m["U"], m["U_err"], m["shear_rate"])
    assert 0.08 < m["eta_apparent"] < 0.25


def test_pair_noise_is_standard_normal_symmetric_and_independent_across_keys():
    """ξ_ij of the counter-based generator: mean 0 and variance 1 within four standard errors of 200 000 pairs,
    a Kolmogorov–Smirnov distance under its 0.1 % critical value, the same for (i, j) and (j, i), uncorrelated
    between neighbouring pairs and between two evaluations' keys."""
    from scipy import stats

    from sphlab.forces.thermostat import pair_normal
    n = 200_000
    a = np.arange(n, dtype=float)
    b = np.roll(a, 7)
    x = pair_normal(a, b, 12345.0)
    assert abs(x.mean()) < 4 / np.sqrt(n)
    assert abs(x.var() - 1.0) < 4 * np.sqrt(2.0 / n)
    assert stats.kstest(x, "norm").statistic < 1.95 / np.sqrt(n)
    assert np.array_equal(pair_normal(b, a, 12345.0), x)
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 4 / np.sqrt(n)
    assert abs(np.corrcoef(x, pair_normal(a, b, 12346.0))[0, 1]) < 4 / np.sqrt(n)


def test_thermostat_draws_one_key_per_evaluation_and_none_at_the_first():
    """No random part and no draw at the first evaluation (no Δt yet); an evaluation repeated at the same time
    draws the same ξ; the scale is √(2κ) u/√Δt with Δt the time since the previous evaluation; the next
    evaluation, the next key of the seed's generator."""
    from types import SimpleNamespace
    f = DPDThermostat(0.5, 1e5, 5e-5, seed=3)
    f.prepare(SimpleNamespace(t=0.0))
    assert f.noise == 0.0
    assert f.rng.integers(0, 2 ** 53) == np.random.default_rng(3).integers(0, 2 ** 53)   # nothing drawn yet
    f.rng = np.random.default_rng(3)
    f.prepare(SimpleNamespace(t=2e-7))
    key, noise = f.key, f.noise
    assert noise == pytest.approx(np.sqrt(2e5) * 0.5 / np.sqrt(2e-7))
    f.prepare(SimpleNamespace(t=2e-7))
    assert (f.key, f.noise) == (key, noise)
    f.prepare(SimpleNamespace(t=3e-7))
    assert f.key != key and f.noise == pytest.approx(np.sqrt(2e5) * 0.5 / np.sqrt(1e-7))
    g = np.random.default_rng(3)
    assert [key, f.key] == [float(g.integers(0, 2 ** 53)) for _ in range(2)]
    with pytest.raises(ParameterError, match="seed"):
        DPDThermostat(0.5, 1e5, 5e-5, seed=-1)

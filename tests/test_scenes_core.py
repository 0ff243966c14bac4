"""Validation scenes of the core solver against analytic solutions and experiment:
hydrostatic column, start-up Poiseuille flow (series solution), dam break (Martin & Moyce 1952)."""
import math

import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.scenes import get_scene
from sphlab.scenes.dambreak import DamBreak, load_surge_data
from sphlab.scenes.hydrostatic import Hydrostatic
from sphlab.scenes.poiseuille import Poiseuille, poiseuille_velocity


# --- hydrostatic column: p = ρ g (H − y) within 3 % of ρ g H in the bulk ---------------------

def test_hydrostatic_column_stays_in_balance():
    # 20 × 20 fluid particles (L0 = 2 cm), 0.5 s ≈ 9 acoustic periods 4H/c0
    res = Hydrostatic(L0=0.02, width=0.4, height=0.4, t_end=0.5).run()
    m = res.measured
    assert m["bulk_particles"] >= 100
    assert m["pressure_error_max"] < 0.03
    assert abs(m["surface_height"] - 0.4) < 0.02 * 0.4
    assert m["max_speed"] < 0.01 * math.sqrt(9.81 * 0.4)


def test_hydrostatic_column_settles_from_uniform_density():
    """Released from ρ = ρ0 everywhere (p = 0), the column compresses, rings and — with enough
    artificial viscosity (α = 1) to damp its acoustic modes — settles to hydrostatics."""
    sc = Hydrostatic(L0=0.02, width=0.4, height=0.4, av_alpha=1.0, t_end=1.0)
    s = sc.build()
    nf = s.n_fluid
    P = s.particles
    P.rho[:nf] = sc.p.rho0                     # uniform start: override the hydrostatic initial state
    P.m[:nf] = sc.p.rho0 * sc.p.L0 ** 2
    P.p[:nf] = 0.0
    start = sc.measure(s)
    assert start["pressure_error_max"] > 0.5   # far from balance at t = 0
    s.run(t_end=sc.p.t_end)
    m = sc.measure(s)
    assert m["bulk_particles"] >= 100
    assert m["pressure_error_max"] < 0.03
    # the column is shorter by its mean elastic strain p̄/(ρ0 c0²) = g H/(2 c0²) (1e-3 m here)
    H_expected = 0.4 * (1.0 - 9.81 * 0.4 / (2.0 * sc.c0 ** 2))
    assert abs(m["surface_height"] - H_expected) < 0.01 * sc.p.L0


# --- Poiseuille: L2 error of v_x(y) < 5 % of v_max, ≥ 20 particles across ------------------

def test_poiseuille_series_solution():
    L, nu, F = 1e-3, 1e-6, 2e-4
    y = np.linspace(0.0, L, 101)
    vmax = F * L * L / (8 * nu)
    np.testing.assert_allclose(poiseuille_velocity(y, 0.0, L, nu, F), 0.0, atol=2e-4 * vmax)  # at rest at t = 0
    steady = poiseuille_velocity(y, math.inf, L, nu, F)
    assert steady.max() == pytest.approx(vmax, rel=1e-12)
    np.testing.assert_allclose(poiseuille_velocity(y, 5.0, L, nu, F), steady, atol=1e-12 * vmax)
    # the slowest mode decays as exp(−π² ν t / L²)
    mid = poiseuille_velocity(np.array([L / 2]), 0.5, L, nu, F)[0]
    assert vmax - mid == pytest.approx(4 * F * L * L / (nu * math.pi ** 3) * math.exp(-math.pi ** 2 * 0.5),
                                       rel=1e-3)


def test_poiseuille_steady_profile():
    sc = Poiseuille()                          # Morris et al. (1997) parameters, 25 particles across
    assert sc.p.n_across >= 20
    assert sc.v_max == pytest.approx(2.5e-5)
    res = sc.run()                             # t = 1 s = L²/ν: transient left ≈ 5e-5 v_max
    m = res.measured
    assert m["l2_error_rel_vmax"] < 0.05
    # centre-line velocity; Morris' ε = 0.01 regularisation alone lowers ν_eff by ≈ 1 %
    assert abs(m["v_max_ratio"] - 1.0) < 0.02
    assert m["max_uy_rel_vmax"] < 1e-3         # the flow stays parallel to the plates
    assert m["density_error_max"] < 1e-3


def test_poiseuille_transient_profile():
    """At t = 0.1 s the profile is still far from the parabola; it must follow the series."""
    sc = Poiseuille(t_end=0.1)
    res = sc.run()
    m = res.measured
    assert m["v_max_expected"] < 0.7 * sc.v_max
    assert m["l2_error_rel_vmax"] < 0.05
    assert abs(m["v_max_ratio"] - 1.0) < 0.02


def test_poiseuille_rejects_a_too_short_periodic_channel():
    with pytest.raises(ParameterError, match="n_along"):
        Poiseuille(n_along=4)


# --- dam break: surge front vs Martin & Moyce (1952), within 10 % for T ≤ 2.5 ------------------

def test_surge_data_shipped_with_the_package():
    T, Z = load_surge_data("martin_moyce_1952")
    assert T[0] == pytest.approx(0.832) and Z[0] == pytest.approx(1.217)
    assert np.all(np.diff(T) > 0) and np.all(np.diff(Z) > 0)
    Tk, Zk = load_surge_data("koshizuka_oka_1996")
    assert Tk[0] == 0.0 and Zk[0] == 1.0


def test_dambreak_surge_front_matches_martin_moyce():
    # coarse: 15 particles across the column width a (15 × 30 fluid particles)
    sc = DamBreak(n_a=15)
    res = sc.run()
    m = res.measured
    T, Z = np.array(m["T"]), np.array(m["Z"])
    assert T[0] == 0.0 and Z[0] == pytest.approx(1.0)
    assert T[-1] >= 2.5
    assert np.all(np.diff(Z) >= -0.5 / 15)       # the front only advances (to one particle's jitter)
    assert len(m["mm_T"]) == 3                   # Martin & Moyce points with T ≤ 2.5
    assert m["front_max_rel_error"] < 0.10
    # the Ritter (shallow-water, frictionless) front speed dZ/dT = 2 bounds the early surge
    assert np.interp(2.5, T, Z) < 1.0 + 2.0 * 2.5


def test_dambreak_rejects_t_end_before_the_comparison_window():
    with pytest.raises(ParameterError, match="t_end"):
        DamBreak(t_end=0.05)


@pytest.mark.parametrize("name", ["hydrostatic", "poiseuille", "dambreak"])
def test_core_scenes_are_registered(name):
    cls = get_scene(name)
    assert cls.name == name
    assert "t_end" in cls.param_table()


# --- longer runs (opt-in) ------------------------------------------------------------------

@pytest.mark.slow
def test_hydrostatic_default_resolution():
    m = Hydrostatic().run().measured          # L0 = 1 cm, 20 × 40 fluid particles
    assert m["pressure_error_max"] < 0.03


@pytest.mark.slow
def test_poiseuille_finer_resolution():
    m = Poiseuille(n_across=41).run().measured
    assert m["l2_error_rel_vmax"] < 0.05


def test_set_assignments_are_typed_and_reserved_ones_name_their_option(load_benchmark):
    cls = get_scene("capillary")
    assert cls.parse_assignments(["ramp=5e-4", "seed=2"]) == {"ramp": 5e-4, "seed": 2}
    with pytest.raises(ParameterError, match="no parameter 'sped'"):
        cls.parse_assignments(["sped=1"])
    with pytest.raises(ParameterError, match=r"--set speed: .*use --speeds"):
        cls.parse_assignments(["ramp=5e-4", "speed=0.3"], reserved={"speed": "--speeds"})
    mod = load_benchmark("meniscus_shape")
    with pytest.raises(ParameterError, match="use --eta-star"):
        mod.main(["--speeds", "0.02", "--set", "eta_star=0.001"])


def test_one_name_and_one_unit_per_quantity_across_scenes():
    """A parameter name means one quantity in every scene: the same SI unit everywhere, and no scene keeps a
    renamed one (the artificial-viscosity coefficient is ``av_alpha`` in all of them)."""
    from sphlab.scenes import REGISTRY
    from sphlab.scenes.base import RENAMED
    get_scene("hydrostatic")                     # imports every scene module
    units: dict[str, set] = {}
    for cls in REGISTRY.values():
        for name, prm in cls.param_table().items():
            assert name not in RENAMED, (cls.name, name)
            units.setdefault(name, set()).add(prm.unit)
    assert {n: u for n, u in units.items() if len(u) > 1} == {}
    assert all("av_alpha" in cls.param_table() for cls in REGISTRY.values())


def test_a_renamed_parameter_still_works_under_its_old_name():
    cls = get_scene("hydrostatic")
    with pytest.warns(FutureWarning, match="'alpha' is renamed 'av_alpha'"):
        assert cls(alpha=0.3).p.av_alpha == 0.3
    with pytest.warns(FutureWarning):
        assert cls.parse_assignments(["alpha=0.4"]) == {"av_alpha": 0.4}
    with pytest.warns(FutureWarning, match="'alpha_av' is renamed"):
        assert get_scene("capillary")(alpha_av=0.5).p.av_alpha == 0.5
    with pytest.warns(FutureWarning, match="'relax_damping' is renamed 'damping'"):
        assert get_scene("capillary")(relax_damping=1e4).p.damping == 1e4
    with pytest.raises(ParameterError, match="old and new name"), pytest.warns(FutureWarning):
        cls(alpha=0.3, av_alpha=0.2)
    with pytest.raises(ParameterError, match="given twice"), pytest.warns(FutureWarning):
        cls.parse_assignments(["av_alpha=0.2", "alpha=0.3"])


SMALL = {"capillary": ["preset=tiny", "relax_time=0", "start=relaxed", "cache=none"], "droplet": ["L0=1e-4"],
         "sessile": ["L0=1e-4", "area=0.6e-6"], "kolmogorov": ["n=20"], "dambreak": ["n_a=8"]}


@pytest.mark.parametrize("name", ["capillary", "dambreak", "droplet", "hydrostatic", "kolmogorov", "poiseuille",
                                  "sessile", "sessile3d"])
def test_every_scene_takes_the_shared_av_alpha_from_set_into_its_solver(name):
    solver = get_scene(name).from_strings(SMALL.get(name, []) + ["av_alpha=0.5"]).build()
    assert "ArtificialViscosity(alpha=0.5," in solver.describe()

"""The pairwise cohesion/adhesion force (paper Eqs. 13–15)."""

import numpy as np
import pytest

from sphlab import Particles, Solver, TaitEOS, TimeStep, make_kernel
from sphlab.errors import ParameterError
from sphlab.forces import PairwiseForce
from sphlab.forces.pairwise import PairPotential
from sphlab.particles import SOLID

L0 = 2.5e-5
H = 3 * L0
A1 = 5.42e-4


def _force(alpha2=0.0, **kw):
    args = dict(C=2.8 * 0.012, D=0.012, h1=0.3 * H, h2=0.5 * H, h=H)
    args.update(kw)
    return PairwiseForce(A1, alpha2, **args)


def _solver(x, kind, forces, v=None, backend="numpy"):
    P = Particles.create(np.asarray(x, float), mass=1000.0 * L0 ** 2, rho0=1000.0, kind=kind, v=v,
                         normal=np.tile([0.0, 1.0], (len(x), 1)))
    return Solver(P, make_kernel("gaussian", H, 2), forces, TaitEOS(1000.0, 10.0), checks=None,
                  timestep=TimeStep(fixed=1e-8), backend=backend)


def test_potential_derivatives_match_finite_differences():
    pot = PairPotential(0.0336, 0.012, 0.3 * H, 0.5 * H)
    r = np.linspace(0.05, 2.95, 59) * L0
    e = 1e-4 * L0
    fd1 = (pot.u(r + e) - pot.u(r - e)) / (2 * e)
    fd2 = (pot.u(r + e) - 2 * pot.u(r) + pot.u(r - e)) / e ** 2
    assert np.allclose(pot.du(r), fd1, rtol=1e-5, atol=1e-9 * abs(fd1).max())
    assert np.allclose(pot.d2u(r), fd2, rtol=1e-3, atol=1e-4 * abs(fd2).max())
    assert pot.u(3.0 * L0) == 0.0 and pot.range == pytest.approx(3.0 * L0)


def test_shape_is_repulsive_then_attractive_with_zero_lattice_virial():
    pot = PairPotential(2.8, 1.0, 0.3 * H, 0.5 * H)
    r0 = pot.zero_force_distance()
    assert 1.2 * L0 < r0 < 1.5 * L0
    assert -pot.du(0.5 * r0) > 0 and -pot.du(1.5 * r0) < 0
    # C/D = 2.8 (exact zero: 2.85) makes the square lattice at L0 nearly free of pair stress
    full = PairPotential(0.0, 1.0, 0.3 * H, 0.5 * H).lattice_virial(L0)
    assert abs(pot.lattice_virial(L0)) < 0.02 * abs(full)


def test_pair_force_is_minus_gradient_and_obeys_newton3():
    f = _force()
    for d in (0.8, 1.2, 2.0):
        s = _solver([[0, 0], [d * L0, 0]], 0, [f])
        acc, _ = s.derivatives()
        m = 1000.0 * L0 ** 2
        expect = -A1 * f.potential.du(d * L0) / m       # on particle 0 along -x (x_0 - x_1 = -d L0)
        assert acc[0, 0] == pytest.approx(-expect, rel=1e-12)
        assert acc[1, 0] == pytest.approx(expect, rel=1e-12)
        assert np.allclose(acc[:, 1], 0.0)


def test_virial_follows_from_the_pair_function_per_particle():
    """force_virials: half of each pair's r_ij·F_ij on each of its two particles, F_ij = −α1 u'(r) r̂ by hand."""
    from sphlab.measure.virial import force_virials
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 6 * L0, size=(40, 2))
    f = _force()
    s = _solver(x, 0, [f])
    s.derivatives()
    vir = force_virials(s)["PairwiseForce"]
    pg = s.ctx.group("ff")
    r = np.sqrt(pg.r2)
    rf = np.where(r < f.potential.range, -f.alpha1 * f.potential.du(r) * r, 0.0)      # r_ij·F_ij
    n = s.n_fluid
    expect = 0.5 * (np.bincount(pg.i, rf, n) + np.bincount(pg.j, rf, n))
    np.testing.assert_allclose(vir, expect, rtol=1e-10, atol=1e-30 + 1e-12 * np.abs(expect).max())
    assert vir.sum() == pytest.approx(rf.sum(), rel=1e-10)


def test_energy_is_conserved_for_an_oscillating_pair():
    f = _force()
    s = _solver([[0, 0], [1.0 * L0, 0]], 0, [f], backend="numpy")
    m = 1000.0 * L0 ** 2

    def energy():
        P = s.particles
        r = np.linalg.norm(P.x[0] - P.x[1])
        return 0.5 * m * np.sum(P.v ** 2) + A1 * float(f.potential.u(r))

    e0 = energy()
    s.timestep = TimeStep(fixed=2e-8)
    s.run(n_steps=400)
    assert abs(energy() - e0) < 1e-4 * abs(A1 * f.potential.u(L0))
    assert np.linalg.norm(s.particles.v) > 0  # it did move


def test_solids_feel_nothing_and_alpha2_sets_adhesion():
    f = _force(alpha2=2 * A1)
    s = _solver([[0, 1.6 * L0], [0, 0]], [0, SOLID], [f])
    acc, _ = s.derivatives()
    m = 1000.0 * L0 ** 2
    assert acc[1] == pytest.approx([0, 0])
    assert acc[0, 1] == pytest.approx(-2 * A1 * f.potential.du(1.6 * L0) / m, rel=1e-12)
    assert acc[0, 1] < 0                                    # attracted to the wall


def test_groups_and_cutoff():
    assert _force().groups == ("ff",)
    f = _force(alpha2=A1)
    assert f.groups == ("ff", "fs")
    assert f.cutoff(make_kernel("gaussian", H, 2)) == pytest.approx(2 * 0.5 * H)
    # the solver searches fluid-solid pairs only to the force's radius
    s = _solver([[0, L0], [0, 0]], [0, SOLID], [f])
    assert s.neighbours.cutoffs["fs"] == pytest.approx(H)
    assert s.neighbours.cutoffs["ff"] == pytest.approx(3 * H)   # density: kernel support


def test_timestep_limit_scales_with_stiffness():
    s = _solver([[0, 0], [L0, 0]], 0, [_force()])
    s.derivatives()
    lim1 = s.forces[0].timestep_limit(s.ctx)
    f4 = PairwiseForce(4 * A1, 0.0, C=2.8 * 0.012, D=0.012, h1=0.3 * H, h2=0.5 * H, h=H)
    s4 = _solver([[0, 0], [L0, 0]], 0, [f4])
    s4.derivatives()
    assert f4.timestep_limit(s4.ctx) == pytest.approx(lim1 / 2, rel=1e-12)
    assert 5e-7 < lim1 < 5e-6


@pytest.mark.parametrize("kw, name", [
    (dict(alpha1=-1e-4), "alpha1"), (dict(alpha2=-1e-4), "alpha2"),
    (dict(h1=0.6 * H), "h1"), (dict(h2=0.51 * H), "h2"), (dict(C=-1.0), "C"), (dict(D=-1.0), "D"),
    (dict(h1=0.0), "h1")])
def test_bad_input_names_the_parameter(kw, name):
    args = dict(alpha1=A1, alpha2=0.0, C=0.03, D=0.01, h1=0.3 * H, h2=0.5 * H, h=H)
    args.update(kw)
    with pytest.raises(ParameterError, match=name):
        PairwiseForce(**args)


def test_h_checked_against_the_solver_kernel():
    f = PairwiseForce(A1, 0.0, C=0.03, D=0.01, h1=0.3 * H, h2=0.5 * H)   # no h given
    with pytest.raises(ParameterError, match=r"h1 .*0.5 h"):
        P = Particles.create(np.array([[0, 0], [L0, 0.0]]), mass=0.000625, rho0=1000.0)
        Solver(P, make_kernel("gaussian", 0.5 * H, 2), [f], TaitEOS(1000.0, 10.0))


def test_zero_strength_is_inactive():
    assert not PairwiseForce(0.0, 0.0, C=0.03, D=0.01, h1=0.3 * H, h2=0.5 * H, h=H).active


def test_repulsive_core_is_largest_at_contact_and_obeys_newton3():
    from sphlab.forces import RepulsiveCore
    s_core, rc = 0.1, 1.3 * L0
    m = 1000.0 * L0 ** 2
    forces = {}
    for d in (0.1, 0.35, 0.8, 1.29, 1.31):
        s = _solver([[0, 0], [d * L0, 0]], 0, [RepulsiveCore(s_core, rc)])
        acc, _ = s.derivatives()
        expect = s_core * max(0.0, 1.0 - d * L0 / rc) ** 2 / m    # pushes particle 0 along -x
        assert acc[0, 0] == pytest.approx(-expect, rel=1e-12, abs=1e-300)
        assert acc[1, 0] == pytest.approx(expect, rel=1e-12, abs=1e-300)
        forces[d] = expect
    # Eq. 13's force falls to zero at contact; the core's does not: it is largest there
    assert forces[0.1] > forces[0.35] > forces[0.8] > forces[1.29] > 0.0 == forces[1.31]
    assert -_force().potential.du(0.1 * L0) < -_force().potential.du(0.8 * L0)


def test_repulsive_core_timestep_limit_and_input():
    from sphlab.forces import RepulsiveCore
    lim = {}
    for s_core in (0.1, 0.4):
        s = _solver([[0, 0], [L0, 0]], 0, [RepulsiveCore(s_core, 1.3 * L0)])
        s.derivatives()
        lim[s_core] = s.forces[0].timestep_limit(s.ctx)
    assert lim[0.4] == pytest.approx(lim[0.1] / 2, rel=1e-12)      # sqrt(m / (n 2 s / r_c))
    assert 1e-8 < lim[0.1] < 1e-5
    assert not RepulsiveCore(0.0, L0).active
    for kw, name in ((dict(s=-1.0, r_core=L0), "s"), (dict(s=0.1, r_core=0.0), "r_core")):
        with pytest.raises(ParameterError, match=name):
            RepulsiveCore(**kw)


def test_scenes_add_the_core_only_when_asked():
    from sphlab.forces import RepulsiveCore
    from sphlab.scenes import get_scene
    for name in ("droplet", "kolmogorov", "sessile"):
        cls = get_scene(name)
        assert not any(isinstance(f, RepulsiveCore) for f in cls().build().forces), name
        cores = [f for f in cls(pair_core=0.1, pair_core_range=1.2).build().forces if isinstance(f, RepulsiveCore)]
        assert len(cores) == 1 and cores[0].s == 0.1, name
        assert cores[0].r_core == pytest.approx(1.2 * cls().p.L0, rel=1e-12), name


# --- the quartic profile (Whebell et al. 2025) ------------------------------------------------------------------

def test_quartic_potential_is_whebells_profile_with_consistent_derivatives():
    from sphlab.forces.pairwise import QuarticPotential, quartic_profile
    Hq = 9 * L0
    pot = QuarticPotential(6e-4, Hq, 0.275 * Hq)
    q = np.linspace(0.0, 1.0, 101)
    k = pot.k
    assert np.allclose(quartic_profile(q, k), 1 - (k + 3) * q ** 2 + (2 * k + 2) * q ** 3 - k * q ** 4, atol=1e-12)
    # the authors' liquid-liquid profile, printed with rounded coefficients: 1 − 23.5q² + 43q³ − 20.5q⁴ (q0 = 0.275)
    assert np.allclose(quartic_profile(q, k), 1 - 23.5 * q ** 2 + 43 * q ** 3 - 20.5 * q ** 4, atol=5e-3)
    assert quartic_profile(0.0, pot.k) == 1.0 and quartic_profile(1.0, pot.k) == 0.0
    assert pot.zero_force_distance() == pytest.approx(0.275 * Hq, rel=1e-4)
    r = np.linspace(0.05, 8.95, 90) * L0
    e = 1e-4 * L0
    fd1 = (pot.u(r + e) - pot.u(r - e)) / (2 * e)
    fd2 = (pot.du(r + e) - pot.du(r - e)) / (2 * e)
    assert np.allclose(pot.du(r), fd1, rtol=1e-6, atol=1e-9 * abs(fd1).max())
    assert np.allclose(pot.d2u(r), fd2, rtol=1e-5, atol=1e-7 * abs(fd2).max())
    assert pot.u(Hq) == pytest.approx(0.0, abs=1e-18) and pot.du(1.01 * Hq) == 0.0
    assert -pot.du(0.0) == pytest.approx(6e-4 / Hq, rel=1e-12)          # finite repulsion at contact


def test_quartic_pair_force_is_minus_gradient_with_alpha2_over_solids():
    from sphlab.forces import QuarticPairForce
    Hq = 3 * H
    f = QuarticPairForce(A1, 2 * A1, D=6e-4, H=Hq, r0=0.275 * Hq)
    m = 1000.0 * L0 ** 2
    for d in (0.5, 2.0, 5.0):
        s = _solver([[0, 0], [d * L0, 0]], 0, [f])
        acc, _ = s.derivatives()
        expect = -A1 * f.potential.du(d * L0) / m
        assert acc[0, 0] == pytest.approx(-expect, rel=1e-12) and acc[1, 0] == pytest.approx(expect, rel=1e-12)
    # a solid below a liquid particle: α2, and the solid is not moved
    s = _solver([[0, 2.0 * L0], [0, 0]], [0, SOLID], [f])
    acc, _ = s.derivatives()
    assert acc[0, 1] == pytest.approx(-2 * A1 * f.potential.du(2.0 * L0) / m, rel=1e-12)
    assert f.cutoff(None) == Hq and f.timestep_limit(None) > 0


@pytest.mark.parametrize("kw, name", [(dict(D=-1.0, H=1e-4, r0=5e-5), "D"), (dict(D=1.0, H=0.0, r0=5e-5), "H"),
                                      (dict(D=1.0, H=1e-4, r0=1e-4), "r0")])
def test_quartic_pair_force_refuses_bad_input_by_name(kw, name):
    from sphlab.forces import QuarticPairForce
    with pytest.raises(ParameterError, match=name):
        QuarticPairForce(A1, 0.0, **kw)

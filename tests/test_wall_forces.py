"""Monaghan–Kajtar wall repulsion and the interfacial viscous force (paper Eqs. 16–19)."""
import numpy as np
import pytest

from sphlab import Particles, Solver, TaitEOS, TimeStep, make_kernel, wall_layers
from sphlab.errors import ParameterError
from sphlab.forces import InterfacialViscosity, WallRepulsion, eta_star_to_slip, slip_to_eta_star
from sphlab.forces.wall_repulsion import mk_wendland
from sphlab.particles import FLUID, lattice

L0 = 2.5e-5
H = 3 * L0
RHO0 = 1000.0
M0 = RHO0 * L0 ** 2


def _scene(fluid_x, forces, wall_spacing=L0, fluid_v=None, wall_v=None, layers=4, width=20 * L0):
    fl = Particles.create(np.asarray(fluid_x, float), mass=M0, rho0=RHO0, kind=FLUID, v=fluid_v,
                          normal=np.zeros((len(fluid_x), 2)))
    w = wall_layers([-width, -layers * wall_spacing], [width, 0.0], wall_spacing, [0, 1], layers, RHO0)
    if wall_v is not None:
        w.v[:] = wall_v
    P = Particles.concatenate([fl, w])
    return Solver(P, make_kernel("gaussian", H, 2), forces, TaitEOS(RHO0, 10.0), checks=None,
                  timestep=TimeStep(fixed=1e-8), backend="numpy")


# --- Monaghan & Kajtar ---------------------------------------------------------------------------

def test_mk_formula_single_pair():
    K, hmk, beta = 1.0, L0, 1.0
    f = WallRepulsion(K, hmk, beta)
    fl = Particles.create(np.array([[0.0, 0.8 * L0]]), mass=M0, rho0=RHO0)
    so = Particles.create(np.array([[0.0, 0.0]]), mass=M0 / 4, rho0=RHO0, kind=1, normal=[[0.0, 1.0]])
    s = Solver(Particles.concatenate([fl, so]), make_kernel("gaussian", H, 2), [f], TaitEOS(RHO0, 10.0),
               checks=None, backend="numpy")
    acc, _ = s.derivatives()
    q = 0.8
    W = (1 + 2.5 * q + 2 * q * q) * (2 - q) ** 5
    expect = K / beta * W / (0.8 * L0) ** 2 * (2 * (M0 / 4) / (M0 + M0 / 4)) * (0.8 * L0)
    assert acc[0, 1] == pytest.approx(expect, rel=1e-12)
    assert acc[0, 0] == 0.0 and np.all(acc[1] == 0.0)          # solids are not moved
    assert mk_wendland(0.0) == 32.0 and mk_wendland(2.0) == 0.0 and mk_wendland(2.5) == 0.0


def test_mk_range_and_activity():
    f = WallRepulsion.for_sound_speed(10.0, L0)
    assert f.K == pytest.approx(1.0) and f.groups == ("fs",)
    assert f.cutoff(None) == pytest.approx(2 * L0)
    assert not WallRepulsion(0.0, L0).active
    s = _scene([[0.0, 3.0 * L0]], [f])                          # 3.5 L0 above the first row: out of range
    acc, _ = s.derivatives()
    assert np.all(acc == 0.0)
    # the cutoff's edge: 1.9 L0 above the first row (y = -L0/2) is in range, 2.1 L0 out of it (a 3 L0 cutoff
    # would push both)
    s = _scene([[0.0, 1.4 * L0], [10.0 * L0, 1.6 * L0]], [f])
    first = s.particles.x[s.n_fluid:, 1].max()
    assert first == pytest.approx(-0.5 * L0)
    gap = np.min(np.linalg.norm(s.particles.x[s.n_fluid:, None] - s.particles.x[None, :2], axis=2), axis=0)
    assert gap[0] < 2 * L0 < gap[1]
    acc, _ = s.derivatives()
    assert acc[0, 1] > 0.0 and np.all(acc[1] == 0.0)


@pytest.mark.parametrize("kw, name", [(dict(K=-1.0), "K"), (dict(h_mk=0.0), "h_mk"), (dict(beta=0.0), "beta")])
def test_mk_bad_input(kw, name):
    args = dict(K=1.0, h_mk=L0, beta=1.0)
    args.update(kw)
    with pytest.raises(ParameterError, match=name):
        WallRepulsion(**args)


# --- interfacial viscosity (Eqs. 16–19) ------------------------------------------------------------

def test_slip_length_relation_eq18():
    eta, Ls = 0.04, 100e-6
    es = slip_to_eta_star(eta, L0, Ls)
    assert es == pytest.approx(eta * L0 / (L0 + 2 * Ls))
    assert eta_star_to_slip(eta, es, L0) == pytest.approx(Ls)
    assert slip_to_eta_star(eta, L0, 0.0) == pytest.approx(eta, rel=1e-14)
    # Table 1: η = 0.04 Pa s with L_s = 100…1000 µm gives η* = 0.0048 … 0.0005 Pa s
    assert 0.0004 < slip_to_eta_star(0.04, L0, 1000e-6) < slip_to_eta_star(0.04, L0, 100e-6) < 0.005


@pytest.mark.parametrize("call, name", [
    (lambda: slip_to_eta_star(0.04, L0, -1e-6), "Ls"),
    (lambda: slip_to_eta_star(-0.04, L0, 1e-6), "eta"),
    (lambda: InterfacialViscosity(-1e-3, L0), "eta_star"),
    (lambda: InterfacialViscosity(1e-3, 0.0), "L0"),
    (lambda: InterfacialViscosity.from_slip_length(0.04, L0, -5e-6), "Ls"),
    (lambda: eta_star_to_slip(0.01, 0.02, L0), "eta_star")])
def test_interfacial_bad_input(call, name):
    with pytest.raises(ParameterError, match=name):
        call()


def test_sheared_layer_matches_eq19():
    """A liquid row one spacing above the first solid row, sliding at Δv: F = −L0 η* Δv/(L0/2) per pair."""
    eta_star, dv = 0.003, 0.02
    x = lattice([-5 * L0, 0.0], [5 * L0, L0], L0)               # one row at y = L0/2
    vin = np.tile([dv, 0.004], (len(x), 1))                      # a normal component must not count
    f = InterfacialViscosity(eta_star, L0)
    s = _scene(x, [f], fluid_v=vin, wall_v=[0.001, 0.0])
    acc, _ = s.derivatives()
    nf = s.n_fluid
    # each liquid particle has exactly one solid within L0 (the one straight below, r = L0)
    i, j, F = f.pair_forces(s.ctx)
    assert np.array_equal(np.bincount(i, minlength=nf), np.ones(nf, int))
    expect = -L0 * eta_star * (dv - 0.001) / (L0 / 2)            # N/m, per unit depth
    assert np.allclose(F[:, 0], expect, rtol=1e-12) and np.allclose(F[:, 1], 0.0)
    assert np.allclose(acc[:nf, 0], expect / M0) and np.allclose(acc[:nf, 1], 0.0)
    # total wall shear on the layer = n · Eq. 19
    assert F[:, 0].sum() == pytest.approx(nf * expect)


def test_finer_wall_gives_the_same_total_shear():
    eta_star, dv = 0.003, 0.02
    x = lattice([-5 * L0, 0.0], [5 * L0, L0], L0)
    fa = InterfacialViscosity(eta_star, L0)
    sa = _scene(x, [fa], fluid_v=np.tile([dv, 0.0], (len(x), 1)))
    sa.derivatives()
    fb = InterfacialViscosity(eta_star, L0)
    sb = _scene(x, [fb], wall_spacing=0.5 * L0, fluid_v=np.tile([dv, 0.0], (len(x), 1)), layers=8)
    sb.derivatives()
    ia, _, Fa = fa.pair_forces(sa.ctx)
    ib, _, Fb = fb.pair_forces(sb.ctx)
    # a liquid row L0/2 above the wall face: one solid within L0 at spacing L0, two at L0/2 (each
    # carrying half the contact length), so the total shear is the same
    assert ia.size == len(x) and ib.size == 2 * len(x)
    assert Fb[:, 0].sum() == pytest.approx(Fa[:, 0].sum(), rel=1e-12)


def test_zero_eta_star_drops_the_force_and_its_pairs():
    f = InterfacialViscosity(0.0, L0)
    assert not f.active
    x = lattice([-3 * L0, 0.0], [3 * L0, L0], L0)
    s = _scene(x, [f])
    assert f in s.dropped_forces and f not in s.forces
    assert "fs" not in s.groups                                  # nothing else asked for fluid-solid pairs
    s2 = _scene(x, [InterfacialViscosity(1e-3, L0)])
    assert "fs" in s2.groups and s2.neighbours.cutoffs["fs"] == pytest.approx(L0, rel=1e-6)


def test_interfacial_needs_normals():
    fl = Particles.create(np.array([[0.0, 0.5 * L0]]), mass=M0, rho0=RHO0)
    so = Particles.create(np.array([[0.0, -0.5 * L0]]), mass=M0, rho0=RHO0, kind=1)
    with pytest.raises(ParameterError, match="normal"):
        Solver(Particles.concatenate([fl, so]), make_kernel("gaussian", H, 2), [InterfacialViscosity(1e-3, L0)],
               TaitEOS(RHO0, 10.0))

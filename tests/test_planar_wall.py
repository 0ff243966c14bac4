"""PlanarWall: the lateral average of a solid lattice's α2 pair force and Monaghan–Kajtar repulsion."""
import math

import numpy as np
import pytest

from sphlab import Particles, Solver, TaitEOS, TimeStep, make_kernel, wall_layers
from sphlab.errors import ParameterError
from sphlab.forces import PairwiseForce, WallRepulsion
from sphlab.forces.pairwise import PairPotential
from sphlab.forces.planar_wall import PlanarWall
from sphlab.particles import FLUID
from sphlab.solver import DivergenceCheck

L0 = 2.5e-5
H = 3 * L0
RHO0 = 1000.0
S = 0.76 * L0                     # the solid lattice spacing of the wetting model
ALPHA2 = 5.69e-4
K, HMK, BETA = 0.01 * 12.5 ** 2, 0.5 * L0, 1 / 0.76
POT = PairPotential(2.8 * 0.009, 0.009, 0.3 * H, 0.5 * H)


def _wall(dim, layers=5, **kw):
    return PlanarWall(np.zeros(dim), np.eye(dim)[-1], ALPHA2, POT, S, layers, K=K, h_mk=HMK, beta=BETA, **kw)


def _lattice_average(dim, height, layers=5, n_offsets=12):
    """Brute force: the normal and tangential pair force (per unit α2) and MK acceleration (equal masses)
    on a particle at ``height`` above a lattice wall, averaged over its lateral offset within one cell."""
    n = int(POT.range / S) + 2
    ax = np.arange(-n, n + 1) * S
    rows = -(np.arange(layers) + 0.5) * S
    grids = [ax] * (dim - 1) + [rows]
    X = np.stack(np.meshgrid(*grids, indexing="ij"), -1).reshape(-1, dim)
    mk = WallRepulsion(K, HMK, BETA)
    offs = (np.arange(n_offsets) + 0.5) * S / n_offsets
    F, A, Ft = [], [], []
    for o in offs:
        for o2 in (offs if dim == 3 else [0.0]):
            xi = np.zeros(dim)
            xi[0], xi[-1] = o, height
            if dim == 3:
                xi[1] = o2
            dx = xi - X
            r = np.linalg.norm(dx, axis=1)
            k = r < POT.range
            f = (dx[k] * (-POT.du(r[k]) / r[k])[:, None]).sum(0)
            F.append(f[-1])
            Ft.append(f[0])
            m = np.ones(len(r))
            A.append(mk.accelerations(dx, r, m, m).sum(0)[-1])
    return np.mean(F), np.mean(A), np.array(Ft)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("height", [0.2 * L0, 0.5 * L0, 1.0 * L0, 2.0 * L0])
def test_table_is_the_lattice_average(dim, height):
    d, F, A = _wall(dim).tabulate(dim)
    Fb, Ab, _ = _lattice_average(dim, height)
    scale = np.abs(F).max()
    assert np.interp(height, d, F) == pytest.approx(Fb, abs=2e-4 * scale)
    assert np.interp(height, d, A) == pytest.approx(Ab, rel=2e-3, abs=1e-6 * np.abs(A).max())


def test_the_lattice_is_corrugated_the_planar_wall_is_not():
    # the lattice's tangential force along one cell: what pins a contact line; the planar wall has none
    _, _, Ft = _lattice_average(2, 0.5 * L0, n_offsets=16)
    d, F, _ = _wall(2).tabulate(2)
    assert np.ptp(Ft) > 0.05 * abs(np.interp(0.5 * L0, d, F))
    assert abs(np.mean(Ft)) < 1e-6 * np.ptp(Ft)


def test_3d_plane_integral_is_exact():
    # one plane of areal density 1/s^2 at depth z: 2π z u(z)/s^2 (∫_z^∞ u'(r) dr = -u(z))
    w = PlanarWall(np.zeros(3), [0, 0, 1], ALPHA2, POT, S, 1)
    d, F, _ = w.tabulate(3)
    z = d + 0.5 * S
    inside = z < POT.range
    assert np.allclose(F[inside], 2 * math.pi * z[inside] * POT.u(z[inside]) / S ** 2)


def _solver(y, forces, dim=2, checks=None):
    x = np.zeros((len(y), dim))
    x[:, -1] = y
    x[:, 0] = np.arange(len(y)) * 10 * L0
    fl = Particles.create(x, mass=RHO0 * L0 ** dim, rho0=RHO0, kind=FLUID)
    return Solver(fl, make_kernel("gaussian", H, dim), forces, TaitEOS(RHO0, 12.5), checks=checks,
                  timestep=TimeStep(fixed=1e-8), backend="numpy")


def test_acceleration_on_liquid_particles_only_normal_and_in_range():
    w = _wall(2)
    y = np.array([0.3 * L0, 1.0 * L0, 2.0 * L0, 4.0 * L0])
    s = _solver(y, [w])
    acc, _ = s.derivatives()
    d, F, A = w.tabulate(2)
    m = RHO0 * L0 ** 2
    ms = RHO0 * S ** 2
    expect = ALPHA2 * np.interp(y, d, F) / m + 2 * ms / (m + ms) * np.interp(y, d, A)
    expect[y >= d[-1]] = 0.0
    assert np.allclose(acc[:, 1], expect, rtol=1e-12, atol=0)
    assert np.all(acc[:, 0] == 0.0)
    assert acc[0, 1] > 0 and acc[1, 1] < 0 and acc[3, 1] == 0.0      # repelled close in, attracted further out
    assert w.groups == () and "fs" not in s.neighbours.groups        # no pair search for the wall
    assert w.timestep_limit(s.ctx) > 0


def test_same_mean_force_as_the_particle_wall_on_a_drop_row():
    # a liquid row sliding over the lattice wall: its mean normal force is the planar wall's
    n = 40
    x = np.stack([(np.arange(n) + 0.37) * (S * 12.25 / n) * 3.0, np.full(n, 0.5 * L0)], 1)
    pair = PairwiseForce(0.0, ALPHA2, POT.C, POT.D, POT.h1, POT.h2, h=H)
    fl = Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0, kind=FLUID)
    wall = wall_layers([-60 * L0, -5 * S], [60 * L0, 0.0], S, [0, 1], 5, RHO0)
    lat = Solver(Particles.concatenate([fl, wall]), make_kernel("gaussian", H, 2), [pair], TaitEOS(RHO0, 12.5),
                 checks=None, timestep=TimeStep(fixed=1e-8), backend="numpy")
    a_lat, _ = lat.derivatives()
    w = PlanarWall([0, 0], [0, 1], ALPHA2, POT, S, 5)
    pl = _solver(x[:, 1], [w])
    a_pl, _ = pl.derivatives()
    assert np.mean(a_lat[:n, 1]) == pytest.approx(a_pl[0, 1], rel=0.02)
    assert np.ptp(a_lat[:n, 1]) > 0.01 * abs(a_pl[0, 1])             # the lattice's force varies along it
    assert np.allclose(a_pl[:n, 1], a_pl[0, 1])                      # the planar wall's does not


def test_penetration_is_reported_to_the_divergence_check():
    w = _wall(2)
    s = _solver(np.array([L0, -0.3 * S, -0.6 * S]), [w], checks=DivergenceCheck())
    s.acc, s.drho = s.derivatives()
    assert DivergenceCheck.wall_penetration(s).tolist() == [2]
    bad = DivergenceCheck(rho_ratio=(0.01, 5.0))(s)          # three isolated particles: a low density
    assert bad is not None and bad[0] == "liquid inside solids" and bad[1].tolist() == [2]
    ok = _solver(np.array([L0, 0.5 * L0]), [w])
    ok.acc, ok.drho = ok.derivatives()
    assert DivergenceCheck.wall_penetration(ok).size == 0


def test_inactive_without_adhesion_and_repulsion():
    assert not PlanarWall([0, 0], [0, 1], 0.0, POT, S, 3).active
    assert PlanarWall([0, 0], [0, 1], 0.0, POT, S, 3, K=1.0, h_mk=HMK).active


@pytest.mark.parametrize("kw, name", [
    (dict(alpha2=-1.0), "alpha2"), (dict(spacing=0.0), "spacing"), (dict(layers=0), "layers"),
    (dict(K=-1.0), "K"), (dict(h_mk=0.0), "h_mk"), (dict(beta=-1.0), "beta"),
    (dict(normal=[0.0, 2.0]), "normal"), (dict(normal=[0.0, 0.0, 1.0]), "normal"),
    (dict(potential=0.5), "potential"), (dict(point=[0.0, np.nan]), "point"),
])
def test_bad_input(kw, name):
    args = dict(point=[0.0, 0.0], normal=[0.0, 1.0], alpha2=ALPHA2, potential=POT, spacing=S, layers=3)
    args.update(kw)
    with pytest.raises(ParameterError, match=name):
        PlanarWall(**args)


def test_dimension_mismatch_is_named():
    with pytest.raises(ParameterError, match="point"):
        _solver(np.array([L0]), [PlanarWall([0, 0, 0], [0, 0, 1], ALPHA2, POT, S, 3)])


def test_an_anchored_face_follows_its_solid_particles():
    """With ``anchor_tag`` the face lies s/2 beyond the tagged solids' outermost row wherever they have moved:
    a liquid particle 0.5 L0 above a substrate moved up by 3 L0 feels what it felt 0.5 L0 above the unmoved one."""
    sub = wall_layers([-10 * L0, -3 * S], [10 * L0, 0.0], S, [0, 1], 3, RHO0)
    sub.fields["tag"] = np.full(sub.n, 2, dtype=np.int64)
    x = np.array([[0.0, 0.5 * L0], [5 * L0, 3.5 * L0]])
    fl = Particles.create(x, mass=RHO0 * L0 ** 2, rho0=RHO0, kind=FLUID)
    fl.fields["tag"] = np.zeros(2, dtype=np.int64)
    fl.fields["normal"] = np.zeros((2, 2))
    w = PlanarWall([0.0, 123.0], [0, 1], ALPHA2, POT, S, 3, K=K, h_mk=HMK, beta=BETA, anchor_tag=2)
    s = Solver(Particles.concatenate([fl, sub]), make_kernel("gaussian", H, 2), [w], TaitEOS(RHO0, 12.5),
               checks=None, timestep=TimeStep(fixed=1e-8), backend="numpy")
    acc0, _ = s.derivatives()
    assert w.point[1] == pytest.approx(0.0, abs=1e-12 * L0)              # the given point is replaced at setup
    s.particles.x[s.particles.kind != FLUID, 1] += 3 * L0
    acc1, _ = s.derivatives()
    assert w.point[1] == pytest.approx(3 * L0, rel=1e-12)
    assert acc1[1, 1] == pytest.approx(acc0[0, 1], rel=1e-12) and acc1[0, 1] != acc0[0, 1]
    with pytest.raises(ParameterError, match="anchor_tag"):
        Solver(fl, make_kernel("gaussian", H, 2), [PlanarWall([0, 0], [0, 1], ALPHA2, POT, S, 3, anchor_tag=7)],
               TaitEOS(RHO0, 12.5), checks=None, timestep=TimeStep(fixed=1e-8), backend="numpy")

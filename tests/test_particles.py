"""Particle storage and generators (sphlab.particles): shapes, masses, ordering, bad input."""
import numpy as np
import pytest

from sphlab import FLUID, SOLID, Particles, box, circle, jitter, lattice, wall_layers
from sphlab.errors import ParameterError, SphlabError

L0 = 2.5e-5
RHO0 = 1000.0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_lattice_counts_and_cells(dim):
    n = [7, 5, 4][:dim]
    hi = np.array(n) * L0
    x = lattice(np.zeros(dim), hi, L0)
    assert x.shape == (int(np.prod(n)), dim)
    # points at cell centres (k + 1/2) L0: every point owns a cell of volume L0^d inside the box
    np.testing.assert_allclose(x.min(axis=0), 0.5 * L0)
    np.testing.assert_allclose(x.max(axis=0), hi - 0.5 * L0)
    assert len({tuple(np.round(p / L0, 6)) for p in x}) == x.shape[0]


@pytest.mark.parametrize("dim", [2, 3])
def test_box_mass_and_density(dim):
    P = box(np.zeros(dim), np.full(dim, 6 * L0), L0, RHO0)
    assert P.n == 6 ** dim and P.dim == dim
    np.testing.assert_allclose(P.m, RHO0 * L0 ** dim)
    assert P.m.sum() == pytest.approx(RHO0 * (6 * L0) ** dim, rel=1e-12)
    np.testing.assert_array_equal(P.rho, RHO0)
    assert P.n_fluid == P.n and P.n_solid == 0
    np.testing.assert_array_equal(P.v, 0.0)


def test_circle_area():
    R = 40 * L0
    P = circle([0.0, 0.0], R, L0, RHO0)
    # the lattice area N L0² approaches π R² (boundary cells: relative error ~ L0/R)
    assert P.n * L0 ** 2 == pytest.approx(np.pi * R ** 2, rel=0.02)
    assert np.all(np.hypot(P.x[:, 0], P.x[:, 1]) <= R)


def test_wall_layers_sit_behind_the_face():
    W = wall_layers([0.0, -1.0], [10 * L0, 0.0], L0, [0, 1], 3, RHO0)
    assert W.n == 30 and np.all(W.kind == SOLID)
    np.testing.assert_allclose(np.unique(np.round(W.x[:, 1] / L0, 9)), [-2.5, -1.5, -0.5])
    np.testing.assert_array_equal(W.fields["normal"], np.tile([0.0, 1.0], (30, 1)))
    Wr = wall_layers([5 * L0, 0.0], [1.0, 4 * L0], L0, [-1, 0], 2, RHO0)   # face at x = 5 L0, normal -x
    np.testing.assert_allclose(np.unique(np.round(Wr.x[:, 0] / L0, 9)), [5.5, 6.5])


def test_sorted_by_kind_and_concatenate_fields():
    f = box([0.0, 0.0], [3 * L0, 3 * L0], L0, RHO0)
    w = wall_layers([0.0, -1.0], [3 * L0, 0.0], L0, [0, 1], 1, RHO0)
    P = Particles.concatenate([w, f])                      # solids first on purpose
    assert P.n == 12 and "normal" in P.fields
    np.testing.assert_array_equal(P.fields["normal"][3:], 0.0)   # zero-filled for the fluid part
    S = P.sorted_by_kind()
    assert np.all(S.kind[:9] == FLUID) and np.all(S.kind[9:] == SOLID)
    np.testing.assert_array_equal(S.x[:9], f.x)             # stable within a kind
    assert S.n_fluid == 9 and S.n_solid == 3


def test_momentum_and_kinetic_energy_of_fluid_only():
    f = box([0.0, 0.0], [2 * L0, 2 * L0], L0, RHO0, v=[1.0, -2.0])
    w = wall_layers([0.0, -1.0], [2 * L0, 0.0], L0, [0, 1], 1, RHO0)
    w.v[:] = 5.0
    P = Particles.concatenate([f, w])
    m = RHO0 * L0 ** 2
    np.testing.assert_allclose(P.momentum(), [4 * m, -8 * m])
    assert P.kinetic_energy() == pytest.approx(0.5 * 4 * m * 5.0)


def test_arrays_round_trip():
    P = box([0.0, 0.0], [3 * L0, 2 * L0], L0, RHO0, tag=np.arange(6))
    Q = Particles.from_arrays(P.arrays())
    for name in ("x", "v", "m", "rho", "p", "kind"):
        np.testing.assert_array_equal(getattr(Q, name), getattr(P, name))
    np.testing.assert_array_equal(Q.fields["tag"], np.arange(6))


def test_jitter_is_bounded_and_seeded():
    x = lattice([0.0, 0.0], [10 * L0, 10 * L0], L0)
    a = jitter(x, 0.3 * L0, np.random.default_rng(3))
    b = jitter(x, 0.3 * L0, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - x)) <= 0.3 * L0
    assert np.max(np.abs(a - x)) > 0.25 * L0
    with pytest.raises(SphlabError, match="Generator"):
        jitter(x, 0.3 * L0, 3)


def test_jitter_with_a_gap_keeps_every_pair_apart_and_the_amplitude():
    from scipy.spatial import cKDTree
    x = lattice([0.0, 0.0], [30 * L0, 30 * L0], L0)
    plain = jitter(x, 0.3 * L0, np.random.default_rng(5))
    # gap 0 is the plain draw, to the bit (seeded starts of earlier runs are unchanged)
    np.testing.assert_array_equal(jitter(x, 0.3 * L0, np.random.default_rng(5), min_gap=0.0), plain)
    assert cKDTree(plain).query(plain, k=2)[0][:, 1].min() < 0.5 * L0      # the plain disorder has close pairs
    for gap in (0.6, 0.8):
        y = jitter(x, 0.3 * L0, np.random.default_rng(5), min_gap=gap * L0)
        assert cKDTree(y).query(y, k=2)[0][:, 1].min() >= gap * L0
        assert np.max(np.abs(y - x)) <= 0.3 * L0 and np.max(np.abs(y - x)) > 0.25 * L0
    # periodic: the gap holds across the box faces too, and the positions are wrapped into the box
    L = 30 * L0
    y = jitter(x, 0.3 * L0, np.random.default_rng(5), min_gap=0.7 * L0, boxsize=L)
    assert np.all((y >= 0.0) & (y < L))
    assert cKDTree(y, boxsize=L).query(y, k=2)[0][:, 1].min() >= 0.7 * L0
    with pytest.raises(ParameterError, match="min_gap"):
        jitter(x, 0.3 * L0, np.random.default_rng(5), min_gap=0.999 * L0, max_rounds=3)
    with pytest.raises(ParameterError, match="min_gap"):
        jitter(x, 0.3 * L0, np.random.default_rng(5), min_gap=-L0)


# --- bad input -------------------------------------------------------------------------

@pytest.mark.parametrize("spacing", [0.0, -L0, float("nan")])
@pytest.mark.parametrize("gen", ["lattice", "box", "circle"])
def test_bad_spacing_names_spacing_and_range(gen, spacing):
    with pytest.raises(ParameterError) as exc:
        if gen == "lattice":
            lattice([0.0, 0.0], [1e-3, 1e-3], spacing)
        elif gen == "box":
            box([0.0, 0.0], [1e-3, 1e-3], spacing, RHO0)
        else:
            circle([0.0, 0.0], 1e-3, spacing, RHO0)
    msg = str(exc.value)
    assert msg.startswith("spacing")
    if np.isfinite(spacing):
        assert "> 0" in msg and "(0, inf)" in msg


def test_nan_position_names_positions():
    x = np.array([[0.0, 0.0], [np.nan, 1e-5], [2e-5, 0.0]])
    with pytest.raises(ParameterError) as exc:
        Particles.create(x, mass=1e-6, rho0=RHO0)
    msg = str(exc.value)
    assert "positions" in msg and "finite" in msg and "[1]" in msg


def test_bad_mass_density_kind_and_shapes():
    x = np.zeros((2, 2))
    with pytest.raises(ParameterError, match="mass must be > 0"):
        Particles.create(x, mass=0.0, rho0=RHO0)
    with pytest.raises(ParameterError, match="rho0 must be > 0"):
        Particles.create(x, mass=1e-6, rho0=-1.0)
    with pytest.raises(ParameterError, match="kind"):
        Particles.create(x, mass=1e-6, rho0=RHO0, kind=2)
    with pytest.raises(ParameterError, match="shape"):
        Particles.create(np.zeros((2, 4)), mass=1e-6, rho0=RHO0)
    with pytest.raises(ParameterError, match="field 'tag'"):
        Particles.create(x, mass=1e-6, rho0=RHO0, tag=np.arange(3))
    with pytest.raises(SphlabError, match="mass"):
        Particles.create(x, mass="heavy", rho0=RHO0)


def test_bad_boxes():
    with pytest.raises(ParameterError, match="hi > lo"):
        lattice([0.0, 0.0], [1e-3, -1e-3], L0)
    with pytest.raises(ParameterError, match="larger than the box"):
        lattice([0.0, 0.0], [1e-3, 1e-3], 2e-3)
    with pytest.raises(ParameterError, match="radius must be > 0"):
        circle([0.0, 0.0], 0.0, L0, RHO0)
    with pytest.raises(ParameterError, match="layers"):
        wall_layers([0.0, -1.0], [1e-3, 0.0], L0, [0, 1], 0, RHO0)
    with pytest.raises(ParameterError, match="normal"):
        wall_layers([0.0, -1.0], [1e-3, 0.0], L0, [0.6, 0.8], 2, RHO0)

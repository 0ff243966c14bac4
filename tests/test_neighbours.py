"""Verlet-list neighbour search (sphlab.neighbours) against brute force; pair groups in the solver."""
import numpy as np
import pytest

from sphlab import (SOLID, DummyWall, Particles, Solver, SummationDensity, TaitEOS, box,
                    make_kernel, wall_layers)
from sphlab.errors import ParameterError
from sphlab.forces import ArtificialViscosity, Gravity, PressureGradient
from sphlab.neighbours import Domain, NeighbourSearch

L0 = 1e-3


def brute_pairs(x, n_fluid, rc, domain):
    """All (i, j) with |x_i − x_j| < rc: ff with i < j < n_fluid, fs with i < n_fluid <= j."""
    n = x.shape[0]
    dx = x[:, None, :] - x[None, :, :]
    for k, iv in enumerate(domain.periodic[: x.shape[1]]):
        if iv is not None:
            L = iv[1] - iv[0]
            dx[..., k] -= L * np.round(dx[..., k] / L)
    r = np.sqrt(np.sum(dx * dx, axis=-1))
    close = r < rc
    ii, jj = np.nonzero(close)
    ff = {(a, b) for a, b in zip(ii, jj) if a < b < n_fluid}
    fs = {(a, b) for a, b in zip(ii, jj) if a < n_fluid <= b}
    return ff, fs, r


def as_set(pg):
    return set(zip(pg.i.tolist(), pg.j.tolist()))


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("move_solids", [False, True])
def test_verlet_pairs_equal_brute_force_every_step(periodic, move_solids):
    rng = np.random.default_rng(42)
    n_fluid, n_solid = 240, 60
    Lx, Ly = 20 * L0, 12 * L0
    xf = rng.uniform([0, 0], [Lx, Ly], size=(n_fluid, 2))
    xs = np.column_stack([rng.uniform(0, Lx, n_solid), rng.uniform(-3 * L0, 0.0, n_solid)])
    x = np.vstack([xf, xs])
    v = rng.normal(0.0, 1.0, size=x.shape)
    if not move_solids:
        v[n_fluid:] = 0.0
    rc, skin = 2.6 * L0, 0.5 * L0
    domain = Domain(((0.0, Lx), None)) if periodic else Domain()
    ns = NeighbourSearch({"ff": rc, "fs": rc}, skin, domain)
    kernel = make_kernel("cubic", 1.3 * L0, 2)
    dt = 0.04 * L0                     # |v| ~ 1: a rebuild every few steps
    ref = None
    builds_seen = 0
    for step in range(60):
        if step:
            x += dt * v
            domain.wrap(x)
        # independent displacement bookkeeping since the last rebuild
        if ref is not None:
            d = x - ref
            domain.minimum_image(d)
            disp = np.sqrt(np.max(np.sum(d * d, axis=1)))
        pairs = ns.update(x, n_fluid, kernel)
        rebuilt = ns.n_builds > builds_seen
        builds_seen = ns.n_builds
        if ref is None:
            assert rebuilt
        else:
            assert rebuilt == (disp > 0.5 * skin), (step, disp, skin)
        if rebuilt:
            ref = x.copy()
        ff, fs, r = brute_pairs(x, n_fluid, rc, domain)
        assert as_set(pairs["ff"]) == ff
        assert as_set(pairs["fs"]) == fs
        for g in ("ff", "fs"):
            pg = pairs[g]
            np.testing.assert_allclose(pg.r, r[pg.i, pg.j], rtol=1e-12)
            dxe = x[pg.i] - x[pg.j]
            domain.minimum_image(dxe)
            np.testing.assert_allclose(pg.dx, dxe, rtol=1e-12, atol=1e-18)
            np.testing.assert_allclose(pg.W, kernel.value(pg.r), rtol=1e-12)
            np.testing.assert_allclose(pg.gradW, kernel.gradient(pg.dx, pg.r), rtol=1e-12, atol=1e-6)
    assert 3 <= ns.n_builds < 50           # the lists were reused, and rebuilt when needed
    assert ns.n_updates == 60


def test_zero_skin_rebuilds_whenever_anything_moves():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 10 * L0, size=(80, 2))
    ns = NeighbourSearch({"ff": 2 * L0}, 0.0)
    k = make_kernel("cubic", L0, 2)
    ns.update(x, 80, k)
    ns.update(x, 80, k)
    assert ns.n_builds == 1                # nothing moved
    x[3, 0] += 1e-9
    ns.update(x, 80, k)
    assert ns.n_builds == 2


def test_bad_search_parameters():
    with pytest.raises(ParameterError, match="pair group"):
        NeighbourSearch({"ss": L0}, 0.1 * L0)
    with pytest.raises(ParameterError, match="skin"):
        NeighbourSearch({"ff": L0}, -1.0)
    with pytest.raises(ParameterError, match=r"cutoff\[ff\]"):
        NeighbourSearch({"ff": 0.0}, 0.1 * L0)


def _fluid_block():
    return box([0.0, 0.0], [10 * L0, 6 * L0], L0, 1000.0)


def _walls():
    return wall_layers([-4 * L0, -4 * L0], [14 * L0, 0.0], L0, [0, 1], 4, 1000.0)


def test_no_fs_pairs_without_solids_even_if_forces_ask():
    P = _fluid_block()
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(solids=True),
               ArtificialViscosity(0.1, solids=True)], TaitEOS(1000.0, 10.0),
               density=SummationDensity(solids=True))
    s.derivatives()
    assert s.groups == ("ff",)
    assert "fs" not in s.neighbours.cutoffs
    assert s.ctx.group("fs") is None


def test_no_fs_pairs_when_no_component_reads_them():
    P = Particles.concatenate([_fluid_block(), _walls()])
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(solids=False), Gravity([0.0, -9.81])],
               TaitEOS(1000.0, 10.0), density="summation")
    s.derivatives()
    assert s.groups == ("ff",)
    assert s.ctx.group("fs") is None


def test_with_solids_no_solid_solid_pairs():
    P = Particles.concatenate([_walls(), _fluid_block()])        # solids first: the solver re-orders
    g = [0.0, -9.81]
    s = Solver(P, make_kernel("gaussian", 1.3 * L0, 2), [PressureGradient(solids=True), Gravity(g)],
               TaitEOS(1000.0, 10.0), boundaries=[DummyWall(gravity=g)], density="continuity_solids")
    s.derivatives()
    nf = s.n_fluid
    assert nf == 60 and np.all(s.particles.kind[nf:] == SOLID)
    assert s.groups == ("ff", "fs")
    ff, fs = s.ctx.group("ff"), s.ctx.group("fs")
    assert len(ff) > 0 and len(fs) > 0
    assert np.all(ff.i < ff.j) and np.all(ff.j < nf)
    assert np.all(fs.i < nf) and np.all(fs.j >= nf)
    # also the stored Verlet candidates (cutoff + skin)
    ci, cj = s.neighbours.candidates("ff")
    assert np.all(cj < nf) and np.all(ci < nf)
    ci, cj = s.neighbours.candidates("fs")
    assert np.all(ci < nf) and np.all(cj >= nf)
    # and the fs pairs are exactly the brute-force fluid–solid pairs within the support
    _, fs_ref, _ = brute_pairs(s.particles.x, nf, s.kernel.support, Domain())
    assert as_set(fs) == fs_ref


def test_sorted_pairs_order_by_i_then_j_as_int32():
    from sphlab.neighbours import sorted_pairs
    rng = np.random.default_rng(2)
    i, j = rng.integers(0, 50, 2000), rng.integers(0, 70, 2000)
    si, sj = sorted_pairs(i, j, 70, offset=5)
    order = np.lexsort((j, i))
    assert si.dtype == np.int32 and sj.dtype == np.int32
    np.testing.assert_array_equal(si, i[order])
    np.testing.assert_array_equal(sj, j[order] + 5)

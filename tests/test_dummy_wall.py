"""DummyWall pressure extrapolation (Adami et al. 2012) and its negative-pressure clamp."""
import numpy as np
import pytest

import sphlab as S
from sphlab.forces import PressureGradient


def _layer_over_wall(clamp: bool, p_fluid: float):
    L0, rho0 = 0.01, 1000.0
    fluid = S.box([0, 0], [0.2, 0.05], L0, rho0)
    wall = S.wall_layers([0, -0.03], [0.2, 0.0], L0, [0, 1], 3, rho0)
    solver = S.Solver(S.Particles.concatenate([fluid, wall]), S.WendlandC2(1.3 * L0, 2), [PressureGradient(solids=True)],
                      eos=S.TaitEOS(rho0, 10.0), boundaries=[S.DummyWall(gravity=[0, 0], clamp_negative=clamp)],
                      density="continuity", backend="numpy")
    solver.particles.rho[: solver.n_fluid] = solver.eos.density(np.full(solver.n_fluid, p_fluid))
    solver.derivatives()
    return solver


@pytest.mark.parametrize("p_fluid", [250.0, -250.0])
def test_wall_pressure_is_the_kernel_average_of_the_fluid(p_fluid):
    # without gravity, p_w = sum_f p_f W / sum_f W = p_fluid for every solid that sees fluid
    s = _layer_over_wall(False, p_fluid)
    P = s.particles
    pw = P.p[s.n_fluid:]
    y = P.x[s.n_fluid:, 1]
    # rows at y = -0.005, -0.015 m lie within the support (0.026 m) of the first fluid row (y = 0.005 m)
    near = y > 0.005 - s.kernel.support
    assert near.sum() == 40
    assert np.allclose(pw[near], p_fluid, rtol=1e-9)
    assert np.all(pw[~near] == 0.0)          # solids that see no fluid get p = 0


def test_clamp_keeps_wall_pressure_non_negative():
    """The clamp raises a negative wall pressure to exactly 0 and leaves a positive one as it is (an abs(), or a
    clamp that zeroes every wall pressure, fails here)."""
    s = _layer_over_wall(True, -250.0)
    assert np.all(s.particles.p[s.n_fluid:] == 0.0)
    s = _layer_over_wall(True, 250.0)
    near = s.particles.x[s.n_fluid:, 1] > 0.005 - s.kernel.support
    assert near.sum() == 40
    assert np.allclose(s.particles.p[s.n_fluid:][near], 250.0, rtol=1e-9)


class _NeighbourCount(S.Boundary):
    """A user's boundary: each solid's number of fluid neighbours inside the kernel's support (a pair sum)."""

    groups = ("fs",)

    @staticmethod
    def count(r):
        return 1.0 + 0.0 * r

    def pair_sums(self, particles):
        return (self.count,)

    def prepare(self, ctx):
        ctx.particles.fields["n_fluid_nb"] = ctx.pair_sum(self, self.count)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_wall_fields_are_the_sums_over_the_fluid_neighbours(backend, dim):
    """Pressure (with gravity), ghost velocity and a user boundary's own sum, on both engines, against the
    formulas of the DummyWall docstring summed pair by pair over every fluid–solid pair (minimum image along
    the periodic axis, where gravity has a component)."""
    if backend == "numba":
        pytest.importorskip("numba")
    L0, rho0, n = 1e-3, 1000.0, 8
    rng = np.random.default_rng(11)
    fluid = S.box([0.0] * dim, [n * L0] * dim, L0, rho0)
    fluid.x[:] = S.jitter(fluid.x, 0.2 * L0, rng)
    fluid.v[:] = rng.normal(0.0, 0.05, fluid.v.shape)
    top = [n * L0] * dim
    top[-1] = 0.0
    wall = S.wall_layers([0.0] * (dim - 1) + [-3 * L0], top, L0, [0.0] * (dim - 1) + [1.0], 3, rho0)
    wall.v[:, 0] = 0.02
    P = S.Particles.concatenate([fluid, wall])
    P.fields["n_fluid_nb"] = np.zeros(P.n)
    g = np.array([3.0] + [0.0] * (dim - 2) + [-9.81])
    length = n * L0
    kernel = S.make_kernel("gaussian", 1.3 * L0, dim)
    s = S.Solver(P, kernel, [PressureGradient(solids=True)], S.TaitEOS(rho0, 10.0),
                 boundaries=[S.DummyWall(gravity=g, no_slip=True), _NeighbourCount(),
                             S.Periodic(0, 0.0, length)],
                 density="summation_solids", checks=None, backend=backend)
    s.derivatives()
    P, nf = s.particles, s.n_fluid
    d = P.x[:nf, None, :] - P.x[None, nf:, :]                # x_f − x_w, (fluid, solid, d)
    d[..., 0] -= length * np.rint(d[..., 0] / length)
    r = np.linalg.norm(d, axis=2)
    inside = r < kernel.support
    W = np.where(inside, kernel.value(r), 0.0)
    sw = W.sum(axis=0)
    assert sw.min() > 0                                    # every solid of the three layers sees fluid
    p_ref = ((P.p[:nf, None] + P.rho[:nf, None] * (-(d @ g))) * W).sum(axis=0) / sw
    v_ref = np.einsum("fw,fk->wk", W, P.v[:nf]) / sw[:, None]
    scale = np.abs(p_ref).max()
    assert np.abs(P.p[nf:] - p_ref).max() <= 1e-12 * scale
    assert np.abs(P.fields["u_wall"][nf:] - (2 * P.v[nf:] - v_ref)).max() <= 1e-12
    assert np.array_equal(P.fields["n_fluid_nb"][nf:], inside.sum(axis=0).astype(float))


def test_a_sum_onto_j_is_refused_over_fluid_fluid_pairs():
    from sphlab.engines.terms import bind
    fluid = S.box([0, 0], [0.01, 0.01], 1e-3, 1000.0)
    with pytest.raises(S.ParameterError, match="fluid–solid pairs"):
        bind(_NeighbourCount(), _NeighbourCount.count, "sum_j", "ff", 3e-3, fluid)


def test_a_boundary_with_pair_sums_must_read_the_fluid_solid_pairs():
    class NoGroups(_NeighbourCount):
        groups = ()
    fluid = S.box([0, 0], [0.01, 0.01], 1e-3, 1000.0)
    wall = S.wall_layers([0, -3e-3], [0.01, 0.0], 1e-3, [0, 1], 3, 1000.0)
    with pytest.raises(S.ParameterError, match="groups must include 'fs'"):
        S.Solver(S.Particles.concatenate([fluid, wall]), S.make_kernel("gaussian", 1.3e-3, 2),
                 [PressureGradient(solids=True)], S.TaitEOS(1000.0, 10.0), boundaries=[NoGroups()])


def test_a_numba_run_with_dummy_walls_builds_no_numpy_pair_geometry(monkeypatch):
    """The wall's extrapolation runs in the generated loops: the NumPy pair arrays are never made."""
    pytest.importorskip("numba")
    from sphlab.neighbours import NeighbourSearch
    from sphlab.scenes import get_scene
    monkeypatch.setenv("SPHLAB_BACKEND", "numba")          # "auto" picks it unless the environment says otherwise
    made = []
    original = NeighbourSearch.geometry
    monkeypatch.setattr(NeighbourSearch, "geometry", lambda self, *a, **k: made.append(a) or original(self, *a, **k))
    s = get_scene("hydrostatic")().build()
    assert s.backend == "numba" and any(isinstance(b, S.DummyWall) for b in s.boundaries)
    s.run(n_steps=2)
    assert made == []

"""The tuned NumPy path: fused gradient forces, shared pair gathers, velocity-cache invalidation."""
from __future__ import annotations

import numpy as np
import pytest

from sphlab.bench import block_solver
from sphlab.context import StepContext
from sphlab.forces import ArtificialViscosity, LaminarViscosity, PressureGradient


def rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("wall", [None, "touching"])
@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c2"])
def test_fused_gradient_forces_equal_one_scatter_per_force(wall, kernel):
    a = block_solver(10, kernel=kernel, backend="numpy", wall=wall)
    b = block_solver(10, kernel=kernel, backend="numpy", wall=wall)
    assert a._gradient_forces() == tuple(a.forces[:2])   # pressure + AV are fused
    b.fuse_gradient_forces = False
    acc_a, dr_a = a.derivatives(rho_kick=1e-7)
    acc_b, dr_b = b.derivatives(rho_kick=1e-7)
    assert np.abs(acc_b).max() > 0
    assert rel(acc_a, acc_b) < 1e-12
    assert rel(dr_a, dr_b) < 1e-12


def test_fusion_matches_the_per_pair_formulas_with_unequal_masses():
    """Eq. 9 + Eqs. 10–12 written out pair by pair, with non-uniform masses (array gathers)."""
    s = block_solver(6, backend="numpy")
    P = s.particles
    P.m[:] *= np.random.default_rng(3).uniform(0.8, 1.2, P.n)
    acc, _ = s.derivatives()
    pg = s.ctx.pairs["ff"]
    h = s.kernel.h
    dv = P.v[pg.i] - P.v[pg.j]
    vr = np.sum(dv * pg.dx, axis=1)
    mu = h * vr / (pg.r ** 2 + 0.01 * h * h)
    pi = np.where(vr < 0, -1.0 * 0.5 * (s.ctx.c[pg.i] + s.ctx.c[pg.j]) * mu / (0.5 * (P.rho[pg.i] + P.rho[pg.j])), 0)
    sc = P.p[pg.i] / P.rho[pg.i] ** 2 + P.p[pg.j] / P.rho[pg.j] ** 2 + pi
    ref = np.zeros_like(P.x)
    np.add.at(ref, pg.i, -(P.m[pg.j] * sc)[:, None] * pg.gradW)
    np.add.at(ref, pg.j, (P.m[pg.i] * sc)[:, None] * pg.gradW)
    assert rel(acc, ref) < 1e-12


def test_pair_masses_are_scalars_only_for_uniform_masses():
    s = block_solver(5, backend="numpy")
    s.derivatives()
    ctx, pg = s.ctx, s.ctx.pairs["ff"]
    assert ctx.pair_masses(pg) == (s.particles.m[0], s.particles.m[0])
    s.particles.m[3] *= 2.0
    s.derivatives()
    mi, mj = s.ctx.pair_masses(s.ctx.pairs["ff"])
    assert np.array_equal(mi, s.particles.m[s.ctx.pairs["ff"].i])
    assert np.array_equal(mj, s.particles.m[s.ctx.pairs["ff"].j])


def test_density_rate_sees_the_kicked_velocities():
    """The cached v_i − v_j of an evaluation must not leak into the next kick's dρ/dt."""
    s = block_solver(8, backend="numpy")
    s.derivatives()
    d0 = s.density_rate().copy()
    s.particles.v[: s.n_fluid] *= 3.0
    d1 = s.density_rate()
    assert rel(d1, 3.0 * d0) < 1e-12      # dρ/dt is linear in the velocities


def test_velocity_difference_ghost_reads_the_wall_velocity():
    s = block_solver(6, backend="numpy", wall="touching")
    s.derivatives()
    ctx = s.ctx
    fs = ctx.pairs["fs"]
    P = s.particles
    ref = P.v[fs.i] - ctx.wall_velocity()[fs.j]
    assert np.array_equal(ctx.velocity_difference(fs, ghost=True), ref)
    assert np.array_equal(ctx.velocity_difference(fs), P.v[fs.i] - P.v[fs.j])


def test_laminar_viscosity_reads_the_shared_velocity_gather_and_conserves_momentum(monkeypatch):
    """The NumPy path's laminar term takes its pair velocities from the context's one gather
    (``StepContext.velocity_difference``), adds to the same result as the numba pass, and is momentum
    conserving; its formula is checked against a literal double loop in tests/test_core_forces.py."""
    calls = []
    real = StepContext.velocity_difference

    def counting(self, *a, **k):
        calls.append(1)
        return real(self, *a, **k)
    monkeypatch.setattr(StepContext, "velocity_difference", counting)
    block_solver(7, backend="numpy").derivatives()
    without = len(calls)
    s = block_solver(7, backend="numpy", extra_forces=[LaminarViscosity(1e-3)])
    acc, _ = s.derivatives()
    with_laminar = len(calls) - without
    assert with_laminar == without + 1                    # the laminar term read the shared pair velocities once
    f = s.n_fluid
    total = (s.particles.m[:f, None] * acc[:f]).sum(axis=0)
    scale = np.abs(s.particles.m[:f, None] * acc[:f]).sum()
    assert np.abs(total).max() < 1e-12 * scale
    pytest.importorskip("numba")
    ref, _ = block_solver(7, backend="numba", extra_forces=[LaminarViscosity(1e-3)]).derivatives()
    np.testing.assert_allclose(acc, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_a_subclass_with_its_own_accelerate_is_not_fused():
    class Half(PressureGradient):
        def accelerate(self, ctx, acc):
            before = acc.copy()
            super().accelerate(ctx, acc)
            acc[:] = before + 0.5 * (acc - before)

    s = block_solver(5, backend="numpy", extra_forces=[Half()])
    assert s._gradient_forces() == tuple(f for f in s.forces if type(f) in (PressureGradient, ArtificialViscosity))
    acc, _ = s.derivatives()
    ref = block_solver(5, backend="numpy")
    ref.fuse_gradient_forces = False
    acc_r, _ = ref.derivatives()
    pr = block_solver(5, backend="numpy")
    pr.forces = [pr.forces[0]]                               # pressure alone
    acc_p, _ = pr.derivatives()
    assert rel(acc, acc_r + 0.5 * acc_p) < 1e-12
    assert isinstance(s.ctx, StepContext)


def test_sorted_index_gather_equals_take_and_follows_rebuilds():
    from sphlab.neighbours import SortedIndex
    rng = np.random.default_rng(5)
    i = np.sort(rng.integers(0, 50, 400))
    a = rng.random(50)
    si = SortedIndex(i)
    assert np.array_equal(si.gather(a), a[i])
    assert np.array_equal(si[::2].gather(a), a[i[::2]])     # a derived array is not marked sorted: take()
    s = block_solver(8, backend="numpy")
    s.derivatives()
    nb = s.neighbours
    dx_before = s.ctx.pairs["ff"].dx.copy()
    nb.build(s.particles.x, s.n_fluid)          # new candidate arrays: the cached runs must follow
    pg = nb.geometry(s.particles.x, s.kernel, "ff")
    ref = s.particles.x[pg.i] - s.particles.x[pg.j]
    assert np.array_equal(pg.dx, ref)
    assert np.array_equal(np.sort(np.abs(dx_before).ravel()), np.sort(np.abs(pg.dx).ravel()))


@pytest.mark.parametrize("alpha,beta", [(1.0, 0.0), (0.5, 2.0)])
def test_artificial_viscosity_coefficient_is_eq_11(alpha, beta):
    s = block_solver(6, backend="numpy")
    s.derivatives()
    ctx, P, h = s.ctx, s.particles, s.kernel.h
    pg = ctx.pairs["ff"]
    vr = np.sum((P.v[pg.i] - P.v[pg.j]) * pg.dx, axis=1)
    mu = h * vr / (pg.r ** 2 + 0.01 * h * h)
    cbar = 0.5 * (ctx.c[pg.i] + ctx.c[pg.j])
    rbar = 0.5 * (P.rho[pg.i] + P.rho[pg.j])
    ref = np.where(vr < 0, (-alpha * cbar * mu + beta * mu * mu) / rbar, 0.0)
    got = ArtificialViscosity(alpha, beta).coefficient(ctx, "ff", pg)
    assert (vr < 0).any() and (vr > 0).any()
    assert rel(got, ref) < 1e-12


# --- float32 pair precision (Solver(precision="float32"), NumPy path) -------------------------------

@pytest.mark.parametrize("wall", [None, "touching"])
@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c2"])
def test_float32_pair_precision_gives_float64_accelerations_to_1e6(wall, kernel):
    a = block_solver(12, kernel=kernel, backend="numpy", wall=wall)
    b = block_solver(12, kernel=kernel, backend="numpy", wall=wall, precision="float32")
    assert b.backend == "numpy" and b.neighbours.dtype == np.float32
    acc_a, dr_a = a.derivatives(rho_kick=1e-7)
    acc_b, dr_b = b.derivatives(rho_kick=1e-7)
    f = slice(0, a.n_fluid)
    assert acc_b.dtype == np.float64 and dr_b.dtype == np.float64   # per-particle sums stay float64
    assert 0 < rel(acc_b[f], acc_a[f]) < 1e-6                          # rounded, not the same code path twice
    assert rel(dr_b[f], dr_a[f]) < 1e-6


def test_float32_pair_quantities_are_float32_and_state_float64():
    s = block_solver(8, backend="numpy", precision="float32")
    s.derivatives()
    pg, ctx = s.ctx.pairs["ff"], s.ctx
    for a in (pg.dx, pg.r2, pg.r, pg.F, ctx.velocity_difference(pg), ctx.velocity_dot_separation(pg),
              ctx.gather_i(pg, s.particles.rho), ctx.gather_j(pg, s.particles.rho)):
        assert a.dtype == np.float32
    for a in (s.particles.x, s.particles.v, s.particles.rho):
        assert a.dtype == np.float64


def test_float32_run_tracks_float64_over_200_steps():
    """A wall-bounded block: positions stay within 1e-5 L0 and densities within 1e-6 after 200 steps."""
    a = block_solver(16, backend="numpy", wall="touching")
    b = block_solver(16, backend="numpy", wall="touching", precision="float32")
    a.run(n_steps=200)
    b.run(n_steps=200)
    f = slice(0, a.n_fluid)
    moved = np.abs(a.particles.x[f] - block_solver(16, backend="numpy", wall="touching").particles.x[f]).max()
    dx = np.abs(a.particles.x[f] - b.particles.x[f]).max()
    assert moved > 1e-3 * 2.5e-5          # the particles did move
    assert dx < 1e-5 * 2.5e-5
    assert np.abs(a.particles.rho[f] / b.particles.rho[f] - 1).max() < 1e-6


def test_precision_errors_name_the_parameter():
    from sphlab.errors import ParameterError
    with pytest.raises(ParameterError, match="precision"):
        block_solver(4, backend="numpy", precision="float16")
    with pytest.raises(ParameterError, match="precision='float32'.*numba"):
        block_solver(4, backend="numba", precision="float32")
    assert block_solver(4, backend="auto", precision="float32").backend == "numpy"


def test_compress_runs_equals_boolean_selection_with_its_runs():
    from sphlab.neighbours import SortedIndex
    rng = np.random.default_rng(5)
    a = np.sort(rng.integers(0, 40, 2000))
    for p_keep in (0.0, 0.02, 0.5, 1.0):
        keep = rng.random(a.size) < p_keep
        got = SortedIndex(a).compress_runs(keep)
        ref = SortedIndex(a[keep])
        assert np.array_equal(got, ref)
        for x, y in zip(got.segments, ref.segments):      # runs left empty are dropped
            assert np.array_equal(x, y)
        v = rng.random(40)
        assert np.array_equal(got.gather(v), v[a[keep]])


def test_gaussian_factor_from_r2_and_its_support_check():
    from sphlab.kernels import make_kernel
    from sphlab.neighbours import _gaussian_factor
    k = make_kernel("gaussian", 1e-4, 2)
    r = np.array([0.0, 0.5e-4, 1e-4, 2.9e-4, 3.01e-4, 3.5e-4])
    f = _gaussian_factor(k, r * r)
    ref = np.where(r < k.support, k.derivative(np.maximum(r, 1e-30)) / np.maximum(r, 1e-30), 0.0)
    ref[0] = -2.0 * k.sigma / k.h ** 2 * 1.0                # the r → 0 limit
    assert np.allclose(f, ref, rtol=1e-12, atol=0)
    assert f[-1] == 0 and f[-2] == 0
    inside = _gaussian_factor(k, (r * r)[:4], within_support=True)
    assert np.array_equal(inside, f[:4])


@pytest.mark.parametrize("scene, params", [("droplet", {"side": 5e-4}),
                                           ("sessile", {"L0": 5e-5, "area": 0.6e-6})])
def test_float32_pair_precision_in_the_wetting_scenes(scene, params, monkeypatch):
    """Pairwise force, wall repulsion and summation density in float32: accelerations within 1e-6."""
    from sphlab.scenes import get_scene
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    a = get_scene(scene)(**params).build()
    b = get_scene(scene)(**params).build()
    b.neighbours.dtype = np.float32
    acc_a, _ = a.derivatives()
    acc_b, _ = b.derivatives()
    f = slice(0, a.n_fluid)
    assert b.ctx.pairs["ff"].dx.dtype == np.float32
    assert 0 < rel(acc_b[f], acc_a[f]) < 1e-6


def test_scatter_gradient_same_with_or_without_a_formed_gradW():
    """scatter_gradient uses ∇W when a force formed it already, (s·F)·dx otherwise: the same sums."""
    from sphlab._scatter import scatter_gradient
    from sphlab.kernels import make_kernel
    from sphlab.neighbours import PairGroup
    rng = np.random.default_rng(2)
    n, m = 30, 200
    i = np.sort(rng.integers(0, n, m))
    j = rng.integers(0, n, m)
    dx = rng.normal(0.0, 1e-3, (m, 2))
    kern = make_kernel("gaussian", 1.5e-3, 2)
    s = rng.normal(size=m)
    out = []
    for form in (False, True):
        pg = PairGroup("ff", i, j, np.asfortranarray(dx), None, kern, r2=np.einsum("ij,ij->i", dx, dx))
        if form:
            pg.gradW
        assert pg.has_gradW == form
        a = np.zeros((n, 2))
        scatter_gradient(a, pg, s, 2.0, 3.0, True)
        out.append(a)
    np.testing.assert_allclose(out[0], out[1], rtol=1e-12, atol=1e-12 * np.abs(out[1]).max())
    assert np.abs(out[0]).max() > 0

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

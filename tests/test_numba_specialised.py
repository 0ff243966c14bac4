"""The numba engine's lean 2D pass for the weakly-compressible core equals the general fused pass."""
import numpy as np
import pytest

pytest.importorskip("numba")

from sphlab import Solver, TaitEOS, TimeStep, make_kernel  # noqa: E402
from sphlab.bench import block_solver  # noqa: E402
from sphlab.forces import ArtificialViscosity, LaminarViscosity, PressureGradient  # noqa: E402


def _ran(solver, prefix):
    return any(k.startswith(prefix) for k in solver.engine.calls)


def _pair(**kw):
    a = block_solver(12, backend="numba", **kw)
    b = block_solver(12, backend="numba", **kw)
    b.engine.specialise = False
    return a, b


@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c2"])
def test_lean_pass_is_bit_identical_over_steps(kernel):
    a, b = _pair(kernel=kernel)
    a.run(n_steps=20)
    b.run(n_steps=20)
    for name in ("x", "v", "rho", "p"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
    assert _ran(a, "wcsph2d:ff:") and not _ran(a, "force:")
    assert _ran(b, "force:ff:") and not _ran(b, "wcsph2d")


@pytest.mark.parametrize("forces", [lambda: [ArtificialViscosity(0.7, 1.5)],
                                    lambda: [PressureGradient(), ArtificialViscosity(0.7, 1.5)],
                                    lambda: [PressureGradient()]])
def test_lean_pass_each_term_alone_and_with_beta(forces):
    P = block_solver(10, backend="numpy").particles
    out = []
    for spec in (True, False):
        s = Solver(P.copy(), make_kernel("gaussian", 3 * 2.5e-5, 2), forces(), TaitEOS(1000.0, 3.0),
                   density="continuity", timestep=TimeStep(fixed=4.15e-7), backend="numba")
        s.engine.specialise = spec
        out.append(s.derivatives(rho_kick=1e-7))
        assert _ran(s, "wcsph2d") == spec
    (acc_a, dr_a), (acc_b, dr_b) = out
    assert np.abs(acc_b).max() > 0
    assert np.array_equal(acc_a, acc_b) and np.array_equal(dr_a, dr_b)


def test_lean_pass_is_not_used_where_it_does_not_apply():
    # a laminar viscosity is not in the lean pass; fluid-solid pairs and 3D take the general pass too
    s = block_solver(10, backend="numba", extra_forces=[LaminarViscosity(1e-3)])
    s.run(n_steps=3)
    # no lean pass evaluates the pressure (force 0) here, with or without the laminar term: one that left the
    # laminar term out (key [0, 1, 3]) would also be caught
    assert _ran(s, "force:ff:") and not _ran(s, "wcsph2d:ff:[0")
    w = block_solver(10, backend="numba", wall="touching")
    w.run(n_steps=3)
    assert _ran(w, "force:fs:") and not _ran(w, "wcsph2d:fs")
    s3 = block_solver(5, backend="numba", dim=3)
    s3.run(n_steps=3)
    assert not _ran(s3, "wcsph2d")

"""One way to add a force to any scene: ``scene.add_force(force)``, in ``describe()``, changing the result."""
from __future__ import annotations

import numpy as np
import pytest

from sphlab.errors import ParameterError, ParameterTypeError
from sphlab.forces.base import Force
from sphlab.forces.pairwise import PairwiseForce
from sphlab.scenes import REGISTRY, get_scene


class Push(Force):
    """A uniform body acceleration ``a`` (m/s²) on every fluid particle."""

    groups = ()

    def __init__(self, a) -> None:
        self.a = np.asarray(a, dtype=float)

    def accelerate(self, ctx, acc: np.ndarray) -> None:
        acc[ctx.fluid] += self.a

    def __repr__(self) -> str:
        return f"Push(a={self.a.tolist()} m/s^2)"


#: a tiny run of every built-in scene, the push (m/s², along x) and a measured quantity it must change
CASES = {
    "droplet": ({"L0": 5e-5, "side": 6e-4, "damping": 0.0, "bulk_depth": 1.0, "measure_start": 2e-5,
                 "t_end": 4e-5}, 1e4, "max_speed"),
    "sessile": ({"L0": 5e-5, "area": 3e-7, "measure_start": 5e-5, "t_end": 1e-4, "sample_every": 5}, 1e4,
                "max_speed"),
    "sessile3d": ({"L0": 5e-5, "radius": 2.5e-4, "damp_end": 5e-5, "measure_start": 5e-5, "t_end": 1e-4,
                   "sample_every": 5}, 1e4, "max_speed"),
    "hydrostatic": ({"L0": 0.05, "width": 0.3, "height": 0.3, "t_end": 0.02}, 5.0, "max_speed"),
    "poiseuille": ({"n_across": 8, "n_along": 8, "t_end": 0.05}, 2e-4, "v_max_measured"),
    "dambreak": ({"n_a": 6, "tank_length": 2.0, "T_compare": 0.9, "t_end": 0.05}, 20.0, "front_max_rel_error"),
    "kolmogorov": ({"n": 18, "measure_start": 5e-5, "t_end": 1e-4, "sample_every": 5}, 1e3, "mean_vx"),
    "capillary": ({"preset": "tiny", "relax_time": 0.0, "start": "relaxed", "cache": "none", "t_end": 5e-4,
                   "sample_dt": 5e-5}, 1e3, "v_t"),
}


def _scene(name: str, push: float | None = None):
    params, a, _ = CASES[name]
    scene = get_scene(name)(**params)
    if push is not None:
        dim = 3 if name == "sessile3d" else 2
        scene.add_force(Push([push] + [0.0] * (dim - 1)))
    return scene


def test_every_built_in_scene_is_covered():
    get_scene("droplet")
    assert set(CASES) == set(REGISTRY)


@pytest.mark.parametrize("name", sorted(CASES))
def test_an_added_force_is_in_describe_and_changes_the_result(name, monkeypatch):
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    _, a, key = CASES[name]
    plain = _scene(name).run().measured
    pushed_scene = _scene(name, a)
    res = pushed_scene.run()
    assert "Push(a=" in pushed_scene.solver.describe()
    assert pushed_scene.added_forces and isinstance(pushed_scene.added_forces[0], Push)
    before, after = plain[key], res.measured[key]
    assert np.isfinite(before) and np.isfinite(after)
    assert abs(after - before) > 0.01 * max(abs(before), abs(after)), (key, before, after)


@pytest.mark.parametrize("name", sorted(set(CASES) - {"capillary"}))
def test_a_forces_override_is_honoured(name):
    cls = get_scene(name)
    dim = 3 if name == "sessile3d" else 2

    class WithPush(cls):
        def forces(self):
            return super().forces() + [Push([1.0] + [0.0] * (dim - 1))]

    assert "Push(a=" in WithPush(**CASES[name][0]).build().describe()


def test_what_a_scene_cannot_take_is_refused_in_one_line():
    drop = _scene("droplet")
    with pytest.raises(ParameterTypeError, match="Force instance"):
        drop.add_force("gravity")
    f = Push([1.0, 0.0])
    drop.add_force(f)
    with pytest.raises(ParameterError, match="already added") as exc:
        drop.add_force(f)
    assert "\n" not in str(exc.value)
    assert drop.added_forces == (f,)

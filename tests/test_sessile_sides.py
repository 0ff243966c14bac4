"""The sessile record's left and right angles: each from its own side of the drop, not one circle's two ends."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from sphlab.particles import lattice
from sphlab.scenes.sessile import AngleRecorder, Sessile

L0 = 2.5e-5


def _two_sided_drop(theta_left: float, theta_right: float, height: float, rng) -> np.ndarray:
    """Liquid positions (m): for x < 0 a circular cap of contact angle ``theta_left`` (deg), for x > 0 one of
    ``theta_right``, both of apex height ``height`` at x = 0 (a smooth join), on the wall y = 0."""
    caps = []
    for theta in (theta_left, theta_right):
        t = math.radians(theta)
        a = height / math.tan(0.5 * t)              # half-base of a cap of this angle and height
        R = a / math.sin(t)
        caps.append((R, -R * math.cos(t), a))
    half = max(c[2] for c in caps) + 2 * L0
    x = lattice([-half, 0.0], [half, height + L0], L0)
    R = np.where(x[:, 0] < 0, caps[0][0], caps[1][0])
    yc = np.where(x[:, 0] < 0, caps[0][1], caps[1][1])
    x = x[x[:, 0] ** 2 + (x[:, 1] - yc) ** 2 <= R ** 2]
    return x + rng.uniform(-0.1 * L0, 0.1 * L0, x.shape)


def test_left_and_right_come_from_each_side_and_angle_from_the_one_circle():
    rng = np.random.default_rng(7)
    liquid = _two_sided_drop(60.0, 100.0, 24 * L0, rng)
    solid = Sessile(area=liquid.shape[0] * L0 ** 2, substrate_width=4e-3).substrate().x
    x = np.vstack([liquid, solid])
    solver = SimpleNamespace(particles=SimpleNamespace(x=x, v=np.zeros_like(x)), n_fluid=liquid.shape[0], t=0.0)
    s = AngleRecorder(L0, 0.0, 3.0, 0.0, 1).measure(solver)
    assert abs(s["left"] - 60.0) < 4.0 and abs(s["right"] - 100.0) < 4.0
    # the paper's one circle sees neither side: its angle lies between them
    assert s["left"] + 8.0 < s["angle"] < s["right"] - 8.0

"""The droplet's liquid check: a radial density profile by counting particles in rings of one spacing."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.measure.surface import (LIQUID_GAP_TOL, LIQUID_RING_TOL, drop_shape, liquid_check,
                                   radial_density_profile)
from sphlab.particles import jitter, lattice

L0 = 2.5e-5
RHO0 = 1000.0
MASS = RHO0 * L0 ** 2


def lattice_drop(radius_L0: float = 25.0, jitter_L0: float = 0.2, seed: int = 3) -> np.ndarray:
    R = radius_L0 * L0
    x = lattice([-R - L0, -R - L0], [R + L0, R + L0], L0)
    x = x[np.sum(x * x, axis=1) <= R * R]
    return jitter(x, jitter_L0 * L0, np.random.default_rng(seed)) if jitter_L0 else x


def shelled_drop(radius_L0: float = 25.0, shell_gap_L0: float = 2.5, seed: int = 3) -> np.ndarray:
    """Concentric shells ``shell_gap_L0`` apart holding the particles of a full disc (same mean density)."""
    rng = np.random.default_rng(seed)
    radii = np.arange(shell_gap_L0, radius_L0, shell_gap_L0) * L0
    pts = [np.zeros((1, 2))]
    for r in radii:
        # the area between this shell and the next lumped onto it: the particles of a uniform disc, condensed
        n = int(round(2 * np.pi * r * shell_gap_L0 * L0 / L0 ** 2))
        a = rng.uniform(0, 2 * np.pi) + np.linspace(0, 2 * np.pi, n, endpoint=False)
        pts.append(np.c_[r * np.cos(a), r * np.sin(a)] + rng.normal(0, 0.05 * L0, (n, 2)))
    return np.vstack(pts)


def check(x):
    shape = drop_shape(x, L0)
    return shape, liquid_check(x, MASS, shape["center"], shape["radius"], L0, RHO0)


@pytest.mark.parametrize("jit", [0.0, 0.2, 0.3])
def test_lattice_drop_is_liquid(jit):
    _, c = check(lattice_drop(jitter_L0=jit))
    assert c["liquid"] is True
    assert c["empty_rings"] == 0
    assert c["message"] == ""
    assert 0.8 < c["density_ring_min"] <= 1.0 <= c["density_ring_max"] < 1.2
    assert c["density_ring_dev"] <= LIQUID_RING_TOL
    assert c["paired_share"] == 0.0


def test_a_surface_layer_come_off_the_drop_fails_though_the_inside_is_even():
    """A dense shell of surface particles 2.5 L0 outside an even disc (what a soft long-range pair force makes of the
    surface, docs/model.md §6g): the rings inside are even, the gap between them and the shell is not a liquid's."""
    inner = lattice_drop(24.0, jitter_L0=0.2)
    R = 26.5 * L0
    a = np.linspace(0, 2 * np.pi, int(2 * np.pi * 26.5 / 0.5), endpoint=False)      # a shell of particles 0.5 L0 apart
    x = np.vstack([inner, np.c_[R * np.cos(a), R * np.sin(a)]])
    _, c = check(x)
    assert c["liquid"] is False and c["surface_gap"] is True
    assert c["surface_ring_min"] < LIQUID_GAP_TOL and c["paired_share"] == 0.0
    assert "gap under the surface" in c["message"]
    _, plain = check(lattice_drop(26.5, jitter_L0=0.2))
    assert plain["surface_gap"] is False and plain["surface_ring_min"] > 0.5


def test_shelled_drop_fails_though_it_is_round():
    x = shelled_drop()
    shape, c = check(x)
    assert shape["circularity"] > 0.99          # the outline cannot tell
    assert c["liquid"] is False
    assert c["empty_rings"] > 0
    assert c["density_ring_min"] == 0.0
    assert c["density_ring_max"] > 1.5
    assert "empty" in c["message"] and "\n" not in c["message"]


def test_profile_counts_mass_per_ring_area():
    x = lattice_drop(jitter_L0=0.0)
    prof = radial_density_profile(x, MASS, [0.0, 0.0], L0, r_max=20 * L0)
    edges = prof["edges"]
    assert edges[0] == 0.0 and edges[1] == pytest.approx(3 * L0) and edges[-1] <= 20 * L0 + 1e-15
    assert np.allclose(np.diff(edges[1:]), L0)
    r = np.hypot(x[:, 0], x[:, 1])
    k = 5
    n = np.sum((r >= edges[k]) & (r < edges[k + 1]))
    assert prof["count"][k] == n
    assert prof["rho"][k] == pytest.approx(n * MASS / (np.pi * (edges[k + 1] ** 2 - edges[k] ** 2)))
    # per-particle masses: doubling one ring's masses doubles its density only
    m = np.full(len(x), MASS)
    m[(r >= edges[k]) & (r < edges[k + 1])] *= 2
    prof2 = radial_density_profile(x, m, [0.0, 0.0], L0, r_max=20 * L0)
    assert prof2["rho"][k] == pytest.approx(2 * prof["rho"][k])
    assert np.allclose(np.delete(prof2["rho"], k), np.delete(prof["rho"], k))


def test_a_denser_drop_is_still_a_liquid_and_reports_its_density():
    x = lattice_drop(jitter_L0=0.2) * 0.9          # uniformly compressed: ρ = ρ0/0.81
    _, c = check(x)
    assert c["liquid"] is True
    assert c["density_ring_min"] > 1.0


def test_bad_input_is_refused_in_one_line():
    x = lattice_drop()
    with pytest.raises(ParameterError, match="spacing"):
        radial_density_profile(x, MASS, [0, 0], -L0, r_max=10 * L0)
    with pytest.raises(ParameterError, match="r_max"):
        radial_density_profile(x, MASS, [0, 0], L0, r_max=2 * L0)
    with pytest.raises(ParameterError, match="tol"):
        liquid_check(x, MASS, [0, 0], 20 * L0, L0, RHO0, tol=1.5)


def test_tiny_drop_gives_no_verdict():
    x = lattice_drop(radius_L0=5.0)
    _, c = check(x)
    assert c["liquid"] is None and "too small" in c["message"]


def test_droplet_scene_reports_and_warns():
    """The droplet's measure runs the check: a drop started as shells (a few steps) is flagged, with one warning."""
    from sphlab.scenes.droplet import Droplet

    class ShelledStart(Droplet):
        def positions(self):
            return shelled_drop(radius_L0=22.0)

    class LatticeStart(Droplet):
        def positions(self):
            return lattice_drop(radius_L0=22.0)

    short = {"measure_start": 0.0, "t_end": 3e-6, "sample_every": 1}
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = ShelledStart(**short).run().measured
    assert out["liquid"] is False
    assert out["density_ring_min"] == 0.0
    msgs = [str(m.message) for m in w if "not a liquid" in str(m.message)]
    assert len(msgs) == 1 and "\n" not in msgs[0]
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = LatticeStart(**short).run().measured
    assert out["liquid"] is True
    assert not [m for m in w if "not a liquid" in str(m.message)]


def test_droplet_too_small_for_rings_reports_no_verdict():
    from sphlab.scenes.droplet import Droplet
    out = Droplet(side=3e-4, damping=0.0, measure_start=0.0, t_end=3e-6, sample_every=1).run().measured
    assert "liquid" not in out and "density_ring_min" not in out
    assert np.isfinite(out["circularity"])


def test_paired_particles_fail_though_the_rings_are_even():
    """A lattice drop whose particles sit in pairs 0.2 L0 apart: every ring even, and still no liquid."""
    R, a = 25 * L0, np.sqrt(2.0) * L0                      # a lattice of half the density, each site doubled
    x = jitter(lattice([-R - a, -R - a], [R + a, R + a], a), 0.2 * a, np.random.default_rng(5))
    x = x[np.sum(x * x, axis=1) <= R * R]
    xx = np.vstack([x, x + np.array([0.2 * L0, 0.0])])     # the mean density of the L0 lattice, in pairs
    shape, c = check(xx)
    assert c["density_ring_dev"] <= LIQUID_RING_TOL and c["empty_rings"] == 0
    assert c["paired_share"] == pytest.approx(1.0)
    assert c["liquid"] is False and "paired" in c["message"]
    # the same pairs an earlier moment: they held, and still count
    held = liquid_check(xx, MASS, shape["center"], shape["radius"], L0, RHO0, x_before=xx + 0.1 * L0)
    assert held["paired_share"] == pytest.approx(1.0) and held["liquid"] is False
    assert "the same one earlier too" in held["message"]
    # earlier, each particle stood by another partner (its pair's mate one site over): passing pairs, none held
    before = np.vstack([x, np.roll(x, 1, axis=0) + np.array([0.2 * L0, 0.0])])
    passing = liquid_check(xx, MASS, shape["center"], shape["radius"], L0, RHO0, x_before=before)
    assert passing["paired_share"] == 0.0 and passing["paired_share_state"] == pytest.approx(1.0)
    with pytest.raises(ParameterError, match="x_before"):
        liquid_check(xx, MASS, shape["center"], shape["radius"], L0, RHO0, x_before=xx[:10])


def test_pair_persistence_keeps_bound_pairs_and_lets_passing_ones_go(monkeypatch):
    """``benchmarks/pair_persistence.py``: a pair that stays within the pairing gap is kept at every lag; a pair
    that comes that close once and parts is not (``pairs_kept`` counts the pairs of a frame still paired with the
    same partner ``lag`` frames later)."""
    from pathlib import Path
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from pair_persistence import persistence
    rng = np.random.default_rng(5)
    base = lattice([0.0, 0.0], [20 * L0, 20 * L0], L0)
    n = base.shape[0]
    frames = []
    for k in range(4):
        x = base + rng.uniform(-0.05, 0.05, base.shape) * L0
        x[1] = x[0] + [0.2 * L0, 0.0]                     # bound: 0.2 L0 from particle 0 in every frame
        x[3] = x[2] + [0.2 * L0, 0.0] if k == 0 else x[3]  # passing: that close in the first frame only
        frames.append((k * 1e-5, x))
    res = persistence(frames, L0)
    assert res["frames"] == 4 and res["dt_frame"] == pytest.approx(1e-5)
    assert res["paired_share_max"] == pytest.approx(4 / n) and res["paired_share_median"] == pytest.approx(2 / n)
    # lag 1: frame 0's four paired particles keep two; frames 1 and 2 keep both of theirs: 6 of 8
    assert res["lags"][1]["pairs_kept"] == pytest.approx(6 / 8)
    assert res["lags"][2]["pairs_kept"] == pytest.approx(4 / 6)
    assert 3 in res["lags"] and 5 not in res["lags"]     # no lag as long as the frames
    assert 0.0 < res["lags"][1]["nearest_unchanged"] <= 1.0

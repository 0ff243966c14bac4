"""Sessile drop (paper §3.1, Fig. 4): a physical static angle, θs(α2), no penetration.

CI-sized: 0.6 mm² drops (≈ 960 liquid particles) at the paper's resolution
(L0 = 25 µm, h = 3 L0), 3 ms of simulated time, angles averaged over the
window 2.5–3 ms (:data:`sphlab.studies.calibrate.SESSILE_PRESET`).
"""
import numpy as np
import pytest

from sphlab.studies.calibrate import SESSILE_PRESET
from sphlab.errors import ParameterError
from sphlab.scenes.sessile import Sessile


class PenetrationWatch:
    """Callback run every step: the lowest liquid particle above the substrate face (the last axis
    is "up"), and the closest liquid–solid distance (m)."""

    def __init__(self):
        self.min_y = np.inf
        self.min_dist = np.inf
        self.steps = 0

    def __call__(self, solver):
        P = solver.particles
        nf = solver.n_fluid
        self.min_y = min(self.min_y, float(P.x[:nf, -1].min()))
        fs = solver.ctx.pairs.get("fs") if solver.ctx is not None else None
        if fs is not None and len(fs):
            self.min_dist = min(self.min_dist, float(fs.r.min()))
        self.steps += 1


def _run(**kw):
    sc = Sessile(**{**SESSILE_PRESET, **kw})
    watch = PenetrationWatch()
    solver = sc.build()
    obs = sc.observers(solver)
    solver.run(t_end=sc.p.t_end, callbacks=[*obs, watch])
    m = sc.measure(solver)
    m["settled"], m["settling_warnings"] = sc.assess(solver, m)
    m["watch"] = watch
    m["solid_spacing"] = sc.p.wall_spacing * sc.p.L0
    return m


@pytest.fixture(scope="module")
def runs():
    return {"semicircle": _run(start="semicircle"), "rectangle": _run(start="rectangle"),
            "receding": _run(start="rectangle", aspect=8.0),
            "a1e-4": _run(alpha2=1e-4), "a3.5e-4": _run(alpha2=3.5e-4)}


def test_angle_does_not_depend_on_the_start(runs):
    s, r = runs["semicircle"], runs["rectangle"]
    print(f"semicircle {s['angle']:.1f} ± {s['angle_std']:.1f} deg, rectangle {r['angle']:.1f} ± "
          f"{r['angle_std']:.1f} deg, window {s['window']}")
    assert abs(s["angle"] - r["angle"]) <= 12.0
    # both are settled: the samples of the window stay within a few degrees
    assert s["angle_max"] - s["angle_min"] < 6.0 and r["angle_max"] - r["angle_min"] < 6.0
    # and the semicircle's contact line did move (its start is 90 degrees)
    assert abs(s["angle"] - 90.0) > 5.0


def test_a_receding_start_settles_near_the_advancing_ones(runs):
    # the aspect-2 rectangle spreads like the semicircle (its cap on its own base would be at 100.5 deg); a flat
    # aspect-8 start (base 2.19 mm, a 40.1 deg cap) must recede: measured 64.4 deg against the semicircle's 70.6
    s, r = runs["semicircle"], runs["receding"]
    print(f"semicircle {s['angle']:.1f} deg (base {s['base_width'] * 1e3:.2f} mm), aspect-8 start "
          f"{r['angle']:.1f} deg (base {r['base_width'] * 1e3:.2f} mm)")
    assert r["base_width"] < 2.19e-3 - 0.5e-3                      # its contact lines receded
    assert abs(s["angle"] - r["angle"]) <= 12.0
    assert r["angle_max"] - r["angle_min"] < 6.0


def test_angle_decreases_with_alpha2(runs):
    th = [runs["a1e-4"]["angle"], runs["a3.5e-4"]["angle"], runs["semicircle"]["angle"]]
    print("theta(alpha2 = 1e-4, 3.5e-4, 5.69e-4) =", [round(t, 1) for t in th])
    assert th[0] > th[1] > th[2]
    assert th[0] - th[2] >= 50.0


def test_the_shipped_contact_angle_table_is_what_the_scene_measures(runs):
    """The shipped θs(α2) table (`calibrate contact-angle`, the same protocol) holds at today's code: the CI
    drops at α2 = 1e-4, 3.5e-4 (between two table points) and 5.69e-4 J land on it, and the flat start within
    4° of its documented 67.0° — a drift of the model, not only a reversed trend, fails here."""
    from sphlab.studies.calibrate import CONTACT_ANGLE_TABLE, _table_for
    tab = _table_for(CONTACT_ANGLE_TABLE, 2.5e-5, 7.5e-5)
    a2, theta = np.asarray(tab["alpha2"]), np.asarray(tab["theta"])
    for key, alpha2 in (("a1e-4", 1e-4), ("semicircle", 5.69e-4)):
        assert runs[key]["angle"] == pytest.approx(float(theta[np.isclose(a2, alpha2)][0]), abs=1.0), key
    lo, hi = sorted(theta[np.searchsorted(a2, 3.5e-4) - 1: np.searchsorted(a2, 3.5e-4) + 1])
    assert lo - 1.0 <= runs["a3.5e-4"]["angle"] <= hi + 1.0
    assert runs["rectangle"]["angle"] == pytest.approx(67.0, abs=4.0)


def test_no_liquid_enters_the_solid(runs):
    for name, m in runs.items():
        w = m["watch"]
        assert w.steps > 1000
        assert w.min_y > 0.0, name                                   # never below the substrate face
        assert w.min_dist > 0.5 * m["solid_spacing"], name           # never close to a solid particle


@pytest.fixture(scope="module")
def thermal_runs():
    """The `thermal` wetting model (docs/model.md §6e–6f) at CI size: an advancing and a receding start, and θs(α2)."""
    return {"semicircle": _run(wetting_model="thermal"),
            "receding": _run(wetting_model="thermal", start="rectangle", aspect=4.0),
            "a1e-4": _run(wetting_model="thermal", alpha2=1e-4),
            "a3.5e-4": _run(wetting_model="thermal", alpha2=3.5e-4)}


def test_thermal_model_meets_the_sessile_criteria_at_ci_size(thermal_runs):
    """The criteria (`sphlab run sessile --set wetting_model=thermal --set area=0.6e-6 --set
    start=semicircle|rectangle [--set aspect=4] [--set alpha2=A] --set measure_start=2.5e-3 --set t_end=3e-3
    --json`, 20–25 s each): the semicircle advances, the 4:1 layer (base 1.55 mm) recedes, to angles within the
    hysteresis and, within the samples' spread, in its order; θs falls with α2 by at least 50° from 1e-4 to 5.69e-4 J. The 8:1 layer of this
    area (11 L0 thick) spreads instead (7.9°, §6f): not a start this size can take."""
    r = thermal_runs
    s, q = r["semicircle"], r["receding"]
    print("thermal model, 0.6 mm^2:", {k: round(v["angle"], 1) for k, v in r.items()},
          f"bases {s['base_width'] * 1e3:.3f} / {q['base_width'] * 1e3:.3f} mm")
    assert s["base_width"] > 2 * Sessile(**SESSILE_PRESET).semicircle_radius + 4 * 2.5e-5             # it advanced
    assert q["base_width"] < np.sqrt(4 * 0.6e-6) - 1.5 * 2.5e-5                                  # it receded
    assert abs(s["angle"] - q["angle"]) <= 12.0
    # hysteresis orders them: the receded angle not above the advanced one by more than the samples' spread (one
    # run of the thermostatted liquid each; both settle near one angle, 0.3-2 deg apart at this size)
    assert q["angle"] < s["angle"] + max(s["angle_std"], q["angle_std"])
    for m in (s, q):
        assert m["angle_max"] - m["angle_min"] < 6.0                                            # settled
    th = [r["a1e-4"]["angle"], r["a3.5e-4"]["angle"], s["angle"]]
    assert th[0] > th[1] > th[2] and th[0] - th[2] >= 50.0
    # the smooth wall's rows lie (k + 1/2) s behind its face y = 0: a particle above the face is farther than s/2
    # from the top row, the particle wall's criterion (test_no_liquid_enters_the_solid); measured min 0.13 L0
    for name, m in r.items():
        assert m["watch"].steps > 1000 and m["watch"].min_y > 0.0, name


@pytest.mark.xfail(strict=False, reason="one run of a stochastic model is no reproduction to 1 deg (the table needs "
                   "several seeds): with the thermostat's noise drawn per pair from a key per evaluation, "
                   "th(1e-4 J) = 149.8 deg (table 149.8) but th(5.69e-4 J) = 62.6 deg (table 59.9, made with "
                   "another generator and older NumPy/SciPy/numba)")
def test_thermal_model_angles_reproduce_the_shipped_table(thermal_runs):
    """The same runs against the shipped thermal θs(α2) table (149.8° at 1e-4 J, 59.9° at 5.69e-4 J) and the
    measured 102.2° at 3.5e-4 J, 55.3° from the receding layer."""
    r = thermal_runs
    s, q = r["semicircle"], r["receding"]
    th = [r["a1e-4"]["angle"], r["a3.5e-4"]["angle"], s["angle"]]
    from sphlab.studies.calibrate import CONTACT_ANGLE_TABLE, _table_for
    tab = _table_for(CONTACT_ANGLE_TABLE, 2.5e-5, 7.5e-5, model="thermal")
    a2, theta = np.asarray(tab["alpha2"]), np.asarray(tab["theta"])
    assert th[0] == pytest.approx(float(theta[np.isclose(a2, 1e-4)][0]), abs=1.0)
    assert s["angle"] == pytest.approx(float(theta[np.isclose(a2, 5.69e-4)][0]), abs=1.0)
    assert th[1] == pytest.approx(102.2, abs=3.0) and q["angle"] == pytest.approx(55.3, abs=4.0)


def test_bad_input():
    with pytest.raises(ParameterError, match="alpha2"):
        Sessile(alpha2=-1e-4)
    with pytest.raises(ParameterError, match="eta_star"):
        Sessile(eta_star=-1.0)
    with pytest.raises(ParameterError, match="damp_end"):
        Sessile(damping=1e3, damp_end=7e-3, measure_start=6e-3)
    with pytest.raises(ParameterError, match="substrate_width"):      # narrower than the drop it carries
        Sessile(substrate_width=1e-4)
    with pytest.raises(ParameterError, match=r"exclude_layers.*\[0, 20\]"):
        Sessile(exclude_layers=1000)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured (docs/model.md): the 2.5 mm^2 drop at paper resolution stays pinned: "
                   "semicircle start 84.7 deg, flat (aspect 4) start 53.8 deg, 6 ms; only the CI-sized 0.6 mm^2 drop "
                   "is liquid enough (70.6 / 67.0 deg); under the 'fluid' wetting model the contact lines move but "
                   "the semicircle settles at 73.3 deg and the flat starts at 60.1 (aspect 4) / 53.1 (aspect 8) deg")
def test_paper_resolution_contact_angle():
    """α2 = 5.69e-4 J (Table 1) on the paper's 2.5 mm² drop gives θs in 60°–72°."""
    m = _run(area=2.5e-6, measure_start=5e-3, t_end=6e-3, sample_every=100)
    print(f"theta_s = {m['angle']:.1f} ± {m['angle_std']:.1f} deg over {m['window']}")
    assert 60.0 <= m["angle"] <= 72.0
    assert m["watch"].min_y > 0.0



@pytest.mark.slow
def test_paper_resolution_thermal_model_lands_in_the_papers_window_from_both_starts():
    """The `thermal` wetting model (fluid liquid at u = 0.5 m/s, D = 0.0026, smooth wall at 0.51 L0) on the paper's
    2.5 mm² drop, α2 = 5.69e-4 J, 12 ms (window 10–12 ms): the semicircle advances, the 8:1 layer recedes, both
    settle in 60–72° within 12° of each other, no film (measured 66.4° / 65.8°, docs/model.md §6f; ≈ 10 min
    each)."""
    kw = dict(wetting_model="thermal", area=2.5e-6, measure_start=1.0e-2, t_end=1.2e-2, sample_every=100)
    semi = _run(start="semicircle", **kw)
    flat = _run(start="rectangle", aspect=8.0, **kw)
    for name, m in (("semicircle", semi), ("aspect 8", flat)):
        print(f"thermal model, 2.5 mm^2, {name}: {m['angle']:.1f} ± {m['angle_std']:.1f} deg, base "
              f"{m['base_width'] * 1e3:.2f} mm, film {m['film_particles']}")
        assert 60.0 <= m["angle"] <= 72.0, name
        assert m["film_particles"] == 0 and m["watch"].min_y > 0.0, name
    assert semi["base_width"] > 2.52e-3 + 2.5e-5        # advanced by more than one spacing
    assert flat["base_width"] < 4.47e-3 - 2.5e-5        # receded
    assert abs(semi["angle"] - flat["angle"]) <= 12.0


#: the thermal model with a repulsive core and the liquid's D re-set, its walls at the thermal model's D (docs/model.md
#: §6f), at Table 1's α2; the 8:1 layer recedes over 1.5 mm and is measured later than the semicircle
CORED = dict(wetting_model="thermal_core", area=2.5e-6)
CORED_WINDOWS = {"semicircle": (1.1e-2, 1.4e-2), "rectangle": (1.5e-2, 1.8e-2)}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_paper_resolution_cored_thermal_model_lands_in_the_papers_window_from_both_starts(seed):
    """The `thermal_core` model (`pair_core=0.1`, the liquid's `pair_D=0.002`, the walls' `pair_D_wall=0.0026`) at
    Table 1's α2 = 5.69e-4 J on the paper's 2.5 mm² drop: the semicircle (window 11–14 ms) and the 8:1 layer (15–18
    ms) settle in 60–72° within the paper's 10° hysteresis, no film, no particle in the solid. Measured: seed 1
    64.9° / 65.2°, seed 2 66.6° / 65.2° (docs/model.md §6f); ≈ 11 and 14 min a run."""
    runs = {}
    for start, (t0, t1) in CORED_WINDOWS.items():
        shape = {"aspect": 8.0} if start == "rectangle" else {}
        runs[start] = _run(start=start, seed=seed, measure_start=t0, t_end=t1, **shape, **CORED)
    for name, m in runs.items():
        print(f"cored thermal model, seed {seed}, {name}: {m['angle']:.1f} ± {m['angle_std']:.1f} deg, film "
              f"{m['film_particles']}, settled {m['settled']}")
        assert 60.0 <= m["angle"] <= 72.0, name
        assert m["settled"] and m["film_particles"] == 0 and m["watch"].min_y > 0.0, name
    assert abs(runs["semicircle"]["angle"] - runs["rectangle"]["angle"]) <= 10.0


def test_wetting_model_sets_its_values_unless_given():
    from sphlab.scenes import wetting_model as wm
    s = Sessile(wetting_model="fluid")
    for k, v in wm.MODELS["fluid"].items():
        if k in s.p:                                                     # bulk_depth is the droplet's only
            assert s.p[k] == v
    assert Sessile(wetting_model="fluid", c0=15.0).p.c0 == 15.0         # an explicit value wins
    hot = Sessile(wetting_model="thermal")
    assert hot.p.thermal_speed == 0.5 and hot.p.pair_D == 0.0026 and hot.p.wall_spacing == 0.51
    cored = Sessile(wetting_model="thermal_core")          # the thermal liquid with a core, its walls at thermal's D
    assert cored.p.pair_core == 0.1 and cored.p.pair_D == 0.002 and cored.p.pair_D_wall == hot.p.pair_D
    assert {k: cored.p[k] for k in ("c0", "thermal_speed", "wall_spacing", "wall_model")} == \
        {k: hot.p[k] for k in ("c0", "thermal_speed", "wall_spacing", "wall_model")}
    std = Sessile()
    assert std.p.wetting_model == "standard" and std.p.c0 == wm.C0 and std.p.wall_spacing == wm.WALL_SPACING
    with pytest.raises(ParameterError, match="wetting_model"):
        Sessile(wetting_model="soap")


def test_film_particles_counts_the_first_layers_outside_the_contact_points():
    from sphlab.scenes.sessile import film_particles
    L0 = 2.5e-5
    drop = np.array([[0.0, 0.5 * L0], [1e-4, 0.5 * L0], [0.0, 10 * L0]])
    film = np.array([[-3e-4, 0.5 * L0], [3e-4, 1.5 * L0], [3e-4, 2.5 * L0]])   # the last one is too high
    x = np.vstack([drop, film])
    assert film_particles(x, L0, 0.0, -1.5e-4, 1.5e-4) == 2
    assert film_particles(x, L0, 0.0, -4e-4, 4e-4) == 0


def test_smooth_wall_replaces_the_solid_pair_sums():
    from sphlab.forces import PairwiseForce, WallRepulsion
    from sphlab.forces.planar_wall import PlanarWall
    sc = Sessile(**{**SESSILE_PRESET, "wall_model": "smooth"})
    solver = sc.build()
    kinds = {type(f) for f in solver.forces}
    assert PlanarWall in kinds and WallRepulsion not in kinds
    pair = next(f for f in solver.forces if isinstance(f, PairwiseForce))
    assert pair.alpha2 == 0.0 and pair.groups == ("ff",)
    assert "fs" not in solver.neighbours.groups                # no fluid-solid pair search at all
    wall = next(f for f in solver.forces if isinstance(f, PlanarWall))
    assert wall.alpha2 == sc.p.alpha2 and wall.layers == sc.substrate_layers()
    assert wall.spacing == pytest.approx(sc.p.wall_spacing * sc.p.L0)


@pytest.mark.parametrize("wall_model", ["smooth", "particles"])
def test_a_wall_d_of_its_own_is_the_wall_potential_with_that_d(wall_model):
    """``pair_D_wall`` gives the liquid–solid pairs Eq. 13 with that D (C/D kept): the walls' accelerations on a
    drop whose liquid has D = 0.002 and whose walls have 0.0026 equal those with D = 0.0026 throughout, while the
    liquid–liquid force keeps the liquid's D; pair_D_wall = 0 is the liquid's D."""
    from sphlab import Solver
    from sphlab.forces import PairwiseForce
    from sphlab.forces.planar_wall import PlanarWall
    pick = PlanarWall if wall_model == "smooth" else PairwiseForce

    def wall_acc(**kw):
        # alpha1 = 0: under particle walls the pair force is then its liquid-solid pairs alone
        s = Sessile(**{**SESSILE_PRESET, "wall_model": wall_model, "alpha1": 0.0, **kw}).build()
        only = Solver(s.particles, s.kernel, [f for f in s.forces if isinstance(f, pick)], s.eos, backend="numpy")
        return only.derivatives()[0][:s.n_fluid]

    own, ref = wall_acc(pair_D=0.002, pair_D_wall=0.0026), wall_acc(pair_D=0.0026)
    assert np.abs(ref).max() > 0
    np.testing.assert_allclose(own, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_array_equal(wall_acc(pair_D=0.002, pair_D_wall=0.0), wall_acc(pair_D=0.002))
    liquid = next(f for f in Sessile(**SESSILE_PRESET, pair_D=0.002, pair_D_wall=0.0026).build().forces
                  if isinstance(f, PairwiseForce))
    assert liquid.alpha1 == SESSILE_PRESET.get("alpha1", 5.42e-4) and liquid.potential.D == 0.002
    with pytest.raises(ParameterError, match="pair_D_wall"):        # refused as the scene is made
        Sessile(**SESSILE_PRESET, pair_D=0.0, pair_D_wall=0.0026)


@pytest.fixture(scope="module")
def fluid_runs():
    """The fluid wetting model (c0 = 20 m/s, D = 0.0025, smooth wall at 0.52 L0) on the CI-sized drop."""
    return {"semicircle": _run(wetting_model="fluid", start="semicircle"),
            "rectangle": _run(wetting_model="fluid", start="rectangle"),
            "a1e-4": _run(wetting_model="fluid", alpha2=1e-4)}


def test_fluid_model_angle_does_not_depend_on_the_start(fluid_runs):
    # measured (docs/model.md §6c): 66.6 deg (semicircle) and 63.5 deg (rectangle, aspect 2), no wetting film
    s, r = fluid_runs["semicircle"], fluid_runs["rectangle"]
    print(f"fluid model: semicircle {s['angle']:.1f} ± {s['angle_std']:.1f} deg, rectangle {r['angle']:.1f} ± "
          f"{r['angle_std']:.1f} deg")
    assert abs(s["angle"] - r["angle"]) <= 12.0
    for m in (s, r):
        assert m["angle_max"] - m["angle_min"] < 6.0 and m["film_particles"] == 0
        assert m["watch"].min_y > 0.0 and m["watch"].steps > 1000   # never below the smooth wall's face
    assert abs(s["angle"] - 90.0) > 5.0                       # the contact line moved from its start
    assert fluid_runs["a1e-4"]["angle"] - s["angle"] >= 50.0  # and theta_s falls with alpha2


@pytest.mark.xfail(strict=True, reason="measured (docs/model.md §6c): under the fluid model a thin flat layer "
                   "(0.6 mm^2 at aspect 8, 11 L0 high) spreads over the substrate (8.3 deg; 5.7-7.0 deg on walls "
                   "of 0.55-0.6 L0)")
def test_fluid_model_thin_flat_start_recedes(fluid_runs):
    r = _run(wetting_model="fluid", start="rectangle", aspect=8.0)
    assert r["base_width"] < 2.19e-3
    assert abs(fluid_runs["semicircle"]["angle"] - r["angle"]) <= 12.0


@pytest.mark.slow
def test_paper_resolution_fluid_model_contact_lines_move_both_ways():
    """The fluid wetting model on the paper's 2.5 mm² drop (α2 = 5.69e-4 J, 12 ms, window 10–12 ms): every
    start's contact line moves — the semicircle's and the aspect-4 rectangle's advance, the aspect-8
    rectangle's recedes — the drops settle without leaving a wetting film, and the advanced angles lie above
    the receded one (the model's static hysteresis). The criteria 60–72° and <= 12° are
    test_paper_resolution_contact_angle's (measured here: 73.3°, 60.1°, 52.7°; docs/model.md §6c)."""
    kw = dict(wetting_model="fluid", area=2.5e-6, measure_start=1.0e-2, t_end=1.2e-2, sample_every=100)
    runs = {"semicircle": (_run(start="semicircle", **kw), 2.52e-3, +1),
            "aspect 4": (_run(start="rectangle", aspect=4.0, **kw), 3.16e-3, +1),
            "aspect 8": (_run(start="rectangle", aspect=8.0, **kw), 4.47e-3, -1)}
    for name, (m, base0, sign) in runs.items():
        print(f"fluid model, 2.5 mm^2, {name}: {m['angle']:.1f} ± {m['angle_std']:.1f} deg, base "
              f"{base0 * 1e3:.2f} -> {m['base_width'] * 1e3:.2f} mm")
        assert sign * (m["base_width"] - base0) > 2.5e-5, name   # advanced (+) or receded (-) by >= 1 L0
        assert m["angle_max"] - m["angle_min"] < 3.0 and m["film_particles"] == 0, name
        assert m["watch"].min_y > 0.0, name
    receded = runs["aspect 8"][0]["angle"]
    assert runs["semicircle"][0]["angle"] > receded and runs["aspect 4"][0]["angle"] > receded

"""``sphlab bench``: errors only where they are defined, and a readable Pareto figure."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphlab.tools.bench import NOT_MEASURABLE, SCENE_SPECS, Row, axis_scale, error_invalid, format_table, pareto_png, \
    scene_rows


def test_an_error_without_its_quantity_is_not_measurable():
    hyd, drop = SCENE_SPECS["hydrostatic"], SCENE_SPECS["droplet"]
    assert "kernel support" in error_invalid(hyd, {"bulk_particles": 0}, float("nan"))
    assert error_invalid(hyd, {"bulk_particles": 40}, 0.01) is None
    assert "no bulk" in error_invalid(drop, {"bulk_shallow": True, "gamma": 0.98}, 2.49)
    assert error_invalid(drop, {"bulk_shallow": False, "gamma": 0.289}, 0.03) is None
    assert error_invalid(SCENE_SPECS["poiseuille"], {}, float("nan")) == "the error is not finite"
    row = Row("droplet", "L0=5e-05", "gaussian", "numba", "float64", error_name="gamma_vs_0.28",
              note=f"{NOT_MEASURABLE}: no bulk")
    table = format_table([row])
    assert NOT_MEASURABLE in table and "2.49" not in table


def test_the_quick_hydrostatic_sizes_have_a_bulk(monkeypatch):
    from sphlab.scenes import get_scene
    get_scene("hydrostatic")                                              # loads the registry
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    rows = scene_rows("hydrostatic", True, ("numpy",), ("float64",), 0.02, lambda r: None)
    assert len(rows) == len(SCENE_SPECS["hydrostatic"]["quick"])
    for r in rows:
        assert math.isfinite(r.error) and 0 < r.error < 0.1 and not r.note, r


def test_axes_are_logarithmic_only_over_more_than_a_decade():
    assert axis_scale([0.031, 0.035, 0.05])[0] == "linear"
    assert axis_scale([1e-3, 5e-2])[0] == "log"
    scale, (lo, hi) = axis_scale([0.2])
    assert scale == "linear" and lo < 0.2 < hi


def test_the_pareto_figure_has_a_panel_per_scene_with_error_runs(tmp_path, monkeypatch):
    import matplotlib.figure
    saved = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, *a, **k: saved.append(self))
    rows = [Row("poiseuille", f"n_across={n}", "quintic", "numba", "float64", error_name="l2", error=e, run_s=t)
            for n, e, t in ((10, 0.031, 1.0), (14, 0.029, 2.5))]
    rows.append(Row("droplet", "L0=2.5e-05", "gaussian", "numba", "float64", error_name="gamma_vs_0.28",
                    run_s=30.0, note=f"{NOT_MEASURABLE}: no bulk"))
    rows.append(Row("capillary", "preset=paper", "gaussian", "numba", "float64"))
    assert pareto_png(str(tmp_path / "p.png"), rows)
    fig = saved[0]
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title().split()[0] for ax in axes] == ["poiseuille", "droplet"]
    line = axes[0].get_lines()[0]
    assert len(line.get_xdata()) == 2 and line.get_linestyle() == "-"      # one line through both sizes
    assert axes[0].get_yscale() == "linear"
    labels = [t.get_text() for t in axes[0].get_yticklabels() if t.get_text()]
    assert len(set(labels)) == len(labels) >= 3                           # distinct tick labels
    assert any("no bulk" in t.get_text() for t in axes[1].texts)          # the empty panel says why
    assert "capillary" in fig._suptitle.get_text()

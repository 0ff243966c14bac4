"""What a person reads from a run: labelled quantities with units, the paper's value, settling warnings."""
from __future__ import annotations

import json

import numpy as np
import pytest

from sphlab.cli import main
from sphlab.scenes import REGISTRY, get_scene
from sphlab.scenes.base import Quantity, format_measured, settling_check

WINDOW = (1e-3, 2e-3)
#: a drop run far too short to settle: its window opens while the start is still moving (0.8 s of numpy); its
#: bulk 1 h deep, for a bulk to exist in this small drop
SHORT_DROP = {"side": 4e-4, "damping": 0.0, "bulk_depth": 1.0, "measure_start": 5e-5, "t_end": 1e-4}


def test_settled_samples_pass_and_drift_scatter_few_or_none_are_flagged():
    rng = np.random.default_rng(3)
    t = np.linspace(*WINDOW, 40)
    flat = 0.28 + 1e-4 * rng.standard_normal(t.size)
    assert settling_check(t, flat, WINDOW, "gamma", "N/m", rel=0.03) == []
    drifting = flat + np.linspace(0.0, 0.05, t.size)
    assert any("drifts" in w for w in settling_check(t, drifting, WINDOW, "gamma", "N/m", rel=0.03))
    noisy = 0.28 + 1.0 * rng.standard_normal(t.size)
    assert any("uncertain" in w for w in settling_check(t, noisy, WINDOW, "gamma", "N/m", rel=0.03))
    few = settling_check(t[:3], flat[:3], WINDOW, "gamma", "N/m", rel=0.03)
    assert len(few) == 1 and "only 3 sample" in few[0]
    for tt, vv in (([], []), (0.4 * t, flat)):           # no sample, or every sample before the window
        w = settling_check(tt, vv, WINDOW, "gamma", "N/m", rel=0.03)
        assert len(w) == 1 and "before its measurement window" in w[0]
    # an absolute tolerance (degrees) for a quantity near zero
    assert settling_check(t, 0.1 * rng.standard_normal(t.size), WINDOW, "angle", "deg", abs_tol=1.0) == []


def test_each_quantity_is_named_with_its_unit_and_the_paper_value_where_it_holds():
    qs = (Quantity("gamma", "surface tension", "N/m", spread="gamma_sem", paper=0.28, source="Table 1",
                   when=(("alpha1", 5.42e-4),)),
          Quantity("radius", "drop radius", "m", scale=1e3, shown_unit="mm"),
          Quantity("p", "bulk pressure", "Pa"))
    m = {"gamma": 0.2886, "gamma_sem": 0.0003, "radius": 7.28e-4, "p": float("nan"), "extra_field": 3,
         "settled": True, "warnings": []}
    text = format_measured(m, qs, {"alpha1": 5.42e-4})
    assert "surface tension" in text and "0.2886 ± 0.0003 N/m" in text
    assert "paper 0.28 N/m (Table 1), +3.1 %" in text
    assert "0.728 mm" in text and "bulk pressure" in text and "not measurable" in text
    assert "more fields with --json: extra_field" in text and "NOT SETTLED" not in text
    elsewhere = format_measured(m, qs, {"alpha1": 3e-4})
    assert "paper" not in elsewhere and "0.2886 ± 0.0003 N/m" in elsewhere


def test_every_built_in_scene_labels_its_quantities_with_units():
    get_scene("droplet")
    for name, cls in REGISTRY.items():
        assert cls.quantities, name
        keys = [q.key for q in cls.quantities]
        for q in cls.quantities:
            assert q.label.strip(), (name, q.key)
        for key in set(keys):       # a repeated key: alternatives, each holding under its own parameters
            alts = [q for q in cls.quantities if q.key == key]
            conditional = [q.when for q in alts if q.when]
            assert len(alts) - len(conditional) <= 1, (name, key, "more than one unconditional entry")
            assert len(set(conditional)) == len(conditional), (name, key, "two entries under the same parameters")


def test_a_short_run_is_flagged_not_settled_in_the_result_and_in_the_printed_output(capsys, monkeypatch):
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    res = get_scene("droplet")(**SHORT_DROP).run()
    assert res.settled is False and res.measured["settled"] is False
    assert any("drifts" in w or "uncertain" in w for w in res.measured["warnings"])
    args = ["run", "droplet", *[a for k, v in SHORT_DROP.items() for a in ("--set", f"{k}={v}")]]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "NOT SETTLED" in out and "WARNING: gamma" in out
    assert "surface tension" in out and "N/m" in out and "paper 0.28 N/m" in out
    assert "ring_rms_L0 " not in out.replace("more fields", "")      # no bare field names as rows
    assert main(args + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert d["settled"] is False and d["warnings"] == res.measured["warnings"]
    assert set(res.measured) <= set(d)                 # JSON keeps every field

"""`sphlab validate`: the case registry, the runner (a failing or raising case is recorded and the run goes on), the
table writer, the regeneration of docs/validation.md between its markers, the figures, exit codes and the parser.

No long case runs here: the real cases are checked for their commands, and the cheapest one runs at a tiny size.
"""
from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pytest

from sphlab.cli import build_parser, main
from sphlab.errors import ParameterError, SimulationDiverged
from sphlab.scenes import get_scene
from sphlab.tools import validate as v

ROOT = Path(__file__).resolve().parents[1]


def _case(key, level="quick", value=0.285, ok=True, measure=None, calls=None):
    def run():
        if calls is not None:
            calls.append(key)
        return {"gamma": value} if measure is None else measure()

    def judge(d):
        d["gamma_points"] = [[f"drop {key}", d["gamma"], 0.001]]
        return f"{d['gamma']:.3f} N/m", ok
    return v.Case(key, level, f"experiment {key}", "0.28 N/m", "within 5 %",
                  f"sphlab run droplet --set seed={len(key)}", run, judge, 1.0)


def _raise(exc):
    def f():
        raise exc
    return f


# --- the registry -------------------------------------------------------------------------------

def test_every_case_quotes_a_command_the_cli_accepts_with_the_parameters_it_runs():
    cases = v.default_cases()
    assert len({c.key for c in cases}) == len(cases)
    assert {c.level for c in cases} == set(v.LEVELS)
    for c in cases:
        if not c.command.startswith("sphlab "):
            assert c.command.startswith("python benchmarks/") and c.level == "paper", c.command
            continue                                # checked by tests/test_docs.py once the page quotes it
        args, extra = build_parser().parse_known_args(c.command.split()[1:])
        assert not extra, c.command
        if c.scene is not None:                     # a scene run: the command's --set gives the same scene
            assert args.command == "run" and args.scene == c.scene, c.command
            cls = get_scene(c.scene)
            assert dict(cls.from_strings(args.set or []).p) == dict(cls(**c.params).p), c.command


def test_levels_include_the_ones_below_and_quick_is_ci_sized():
    cases = v.default_cases()
    quick, default, paper = (v.select(cases, lv) for lv in v.LEVELS)
    assert set(c.key for c in quick) < set(c.key for c in default) < set(c.key for c in paper) == {c.key for c in cases}
    assert {"gamma", "square", "hydrostatic", "poiseuille"} <= {c.key for c in quick}
    assert all(c.estimate_s <= 90 for c in quick)
    with pytest.raises(ParameterError, match="level"):
        v.select(cases, "slow")


def test_the_cheapest_case_runs_through_the_scene_at_a_tiny_size():
    """The registry's hydrostatic case, with its parameters cut down: the scene runs, the judge reads its result."""
    case = next(c for c in v.default_cases() if c.key == "hydrostatic")
    tiny = {**case.params, "t_end": 0.05}
    small = dataclasses.replace(case, measure=lambda: v._scene("hydrostatic", tiny),
                                command=v.run_command("hydrostatic", tiny))
    row = v.run_case(small)
    assert row.status == "pass", row.value
    assert "% of ρ g H" in row.value and row.wall_s > 0
    assert 0 <= row.data["pressure_error_max"] < 0.03
    tinier = {**tiny, "L0": 0.05}                    # 8 × 8 particles: no bulk of 100, the criterion fails
    row = v.run_case(dataclasses.replace(case, measure=lambda: v._scene("hydrostatic", tinier)))
    assert row.status == "fail", row.value


def test_run_command_reads_back_the_values_it_quotes():
    cmd = v.run_command("droplet", {"side": 7.5e-4, "damping": 0.0, "sample_every": 20, "start": "square"})
    assert cmd == "sphlab run droplet --set side=7.5e-4 --set damping=0 --set sample_every=20 --set start=square"
    for x in (7.5e-4, 6.0377e-4, 2.5e-6, 0.05, 1.0 / 3.0, 12.5, 3e7):
        assert float(v._arg(x)) == x


# --- running and recording -----------------------------------------------------------------------

def test_a_raising_or_diverging_case_is_recorded_and_the_run_goes_on(tmp_path):
    calls = []
    cases = [_case("a", calls=calls),
             _case("b", measure=_raise(RuntimeError("no wall\nat all")), calls=calls),
             _case("c", measure=_raise(SimulationDiverged("density out of range", step=7, time=1e-5)), calls=calls),
             _case("d", value=0.35, ok=False, calls=calls)]
    rows, paths = v.validate("quick", str(tmp_path), cases, stream=open(os.devnull, "w"))
    assert calls == ["a", "b", "c", "d"]
    assert [r.status for r in rows] == ["pass", "error", "error", "fail"]
    assert rows[1].value == "raised RuntimeError: no wall at all"
    assert rows[2].value.startswith("diverged: ") and "density out of range" in rows[2].value
    table = (tmp_path / v.TABLE_FILE).read_text()
    assert table.count("**ERROR**") == 2 and table.count("**FAIL**") == 1 and "| pass (" in table
    rec = json.loads((tmp_path / v.RESULTS_FILE).read_text())
    assert [r["key"] for r in rec["rows"]] == ["a", "b", "c", "d"]
    assert "traceback" in rec["rows"][1]["data"]


def test_exit_status_is_one_when_a_case_fails_and_zero_when_all_pass(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(v, "default_cases", lambda: [_case("a"), _case("b", value=0.2, ok=False)])
    assert main(["validate", "--quick", "--out", str(tmp_path / "x")]) == 1
    out = capsys.readouterr().out
    assert "1 of 2 cases passed; failed: b" in out
    monkeypatch.setattr(v, "default_cases", lambda: [_case("a"), _case("b")])
    assert main(["validate", "--quick", "--out", str(tmp_path / "y")]) == 0


def test_a_bad_output_directory_is_refused_before_the_first_case(tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(v, "default_cases", lambda: [_case("a", calls=calls)])
    afile = tmp_path / "file"
    afile.write_text("x")
    assert main(["validate", "--quick", "--out", str(afile)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphlab: error: --out") and "not a directory" in err[0]
    foreign = tmp_path / "d"
    foreign.mkdir()
    (foreign / v.RESULTS_FILE).write_text("{not json")
    assert main(["validate", "--quick", "--out", str(foreign)]) == 2
    assert "not a validation record" in capsys.readouterr().err
    assert main(["validate", "--quick", "--out", " "]) == 2
    assert calls == []


def test_a_page_without_markers_is_refused_before_the_first_case(tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(v, "default_cases", lambda: [_case("a", calls=calls)])
    (tmp_path / "docs" / "figures").mkdir(parents=True)
    (tmp_path / "docs" / "validation.md").write_text("# Validation\n\nno markers here\n")
    monkeypatch.setattr(v, "docs_dir", lambda: str(tmp_path / "docs"))
    assert main(["validate", "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "marker" in err[0]
    assert calls == []


def test_a_later_run_keeps_the_recorded_rows_of_cases_it_did_not_run(tmp_path):
    slow = _case("slow", level="paper", value=0.281)
    import io
    quiet, said = open(os.devnull, "w"), io.StringIO()
    v.validate("paper", str(tmp_path), [_case("q"), dataclasses.replace(slow, estimate_s=3000.0)], stream=said)
    assert said.getvalue().splitlines()[0] == ("sphlab validate (paper): 2 cases, about 50.0 min on two cores; the "
                                               "paper-size ones alone about 50.0 min")
    rows, _ = v.validate("quick", str(tmp_path), [_case("q", value=0.29), slow], stream=quiet)
    assert [r.key for r in rows] == ["q"]
    table = (tmp_path / v.TABLE_FILE).read_text()
    assert "0.290 N/m" in table and "0.281 N/m" in table
    fresh = tmp_path / "fresh"
    v.validate("quick", str(fresh), [_case("q"), slow], stream=quiet)
    assert "not run yet (`sphlab validate --paper`)" in (fresh / v.TABLE_FILE).read_text()


# --- table, page, figures -------------------------------------------------------------------------

def test_table_has_one_row_per_case_with_every_column():
    rows = [v.Row("a", "quick", "Fig. 3a | square", "a circle", "0.998", "≥ 0.97", "pass", "sphlab run droplet",
                  13.2, "2026-01-02"),
            v.Row("b", "paper", "Fig. 4", "60–72°", "75.0°", "60–72°", "fail", "sphlab run sessile", 780.0)]
    lines = v.format_table(rows).splitlines()
    assert lines[0] == ("| paper experiment | paper value | sphlab value | criterion | result | command | "
                        "wall time |")
    assert len(lines) == 4 and all(ln.count(" | ") == 6 for ln in lines[2:])
    assert "Fig. 3a \\| square" in lines[2] and "pass (2026-01-02)" in lines[2] and "| 13 s |" in lines[2]
    assert "**FAIL**" in lines[3] and "13.0 min" in lines[3] and "`sphlab run sessile`" in lines[3]


def test_replace_block_keeps_the_prose_and_refuses_missing_markers():
    page = f"# Title\n\nprose before\n\n{v.BEGIN}\nold table\n{v.END}\n\nprose after\n"
    new = v.replace_block(page, "| new |")
    assert new == f"# Title\n\nprose before\n\n{v.BEGIN}\n| new |\n{v.END}\n\nprose after\n"
    assert v.replace_block(new, "| new |") == new
    for bad in ("# no markers", f"{v.END}\n{v.BEGIN}", f"{v.BEGIN}\n{v.BEGIN}\n{v.END}"):
        with pytest.raises(ParameterError, match="marker"):
            v.replace_block(bad, "x")


def test_the_docs_page_is_its_record_regenerated():
    """docs/validation.md's table is what `sphlab validate` makes of docs/figures/validation_results.json, and
    the figures it links exist: the table is regenerated, never hand-copied."""
    page = (ROOT / "docs" / "validation.md").read_text(encoding="utf-8")
    assert page.count(v.BEGIN) == 1 and page.count(v.END) == 1
    figures = ROOT / "docs" / "figures"
    rows = v.merge(v.load_records(str(figures / v.RESULTS_FILE)), [], v.default_cases())
    linked = [f for f in (v.GAMMA_PNG, v.THETA_PNG) if f"(figures/{f})" in page]
    block = v.table_block(rows, [str(figures / f) for f in linked], "figures")
    assert v.replace_block(page, block) == page
    assert all((figures / f).is_file() for f in linked)
    assert "## Further results against the paper" in page and "## Against textbook solutions" in page


def test_figures_are_drawn_from_the_points_and_skipped_without_them(tmp_path):
    rows = [v.Row("a", "quick", "e", "p", "v", "c", "pass", "cmd", 1.0,
                  data={"gamma_points": [["drop", 0.285, 0.002], ["other", 0.31, None]],
                        "theta_points": [[5.69e-4, 70.6, 1.0, "0.6 mm² drop"]]})]
    g, t = v.gamma_png(str(tmp_path / "g.png"), rows), v.theta_png(str(tmp_path / "t.png"), rows)
    assert g and t and os.path.getsize(g) > 5000 and os.path.getsize(t) > 5000
    empty = [dataclasses.replace(rows[0], data={})]
    assert v.gamma_png(str(tmp_path / "g2.png"), empty) is None and not (tmp_path / "g2.png").exists()
    assert v.theta_png(str(tmp_path / "t2.png"), empty) is None


# --- parser -------------------------------------------------------------------------------------

def test_parser_takes_one_level_and_an_out_directory(capsys):
    p = build_parser()
    a = p.parse_args(["validate"])
    assert (a.quick, a.paper, a.out) == (False, False, None)
    a = p.parse_args(["validate", "--paper", "--out", "runs/v"])
    assert a.paper and a.out == "runs/v"
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["validate", "--quick", "--paper"])
    assert exc.value.code == 2
    assert "not allowed with" in capsys.readouterr().err


def test_the_fig6_case_runs_the_benchmark_sweep_and_judges_the_runs_without_f_vis(monkeypatch):
    """The paper-size Fig. 6 case with the sweep and its analysis replaced: the cases are the benchmark's 84, and
    the judge passes within 4 degrees and fails beyond, or when a run failed."""
    import sphlab.studies.dca as dca
    import sphlab.studies.sweep as sweep
    cases = v.fig6_cases()
    assert len(cases) == 7 * 2 * 2 * 3 and {c["eta_star"] for c in cases} == {0.0, 0.003}
    assert all(c["t_end"] > 0 for c in cases)
    table = [{"direction": c["direction"], "eta_star": c["eta_star"], "speed": c["speed"], "Ca": 0.1 * c["speed"],
              "theta": 70.0 + (3.0 if c["eta_star"] else 1.5) * (1 if c["direction"] == "advance" else -1),
              "theta_start": 70.0} for c in cases]
    seen = {}

    class FakeSweep:
        def __init__(self, scene, cases, out, base, scheduler, workers):
            seen.update(scene=scene, n=len(cases), base=base)

        def run(self):
            return [{"status": "ok"}] * seen["n"]
    monkeypatch.setattr(sweep, "Sweep", FakeSweep)
    monkeypatch.setattr(dca, "analyse", lambda d, reference: {"cases": table})
    case = next(c for c in v.default_cases() if c.key == "fig6")
    assert case.level == "paper" and "--set wall_spacing=0.74 --set alpha2=5.3e-4" in case.command
    row = v.run_case(case)
    assert seen["scene"] == "capillary" and seen["n"] == 84 and seen["base"]["wall_spacing"] == 0.74
    assert row.status == "pass", row.value
    assert "within 1.5° of its start (42 of 42 runs" in row.value and "+3.0° / -3.0°" in row.value
    free = next(r for r in table if r["eta_star"] == 0)
    free["theta"] = 75.0                               # an eta* = 0 run 5 degrees off its start
    assert v.run_case(case).status == "fail"
    free["theta"] = 71.0
    assert v.run_case(case).status == "pass"
    monkeypatch.setattr(FakeSweep, "run", lambda self: [{"status": "ok"}] * 83 + [{"status": "diverged"}])
    row = v.run_case(case)
    assert row.status == "fail" and "1 of 84 runs failed" in row.value


def test_the_page_and_a_marked_readme_are_regenerated_and_the_prose_kept(tmp_path, monkeypatch):
    docs = tmp_path / "docs"
    (docs / "figures").mkdir(parents=True)
    page = docs / "validation.md"
    page.write_text(f"# Validation\n\nprose\n\n{v.BEGIN}\nhand-copied\n{v.END}\n\nmore prose\n")
    readme = tmp_path / "README.md"
    readme.write_text(f"# sphlab\n\n{v.BEGIN}\nold\n{v.END}\n\nnext\n")
    monkeypatch.setattr(v, "docs_dir", lambda: str(docs))
    rows, paths = v.validate("quick", None, [_case("a"), _case("b", value=0.2, ok=False), _case("slow", "paper")],
                             stream=open(os.devnull, "w"))
    text = page.read_text()
    assert text.startswith("# Validation\n\nprose\n\n") and text.endswith(f"{v.END}\n\nmore prose\n")
    assert "hand-copied" not in text and "(figures/validation_gamma.png)" in text and "not run yet" in text
    assert (docs / "figures" / v.GAMMA_PNG).is_file() and (docs / "figures" / v.RESULTS_FILE).is_file()
    assert set(paths) == {"record", "figures", "page", "readme"}
    assert not (docs / "figures" / v.TABLE_FILE).exists()      # a .md there would be a page outside the toctree
    short = readme.read_text()
    assert short.startswith("# sphlab\n\n") and short.endswith(f"{v.END}\n\nnext\n") and "old" not in short
    assert "| experiment a | 0.28 N/m | 0.285 N/m | `sphlab run droplet --set seed=1` |" in short
    assert "0.200 N/m (**FAIL**)" in short and "experiment slow" not in short      # measured rows only
    readme.write_text("# sphlab without markers\n")
    _, paths = v.validate("quick", None, [_case("a")], stream=open(os.devnull, "w"))
    assert readme.read_text() == "# sphlab without markers\n"
    assert set(paths) == {"record", "figures", "page"} and not (docs / "figures" / v.TABLE_FILE).exists()

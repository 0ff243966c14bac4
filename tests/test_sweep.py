"""Sweep engine: failures recorded, finished cases skipped, processes == Dask."""
import json
import os

import pytest

from sphlab.errors import ParameterError
from sphlab.studies.sweep import Sweep, case_id, grid

BASE = {"L0": 0.04, "t_end": 0.03}


def test_grid_and_case_id_stable():
    cases = grid(av_alpha=[0.1, 0.2], g=[9.81])
    assert cases == [{"av_alpha": 0.1, "g": 9.81}, {"av_alpha": 0.2, "g": 9.81}]
    assert case_id("hydrostatic", {"a": 1, "b": 2}) == case_id("hydrostatic", {"b": 2, "a": 1})
    assert case_id("hydrostatic", {"a": 1}) != case_id("hydrostatic", {"a": 2})


def test_failing_case_is_recorded_and_others_finish(tmp_path):
    # dt = 0.01 s is ~20x the CFL limit (4.6e-4 s): that case is refused before its first step, the other runs
    sw = Sweep("hydrostatic", [{"dt": 0.0}, {"dt": 0.01}], str(tmp_path), base={"L0": 0.04, "t_end": 0.3},
               scheduler="serial")
    recs = sw.run(log=None)
    status = {r["params"]["dt"]: r["status"] for r in recs}
    assert status == {0.0: "ok", 0.01: "failed"}
    failed = [r for r in recs if r["status"] == "failed"][0]
    assert failed["error"].startswith("ParameterError: parameter 'dt'") and "stability limit" in failed["error"]
    assert os.path.isfile(tmp_path / "results.csv")
    assert len(os.listdir(tmp_path / "cases")) == 2


def test_rerun_skips_finished_cases(tmp_path):
    sw = Sweep("hydrostatic", grid(av_alpha=[0.1, 0.2]), str(tmp_path), base=BASE, scheduler="serial")
    first = sw.run(log=None)
    assert len(sw.finished()) == 2
    mtimes = {f: os.path.getmtime(tmp_path / "cases" / f) for f in os.listdir(tmp_path / "cases")}
    second = Sweep("hydrostatic", grid(av_alpha=[0.1, 0.2]), str(tmp_path), base=BASE, scheduler="serial")
    assert second.finished().keys() == sw.finished().keys()
    again = second.run(log=None)
    assert [r["id"] for r in again] == [r["id"] for r in first]
    assert {f: os.path.getmtime(tmp_path / "cases" / f) for f in os.listdir(tmp_path / "cases")} == mtimes


def test_invalid_case_rejected_before_running(tmp_path):
    with pytest.raises(ParameterError, match="av_alpha"):
        Sweep("hydrostatic", [{"av_alpha": -1.0}], str(tmp_path))


def _measured(recs):
    return {r["id"]: r["measured"] for r in recs}


def test_processes_and_dask_give_identical_results(tmp_path):
    pytest.importorskip("dask.distributed")
    cases = grid(av_alpha=[0.1, 0.3])
    a = Sweep("hydrostatic", cases, str(tmp_path / "proc"), base=BASE, scheduler="processes", workers=2).run(log=None)
    b = Sweep("hydrostatic", cases, str(tmp_path / "dask"), base=BASE, scheduler="dask-local", workers=2).run(log=None)
    assert all(r["status"] == "ok" for r in a + b)
    assert _measured(a) == _measured(b)


def test_cli_sweep_json(tmp_path, capsys):
    from sphlab.cli import main
    rc = main(["sweep", "hydrostatic", "--av_alpha", "0.1,0.2", "--set", "L0=0.04", "--set", "t_end=0.02",
               "--out", str(tmp_path), "--workers", "1", "--json"])
    out = capsys.readouterr().out.strip().splitlines()[-1]
    d = json.loads(out)
    assert rc == 0 and d["cases"] == 2 and d["ok"] == 2


def test_cli_sweep_unknown_parameter(tmp_path, capsys):
    from sphlab.cli import main
    rc = main(["sweep", "hydrostatic", "--nonsense", "1,2", "--out", str(tmp_path)])
    assert rc == 2
    assert "nonsense" in capsys.readouterr().err


@pytest.mark.parametrize("argv, said", [
    (["--grid", "av_alpha="], "empty list"), (["--av_alpha", ",,"], "empty list"),
    (["--av_alpha", "0.1,0.1"], "given twice"), (["--grid", "av_alpha=0.1", "--av_alpha", "0.2"], "swept twice"),
    (["--av_alpha", "0.1,0.2", "--set", "av_alpha=0.3"], "--set av_alpha"),
    (["--av_alpha", "0.1,0.2", "--set", "L0=0.04", "--set", "L0=0.05"], "given twice")])
def test_cli_sweep_refuses_empty_repeated_and_conflicting_values_before_running(tmp_path, capsys, argv, said):
    """An empty list ran 0 cases and exited 0, a repeated value queued its case twice, and a parameter given
    twice kept the last silently."""
    from sphlab.cli import main
    assert main(["sweep", "hydrostatic", *argv, "--out", str(tmp_path / "o")]) == 2
    assert said in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_scheduler_that_is_no_address_is_a_clear_error(tmp_path):
    pytest.importorskip("dask.distributed")
    sw = Sweep("hydrostatic", grid(av_alpha=[0.1]), str(tmp_path), base=BASE, scheduler="foo")
    with pytest.raises(ParameterError, match="--scheduler: cannot connect to 'foo'"):
        sw.run()

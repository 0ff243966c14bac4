"""The command line (sphlab.cli): bad input gives one line on stderr and exit code 2, ``--json``
prints one JSON object as the last stdout line, ``list`` shows the core scenes."""
import json
import shutil
import subprocess
import sys

import pytest

from sphlab.cli import main
from sphlab.errors import ParameterError
from sphlab.scenes import get_scene

TINY = ["--set", "L0=0.05", "--set", "width=0.3", "--set", "height=0.3", "--set", "t_end=0.02"]


def run_cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err):
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("sphlab: error:")
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("argv,words", [
    (["run", "nosuchscene"], ["unknown scene", "'nosuchscene'", "hydrostatic", "poiseuille", "dambreak"]),
    (["run", "hydrostatic", "--set", "nosuchparam=1"], ["'nosuchparam'", "valid:", "L0", "t_end"]),
    (["run", "hydrostatic", "--set", "L0=-0.01"], ["'L0'", "-0.01", "out of range", "(0, 1]", "m"]),
    (["run", "hydrostatic", "--set", "L0=0"], ["'L0'", "out of range", "(0, 1]"]),
    (["run", "hydrostatic", "--set", "L0=nan"], ["'L0'", "finite", "(0, 1]"]),
    (["run", "hydrostatic", "--set", "L0=abc"], ["'L0'", "'abc'", "float"]),
    (["run", "hydrostatic", "--set", "h_factor=0"], ["'h_factor'", "[0.5, 4]"]),
    (["run", "hydrostatic", "--set", "kernel=gausian"], ["'kernel'", "'gausian'", "gaussian", "cubic",
                                                          "quintic", "wendland_c2", "wendland_c4"]),
    (["run", "poiseuille", "--set", "n_across=2"], ["'n_across'", "[4, 400]"]),
    (["run", "poiseuille", "--set", "n_across=20.5"], ["'n_across'", "int"]),
    (["run", "dambreak", "--set", "n_a=0"], ["'n_a'", "[4, 400]"]),
    (["run", "dambreak", "--set", "t_end=0.01"], ["'t_end'", "T_compare"]),
    (["run", "hydrostatic", "--set", "L0"], ["name=value"]),
    (["run", "hydrostatic", "--set", "g=0"], ["'g'", "(0, 100]"]),
    (["run", "hydrostatic", "--set", "c0=1e200"], ["'c0'", "out of range", "10000"]),
    (["run", "droplet", "--set", "rho0=1e300"], ["'rho0'", "out of range", "[1, 100000]"]),
    (["list", "nosuchscene"], ["unknown scene", "hydrostatic"]),
])
def test_bad_input_one_line_exit_2(capsys, argv, words):
    code, out, err = run_cli(capsys, argv)
    line = assert_one_line_error(code, err)
    for w in words:
        assert w in line, (w, line)


def test_unknown_scene_raises_parameter_error_in_python():
    with pytest.raises(ParameterError, match="unknown scene 'nope'; valid: .*dambreak.*hydrostatic.*poiseuille"):
        get_scene("nope")


def test_bad_parameter_in_python_names_it():
    cls = get_scene("poiseuille")
    with pytest.raises(ParameterError, match=r"parameter .L. = -0.001 m is out of range; valid range: \(0, inf"):
        cls(L=-1e-3)
    with pytest.raises(ParameterError, match="has no parameter"):
        cls(spacing=1e-3)


def test_run_json_last_line(capsys):
    code, out, err = run_cli(capsys, ["run", "hydrostatic", "--json", "--no-progress", *TINY])
    assert code == 0, err
    lines = out.strip().splitlines()
    d = json.loads(lines[-1])
    for key in ("scene", "n_particles", "steps", "t_end", "wall_seconds"):
        assert key in d
    assert d["scene"] == "hydrostatic"
    assert d["n_particles"] > 36 and d["steps"] > 0
    assert d["t_end"] == pytest.approx(0.02, rel=0.05)
    assert d["wall_seconds"] >= 0
    for key in ("pressure_error_max", "pressure_error_rms", "bulk_particles", "surface_height"):
        assert key in d                                  # the scene's measured quantities
    assert d["params"]["L0"] == 0.05


def test_run_prints_measurements(capsys):
    code, out, err = run_cli(capsys, ["run", "hydrostatic", "--no-progress", *TINY])
    assert code == 0
    assert out.startswith("scene hydrostatic:")
    assert "largest |p - rho g (H - y)| / (rho g H) in the bulk" in out


def test_list_shows_core_scenes_with_units(capsys):
    code, out, _ = run_cli(capsys, ["list"])
    assert code == 0
    for name in ("hydrostatic", "poiseuille", "dambreak"):
        assert name in out
    code, out, _ = run_cli(capsys, ["list", "poiseuille"])
    assert code == 0
    assert "m^2/s" in out and "n_across" in out and "1e-06" in out
    code, out, _ = run_cli(capsys, ["list", "dambreak", "--json"])
    table = json.loads(out.strip().splitlines()[-1])
    assert table["n_a"]["default"] >= 15 and table["a"]["unit"] == "m"


def _sphlab_command():
    exe = shutil.which("sphlab")
    return [exe] if exe else [sys.executable, "-m", "sphlab.cli"]


def test_real_subprocess_bad_input():
    proc = subprocess.run([*_sphlab_command(), "run", "hydrostatic", "--set", "L0=-1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "'L0'" in lines[0] and "(0, 1]" in lines[0]
    assert proc.stdout == ""


def test_bench_json_last_line(tmp_path, capsys):
    from sphlab.cli import main
    rc = main(["bench", "--quick", "--scene", "hydrostatic", "--backend", "numpy", "--budget", "0.05",
               "--no-error", "--out", str(tmp_path), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert d["rows"] and all(r["ms_per_step"] > 0 for r in d["rows"])
    assert (tmp_path / "bench.csv").exists()

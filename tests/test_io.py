"""Snapshot/checkpoint files: round trip, atomic writes, and rejection of bad files (never unpickling)."""
from __future__ import annotations

import json
import os
import pickle

import numpy as np
import pytest

from sphlab.errors import ParameterTypeError, SnapshotError
from sphlab.io import (FORMAT, FORMAT_VERSION, load_checkpoint, load_snapshot, read_arrays, read_pvd,
                       save_checkpoint, save_snapshot, write_arrays, write_pvd)
from sphlab.observers import SnapshotWriter
from sphlab.scenes import get_scene


@pytest.fixture(scope="module")
def solver():
    s = get_scene("hydrostatic")(L0=0.02, width=0.2, height=0.2).build()
    s.run(n_steps=5)
    return s


def _header(**over) -> np.ndarray:
    h = {"format": FORMAT, "version": FORMAT_VERSION, "kind": "snapshot", "meta": {}}
    h.update(over)
    return np.frombuffer(json.dumps(h).encode(), dtype=np.uint8)


def test_snapshot_round_trip(tmp_path, solver):
    path = save_snapshot(tmp_path / "s.npz", solver, meta={"scene": "hydrostatic"})
    P, t, step, meta = load_snapshot(path)
    assert (t, step, meta) == (solver.t, 5, {"scene": "hydrostatic"})
    for k, a in solver.particles.arrays().items():
        assert np.array_equal(P.arrays()[k], a), k
    assert [f for f in os.listdir(tmp_path) if f.startswith(".tmp")] == []


def test_written_file_honours_umask(tmp_path, solver):
    old = os.umask(0o022)
    try:
        path = save_snapshot(tmp_path / "s.npz", solver)
    finally:
        os.umask(old)
    assert os.stat(path).st_mode & 0o777 == 0o644


def test_rejects_missing_file(tmp_path):
    with pytest.raises(SnapshotError, match="not found"):
        read_arrays(tmp_path / "nope.npz")


def test_rejects_truncated_file(tmp_path, solver):
    path = save_checkpoint(tmp_path / "c.npz", solver)
    raw = open(path, "rb").read()
    for cut in (10, len(raw) // 3, len(raw) - 30):
        open(path, "wb").write(raw[:cut])
        with pytest.raises(SnapshotError, match="truncated|corrupted"):
            load_checkpoint(path, solver)


def test_rejects_corrupted_bytes(tmp_path, solver):
    """A flipped byte inside an array's data fails the zip CRC check."""
    path = save_checkpoint(tmp_path / "c.npz", solver)
    raw = bytearray(open(path, "rb").read())
    raw[len(raw) // 2] ^= 0xFF
    open(path, "wb").write(bytes(raw))
    with pytest.raises(SnapshotError, match="corrupted"):
        read_arrays(path)


def test_rejects_garbage_and_plain_npy(tmp_path):
    p = tmp_path / "g.npz"
    p.write_bytes(b"\x00not a zip file at all" * 10)
    with pytest.raises(SnapshotError):
        read_arrays(p)
    q = tmp_path / "a.npz"
    with open(q, "wb") as fh:
        np.save(fh, np.arange(3))
    with pytest.raises(SnapshotError, match="npy"):
        read_arrays(q)


def test_never_unpickles(tmp_path, monkeypatch):
    """A file holding a pickled object array is refused; pickle.loads is never called."""
    class Boom:
        def __reduce__(self):
            return (os.system, ("echo pwned",))
    p = tmp_path / "evil.npz"
    np.savez(p, x=np.array([Boom()], dtype=object), __header__=_header())
    called = []
    monkeypatch.setattr(pickle, "loads", lambda *a, **k: called.append(1))
    monkeypatch.setattr(pickle, "load", lambda *a, **k: called.append(1))
    with pytest.raises(SnapshotError):
        read_arrays(p)
    assert called == []
    # a pickle file disguised as .npz
    r = tmp_path / "pickle.npz"
    r.write_bytes(pickle.dumps({"x": 1}))
    with pytest.raises(SnapshotError):
        read_arrays(r)
    assert called == []


def test_rejects_other_version_format_and_kind(tmp_path, solver):
    p = tmp_path / "v.npz"
    np.savez(p, x=np.zeros((2, 2)), __header__=_header(version=FORMAT_VERSION + 1))
    with pytest.raises(SnapshotError, match="version"):
        read_arrays(p)
    np.savez(p, x=np.zeros((2, 2)), __header__=_header(format="something-else"))
    with pytest.raises(SnapshotError, match="not a sphlab"):
        read_arrays(p)
    np.savez(p, x=np.zeros((2, 2)))
    with pytest.raises(SnapshotError, match="no header"):
        read_arrays(p)
    np.savez(p, x=np.zeros((2, 2)), __header__=np.frombuffer(b"\xff\xfe{", dtype=np.uint8))
    with pytest.raises(SnapshotError, match="header"):
        read_arrays(p)
    snap = save_snapshot(tmp_path / "s.npz", solver)
    with pytest.raises(SnapshotError, match="expected 'checkpoint'"):
        load_checkpoint(snap, solver)


def test_rejects_checkpoint_missing_arrays(tmp_path, solver):
    st = solver.state()
    del st["nb_counts"]
    p = write_arrays(tmp_path / "c.npz", st, kind="checkpoint")
    with pytest.raises(SnapshotError, match="lacks"):
        load_checkpoint(p, solver)


@pytest.mark.parametrize("key, value", [("t", np.nan), ("t", -1.0), ("t", np.array([1.0, 2.0])), ("dt", np.inf),
                                        ("dt", -1e-6), ("step", -5), ("step", 2.5)])
def test_rejects_checkpoint_with_a_bad_clock(tmp_path, solver, key, value):
    """A NaN time never reaches t_end (a resumed run would step forever): the clock is checked on load."""
    st = solver.state()
    st[key] = np.asarray(value)
    p = write_arrays(tmp_path / "c.npz", st, kind="checkpoint")
    with pytest.raises(SnapshotError, match=f"'{key}'"):
        load_checkpoint(p, solver)


@pytest.mark.parametrize("meta", [[1, 2], {"scene": "droplet", "params": [1, 2]}])
def test_rejects_checkpoint_with_malformed_metadata(tmp_path, solver, meta):
    from sphlab.io import read_checkpoint_meta
    p = write_arrays(tmp_path / "c.npz", solver.state(), kind="checkpoint", meta=meta)
    for read in (read_checkpoint_meta, lambda q: load_checkpoint(q, solver)):
        with pytest.raises(SnapshotError, match="corrupted checkpoint header"):
            read(p)


def test_object_arrays_refused_on_write(tmp_path):
    with pytest.raises(ParameterTypeError):
        write_arrays(tmp_path / "o.npz", {"x": np.array([{}], dtype=object)})
    assert os.listdir(tmp_path) == []


def test_pvd_round_trip(tmp_path):
    files = [str(tmp_path / f"frame_{k:06d}.vtp") for k in range(3)]
    write_pvd(str(tmp_path / "p.pvd"), list(zip([0.0, 0.5, 1.25], files)))
    assert read_pvd(str(tmp_path / "p.pvd")) == list(zip([0.0, 0.5, 1.25], files))


def test_snapshot_writer_continues_numbering_on_resume(tmp_path):
    """After a restart the writer keeps the uninterrupted run's file names and times."""
    def make():
        return get_scene("hydrostatic")(L0=0.02, width=0.2, height=0.2).build()
    a = make()
    wa = SnapshotWriter(tmp_path / "a", interval=0.005)
    a.run(t_end=0.02, callbacks=[wa])
    b = make()
    wb = SnapshotWriter(tmp_path / "b", interval=0.005)
    b.run(t_end=0.01, callbacks=[wb])
    ck = save_checkpoint(tmp_path / "ck.npz", b)
    c = make()
    load_checkpoint(ck, c)
    wc = SnapshotWriter(tmp_path / "b", interval=0.005)
    c.run(t_end=0.02, callbacks=[wc])
    names_a = sorted(os.listdir(tmp_path / "a"))
    assert names_a == sorted(os.listdir(tmp_path / "b")) and len(names_a) == 5
    for n in names_a:
        pa, ta, sa, _ = load_snapshot(tmp_path / "a" / n)
        pb, tb, sb, _ = load_snapshot(tmp_path / "b" / n)
        assert (ta, sa) == (tb, sb) and np.array_equal(pa.x, pb.x)


def test_cli_vtk_output_opens_as_a_paraview_collection(tmp_path):
    """`sphlab run ... --vtk` writes a .pvd that VTK's own PVD reader (what ParaView uses) opens."""
    pv = pytest.importorskip("pyvista")
    from sphlab.cli import main
    out = tmp_path / "run"
    assert main(["run", "hydrostatic", "--set", "L0=0.04", "--set", "t_end=0.02", "--out", str(out),
                 "--snapshots", "4", "--vtk", "--no-progress"]) == 0
    pvd = out / "snapshots" / "hydrostatic.pvd"
    reader = pv.get_reader(str(pvd))
    times = reader.time_values
    assert len(times) >= 4 and times == sorted(times) and times[0] == 0.0
    reader.set_active_time_value(times[-1])
    mesh = reader.read()[0]
    result = __import__("json").loads((out / "result.json").read_text())
    assert mesh.n_points == result["n_particles"]
    assert {"pressure", "density", "velocity", "kind"} <= set(mesh.point_data.keys())

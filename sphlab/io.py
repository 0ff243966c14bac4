"""Snapshots, checkpoints (``.npz``) and VTK output (``.vtp`` frames + ``.pvd`` index).

Files are written atomically (temporary file in the same directory, flushed
and fsynced, then ``os.replace``), so a process killed at any moment leaves
either the previous file or the new one, never a half-written one. Loading
never unpickles (``allow_pickle=False``) and rejects, with
:class:`~sphlab.errors.SnapshotError`, files that are missing, truncated or
corrupted (the zip CRC of every array is verified), not written by sphlab, of
another format version or of another kind (snapshot vs checkpoint).

Layout of a file: one ``.npz`` member per array plus ``__header__``, a UTF-8
JSON object ``{"format": "sphlab-snapshot", "version": 1, "kind": ...,
"sphlab": <package version>, "meta": {...}}`` stored as a ``uint8`` array.
"""
from __future__ import annotations

import json
import os
import re
import secrets
import warnings

import numpy as np

from .errors import ParameterError, SnapshotError, SphlabError


class OutputError(SphlabError, OSError):
    """An output file (checkpoint, snapshot, result) could not be written after the input was accepted.

    The message names the file and the operating-system error; what was kept
    on disk is the previous version of the file (writes are atomic).
    """

FORMAT = "sphlab-snapshot"
FORMAT_VERSION = 1
#: file kinds
KINDS = ("snapshot", "checkpoint")


def _package_version() -> str:
    from . import __version__
    return __version__


def write_arrays(path: str, arrays: dict, kind: str = "snapshot", meta: dict | None = None) -> str:
    """Write ``arrays`` to ``path`` (.npz) atomically with a format header.

    Parameters
    ----------
    path : str
        Target file; its directory is created if needed.
    arrays : dict[str, array-like]
        Numeric (or fixed-width string) arrays; object arrays are refused
        because they would need pickling to load.
    kind : {"snapshot", "checkpoint"}
    meta : dict, optional
        JSON-serialisable metadata.

    Returns
    -------
    str
        ``path``.
    """
    if kind not in KINDS:
        from .errors import ParameterError
        raise ParameterError(f"unknown file kind {kind!r}; valid: {', '.join(KINDS)}")
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    header = {"format": FORMAT, "version": FORMAT_VERSION, "kind": kind, "sphlab": _package_version(),
              "meta": meta or {}}
    payload = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype.hasobject:
            from .errors import ParameterTypeError
            raise ParameterTypeError(f"array {k!r} has dtype object; snapshots hold numeric arrays only")
        payload[k] = a
    payload["__header__"] = np.frombuffer(json.dumps(header, default=_json_default).encode(), dtype=np.uint8)
    # a unique temporary name in the target directory (same file system, so os.replace is atomic);
    # os.open with O_EXCL and mode 0o666 honours the umask, unlike tempfile.mkstemp (0o600)
    tmp = _tmp_name(d, os.path.basename(path), ".npz")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(d)
    return path


def _tmp_name(d: str, base: str, ext: str) -> str:
    """A temporary name unique to this process and call, in directory ``d`` (see :func:`clean_orphan_temps`)."""
    return os.path.join(d, f".tmp-{base}-{os.getpid()}-{secrets.token_hex(4)}{ext}")


_TMP_RE = re.compile(r"^\.tmp-.+-(\d+)-[0-9a-f]{8}(\.[A-Za-z0-9]+)?$")


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine (a process of another user counts as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return True
    return True


def clean_orphan_temps(directory: str) -> list[str]:
    """Remove the temporary files (``.tmp-NAME-PID-XXXXXXXX.EXT``) left in ``directory`` by dead writers.

    A writer killed between creating its temporary file and renaming it
    (SIGKILL, power loss) leaves the file behind; one whose process still
    runs is left alone. Returns the paths removed.
    """
    removed = []
    try:
        names = os.listdir(directory)
    except OSError:
        return removed
    for name in names:
        m = _TMP_RE.match(name)
        if m and not _pid_alive(int(m.group(1))):
            path = os.path.join(directory, name)
            try:
                os.unlink(path)
                removed.append(path)
            except OSError:
                pass
    return removed


def write_text_atomic(path: str, text: str) -> str:
    """Write ``text`` (UTF-8) to ``path`` atomically: a unique temporary file, fsynced, then ``os.replace``."""
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    tmp = _tmp_name(d, os.path.basename(path), ".txt")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(d)
    return path


def check_output_dir(path, option: str = "--out") -> str:
    """Make sure output can be written under ``path`` before anything runs; return it.

    Creates the directory (and its parents) and writes and removes a probe
    file in it, so that a path that is a file, lies under a file, on a
    read-only file system or in a directory without write permission is
    refused at once with one line (:class:`~sphlab.errors.ParameterError`
    naming ``option``), not after the run.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError(f"{option} must be a directory path, got {path!r}")
    path = os.fspath(path)
    if not path.strip():
        raise ParameterError(f"{option} must be a directory path, got {path!r} (an empty name)")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ParameterError(f"{option} {path}: exists and is not a directory; choose another path")
    try:
        os.makedirs(path, exist_ok=True)
        probe = _tmp_name(path, "probe", ".txt")
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError(f"{option} {path}: cannot write there ({type(exc).__name__}: {reason}); choose a "
                             "writable directory") from None
    return path


def _fsync_dir(d: str) -> None:
    """Make the rename durable (POSIX); a no-op where directories cannot be opened."""
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_arrays(path: str, kind: str | None = None) -> tuple[dict, dict]:
    """Read a file written by :func:`write_arrays`; return ``(arrays, header)``.

    Raises
    ------
    SnapshotError
        Missing, truncated or corrupted, not a sphlab file, another format
        version or another kind.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise SnapshotError(f"snapshot file not found: {path}")
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:  # zipfile/pickle/format errors all mean "not a readable .npz"
        raise SnapshotError(f"cannot read {path}: truncated, corrupted or not an .npz file "
                            f"({type(exc).__name__}: {exc})") from None
    if not isinstance(z, np.lib.npyio.NpzFile):
        raise SnapshotError(f"{path} is a single .npy array, not a sphlab .npz snapshot")
    try:
        with z:
            arrays = {k: z[k] for k in z.files}
    except Exception as exc:
        raise SnapshotError(f"cannot read {path}: corrupted data ({type(exc).__name__}: {exc})") from None
    if "__header__" not in arrays:
        raise SnapshotError(f"{path} is not a sphlab snapshot (no header)")
    try:
        header = json.loads(arrays.pop("__header__").tobytes().decode())
        if not isinstance(header, dict):
            raise ValueError("header is not an object")
    except (ValueError, UnicodeDecodeError):
        raise SnapshotError(f"{path}: corrupted header") from None
    if header.get("format") != FORMAT:
        raise SnapshotError(f"{path} is not a sphlab snapshot (format {header.get('format')!r})")
    if header.get("version") != FORMAT_VERSION:
        raise SnapshotError(f"{path} has format version {header.get('version')!r}, this sphlab "
                            f"({_package_version()}) reads version {FORMAT_VERSION} only")
    if kind is not None and header.get("kind") != kind:
        raise SnapshotError(f"{path} is a {header.get('kind')!r} file, expected {kind!r}")
    return arrays, header


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def save_snapshot(path: str, solver, meta: dict | None = None) -> str:
    """Particle arrays, time (s) and step of ``solver`` to ``path`` (.npz)."""
    arrays = solver.particles.arrays()
    arrays = {**arrays, "t": np.array(solver.t), "step": np.array(solver.step_count)}
    return write_arrays(path, arrays, kind="snapshot", meta=meta)


def load_snapshot(path: str, validate: bool | None = None):
    """Return ``(particles, t, step, meta)`` from a snapshot or checkpoint.

    Parameters
    ----------
    validate : bool or None
        Check the particle values (finite, positive masses and densities).
        ``None`` (default): check, except in a divergence record (the
        ``diverged.npz``/``last_good.npz`` of a failed run, whose metadata
        names the failed step), which is read as it is for inspection:
        negative or NaN densities included. Shapes and kinds are always checked.

    Raises
    ------
    SnapshotError
        See :func:`read_arrays`; also when arrays are missing or invalid.
    """
    from .particles import Particles
    arrays, header = read_arrays(path)
    meta = header.get("meta", {})
    if validate is None:
        validate = not (isinstance(meta, dict) and "failed_step" in meta)
    try:
        P = Particles.from_arrays(arrays, check_values=validate)
        t = float(arrays["t"])
        step = int(arrays["step"])
    except KeyError as exc:
        raise SnapshotError(f"{path}: missing array {exc}") from None
    except (SphlabError, TypeError, ValueError) as exc:
        raise SnapshotError(f"{path}: invalid particle arrays ({exc})") from None
    return P, t, step, header.get("meta", {})


def checkpoint_path(out_dir: str) -> str:
    """The checkpoint file of an output directory: ``out_dir/checkpoint.npz``."""
    return os.path.join(os.fspath(out_dir), "checkpoint.npz")


def save_checkpoint(path: str, solver, meta: dict | None = None) -> str:
    """Full solver state (for a bit-identical restart, :meth:`Solver.state`) to ``path``, atomically."""
    return write_arrays(path, solver.state(), kind="checkpoint", meta=meta)


def read_checkpoint_clock(path: str) -> tuple[int, float]:
    """``(step, t)`` of the checkpoint at ``path`` (t in s), as it is on disk.

    Raises
    ------
    SnapshotError
        See :func:`read_arrays`; also when the step or time is missing.
    """
    arrays, _ = read_arrays(path, kind="checkpoint")
    try:
        return int(arrays["step"]), float(arrays["t"])
    except (KeyError, TypeError, ValueError) as exc:
        raise SnapshotError(f"{path}: no readable step/time ({exc})") from None


def read_checkpoint_meta(path: str) -> dict:
    """The header metadata of a checkpoint (validates the file like :func:`load_checkpoint`)."""
    _, header = read_arrays(path, kind="checkpoint")
    return _checked_meta(path, header)


def _checked_meta(path: str, header: dict) -> dict:
    """A checkpoint header's ``meta``: a dict whose ``params``, where present, is a dict too."""
    meta = header.get("meta", {})
    if not isinstance(meta, dict) or not isinstance(meta.get("params", {}), dict):
        raise SnapshotError(f"{path}: corrupted checkpoint header: 'meta' must be a mapping with a 'params' "
                            f"mapping, got {type(meta).__name__}")
    return meta


def load_checkpoint(path: str, solver) -> dict:
    """Restore ``solver`` from a checkpoint; return its metadata.

    A checkpoint written by another sphlab package version is loaded with a
    warning (the file format is the same, bit-identity is not promised).

    Raises
    ------
    SnapshotError
        Unreadable file (:func:`read_arrays`) or a checkpoint of another
        scene (:meth:`Solver.load_state`).
    """
    arrays, header = read_arrays(path, kind="checkpoint")
    written_by = header.get("sphlab")
    if written_by is not None and written_by != _package_version():
        warnings.warn(f"{path} was written by sphlab {written_by}, this is {_package_version()}: the continued "
                      "run may not be bit-identical", stacklevel=2)
    meta = _checked_meta(path, header)
    solver.load_state(arrays)
    return meta


def read_pvd(path: str) -> list[tuple[float, str]]:
    """The ``(time, file)`` frames listed in a ``.pvd`` index written by :func:`write_pvd` (absolute paths)."""
    base = os.path.dirname(os.path.abspath(path))
    with open(path) as fh:
        text = fh.read()
    out = []
    for m in re.finditer(r'<DataSet\s+timestep="([^"]+)"[^>]*\sfile="([^"]+)"', text):
        out.append((float(m.group(1)), os.path.join(base, m.group(2))))
    return out


# --- VTK ------------------------------------------------------------------------

def write_vtp(path: str, particles, t: float | None = None) -> str:
    """One frame as VTK PolyData (.vtp) via pyvista (2D points get z = 0)."""
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - optional dependency
        raise ImportError("VTK output needs pyvista: pip install 'sphlab[viz]'") from exc
    x = particles.x
    pts = np.zeros((particles.n, 3))
    pts[:, : x.shape[1]] = x
    cloud = pv.PolyData(pts)
    v3 = np.zeros((particles.n, 3))
    v3[:, : x.shape[1]] = particles.v
    cloud.point_data["velocity"] = v3
    cloud.point_data["density"] = particles.rho
    cloud.point_data["pressure"] = particles.p
    cloud.point_data["mass"] = particles.m
    cloud.point_data["kind"] = particles.kind.astype(np.int32)
    for k, a in particles.fields.items():
        a = np.asarray(a)
        if a.dtype.kind in "fiu":
            if a.ndim == 2 and a.shape[1] < 3:
                b = np.zeros((a.shape[0], 3))
                b[:, : a.shape[1]] = a
                a = b
            cloud.point_data[k] = a
    if t is not None:
        cloud.field_data["TIME"] = np.array([t])
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    tmp = _tmp_name(d, os.path.basename(path), ".vtp")
    try:
        cloud.save(tmp, binary=True)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_pvd(path: str, frames: list[tuple[float, str]]) -> str:
    """The ParaView collection index (.pvd) listing ``(time, file)`` frames."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    base = os.path.dirname(os.path.abspath(path))
    for t, f in frames:
        rel = os.path.relpath(os.path.abspath(f), base)
        lines.append(f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{rel}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return write_text_atomic(path, "\n".join(lines))

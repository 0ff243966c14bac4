"""Execute every tutorial notebook (``tutorials/*.ipynb``) with ``SPHLAB_TUTORIAL_SIZE=small``.

A notebook fails when any cell raises. It must also show at least one figure inline, show progress in every
cell that runs simulations (a ``tqdm.auto`` widget or text bar, or a sweep's per-case log lines), and be stored
small (< 2 MB with its outputs). New notebooks are picked up automatically.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

TUTORIALS = Path(__file__).resolve().parents[1] / "tutorials"
NOTEBOOKS = sorted(TUTORIALS.glob("*.ipynb"))
CELL_TIMEOUT = 300          # s; the small size runs each notebook in well under a minute
#: a code cell that runs simulations: a scene's or solver's run, notebook 07's run_case, a rheometer flow curve
RUNS = re.compile(r"\.run\(|\brun_case\(|\bflow_curve\(")
WIDGET = "application/vnd.jupyter.widget-view+json"
#: lines a notebook's outputs must contain: the result its text relies on (run at the small size, a drop size
#: other than the default the notebook's parameters were chosen at)
REQUIRED_OUTPUT = {"06_write_your_own_force": "cosine + core drop: liquid check FAILED (a gap under the surface)"}


def _ids(paths):
    return [p.stem for p in paths]


def test_there_are_tutorials():
    assert {"01_kernels", "02_first_simulation"} <= {p.stem for p in NOTEBOOKS}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_is_stored_small(path):
    assert path.stat().st_size < 2 * 1024 * 1024, f"{path.name} is over 2 MB: shrink its figures or outputs"
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_executes(path, monkeypatch):
    monkeypatch.setenv("SPHLAB_TUTORIAL_SIZE", "small")
    monkeypatch.delenv("MPLBACKEND", raising=False)       # let the kernel use the inline backend
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=CELL_TIMEOUT,
                                     resources={"metadata": {"path": str(path.parent)}})
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:     # the message holds the cell and traceback
        pytest.fail(f"{path.name}: a cell failed\n{exc}", pytrace=False)
    images = sum("image/png" in out.get("data", {})
                 for cell in nb.cells if cell.cell_type == "code" for out in cell.get("outputs", []))
    assert images >= 1, f"{path.name} shows no figure inline"
    silent = [k for k, cell in enumerate(nb.cells) if cell.cell_type == "code" and RUNS.search(cell.source)
              and not _skipped(cell) and not _shows_progress(cell)]
    assert not silent, f"{path.name}: cells {silent} run simulations without showing progress"
    needed = REQUIRED_OUTPUT.get(path.stem)
    if needed:
        texts = [t for cell in nb.cells if cell.cell_type == "code" for t in _texts(cell)]
        assert any(needed in t for t in texts), f"{path.name}: no output says {needed!r}"


def _texts(cell):
    return [out.get("text", "") for out in cell.get("outputs", []) if out.get("output_type") == "stream"]


def _shows_progress(cell) -> bool:
    """A tqdm widget, a tqdm text bar ("42%|") or a sweep's "[k/n]" log line among the cell's outputs."""
    if any(WIDGET in out.get("data", {}) for out in cell.get("outputs", [])):
        return True
    return any(re.search(r"\d+%\||\[\d+/\d+\]", text) for text in _texts(cell))


def _skipped(cell) -> bool:
    """The cell said it skipped its runs (an optional section, or one the small size leaves out)."""
    return any("skipped" in text for text in _texts(cell))


def test_progress_detection():
    nbf = nbformat.v4
    bar = nbf.new_code_cell("scene.run(progress=True)")
    bar.outputs = [nbf.new_output("display_data", data={WIDGET: {"model_id": "x"}, "text/plain": "  0%|"})]
    text_bar = nbf.new_code_cell("scene.run(progress=True)")
    text_bar.outputs = [nbf.new_output("stream", name="stderr", text=" 40%|####      | 0.4/1 s")]
    quiet = nbf.new_code_cell("scene.run()")
    quiet.outputs = [nbf.new_output("stream", name="stdout", text="900 particles, 707 steps\n")]
    assert _shows_progress(bar) and _shows_progress(text_bar)
    assert not _shows_progress(quiet) and not _skipped(quiet)
    assert RUNS.search(quiet.source) and not RUNS.search("x = Droplet(**DROPLET_PRESET)")

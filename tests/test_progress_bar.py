"""The progress bar of ``Solver.run(progress=None)``: shown inside a Jupyter kernel and on a terminal, not elsewhere.

A Jupyter kernel is simulated by an ``ipykernel`` module and an ``IPython.get_ipython()`` whose shell has a
``kernel`` (what a real kernel's ``ZMQInteractiveShell`` has); stderr under pytest is no terminal.
"""
from __future__ import annotations

import io
import sys
import types

import pytest

from sphlab.observers import ProgressBar
from sphlab.scenes import get_scene


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def fake_kernel(monkeypatch):
    shell = types.SimpleNamespace(kernel=object(), config={})
    ipython = types.ModuleType("IPython")
    ipython.get_ipython = lambda: shell
    monkeypatch.setitem(sys.modules, "ipykernel", types.ModuleType("ipykernel"))
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    return shell


@pytest.fixture
def no_kernel(monkeypatch):
    monkeypatch.delitem(sys.modules, "ipykernel", raising=False)


def test_default_outside_a_kernel_follows_the_terminal(no_kernel):
    assert not ProgressBar.in_jupyter_kernel()
    assert not ProgressBar.enabled_by_default(io.StringIO())
    assert ProgressBar.enabled_by_default(_Terminal())


def test_default_inside_a_kernel_is_on(fake_kernel):
    assert ProgressBar.in_jupyter_kernel()
    assert ProgressBar.enabled_by_default(io.StringIO())        # a kernel's stderr is no terminal


def test_an_ipython_terminal_is_not_a_kernel(monkeypatch):
    ipython = types.ModuleType("IPython")
    ipython.get_ipython = lambda: types.SimpleNamespace()       # TerminalInteractiveShell: no kernel
    monkeypatch.setitem(sys.modules, "ipykernel", types.ModuleType("ipykernel"))
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    assert not ProgressBar.in_jupyter_kernel()


def _run(progress, monkeypatch):
    monkeypatch.setenv("SPHLAB_BACKEND", "numpy")
    solver = get_scene("poiseuille")(n_across=6).build()
    bars = []
    start = ProgressBar.start

    def spy(self, s):
        bars.append(self)
        start(self, s)

    monkeypatch.setattr(ProgressBar, "start", spy)
    solver.run(n_steps=45, progress=progress)
    return bars


def test_run_shows_the_bar_in_a_kernel(fake_kernel, monkeypatch, capsys):
    bars = _run(None, monkeypatch)
    assert len(bars) == 1 and bars[0].bar is not None
    assert bars[0].bar.n == 45                                   # it followed the steps to the end


def test_run_shows_no_bar_outside_a_kernel_by_default(no_kernel, monkeypatch):
    assert _run(None, monkeypatch) == []
    assert _run(False, monkeypatch) == []

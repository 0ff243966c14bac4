"""Exercise checks for the tutorials: say right or wrong, with a hint.

A student calls a check from a notebook with their answer::

    from sphlab.exercises import check_gaussian_2d_factor
    check_gaussian_2d_factor(my_sigma, h=7.5e-5)      # shows "right" or "wrong + hint"

Every check returns a :class:`CheckResult` (truthy when right; printed as
``right: …`` or ``wrong: … Hint: …``; a coloured box in Jupyter). A missing
answer (``None``) is "wrong, no answer yet", never an exception, so a notebook
with unanswered exercises still runs end to end. The reference answers are
computed with sphlab itself in :mod:`sphlab.exercises._solutions` and are
never printed by a check.

One module per tutorial; each lists its checks in ``__all__`` and they are
re-exported here:

=============================  ===========================================
module                         tutorial
=============================  ===========================================
``kernels``                    01_kernels
``first_simulation``           02_first_simulation
``surface_tension``            03_surface_tension
``wetting``                    04_wetting
``dynamic_contact_angle``      05_dynamic_contact_angle
``own_force``                  06_write_your_own_force
``speed_accuracy``             07_speed_vs_accuracy
=============================  ===========================================

Adding ``sphlab/exercises/<name>.py`` with an ``__all__`` of ``check_*``
functions is all it takes: the modules of this package are found, not listed
(build results with :func:`sphlab.exercises._core.right`/``wrong``).
"""
from __future__ import annotations

import importlib
import pkgutil

from ._core import CheckResult

#: check modules: every public module of this package
MODULES = tuple(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))

__all__ = ["CheckResult", "MODULES", "list_checks"]

_CHECKS: dict[str, list[str]] = {}
for _name in MODULES:
    _mod = importlib.import_module(f"{__name__}.{_name}")
    _CHECKS[_name] = list(getattr(_mod, "__all__", ()))
    for _fn in _CHECKS[_name]:
        globals()[_fn] = getattr(_mod, _fn)
        __all__.append(_fn)
del _name


def list_checks() -> dict[str, list[str]]:
    """``{module: [check names]}`` of every check module present."""
    return {k: list(v) for k, v in _CHECKS.items()}

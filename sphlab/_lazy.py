"""Lazy package attributes (PEP 562): a name is imported from its module on first use, so that ``import sphlab``
stays fast and pulls in no SciPy, Matplotlib or numba until they are needed."""
from __future__ import annotations

import importlib


def lazy_attributes(package: str, names: dict[str, str], submodules: tuple[str, ...] = ()):
    """``(__getattr__, __dir__)`` for ``package``: ``names`` maps an attribute to the submodule defining it;
    ``submodules`` are subpackages returned as modules."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        if name in names:
            value = getattr(importlib.import_module(f"{package}.{names[name]}"), name)
            namespace[name] = value          # later look-ups skip this function
            return value
        if name in submodules:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__

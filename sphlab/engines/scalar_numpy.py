"""The elementwise NumPy functions on scalars, for the numba engine's generated loops.

A pair function is written once with ``np.where``, ``np.minimum`` … and runs
on arrays in the NumPy engine. In the generated numba module the name ``np``
is this module: the functions below are their scalar counterparts (numba's
``np.where`` on scalars builds a 0-d array per call, ~800 ns), with NumPy's
NaN rules; every other name (``np.exp``, ``np.sqrt``, ``np.pi`` …) is NumPy's
own, which numba compiles to scalar code.
"""
from __future__ import annotations

import numpy as _np
from numba import njit


@njit(cache=True)
def where(condition, x, y):
    return x if condition else y


@njit(cache=True)
def minimum(a, b):
    return a if (a < b) | (a != a) else b      # a NaN propagates, as in NumPy; no branch


@njit(cache=True)
def maximum(a, b):
    return a if (a > b) | (a != a) else b


@njit(cache=True)
def clip(a, lo, hi):
    return minimum(maximum(a, lo), hi)


@njit(cache=True)
def abs(a):  # noqa: A001 - the NumPy name
    return a if a >= 0 else -a


absolute = abs


def __getattr__(name):
    return getattr(_np, name)

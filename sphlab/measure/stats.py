"""Time averages and bootstrap uncertainties of measured quantities."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import ParameterError
from ..validation import check_array, check_int, check_real

__all__ = ["Measured", "windowed", "bootstrap"]


@dataclass(frozen=True)
class Measured:
    """A measured value with its spread.

    Attributes
    ----------
    value : float
        Mean over the samples (units of the input).
    std : float
        Sample standard deviation (``ddof = 1``; ``nan`` for one sample).
    sem : float
        ``std / sqrt(n)``: standard error of the mean for *independent*
        samples (time series are correlated; treat it as a lower bound).
    n : int
        Number of samples.
    """

    value: float
    std: float
    sem: float
    n: int

    def __str__(self) -> str:
        return f"{self.value:.6g} ± {self.sem:.2g} (std {self.std:.2g}, n={self.n})"


def windowed(times, values, t_min: float | None = None, t_max: float | None = None) -> Measured:
    """Mean of ``values`` over the time window ``t_min <= t <= t_max``.

    Parameters
    ----------
    times : array_like, shape (n,)
        Sample times (s).
    values : array_like, shape (n,)
        Samples (any unit); ``nan`` samples inside the window are an error.
    t_min, t_max : float, optional
        Window bounds (s); open-ended where ``None``.

    Returns
    -------
    Measured
    """
    t = check_array("times", times, shape=(-1,))
    v = check_array("values", values, shape=(-1,))
    if t.shape != v.shape:
        raise ParameterError(f"times and values must have the same length, got {t.size} and {v.size}")
    sel = np.ones(t.size, dtype=bool)
    if t_min is not None:
        sel &= t >= check_real("t_min", t_min, "s")
    if t_max is not None:
        sel &= t <= check_real("t_max", t_max, "s")
    n = int(sel.sum())
    if n == 0:
        raise ParameterError(f"no samples in the window [{t_min}, {t_max}] s "
                             f"(times span [{t.min() if t.size else 'nan'}, {t.max() if t.size else 'nan'}] s)")
    w = v[sel]
    std = float(np.std(w, ddof=1)) if n > 1 else float("nan")
    return Measured(value=float(w.mean()), std=std, sem=std / np.sqrt(n), n=n)


def bootstrap(values, stat: Callable = np.mean, n_boot: int = 1000, *,
              rng: np.random.Generator) -> tuple[float, float]:
    """Statistic of ``values`` and its bootstrap standard error.

    Parameters
    ----------
    values : array_like, shape (n,)
        Samples (n >= 2); ``stat`` must return a scalar.
    stat : callable
        Statistic; called as ``stat(sample, axis=0)`` on a resampled array if
        it accepts ``axis`` (vectorised), else once per resample.
    n_boot : int
        Number of resamples, >= 2.
    rng : numpy.random.Generator
        Random generator (required: no global state).

    Returns
    -------
    value : float
        ``stat(values)``.
    std : float
        Standard deviation of the statistic over the resamples.
    """
    v = check_array("values", values, shape=(-1,))
    if v.shape[0] < 2:
        raise ParameterError(f"values must contain at least 2 samples, got shape {v.shape}")
    nb = check_int("n_boot", n_boot, 2)
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    idx = rng.integers(0, v.shape[0], size=(nb, v.shape[0]))
    try:
        boots = np.asarray(stat(v[idx].T, axis=0), dtype=float)
        if boots.shape[:1] != (nb,):
            raise TypeError
    except TypeError:
        boots = np.array([stat(v[i]) for i in idx], dtype=float)
    return float(np.asarray(stat(v), dtype=float)), float(np.std(boots, ddof=1))


def block_sem(values, n_blocks: int = 8) -> float:
    """Standard error of the mean of a correlated time series, from the spread of block means.

    The series is cut into ``n_blocks`` contiguous blocks of equal length; when
    the blocks are longer than the correlation time their means are
    independent and ``std(block means)/√n_blocks`` is the error of the overall
    mean (Flyvbjerg & Petersen 1989). The naive ``std/√n`` of correlated
    samples is too small by √(2τ/Δt).

    Parameters
    ----------
    values : array_like, shape (n,)
        Samples in time order, n >= 2·n_blocks; a remainder shorter than a block is dropped.
    n_blocks : int
        Number of blocks, >= 2.

    Returns
    -------
    float
        The standard error (the unit of ``values``).
    """
    v = check_array("values", values, shape=(-1,))
    nb = check_int("n_blocks", n_blocks, 2)
    if v.size < 2 * nb:
        raise ParameterError(f"values must hold at least 2*n_blocks = {2 * nb} samples, got {v.size}")
    m = v.size // nb
    means = v[:m * nb].reshape(nb, m).mean(axis=1)
    return float(np.std(means, ddof=1) / np.sqrt(nb))

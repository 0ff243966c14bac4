"""Triple-line (contact-line) tracking for dynamic contact angles (paper §3.2).

From a time series of meniscus measurements (contact-line height at each
wall, contact angles, curvature) this module derives

* the contact-line velocity v_t (a smoothed derivative, Savitzky–Golay),
* the capillary number Ca = η v_t / γ (paper Eq. 1),
* the steady window: the interval after which the meniscus curvature stops
  changing (the paper waits ≈ 60 ms at 10 mm/s before recording), refused
  where the angle still drifts by more than its noise (:func:`window_drift`),
* the (Ca, θ) samples in that window.

Units: time in s, positions in m, velocities in m/s, η in Pa·s, γ in N/m,
angles in degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import savgol_filter

from ..errors import ParameterError
from ..validation import check_array, check_int, check_nonnegative, check_positive, check_real


def capillary_number(eta: float, v_t, gamma: float):
    """``Ca = η |v_t| / γ`` (paper Eq. 1). ``eta`` in Pa·s, ``v_t`` in m/s, ``gamma`` in N/m."""
    eta = check_positive("eta", eta, "Pa s")
    gamma = check_positive("gamma", gamma, "N/m")
    return eta * np.abs(np.asarray(v_t, dtype=float)) / gamma


def _uniform(t: np.ndarray, y: np.ndarray):
    dt = np.diff(t)
    if dt.size and np.allclose(dt, dt.mean(), rtol=1e-6, atol=0.0):
        return t, y, False
    tu = np.linspace(t[0], t[-1], t.size)
    return tu, np.interp(tu, t, y), True


def smoothed_derivative(t, y, window: float, polyorder: int = 2) -> np.ndarray:
    """dy/dt by a Savitzky–Golay filter over a time ``window`` (s).

    Samples need not be uniform (they are resampled, differentiated and
    interpolated back).
    """
    t = check_array("t", t, shape=(-1,))
    y = check_array("y", y, shape=(-1,))
    if t.shape != y.shape:
        raise ParameterError(f"t and y must be 1D arrays of equal length, got {t.shape} and {y.shape}")
    polyorder = check_int("polyorder", polyorder, lo=0, hi=10)
    if t.size < polyorder + 2:
        raise ParameterError(f"need at least {polyorder + 2} samples for a derivative, got {t.size}")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    window = check_positive("window", window, "s")
    tu, yu, resampled = _uniform(t, y)
    dt = tu[1] - tu[0]
    n = int(round(window / dt)) | 1
    n = max(n, polyorder + 2 + (polyorder % 2 == 0))
    n = min(n, tu.size if tu.size % 2 == 1 else tu.size - 1)
    if n <= polyorder:
        d = np.gradient(yu, tu)
    else:
        d = savgol_filter(yu, n, polyorder, deriv=1, delta=dt, mode="interp")
    return np.interp(t, tu, d) if resampled else d


def steady_window(t, signal, window: float, rel_tol: float = 0.02, abs_tol: float = 0.0,
                  noise_k: float = 3.0):
    """Start of the steady window of ``signal`` (e.g. meniscus curvature, 1/m).

    The signal is steady from the first sample time ``t_s`` after which it
    stops drifting: for every sliding ``window`` (s) starting at or after
    ``t_s`` (and ending by the last sample), the mean over the window's second
    half differs from the mean over its first half by at most
    ``rel_tol·|mean| + abs_tol + noise_k·σ·√(1/n1 + 1/n2)``. Comparing
    half-window means, not the range of the raw samples, lets a noisy signal
    settle: sample noise enters the difference of the two means (of n1 and n2
    samples) with standard deviation σ·√(1/n1 + 1/n2), a drift in full. σ is
    the sample noise, estimated robustly from the successive differences
    (1.4826·MAD/√2, which a smooth trend does not inflate); the ``noise_k``
    term keeps a noise excursion from passing for a drift (at 3σ, one
    comparison in 370 for Gaussian noise; overlapping windows are strongly
    correlated). ``noise_k = 0`` compares the means with the tolerance alone.

    Parameters
    ----------
    t : array (s), increasing
    signal : array, same length (non-finite samples are ignored)
    window : float
        Sliding window (s), > 0.
    rel_tol, abs_tol : float
        Tolerance on the drift, relative to the window's mean and absolute (units of ``signal``).
    noise_k : float
        Allowance for sample noise, in standard deviations of the difference of the two means.

    Returns
    -------
    (t_s, t_end) or None
        ``None`` when no such ``t_s`` leaves at least one whole window before the end.
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(signal, dtype=float)
    if t.shape != s.shape or t.ndim != 1:
        raise ParameterError("t and signal must be 1D arrays of equal length")
    window = check_positive("window", window, "s")
    rel_tol = check_nonnegative("rel_tol", rel_tol)
    abs_tol = check_nonnegative("abs_tol", abs_tol)
    noise_k = check_nonnegative("noise_k", noise_k)
    if not np.all(np.isfinite(t)):
        raise ParameterError(f"t must be finite sample times (s); got {int(np.sum(~np.isfinite(t)))} non-finite")
    ok = np.isfinite(s)
    t, s = t[ok], s[ok]
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    if t.size < 4 or t[-1] - t[0] < 0.999 * window:
        return None
    cs = np.r_[0.0, np.cumsum(s)]
    # windows [t_i, t_i + window] that end by the last sample
    starts = np.arange(np.searchsorted(t, t[-1] - 0.999 * window, side="right"))
    mid = np.searchsorted(t, t[starts] + 0.5 * window, side="right")
    end = np.searchsorted(t, t[starts] + window, side="right")
    valid = (mid > starts) & (end > mid)
    n1, n2 = np.maximum(mid - starts, 1), np.maximum(end - mid, 1)
    a = np.where(valid, (cs[mid] - cs[starts]) / n1, 0.0)
    b = np.where(valid, (cs[end] - cs[mid]) / n2, 0.0)
    d = np.diff(s)
    sigma = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2.0)
    tol = rel_tol * np.abs(0.5 * (a + b)) + abs_tol + noise_k * sigma * np.sqrt(1.0 / n1 + 1.0 / n2)
    steady = ~valid | (np.abs(b - a) <= tol)
    bad = np.flatnonzero(~steady)
    start = 0 if bad.size == 0 else int(bad[-1]) + 1
    if start >= starts.size:
        return None
    return float(t[start]), float(t[-1])


@dataclass(frozen=True)
class WindowDrift:
    """How far a signal drifts over a window of samples, against its noise (units of the signal: deg for θ)."""

    #: least-squares slope × window length
    drift: float
    #: least-squares slope, per s
    rate: float
    #: standard error of ``drift``: the scatter about the fitted line, widened by its lag-one autocorrelation
    noise: float
    #: the window holds no drift beyond ``tol + noise_k · noise``
    steady: bool


def window_drift(t, signal, tol: float = 0.0, noise_k: float = 3.0) -> WindowDrift:
    """Drift of ``signal`` over the samples ``t`` (s) against its noise: is the window steady?

    The drift is the least-squares slope times the window length ``t[-1] - t[0]``; its noise is the slope's
    standard error times that length, σ_r·(t[-1] − t[0])/√Σ(t − t̄)² · √((1 + ρ)/(1 − ρ)), with σ_r the
    scatter of the samples about the fitted line and ρ ∈ [0, 0.8] its lag-one autocorrelation: a meniscus
    that sloshes makes slow, correlated excursions, and a window that holds a few of them cannot tell a
    trend from them as well as independent samples could. The window is steady when
    ``abs(drift) <= tol + noise_k·noise``; fewer than 4 finite samples cannot show it (not steady, NaN figures).

    Parameters
    ----------
    t : array (s), increasing
    signal : array, same length (non-finite samples are ignored)
    tol : float
        Drift allowed over the window, units of ``signal`` (deg for an angle), >= 0.
    noise_k : float
        Allowance for sample noise, in standard deviations of the drift, >= 0.
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(signal, dtype=float)
    if t.shape != s.shape or t.ndim != 1:
        raise ParameterError("t and signal must be 1D arrays of equal length")
    tol = check_nonnegative("tol", tol)
    noise_k = check_nonnegative("noise_k", noise_k)
    ok = np.isfinite(s) & np.isfinite(t)
    t, s = t[ok], s[ok]
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    if t.size < 4:
        return WindowDrift(math.nan, math.nan, math.nan, False)
    tc = t - t.mean()
    sxx = float(tc @ tc)
    span = float(t[-1] - t[0])
    rate = float(tc @ (s - s.mean())) / sxx
    res = s - s.mean() - rate * tc
    sigma = math.sqrt(float(res @ res) / (res.size - 2))
    rho = float(res[1:] @ res[:-1]) / float(res @ res) if float(res @ res) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.8)
    noise = sigma * span / math.sqrt(sxx) * math.sqrt((1.0 + rho) / (1.0 - rho))
    return WindowDrift(rate * span, rate, noise, bool(abs(rate * span) <= tol + noise_k * noise))


def meniscus_curvature_drift(theta: float, width: float, dtheta: float) -> float:
    """Change of meniscus curvature (1/m) that a change ``dtheta`` (deg) of the contact angle makes.

    A circular 2D meniscus meeting walls ``width`` (m) apart at ``theta``
    (deg) has curvature ``κ = 2 cos θ / width``, so ``abs(dκ) = 2 abs(sin θ) / width · dθ``
    (dθ in rad): the tolerance, in curvature, of a steady window asked for as
    an angle drift.
    """
    width = check_positive("width", width, "m")
    dtheta = check_positive("dtheta", dtheta, "deg")
    theta = check_real("theta", theta, "deg")
    if not 0.0 <= theta <= 180.0:
        raise ParameterError(f"theta must be a contact angle in [0, 180] deg, got {theta:g}")
    return 2.0 * abs(math.sin(math.radians(theta))) / width * math.radians(dtheta)


@dataclass
class DynamicAngleSamples:
    """(Ca, θ) samples of one run in its steady window (or, where none is steady, after ``t_min``), per wall side.

    ``steady``: θ does not drift over the samples (``drift``, deg; they start where the curvature settled,
    ``window`` in s, else at ``t_min``); ``summary`` carries θ's and Ca's means only then.
    """

    t: np.ndarray
    ca: np.ndarray
    theta: np.ndarray
    v_t: np.ndarray
    window: tuple | None
    side: str = "both"
    summary: dict = field(default_factory=dict)
    steady: bool = False
    drift: WindowDrift | None = None


def dynamic_angle_samples(t, contact_y, theta, eta: float, gamma: float, smooth: float,
                          curvature=None, steady: float | None = None, rel_tol: float = 0.05,
                          t_min: float | None = None, abs_tol: float = 0.0, angle_tol: float = 1.0,
                          noise_k: float = 2.0) -> DynamicAngleSamples:
    """Contact-line velocity, Ca and θ samples after the steady window starts, and whether θ is steady there.

    The samples start where the curvature settles (:func:`steady_window`), else at ``t_min``; they are steady
    when θ drifts over them by no more than ``angle_tol + noise_k·noise`` (:func:`window_drift`). ``summary``: ``steady``, ``theta_drift`` (deg over the
    window), ``theta_drift_rate`` (deg/s), ``theta_noise`` (deg, standard deviation of the drift from sample
    noise), ``v_t_mean``, ``v_t_std`` (m/s), ``n``, ``window_start``, ``window_end`` (s); only a steady window
    adds ``theta_mean``, ``theta_std`` (deg) and ``ca_mean``. The samples are kept either way (for plots).

    Parameters
    ----------
    t : array (s)
    contact_y : array (m)
        Contact-line height (mean of both walls, or one wall).
    theta : array (deg)
        Contact angle at the same times.
    eta, gamma : float
        Bulk viscosity (Pa·s) and surface tension (N/m) for Ca.
    smooth : float
        Savitzky–Golay window (s) for the velocity.
    curvature : array, optional
        Meniscus curvature (1/m) for the steady-window detector; without it
        (or when it never settles) samples after ``t_min`` are used.
    steady : float, optional
        Sliding window (s) of the detector (default: a quarter of the run).
    rel_tol, abs_tol : float
        Drift tolerance of :func:`steady_window` on ``curvature`` (relative; absolute, 1/m).
    t_min : float, optional
        Start of the samples (s) when no steady window is found (default: the first sample).
    angle_tol, noise_k : float
        Drift of θ (deg) allowed over the window, and the noise allowance (standard deviations of the drift;
        2: with ``angle_tol`` beside it a window of independent noise is refused far less than once in a
        thousand, while the correlated error bar of a sloshing meniscus still leaves a 16° drift refused).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(contact_y, dtype=float)
    th = np.asarray(theta, dtype=float)
    if th.shape != t.shape:
        raise ParameterError(f"theta must have one angle per sample time: shape {t.shape}, got {th.shape}")
    angle_tol = check_nonnegative("angle_tol", angle_tol, "deg")
    noise_k = check_nonnegative("noise_k", noise_k)
    v = smoothed_derivative(t, y, smooth)
    win = None
    if curvature is not None:
        win = steady_window(t, curvature, steady or 0.25 * (t[-1] - t[0]), rel_tol=rel_tol, abs_tol=abs_tol)
    t0 = win[0] if win else (t_min if t_min is not None else t[0])
    sel = (t >= t0) & np.isfinite(th) & np.isfinite(v)
    ca = capillary_number(eta, v[sel], gamma)
    drift = window_drift(t[sel], th[sel], angle_tol, noise_k)
    # the angle decides: the curvature's window only says where to start (a sloshing meniscus may never pass
    # the curvature test, whose noise allowance is that of independent samples, yet hold a steady mean angle)
    steady = drift.steady
    out = DynamicAngleSamples(t[sel], ca, th[sel], v[sel], win, steady=steady, drift=drift)
    if sel.any():
        out.summary = {"steady": steady, "theta_drift": drift.drift, "theta_drift_rate": drift.rate,
                       "theta_noise": drift.noise, "noise_k": noise_k, "v_t_mean": float(np.mean(v[sel])),
                       "v_t_std": float(np.std(v[sel])), "n": int(sel.sum()),
                       "window_start": None if win is None else win[0],
                       "window_end": None if win is None else win[1]}
        if steady:
            out.summary.update(theta_mean=float(np.mean(th[sel])), theta_std=float(np.std(th[sel])),
                               ca_mean=float(np.mean(ca)))
    return out

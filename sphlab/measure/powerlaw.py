"""Dynamic contact angle: the power law of Bao et al. (Eq. 2) and classic correlations.

Power law (paper Eq. 2): ``|cos θd − cos θs| = A · Ca^B``.

Correlations for the advancing angle, written with
``f = (cos θs − cos θd)/(1 + cos θs)`` (formulas.md):

* Jiang, Oh & Slattery (1979): ``f = tanh(4.96 Ca^0.702)``
* Bracke, De Voeght & Joos (1989): ``f = 2 Ca^0.5``
* Seebergh & Berg (1992): ``f = 2.24 Ca^0.54`` (``regime="primary"``) or
  ``f = 4.47 Ca^0.42`` (``regime="alternative"``); which regime holds where
  (a switch at ``Ca = 1e-3`` is quoted) is unconfirmed, so the caller chooses.
* Cox (1986): ``θd³ = θs³ + 9 Ca ln(L/Lm)`` (radians).

Angles in degrees, ``Ca = η v / γ`` dimensionless.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..validation import check_array, check_choice, check_nonnegative, check_range, check_real

__all__ = ["PowerLawFit", "fit_power_law", "cos_difference", "power_law_angle", "jiang_1979", "bracke_1989",
           "seebergh_berg_1992", "cox_1986"]


@dataclass(frozen=True)
class PowerLawFit:
    """Fit of ``y = A · Ca^B``.

    Attributes
    ----------
    A, B : float
        Amplitude and exponent.
    A_err, B_err : float
        Standard errors (from the fit covariance; ``A_err = A · σ(ln A)`` for
        the log–log fit).
    r2 : float
        Coefficient of determination (of ``ln y`` for ``"loglog"``, of ``y``
        for ``"nonlinear"``).
    n : int
        Number of points used.
    n_ignored : int
        Points dropped because ``Ca <= 0`` or ``y <= 0``.
    method : str
        ``"loglog"`` or ``"nonlinear"``.
    """

    A: float
    B: float
    A_err: float
    B_err: float
    r2: float
    n: int
    n_ignored: int
    method: str


def fit_power_law(ca, dcos, method: str = "loglog") -> PowerLawFit:
    """Fit ``|cos θd − cos θs| = A · Ca^B`` (Bao et al. Eq. 2).

    Parameters
    ----------
    ca : array_like, shape (n,)
        Capillary numbers (dimensionless).
    dcos : array_like, shape (n,)
        ``|cos θd − cos θs|`` (dimensionless), see :func:`cos_difference`.
    method : {"loglog", "nonlinear"}
        ``"loglog"``: ordinary least squares of ``ln y = ln A + B ln Ca``
        (equal relative errors). ``"nonlinear"``: least squares in ``y``
        itself (:func:`scipy.optimize.curve_fit`, equal absolute errors),
        started from the log–log fit.

    Returns
    -------
    PowerLawFit
        Entries with ``Ca <= 0`` or ``dcos <= 0`` (no logarithm) are ignored
        and counted in ``n_ignored``; at least 3 must remain.
    """
    check_choice("method", method, ("loglog", "nonlinear"))
    x = check_array("ca", ca, shape=(-1,))
    y = check_array("dcos", dcos, shape=(-1,))
    if x.shape != y.shape:
        raise ParameterError(f"ca and dcos must have the same length, got {x.size} and {y.size}")
    keep = (x > 0) & (y > 0)
    n = int(keep.sum())
    if n < 3:
        raise ParameterError(f"fit_power_law needs at least 3 points with ca > 0 and dcos > 0 "
                             f"(valid range: n >= 3), got {n} ({x.size - n} ignored)")
    lx, ly = np.log(x[keep]), np.log(y[keep])
    if np.ptp(lx) <= 1e-9 * max(1.0, float(np.abs(lx).max())):
        raise ParameterError("ca must not all be equal (their spread is below rounding: no exponent to fit)")
    design = np.column_stack([lx, np.ones(n)])
    (b, la), *_ = np.linalg.lstsq(design, ly, rcond=None)
    res = ly - (la + b * lx)
    s2 = float(res @ res) / (n - 2)
    cov = s2 * np.linalg.inv(design.T @ design)
    b_err, la_err = float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1]))
    a = float(np.exp(la))
    ss_tot = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / ss_tot if ss_tot > 0 else 1.0
    if method == "loglog":
        return PowerLawFit(A=a, B=float(b), A_err=a * la_err, B_err=b_err, r2=r2, n=n,
                           n_ignored=int(x.size - n), method=method)
    xs, ys = x[keep], y[keep]
    from scipy.optimize import curve_fit      # imported here: SciPy's optimize is slow to import
    popt, pcov = curve_fit(lambda c, A, B: A * c**B, xs, ys, p0=(a, float(b)), maxfev=10000)
    res = ys - popt[0] * xs ** popt[1]
    ss_tot = float(np.sum((ys - ys.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / ss_tot if ss_tot > 0 else 1.0
    return PowerLawFit(A=float(popt[0]), B=float(popt[1]), A_err=float(np.sqrt(pcov[0, 0])),
                       B_err=float(np.sqrt(pcov[1, 1])), r2=r2, n=n, n_ignored=int(x.size - n),
                       method=method)


def cos_difference(theta_d, theta_s):
    """``|cos θd − cos θs|`` for angles in degrees (the ordinate of Eq. 2)."""
    td = check_array("theta_d", theta_d)
    ts = check_array("theta_s", theta_s)
    out = np.abs(np.cos(np.radians(td)) - np.cos(np.radians(ts)))
    return float(out) if out.ndim == 0 else out


def _capillary_numbers(ca) -> np.ndarray:
    c = check_array("ca", ca)
    if np.any(c < 0):
        raise ParameterError("ca must be >= 0 (valid range: [0, inf))")
    return c


def _angles(ca, theta_s):
    c = _capillary_numbers(ca)
    t = check_array("theta_s", theta_s)
    if np.any((t < 0) | (t > 180)):
        raise ParameterError("theta_s must lie in [0, 180] degrees")
    return c, t


def _angle_of_cos(cd):
    """The angle (deg) whose cosine is ``cd``; NaN where ``|cd| > 1`` (a law beyond its range has no angle)."""
    cd = np.asarray(cd, dtype=float)
    out = np.where(np.abs(cd) <= 1.0, np.degrees(np.arccos(np.clip(cd, -1.0, 1.0))), np.nan)
    return float(out) if out.ndim == 0 else out


def _from_f(f, theta_s):
    cs = np.cos(np.radians(theta_s))
    return _angle_of_cos(cs - f * (1.0 + cs))


def power_law_angle(ca, theta_s: float, A: float, B: float, direction: str = "advance"):
    """θd (deg) of Eq. 2 at ``ca``: ``cos θd = cos θs ∓ A Ca^B`` (− advancing, + receding); NaN where the law
    leaves [−1, 1]. The inverse of :func:`fit_power_law` for drawing a fitted law as angles."""
    check_choice("direction", direction, ("advance", "recede"))
    c = _capillary_numbers(ca)
    ts = check_range("theta_s", theta_s, 0.0, 180.0, "deg")
    A = check_nonnegative("A", A)
    B = check_real("B", B)
    sign = 1.0 if direction == "advance" else -1.0
    return _angle_of_cos(np.cos(np.radians(ts)) - sign * A * c ** B)


def jiang_1979(ca, theta_s):
    """Advancing angle (deg) of Jiang, Oh & Slattery (1979): ``f = tanh(4.96 Ca^0.702)``.

    Parameters
    ----------
    ca : float or array_like
        Capillary number, >= 0.
    theta_s : float or array_like
        Static (advancing) angle, degrees in [0, 180].

    Returns
    -------
    float or numpy.ndarray
        ``θd`` in degrees.
    """
    c, t = _angles(ca, theta_s)
    return _from_f(np.tanh(4.96 * c**0.702), t)


def bracke_1989(ca, theta_s):
    """Advancing angle (deg) of Bracke, De Voeght & Joos (1989): ``f = 2 Ca^0.5``.

    ``nan`` where ``f > 1`` (``cos θd < −1``, outside the correlation's range).
    """
    c, t = _angles(ca, theta_s)
    return _from_f(2.0 * np.sqrt(c), t)


def seebergh_berg_1992(ca, theta_s, regime: str = "primary"):
    """Advancing angle (deg) of Seebergh & Berg (1992).

    Parameters
    ----------
    ca, theta_s : float or array_like
        Capillary number (>= 0) and static angle (degrees).
    regime : {"primary", "alternative"}
        ``"primary"``: ``f = 2.24 Ca^0.54``; ``"alternative"``: ``f = 4.47 Ca^0.42``
        (the other regime; where it applies is unconfirmed). ``nan`` where ``f > 1``.
    """
    check_choice("regime", regime, ("primary", "alternative"))
    c, t = _angles(ca, theta_s)
    a, b = (2.24, 0.54) if regime == "primary" else (4.47, 0.42)
    return _from_f(a * c**b, t)


def cox_1986(theta_s, ca, ln_ratio: float):
    """Cox (1986) ``θd³ = θs³ + 9 Ca ln(L/Lm)`` (angles in radians inside).

    Parameters
    ----------
    theta_s : float or array_like
        Static angle, degrees in [0, 180].
    ca : float or array_like
        Capillary number (negative for a receding line).
    ln_ratio : float
        ``ln(L/Lm)``: log of the macroscopic to microscopic (slip) length ratio.

    Returns
    -------
    float or numpy.ndarray
        ``θd`` in degrees; ``nan`` where ``θd³ < 0``. The cubic form is the
        small-angle approximation of Cox's ``g(θ)``, fair up to about 135°.
    """
    t = check_array("theta_s", theta_s)
    if np.any((t < 0) | (t > 180)):
        raise ParameterError("theta_s must lie in [0, 180] degrees")
    c = check_array("ca", ca)
    lr = check_real("ln_ratio", ln_ratio)
    cube = np.radians(t) ** 3 + 9.0 * c * lr
    with np.errstate(invalid="ignore"):
        out = np.where(cube >= 0.0, np.degrees(np.cbrt(cube)), np.nan)
    return float(out) if out.ndim == 0 else out

"""Equations of state for weakly-compressible SPH.

Units: density ρ in kg/m^d, pressure in Pa, sound speed in m/s.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .errors import ParameterError
from .validation import check_positive, check_real


def _stiffness(c0: float, rho0: float, chi: float, what: str) -> float:
    """c0² ρ0 / χ (Pa), refused where it over- or underflows (c0 = 1e200 m/s raised a bare OverflowError)."""
    with np.errstate(over="ignore", under="ignore"):
        B = float(np.float64(c0) ** 2 * rho0 / chi)
    if not (np.isfinite(B) and B > 0):
        raise ParameterError(f"the {what} = {B!r} Pa is not a positive finite number (c0 = {c0:g} m/s, "
                             f"rho0 = {rho0:g} kg/m^d): give c0 and rho0 of physical size")
    return B


class EquationOfState(ABC):
    """Abstract EOS p(ρ) with its inverse and the local sound speed."""

    rho0: float
    c0: float

    @abstractmethod
    def pressure(self, rho: np.ndarray) -> np.ndarray:
        """Pressure (Pa) from density (kg/m^d)."""

    @abstractmethod
    def density(self, p: np.ndarray) -> np.ndarray:
        """Inverse: density from pressure."""

    @abstractmethod
    def sound_speed(self, rho: np.ndarray) -> np.ndarray:
        """Local sound speed sqrt(dp/dρ) (m/s)."""


class TaitEOS(EquationOfState):
    """Tait equation of state (paper Eq. 5).

    ``p = c0² ρ0/χ [(ρ/ρ0)^χ − 1] + p_b``

    Parameters
    ----------
    rho0 : float
        Reference density ρ0 (kg/m^d).
    c0 : float
        Artificial sound speed c (m/s); the paper uses 3 m/s.
    chi : float
        Exponent χ (the paper's χ = 7).
    p_background : float
        Background pressure p_b (Pa), 0 by default.
    p_min : float or None
        Pressure floor (Pa): pressures below it are raised to it. ``p_min = 0``
        removes all tension (a common tensile-instability remedy; at a
        summation-density free surface it also removes the surface's own
        tension, docs/model.md §3). None (default): the plain Tait law.
        :meth:`density` stays the inverse of the unclamped law.
    """

    def __init__(self, rho0: float, c0: float, chi: float = 7.0, p_background: float = 0.0,
                 p_min: float | None = None) -> None:
        self.rho0 = check_positive("rho0", rho0, "kg/m^d")
        self.c0 = check_positive("c0", c0, "m/s")
        self.chi = check_positive("chi", chi)
        self.p_background = check_real("p_background", p_background, "Pa")
        self.p_min = None if p_min is None else check_real("p_min", p_min, "Pa")
        self.B = _stiffness(self.c0, self.rho0, self.chi, "Tait stiffness B = c0^2 rho0 / chi")

    def pressure(self, rho):
        p = self.B * ((np.asarray(rho) / self.rho0) ** self.chi - 1.0) + self.p_background
        return p if self.p_min is None else np.maximum(p, self.p_min)

    def density(self, p):
        arg = np.maximum((np.asarray(p) - self.p_background) / self.B + 1.0, 1e-12)
        return self.rho0 * arg ** (1.0 / self.chi)

    def sound_speed(self, rho):
        return self.c0 * (np.asarray(rho) / self.rho0) ** (0.5 * (self.chi - 1.0))

    def __repr__(self) -> str:
        floor = "" if self.p_min is None else f", p_min={self.p_min:g}"
        return f"TaitEOS(rho0={self.rho0:g}, c0={self.c0:g}, chi={self.chi:g}{floor})"


class LinearEOS(EquationOfState):
    """Linear (isothermal) EOS ``p = c0² (ρ − ρ0) + p_b`` (Morris et al. 1997)."""

    def __init__(self, rho0: float, c0: float, p_background: float = 0.0) -> None:
        self.rho0 = check_positive("rho0", rho0, "kg/m^d")
        self.c0 = check_positive("c0", c0, "m/s")
        self.p_background = check_real("p_background", p_background, "Pa")
        _stiffness(self.c0, self.rho0, 1.0, "bulk modulus c0^2 rho0")

    def pressure(self, rho):
        return self.c0 ** 2 * (np.asarray(rho) - self.rho0) + self.p_background

    def density(self, p):
        return np.maximum(self.rho0 + (np.asarray(p) - self.p_background) / self.c0 ** 2, 1e-12 * self.rho0)

    def sound_speed(self, rho):
        return np.full(np.shape(rho), self.c0)

    def __repr__(self) -> str:
        return f"LinearEOS(rho0={self.rho0:g}, c0={self.c0:g})"

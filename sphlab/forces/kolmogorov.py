"""The sinusoidal body force of Kolmogorov flow: a rheometer without walls or free surfaces."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..validation import check_int, check_positive, check_real
from .base import Force


class KolmogorovForcing(Force):
    """Body acceleration ``a_x = F sin(k y)``, ``k = 2π/λ`` (m/s²), on every fluid particle.

    In a box periodic along both axes, with λ its height, it drives the shear
    stress profile ``σ_xy(y) = (ρ F/k) cos(k y)`` whatever the liquid (the
    momentum balance of the steady, x-independent flow, ``dσ_xy/dy = −ρ F sin(k y)``); a
    Newtonian liquid of kinematic viscosity ν answers with
    ``u_x = F/(ν k²) (1 − exp(−ν k² t)) sin(k y)``. Not part of the paper's
    model: the forcing of :class:`~sphlab.scenes.kolmogorov.Kolmogorov`, which measures
    the viscosity and the yield stress of the model's liquid.

    Parameters
    ----------
    amplitude : float
        F (m/s²), finite; 0 makes the force inactive.
    wavelength : float
        λ (m), > 0.
    axis, across : int
        The force acts along ``axis`` and varies along ``across`` (defaults x and y).
    """

    groups = ()

    def __init__(self, amplitude: float, wavelength: float, axis: int = 0, across: int = 1) -> None:
        self.amplitude = check_real("amplitude", amplitude, "m/s^2")
        self.wavelength = check_positive("wavelength", wavelength, "m")
        self.axis = check_int("axis", axis, 0, 2)
        self.across = check_int("across", across, 0, 2)
        if self.axis == self.across:
            raise ParameterError(f"axis and across must differ, both are {self.axis}")

    @property
    def k(self) -> float:
        """Wavenumber 2π/λ (1/m)."""
        return 2.0 * math.pi / self.wavelength

    @property
    def active(self) -> bool:
        return self.amplitude != 0.0

    def setup(self, particles, kernel, eos):
        if max(self.axis, self.across) >= particles.dim:
            raise ParameterError(f"axis and across must be < dim = {particles.dim}, got {self.axis}, {self.across}")

    def accelerate(self, ctx, acc):
        f = ctx.fluid
        acc[f, self.axis] += self.amplitude * np.sin(self.k * ctx.particles.x[f, self.across])

    def __repr__(self) -> str:
        return f"KolmogorovForcing(F={self.amplitude:g} m/s^2, wavelength={self.wavelength:g} m)"

"""Smoothing kernels W(r, h).

Every kernel is written as ``W(r, h) = sigma_d(h) * w(q)`` with ``q = r/h``,
a dimensionless shape ``w`` and the normalisation ``sigma_d`` that makes
``∫ W dV = 1`` in ``d`` dimensions. Units: ``r`` and ``h`` in m, ``W`` in
m^-d, ``dW/dr`` in m^-(d+1).

Paper (Bao et al.) Eq. 7 prints the Gaussian as ``exp(-q²)/(h√π)``: that is
the **1D** normalisation. In 2D the correct factor is ``1/(π h²)`` and in 3D
``1/(π^{3/2} h³)`` (the factors PySPH uses, the framework the paper ran on).
The Gaussian is truncated at ``q = 3``; the mass it loses there is
``e^{-9} ≈ 1.2e-4`` (2D), i.e. Σ m W on a lattice at ρ0 is ≈ 0.99985 ρ0.
"""
from __future__ import annotations

import math
from abc import ABC

import numpy as np

from .validation import check_int, check_positive, check_choice


class Kernel(ABC):
    """Abstract smoothing kernel.

    Parameters
    ----------
    h : float
        Smoothing length (m), > 0.
    dim : int
        Spatial dimension, 1, 2 or 3.

    Notes
    -----
    Subclasses give the shape functions ``shapes = (w, dwdq)`` (module-level,
    elementwise in ``q``: the same functions run in the NumPy and the numba
    engine), the support ``q_max`` and the normalisation constants ``_sigma``
    (coefficient of ``h^-d`` for d = 1, 2, 3).
    """

    name: str = "kernel"
    q_max: float = 2.0
    _sigma: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __init__(self, h: float, dim: int = 2) -> None:
        self.h = check_positive("h", h, "m")
        self.dim = check_int("dim", dim, 1, 3)
        self.sigma = self._sigma[self.dim - 1] / self.h ** self.dim

    # --- dimensionless shape -------------------------------------------------
    #: the shape functions ``(w, dw/dq)``, elementwise in ``q`` (both engines evaluate these)
    shapes: tuple = ()
    #: 1D shape functions where they differ from the 2D/3D ones
    shapes_1d: tuple | None = None

    #: optional, for a shape that is a function of ``s = q²``: ``(w(s), (dw/dq)/q)`` as functions of ``s``
    #: (the engines then need no square root and no division per pair)
    shapes_q2: tuple | None = None
    #: optional: the constant ``c`` with ``(dw/dq)/q = c·w(q)`` everywhere (the Gaussian: −2), so that the
    #: engines take ``F = c W / h²`` from ``W`` with one product where both are needed at the same positions
    f_over_w: float | None = None

    @property
    def shape_functions(self) -> tuple:
        """``(w, dwdq)`` of this kernel's dimension: plain elementwise functions of ``q``."""
        return self.shapes_1d if self.dim == 1 and self.shapes_1d else self.shapes

    @property
    def shape_functions_q2(self) -> tuple | None:
        """:attr:`shapes_q2` where they hold for this kernel's dimension, else None."""
        return None if self.dim == 1 and self.shapes_1d else self.shapes_q2

    def w(self, q) -> np.ndarray:
        """Un-normalised shape w(q), zero for q >= q_max."""
        return self.shape_functions[0](np.asarray(q, dtype=float))

    def dwdq(self, q) -> np.ndarray:
        """Derivative dw/dq, zero for q >= q_max."""
        return self.shape_functions[1](np.asarray(q, dtype=float))

    # --- dimensional kernel --------------------------------------------------
    @property
    def support(self) -> float:
        """Support radius q_max·h (m): W = 0 beyond it."""
        return self.q_max * self.h

    def value(self, r) -> np.ndarray:
        """W(r, h) in m^-d."""
        q = np.asarray(r, dtype=float) / self.h
        return self.sigma * self.w(q)

    def derivative(self, r) -> np.ndarray:
        """Radial derivative dW/dr in m^-(d+1)."""
        q = np.asarray(r, dtype=float) / self.h
        return (self.sigma / self.h) * self.dwdq(q)

    def gradient(self, dx: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """Gradient ∇_i W(x_i − x_j) = dW/dr · dx/r for separations ``dx`` (n, d) in m.

        Zero at r = 0 (the kernel is smooth and symmetric there).
        """
        dx = np.asarray(dx, dtype=float)
        if r is None:
            r = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        with np.errstate(invalid="ignore", divide="ignore"):
            f = np.where(r > 0.0, self.derivative(r) / np.where(r > 0.0, r, 1.0), 0.0)
        return dx * f[:, None]

    def w0(self) -> float:
        """Self-contribution W(0, h) (m^-d)."""
        return float(self.sigma * self.w(np.zeros(1))[0])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(h={self.h:g}, dim={self.dim})"


def gaussian_w_q2(s):
    """Truncated Gaussian shape ``exp(−s)`` as a function of ``s = q²`` < 9, else 0."""
    return np.where(s < 9.0, np.exp(-s), 0.0)


def gaussian_f_q2(s):
    """``(dw/dq)/q = −2 exp(−s)`` of the truncated Gaussian, ``s = q²`` < 9, else 0."""
    return np.where(s < 9.0, -2.0 * np.exp(-s), 0.0)


def gaussian_w(q):
    """Truncated Gaussian shape ``exp(−q²)`` for q < 3, else 0."""
    return gaussian_w_q2(q * q)


def gaussian_dwdq(q):
    return q * gaussian_f_q2(q * q)


def cubic_w(q):
    """Cubic B-spline shape: ``1 − 3/2 q² + 3/4 q³`` (q ≤ 1), ``1/4 (2 − q)³`` (1 < q ≤ 2)."""
    t = np.maximum(2.0 - q, 0.0)
    s = np.maximum(1.0 - q, 0.0)
    return 0.25 * t * t * t - s * s * s


def cubic_dwdq(q):
    t = np.maximum(2.0 - q, 0.0)
    s = np.maximum(1.0 - q, 0.0)
    return -0.75 * t * t + 3.0 * s * s


def quintic_w(q):
    """Quintic spline shape ``(3−q)⁵ − 6(2−q)⁵ + 15(1−q)⁵``, terms dropped where negative."""
    a = np.maximum(3.0 - q, 0.0)
    b = np.maximum(2.0 - q, 0.0)
    c = np.maximum(1.0 - q, 0.0)
    return a ** 5 - 6.0 * b ** 5 + 15.0 * c ** 5


def quintic_dwdq(q):
    a = np.maximum(3.0 - q, 0.0)
    b = np.maximum(2.0 - q, 0.0)
    c = np.maximum(1.0 - q, 0.0)
    return -5.0 * (a ** 4 - 6.0 * b ** 4 + 15.0 * c ** 4)


def wendland_c2_w(q):
    """Wendland C2 shape (2D/3D): ``(1 − q/2)⁴ (2q + 1)``."""
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return t ** 4 * (2.0 * q + 1.0)


def wendland_c2_dwdq(q):
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return -5.0 * q * t ** 3


def wendland_c2_w_1d(q):
    """Wendland C2 shape (1D): ``(1 − q/2)³ (1.5 q + 1)``."""
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return t ** 3 * (1.5 * q + 1.0)


def wendland_c2_dwdq_1d(q):
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return -1.5 * t * t * (1.5 * q + 1.0) + 1.5 * t ** 3


def wendland_c4_w(q):
    """Wendland C4 shape (2D/3D): ``(1 − q/2)⁶ (35/12 q² + 3q + 1)``."""
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return t ** 6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)


def wendland_c4_dwdq(q):
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return -3.0 * t ** 5 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0) + t ** 6 * (35.0 / 6.0 * q + 3.0)


def wendland_c4_w_1d(q):
    """Wendland C4 shape (1D): ``(1 − q/2)⁵ (2q² + 2.5q + 1)``."""
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return t ** 5 * (2.0 * q * q + 2.5 * q + 1.0)


def wendland_c4_dwdq_1d(q):
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return -2.5 * t ** 4 * (2.0 * q * q + 2.5 * q + 1.0) + t ** 5 * (4.0 * q + 2.5)


class Gaussian(Kernel):
    """Gaussian kernel (paper Eq. 7), truncated at q = 3.

    ``W = sigma_d exp(-q²)`` with sigma_d = 1/(√π h), 1/(π h²), 1/(π^{3/2} h³).
    """

    name = "gaussian"
    q_max = 3.0
    _sigma = (1.0 / math.sqrt(math.pi), 1.0 / math.pi, 1.0 / math.pi ** 1.5)
    shapes = (gaussian_w, gaussian_dwdq)
    shapes_q2 = (gaussian_w_q2, gaussian_f_q2)
    f_over_w = -2.0


class CubicSpline(Kernel):
    """Cubic B-spline (paper Eq. 15; Monaghan & Lattanzio 1985), support 2h.

    sigma_d = 2/(3h), 10/(7π h²), 1/(π h³).
    """

    name = "cubic"
    q_max = 2.0
    _sigma = (2.0 / 3.0, 10.0 / (7.0 * math.pi), 1.0 / math.pi)
    shapes = (cubic_w, cubic_dwdq)


class QuinticSpline(Kernel):
    """Quintic spline (Morris, Fox & Zhu 1997), support 3h.

    sigma_d = 1/(120 h), 7/(478 π h²), 1/(120 π h³).
    """

    name = "quintic"
    q_max = 3.0
    _sigma = (1.0 / 120.0, 7.0 / (478.0 * math.pi), 1.0 / (120.0 * math.pi))
    shapes = (quintic_w, quintic_dwdq)


class WendlandC2(Kernel):
    """Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012), support 2h.

    sigma = 5/(8 h) (1D), 7/(4π h²), 21/(16π h³).
    """

    name = "wendland_c2"
    q_max = 2.0
    _sigma = (5.0 / 8.0, 7.0 / (4.0 * math.pi), 21.0 / (16.0 * math.pi))
    shapes = (wendland_c2_w, wendland_c2_dwdq)
    shapes_1d = (wendland_c2_w_1d, wendland_c2_dwdq_1d)


class WendlandC4(Kernel):
    """Wendland C4 kernel (Dehnen & Aly 2012), support 2h.

    sigma = 3/(4 h) (1D), 9/(4π h²), 495/(256π h³).
    """

    name = "wendland_c4"
    q_max = 2.0
    _sigma = (3.0 / 4.0, 9.0 / (4.0 * math.pi), 495.0 / (256.0 * math.pi))
    shapes = (wendland_c4_w, wendland_c4_dwdq)
    shapes_1d = (wendland_c4_w_1d, wendland_c4_dwdq_1d)


KERNELS: dict[str, type[Kernel]] = {
    cls.name: cls for cls in (Gaussian, CubicSpline, QuinticSpline, WendlandC2, WendlandC4)
}


def make_kernel(name: str, h: float, dim: int = 2) -> Kernel:
    """Build a kernel by name (``gaussian``, ``cubic``, ``quintic``, ``wendland_c2``, ``wendland_c4``)."""
    if isinstance(name, Kernel):
        return name
    check_choice("kernel", name, KERNELS)
    return KERNELS[name](h, dim)

"""Particle storage (structure of arrays) and simple particle generators.

All arrays are plain NumPy arrays; one row per particle. SI units: positions
in m, velocities in m/s, mass in kg (per unit depth in 2D: kg/m), density in
kg/m^d (2D: kg/m², which equals kg/m³ for unit depth), pressure in Pa.

Fluid particles are always stored first, solids after them
(:meth:`Particles.sorted_by_kind`): the solver relies on it so that a
fluid–solid pair list needs no kind look-ups.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, ParameterTypeError
from .validation import check_array, check_int, check_nonnegative, check_positive

FLUID: int = 0
SOLID: int = 1
KIND_NAMES = {FLUID: "fluid", SOLID: "solid"}


@dataclass
class Particles:
    """Structure-of-arrays particle set.

    Attributes
    ----------
    x : ndarray (n, d)
        Positions (m).
    v : ndarray (n, d)
        Velocities (m/s). For solids: the prescribed wall velocity.
    m : ndarray (n,)
        Masses (kg; per unit depth in 2D).
    rho : ndarray (n,)
        Densities (kg/m^d).
    p : ndarray (n,)
        Pressures (Pa).
    kind : ndarray (n,) int8
        ``FLUID`` (0) or ``SOLID`` (1).
    fields : dict[str, ndarray]
        Extra named per-particle arrays (first axis of length n), e.g. the
        wall normal ``"normal"`` (n, d) of solid particles or a ``"tag"``.
    """

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    kind: np.ndarray
    fields: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._validate(values=True)

    def _validate(self, values: bool) -> None:
        """Check types and shapes; with ``values`` also finiteness and positive masses and densities."""
        self.x = check_array("positions", self.x, finite=values)
        if self.x.ndim != 2 or self.x.shape[1] not in (1, 2, 3):
            raise ParameterError(f"positions must have shape (n, d) with d in 1..3, got {self.x.shape}")
        n, d = self.x.shape
        self.v = check_array("velocities", self.v, shape=(n, d), finite=values)
        self.m = check_array("mass", self.m, shape=(n,), finite=values)
        if values and np.any(self.m <= 0):
            raise ParameterError("mass must be > 0 kg for every particle (valid range: (0, inf))")
        self.rho = check_array("density", self.rho, shape=(n,), finite=values)
        if values and np.any(self.rho <= 0):
            raise ParameterError("density must be > 0 kg/m^d for every particle (valid range: (0, inf))")
        self.p = check_array("pressure", self.p, shape=(n,), finite=values)
        self.kind = _kinds(self.kind)
        if self.kind.shape != (n,):
            raise ParameterError(f"kind must be an (n,) array of 0 (fluid) or 1 (solid), got shape {self.kind.shape}")
        if not isinstance(self.fields, dict):
            raise ParameterTypeError(f"fields must be a dict of per-particle arrays, got {type(self.fields).__name__}")
        for name, arr in list(self.fields.items()):
            arr = np.asarray(arr)
            if arr.shape[:1] != (n,):
                raise ParameterError(f"field {name!r} must have first dimension n = {n}, got {arr.shape}")
            if name == "normal":
                # the wall normal orients the penetration check and the wall forces: NaN would disable them silently
                if arr.shape != (n, d):
                    raise ParameterError(f"field 'normal' must have shape (n, d) = {(n, d)}, got {arr.shape}")
                arr = check_array("field 'normal'", arr, shape=(n, d), finite=values)
            self.fields[name] = arr

    # --- construction --------------------------------------------------------
    @classmethod
    def create(cls, x, *, mass, rho0: float, kind=FLUID, v=None, **fields) -> "Particles":
        """Particles at positions ``x`` with uniform or per-particle ``mass`` (kg), density ``rho0``."""
        x = check_array("positions", x)
        if x.ndim == 1:
            x = x[:, None]
        n, d = x.shape
        rho0 = check_positive("rho0", rho0, "kg/m^d")
        m = _broadcast("mass", mass, (n,))
        v = np.zeros((n, d)) if v is None else _broadcast("velocities", v, (n, d))
        k = _kinds(kind)
        try:
            k = np.broadcast_to(k, (n,)).copy()
        except ValueError:
            raise ParameterError(f"kind must be a scalar or have shape {(n,)}, got {k.shape}") from None
        return cls(x=x.copy(), v=v, m=m, rho=np.full(n, rho0), p=np.zeros(n), kind=k, fields=dict(fields))

    @staticmethod
    def concatenate(parts: list["Particles"]) -> "Particles":
        """Join particle sets of equal dimension; fields missing in a part are zero-filled."""
        parts = [p for p in parts if p.n > 0]
        if not parts:
            raise ParameterError("concatenate needs at least one non-empty particle set")
        d = parts[0].dim
        if any(p.dim != d for p in parts):
            raise ParameterError("all particle sets must have the same dimension")
        names = sorted(set().union(*[p.fields.keys() for p in parts]))
        fields = {}
        for name in names:
            proto = next(p.fields[name] for p in parts if name in p.fields)
            fields[name] = np.concatenate([
                p.fields[name] if name in p.fields else np.zeros((p.n,) + proto.shape[1:], proto.dtype)
                for p in parts])
        cat = lambda a: np.concatenate([getattr(p, a) for p in parts])  # noqa: E731
        return Particles(cat("x"), cat("v"), cat("m"), cat("rho"), cat("p"), cat("kind"), fields)

    # --- views ---------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of particles."""
        return self.x.shape[0]

    @property
    def dim(self) -> int:
        """Spatial dimension."""
        return self.x.shape[1]

    @property
    def n_fluid(self) -> int:
        """Number of fluid particles."""
        return int(np.count_nonzero(self.kind == FLUID))

    @property
    def n_solid(self) -> int:
        """Number of solid particles."""
        return self.n - self.n_fluid

    @property
    def is_fluid(self) -> np.ndarray:
        return self.kind == FLUID

    @property
    def is_solid(self) -> np.ndarray:
        return self.kind == SOLID

    def fluid_spacing(self, rho0: float) -> float:
        """Nominal spacing of the liquid (m): ``(median fluid mass / rho0)^(1/d)``, rho0 in kg/m^d."""
        return (float(np.median(self.m[self.is_fluid])) / rho0) ** (1.0 / self.dim)

    def take(self, idx) -> "Particles":
        """A copy holding the particles ``idx`` (indices or boolean mask)."""
        return Particles(self.x[idx].copy(), self.v[idx].copy(), self.m[idx].copy(), self.rho[idx].copy(),
                         self.p[idx].copy(), self.kind[idx].copy(),
                         {k: a[idx].copy() for k, a in self.fields.items()})

    def sorted_by_kind(self) -> "Particles":
        """A copy with fluid particles first (stable order within each kind)."""
        order = np.argsort(self.kind, kind="stable")
        return self.take(order)

    def copy(self) -> "Particles":
        return self.take(slice(None))

    def arrays(self) -> dict[str, np.ndarray]:
        """All arrays by name (fields prefixed ``field_``), for saving."""
        out = dict(x=self.x, v=self.v, m=self.m, rho=self.rho, p=self.p, kind=self.kind)
        out.update({f"field_{k}": a for k, a in self.fields.items()})
        return out

    @classmethod
    def from_arrays(cls, arrays, check_values: bool = True) -> "Particles":
        """Inverse of :meth:`arrays`.

        ``check_values=False`` keeps the type, shape and kind checks but accepts
        non-finite values and non-positive masses or densities: the state of a
        diverged run, read for inspection (:func:`sphlab.io.load_snapshot`).
        """
        fields = {k[6:]: np.array(arrays[k]) for k in arrays if k.startswith("field_")}
        args = (np.array(arrays["x"]), np.array(arrays["v"]), np.array(arrays["m"]),
                np.array(arrays["rho"]), np.array(arrays["p"]), np.array(arrays["kind"]), fields)
        if check_values:
            return cls(*args)
        P = object.__new__(cls)
        P.x, P.v, P.m, P.rho, P.p, P.kind, P.fields = args
        P._validate(values=False)
        return P

    def kinetic_energy(self) -> float:
        """Total kinetic energy of the fluid (J; J/m in 2D)."""
        f = self.is_fluid
        return float(0.5 * np.sum(self.m[f] * np.einsum("ij,ij->i", self.v[f], self.v[f])))

    def momentum(self) -> np.ndarray:
        """Total linear momentum of the fluid (kg m/s)."""
        f = self.is_fluid
        return (self.m[f, None] * self.v[f]).sum(axis=0)

    def __repr__(self) -> str:
        return f"Particles(n={self.n}, dim={self.dim}, fluid={self.n_fluid}, solid={self.n_solid})"


def _kinds(value) -> np.ndarray:
    """Particle kinds as int8, refusing what a cast would silently change (0.7 -> 0, True -> 1, 256 -> 0)."""
    raw = np.asarray(value)
    if raw.dtype.kind not in "iuf" or (raw.dtype.kind == "f" and not np.all(np.isfinite(raw))):
        raise ParameterTypeError(f"kind must be integers 0 (fluid) or 1 (solid), got dtype {raw.dtype}")
    if not np.all(np.isin(raw, (FLUID, SOLID))):
        bad = np.unique(raw[~np.isin(raw, (FLUID, SOLID))])[:5].tolist()
        raise ParameterError(f"kind must be 0 (fluid) or 1 (solid) for every particle, got {bad}")
    return raw.astype(np.int8)


def _broadcast(name: str, value, shape: tuple, dtype=float) -> np.ndarray:
    """``value`` as an array of ``shape`` (a scalar or a matching array), or a ParameterError naming it."""
    arr = check_array(name, value, dtype=dtype)
    try:
        return np.broadcast_to(arr, shape).copy()
    except ValueError:
        raise ParameterError(f"{name} must be a scalar or have shape {shape}, got {arr.shape}") from None


# --- generators ----------------------------------------------------------------

def lattice(lo, hi, spacing: float, offset: float = 0.5) -> np.ndarray:
    """Square/cubic lattice points filling the box ``[lo, hi]`` (m).

    Points sit at ``lo + (k + offset)·spacing`` so that a box of side
    ``n·spacing`` holds exactly ``n`` points per direction, each owning a
    cell of volume ``spacing^d``.
    """
    spacing = check_positive("spacing", spacing, "m")
    lo = np.atleast_1d(check_array("lo", lo, finite=False))
    hi = np.atleast_1d(check_array("hi", hi, finite=False))
    if lo.shape != hi.shape or lo.ndim != 1 or not 1 <= lo.size <= 3:
        raise ParameterError(f"lo and hi must be vectors of equal length 1..3, got {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ParameterError("lo and hi must be finite")
    if np.any(hi <= lo):
        raise ParameterError(f"box must have hi > lo in every direction, got lo={lo.tolist()}, hi={hi.tolist()}")
    counts = np.floor((hi - lo) / spacing + 1e-9).astype(int)
    if np.any(counts < 1):
        raise ParameterError(f"spacing {spacing:g} m is larger than the box {(hi - lo).tolist()}")
    if np.prod(counts) > 50_000_000:
        raise ParameterError(f"lattice would hold {int(np.prod(counts))} points (> 5e7): spacing too small")
    axes = [lo[k] + (np.arange(counts[k]) + offset) * spacing for k in range(lo.size)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def box(lo, hi, spacing: float, rho0: float, kind: int = FLUID, **kw) -> Particles:
    """Particles on a lattice filling ``[lo, hi]``; mass ρ0·spacing^d each."""
    rho0 = check_positive("rho0", rho0, "kg/m^d")
    x = lattice(lo, hi, spacing)
    return Particles.create(x, mass=rho0 * spacing ** x.shape[1], rho0=rho0, kind=kind, **kw)


def circle(center, radius: float, spacing: float, rho0: float, kind: int = FLUID, **kw) -> Particles:
    """Lattice particles inside a disk (2D) or ball (3D) of ``radius`` (m) around ``center``."""
    radius = check_positive("radius", radius, "m")
    rho0 = check_positive("rho0", rho0, "kg/m^d")
    c = np.atleast_1d(np.asarray(center, dtype=float))
    x = lattice(c - radius, c + radius, spacing)
    x = x[np.sum((x - c) ** 2, axis=1) <= radius ** 2]
    if x.shape[0] == 0:
        raise ParameterError(f"radius {radius:g} m holds no lattice point at spacing {spacing:g} m")
    return Particles.create(x, mass=rho0 * spacing ** x.shape[1], rho0=rho0, kind=kind, **kw)


def wall_layers(lo, hi, spacing: float, normal, layers: int, rho0: float) -> Particles:
    """Solid particles: ``layers`` lattice rows behind the face of a wall.

    The wall's liquid-facing surface is the box face reached by moving along
    ``normal`` (unit vector pointing into the liquid, along an axis); rows sit
    at ``(k + 1/2)·spacing`` behind it. ``lo``/``hi`` give the wall's extent;
    along the normal axis only the face coordinate matters (``hi`` if the
    normal is +, ``lo`` if −). The ``normal`` field is stored for each particle.
    """
    layers = check_int("layers", layers, 1, 50)
    spacing = check_positive("spacing", spacing, "m")
    rho0 = check_positive("rho0", rho0, "kg/m^d")
    lo = np.atleast_1d(check_array("lo", lo)).copy()
    hi = np.atleast_1d(check_array("hi", hi)).copy()
    nrm = check_array("normal", normal, shape=lo.shape)
    ax = int(np.argmax(np.abs(nrm)))
    if not np.isclose(abs(nrm[ax]), 1.0) or np.count_nonzero(nrm) != 1:
        raise ParameterError(f"normal must be a unit vector along an axis, got {nrm.tolist()}")
    if nrm[ax] > 0:
        face = hi[ax]
        lo[ax], hi[ax] = face - layers * spacing, face
    else:
        face = lo[ax]
        lo[ax], hi[ax] = face, face + layers * spacing
    x = lattice(lo, hi, spacing)
    return Particles.create(x, mass=rho0 * spacing ** x.shape[1], rho0=rho0, kind=SOLID,
                            normal=np.tile(nrm, (x.shape[0], 1)))


def jitter(x: np.ndarray, amplitude: float, rng: np.random.Generator, min_gap: float = 0.0,
           boxsize=None, max_rounds: int = 500) -> np.ndarray:
    """Positions displaced uniformly by up to ±``amplitude`` (m) per axis.

    A small disorder (e.g. 0.1–0.3 L0) breaks the perfect start lattice, which
    otherwise behaves like a crystal under a pairwise cohesion force.

    Parameters
    ----------
    x : ndarray, shape (n, dim)
        Start positions (m), e.g. a :func:`lattice`.
    amplitude : float
        Largest displacement per axis (m), ≥ 0.
    rng : numpy.random.Generator
        The seeded generator that draws the displacements.
    min_gap : float
        Smallest distance (m) two displaced particles may keep, ≥ 0. ``0`` (the
        default) draws every displacement once — the plain uniform disorder. A
        positive gap re-draws, round after round, the displacement of one
        particle of every pair closer than it (random sequential adsorption
        around the lattice sites), so a strong disorder starts without the
        near-overlapping pairs whose repulsion a stiff pair force turns into a
        burst of kinetic energy.
    boxsize : float or array_like, optional
        Periodic box lengths (m) for the gap test; the returned positions are
        then wrapped into ``[0, boxsize)``.
    max_rounds : int
        Re-draw rounds before giving up (a :class:`~sphlab.errors.ParameterError`
        naming ``min_gap``: the gap is too large for the amplitude and spacing).
    """
    if not isinstance(rng, np.random.Generator):
        raise ParameterTypeError("rng must be a numpy.random.Generator (np.random.default_rng(seed))")
    x = check_array("positions", x)
    amplitude = check_nonnegative("amplitude", amplitude, "m")
    min_gap = check_nonnegative("min_gap", min_gap, "m")
    d = rng.uniform(-amplitude, amplitude, size=x.shape)
    if min_gap == 0.0:
        y = x + d
        return y if boxsize is None else np.mod(y, boxsize)
    from scipy.spatial import cKDTree
    for _ in range(check_int("max_rounds", max_rounds, lo=1)):
        y = x + d
        if boxsize is not None:
            y = np.mod(y, boxsize)
        close = cKDTree(y, boxsize=boxsize).query_pairs(min_gap, output_type="ndarray")
        if close.size == 0:
            return y
        redraw = np.unique(close[:, 1])
        d[redraw] = rng.uniform(-amplitude, amplitude, size=(redraw.size, x.shape[1]))
    raise ParameterError(f"min_gap = {min_gap:g} m: {close.shape[0]} pairs still closer after {max_rounds} rounds; "
                         f"use a smaller gap (valid range: 0 <= min_gap < the start spacing; a gap near the spacing "
                         f"leaves the amplitude {amplitude:g} m no room)")

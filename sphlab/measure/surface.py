"""Free-surface particle detection (2D and 3D).

A particle is on the free surface when its neighbourhood is one-sided. With
the neighbours ``j`` of particle ``i`` within ``r = radius_factor · spacing``
(taken among the particles themselves **and** the optional ``others``, e.g.
solid wall particles, so that liquid touching a wall is not flagged), two
indicators are computed:

* the centroid offset ``|⟨x_j⟩ − x_i| / spacing`` (0 in the bulk, about 0.6
  on a flat lattice edge with ``radius_factor = 2``), and
* the neighbour count, compared with the bulk count ``π r²/spacing² − 1``
  (2D) or ``(4/3) π r³/spacing³ − 1`` (3D) of a fluid whose volume per particle
  is ``spacing**dim``.

A particle is flagged when the offset exceeds ``threshold`` or the count is
below ``count_fraction`` times the bulk count (isolated particles, filaments).
Lengths in metres.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ParameterError
from ..validation import check_array, check_int, check_positive, check_range

__all__ = ["free_surface", "surface_indicators", "boundary_ring", "drop_shape", "radial_density_profile",
           "liquid_check", "LIQUID_RING_TOL"]

# Radii are enlarged by this relative amount so that lattice neighbours lying
# exactly at radius_factor*spacing are counted deterministically.
_RADIUS_TOL = 1e-9


def _check_positions(positions, others):
    pos = check_array("positions", positions, shape=(-1, -1))
    if pos.shape[1] not in (2, 3):
        raise ParameterError(f"positions must have shape (n, 2) or (n, 3), got {pos.shape}")
    if others is None:
        oth = np.empty((0, pos.shape[1]))
    else:
        oth = check_array("others", others, shape=(-1, pos.shape[1]))
    return pos, oth


def surface_indicators(positions, spacing: float, others=None,
                       radius_factor: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Centroid offset and neighbour count of every particle.

    Parameters
    ----------
    positions : array_like, shape (n, d), d in {2, 3}
        Particle positions (m).
    spacing : float
        Initial particle spacing (m), > 0.
    others : array_like, shape (m, d), optional
        Further particles (e.g. solid walls, m) counted as neighbours but not classified.
    radius_factor : float
        Neighbour radius in units of ``spacing``, in [1, 10].

    Returns
    -------
    offset : numpy.ndarray, shape (n,)
        ``|mean(x_j) − x_i| / spacing`` (dimensionless); ``inf`` with no neighbour.
    count : numpy.ndarray of int, shape (n,)
        Number of neighbours ``j != i`` within the radius.
    """
    pos, oth = _check_positions(positions, others)
    h = check_positive("spacing", spacing, "m")
    rf = check_range("radius_factor", radius_factor, 1.0, 10.0)
    n, dim = pos.shape
    r = rf * h * (1.0 + _RADIUS_TOL)
    count = np.zeros(n, dtype=np.int64)
    summ = np.zeros((n, dim))
    if n:
        tree = cKDTree(pos)
        pairs = tree.query_pairs(r, output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            dx = pos[j] - pos[i]
            count += np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
            for k in range(dim):
                summ[:, k] += np.bincount(i, weights=dx[:, k], minlength=n)
                summ[:, k] -= np.bincount(j, weights=dx[:, k], minlength=n)
        if len(oth):
            sdm = tree.sparse_distance_matrix(cKDTree(oth), r, output_type="ndarray")
            if len(sdm):
                i, j = sdm["i"], sdm["j"]
                dx = oth[j] - pos[i]
                count += np.bincount(i, minlength=n)
                for k in range(dim):
                    summ[:, k] += np.bincount(i, weights=dx[:, k], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        offset = np.linalg.norm(summ, axis=1) / np.maximum(count, 1) / h
    offset[count == 0] = np.inf
    return offset, count


def free_surface(positions, spacing: float, others=None, radius_factor: float = 2.0,
                 threshold: float = 0.25, count_fraction: float = 0.6) -> np.ndarray:
    """Boolean mask of free-surface particles.

    Parameters
    ----------
    positions : array_like, shape (n, d), d in {2, 3}
        Positions of the (liquid) particles to classify (m).
    spacing : float
        Initial particle spacing (m), > 0 (volume per particle ``spacing**d``).
    others : array_like, shape (m, d), optional
        Other particles, e.g. solid wall particles (m): they count as
        neighbours, so liquid next to a wall is not flagged.
    radius_factor : float
        Neighbour radius in units of ``spacing``, in [1, 10] (default 2).
    threshold : float
        Centroid-offset threshold in units of ``spacing``, in (0, 2]
        (default 0.25: a flat lattice edge gives 0.625, the row below it 0.18).
    count_fraction : float
        Flag particles with fewer neighbours than this fraction of the bulk
        count, in [0, 1] (default 0.6).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        ``True`` for free-surface particles.

    Raises
    ------
    ParameterError
        Bad shapes, non-finite positions, non-positive spacing, parameters
        out of range.
    """
    thr = check_range("threshold", threshold, 0.0, 2.0, lo_open=True)
    cf = check_range("count_fraction", count_fraction, 0.0, 1.0)
    offset, count = surface_indicators(positions, spacing, others, radius_factor)
    dim = np.asarray(positions).shape[1]
    rf = float(radius_factor)
    bulk = (math.pi * rf**2 if dim == 2 else 4.0 / 3.0 * math.pi * rf**3) - 1.0
    return (offset > thr) | (count < cf * bulk)


def boundary_ring(x, center, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Outermost particle of each of ``n_bins`` angular sectors around ``center`` (2D).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Positions (m).
    center : array_like, shape (2,)
        Centre of the sectors (m).
    n_bins : int
        Number of equal angular sectors, >= 1.

    Returns
    -------
    idx, radius : numpy.ndarray
        Indices of the outermost particles (one per non-empty sector) and
        their distances (m) to ``center``. Sectors without a particle are skipped.
    """
    n_bins = check_int("n_bins", n_bins, 1)
    x = check_array("x", x, shape=(-1, 2))
    if x.shape[0] == 0:
        raise ParameterError("x must hold at least one particle position")
    d = x - check_array("center", center, shape=(2,))
    ang = np.arctan2(d[:, 1], d[:, 0])
    rad = np.hypot(d[:, 0], d[:, 1])
    b = np.minimum(((ang + math.pi) / (2 * math.pi) * n_bins).astype(np.int64), n_bins - 1)
    order = np.lexsort((rad, b))            # by sector, then radius
    last = np.flatnonzero(np.r_[b[order][1:] != b[order][:-1], True])
    idx = order[last]
    return idx, rad[idx]


def drop_shape(x: np.ndarray, spacing: float) -> dict:
    """Shape of a 2D drop: fitted radius, circularity, boundary-radius spread.

    Parameters
    ----------
    x : ndarray (n, 2)
        Liquid positions (m).
    spacing : float
        Particle spacing L0 (m).

    Returns
    -------
    dict
        ``center`` (m), ``radius`` (m; the circle fitted to the outermost
        particles plus ``spacing/2``), ``radius_area`` (m; ``sqrt(n L0²/π)``),
        ``circularity`` (4πA/P² of the convex hull, 1 for a circle, π/4 for a
        square), ``spread`` (max − min distance of the outermost particles to
        the fitted centre, in units of L0), ``ring_rms`` (rms of that distance, L0).
    """
    from scipy.spatial import ConvexHull
    from .circle import fit_circle
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 2 or x.shape[0] < 8:
        raise ParameterError(f"drop_shape needs (n >= 8, 2) positions, got {x.shape}")
    r_a = math.sqrt(x.shape[0] * spacing ** 2 / math.pi)
    n_bins = max(16, int(2 * math.pi * r_a / (1.5 * spacing)))
    c0 = x.mean(axis=0)
    idx, _ = boundary_ring(x, c0, n_bins)
    fit = fit_circle(x[idx])
    idx, rad = boundary_ring(x, fit.center, n_bins)
    fit = fit_circle(x[idx])
    rad = np.linalg.norm(x[idx] - fit.center, axis=1)
    hull = ConvexHull(x)
    circ = 4.0 * math.pi * hull.volume / hull.area ** 2
    return {"center": fit.center, "radius": float(fit.radius + 0.5 * spacing), "radius_area": r_a,
            "circularity": float(circ), "spread": float((rad.max() - rad.min()) / spacing),
            "ring_rms": float(np.std(rad) / spacing)}


def radial_density_profile(x, mass, center, spacing: float, r_max: float, width: float | None = None,
                           r_core: float | None = None) -> dict:
    """Density in rings around ``center`` by counting mass: ``Σ m_i`` of the particles in a ring / its area (2D).

    A liquid fills its rings evenly; a drop that has condensed into concentric
    shells leaves rings empty and overfills others, while its outline can stay
    perfectly round. The SPH density (a kernel average over ~3 L0) smooths
    such shells away; counting the particles does not.

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Particle positions (m).
    mass : float or array_like, shape (n,)
        Particle masses (kg/m per unit depth in 2D).
    center : array_like, shape (2,)
        Centre of the rings (m), e.g. the fitted centre of :func:`drop_shape`.
    spacing : float
        Particle spacing L0 (m), > 0.
    r_max : float
        Outer radius of the last ring (m), > ``r_core``; rings that would cross it are dropped.
    width : float, optional
        Ring width (m), > 0; default ``spacing``.
    r_core : float, optional
        The innermost bin is the disc ``r < r_core`` (m), so that it holds enough
        particles (~30) to mean something; default ``3 spacing``.

    Returns
    -------
    dict
        ``edges`` (m, shape (k+1,)), ``rho`` (kg/m³ per unit depth, shape (k,)), ``count``
        (particles per bin, shape (k,)).
    """
    x = check_array("x", x, shape=(-1, 2))
    c = check_array("center", center, shape=(2,))
    L0 = check_positive("spacing", spacing, "m")
    w = L0 if width is None else check_positive("width", width, "m")
    rc = 3.0 * L0 if r_core is None else check_positive("r_core", r_core, "m")
    rmax = check_range("r_max", r_max, rc, None, "m", lo_open=True)
    m = np.broadcast_to(np.asarray(mass, dtype=float), (x.shape[0],))
    n_rings = int(math.floor((rmax - rc) / w + 1e-9))
    edges = np.r_[0.0, rc + w * np.arange(n_rings + 1)]
    r = np.hypot(x[:, 0] - c[0], x[:, 1] - c[1])
    k = np.searchsorted(edges, r, side="right") - 1
    inside = (k >= 0) & (k < edges.size - 1)
    nb = edges.size - 1
    mass_in = np.bincount(k[inside], m[inside], minlength=nb)
    count = np.bincount(k[inside], minlength=nb)
    area = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    return {"edges": edges, "rho": mass_in / area, "count": count}


#: largest relative deviation of a ring's counted density from the rings' mean that still reads as a liquid.
#: Measured: the default droplet (paper force, calibrate.DROPLET_PRESET, L0 = 25 µm) deviates by 0.15 and a
#: jittered square lattice by 0.10-0.17 (rings of one spacing hold few lattice points); a drop condensed into
#: shells has empty rings and rings at 2-4 times the mean.
LIQUID_RING_TOL = 0.3
#: a particle whose nearest neighbour is closer than this many spacings has paired up
LIQUID_PAIR_GAP = 0.35
#: how long before the state checked a pair must already have been a pair to count (s), where an earlier state is
#: given: a pairing instability binds two particles, a thermal liquid's particles also pass that close. Measured
#: (``benchmarks/pair_persistence.py``, the default droplet): the fluid set's pairs (no thermostat) are all still
#: paired with the same partner 0.13 ms later; of the thermal_core set's 3 % after 0.1 ms, of thermal's 20 %, while
#: 27-31 % of all particles keep their nearest neighbour that long
LIQUID_PAIR_LAG = 1.0e-4
#: largest share of paired particles that still reads as a liquid. Measured: 0 in the default droplet at its end
#: and in a lattice jittered by ±0.3 spacing (the scenes' start: no two closer than 0.4); about a quarter in a drop
#: of the soft cosine pair force at h_tm = 3h without a repulsive core (tutorial 06); most of a drop condensed into shells
LIQUID_PAIR_TOL = 0.01
#: a ring of the outer zone (between the rings' end and one spacing inside the edge) holding less than this share of
#: the inner rings' mean density is a gap: the surface layer has come off the liquid below it. Measured (the emptiest
#: outer ring of each model's default droplet): standard 1.41, thermal 0.68, fluid 0.69 of the mean; the quartic
#: profile over 9 L0 (wetting_model=quartic) 0.00, an empty ring below a dense surface shell
LIQUID_GAP_TOL = 0.25


def _nearest(x) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from each point of ``x`` to its nearest other point, and that point's index."""
    xa = np.asarray(x, dtype=float)
    d, i = cKDTree(xa).query(xa, 2)
    return d[:, 1], i[:, 1]


def liquid_check(x, mass, center, radius: float, spacing: float, rho0: float, depth: float = 3.0,
                 tol: float = LIQUID_RING_TOL, pair_tol: float = LIQUID_PAIR_TOL, x_before=None) -> dict:
    """Is a 2D drop a liquid inside? Even density in rings of one spacing, and its particles not paired up.

    The rings (:func:`radial_density_profile`) reach from the centre to ``depth``
    below the surface; the pairs are counted over the whole drop.

    Parameters
    ----------
    x, mass, center, spacing
        As in :func:`radial_density_profile` (m, kg/m, m, m).
    radius : float
        Drop radius (m), e.g. :func:`drop_shape`'s.
    rho0 : float
        Reference density (kg/m³), > 0: the densities are reported relative to it.
    depth : float
        Rings stop this many spacings below the surface, >= 0. The surface of a
        pair-force drop is layered: the ring 2-3 spacings below it holds 1.4 times the
        mean in the default droplet, which is no defect of the liquid inside.
    tol : float
        Largest relative deviation of a ring from the rings' mean density, in (0, 1).
    pair_tol : float
        Largest share of particles with a neighbour closer than ``LIQUID_PAIR_GAP`` spacings, in [0, 1):
        rings do not see particles that have paired up (the clusters of a soft pair force).
    x_before : array (n, 2) or None
        The same particles' positions (m) an earlier moment, e.g. :data:`LIQUID_PAIR_LAG` before ``x``:
        then a particle counts as paired only if its nearest neighbour was the same one, as close, then too
        (a pair that holds, not two particles passing each other). None: every close pair of ``x`` counts.

    Returns
    -------
    dict
        ``liquid`` (bool: no ring empty, every ring within ``tol`` of the mean, no ring of the outer zone
        below ``LIQUID_GAP_TOL`` of it, and at most ``pair_tol`` of the particles paired), ``paired_share``
        (held pairs where ``x_before`` is given), ``paired_share_state`` (the close pairs of ``x`` alone),
        ``surface_gap`` (bool) and ``surface_ring_min`` (the emptiest outer ring's density / the mean: the
        outer zone reaches from the rings' end to one spacing inside the edge), ``density_ring_min`` and
        ``density_ring_max`` (the extreme rings' density / ``rho0``), ``density_ring_dev`` (largest
        ``|ρ_ring/ρ_mean − 1|``), ``rings``, ``empty_rings`` (counts), ``tol``, ``profile``
        (:func:`radial_density_profile`'s dict) and ``message`` (one line, empty for a liquid).
        A drop too small for one ring gives ``liquid`` None.
    """
    rho0 = check_positive("rho0", rho0, "kg/m^3")
    depth = check_range("depth", depth, 0.0, None)
    tol = check_range("tol", tol, 0.0, 1.0, lo_open=True, hi_open=True)
    pair_tol = check_range("pair_tol", pair_tol, 0.0, 1.0, hi_open=True)
    L0 = check_positive("spacing", spacing, "m")
    if x_before is not None and np.shape(x_before) != np.shape(x):
        raise ParameterError(f"parameter 'x_before' has shape {np.shape(x_before)}; it must be the shape of x, "
                             f"{np.shape(x)} (the same particles an earlier moment)")
    r_max = float(radius) - depth * L0
    if r_max <= 4.0 * L0:
        nan = float("nan")
        return {"liquid": None, "paired_share": nan, "paired_share_state": nan, "surface_gap": None,
                "surface_ring_min": nan,
                "density_ring_min": nan, "density_ring_max": nan,
                "density_ring_dev": nan, "rings": 0, "empty_rings": 0, "tol": tol, "profile": None,
                "message": f"drop of radius {radius / L0:.1f} L0 too small for a radial density profile"}
    prof = radial_density_profile(x, mass, center, L0, r_max)
    rho = prof["rho"]
    mean = float(np.sum(rho * np.diff(prof["edges"] ** 2)) / prof["edges"][-1] ** 2)
    dev = float(np.max(np.abs(rho / mean - 1.0))) if mean > 0 else float("inf")
    empty = int(np.sum(prof["count"] == 0))
    near, partner = _nearest(x)
    close = near < LIQUID_PAIR_GAP * L0
    paired_state = float(np.mean(close))
    if x_before is not None:
        near_b, partner_b = _nearest(x_before)
        close &= (near_b < LIQUID_PAIR_GAP * L0) & (partner_b == partner)
    paired = float(np.mean(close))
    rings_ok = empty == 0 and dev <= tol
    # the outer zone: rings from where the even ones end to one spacing inside the edge
    outer = radial_density_profile(x, mass, center, L0, max(float(radius) - L0, r_max + L0))
    zone = outer["edges"][:-1] >= prof["edges"][-1] - 1e-9 * L0
    gap_min = float(np.min(outer["rho"][zone]) / mean) if zone.any() and mean > 0 else float("nan")
    gap = bool(gap_min < LIQUID_GAP_TOL)
    liquid = rings_ok and paired <= pair_tol and not gap
    why = []
    if gap:
        k = int(np.flatnonzero(zone)[np.argmin(outer["rho"][zone])])
        why.append(f"a gap under the surface: the ring {(float(radius) - outer['edges'][k + 1]) / L0:.1f}-"
                   f"{(float(radius) - outer['edges'][k]) / L0:.1f} L0 below the edge holds {gap_min:.0%} of the "
                   "mean density (the surface layer has come off the liquid below it)")
    if not rings_ok:
        why.append(f"{empty} of {rho.size} rings of 1 L0 empty, ring densities {rho.min() / rho0:.2f}-"
                   f"{rho.max() / rho0:.2f} rho0 (largest deviation {dev:.0%} of the mean, tolerance {tol:.0%})")
    if paired > pair_tol:
        held = ", the same one earlier too" if x_before is not None else ""
        why.append(f"{paired:.1%} of the particles paired up (a neighbour closer than {LIQUID_PAIR_GAP:g} L0{held}; "
                   f"tolerance {pair_tol:.0%})")
    msg = "" if liquid else (f"not a liquid inside: {'; '.join(why)}; the particles have condensed into shells, "
                             "pairs or clusters: check the pair force's range (against the kernel's) and its "
                             "repulsive core")
    return {"liquid": bool(liquid), "paired_share": paired, "paired_share_state": paired_state,
            "surface_gap": gap, "surface_ring_min": gap_min,
            "density_ring_min": float(rho.min() / rho0),
            "density_ring_max": float(rho.max() / rho0), "density_ring_dev": dev, "rings": int(rho.size),
            "empty_rings": empty, "tol": tol, "profile": prof, "message": msg}

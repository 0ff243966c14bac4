"""Numerical-stability stress tests: ``sphlab stress`` (also ``python -m sphlab.tools.stress``).

Time-step sweep
    For every registered scene (at a small size, :data:`PRESETS`) and every
    integrator, run with a *fixed* Δt = f × Δt_lim for each factor f in
    :data:`FACTORS`, where Δt_lim is the step the adaptive controller computes
    at the initial state (the minimum of the CFL, force and per-force limits,
    safety factor 1). Every run covers the same simulated time
    ``T = n_ref · Δt_lim``. A run is **stable** when (:data:`CRITERIA`):

    1. every step passes a :class:`~sphlab.solver.DivergenceCheck`: finite
       positions, velocities, densities and accelerations; fluid ρ/ρ0 within
       ``[0.8 r_min, 1.2 r_max]`` where ``[r_min, r_max]`` is the initial range
       (widened to at least [0.95, 1.05]); |v| < c0; no liquid inside solids;
    2. the kinetic energy stays bounded: ``max_t KE ≤ 10 · max_t KE_ref +
       ½ M (0.01 c0)²``, where ``KE_ref`` is the run of the same scene and
       integrator at the smallest factor and M the fluid mass.

    Every integrator starts from the same state (the scene built once with
    its default parameters at the :data:`PRESETS` size). The report gives,
    per scene and integrator, the largest factor up to which every factor
    was stable, a CSV table and a "stability map" PNG.

Diagnostics printed with every run
    tensile instability / clumping (the smallest fluid–fluid distance over
    the spacing at the end), wall penetration (fluid particles inside solids
    at the end), the density-ratio range and the kinetic-energy maximum.

Long run (``--long``)
    ``n`` steps (10⁵ by default) of a relaxed state (the droplet scene when it
    exists, else the hydrostatic column): drift of kinetic + gravitational +
    EOS internal energy, of momentum, mass and volume; escaped particles.

Parameter extremes (``--extremes``)
    Each scene parameter of :data:`EXTREMES` that a scene has (α1, α2, η*,
    η, substrate speed, resolution, artificial viscosity …) is run at very
    small and very large values; the table says what fails and how.

Check overhead (``--overhead``)
    The share of a step spent in the divergence checks and the last-good copy.
"""
from .cli import add_arguments, cmd_stress, main, register_cli
from .extremes import EXTREMES, ExtremeRun, check_overhead, internal_energy, long_run, parameter_extremes
from .sweep import CRITERIA, FACTORS, INTEGRATOR_ORDER, MAX_PARTICLES, N_REF, PRESETS, QUICK_FACTORS, QUICK_N_REF, \
    StabilityRun, available_scenes, computed_limit, kinetic_energy, largest_stable, markdown_table, min_pair_distance, \
    penetrating, plot_stability_map, run_factor, small_params, spacing, sweep_scene, write_csv

__all__ = ["add_arguments", "cmd_stress", "main", "register_cli", "EXTREMES", "ExtremeRun", "check_overhead",
           "internal_energy", "long_run", "parameter_extremes", "CRITERIA", "FACTORS", "INTEGRATOR_ORDER",
           "MAX_PARTICLES", "N_REF", "PRESETS", "QUICK_FACTORS", "QUICK_N_REF", "StabilityRun", "available_scenes",
           "computed_limit", "kinetic_energy", "largest_stable", "markdown_table", "min_pair_distance", "penetrating",
           "plot_stability_map", "run_factor", "small_params", "spacing", "sweep_scene", "write_csv"]

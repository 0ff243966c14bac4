"""Numerical-stability stress tests: ``sphlab stress`` (also ``python -m sphlab.tools.stress``).

Time-step sweep (:mod:`.sweep`)
    Every registered scene (small, :data:`PRESETS`) and integrator runs from one start state with a fixed
    Δt = f × Δt_lim for each f of :data:`FACTORS` (Δt_lim: the adaptive step at the start, safety 1), for the
    same simulated time ``n_ref · Δt_lim``. A run is stable (:data:`CRITERIA`) when every step passes a
    :class:`~sphlab.solver.DivergenceCheck` (finite state; fluid ρ/ρ0 within [0.8 r_min, 1.2 r_max] of the
    start, at least [0.95, 1.05]; |v| < c0; no liquid inside solids) and ``max KE ≤ 10 max KE_ref + ½ M
    (0.01 c0)²`` (KE_ref: the smallest factor's run). Reported: the largest factor up to which every factor
    was stable, a CSV table and a stability map PNG; per run, clumping (smallest fluid–fluid distance over
    the spacing), wall penetration, the density-ratio range and the kinetic-energy maximum.
Long run, parameter extremes, check overhead (:mod:`.extremes`)
    ``--long``: n steps (10⁵) of a relaxed state, the drift of kinetic + gravitational + EOS energy, momentum,
    mass, volume and escaped particles. ``--extremes``: each parameter of :data:`EXTREMES` a scene has, at
    very small and very large values; what fails and how. ``--overhead``: the share of a step spent in the
    divergence checks and the last-good copy.
"""
from .cli import add_arguments, cmd_stress, main, register_cli
from .extremes import EXTREMES, ExtremeRun, check_overhead, internal_energy, long_run, parameter_extremes
from .sweep import CRITERIA, FACTORS, INTEGRATOR_ORDER, MAX_PARTICLES, N_REF, PRESETS, QUICK_FACTORS, QUICK_N_REF, \
    StabilityRun, available_scenes, computed_limit, largest_stable, markdown_table, min_pair_distance, \
    penetrating, plot_stability_map, run_factor, small_params, spacing, sweep_scene, write_csv

__all__ = ["add_arguments", "cmd_stress", "main", "register_cli", "EXTREMES", "ExtremeRun", "check_overhead",
           "internal_energy", "long_run", "parameter_extremes", "CRITERIA", "FACTORS", "INTEGRATOR_ORDER",
           "MAX_PARTICLES", "N_REF", "PRESETS", "QUICK_FACTORS", "QUICK_N_REF", "StabilityRun", "available_scenes",
           "computed_limit", "largest_stable", "markdown_table", "min_pair_distance", "penetrating",
           "plot_stability_map", "run_factor", "small_params", "spacing", "sweep_scene", "write_csv"]

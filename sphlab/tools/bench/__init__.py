"""Benchmark suite: run time against error (``sphlab bench`` / ``python -m sphlab.tools.bench``).

For every registered scene with a spec (:data:`SCENE_SPECS`), each resolution × kernel × backend × precision
gets its timing (median wall time per step after a warm-up that includes compilation, µs per fluid
particle-step, neighbours per fluid particle, the pair-list rebuild fraction, peak ``tracemalloc`` memory in
MB) and, where the spec names one, a full ``Scene.run`` with the scene's own error against its reference:
the points of the run-time-vs-error (Pareto) plot. Also the reference block (3 600 fluid particles,
Gaussian kernel, h = 3 L0, continuity density, Tait, pressure + artificial viscosity) and "only the work the
scene needs": forces, groups and walls a scene does not need must cost nothing.

Outputs (``--out DIR``): ``bench.csv``, ``work.csv``, ``pareto.png`` and ``bench.txt``; ``--quick`` runs a
subset in under five minutes. Wall-clock timing on a possibly shared machine: compare ratios of one run.
"""
from .. import write_csv
from .cases import (NOT_MEASURABLE, SCENE_SPECS, Row, backend_env, block_rows, block_solver, error_invalid,
                    neighbours_per_particle, peak_memory, scene_error, scene_rows, set_precision, time_steps,
                    work_rows)
from .report import COLUMNS, axis_scale, format_table, format_work, machine, pareto_png
from .suite import cmd_bench, main, register_cli, run_suite

__all__ = ["NOT_MEASURABLE", "SCENE_SPECS", "Row", "backend_env", "block_rows", "block_solver", "error_invalid",
           "neighbours_per_particle", "peak_memory", "scene_error", "scene_rows", "set_precision", "time_steps",
           "work_rows", "COLUMNS", "axis_scale", "format_table", "format_work", "machine", "pareto_png", "write_csv",
           "cmd_bench", "main", "register_cli", "run_suite"]

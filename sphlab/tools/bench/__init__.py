"""Benchmark suite: run time against error (``sphlab bench`` / ``python -m sphlab.tools.bench``).

For every scene in the registry that has a benchmark spec (scenes not
written yet are skipped), each resolution × kernel × backend × precision
gets

* **timing** — median wall time per step over repeats (after a warm-up that
  includes numba's compilation and the first neighbour build), µs per fluid
  particle-step, neighbours per fluid particle, the pair-list rebuild
  fraction, and the peak memory of building the solver and stepping it
  (``tracemalloc``: Python and NumPy allocations, in MB);
* **error** — where the spec names one, a full scene run (``Scene.run``) to
  the spec's end time and the scene's own error against its reference
  (Poiseuille L2 vs the analytic start-up profile, hydrostatic pressure vs
  ρ g (H − y), dam-break front vs Martin & Moyce …), with that run's wall
  time: the points of the run-time-vs-error (Pareto) plot.

Also the reference block (3 600 fluid particles, Gaussian kernel,
h = 3 L0 cut at 3h, continuity density, Tait, pressure gradient + artificial
viscosity), and "only the work the scene needs": the same block with forces
it does not need (a wall force with no walls, zero coefficients, a wall no
force reads) must cost the same; fixed walls are not searched again when the
lists are rebuilt.

Outputs (``--out DIR``): ``bench.csv`` (one row per case), ``work.csv`` (the
needs table), ``pareto.png``, and ``bench.txt`` with the printed tables. ``--quick`` runs a
subset in well under five minutes. Timing is wall-clock on a possibly shared
machine: compare ratios measured in one run.
"""
from .cases import (NOT_MEASURABLE, SCENE_SPECS, Row, backend_env, block_rows, block_solver, error_invalid,
                    neighbours_per_particle, peak_memory, scene_error, scene_rows, set_precision, time_steps,
                    work_rows)
from .report import COLUMNS, axis_scale, format_table, format_work, machine, pareto_png, write_csv
from .suite import cmd_bench, main, register_cli, run_suite

__all__ = ["NOT_MEASURABLE", "SCENE_SPECS", "Row", "backend_env", "block_rows", "block_solver", "error_invalid",
           "neighbours_per_particle", "peak_memory", "scene_error", "scene_rows", "set_precision", "time_steps",
           "work_rows", "COLUMNS", "axis_scale", "format_table", "format_work", "machine", "pareto_png", "write_csv",
           "cmd_bench", "main", "register_cli", "run_suite"]

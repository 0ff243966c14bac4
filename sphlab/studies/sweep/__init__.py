"""Parameter sweeps: many independent scene runs, in parallel, restartable, safe to share.

Each case is one scene run with a dict of parameters, on spawned local processes (default), serially, or on
a Dask cluster (a scheduler address or a ``LocalCluster``). A finished case is written at once to
``OUT/cases/<id>.json`` (atomically); ``OUT/results.json`` and ``.csv`` are rebuilt from ``cases/`` (under a
file lock), whichever sweep ran each case. A rerun skips finished cases; a case that raises, diverges or
whose worker dies is recorded with its error and does not stop the others.

Sweeps may share one ``OUT``: a case is claimed with ``cases/<id>.lock`` (``O_EXCL``, pid and host); a live
claim is waited for, a dead one (same host) taken over. With ``handle_signals=True`` (the CLI) SIGINT/SIGTERM
terminate the workers, release the claims, rebuild the table and raise
:class:`~sphlab.errors.RunInterrupted`; workers die with their parent (Linux ``PR_SET_PDEATHSIG``).
"""
from .cli import cmd_sweep, register_cli
from .pools import case_id, grid, run_case
from .runner import POLL_S, Sweep, flatten

__all__ = ["Sweep", "case_id", "grid", "run_case", "flatten", "POLL_S", "cmd_sweep", "register_cli"]

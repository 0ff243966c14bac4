"""Parameter sweeps: many independent scene runs, in parallel, restartable, safe to share.

Each case is one scene run with a dict of parameters. Cases run on local
processes (one spawned process per case, default), serially, or on a Dask
cluster (``dask.distributed``: a scheduler address or a ``LocalCluster``), so
the same script scales from a laptop to a cluster without new code.

Every finished case is written at once to ``OUT/cases/<id>.json`` (atomically,
under a name unique to the writer); the table of all cases goes to
``OUT/results.json`` and ``OUT/results.csv``, rebuilt from ``cases/`` on every
write (under a file lock), so it lists every case in the directory, whichever
sweep ran it. Re-running a sweep skips cases already finished. A case that
raises (or diverges) is recorded with its error and does not stop the others;
so is a worker process that dies (SIGKILL, out of memory).

Several sweeps may share one ``OUT``: before running a case a sweep claims
it with ``cases/<id>.lock`` (created with ``O_EXCL``, holding its pid and
host); a case claimed by a live sweep is left to it and waited for, a claim
whose process is dead (same host) is taken over. SIGINT/SIGTERM stop a sweep
run with ``handle_signals=True`` (the CLI): its workers are terminated, its
claims released, the table rebuilt, and :class:`~sphlab.errors.RunInterrupted`
raised; workers also die with their parent (Linux ``PR_SET_PDEATHSIG``).
"""
from .cli import cmd_sweep, register_cli
from .pools import case_id, grid, run_case
from .runner import POLL_S, Sweep, flatten

__all__ = ["Sweep", "case_id", "grid", "run_case", "flatten", "POLL_S", "cmd_sweep", "register_cli"]

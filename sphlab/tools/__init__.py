"""Tools for the method's users: benchmarks of speed against error, stress tests, the reproduction table."""
from __future__ import annotations

import csv
import os
from dataclasses import asdict, is_dataclass


def write_csv(path: str, rows, float_format: str | None = None) -> str:
    """Rows (dataclasses or dicts, the first one's keys the columns) to the CSV file ``path``, its folder made;
    ``float_format`` (e.g. ``"{:.6g}"``) formats the floats. Returns ``path``."""
    rows = [asdict(r) if is_dataclass(r) else r for r in rows]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as fh:
        if rows:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows([{k: float_format.format(v) if float_format and isinstance(v, float) else v
                          for k, v in row.items()} for row in rows])
    return path

"""The JSON-rows-and-figure output shared by the benchmark scripts that plot their table (``--out``, ``--replot``)."""
from __future__ import annotations

import json
import os
from typing import Callable


def replot(json_path: str, out: str | None, plot: Callable[[list, str], str], name: str) -> str:
    """Redraw ``name`` (a PNG) from an earlier run's rows in ``json_path``, into ``out`` or beside the JSON."""
    with open(json_path) as fh:
        rows = json.load(fh)
    out = out or os.path.dirname(json_path) or "."
    os.makedirs(out, exist_ok=True)
    return plot(rows, os.path.join(out, name))


def save(rows: list, out: str, plot: Callable[[list, str], str], stem: str) -> str:
    """Write ``out/stem.json`` and draw ``out/stem.png``; returns the figure's path."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, f"{stem}.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
    return plot(rows, os.path.join(out, f"{stem}.png"))

"""``matplotlib.pyplot`` for the library's PNG writers, without taking a notebook's backend away."""
from __future__ import annotations

import sys


def pyplot():
    """``matplotlib.pyplot``, on the non-interactive Agg backend unless pyplot is already in use.

    The library's figure writers (calibration, benchmarks, stress maps, dynamic-contact-angle plots)
    only save PNGs. On a machine without a display Agg is what they need; but a session that already
    imported pyplot (Jupyter's inline backend, an interactive window) keeps its backend, so that its
    own figures are still shown after a library call.
    """
    import matplotlib
    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    return plt

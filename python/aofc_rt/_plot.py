"""matplotlib for the figures (the R-50 study, JSBSim, campaigns), imported only when a figure is drawn.

matplotlib is an optional dependency (the extra ``aofc_rt[plot]``): the library, the harness and
the study's numbers do without it.
"""
from __future__ import annotations

from typing import Any

INSTALL_HINT = "pip install aofc_rt[plot]"


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend; ImportError naming the extra when matplotlib is missing."""
    try:
        import matplotlib
    except ImportError as exc:
        raise ImportError(f"aofc_rt's figures need matplotlib, which is not installed: {INSTALL_HINT}") from exc
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt

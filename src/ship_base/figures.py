"""Figure helpers shared by the log plotter and the reproductions (matplotlib, no display needed)."""

from __future__ import annotations


def headless_pyplot():
    """``matplotlib.pyplot`` on the Agg backend (figures to files, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt

"""Lazy matplotlib import with a helpful message (matplotlib is the ``plot`` extra)."""


def pyplot():
    """Return ``matplotlib.pyplot``, using the non-interactive Agg backend if no display."""
    try:
        import matplotlib
    except ImportError:
        raise ImportError("plotting needs matplotlib: pip install 'roadform[plot]'") from None
    import os

    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt

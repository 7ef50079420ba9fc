"""The one way gearcosim makes a figure: a :class:`matplotlib.figure.Figure` outside pyplot.

A ``Figure`` made directly draws and saves with matplotlib's Agg renderer whatever backend is active
(``savefig`` picks the canvas of the file format), so nothing here calls ``matplotlib.use``: the
backend of the process (a notebook's inline backend, a desktop window) is left as it is, and no
figure is registered with pyplot (nothing to close, nothing shown by a later ``plt.show()``).
"""

from __future__ import annotations

from typing import Any

from matplotlib.figure import Figure

__all__ = ["new_figure"]


def new_figure(figsize: tuple[float, float], **kwargs: Any) -> Figure:
    """A new figure, not managed by pyplot.

    Parameters
    ----------
    figsize : tuple of float
        Width and height (inches).
    **kwargs
        Further :class:`matplotlib.figure.Figure` arguments (``dpi``, ``layout``).

    Returns
    -------
    matplotlib.figure.Figure
        Add axes with ``fig.subplots(...)``; save with ``fig.savefig(path)``.
    """
    return Figure(figsize=figsize, **kwargs)

"""Figures of runs and of the damper and gear models; study figures: gearcosim.study.figures.

Every figure is a :class:`matplotlib.figure.Figure` made by
:func:`gearcosim.plots.canvas.new_figure`, not through pyplot: gearcosim never selects a backend nor
keeps figures in pyplot's state, so a notebook or a script that uses gearcosim keeps its own backend
(``plt.show()`` still shows), and a returned figure is displayed by a notebook as it is (``fig`` as a
cell's last line) or saved with ``fig.savefig``.

Nothing is imported here: matplotlib is loaded by the first figure (``gearcosim.plots.canvas``), not
by a run that draws none.
"""

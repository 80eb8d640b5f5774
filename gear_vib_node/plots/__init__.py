"""Figures like the paper's (Mo et al. 2025, Machines 13:262) from the project's files: one
module per family (series, sweeps, stiffness, diagnostics), ``files`` picking the figures
for a file, ``style`` what they share.

The figures are drawn on ``matplotlib.figure.Figure`` objects (the Agg canvas), never through
pyplot: no display, no global backend state, safe in threads. matplotlib is imported only
when a figure is drawn, so the package works without it.
"""

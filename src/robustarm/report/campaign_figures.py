"""The figure of a Monte Carlo campaign: one histogram per metric."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..analysis.metrics import ROW_METRICS, ROW_UNITS
from .figures import plt, png_bytes


def histogram_figure(columns: Mapping[str, np.ndarray], units: Mapping[str, str], *, samples: int,
                     title: str = "Monte Carlo campaign"):
    """One histogram panel per metric (finite values).

    Parameters
    ----------
    columns : mapping of str to numpy.ndarray
        Each metric's value per sample, in the order the panels are drawn (at most six).
    units : mapping of str to str
        Each metric's unit, for the axis label.
    samples : int
        The number of samples, for the title.
    title : str
        The title's first part.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), constrained_layout=True)
    for ax, (name, values) in zip(axes.flat, columns.items()):
        finite = values[np.isfinite(values)]
        if len(finite):
            ax.hist(finite, bins=min(40, max(5, int(np.sqrt(len(finite))))), color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no finite values", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(f"{name} ({units[name]})")
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{title}: {samples} samples")
    return fig


def histogram_png(table) -> bytes:
    """The histograms of a campaign's ``samples`` table (a pyarrow Table) as PNG bytes.

    ``robustarm campaign`` passes it to :func:`robustarm.studies.campaign.run_campaign` (``histograms=``), so the
    study writes ``histograms.png`` with its data, atomically, while drawing stays here.
    """
    columns = {name: table.column(name).to_numpy() for name in ROW_METRICS}
    return png_bytes(histogram_figure(columns, ROW_UNITS, samples=table.num_rows))


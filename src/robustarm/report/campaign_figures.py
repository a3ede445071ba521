"""The campaign's figure: one histogram panel per metric."""

from __future__ import annotations

import numpy as np

from ..studies.campaign import METRIC_UNITS, METRICS
from .figures import png_bytes, plt


def histogram_figure(table: pa.Table, *, title: str = "Monte Carlo campaign"):
    """One histogram panel per metric (finite values) of a campaign's ``samples`` table."""
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), constrained_layout=True)
    for ax, name in zip(axes.flat, METRICS):
        values = table.column(name).to_numpy()
        finite = values[np.isfinite(values)]
        if len(finite):
            ax.hist(finite, bins=min(40, max(5, int(np.sqrt(len(finite))))), color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no finite values", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(f"{name} ({METRIC_UNITS[name]})")
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{title}: {table.num_rows} samples")
    return fig


def histogram_png(table) -> bytes:
    """:func:`histogram_figure` as PNG bytes (``run_campaign(..., histograms=histogram_png)``)."""
    return png_bytes(histogram_figure(table))

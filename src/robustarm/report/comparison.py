"""Printed numbers against computed ones, and the table that shows them."""

from __future__ import annotations

from ..studies.reproduction.comparison import Comparison
from . import html

__all__ = ["Comparison", "comparison_table", "fmt"]


def fmt(value: float) -> str:
    """Ten significant figures: enough to see every printed digit."""
    return f"{value:.10g}"


def comparison_table(comparisons: list[Comparison]) -> html.Table:
    """Printed against computed, erratum rows highlighted."""
    return html.Table(
        ("quantity", "where", "printed", "computed", "agrees", "note"),
        tuple((c.quantity, c.where, c.printed, fmt(c.computed), "yes" if c.agrees else "no — erratum", c.note)
              for c in comparisons),
        tuple("ok" if c.agrees else "erratum" for c in comparisons),
    )

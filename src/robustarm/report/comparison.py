"""Printed numbers against computed ones, and the table that shows them."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from decimal import Decimal

from . import html


@dataclass(frozen=True)
class Comparison:
    """A printed number against the computed one.

    ``agrees`` when they match to half a unit in the printed number's last
    digit — correct to the last printed digit.
    """

    quantity: str
    where: str
    printed: str
    computed: float
    note: str = ""

    @property
    def tolerance(self) -> float:
        exponent = Decimal(self.printed).as_tuple().exponent
        return 0.5 * 10.0 ** int(exponent)

    @property
    def agrees(self) -> bool:
        return abs(self.computed - float(self.printed)) <= self.tolerance

    def as_dict(self) -> dict:
        return dataclasses.asdict(self) | {"tolerance": self.tolerance, "agrees": self.agrees}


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

"""A printed number against the computed one: a row of data the report shows as a table."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from decimal import Decimal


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
        """Half a unit in the printed number's last digit."""
        exponent = Decimal(self.printed).as_tuple().exponent
        return 0.5 * 10.0 ** int(exponent)

    @property
    def agrees(self) -> bool:
        """True when the computed number rounds to the printed one."""
        return abs(self.computed - float(self.printed)) <= self.tolerance

    def as_dict(self) -> dict:
        """The fields, the tolerance and the verdict, for ``results.json``."""
        return dataclasses.asdict(self) | {"tolerance": self.tolerance, "agrees": self.agrees}

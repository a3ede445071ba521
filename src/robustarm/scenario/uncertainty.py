"""The ``[uncertainty]`` table: the box of true plants and the state tube (issue 13 §1).

Keys (every one optional):

* ``masses = [[lo, hi], ...]`` — kg, each link's tip mass (planar arms only);
* ``mass``, ``coriolis``, ``gravity = [lo, hi]`` — relative errors of ``M``, ``C``, ``N`` (> -1);
* ``payload = [lo, hi]`` — kg, a point mass at the last tip (planar arms);
* ``viscous = [lo, hi]`` (N m s/rad), ``coulomb = [lo, hi]`` (N m) — each joint's coefficient, >= 0;
* ``state_tube = [rad, rad/s]`` — how far each joint's angle and rate may be from the reference's; default
  the size of the initial error (the largest entry of ``|q0 - q_d(0)|`` and ``|qdot0 - qdot_d(0)|``, both);
* ``max_cells`` — the branch and bound's budget per bound (cells enclosed); default 40000 for a planar or
  seed arm, 4000 for a DH/URDF arm (each of whose cells costs about a hundred times more). A smaller budget
  gives looser upper bounds, never unsound ones.

A key an arm kind cannot honour is refused naming it (from
:class:`~robustarm.analysis.uncertainty_bounds.UncertainArm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.uncertainty_bounds import UncertainArm, UncertaintyBounds, uncertainty_bounds
from ..models.manipulator import ArmModel
from ..limits import BOUND_CELLS
from ._tables import NUMBER, Table

RANGES = ("mass", "coriolis", "gravity", "payload", "viscous", "coulomb")


@dataclass(frozen=True)
class UncertaintySettings:
    """The parsed ``[uncertainty]``: the plants' box and the tube, rad and rad/s."""

    family: UncertainArm
    tube_q: float
    tube_qdot: float
    max_cells: int | None = None

    def as_dict(self) -> dict:
        return self.family.as_dict() | {"state_tube": [self.tube_q, self.tube_qdot], "max_cells": self.max_cells}

    def bounds(self, reference, t_final: float, progress=None) -> UncertaintyBounds:
        """The perturbation bounds of this box over ``reference``'s tube up to ``t_final``."""
        return uncertainty_bounds(self.family, reference, t_final, tube_q=self.tube_q, tube_qdot=self.tube_qdot,
                                  max_cells=self.max_cells, progress=progress)


def _pair(table: Table, key: str, value) -> list[float]:
    if not isinstance(value, list) or len(value) != 2 or any(
            isinstance(v, bool) or not isinstance(v, NUMBER) or not np.isfinite(v) for v in value):
        raise table.error(f"expected a range [lo, hi] of two finite numbers, got {value!r}", key)
    return [float(v) for v in value]


def parse_uncertainty(table: Table, nominal: ArmModel, error_q: float, error_qdot: float) -> UncertaintySettings:
    """``[uncertainty]`` of an arm scenario; ``error_q``, ``error_qdot`` the initial error's size (the tube's
    default)."""
    ranges = {key: _pair(table, key, table.get(key)) for key in RANGES if key in table.data}
    for key in RANGES:
        table.used.add(key)
    masses = table.get("masses", None, kind=list)
    if masses is not None:
        masses = [_pair(table, f"masses[{i}]", r) for i, r in enumerate(masses)]
    default = max(error_q, error_qdot)
    tube = table.get("state_tube", [default, default], kind=list)
    tube = _pair(table, "state_tube", tube)
    if min(tube) < 0:
        raise table.error(f"expected two numbers >= 0 (rad, rad/s), got {tube!r}", "state_tube")
    max_cells = table.get("max_cells", None, kind=int)
    if max_cells is not None and not 1 <= max_cells <= BOUND_CELLS:
        raise table.error(f"expected an integer in [1, {BOUND_CELLS}] (cells per bound), got {max_cells!r}",
                          "max_cells")
    family = table.build(UncertainArm, nominal=nominal, masses=masses, **ranges)
    table.finish()
    return UncertaintySettings(family, *tube, max_cells=max_cells)

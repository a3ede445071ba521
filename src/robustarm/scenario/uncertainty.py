"""The ``[uncertainty]`` table: the box of true plants and the state tube (issue 13 §1).

Keys (every one optional):

* ``masses = [[lo, hi], ...]`` — kg, each link's tip mass (planar arms only);
* ``mass``, ``coriolis``, ``gravity = [lo, hi]`` — relative errors of ``M``, ``C``, ``N`` (> -1);
* ``payload = [lo, hi]`` — kg, a point mass at the last tip (planar arms);
* ``viscous = [lo, hi]`` (N m s/rad), ``coulomb = [lo, hi]`` (N m) — each joint's coefficient, >= 0;
* ``state_tube = [rad, rad/s]`` — how far each joint's angle and rate may be from the reference's; default
  the size of the initial error (the largest entry of ``|q0 - q_d(0)|`` and ``|qdot0 - qdot_d(0)|``, both);
* ``max_cells`` — the branch and bound's budget per bound (cells enclosed); default 15000 for a planar or
  seed arm, 4000 for a DH/URDF arm (each of whose cells costs about a hundred times more). A smaller budget
  gives looser upper bounds, never unsound ones;
* ``[[uncertainty.body]]`` (``body``) — per-body boxes of inertial parameters: ``name`` (a URDF link's name, or a
  DH or planar arm's 1-based link index, an integer or a string), ``mass = [lo, hi]`` (kg),
  ``com = [[lo, hi], [lo, hi], [lo, hi]]`` (m, in the body's own frame), ``inertia = [lo, hi]`` (the scale of
  its rotational inertia about the centre of mass); on a planar arm only ``mass`` (its ``masses`` entry);
* ``[uncertainty.ellipsoid]`` (``ellipsoid``) — ``bodies``, ``mean`` (10 standard parameters per body),
  ``covariance``, ``confidence`` (default 0.99): the set of :class:`~robustarm.models.inertial.InertialEllipsoid`;
* ``time_limit`` — s of wall time for the whole derivation, > 0 (default 60,
  :data:`~robustarm.analysis.uncertainty.TIME_LIMIT`): when it runs out the branch and bound stops with
  the upper bounds it has (sound, only looser; the bounds' status is ``time_limit`` and the verdict says so).
  ``robustarm bounds --time-limit S`` replaces it (:func:`with_time_limit`, before the scenario is read). The
  derivation reports its progress (:mod:`robustarm.progress`) every few seconds.

A key an arm kind cannot honour is refused naming it (from
:class:`~robustarm.analysis.uncertainty.UncertainArm`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.uncertainty import TIME_LIMIT, UncertainArm, UncertaintyBounds, uncertainty_bounds
from ..protocols import ArmModel
from .. import _validate
from .._validate import shown
from ..limits import BOUND_CELLS, STATE_TUBE
from ._tables import NUMBER, Table

RANGES = ("mass", "coriolis", "gravity", "payload", "viscous", "coulomb")


@dataclass(frozen=True)
class UncertaintySettings:
    """The parsed ``[uncertainty]``: the plants' box and the tube, rad and rad/s."""

    family: UncertainArm
    tube_q: float | None
    tube_qdot: float | None
    max_cells: int | None = None
    keys: tuple[str, ...] = ()
    """The keys the table gave (a derived bound's message names those it came from)."""
    time_limit: float = TIME_LIMIT
    """s of wall time for the derivation (``time_limit``)."""

    def with_initial_error(self, error_q: float, error_qdot: float) -> UncertaintySettings:
        """With no ``state_tube`` key (``tube_q`` None: read before the reference is known), the tube's default:
        the initial error's size, the larger of ``error_q`` and ``error_qdot``, both entries."""
        if self.tube_q is not None:
            return self
        default = max(error_q, error_qdot)
        return dataclasses.replace(self, tube_q=default, tube_qdot=default)

    def as_dict(self) -> dict:
        return self.family.as_dict() | {"state_tube": [self.tube_q, self.tube_qdot], "max_cells": self.max_cells,
                                        "time_limit": self.time_limit}

    def bounds(self, reference, t_final: float, progress=None) -> UncertaintyBounds:
        """The perturbation bounds of this box over ``reference``'s tube up to ``t_final`` (within
        ``time_limit``; progress to ``progress`` or the enclosing :func:`robustarm.progress.reporting` sink)."""
        return uncertainty_bounds(self.family, reference, t_final, tube_q=self.tube_q, tube_qdot=self.tube_qdot,
                                  max_cells=self.max_cells, time_limit=self.time_limit, progress=progress)


def with_time_limit(data: Mapping[str, Any], seconds: float) -> dict:
    """The scenario document ``data`` with its ``[uncertainty] time_limit`` replaced by ``seconds`` (the bounds
    command's ``--time-limit``; checked when the table is parsed); ``data`` unchanged when it has no
    ``[uncertainty]`` table (then there is nothing to derive, and the command says so)."""
    table = data.get("uncertainty")
    if not isinstance(table, Mapping):
        return dict(data)
    return dict(data) | {"uncertainty": dict(table) | {"time_limit": seconds}}


def _pair(table: Table, key: str, value) -> list[float]:
    if not isinstance(value, list) or len(value) != 2 or any(
            isinstance(v, bool) or not isinstance(v, NUMBER) or not np.isfinite(v) for v in value):
        raise table.error(f"expected a range [lo, hi] of two finite numbers, got {shown(value)}", key)
    return [float(v) for v in value]


def _bodies(table: Table, rows) -> list[dict] | None:
    """``[[uncertainty.body]]``: each table's keys, read through the registry; their values are checked (and
    refused naming ``body[i].key``) by :class:`~robustarm.models.inertial.BodyBox`."""
    if rows is None:
        return None
    if not all(isinstance(data, Mapping) for data in rows):
        raise table.error(f"expected an array of tables [[uncertainty.body]] (name and any of mass, com, inertia), "
                          f"got {shown(rows)}", "body")
    out = []
    for i, data in enumerate(rows):
        row = table.child(f"body[{i}]", data)
        out.append({key: row.get(key) for key in ("name", "mass", "com", "inertia") if key in row.data or key == "name"})
        row.finish()
    return out


def _ellipsoid(table: Table, data) -> dict | None:
    """``[uncertainty.ellipsoid]``'s keys, read through the registry; checked (naming ``ellipsoid.key``) by
    :class:`~robustarm.models.inertial.InertialEllipsoid`."""
    if data is None:
        return None
    sub = table.child("ellipsoid", data)
    out = {key: sub.get(key) for key in ("bodies", "mean", "covariance", "confidence")}
    sub.finish()
    return out


def parse_uncertainty(table: Table, nominal: ArmModel, error_q: float | None = None,
                      error_qdot: float | None = None) -> UncertaintySettings:
    """``[uncertainty]`` of an arm scenario; ``error_q``, ``error_qdot`` the initial error's size (the tube's
    default; None: not known yet, set by :meth:`UncertaintySettings.with_initial_error`)."""
    ranges = {key: _pair(table, key, table.get(key)) for key in RANGES if key in table.data}
    for key in RANGES:
        table.mark(key)
    masses = table.get("masses")
    if masses is not None:
        masses = [_pair(table, f"masses[{i}]", r) for i, r in enumerate(masses)]
    tube = table.get("state_tube")
    if tube is not None:
        tube = _pair(table, "state_tube", tube)
        if min(tube) < 0:
            raise table.error(f"expected two numbers >= 0 (rad, rad/s), got {shown(tube)}", "state_tube")
        for value, unit in zip(tube, ("rad", "rad/s")):
            table.build(_validate.within, name="state_tube", value=value, low=0.0, high=STATE_TUBE, unit=unit)
    max_cells = table.get("max_cells")
    if max_cells is not None and not 1 <= max_cells <= BOUND_CELLS:
        raise table.error(f"expected an integer in [1, {BOUND_CELLS}] (cells per bound), got {shown(max_cells)}",
                          "max_cells")
    time_limit = table.get("time_limit")
    if not np.isfinite(time_limit) or time_limit <= 0:
        raise table.error(f"expected a finite number > 0 (s of wall time for the bounds), got {shown(time_limit)}",
                          "time_limit")
    sets = {"bodies": _bodies(table, table.get("body")), "ellipsoid": _ellipsoid(table, table.get("ellipsoid"))}
    family = table.build(UncertainArm, nominal=nominal, masses=masses, **{k: v for k, v in sets.items() if v},
                         **ranges)
    table.finish()
    settings = UncertaintySettings(family, *(tube or (None, None)), max_cells=max_cells, keys=tuple(sorted(table.data)),
                                   time_limit=float(time_limit))
    return settings if error_q is None else settings.with_initial_error(error_q, error_qdot)

"""The worst case of a quantity over a box: the search behind a bound's ``lower`` value (issue 25 §3).

A bound's lower value is a value actually attained: the largest the search evaluates. The search uses what is
known of the quantity's shape over the box, :class:`SearchSpace`:

* **vertex groups**: coordinates in which the quantity is convex (at every value of the others), so that its
  maximum over their box is at one of the box's vertices. Their values are never searched inside: a point
  takes each group at its low or its high end, and the ascent enumerates the ends (every vertex when there
  are at most :data:`ENUMERATED` of them, else one group flipped at a time until no flip helps). A group's
  coordinates move together (a joint's viscous and Coulomb coefficients: both torques have the sign of the
  joint's rate, so the friction torque's extremes are both coefficients low or both high);
* **continuous** coordinates (time, the state's offsets, masses): a local ascent, L-BFGS-B with
  finite-difference gradients on the box scaled to the unit cube;
* **corners**, continuous coordinates whose maximum is usually at an end (the state's offsets: the worst state
  is usually on the tube's boundary): each start's ascent first takes them at their ends, flipped like vertex
  groups (a cheap ascent in few continuous dimensions), and the best point found is then ascended in all the
  continuous coordinates, so that a maximum inside their ranges is found too;
* the rest are left as the start has them (the quantity does not depend on them).

:func:`boundary_points` screens the box where worst cases usually are: time on a jittered grid, every other
coordinate at a random end (the tube's corners, the parameters' vertices). :func:`worst_case` ascends from the
best points of a screening within an evaluation budget and a deadline; every value it reports is one the
evaluation returned at the point it reports.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["ENUMERATED", "SearchSpace", "boundary_points", "worst_case"]

ENUMERATED = 16
"""At most this many vertices are enumerated in a vertex ascent; more are ascended one group flip at a time."""

ROUNDS = 3
"""Alternations of vertex and continuous ascent from one point, at most (they stop when a round no longer
improves)."""

CONTINUOUS_EVALUATIONS = 300
"""Evaluations of one continuous ascent (L-BFGS-B's ``maxfun``: its finite-difference gradients included)."""

IMPROVEMENT = 1e-9
"""Relative increase below which an ascent round counts as no improvement (ends a point's rounds)."""

GAIN = 1e-3
"""Relative increase of the best value below which a start counts as idle (:func:`worst_case`'s ``patience``)."""

POLISH = 1.0 / 3.0
"""The part of the evaluations and of the time left kept for the final ascent of the best point in every
continuous coordinate (when there are corners)."""


@dataclass(frozen=True)
class SearchSpace:
    """A box ``[lo, hi]`` and the shape of a quantity over it (see the module docstring).

    Attributes
    ----------
    lo, hi : ndarray
        The box, ``lo <= hi``.
    vertex_groups : tuple of tuple of int
        Coordinates taken at their ends, each group's together (all low or all high).
    continuous : tuple of int
        Coordinates ascended continuously (a side of zero width is skipped).
    corners : tuple of int
        Continuous coordinates each start first takes at their ends.
    """

    lo: np.ndarray
    hi: np.ndarray
    vertex_groups: tuple[tuple[int, ...], ...]
    continuous: tuple[int, ...]
    corners: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.lo, dtype=float), np.asarray(self.hi, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 1 or np.any(lo > hi):
            raise InputError(f"lo, hi: expected two vectors of one length with lo <= hi, got {lo!r}, {hi!r}")
        if not set(self.corners) <= set(self.continuous):
            raise InputError(f"corners: expected continuous coordinates, got {self.corners!r} (continuous "
                             f"{self.continuous!r})")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        # a group whose every side has zero width has one vertex: nothing to enumerate
        object.__setattr__(self, "vertex_groups", tuple(tuple(g) for g in self.vertex_groups
                                                        if np.any(hi[list(g)] > lo[list(g)])))
        object.__setattr__(self, "continuous", tuple(i for i in self.continuous if hi[i] > lo[i]))
        object.__setattr__(self, "corners", tuple(i for i in self.corners if hi[i] > lo[i]))

    def at_vertex(self, z: np.ndarray, group: tuple[int, ...], high: bool) -> np.ndarray:
        """``z`` with ``group``'s coordinates at their high (or low) ends."""
        out = z.copy()
        out[list(group)] = (self.hi if high else self.lo)[list(group)]
        return out

    def without_corners(self) -> SearchSpace:
        """The space with the corners fixed: only the other continuous coordinates ascended."""
        return dataclasses.replace(self, continuous=tuple(i for i in self.continuous if i not in self.corners),
                                   corners=())


def boundary_points(space: SearchSpace, count: int, rng: np.random.Generator, time_index: int = 0) -> np.ndarray:
    """``count`` points, shape (count, d): coordinate ``time_index`` on a jittered grid of its range, every other
    coordinate at its low or its high end at random (a vertex group's together)."""
    lo, hi = space.lo, space.hi
    ends = rng.random((count, len(lo))) < 0.5
    for group in space.vertex_groups:
        ends[:, list(group)] = ends[:, [group[0]]]
    points = np.where(ends, hi, lo)
    points[:, time_index] = lo[time_index] + (hi[time_index] - lo[time_index]) * (
        (np.arange(count) + rng.random(count)) / count)
    return points


class _Spent(Exception):
    """The search's budget (evaluations or time) ran out."""


class _Tracked:
    """The quantity, evaluated within a budget, remembering the best point it saw."""

    def __init__(self, evaluate: Callable[[np.ndarray], float], evaluations: int, deadline: float):
        self.evaluate, self.left, self.deadline = evaluate, evaluations, deadline
        self.best, self.best_z, self.count = -np.inf, None, 0

    def __call__(self, z: np.ndarray) -> float:
        if self.left <= 0 or time.monotonic() >= self.deadline:
            raise _Spent
        self.left -= 1
        self.count += 1
        value = float(self.evaluate(z))
        if not np.isfinite(value):
            value = -np.inf   # an overflow is no candidate (norms are >= 0)
        if value > self.best:
            self.best, self.best_z = value, z.copy()
        return value


def _vertex_ascent(f: _Tracked, space: SearchSpace, z: np.ndarray, value: float) -> tuple[float, np.ndarray]:
    """The best vertex from ``z`` (the other coordinates fixed): every vertex, or group flips until none helps.

    A group inside its range (a start off the vertices) goes to the better of its two ends, which is at least as
    good (the quantity is convex in it): the point returned is a vertex in every group."""
    groups = space.vertex_groups
    if not groups:
        return value, z
    if 2 ** len(groups) <= ENUMERATED:
        best_value, best = -np.inf, z
        for highs in itertools.product((False, True), repeat=len(groups)):
            candidate = z
            for group, high in zip(groups, highs):
                candidate = space.at_vertex(candidate, group, high)
            found = value if np.array_equal(candidate, z) else f(candidate)
            if found > best_value:
                best_value, best = found, candidate
        return best_value, best
    improved = True
    while improved:
        improved = False
        for group in groups:
            at_high = np.array_equal(z[list(group)], space.hi[list(group)])
            at_low = np.array_equal(z[list(group)], space.lo[list(group)])
            candidates = [space.at_vertex(z, group, high) for high in (False, True)
                          if not (at_high if high else at_low)]
            found = [f(c) for c in candidates]
            i = int(np.argmax(found))
            if found[i] > value or not (at_high or at_low):
                improved = improved or found[i] > value
                value, z = found[i], candidates[i]
    return value, z


def _continuous_ascent(f: _Tracked, space: SearchSpace, z: np.ndarray, value: float) -> tuple[float, np.ndarray]:
    """L-BFGS-B on the continuous coordinates (scaled to the unit cube), from ``z``; its best point."""
    free = list(space.continuous)
    if not free:
        return value, z
    from scipy.optimize import minimize   # here: only a derivation of bounds searches

    lo, width = space.lo[free], space.hi[free] - space.lo[free]
    best = [value, z]

    def objective(x):
        point = z.copy()
        point[free] = lo + width * np.clip(x, 0.0, 1.0)
        found = f(point)
        if found > best[0]:
            best[:] = [found, point]
        return -found if np.isfinite(found) else 0.0

    minimize(objective, (z[free] - lo) / width, method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(free),
             options={"maxfun": CONTINUOUS_EVALUATIONS})
    return best[0], best[1]


def _corner_ascent(f: _Tracked, space: SearchSpace, z: np.ndarray, value: float) -> tuple[float, np.ndarray]:
    """The best vertex from ``z`` (:func:`_vertex_ascent`), then one corner flipped at a time, each with the
    vertex best for it (a rate's sign flips its friction torque's, so the best friction vertex with it), until no
    flip helps: the point returned is at an end of every corner and a vertex in every group."""
    value, z = _vertex_ascent(f, space, z, value)
    improved = True
    while improved:
        improved = False
        for i in space.corners:
            options = []
            for end in (space.lo[i], space.hi[i]):
                if end != z[i]:
                    candidate = z.copy()
                    candidate[i] = end
                    options.append(_vertex_ascent(f, space, candidate, f(candidate)))
            found, candidate = max(options, key=lambda option: option[0])
            if found > value or len(options) == 2:   # a corner inside its range goes to its better end
                improved = improved or found > value
                value, z = found, candidate
    return value, z


def _ascend(f: _Tracked, space: SearchSpace, z: np.ndarray, coarse: bool) -> None:
    """From ``z``, ascents alternated until a round no longer improves (``f`` keeps the best point): ``coarse``,
    the corner ascent and a continuous one in the other continuous coordinates; else the vertex ascent and a
    continuous one in every continuous coordinate."""
    value = f(z)
    inner = space.without_corners() if coarse else space
    for _ in range(ROUNDS):
        before = value
        value, z = (_corner_ascent if coarse else _vertex_ascent)(f, space, z, value)
        value, z = _continuous_ascent(f, inner, z, value)
        if value <= before + IMPROVEMENT * abs(before):
            break


def worst_case(evaluate: Callable[[np.ndarray], float], space: SearchSpace, starts: np.ndarray, *,
               evaluations: int, deadline: float = np.inf, patience: int | None = None,
               report: Callable[[float, int, int], None] | None = None) -> tuple[float, np.ndarray, int]:
    """The largest value of ``evaluate`` found by ascents from ``starts`` (shape (S, d), best first).

    Each start is ascended with its corners at their ends (:func:`_corner_ascent`), until ``patience``
    starts in a row have not raised the best value by :data:`GAIN` or the evaluations and time left for them are
    spent (all but :data:`POLISH` of them when there are corners); the best point is then ascended in every
    continuous coordinate with the rest. ``time.monotonic()`` past ``deadline`` ends the search with the best
    point evaluated so far. ``report(best, start, of)`` after each start and after the final ascent.

    Returns
    -------
    value, z, count : float, ndarray, int
        ``evaluate(z) == value`` (the best evaluation, or the first start's when none was made: then
        ``value`` is ``-inf``) and the evaluations made.
    """
    starts = np.asarray(starts, dtype=float)
    now = time.monotonic()
    keep = POLISH if space.corners else 0.0
    f = _Tracked(evaluate, int(evaluations * (1.0 - keep)), now + (deadline - now) * (1.0 - keep))
    idle = 0
    for i, z in enumerate(starts):
        if patience is not None and idle >= patience:
            break
        before = f.best
        try:
            _ascend(f, space, z, coarse=bool(space.corners))
        except _Spent:
            break
        finally:
            idle = 0 if f.best > before and (before == -np.inf or f.best > before * (1.0 + GAIN)) else idle + 1
            if report is not None:
                report(f.best, i + 1, len(starts))
    if space.corners and f.best_z is not None:
        f.left, f.deadline = evaluations - f.count, deadline
        try:
            _ascend(f, space, f.best_z, coarse=False)
        except _Spent:
            pass
        if report is not None:
            report(f.best, len(starts), len(starts))
    if f.best_z is None:
        return -np.inf, starts[0].copy(), f.count
    return f.best, f.best_z, f.count

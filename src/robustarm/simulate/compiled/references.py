"""Reference trajectories by kind: ``reference = (kind, a, b, c, s, times, table)`` of float64 arrays.

* :data:`COSINE`: ``q = a cos(b t) + c`` (amplitude, omega, offset);
* :data:`CONSTANT`: ``q = a``;
* :data:`QUINTIC`: from ``a`` (start) to ``b`` (goal) by ``s(tau) = 10 tau^3 -
  15 tau^4 + 6 tau^5``, ``tau = (t - s[1]) / s[0]`` clipped to [0, 1];
* :data:`TABLE`: the piecewise quintic Hermite of
  :class:`~robustarm.references.task_space.TaskSpaceReference` through knots
  ``times`` (K,) with ``table`` (K, 3n) = ``[q | qdot | qddot]`` per knot; before
  ``times[0]`` and after ``times[-1]`` the first and last ``q`` are held at rest.

``a``, ``b``, ``c`` are (n,) and ``s`` (2,); the kinds that do not use
``times`` and ``table`` carry empty ones (shapes (0,) and (0, 3n)), so every
kind has one compiled signature.
"""

from __future__ import annotations

import math

from numba import njit

COSINE, CONSTANT, QUINTIC, TABLE = 0, 1, 2, 3
"""Reference kinds."""


@njit(cache=True, inline="always")
def quintic_time_law(t, dur, t_start):
    """``s, s', s''`` of the quintic time law at ``t``."""
    tau = (t - t_start) / dur
    if tau < 0.0:
        tau = 0.0
    elif tau > 1.0:
        tau = 1.0
    moving = tau > 0.0 and tau < 1.0
    s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / dur if moving else 0.0
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (dur * dur) if moving else 0.0
    return s, ds, dds


@njit(cache=True, inline="always")
def table_interval(times, t):
    """The interval ``k`` with ``times[k] <= t < times[k + 1]`` (the last one for ``t = times[-1]``).

    ``times[0] <= t <= times[-1]`` is the caller's. The knots are a uniform
    grid up to round-off unless intervals were halved, so the guess from the
    mean spacing (or a neighbour) is nearly always it: O(1); otherwise a binary
    search. The same interval as :class:`scipy.interpolate.PPoly` picks, so a
    knot is evaluated from the interval it starts.
    """
    last = times.shape[0] - 2
    k = int((t - times[0]) / (times[last + 1] - times[0]) * (last + 1))
    k = min(max(k, 0), last)
    for guess in (k, k - 1, k + 1):
        if 0 <= guess <= last and times[guess] <= t and (t < times[guess + 1] or guess == last):
            return guess
    lo, hi = 0, last
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if times[mid] <= t:
            lo = mid
        else:
            hi = mid - 1
    return lo


@njit(cache=True, inline="always")
def _table(times, table, t, qd, vd, ad):
    """:data:`TABLE` at ``t``: the quintic matching q, qdot, qddot at both knots of ``t``'s interval.

    The coefficients in ``u = (t - t_k) / h`` are formed in the operation order of
    ``task_space._hermite``, so the round-off they carry (large in ``qddot``,
    ``1/h^2`` times that of ``q``) is the same as ``TaskSpaceReference``'s.
    """
    n = qd.shape[0]
    last = times.shape[0] - 1
    if t < times[0] or t > times[last]:
        row = 0 if t < times[0] else last
        for i in range(n):
            qd[i] = table[row, i]
            vd[i] = 0.0
            ad[i] = 0.0
        return
    k = table_interval(times, t)
    h = times[k + 1] - times[k]
    u = (t - times[k]) / h
    for i in range(n):
        c0, c1, c2 = table[k, i], h * table[k, n + i], 0.5 * h * h * table[k, 2 * n + i]
        r0 = table[k + 1, i] - (c0 + c1 + c2)
        r1 = h * table[k + 1, n + i] - (c1 + 2.0 * c2)
        r2 = h * h * table[k + 1, 2 * n + i] - 2.0 * c2
        c3 = 10.0 * r0 - 4.0 * r1 + 0.5 * r2
        c4 = -15.0 * r0 + 7.0 * r1 - r2
        c5 = 6.0 * r0 - 3.0 * r1 + 0.5 * r2
        qd[i] = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))))
        vd[i] = (c1 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)))) / h
        ad[i] = (2.0 * c2 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5))) / (h * h)


@njit(cache=True, inline="always")
def evaluate(reference, t, qd, vd, ad):
    """Desired position, velocity and acceleration at ``t`` into ``qd``, ``vd``, ``ad``."""
    kind, ra, rb, rc, rs, times, table = reference
    n = qd.shape[0]
    if kind == COSINE:
        for i in range(n):
            ph = rb[i] * t
            c = math.cos(ph)
            qd[i] = ra[i] * c + rc[i]
            vd[i] = -ra[i] * rb[i] * math.sin(ph)
            ad[i] = -ra[i] * rb[i] * rb[i] * c
    elif kind == CONSTANT:
        for i in range(n):
            qd[i] = ra[i]
            vd[i] = 0.0
            ad[i] = 0.0
    elif kind == TABLE:
        _table(times, table, t, qd, vd, ad)
    else:
        s, ds, dds = quintic_time_law(t, rs[0], rs[1])
        for i in range(n):
            span = rb[i] - ra[i]
            qd[i] = ra[i] + span * s
            vd[i] = span * ds
            ad[i] = span * dds

"""Reference trajectories by kind: ``reference = (kind, a, b, c, s)`` of float64 arrays.

* :data:`COSINE`: ``q = a cos(b t) + c`` (amplitude, omega, offset);
* :data:`CONSTANT`: ``q = a``;
* :data:`QUINTIC`: from ``a`` (start) to ``b`` (goal) by ``s(tau) = 10 tau^3 -
  15 tau^4 + 6 tau^5``, ``tau = (t - s[1]) / s[0]`` clipped to [0, 1].
"""

from __future__ import annotations

import math

from numba import njit

COSINE, CONSTANT, QUINTIC = 0, 1, 2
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
def evaluate(reference, t, qd, vd, ad):
    """Desired position, velocity and acceleration at ``t`` into ``qd``, ``vd``, ``ad``."""
    kind, ra, rb, rc, rs = reference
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
    else:
        s, ds, dds = quintic_time_law(t, rs[0], rs[1])
        for i in range(n):
            span = rb[i] - ra[i]
            qd[i] = ra[i] + span * s
            vd[i] = span * ds
            ad[i] = span * dds

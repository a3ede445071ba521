"""Control laws by kind: ``law = (kind, K, nominal_model)``; the law returns the torque command.

* :data:`COMPUTED_TORQUE`: computed torque on the nominal model with error
  feedback, ``tau* = M0 (qdd_ref - u) + C0 qd + N0``, ``u = -K x``,
  ``x = [q_ref - q; qdot_ref - qdot]``.

The command is *before* the torque limit: the loop applies the limit, so it
can record both. A stateful law (adaptive estimate, integral action) would be
another kind with a law-state vector integrated alongside the arm's state; the
loop's state and stage arrays are sized by the caller for that reason.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .models import arm_terms
from .references import evaluate

COMPUTED_TORQUE = 0
"""Law kinds."""


@njit(cache=True)
def law_workspace(n):
    """Scratch of :func:`command`: ``(q_ref, qdot_ref, qddot_ref, v)``."""
    return (np.empty(n), np.empty(n), np.empty(n), np.empty(n))


@njit(cache=True, inline="always")
def command(law, reference, t, q, qd, cmd, law_ws, model_ws):
    """The law's torque command at ``(t, q, qd)`` into ``cmd`` (``model_ws`` is the nominal model's scratch)."""
    _, K, nominal = law
    qr, vr, ar, v = law_ws
    evaluate(reference, t, qr, vr, ar)
    arm_terms(nominal, q, qd, model_ws)
    M, h, N = model_ws[0], model_ws[1], model_ws[2]
    n = q.shape[0]
    for i in range(n):
        u = 0.0
        for j in range(n):
            u -= K[i, j] * (qr[j] - q[j]) + K[i, n + j] * (vr[j] - qd[j])
        v[i] = ar[i] - u
    for i in range(n):
        s = h[i] + N[i]
        for j in range(n):
            s += M[i, j] * v[j]
        cmd[i] = s


@njit(cache=True, inline="always")
def apply_limit(cmd, limit, tau):
    """``tau = clip(cmd, -limit, limit)`` per joint."""
    for i in range(cmd.shape[0]):
        s = cmd[i]
        if s > limit[i]:
            s = limit[i]
        elif s < -limit[i]:
            s = -limit[i]
        tau[i] = s

"""Control laws by kind, with their state; the law returns the torque command and the state's rate.

A law is the group ``(kind, K, nominal, mats, vecs, gamma, structure, B, nz)``
(plain arrays, so numba compiles one loop for every kind; a kind reads only
its own fields, the rest are empty):

* :data:`COMPUTED_TORQUE` -- the dissertation's law on the nominal model,
  ``tau* = M0 (qdd_ref - u) + C0 qd + N0``, ``u = -K x``, ``x = [q_ref - q;
  qdot_ref - qdot]`` (:class:`~robustarm.control.ComputedTorqueLaw`);
* :data:`PD_GRAVITY` -- ``Kp e + Kd edot + g0(q)``, ``mats = [Kp, Kd]``
  (:class:`~robustarm.control.PdGravityLaw`);
* :data:`INDEPENDENT_PID` -- ``kp e + ki z + kd edot``, ``z' = e``, ``vecs =
  [kp, ki, kd]`` (:class:`~robustarm.control.IndependentJointPid`);
* :data:`SLIDING_MODE` -- ``M0 qdd_r + C0(q, qd) qd_r + g0 + K_D s + k sat(s /
  phi)``, ``mats = [Lambda, K_D]``, ``vecs = [k, phi]``
  (:class:`~robustarm.control.SlidingModeLaw`);
* :data:`ADAPTIVE` -- Slotine-Li, ``Y(q, qd, qd_r, qdd_r) theta + K_D s``,
  ``theta' = Gamma Y^T s``, ``mats = [Lambda, K_D]``, ``gamma = Gamma``: the
  regressor is the SERIAL model ``structure`` whose standard parameters are
  ``B theta`` (:func:`.serial.slotine_li_terms`; a planar regressor is
  lowered to SERIAL by :func:`.serial.lower_planar`)
  (:class:`~robustarm.control.SlotineLiAdaptiveLaw`).

``e = q_ref - q``, ``qd_r = qdot_ref + Lambda e``, ``qdd_r = qddot_ref +
Lambda edot``, ``s = qd_r - qd``; ``C0(q, qd) v`` is the Christoffel matrix's
(:func:`coriolis_inverse_dynamics`). The law state ``z`` (``nz`` entries:
the PID's integrals, the adaptive estimates) is integrated with the arm's.
The command is *before* the torque limit: the loop applies the limit, so it
can record both.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .models import SEED, arm_terms, velocity_terms
from .references import evaluate
from .serial import polarisation_scale, slotine_li_terms, write_parameters

COMPUTED_TORQUE, PD_GRAVITY, INDEPENDENT_PID, SLIDING_MODE, ADAPTIVE = 0, 1, 2, 3, 4
"""Law kinds."""


@njit(cache=True)
def law_workspace(law, n):
    """Scratch of :func:`command`.

    ``(q_ref, qdot_ref, qddot_ref, v, qd_r, qdd_r, s, x, hx, phi, grad, p, X, mot, frc, tmp)``:
    the last seven are the adaptive kind's (sized to its regressor; empty for the others).
    """
    structure, B = law[6], law[7]
    nphi = B.shape[0]
    m = n if nphi else 0
    return (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
            np.empty(n), np.empty(nphi), np.empty(nphi), np.empty(structure.shape[0]), np.empty((m, 12)),
            np.empty((m, 36)), np.empty((m, 6)), np.empty(6))


@njit(cache=True, inline="always")
def _seed_coriolis_times(q, qd, v, out):
    """The printed ``V0(q, qd) v = -10 sin(q2) qd2 [[2, 1], [1, 0]] v`` (models/seed.py)."""
    f = -10.0 * math.sin(q[1]) * qd[1]
    out[0] += f * (2.0 * v[0] + v[1])
    out[1] += f * v[0]


@njit(cache=True)
def coriolis_inverse_dynamics(model, q, qd, v, a, out, x, hx, model_ws):
    """``out = M(q) a + C(q, qd) v + N(q)`` of ``model``; afterwards ``model_ws`` holds the terms at ``(q, qd)``.

    ``C`` is the Christoffel matrix, by polarisation of ``h(x) = C(q, x) x``:
    ``C(q, qd) v = [h(c qd + v / c) - h(c qd - v / c)] / 4`` (``c`` equalises
    the norms); the seed model's printed ``V0`` is not of that kind and is
    applied as printed. ``x``, ``hx``: scratch (n).
    """
    n = q.shape[0]
    for i in range(n):
        out[i] = 0.0
    if model[0] != SEED:
        polar, c = polarisation_scale(qd, v)
        if polar:
            for i in range(n):
                x[i] = c * qd[i] + v[i] / c
            velocity_terms(model, q, x, model_ws)
            for i in range(n):
                hx[i] = model_ws[1][i]
                x[i] = c * qd[i] - v[i] / c
            velocity_terms(model, q, x, model_ws)
            for i in range(n):
                out[i] = 0.25 * (hx[i] - model_ws[1][i])
    arm_terms(model, q, qd, model_ws)
    if model[0] == SEED:
        _seed_coriolis_times(q, qd, v, out)
    M, N = model_ws[0], model_ws[2]
    for i in range(n):
        s = N[i]
        for j in range(n):
            s += M[i, j] * a[j]
        out[i] += s


@njit(cache=True, inline="always")
def _sliding_signals(lam, q, qd, qr, vr, ar, vref, aref, s):
    """``qd_r = qdot_ref + Lambda e``, ``qdd_r = qddot_ref + Lambda edot``, ``s = qd_r - qd``."""
    n = q.shape[0]
    for i in range(n):
        acc_v = vr[i]
        acc_a = ar[i]
        for j in range(n):
            acc_v += lam[i, j] * (qr[j] - q[j])
            acc_a += lam[i, j] * (vr[j] - qd[j])
        vref[i] = acc_v
        aref[i] = acc_a
    for i in range(n):
        s[i] = vref[i] - qd[i]


@njit(cache=True, inline="always")
def command(law, reference, t, q, qd, z, cmd, zdot, law_ws, model_ws):
    """The law's torque command at ``(t, q, qd, z)`` into ``cmd``, its state's rate into ``zdot``."""
    kind, K, nominal, mats, vecs = law[0], law[1], law[2], law[3], law[4]
    qr, vr, ar, v = law_ws[0], law_ws[1], law_ws[2], law_ws[3]
    evaluate(reference, t, qr, vr, ar)
    n = q.shape[0]
    if kind == COMPUTED_TORQUE:
        arm_terms(nominal, q, qd, model_ws)
        M, h, N = model_ws[0], model_ws[1], model_ws[2]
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
    elif kind == PD_GRAVITY:
        arm_terms(nominal, q, qd, model_ws)
        N = model_ws[2]
        kp, kd = mats[0], mats[1]
        for i in range(n):
            s = N[i]
            for j in range(n):
                s += kp[i, j] * (qr[j] - q[j]) + kd[i, j] * (vr[j] - qd[j])
            cmd[i] = s
    elif kind == INDEPENDENT_PID:
        kp, ki, kd = vecs[0], vecs[1], vecs[2]
        for i in range(n):
            e = qr[i] - q[i]
            cmd[i] = kp[i] * e + ki[i] * z[i] + kd[i] * (vr[i] - qd[i])
            zdot[i] = e
    else:
        vref, aref, s, x, hx = law_ws[4], law_ws[5], law_ws[6], law_ws[7], law_ws[8]
        lam, kd = mats[0], mats[1]
        _sliding_signals(lam, q, qd, qr, vr, ar, vref, aref, s)
        if kind == SLIDING_MODE:
            coriolis_inverse_dynamics(nominal, q, qd, vref, aref, cmd, x, hx, model_ws)
            k, phi = vecs[0], vecs[1]
            for i in range(n):
                sat = s[i] / phi[i]
                sat = 1.0 if sat > 1.0 else (-1.0 if sat < -1.0 else sat)
                cmd[i] += k[i] * sat
        else:
            _adaptive(law, q, qd, z, vref, aref, s, cmd, zdot, law_ws)
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += kd[i, j] * s[j]
            cmd[i] += acc


@njit(cache=True, inline="always")
def _adaptive(law, q, qd, z, vref, aref, s, cmd, zdot, law_ws):
    """``cmd = Y(q, qd, qd_r, qdd_r) theta``, ``zdot = Gamma B^T (Y_phi^T s)`` with ``phi = B theta``."""
    gamma, structure, B = law[5], law[6], law[7]
    phi, grad, p, X, mot, frc, tmp = law_ws[9], law_ws[10], law_ws[11], law_ws[12], law_ws[13], law_ws[14], \
        law_ws[15]
    nphi, npar = B.shape[0], B.shape[1]
    for r in range(nphi):
        acc = 0.0
        for c in range(npar):
            acc += B[r, c] * z[c]
        phi[r] = acc
    write_parameters(structure, phi, p)
    slotine_li_terms(p, q, qd, vref, aref, s, True, cmd, grad, X, mot, frc, tmp)
    for c in range(npar):   # Y^T s in theta, B^T grad, into phi (no longer needed; npar <= PHI n)
        acc = 0.0
        for r in range(nphi):
            acc += B[r, c] * grad[r]
        phi[c] = acc
    for r in range(npar):
        acc = 0.0
        for c in range(npar):
            acc += gamma[r, c] * phi[c]
        zdot[r] = acc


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

"""Numba kernels, part 1: constants, the general arm model, law, references, tableau (see :mod:`._kernels`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


PLANAR, SEED = 0, 1
COSINE, CONSTANT, QUINTIC = 0, 1, 2
RK4, DOPRI5 = 0, 1
OK, DIVERGED, STEP_FAILURE = 0, 1, 2

(METRIC_MAX_ERROR, METRIC_FINAL_ERROR, METRIC_RMS_ERROR, METRIC_MAX_AFTER_SETTLE, METRIC_PEAK_TORQUE,
 METRIC_SATURATION_TIME, METRIC_T_STOP, METRIC_N_VALID, METRIC_STEPS, METRIC_REJECTED, METRIC_RHS) = range(11)
N_METRICS = 11

FRICTION_SMOOTHING = 1e-3
"""rad/s: the Coulomb term is ``c tanh(qdot / FRICTION_SMOOTHING)``."""


# --- models ------------------------------------------------------------------

@njit(cache=True)
def arm_terms(kind, masses, lengths, g, q, qd, M, h, N, phi, mu, w, tmp):
    """Fill ``M(q)``, the Coriolis/centripetal torque ``h = C(q, qd) qd`` and gravity ``N(q)``.

    Planar: with link angles ``phi_a = q_1 + ... + q_a``, link rates ``w_a``,
    ``s_ab = l_a l_b mu_max(a,b)``: ``W_ab = s_ab cos(phi_a - phi_b)``,
    ``M = U^T W U``; in link coordinates the velocity terms reduce to
    ``sum_b s_ab sin(phi_a - phi_b) w_b^2`` and map to joints by ``U^T``
    (suffix sums), gravity ``N_j = g sum_{a >= j} l_a mu_a cos(phi_a)``.
    """
    n = q.shape[0]
    if kind == SEED:
        c2 = math.cos(q[1])
        s2 = math.sin(q[1])
        M[0, 0] = 22.0 + 20.0 * c2
        M[0, 1] = 10.0 * (1.0 + c2)
        M[1, 0] = M[0, 1]
        M[1, 1] = 10.0
        f = -10.0 * s2 * qd[1]
        h[0] = f * (2.0 * qd[0] + qd[1])
        h[1] = f * qd[0]   # V0 row 2 as printed (non-physical), see models/seed.py
        c12 = math.cos(q[0] + q[1])
        N[0] = g * (12.0 * math.cos(q[0]) + 10.0 * c12)
        N[1] = g * 10.0 * c12
        return
    acc = 0.0
    accw = 0.0
    for a in range(n):
        acc += q[a]
        accw += qd[a]
        phi[a] = acc
        w[a] = accw
    acc = 0.0
    for a in range(n - 1, -1, -1):
        acc += masses[a]
        mu[a] = acc
    # tmp[a, j] = sum_{b >= j} W_ab ; link-space centripetal term in h (then suffix-summed)
    for a in range(n):
        ha = 0.0
        run = 0.0
        for b in range(n - 1, -1, -1):
            s = lengths[a] * lengths[b] * mu[a if a > b else b]
            d = phi[a] - phi[b]
            run += s * math.cos(d)
            tmp[a, b] = run
            ha += s * math.sin(d) * w[b] * w[b]
        h[a] = ha
    for j in range(n):
        run = 0.0
        for i in range(n - 1, -1, -1):
            run += tmp[i, j]
            M[i, j] = run
    run = 0.0
    rung = 0.0
    for a in range(n - 1, -1, -1):
        run += h[a]
        h[a] = run
        rung += lengths[a] * mu[a] * math.cos(phi[a])
        N[a] = g * rung


@njit(cache=True)
def cholesky_solve(M, b, L, out):
    """Solve ``M out = b`` for symmetric positive definite ``M`` (L is scratch)."""
    n = b.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(s) if s > 0.0 else math.nan
            else:
                L[i, j] = s / L[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


# --- reference and control ------------------------------------------------------

@njit(cache=True)
def quintic_time_law(t, dur, t_start):
    """``s, s', s''`` of ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau = (t - t_start)/dur`` clipped to [0, 1]."""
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

@njit(cache=True)
def reference(kind, ra, rb, rc, rs, t, qd, vd, ad):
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


@njit(cache=True)
def control_torque(kind, nom_masses, lengths, g, K, rkind, ra, rb, rc, rs, limit, t, q, qd, tau, ws):
    """Computed torque on the nominal model, saturated; returns True if a joint saturated."""
    M, h, N, phi, mu, w, tmp, qr, vr, ar, v = ws
    return _control(kind, nom_masses, lengths, g, K, rkind, ra, rb, rc, rs, limit, t, q, qd, tau,
                    M, h, N, phi, mu, w, tmp, qr, vr, ar, v)


@njit(cache=True)
def _control(kind, nom_masses, lengths, g, K, rkind, ra, rb, rc, rs, limit, t, q, qd, tau,
             M, h, N, phi, mu, w, tmp, qr, vr, ar, v):
    """:func:`control_torque` with the work buffers passed one by one (no tuple in the hot loop)."""
    n = q.shape[0]
    reference(rkind, ra, rb, rc, rs, t, qr, vr, ar)
    arm_terms(kind, nom_masses, lengths, g, q, qd, M, h, N, phi, mu, w, tmp)
    for i in range(n):
        u = 0.0
        for j in range(n):
            u -= K[i, j] * (qr[j] - q[j]) + K[i, n + j] * (vr[j] - qd[j])
        v[i] = ar[i] - u
    sat = False
    for i in range(n):
        s = h[i] + N[i]
        for j in range(n):
            s += M[i, j] * v[j]
        if s > limit[i]:
            s = limit[i]
            sat = True
        elif s < -limit[i]:
            s = -limit[i]
            sat = True
        tau[i] = s
    return sat


@njit(cache=True)
def plant_accel(kind, masses, lengths, g, mf, cf, gf, visc, coul, q, qd, tau, acc, ws):
    """``qdd = M^-1 (tau - C qd - N - tau_f)`` of the scaled true plant with friction."""
    M, h, N, phi, mu, w, tmp, L, rhs = ws
    _plant(kind, masses, lengths, g, mf, cf, gf, visc, coul, q, qd, tau, acc, M, h, N, phi, mu, w, tmp, L, rhs)


@njit(cache=True)
def _plant(kind, masses, lengths, g, mf, cf, gf, visc, coul, q, qd, tau, acc, M, h, N, phi, mu, w, tmp, L, rhs):
    """:func:`plant_accel` with the work buffers passed one by one."""
    n = q.shape[0]
    arm_terms(kind, masses, lengths, g, q, qd, M, h, N, phi, mu, w, tmp)
    for i in range(n):
        fr = visc[i] * qd[i] + coul[i] * math.tanh(qd[i] / FRICTION_SMOOTHING)
        rhs[i] = (tau[i] - cf * h[i] - gf * N[i] - fr) / mf
    cholesky_solve(M, rhs, L, acc)


# --- one member -------------------------------------------------------------------

@njit(cache=True)
def _deriv(x, t, cont, held, f, kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs,
           limit, tau_buf, qb, qdb, acc, M, h, N, phi, mu, w, tmp, L, rhs, qr, vr, ar, v):
    """State derivative into ``f``; with ``cont`` the torque is the law at (t, x) (into ``tau_buf``;
    returns its saturation flag), else ``held`` (returns False). All buffers are preallocated; the law
    and the plant share the model work buffers (the law is done before the plant starts)."""
    n = visc.shape[0]
    for i in range(n):
        qb[i] = x[i]
        qdb[i] = x[n + i]
        f[i] = x[n + i]
    sat = False
    if cont:
        sat = _control(kind, nom_m, lengths, g, K, rkind, ra, rb, rc, rs, limit, t, qb, qdb, tau_buf,
                       M, h, N, phi, mu, w, tmp, qr, vr, ar, v)
        tau = tau_buf
    else:
        tau = held
    _plant(kind, pl_m, lengths, g, mf, cf, gf, visc, coul, qb, qdb, tau, acc, M, h, N, phi, mu, w, tmp, L, rhs)
    for i in range(n):
        f[n + i] = acc[i]
    return sat


@njit(cache=True)
def _bad(x, bound):
    for i in range(x.shape[0]):
        v = x[i]
        if not (abs(v) <= bound):
            return True
    return False


# Dormand-Prince 5(4) tableau
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                                22.0 / 525.0, -1.0 / 40.0)

"""Numba kernels of the batched closed-loop simulator (see :mod:`.batched`).

Everything here works on plain float64 arrays and integers; no Python objects.
Model kinds: 0 the n-link planar point-mass arm, 1 the seed 2-link printed model.
Reference kinds: 0 cosine (a, b, c = amplitude, omega, offset), 1 constant (a = value),
2 quintic (a, b = start, goal; s = (duration, t_start)).
Methods: 0 fixed-step RK4, 1 Dormand-Prince 5(4).
Member status: 0 ok, 1 diverged, 2 step-size underflow or step budget exhausted.
Metrics (per member): see ``METRIC_*`` indices.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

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
        dur = rs[0]
        tau = (t - rs[1]) / dur
        if tau < 0.0:
            tau = 0.0
        elif tau > 1.0:
            tau = 1.0
        moving = tau > 0.0 and tau < 1.0
        s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / dur if moving else 0.0
        dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (dur * dur) if moving else 0.0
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


# --- the seed 2-link model in closed form (scalars only, no arrays in the inner loop) ---------

@njit(cache=True)
def _ref2(rkind, rp, t):
    """Reference of a 2-joint run at ``t``: (qr0, qr1, vr0, vr1, ar0, ar1); ``rp`` as in :func:`reference`."""
    a0, a1, b0, b1, c0, c1, dur, tst = rp
    if rkind == COSINE:
        ph0 = b0 * t
        cs0 = math.cos(ph0)
        sn0 = math.sin(ph0)
        ph1 = b1 * t
        if ph1 == ph0:
            cs1 = cs0
            sn1 = sn0
        else:
            cs1 = math.cos(ph1)
            sn1 = math.sin(ph1)
        return (a0 * cs0 + c0, a1 * cs1 + c1, -a0 * b0 * sn0, -a1 * b1 * sn1,
                -a0 * b0 * b0 * cs0, -a1 * b1 * b1 * cs1)
    if rkind == CONSTANT:
        return (a0, a1, 0.0, 0.0, 0.0, 0.0)
    tau = (t - tst) / dur
    if tau < 0.0:
        tau = 0.0
    elif tau > 1.0:
        tau = 1.0
    moving = tau > 0.0 and tau < 1.0
    s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / dur if moving else 0.0
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (dur * dur) if moving else 0.0
    sp0 = b0 - a0
    sp1 = b1 - a1
    return (a0 + sp0 * s, a1 + sp1 * s, sp0 * ds, sp1 * ds, sp0 * dds, sp1 * dds)


@njit(cache=True)
def _seed_terms(g, q0, q1, v0, v1):
    """Seed model: (M00, M01, h0, h1, N0, N1), M11 = 10 (as :func:`arm_terms` with kind SEED)."""
    c2 = math.cos(q1)
    s2 = math.sin(q1)
    f = -10.0 * s2 * v1
    c12 = math.cos(q0 + q1)
    return (22.0 + 20.0 * c2, 10.0 * (1.0 + c2), f * (2.0 * v0 + v1), f * v0,
            g * (12.0 * math.cos(q0) + 10.0 * c12), g * 10.0 * c12)


@njit(cache=True)
def _seed_law(kk, lim0, lim1, q0, q1, v0, v1, rr, tm):
    """Saturated computed torque of the seed model: (tau0, tau1, saturated) (as :func:`control_torque`)."""
    M00, M01, h0, h1, N0, N1 = tm
    qr0, qr1, vr0, vr1, ar0, ar1 = rr
    e0 = qr0 - q0
    e1 = qr1 - q1
    d0 = vr0 - v0
    d1 = vr1 - v1
    u0 = 0.0
    u0 -= kk[0] * e0 + kk[2] * d0
    u0 -= kk[1] * e1 + kk[3] * d1
    u1 = 0.0
    u1 -= kk[4] * e0 + kk[6] * d0
    u1 -= kk[5] * e1 + kk[7] * d1
    w0 = ar0 - u0
    w1 = ar1 - u1
    s0 = h0 + N0
    s0 += M00 * w0
    s0 += M01 * w1
    s1 = h1 + N1
    s1 += M01 * w0
    s1 += 10.0 * w1
    sat = False
    if s0 > lim0:
        s0 = lim0
        sat = True
    elif s0 < -lim0:
        s0 = -lim0
        sat = True
    if s1 > lim1:
        s1 = lim1
        sat = True
    elif s1 < -lim1:
        s1 = -lim1
        sat = True
    return s0, s1, sat


@njit(cache=True)
def _seed_rhs(cont, th0, th1, q0, q1, v0, v1, pp, kk, rr):
    """Accelerations of the scaled seed plant under the law (``cont``) or the held torque.

    Returns (a0, a1, tau0, tau1, saturated); the 2x2 solve is closed form,
    ``det M = 120 - 100 cos(q2)^2 >= 20``.
    """
    g, mf, cf, gf, vi0, vi1, co0, co1, lim0, lim1 = pp
    tm = _seed_terms(g, q0, q1, v0, v1)
    if cont:
        tau0, tau1, sat = _seed_law(kk, lim0, lim1, q0, q1, v0, v1, rr, tm)
    else:
        tau0 = th0
        tau1 = th1
        sat = False
    M00, M01, h0, h1, N0, N1 = tm
    fr0 = vi0 * v0
    if co0 != 0.0:
        fr0 += co0 * math.tanh(v0 / FRICTION_SMOOTHING)
    fr1 = vi1 * v1
    if co1 != 0.0:
        fr1 += co1 * math.tanh(v1 / FRICTION_SMOOTHING)
    r0 = (tau0 - cf * h0 - gf * N0 - fr0) / mf
    r1 = (tau1 - cf * h1 - gf * N1 - fr1) / mf
    c = M01 * 0.1 - 1.0   # = cos(q2)
    idet = 1.0 / (120.0 - 100.0 * c * c)
    a0 = (10.0 * r0 - M01 * r1) * idet
    a1 = (M00 * r1 - M01 * r0) * idet
    return a0, a1, tau0, tau1, sat


@njit(cache=True)
def _simulate_seed(g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   x0, n_out, output_dt, ctrl_period, method, dt, rtol, atol, pi_control, noise_q, noise_qd,
                   has_noise, store, settle_time, bound, max_steps,
                   out_q, out_qd, out_qr, out_tau, metrics):
    """:func:`simulate_member` for the seed 2-link model: the state and stages live in scalars/local buffers,
    the law is evaluated once per stage (its torque and saturation flag serve the step and the output)."""
    m = 4
    pp = (g, mf, cf, gf, visc[0], visc[1], coul[0], coul[1], limit[0], limit[1])
    kk = (K[0, 0], K[0, 1], K[0, 2], K[0, 3], K[1, 0], K[1, 1], K[1, 2], K[1, 3])
    rp = (ra[0], ra[1], rb[0], rb[1], rc[0], rc[1], rs[0], rs[1])
    y = np.empty(m)
    xs = np.empty(m)
    xn = np.empty(m)
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    k5 = np.empty(m)
    k6 = np.empty(m)
    k7 = np.empty(m)
    for i in range(m):
        y[i] = x0[i]
    cont = ctrl_period <= 0.0
    t_end = (n_out - 1) * output_dt
    n_ctrl = int(math.floor(t_end / ctrl_period + 1e-9)) + 1 if not cont else 0
    for i in range(N_METRICS):
        metrics[i] = 0.0
    status = OK
    th0 = 0.0
    th1 = 0.0
    held_sat = False
    rhs_count = 0
    sum0 = 0.0
    sum1 = 0.0
    # one-entry reference cache
    tr = math.nan
    rr = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    # law at the step start (k1 valid for the current t, y)
    have_k1 = False
    ct0 = 0.0
    ct1 = 0.0
    csat = False

    i_out = 0
    k_ctrl = 0
    t = 0.0
    steps = 0
    rejected = 0
    if method == RK4:
        out_every = int(round(output_dt / dt))
        ctrl_every = int(round(ctrl_period / dt)) if not cont else 0
    else:
        out_every = 0
        ctrl_every = 0
    h = 0.0
    err_old = 1e-4
    step_i = 0
    expo1 = 0.2 - (0.04 * 0.75 if pi_control else 0.0)
    beta = 0.04 if pi_control else 0.0
    while True:
        if not cont and k_ctrl < n_ctrl and abs(t - k_ctrl * ctrl_period) <= 1e-9 * max(1.0, t):
            qm0 = y[0]
            qm1 = y[1]
            vm0 = y[2]
            vm1 = y[3]
            if has_noise:
                qm0 += noise_q[k_ctrl, 0]
                qm1 += noise_q[k_ctrl, 1]
                vm0 += noise_qd[k_ctrl, 0]
                vm1 += noise_qd[k_ctrl, 1]
            if t != tr:
                rr = _ref2(rkind, rp, t)
                tr = t
            th0, th1, held_sat = _seed_law(kk, pp[8], pp[9], qm0, qm1, vm0, vm1, rr,
                                           _seed_terms(g, qm0, qm1, vm0, vm1))
            k_ctrl += 1
            have_k1 = False
        if i_out < n_out and abs(t - i_out * output_dt) <= 1e-9 * max(1.0, t):
            to = i_out * output_dt
            if cont:
                if not have_k1:
                    if t != tr:
                        rr = _ref2(rkind, rp, t)
                        tr = t
                    a0, a1, ct0, ct1, csat = _seed_rhs(cont, th0, th1, y[0], y[1], y[2], y[3], pp, kk, rr)
                    k1[0] = y[2]
                    k1[1] = y[3]
                    k1[2] = a0
                    k1[3] = a1
                    have_k1 = True
                    if method != RK4:
                        rhs_count += 1
                tout0 = ct0
                tout1 = ct1
            else:
                tout0 = th0
                tout1 = th1
            if to == tr:
                qr0 = rr[0]
                qr1 = rr[1]
            else:
                ro = _ref2(rkind, rp, to)
                qr0 = ro[0]
                qr1 = ro[1]
            e0 = abs(qr0 - y[0])
            e1 = abs(qr1 - y[1])
            sum0 += e0 * e0
            sum1 += e1 * e1
            emax = e0 if e0 > 0.0 else 0.0
            if e1 > emax:
                emax = e1
            tmax = abs(tout0)
            if abs(tout1) > tmax:
                tmax = abs(tout1)
            if emax > metrics[METRIC_MAX_ERROR]:
                metrics[METRIC_MAX_ERROR] = emax
            if to >= settle_time - 1e-12 and emax > metrics[METRIC_MAX_AFTER_SETTLE]:
                metrics[METRIC_MAX_AFTER_SETTLE] = emax
            if tmax > metrics[METRIC_PEAK_TORQUE]:
                metrics[METRIC_PEAK_TORQUE] = tmax
            metrics[METRIC_FINAL_ERROR] = emax
            if store:
                out_q[i_out, 0] = y[0]
                out_q[i_out, 1] = y[1]
                out_qd[i_out, 0] = y[2]
                out_qd[i_out, 1] = y[3]
                out_qr[i_out, 0] = qr0
                out_qr[i_out, 1] = qr1
                out_tau[i_out, 0] = tout0
                out_tau[i_out, 1] = tout1
            i_out += 1
            metrics[METRIC_T_STOP] = to
        if i_out >= n_out:
            break
        if steps >= max_steps:
            status = STEP_FAILURE
            break
        t_next = i_out * output_dt
        if not cont and k_ctrl < n_ctrl:
            tc = k_ctrl * ctrl_period
            if tc < t_next:
                t_next = tc
        if not have_k1:
            if cont and t != tr:
                rr = _ref2(rkind, rp, t)
                tr = t
            a0, a1, ct0, ct1, csat = _seed_rhs(cont, th0, th1, y[0], y[1], y[2], y[3], pp, kk, rr)
            k1[0] = y[2]
            k1[1] = y[3]
            k1[2] = a0
            k1[3] = a1
            have_k1 = True
            if method != RK4:
                rhs_count += 1
        sat = csat if cont else held_sat
        if method == RK4:
            hh = dt
            tn = (step_i + 1) * dt
            th = t + 0.5 * hh
            for i in range(m):
                xs[i] = y[i] + 0.5 * hh * k1[i]
            if cont and th != tr:
                rr = _ref2(rkind, rp, th)
                tr = th
            a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
            k2[0] = xs[2]
            k2[1] = xs[3]
            k2[2] = a0
            k2[3] = a1
            for i in range(m):
                xs[i] = y[i] + 0.5 * hh * k2[i]
            a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
            k3[0] = xs[2]
            k3[1] = xs[3]
            k3[2] = a0
            k3[3] = a1
            for i in range(m):
                xs[i] = y[i] + hh * k3[i]
            if cont and tn != tr:
                rr = _ref2(rkind, rp, tn)
                tr = tn
            a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
            k4[0] = xs[2]
            k4[1] = xs[3]
            k4[2] = a0
            k4[3] = a1
            rhs_count += 4
            for i in range(m):
                y[i] += hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            have_k1 = False
            step_i += 1
            steps += 1
            if step_i % out_every == 0:
                t = (step_i // out_every) * output_dt
            elif not cont and step_i % ctrl_every == 0:
                t = (step_i // ctrl_every) * ctrl_period
            else:
                t = tn
            if sat:
                metrics[METRIC_SATURATION_TIME] += hh
            if _bad(y, bound):
                status = DIVERGED
                break
            continue
        # --- Dormand-Prince 5(4) ---
        if h == 0.0:
            d0 = 0.0
            d1 = 0.0
            for i in range(m):
                sc = atol + rtol * abs(y[i])
                d0 += (y[i] / sc) ** 2
                d1 += (k1[i] / sc) ** 2
            d0 = math.sqrt(d0 / m)
            d1 = math.sqrt(d1 / m)
            h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
            if h > 1e-2:
                h = 1e-2
        remaining = t_next - t
        clipped = h >= remaining * (1.0 - 1e-12)
        hh = remaining if clipped else h
        if hh < 1e-14 * max(1.0, t):
            status = STEP_FAILURE
            break
        for i in range(m):
            xs[i] = y[i] + hh * _A21 * k1[i]
        ts = t + _C2 * hh
        if cont:
            rr = _ref2(rkind, rp, ts)
            tr = ts
        a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
        k2[0] = xs[2]
        k2[1] = xs[3]
        k2[2] = a0
        k2[3] = a1
        for i in range(m):
            xs[i] = y[i] + hh * (_A31 * k1[i] + _A32 * k2[i])
        ts = t + _C3 * hh
        if cont:
            rr = _ref2(rkind, rp, ts)
            tr = ts
        a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
        k3[0] = xs[2]
        k3[1] = xs[3]
        k3[2] = a0
        k3[3] = a1
        for i in range(m):
            xs[i] = y[i] + hh * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        ts = t + _C4 * hh
        if cont:
            rr = _ref2(rkind, rp, ts)
            tr = ts
        a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
        k4[0] = xs[2]
        k4[1] = xs[3]
        k4[2] = a0
        k4[3] = a1
        for i in range(m):
            xs[i] = y[i] + hh * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        ts = t + _C5 * hh
        if cont:
            rr = _ref2(rkind, rp, ts)
            tr = ts
        a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
        k5[0] = xs[2]
        k5[1] = xs[3]
        k5[2] = a0
        k5[3] = a1
        for i in range(m):
            xs[i] = y[i] + hh * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        ts = t + hh
        if cont:
            rr = _ref2(rkind, rp, ts)
            tr = ts
        a0, a1, _, _, _ = _seed_rhs(cont, th0, th1, xs[0], xs[1], xs[2], xs[3], pp, kk, rr)
        k6[0] = xs[2]
        k6[1] = xs[3]
        k6[2] = a0
        k6[3] = a1
        for i in range(m):
            xn[i] = y[i] + hh * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
        a0, a1, nt0, nt1, nsat = _seed_rhs(cont, th0, th1, xn[0], xn[1], xn[2], xn[3], pp, kk, rr)
        k7[0] = xn[2]
        k7[1] = xn[3]
        k7[2] = a0
        k7[3] = a1
        rhs_count += 6
        err = 0.0
        for i in range(m):
            sc = atol + rtol * max(abs(y[i]), abs(xn[i]))
            e = hh * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
            err += (e / sc) ** 2
        err = math.sqrt(err / m)
        steps += 1
        if not (err <= 1e300):  # non-finite
            h = 0.25 * hh
            rejected += 1
            continue
        fac11 = err ** expo1
        if err <= 1.0:
            fac = fac11 / err_old ** beta / 0.9
            fac = min(5.0, max(0.1, fac))
            hnew = hh / fac
            if clipped and hnew < h:
                hnew = h
            err_old = max(err, 1e-4)
            for i in range(m):
                y[i] = xn[i]
                k1[i] = k7[i]
            ct0 = nt0     # FSAL: the law at the step end is the next step's start
            ct1 = nt1
            csat = nsat
            t = t_next if clipped else t + hh
            if sat:
                metrics[METRIC_SATURATION_TIME] += hh
            h = hnew
            if _bad(y, bound):
                status = DIVERGED
                break
        else:
            rejected += 1
            h = hh / min(5.0, fac11 / 0.9)
    n_valid = i_out
    if store and n_valid > 0:
        for i in range(n_valid, n_out):
            for j in range(2):
                out_q[i, j] = out_q[n_valid - 1, j]
                out_qd[i, j] = out_qd[n_valid - 1, j]
                out_qr[i, j] = out_qr[n_valid - 1, j]
                out_tau[i, j] = out_tau[n_valid - 1, j]
    nv = max(n_valid, 1)
    r0 = math.sqrt(sum0 / nv)
    r1 = math.sqrt(sum1 / nv)
    rms = 0.0
    if r0 > rms:
        rms = r0
    if r1 > rms:
        rms = r1
    metrics[METRIC_RMS_ERROR] = rms
    metrics[METRIC_N_VALID] = n_valid
    metrics[METRIC_STEPS] = steps
    metrics[METRIC_REJECTED] = rejected
    metrics[METRIC_RHS] = rhs_count
    return status


@njit(cache=True)
def simulate_member(kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                    x0, n_out, output_dt, ctrl_period, method, dt, rtol, atol, pi_control, noise_q, noise_qd,
                    has_noise, store, settle_time, bound, max_steps,
                    out_q, out_qd, out_qr, out_tau, metrics):
    """Integrate one member from t = 0 to (n_out - 1) output_dt; returns the status."""
    n = visc.shape[0]
    if kind == SEED and n == 2:
        return _simulate_seed(g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                              x0, n_out, output_dt, ctrl_period, method, dt, rtol, atol, pi_control, noise_q,
                              noise_qd, has_noise, store, settle_time, bound, max_steps,
                              out_q, out_qd, out_qr, out_tau, metrics)
    m = 2 * n
    # work buffers, allocated once per member
    M = np.empty((n, n))
    h_ = np.empty(n)
    N = np.empty(n)
    phi = np.empty(n)
    mu = np.empty(n)
    w = np.empty(n)
    tmp = np.empty((n, n))
    L = np.empty((n, n))
    rhs = np.empty(n)
    wqr = np.empty(n)
    wvr = np.empty(n)
    war = np.empty(n)
    v = np.empty(n)
    qb = np.empty(n)
    qdb = np.empty(n)
    acc = np.empty(n)
    k1sat = False
    tau_buf = np.empty(n)
    held = np.zeros(n)
    qm = np.empty(n)
    qdm = np.empty(n)
    qr = np.empty(n)
    vr = np.empty(n)
    ar = np.empty(n)
    sumsq = np.zeros(n)
    x = x0.copy()
    xn = np.empty(m)
    xs = np.empty(m)
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    k5 = np.empty(m)
    k6 = np.empty(m)
    k7 = np.empty(m)
    cont = ctrl_period <= 0.0
    t_end = (n_out - 1) * output_dt
    n_ctrl = int(math.floor(t_end / ctrl_period + 1e-9)) + 1 if not cont else 0
    for i in range(N_METRICS):
        metrics[i] = 0.0
    status = OK
    held_sat = False
    rhs_count = 0

    i_out = 0
    k_ctrl = 0
    t = 0.0
    steps = 0
    rejected = 0
    # RK4 step counts
    if method == RK4:
        out_every = int(round(output_dt / dt))
        ctrl_every = int(round(ctrl_period / dt)) if not cont else 0
    else:
        out_every = 0
        ctrl_every = 0
    h = 0.0
    err_old = 1e-4
    fsal = False
    step_i = 0
    while True:
        # events at time t: controller update, then output sample
        if not cont and k_ctrl < n_ctrl and abs(t - k_ctrl * ctrl_period) <= 1e-9 * max(1.0, t):
            for i in range(n):
                qm[i] = x[i]
                qdm[i] = x[n + i]
                if has_noise:
                    qm[i] += noise_q[k_ctrl, i]
                    qdm[i] += noise_qd[k_ctrl, i]
            held_sat = _control(kind, nom_m, lengths, g, K, rkind, ra, rb, rc, rs, limit, t, qm, qdm, held,
                                M, h_, N, phi, mu, w, tmp, wqr, wvr, war, v)
            k_ctrl += 1
            fsal = False
        if i_out < n_out and abs(t - i_out * output_dt) <= 1e-9 * max(1.0, t):
            to = i_out * output_dt
            if cont:
                for j in range(n):
                    qb[j] = x[j]
                    qdb[j] = x[n + j]
                _control(kind, nom_m, lengths, g, K, rkind, ra, rb, rc, rs, limit, to, qb, qdb, tau_buf,
                         M, h_, N, phi, mu, w, tmp, wqr, wvr, war, v)
                tout = tau_buf
            else:
                tout = held
            reference(rkind, ra, rb, rc, rs, to, qr, vr, ar)
            emax = 0.0
            tmax = 0.0
            for j in range(n):
                e = abs(qr[j] - x[j])
                sumsq[j] += e * e
                if e > emax:
                    emax = e
                if abs(tout[j]) > tmax:
                    tmax = abs(tout[j])
            if emax > metrics[METRIC_MAX_ERROR]:
                metrics[METRIC_MAX_ERROR] = emax
            if to >= settle_time - 1e-12 and emax > metrics[METRIC_MAX_AFTER_SETTLE]:
                metrics[METRIC_MAX_AFTER_SETTLE] = emax
            if tmax > metrics[METRIC_PEAK_TORQUE]:
                metrics[METRIC_PEAK_TORQUE] = tmax
            metrics[METRIC_FINAL_ERROR] = emax
            if store:
                for j in range(n):
                    out_q[i_out, j] = x[j]
                    out_qd[i_out, j] = x[n + j]
                    out_qr[i_out, j] = qr[j]
                    out_tau[i_out, j] = tout[j]
            i_out += 1
            metrics[METRIC_T_STOP] = to
        if i_out >= n_out:
            break
        if steps >= max_steps:
            status = STEP_FAILURE
            break
        # next event time
        t_next = i_out * output_dt
        if not cont and k_ctrl < n_ctrl:
            tc = k_ctrl * ctrl_period
            if tc < t_next:
                t_next = tc
        if method == RK4:
            hh = dt
            tn = (step_i + 1) * dt
            sat = _deriv(x, t, cont, held, k1,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
            for i in range(m):
                xs[i] = x[i] + 0.5 * hh * k1[i]
            _deriv(xs, t + 0.5 * hh, cont, held, k2,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
            for i in range(m):
                xs[i] = x[i] + 0.5 * hh * k2[i]
            _deriv(xs, t + 0.5 * hh, cont, held, k3,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
            for i in range(m):
                xs[i] = x[i] + hh * k3[i]
            _deriv(xs, tn, cont, held, k4,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
            if not cont:
                sat = held_sat
            rhs_count += 4
            for i in range(m):
                x[i] += hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            step_i += 1
            steps += 1
            # snap time to the exact event grid
            if step_i % out_every == 0:
                t = (step_i // out_every) * output_dt
            elif not cont and step_i % ctrl_every == 0:
                t = (step_i // ctrl_every) * ctrl_period
            else:
                t = tn
            if sat:
                metrics[METRIC_SATURATION_TIME] += hh
            if _bad(x, bound):
                status = DIVERGED
                break
            continue
        # --- Dormand-Prince 5(4) ---
        if not fsal:
            k1sat = _deriv(x, t, cont, held, k1,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
            rhs_count += 1
            fsal = True
        if h == 0.0:
            # initial step (Hairer's heuristic, first part)
            d0 = 0.0
            d1 = 0.0
            for i in range(m):
                sc = atol + rtol * abs(x[i])
                d0 += (x[i] / sc) ** 2
                d1 += (k1[i] / sc) ** 2
            d0 = math.sqrt(d0 / m)
            d1 = math.sqrt(d1 / m)
            h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
            if h > 1e-2:
                h = 1e-2
        sat = k1sat if cont else held_sat   # the law at the step start (fresh or FSAL)
        remaining = t_next - t
        clipped = h >= remaining * (1.0 - 1e-12)
        hh = remaining if clipped else h
        if hh < 1e-14 * max(1.0, t):
            status = STEP_FAILURE
            break
        for i in range(m):
            xs[i] = x[i] + hh * _A21 * k1[i]
        _deriv(xs, t + _C2 * hh, cont, held, k2,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        for i in range(m):
            xs[i] = x[i] + hh * (_A31 * k1[i] + _A32 * k2[i])
        _deriv(xs, t + _C3 * hh, cont, held, k3,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        for i in range(m):
            xs[i] = x[i] + hh * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        _deriv(xs, t + _C4 * hh, cont, held, k4,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        for i in range(m):
            xs[i] = x[i] + hh * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        _deriv(xs, t + _C5 * hh, cont, held, k5,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        for i in range(m):
            xs[i] = x[i] + hh * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        _deriv(xs, t + hh, cont, held, k6,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        for i in range(m):
            xn[i] = x[i] + hh * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
        k7sat = _deriv(xn, t + hh, cont, held, k7,
                   kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                   tau_buf, qb, qdb, acc, M, h_, N, phi, mu, w, tmp, L, rhs, wqr, wvr, war, v)
        rhs_count += 6
        err = 0.0
        for i in range(m):
            sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
            e = hh * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
            err += (e / sc) ** 2
        err = math.sqrt(err / m)
        steps += 1
        if not (err <= 1e300):  # non-finite
            h = 0.25 * hh
            rejected += 1
            continue
        expo1 = 0.2 - (0.04 * 0.75 if pi_control else 0.0)
        beta = 0.04 if pi_control else 0.0
        fac11 = err ** expo1
        if err <= 1.0:
            fac = fac11 / err_old ** beta / 0.9
            fac = min(5.0, max(0.1, fac))   # h_new = h / fac: growth <= 10, shrink <= 5
            hnew = hh / fac
            if clipped and hnew < h:
                hnew = h   # a step shortened to land on an event says nothing against the proposal
            err_old = max(err, 1e-4)
            for i in range(m):
                x[i] = xn[i]
                k1[i] = k7[i]
            k1sat = k7sat
            t = t_next if clipped else t + hh
            if sat:
                metrics[METRIC_SATURATION_TIME] += hh
            h = hnew
            if _bad(x, bound):
                status = DIVERGED
                break
        else:
            rejected += 1
            h = hh / min(5.0, fac11 / 0.9)
    # fill the samples after a stop with the last valid one (arrays stay finite)
    n_valid = i_out
    if store and n_valid > 0:
        for i in range(n_valid, n_out):
            for j in range(n):
                out_q[i, j] = out_q[n_valid - 1, j]
                out_qd[i, j] = out_qd[n_valid - 1, j]
                out_qr[i, j] = out_qr[n_valid - 1, j]
                out_tau[i, j] = out_tau[n_valid - 1, j]
    rms = 0.0
    for j in range(n):
        r = math.sqrt(sumsq[j] / max(n_valid, 1))
        if r > rms:
            rms = r
    metrics[METRIC_RMS_ERROR] = rms
    metrics[METRIC_N_VALID] = n_valid
    metrics[METRIC_STEPS] = steps
    metrics[METRIC_REJECTED] = rejected
    metrics[METRIC_RHS] = rhs_count
    return status


@njit(cache=True, parallel=True)
def simulate_batch_kernel(kind, nom_m, pl_m, lengths, g, mf, cf, gf, visc, coul, K, rkind, ra, rb, rc, rs, limit,
                          x0, n_out, output_dt, ctrl_period, method, dt, rtol, atol, pi_control, noise_q, noise_qd,
                          has_noise, store, settle_time, bound, max_steps,
                          out_q, out_qd, out_qr, out_tau, metrics, status):
    nb = x0.shape[0]
    for b in prange(nb):
        sb = b * np.int64(store)
        nbi = b * np.int64(has_noise)
        status[b] = simulate_member(
            kind, nom_m, pl_m[b], lengths, g, mf[b], cf[b], gf[b], visc[b], coul[b], K, rkind, ra, rb, rc, rs,
            limit, x0[b], n_out, output_dt, ctrl_period, method, dt, rtol, atol, pi_control, noise_q[nbi],
            noise_qd[nbi], has_noise, store, settle_time, bound, max_steps,
            out_q[sb], out_qd[sb], out_qr[sb], out_tau[sb], metrics[b])

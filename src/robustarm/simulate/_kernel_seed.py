"""Numba kernels, part 2: the seed 2-link arm in closed form, allocation-free (see :mod:`._kernels`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernel_base import (  # noqa: F401
    quintic_time_law,
    CONSTANT,
    COSINE,
    DIVERGED,
    FRICTION_SMOOTHING,
    METRIC_FINAL_ERROR,
    METRIC_MAX_AFTER_SETTLE,
    METRIC_MAX_ERROR,
    METRIC_N_VALID,
    METRIC_PEAK_TORQUE,
    METRIC_REJECTED,
    METRIC_RHS,
    METRIC_RMS_ERROR,
    METRIC_SATURATION_TIME,
    METRIC_STEPS,
    METRIC_T_STOP,
    N_METRICS,
    OK,
    RK4,
    SEED,
    STEP_FAILURE,
    _A21,
    _A31,
    _A32,
    _A41,
    _A42,
    _A43,
    _A51,
    _A52,
    _A53,
    _A54,
    _A61,
    _A62,
    _A63,
    _A64,
    _A65,
    _B1,
    _B3,
    _B4,
    _B5,
    _B6,
    _C2,
    _C3,
    _C4,
    _C5,
    _E1,
    _E3,
    _E4,
    _E5,
    _E6,
    _E7,
    _bad,
    arm_terms,
    control_torque,
    reference,
)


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
    s, ds, dds = quintic_time_law(t, dur, tst)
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

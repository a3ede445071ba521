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

from ._kernel_base import (  # noqa: F401
    PLANAR,
    SEED,
    COSINE,
    CONSTANT,
    QUINTIC,
    RK4,
    DOPRI5,
    OK,
    DIVERGED,
    STEP_FAILURE,
    METRIC_MAX_ERROR,
    METRIC_FINAL_ERROR,
    METRIC_RMS_ERROR,
    METRIC_MAX_AFTER_SETTLE,
    METRIC_PEAK_TORQUE,
    METRIC_SATURATION_TIME,
    METRIC_T_STOP,
    METRIC_N_VALID,
    METRIC_STEPS,
    METRIC_REJECTED,
    METRIC_RHS,
    N_METRICS,
    FRICTION_SMOOTHING,
    arm_terms,
    cholesky_solve,
    reference,
    control_torque,
    _control,
    plant_accel,
    _plant,
    _deriv,
    _bad,
    _C2,
    _C3,
    _C4,
    _C5,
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
    _E1,
    _E3,
    _E4,
    _E5,
    _E6,
    _E7,
)
from ._kernel_seed import (  # noqa: F401
    _simulate_seed,
)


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

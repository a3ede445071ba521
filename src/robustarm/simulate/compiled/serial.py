"""Model kind SERIAL: any chain (or tree) of 1-dof revolute and prismatic joints, on flat arrays.

The arm terms come from the recursive algorithms in each joint's own frame,
as Pinocchio computes them: RNEA for ``h = C(q, qdot) qdot`` (velocity
products only, ``qddot = 0``, no gravity) and for ``N(q)`` (gravity only,
``qdot = 0``) -- the plant scales the two apart, so they are two sets of
forces from one forward pass -- and CRBA for ``M(q)``, the armature (rotor
inertia) added to its diagonal. :func:`lower_pinocchio` builds the arrays
from a :class:`~robustarm.models.PinocchioArm`.

Layout of ``params`` (float64, ``n BLOCK + 3`` entries): one block of
:data:`BLOCK` floats per joint ``i`` (Pinocchio's joint ``i + 1``), then the
world gravity acceleration ``g`` (3, m/s^2). Block entries, by offset:

=======  ======  =========================================================
offset   size    meaning
=======  ======  =========================================================
0        1       joint type: :data:`REVOLUTE` (0.0) or :data:`PRISMATIC` (1.0)
1        1       parent joint index (0-based, ``< i``), -1.0 for the base
2        9       ``R``: rotation of the joint's placement in its parent's frame, row-major
11       3       ``p``: translation of that placement, m
14       3       unit joint axis in the joint's frame
17       1       body mass ``m``, kg
18       3       first moment ``m c`` (``c`` the centre of mass in the joint frame), kg m
21       9       rotational inertia about the joint frame's *origin* (not the com), row-major, kg m^2
30       1       armature added to ``M_ii`` (kg m^2, or kg for a prismatic joint)
=======  ======  =========================================================

The integer fields are stored as floats (exact for any arm size) so that a
SERIAL model is the same ``(kind, params, gravity)`` tuple as every other
kind and the one compiled loop serves them all; the tuple's scalar
``gravity`` is ``|g|``, informative only (the kernel reads the vector). The
inertia about the origin, with the first moment, makes a point payload a sum
(see :func:`add_point_mass`) and saves the parallel-axis work per call.

Spatial vectors are ``(linear, angular)`` 6-vectors at the frame's origin in
the frame's axes; the motion subspace ``S`` of a revolute joint is
``(0, axis)``, of a prismatic one ``(axis, 0)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...errors import InputError

REVOLUTE, PRISMATIC = 0.0, 1.0
"""Joint types (as stored in the float block)."""
BLOCK = 31
"""Floats per joint in ``params``."""
_TYPE, _PARENT, _R, _P, _AXIS, _MASS, _FIRST, _INERTIA, _ARMATURE = 0, 1, 2, 11, 14, 17, 18, 21, 30

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@njit(cache=True, inline="always")
def _placement(p, i, qi, X):
    """Joint ``i``'s pose in its parent's frame at coordinate ``qi`` into ``X[i] = [R (9), t (3)]``.

    ``placement * joint motion``: a revolute joint turns by Rodrigues' formula
    about its axis, a prismatic one slides along it.
    """
    o = i * BLOCK
    ax, ay, az = p[o + _AXIS], p[o + _AXIS + 1], p[o + _AXIS + 2]
    if p[o + _TYPE] == REVOLUTE:
        s, c = math.sin(qi), math.cos(qi)
        v = 1.0 - c
        J = ((c + v * ax * ax, v * ax * ay - s * az, v * ax * az + s * ay),
             (v * ax * ay + s * az, c + v * ay * ay, v * ay * az - s * ax),
             (v * ax * az - s * ay, v * ay * az + s * ax, c + v * az * az))
        for r in range(3):
            for k in range(3):
                X[i, 3 * r + k] = (p[o + _R + 3 * r] * J[0][k] + p[o + _R + 3 * r + 1] * J[1][k]
                                   + p[o + _R + 3 * r + 2] * J[2][k])
            X[i, 9 + r] = p[o + _P + r]
    else:
        for r in range(3):
            for k in range(3):
                X[i, 3 * r + k] = p[o + _R + 3 * r + k]
            X[i, 9 + r] = p[o + _P + r] + qi * (p[o + _R + 3 * r] * ax + p[o + _R + 3 * r + 1] * ay
                                                + p[o + _R + 3 * r + 2] * az)


@njit(cache=True, inline="always")
def _motion_to_child(X, i, vx, vy, vz, wx, wy, wz):
    """``X_i^-1 (v, w)``: a parent-frame motion in joint ``i``'s frame, ``(R^T (v + w x t), R^T w)``."""
    tx, ty, tz = X[i, 9], X[i, 10], X[i, 11]
    ux, uy, uz = vx + wy * tz - wz * ty, vy + wz * tx - wx * tz, vz + wx * ty - wy * tx
    return (X[i, 0] * ux + X[i, 3] * uy + X[i, 6] * uz, X[i, 1] * ux + X[i, 4] * uy + X[i, 7] * uz,
            X[i, 2] * ux + X[i, 5] * uy + X[i, 8] * uz, X[i, 0] * wx + X[i, 3] * wy + X[i, 6] * wz,
            X[i, 1] * wx + X[i, 4] * wy + X[i, 7] * wz, X[i, 2] * wx + X[i, 5] * wy + X[i, 8] * wz)


@njit(cache=True, inline="always")
def _force_to_parent(X, i, fx, fy, fz, nx, ny, nz):
    """``X_i^* (f, n)``: joint ``i``'s force in its parent's frame, ``(R f, R n + t x R f)``."""
    gx = X[i, 0] * fx + X[i, 1] * fy + X[i, 2] * fz
    gy = X[i, 3] * fx + X[i, 4] * fy + X[i, 5] * fz
    gz = X[i, 6] * fx + X[i, 7] * fy + X[i, 8] * fz
    tx, ty, tz = X[i, 9], X[i, 10], X[i, 11]
    return (gx, gy, gz, X[i, 0] * nx + X[i, 1] * ny + X[i, 2] * nz + ty * gz - tz * gy,
            X[i, 3] * nx + X[i, 4] * ny + X[i, 5] * nz + tz * gx - tx * gz,
            X[i, 6] * nx + X[i, 7] * ny + X[i, 8] * nz + tx * gy - ty * gx)


@njit(cache=True, inline="always")
def _inertia_times(m, hx, hy, hz, I, io, vx, vy, vz, wx, wy, wz):
    """The force ``(m v + w x h, I_o w + h x v)`` of inertia ``(m, h, I_o = I[io:io+9])`` moving with ``(v, w)``."""
    return (m * vx + wy * hz - wz * hy, m * vy + wz * hx - wx * hz, m * vz + wx * hy - wy * hx,
            I[io] * wx + I[io + 1] * wy + I[io + 2] * wz + hy * vz - hz * vy,
            I[io + 3] * wx + I[io + 4] * wy + I[io + 5] * wz + hz * vx - hx * vz,
            I[io + 6] * wx + I[io + 7] * wy + I[io + 8] * wz + hx * vy - hy * vx)


@njit(cache=True, inline="always")
def _axis_dot_row(p, o, f, fo):
    """``S^T f[fo:fo+6]`` for the joint whose block starts at ``o``."""
    off = fo if p[o + _TYPE] == PRISMATIC else fo + 3
    return p[o + _AXIS] * f[off] + p[o + _AXIS + 1] * f[off + 1] + p[o + _AXIS + 2] * f[off + 2]


@njit(cache=True, inline="always")
def _store(row, at, t6):
    for k in range(6):
        row[at + k] = t6[k]


@njit(cache=True)
def _forward(p, q, qd, X, mot, frc):
    """The forward sweep: placements into ``X``; ``mot[i] = [v, a_c, a_g]``; body forces ``frc[i] = [f_c, f_g]``.

    ``v`` is the velocity, ``a_c`` the velocity-product acceleration
    (``qddot = 0``), ``a_g`` the gravity one (the base accelerates by ``-g``,
    every joint at rest); ``f_c = I a_c + v x* (I v)``, ``f_g = I a_g``.
    """
    n = q.shape[0]
    g0 = n * BLOCK
    for i in range(n):
        o = i * BLOCK
        _placement(p, i, q[i], X)
        par = int(p[o + _PARENT])
        row = mot[i]
        if par < 0:
            _store(row, 0, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
            _store(row, 6, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
            _store(row, 12, _motion_to_child(X, i, -p[g0], -p[g0 + 1], -p[g0 + 2], 0.0, 0.0, 0.0))
        else:
            pr = mot[par]
            for at in (0, 6, 12):
                _store(row, at, _motion_to_child(X, i, pr[at], pr[at + 1], pr[at + 2], pr[at + 3], pr[at + 4],
                                                 pr[at + 5]))
        # S qd, and a_c += v x (S qd): the joint's rate seen from the moving frame
        prism = p[o + _TYPE] == PRISMATIC
        ax, ay, az = p[o + _AXIS] * qd[i], p[o + _AXIS + 1] * qd[i], p[o + _AXIS + 2] * qd[i]
        vx, vy, vz, wx, wy, wz = row[0], row[1], row[2], row[3], row[4], row[5]
        if prism:   # S qd = (a, 0): v x (a, 0) = (w x a, 0)
            row[6] += wy * az - wz * ay
            row[7] += wz * ax - wx * az
            row[8] += wx * ay - wy * ax
            row[0] += ax
            row[1] += ay
            row[2] += az
        else:       # S qd = (0, a): v x (0, a) = (v x a, w x a)
            row[6] += vy * az - vz * ay
            row[7] += vz * ax - vx * az
            row[8] += vx * ay - vy * ax
            row[9] += wy * az - wz * ay
            row[10] += wz * ax - wx * az
            row[11] += wx * ay - wy * ax
            row[3] += ax
            row[4] += ay
            row[5] += az
        _body_forces(p, o, row, frc[i])


@njit(cache=True, inline="always")
def _body_forces(p, o, row, fr):
    """``fr = [I a_c + v x* (I v), I a_g]`` for the body of the block at ``o`` moving as ``row``."""
    m, hx, hy, hz = p[o + _MASS], p[o + _FIRST], p[o + _FIRST + 1], p[o + _FIRST + 2]
    io = o + _INERTIA
    vx, vy, vz, wx, wy, wz = row[0], row[1], row[2], row[3], row[4], row[5]
    bl0, bl1, bl2, ba0, ba1, ba2 = _inertia_times(m, hx, hy, hz, p, io, vx, vy, vz, wx, wy, wz)
    fc = _inertia_times(m, hx, hy, hz, p, io, row[6], row[7], row[8], row[9], row[10], row[11])
    # v x* (f, n) = (w x f, w x n + v x f)
    fr[0] = fc[0] + wy * bl2 - wz * bl1
    fr[1] = fc[1] + wz * bl0 - wx * bl2
    fr[2] = fc[2] + wx * bl1 - wy * bl0
    fr[3] = fc[3] + wy * ba2 - wz * ba1 + vy * bl2 - vz * bl1
    fr[4] = fc[4] + wz * ba0 - wx * ba2 + vz * bl0 - vx * bl2
    fr[5] = fc[5] + wx * ba1 - wy * ba0 + vx * bl1 - vy * bl0
    _store(fr, 6, _inertia_times(m, hx, hy, hz, p, io, row[12], row[13], row[14], row[15], row[16], row[17]))


@njit(cache=True)
def _backward(p, X, frc, h, N):
    """From the tips inward: ``h_i = S_i^T f_c``, ``N_i = S_i^T f_g``, each joint's force added to its parent's."""
    n = h.shape[0]
    for i in range(n - 1, -1, -1):
        o = i * BLOCK
        fr = frc[i]
        h[i] = _axis_dot_row(p, o, fr, 0)
        N[i] = _axis_dot_row(p, o, fr, 6)
        par = int(p[o + _PARENT])
        if par >= 0:
            dst = frc[par]
            for at in (0, 6):
                up = _force_to_parent(X, i, fr[at], fr[at + 1], fr[at + 2], fr[at + 3], fr[at + 4], fr[at + 5])
                for k in range(6):
                    dst[at + k] += up[k]


@njit(cache=True, inline="always")
def _composite_to_parent(X, i, Yc, par):
    """``Yc[par] += X_i Yc[i]``: joint ``i``'s composite inertia ``(m, h, I_o)`` moved to its parent's frame.

    With ``u = R h``: ``h' = u + m t``, ``I' = R I R^T + m (|t|^2 E - t t^T)
    + 2 (u . t) E - u t^T - t u^T`` (the parallel-axis sum over the mass).
    """
    y, d = Yc[i], Yc[par]
    m = y[0]
    t = (X[i, 9], X[i, 10], X[i, 11])
    u = (X[i, 0] * y[1] + X[i, 1] * y[2] + X[i, 2] * y[3], X[i, 3] * y[1] + X[i, 4] * y[2] + X[i, 5] * y[3],
         X[i, 6] * y[1] + X[i, 7] * y[2] + X[i, 8] * y[3])
    tt = t[0] * t[0] + t[1] * t[1] + t[2] * t[2]
    ut = u[0] * t[0] + u[1] * t[1] + u[2] * t[2]
    d[0] += m
    for r in range(3):
        d[1 + r] += u[r] + m * t[r]
    for c in range(3):
        # column c of I R^T (27 products in all, then 27 for R (I R^T), instead of 162 for the double sum)
        rc0, rc1, rc2 = X[i, 3 * c], X[i, 3 * c + 1], X[i, 3 * c + 2]
        w0 = y[4] * rc0 + y[5] * rc1 + y[6] * rc2
        w1 = y[7] * rc0 + y[8] * rc1 + y[9] * rc2
        w2 = y[10] * rc0 + y[11] * rc1 + y[12] * rc2
        for r in range(3):
            s = X[i, 3 * r] * w0 + X[i, 3 * r + 1] * w1 + X[i, 3 * r + 2] * w2   # (R I R^T)_rc
            s += -m * t[r] * t[c] - u[r] * t[c] - t[r] * u[c]
            if r == c:
                s += m * tt + 2.0 * ut
            d[4 + 3 * r + c] += s


@njit(cache=True)
def _crba(p, X, Yc, M):
    """``M`` by the composite-rigid-body algorithm on the placements in ``X``, armature on the diagonal.

    ``Yc[i] = [m, h (3), I_o (9)]``: the composite inertia of joint ``i``'s subtree in its frame.
    """
    n = M.shape[0]
    for i in range(n):
        o = i * BLOCK
        for k in range(n):
            M[i, k] = 0.0   # joints on different branches of a tree never meet in a column
        for k in range(13):
            Yc[i, k] = p[o + _MASS + k]
    for i in range(n - 1, -1, -1):
        o = i * BLOCK
        y = Yc[i]
        ax, ay, az = p[o + _AXIS], p[o + _AXIS + 1], p[o + _AXIS + 2]
        if p[o + _TYPE] == PRISMATIC:
            F = _inertia_times(y[0], y[1], y[2], y[3], y, 4, ax, ay, az, 0.0, 0.0, 0.0)
        else:
            F = _inertia_times(y[0], y[1], y[2], y[3], y, 4, 0.0, 0.0, 0.0, ax, ay, az)
        M[i, i] = _dot_axis(p, o, F) + p[o + _ARMATURE]
        j = i
        par = int(p[o + _PARENT])
        while par >= 0:   # the column above the diagonal: F seen by every ancestor's axis
            F = _force_to_parent(X, j, F[0], F[1], F[2], F[3], F[4], F[5])
            j = par
            M[j, i] = _dot_axis(p, j * BLOCK, F)
            M[i, j] = M[j, i]
            par = int(p[j * BLOCK + _PARENT])
        par = int(p[o + _PARENT])
        if par >= 0:
            _composite_to_parent(X, i, Yc, par)


@njit(cache=True, inline="always")
def _dot_axis(p, o, F):
    """``S^T F`` for a force given as a 6-tuple."""
    if p[o + _TYPE] == PRISMATIC:
        return p[o + _AXIS] * F[0] + p[o + _AXIS + 1] * F[1] + p[o + _AXIS + 2] * F[2]
    return p[o + _AXIS] * F[3] + p[o + _AXIS + 1] * F[4] + p[o + _AXIS + 2] * F[5]


@njit(cache=True, inline="always")
def serial_terms(p, q, qd, M, h, N, X, mot, frc, Yc):
    """``M(q)``, ``h = C(q, qd) qd`` and ``N(q)`` of SERIAL model ``p``; ``X``, ``mot``, ``frc``, ``Yc``: scratch."""
    _forward(p, q, qd, X, mot, frc)
    _backward(p, X, frc, h, N)
    _crba(p, X, Yc, M)


# --- lowering a PinocchioArm --------------------------------------------------------


def _joint_kind(model, joint_id):
    """``(type, unit axis)`` of Pinocchio joint ``joint_id``, or InputError for a joint kind SERIAL lacks."""
    joint = model.joints[joint_id]
    name = joint.shortname()
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.array(joint.extract().axis, dtype=float).ravel()
        kind = REVOLUTE if "Revolute" in name else PRISMATIC
    elif len(name) == len("JointModelRX") and name[:-2] == "JointModel" and name[-2] in "RP" and name[-1] in _AXES:
        axis = np.array(_AXES[name[-1]])
        kind = REVOLUTE if name[-2] == "R" else PRISMATIC
    else:
        raise InputError(f"nominal: joint {model.names[joint_id]!r} is a {name}; the compiled engine simulates "
                         "revolute and prismatic joints only (use engine = 'reference')")
    norm = float(np.linalg.norm(axis))
    if not abs(norm - 1.0) <= 1e-9:   # Pinocchio reads the axis as unit: another length is no rigid motion
        raise InputError(f"nominal: joint {model.names[joint_id]!r} has an axis of length {norm:.12g}; "
                         "expected a unit axis")
    return kind, axis


def lower_pinocchio(arm):
    """The SERIAL ``(params, |g|)`` of a :class:`~robustarm.models.PinocchioArm` (layout: the module docstring).

    Reads the arm's (already reduced, for locked joints) ``arm.model``:
    ``parents``, ``jointPlacements``, ``inertias`` (bodies fixed to a joint
    are lumped into its inertia by Pinocchio), ``armature`` and ``gravity``.
    """
    model = arm.model
    n = model.nv
    if model.njoints != n + 1:
        raise InputError(f"nominal: expected one velocity per joint, got {model.njoints - 1} joints and nv = {n}")
    params = np.zeros(n * BLOCK + 3)
    armature = np.asarray(model.armature, dtype=float)
    for i in range(n):
        j = i + 1
        if model.idx_vs[j] != i:
            raise InputError(f"nominal: joint {model.names[j]!r} has velocity index {model.idx_vs[j]}, expected {i}")
        block = params[i * BLOCK:(i + 1) * BLOCK]
        block[_TYPE], block[_AXIS:_AXIS + 3] = _joint_kind(model, j)
        block[_PARENT] = model.parents[j] - 1.0
        placement = model.jointPlacements[j]
        block[_R:_R + 9] = np.asarray(placement.rotation, dtype=float).ravel()
        block[_P:_P + 3] = np.asarray(placement.translation, dtype=float)
        body = model.inertias[j]
        m, c = float(body.mass), np.asarray(body.lever, dtype=float)
        about_origin = np.asarray(body.inertia, dtype=float) + m * (c @ c * np.eye(3) - np.outer(c, c))
        block[_MASS] = m
        block[_FIRST:_FIRST + 3] = m * c
        block[_INERTIA:_INERTIA + 9] = about_origin.ravel()
        block[_ARMATURE] = armature[i]
    gravity = np.asarray(model.gravity.linear, dtype=float)
    params[n * BLOCK:] = gravity
    return params, float(np.linalg.norm(gravity))


def end_effector_point(arm):
    """``(joint index, point)``: the end-effector frame's origin in the frame of the joint that carries it, m."""
    model = arm.model
    frame = model.frames[model.getFrameId(arm.end_effector)]
    joint = frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent
    if joint < 1:
        raise InputError(f"payload: the end effector {arm.end_effector!r} is fixed to the base; nothing carries it")
    return joint - 1, np.asarray(frame.placement.translation, dtype=float)


def add_point_mass(params, joint, point, mass):
    """``params`` rows (shape (..., P)) with ``mass`` (kg, per row) at ``point`` of ``joint``'s frame: sums.

    A point mass adds ``m`` to the mass, ``m r`` to the first moment and
    ``m (|r|^2 E - r r^T)`` to the inertia about the origin.
    """
    out = np.array(params, dtype=float, copy=True)
    mass = np.asarray(mass, dtype=float)[..., None]
    o = joint * BLOCK
    r = np.asarray(point, dtype=float)
    out[..., o + _MASS] += mass[..., 0]
    out[..., o + _FIRST:o + _FIRST + 3] += mass * r
    out[..., o + _INERTIA:o + _INERTIA + 9] += mass * (r @ r * np.eye(3) - np.outer(r, r)).ravel()
    return out

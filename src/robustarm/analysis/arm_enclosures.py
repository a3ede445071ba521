"""An arm's ``M(q)``, ``C(q, qdot)``, ``N(q)`` over a cell of joint coordinates and rates, enclosed.

Three arm kinds have a sound enclosure (every ``q``, ``qdot`` of the cell's
balls gives terms inside the returned balls; see :mod:`.intervals`):

* :func:`planar_terms` -- a planar arm's closed-form trigonometry, linear in the tip masses;
* :func:`seed_terms` -- the dissertation's printed 2-link matrices (eq. 4.21);
* :class:`SerialTerms` -- any chain of revolute and prismatic joints (a DH or
  URDF :class:`~robustarm.models.PinocchioArm`), from the arrays the compiled
  engine runs (:func:`~robustarm.simulation.compiled.serial.lower_pinocchio`).
  The world pose of every joint frame is a second-order :class:`~.intervals.Jet`
  of ``q`` (Rodrigues' rotation per joint, composed down the chain); each
  body's Jacobian columns, ``z_j x (p_i - p_j)`` and ``z_j`` for a revolute
  ``j``, give the kinetic-energy form of ``M``

      M_jk = sum_i m_i a_ij . a_ik + a_ij . (b_ik x R_i h_i) + a_ik . (b_ij x R_i h_i) + b_ij^T R_i I_i R_i^T b_ik

  (``a``, ``b`` the linear and angular columns, ``h = m c`` the first moment and
  ``I`` the inertia about the joint frame's origin, as the SERIAL block stores
  them), plus the armature on the diagonal; ``N = dV/dq`` with the potential
  ``V = -sum_i g . (m_i p_i + R_i h_i)``; and ``C`` the Christoffel matrix of
  ``dM/dq`` (:func:`christoffel_coriolis`) -- Pinocchio's
  ``computeCoriolisMatrix`` (see :mod:`robustarm.models.pinocchio_arm`).
  Over a cell, each of ``M``, ``dM/dq`` and ``N`` is the intersection of its
  direct enclosure and its mean-value form around the cell's centre
  (``f(q_c)`` from a jet at the point, plus the enclosed next derivative times
  the cell's radius), so the enclosure's excess shrinks with the square of the
  cell's size rather than linearly.

``C`` is linear in ``qdot``: it is enclosed as the product of the enclosed
Christoffel symbols and the rate ball.

The terms are linear in each body's standard parameters (:mod:`robustarm.models.inertial`):
:meth:`SerialTerms.basis_terms` encloses those of unit bodies (a unit mass, first-moment or inertia entry on a
joint), and :func:`inertial_parameters` the joints' parameters over boxes of an inertial set's coordinates, so
that a set's terms are ``sum_b basis_b pi_b`` over its joints (with the other joints' own terms).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..models.inertial import six_entries
from ..models.planar import PlanarArm
from ..models.seed import SeedTwoLinkArm
from .intervals import Ball, Jet, bilinear, cos, cross, intersect, jet_cos, jet_sin, left, linear, matmul, matvec, product, right, sin

__all__ = ["SerialTerms", "christoffel_coriolis", "inertial_parameters", "planar_terms", "seed_terms"]

CHUNK = 48
"""Cells per jet evaluation of a serial arm (bounds the working memory: about n^4 CHUNK floats per array)."""

POSED = 8
"""Chunks whose posed chain (:meth:`SerialTerms._kinematics`) is kept: :meth:`SerialTerms.terms` and
:meth:`SerialTerms.basis_terms` of the same cells pose the chain once."""

def christoffel_coriolis(dm: Ball, QD: Ball) -> Ball:
    """The Christoffel Coriolis matrix ``C_kj = 1/2 sum_i (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qdot_i`` from
    enclosures ``dm[..., l, i, j]`` of ``dM_ij/dq_l`` and ``QD`` of ``qdot`` (shape (..., n))."""
    return product("...kij,...i->...kj", christoffel_symbols(dm), QD)





def planar_terms(arm: PlanarArm, Q: Ball, QD: Ball, masses: Ball) -> tuple[Ball, Ball, Ball]:
    """``M``, ``C``, ``N`` of ``arm``'s geometry with tip masses ``masses`` (linear in them), enclosed."""
    n = arm.n_joints
    lengths = np.asarray(arm.lengths)
    lower = np.tril(np.ones((n, n)))
    idx = np.arange(n)
    mu = linear("ak,...k->...a", lower.T, masses)                      # mu_a = sum_{k >= a} m_k
    pick = (np.maximum.outer(idx, idx)[..., None] == idx).astype(float)  # (a, b, k): mu_max(a, b)
    scale = linear("abk,...k->...ab", pick * np.outer(lengths, lengths)[..., None], mu)
    diff_map = (lower[:, None, :] - lower[None, :, :])                 # phi_a - phi_b = sum_k (U_ak - U_bk) q_k
    diff = linear("abk,...k->...ab", diff_map, Q)
    w_cos, w_sin = scale * cos(diff), scale * sin(diff)
    M = linear("ai,...ab->...ib", lower, w_cos)
    M = linear("bj,...ib->...ij", lower, M)
    dM = []
    for joint in range(n):
        d = lower[:, joint]
        g = d[:, None] - d[None, :]
        inner = Ball(-w_sin.c * g, w_sin.r * np.abs(g))
        dM.append(linear("bj,...ib->...ij", lower, linear("ai,...ab->...ib", lower, inner)))
    dm = Ball(np.stack([x.c for x in dM], axis=-3), np.stack([x.r for x in dM], axis=-3))  # (..., l, i, j)
    C = christoffel_coriolis(dm, QD)
    phi = linear("ak,...k->...a", lower, Q)
    link = linear("a,...a->...a", lengths, mu) * cos(phi)
    N = linear("ai,...a->...i", lower * arm.gravity_acceleration, link)
    return M, C, N


def _square(x: Ball) -> Ball:
    """``x**2``, enclosed exactly: ``[max(|c| - r, 0)^2, (|c| + r)^2]`` (a product ball would reach below 0)."""
    a = np.abs(x.c)
    lo, hi = np.maximum(a - x.r, 0.0) ** 2, (a + x.r) ** 2
    return Ball(0.5 * (lo + hi), 0.5 * (hi - lo))


def inertial_parameters(inertial, lo, hi) -> Ball:
    """The joints' standard parameters over boxes of an inertial set's coordinates, enclosed: shape (K, J, 10).

    ``inertial`` is a :class:`~robustarm.models.inertial.InertialSet` (``UncertainArm.inertial``); ``lo``,
    ``hi`` (K, P) bound its coordinates (``inertial.names``: the body boxes' ``mass, com_x, com_y, com_z,
    inertia``, then the ellipsoid's ``u0 ..``). Row ``j`` of the result is joint ``inertial.joints[j]``'s body
    in its frame, about its origin (:data:`~robustarm.models.inertial.STANDARD`: ``m, h, I``): every member
    :meth:`~robustarm.models.inertial.InertialSet.joint_parameters` gives at a point of a box is inside.

    A box body of mass ``m``, centre of mass ``c`` (its frame, placed at ``(R, p)`` in its joint's) and inertia
    scale ``s`` adds ``m``, ``m c_j`` and ``s R I_c0 R^T + m (|c_j|^2 E - c_j c_j^T)``, ``c_j = p + R c``, in ball
    arithmetic (squares exactly). The ellipsoid adds ``E0 + T u'``, ``u' = u min(1, r / |u|)`` in
    ``u_i [t, 1]``, ``t = min(1, r / max |u|)`` over the box; when it may hold non-physical members
    (``inertial.physical`` False) a member's ``u'`` is a point of the segment from 0 to ``u`` (``u_i [0, 1]``).
    """
    lo, hi = np.atleast_2d(np.asarray(lo, dtype=float)), np.atleast_2d(np.asarray(hi, dtype=float))
    z = Ball(0.5 * (lo + hi), 0.5 * (hi - lo))
    K = lo.shape[0]
    parts = [Ball(np.broadcast_to(inertial.rest, (K,) + inertial.rest.shape).copy())]
    for first, row, R, p, inertia in inertial.box_geometry():
        m, s = z[:, first, None], z[:, first + 4, None]
        c = linear("ij,...j->...i", R, z[:, first + 1:first + 4]) + p
        sq = _square(c)
        x, y, w = (c[:, k, None] for k in range(3))
        sx, sy, sw = (sq[:, k, None] for k in range(3))
        shift = [sy + sw, -(x * y), sx + sw, -(x * w), -(y * w), sx + sy]   # |c|^2 E - c c^T: xx, xy, yy, xz, yz, zz
        six = six_entries(inertia)
        body = [m, m * c] + [s * six[k] + m * shift[k] for k in range(6)]
        body = Ball(np.concatenate([b.c for b in body], -1), np.concatenate([np.broadcast_to(b.r, b.c.shape)
                                                                             for b in body], -1))
        one = np.zeros((len(inertial.joints), 1))
        one[row] = 1.0
        parts.append(Ball(body.c[:, None, :] * one, body.r[:, None, :] * one))
    if inertial.ellipsoid is not None:
        u = z[:, 5 * len(inertial.boxes):]
        ul, uh, r = u.c - u.r, u.c + u.r, inertial.radius
        widest = np.sqrt(np.maximum(ul * ul, uh * uh).sum(-1, keepdims=True))
        outside = widest > r
        t = np.where(outside, r / np.where(outside, widest, 1.0), 1.0) if inertial.physical else np.zeros_like(widest)
        ends = np.stack([ul, uh, t * ul, t * uh])
        moved_lo, moved_hi = np.clip(ends.min(0), -r, r), np.clip(ends.max(0), -r, r)
        mean, T = inertial.ellipsoid_terms()
        pi = linear("ik,...k->...i", T, Ball(0.5 * (moved_lo + moved_hi), 0.5 * (moved_hi - moved_lo))) + mean.ravel()
        parts.append(pi.reshape(K, -1, 10))
    total = parts[0]
    for part in parts[1:]:
        total = total + part
    return total


def seed_terms(arm: SeedTwoLinkArm, Q: Ball, QD: Ball) -> tuple[Ball, Ball, Ball]:
    c2, s2 = cos(Q[..., 1]), sin(Q[..., 1])
    one = np.ones_like(c2.c)
    rows = [[22.0 * one + 20.0 * c2, 10.0 * one + 10.0 * c2], [10.0 * one + 10.0 * c2, Ball(10.0 * one)]]
    M = Ball(np.stack([np.stack([rows[i][j].c for j in range(2)], -1) for i in range(2)], -2),
              np.stack([np.stack([rows[i][j].r for j in range(2)], -1) for i in range(2)], -2))
    v = -10.0 * (s2 * QD[..., 1])
    C = Ball(v.c[..., None, None] * np.array([[2.0, 1.0], [1.0, 0.0]]),
              v.r[..., None, None] * np.array([[2.0, 1.0], [1.0, 0.0]]))
    c1, c12 = cos(Q[..., 0]), cos(Q[..., 0] + Q[..., 1])
    g = arm.gravity_acceleration
    n1, n2 = g * (12.0 * c1 + 10.0 * c12), g * (10.0 * c12)
    N = Ball(np.stack([n1.c, n2.c], -1), np.stack([n1.r, n2.r], -1))
    return M, C, N


# --- serial chains (DH, URDF) ----------------------------------------------------------------------


def _dot(x: Ball, y: Ball) -> Ball:
    """``sum_{i, a} x[..., i, j, a] y[..., i, k, a]``, shape (..., j, k)."""
    X = x.moveaxis(-3, -2)
    Y = y.moveaxis(-2, -1)
    return matmul(X.reshape(X.shape[:-2] + (-1,)), Y.reshape(Y.shape[:-3] + (-1, Y.shape[-1])))


def _times(A: np.ndarray):
    """Entrywise product with an exact array ``A`` (broadcast)."""
    return lambda x: Ball(x.c * A, x.r * np.abs(A))


def _stack(jets: list[Jet], axis: int) -> Jet:
    """Jets of equal shape S stacked along a new axis at ``axis`` of S."""
    def cat(balls, at):
        return Ball(np.stack([b.c for b in balls], at), np.stack([np.asarray(b.r) for b in balls], at))
    return Jet(cat([j.v for j in jets], axis), cat([j.g for j in jets], axis + 1), cat([j.h for j in jets], axis + 2))


def _concat(jets: list[Jet], axis: int) -> Jet:
    """Jets concatenated along the axis ``axis`` (>= 0) of their values."""
    def cat(balls, at):
        return Ball(np.concatenate([b.c for b in balls], at),
                    np.concatenate([np.broadcast_to(b.r, b.c.shape) for b in balls], at))
    return Jet(cat([j.v for j in jets], axis), cat([j.g for j in jets], axis + 1), cat([j.h for j in jets], axis + 2))


def _merged(jet: Jet, rank: int) -> Jet:
    """A jet whose values have ``rank`` axes, the first two merged into one (cells x unit bodies -> cells)."""
    def merge(b: Ball) -> Ball:
        lead = b.c.ndim - rank
        return b.reshape(b.shape[:lead] + (-1,) + b.shape[lead + 2:])
    return jet.map(merge)


def _trailing(k: int):
    """A ball with ``k`` trailing axes of length 1 (to scale matrices and vectors by a scalar per cell)."""
    return lambda b: Ball(b.c.reshape(b.shape + (1,) * k), b.r.reshape(b.shape + (1,) * k))


class SerialTerms:
    """Enclosures of a :class:`~robustarm.models.PinocchioArm`'s ``M``, ``C``, ``N`` over cells (module docstring).

    Parameters
    ----------
    arm : PinocchioArm
        Any chain or tree of 1-dof revolute and prismatic joints.
    """

    def __init__(self, arm):
        from ..simulation.compiled import serial  # the engine's lowering (and numba): only a serial arm needs it

        params, _ = serial.lower_pinocchio(arm)
        n = (len(params) - 3) // serial.BLOCK
        blocks = params[:n * serial.BLOCK].reshape(n, serial.BLOCK)
        self.n = n
        self._arm = arm
        self._revolute = blocks[:, serial._TYPE] == serial.REVOLUTE
        self._parent = blocks[:, serial._PARENT].astype(int)
        self._R = blocks[:, serial._R:serial._R + 9].reshape(n, 3, 3)
        self._p = blocks[:, serial._P:serial._P + 3]
        self._axis = blocks[:, serial._AXIS:serial._AXIS + 3]
        self._gravity = params[n * serial.BLOCK:]
        ancestors = np.eye(n)
        for i in range(n):
            if self._parent[i] >= 0:
                ancestors[i] = np.maximum(ancestors[i], ancestors[self._parent[i]])
        for i in range(n):   # depth-first order: every joint between a joint and its parent descends from that parent
            p = self._parent[i]
            if p >= 0 and not ancestors[p + 1:i, p].all():
                raise InputError(f"nominal: joint {i + 1}'s parent is joint {p + 1}, but joints between them are not "
                                 "its parent's descendants: the chain's joints must be in depth-first order (as a "
                                 "URDF or DH table builds them), which Pinocchio's CRBA assumes")
        moves = ancestors[..., None]                     # [i, j] = 1: joint j moves body i
        self._linear_mask = moves * self._revolute[None, :, None]
        self._slide_mask = moves * ~self._revolute[None, :, None]
        self._nominal = self._bodies(blocks)
        self._payload = self._loaded = None
        self._posed: dict = {}
        self._regressor_data = None

    @property
    def all_revolute(self) -> bool:
        """Every joint revolute: the terms are 2 pi-periodic in every coordinate."""
        return bool(self._revolute.all())

    @staticmethod
    def _bodies(blocks: np.ndarray) -> tuple[np.ndarray, ...]:
        from ..simulation.compiled import serial

        return (blocks[:, serial._MASS], blocks[:, serial._FIRST:serial._FIRST + 3],
                blocks[:, serial._INERTIA:serial._INERTIA + 9].reshape(-1, 3, 3), blocks[:, serial._ARMATURE])

    def _unit_payload(self) -> tuple[np.ndarray, ...]:
        """1 kg at the end-effector frame's origin, alone (no armature): the terms are linear in its mass."""
        if self._payload is None:
            from ..simulation.compiled import serial

            joint, point = serial.end_effector_point(self._arm)
            unit = serial.add_point_mass(np.zeros(self.n * serial.BLOCK + 3), joint, point, 1.0)
            self._payload = self._bodies(unit[:self.n * serial.BLOCK].reshape(self.n, serial.BLOCK))
        return self._payload

    def _kinematics(self, Q: Ball) -> tuple[Jet, Jet, Jet]:
        """World rotation (K, n, 3, 3), origin (K, n, 3) and joint axis (K, n, 3) of every joint frame, as jets."""
        n, K = self.n, Q.shape[0]
        rotations, origins, axes = [], [], []
        for i in range(n):
            qi = Jet.variable(Q[:, i], i, n)
            Rf, pf, axis = self._R[i], self._p[i], self._axis[i]
            parent = self._parent[i]
            if self._revolute[i]:
                skew = np.cross(axis, np.eye(3)).T          # skew @ v = axis x v
                s, v = jet_sin(qi).map(_trailing(2)), (1.0 - jet_cos(qi)).map(_trailing(2))
                turn = s.map(_times(skew)) + v.map(_times(skew @ skew)) + np.eye(3)
                local = turn.map(lambda b, Rf=Rf: left(Rf, b))
                if parent < 0:
                    p = Jet.constant(Ball(np.broadcast_to(pf, (K, 3))), n)
                else:
                    p = origins[parent] + rotations[parent].map(lambda b, pf=pf: right(b, pf))
            else:
                local = Jet.constant(Ball(np.broadcast_to(Rf, (K, 3, 3))), n)
                shift = qi.map(_trailing(1)).map(_times(Rf @ axis)) + pf
                p = shift if parent < 0 else origins[parent] + bilinear(matvec, rotations[parent], shift)
            R = local if parent < 0 else bilinear(matmul, rotations[parent], local)
            rotations.append(R)
            origins.append(p)
            axes.append(R.map(lambda b, axis=axis: right(b, axis)))
        return _stack(rotations, 1), _stack(origins, 1), _stack(axes, 1)

    def _pose(self, Q: Ball) -> tuple[Jet, Jet, Jet]:
        """:meth:`_kinematics` of ``Q``, kept for the last :data:`POSED` chunks (the same cells, posed once)."""
        key = (Q.c.tobytes(), Q.r.tobytes(), Q.shape)
        if key not in self._posed:
            if len(self._posed) >= POSED:
                self._posed.pop(next(iter(self._posed)))
            self._posed[key] = self._kinematics(Q)
        return self._posed[key]

    def _columns(self, kinematics) -> tuple[Jet, Jet]:
        """Every body's Jacobian columns on the posed chain, linear ``a`` and angular ``b``: (K, i, j, 3) jets."""
        _, P, Z = kinematics
        Zj = Z[:, None]                                                       # (K, 1, j, 3)
        a = (bilinear(cross, Zj, P[:, :, None] - P[:, None, :]).map(_times(self._linear_mask))
             + Zj.map(_times(self._slide_mask)))                               # (K, i, j, 3) linear columns
        b = Zj.map(_times(self._linear_mask))                                 # angular columns
        return a, b

    def _energy(self, kinematics, bodies) -> tuple[Jet, Jet]:
        """``M`` (K, n, n) and the potential ``V`` (K,) of ``bodies`` on the posed chain, as jets."""
        R, P, _ = kinematics
        m, first, inertia, armature = bodies
        a, b = self._columns(kinematics)
        h = R.map(lambda x: Ball((x.c * first[:, None, :]).sum(-1), (x.r * np.abs(first)[:, None, :]).sum(-1)))
        RI = R.map(lambda x: Ball(x.c @ inertia, x.r @ np.abs(inertia)))      # R_i I_i
        Iw = bilinear(lambda x, y: matmul(x, y.mT), RI, R)                    # R_i I_i R_i^T
        coupling = bilinear(_dot, a, bilinear(cross, b, h[:, :, None]))
        M = (bilinear(_dot, a.map(_times(m[:, None, None])), a) + coupling + coupling.map(lambda x: x.mT)
             + bilinear(_dot, b, bilinear(lambda x, y: matmul(y, x.mT), Iw, b)) + np.diag(armature))
        g = self._gravity
        weight = -np.outer(m, g)
        V = (P.map(lambda x: Ball((x.c * weight).sum((-2, -1)), (x.r * np.abs(weight)).sum((-2, -1))))
             + h.map(lambda x: Ball((x.c * -g).sum((-2, -1)), (x.r * np.abs(g)).sum((-2, -1)))))
        return M, V

    def _centres(self, q: np.ndarray, payload: bool) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Exact ``M`` (K, n, n), ``dM/dq`` (n, K, n, n) and ``N`` (K, n) at the points ``q`` (K, n), by Pinocchio:
        ``Gamma_i = C(q, e_i)`` (``Gamma_kij``, the Christoffel symbols) and ``dM_kj/dq_i = Gamma_kij + Gamma_jik``;
        with ``payload``, then the same for 1 kg at the end effector alone (the loaded arm's minus the arm's)."""
        if payload and self._loaded is None:
            self._loaded = self._arm.with_payload(1.0)
        arms = [self._arm] + ([self._loaded] if payload else [])
        n, K = self.n, len(q)
        out = []
        eye = np.eye(n)
        for arm in arms:
            M, N = np.empty((K, n, n)), np.empty((K, n))
            gamma = np.empty((K, n, n, n))                       # [cell, i, k, j] = Gamma_kij
            for c in range(K):
                point = np.ascontiguousarray(q[c])
                M[c], N[c] = arm.mass_matrix(point), arm.gravity(point)
                for i in range(n):
                    gamma[c, i] = arm.coriolis(point, eye[i])
            dM = gamma + np.swapaxes(gamma, -1, -2)              # [cell, i, k, j]: Gamma_kij + Gamma_jik
            out.append((M, np.moveaxis(dM, 1, 0), N))
        if payload:
            out[1] = tuple(x - y for x, y in zip(out[1], out[0]))
        return out

    def terms(self, Q: Ball, QD: Ball, payload: bool = False) -> list[tuple[Ball, Ball, Ball]]:
        """``[(M, C, N)]`` over the cells' balls ``Q``, ``QD`` (shape (K, n)) for the arm's own bodies and, with
        ``payload``, then for 1 kg at its end-effector frame alone (the loaded arm's terms add it times the
        payload's mass).

        Each of ``M``, ``dM/dq`` and ``N`` is the intersection of its direct enclosure (the jet's value over the
        ball) and its Taylor forms about the centre ``q_c`` (exact there, :meth:`_centres`):
        ``M in M(q_c) + sum_l dM_l(q_c) d_l + 1/2 sum_lm [d2M_lm](Q) d_l d_m``, ``M in M(q_c) + sum_l [dM_l](Q) d_l``,
        ``dM_l in dM_l(q_c) + sum_m [d2M_lm](Q) d_m`` and ``N_l in N_l(q_c) + sum_m [d2V_lm](Q) d_m``.
        """
        sets = [self._nominal] + ([self._unit_payload()] if payload else [])
        parts = [[] for _ in sets]
        for start in range(0, Q.shape[0], CHUNK):
            rows = slice(start, start + CHUNK)
            q, qd = Q[rows], QD[rows]
            over = self._pose(q)
            centres = self._centres(q.c, payload)
            for k, bodies in enumerate(sets):
                Mb, Vb = self._energy(over, bodies)
                parts[k].append(self._enclosed(Mb, Vb, centres[k], q.r.T, qd))
        return [tuple(Ball(np.concatenate([p[i].c for p in part]), np.concatenate([p[i].r for p in part]))
                      for i in range(3)) for part in parts]

    def _enclosed(self, Mb: Jet, Vb: Jet, centre, r: np.ndarray, qd: Ball) -> tuple[Ball, Ball, Ball]:
        """``M``, ``C``, ``N`` over K cells of radii ``r`` (n, K) and rates ``qd`` (K, n): the intersection of the
        jets' direct enclosures (``Mb`` of M (K, n, n), ``Vb`` of V (K,)) and their Taylor forms about the exact
        values at the centres, ``centre = (M (K, n, n), dM/dq (n, K, n, n), N (K, n))`` (:meth:`terms`)."""
        Mc, dMc, Nc = centre
        step = Ball(np.zeros_like(r), r)                         # q - q_c, (n, K)
        square = Ball(0.5 * np.eye(self.n)[..., None] * r[:, None] * r[None, :],   # d_l d_m: d_l^2 in [0, r_l^2]
                      np.where(np.eye(self.n, dtype=bool)[..., None], 0.5, 1.0) * r[:, None] * r[None, :])
        first = Ball(np.zeros_like(Mc), (np.abs(dMc) * r[..., None, None]).sum(0))
        taylor = Mc + first + (Mb.h * square[..., None, None]).sum((0, 1)) * 0.5
        M = intersect(intersect(Mb.v, Mc + (Mb.g * step[..., None, None]).sum(0)), taylor)
        dM = intersect(Mb.g, dMc + (Mb.h * step[None, :, :, None, None]).sum(1))
        N = intersect(Vb.g, Nc.T + (Vb.h * step[None]).sum(1)).moveaxis(0, -1)
        return M, christoffel_coriolis(dM.moveaxis(0, 1), qd), N

    def _unit_energy(self, kinematics, columns, joint: int) -> tuple[Jet, Jet]:
        """``M`` (K, 10, n, n) and ``V`` (K, 10) of the ten unit bodies of ``joint`` (a unit mass, first moment
        ``h_x, h_y, h_z``, inertia ``I_xx .. I_zz``; no armature) on the posed chain, as jets: each term of
        :meth:`_energy`'s sums for that body alone, in the body's axes (``alpha = R_i^T a``, ``beta = R_i^T b``):
        ``m alpha_j . alpha_k``, ``a_j . (b_k x R_i h) = h . (alpha_j x beta_k)`` (and its transpose) and
        ``b_j^T R_i I R_i^T b_k = beta_j^T I beta_k``; ``V = -g . (m p_i + R_i h)``."""
        R, P, _ = kinematics
        Ri, g = R[:, joint], self._gravity
        alpha, beta = (bilinear(matmul, c[:, joint], Ri) for c in columns)   # (K, j, 3): R_i^T a_j, R_i^T b_j

        def outer(x: Jet, y: Jet) -> Jet:            # [j, k] = x_j y_k
            return bilinear(lambda u, v: u[..., :, None] * v[..., None, :], x, y)

        A, B = ([x[..., e] for e in range(3)] for x in (alpha, beta))
        mass = outer(A[0], A[0]) + outer(A[1], A[1]) + outer(A[2], A[2])
        moments = [outer(A[(e + 1) % 3], B[(e + 2) % 3]) - outer(A[(e + 2) % 3], B[(e + 1) % 3]) for e in range(3)]
        inertias = []
        for a, b in ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)):
            pair = outer(B[a], B[b])
            inertias.append(pair if a == b else pair + pair.map(lambda x: x.mT))
        units = [mass] + [x + x.map(lambda y: y.mT) for x in moments] + inertias
        M = _stack(units, 1)
        rows = Ri.map(lambda x: x.mT)                                         # (K, e, 3): R_i e_e
        V = _concat([P[:, joint].map(lambda x: linear("a,...a->...", -g, x)).map(lambda x: x[..., None]),
                     rows.map(lambda x: linear("a,...ea->...e", -g, x)),
                     Jet.constant(Ball(np.zeros((R.v.shape[0], 6))), self.n)], 1)
        return M, V

    def _unit_centres(self, q: np.ndarray, joints: tuple[int, ...]) -> tuple[np.ndarray, ...]:
        """Exact ``M`` (K, B, n, n), ``dM/dq`` (n, K, B, n, n) and ``N`` (K, B, n) of the unit bodies of
        ``joints`` at the points ``q`` (K, n), by Pinocchio's joint torque regressor ``Y(q, v, a)``
        (``Y pi = M a + C(q, v) v + g``, one column per standard parameter): ``N = Y(q, 0, 0)``,
        ``M e_k = Y(q, 0, e_k) - N`` and, the Christoffel form being symmetric bilinear,
        ``Gamma_kij = C(q, e_i) e_j = [h(e_i + e_j) - h(e_i - e_j)] / 4`` with ``h(v) = Y(q, v, 0) - N``
        (``h(e_i)`` for ``i = j``), ``dM_kj/dq_i = Gamma_kij + Gamma_jik``."""
        from ..models.robots import pinocchio_module

        pin = pinocchio_module()
        model = self._arm.model
        if self._regressor_data is None:
            self._regressor_data = model.createData()
        data, n, K = self._regressor_data, self.n, len(q)
        columns = np.concatenate([np.arange(10 * j, 10 * j + 10) for j in joints])
        eye, zero = np.eye(n), np.zeros(n)

        def Y(point, v, a):
            return np.array(pin.computeJointTorqueRegressor(model, data, point, v, a)).reshape(n, -1)[:, columns]

        M, N = np.empty((K, len(columns), n, n)), np.empty((K, len(columns), n))
        gamma = np.empty((K, n, len(columns), n, n))             # [cell, i, b, k, j] = Gamma_kij of unit b
        for c in range(K):
            point = np.ascontiguousarray(q[c], dtype=float)
            g = Y(point, zero, zero)
            N[c] = g.T
            for k in range(n):
                M[c, :, :, k] = (Y(point, zero, eye[k]) - g).T
            for i in range(n):
                gamma[c, i, :, :, i] = (Y(point, eye[i], zero) - g).T
                for j in range(i + 1, n):
                    both = 0.25 * (Y(point, eye[i] + eye[j], zero) - Y(point, eye[i] - eye[j], zero)).T
                    gamma[c, i, :, :, j] = gamma[c, j, :, :, i] = both
        dM = gamma + np.swapaxes(gamma, -1, -2)                 # [cell, i, b, k, j]: Gamma_kij + Gamma_jik
        return M, np.moveaxis(dM, 1, 0), N

    def basis_terms(self, Q: Ball, QD: Ball, joints) -> tuple[Ball, Ball, Ball]:
        """``M``, ``C``, ``N`` of unit bodies over the cells' balls ``Q``, ``QD`` (shape (K, n)): shapes
        (B, K, n, n), (B, K, n, n), (B, K, n), ``B = 10 len(joints)``.

        Entry ``10 i + k`` is the terms of joint ``joints[i]``'s body with standard parameter ``k``
        (:data:`~robustarm.models.inertial.STANDARD`: unit mass, unit ``h_x`` .. unit ``I_zz``) 1 and the rest
        0, no armature, every other body absent: the terms are linear in the bodies, so an arm whose joint
        ``joints[i]`` has parameters ``pi_i`` has ``sum_ik pi_ik basis_ik`` for those joints' share. Enclosed as
        :meth:`terms` encloses the arm's (the intersection of the direct jets and their Taylor forms about the
        cells' centres), the exact values there from Pinocchio's joint torque regressor (:meth:`_unit_centres`).
        """
        joints = tuple(int(j) for j in joints)
        if any(not 0 <= j < self.n for j in joints) or len(set(joints)) != len(joints):
            raise InputError(f"joints: expected distinct joint indices in [0, {self.n}), got {list(joints)}")
        parts = []
        for start in range(0, Q.shape[0], CHUNK):
            rows = slice(start, start + CHUNK)
            q, qd = Q[rows], QD[rows]
            K = q.shape[0]
            over = self._pose(q)
            columns = self._columns(over)
            Mc, dMc, Nc = self._unit_centres(q.c, joints)
            r, rates = np.repeat(q.r.T, 10, axis=1), qd[np.repeat(np.arange(K), 10)]
            chunk = []
            for i, j in enumerate(joints):
                Mb, Vb = (_merged(x, rank) for x, rank in zip(self._unit_energy(over, columns, j), (4, 2)))
                units = slice(10 * i, 10 * i + 10)
                centre = (Mc[:, units].reshape(-1, self.n, self.n),
                          dMc[:, :, units].reshape(self.n, -1, self.n, self.n), Nc[:, units].reshape(-1, self.n))
                terms = self._enclosed(Mb, Vb, centre, r, rates)
                chunk.append([x.reshape((K, 10) + x.shape[1:]) for x in terms])
            parts.append([Ball(np.concatenate([c[i].c for c in chunk], 1), np.concatenate([c[i].r for c in chunk], 1))
                          for i in range(3)])
        return tuple(Ball(np.concatenate([p[i].c for p in parts]), np.concatenate([p[i].r for p in parts])).moveaxis(1, 0)
                     for i in range(3))


# --- the terms with their first derivatives, for the centred form ------------------------------------


class TermJets:
    """An arm's terms and their first derivatives over cells (balls), and the terms at the cells' centres.

    ``M`` (K, n, n), ``Mq`` (K, l, n, n) = dM/dq_l; ``C`` (K, n, n) over the cell's rates, ``Cq`` (K, l, n, n)
    = dC/dq_l, ``Cqd`` (K, i, n, n) = dC/dqdot_i; ``N`` (K, n), ``Nq`` (K, l, n) = dN/dq_l. ``Mc``, ``Cc``
    (K, n, n) and ``Nc`` (K, n) are the terms at the centres ``(Q.c, QD.c)`` (exact but for rounding).
    Every field is linear in the bodies' parameters, so terms of two body sets add.
    """

    __slots__ = ("M", "Mq", "C", "Cq", "Cqd", "N", "Nq", "Mc", "Cc", "Nc")

    def __init__(self, M, Mq, C, Cq, Cqd, N, Nq, Mc, Cc, Nc):
        self.M, self.Mq, self.C, self.Cq, self.Cqd, self.N, self.Nq = M, Mq, C, Cq, Cqd, N, Nq
        self.Mc, self.Cc, self.Nc = Mc, Cc, Nc

    def scaled(self, theta: Ball) -> "TermJets":
        """These terms times a scalar per cell ``theta`` (a ball of shape (K,)): the balls enclose every
        product, the centres are at ``theta.c``."""
        out = []
        for name in self.__slots__:
            x = getattr(self, name)
            k = (x.c if isinstance(x, Ball) else x).ndim - 1
            t = Ball(theta.c.reshape((-1,) + (1,) * k), theta.r.reshape((-1,) + (1,) * k))
            out.append(t * x if isinstance(x, Ball) else x * t.c)
        return TermJets(*out)

    def __add__(self, other: "TermJets") -> "TermJets":
        return TermJets(*(getattr(self, k) + getattr(other, k) for k in self.__slots__))


def christoffel_symbols(dm: Ball) -> Ball:
    """``Gamma[..., k, i, j] = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)`` from ``dm[..., l, i, j]`` = dM_ij/dq_l:
    ``C_kj = sum_i Gamma_kij qdot_i``."""
    t1 = Ball(np.swapaxes(dm.c, -3, -2), np.swapaxes(dm.r, -3, -2))
    t2 = Ball(np.moveaxis(dm.c, -3, -1), np.moveaxis(dm.r, -3, -1))
    return Ball(0.5 * (t1.c + t2.c - dm.c), 0.5 * (t1.r + t2.r + dm.r))


def armature_matrix(arm) -> np.ndarray:
    """A planar or seed arm's rotor inertias on ``M``'s diagonal (kg m^2; zeros without): their closed-form terms
    are the links' alone."""
    return np.diag(arm.armature) if arm.armature else np.zeros((arm.n_joints, arm.n_joints))


def _christoffel_jets(M, dM, d2M, N, dN, QD: Ball, Mc, dMc, Nc, qd_c) -> TermJets:
    """:class:`TermJets` from ``M``, ``dM`` (K, l, i, j), ``d2M`` (K, l, m, i, j), ``N``, ``dN`` (K, l, i) over a
    cell and ``Mc``, ``dMc`` (K, l, i, j), ``Nc`` at its centre (rates ``qd_c``): ``C`` the Christoffel matrix."""
    gamma = christoffel_symbols(dM)                                            # (K, k, i, j)
    C = product("...kij,...i->...kj", gamma, QD)
    gq = christoffel_symbols(d2M.moveaxis(1, -3))                              # (K, m, k, i, j) for dq_m
    Cq = product("...mkij,...i->...mkj", gq, QD)
    Cqd = gamma.moveaxis(-2, -3)                                               # (K, i, k, j)
    g_c = christoffel_symbols(Ball(dMc)).c
    Cc = np.einsum("...kij,...i->...kj", g_c, qd_c)
    return TermJets(M, dM, C, Cq, Cqd, N, dN, Mc, Cc, Nc)


def _planar_raw(arm: PlanarArm, Q: Ball, masses: Ball, armature: bool):
    """``M``, ``dM`` (K, l, i, j), ``d2M`` (K, l, m, i, j), ``N``, ``dN`` (K, l, i) of a planar arm, enclosed."""
    n = arm.n_joints
    lengths = np.asarray(arm.lengths)
    lower = np.tril(np.ones((n, n)))
    idx = np.arange(n)
    mu = linear("ak,...k->...a", lower.T, masses)
    pick = (np.maximum.outer(idx, idx)[..., None] == idx).astype(float)
    scale = linear("abk,...k->...ab", pick * np.outer(lengths, lengths)[..., None], mu)
    diff_map = (lower[:, None, :] - lower[None, :, :])                       # (a, b, l)
    diff = linear("abk,...k->...ab", diff_map, Q)
    w_cos, w_sin = scale * cos(diff), scale * sin(diff)

    def sandwich(W: Ball) -> Ball:   # lower^T W lower over the last two axes
        return linear("bj,...ib->...ij", lower, linear("ai,...ab->...ib", lower, W))

    g = np.moveaxis(diff_map, -1, 0)                                          # (l, a, b)
    M = sandwich(w_cos)
    if armature:
        M = M + armature_matrix(arm)
    dM = sandwich(Ball(w_sin.c[..., None, :, :], w_sin.r[..., None, :, :]) * (-g))
    gg = g[:, None] * g[None, :]                                               # (l, m, a, b)
    d2M = sandwich(Ball(w_cos.c[..., None, None, :, :], w_cos.r[..., None, None, :, :]) * (-gg))
    phi = linear("ak,...k->...a", lower, Q)
    weights = linear("a,...a->...a", lengths * arm.gravity_acceleration, mu)
    N = linear("ai,...a->...i", lower, weights * cos(phi))
    s = weights * sin(phi)                                                     # (K, a)
    dN = linear("ai,...al->...li", -lower, Ball(s.c[..., None], s.r[..., None]) * lower)
    return M, dM, d2M, N, dN


def planar_jets(arm: PlanarArm, Q: Ball, QD: Ball, masses: Ball, armature: bool = False) -> TermJets:
    """:class:`TermJets` of ``arm``'s geometry with tip masses ``masses`` (K, n) (linear in them); with
    ``armature``, the arm's rotor inertias on ``M``'s diagonal."""
    M, dM, d2M, N, dN = _planar_raw(arm, Q, masses, armature)
    Mc, dMc, _, Nc, _ = _planar_raw(arm, Ball(Q.c), Ball(masses.c), armature)
    return _christoffel_jets(M, dM, d2M, N, dN, QD, Mc.c, dMc.c, Nc.c, QD.c)


def seed_jets(arm: SeedTwoLinkArm, Q: Ball, QD: Ball) -> TermJets:
    """:class:`TermJets` of the dissertation's printed matrices (eq. 4.21), with their printed ``V0``."""
    def raw(Q, QD):
        c2, s2 = cos(Q[..., 1]), sin(Q[..., 1])
        c1, s1 = cos(Q[..., 0]), sin(Q[..., 0])
        c12, s12 = cos(Q[..., 0] + Q[..., 1]), sin(Q[..., 0] + Q[..., 1])
        zero = Ball(np.zeros_like(c2.c))
        one = np.ones_like(c2.c)

        def mat(rows):
            return Ball(np.stack([np.stack([x.c for x in row], -1) for row in rows], -2),
                        np.stack([np.stack([np.broadcast_to(x.r, one.shape) for x in row], -1) for row in rows], -2))

        def vec(items):
            return Ball(np.stack([x.c for x in items], -1), np.stack([np.broadcast_to(x.r, one.shape) for x in items], -1))

        M = mat([[22.0 * one + 20.0 * c2, 10.0 * one + 10.0 * c2],
                 [10.0 * one + 10.0 * c2, Ball(10.0 * one)]]) + armature_matrix(arm)
        dM2 = mat([[-20.0 * s2, -10.0 * s2], [-10.0 * s2, zero]])
        Mq = Ball(np.stack([np.zeros_like(dM2.c), dM2.c], -3), np.stack([np.zeros_like(dM2.r), dM2.r], -3))
        P = np.array([[2.0, 1.0], [1.0, 0.0]])
        v = -10.0 * (s2 * QD[..., 1])
        C = Ball(v.c[..., None, None] * P, v.r[..., None, None] * P)
        u = -10.0 * (c2 * QD[..., 1])
        dq2 = Ball(u.c[..., None, None] * P, u.r[..., None, None] * P)
        Cq = Ball(np.stack([np.zeros_like(dq2.c), dq2.c], -3), np.stack([np.zeros_like(dq2.r), dq2.r], -3))
        w = -10.0 * s2
        dr2 = Ball(w.c[..., None, None] * P, w.r[..., None, None] * P)
        Cqd = Ball(np.stack([np.zeros_like(dr2.c), dr2.c], -3), np.stack([np.zeros_like(dr2.r), dr2.r], -3))
        g = arm.gravity_acceleration
        N = vec([g * (12.0 * c1 + 10.0 * c12), g * (10.0 * c12)])
        n1 = vec([g * (-12.0 * s1 - 10.0 * s12), g * (-10.0 * s12)])
        n2 = vec([g * (-10.0 * s12), g * (-10.0 * s12)])
        Nq = Ball(np.stack([n1.c, n2.c], -2), np.stack([n1.r, n2.r], -2))
        return M, Mq, C, Cq, Cqd, N, Nq

    M, Mq, C, Cq, Cqd, N, Nq = raw(Q, QD)
    Mc, _, Cc, _, _, Nc, _ = raw(Ball(Q.c), Ball(QD.c))
    return TermJets(M, Mq, C, Cq, Cqd, N, Nq, Mc.c, Cc.c, Nc.c)

"""The centred form of ``sup ||M^-1 X||`` over a cell: an enclosure whose excess shrinks with the cell's square.

Over a cell (a box of variables ``v``: joint angles and rates, the reference's rates and accelerations,
the friction's smoothed signs, the physical parameters the terms are linear in), with ``M_c``, ``X_c`` the
terms at the cell's centre ``v_c`` and ``G_c = M_c^-1 X_c``,

    G(v) - G_c = M(v)^-1 (dX - dM G_c) = H(v) - M(v)^-1 dM H(v),   H(v) = M_c^-1 (dX(v) - dM(v) G_c),

with ``dX = X(v) - X_c``, ``dM = M(v) - M_c``: the identity ``M^-1 = M_c^-1 - M^-1 dM M_c^-1``. With
``kappa >= sup ||M_c^-1 dM||_2 < 1`` over the cell, ``||M^-1 dM|| = ||(I + M_c^-1 dM)^-1 M_c^-1 dM|| <=
kappa / (1 - kappa)`` (and ``M`` is regular on the whole cell), so

    sup ||G|| <= sup ||G_c + H||  +  kappa / (1 - kappa) sup ||H||.

``H`` involves no inverse over the cell, only the terms' derivatives: by the mean-value theorem in its
integral form ``H(v) = sum_d [dH/dv_d] delta_d`` with ``[dH/dv_d] = M_c^-1 ([dX/dv_d] - [dM/dv_d] G_c)``
enclosed in ball arithmetic (:mod:`.intervals`) over the cell, ``|delta_d| <= r_d``. Writing each ball as its
midpoint ``J_d`` plus an error within its radius ``R_d``,

    sup ||A + H|| <= max over the vertices s of [-1, 1]^D of ||A + sum_d s_d r_d J_d||  +  || sum_d r_d R_d ||

(:func:`centred_bound`: the norm is convex, so the affine part's largest norm over the box is at a vertex;
the last norm is of a non-negative matrix, monotone). ``kappa`` is the same bound of ``M_c^-1 dM``; ``sup ||H||``, which ``kappa`` multiplies, is bounded without
vertices (:func:`_norm_bound`). Where the
terms are linear in a variable (every physical parameter) its ``R_d`` is the other variables' doing alone, and
the only excess is the ``kappa`` term, itself of the cells' size squared: halving a cell quarters the excess,
where the direct enclosure of :func:`~robustarm.analysis.uncertainty._inverse_bound` (absolute values of
``M_c^-1``, which lose the cancellations of a mass matrix's entries) only halves it and fails outright on an
ill-conditioned arm whose heavy link's mass is uncertain.

With many variables the vertices of the :data:`VERTICES` largest ``r_d ||J_d||`` are enumerated and the
others bounded together by the smaller of ``sum_d r_d ||J_d||`` and ``|| sum_d r_d |J_d| ||`` (triangle and
monotone-norm bounds, both sound).
"""

from __future__ import annotations

import itertools

import numpy as np

from .intervals import Ball, matmul

__all__ = ["VERTICES", "centred_bound", "quotient_bound"]

VERTICES = 7
"""Variables whose vertices are enumerated exactly per cell (2^7 = 128 vertices); the rest by norm bounds."""

_SIGNS = {k: np.array(list(itertools.product((-1.0, 1.0), repeat=k))) for k in range(VERTICES + 1)}


def _norm(A: np.ndarray) -> np.ndarray:
    """2-norms of the trailing matrices (or vectors, trailing axis 1)."""
    if A.shape[-1] == 1:
        return np.linalg.norm(A[..., 0], axis=-1)
    return np.linalg.norm(A, 2, axis=(-2, -1))


def centred_bound(Gc: np.ndarray, J: np.ndarray, R: np.ndarray, radii: np.ndarray, vertices: int = VERTICES) -> np.ndarray:
    """``sup ||Gc + sum_d J_d delta_d + E||`` over ``|delta_d| <= radii_d``, ``|E| <= sum_d R_d radii_d``.

    ``Gc`` (K, a, b), ``J``, ``R`` (K, D, a, b), ``radii`` (K, D); a vector quantity has ``b = 1``. Returns (K,).
    """
    K, D = radii.shape
    bad = ~(np.isfinite(Gc).all(axis=(-2, -1)) & np.isfinite(J).all(axis=(1, 2, 3)) & np.isfinite(R).all(axis=(1, 2, 3))
            & np.isfinite(radii).all(axis=1))
    if bad.any():
        Gc, J, R, radii = (np.where(bad.reshape((-1,) + (1,) * (x.ndim - 1)), 0.0, x) for x in (Gc, J, R, radii))
    out = _finite_bound(Gc, J, R, radii, vertices)
    return np.where(bad, np.inf, out)


def _finite_bound(Gc: np.ndarray, J: np.ndarray, R: np.ndarray, radii: np.ndarray, vertices: int) -> np.ndarray:
    K, D = radii.shape
    A = J * radii[..., None, None]
    remainder = _norm((R * radii[..., None, None]).sum(1))
    if D == 0:
        return _norm(Gc) + remainder
    size = np.linalg.norm(A.reshape(K, D, -1), axis=-1)
    order = np.argsort(-size, axis=1, kind="stable")
    k = min(vertices, D)
    top = np.take_along_axis(A, order[:, :k, None, None], axis=1)
    shape = Gc.shape[1:]
    vertices = Gc[:, None] + np.matmul(_SIGNS[k], top.reshape(K, k, -1)).reshape((K, -1) + shape)
    best = _norm(vertices).max(axis=1)
    if D > k:
        rest = np.take_along_axis(A, order[:, k:, None, None], axis=1)
        tail = _linear_bound(rest)
        best = best + tail
    return best + remainder


def _norm_bound(J: np.ndarray, R: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """``sup ||sum_d (J_d + E_d) delta_d||`` by the triangle and monotone-norm bounds alone (no vertices): the
    ``kappa`` term's factor, itself of the cell's size, needs no more."""
    return _linear_bound(J * radii[..., None, None]) + _norm((R * radii[..., None, None]).sum(1))


def _linear_bound(A: np.ndarray) -> np.ndarray:
    """``sup ||sum_d s_d A_d||`` over ``|s_d| <= 1`` (``A`` (K, D, a, b)) without vertices: the smaller of the
    triangle bound ``sum_d ||A_d||`` and the monotone-norm bound ``|| sum_d |A_d| ||``, both sound."""
    return np.minimum(_norm(A).sum(axis=1), _norm(np.abs(A).sum(axis=1)))


def quotient_bound(inv_c: np.ndarray, Gc: np.ndarray, dX: list[Ball], dM: list[Ball | None], radii: np.ndarray,
                   kappa: np.ndarray, vertices: int = VERTICES) -> np.ndarray:
    """``sup ||M^-1 X||`` over each cell (module docstring), (K,): ``inf`` where ``kappa >= 1``.

    ``inv_c`` (K, n, n) = ``M_c^-1``; ``Gc`` (K, n, b) = ``M_c^-1 X_c``; per variable ``d``, ``dX[d]`` (K, n, b) and
    ``dM[d]`` (K, n, n; None where ``M`` does not depend on it) enclose its derivatives over the cell, ``radii``
    (K, D) its half-widths; ``kappa`` (K,) >= ``sup ||M_c^-1 (M - M_c)||``.
    """
    gc = Ball(Gc)
    parts = [x if m is None else x - matmul(m, gc) for x, m in zip(dX, dM)]
    absinv = np.abs(inv_c)
    J = np.stack([inv_c @ p.c for p in parts], 1)
    R = np.stack([absinv @ p.r for p in parts], 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(kappa < 1.0, kappa / (1.0 - kappa), np.inf)
        out = centred_bound(Gc, J, R, radii, vertices) + factor * _norm_bound(J, R, radii)
    return np.where(kappa < 1.0, out, np.inf)

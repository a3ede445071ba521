"""The LMIs of :mod:`robustarm.design.lmi_strip`: the normalised problem and the blocks that build them.

One builder serves cvxpy (``bmat = cp.bmat``) and the float64 re-check
(``np.block``), so the certificate re-evaluates exactly what was solved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .pole_clustering import error_dynamics

# ``spec`` arguments are :class:`~robustarm.design.lmi_strip.LmiStripSpec`s; the annotations name it as a string
# (postponed evaluation) so this module need not import the one that imports it.


def velocity_selector(n_joints: int) -> np.ndarray:
    """``C_e = [0, I]``: ``E`` acts on the velocity errors."""
    return np.hstack([np.zeros((n_joints, n_joints)), np.eye(n_joints)])


# --- The normalised problem -------------------------------------------------------------------

def frequency_scale(spec: LmiStripSpec) -> float:
    """``omega``: the power of 2 nearest ``sqrt(max(alpha1, alpha2/1000) alpha2)``, 1/s.

    The LMIs are solved for time ``omega t``, states ``[e; e'/omega]`` and inputs
    ``u/omega^2``, where ``A`` and ``B`` keep their form and every rate of the spec is
    divided by ``omega``; a spec with all rates times ``c`` then gives nearly the same
    numerical problem. The geometric mean (with ``alpha1`` floored, so that a tiny one
    does not drag ``omega`` down) certified the most designs on a grid of specs; a power
    of 2 makes the change of coordinates exact. Dissertation: ``sqrt(2 * 2000)`` -> 64.
    """
    low = max(spec.alpha1, 1e-3 * spec.alpha2)
    return float(2.0 ** round(math.log2(math.sqrt(low * spec.alpha2))))


@dataclass(frozen=True)
class _Data:
    """The normalised problem. With ``D = diag(I, omega I)``: ``x = D x~``, ``K~ = K D / omega^2``,
    ``X = D X~ D``, ``Y = omega^2 Y~ D``; region LMIs are ``omega (I (x) D) M~ (I (x) D)``, and
    ``||T_xw||_inf = ||C~ T~||_inf / omega`` with ``C~ = diag(I/omega, I)`` (``gamma~ = omega gamma``)."""

    omega: float
    A: np.ndarray
    B: np.ndarray
    Ce: np.ndarray
    C: np.ndarray
    scale: np.ndarray
    alpha1: float
    alpha2: float
    delta_e: float
    delta_f: float
    sector_angle: float | None
    sector_robust: bool

    @classmethod
    def of(cls, spec: LmiStripSpec) -> _Data:
        n, omega = spec.n_joints, frequency_scale(spec)
        A, B = error_dynamics(n)
        scale = np.concatenate([np.ones(n), np.full(n, omega)])
        return cls(omega, A, B, velocity_selector(n), np.diag(np.concatenate([np.full(n, 1 / omega), np.ones(n)])),
                   scale, spec.alpha1 / omega, spec.alpha2 / omega, spec.delta_e / omega, float(spec.delta_f),
                   spec.sector_angle, spec.sector_robust)

    @property
    def rate(self) -> float:
        """``2 alpha2~ + delta_e~``: the scale of ``A~_c`` (normalises margins and objectives)."""
        return 2.0 * self.alpha2 + self.delta_e

    def scaled_gain(self, K: np.ndarray) -> np.ndarray:
        return K * self.scale / self.omega**2

    def gain(self, K_scaled: np.ndarray) -> np.ndarray:
        return K_scaled / self.scale * self.omega**2

    def lyapunov(self, X_scaled: np.ndarray) -> np.ndarray:
        """``X = D X~ D``."""
        return X_scaled * np.outer(self.scale, self.scale)

    def uncertain(self, X, Y) -> list[tuple[str, object]]:
        """``(key, H)`` of each nonzero block: ``A_c X = A X + B Y + sum B Delta H``."""
        blocks = [("e", self.delta_e * (self.Ce @ X)), ("f", self.delta_f * Y)]
        return [(key, H) for key, H in blocks if getattr(self, f"delta_{key}") > 0]

    def regions(self) -> list[tuple[str, np.ndarray, np.ndarray, bool]]:
        """``(name, alpha_D, beta_D, robust)`` of each LMI region (Chilali and Gahinet 1996, eq. 2.2)."""
        regions = [("strip_right", np.array([[2.0 * self.alpha1]]), np.array([[1.0]]), True),
                   ("strip_left", np.array([[-2.0 * self.alpha2]]), np.array([[-1.0]]), True)]
        if self.sector_angle is not None:
            s, c = math.sin(self.sector_angle), math.cos(self.sector_angle)
            regions.append(("sector", np.zeros((2, 2)), np.array([[s, c], [-c, s]]), self.sector_robust))
        return regions


# --- LMIs: one builder for cvxpy (bmat = cp.bmat) and for the float64 re-check (np.block) ---------

def _robust(bmat, M0, blocks):
    """``[[M0 + sum l G G', H_1', ...], [H_1, -l_1 I, 0, ...], ...]`` for ``blocks = [(l, G, H)]``."""
    if not blocks:
        return M0
    M = M0 + sum(lam * (G @ G.T) for lam, G, _ in blocks)
    rows = [[M] + [H.T for _, _, H in blocks]]
    for i, (lam, _, H) in enumerate(blocks):
        rows.append([H] + [-lam * np.eye(H.shape[0]) if j == i else np.zeros((H.shape[0], Hj.shape[0]))
                           for j, (_, _, Hj) in enumerate(blocks)])
    return bmat(rows)


def _region_lmi(bmat, d: _Data, X, Y, lams: dict, name: str, alpha, beta, robust: bool):
    """Robust ``M_D(A_c, X) < 0`` (Chilali, Gahinet and Apkarian 1999, sec. IV, full blocks)."""
    Phi = d.A @ X + d.B @ Y
    m = alpha.shape[0]
    M0 = bmat([[alpha[i, j] * X + beta[i, j] * Phi + beta[j, i] * Phi.T for j in range(m)] for i in range(m)])
    if not robust:
        return M0
    G = np.kron(beta, d.B)
    blocks = []
    for key, H in d.uncertain(X, Y):
        zero = np.zeros(H.shape)
        Hm = bmat([[H if i == j else zero for j in range(m)] for i in range(m)])  # I_m (x) H
        blocks.append((lams[f"{name}_{key}"], G, Hm))
    return _robust(bmat, M0, blocks)


def _brl_lmi(bmat, d: _Data, X, Y, gamma, lams: dict, name: str):
    """Robust bounded-real LMI of ``(A_c, B, C, 0)`` in ``X = P^-1`` (Gahinet and Apkarian 1994, Lemma 7.3)."""
    N, n = d.B.shape
    Phi = d.A @ X + d.B @ Y
    CX = d.C @ X
    M0 = bmat([[Phi + Phi.T, d.B, CX.T],
               [d.B.T, -gamma * np.eye(n), np.zeros((n, N))],
               [CX, np.zeros((N, n)), -gamma * np.eye(N)]])
    G = np.vstack([d.B, np.zeros((n + N, n))])
    blocks = [(lams[f"{name}_{key}"], G, bmat([[H, np.zeros((H.shape[0], n + N))]]))
              for key, H in d.uncertain(X, Y)]
    return _robust(bmat, M0, blocks)


def _lmis(bmat, d: _Data, X, Y, gamma, lams: dict) -> dict:
    """Every synthesis LMI by name (regions first, then ``hinf`` when ``gamma`` is given)."""
    out = {name: _region_lmi(bmat, d, X, Y, lams, name, alpha, beta, robust)
           for name, alpha, beta, robust in d.regions()}
    if gamma is not None:
        out["hinf"] = _brl_lmi(bmat, d, X, Y, gamma, lams, "hinf")
    return out


# --- Solving helpers ------------------------------------------------------------------------

def _strict(cp, d: _Data, L, X, strictness):
    """``sym(L) <= -strictness * rate * tr(X)/2n * I``; :func:`_solve` sets ``strictness`` per solver."""
    scale = strictness * (d.rate / X.shape[0]) * cp.trace(X)
    return 0.5 * (L + L.T) << -scale * np.eye(L.shape[0])


def _multipliers(cp, names, d: _Data) -> dict:
    return {f"{name}_{key}": cp.Variable(name=f"{name}_{key}") for name in names
            for key, bound in (("e", d.delta_e), ("f", d.delta_f)) if bound > 0}

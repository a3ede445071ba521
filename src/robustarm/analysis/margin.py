"""The guaranteed margin of a pole-clustering design: how far beyond its bounds the guarantee provably holds.

For a gain ``K`` and a spec, the guarantee of eqs. (4.12)-(4.13) at scale ``k``
is: for every ``||E||_2 < k delta_e`` and ``||F||_2 < k delta_f`` the closed
loop ``A_c = A - B K + B [0 E] - B F K`` (eq. 4.14) has its poles in
``-alpha2 < Re s < -alpha1`` and ``||(sI - A_c)^-1 B||_inf <= delta``. The
margin is the largest such ``k``; :func:`guaranteed_margin` brackets it by a
certified lower bound and an upper bound that a found perturbation proves.

The lower bound: a structured (D-scaled) small-gain argument
------------------------------------------------------------
Write ``A_c = A0 + B [I I] diag(E, -F) C_z`` with ``A0 = A - B K`` and
``C_z = [[0 I]; K]`` (``E`` acts on the velocity error, ``F`` on the nominal
input ``K x``), and ``diag(E, -F) = k W Dt`` with ``W = diag(delta_e I, delta_f I)``
and ``Dt = diag(E / (k delta_e), -F / (k delta_f))``, ``||Dt||_2 < 1``. Any
``D = diag(d1 I, d2 I)``, ``d1, d2 > 0``, commutes with ``W`` and ``Dt``.

* **A strip edge.** With ``As = A0 + alpha1 I`` (right edge) or
  ``As = -(A0 + alpha2 I)`` (left edge, the sign of the perturbation is
  immaterial to its norm), the edge holds iff ``As + (+-) B [I I] k W Dt C_z``
  is Hurwitz. If it had an eigenvalue ``lambda`` with ``Re lambda >= 0`` and
  eigenvector ``x``, then ``z = C_z x != 0`` (``As`` itself is Hurwitz) and
  ``y = D z`` satisfies ``y = k M(lambda) Dt y`` with
  ``M = D C_z (sI - As)^-1 B [I I] W D^-1``, so ``1 <= k ||M(lambda)|| ||Dt|| <
  k ||M||_inf`` (maximum modulus in the closed right half-plane). Hence the
  edge holds for every ``k <= 1 / ||M||_inf``, for any ``d = d1 / d2``; the
  ``d`` minimising ``||M||_inf`` is searched (any ``d`` is sound).
* **The H-inf bound.** With ``zeta = k D W C_z x`` and ``eta = Dt zeta``, the
  loop is ``[zeta; x / delta] = N [eta; w]``,
  ``N = [k D W C_z; I / delta] (sI - A0)^-1 B [[I I] D^-1, I]``. If
  ``||N||_inf <= 1`` then for ``||Dt|| < 1``: ``I - N11 Dt`` is invertible in
  the closed right half-plane (so ``A_c`` is Hurwitz, by the argument above),
  and at every frequency ``|zeta|^2 + |x/delta|^2 <= |eta|^2 + |w|^2 <=
  |zeta|^2 + |w|^2``, so ``||T_xw||_inf <= delta`` (the LFT of a contraction
  with a strict contraction is a contraction). ``||N||_inf`` grows with ``k``;
  the largest ``k`` with ``||N||_inf <= 1`` is found by bisection for a ``D``
  chosen by Nelder-Mead over ``(log d1, log d2)`` (again any ``D`` is sound).

The lower bound is the smallest of the three. It holds for *complex* ``E``
and ``F`` as well, so it is conservative for the real ones; it is sound up to
floating point: every H-inf norm it uses is the Hamiltonian bisection of
:func:`robustarm.lti.hinf.hinf_norm` (relative tolerance 1e-9) or the peak of
a dense frequency sweep, whichever is larger, times ``1 + NORM_INFLATION``.

The upper bound: a perturbation that breaks the guarantee
---------------------------------------------------------
At ``k > 1 / delta_f`` the perturbation ``F = -I``, ``E = 0`` is admissible
and leaves ``A_c = A``, whose poles are all at 0, outside the strip: the
margin never exceeds ``1 / delta_f``. Between the lower bound and that cap a
bisection runs :func:`robustarm.analysis.perturbations.adversarial_search` for
the three objectives at the scaled bounds, and tries the four scalar corners
``E = +-(1 - 1e-9) k delta_e I``, ``F = +-(1 - 1e-9) k delta_f I``; a perturbation found to break the
strip or the H-inf bound (by more than the norm's tolerance) proves the margin
is at most ``max(||E|| / delta_e, ||F|| / delta_f)``, the smallest scale that
admits it, and becomes the bracket's new top. A search that finds nothing is
evidence, not proof: the upper bound is only as tight as the search. Seeded,
so reproducible.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..errors import InputTypeError
from ..design.pole_clustering import PoleClusteringDesign, PoleClusteringSpec, error_dynamics
from ..lti.hinf import hinf_norm
from ..lti.spectrum import eigvals
from .perturbations import ON_BOUND, _finite, _gain, _spec, adversarial_search, closed_loop_matrix

NORM_INFLATION = 1e-6
"""Relative inflation of every H-inf norm the lower bound uses (the norm's own tolerance is 1e-9)."""

CONDITIONS = ("right edge", "left edge", "hinf")
"""The conditions of the guarantee, each with its own certified scale."""

_SWEEP = 400  # frequencies of the cross-checking sweep, log-spaced around the poles
_BISECTION = 40  # halvings of the k interval in the lower bound (relative precision ~1e-12)


@dataclass(frozen=True)
class MarginPoint:
    """What the adversarial search found at one scale ``k`` of the bounds.

    Attributes
    ----------
    k : float
        The scale: ``||E|| < k delta_e``, ``||F|| < k delta_f``.
    max_real_part, min_real_part : float
        The rightmost / leftmost pole real part found, rad/s.
    hinf_norm : float
        The largest ``||T_xw||_inf`` found (``inf``: an unstable loop).
    broken : bool
        Whether a perturbation breaking the strip or the H-inf bound was found.
    """

    k: float
    max_real_part: float
    min_real_part: float
    hinf_norm: float
    broken: bool

    def as_dict(self) -> dict:
        return {"k": self.k, "max_real_part": _finite(self.max_real_part),
                "min_real_part": _finite(self.min_real_part), "hinf_norm": _finite(self.hinf_norm),
                "broken": self.broken}


@dataclass(frozen=True)
class GuaranteedMargin:
    """Bounds on the largest scale ``k`` of ``(delta_e, delta_f)`` under which the guarantee holds.

    Attributes
    ----------
    lower : float
        Certified: for every ``||E|| < lower delta_e``, ``||F|| < lower delta_f`` the
        poles are in the strip and ``||T_xw||_inf <= delta`` (0 if the nominal loop fails).
    upper : float
        ``max(||E||/delta_e, ||F||/delta_f)`` of ``(worst_E, worst_F)``, which breaks the
        guarantee: for any ``k > upper`` the guarantee fails. At most ``1 / delta_f``.
    worst_E, worst_F : ndarray, (n, n)
        The breaking perturbation (1/s, dimensionless).
    broken_condition : str
        What it breaks: ``"right edge"``, ``"left edge"`` or ``"hinf"``.
    lower_conditions : dict of str to float
        The certified scale of each of :data:`CONDITIONS`; ``lower`` is their minimum.
    points : tuple of MarginPoint
        The scales searched, ascending (nominal ``k = 0`` first).
    delta_e, delta_f, delta, alpha1, alpha2 : float
        The spec.
    seed : int
        Seed of the searches.
    method : str
        How the two bounds were obtained.
    """

    lower: float
    upper: float
    worst_E: np.ndarray
    worst_F: np.ndarray
    broken_condition: str
    lower_conditions: dict
    points: tuple[MarginPoint, ...]
    delta_e: float
    delta_f: float
    delta: float
    alpha1: float
    alpha2: float
    seed: int
    method: str

    def as_dict(self) -> dict:
        return {"lower": self.lower, "upper": self.upper, "worst_E": self.worst_E.tolist(),
                "worst_F": self.worst_F.tolist(), "broken_condition": self.broken_condition,
                "lower_conditions": dict(self.lower_conditions), "points": [p.as_dict() for p in self.points],
                "seed": self.seed, "method": self.method}


# --- the certified lower bound ---------------------------------------------------------


def _sweep_peak(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """Largest singular value of ``C (j w I - A)^-1 B`` over 0 and a log grid spanning the poles."""
    size = abs(np.linalg.eigvals(A))
    low, high = max(float(size.min()), 1e-6), max(float(size.max()), 1e-6)
    w = np.concatenate([[0.0], np.logspace(np.log10(low) - 3, np.log10(high) + 3, _SWEEP)])
    resolvent = np.linalg.solve(1j * w[:, None, None] * np.eye(len(A)) - A, np.broadcast_to(B, (len(w),) + B.shape))
    return float(np.max(np.linalg.svd(C @ resolvent, compute_uv=False)))


def certified_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """An upper bound on ``||C (sI - A)^-1 B||_inf`` for a Hurwitz ``A`` (``inf`` otherwise).

    The larger of :func:`robustarm.lti.hinf.hinf_norm` and a dense frequency
    sweep's peak, times ``1 + NORM_INFLATION``: the sweep guards against a
    failed Hamiltonian test, the inflation against its bisection tolerance.
    """
    norm = hinf_norm(A, B, C)
    if not np.isfinite(norm):
        return float("inf")
    return max(norm, _sweep_peak(A, B, C)) * (1.0 + NORM_INFLATION)


def _loop_parts(K: np.ndarray, spec: PoleClusteringSpec) -> tuple[np.ndarray, ...]:
    n = spec.n_joints
    A, B = error_dynamics(n)
    Cz = np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]), K])
    return A - B @ K, B, Cz


def _edge_norm(shifted: np.ndarray, B: np.ndarray, Cz: np.ndarray, spec: PoleClusteringSpec, log_d: float) -> float:
    """``||D C_z (sI - shifted)^-1 B [I I] W D^-1||_inf`` with ``D = diag(d I, I)``."""
    n, d = spec.n_joints, float(np.exp(log_d))
    C = np.vstack([d * Cz[:n], Cz[n:]])
    return certified_norm(shifted, B @ np.hstack([(spec.delta_e / d) * np.eye(n), spec.delta_f * np.eye(n)]), C)


def _edge_scale(shifted: np.ndarray, B: np.ndarray, Cz: np.ndarray, spec: PoleClusteringSpec) -> float:
    """Certified scale of one strip edge: ``1 / min_d ||M||_inf`` (0 if the nominal loop breaks the edge)."""
    if np.max(eigvals(shifted).real) >= 0:
        return 0.0
    grid = np.linspace(-12.0, 12.0, 25)
    values = [_edge_norm(shifted, B, Cz, spec, x) for x in grid]
    i = int(np.argmin(values))
    best = values[i]
    if np.isfinite(best):
        import scipy.optimize   # here: only a margin's search needs it
        out = scipy.optimize.minimize_scalar(lambda x: _edge_norm(shifted, B, Cz, spec, x),
                                             bounds=(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]),
                                             method="bounded", options={"xatol": 1e-4})
        best = min(best, _edge_norm(shifted, B, Cz, spec, float(out.x)))  # re-evaluated: the value certified
    return 0.0 if not np.isfinite(best) or best <= 0 else 1.0 / best


def _hinf_norm_n(A0, B, Cz, spec: PoleClusteringSpec, k: float, log_d: np.ndarray) -> float:
    """``||N||_inf`` of the robust H-inf argument at scale ``k`` and ``D = diag(d1 I, d2 I)``."""
    n = spec.n_joints
    d = np.repeat(np.exp(np.clip(log_d, -30.0, 30.0)), n)
    W = np.repeat([spec.delta_e, spec.delta_f], n)
    C = np.vstack([k * (d * W)[:, None] * Cz, np.eye(2 * n) / spec.delta])
    inputs = np.hstack([np.hstack([np.eye(n), np.eye(n)]) / d[None, :], np.eye(n)])
    return certified_norm(A0, B @ inputs, C)


def _hinf_scale(A0, B, Cz, spec: PoleClusteringSpec, cap: float, start: float) -> float:
    """Largest ``k <= cap`` with ``||N||_inf <= 1`` for a searched ``D`` (0 if none, e.g. nominal ``> delta``)."""
    if certified_norm(A0, B, np.eye(len(A0))) > spec.delta:
        return 0.0  # the nominal loop already misses delta: no D helps (N22 alone exceeds 1)
    log_d, k_best, target = np.zeros(2), 0.0, max(start, 1e-3 * cap)
    for _ in range(2):  # choose D at the target scale, then bisect k for that D; twice
        import scipy.optimize   # here: only a margin's search needs it
        out = scipy.optimize.minimize(lambda x: _hinf_norm_n(A0, B, Cz, spec, target, x), log_d,
                                      method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-6, "maxfev": 150})
        log_d = out.x if out.fun <= _hinf_norm_n(A0, B, Cz, spec, target, log_d) else log_d
        if _hinf_norm_n(A0, B, Cz, spec, 0.0, log_d) > 1.0:
            continue
        lo, hi = 0.0, cap
        if _hinf_norm_n(A0, B, Cz, spec, hi, log_d) <= 1.0:
            lo = hi
        else:
            for _ in range(_BISECTION):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _hinf_norm_n(A0, B, Cz, spec, mid, log_d) <= 1.0 else (lo, mid)
                if hi - lo <= 1e-9 * hi:
                    break
        k_best, target = max(k_best, lo), max(lo, 1e-3 * cap)
    return k_best


def lower_bounds(K, spec: PoleClusteringSpec) -> dict[str, float]:
    """Certified scale of each of :data:`CONDITIONS` for the gain ``K``; the margin's lower bound is the least.

    See the module docstring for the argument. Scales are capped at ``1 / delta_f``
    (the margin never exceeds it).
    """
    spec = _spec(spec)
    K = _gain(K, spec)
    A0, B, Cz = _loop_parts(K, spec)
    eye = np.eye(len(A0))
    cap = 1.0 / spec.delta_f
    right = min(_edge_scale(A0 + spec.alpha1 * eye, B, Cz, spec), cap)
    left = min(_edge_scale(-(A0 + spec.alpha2 * eye), B, Cz, spec), cap)
    inside = right > 0 and left > 0
    hinf = _hinf_scale(A0, B, Cz, spec, cap, min(right, left)) if inside else 0.0
    return {"right edge": right, "left edge": left, "hinf": hinf}


# --- the upper bound from adversarial search --------------------------------------------


def breaks(K, spec: PoleClusteringSpec, E: np.ndarray, F: np.ndarray) -> str | None:
    """The condition of the guarantee ``(E, F)`` breaks for ``K`` (eigenvalues and H-inf recomputed), or None.

    The H-inf bound counts as broken only above ``delta (1 + NORM_INFLATION)``,
    beyond the norm's tolerance.
    """
    Ac = closed_loop_matrix(K, E, F)
    real = eigvals(Ac).real
    if not np.all(real < -spec.alpha1):
        return "right edge"
    if not np.all(real > -spec.alpha2):
        return "left edge"
    if hinf_norm(Ac, error_dynamics(spec.n_joints)[1]) > spec.delta * (1.0 + NORM_INFLATION):
        return "hinf"
    return None


def _ratio(E: np.ndarray, F: np.ndarray, spec: PoleClusteringSpec) -> float:
    return max(float(np.linalg.norm(E, 2)) / spec.delta_e, float(np.linalg.norm(F, 2)) / spec.delta_f)


def _search_at(K, spec, k, seed, starts, evaluations, hinf_evaluations, warm):
    """The three adversarial searches at scale ``k``: a MarginPoint and the breaking (E, F, condition), if any."""
    scaled = dataclasses.replace(spec, delta_e=k * spec.delta_e, delta_f=k * spec.delta_f)
    found, values, eye = None, {}, np.eye(spec.n_joints)
    for sign_e, sign_f in ((1, -1), (-1, -1), (1, 1), (-1, 1)):  # the scalar corners E = +-k delta_e I, ...
        E, F = sign_e * ON_BOUND * scaled.delta_e * eye, sign_f * ON_BOUND * scaled.delta_f * eye
        condition = breaks(K, spec, E, F)
        if condition is not None and (found is None or _ratio(E, F, spec) < found[3]):
            found = (E, F, condition, _ratio(E, F, spec))
    for i, (objective, budget) in enumerate((("rightmost", evaluations), ("leftmost", evaluations),
                                             ("hinf", hinf_evaluations))):
        case = adversarial_search(K, scaled, objective=objective, starts=starts, seed=seed + i,
                                  max_evaluations=budget, initial=warm[:1])
        values[objective] = case.value
        condition = breaks(K, spec, case.E, case.F)
        if condition is not None and (found is None or _ratio(case.E, case.F, spec) < found[3]):
            found = (case.E, case.F, condition, _ratio(case.E, case.F, spec))
    point = MarginPoint(k=float(k), max_real_part=float(values["rightmost"]),
                        min_real_part=float(values["leftmost"]), hinf_norm=float(values["hinf"]),
                        broken=found is not None)
    return point, found


def _nominal_point(K, spec) -> MarginPoint:
    A0, B, _ = _loop_parts(K, spec)
    real = np.linalg.eigvals(A0).real
    zero = np.zeros((spec.n_joints, spec.n_joints))
    return MarginPoint(k=0.0, max_real_part=float(real.max()), min_real_part=float(real.min()),
                       hinf_norm=hinf_norm(A0, B), broken=breaks(K, spec, zero, zero) is not None)


def guaranteed_margin(design: PoleClusteringDesign, *, seed: int = 0, steps: int = 4, starts: int = 2,
                      max_evaluations: int = 600, hinf_evaluations: int = 120) -> GuaranteedMargin:
    """Bracket the largest ``k`` with the guarantee for all ``||E|| < k delta_e``, ``||F|| < k delta_f``.

    The lower bound is certified (structured small gain on the loops shifted to
    the strip edges, and a contractive-LFT bound for ``||T_xw||_inf``); the
    upper bound comes with a perturbation that breaks the guarantee, found by a
    bisection of the adversarial search between the lower bound and
    ``1 / delta_f`` (where ``F = -I`` breaks it). See the module docstring.

    Parameters
    ----------
    design : PoleClusteringDesign
        Its ``K`` and ``spec`` (``delta_e``, ``delta_f``, ``delta``, ``alpha1``, ``alpha2``).
    seed : int
        Seed of the searches, >= 0; search ``i`` at the ``j``-th scale searched uses ``seed + 3 j + i``.
    steps : int
        Bisection steps of the upper bound after the searches at ``k = 1`` (if below the
        lower bound) and at the lower bound, >= 0.
    starts : int
        Starting points of each adversarial search, >= 1.
    max_evaluations, hinf_evaluations : int
        Evaluations of each strip-edge search / of each H-inf search, >= ``starts``.

    Returns
    -------
    GuaranteedMargin
    """
    if not isinstance(design, PoleClusteringDesign):
        raise InputTypeError(f"design: expected a PoleClusteringDesign, got {type(design).__name__}")
    seed = _validate.integer("seed", seed, 0)
    steps = _validate.integer("steps", steps, 0)
    starts = _validate.integer("starts", starts, 1)
    max_evaluations = _validate.integer("max_evaluations", max_evaluations, starts)
    hinf_evaluations = _validate.integer("hinf_evaluations", hinf_evaluations, starts)
    spec, K = design.spec, _gain(design.K, design.spec)
    n = spec.n_joints
    conditions = lower_bounds(K, spec)
    lower = min(conditions.values())
    # The cap: F = -I, admissible for every k > 1/delta_f, puts every pole at 0.
    worst = (np.zeros((n, n)), -np.eye(n), "right edge", 1.0 / spec.delta_f)
    points = [_nominal_point(K, spec)]
    if points[0].broken:
        zero = np.zeros((n, n))
        worst = (zero, zero, breaks(K, spec, zero, zero), 0.0)
    else:
        lo, warm = lower, []
        probes = [1.0] if 0.0 < 1.0 < lower else []  # the design's own bounds, for the figure
        for step in range(len(probes) + steps + 1):
            k = probes[step] if step < len(probes) else lo if step == len(probes) else 0.5 * (lo + worst[3])
            if not 0.0 < k < worst[3]:  # k = 0 has nothing to search; at the cap F = -I already breaks it
                continue
            point, found = _search_at(K, spec, k, seed + 3 * step, starts, max_evaluations, hinf_evaluations, warm)
            points.append(point)
            if found is not None and found[3] < worst[3]:
                worst, warm = found, [(found[0], found[1])]
            elif found is None:
                lo = max(lo, k)
    points.sort(key=lambda p: p.k)
    method = ("lower: D-scaled small gain on the loops shifted to each strip edge and a contractive-LFT bound "
              "on ||T_xw||_inf (H-inf norms inflated by 1e-6 over a Hamiltonian bisection and a frequency "
              "sweep); upper: the smallest max(||E||/delta_e, ||F||/delta_f) of a perturbation found to "
              f"break the guarantee ({steps} bisection steps of the adversarial search, seed {seed}; F = -I "
              "at 1/delta_f otherwise)")
    return GuaranteedMargin(lower=float(lower), upper=float(worst[3]), worst_E=worst[0], worst_F=worst[1],
                            broken_condition=worst[2], lower_conditions=conditions, points=tuple(points),
                            delta_e=float(spec.delta_e), delta_f=float(spec.delta_f), delta=float(spec.delta),
                            alpha1=float(spec.alpha1), alpha2=float(spec.alpha2), seed=seed, method=method)

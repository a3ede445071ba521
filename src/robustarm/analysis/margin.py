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
  chosen by a fixed-point iteration: ``D`` minimises the plain ``||N||_inf``
  (Nelder-Mead over ``(log d1, log d2)``) at a target scale, the scale bisected
  for it is the next target, until the scale settles (at the fixed point ``D``
  is the best constant ``D`` where ``||N||_inf = 1``); the scale returned is
  bisected again, on the certified norm, for that ``D`` (again any ``D`` is sound).
  The edges' ``d`` is chosen likewise on the plain norm, on a grid refined by a
  bounded scalar search, and its norm certified.

The lower bound is the smallest of the three. It holds for *complex* ``E``
and ``F`` as well, so it is conservative for the real ones where they cannot
realise the complex worst case; it is sound up to floating point: every H-inf
norm it certifies is the Hamiltonian bisection of
:func:`robustarm.lti.hinf.hinf_norm` (relative tolerance 1e-9) or the peak of
a dense frequency sweep, whichever is larger, times ``1 + NORM_INFLATION``.
It is tight on *scaled rotations* for the structure the Riccati design gives,
``n = 2`` and ``K = [kp I, kv I]``: the rotation ``R(theta)`` acts as
``exp(+-i theta)`` on the eigenvectors ``(1, -+i)``, which every matrix of
the loop shares, so ``E = k delta_e R(theta)``, ``F = k delta_f R(phi)`` is the
complex scalar perturbation ``(k delta_e e^{i theta}, k delta_f e^{i phi})`` of
two decoupled complex loops; and for at most three complex blocks (``E``, ``F``
and, for the H-inf bound, the performance channel ``w -> x``) the D-scaled bound
is the structured singular value at each frequency (Doyle 1982). Only the
constant ``D`` remains a restriction, which costs the seed designs nothing
measurable (below).

The upper bound: a perturbation that breaks the guarantee
---------------------------------------------------------
At ``k > 1 / delta_f`` the perturbation ``F = -I``, ``E = 0`` is admissible
and leaves ``A_c = A``, whose poles are all at 0, outside the strip: the
margin never exceeds ``1 / delta_f``. Below that cap the search uses the
structure of the lower bound. At the peak frequency ``w0`` of each condition's
certifying system (``M`` of an edge, ``N`` of the H-inf bound, with its ``D``)
the perturbation attaining the small-gain bound maps the top left singular
vector ``u`` of the response to the top right one ``v``, block by block
(``Dt_i u_i = v_i``). The search therefore runs over the *scaled orthogonal*
perturbations ``E = rho delta_e U``, ``F = rho delta_f V`` with ``U``, ``V``
orthogonal and ``rho = (1 - 1e-9) k`` (on the open bound of scale ``k``) — in
2-D the rotations and reflections, one angle each, on which the bound is tight
for ``K = [kp I, kv I]`` (above). At each scale ``k`` searched, for each condition:

* **starts**: the member aligned with the peak, each block the real orthogonal
  matrix coming closest to mapping ``u_i`` to ``v_i`` (orthogonal Procrustes on
  ``Re(v_i u_i^H)``; where the top singular value is repeated, as every one is
  twice for ``K = [kp I, kv I]``, ``u`` and ``v`` are first chosen in the top
  singular subspaces to maximise that fit, by Nelder-Mead); the best member of
  the previous scale; and at the first scale the two best of the scalar corners
  ``(+-I, +-I)`` and ``_RANDOM_PAIRS`` seeded Haar-random orthogonal pairs;
* **multi-start local ascent**: Nelder-Mead (``_ASCENT`` evaluations) from each
  start of the condition's violation over ``U = U0 cay(p)``, ``V = V0 cay(q)``
  (Cayley parameters; one angle each in 2-D) and, for the H-inf bound, the
  frequency: ``max Re s + alpha1``, ``-alpha2 - min Re s``, or
  ``sigma_max(T_xw(j w)) / delta - 1``;
* **the proof**: the best member reached is checked by :func:`breaks`
  (eigenvalues and ``||T_xw||_inf`` recomputed; the H-inf bound counts as broken
  only above ``delta (1 + NORM_INFLATION)``, beyond the norm's tolerance).

The scales: ``k = 1`` (if below the lower bound: the design's own bounds, for
the figure), the lower bound, then ``lower (1 + 1e-5 10^j)``, ``j = 0, 1, ...``,
up to the first that breaks, then ``steps`` bisections between the largest
scale where nothing broke and the smallest breaking one, until they are 1e-5
apart. A breaking perturbation proves the margin is at most
``max(||E|| / delta_e, ||F|| / delta_f) = rho``, the smallest scale that admits
it. On the seed designs (``seed_two_link``, ``seed_two_link_uncertainty``)
the first scale above the lower bound breaks: the bracket is 1e-5 wide.

Where the structured family leaves the bracket wider than ``_GAP = 1e-3``
(relative) — real perturbations no orthogonal family realises: one joint, or a
``K`` without the repeated structure — ``steps`` bisections of
:func:`robustarm.analysis.perturbations.adversarial_search` (the three
objectives, warm-started from the breaking perturbation) run between the lower
bound and the smallest breaking scale found. A search that finds nothing is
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
_D_ROUNDS = 6  # rounds of the H-inf bound's choice of D (D at a target scale, k bisected for it), at most

# The structured search of the upper bound (see the module docstring).
_RESOLUTION = 1e-5  # the first scale searched above the lower bound, relative; its bisection stops there too
_LADDER = 10.0  # each further scale's excess over the lower bound is the last one's times this
_GAP = 1e-3  # a structured bracket wider than this (relative) is searched on by the generic adversarial search
_DEGENERATE = 1e-3  # singular values within this (relative) of the largest span the peak's top subspace
_RANDOM_PAIRS = 24  # seeded Haar-random orthogonal (U, V) of the coarse starts, besides the scalar corners
_COARSE_ASCENTS = 2  # the best coarse starts ascended per condition, at the first scale searched
_ASCENT = 200  # evaluations of each structured ascent (Nelder-Mead)
_STEP = 0.05  # Nelder-Mead's first simplex: Cayley parameters (a rotation by ~2 x 0.05 rad), log w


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


def _frequencies(A: np.ndarray) -> np.ndarray:
    """0 and ``_SWEEP`` log-spaced frequencies, 1e-3 of ``A``'s smallest pole modulus to 1e3 of its largest, rad/s."""
    size = abs(np.linalg.eigvals(A))
    low, high = max(float(size.min()), 1e-6), max(float(size.max()), 1e-6)
    return np.concatenate([[0.0], np.logspace(np.log10(low) - 3, np.log10(high) + 3, _SWEEP)])


def _responses(A: np.ndarray, B: np.ndarray, C: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``C (j w I - A)^-1 B`` at each of the frequencies ``w``, stacked."""
    return C @ np.linalg.solve(1j * w[:, None, None] * np.eye(len(A)) - A, np.broadcast_to(B, (len(w),) + B.shape))


def _sweep(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[float, int, np.ndarray]:
    """Largest singular value of ``C (j w I - A)^-1 B`` over :func:`_frequencies`, its index and the frequencies."""
    w = _frequencies(A)
    gains = np.linalg.svd(_responses(A, B, C, w), compute_uv=False)[:, 0]
    i = int(np.argmax(gains))
    return float(gains[i]), i, w


def certified_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """An upper bound on ``||C (sI - A)^-1 B||_inf`` for a Hurwitz ``A`` (``inf`` otherwise).

    The larger of :func:`robustarm.lti.hinf.hinf_norm` and a dense frequency
    sweep's peak, times ``1 + NORM_INFLATION``: the sweep guards against a
    failed Hamiltonian test, the inflation against its bisection tolerance.
    """
    norm = hinf_norm(A, B, C)
    if not np.isfinite(norm):
        return float("inf")
    return max(norm, _sweep(A, B, C)[0]) * (1.0 + NORM_INFLATION)


def _loop_parts(K: np.ndarray, spec: PoleClusteringSpec) -> tuple[np.ndarray, ...]:
    n = spec.n_joints
    A, B = error_dynamics(n)
    Cz = np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]), K])
    return A - B @ K, B, Cz


def _edge_system(shifted: np.ndarray, B: np.ndarray, Cz: np.ndarray, spec: PoleClusteringSpec,
                 log_d: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M = D C_z (sI - shifted)^-1 B [I I] W D^-1`` with ``D = diag(d I, I)``, as ``(A, B, C)``."""
    n, d = spec.n_joints, float(np.exp(log_d))
    C = np.vstack([d * Cz[:n], Cz[n:]])
    return shifted, B @ np.hstack([(spec.delta_e / d) * np.eye(n), spec.delta_f * np.eye(n)]), C


def _largest_scale(norm, cap: float, guess: float = 0.0, rtol: float = 1e-9) -> float:
    """Largest ``k`` in ``[0, cap]`` with ``norm(k) <= 1``, for a ``norm`` growing with ``k``, by bisection to ``rtol``
    (0 if ``norm(0) > 1``); a ``guess`` near the answer brackets it first, within 1e-5 relative."""
    if norm(0.0) > 1.0:
        return 0.0
    if norm(cap) <= 1.0:
        return cap
    lo, hi = 0.0, cap
    if 0.0 < guess < cap:
        for trial in (guess * (1.0 - 1e-5), guess * (1.0 + 1e-5)):
            if trial < hi:
                lo, hi = (trial, hi) if norm(trial) <= 1.0 else (lo, trial)
    for _ in range(_BISECTION):
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if norm(mid) <= 1.0 else (lo, mid)
    return lo


def _edge_scale(shifted: np.ndarray, B: np.ndarray, Cz: np.ndarray, spec: PoleClusteringSpec) -> tuple[float, float]:
    """Certified scale of one strip edge, ``1 / min_d ||M||_inf`` (0 if the nominal loop breaks it), and ``log d``.

    ``d`` is chosen on a grid and refined by a bounded scalar search of the plain
    norm; the norms of the grid's best and of the refined ``d`` are then
    certified, and the smaller kept (any ``d`` is sound).
    """
    if np.max(eigvals(shifted).real) >= 0:
        return 0.0, 0.0

    def norm(x: float) -> float:
        return hinf_norm(*_edge_system(shifted, B, Cz, spec, x), rtol=1e-7)

    grid = np.linspace(-12.0, 12.0, 25)
    values = [norm(x) for x in grid]
    i = int(np.argmin(values))
    candidates = [float(grid[i])]
    if np.isfinite(values[i]):
        import scipy.optimize   # here: only a margin's search needs it
        out = scipy.optimize.minimize_scalar(norm, bounds=(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]),
                                             method="bounded", options={"xatol": 1e-4})
        candidates.append(float(out.x))
    best, log_d = min((certified_norm(*_edge_system(shifted, B, Cz, spec, x)), x) for x in candidates)
    return (0.0 if not np.isfinite(best) or best <= 0 else 1.0 / best), log_d


def _hinf_system(A0, B, Cz, spec: PoleClusteringSpec, k: float,
                 log_d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``N`` of the robust H-inf argument at scale ``k`` and ``D = diag(d1 I, d2 I)``, as ``(A, B, C)``."""
    n = spec.n_joints
    d = np.repeat(np.exp(np.clip(log_d, -30.0, 30.0)), n)
    W = np.repeat([spec.delta_e, spec.delta_f], n)
    C = np.vstack([k * (d * W)[:, None] * Cz, np.eye(2 * n) / spec.delta])
    inputs = np.hstack([np.hstack([np.eye(n), np.eye(n)]) / d[None, :], np.eye(n)])
    return A0, B @ inputs, C


def _hinf_scale(A0, B, Cz, spec: PoleClusteringSpec, cap: float, start: float) -> tuple[float, np.ndarray]:
    """Largest ``k <= cap`` with ``||N||_inf <= 1`` for a searched ``D`` (0 if none, e.g. nominal ``> delta``), ``log D``.

    ``D`` minimises the plain ``||N||_inf`` (Nelder-Mead on ``(log d1, log d2)``) at
    a target scale, the largest ``k`` with ``||N||_inf <= 1`` for that ``D`` is
    bisected, and the target becomes that ``k``, until it settles (at most
    ``_D_ROUNDS`` rounds): at the fixed point ``D`` is the best at the scale where
    ``||N||_inf = 1``, so no constant ``D`` certifies more. The best ``D``'s scale
    is then bisected again on the certified norm: the value returned.
    """
    if certified_norm(A0, B, np.eye(len(A0))) > spec.delta:
        return 0.0, np.zeros(2)  # the nominal loop already misses delta: no D helps (N22 alone exceeds 1)
    import scipy.optimize   # here: only a margin's search needs it

    def norm(k: float, log_d: np.ndarray) -> float:
        return hinf_norm(*_hinf_system(A0, B, Cz, spec, k, log_d), rtol=1e-7)

    log_d, best, target = np.zeros(2), (0.0, np.zeros(2)), max(start, 1e-3 * cap)
    for _ in range(_D_ROUNDS):
        out = scipy.optimize.minimize(lambda x: norm(target, x), log_d, method="Nelder-Mead",
                                      options={"xatol": 1e-4, "fatol": 1e-9, "maxfev": 200})
        log_d = np.array(out.x)   # Nelder-Mead returns the best point it met, the start included
        k = _largest_scale(lambda x: norm(x, log_d), cap, best[0], rtol=1e-7)
        if k > best[0]:
            best = (k, log_d)
        if k == cap or abs(k - target) <= 1e-6 * target:
            break
        target = max(k, 1e-3 * cap)
    k, log_d = best
    return _largest_scale(lambda x: certified_norm(*_hinf_system(A0, B, Cz, spec, x, log_d)), cap, k), log_d


@dataclass(frozen=True)
class _Certificate:
    """One condition's certified scale and the scaled small-gain system ``(A, B, C)`` whose norm certifies it.

    The first ``2n`` outputs and inputs of the system are the loop through ``Dt``
    (block ``E``, then block ``F``); ``sign`` is how ``Dt`` closes it: +1 for the
    right edge and the H-inf bound, -1 for the left edge (``-(A_c + alpha2 I)``).
    ``system`` is None where nothing is certified.
    """

    scale: float
    system: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    sign: float


def _certificates(K: np.ndarray, spec: PoleClusteringSpec) -> dict[str, _Certificate]:
    A0, B, Cz = _loop_parts(K, spec)
    eye = np.eye(len(A0))
    cap = 1.0 / spec.delta_f
    out = {}
    for condition, shifted, sign in (("right edge", A0 + spec.alpha1 * eye, 1.0),
                                     ("left edge", -(A0 + spec.alpha2 * eye), -1.0)):
        scale, log_d = _edge_scale(shifted, B, Cz, spec)
        out[condition] = _Certificate(min(scale, cap), _edge_system(shifted, B, Cz, spec, log_d) if scale > 0 else None,
                                      sign)
    right, left = out["right edge"].scale, out["left edge"].scale
    scale, log_d = _hinf_scale(A0, B, Cz, spec, cap, min(right, left)) if right > 0 and left > 0 else (0.0, None)
    out["hinf"] = _Certificate(scale, _hinf_system(A0, B, Cz, spec, scale, log_d) if scale > 0 else None, 1.0)
    return out


def lower_bounds(K, spec: PoleClusteringSpec) -> dict[str, float]:
    """Certified scale of each of :data:`CONDITIONS` for the gain ``K``; the margin's lower bound is the least.

    See the module docstring for the argument. Scales are capped at ``1 / delta_f``
    (the margin never exceeds it).
    """
    spec = _spec(spec)
    K = _gain(K, spec)
    return {condition: certificate.scale for condition, certificate in _certificates(K, spec).items()}


# --- the upper bound: scaled orthogonal perturbations aligned with the peaks -----------------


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


def _peak(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[float, np.ndarray]:
    """The frequency of the largest gain of ``C (sI - A)^-1 B`` (the sweep's, refined; rad/s) and the response there."""
    _, i, w = _sweep(A, B, C)
    if i > 0:
        import scipy.optimize   # here: only a margin's search needs it

        def loss(log_w: float) -> float:
            return -float(np.linalg.norm(_responses(A, B, C, np.array([np.exp(log_w)]))[0], 2))

        bounds = np.log(w[max(i - 1, 1)]), np.log(w[min(i + 1, len(w) - 1)])
        out = scipy.optimize.minimize_scalar(loss, bounds=bounds, method="bounded", options={"xatol": 1e-9})
        if out.fun < loss(np.log(w[i])):
            return float(np.exp(out.x)), _responses(A, B, C, np.array([np.exp(out.x)]))[0]
    return float(w[i]), _responses(A, B, C, w[i:i + 1])[0]


def _procrustes(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """The real orthogonal ``Q`` maximising ``Re(b^H Q a)`` and that maximum (orthogonal Procrustes on ``Re(b a^H)``)."""
    P, s, Qt = np.linalg.svd(np.outer(b.real, a.real) + np.outer(b.imag, a.imag))
    return P @ Qt, float(s.sum())


def _aligned(certificate: _Certificate, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The scaled orthogonal direction ``(U, V)`` (``E = k delta_e U``, ``F = k delta_f V``) aligned with the peak.

    At the peak frequency ``w0`` of the certificate's system ``G`` the
    destabilising ``Dt`` maps the top left singular vector ``u`` to the right one
    ``v``, block by block. Each block ``Dt_i`` is taken as the real orthogonal
    matrix coming closest (Procrustes); where the top singular value is
    repeated (``K`` with a repeated structure, as ``[kp I, kv I]``), ``u = U c``,
    ``v = V c`` are chosen in the top subspaces for ``c`` maximising the fit
    ``sum_i Re(v_i^H Dt_i u_i)`` (Nelder-Mead from the basis vectors and their
    pairwise combinations), which reaches its bound ``sum_i |u_i| |v_i|`` when
    real orthogonal blocks turn each ``u_i`` onto ``v_i``, realising the complex
    worst case. Returns ``(U, V, w0)``.
    """
    omega, G = _peak(*certificate.system)
    left, s, right_h = np.linalg.svd(G)
    m = int(min(np.sum(s >= (1.0 - _DEGENERATE) * s[0]), 2 * n))
    top_u, top_v = left[:, :m], right_h[:m].conj().T

    def vectors(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = x[:m] + 1j * x[m:]
        c = c / np.linalg.norm(c)
        return top_u @ c, top_v @ c

    def fit(x: np.ndarray) -> float:
        u, v = vectors(x)
        return sum(_procrustes(u[i * n:(i + 1) * n], v[i * n:(i + 1) * n])[1] for i in range(2))

    eye = np.eye(m)
    starts = [eye[j] + z * eye[l] for j in range(m) for l in range(j + 1, m) for z in (1.0, -1.0, 1j, -1j)]
    starts = [np.concatenate([c.real, c.imag]) for c in list(eye.astype(complex)) + starts]
    x = max(starts, key=fit)
    if m > 1:
        import scipy.optimize   # here: only a margin's search needs it
        out = scipy.optimize.minimize(lambda y: -fit(y), x, method="Nelder-Mead",
                                      options={"xatol": 1e-10, "fatol": 1e-14, "maxfev": 400})
        x = out.x if -out.fun > fit(x) else x
    u, v = vectors(x)
    Qe, Qf = (_procrustes(u[i * n:(i + 1) * n], v[i * n:(i + 1) * n])[0] for i in range(2))
    # Dt = diag(E / (k delta_e), -F / (k delta_f)) closes the loop with the certificate's sign
    return certificate.sign * Qe, -certificate.sign * Qf, omega


def _cayley(p: np.ndarray, n: int) -> np.ndarray:
    """The rotation ``(I - S)^-1 (I + S)`` of the skew-symmetric ``S`` whose upper triangle is ``p``."""
    if n == 2:  # the same matrix in closed form: the search evaluates it thousands of times
        return np.array([[1.0 - p[0] ** 2, 2.0 * p[0]], [-2.0 * p[0], 1.0 - p[0] ** 2]]) / (1.0 + p[0] ** 2)
    S = np.zeros((n, n))
    S[np.triu_indices(n, 1)] = p
    S -= S.T
    return np.linalg.solve(np.eye(n) - S, np.eye(n) + S)


def _violation(condition: str, K, spec: PoleClusteringSpec, E: np.ndarray, F: np.ndarray, log_w: float) -> float:
    """How far ``(E, F)`` goes past ``condition`` (> 0: past it): ``max Re s + alpha1``, ``-alpha2 - min Re s``
    (rad/s) or ``sigma_max(T_xw(j w)) / delta - 1`` at ``w = exp(log_w)``."""
    Ac = closed_loop_matrix(K, E, F)
    if condition == "hinf":
        B = error_dynamics(spec.n_joints)[1]
        try:
            response = np.linalg.solve(1j * np.exp(log_w) * np.eye(len(Ac)) - Ac, B)
        except np.linalg.LinAlgError:  # a pole at j w exactly: the loop is not stable, the worst there is
            return float("inf")
        return float(np.linalg.norm(response, 2)) / spec.delta - 1.0
    real = eigvals(Ac).real
    return float(real.max()) + spec.alpha1 if condition == "right edge" else -spec.alpha2 - float(real.min())


@dataclass(frozen=True)
class _Member:
    """A scaled orthogonal perturbation direction ``(U, V)``, the frequency its H-inf ascent looks at, its violation."""

    U: np.ndarray
    V: np.ndarray
    log_w: float
    value: float = -np.inf


def _ascend(condition: str, K, spec: PoleClusteringSpec, ratio: float, start: _Member) -> _Member:
    """Nelder-Mead ascent of the violation of ``condition`` over ``E = ratio delta_e U0 cay(p)``,
    ``F = ratio delta_f V0 cay(q)`` (and ``log w`` for the H-inf bound) from ``start``."""
    n, hinf = spec.n_joints, condition == "hinf"
    m = n * (n - 1) // 2

    def member(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        return (start.U @ _cayley(x[:m], n), start.V @ _cayley(x[m:2 * m], n), float(x[-1]) if hinf else start.log_w)

    def value(x: np.ndarray) -> float:
        U, V, log_w = member(x)
        return _violation(condition, K, spec, ratio * spec.delta_e * U, ratio * spec.delta_f * V, log_w)

    x = np.zeros(2 * m + hinf)
    if hinf:
        x[-1] = start.log_w
    if len(x):
        import scipy.optimize   # here: only a margin's search needs it
        simplex = np.vstack([x, x + _STEP * np.eye(len(x))])
        out = scipy.optimize.minimize(lambda y: -value(y), x, method="Nelder-Mead",
                                      options={"initial_simplex": simplex, "maxfev": _ASCENT,
                                               "xatol": 1e-10, "fatol": 1e-14})
        x = out.x
    U, V, log_w = member(x)
    return _Member(U, V, log_w, value(x))


def _coarse(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The scalar corners ``(+-I, +-I)`` and ``_RANDOM_PAIRS`` seeded Haar-random orthogonal pairs."""
    rng, eye = np.random.default_rng(seed), np.eye(n)
    pairs = [(se * eye, sf * eye) for se in (1.0, -1.0) for sf in (-1.0, 1.0)]
    for _ in range(_RANDOM_PAIRS):
        Q = []
        for _ in range(2):
            q, r = np.linalg.qr(rng.standard_normal((n, n)))
            Q.append(q * np.sign(np.diag(r)))
        pairs.append((Q[0], Q[1]))
    return pairs


@dataclass(frozen=True)
class _Structure:
    """What the structured search starts from: per condition the aligned member (if certified) and the coarse set."""

    aligned: dict
    coarse: list
    log_w: float


def _structure(K, spec: PoleClusteringSpec, certificates: dict[str, _Certificate], seed: int) -> _Structure:
    aligned = {}
    for condition, certificate in certificates.items():
        if certificate.system is not None:
            U, V, omega = _aligned(certificate, spec.n_joints)
            aligned[condition] = _Member(U, V, float(np.log(max(omega, 1e-6))))
    A0 = _loop_parts(K, spec)[0]
    log_w = aligned["hinf"].log_w if "hinf" in aligned else float(np.mean(np.log(np.abs(np.linalg.eigvals(A0)))))
    return _Structure(aligned, _coarse(spec.n_joints, seed), log_w)


def _structured_at(K, spec: PoleClusteringSpec, k: float, structure: _Structure, warm: dict):
    """The structured ascents at scale ``k``, one per condition, from the warm member, the aligned one and the best
    coarse ones: a MarginPoint, the breaking ``(E, F, condition, ratio)`` if any, and the members reached."""
    ratio, found, reached, ends = ON_BOUND * k, None, {}, []
    for condition in CONDITIONS:
        starts = [m for m in (warm.get(condition), structure.aligned.get(condition)) if m is not None]
        if condition not in warm:  # the first scale: the best coarse starts too (later, the best member so far)
            scored = [_Member(U, V, structure.log_w,
                              _violation(condition, K, spec, ratio * spec.delta_e * U, ratio * spec.delta_f * V,
                                         structure.log_w)) for U, V in structure.coarse]
            starts += sorted(scored, key=lambda m: -m.value)[:_COARSE_ASCENTS]
        best = max((_ascend(condition, K, spec, ratio, start) for start in starts), key=lambda m: m.value)
        reached[condition] = best
        E, F = ratio * spec.delta_e * best.U, ratio * spec.delta_f * best.V
        ends.append(closed_loop_matrix(K, E, F))
        broken = breaks(K, spec, E, F)
        if broken is not None and (found is None or _ratio(E, F, spec) < found[3]):
            found = (E, F, broken, _ratio(E, F, spec))
    B = error_dynamics(spec.n_joints)[1]
    real = np.concatenate([eigvals(Ac).real for Ac in ends])
    point = MarginPoint(k=float(k), max_real_part=float(real.max()), min_real_part=float(real.min()),
                        hinf_norm=max(hinf_norm(Ac, B) for Ac in ends), broken=found is not None)
    return point, found, reached


# --- the generic adversarial search, where the structured one leaves a gap --------------------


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


def _structured_bracket(K, spec: PoleClusteringSpec, certificates: dict[str, _Certificate], lower: float,
                        worst: tuple, steps: int, seed: int, points: list) -> tuple:
    """The structured search: at ``k = 1`` (below the lower bound: the design's own bounds, for the figure) and at
    the lower bound, then up the ladder ``lower (1 + 1e-5 10^j)`` to the first scale that breaks, then ``steps``
    bisections down to ``1e-5`` relative. Returns the smallest breaking ``(E, F, condition, ratio)`` found, or
    ``worst``; appends a MarginPoint per scale searched to ``points``."""
    structure, warm = _structure(K, spec, certificates, seed), {}

    def search(k: float):
        nonlocal warm
        point, found, warm = _structured_at(K, spec, k, structure, warm)
        points.append(point)
        return found

    lo = lower
    for k in sorted({1.0, lower}):
        if not (0.0 < k <= lower and k < worst[3]):
            continue
        found = search(k)  # at a certified scale nothing breaks; a break found would be kept (and show it unsound)
        if found is None:
            lo = max(lo, k)
        elif found[3] < worst[3]:
            worst = found
    base = lower if lower > 0 else worst[3]
    k = lower + _RESOLUTION * base
    while k < worst[3]:
        found = search(k)
        if found is not None:
            worst = found
            break
        lo, k = k, lower + _LADDER * (k - lower)
    for _ in range(steps):
        if worst[3] <= lo * (1.0 + _RESOLUTION):
            break
        k = 0.5 * (lo + worst[3])
        found = search(k)
        if found is None:
            lo = k
        elif found[3] < worst[3]:
            worst = found
    return worst


def _generic_bracket(K, spec: PoleClusteringSpec, lower: float, worst: tuple, steps: int, seed: int,
                     budget: tuple[int, int, int], points: list) -> tuple:
    """``steps`` bisections of :func:`robustarm.analysis.perturbations.adversarial_search` between the lower bound
    and the smallest breaking scale found, warm-started from the breaking perturbation; search ``i`` of the ``j``-th
    scale uses ``seed + 3 j + i``. Returns the smallest breaking ``(E, F, condition, ratio)``."""
    lo, warm = lower, [(worst[0], worst[1])]
    for step in range(steps):
        k = 0.5 * (lo + worst[3])
        if not 0.0 < k < worst[3]:
            break
        point, found = _search_at(K, spec, k, seed + 3 * step, *budget, warm)
        points.append(point)
        if found is not None and found[3] < worst[3]:
            worst, warm = found, [(found[0], found[1])]
        elif found is None:
            lo = k
    return worst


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
    upper bound comes with a perturbation that breaks the guarantee, found by
    ascents over scaled orthogonal perturbations aligned with the worst
    frequency and singular vectors of the lower bound's small-gain systems, at
    scales climbing from the lower bound and then bisected, and by the generic
    adversarial search where that leaves a gap (``F = -I`` at ``1 / delta_f``
    otherwise). See the module docstring.

    Parameters
    ----------
    design : PoleClusteringDesign
        Its ``K`` and ``spec`` (``delta_e``, ``delta_f``, ``delta``, ``alpha1``, ``alpha2``).
    seed : int
        Seed of the searches, >= 0: of the structured search's random starts, and of the
        generic searches (search ``i`` at the ``j``-th scale of their bisection uses ``seed + 3 j + i``).
    steps : int
        Bisection steps of the structured search after its first breaking scale, and of
        the generic search where it runs, >= 0.
    starts : int
        Starting points of each generic adversarial search, >= 1.
    max_evaluations, hinf_evaluations : int
        Evaluations of each generic strip-edge search / of each generic H-inf search, >= ``starts``.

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
    certificates = _certificates(K, spec)
    conditions = {condition: certificate.scale for condition, certificate in certificates.items()}
    lower = min(conditions.values())
    # The cap: F = -I, admissible for every k > 1/delta_f, puts every pole at 0.
    worst = (np.zeros((n, n)), -np.eye(n), "right edge", 1.0 / spec.delta_f)
    points = [_nominal_point(K, spec)]
    if points[0].broken:
        zero = np.zeros((n, n))
        worst = (zero, zero, breaks(K, spec, zero, zero), 0.0)
    else:
        worst = _structured_bracket(K, spec, certificates, lower, worst, steps, seed, points)
        if worst[3] > lower * (1.0 + _GAP):
            worst = _generic_bracket(K, spec, lower, worst, steps, seed, (starts, max_evaluations, hinf_evaluations),
                                     points)
    points.sort(key=lambda p: p.k)
    method = ("lower: D-scaled small gain on the loops shifted to each strip edge and a contractive-LFT bound "
              "on ||T_xw||_inf (H-inf norms inflated by 1e-6 over a Hamiltonian bisection and a frequency "
              "sweep); upper: the smallest max(||E||/delta_e, ||F||/delta_f) of a perturbation found to "
              "break the guarantee (ascents over scaled orthogonal E, F aligned with the small-gain peaks, at "
              f"scales climbing from the lower bound, {steps} bisection steps; the generic adversarial search "
              f"where a gap of more than {_GAP:g} remains; seed {seed}; F = -I at 1/delta_f otherwise)")
    return GuaranteedMargin(lower=float(lower), upper=float(worst[3]), worst_E=worst[0], worst_F=worst[1],
                            broken_condition=worst[2], lower_conditions=conditions, points=tuple(points),
                            delta_e=float(spec.delta_e), delta_f=float(spec.delta_f), delta=float(spec.delta),
                            alpha1=float(spec.alpha1), alpha2=float(spec.alpha2), seed=seed, method=method)

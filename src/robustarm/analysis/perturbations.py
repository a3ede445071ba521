"""Admissible perturbations of the pole-clustering loop: sampling and adversarial search, ch. 4.

The closed loop of eq. (4.14) under ``u = -K x``, ``x = [e; e']``, is

    A_c = A - B K + B [0 E] - B F K,   ||E||_2 < delta_e,  ||F||_2 < delta_f  (eq. 4.7),

with ``T_xw(s) = (sI - A_c)^-1 B`` (eq. 4.13). :func:`sample_perturbations`
draws admissible ``(E, F)`` of several structures; :func:`adversarial_search`
looks for the worst one for the rightmost pole, the leftmost pole or
``||T_xw||_inf``. :mod:`robustarm.analysis.verification` builds its verdicts
on both and re-exports them. ``E`` is in 1/s, ``F`` dimensionless, poles in rad/s.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InputError, InputTypeError
from .. import _validate
from ..limits import VERIFY_SAMPLES
from ..design.pole_clustering import PoleClusteringSpec, error_dynamics
from ..lti.hinf import hinf_norm
from ..lti.spectrum import eigvals

FAMILIES = ("dense", "rank_one", "diagonal", "skew")
"""Structures of sampled perturbations: Gaussian, ``u v'``, diagonal, skew-symmetric."""

OBJECTIVES = ("rightmost", "leftmost", "hinf")
"""What :func:`adversarial_search` drives to the worst: max Re s, min Re s, ``||T_xw||_inf``."""

ON_BOUND = 1.0 - 1e-9
"""Norm ratio of a perturbation "on" the open bound of eq. (4.7): just inside it."""


def closed_loop_matrix(K: np.ndarray, E: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``A_c = A - B K + B [0 E] - B F K`` of eq. (4.14); stacks of ``E``, ``F`` give a stack.

    Parameters
    ----------
    K : ndarray, (n, 2n)
        Gain of ``u = -K x``, ``x = [e; e']``.
    E, F : ndarray, (..., n, n)
        Velocity perturbation (1/s) and input-gain perturbation (dimensionless).
    """
    E, F = np.asarray(E, dtype=float), np.asarray(F, dtype=float)
    n = K.shape[0]
    A, _ = error_dynamics(n)
    Ac = np.broadcast_to(A, E.shape[:-2] + A.shape).copy()
    Ac[..., n:, :] = -(np.eye(n) + F) @ K
    Ac[..., n:, n:] += E
    return Ac


# --- sampling ------------------------------------------------------------------------


@dataclass(frozen=True)
class PerturbationSamples:
    """Sampled admissible perturbations; iterating yields ``(E, F, family)``.

    Attributes
    ----------
    E, F : ndarray, (samples, n, n)
        ``||E_k||_2 < delta_e`` (1/s) and ``||F_k||_2 < delta_f``.
    family : ndarray of str, (samples,)
        Structure of each sample, an entry of :data:`FAMILIES`.
    on_bound : ndarray of bool, (samples,)
        True where both norms are ``ON_BOUND`` times their bound.
    """

    E: np.ndarray
    F: np.ndarray
    family: np.ndarray
    on_bound: np.ndarray

    def __len__(self) -> int:
        return len(self.family)

    def __iter__(self) -> Iterator[tuple[np.ndarray, np.ndarray, str]]:
        for k in range(len(self)):
            yield self.E[k], self.F[k], str(self.family[k])


def _families(families: object, n: int) -> tuple[str, ...]:
    if isinstance(families, str) or not isinstance(families, Sequence) or not families:
        raise InputError(f"families: expected a non-empty sequence of names from {FAMILIES}, got {families!r}")
    for name in families:
        if name not in FAMILIES:
            raise InputError(f"families: expected names from {FAMILIES}, got {name!r}")
    if len(set(families)) != len(families):
        raise InputError(f"families: expected distinct names, got {tuple(families)!r}")
    if "skew" in families and n < 2:
        raise InputError("families: 'skew' needs n >= 2 (the only 1x1 skew-symmetric matrix is 0), got n = 1")
    return tuple(families)


def default_families(n: int) -> tuple[str, ...]:
    """All of :data:`FAMILIES` that exist for ``n`` joints (no ``skew`` for ``n = 1``)."""
    return FAMILIES if n >= 2 else tuple(f for f in FAMILIES if f != "skew")


def _direction(rng: np.random.Generator, family: str, n: int) -> np.ndarray:
    if family == "dense":
        return rng.standard_normal((n, n))
    if family == "rank_one":
        return np.outer(rng.standard_normal(n), rng.standard_normal(n))
    if family == "diagonal":
        return np.diag(rng.standard_normal(n))
    G = rng.standard_normal((n, n))
    return G - G.T


def _scale(X: np.ndarray, size: float) -> np.ndarray:
    norm = float(np.linalg.norm(X, 2))
    return np.zeros_like(X) if not norm > 0 else X * (size / norm)


def sample_perturbations(n: int, *, delta_e: float, delta_f: float, samples: int, seed: int,
                         families: Sequence[str] = FAMILIES) -> PerturbationSamples:
    """Random admissible ``(E, F)`` of several structures, reproducible from ``seed``.

    Sample ``k`` has family ``families[k % len(families)]``; ``E`` and ``F`` are
    drawn from that family (Gaussian entries; ``u v'`` with Gaussian ``u, v``;
    a Gaussian diagonal; ``G - G'`` with Gaussian ``G``) and scaled in the
    2-norm. Alternate rounds of the families (``k // len(families)`` even /
    odd) put the norm ratios ``||E||/delta_e`` and ``||F||/delta_f``
    independently uniform in (0, 1), or both ``ON_BOUND = 1 - 1e-9`` (the
    bound of eq. 4.7 is open).

    Parameters
    ----------
    n : int
        Number of joints; ``E`` and ``F`` are ``n x n``.
    delta_e : float
        Bound on ``||E||_2``, 1/s, > 0.
    delta_f : float
        Bound on ``||F||_2``, > 0.
    samples : int
        Number of samples, >= 1.
    seed : int
        Seed of :func:`numpy.random.default_rng`, >= 0.
    families : sequence of str
        Names from :data:`FAMILIES`; ``"skew"`` needs ``n >= 2``.

    Returns
    -------
    PerturbationSamples
    """
    n = _validate.integer("n", n, 1)
    delta_e = _validate.positive_number("delta_e", delta_e)
    delta_f = _validate.positive_number("delta_f", delta_f)
    samples = _validate.integer("samples", samples, 1, VERIFY_SAMPLES)
    seed = _validate.integer("seed", seed, 0)
    families = _families(families, n)
    rng = np.random.default_rng(seed)
    E, F = np.empty((samples, n, n)), np.empty((samples, n, n))
    on_bound = (np.arange(samples) // len(families)) % 2 == 1
    labels = np.array([families[k % len(families)] for k in range(samples)])
    for k in range(samples):
        dir_e, dir_f = _direction(rng, labels[k], n), _direction(rng, labels[k], n)
        ratio_e, ratio_f = (ON_BOUND, ON_BOUND) if on_bound[k] else rng.uniform(0.0, 1.0, 2)
        E[k], F[k] = _scale(dir_e, ratio_e * delta_e), _scale(dir_f, ratio_f * delta_f)
    return PerturbationSamples(E=E, F=F, family=labels, on_bound=on_bound)


# --- adversarial search --------------------------------------------------------------


@dataclass(frozen=True)
class WorstCase:
    """The worst admissible perturbation an :func:`adversarial_search` found.

    Attributes
    ----------
    objective : str
        ``"rightmost"``, ``"leftmost"`` or ``"hinf"``.
    value : float
        The objective at ``(E, F)``: max Re s (rad/s), min Re s (rad/s) or
        ``||T_xw||_inf`` (``inf`` if ``A_c`` is unstable).
    E, F : ndarray, (n, n)
        The perturbation, ``||E|| <= ON_BOUND delta_e``, ``||F|| <= ON_BOUND delta_f``.
    poles : ndarray, complex, (2n,)
        Eigenvalues of ``A_c``, sorted by real part.
    evaluations : int
        Objective evaluations spent.
    hinf_norm : float
        ``||T_xw||_inf`` at ``(E, F)``, whatever the objective.
    inside_strip, within_delta : bool
        Whether the poles lie in ``-alpha2 < Re s < -alpha1`` and ``hinf_norm <= delta``.
    """

    objective: str
    value: float
    E: np.ndarray
    F: np.ndarray
    poles: np.ndarray
    evaluations: int
    hinf_norm: float
    inside_strip: bool
    within_delta: bool

    def as_dict(self) -> dict:
        return {"objective": self.objective, "value": _finite(self.value), "E": self.E.tolist(),
                "F": self.F.tolist(), "poles": [[float(p.real), float(p.imag)] for p in self.poles],
                "evaluations": self.evaluations, "hinf_norm": _finite(self.hinf_norm),
                "inside_strip": self.inside_strip, "within_delta": self.within_delta}


def _finite(value: float | None) -> float | None:
    """JSON-friendly: ``None`` for a missing or non-finite number (an unstable loop's H-inf norm)."""
    return None if value is None or not np.isfinite(value) else float(value)


def _unpack(theta: np.ndarray, n: int, delta_e: float, delta_f: float) -> tuple[np.ndarray, np.ndarray]:
    """``E = delta_e rho(s_E) X/||X||``, ``F`` likewise, ``rho(s) = ON_BOUND sin^2 s``.

    ``rho`` maps R smoothly onto [0, ON_BOUND], every value admissible, and
    reaches the bound at a finite ``s`` (a logistic map would need s -> inf).
    """
    m = n * n
    E = _scale(theta[:m].reshape(n, n), delta_e * ON_BOUND * np.sin(theta[m]) ** 2)
    F = _scale(theta[m + 1:2 * m + 1].reshape(n, n), delta_f * ON_BOUND * np.sin(theta[2 * m + 1]) ** 2)
    return E, F


def _pack(E: np.ndarray, F: np.ndarray, delta_e: float, delta_f: float, rng: np.random.Generator) -> np.ndarray:
    parts = []
    for X, bound in ((E, delta_e), (F, delta_f)):
        norm = float(np.linalg.norm(X, 2))
        direction = X / norm if norm > 0 else rng.standard_normal(X.shape)
        ratio = min(norm / bound / ON_BOUND, 1.0)
        parts += [direction.ravel(), [np.arcsin(np.sqrt(ratio))]]
    return np.concatenate(parts)


def _objective_value(objective: str, Ac: np.ndarray, B: np.ndarray) -> float:
    if objective == "hinf":
        return hinf_norm(Ac, B)
    real = eigvals(Ac).real
    return float(real.max()) if objective == "rightmost" else float(real.min())


class _StartDone(Exception):
    """A start used up its share of the evaluations."""


class _Stop(Exception):
    """An H-inf search met an unstable loop, the worst possible value: stop searching."""


class _Search:
    """Counted evaluations of one objective; remembers the best admissible point (maximising)."""

    def __init__(self, K, spec: PoleClusteringSpec, objective: str) -> None:
        self.K, self.spec, self.objective = K, spec, objective
        self.B = error_dynamics(spec.n_joints)[1]
        self.sign = -1.0 if objective == "leftmost" else 1.0
        self.bounds = (spec.delta_e * ON_BOUND, spec.delta_f * ON_BOUND)
        self.count, self.limit = 0, 0
        self.best: tuple[float, np.ndarray, np.ndarray] | None = None
        self.last: tuple[np.ndarray, np.ndarray] | None = None  # where the current ascent stands

    def raw(self, E: np.ndarray, F: np.ndarray) -> float:
        """Signed objective (larger is worse), counted, not recorded."""
        if self.count >= self.limit:
            raise _StartDone
        self.count += 1
        return self.sign * _objective_value(self.objective, closed_loop_matrix(self.K, E, F), self.B)

    def __call__(self, E: np.ndarray, F: np.ndarray) -> float:
        """Signed objective at an admissible point, recorded if the worst so far."""
        value = self.raw(E, F)
        if self.best is None or value > self.best[0]:
            self.best = (value, E.copy(), F.copy())
        if value == np.inf:
            raise _Stop
        return value

    def project(self, E: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nearest points of the closed balls ``||E|| <= ON_BOUND delta_e``, ``||F|| <= ON_BOUND delta_f``."""
        out = []
        for X, bound in ((E, self.bounds[0]), (F, self.bounds[1])):
            U, s, Vt = np.linalg.svd(X)
            out.append((U * np.minimum(s, bound)) @ Vt)
        return out[0], out[1]


def _ascend(search: _Search, E: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Projected gradient ascent in units of the bounds (analytic eigenvalue or finite-difference gradients).

    The step doubles after a success and shrinks fourfold after a failure;
    the ascent ends when it falls below 1e-6 of the bounds.
    """
    search.last = (E, F)
    try:
        return _ascend_steps(search, E, F)
    except _StartDone:
        return search.last


def _eigenvalue_gradient(search: _Search, E: np.ndarray, F: np.ndarray) -> np.ndarray | None:
    """d(sign Re lambda)/d(E, F) of the extreme eigenvalue, first-order perturbation theory.

    ``d lambda = y^H dA x / (y^H x)`` with ``dA = B dE [0 I] - B dF K``; ``None``
    where the eigenvalue is (nearly) defective and the formula breaks down.
    """
    n = search.spec.n_joints
    w, left, right = scipy.linalg.eig(closed_loop_matrix(search.K, E, F), left=True, right=True)
    i = int(np.argmax(search.sign * w.real))
    x, y = right[:, i], left[:, i]
    scale = np.vdot(y, x)
    if not abs(scale) > 1e-10 * np.linalg.norm(x) * np.linalg.norm(y):
        return None
    a = (search.B.T @ y.conj()) / scale
    grad_e = np.real(np.outer(a, x[n:]))
    grad_f = -np.real(np.outer(a, search.K @ x))
    return search.sign * np.concatenate([grad_e.ravel(), grad_f.ravel()])


def _gradient(search: _Search, z: np.ndarray, value: float, scale: np.ndarray) -> np.ndarray:
    """Gradient of the signed objective: analytic for eigenvalues, else forward differences."""
    n = search.spec.n_joints
    E, F = z[:n * n].reshape(n, n), z[n * n:].reshape(n, n)
    grad = None if search.objective == "hinf" else _eigenvalue_gradient(search, E, F)
    if grad is not None:
        return grad
    grad, h = np.empty_like(z), 1e-7
    for i in range(len(z)):
        trial = z.copy()
        trial[i] += h * scale[i]
        grad[i] = (search.raw(trial[:n * n].reshape(n, n), trial[n * n:].reshape(n, n)) - value) / (h * scale[i])
    return grad


def _ascend_steps(search: _Search, E: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = E.shape[0]
    scale = np.concatenate([np.full(n * n, search.bounds[0]), np.full(n * n, search.bounds[1])])
    value, step = search(E, F), 0.25
    while step > 1e-6:
        z = np.concatenate([E.ravel(), F.ravel()])
        grad = _gradient(search, z, value, scale) * scale  # in units of the bounds
        norm = float(np.linalg.norm(grad))
        if not np.isfinite(norm) or norm == 0.0:
            return E, F
        z = z + step * scale * grad / norm
        E_new, F_new = search.project(z[:n * n].reshape(n, n), z[n * n:].reshape(n, n))
        new = search(E_new, F_new)
        if new > value:
            E, F, value, step = E_new, F_new, new, min(2.0 * step, 1.0)
            search.last = (E, F)
        else:
            step /= 4.0
    return E, F


def _nelder_mead(search: _Search, x0: np.ndarray) -> None:
    """Nelder-Mead over ``(X_E, s_E, X_F, s_F)`` from ``x0``, restarted until the start's share is used."""
    n, spec = search.spec.n_joints, search.spec

    def cost(theta: np.ndarray) -> float:
        return -search(*_unpack(theta, n, spec.delta_e, spec.delta_f))

    for _ in range(4):
        simplex = np.vstack([x0, x0 + 0.3 * np.eye(len(x0))])
        import scipy.optimize   # here: a scenario's bounds import this module, and only a search needs SciPy's optimizers
        out = scipy.optimize.minimize(cost, x0, method="Nelder-Mead",
                                      options={"initial_simplex": simplex, "maxfev": search.limit - search.count,
                                               "xatol": 1e-7, "fatol": 1e-12, "adaptive": True})
        if np.allclose(out.x, x0, rtol=0.0, atol=1e-6):
            return
        x0 = out.x


def _worst_case(K, spec, objective, E, F, evaluations, value) -> WorstCase:
    Ac = closed_loop_matrix(K, E, F)
    _, B = error_dynamics(spec.n_joints)
    poles = np.linalg.eigvals(Ac)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    norm = value if objective == "hinf" else hinf_norm(Ac, B)
    return WorstCase(objective=objective, value=float(value), E=E, F=F, poles=poles, evaluations=evaluations,
                     hinf_norm=float(norm), inside_strip=_inside(poles.real, spec),
                     within_delta=bool(norm <= spec.delta))


def _inside(real: np.ndarray, spec: PoleClusteringSpec) -> bool:
    return bool(np.all((real > -spec.alpha2) & (real < -spec.alpha1)))


def _run_start(search: _Search, E: np.ndarray, F: np.ndarray, share: int, rng: np.random.Generator) -> None:
    """Half of ``share`` evaluations for the ascent from (E, F), the rest for Nelder-Mead from where it ended."""
    end = search.count + share
    search.limit = search.count + max(1, share // 2)
    E, F = _ascend(search, E, F)
    search.limit = end
    try:
        _nelder_mead(search, _pack(E, F, search.spec.delta_e, search.spec.delta_f, rng))
    except _StartDone:
        pass


def _start_pair(index: int, pair: object, n: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        E, F = (np.array(X, dtype=float) for X in pair)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"initial[{index}]: expected a pair (E, F) of {n}x{n} arrays, got {pair!r}") from exc
    if E.shape != (n, n) or F.shape != (n, n) or not (np.all(np.isfinite(E)) and np.all(np.isfinite(F))):
        raise InputError(f"initial[{index}]: expected finite E and F of shape ({n}, {n}), got {E.shape} and {F.shape}")
    return E, F


def adversarial_search(K, spec: PoleClusteringSpec, *, objective: str, starts: int = 4, seed: int = 0,
                       max_evaluations: int = 1500,
                       initial: Sequence[tuple[np.ndarray, np.ndarray]] = ()) -> WorstCase:
    """Search the admissible set of eq. (4.7) for the perturbation worst for ``objective``.

    From each of ``starts`` points (the ``initial`` pairs first, e.g. the worst
    random samples, then random points) a projected gradient ascent
    (forward-difference gradients, singular values clipped to the bounds) uses
    up to half of the start's share of evaluations; Nelder-Mead then polishes
    over ``(X_E, s_E, X_F, s_F)`` with ``E = delta_e rho(s_E) X_E / ||X_E||_2``,
    ``F = delta_f rho(s_F) X_F / ||X_F||_2`` and ``rho(s) = (1 - 1e-9) sin^2 s``,
    which makes the search over ``||E|| < delta_e``, ``||F|| < delta_f``
    unconstrained. The worst admissible point of all evaluations wins. A
    local search: a failure to find a violation is evidence, not proof.

    Parameters
    ----------
    K : array_like, (n, 2n)
        Gain of ``u = -K x``.
    spec : PoleClusteringSpec
        Gives ``n_joints``, ``delta_e``, ``delta_f`` and the strip and ``delta`` to report against.
    objective : {"rightmost", "leftmost", "hinf"}
        Maximise max Re eig(A_c), minimise min Re eig(A_c), or maximise ``||T_xw||_inf``.
    starts : int
        Number of starting points, >= 1; the evaluations are shared equally.
    seed : int
        Seed of the random starts, >= 0.
    max_evaluations : int
        Total objective evaluations, >= ``starts`` (an H-inf one costs ~3 ms, an eigenvalue one ~20 us).
    initial : sequence of (E, F)
        Starting perturbations (projected onto the admissible set); at most ``starts`` are used.

    Returns
    -------
    WorstCase
    """
    spec = _spec(spec)
    K = _gain(K, spec)
    if objective not in OBJECTIVES:
        raise InputError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")
    starts = _validate.integer("starts", starts, 1)
    seed = _validate.integer("seed", seed, 0)
    max_evaluations = _validate.integer("max_evaluations", max_evaluations, starts)
    n, rng = spec.n_joints, np.random.default_rng(seed)
    search = _Search(K, spec, objective)
    points = [search.project(*_start_pair(i, pair, n)) for i, pair in enumerate(list(initial)[:starts])]
    points += [search.project(_scale(rng.standard_normal((n, n)), spec.delta_e * rng.uniform()),
                              _scale(rng.standard_normal((n, n)), spec.delta_f * rng.uniform()))
               for _ in range(starts - len(points))]
    try:
        for i, (E, F) in enumerate(points):
            _run_start(search, E, F, (max_evaluations - search.count) // (starts - i), rng)
    except _Stop:
        pass
    value, E, F = search.best
    return _worst_case(K, spec, objective, E, F, search.count, search.sign * value)


def _spec(spec: object) -> PoleClusteringSpec:
    if not isinstance(spec, PoleClusteringSpec):
        raise InputTypeError(f"spec: expected a PoleClusteringSpec, got {type(spec).__name__}")
    return spec


def _gain(K: object, spec: PoleClusteringSpec) -> np.ndarray:
    n = spec.n_joints
    try:
        K = np.array(K, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"K: expected a {n}x{2 * n} array of numbers, got {K!r}") from exc
    if K.shape != (n, 2 * n):
        raise InputError(f"K: expected shape ({n}, {2 * n}) for spec.n_joints = {n}, got {K.shape}")
    if not np.all(np.isfinite(K)):
        raise InputError("K: expected finite entries")
    return K

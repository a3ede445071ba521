"""Robust pole clustering and disturbance rejection, dissertation ch. 4.

For the error dynamics of an n-joint arm under computed torque,
``x = [e; e']``, ``x' = A x + B u + B [0 E] x + B F u + B w`` (eq. 4.8) with
``A = [[0, I], [0, 0]]`` and ``B = [0; I]`` (eq. 4.9), the law
``u = -r B' P x`` (eq. 4.18), with ``P`` the stabilising solution of the
Riccati equation (4.16), places every closed-loop pole in the vertical strip
``-alpha2 < Re s < -alpha1`` and keeps ``||T_xw||_inf <= delta`` for every
perturbation with ``||E|| < delta_e`` and ``||F|| < delta_f`` (eq. 4.7),
provided the scalars satisfy (4.15) and ``r`` satisfies (4.19).

The design depends only on the number of joints and the spec; the arm enters
through the bounds ``delta_e`` and ``delta_f``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..errors import InfeasibleSpec, InputError
from .. import _validate
from ..lti.hinf import hinf_norm

R_MIN = 0.5
"""Smallest admissible gain parameter, first condition of eq. (4.19)."""


@dataclass(frozen=True)
class PoleClusteringSpec:
    """What the robust design must guarantee.

    Parameters
    ----------
    n_joints : int
        Number of joints (the state has ``2 n_joints`` entries).
    delta_f : float
        Bound on ``||F||`` (eq. 4.7; printed there as delta_tau), in (0, 1).
    delta_e : float
        Bound on ``||E||``, 1/s, > 0.
    delta : float
        Required bound on ``||T_xw||_inf`` (eq. 4.13), > 0.
    alpha1, alpha2 : float
        The strip ``-alpha2 < Re s < -alpha1`` (eq. 4.12), ``0 <= alpha1 < alpha2``.
    epsilon1, epsilon2 : float or None
        Adjustable scalars of (4.15); ``None`` lets :func:`design_pole_clustering`
        choose them.
    r : float or None
        Gain parameter of (4.18)-(4.19); ``None`` lets the design choose it.
    Q : float, sequence or matrix
        Weight of (4.16): a scalar ``q`` means ``q I``, a sequence a diagonal;
        symmetric positive semidefinite.
    """

    n_joints: int
    delta_f: float
    delta_e: float
    delta: float
    alpha1: float
    alpha2: float
    epsilon1: float | None = None
    epsilon2: float | None = None
    r: float | None = None
    Q: object = 1.0
    Q_matrix: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.n_joints, bool) or not isinstance(self.n_joints, (int, np.integer)) or self.n_joints < 1:
            raise InputError(f"n_joints: expected an integer >= 1, got {self.n_joints!r}")
        _validate.number_in("delta_f", self.delta_f, 0.0, 1.0)
        _validate.positive_number("delta_e", self.delta_e)
        _validate.positive_number("delta", self.delta)
        alpha1 = _validate.positive_number("alpha1", self.alpha1, allow_zero=True)
        alpha2 = _validate.finite_number("alpha2", self.alpha2)
        if alpha2 <= alpha1:
            raise InputError(f"alpha2: expected a number > alpha1 = {alpha1:g}, got {alpha2!r}")
        for name in ("epsilon1", "epsilon2", "r"):
            if getattr(self, name) is not None:
                _validate.positive_number(name, getattr(self, name))
        object.__setattr__(self, "Q_matrix", _q_matrix(self.Q, 2 * self.n_joints))

    @property
    def epsilon1_bound(self) -> float:
        """Upper bound of epsilon1 in (4.15): ``(1 - delta_f) / delta_e``."""
        return (1.0 - self.delta_f) / self.delta_e

    def epsilon2_bound(self, epsilon1: float) -> float:
        """Upper bound of epsilon2 for a given epsilon1.

        (4.15) prints ``(1 - delta_f - epsilon1 delta_e) / delta``; the Riccati
        equation (4.16) further needs its quadratic coefficient
        ``1 - delta_f - epsilon1 delta_e - epsilon2 / delta`` to be positive,
        i.e. ``epsilon2 < delta (1 - delta_f - epsilon1 delta_e)``. Both hold
        below the smaller of the two.
        """
        slack = 1.0 - self.delta_f - epsilon1 * self.delta_e
        return min(slack / self.delta, slack * self.delta)


def _q_matrix(Q: object, size: int) -> np.ndarray:
    arr = np.asarray(Q, dtype=float) if not isinstance(Q, (int, float)) else np.asarray(float(Q))
    if arr.ndim == 0:
        arr = float(_validate.positive_number("Q", float(arr), allow_zero=True)) * np.eye(size)
    elif arr.ndim == 1:
        arr = np.diag(_validate.finite_vector("Q", arr, size))
    elif arr.shape != (size, size):
        raise InputError(f"Q: expected a scalar, {size} diagonal entries or a {size}x{size} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("Q: expected finite entries")
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=0.0):
        raise InputError("Q: expected a symmetric matrix")
    low = float(np.min(np.linalg.eigvalsh(arr)))
    if low < -1e-12 * max(1.0, float(np.max(np.abs(arr)))):
        raise InputError(f"Q: expected positive semidefinite, got smallest eigenvalue {low:g}")
    return arr


@dataclass(frozen=True)
class PoleClusteringCertificate:
    """Which conditions of the guarantee held, and by what margin.

    Margins are positive when the condition holds. ``alpha2_min`` is the
    smallest ``alpha2`` for which (4.19) holds with this P and r.
    """

    epsilon1_bound: float
    epsilon1_margin: float
    epsilon2_bound: float
    epsilon2_margin: float
    riccati_coefficient: float
    riccati_residual: float
    p_min_eigenvalue: float
    r_margin: float
    lmi_4_19_min_eigenvalue: float
    alpha2_min: float
    alpha2_margin: float
    poles_in_strip: bool
    strip_margin: float
    hinf_norm: float
    hinf_margin: float

    @property
    def holds_4_15(self) -> bool:
        return self.epsilon1_margin > 0 and self.epsilon2_margin > 0 and self.riccati_coefficient > 0

    @property
    def holds_4_19(self) -> bool:
        return self.r_margin >= 0 and self.lmi_4_19_min_eigenvalue > 0

    @property
    def hinf_within_bound(self) -> bool:
        return self.hinf_margin >= 0

    @property
    def holds(self) -> bool:
        """True when the whole guarantee is certified and the nominal loop meets it."""
        return (self.holds_4_15 and self.holds_4_19 and self.p_min_eigenvalue > 0
                and self.poles_in_strip and self.hinf_within_bound)

    def as_dict(self) -> dict[str, float | bool]:
        out: dict[str, float | bool] = dict(self.__dict__)
        out.update(holds_4_15=self.holds_4_15, holds_4_19=self.holds_4_19,
                   hinf_within_bound=self.hinf_within_bound, holds=self.holds)
        return out


@dataclass(frozen=True)
class PoleClusteringDesign:
    """The robust design: gains, closed loop and certificate.

    Attributes
    ----------
    spec : PoleClusteringSpec
        The spec as given.
    epsilon1, epsilon2, r : float
        The values used (chosen by the rule when the spec left them out).
    chosen : tuple of str
        Names of the values chosen by the rule rather than given.
    P : ndarray, (2n, 2n)
        Stabilising solution of eq. (4.16).
    K : ndarray, (n, 2n)
        ``r B' P``, eq. (4.18); the law is ``u = -K [e; e']``.
    A, B : ndarray
        Error dynamics of eq. (4.9).
    closed_loop_poles : ndarray, complex
        Eigenvalues of ``A - B K``, sorted by real part.
    alpha2_prime : float
        The left bound computed by the dissertation's formula after (4.19).
    hinf_norm : float
        ``||(sI - A + BK)^-1 B||_inf`` of the nominal loop.
    certificate : PoleClusteringCertificate
    """

    spec: PoleClusteringSpec
    epsilon1: float
    epsilon2: float
    r: float
    chosen: tuple[str, ...]
    P: np.ndarray
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    closed_loop_poles: np.ndarray
    alpha2_prime: float
    hinf_norm: float
    certificate: PoleClusteringCertificate

    def closed_loop(self):
        """The nominal ``T_xw`` as a python-control ``StateSpace`` (outputs: all states)."""
        import control

        n = self.A.shape[0]
        return control.ss(self.A - self.B @ self.K, self.B, np.eye(n), np.zeros((n, self.B.shape[1])))


def error_dynamics(n_joints: int) -> tuple[np.ndarray, np.ndarray]:
    """``A = [[0, I], [0, 0]]`` and ``B = [0; I]`` of eq. (4.9)."""
    _validate.integer("n_joints", n_joints, 1)
    eye, zero = np.eye(n_joints), np.zeros((n_joints, n_joints))
    return np.block([[zero, eye], [zero, zero]]), np.vstack([zero, eye])


def _check_epsilons(spec: PoleClusteringSpec, epsilon1: float, epsilon2: float) -> None:
    bound1 = spec.epsilon1_bound
    if not 0 < epsilon1 < bound1:
        raise InfeasibleSpec(
            f"epsilon1 = {epsilon1:g} violates (4.15): need 0 < epsilon1 < (1 - delta_f)/delta_e = {bound1:.6g}"
        )
    bound2 = spec.epsilon2_bound(epsilon1)
    if not 0 < epsilon2 < bound2:
        raise InfeasibleSpec(
            f"epsilon2 = {epsilon2:g} violates (4.15)-(4.16): need 0 < epsilon2 < "
            f"min(1, delta^2) (1 - delta_f - epsilon1 delta_e)/delta = {bound2:.6g}"
        )


def riccati_4_16(spec: PoleClusteringSpec, epsilon1: float, epsilon2: float) -> np.ndarray:
    """Stabilising ``P > 0`` of eq. (4.16).

    ``A_a1' P + P A_a1 - gamma P B B' P + (delta_e/epsilon1 + 1/(epsilon2 delta)) I + Q = 0``
    with ``A_a1 = A + alpha1 I`` (eq. 4.17) and
    ``gamma = 1 - delta_f - epsilon1 delta_e - epsilon2/delta``.

    Raises
    ------
    InfeasibleSpec
        If the scalars violate (4.15) or the solution is not positive definite
        in floating point. A failure of the Riccati solver itself is left to
        propagate: it is not bad input.
    """
    _validate.instance("spec", spec, PoleClusteringSpec)
    A_a1, B, constant, R = _riccati_data(spec, epsilon1, epsilon2)
    # With (4.15) holding, gamma > 0, the constant term is positive definite and (A + alpha1 I, B) is
    # controllable, so a stabilising solution exists: a LAPACK failure here is not the spec's fault (an
    # internal error), and is not caught.
    return _positive_definite(scipy.linalg.solve_continuous_are(A_a1, B, constant, R), epsilon1, epsilon2)


def _riccati_data(spec: PoleClusteringSpec, epsilon1: float, epsilon2: float):
    """(4.16)'s ``A + alpha1 I``, ``B``, constant term and ``R = I/gamma``, the scalars checked against (4.15)."""
    _check_epsilons(spec, epsilon1, epsilon2)
    A, B = error_dynamics(spec.n_joints)
    size = A.shape[0]
    gamma = 1.0 - spec.delta_f - epsilon1 * spec.delta_e - epsilon2 / spec.delta
    constant = (spec.delta_e / epsilon1 + 1.0 / (epsilon2 * spec.delta)) * np.eye(size) + spec.Q_matrix
    if not (np.all(np.isfinite(constant)) and np.isfinite(1.0 / gamma)):
        raise InfeasibleSpec(f"(4.16)'s constant term delta_e/epsilon1 + 1/(epsilon2 delta) overflows for "
                             f"epsilon1 = {epsilon1:g}, epsilon2 = {epsilon2:g}")
    return A + spec.alpha1 * np.eye(size), B, constant, np.eye(spec.n_joints) / gamma


def _positive_definite(P: np.ndarray, epsilon1: float, epsilon2: float) -> np.ndarray:
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(P)) or np.min(np.linalg.eigvalsh(P)) <= 0:
        raise InfeasibleSpec(f"(4.16) has no positive definite solution for epsilon1 = {epsilon1:g}, "
                         f"epsilon2 = {epsilon2:g}")
    return P


def _riccati_4_16_search(spec: PoleClusteringSpec, epsilon1: float, epsilon2: float) -> np.ndarray:
    """:func:`riccati_4_16` for the epsilons' search: the stable invariant subspace of the Hamiltonian from its
    ordered real Schur form (Laub 1979), 8x cheaper than SciPy's balanced QZ on these sizes and equal to it to
    ~1e-13 relative; a candidate where it fails (an ill-conditioned basis) goes to SciPy's solver. The chosen
    epsilons' ``P`` is always SciPy's (:func:`riccati_4_16`)."""
    A_a1, B, constant, R = _riccati_data(spec, epsilon1, epsilon2)
    n = A_a1.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    try:
        _, U, stable = scipy.linalg.schur(np.block([[A_a1, -G], [-constant, -A_a1.T]]), sort="lhp")
        if stable != n:
            raise np.linalg.LinAlgError("eigenvalues of the Hamiltonian on the imaginary axis in floating point")
        with np.errstate(all="ignore"):
            return _positive_definite(np.linalg.solve(U[:n, :n].T, U[n:, :n].T).T, epsilon1, epsilon2)
    except (np.linalg.LinAlgError, InfeasibleSpec):
        return riccati_4_16(spec, epsilon1, epsilon2)


def _inverse_sqrt(P: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(P)
    return (V / np.sqrt(w)) @ V.T


def _bracket_4_19(spec: PoleClusteringSpec, P: np.ndarray, r: float, epsilon1: float, shift: np.ndarray) -> np.ndarray:
    """``-A'P - P shift + (delta_e/eps1) I + (2r(1+delta_f) + eps1 delta_e) P B B' P``."""
    A, B = error_dynamics(spec.n_joints)
    PB = P @ B
    return (-A.T @ P - P @ shift + (spec.delta_e / epsilon1) * np.eye(A.shape[0])
            + (2.0 * r * (1.0 + spec.delta_f) + epsilon1 * spec.delta_e) * (PB @ PB.T))


def alpha2_min_4_19(spec: PoleClusteringSpec, P: np.ndarray, r: float, epsilon1: float) -> float:
    """Smallest alpha2 for which the matrix of (4.19) is positive definite.

    (4.19) ``2 alpha2 P + A'P + PA - (delta_e/eps1) I - [2r(1+delta_f) + eps1 delta_e] PBB'P > 0``
    holds iff ``alpha2 > 1/2 lambda_max(P^-1/2 X P^-1/2)`` with ``X`` the
    bracket of :func:`_bracket_4_19` (with ``A``).
    """
    A, _ = error_dynamics(spec.n_joints)
    S = _inverse_sqrt(P)
    return 0.5 * float(np.max(np.linalg.eigvalsh(S @ _bracket_4_19(spec, P, r, epsilon1, A) @ S)))


def alpha2_prime(spec: PoleClusteringSpec, P: np.ndarray, r: float, epsilon1: float) -> float:
    """The dissertation's alpha2' (formula after K in section 4.2), as printed.

    ``alpha1 + 1/2 lambda_max{P^-1/2 [-A'P - P A_a1 + (delta_e/eps1) I
    + (2r(1+delta_f) + eps1 delta_e) PBB'P] P^-1/2}``; note the mixed
    ``A'P`` and ``P A_a1``, which puts it ``alpha1/2`` above :func:`alpha2_min_4_19`.
    """
    A, _ = error_dynamics(spec.n_joints)
    S = _inverse_sqrt(P)
    bracket = _bracket_4_19(spec, P, r, epsilon1, A + spec.alpha1 * np.eye(A.shape[0]))
    return spec.alpha1 + 0.5 * float(np.max(np.linalg.eigvalsh(S @ bracket @ S)))


def _choose_epsilons(spec: PoleClusteringSpec, r: float) -> tuple[float, float]:
    """Minimise alpha2_min over the admissible (epsilon1, epsilon2), each free one only."""

    def unpack(theta: np.ndarray) -> tuple[float, float]:
        frac = 1.0 / (1.0 + np.exp(-theta))  # fractions of the admissible bounds, in (0, 1)
        e1 = spec.epsilon1 if spec.epsilon1 is not None else float(frac[0]) * spec.epsilon1_bound
        e2 = spec.epsilon2 if spec.epsilon2 is not None else float(frac[1]) * spec.epsilon2_bound(e1)
        return e1, e2

    def cost(theta: np.ndarray) -> float:
        e1, e2 = unpack(theta)
        try:
            return alpha2_min_4_19(spec, _riccati_4_16_search(spec, e1, e2), r, e1)
        except InfeasibleSpec:
            return float("inf")

    grid = np.linspace(-3.0, 3.0, 9)
    starts = [np.array([a, b]) for a in grid for b in grid]
    best = min(starts, key=cost)
    import scipy.optimize   # here: a design with its epsilons given (the dissertation's) needs no search

    result = scipy.optimize.minimize(cost, best, method="Nelder-Mead",
                                     options={"xatol": 1e-4, "fatol": 1e-9, "maxiter": 400})
    theta = result.x if result.fun <= cost(best) else best
    return unpack(theta)


def design_pole_clustering(spec: PoleClusteringSpec) -> PoleClusteringDesign:
    """Design the robust pole-clustering law of eqs. (4.15)-(4.19).

    Values the spec leaves out are chosen by a fixed rule:

    * ``r``: 0.5, the smallest value (4.19) admits. The matrix of (4.19)
      decreases as ``r`` grows, so if (4.19) fails at 0.5 it fails for all r.
    * ``epsilon1``, ``epsilon2``: those in the admissible ranges of (4.15)
      minimising ``alpha2_min``, the smallest certifiable left strip bound —
      the gentlest certified design (a 9 x 9 grid over the fractions of each
      bound, then Nelder-Mead).

    Parameters
    ----------
    spec : PoleClusteringSpec

    Returns
    -------
    PoleClusteringDesign

    Raises
    ------
    ValueError
        Naming the violated inequality and its admissible range: (4.15) for
        the scalars, (4.16) when the Riccati equation has no stabilising
        solution, (4.19) when ``r`` or ``alpha2`` cannot be certified.

    References
    ----------
    Dissertation, ch. 4, eqs. (4.1)-(4.19), after Chang and Fu's robust
    pole-clustering design (its ref. [11]).

    Examples
    --------
    >>> spec = PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1,
    ...                           alpha1=0.1, alpha2=2000.0, epsilon1=0.012,
    ...                           epsilon2=0.0015, r=0.6)
    >>> d = design_pole_clustering(spec)
    >>> np.round(d.K[0, [0, 2]], 4)
    array([950.1823, 985.7863])
    """
    _validate.instance("spec", spec, PoleClusteringSpec)
    chosen = tuple(name for name in ("epsilon1", "epsilon2", "r") if getattr(spec, name) is None)
    r = R_MIN if spec.r is None else float(spec.r)
    if r < R_MIN:
        raise InfeasibleSpec(f"r = {r:g} violates (4.19): need r >= {R_MIN}")
    if spec.epsilon1 is not None:
        _check_epsilons(spec, spec.epsilon1, spec.epsilon2 if spec.epsilon2 is not None
                        else 0.5 * spec.epsilon2_bound(spec.epsilon1))
    if spec.epsilon1 is None or spec.epsilon2 is None:
        epsilon1, epsilon2 = _choose_epsilons(spec, r)
    else:
        epsilon1, epsilon2 = float(spec.epsilon1), float(spec.epsilon2)
    P = riccati_4_16(spec, epsilon1, epsilon2)
    a2_min = alpha2_min_4_19(spec, P, r, epsilon1)
    if spec.alpha2 <= a2_min:
        raise InfeasibleSpec(
            f"alpha2 = {spec.alpha2:g} violates (4.19) with r = {r:g}, epsilon1 = {epsilon1:g}, "
            f"epsilon2 = {epsilon2:g}: need alpha2 > {a2_min:.6g}"
            + ("" if "r" in chosen or r == R_MIN else f" (or a smaller r >= {R_MIN})")
        )
    A, B = error_dynamics(spec.n_joints)
    K = r * B.T @ P
    poles = np.linalg.eigvals(A - B @ K)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    norm = hinf_norm(A - B @ K, B)
    certificate = _certify(spec, P, r, epsilon1, epsilon2, poles, norm, a2_min)
    return PoleClusteringDesign(
        spec=spec, epsilon1=epsilon1, epsilon2=epsilon2, r=r, chosen=chosen, P=P, K=K, A=A, B=B,
        closed_loop_poles=poles, alpha2_prime=alpha2_prime(spec, P, r, epsilon1), hinf_norm=norm,
        certificate=certificate,
    )


def riccati_residual(spec: PoleClusteringSpec, P: np.ndarray, epsilon1: float, epsilon2: float) -> float:
    """Relative residual of (4.16): ``||lhs||_F / ||constant term||_F``."""
    A, B = error_dynamics(spec.n_joints)
    size = A.shape[0]
    Aa = A + spec.alpha1 * np.eye(size)
    gamma = 1.0 - spec.delta_f - epsilon1 * spec.delta_e - epsilon2 / spec.delta
    constant = (spec.delta_e / epsilon1 + 1.0 / (epsilon2 * spec.delta)) * np.eye(size) + spec.Q_matrix
    lhs = Aa.T @ P + P @ Aa - gamma * P @ B @ B.T @ P + constant
    return float(np.linalg.norm(lhs) / np.linalg.norm(constant))


def _certify(spec, P, r, epsilon1, epsilon2, poles, norm, a2_min) -> PoleClusteringCertificate:
    A, _ = error_dynamics(spec.n_joints)
    lmi = 2.0 * spec.alpha2 * P - _bracket_4_19(spec, P, r, epsilon1, A)
    real = poles.real
    bound2 = spec.epsilon2_bound(epsilon1)
    return PoleClusteringCertificate(
        epsilon1_bound=spec.epsilon1_bound,
        epsilon1_margin=spec.epsilon1_bound - epsilon1,
        epsilon2_bound=bound2,
        epsilon2_margin=bound2 - epsilon2,
        riccati_coefficient=1.0 - spec.delta_f - epsilon1 * spec.delta_e - epsilon2 / spec.delta,
        riccati_residual=riccati_residual(spec, P, epsilon1, epsilon2),
        p_min_eigenvalue=float(np.min(np.linalg.eigvalsh(P))),
        r_margin=r - R_MIN,
        lmi_4_19_min_eigenvalue=float(np.min(np.linalg.eigvalsh(0.5 * (lmi + lmi.T)))),
        alpha2_min=a2_min,
        alpha2_margin=spec.alpha2 - a2_min,
        poles_in_strip=bool(np.all((real > -spec.alpha2) & (real < -spec.alpha1))),
        strip_margin=float(min(-spec.alpha1 - real.max(), real.min() + spec.alpha2)),
        hinf_norm=norm,
        hinf_margin=spec.delta - norm,
    )

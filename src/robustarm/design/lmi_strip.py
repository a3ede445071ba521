"""Robust strip pole clustering with a robust H-infinity bound, by LMIs (dissertation ch. 4).

Error dynamics under computed torque (eqs. 4.8-4.9): ``x = [e; e']``,
``A = [[0, I], [0, 0]]``, ``B = [0; I]``, law ``u = -K x``, uncertain closed loop
``A_c = A - BK + B E C_e - B F K`` with ``C_e = [0, I]``, ``||E||_2 <= delta_e`` and
``||F||_2 <= delta_f`` (independent full blocks), ``T_xw(s) = (sI - A_c)^-1 B``.
:func:`design_lmi_strip` finds one ``K`` such that for *every* admissible ``(E, F)``
the eigenvalues of ``A_c`` lie in ``-alpha2 < Re s < -alpha1`` (optionally also in the
sector ``|Im s| < -Re s tan(theta)``) and ``||T_xw||_inf < gamma``. With ``X > 0`` and
``Y = -K X`` (so ``K = -Y X^-1``, ``A_c X = AX + BY + B E C_e X + B F Y``) every condition
is an LMI:

* LMI region ``alpha_D + beta_D s + beta_D' conj(s) < 0`` (Chilali and Gahinet 1996):
  ``alpha_D (x) X + beta_D (x) A_c X + beta_D' (x) (A_c X)' < 0``. The strip is
  ``2 alpha1 + s + conj(s) < 0`` and ``-2 alpha2 - s - conj(s) < 0``; the sector is
  ``alpha_D = 0``, ``beta_D = [[sin t, cos t], [-cos t, sin t]]``.
* Bounded-real lemma, ``X = P^-1`` form (Gahinet and Apkarian 1994):
  ``[[A_c X + X A_c', B, X], [B', -gamma I, 0], [X, 0, -gamma I]] < 0``.
* Each uncertain term ``sym(G Delta H)``, ``Delta = E/delta_e`` or ``F/delta_f``
  (``I (x) Delta`` in the 2x2 sector, bounded as one full block), is removed by the
  S-procedure with one ``lambda > 0`` per block and per LMI (Petersen 1987; Chilali,
  Gahinet and Apkarian 1999): ``[[M + (l_e + l_f) G G', H_e', H_f'], [H_e, -l_e I, 0],
  [H_f, 0, -l_f I]] < 0``.

One ``X`` serves every synthesis LMI (quadratic D-stability), so the conditions are
sufficient only. ``gamma`` is then re-minimised for the fixed ``K`` with a Lyapunov
matrix of its own, and every LMI is re-evaluated in float64 with ``Y = -K X``
(:class:`LmiStripCertificate`). cvxpy (Clarabel, SCS) is imported when solving.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleSpec, InputError, InputTypeError
from .. import _validate
from ..lti.hinf import hinf_norm
from ._lmi_blocks import _Data, _brl_lmi, _lmis, _multipliers, _strict, frequency_scale, velocity_selector

OBJECTIVES = ("min_gain", "min_hinf")
"""``min_gain``: minimise a bound on ``||K||_2``; ``min_hinf``: minimise ``gamma``."""
SOLVERS = ("CLARABEL", "SCS")
"""cvxpy solvers tried first; SCS is the fallback when the first one fails."""
STRICTNESS = {"CLARABEL": 1e-8, "SCS": 1e-5}
"""Strict LMIs are solved as ``L <= -STRICTNESS[solver] * rate * tr(X)/2n * I`` in the normalised
coordinates (``rate = 2 alpha2 + delta_e`` there, the scale of the largest LMI). With Clarabel the
float64 re-check then sees relative margins ~1e-8..1e-5, above its residuals (up to ~1e-7 of the
largest LMI in the smallest) and far above round-off; the dissertation's objectives move by
< 1e-3 relative (0.06 % on the gain bound, 2e-5 on gamma). SCS (first order) needs ~1e-5."""
X_FLOOR = 1.0 + 1e-6
"""``min_gain`` imposes ``X >= X_FLOOR I``; the 1e-6 above 1 absorbs the solver's residuals in
``||K||_2^2 <= kappa / lambda_min(X)``."""
ROUND_OFF = 64.0 * np.finfo(float).eps
"""A re-checked matrix counts as negative definite when its largest eigenvalue is below
``-ROUND_OFF * size * ||L||_2``: more than the float64 error of assembling it and of ``eigvalsh``."""
_SOLVER_OPTIONS = {"CLARABEL": {}, "SCS": {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 50_000}}
_SOLVED = ("optimal", "optimal_inaccurate")
_INFEASIBLE = ("infeasible", "infeasible_inaccurate")


@dataclass(frozen=True)
class LmiStripSpec:
    """What the LMI design must guarantee for every admissible ``(E, F)``.

    Parameters
    ----------
    n_joints : int
        Number of joints (the state has ``2 n_joints`` entries).
    delta_e : float
        Bound on ``||E||_2``, 1/s, >= 0 (eq. 4.7).
    delta_f : float
        Bound on ``||F||_2``, in [0, 1) (eq. 4.7; ``delta_f >= 1`` admits ``F = -I``, no control).
    alpha1, alpha2 : float
        The strip ``-alpha2 < Re s < -alpha1`` (eq. 4.12), ``0 <= alpha1 < alpha2``.
    gamma : float or None
        Required bound on the robust ``||T_xw||_inf``, > 0. ``None``: no requirement
        (``min_hinf`` then minimises it unconstrained).
    objective : {"min_gain", "min_hinf"}
        ``min_gain`` minimises ``kappa`` subject to ``X >= I`` and
        ``[[kappa I, Y], [Y', X]] >= 0``, which give ``||K||_2 <= sqrt(kappa)``
        (low torques); ``min_hinf`` minimises ``gamma``.
    sector_angle : float or None
        Half-angle ``theta`` in (0, pi/2) rad of the damping sector
        ``|Im s| < -Re s tan(theta)`` (damping ratio >= cos(theta)); ``None``: none.
    sector_robust : bool
        Require the sector for every admissible ``A_c`` (default) or for ``A - BK`` only.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver tried first.
    """

    n_joints: int
    delta_e: float
    delta_f: float
    alpha1: float
    alpha2: float
    gamma: float | None = None
    objective: str = "min_gain"
    sector_angle: float | None = None
    sector_robust: bool = True
    solver: str = "CLARABEL"

    def __post_init__(self) -> None:
        if isinstance(self.n_joints, bool) or not isinstance(self.n_joints, (int, np.integer)) or self.n_joints < 1:
            raise InputError(f"n_joints: expected an integer >= 1, got {self.n_joints!r}")
        _validate.positive_number("delta_e", self.delta_e, allow_zero=True)
        if not _validate.positive_number("delta_f", self.delta_f, allow_zero=True) < 1.0:
            raise InputError(f"delta_f: expected a number in [0, 1), got {self.delta_f!r}")
        alpha1 = _validate.positive_number("alpha1", self.alpha1, allow_zero=True)
        if _validate.finite_number("alpha2", self.alpha2) <= alpha1:
            raise InputError(f"alpha2: expected a number > alpha1 = {alpha1:g}, got {self.alpha2!r}")
        if self.gamma is not None:
            _validate.positive_number("gamma", self.gamma)
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective: expected one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        if self.sector_angle is not None:
            _validate.number_in("sector_angle", self.sector_angle, 0.0, math.pi / 2)
        if not isinstance(self.sector_robust, bool):
            raise InputTypeError(f"sector_robust: expected True or False, got {self.sector_robust!r}")
        if self.solver not in SOLVERS:
            raise InputError(f"solver: expected one of {', '.join(SOLVERS)}, got {self.solver!r}")

    @property
    def strip_text(self) -> str:
        return f"{-self.alpha2:g} < Re s < {-self.alpha1:g}"


@dataclass(frozen=True)
class LmiCheck:
    """One should-be-negative-definite matrix ``L``, re-evaluated in float64.

    ``name``: ``strip_right`` (Re s < -alpha1), ``strip_left`` (Re s > -alpha2), ``sector``,
    ``hinf`` (synthesis bounded-real LMI), ``hinf_analysis`` (the one certifying ``gamma``),
    ``lyapunov`` and ``lyapunov_analysis`` (``-X``). ``max_eigenvalue`` is negative when it
    holds; ``scale = ||L||_2``; ``size`` its order.
    """

    name: str
    max_eigenvalue: float
    scale: float
    size: int

    @property
    def margin(self) -> float:
        return -self.max_eigenvalue / self.scale if self.scale > 0 else -math.inf

    @property
    def holds(self) -> bool:
        """Negative definite beyond float64 round-off (see :data:`ROUND_OFF`)."""
        return self.margin > ROUND_OFF * self.size


def _check(name: str, L: np.ndarray) -> LmiCheck:
    L = 0.5 * (L + L.T)
    return LmiCheck(name, float(np.max(np.linalg.eigvalsh(L))), float(np.linalg.norm(L, 2)), L.shape[0])


@dataclass(frozen=True)
class LmiStripCertificate:
    """Every LMI re-checked after the solve, and the nominal loop.

    Margins are positive when the condition holds.
    """

    checks: tuple[LmiCheck, ...]
    p_min_eigenvalue: float
    gain_norm: float
    gain_bound: float
    gain_margin: float
    poles_in_strip: bool
    strip_margin: float
    poles_in_sector: bool | None
    nominal_hinf_norm: float
    gamma: float
    hinf_margin: float

    def check(self, name: str) -> LmiCheck:
        """The check called ``name`` (``KeyError`` if that LMI was not part of the design)."""
        for item in self.checks:
            if item.name == name:
                return item
        raise KeyError(name)

    @property
    def lmis_hold(self) -> bool:
        return all(item.holds for item in self.checks)

    @property
    def holds(self) -> bool:
        """True when every LMI is certified, ``P = X^-1 > 0``, ``||K|| <= gain_bound``
        and the nominal loop meets the strip, the sector and ``gamma``."""
        return (self.lmis_hold and self.p_min_eigenvalue > 0 and self.gain_margin >= 0
                and self.poles_in_strip and self.poles_in_sector is not False and self.hinf_margin >= 0)

    def as_dict(self) -> dict[str, object]:
        out: dict[str, object] = {k: v for k, v in self.__dict__.items() if k != "checks"}
        for item in self.checks:
            out[f"{item.name}_max_eigenvalue"] = item.max_eigenvalue
            out[f"{item.name}_margin"] = item.margin
        out.update(lmis_hold=self.lmis_hold, holds=self.holds)
        return out


@dataclass(frozen=True)
class LmiDesign:
    """The LMI design: gain, LMI variables, nominal closed loop and certificate.

    Attributes
    ----------
    spec : LmiStripSpec
    K : ndarray, (n, 2n)
        The law is ``u = -K [e; e']``; ``K = -Y X^-1``.
    X, Y : ndarray
        Common Lyapunov matrix (``P = X^-1``) and ``Y = -K X`` of the synthesis.
    multipliers, analysis_multipliers : dict of str to float
        S-procedure multipliers ``"<lmi>_e"``, ``"<lmi>_f"`` of the normalised LMIs.
    gamma : float
        Certified bound on ``||T_xw||_inf`` for all admissible ``(E, F)``: the smaller of the
        analysis LMI's (``K`` fixed, Lyapunov matrix ``X_analysis``) and the synthesis LMI's
        (``synthesis_gamma``, common ``X``); ``inf`` if neither passes the re-check (no claim).
    synthesis_gamma : float or None
    X_analysis : ndarray or None
    gain_bound : float
        Certified bound on ``||K||_2``: ``sqrt(kappa)`` for ``min_gain``, ``||K||_2`` otherwise.
    omega : float
        Frequency scale of the normalised coordinates (:func:`frequency_scale`), 1/s.
    A, B, closed_loop_poles, nominal_hinf_norm
        Error dynamics (4.9), eigenvalues of ``A - BK`` by real part, its ``||T_xw||_inf``.
    solver, status, attempts : str, str, tuple of str
        The solver of the design, its status (``optimal_inaccurate`` is kept: the certificate
        decides) and ``"SOLVER: status"`` of every synthesis attempt.
    solve_time : float
        Wall-clock seconds of synthesis and analysis, cvxpy's compilation included.
    certificate : LmiStripCertificate
    """

    spec: LmiStripSpec
    K: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    multipliers: dict
    gamma: float
    synthesis_gamma: float | None
    X_analysis: np.ndarray | None
    analysis_multipliers: dict
    gain_bound: float
    omega: float
    A: np.ndarray
    B: np.ndarray
    closed_loop_poles: np.ndarray
    nominal_hinf_norm: float
    solver: str
    status: str
    attempts: tuple[str, ...]
    solve_time: float
    certificate: LmiStripCertificate

    def closed_loop(self, E: np.ndarray | None = None, F: np.ndarray | None = None) -> np.ndarray:
        """``A_c = A - BK + B E C_e - B F K`` for one perturbation (zero by default)."""
        n = self.spec.n_joints
        E = np.zeros((n, n)) if E is None else np.asarray(E, dtype=float)
        F = np.zeros((n, n)) if F is None else np.asarray(F, dtype=float)
        return self.A - self.B @ self.K + self.B @ E @ velocity_selector(n) - self.B @ F @ self.K


def _synthesis(cp, spec: LmiStripSpec, d: _Data, *, regions=None, with_hinf=None, objective=True):
    """The normalised synthesis problem; ``regions``/``with_hinf``/``objective`` pick a subset for diagnosis."""
    N, n = d.B.shape
    X, Y = cp.Variable((N, N), symmetric=True, name="X"), cp.Variable((n, N), name="Y")
    with_hinf = (spec.objective == "min_hinf" or spec.gamma is not None) if with_hinf is None else with_hinf
    gamma = None
    if with_hinf:
        gamma = cp.Variable(name="gamma") if spec.objective == "min_hinf" else d.omega * spec.gamma
    names = [r[0] for r in d.regions() if r[3]] + (["hinf"] if with_hinf else [])
    lams = _multipliers(cp, names, d)
    keep = set(regions or [r[0] for r in d.regions()]) | {"hinf"}
    strictness = cp.Parameter(nonneg=True, name="strictness")
    cons = [X >> 0] + [_strict(cp, d, L, X, strictness)
                       for name, L in _lmis(cp.bmat, d, X, Y, gamma, lams).items() if name in keep]
    kappa = cp.Variable(name="kappa")
    if spec.objective == "min_hinf" and with_hinf and spec.gamma is not None:
        cons.append(gamma <= d.omega * spec.gamma)
    if not objective:  # feasibility: the region LMIs are homogeneous, so X~ >= I loses nothing
        cons += [] if with_hinf else [X >> np.eye(N)]
        goal = cp.Minimize(0)
    elif spec.objective == "min_gain":  # X = D X~ D >= X_FLOOR I, K X K' <= omega^4 kappa~
        cons += [X >> X_FLOOR * np.diag(1.0 / d.scale**2), cp.bmat([[kappa * np.eye(n), Y], [Y.T, X]]) >> 0]
        goal = cp.Minimize(kappa)
    else:  # gamma~ * rate/omega = gamma * (2 alpha2 + delta_e): O(1); raw gamma ~ 1e-3 stops Clarabel early
        goal = cp.Minimize(gamma * (d.rate / d.omega))
    return cp.Problem(goal, cons), X, Y, gamma, kappa, lams


def _solve(cp, problem, first: str) -> tuple[str, str, list[str]]:
    """Solve with ``first``, falling back to SCS when it fails; ``(solver, status, attempts)``."""
    attempts: list[str] = []
    name, status = first, "not solved"
    strictness = [p for p in problem.parameters() if p.name() == "strictness"]
    for name in [first] + [s for s in ("SCS",) if s != first]:
        for p in strictness:
            p.value = STRICTNESS[name]
        try:
            with warnings.catch_warnings():  # "solution may be inaccurate": the status says so
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=name, **_SOLVER_OPTIONS[name])
            status = str(problem.status)
        except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
            status = f"solver_error ({type(exc).__name__})"
        attempts.append(f"{name}: {status}")
        if status in _SOLVED or status == "infeasible":
            break
    return name, status, attempts


def _value(x) -> float | np.ndarray:
    return np.asarray(x.value, dtype=float) if x.ndim else float(x.value)


def _infeasible_region(cp, spec: LmiStripSpec, d: _Data) -> str | None:
    """The message for the first of strip, strip + sector that the solver proves infeasible, if any."""
    unc = f"with delta_f = {spec.delta_f:g}, delta_e = {spec.delta_e:g}"
    strip = f"the poles of every admissible A_c in {spec.strip_text}"
    stages = [(["strip_right", "strip_left"], f"no gain places {strip} {unc}")]
    if spec.sector_angle is not None:
        whose = "" if spec.sector_robust else " (those of A - BK)"
        stages.append((None, f"no gain places {strip} and in the sector |Im s| < -Re s tan({spec.sector_angle:g})"
                             f"{whose} {unc}"))
    for regions, message in stages:
        problem = _synthesis(cp, spec, d, regions=regions, with_hinf=False, objective=False)[0]
        _, status, _ = _solve(cp, problem, spec.solver)
        if status in _INFEASIBLE:
            return f"{message} (quadratic D-stability LMIs; solver: {status})"
    return None


def _diagnose(cp, spec: LmiStripSpec, d: _Data, attempts: list[str]) -> Exception:
    """A ValueError naming the first requirement that cannot be met (RuntimeError if none is found)."""
    message = _infeasible_region(cp, spec, d)
    if message is not None:
        return InfeasibleSpec(message)
    if spec.gamma is not None:
        return InfeasibleSpec(f"no gain keeps ||T_xw||_inf <= gamma = {spec.gamma:g} for every admissible A_c while "
                          f"placing its poles in {spec.strip_text} with delta_f = {spec.delta_f:g}, delta_e = "
                          f"{spec.delta_e:g} (bounded-real and D-stability LMIs with a common Lyapunov matrix; "
                          f"solver: {attempts[-1]})")
    return RuntimeError(f"the LMI solvers reported infeasibility ({'; '.join(attempts)}) although every "
                        "requirement is feasible on its own: numerical trouble")


def design_lmi_strip(spec: LmiStripSpec) -> LmiDesign:
    """Robust strip (and sector) pole clustering with a robust H-infinity bound, by LMIs.

    Parameters
    ----------
    spec : LmiStripSpec

    Returns
    -------
    LmiDesign
        ``K`` with ``u = -K x``; ``certificate.holds`` says whether the float64
        re-check confirms every LMI.

    Raises
    ------
    ValueError
        When the solver proves the LMIs infeasible, naming the requirement that
        could not be met (the strip, the sector, or ``gamma``). The LMIs are only
        sufficient: this means "not certifiable with a common Lyapunov matrix".
    RuntimeError
        When no solver returns a solution or a consistent infeasibility proof.

    Notes
    -----
    The LMIs are solved in the coordinates of :func:`frequency_scale`; ``K``, ``X``,
    ``Y`` and ``gamma`` are returned in the original ones. With ``alpha1 = 0`` the
    ``min_gain`` optimum has poles arbitrarily close to the imaginary axis (only the
    strictness margin keeps them off) and a very large ``gamma``.

    References
    ----------
    M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI
    approach", IEEE TAC 41(3):358-367, 1996. M. Chilali, P. Gahinet, P. Apkarian, "Robust
    pole placement in LMI regions", IEEE TAC 44(12):2257-2270, 1999. P. Gahinet, P. Apkarian,
    "A linear matrix inequality approach to H-infinity control", Int. J. Robust Nonlinear
    Control 4:421-448, 1994. I. R. Petersen, "A stabilization algorithm for a class of
    uncertain linear systems", Syst. Control Lett. 8:351-357, 1987. S. Boyd et al., *Linear
    Matrix Inequalities in System and Control Theory*, SIAM 1994, secs. 5.1, 7.2.
    Dissertation, ch. 4, eqs. (4.7)-(4.13).

    Examples
    --------
    >>> d = design_lmi_strip(LmiStripSpec(n_joints=2, delta_e=40.0, delta_f=0.5,
    ...                                   alpha1=0.1, alpha2=2000.0))
    >>> d.certificate.holds
    True
    """
    _validate.instance("spec", spec, LmiStripSpec)
    import cvxpy as cp

    d = _Data.of(spec)
    start = time.perf_counter()
    K, Xs, synthesis_gamma, gain_bound, multipliers, solver, status, attempts = _solve_synthesis(cp, spec, d)
    nominal = hinf_norm(d.A - d.B @ K, d.B)
    gamma, X_a, lams_a, note = _robust_gamma(cp, spec, d, K, nominal, synthesis_gamma)
    elapsed = time.perf_counter() - start
    status = f"{status}; analysis: {note}" if note else status
    X = d.lyapunov(Xs)
    poles = np.linalg.eigvals(d.A - d.B @ K)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    certificate = _certify(spec, d, K, X, synthesis_gamma, multipliers, gamma, X_a, lams_a, gain_bound, poles,
                           nominal)
    if not certificate.lmis_hold and status.startswith("optimal_inaccurate"):
        message = _infeasible_region(cp, spec, d)  # an inaccurate "solution" of an infeasible problem
        if message is not None:
            raise InputError(message)
    return LmiDesign(spec=spec, K=K, X=X, Y=-K @ X, multipliers=multipliers, gamma=gamma,
                     synthesis_gamma=synthesis_gamma, X_analysis=X_a, analysis_multipliers=lams_a,
                     gain_bound=gain_bound, omega=d.omega, A=d.A, B=d.B, closed_loop_poles=poles,
                     nominal_hinf_norm=nominal, solver=solver, status=status, attempts=tuple(attempts),
                     solve_time=elapsed, certificate=certificate)


def _solve_synthesis(cp, spec: LmiStripSpec, d: _Data):
    """``K``, ``X~``, the synthesis gamma, the gain bound, multipliers, solver, status, attempts."""
    problem, X, Y, gamma, kappa, lams = _synthesis(cp, spec, d)
    solver, status, attempts = _solve(cp, problem, spec.solver)
    if status in _INFEASIBLE:
        raise _diagnose(cp, spec, d, attempts)
    if status not in _SOLVED:
        raise RuntimeError(f"the LMI solvers returned no solution: {'; '.join(attempts)}")
    Xs = _value(X)
    Xs = 0.5 * (Xs + Xs.T)
    K = d.gain(-np.linalg.solve(Xs, _value(Y).T).T)
    synthesis_gamma = None if gamma is None else (_value(gamma) if hasattr(gamma, "value") else gamma) / d.omega
    gain_bound = (d.omega**2 * math.sqrt(float(kappa.value)) if spec.objective == "min_gain"
                  else float(np.linalg.norm(K, 2)))
    return K, Xs, synthesis_gamma, gain_bound, {k: float(v.value) for k, v in lams.items()}, solver, status, attempts


def _robust_gamma(cp, spec: LmiStripSpec, d: _Data, K: np.ndarray, nominal: float, synthesis_gamma):
    """Smallest robust gamma certified for the fixed ``K`` (analysis LMI, Lyapunov matrix of its own).

    Returns ``(gamma, X, multipliers, note)`` with ``X`` in the original coordinates, or
    ``(synthesis gamma or inf, None, {}, note)`` when the analysis is no better or fails its
    re-check (as when ``K`` sits on the boundary of robust stability: ``min_gain``, tiny ``alpha1``).
    """
    fallback = math.inf if synthesis_gamma is None else synthesis_gamma
    Ks, N = d.scaled_gain(K), d.A.shape[0]
    X, gamma = cp.Variable((N, N), symmetric=True, name="X_analysis"), cp.Variable(name="gamma")
    lams = _multipliers(cp, ["hinf_analysis"], d)
    L = _brl_lmi(cp.bmat, d, X, -Ks @ X, gamma, lams, "hinf_analysis")
    strictness = cp.Parameter(nonneg=True, name="strictness")
    # gamma / nominal is O(1) (nominal <= gamma); with gamma * rate Clarabel stalls when gamma >> 1/rate.
    problem = cp.Problem(cp.Minimize(gamma / (d.omega * nominal)), [X >> 0, _strict(cp, d, L, X, strictness)])
    _, status, _ = _solve(cp, problem, spec.solver)
    if status not in _SOLVED:
        return fallback, None, {}, status
    Xs, lams = 0.5 * (_value(X) + _value(X).T), {k: float(v.value) for k, v in lams.items()}
    check = _check("hinf_analysis", _brl_lmi(np.block, d, Xs, -Ks @ Xs, float(gamma.value), lams, "hinf_analysis"))
    if not check.holds or np.min(np.linalg.eigvalsh(Xs)) <= 0:
        return fallback, None, {}, f"{status}, not certified (margin {check.margin:.2g})"
    note = "" if status == "optimal" else status
    if float(gamma.value) / d.omega > fallback:
        return fallback, None, {}, note
    return float(gamma.value) / d.omega, d.lyapunov(Xs), lams, note


def _certify(spec, d, K, X, synthesis_gamma, lams, gamma, X_a, lams_a, gain_bound, poles,
             nominal) -> LmiStripCertificate:
    """Re-evaluate every LMI in float64 with ``Y = -K X``, in the normalised coordinates.

    There each LMI is congruent to the original one divided by ``omega > 0``, so it has
    the same inertia, and it is far better conditioned. The coordinate change is a power
    of 2, hence exact.
    """
    Ks = d.scaled_gain(K)
    Xs = X / np.outer(d.scale, d.scale)
    syn = None if synthesis_gamma is None else synthesis_gamma * d.omega
    checks = [_check(name, L) for name, L in _lmis(np.block, d, Xs, -Ks @ Xs, syn, lams).items()]
    checks.append(_check("lyapunov", -Xs))
    if X_a is not None:
        Xas = X_a / np.outer(d.scale, d.scale)
        checks.append(_check("hinf_analysis",
                             _brl_lmi(np.block, d, Xas, -Ks @ Xas, gamma * d.omega, lams_a, "hinf_analysis")))
        checks.append(_check("lyapunov_analysis", -Xas))
    P = np.linalg.inv(X)
    gain_norm = float(np.linalg.norm(K, 2))
    real = poles.real
    in_sector = None
    if spec.sector_angle is not None:
        in_sector = bool(np.all(np.abs(poles.imag) < -real * math.tan(spec.sector_angle)))
    return LmiStripCertificate(
        checks=tuple(checks),
        p_min_eigenvalue=float(np.min(np.linalg.eigvalsh(0.5 * (P + P.T)))),
        gain_norm=gain_norm, gain_bound=gain_bound, gain_margin=gain_bound - gain_norm,
        poles_in_strip=bool(np.all((real > -spec.alpha2) & (real < -spec.alpha1))),
        strip_margin=float(min(-spec.alpha1 - real.max(), real.min() + spec.alpha2)),
        poles_in_sector=in_sector, nominal_hinf_norm=nominal, gamma=gamma,
        hinf_margin=gamma - nominal,
    )

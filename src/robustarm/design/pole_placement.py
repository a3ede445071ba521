"""State feedback by pole placement, dissertation ch. 3, and its multi-input form.

For ``x' = A x + B u``, ``y = C x``, the law ``u = -K x`` puts the
eigenvalues of ``A - B K`` at the requested poles. With one input ``K`` is
unique and any pole may repeat; with ``m > 1`` inputs (``B`` of full column
rank) the freedom left is the closed-loop eigenvectors, which the robust
method spends on conditioning (below). The dissertation
derives ``K`` through the controllable canonical form (eqs. 3.3-3.8):
``z = T^-1 x`` with ``T = W_c M`` (``W_c = [B, AB, ..., A^(n-1) B]``, ``M`` the
Hankel matrix of the open-loop coefficients) gives the companion form
``A_z = T^-1 A T`` with last row ``-[a_n, ..., a_1]`` and ``B_z = [0 ... 0 1]'``;
with ``det(sI - A) = s^n + a_1 s^(n-1) + ... + a_n`` and the requested
``prod(s - p_i) = s^n + alpha_1 s^(n-1) + ... + alpha_n``,

    K_z = [alpha_n - a_n, ..., alpha_1 - a_1],    K = K_z T^-1.

Ackermann's formula ``K = [0 ... 0 1] W_c^-1 phi(A)``, ``phi(s) = prod(s - p_i)``,
is the same gain with the open-loop coefficients eliminated.

Integral action (eq. 3.20) appends ``x_N' = C x - r`` (sign convention: the
integrator integrates output minus reference) and places ``n + 1`` poles of

    [x; x_N]' = [[A, 0], [C, 0]] [x; x_N] + [B; 0] u + [0; -1] r,
    u = -[K, K_e] [x; x_N].

Numerics, on the CTMS DC-motor model (open-loop poles 0, -59 and -1.45e6 1/s,
``cond(W_c)`` ~2e16; ``control.acker`` calls it unreachable, and scipy's
``place_poles`` refuses a pole repeated more than rank(B) times):

* the rank test runs on ``W_c`` with rows *and* columns equilibrated by powers
  of two (rank is invariant under both): condition 6.6 instead of 2e16;
* the open-loop coefficients come from La Budde's recurrence on the
  Hessenberg form, not from eigenvalues: ``numpy.poly(A)`` is accurate only to
  ``eps ||A||`` ~ 3e-10 absolute, which ``alpha - a`` turns into ~1e-3
  relative error in ``K``;
* ``T^-1`` is built row by row as ``[q; qA; ...; qA^(n-1)]``,
  ``q = [0 ... 0 1] W_c^-1`` (equal to ``(W_c M)^-1``), instead of solving with
  ``W_c M``, which costs four digits on CTMS.

The resulting CTMS ``K`` agrees with exact rational arithmetic to a few ulps.
That precision matters: the gain cancels the motor's resistance and back-EMF
(``K ~ [3.24e-7, -0.0274, -4.0]`` for three poles at -10), and rounding it to
four significant figures destabilises the loop.

Multi-input (``method="robust"``, the default when ``B`` has several columns):
robust eigenstructure assignment, ``A - B K = X diag(p) X^-1`` with ``X``
chosen column by column in the subspaces ``ker U_1' (A - p_i I)`` (``B = [U_0,
U_1] [Z; 0]``, QR) to be as orthogonal as possible, so that the placed
poles are insensitive to perturbations of ``A``, ``B`` and ``K``
(Kautsky, Nichols & Van Dooren 1985; Tits & Yang 1996, as
``scipy.signal.place_poles`` implements them). A pole may repeat up to
``m = rank(B)`` times (then the loop is still diagonalisable); complex poles
come in conjugate pairs. Several candidates are computed — SciPy's default
call (Tits-Yang, ``rtol = 1e-3``, 30 sweeps), Tits-Yang run to ``rtol = 1e-10``
(400 sweeps), KNV0 for real poles, each in the given and (``scale=True``) the
equilibrated coordinates, each also with its eigenvectors projected back onto
their exact subspaces and K recomputed (SciPy's K leaves poles ~1e-10 off on
its own test case; refined, to round-off) — and the one with the smallest eigenvector
condition number ``cond_2(X)`` (unit columns, in the given coordinates) among
those that place the poles to ``PLACEMENT_RTOL`` is returned: never worse
conditioned than SciPy's own answer when that places them. The design reports the achieved poles,
their individual condition numbers ``1 / |y_i' x_i|`` and ``cond_2(X)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import warnings

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from ..errors import InputError, InputTypeError

METHODS = ("canonical", "ackermann", "robust")
SINGLE_INPUT_METHODS = ("canonical", "ackermann")
CLUSTER_RTOL = 1e-8
"""Eigenvalues closer than this fraction of ``||A - B K||_F`` count as one repeated eigenvalue; such a
cluster counts as defective (a Jordan block) when its departure from normality exceeds the same fraction
(:func:`eigen_conditioning`)."""
PLACEMENT_RTOL = 1e-6
"""A robust candidate counts as placing the poles when every eigenvalue of its
closed loop is within this relative distance of a requested pole (one-to-one)."""
RANK_RTOL = 1e-10
"""Singular values of the equilibrated controllability matrix below this
fraction of the largest count as zero: beyond it fewer than ~6 digits of K
would survive the inverse, so the pair is numerically uncontrollable."""
CONJUGATE_RTOL = 1e-10
"""Relative distance within which two poles count as a conjugate pair (and an
imaginary part counts as zero)."""
ROUNDING_FIGURES = 4
"""Significant figures of the rounded gain in :class:`RoundingSensitivity`."""
_EQUILIBRATION_SWEEPS = 64


# --------------------------------------------------------------------------- validation


def _matrix(name: str, value: object) -> np.ndarray:
    """A non-empty real 2-D float array with finite entries (1-D is not accepted here)."""
    if np.iscomplexobj(value):
        raise InputTypeError(f"{name}: expected a real matrix, got complex entries")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name}: expected a real matrix, got {value!r}") from exc
    if arr.ndim != 2 or 0 in arr.shape:
        raise InputError(f"{name}: expected a non-empty 2-D array, got shape {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = bad[0]
        raise InputError(f"{name}: expected finite entries, got {float(arr[i, j])!r} at [{i}, {j}]")
    return arr


def _column(name: str, value: object, n: int) -> np.ndarray:
    """A single input or noise column ``(n, 1)``; a 1-D array of length n is accepted."""
    arr = _matrix(name, np.reshape(value, (-1, 1)) if np.ndim(value) == 1 else value)
    if arr.shape[0] != n:
        raise InputError(f"{name}: expected {n} rows (the order of A), got shape {arr.shape}")
    if arr.shape[1] != 1:
        raise InputError(f"{name}: expected a single column, shape ({n}, 1), got shape {arr.shape}")
    return arr


def _row(name: str, value: object, n: int) -> np.ndarray:
    """A single output or gain row ``(1, n)``; a 1-D array of length n is accepted."""
    arr = _matrix(name, np.reshape(value, (1, -1)) if np.ndim(value) == 1 else value)
    if arr.shape[1] != n:
        raise InputError(f"{name}: expected {n} columns (the order of A), got shape {arr.shape}")
    if arr.shape[0] != 1:
        raise InputError(f"{name}: expected a single row, shape (1, {n}), got shape {arr.shape}")
    return arr


def _inputs(name: str, value: object, n: int) -> np.ndarray:
    """An input matrix ``(n, m)`` of full column rank; a 1-D array of length n is one input."""
    arr = _matrix(name, np.reshape(value, (-1, 1)) if np.ndim(value) == 1 else value)
    if arr.shape[0] != n:
        raise InputError(f"{name}: expected {n} rows (the order of A), got shape {arr.shape}")
    m = arr.shape[1]
    if m > n:
        raise InputError(f"{name}: expected at most n = {n} columns (inputs), got shape {arr.shape}")
    s = np.linalg.svd(arr / np.maximum(np.max(np.abs(arr), axis=0), 1e-300), compute_uv=False)
    rank = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
    if rank < m:
        raise InputError(f"{name}: expected full column rank {m} (independent inputs), got rank {rank} "
                         f"(relative singular values [{', '.join(f'{v / max(s[0], 1e-300):.3g}' for v in s)}])")
    return arr


def _outputs(name: str, value: object, n: int) -> np.ndarray:
    """An output matrix ``(p, n)``; a 1-D array of length n is one output."""
    arr = _matrix(name, np.reshape(value, (1, -1)) if np.ndim(value) == 1 else value)
    if arr.shape[1] != n:
        raise InputError(f"{name}: expected {n} columns (the order of A), got shape {arr.shape}")
    return arr


def _square(name: str, value: object) -> np.ndarray:
    arr = _matrix(name, value)
    if arr.shape[0] != arr.shape[1]:
        raise InputError(f"{name}: expected a square matrix, got shape {arr.shape}")
    return arr


def _pair(A: object, B: object) -> tuple[np.ndarray, np.ndarray]:
    """Square ``A`` (n, n) and single-input ``B`` (n, 1)."""
    A = _square("A", A)
    n = A.shape[0]
    if np.ndim(B) == 2 and np.shape(B)[0] == n and np.shape(B)[1] != 1:
        raise InputError(f"B: expected a single input, shape ({n}, 1), got shape {np.shape(B)}")
    return A, _column("B", B, n)


def _system(A: object, B: object) -> tuple[np.ndarray, np.ndarray]:
    """Square ``A`` (n, n) and ``B`` (n, m) of full column rank."""
    A = _square("A", A)
    return A, _inputs("B", B, A.shape[0])


def _poles(value: object, count: int, what: str) -> np.ndarray:
    """Finite poles, ``count`` of them, complex ones in conjugate pairs (made exact)."""
    if isinstance(value, (str, bytes)):
        raise InputTypeError(f"poles: expected a list of numbers, got {value!r}")
    try:
        arr = np.array(value, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"poles: expected a list of numbers, got {value!r}") from exc
    if arr.ndim != 1:
        raise InputError(f"poles: expected a 1-D list, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InputError(f"poles: expected finite entries, got {complex(arr[bad[0]])!r} at [{bad[0]}]")
    if arr.size != count:
        raise InputError(f"poles: expected {count} poles ({what}), got {arr.size}")
    return _conjugate_closed(arr)


def _unpaired(p: complex) -> ValueError:
    return InputError(f"poles: expected complex poles in conjugate pairs, got {complex(p)!r} "
                      f"without its conjugate {complex(np.conj(p))!r}")


def _conjugate_closed(p: np.ndarray) -> np.ndarray:
    out = np.where(np.abs(p.imag) <= CONJUGATE_RTOL * np.abs(p), p.real + 0j, p)
    unmatched = [j for j in range(p.size) if out[j].imag < 0]
    for i in [i for i in range(p.size) if out[i].imag > 0]:
        j = min(unmatched, key=lambda k: abs(out[k] - np.conj(out[i])), default=None)
        if j is None or abs(out[j] - np.conj(out[i])) > CONJUGATE_RTOL * abs(out[i]):
            raise _unpaired(out[i])
        out[j] = np.conj(out[i])
        unmatched.remove(j)
    if unmatched:
        raise _unpaired(out[unmatched[0]])
    return out


def _check_multiplicity(poles: np.ndarray, inputs: int) -> None:
    """Each pole at most ``inputs`` times (within ``CONJUGATE_RTOL``): a diagonalisable loop."""
    for p in poles:
        count = int(np.count_nonzero(np.abs(poles - p) <= CONJUGATE_RTOL * max(abs(p), 1e-300)))
        if count > inputs:
            raise InputError(
                f"poles: expected each pole at most rank(B) = {inputs} times for the robust method, got "
                f"{complex(p) if p.imag else float(p.real)!r} {count} times (the closed loop would need a Jordan "
                "block, which robust assignment cannot give"
                + ("; the single-input method 'canonical' places repeated poles)" if inputs == 1 else ")"))


def _flag(name: str, value: object) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InputTypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


# --------------------------------------------------------------------------- controllability


def controllability_matrix(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``W_c = [B, AB, ..., A^(n-1) B]``, (n, n m) for m inputs."""
    blocks = [np.asarray(B, dtype=float).reshape(A.shape[0], -1)]
    for _ in range(A.shape[0] - 1):
        blocks.append(A @ blocks[-1])
    return np.hstack(blocks)


def _pow2(x: np.ndarray) -> np.ndarray:
    """Nearest power of two of sqrt(x) for x > 0, 1 where x == 0."""
    safe = np.where(x > 0, x, 1.0)
    return np.exp2(np.round(0.5 * np.log2(safe)))


def _equilibrate(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Powers of two ``r, c`` with ``W / r[:, None] / c`` having row and column max |.| near 1.

    Ruiz's iteration (divide each row and column by the square root of its
    largest entry) with factors rounded to powers of two, so that the scaled
    matrix carries no rounding error.
    """
    M = np.abs(W)
    r, c = np.ones(W.shape[0]), np.ones(W.shape[1])
    for _ in range(_EQUILIBRATION_SWEEPS):
        fr = _pow2(M.max(axis=1))
        M = M / fr[:, None]
        fc = _pow2(M.max(axis=0))
        M = M / fc[None, :]
        r, c = r * fr, c * fc
        if np.all(fr == 1.0) and np.all(fc == 1.0):
            break
    return r, c


def _condition(M: np.ndarray) -> float:
    s = np.linalg.svd(M, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


@dataclass(frozen=True)
class Controllability:
    """How controllable a pair is, in raw, scaled and equilibrated coordinates.

    Attributes
    ----------
    rank : int
        Numerical rank of ``W_c``: singular values of the row- and
        column-equilibrated ``W_c`` above ``RANK_RTOL`` times the largest.
    relative_singular_values : ndarray
        Those singular values divided by the largest.
    state_scaling : ndarray, (n,)
        The row factors ``d`` (powers of two): the scaled state is ``x / d``.
    condition : float
        ``cond(W_c)`` as given (2-norm).
    condition_scaled : float
        ``cond(D^-1 W_c)``, the controllability matrix of the scaled realisation.
    condition_equilibrated : float
        ``cond(D^-1 W_c E^-1)`` with the Krylov columns normalised too: what
        the rank test sees (the rank is unchanged; E is no change of state).
    """

    rank: int
    relative_singular_values: np.ndarray
    state_scaling: np.ndarray
    condition: float
    condition_scaled: float
    condition_equilibrated: float


def controllability(A: object, B: object) -> Controllability:
    """Rank and condition of the controllability matrix ``[B, AB, ..., A^(n-1) B]`` of a pair.

    ``B`` may have several columns (full column rank); conditions are
    ``sigma_1 / sigma_n`` of the (n, n m) matrix.

    State scaling: the row factors of a two-sided power-of-two equilibration
    of ``W_c``. Not ``scipy.linalg.matrix_balance``: on CTMS it returns all
    ones (A is already balanced in LAPACK's sense) and it ignores B. Row
    equilibration is within sqrt(n) of the best diagonal row scaling
    (van der Sluis) and takes CTMS from 2.1e16 to 4.8e12; no state scaling
    does much better, as the columns ``A^k B`` grow by the 1.45e6 1/s pole per
    power. Normalising the columns too (rank-preserving) gives 6.6 (15 with
    the integrator), so the rank test at ``RANK_RTOL`` is decisive.

    What the scaling buys for the gain: powers of two make Ackermann's
    formula exactly equivariant (the same K to the bit, CTMS included); the
    canonical form is not (its Householder Hessenberg reduction mixes rows),
    and with state units spanning 1e+-6 the unscaled canonical K can be wrong
    by O(1) where the scaled one is right to ~1e-13. (scipy's YT
    ``place_poles`` is the other way round: fine on the raw CTMS pair, five
    digits worse on the scaled one.)
    """
    A, B = _system(A, B)
    W = controllability_matrix(A, B)
    r, c = _equilibrate(W)
    E = W / r[:, None] / c[None, :]
    s = np.linalg.svd(E, compute_uv=False)
    rel = s / s[0] if s[0] > 0 else np.zeros_like(s)
    return Controllability(rank=int(np.count_nonzero(rel > RANK_RTOL)), relative_singular_values=rel,
                           state_scaling=r, condition=_condition(W), condition_scaled=_condition(W / r[:, None]),
                           condition_equilibrated=_condition(E))


def _require_controllable(info: Controllability, n: int, what: str = "(A, B)") -> None:
    if info.rank < n:
        sv = ", ".join(f"{v:.3g}" for v in info.relative_singular_values)
        raise InputError(
            f"{what}: expected a controllable pair, got rank {info.rank} < n = {n} for the controllability "
            f"matrix [B, AB, ..., A^{n - 1}B] (relative singular values of its equilibrated form: [{sv}]; "
            f"rank tolerance {RANK_RTOL:g})")


# --------------------------------------------------------------------------- the two gains


def characteristic_polynomial(A: object) -> np.ndarray:
    """Coefficients ``[1, a_1, ..., a_n]`` of ``det(sI - A)``, by La Budde's method.

    Hessenberg reduction ``H = Q' A Q`` (scipy), then the recurrence
    ``p_(k+1)(s) = (s - h_kk) p_k(s) - sum_(i<k) h_ik (h_(i+1,i) ... h_(k,k-1)) p_i(s)``
    (0-based, ``p_0 = 1``). When ``A`` is already Hessenberg (CTMS is) no
    rotation mixes its entries and every coefficient is a sum of products of
    them, so small coefficients keep their relative accuracy.
    """
    H = scipy.linalg.hessenberg(_square("A", A))
    polys = [np.ones(1)]
    for k in range(H.shape[0]):
        pk = np.convolve([1.0, -H[k, k]], polys[k])
        product = 1.0
        for i in range(k - 1, -1, -1):
            product *= H[i + 1, i]
            pk[-(i + 1):] -= H[i, k] * product * polys[i]
        polys.append(pk)
    return polys[-1]


def _q_row(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``q = [0 ... 0 1] W_c^-1``: ``q A^k B = 0`` for k < n - 1 and 1 for k = n - 1."""
    n = A.shape[0]
    return np.linalg.solve(controllability_matrix(A, B).T, np.eye(n)[:, -1])


def canonical_transform_inverse(A: object, B: object) -> np.ndarray:
    """``T^-1`` of eqs. (3.3)-(3.8): ``z = T^-1 x`` puts (A, B) in controllable canonical form.

    Built as ``[q; qA; ...; qA^(n-1)]`` with ``q = [0 ... 0 1] W_c^-1``; this
    equals ``(W_c M)^-1`` but avoids forming and solving with ``W_c M``.
    """
    A, B = _pair(A, B)
    _require_controllable(controllability(A, B), A.shape[0])
    return _transform_inverse(A, B)


def _transform_inverse(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    rows = [_q_row(A, B)]
    for _ in range(A.shape[0] - 1):
        rows.append(rows[-1] @ A)
    return np.vstack(rows)


def _alpha(poles: np.ndarray) -> np.ndarray:
    return np.real(np.poly(poles))


def _canonical(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> np.ndarray:
    a = characteristic_polynomial(A)
    K_z = (_alpha(poles)[1:] - a[1:])[::-1]  # [alpha_n - a_n, ..., alpha_1 - a_1]
    return (K_z @ _transform_inverse(A, B)).reshape(1, -1)


def _ackermann(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> np.ndarray:
    q = _q_row(A, B)
    v = q.copy()
    for coefficient in _alpha(poles)[1:]:  # Horner on the row: q phi(A)
        v = v @ A + coefficient * q
    return v.reshape(1, -1)


_GAINS = {"canonical": _canonical, "ackermann": _ackermann}


def canonical_form_gain(A: object, B: object, poles: object) -> np.ndarray:
    """State-feedback gain through the controllable canonical form, eqs. (3.3)-(3.8).

    Parameters
    ----------
    A : array_like, (n, n)
        State matrix, 1/s in the state's units.
    B : array_like, (n, 1) or (n,)
        Input matrix (one input).
    poles : sequence of complex, length n
        Requested closed-loop poles, 1/s; repeated poles allowed, complex poles
        in conjugate pairs.

    Returns
    -------
    ndarray, (1, n)
        ``K`` with ``eig(A - B K) = poles``, input units per state unit, for
        ``u = -K x``. Computed in the coordinates given; see
        :func:`place_state_feedback` for the scaled computation.

    Raises
    ------
    ValueError
        For non-finite entries, mismatched shapes, a multi-input ``B``, a wrong
        pole count, unpaired complex poles or an uncontrollable pair (the
        message gives the rank of the controllability matrix).
    """
    A, B = _pair(A, B)
    poles = _poles(poles, A.shape[0], "the order of A")
    _require_controllable(controllability(A, B), A.shape[0])
    return _canonical(A, B, poles)


def ackermann_gain(A: object, B: object, poles: object) -> np.ndarray:
    """Ackermann's formula ``K = [0 ... 0 1] W_c^-1 phi(A)``, ``phi(s) = prod(s - p_i)``.

    Same parameters, return value and errors as :func:`canonical_form_gain`;
    ``phi(A)`` is applied to the row ``q = [0 ... 0 1] W_c^-1`` by Horner's rule.
    """
    A, B = _pair(A, B)
    poles = _poles(poles, A.shape[0], "the order of A")
    _require_controllable(controllability(A, B), A.shape[0])
    return _ackermann(A, B, poles)


# --------------------------------------------------------------------------- the design


def round_significant(values: np.ndarray, figures: int = ROUNDING_FIGURES) -> np.ndarray:
    """Each entry rounded (in decimal) to ``figures`` significant figures."""
    return np.array([float(f"{v:.{figures - 1}e}") for v in np.ravel(values)]).reshape(np.shape(values))


def _sorted(poles: np.ndarray) -> np.ndarray:
    return poles[np.lexsort((poles.imag, poles.real))]


@dataclass(frozen=True)
class RoundingSensitivity:
    """The closed loop with every entry of K rounded to a few significant figures.

    Attributes
    ----------
    significant_figures : int
    K_rounded : ndarray, (1, n) or (1, n + 1)
    closed_loop_poles : ndarray, complex
        Eigenvalues of the loop with ``K_rounded``, 1/s, sorted by real part.
    max_real_part : float
        Their largest real part, 1/s.
    stable : bool
        ``max_real_part < 0``.
    """

    significant_figures: int
    K_rounded: np.ndarray
    closed_loop_poles: np.ndarray
    max_real_part: float
    stable: bool


@dataclass(frozen=True)
class StateFeedbackDesign:
    """A pole-placement design, its closed loop and how fragile it is.

    Attributes
    ----------
    K : ndarray, (m, n) or (m, n + p)
        Physical-unit gain for ``u = -K x`` (``u = -[K, K_e][x; x_N]`` with
        ``integral``, integrator gains last). CTMS: V/rad, V s/rad, V/A, V/(rad s).
    poles : ndarray, complex
        The requested poles, 1/s, as given (conjugates made exact).
    closed_loop_poles : ndarray, complex
        The achieved poles ``eig(A - B K)`` (or of the augmented loop),
        physical coordinates, sorted by real part.
    closed_loop_poles_scaled : ndarray, complex
        The same from the realisation ``D^-1 (A - B K) D`` the gain was computed in, sorted.
    pole_condition : ndarray
        For each achieved pole (same order), its condition number
        ``1 / |y' x|`` (unit left and right eigenvectors; for a semisimple
        repeated pole the norm of its spectral projector): a perturbation of
        size ``e`` of the loop matrix moves it by up to about ``pole_condition e``.
        ``inf`` for the poles of a Jordan block (a pole repeated with a single
        input), huge but finite when rounding splits the block beyond
        ``CLUSTER_RTOL`` (see :func:`eigen_conditioning`).
    eigenvector_condition : float
        ``cond_2(X)`` of the closed loop's unit eigenvectors (an orthonormal
        basis of each repeated pole's eigenspace), the quantity the robust
        method minimises; a bound on every ``pole_condition``. ``inf`` when
        the loop has a Jordan block, huge when rounding splits one.
    pole_error : float
        The largest distance of an achieved pole from its requested one
        (one-to-one matching), relative to the requested modulus (to the
        largest one for a pole requested at 0).
    method : str
        ``"canonical"``, ``"ackermann"`` or ``"robust"``.
    integral : bool
        Whether the state was augmented with ``x_N' = C x - r`` (eq. 3.20).
    scaling : ndarray
        ``d`` with ``x = diag(d) x_scaled`` (ones when ``scale=False``, or
        when the robust method chose the given coordinates).
    controllability_condition, controllability_condition_scaled : float
        ``cond(W_c)`` raw and of the realisation the gain was computed in.
    controllability_condition_equilibrated : float
        With the Krylov columns normalised too (what the rank test sees).
    rounding_sensitivity : RoundingSensitivity
        The loop with K rounded to ``ROUNDING_FIGURES`` significant figures.
    prefilter : float or None
        ``N`` in ``u = -K x + N r`` for unit DC gain from r to y; None with
        ``integral``, without a single input and output (``C`` None or
        several rows, or several inputs), or when the DC gain without it is 0
        or undefined.
    dc_gain_without_prefilter : float or None
        DC gain from r to y with ``u = -K x + r`` (rad/V for CTMS; the
        dissertation's "steady-state error"); None with ``integral`` or
        without a single input and output.
    dc_gain : float or None
        DC gain from r to y of :meth:`closed_loop`: 1 up to round-off (the
        unfiltered gain when no prefilter exists); None without a single
        input and output.
    A, B : ndarray
        The plant (not augmented).
    C : ndarray or None
        Its outputs, (p, n); None when only K was asked for.
    """

    K: np.ndarray
    poles: np.ndarray
    closed_loop_poles: np.ndarray
    closed_loop_poles_scaled: np.ndarray
    pole_condition: np.ndarray
    eigenvector_condition: float
    pole_error: float
    method: str
    integral: bool
    scaling: np.ndarray
    controllability_condition: float
    controllability_condition_scaled: float
    controllability_condition_equilibrated: float
    rounding_sensitivity: RoundingSensitivity
    prefilter: float | None
    dc_gain_without_prefilter: float | None
    dc_gain: float | None
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray | None

    def closed_loop_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A_cl, B_r, C_y)`` from r to y: prefiltered loop, or the augmented one with ``integral``.

        Raises
        ------
        InputError
            When the design was made without ``C``.
        """
        if self.C is None:
            raise InputError("C: expected the plant's outputs for the closed loop from r to y, got None "
                             "(the design was made for K only)")
        return _loop(self.A, self.B, self.C, self.K, self.integral, self.prefilter)

    def closed_loop(self):
        """The loop from r to y as a python-control ``StateSpace``."""
        import control

        A_cl, B_r, C_y = self.closed_loop_matrices()
        return control.ss(A_cl, B_r, C_y, np.zeros((C_y.shape[0], B_r.shape[1])))


def augment_integral(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``([[A, 0], [C, 0]], [B; 0])`` of eq. (3.20), state ``(x, x_N)``, ``x_N' = C x - r`` (p integrators)."""
    n, p = A.shape[0], C.shape[0]
    return (np.block([[A, np.zeros((n, p))], [C, np.zeros((p, p))]]), np.vstack([B, np.zeros((p, B.shape[1]))]))


def _loop(A, B, C, K, integral: bool, prefilter: float | None):
    if integral:
        Aa, Ba = augment_integral(A, B, C)
        n, p = A.shape[0], C.shape[0]
        return Aa - Ba @ K, np.vstack([np.zeros((n, p)), -np.eye(p)]), np.hstack([C, np.zeros((p, p))])
    return A - B @ K, B * (1.0 if prefilter is None else prefilter), C


def _dc_gain(A_cl: np.ndarray, B_r: np.ndarray, C_y: np.ndarray) -> float:
    """``C_y (-A_cl)^-1 B_r`` of a SISO loop; inf when ``A_cl`` is singular (a closed-loop pole at 0)."""
    try:
        return float((C_y @ np.linalg.solve(-A_cl, B_r))[0, 0])
    except np.linalg.LinAlgError:
        return float("inf")


def _rounding(Aa: np.ndarray, Ba: np.ndarray, K: np.ndarray) -> RoundingSensitivity:
    K_r = round_significant(K, ROUNDING_FIGURES)
    poles = _sorted(np.linalg.eigvals(Aa - Ba @ K_r))
    worst = float(np.max(poles.real))
    return RoundingSensitivity(ROUNDING_FIGURES, K_r, poles, worst, bool(worst < 0))


def _prefilter(A, B, C, K, integral: bool) -> tuple[float | None, float | None]:
    if integral:
        return None, None
    dc = _dc_gain(A - B @ K, B, C)
    return (1.0 / dc if np.isfinite(dc) and dc != 0 else None), dc


# --------------------------------------------------------------------------- conditioning, robust assignment


def pole_error(achieved: object, requested: object) -> float:
    """Largest ``|lambda - p| / |p|`` after the best one-to-one matching (``max |p|`` for ``p = 0``)."""
    achieved, requested = np.asarray(achieved, complex), np.asarray(requested, complex)
    cost = np.abs(achieved[:, None] - requested[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    scale = np.abs(requested[cols])
    scale = np.where(scale > 0, scale, max(float(np.max(np.abs(requested))), 1.0))
    return float(np.max(cost[rows, cols] / scale))


def eigen_conditioning(A_cl: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Eigenvalues sorted by real part, the condition number of each, and ``cond_2(X)``.

    Eigenvalues closer than ``CLUSTER_RTOL * ||A_cl||_F`` form a cluster (a
    repeated eigenvalue). Each cluster is analysed on a complex Schur form
    reordered to put it first (LAPACK ``trsen``),
    ``A_cl = [Q_1, Q_2] [[T_11, T_12], [0, T_22]] [Q_1, Q_2]^H``, so nothing
    depends on the eigenvectors LAPACK happens to return for a repeated
    eigenvalue (for a Jordan block they come out nearly parallel, or not,
    depending on the build).

    Parameters
    ----------
    A_cl : ndarray, (n, n)
        The loop matrix, real or complex.

    Returns
    -------
    values : ndarray, complex, (n,)
        Its eigenvalues (``scipy.linalg.eig``), sorted by real part, then
        imaginary part.
    kappa : ndarray, (n,)
        Each eigenvalue's condition number: the 2-norm of its cluster's
        spectral projector ``P``, ``sqrt(1 + ||R||_2^2)`` with
        ``T_11 R - R T_22 = -T_12`` (Stewart & Sun, *Matrix Perturbation
        Theory*, V.2; LAPACK ``trsen`` returns ``s = 1 / sqrt(1 + ||R||_F^2)``,
        the same for a simple eigenvalue). For a simple eigenvalue this is
        ``1 / |y' x|`` (unit left and right eigenvectors); for a semisimple
        cluster, ``||Y_c||_2`` for any orthonormal basis of its eigenspace
        (``Y_c`` the matching rows of ``X^-1``). Either way a perturbation of
        size ``e`` moves the eigenvalue by up to about ``kappa e``; 1 for a
        normal matrix. ``inf`` for every eigenvalue of a defective cluster
        (see Notes).
    kappa_x : float
        ``cond_2(X)``, ``X`` the unit eigenvectors of the simple eigenvalues
        and, for each semisimple cluster, the orthonormal basis ``Q_1`` of
        its eigenspace: independent of which basis LAPACK returned, and at
        least every ``kappa``. ``inf`` when any cluster is defective (no
        eigenvector basis exists).

    Notes
    -----
    A cluster of ``k`` eigenvalues counts as defective (a Jordan block, e.g.
    a pole repeated with a single input) when the strictly upper triangle
    ``N`` of ``T_11`` exceeds ``CLUSTER_RTOL * ||A_cl||_F`` in Frobenius
    norm. ``||N||_F`` is Henrici's departure from normality of ``A_cl``
    restricted to the cluster's invariant subspace,
    ``sqrt(||T_11||_F^2 - sum |lambda_i|^2)``, the same for every Schur form
    and every orthonormal basis of that subspace. It is 0 for a semisimple
    eigenvalue (the restriction is ``lambda I``) and of the size of the
    nilpotent part for a Jordan block, whatever eigenvectors LAPACK returns.
    Below the tolerance, the perturbation ``Q_1 (mu I - T_11) Q_1^H`` of norm
    ``<= ||N||_F + max |lambda_i - mu|`` (``mu`` the cluster's mean) makes the
    cluster one semisimple eigenvalue: the same resolution as the clustering.
    A Jordan block's own cluster projector is finite (its invariant subspace
    may be well conditioned), but a perturbation ``e`` moves its eigenvalues
    by ``~e^(1/k)``, not ``kappa e``: hence ``inf``. The other clusters keep
    their finite ``kappa``.

    A near-Jordan block that rounding splits by more than the cluster
    tolerance (a triple pole of one input, split by ``~eps^(1/3)``; a double
    one, split by ``~eps^(1/2)``, on either side of it depending on the
    LAPACK build) is a set of simple eigenvalues with huge but finite
    ``kappa`` and ``kappa_x``, ``~(c eps)^(-(k - 1) / k)`` for a ``k``-fold
    block computed with backward error ``c eps ||A_cl||``.
    """
    A_cl = np.asarray(A_cl)
    values, right = scipy.linalg.eig(A_cl)
    order = np.lexsort((values.imag, values.real))
    values, right = values[order], right[:, order]
    n = values.size
    tol = CLUSTER_RTOL * max(float(np.linalg.norm(A_cl)), 1e-300)
    clusters: list[list[int]] = []
    for i, v in enumerate(values):
        home = next((c for c in clusters if abs(values[c[0]] - v) <= tol), None)
        (home.append(i) if home is not None else clusters.append([i]))
    T0, Q0 = scipy.linalg.schur(A_cl.astype(complex), output="complex")
    # Which sorted eigenvalue each diagonal entry of T0 is (one to one: gees and geev round differently).
    rows, cols = scipy.optimize.linear_sum_assignment(np.abs(np.diag(T0)[:, None] - values[None, :]))
    owner = np.empty(n, dtype=int)
    owner[rows] = cols
    X = (right / np.linalg.norm(right, axis=0)).astype(complex)
    kappa = np.full(n, np.inf)
    defective = False
    for c in clusters:
        k = len(c)
        select = np.isin(owner, c).astype(np.int32)
        T, Q, *_, info = scipy.linalg.lapack.ztrsen(select, T0, Q0, job="N")
        if info != 0:  # pragma: no cover - complex reordering cannot fail (ztrexc has no error exit)
            raise np.linalg.LinAlgError(f"ztrsen failed to reorder the Schur form (info = {info})")
        if k > 1:
            X[:, c] = Q[:, :k]   # the cluster's invariant subspace: its eigenspace when semisimple
            if np.linalg.norm(np.triu(T[:k, :k], 1)) > tol:
                defective = True
                continue
        kappa[c] = _projector_norm(T, k)
    kappa_x = float("inf") if defective else _condition(X)
    return values, kappa, kappa_x


def _projector_norm(T: np.ndarray, k: int) -> float:
    """``||P||_2 = sqrt(1 + ||R||_2^2)`` for the leading ``k`` eigenvalues of upper triangular ``T``.

    ``R`` solves ``T_11 R - R T_22 = -T_12`` (LAPACK ``trsyl``), so that
    ``[[I, R], [0, I]]`` block-diagonalises ``T`` and ``P = [[I, -R], [0, 0]]``.
    """
    if k == T.shape[0]:
        return 1.0
    R, scale, _ = scipy.linalg.lapack.ztrsyl(T[:k, :k], T[k:, k:], -T[:k, k:], isgn=-1)
    if scale == 0:
        return float("inf")
    r = float(np.linalg.norm(R, 2)) / scale
    return float(np.sqrt(1.0 + r * r)) if np.isfinite(r) else float("inf")


def _gain_from_eigenvectors(A: np.ndarray, B: np.ndarray, poles: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``K`` with ``(A - B K) X = X diag(poles)``, each column of ``X`` first projected onto its exact subspace.

    With ``B = U_0 Z`` (QR, ``U_1`` the rest) the eigenvector of ``p`` must lie
    in ``ker U_1' (A - p I)``; the iterations leave it ~1e-10 outside, which
    would move the poles by as much. Projecting (an SVD null space per pole)
    and then ``K = Z^-1 U_0' (A - X diag(p) X^-1)`` gives poles to round-off.
    """
    n, m = B.shape
    Q, R = np.linalg.qr(B, mode="complete")
    U0, U1, Z = Q[:, :m], Q[:, m:], R[:m, :]
    X = np.array(X, dtype=complex)
    for i, p in enumerate(poles):
        if m < n:
            null = np.linalg.svd(U1.T @ (A - p * np.eye(n)))[2][n - m:].conj().T   # (n, m) orthonormal
            X[:, i] = null @ (null.conj().T @ X[:, i])
        X[:, i] /= np.linalg.norm(X[:, i])
    M = np.linalg.solve(X.T, (X * poles[None, :]).T).T                        # X diag(p) X^-1
    return np.linalg.solve(Z, U0.T @ (A - M.real))


def _robust_candidates(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> list[np.ndarray]:
    """Gains from SciPy's place_poles (its default call, Tits-Yang run long, KNV0 for real poles), refined."""
    settings = [{}, {"method": "YT", "rtol": 1e-10, "maxiter": 400}]
    if not np.any(poles.imag):
        settings.append({"method": "KNV0", "rtol": 1e-10, "maxiter": 400})
    gains = []
    for kwargs in settings:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # "convergence was not reached": the conditioning is reported instead
            try:
                result = scipy.signal.place_poles(A, B, poles, **kwargs)
                refined = _gain_from_eigenvectors(A, B, np.asarray(result.requested_poles, complex), result.X)
            except (ValueError, np.linalg.LinAlgError):
                continue
        gains += [np.asarray(K, dtype=float) for K in (result.gain_matrix, refined) if np.all(np.isfinite(K))]
    return gains


def _robust(Aa: np.ndarray, Ba: np.ndarray, poles: np.ndarray,
            scalings: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The best-conditioned candidate ``(K, d)`` that places the poles (the most accurate when none does)."""
    best: tuple[tuple[bool, float, float], np.ndarray, np.ndarray] | None = None
    for d in scalings:
        A_s, B_s = Aa * d[None, :] / d[:, None], Ba / d[:, None]
        for K_s in _robust_candidates(A_s, B_s, poles):
            K = K_s / d[None, :]
            A_cl = Aa - Ba @ K
            error = pole_error(np.linalg.eigvals(A_cl), poles)
            fails = error > PLACEMENT_RTOL
            # Conditioning first (to 6 digits: a refined gain and its source tie), then accuracy.
            score = (fails, error if fails else float(f"{eigen_conditioning(A_cl)[2]:.6e}"), error)
            if best is None or score < best[0]:
                best = (score, K, d)
    if best is None:
        raise InputError("poles: expected poles that robust assignment can place, got "
                         f"{np.round(poles, 6).tolist()}; scipy.signal.place_poles refused every candidate")
    return best[1], best[2]


def _resolve_method(method: object, inputs: int) -> str:
    if method is None:
        return "canonical" if inputs == 1 else "robust"
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method: expected one of {list(METHODS)}, got {method!r}")
    if method in SINGLE_INPUT_METHODS and inputs > 1:
        raise InputError(f"method: expected 'robust' for B with {inputs} inputs ({method!r} places a single "
                         f"input), got {method!r}")
    return method


def place_state_feedback(A: object, B: object, C: object = None, poles: object = None, *,
                         method: str | None = None, integral: bool = False,
                         scale: bool = True) -> StateFeedbackDesign:
    """Place the poles of a plant by state feedback (eqs. 3.3-3.8, 3.20; robust assignment for several inputs).

    Parameters
    ----------
    A, B : array_like
        Plant, (n, n) and (n, m) or (n,) with ``B`` of full column rank.
        CTMS: states theta (rad), omega (rad/s), i (A); input V.
    C : array_like or None
        Outputs, (p, n) or (n,); CTMS output theta. Needed with ``integral``
        (one integrator per output) and for the prefilter and the closed loop
        from r to y; None when only K is wanted.
    poles : sequence of complex
        n requested poles, 1/s (n + p with ``integral``); complex ones in
        conjugate pairs. Any pole may repeat with one input and the
        canonical or Ackermann method; up to m times with the robust method.
    method : {None, "canonical", "ackermann", "robust"}
        :func:`canonical_form_gain`, :func:`ackermann_gain` (single input) or
        robust eigenstructure assignment (see the module notes). None: the
        canonical form for one input, robust for several.
    integral : bool
        Augment with ``x_N' = C x - r`` (eq. 3.20) and place n + p poles.
    scale : bool
        Compute the gain for ``x_s = x / d``, ``d`` the power-of-two state
        scaling of :func:`controllability`, and return ``K = K_s / d`` (exact).
        With the robust method, the scaled coordinates are one more candidate.

    Returns
    -------
    StateFeedbackDesign

    Raises
    ------
    InputError
        As :func:`canonical_form_gain`; also for B not of full column rank, a
        single-input method with several inputs, a pole repeated more than m
        times with the robust method, an unknown method, ``integral`` without
        C, or an integrator that makes the pair uncontrollable (a plant zero
        at s = 0).

    Examples
    --------
    >>> J, b, Km, R, L = 3.2284e-6, 3.5077e-6, 0.0274, 4.0, 2.75e-6
    >>> A = [[0, 1, 0], [0, -b / J, Km / J], [0, -Km / L, -R / L]]
    >>> d = place_state_feedback(A, [0, 0, 1 / L], [1, 0, 0], [-10, -10, -10])
    >>> [float(f"{k:.5g}") for k in d.K[0]], d.rounding_sensitivity.stable
    ([3.2402e-07, -0.0274, -3.9999], False)
    """
    A, B = _system(A, B)
    n, m = A.shape[0], B.shape[1]
    C = None if C is None else _outputs("C", C, n)
    method = _resolve_method(method, m)
    integral, scale = _flag("integral", integral), _flag("scale", scale)
    if integral and C is None:
        raise InputError("C: expected the outputs to integrate (integral = True), got None")
    Aa, Ba = augment_integral(A, B, C) if integral else (A, B)
    what = ("the order of A" if not integral else f"the order {n} of A plus the integrator" if C.shape[0] == 1
            else f"the order {n} of A plus {C.shape[0]} integrators")
    if poles is None:
        raise InputError(f"poles: expected {Aa.shape[0]} poles ({what}), got None")
    poles = _poles(poles, Aa.shape[0], what)
    info = controllability(Aa, Ba)
    _require_controllable(info, Aa.shape[0], "(A, B) with the integrator" if integral else "(A, B)")
    if method == "robust":
        _check_multiplicity(poles, m)
        scalings = [np.ones(Aa.shape[0])] + ([info.state_scaling] if scale and np.any(info.state_scaling != 1)
                                             else [])
        K, d = _robust(Aa, Ba, poles, scalings)
        A_s, B_s = Aa * d[None, :] / d[:, None], Ba / d[:, None]
        K_s = K * d[None, :]
    else:
        d = info.state_scaling if scale else np.ones(Aa.shape[0])
        A_s, B_s = Aa * d[None, :] / d[:, None], Ba / d[:, None]
        K_s = _GAINS[method](A_s, B_s, poles)
        K = K_s / d[None, :]
    achieved, kappa, kappa_x = eigen_conditioning(Aa - Ba @ K)
    siso = m == 1 and C is not None and C.shape[0] == 1
    prefilter, dc_open = _prefilter(A, B, C, K, integral) if siso else (None, None)
    return StateFeedbackDesign(
        K=K, poles=poles, closed_loop_poles=achieved,
        closed_loop_poles_scaled=_sorted(np.linalg.eigvals(A_s - B_s @ K_s)), pole_condition=kappa,
        eigenvector_condition=kappa_x, pole_error=pole_error(achieved, poles), method=method,
        integral=integral, scaling=d, controllability_condition=info.condition,
        controllability_condition_scaled=_condition(controllability_matrix(A_s, B_s)),
        controllability_condition_equilibrated=info.condition_equilibrated,
        rounding_sensitivity=_rounding(Aa, Ba, K), prefilter=prefilter, dc_gain_without_prefilter=dc_open,
        dc_gain=_dc_gain(*_loop(A, B, C, K, integral, prefilter)) if siso else None, A=A, B=B, C=C)

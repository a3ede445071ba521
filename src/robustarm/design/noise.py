"""Sinusoidal noise under state feedback, dissertation eqs. (3.12)-(3.14).

Two ways the noise ``x_n = a sin(omega t)`` (a scalar signal) can enter a
loop ``u = -K x``:

* **process** noise, (3.12)-(3.13): ``x' = A x + B u + F x_n`` with
  ``u = -K x - K_n x_n``, so ``x' = (A - B K) x + (F - B K_n) x_n``;
* **measurement** noise fed back through K: ``u = -K (x + F x_n)``, so
  ``x' = (A - B K) x - B K F x_n``.

The output is the true ``y = C x`` in both (and an integrator state, if K
has one, integrates the true ``C x - r``). In steady state
``y = a |G(j omega)| sin(omega t + phase)`` with
``G(s) = C (sI - (A - BK))^-1 g`` and ``g`` the noise column above.

The dissertation (3.14) chooses ``K_n`` to make ``F - B K_n`` vanish and
claims ``K_n = 0.02`` does so for ``F = [0.02, -0.035, 0]'``; that holds only
for ``B = [1, 0, 0]'``. With the CTMS ``B = [0, 0, 1/L]'`` the residual
``[0.02, -0.035, -K_n/L]'`` never vanishes and its least-squares minimiser is
``K_n = 0`` (:func:`noise_gain_least_squares`). The CTMS process-noise output
at 100 rad/s is then ~``a |C F| / omega`` = 2e-9 rad almost regardless of the
poles, the leading term of ``(j omega I - A_cl)^-1 = I/(j omega) + A_cl/(j omega)^2 + ...``
(``C A_cl F = F_2`` does not depend on K either).

"Faster poles amplify noise" is a statement about measurement noise, and for
CTMS it depends on where the noise enters. Along the F above at 100 rad/s it
is false: the slow designs cancel R and K_b, so ``K F ~ 0.035 K_b`` drives an
undamped ``(K/JL)/s^3``, and the y amplitude *falls* with pole distance,
from 2.96e-5 rad (poles s {-1,-2,-3}, s = 0.1) to ``a |C F|`` = 2e-7 rad
(s = 1e4). On the angle sensor alone (``F = e1``) it grows as ``k1 ~ s^3``;
and for noise at 1e4 rad/s it grows along F too as the poles approach it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .. import _validate
from .pole_placement import _column, _matrix, _row, _square, augment_integral, place_state_feedback

NOISE_MODELS = ("process", "measurement")


def noise_gain_least_squares(B: object, F: object) -> float | np.ndarray:
    """``K_n = argmin ||F - B K_n||_2 = B^+ F``, the best reading of eq. (3.14).

    Parameters
    ----------
    B : array_like, (n, m) or (n,)
        Input matrix.
    F : array_like, (n, p) or (n,)
        Noise input matrix (p noise signals).

    Returns
    -------
    float or ndarray
        A float for one input and one noise signal, else the (m, p) array
        (minimum-norm solution when ``B`` has dependent columns).
    """
    B = _matrix("B", np.reshape(B, (-1, 1)) if np.ndim(B) == 1 else B)
    F = _matrix("F", np.reshape(F, (-1, 1)) if np.ndim(F) == 1 else F)
    if F.shape[0] != B.shape[0]:
        raise InputError(f"F: expected {B.shape[0]} rows (as B), got shape {F.shape}")
    K_n = np.linalg.lstsq(B, F, rcond=None)[0]
    return float(K_n[0, 0]) + 0.0 if K_n.size == 1 else K_n  # + 0.0: no "-0.0"


def _loop(A: object, B: object, C: object, K: object, F: object):
    """Closed loop ``A_cl`` and the columns the noise enters through.

    ``K`` may carry an integrator gain last (``x_N' = C x - r``, eq. 3.20);
    the loop is then the augmented one and ``F`` gets a zero for ``x_N``.
    Returns ``(A_cl, B, C, K, K_x, F)`` in the (possibly augmented) state.
    """
    A = _square("A", A)
    n = A.shape[0]
    B, C, F = _column("B", B, n), _row("C", C, n), _column("F", F, n)
    K = _matrix("K", np.reshape(K, (1, -1)) if np.ndim(K) == 1 else K)
    if K.shape not in ((1, n), (1, n + 1)):
        raise InputError(f"K: expected shape (1, {n}) or (1, {n + 1}) with an integrator, got shape {K.shape}")
    K_x = K[:, :n]
    if K.shape[1] == n + 1:
        A, B = augment_integral(A, B, C)
        C, F = np.hstack([C, [[0.0]]]), np.vstack([F, [[0.0]]])
    A_cl = A - B @ K
    worst = float(np.max(np.linalg.eigvals(A_cl).real))
    if worst >= 0:
        raise InputError(f"K: expected a stabilising gain (every eigenvalue of A - B K in Re s < 0), "
                         f"got max Re = {worst:.6g}; the noise response has no steady state")
    return A_cl, B, C, K, K_x, F


def _phasors(A, B, C, K, F, omega: float, model: str, K_n: float):
    """Complex amplitudes of y and u per unit noise amplitude at ``omega``."""
    if model not in NOISE_MODELS:
        raise InputError(f"model: expected one of {list(NOISE_MODELS)}, got {model!r}")
    A_cl, B, C, K, K_x, F = _loop(A, B, C, K, F)
    if model == "process":
        g, feedthrough = F - B * K_n, -K_n
    else:
        KF = float((K_x @ F[: K_x.shape[1]])[0, 0])
        g, feedthrough = -B * KF, -KF
    x = np.linalg.solve(1j * omega * np.eye(A_cl.shape[0]) - A_cl, g)
    return complex((C @ x)[0, 0]), complex((-K @ x)[0, 0] + feedthrough)


def _noise_args(omega: object, amplitude: object, K_n: object) -> tuple[float, float, float]:
    return (_validate.positive_number("omega", omega),
            _validate.positive_number("amplitude", amplitude, allow_zero=True), _validate.finite_number("K_n", K_n))


def output_noise_amplitude(A: object, B: object, C: object, K: object, F: object, *, omega: float,
                           amplitude: float, model: str = "process", K_n: float = 0.0) -> float:
    """Steady-state amplitude of ``y = C x`` for ``x_n = amplitude sin(omega t)``.

    Parameters
    ----------
    A, B, C : array_like
        Single-input, single-output plant, (n, n), (n, 1), (1, n).
    K : array_like, (1, n) or (1, n + 1)
        Stabilising gain for ``u = -K x`` (integrator gain last, eq. 3.20).
    F : array_like, (n, 1) or (n,)
        Noise column (eq. 3.12).
    omega : float
        Noise frequency, rad/s, > 0.
    amplitude : float
        Noise amplitude (units of ``x_n``), >= 0.
    model : {"process", "measurement"}
        ``x' = (A - BK) x + (F - B K_n) x_n`` or ``x' = (A - BK) x - B K F x_n``.
    K_n : float
        Noise feedforward gain of the process model (ignored for measurement noise).

    Returns
    -------
    float
        ``amplitude |C (j omega I - (A - BK))^-1 g|``, units of y (rad for CTMS).

    Raises
    ------
    ValueError
        For an unknown model, a non-stabilising K, bad shapes or values.
    """
    omega, amplitude, K_n = _noise_args(omega, amplitude, K_n)
    y, _ = _phasors(A, B, C, K, F, omega, model, K_n)
    return amplitude * abs(y)


def noise_gain_frequency_weighted(A: object, B: object, C: object, K: object, F: object, omega: float) -> float:
    """The real ``K_n`` minimising ``|C (j omega I - (A - BK))^-1 (F - B K_n)|``.

    With ``g_F = G(j omega) F`` and ``g_B = G(j omega) B``, ``|g_F - g_B K_n|^2``
    is a quadratic in real ``K_n`` with minimiser
    ``K_n = Re(conj(g_B) g_F) / |g_B|^2``.

    Parameters
    ----------
    A, B, C, K, F, omega
        As :func:`output_noise_amplitude` (``omega`` in rad/s).

    Returns
    -------
    float
        ``K_n`` in input units per noise unit (V per unit x_n for CTMS).

    Raises
    ------
    ValueError
        When ``g_B = 0`` (``K_n`` has no effect on y at this frequency), or as
        :func:`output_noise_amplitude`.
    """
    omega = _validate.positive_number("omega", omega)
    A_cl, B, C, _, _, F = _loop(A, B, C, K, F)
    g_F, g_B = (C @ np.linalg.solve(1j * omega * np.eye(A_cl.shape[0]) - A_cl, np.hstack([F, B])))[0]
    if g_B == 0:
        raise InputError(f"omega: C (j omega I - (A - BK))^-1 B vanishes at omega = {omega!r}, so K_n has no effect")
    return float((np.conj(g_B) * g_F).real / abs(g_B) ** 2)


@dataclass(frozen=True)
class NoiseAmplificationCurve:
    """Noise amplitudes against pole distance, for the plot of ch. 3.

    Attributes
    ----------
    base_poles : ndarray, complex
    scales : ndarray
        Pole distance factors ``s``; row k uses the poles ``s_k base_poles``.
    poles : ndarray, (k, n), complex
    gains : ndarray, (k, n)
        K placed by :func:`~robustarm.design.pole_placement.place_state_feedback`.
    process_amplitude, measurement_amplitude : ndarray, (k,)
        Steady-state amplitude of y (units of y) under each model (``K_n = 0``).
    process_control_amplitude, measurement_control_amplitude : ndarray, (k,)
        Steady-state amplitude of the control ``u`` (input units) under each model.
    high_frequency_process_amplitude : float
        ``amplitude |C F| / omega``, the pole-independent leading term.
    omega, amplitude : float
    """

    base_poles: np.ndarray
    scales: np.ndarray
    poles: np.ndarray
    gains: np.ndarray
    process_amplitude: np.ndarray
    measurement_amplitude: np.ndarray
    process_control_amplitude: np.ndarray
    measurement_control_amplitude: np.ndarray
    high_frequency_process_amplitude: float
    omega: float
    amplitude: float


def noise_amplification_curve(A: object, B: object, C: object, F: object, base_poles: object, scales: object, *,
                              omega: float, amplitude: float) -> NoiseAmplificationCurve:
    """Output and control noise amplitudes for the poles ``s * base_poles``, s in ``scales``.

    Each design is :func:`place_state_feedback` (canonical form, scaled, no
    integrator); the process model uses ``K_n = 0`` (the least-squares value
    for CTMS).

    Raises
    ------
    ValueError
        For non-positive scales, or as :func:`place_state_feedback` and
        :func:`output_noise_amplitude`.
    """
    omega, amplitude, _ = _noise_args(omega, amplitude, 0.0)
    scales = _validate.positive_vector("scales", scales)
    n = _square("A", A).shape[0]
    C_row, F_col = _row("C", C, n), _column("F", F, n)
    base = np.array(base_poles, dtype=complex)
    rows = {"poles": [], "gains": [], "py": [], "my": [], "pu": [], "mu": []}
    for s in scales:
        design = place_state_feedback(A, B, C, s * base)
        rows["poles"].append(design.poles)
        rows["gains"].append(design.K[0])
        for model, (ky, ku) in {"process": ("py", "pu"), "measurement": ("my", "mu")}.items():
            y, u = _phasors(design.A, design.B, design.C, design.K, F, omega, model, 0.0)
            rows[ky].append(amplitude * abs(y))
            rows[ku].append(amplitude * abs(u))
    return NoiseAmplificationCurve(
        base_poles=base, scales=scales, poles=np.array(rows["poles"]), gains=np.array(rows["gains"]),
        process_amplitude=np.array(rows["py"]), measurement_amplitude=np.array(rows["my"]),
        process_control_amplitude=np.array(rows["pu"]), measurement_control_amplitude=np.array(rows["mu"]),
        high_frequency_process_amplitude=amplitude * abs(float((C_row @ F_col)[0, 0])) / omega,
        omega=omega, amplitude=amplitude)

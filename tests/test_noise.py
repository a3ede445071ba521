"""Noise under state feedback, eqs. (3.12)-(3.14), on the CTMS motor: gains, amplitudes, simulation."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.optimize

from conftest import EXACT, HIGH_FREQUENCY_APPROXIMATION, NOISE_SIMULATION, POLE_INDEPENDENCE
from robustarm.design.noise import (
    noise_amplification_curve, noise_gain_frequency_weighted, noise_gain_least_squares, output_noise_amplitude,
)
from robustarm.design.pole_placement import augment_integral, place_state_feedback

# CTMS "DC Motor Position" (SI units) and the dissertation's noise (3.12)-(3.14).
J, b, KM, R, L = 3.2284e-6, 3.5077e-6, 0.0274, 4.0, 2.75e-6
A = np.array([[0.0, 1.0, 0.0], [0.0, -b / J, KM / J], [0.0, -KM / L, -R / L]])
B = np.array([[0.0], [0.0], [1.0 / L]])
C = np.array([[1.0, 0.0, 0.0]])
F = np.array([[0.02], [-0.035], [0.0]])
OMEGA, AMPLITUDE = 100.0, 1e-5  # x_n = 1e-5 sin(100 t)
SLOW, FAST = [-1.0, -2.0, -3.0], [-10.0, -20.0, -30.0]


def gain(poles) -> np.ndarray:
    return place_state_feedback(A, B, C, poles).K


def simulated_amplitude(A_cl, g, C_y, *, omega=OMEGA, t_final, periods=20, samples=200) -> float:
    """forced_response from rest, then a least-squares sine fit over the last periods."""
    t = np.arange(0.0, t_final, 2 * np.pi / omega / samples)
    response = control.forced_response(control.ss(A_cl, g, C_y, 0), t, AMPLITUDE * np.sin(omega * t))
    late = t >= t[-1] - periods * 2 * np.pi / omega
    basis = np.column_stack([np.sin(omega * t[late]), np.cos(omega * t[late]), np.ones(late.sum())])
    coef = np.linalg.lstsq(basis, np.asarray(response.outputs)[late], rcond=None)[0]
    return float(np.hypot(coef[0], coef[1]))


# --------------------------------------------------------------------------- the noise gain K_n


def test_least_squares_noise_gain_is_zero_for_ctms():
    # B = [0, 0, 1/L] and F = [0.02, -0.035, 0] have disjoint supports: B' F is exactly 0.
    assert noise_gain_least_squares(B, F) == 0.0
    assert noise_gain_least_squares(B[:, 0], F[:, 0]) == 0.0
    # The dissertation's K_n = 0.02 assumed B = [1, 0, 0]'; here it leaves a residual larger than F.
    residual = F - B * 0.02
    np.testing.assert_allclose(residual[:, 0], [0.02, -0.035, -0.02 / L], **EXACT)
    assert np.linalg.norm(residual) > 1e5 * np.linalg.norm(F)
    # With B = [1, 0, 0]' (the dissertation's assumption) 0.02 would cancel the first entry only.
    assert (F - np.array([[1.0], [0.0], [0.0]]) * 0.02)[0, 0] == 0.0


def test_least_squares_noise_gain_is_the_pseudoinverse(rng):
    B_, F_ = rng.normal(size=(5, 2)), rng.normal(size=(5, 3))
    K_n = noise_gain_least_squares(B_, F_)
    assert K_n.shape == (2, 3)
    np.testing.assert_allclose(K_n, np.linalg.pinv(B_) @ F_, rtol=1e-10, atol=1e-12)  # cond(B) ~ 1 * eps
    np.testing.assert_allclose(B_.T @ (F_ - B_ @ K_n), 0.0, atol=1e-12)  # residual orthogonal to range(B)


def test_frequency_weighted_gain_minimises_the_output_amplitude():
    K = gain(FAST)
    K_n = noise_gain_frequency_weighted(A, B, C, K, F, OMEGA)

    def amplitude(k):
        return output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE, K_n=k)

    numeric = scipy.optimize.minimize_scalar(lambda k: amplitude(k) ** 2 / AMPLITUDE**2,
                                             bracket=(-1e-7, 1e-7), tol=1e-12)
    assert K_n == pytest.approx(numeric.x, rel=1e-8)  # Brent on an exact quadratic: measured 1e-16
    assert amplitude(K_n) < 0.6 * amplitude(0.0)     # 1.09e-9 against 2.00e-9 rad
    assert amplitude(K_n) <= min(amplitude(K_n * 1.01), amplitude(K_n * 0.99))


# --------------------------------------------------------------------------- process noise


def test_process_noise_hardly_depends_on_the_poles():
    slow = output_noise_amplitude(A, B, C, gain(SLOW), F, omega=OMEGA, amplitude=AMPLITUDE)
    fast = output_noise_amplitude(A, B, C, gain(FAST), F, omega=OMEGA, amplitude=AMPLITUDE)
    assert abs(fast - slow) / slow < POLE_INDEPENDENCE   # measured 0.2 %
    leading = AMPLITUDE * abs((C @ F)[0, 0]) / OMEGA      # |C F| a / omega = 2e-9 rad
    assert leading == pytest.approx(2e-9, rel=1e-12)
    for value in (slow, fast):
        assert value == pytest.approx(leading, rel=HIGH_FREQUENCY_APPROXIMATION)


@pytest.mark.parametrize(("poles", "t_final"), [(SLOW, 16.0), (FAST, 3.0)])  # slowest pole decayed by > e^-15
def test_process_noise_amplitude_matches_a_time_simulation(poles, t_final):
    K = gain(poles)
    expected = output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE)
    simulated = simulated_amplitude(A - B @ K, F, C, t_final=t_final)
    np.testing.assert_allclose(simulated, expected, **NOISE_SIMULATION)


def test_process_noise_with_the_frequency_weighted_gain_matches_a_time_simulation():
    K = gain(SLOW)
    K_n = noise_gain_frequency_weighted(A, B, C, K, F, OMEGA)
    expected = output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE, K_n=K_n)
    assert expected < 0.1 * output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE)
    np.testing.assert_allclose(simulated_amplitude(A - B @ K, F - B * K_n, C, t_final=16.0), expected,
                               **NOISE_SIMULATION)


# --------------------------------------------------------------------------- measurement noise


def test_measurement_noise_matches_a_time_simulation():
    K = gain(FAST)
    expected = output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE, model="measurement")
    simulated = simulated_amplitude(A - B @ K, -B @ K @ F, C, t_final=3.0)
    np.testing.assert_allclose(simulated, expected, **NOISE_SIMULATION)
    assert 2e-5 < expected < 4e-5  # 2.77e-5 rad: four orders above the process noise


def test_measurement_noise_at_100_rad_s_falls_as_the_poles_move_out():
    # Not "faster poles amplify noise": slow designs cancel R and K_b, so K F ~ 0.035 K_b drives an
    # undamped triple integrator (K/JL)/s^3; fast ones make x follow -F x_n, i.e. y -> -C F x_n.
    scales = [0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 1e4]
    curve = noise_amplification_curve(A, B, C, F, SLOW, scales, omega=OMEGA, amplitude=AMPLITUDE)
    assert np.all(np.diff(curve.measurement_amplitude) < 0)
    assert curve.measurement_amplitude[-1] == pytest.approx(AMPLITUDE * abs((C @ F)[0, 0]), rel=1e-3)
    assert np.all(np.diff(curve.measurement_control_amplitude[:-1]) < 0)


def test_angle_sensor_noise_grows_as_the_cube_of_the_pole_scale():
    # Noise on the measured angle only (F = e1) enters through k1 = alpha_3 J L / K ~ s^3.
    scales = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
    curve = noise_amplification_curve(A, B, C, [1.0, 0.0, 0.0], SLOW, scales, omega=OMEGA, amplitude=AMPLITUDE)
    growth = curve.measurement_amplitude[1:] / curve.measurement_amplitude[:-1]
    # Poles << omega: |y| ~ k1 (K/JL) / omega^3 with k1 ~ s^3, so 2^3 per doubling (to 5 % up to |p| = 12).
    np.testing.assert_allclose(growth[:4], 8.0, rtol=0.05)
    assert np.all(growth > 1.0)


def test_measurement_noise_above_the_noise_frequency_grows_with_pole_distance():
    # The textbook statement holds once the poles pass a (here 1e4 rad/s) noise frequency.
    scales = [10.0, 100.0, 1000.0, 1e4, 1e5]
    curve = noise_amplification_curve(A, B, C, F, SLOW, scales, omega=1e4, amplitude=AMPLITUDE)
    assert np.all(np.diff(curve.measurement_amplitude) > 0)
    assert np.all(np.diff(curve.measurement_control_amplitude) > 0)
    assert curve.measurement_amplitude[-1] > 1e3 * curve.measurement_amplitude[0]


# --------------------------------------------------------------------------- the curve and the API


def test_curve_rows_are_the_single_designs():
    curve = noise_amplification_curve(A, B, C, F[:, 0], SLOW, [1.0, 10.0], omega=OMEGA, amplitude=AMPLITUDE)
    assert curve.poles.shape == curve.gains.shape == (2, 3)
    np.testing.assert_allclose(curve.poles[1], 10.0 * np.array(SLOW), **EXACT)
    np.testing.assert_allclose(curve.gains[1], gain(FAST)[0], **EXACT)
    for i, poles in enumerate((SLOW, FAST)):
        for model, values in (("process", curve.process_amplitude), ("measurement", curve.measurement_amplitude)):
            assert values[i] == output_noise_amplitude(A, B, C, gain(poles), F, omega=OMEGA, amplitude=AMPLITUDE,
                                                       model=model)
    assert curve.high_frequency_process_amplitude == pytest.approx(2e-9, rel=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        curve.omega = 1.0


def test_integral_gain_uses_the_augmented_loop():
    K = place_state_feedback(A, B, C, [-10, -20, -30, -40], integral=True).K
    Aa, Ba = augment_integral(A, B, C)
    Fa, Ca = np.vstack([F, [[0.0]]]), np.hstack([C, [[0.0]]])
    expected = AMPLITUDE * abs((Ca @ np.linalg.solve(1j * OMEGA * np.eye(4) - (Aa - Ba @ K), Fa))[0, 0])
    got = output_noise_amplitude(A, B, C, K, F, omega=OMEGA, amplitude=AMPLITUDE)
    assert got == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("kwargs", "error", "message"), [
    (dict(model="both"), ValueError, r"model: expected one of \['process', 'measurement'\], got 'both'"),
    (dict(omega=0.0), ValueError, r"omega: expected a number > 0, got 0.0"),
    (dict(amplitude=-1.0), ValueError, r"amplitude: expected a number >= 0, got -1.0"),
    (dict(K_n=float("nan")), ValueError, r"K_n: expected a finite number"),
    (dict(F=np.ones(2)), ValueError, r"F: expected 3 rows \(the order of A\), got shape \(2, 1\)"),
    (dict(K=np.ones((1, 5))), ValueError, r"K: expected shape \(1, 3\) or \(1, 4\) with an integrator"),
    (dict(K=[[3.24e-7, -2.74e-2, -4.0]]), ValueError, r"K: expected a stabilising gain .* got max Re = 4.64"),
])
def test_bad_noise_arguments_are_named(kwargs, error, message):
    args = dict(A=A, B=B, C=C, K=gain(FAST), F=F, omega=OMEGA, amplitude=AMPLITUDE) | kwargs
    with pytest.raises(error, match=message):
        output_noise_amplitude(args.pop("A"), args.pop("B"), args.pop("C"), args.pop("K"), args.pop("F"), **args)


def test_frequency_weighted_gain_needs_b_to_reach_the_output():
    A_, B_, C_ = np.diag([-1.0, -2.0]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"vanishes at omega = 100.0, so K_n has no effect"):
        noise_gain_frequency_weighted(A_, B_, C_, np.zeros((1, 2)), np.array([1.0, 1.0]), OMEGA)

"""Pole placement of chapter 3: the CTMS motor, cross-checks, integral action, errors."""

from __future__ import annotations

import dataclasses
import warnings
from fractions import Fraction

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.signal
from hypothesis import assume, given
from hypothesis import strategies as st

from conftest import (
    BAUER_FIKE_FACTOR, CHARPOLY_RTOL, EXACT, GAIN_CROSSCHECK, GAIN_EXACT, PLACE_CROSSCHECK, POLE_RTOL,
    REPEATED_POLE_RTOL, STEADY_STATE,
)
from robustarm.design.pole_placement import (
    ackermann_gain, canonical_form_gain, canonical_transform_inverse, characteristic_polynomial, controllability,
    controllability_matrix, eigen_conditioning, place_state_feedback, round_significant,
)
from robustarm.errors import InputError

# CTMS "DC Motor Position": J kg m^2, b N m s, K N m/A = V s/rad, R ohm, L H.
J, b, KM, R, L = 3.2284e-6, 3.5077e-6, 0.0274, 4.0, 2.75e-6
A = np.array([[0.0, 1.0, 0.0], [0.0, -b / J, KM / J], [0.0, -KM / L, -R / L]])
B = np.array([[0.0], [0.0], [1.0 / L]])
C = np.array([[1.0, 0.0, 0.0]])
METHODS = ("canonical", "ackermann")


def exact_ctms_gain(poles, integral=False) -> np.ndarray:
    """K from the closed-loop characteristic polynomial, in exact rational arithmetic.

    ``det(sI - A + BK) = s^3 + (a + e) s^2 + (a e + c d) s + c k1 / L`` with
    ``a = b/J``, ``c = K/J``, ``e = (R + k3)/L``, ``d = (K + k2)/L``; with the
    integrator one more power of s and the constant ``c k_e / L``.
    """
    alpha = [Fraction(round(float(v.real), 9)) for v in np.poly(poles)[1:]]
    a, c, Lf = Fraction(b) / Fraction(J), Fraction(KM) / Fraction(J), Fraction(L)
    e = alpha[0] - a
    d = (alpha[1] - a * e) / c
    k = [alpha[2] * Lf / c, Lf * d - Fraction(KM), Lf * e - Fraction(R)]
    if integral:
        k.append(alpha[3] * Lf / c)
    return np.array([[float(v) for v in k]])


def relative_pole_errors(computed, requested) -> np.ndarray:
    """|lambda - p| / |p| after the best one-to-one matching."""
    computed, requested = np.asarray(computed, complex), np.asarray(requested, complex)
    cost = np.abs(computed[:, None] - requested[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return cost[rows, cols] / np.abs(requested[cols])


def charpoly_error(computed, requested) -> float:
    want = np.real(np.poly(requested))[1:]
    return float(np.max(np.abs(np.real(np.poly(computed))[1:] - want) / np.abs(want)))


def scaled_loop(design, Aa=A, Ba=B):
    d = design.scaling
    return Aa * d[None, :] / d[:, None] - (Ba / d[:, None]) @ (design.K * d[None, :])


# --------------------------------------------------------------------------- the CTMS gain


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("scale", [True, False])
def test_ctms_triple_pole_gain_is_exact_and_cancels_r_and_back_emf(method, scale):
    design = place_state_feedback(A, B, C, [-10, -10, -10], method=method, scale=scale)
    np.testing.assert_allclose(design.K, exact_ctms_gain([-10, -10, -10]), **GAIN_EXACT)
    np.testing.assert_allclose(design.K, [[3.24e-7, -0.0274, -4.0]], rtol=2e-3)  # the brief's rounded values
    # k2 = -K_b + 8.7e-8 and k3 = -R + 7.95e-5: the loop removes the motor's own damping.
    assert abs(design.K[0, 1] + KM) < 1e-7 and abs(design.K[0, 2] + R) < 1e-4


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("poles", [
    [-1, -2, -3], [-10, -20, -30], [-5 + 5j, -5 - 5j, -20], [-10 - 10j, -30, -10 + 10j], [-100, -200, -300],
])
def test_ctms_distinct_poles_are_placed(method, poles):
    design = place_state_feedback(A, B, C, poles, method=method)
    np.testing.assert_allclose(design.K, exact_ctms_gain(poles), **GAIN_EXACT)
    assert np.max(relative_pole_errors(design.closed_loop_poles_scaled, poles)) < POLE_RTOL
    assert np.max(relative_pole_errors(np.linalg.eigvals(scaled_loop(design)), poles)) < POLE_RTOL
    assert np.max(relative_pole_errors(design.closed_loop_poles, poles)) < POLE_RTOL
    assert np.all(np.diff(design.closed_loop_poles.real) >= 0)  # sorted by real part


@pytest.mark.parametrize("method", METHODS)
def test_ctms_triple_pole_has_the_requested_characteristic_polynomial(method):
    design = place_state_feedback(A, B, C, [-10, -10, -10], method=method)
    assert charpoly_error(design.closed_loop_poles_scaled, [-10] * 3) < CHARPOLY_RTOL
    assert charpoly_error(design.closed_loop_poles, [-10] * 3) < CHARPOLY_RTOL
    # A triple pole itself is only determined to delta**(1/3) (conftest).
    assert np.max(relative_pole_errors(design.closed_loop_poles_scaled, [-10] * 3)) < REPEATED_POLE_RTOL[3]
    assert np.max(relative_pole_errors(design.closed_loop_poles, [-10] * 3)) < REPEATED_POLE_RTOL[3]


def test_ctms_controllability_numbers():
    design = place_state_feedback(A, B, C, [-1, -2, -3])
    assert 1e16 < design.controllability_condition < 1e17          # measured 2.1e16
    assert 1e12 < design.controllability_condition_scaled < 1e13   # rows equilibrated: 4.8e12
    assert design.controllability_condition_equilibrated < 10      # rows and Krylov columns: 6.6
    # The state scaling is a power of two per state, so scaling and unscaling are exact.
    np.testing.assert_array_equal(design.scaling, np.exp2(np.round(np.log2(design.scaling))))
    unscaled = place_state_feedback(A, B, C, [-1, -2, -3], scale=False)
    np.testing.assert_array_equal(unscaled.scaling, np.ones(3))
    assert unscaled.controllability_condition_scaled == unscaled.controllability_condition
    # Raw W_c looks rank deficient at numpy's default tolerance; equilibrated it is rank 3.
    assert np.linalg.matrix_rank(controllability_matrix(A, B)) == 2
    assert controllability(A, B).rank == 3


def test_python_control_needs_the_scaled_realisation():
    with pytest.raises(ValueError, match="not reachable"):
        control.acker(A, B, [-1, -2, -3])
    design = place_state_feedback(A, B, C, [-1, -2, -3])
    d = design.scaling
    K_acker = np.atleast_2d(control.acker(A * d[None, :] / d[:, None], B / d[:, None], [-1, -2, -3])) / d
    np.testing.assert_allclose(K_acker, design.K, **GAIN_EXACT)


@pytest.mark.parametrize("poles", [[-1, -2, -3], [-10, -20, -30], [-5 + 5j, -5 - 5j, -20]])
def test_ctms_agrees_with_python_control_place_on_distinct_poles(poles):
    # scipy's YT place_poles works on the raw CTMS pair (it refuses the triple pole).
    K_place = control.place(A, B, poles)
    np.testing.assert_allclose(place_state_feedback(A, B, C, poles).K, K_place, rtol=PLACE_CROSSCHECK, atol=0.0)
    assert np.max(relative_pole_errors(np.linalg.eigvals(A - B @ K_place), poles)) < POLE_RTOL
    with pytest.raises(ValueError):
        control.place(A, B, [-10, -10, -10])


def test_canonical_transform_gives_the_companion_form(rng):
    A_, B_ = rng.normal(size=(4, 4)), rng.normal(size=(4, 1))
    T_inv = canonical_transform_inverse(A_, B_)
    a = characteristic_polynomial(A_)
    companion = np.vstack([np.eye(4)[1:], -a[1:][::-1]])  # z_k' = z_(k+1), last row -[a_n, ..., a_1]
    np.testing.assert_allclose(T_inv @ A_ @ np.linalg.inv(T_inv), companion, atol=1e-10)  # cond(T) ~ 1e2 * eps
    np.testing.assert_allclose(T_inv @ B_, np.eye(4)[:, [-1]], atol=1e-12)
    np.testing.assert_allclose(a, np.real(np.poly(A_)), rtol=1e-10, atol=1e-12)  # O(1) matrix: both accurate


def test_open_loop_coefficients_are_componentwise_exact():
    # det(sI - A) = s^3 + (b/J + R/L) s^2 + (bR + K^2)/(JL) s; the eigenvalue route loses the small ones.
    exact = [1.0, b / J + R / L, (b * R + KM**2) / (J * L), 0.0]
    np.testing.assert_allclose(characteristic_polynomial(A), exact, rtol=1e-15, atol=0.0)


# --------------------------------------------------------------------------- integral action


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("poles", [[-10, -20, -30, -40], [-1, -2, -3, -4], [-5 + 5j, -5 - 5j, -20, -30]])
def test_integral_action_places_four_poles(method, poles):
    design = place_state_feedback(A, B, C, poles, method=method, integral=True)
    assert design.K.shape == (1, 4) and design.integral
    np.testing.assert_allclose(design.K, exact_ctms_gain(poles, integral=True), **GAIN_EXACT)
    Aa = np.block([[A, np.zeros((3, 1))], [C, np.zeros((1, 1))]])
    Ba = np.vstack([B, [[0.0]]])
    assert np.max(relative_pole_errors(np.linalg.eigvals(scaled_loop(design, Aa, Ba)), poles)) < POLE_RTOL
    assert np.max(relative_pole_errors(design.closed_loop_poles, poles)) < POLE_RTOL
    assert design.prefilter is None and design.dc_gain_without_prefilter is None


def test_integral_quadruple_pole():
    design = place_state_feedback(A, B, C, [-10] * 4, integral=True)
    assert charpoly_error(design.closed_loop_poles, [-10] * 4) < CHARPOLY_RTOL
    assert np.max(relative_pole_errors(design.closed_loop_poles, [-10] * 4)) < REPEATED_POLE_RTOL[4]


def test_integral_action_removes_the_steady_state_error():
    design = place_state_feedback(A, B, C, [-10, -20, -30, -40], integral=True)
    # x_N' = C x - r = 0 at rest forces y = r: the DC gain is 1 up to round-off.
    np.testing.assert_allclose(design.dc_gain, 1.0, **EXACT)
    np.testing.assert_allclose(float(control.dcgain(design.closed_loop())), 1.0, **EXACT)
    t = np.linspace(0.0, 3.0, 3001)  # slowest pole -10: e^-30 left of the transient
    response = control.forced_response(design.closed_loop(), t, np.full_like(t, 2.0))
    np.testing.assert_allclose(response.outputs[-1], 2.0, **STEADY_STATE)


def test_prefilter_gives_unit_dc_gain_and_the_unfiltered_loop_has_3e6():
    design = place_state_feedback(A, B, C, [-10, -10, -10])
    # theta/r = (K/JL) / (s^3 + ... + K k1/(JL)): DC gain 1/k1, so the prefilter is k1.
    assert design.dc_gain_without_prefilter == pytest.approx(1.0 / design.K[0, 0], rel=1e-9)
    assert 3.08e6 < design.dc_gain_without_prefilter < 3.09e6
    assert design.prefilter == pytest.approx(design.K[0, 0], rel=1e-9)
    unfiltered = control.ss(A - B @ design.K, B, C, 0)
    assert float(control.dcgain(unfiltered)) == pytest.approx(design.dc_gain_without_prefilter, rel=1e-9)
    np.testing.assert_allclose(design.dc_gain, 1.0, **EXACT)
    t = np.linspace(0.0, 4.0, 4001)  # triple pole at -10: t^2 e^-40 left
    response = control.forced_response(design.closed_loop(), t, np.ones_like(t))
    np.testing.assert_allclose(response.outputs[-1], 1.0, **STEADY_STATE)


# --------------------------------------------------------------------------- rounding sensitivity


def test_rounding_to_four_figures_destabilises_the_ctms_loop():
    sens = place_state_feedback(A, B, C, [-10, -10, -10]).rounding_sensitivity
    np.testing.assert_array_equal(sens.K_rounded, [[3.240e-7, -2.740e-2, -4.000]])
    # k3 = -4.000 removes R entirely: s^3 + (b/J) s^2 + 0 s + ~1000, unstable by Routh.
    assert not sens.stable and sens.max_real_part > 4.0
    np.testing.assert_allclose(sens.closed_loop_poles, np.sort_complex(np.linalg.eigvals(A - B @ sens.K_rounded)),
                               **EXACT)


def test_rounding_keeps_a_benign_loop_stable():
    double_integrator = np.array([[0.0, 1.0], [0.0, 0.0]])
    design = place_state_feedback(double_integrator, [0.0, 1.0], [1.0, 0.0], [-1, -2])
    np.testing.assert_allclose(design.K, [[2.0, 3.0]], **EXACT)
    assert design.rounding_sensitivity.stable and design.rounding_sensitivity.max_real_part == pytest.approx(-1.0)


def test_round_significant():
    np.testing.assert_array_equal(round_significant(np.array([3.240182e-7, -0.027399913, -3.99992049, 0.0])),
                                  [3.240e-7, -2.740e-2, -4.000, 0.0])


# --------------------------------------------------------------------------- random systems


@st.composite
def single_input_systems(draw):
    """A well-conditioned controllable (A, B) and distinct poles, possibly with a complex pair."""
    n = draw(st.integers(2, 5))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    A_ = rng.normal(size=(n, n))
    A_ /= max(1.0, float(np.max(np.abs(np.linalg.eigvals(A_)))))
    B_ = rng.normal(size=(n, 1))
    assume(np.linalg.cond(controllability_matrix(A_, B_)) < 1e3)
    # Poles on the scale of A (spectral radius <= 1), at least 0.25 apart: the gain stays
    # moderate and the closed-loop eigenvalues well conditioned (gains grow like |p|^n).
    magnitudes = draw(st.lists(st.integers(1, 12), min_size=n, max_size=n, unique=True))
    poles = [-0.25 * m + 0j for m in magnitudes]
    if n >= 3 and draw(st.booleans()):
        im = 0.25 * draw(st.integers(1, 4))
        poles[0], poles[1] = poles[0] + im * 1j, poles[0] - im * 1j
    # Well-conditioned closed-loop eigenvalues (from python-control's gain): the eig error is
    # then <= ~15 kappa eps (1 + ||K||) (measured), far below POLE_RTOL.
    K_ref = np.atleast_2d(control.acker(A_, B_, poles))
    _, left, right = scipy.linalg.eig(A_ - B_ @ K_ref, left=True, right=True)
    assume(np.max(1.0 / np.abs(np.sum(left.conj() * right, axis=0))) < 1e5)
    return A_, B_, np.array(poles)


def normwise(K, reference) -> float:
    return float(np.linalg.norm(np.asarray(K) - reference) / np.linalg.norm(reference))


@given(single_input_systems())
def test_random_systems_agree_with_python_control(system):
    A_, B_, poles = system
    K_can, K_ack = canonical_form_gain(A_, B_, poles), ackermann_gain(A_, B_, poles)
    assert K_can.shape == K_ack.shape == (1, A_.shape[0])
    assert normwise(K_can, K_ack) < GAIN_CROSSCHECK
    assert normwise(np.atleast_2d(control.acker(A_, B_, poles)), K_ack) < GAIN_CROSSCHECK
    # The single-input gain is unique, so YT (control.place) must give the same K for distinct poles.
    assert normwise(control.place(A_, B_, poles), K_ack) < PLACE_CROSSCHECK
    for method in METHODS:
        design = place_state_feedback(A_, B_, np.ones((1, A_.shape[0])), poles, method=method)
        assert np.max(relative_pole_errors(design.closed_loop_poles_scaled, poles)) < POLE_RTOL
        assert np.max(relative_pole_errors(design.closed_loop_poles, poles)) < POLE_RTOL


def test_scaling_rescues_the_canonical_form_on_badly_scaled_states():
    # States in units spanning 1e+-6: the Householder Hessenberg reduction behind the open-loop
    # coefficients is not scaling-invariant; the equilibrated one is (Ackermann is exact either way).
    rng = np.random.default_rng(7)
    unscaled_errors = []
    for _ in range(30):
        A_, B_ = rng.normal(size=(4, 4)), rng.normal(size=(4, 1))
        if np.linalg.cond(controllability_matrix(A_, B_)) > 1e3:
            continue
        poles = [-1.0, -2.0, -3.0, -4.0]
        units = 10.0 ** rng.uniform(-6, 6, size=4)
        A_u, B_u = A_ * units[None, :] / units[:, None], B_ / units[:, None]
        reference = ackermann_gain(A_, B_, poles) * units[None, :]
        scaled = place_state_feedback(A_u, B_u, np.ones((1, 4)), poles)
        np.testing.assert_allclose(scaled.K, reference, rtol=1e-9)  # cond(W_c) < 1e3 times eps, with margin
        assert np.max(relative_pole_errors(scaled.closed_loop_poles, poles)) < POLE_RTOL
        raw = place_state_feedback(A_u, B_u, np.ones((1, 4)), poles, scale=False)
        unscaled_errors.append(np.max(np.abs(raw.K - reference) / np.abs(reference)))
    assert max(unscaled_errors) > 1e-3


# --------------------------------------------------------------------------- the design object


def test_design_is_frozen_and_records_the_request():
    design = place_state_feedback(A, B, C, [-5 - 5j, -20, -5 + 5j], method="ackermann")
    with pytest.raises(dataclasses.FrozenInstanceError):
        design.K = np.zeros((1, 3))
    np.testing.assert_array_equal(design.poles, [-5 - 5j, -20, -5 + 5j])
    assert design.method == "ackermann" and not design.integral
    assert isinstance(design.closed_loop(), control.StateSpace)


def test_one_dimensional_b_and_c_are_accepted():
    a = place_state_feedback(A, B[:, 0], C[0], [-1, -2, -3])
    np.testing.assert_array_equal(a.K, place_state_feedback(A, B, C, [-1, -2, -3]).K)


# --------------------------------------------------------------------------- several inputs

def assert_placed(A_, B_, design, poles):
    """eig(A - B K) (numpy, independent of the design) within the Bauer-Fike bound of the requested poles."""
    K = design.K
    achieved = np.linalg.eigvals(A_ - B_ @ K)
    cost = np.abs(achieved[:, None] - np.asarray(poles, complex)[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    norm = np.linalg.norm(A_, 2) + np.linalg.norm(B_, 2) * np.linalg.norm(K, 2)
    bound = BAUER_FIKE_FACTOR * A_.shape[0] * np.finfo(float).eps * design.eigenvector_condition * norm
    assert np.max(cost[rows, cols]) <= bound, (np.max(cost[rows, cols]), bound)
    # Every pole's own condition is at most cond_2(X) (its projector is a block of X X^-1).
    assert np.all(design.pole_condition <= design.eigenvector_condition * (1 + 1e-12))
    assert design.eigenvector_condition >= 1.0


def scipy_condition(A_, B_, poles) -> float:
    """cond_2(X) of SciPy's own place_poles answer, measured the same way as ours."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K = scipy.signal.place_poles(A_, B_, poles).gain_matrix
    return eigen_conditioning(A_ - B_ @ K)[2]


# scipy/signal/tests/test_ltisys.py, TestPlacePoles (SciPy 1.17), and python-control's statefbk_test.testPlace.
KNV_A = np.array([1.380, -0.2077, 6.715, -5.676, -0.5814, -4.290, 0, 0.6750, 1.067, 4.273, -6.654, 5.893, 0.0480,
                  4.273, 1.343, -2.104]).reshape(4, 4)
KNV_B = np.array([0, 5.679, 1.136, 1.136, 0, 0, -3.146, 0]).reshape(4, 2)
CAR_A = np.array([[0, 7, 0, 0], [0, 0, 0, 7 / 3.0], [0, 0, 0, 0], [0, 0, 0, 0]])
CAR_B = np.array([[0, 0], [0, 0], [1, 0], [0, 1]])
MC_A = np.array([-2148, -2902, -2267, -598, -1722, -1829, -165, -283, -2546, -167, -754, -2285, -543, -1700, -584,
                 -2978, -925, -1300, -1583, -984, -386, -2650, -764, -897, -517, -1598, 2, -1709, -291, -338, -153,
                 -1804, -1106, -1168, -867, -2297], dtype=float).reshape(6, 6)
MC_B = np.array([-108, -374, -524, -1285, -1232, -161, -1204, -672, -637, -15, -483, -23, -931, -780, -1245, -1129,
                 -1290, -1502, -952, -1374, -62, -964, -930, -939, -792, -756, -1437, -491, -1543, -686],
                dtype=float).reshape(6, 5)
BIG_A, BIG_B = np.ones((11, 11)) - np.eye(11), np.ones((11, 10)) - np.diag([1] * 10, 1)[:, 1:]
BIG_A[:6, :6], BIG_B[:6, :5] = MC_A, MC_B
FIVE_A = np.array([0, 7, 0, 0, 0, 0, 0, 7 / 3.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 9]).reshape(5, 5)
FIVE_B = np.array([0, 0, 0, 0, 1, 0, 0, 1, 2, 3]).reshape(5, 2)
SQUARE_B = np.array([0, 5.679, 1.136, 1.136, 0, 0, -3.146, 0, 1, 2, 3, 4, 5, 6, 7, 8], dtype=float).reshape(4, 4)
PLACE_CASES = {
    "scipy real": (KNV_A, KNV_B, [-0.2, -0.5, -5.0566, -8.6659]),
    "scipy real repeated rank(B) times": (KNV_A, KNV_B, [2, 2, 3, 3]),
    "scipy complex car": (CAR_A, CAR_B, [-3, -1, -2 - 1j, -2 + 1j]),
    "scipy near-double pair at 0": (CAR_A, CAR_B, [0 - 1e-6j, 0 + 1e-6j, -10, 10]),
    "scipy monte carlo 6x5": (MC_A, MC_B, [-25 - 29j, -25 + 29j, 31 - 42j, 31 + 42j, 33 - 41j, 33 + 41j]),
    "scipy 11x10 mixed": (BIG_A, BIG_B, [-10, -20, -30, 40, 50, 60, 70, -20 - 5j, -20 + 5j, 5 + 3j, 5 - 3j]),
    "scipy 10x9 real": (BIG_A[:-1, :-1], BIG_B[:-1, :-1], [-10, -20, -30, -40, -50, -60, -70, -80, -90, -100]),
    "scipy 10x9 complex": (BIG_A[:-1, :-1], BIG_B[:-1, :-1], [-10 + 10j, -20 + 20j, -30 + 30j, -40 + 40j, -50 + 50j,
                                                             -10 - 10j, -20 - 20j, -30 - 30j, -40 - 40j, -50 - 50j]),
    "scipy 5x2 one real pole": (FIVE_A, FIVE_B, [-2, -3 + 1j, -3 - 1j, -1 + 1j, -1 - 1j]),
    "scipy 5x2 three real poles": (FIVE_A, FIVE_B, [-2, -3, -4, -1 + 1j, -1 - 1j]),
    "scipy square B": (KNV_A, SQUARE_B, [-0.2, -0.5, -5.0566, -8.6659]),
    "scipy square B complex": (KNV_A, SQUARE_B, [-2 + 1j, -2 - 1j, -3, -2]),
    "python-control testPlace": (KNV_A, KNV_B, [-0.5 + 1j, -0.5 - 1j, -5.0566, -8.6659]),
}


@pytest.mark.parametrize("case", sorted(PLACE_CASES))
def test_multi_input_places_the_reference_cases_no_worse_conditioned_than_scipy(case):
    A_, B_, poles = PLACE_CASES[case]
    design = place_state_feedback(A_, B_, poles=poles)
    assert design.method == "robust" and design.K.shape == (B_.shape[1], A_.shape[0])
    assert_placed(A_, B_, design, poles)
    np.testing.assert_allclose(np.sort_complex(design.closed_loop_poles),
                               np.sort_complex(np.linalg.eigvals(A_ - B_ @ design.K)), rtol=1e-12, atol=1e-12)
    # SciPy's own answer is one of the candidates, so ours is never worse conditioned.
    assert design.eigenvector_condition <= scipy_condition(A_, B_, poles) * (1 + 1e-9)
    if B_.shape[1] == A_.shape[0]:  # B invertible: K = B^-1 (A - diag-like), X = I is reachable
        assert design.eigenvector_condition == pytest.approx(1.0, abs=1e-9)


def test_the_longer_search_beats_scipys_default_on_the_complex_10x9_case():
    A_, B_, poles = PLACE_CASES["scipy 10x9 complex"]
    # SciPy's default stops at rtol = 1e-3 after <= 30 sweeps with cond_2(X) = 123; run on, 49.7.
    assert place_state_feedback(A_, B_, poles=poles).eigenvector_condition < 0.5 * scipy_condition(A_, B_, poles)


def test_python_control_refuses_a_pole_repeated_more_than_rank_b_and_so_do_we():
    with pytest.raises(ValueError):
        control.place(KNV_A, KNV_B, [-0.5, -0.5, -0.5, -8.6659])
    with pytest.raises(InputError, match=r"poles: expected each pole at most rank\(B\) = 2 times .*got -0.5 3 times"):
        place_state_feedback(KNV_A, KNV_B, poles=[-0.5, -0.5, -0.5, -8.6659])


@pytest.mark.parametrize("A_, B_, poles", [
    (np.array([[1.0, -2.0], [3.0, -4.0]]), np.array([[5.0], [7.0]]), [-2.0, -2.0]),      # python-control place_varga
    (np.array([[0.0, 1.0], [100.0, 0.0]]), np.array([[0.0], [1.0]]), [-20 + 10j, -20 - 10j]),  # its bug #177
])
def test_single_input_reference_cases_stay_on_the_canonical_path(A_, B_, poles):
    design = place_state_feedback(A_, B_, poles=poles)
    assert design.method == "canonical"
    np.testing.assert_allclose(design.K, np.atleast_2d(control.acker(A_, B_, poles)), rtol=1e-12)
    assert charpoly_error(np.linalg.eigvals(A_ - B_ @ design.K), poles) < CHARPOLY_RTOL
    if len(set(poles)) == len(poles):  # distinct: the robust method gives the same (unique) K
        robust = place_state_feedback(A_, B_, poles=poles, method="robust")
        np.testing.assert_allclose(robust.K, design.K, rtol=PLACE_CROSSCHECK)
    else:  # a double pole of one input is a Jordan block: its conditioning says so, whatever LAPACK returns
        assert design.eigenvector_condition >= DEFECTIVE_CONDITION
        assert np.all(design.pole_condition >= DEFECTIVE_CONDITION)


@pytest.mark.parametrize("joints", [2, 3, 6])
@pytest.mark.parametrize("pair", [(-2.0, -5.0), (-3 + 4j, -3 - 4j)])
def test_arm_error_dynamics_with_each_pole_repeated_per_joint(joints, pair):
    # e'' = -Kp e - Kd e' per joint: A = [[0, I], [0, 0]], B = [0; I]. Each pole repeated `joints` times
    # forces lambda^2 I + lambda Kd + Kp = 0 for both poles: Kd = -(l1 + l2) I, Kp = l1 l2 I, uniquely.
    m = joints
    A_ = np.block([[np.zeros((m, m)), np.eye(m)], [np.zeros((m, m)), np.zeros((m, m))]])
    B_ = np.vstack([np.zeros((m, m)), np.eye(m)])
    poles = np.repeat(pair, m)
    design = place_state_feedback(A_, B_, poles=poles)
    l1, l2 = pair
    expected = np.hstack([np.real(l1 * l2) * np.eye(m), -np.real(l1 + l2) * np.eye(m)])
    np.testing.assert_allclose(design.K, expected, rtol=0, atol=1e-12)
    assert_placed(A_, B_, design, poles)
    # The repeated poles are semisimple: conditioning of one joint's 2x2 loop, not of a Jordan block.
    one = eigen_conditioning(np.array([[0.0, 1.0], [-np.real(l1 * l2), np.real(l1 + l2)]]))[2]
    np.testing.assert_allclose(design.eigenvector_condition, one, rtol=1e-9)


def test_only_k_is_wanted_without_c():
    design = place_state_feedback(KNV_A, KNV_B, poles=[-1, -2, -3, -4])
    assert design.C is None and design.prefilter is None and design.dc_gain is None
    with pytest.raises(InputError, match=r"C: expected the plant's outputs .*got None"):
        design.closed_loop()
    siso = place_state_feedback(A, B, poles=[-1, -2, -3])
    np.testing.assert_array_equal(siso.K, place_state_feedback(A, B, C, [-1, -2, -3]).K)


def test_multi_output_integral_action_gives_unit_dc_gain_matrix(rng):
    A_, B_, C_ = rng.normal(size=(4, 4)), rng.normal(size=(4, 2)), rng.normal(size=(2, 4))
    poles = [-1, -2, -3, -4, -5, -6]
    design = place_state_feedback(A_, B_, C_, poles, integral=True)
    assert design.K.shape == (2, 6) and design.dc_gain is None
    Aa, Ba = np.block([[A_, np.zeros((4, 2))], [C_, np.zeros((2, 2))]]), np.vstack([B_, np.zeros((2, 2))])
    assert_placed(Aa, Ba, design, poles)
    # x_N' = C x - r = 0 at rest: y = r for each output, the DC gain from r to y is the identity.
    np.testing.assert_allclose(control.dcgain(design.closed_loop()), np.eye(2), rtol=0, atol=1e-10)


@st.composite
def multi_input_systems(draw):
    """Random (A, B), 2 <= m <= n <= 6, distinct or repeated (<= m times) poles, possibly complex pairs."""
    n = draw(st.integers(2, 6))
    m = draw(st.integers(2, n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    A_, B_ = rng.normal(size=(n, n)), rng.normal(size=(n, m))
    poles: list[complex] = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            p = complex(-rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0))
            poles += [p, p.conjugate()] * min(draw(st.integers(1, m)), (n - len(poles)) // 2)
        else:
            poles += [complex(-rng.uniform(0.5, 3.0))] * min(draw(st.integers(1, m)), n - len(poles))
    return A_, B_, np.array(poles[:n])


@given(multi_input_systems())
def test_random_multi_input_systems_are_placed(system):
    A_, B_, poles = system
    assume(np.linalg.svd(controllability_matrix(A_, B_), compute_uv=False)[-1] > 1e-3)
    design = place_state_feedback(A_, B_, poles=poles)
    assert_placed(A_, B_, design, poles)
    assert design.eigenvector_condition <= scipy_condition(A_, B_, poles) * (1 + 1e-9)


# --------------------------------------------------------------------------- eigenvalue conditioning

# A k-fold Jordan block with O(||A||) coupling, computed with backward error c eps ||A||, is either found
# defective (its eigenvalues within CLUSTER_RTOL: inf) or split into simple eigenvalues of condition
# ~(c eps)^(-(k - 1) / k) / 2 >= (c eps)^(-1/2) / 2 = 1.5e6 for c <= 500 (measured 3.4e8 on the reference
# loop below on another machine); a semisimple or well-conditioned loop is O(1) to O(1e2) in these tests.
DEFECTIVE_CONDITION = 1e6
EPS = np.finfo(float).eps
JORDAN_2 = np.array([[-2.0, 1.0], [0.0, -2.0]])
ROTATION = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
SIMILARITIES = {"identity": np.eye(2), "rotation": ROTATION, "general": np.array([[1.0, 2.0], [0.5, 3.0]])}  # cond 7


def jordan(k: int, value: float) -> np.ndarray:
    return value * np.eye(k) + np.eye(k, k=1)


def reference_jordan_loop() -> np.ndarray:
    """python-control's place_varga case, poles -2, -2 with one input: A - B K = [[-14, 8], [-18, 10]]."""
    A_, B_ = np.array([[1.0, -2.0], [3.0, -4.0]]), np.array([[5.0], [7.0]])
    return A_ - B_ @ np.atleast_2d(control.acker(A_, B_, [-2.0, -2.0]))


def lapack_returning(monkeypatch, replace):
    """``scipy.linalg.eig`` returns ``replace(values, vectors)`` instead: another LAPACK build's choice."""
    eig = scipy.linalg.eig

    def other_build(a, *args, **kwargs):
        values, vectors = eig(a, *args, **kwargs)
        return replace(np.array(values, complex), np.array(vectors, complex))

    monkeypatch.setattr(scipy.linalg, "eig", other_build)


def spectral_projector_norm(A_, value, multiplicity) -> float:
    """``||X (Y^H X)^-1 Y^H||_2`` from the right and left null spaces of ``A - value I`` (SVD): the norm of a
    semisimple eigenvalue's spectral projector, computed independently of any Schur form."""
    n = A_.shape[0]
    shifted = A_ - value * np.eye(n)
    X = np.linalg.svd(shifted)[2][n - multiplicity:].conj().T
    Y = np.linalg.svd(shifted.conj().T)[2][n - multiplicity:].conj().T
    return float(np.linalg.norm(X @ np.linalg.solve(Y.conj().T @ X, Y.conj().T), 2))


def test_the_reference_jordan_loop_is_defective_whatever_eigenvectors_lapack_returns(monkeypatch):
    A_cl = reference_jordan_loop()
    np.testing.assert_allclose(A_cl, [[-14.0, 8.0], [-18.0, 10.0]], rtol=0, atol=1e-12)
    _, kappa, kappa_x = eigen_conditioning(A_cl)
    assert kappa_x >= DEFECTIVE_CONDITION and np.all(kappa >= DEFECTIVE_CONDITION)
    # What builds may return for the double eigenvalue -2 (within CLUSTER_RTOL * ||A_cl||_F = 2.6e-7, so one
    # cluster): the pair -2 +- 7.6e-8j with eigenvectors of condition 3.4e8 (the failing machine; the old
    # QR of them reported 1.0), orthonormal vectors, the same vector twice.
    v = scipy.linalg.null_space(A_cl + 2.0 * np.eye(2))[:, 0]
    w = np.array([-v[1], v[0]])
    e = 1.0 / 3.4e8
    near_parallel = np.column_stack([v + 1j * e * w, v - 1j * e * w]) / np.sqrt(1 + e * e)
    assert np.linalg.cond(near_parallel) == pytest.approx(3.4e8, rel=1e-6)
    pair = np.array([-2.0 - 7.6e-8j, -2.0 + 7.6e-8j])
    for vectors in (near_parallel, np.eye(2), np.column_stack([v, v]), ROTATION):
        lapack_returning(monkeypatch, lambda values, _vectors, vectors=vectors: (pair, vectors.astype(complex)))
        values, kappa, kappa_x = eigen_conditioning(A_cl)
        np.testing.assert_array_equal(values, pair)
        assert kappa_x == np.inf and np.all(kappa == np.inf), (vectors, kappa, kappa_x)


@pytest.mark.parametrize("similarity", sorted(SIMILARITIES))
@pytest.mark.parametrize("delta", [0.0, 1e-16, -1e-16, 1e-15, -1e-15, 1e-14, -1e-14])
def test_a_jordan_block_split_by_rounding_is_defective_or_ill_conditioned(similarity, delta):
    # S [[-2, 1], [delta, -2]] S^-1: below ~1e-14 the split 2 sqrt|delta| is comparable to the rounding's
    # (|delta| + c eps cond(S)^2, c <= 100 with ||J|| = 2.2), so either the pair is one cluster (found
    # defective: inf) or two simple eigenvalues whose condition is at least that of J_delta' for the largest
    # delta' = |delta| + 100 eps cond(S)^2, (1 + delta') / (2 sqrt delta'), over cond(S) for the similarity.
    S = SIMILARITIES[similarity]
    _, kappa, kappa_x = eigen_conditioning(S @ np.array([[-2.0, 1.0], [delta, -2.0]]) @ np.linalg.inv(S))
    cond = np.linalg.cond(S)
    worst = abs(delta) + 100 * EPS * cond**2
    floor = (1 + worst) / (2 * np.sqrt(worst)) / cond
    assert floor > 6e4  # never near 1: 3.4e6 without the similarity, 7e4 with the general one
    assert np.all(kappa >= floor) and kappa_x >= floor, (kappa, kappa_x, floor)


@pytest.mark.parametrize("similarity", sorted(SIMILARITIES))
@pytest.mark.parametrize("delta", [1e-12, -1e-12, 1e-10, -1e-10, 1e-8, -1e-8])
def test_a_resolved_near_jordan_pair_has_its_analytic_condition(similarity, delta):
    # J_delta = [[-2, 1], [delta, -2]] has eigenvalues -2 + s, s = +-sqrt(delta) (a complex pair for
    # delta < 0), right eigenvectors x = (1, s), left y = (s, 1) (y^T J = lambda y^T); in S J S^-1 they are
    # S x and S^-T y, kappa = ||S x|| ||S^-T y|| / |y^T x|. Rounding moves delta by <= 100 eps cond(S)^2
    # (previous test), so kappa, ~|delta|^(-1/2), to half that relative to |delta| (measured <= 0.4 of it).
    S = SIMILARITIES[similarity]
    S_inv = np.linalg.inv(S)
    values, kappa, kappa_x = eigen_conditioning(S @ np.array([[-2.0, 1.0], [delta, -2.0]]) @ S_inv)
    rtol = 100 * EPS * np.linalg.cond(S) ** 2 / abs(delta)
    expected = []
    for s in (np.sqrt(complex(delta)), -np.sqrt(complex(delta))):
        x, y = S @ np.array([1.0, s]), S_inv.T @ np.array([s, 1.0])
        expected.append((complex(-2.0 + s), np.linalg.norm(x) * np.linalg.norm(y) / abs(y @ x)))
    expected.sort(key=lambda e: (e[0].real, e[0].imag))
    # The eigenvalues -2 +- sqrt(delta') move by |delta' - delta| / (2 sqrt|delta|) = rtol sqrt|delta| / 2.
    np.testing.assert_allclose(values, [e[0] for e in expected], rtol=0, atol=rtol * np.sqrt(abs(delta)) / 2)
    np.testing.assert_allclose(kappa, [e[1] for e in expected], rtol=rtol)
    assert kappa_x >= np.max(kappa) and np.min(kappa) > 1e3  # >= 5e3 / cond(S): ill-conditioned, never ~1


@pytest.mark.parametrize("k", [2, 3, 4])
def test_larger_jordan_blocks_are_defective(rng, k):
    # Exactly triangular: LAPACK returns k equal eigenvalues, one cluster, departure sqrt(k - 1) >> tol.
    _, kappa, kappa_x = eigen_conditioning(jordan(k, -2.0))
    assert kappa_x == np.inf and np.all(kappa == np.inf)
    # Rotated or similar, rounding splits the block by ~(c eps)^(1/k) (1e-5 for k = 3, 1e-4 for 4), beyond the
    # cluster tolerance: simple eigenvalues of condition ~(c eps)^(-(k - 1) / k) (measured 4e9, 5e11).
    Q = np.linalg.qr(rng.normal(size=(k, k)))[0]
    S = np.eye(k) + 0.3 * rng.normal(size=(k, k))
    for A_ in (Q @ jordan(k, -2.0) @ Q.T, S @ jordan(k, -2.0) @ np.linalg.inv(S)):
        _, kappa, kappa_x = eigen_conditioning(A_)
        assert kappa_x >= DEFECTIVE_CONDITION and np.all(kappa >= DEFECTIVE_CONDITION), (kappa, kappa_x)


@pytest.mark.parametrize("block", [jordan(2, -2.0), jordan(3, -1.0)])
def test_a_simple_eigenvalue_beside_a_jordan_block_keeps_its_condition(rng, block):
    # blockdiag(J, 4) and its similar matrices: the simple eigenvalue's projector is S e_n e_n^T S^-1, norm
    # ||S e_n|| ||e_n^T S^-1|| (1 for orthogonal S), well separated from the block (sep >= 3 in the Schur form,
    # cond(S) <= 25), so its Sylvester solve loses <= ~1e3 eps; the block stays defective or huge.
    n = block.shape[0] + 1
    M = scipy.linalg.block_diag(block, 4.0)
    for S in (np.eye(n), np.linalg.qr(rng.normal(size=(n, n)))[0], np.eye(n) + 0.4 * rng.normal(size=(n, n))):
        S_inv = np.linalg.inv(S)
        values, kappa, kappa_x = eigen_conditioning(S @ M @ S_inv)
        assert values[-1] == pytest.approx(4.0, rel=1e-12)
        np.testing.assert_allclose(kappa[-1], np.linalg.norm(S[:, -1]) * np.linalg.norm(S_inv[-1]), rtol=1e-10)
        assert np.all(kappa[:-1] >= DEFECTIVE_CONDITION) and kappa_x >= DEFECTIVE_CONDITION, (kappa, kappa_x)
    _, kappa, kappa_x = eigen_conditioning(M)  # exactly block diagonal: the block's eigenvalues are exact
    assert kappa_x == np.inf and np.all(kappa[:-1] == np.inf) and kappa[-1] == 1.0


def test_semisimple_repeated_eigenvalues_are_finite_and_basis_independent(rng, monkeypatch):
    # Normal matrices: every spectral projector is orthogonal (norm 1) and X unitary, to round-off.
    Q = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    for A_ in (-2.0 * np.eye(3), Q @ np.diag([-2.0, -2.0, -2.0, -5.0]) @ Q.T):
        _, kappa, kappa_x = eigen_conditioning(A_)
        np.testing.assert_allclose(kappa, 1.0, **EXACT)
        np.testing.assert_allclose(kappa_x, 1.0, **EXACT)
    # Non-normal S diag(-5, -2, -2) S^-1 (cond(S) = 9.1): the double eigenvalue's projector is
    # S[:, 1:] S^-1[1:], the simple one's S[:, 0] S^-1[0] (for two clusters their norms agree, 3.46);
    # cond_2(X) takes an orthonormal basis of the eigenspace span S[:, 1:] (6.78). Round-off ~eps cond(S)^2
    # on these O(10) quantities; 1e-10 is the margin.
    S = np.array([[2.0, 1.0, 1.0], [1.0, 3.0, 0.0], [1.0, 1.0, 1.0]])
    S_inv = np.linalg.inv(S)
    A_ = S @ np.diag([-5.0, -2.0, -2.0]) @ S_inv
    expected_kappa = [np.linalg.norm(S[:, [0]] @ S_inv[[0]], 2)] + [np.linalg.norm(S[:, 1:] @ S_inv[1:], 2)] * 2
    expected_x = np.linalg.cond(np.column_stack([S[:, 0] / np.linalg.norm(S[:, 0]), np.linalg.qr(S[:, 1:])[0]]))
    assert min(expected_kappa) > 3 and expected_x > 6  # far from normal: a non-trivial check
    np.testing.assert_allclose(expected_kappa[1], spectral_projector_norm(A_, -2.0, 2), rtol=1e-10)
    _, kappa, kappa_x = eigen_conditioning(A_)
    np.testing.assert_allclose(kappa, expected_kappa, rtol=1e-10)
    np.testing.assert_allclose(kappa_x, expected_x, rtol=1e-10)
    # Any basis of the eigenspace is as valid an answer from LAPACK, nearly parallel ones included.
    mix = np.array([[1.0, 1.0], [0.0, 1e-9]])
    lapack_returning(monkeypatch, lambda values, vectors: (values, np.column_stack([vectors[:, 0], vectors[:, 1:] @ mix])))
    _, kappa_mixed, kappa_x_mixed = eigen_conditioning(A_)
    np.testing.assert_allclose(kappa_mixed, expected_kappa, rtol=1e-10)
    np.testing.assert_allclose(kappa_x_mixed, expected_x, rtol=1e-10)


def test_a_multi_input_repeated_pole_is_semisimple_whatever_basis_lapack_returns(monkeypatch):
    A_, B_, poles = PLACE_CASES["scipy real repeated rank(B) times"]
    A_cl = A_ - B_ @ place_state_feedback(A_, B_, poles=poles).K
    values, kappa, kappa_x = eigen_conditioning(A_cl)
    np.testing.assert_allclose(values, [2, 2, 3, 3], rtol=1e-12)
    # Each double pole's projector norm, independently from its right and left null spaces (SVD); the
    # loop is semisimple only to round-off in K, ~eps ||B|| ||K|| times this condition (~3e1).
    np.testing.assert_allclose(kappa, [spectral_projector_norm(A_cl, p, 2) for p in (2, 2, 3, 3)], rtol=1e-10)
    assert np.isfinite(kappa_x) and kappa_x >= np.max(kappa)
    # Another build's eigenspace bases (mixed by ill-conditioned 2 x 2 matrices) give the same numbers.
    mix = np.array([[1.0, 1.0], [0.0, 1e-9]])
    lapack_returning(monkeypatch, lambda values, vectors: (values, np.column_stack([vectors[:, :2] @ mix,
                                                                                     vectors[:, 2:] @ mix.T])))
    _, kappa_mixed, kappa_x_mixed = eigen_conditioning(A_cl)
    np.testing.assert_allclose(kappa_mixed, kappa, rtol=1e-12)
    np.testing.assert_allclose(kappa_x_mixed, kappa_x, rtol=1e-12)


# --------------------------------------------------------------------------- errors


def test_uncontrollable_pair_reports_the_rank():
    A_u, B_u = np.diag([-1.0, -2.0, -3.0]), np.array([[1.0], [1.0], [0.0]])
    for call in (canonical_form_gain, ackermann_gain):
        with pytest.raises(ValueError, match=r"\(A, B\): expected a controllable pair, got rank 2 < n = 3"):
            call(A_u, B_u, [-1, -2, -3])
    # The same pair in rotated coordinates: rank deficiency only up to round-off.
    Q = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    with pytest.raises(ValueError, match=r"got rank 2 < n = 3"):
        place_state_feedback(Q @ A_u @ Q.T, Q @ B_u, np.ones(3), [-1, -2, -3])


def test_integrator_on_a_plant_with_a_zero_at_the_origin_is_uncontrollable():
    # G(s) = 1/(s+1) - 2/(s+2) = -s / ((s+1)(s+2)): the integrator cancels the zero.
    A_z, B_z, C_z = np.diag([-1.0, -2.0]), np.array([1.0, 1.0]), np.array([1.0, -2.0])
    place_state_feedback(A_z, B_z, C_z, [-1, -2])
    with pytest.raises(ValueError, match=r"\(A, B\) with the integrator: expected a controllable pair, got rank 2"):
        place_state_feedback(A_z, B_z, C_z, [-1, -2, -3], integral=True)


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(poles=[-1, -2]), r"poles: expected 3 poles \(the order of A\), got 2"),
    (dict(poles=[-1, -2, -3], integral=True),
     r"poles: expected 4 poles \(the order 3 of A plus the integrator\), got 3"),
    (dict(poles=[-1 + 1j, -1 + 1j, -2]), r"poles: expected complex poles in conjugate pairs, got \(-1\+1j\)"),
    (dict(poles=[-1 - 1j, -2, -3]), r"poles: expected complex poles in conjugate pairs, got \(-1-1j\)"),
    (dict(poles=[-1, np.nan, -3]), r"poles: expected finite entries, got .*nan.* at \[1\]"),
    (dict(B=np.ones((3, 2))), r"B: expected full column rank 2 \(independent inputs\), got rank 1"),
    (dict(B=np.ones((3, 4))), r"B: expected at most n = 3 columns \(inputs\), got shape \(3, 4\)"),
    (dict(B=np.eye(3)[:, :2], method="canonical"), r"method: expected 'robust' for B with 2 inputs"),
    (dict(B=np.eye(3)[:, :2], poles=[-1, -1, -1]),
     r"poles: expected each pole at most rank\(B\) = 2 times for the robust method, got -1.0 3 times"),
    (dict(poles=[-1, -1, -2], method="robust"),
     r"at most rank\(B\) = 1 times .*the single-input method 'canonical' places repeated poles"),
    (dict(C=None, integral=True, poles=[-1, -2, -3, -4]), r"C: expected the outputs to integrate"),
    (dict(poles=None), r"poles: expected 3 poles \(the order of A\), got None"),
    (dict(B=np.ones((2, 1))), r"B: expected 3 rows \(the order of A\), got shape \(2, 1\)"),
    (dict(C=np.ones((1, 2))), r"C: expected 3 columns \(the order of A\), got shape \(1, 2\)"),
    (dict(C=np.ones((2, 3)), integral=True, poles=[-1, -2, -3, -4, -5]),
     r"\(A, B\) with the integrator: expected a controllable pair, got rank 4 < n = 5"),
    (dict(A=np.ones((3, 2))), r"A: expected a square matrix, got shape \(3, 2\)"),
    (dict(A=np.where(np.eye(3) > 0, np.inf, A)), r"A: expected finite entries, got inf at \[0, 0\]"),
    (dict(B=np.array([[0.0], [np.nan], [1.0]])), r"B: expected finite entries, got nan at \[1, 0\]"),
    (dict(method="lqr"), r"method: expected one of \['canonical', 'ackermann', 'robust'\], got 'lqr'"),
])
def test_bad_arguments_are_named(kwargs, message):
    args = dict(A=A, B=B, C=C, poles=[-1, -2, -3]) | kwargs
    with pytest.raises(ValueError, match=message):
        place_state_feedback(args.pop("A"), args.pop("B"), args.pop("C"), args.pop("poles"), **args)


def test_non_boolean_flags_and_non_numeric_poles_are_type_errors():
    with pytest.raises(TypeError, match=r"integral: expected True or False, got 1"):
        place_state_feedback(A, B, C, [-1, -2, -3], integral=1)
    with pytest.raises(TypeError, match=r"poles: expected a list of numbers, got 'abc'"):
        place_state_feedback(A, B, C, "abc")
    with pytest.raises(TypeError, match=r"A: expected a real matrix, got complex entries"):
        ackermann_gain(A + 0j, B, [-1, -2, -3])

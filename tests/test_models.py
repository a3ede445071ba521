"""Arm models: the seed matrices, the physically derived planar arm, scaling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import EXACT, FD_STEP, FINITE_DIFFERENCE
from robustarm import PlanarArm, ScaledArm, SeedTwoLinkArm, forward_dynamics, inverse_dynamics

angles = st.floats(-np.pi, np.pi)


def planar_arms(max_links: int = 5):
    return st.integers(1, max_links).flatmap(lambda n: st.tuples(
        st.lists(st.floats(0.1, 10.0), min_size=n, max_size=n),
        st.lists(st.floats(0.1, 2.0), min_size=n, max_size=n),
        st.lists(angles, min_size=n, max_size=n),
        st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n),
    ))


@given(st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi))
def test_planar_two_link_equals_printed_m0_and_n0(q1, q2):
    # Section 4.2: m = (2, 10) kg, l = (1, 1) m give M0 and N0 exactly.
    q = np.array([q1, q2])
    physical, seed = PlanarArm(masses=(2.0, 10.0), lengths=(1.0, 1.0)), SeedTwoLinkArm()
    np.testing.assert_allclose(physical.mass_matrix(q), seed.mass_matrix(q), **EXACT)
    np.testing.assert_allclose(physical.gravity(q), seed.gravity(q), rtol=1e-12, atol=1e-11)


def test_seed_v0_second_row_is_not_physical():
    # ERRATA.md: printed row 2 gives -10 sin q2 q1' q2', physics +10 sin q2 q1'^2; row 1 agrees.
    q, qdot = np.array([0.3, 0.7]), np.array([1.3, -0.4])
    seed = SeedTwoLinkArm().coriolis(q, qdot) @ qdot
    physical = PlanarArm(masses=(2.0, 10.0), lengths=(1.0, 1.0)).coriolis(q, qdot) @ qdot
    s2 = np.sin(q[1])
    np.testing.assert_allclose(seed, [-10 * s2 * qdot[1] * (2 * qdot[0] + qdot[1]), -10 * s2 * qdot[0] * qdot[1]], **EXACT)
    np.testing.assert_allclose(physical, [-10 * s2 * qdot[1] * (2 * qdot[0] + qdot[1]), 10 * s2 * qdot[0] ** 2], **EXACT)


def test_single_link_is_a_point_mass_pendulum():
    arm = PlanarArm(masses=(3.0,), lengths=(0.5,), gravity_acceleration=9.81)
    q = np.array([0.4])
    np.testing.assert_allclose(arm.mass_matrix(q), [[3.0 * 0.25]], **EXACT)
    np.testing.assert_allclose(arm.gravity(q), [3.0 * 9.81 * 0.5 * np.cos(0.4)], **EXACT)
    np.testing.assert_allclose(arm.coriolis(q, np.array([2.0])), [[0.0]], **EXACT)


@given(planar_arms())
def test_mass_matrix_symmetric_positive_definite(arm_data):
    masses, lengths, q, _ = arm_data
    M = PlanarArm(masses=masses, lengths=lengths).mass_matrix(np.array(q))
    np.testing.assert_allclose(M, M.T, **EXACT)
    assert np.min(np.linalg.eigvalsh(M)) > 0


def _central(f, x, direction):
    return (f(x + FD_STEP * direction) - f(x - FD_STEP * direction)) / (2 * FD_STEP)


@given(planar_arms())
def test_mdot_minus_2c_is_skew_symmetric(arm_data):
    masses, lengths, q, qdot = map(np.array, arm_data)
    arm = PlanarArm(masses=tuple(masses), lengths=tuple(lengths))
    m_dot = _central(arm.mass_matrix, q, qdot)  # dM/dt along q' by finite differences
    N = m_dot - 2 * arm.coriolis(q, qdot)
    scale = 1.0 + np.max(np.abs(m_dot))
    np.testing.assert_allclose(N + N.T, 0.0, atol=FINITE_DIFFERENCE["atol"] * scale)


@given(planar_arms())
def test_coriolis_torque_follows_lagrange(arm_data):
    # C q' = M' q' - 1/2 d(q'^T M q')/dq : independent of the Christoffel form chosen.
    masses, lengths, q, qdot = map(np.array, arm_data)
    arm = PlanarArm(masses=tuple(masses), lengths=tuple(lengths))
    n = len(q)
    m_dot = _central(arm.mass_matrix, q, qdot)
    grad = np.array([_central(lambda x: qdot @ arm.mass_matrix(x) @ qdot, q, np.eye(n)[k]) for k in range(n)])
    expected = m_dot @ qdot - 0.5 * grad
    scale = 1.0 + np.max(np.abs(expected))
    np.testing.assert_allclose(arm.coriolis(q, qdot) @ qdot, expected, atol=FINITE_DIFFERENCE["atol"] * scale)


@given(planar_arms())
def test_gravity_is_gradient_of_potential_energy(arm_data):
    masses, lengths, q, _ = map(np.array, arm_data)
    arm = PlanarArm(masses=tuple(masses), lengths=tuple(lengths))
    n = len(q)
    grad = np.array([_central(arm.potential_energy, q, np.eye(n)[k]) for k in range(n)])
    np.testing.assert_allclose(arm.gravity(q), grad, atol=FINITE_DIFFERENCE["atol"] * (1 + np.max(np.abs(grad))))


def test_tip_positions_of_a_stretched_arm():
    arm = PlanarArm(masses=(1.0, 1.0, 1.0), lengths=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(arm.tip_positions(np.array([np.pi / 2, 0.0, 0.0]))[-1], [0.0, 6.0], atol=1e-12)


def test_inverse_and_forward_dynamics_are_inverse(rng):
    arm = PlanarArm(masses=(2.0, 1.0, 0.5), lengths=(1.0, 0.8, 0.5))
    q, qdot, qddot = rng.normal(size=(3, 3))
    tau = inverse_dynamics(arm, q, qdot, qddot)
    np.testing.assert_allclose(forward_dynamics(arm, q, qdot, tau), qddot, rtol=1e-10, atol=1e-10)


def test_scaled_arm_scales_each_term():
    base = SeedTwoLinkArm()
    arm = ScaledArm(base, 0.4, 0.2, 0.2)
    q, qdot = np.array([0.1, 0.2]), np.array([0.3, 0.4])
    np.testing.assert_allclose(arm.mass_matrix(q), 1.4 * base.mass_matrix(q), **EXACT)
    np.testing.assert_allclose(arm.coriolis(q, qdot), 1.2 * base.coriolis(q, qdot), **EXACT)
    np.testing.assert_allclose(arm.gravity(q), 1.2 * base.gravity(q), **EXACT)


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(masses=(1.0, 0.0), lengths=(1.0, 1.0)), r"masses\[1\]: expected a number > 0, got 0.0"),
    (dict(masses=(1.0, 1.0), lengths=(1.0, -2.0)), r"lengths\[1\]: expected a number > 0, got -2.0"),
    (dict(masses=(1.0, 1.0), lengths=(1.0,)), r"lengths: expected 2 entries, got 1"),
    (dict(masses=(1.0, float("nan")), lengths=(1.0, 1.0)), r"masses\[1\]: expected a finite number"),
    (dict(masses=(), lengths=()), r"masses: expected at least one entry"),
])
def test_planar_arm_rejects_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PlanarArm(**kwargs)


def test_scaled_arm_rejects_sign_flip():
    with pytest.raises(ValueError, match=r"mass_error: expected a relative error > -1, got -1.0"):
        ScaledArm(SeedTwoLinkArm(), mass_error=-1.0)


def test_model_rejects_wrong_state_length():
    with pytest.raises(ValueError, match=r"q: expected shape \(2,\), got \(3,\)"):
        SeedTwoLinkArm().mass_matrix(np.zeros(3))

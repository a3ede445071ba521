"""The robust pole-clustering design of chapter 4: values, certificate, guarantee."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from hypothesis import given
from hypothesis import strategies as st

from conftest import RICCATI_RESIDUAL, printed_tolerance
from robustarm import PoleClusteringSpec, design_pole_clustering, hinf_norm
from robustarm.design import alpha2_min_4_19, riccati_4_16, riccati_residual

# Section 4.2, printed values, with r = 0.6 (ERRATA.md: r = 0.2 does not give this K).
PRINTED = {
    "P11": "12693", "P13": "1584", "P33": "1643",
    "K1": "950.1823", "K2": "985.7863",
    "slow": "-0.9648", "fast": "-984.8215", "alpha2_prime": "1873",
}


def _close_to_printed(value: float, key: str) -> None:
    assert abs(value - float(PRINTED[key])) <= printed_tolerance(PRINTED[key]), (key, value)


def test_reproduces_printed_p_k_poles_and_alpha2_prime(seed_spec):
    d = design_pole_clustering(seed_spec)
    eye2 = np.eye(2)
    # P = [p11 I, p13 I; p13 I, p33 I] and K = [k1 I, k2 I]: check the structure, then the digits.
    np.testing.assert_allclose(d.P, np.kron(np.array([[d.P[0, 0], d.P[0, 2]], [d.P[0, 2], d.P[2, 2]]]), eye2),
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(d.K, np.hstack([d.K[0, 0] * eye2, d.K[0, 2] * eye2]), rtol=1e-12, atol=1e-9)
    _close_to_printed(d.P[0, 0], "P11")
    _close_to_printed(d.P[0, 2], "P13")
    _close_to_printed(d.P[2, 2], "P33")
    _close_to_printed(d.K[0, 0], "K1")
    _close_to_printed(d.K[0, 2], "K2")
    _close_to_printed(d.closed_loop_poles.real.max(), "slow")
    _close_to_printed(d.closed_loop_poles.real.min(), "fast")
    _close_to_printed(d.alpha2_prime, "alpha2_prime")
    assert d.certificate.holds


def test_printed_r_0_2_is_rejected_by_4_19(seed_spec):
    with pytest.raises(ValueError, match=r"r = 0.2 violates \(4.19\): need r >= 0.5"):
        design_pole_clustering(dataclasses.replace(seed_spec, r=0.2))


def test_epsilon1_outside_4_15_names_the_bound(seed_spec):
    with pytest.raises(ValueError) as info:
        design_pole_clustering(dataclasses.replace(seed_spec, epsilon1=0.02))
    assert str(info.value) == ("epsilon1 = 0.02 violates (4.15): need 0 < epsilon1 < (1 - delta_f)/delta_e = 0.0125")


def test_epsilon2_outside_4_15_names_the_bound(seed_spec):
    with pytest.raises(ValueError, match=r"epsilon2 = 0.005 violates \(4.15\)-\(4.16\): need 0 < epsilon2 < .* = 0.002"):
        design_pole_clustering(dataclasses.replace(seed_spec, epsilon2=0.005))


def test_too_narrow_strip_is_rejected_by_4_19(seed_spec):
    with pytest.raises(ValueError, match=r"alpha2 = 1500 violates \(4.19\).*need alpha2 > 1873.05"):
        design_pole_clustering(dataclasses.replace(seed_spec, alpha2=1500.0))


@pytest.mark.parametrize(("field", "value", "message"), [
    ("alpha2", 0.05, r"alpha2: expected a number > alpha1 = 0.1, got 0.05"),
    ("delta_f", 1.2, r"delta_f: expected a number in \(0, 1\), got 1.2"),
    ("delta_e", -1.0, r"delta_e: expected a number > 0, got -1.0"),
    ("delta", float("inf"), r"delta: expected a finite number"),
    ("n_joints", 0, r"n_joints: expected an integer >= 1, got 0"),
    ("Q", [1.0, 2.0], r"Q: expected 4 entries, got 2"),
    ("Q", -1.0, r"Q: expected a number >= 0, got -1.0"),
])
def test_spec_validation(seed_spec, field, value, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(seed_spec, **{field: value})


def test_riccati_solution_is_stabilising_with_small_residual(seed_spec):
    P = riccati_4_16(seed_spec, 0.012, 0.0015)
    assert riccati_residual(seed_spec, P, 0.012, 0.0015) < RICCATI_RESIDUAL
    assert np.min(np.linalg.eigvalsh(P)) > 0
    gamma = 1 - 0.5 - 0.012 * 40 - 0.0015 / 0.1
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), np.zeros((2, 2))]]) + 0.1 * np.eye(4)
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    assert np.max(np.linalg.eigvals(A - gamma * B @ B.T @ P).real) < 0
    # Independent reference: python-control's care on the same equation.
    X, _, _ = control.care(A, B, (40 / 0.012 + 1 / (0.0015 * 0.1) + 1) * np.eye(4), np.eye(2) / gamma)
    np.testing.assert_allclose(P, X, rtol=1e-9)


def test_alpha2_min_is_the_threshold_of_4_19(seed_spec):
    d = design_pole_clustering(seed_spec)
    a2 = d.certificate.alpha2_min
    A, B, P = d.A, d.B, d.P

    def lmi_min(alpha2):
        L = 2 * alpha2 * P + A.T @ P + P @ A - (40 / 0.012) * np.eye(4) - (2 * 0.6 * 1.5 + 0.012 * 40) * P @ B @ B.T @ P
        return np.min(np.linalg.eigvalsh(0.5 * (L + L.T)))

    assert lmi_min(a2 * (1 + 1e-9)) > 0 > lmi_min(a2 * (1 - 1e-9))
    # The printed formula for alpha2' sits alpha1/2 above it (ERRATA in the report).
    assert d.alpha2_prime == pytest.approx(a2 + 0.05, rel=1e-12)


def _sweep_hinf(Acl, B):
    def neg_gain(log_w):
        return -np.linalg.svd(np.linalg.solve(1j * 10**log_w * np.eye(len(Acl)) - Acl, B), compute_uv=False)[0]
    grid = np.linspace(-4, 5, 2000)
    start = grid[np.argmin([neg_gain(w) for w in grid])]
    res = scipy.optimize.minimize_scalar(neg_gain, bounds=(start - 0.01, start + 0.01), method="bounded",
                                         options={"xatol": 1e-10})
    dc = np.linalg.svd(np.linalg.solve(-Acl, B), compute_uv=False)[0]
    return max(-res.fun, dc)


def test_hinf_norm_against_frequency_sweep(seed_spec):
    d = design_pole_clustering(seed_spec)
    assert d.hinf_norm == pytest.approx(_sweep_hinf(d.A - d.B @ d.K, d.B), rel=1e-6)
    # One joint decouples: T = [1, s]^T/(s^2 + k2 s + k1) peaks at DC with 1/k1 here (overdamped).
    assert d.hinf_norm == pytest.approx(1 / d.K[0, 0], rel=1e-6)


def test_hinf_norm_of_a_lightly_damped_resonance():
    # Closed form: 1/(s^2 + 2 z w s + w^2) peaks at 1/(2 z sqrt(1 - z^2) w^2).
    z, w = 0.05, 3.0
    A = np.array([[0.0, 1.0], [-w**2, -2 * z * w]])
    got = hinf_norm(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]))
    assert got == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2) * w**2), rel=1e-8)
    assert hinf_norm(np.array([[1.0]]), np.array([[1.0]])) == float("inf")


def test_closed_loop_is_a_python_control_statespace(seed_spec):
    d = design_pole_clustering(seed_spec)
    sys = d.closed_loop()
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_allclose(np.sort(sys.poles().real), np.sort(d.closed_loop_poles.real), rtol=1e-9)


def test_guarantee_holds_for_sampled_admissible_perturbations(seed_spec, rng):
    # (4.11)-(4.14): for ||E|| < delta_e, ||F|| < delta_f the poles of A_c stay in the strip
    # and ||T_xw||_inf <= delta. Sample E and F on and inside the bound (random directions).
    d = design_pole_clustering(seed_spec)
    n = 2
    worst = 0.0
    for _ in range(200):
        E = rng.normal(size=(n, n))
        F = rng.normal(size=(n, n))
        E *= rng.uniform(0.0, 0.999) * 40.0 / np.linalg.norm(E, 2)
        F *= rng.uniform(0.0, 0.999) * 0.5 / np.linalg.norm(F, 2)
        Ac = d.A - d.B @ d.K + d.B @ np.hstack([np.zeros((n, n)), E]) - d.B @ F @ d.K
        real = np.linalg.eigvals(Ac).real
        assert np.all((real > -2000.0) & (real < -0.1)), real
        worst = max(worst, hinf_norm(Ac, d.B))
    assert worst <= 0.1


def test_rule_chooses_gentlest_certified_design(seed_spec):
    spec = dataclasses.replace(seed_spec, epsilon1=None, epsilon2=None, r=None)
    d = design_pole_clustering(spec)
    assert d.chosen == ("epsilon1", "epsilon2", "r")
    assert d.r == 0.5
    assert d.certificate.holds
    # The choice minimises alpha2_min: no admissible grid point does better.
    best = d.certificate.alpha2_min
    for f1 in np.linspace(0.05, 0.95, 7):
        e1 = f1 * spec.epsilon1_bound
        for f2 in np.linspace(0.05, 0.95, 7):
            e2 = f2 * spec.epsilon2_bound(e1)
            assert alpha2_min_4_19(spec, riccati_4_16(spec, e1, e2), 0.5, e1) >= best * (1 - 1e-6)


@st.composite
def admissible_specs(draw):
    n = draw(st.integers(1, 3))
    return PoleClusteringSpec(
        n_joints=n,
        delta_f=draw(st.floats(0.05, 0.9)),
        delta_e=draw(st.floats(0.5, 100.0)),
        delta=draw(st.floats(0.01, 2.0)),
        alpha1=draw(st.floats(0.0, 5.0)),
        alpha2=1e7,
        Q=draw(st.floats(0.0, 10.0)),
    ), draw(st.floats(0.05, 0.95)), draw(st.floats(0.05, 0.95))


@given(admissible_specs())
def test_random_admissible_specs_are_certified(case):
    spec, f1, f2 = case
    for d in (design_pole_clustering(spec),
              design_pole_clustering(dataclasses.replace(
                  spec, epsilon1=f1 * spec.epsilon1_bound, epsilon2=f2 * spec.epsilon2_bound(f1 * spec.epsilon1_bound),
                  r=0.5 + f2))):
        cert = d.certificate
        assert cert.holds, cert
        real = d.closed_loop_poles.real
        assert np.all((real > -spec.alpha2) & (real < -spec.alpha1))
        assert d.hinf_norm <= spec.delta
        assert cert.riccati_residual < RICCATI_RESIDUAL * 100  # wider: random specs reach condition ~1e7

"""The LMI strip design: certificate, the guarantee on sampled perturbations, errors, signs."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
import scipy.integrate

pytest.importorskip("cvxpy")

from conftest import LMI_HINF_RTOL, LMI_POLE_ATOL  # noqa: E402
from robustarm import hinf_norm  # noqa: E402
from robustarm.design import error_dynamics  # noqa: E402
from robustarm.design import lmi_strip  # noqa: E402
from robustarm.design.lmi_strip import LmiStripSpec, design_lmi_strip, velocity_selector  # noqa: E402

# Chapter 4's bounds: ||E|| <= 40 1/s, ||F|| <= 0.5, strip -2000 < Re s < -0.1, two joints.
DISSERTATION = dict(n_joints=2, delta_e=40.0, delta_f=0.5, alpha1=0.1, alpha2=2000.0)


@pytest.fixture(scope="module")
def min_gain():
    return design_lmi_strip(LmiStripSpec(**DISSERTATION))


@pytest.fixture(scope="module")
def min_hinf():
    return design_lmi_strip(LmiStripSpec(**DISSERTATION, objective="min_hinf"))


def _orthogonal(rng, n):
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    return q * np.sign(np.diag(r))


def _rotation(phi):
    return np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])


def _perturbations(rng, spec, samples=60):
    """Extreme points of both balls (delta times orthogonal matrices, every sign), rank-one
    extremes, and random (E, F) with norms uniform up to the bounds."""
    n, de, df = spec.n_joints, spec.delta_e, spec.delta_f
    units = [np.eye(n), _rotation(math.pi / 2), _rotation(math.pi / 4), np.diag([1.0, -1.0]),
             _orthogonal(rng, n), _orthogonal(rng, n)]
    for U, V in itertools.product(units, units):
        for se, sf in itertools.product((1.0, -1.0), (1.0, -1.0)):
            yield se * de * U, sf * df * V
    for _ in range(8):
        u, v, p, q = (x / np.linalg.norm(x) for x in rng.standard_normal((4, n)))
        yield de * np.outer(u, v), df * np.outer(p, q)
    for _ in range(samples):
        E, F = rng.standard_normal((2, n, n))
        yield de * rng.uniform() * E / np.linalg.norm(E, 2), df * rng.uniform() * F / np.linalg.norm(F, 2)


def _in_strip(poles, spec):
    return bool(np.all(poles.real < -spec.alpha1 + LMI_POLE_ATOL) and np.all(poles.real > -spec.alpha2 - LMI_POLE_ATOL))


@pytest.mark.parametrize("name", ["min_gain", "min_hinf"])
def test_dissertation_design_solves_and_its_certificate_holds(request, name):
    d = request.getfixturevalue(name)
    c = d.certificate
    assert d.status == "optimal" and d.solver == "CLARABEL", (d.status, d.attempts)
    assert c.holds, c.as_dict()
    assert {"strip_right", "strip_left", "lyapunov", "hinf_analysis"} <= {x.name for x in c.checks}
    assert all(x.max_eigenvalue < 0 and x.margin > 0 for x in c.checks)
    assert c.p_min_eigenvalue > 0
    assert d.K.shape == (2, 4) and np.all(np.isfinite(d.K))
    assert c.poles_in_strip and _in_strip(d.closed_loop_poles, d.spec)
    assert c.gain_norm <= d.gain_bound
    assert c.nominal_hinf_norm <= d.gamma < math.inf
    assert all(v > 0 for v in d.multipliers.values()) and all(v > 0 for v in d.analysis_multipliers.values())
    assert d.solve_time < 10.0


def test_min_hinf_synthesis_lmi_is_rechecked(min_hinf):
    assert min_hinf.certificate.check("hinf").holds
    assert min_hinf.gamma <= min_hinf.synthesis_gamma
    with pytest.raises(KeyError):
        min_hinf.certificate.check("sector")


@pytest.mark.parametrize("name", ["min_gain", "min_hinf"])
def test_every_admissible_perturbation_keeps_the_strip_and_gamma(request, rng, name):
    d = request.getfixturevalue(name)
    worst = 0.0
    for E, F in _perturbations(rng, d.spec):
        assert np.linalg.norm(E, 2) <= d.spec.delta_e * (1 + 1e-12)
        assert np.linalg.norm(F, 2) <= d.spec.delta_f * (1 + 1e-12)
        Ac = d.closed_loop(E, F)
        assert _in_strip(np.linalg.eigvals(Ac), d.spec), (E, F)
        norm = hinf_norm(Ac, d.B)
        assert norm <= d.gamma * (1 + LMI_HINF_RTOL), (E, F, norm, d.gamma)
        worst = max(worst, norm / d.gamma)
    # The bound is not vacuous: some vertex comes close to it.
    assert worst > 0.5


@pytest.mark.parametrize("name", ["min_gain", "min_hinf"])
def test_one_lyapunov_matrix_serves_every_vertex_in_original_coordinates(request, rng, name):
    # Independent of the normalised LMIs: Chilali-Gahinet's strip conditions with the returned X.
    d = request.getfixturevalue(name)
    a1, a2, X = d.spec.alpha1, d.spec.alpha2, d.X
    for E, F in itertools.islice(_perturbations(rng, d.spec, samples=10), 0, None, 3):
        AX = d.closed_loop(E, F) @ X
        assert np.max(np.linalg.eigvalsh(AX + AX.T + 2 * a1 * X)) < 0
        assert np.max(np.linalg.eigvalsh(-AX - AX.T - 2 * a2 * X)) < 0
    np.testing.assert_allclose(d.Y, -d.K @ d.X, rtol=0, atol=1e-12 * np.abs(d.Y).max())


def test_min_hinf_gamma_is_no_larger_than_min_gain(min_gain, min_hinf):
    assert min_hinf.gamma <= min_gain.gamma
    assert min_gain.certificate.gain_norm <= min_hinf.certificate.gain_norm


def test_sign_convention_u_equals_minus_k_x_stabilises(min_gain):
    d = min_gain
    A, B = error_dynamics(2)
    np.testing.assert_array_equal(d.closed_loop(), A - B @ d.K)
    assert np.max(np.linalg.eigvals(A - B @ d.K).real) < -d.spec.alpha1
    assert np.max(np.linalg.eigvals(A + B @ d.K).real) > 0  # the opposite sign destabilises
    assert np.all(np.diag(d.K[:, :2]) > 0) and np.all(np.diag(d.K[:, 2:]) > 0)  # spring and damper
    # e'' = u, u = -K [e; e']: the error decays from e = (1, -1) at the slowest rate (~0.2 1/s).
    sol = scipy.integrate.solve_ivp(lambda t, x: A @ x + B @ (-d.K @ x), (0.0, 60.0), [1.0, -1.0, 0.0, 0.0],
                                    rtol=1e-8, atol=1e-10, method="Radau")
    assert np.linalg.norm(sol.y[:, -1]) < 1e-3


def test_velocity_selector_and_closed_loop_perturbation(min_gain):
    E, F = np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[0.1, 0.0], [0.0, -0.2]])
    A, B = error_dynamics(2)
    expected = A - B @ min_gain.K + B @ E @ np.hstack([np.zeros((2, 2)), np.eye(2)]) - B @ F @ min_gain.K
    np.testing.assert_array_equal(velocity_selector(2), [[0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(min_gain.closed_loop(E, F), expected, rtol=0, atol=0)


def test_a_required_gamma_is_met():
    d = design_lmi_strip(LmiStripSpec(**DISSERTATION, gamma=0.01))
    assert d.certificate.holds and d.certificate.check("hinf").holds
    assert d.synthesis_gamma == pytest.approx(0.01, rel=1e-15)
    assert d.gamma <= 0.01


def test_robust_damping_sector():
    d = design_lmi_strip(LmiStripSpec(**DISSERTATION, sector_angle=0.8))
    assert d.certificate.holds and d.certificate.check("sector").holds and d.certificate.poles_in_sector
    rng = np.random.default_rng(7)
    for E, F in _perturbations(rng, d.spec, samples=20):
        poles = np.linalg.eigvals(d.closed_loop(E, F))
        assert np.all(np.abs(poles.imag) <= -poles.real * math.tan(0.8) + LMI_POLE_ATOL)


def test_infeasible_strip_names_the_strip_and_the_bounds():
    with pytest.raises(ValueError) as info:
        design_lmi_strip(LmiStripSpec(**{**DISSERTATION, "alpha1": 1000.0, "alpha2": 1001.0}))
    assert str(info.value) == ("no gain places the poles of every admissible A_c in -1001 < Re s < -1000 with "
                               "delta_f = 0.5, delta_e = 40 (quadratic D-stability LMIs; solver: infeasible)")
    # ||E|| = 40 alone moves a velocity gain by 40 1/s: a 30 1/s wide strip cannot hold it.
    with pytest.raises(ValueError, match=r"in -30 < Re s < -0.1 with delta_f = 0.5, delta_e = 40"):
        design_lmi_strip(LmiStripSpec(**{**DISSERTATION, "alpha2": 30.0}))


@pytest.mark.parametrize("objective", ["min_gain", "min_hinf"])
def test_tiny_gamma_names_gamma(objective):
    with pytest.raises(ValueError, match=r"no gain keeps \|\|T_xw\|\|_inf <= gamma = 0.0001 for every admissible "
                                         r"A_c while placing its poles in -2000 < Re s < -0.1"):
        design_lmi_strip(LmiStripSpec(**DISSERTATION, gamma=1e-4, objective=objective))


def test_narrow_robust_sector_names_the_sector():
    # A real F = 0.5 * rotation gives I + F eigenvalues 1 + 0.5 exp(+-i phi), up to asin(0.5) = 30 deg
    # off the real axis; with gains [k1 I, k2 I] the fast poles follow them, so a 22.5 deg sector fails.
    with pytest.raises(ValueError, match=r"and in the sector \|Im s\| < -Re s tan\(0.392699\) with delta_f = 0.5"):
        design_lmi_strip(LmiStripSpec(**DISSERTATION, sector_angle=math.pi / 8))


@pytest.mark.parametrize(("field", "value", "error", "message"), [
    ("n_joints", 0, ValueError, r"n_joints: expected an integer >= 1, got 0"),
    ("n_joints", 2.0, ValueError, r"n_joints: expected an integer >= 1, got 2.0"),
    ("delta_e", -1.0, ValueError, r"delta_e: expected a number >= 0, got -1.0"),
    ("delta_f", 1.0, ValueError, r"delta_f: expected a number in \[0, 1\), got 1.0"),
    ("alpha1", -0.1, ValueError, r"alpha1: expected a number >= 0, got -0.1"),
    ("alpha2", 0.05, ValueError, r"alpha2: expected a number > alpha1 = 0.1, got 0.05"),
    ("alpha2", float("inf"), ValueError, r"alpha2: expected a finite number"),
    ("gamma", 0.0, ValueError, r"gamma: expected a number > 0, got 0.0"),
    ("objective", "fast", ValueError, r"objective: expected one of min_gain, min_hinf, got 'fast'"),
    ("sector_angle", 2.0, ValueError, r"sector_angle: expected a number in \(0, 1.5708\), got 2.0"),
    ("sector_robust", "yes", TypeError, r"sector_robust: expected True or False, got 'yes'"),
    ("solver", "MOSEK", ValueError, r"solver: expected one of CLARABEL, SCS, got 'MOSEK'"),
    ("delta_e", "40", TypeError, r"delta_e: expected a number, got '40'"),
])
def test_spec_validation(field, value, error, message):
    with pytest.raises(error, match=message):
        LmiStripSpec(**{**DISSERTATION, field: value})


def test_falls_back_to_scs_when_clarabel_fails(monkeypatch):
    monkeypatch.setitem(lmi_strip._SOLVER_OPTIONS, "CLARABEL", {"max_iter": 1})
    d = design_lmi_strip(LmiStripSpec(**DISSERTATION))
    assert d.solver == "SCS" and d.attempts[0].startswith("CLARABEL: ") and d.attempts[1].startswith("SCS: ")
    # SCS's looser solution is judged by the certificate, not by its status.
    if d.certificate.holds:
        assert _in_strip(d.closed_loop_poles, d.spec)


@pytest.mark.parametrize("over", [dict(n_joints=1), dict(n_joints=3), dict(delta_e=0.0, delta_f=0.0),
                                  dict(delta_e=2000.0, alpha1=5.0, alpha2=100000.0)])
def test_other_specs_certify(over):
    # The last one is the dissertation's rates times 50: the normalised coordinates absorb the scale.
    d = design_lmi_strip(LmiStripSpec(**{**DISSERTATION, **over}))
    assert d.certificate.holds, (d.status, d.certificate.as_dict())
    assert d.K.shape == (d.spec.n_joints, 2 * d.spec.n_joints)


def test_frequency_scale_is_a_power_of_two_inside_the_strip():
    spec = LmiStripSpec(**DISSERTATION)
    assert lmi_strip.frequency_scale(spec) == 64.0  # sqrt(max(0.1, 2000/1000) * 2000) = 63.2
    assert lmi_strip.frequency_scale(dataclasses.replace(spec, alpha1=50.0)) == 256.0  # sqrt(50 * 2000) = 316
    assert lmi_strip.frequency_scale(dataclasses.replace(spec, alpha1=0.0)) == 64.0

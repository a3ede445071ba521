"""Robustness verification of the chapter-4 guarantee: sampling, adversarial search, the real plant."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from conftest import ADVERSARY_MARGIN, ADVERSARY_REACHES_CANDIDATE, EQ_4_6_IDENTITY, EXACT, SCENARIOS
from robustarm import (
    ComputedTorqueLaw,
    CosineReference,
    PlanarArm,
    PoleClusteringSpec,
    ScaledArm,
    SeedTwoLinkArm,
    design_pole_clustering,
    forward_dynamics,
    hinf_norm,
    load_scenario,
    run_scenario,
    simulate,
)
from robustarm.analysis.verification import (
    ON_BOUND,
    PlantBoundUse,
    VerificationResult,
    adversarial_search,
    closed_loop_matrix,
    plant_bound_use,
    sample_perturbations,
    verify_design,
    verify_gain,
)
from robustarm.design.pole_clustering import R_MIN
from robustarm.report.figures import png_bytes
from robustarm.report.verification_figures import bound_use_figure, pole_cloud_figure

# Modest budgets: an H-inf evaluation costs ~3 ms on this 2-joint loop.
FAST = dict(samples=200, seed=0, max_evaluations=300)


@pytest.fixture(scope="module")
def seed_design():
    # Section 4.2 of the dissertation, with r = 0.6 (ERRATA.md); as conftest's seed_spec.
    spec = PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1, alpha1=0.1, alpha2=2000.0,
                              epsilon1=0.012, epsilon2=0.0015, r=0.6)
    return design_pole_clustering(spec)


@pytest.fixture(scope="module")
def seed_check(seed_design):
    return verify_design(seed_design, **FAST)


@pytest.fixture(scope="module")
def seed_run():
    return run_scenario(load_scenario(SCENARIOS / "seed_two_link.toml"))


# --- sampling -------------------------------------------------------------------------


def test_samples_are_admissible_structured_and_half_on_the_bound():
    s = sample_perturbations(3, delta_e=40.0, delta_f=0.5, samples=80, seed=1)
    assert len(s) == 80 and s.E.shape == (80, 3, 3)
    e_norm, f_norm = np.linalg.norm(s.E, 2, axis=(1, 2)), np.linalg.norm(s.F, 2, axis=(1, 2))
    assert np.all(e_norm < 40.0) and np.all(f_norm < 0.5)
    np.testing.assert_allclose(e_norm[s.on_bound], 40.0 * ON_BOUND, **EXACT)
    np.testing.assert_allclose(f_norm[s.on_bound], 0.5 * ON_BOUND, **EXACT)
    assert s.on_bound.sum() == 40 and np.all(e_norm[~s.on_bound] < 40.0 * ON_BOUND)
    for E, F, family in s:
        for X in (E, F):
            if family == "rank_one":
                assert np.linalg.matrix_rank(X, tol=1e-9 * np.linalg.norm(X)) == 1
            elif family == "diagonal":
                assert np.array_equal(X, np.diag(np.diag(X)))
            elif family == "skew":
                np.testing.assert_allclose(X + X.T, 0.0, **EXACT)
    assert {str(f) for f in s.family} == {"dense", "rank_one", "diagonal", "skew"}


def test_sampling_is_deterministic_for_a_seed():
    a, b = (sample_perturbations(2, delta_e=1.0, delta_f=0.5, samples=20, seed=5) for _ in range(2))
    c = sample_perturbations(2, delta_e=1.0, delta_f=0.5, samples=20, seed=6)
    assert np.array_equal(a.E, b.E) and np.array_equal(a.F, b.F) and np.array_equal(a.family, b.family)
    assert not np.array_equal(a.E, c.E)


def test_verification_is_deterministic_for_a_seed(seed_design):
    runs = [verify_design(seed_design, samples=24, seed=3, max_evaluations=40) for _ in range(2)]
    assert np.array_equal(runs[0].poles, runs[1].poles)
    assert runs[0].as_dict() == runs[1].as_dict()
    for w0, w1 in zip(runs[0].worst_cases, runs[1].worst_cases):
        assert np.array_equal(w0.E, w1.E) and np.array_equal(w0.F, w1.F) and w0.value == w1.value
    other = verify_design(seed_design, samples=24, seed=4, adversarial=False)
    assert not np.array_equal(other.poles, runs[0].poles)


# --- the dissertation's design --------------------------------------------------------


def test_dissertation_design_keeps_the_strip_and_the_hinf_bound(seed_check):
    r = seed_check
    assert r.guarantee_confirmed and r.certificate_holds is True
    assert r.inside_strip_fraction == 1.0 and r.within_delta_fraction == 1.0
    assert -2000.0 < r.min_real_part and r.max_real_part < -0.1
    assert r.worst_hinf_norm <= 0.1
    assert [w.objective for w in r.worst_cases] == ["rightmost", "leftmost", "hinf"]
    assert all(w.inside_strip and w.within_delta for w in r.worst_cases)
    assert [f.family for f in r.family_summaries] == ["dense", "rank_one", "diagonal", "skew"]
    assert all(f.samples == 50 and f.inside_strip_fraction == 1.0 for f in r.family_summaries)
    assert r.poles.shape == (200, 4) and r.alpha2_prime == pytest.approx(1873.0957, abs=1e-3)
    assert r.verdict.startswith("certificate holds and 200 samples + 3 adversarial searches stayed inside "
                                "the strip -2000 < Re s < -0.1")
    assert "not a proof" in r.verdict


def test_adversary_reaches_the_closed_form_worst_cases(seed_design, seed_check):
    # K = [k1 I, k2 I] decouples the joints; on the bound the per-joint loop
    # s^2 + (k2 (1 + f) - e) s + k1 (1 + f) is worst for e = -delta_e, f = -delta_f
    # (slow pole rightmost), e = -delta_e, f = +delta_f (fast pole leftmost), and
    # e = +delta_e, f = -delta_f (least damping: largest H-inf norm).
    I, de, df = np.eye(2), 40.0 * ON_BOUND, 0.5 * ON_BOUND
    k1, k2 = seed_design.K[0, 0], seed_design.K[0, 2]
    b, k = k2 * (1 - df) + de, k1 * (1 - df)
    rightmost = (-b + np.sqrt(b * b - 4 * k)) / 2
    b, k = k2 * (1 + df) + de, k1 * (1 + df)
    leftmost = (-b - np.sqrt(b * b - 4 * k)) / 2
    hinf = hinf_norm(closed_loop_matrix(seed_design.K, de * I, -df * I), seed_design.B)
    rel = ADVERSARY_REACHES_CANDIDATE
    worst = {w.objective: w.value for w in seed_check.worst_cases}
    assert worst["rightmost"] >= rightmost - rel * abs(rightmost)
    assert worst["leftmost"] <= leftmost + rel * abs(leftmost)
    assert worst["hinf"] >= hinf * (1 - rel)
    assert rightmost == pytest.approx(-0.8930, abs=1e-4) and leftmost == pytest.approx(-1517.740, abs=1e-3)
    for w in seed_check.worst_cases:
        assert np.linalg.norm(w.E, 2) < 40.0 and np.linalg.norm(w.F, 2) < 0.5


def test_as_dict_is_json_and_progress_reports_every_tenth(seed_design, seed_check):
    data = seed_check.as_dict()
    json.dumps(data, allow_nan=False)
    for key in ("inside_strip_fraction", "max_real_part", "min_real_part", "worst_hinf_norm"):
        assert data[key] == getattr(seed_check, key)
    assert set(data["family_summaries"]) == {"dense", "rank_one", "diagonal", "skew"}
    messages: list[str] = []
    verify_design(seed_design, samples=40, seed=0, max_evaluations=30, progress=messages.append)
    assert [m for m in messages if "samples" in m][-1] == "verification: 40/40 samples (100 %)"
    assert sum("samples" in m for m in messages) == 10 and sum("adversarial" in m for m in messages) == 3


def test_one_joint_design_is_sampled_without_the_skew_family():
    spec = PoleClusteringSpec(n_joints=1, delta_f=0.3, delta_e=2.0, delta=1.0, alpha1=0.1, alpha2=1e4)
    r = verify_design(design_pole_clustering(spec), samples=30, seed=0, max_evaluations=60)
    assert r.families == ("dense", "rank_one", "diagonal") and r.guarantee_confirmed


# --- failures are found and said ------------------------------------------------------


def _fragile_gain():
    """A 4-joint gain, robust in every direction but one.

    ``K1 = Q diag(100, 100, 100, 1) Q'`` and ``K2 = Q diag(20, 20, 20, 2.5) Q'``
    with a random orthogonal ``Q``: three stiff modes and one weak mode along
    ``q = Q[:, 3]``. ``E = delta_e q q'``, ``F = -delta_f q q'`` leaves the
    weak mode ``s^2 + (2.5 (1 - delta_f) - delta_e) s + (1 - delta_f)``: with
    delta_e = 3, delta_f = 0.1 its poles have Re s = (3 - 2.25)/2 = +0.375.
    Random directions in the 16-dimensional E rarely align with q q': of 20 000
    samples 0.3 % leave the strip and the largest real part is +0.18 rad/s.
    """
    Q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((4, 4)))
    K = np.hstack([Q @ np.diag([100.0, 100.0, 100.0, 1.0]) @ Q.T, Q @ np.diag([20.0, 20.0, 20.0, 2.5]) @ Q.T])
    spec = PoleClusteringSpec(n_joints=4, delta_f=0.1, delta_e=3.0, delta=10.0, alpha1=0.1, alpha2=1000.0)
    return K, spec, Q[:, 3]


def test_adversarial_search_finds_what_random_sampling_misses():
    K, spec, q = _fragile_gain()
    designed = np.linalg.eigvals(closed_loop_matrix(K, 3.0 * ON_BOUND * np.outer(q, q),
                                                    -0.1 * ON_BOUND * np.outer(q, q))).real.max()
    assert designed == pytest.approx(0.375, abs=1e-8)
    random_only = verify_gain(K, spec, samples=200, seed=0, adversarial=False)
    assert random_only.guarantee_confirmed  # sampling alone would have passed this gain
    assert random_only.max_real_part < -0.1
    full = verify_gain(K, spec, samples=200, seed=0, max_evaluations=600)
    rightmost = full.worst_cases[0]
    assert rightmost.objective == "rightmost" and rightmost.value > 0.0
    assert rightmost.value > random_only.max_real_part + ADVERSARY_MARGIN
    assert np.linalg.norm(rightmost.E, 2) < 3.0 and np.linalg.norm(rightmost.F, 2) < 0.1
    assert not full.guarantee_confirmed and full.worst_hinf_norm == np.inf
    assert full.verdict.startswith("guarantee FAILS: the adversarial rightmost search found poles outside the strip")
    assert "unstable" in full.verdict and full.inside_strip_fraction == 1.0
    json.dumps(full.as_dict(), allow_nan=False)
    png_bytes(pole_cloud_figure(full))


def test_design_whose_gain_leaves_the_strip_is_reported(seed_design):
    # A design object whose K is 50x too weak (as a faulty synthesis would give)
    # while its certificate still claims the guarantee.
    broken = dataclasses.replace(seed_design, K=seed_design.K / 50.0)
    r = verify_design(broken, samples=80, seed=0, max_evaluations=60)
    assert r.certificate_holds is True and not r.guarantee_confirmed
    assert r.inside_strip_fraction < 1.0 and r.max_real_part > -0.1
    assert r.verdict.startswith("guarantee FAILS: ")
    assert "samples left the strip -2000 < Re s < -0.1" in r.verdict
    assert r.verdict.endswith("its certificate claims the guarantee, so the design or the certificate is wrong")


def test_design_failing_its_own_certificate_is_never_confirmed(seed_design):
    # The dissertation's printed r = 0.2 violates r >= 0.5 of (4.19) (ERRATA.md):
    # K = 0.2 B'P is a third of the r = 0.6 gain. Only the r margin changes in the
    # certificate (the (4.19) matrix grows as r falls).
    r_printed = 0.2
    design = dataclasses.replace(seed_design, r=r_printed, K=r_printed * seed_design.B.T @ seed_design.P,
                                 certificate=dataclasses.replace(seed_design.certificate,
                                                                 r_margin=r_printed - R_MIN))
    r = verify_design(design, samples=40, seed=0, max_evaluations=60)
    assert r.certificate_holds is False and r.certificate_failures == ("(4.19)",)
    assert r.inside_strip_fraction == 1.0 and not r.guarantee_confirmed
    assert r.verdict.startswith("design FAILS its own certificate ((4.19)); 40 samples + 3 adversarial "
                                "searches nevertheless stayed inside the strip")


# --- the real plant against the bounds ------------------------------------------------


def test_dissertation_plant_uses_the_bounds_as_the_closed_form_says(seed_run):
    scenario = seed_run.scenario
    use = plant_bound_use(scenario.plant, scenario.nominal, seed_run.result, scenario.reference, scenario.spec)
    # M = 1.4 M0: F = -M^-1 (0.4 M0) = -(0.4/1.4) I at every instant.
    np.testing.assert_allclose(use.F_norm, 0.4 / 1.4, **EXACT)
    np.testing.assert_allclose(use.max_F_ratio, (0.4 / 1.4) / 0.5, **EXACT)  # 0.5714
    assert use.max_E_ratio < 0.1 and use.inside_bounds and use.max_w_ratio is None
    assert use.verdict.startswith("plant inside the design bounds at the 1001 output samples")
    assert "w has no bound here" in use.verdict
    json.dumps(use.as_dict(), allow_nan=False)
    png_bytes(bound_use_figure(use))


def test_w_is_the_residual_of_the_simulated_error_dynamics(seed_run):
    # eq. (4.6)-(4.8): e'' = (I + F) u + E e' + w with u = -K x; rebuild e'' from
    # the plant's forward dynamics under the recorded torque.
    scenario, result, K = seed_run.scenario, seed_run.result, seed_run.design.K
    use = plant_bound_use(scenario.plant, scenario.nominal, result, scenario.reference, scenario.spec)
    _, _, qddot_d = scenario.reference.evaluate(result.t)
    e, edot = result.error, result.qdot_ref - result.qdot
    w_norm = []
    for k in range(0, len(result.t), 50):
        q, qdot = result.q[k], result.qdot[k]
        M = scenario.plant.mass_matrix(q)
        F = -np.linalg.solve(M, M - scenario.nominal.mass_matrix(q))
        E = -np.linalg.solve(M, scenario.plant.coriolis(q, qdot) - scenario.nominal.coriolis(q, qdot))
        eddot = qddot_d[k] - forward_dynamics(scenario.plant, q, qdot, result.tau[k])
        u = -K @ np.concatenate([e[k], edot[k]])
        w_norm.append(np.linalg.norm(eddot - (np.eye(2) + F) @ u - E @ edot[k]))
    np.testing.assert_allclose(use.w_norm[::50], w_norm, **EQ_4_6_IDENTITY)


def test_plant_outside_the_bounds_is_reported(seed_run):
    scenario = seed_run.scenario
    heavy = ScaledArm(scenario.nominal, mass_error=3.0, coriolis_error=0.2, gravity_error=0.2)
    result = simulate(heavy, ComputedTorqueLaw(scenario.nominal, seed_run.design.K), scenario.reference,
                      scenario.q0, scenario.qdot0, scenario.options)
    use = plant_bound_use(heavy, scenario.nominal, result, scenario.reference, scenario.spec, delta_w=100.0)
    np.testing.assert_allclose(use.max_F_ratio, 0.75 / 0.5, **EXACT)  # F = -(3/4) I
    assert not use.inside_bounds and use.max_w_ratio < 1.0
    assert use.verdict.startswith("plant OUTSIDE the design bounds")
    # Within E and F but over a tight w bound: also outside.
    tight = plant_bound_use(scenario.plant, scenario.nominal, seed_run.result, scenario.reference,
                            scenario.spec, delta_w=1.0)
    assert tight.max_w_ratio == pytest.approx(tight.max_w_norm) and tight.max_w_ratio > 1.0
    assert not tight.inside_bounds and isinstance(tight, PlantBoundUse)


# --- bad arguments --------------------------------------------------------------------


@pytest.mark.parametrize(("kwargs", "error", "message"), [
    (dict(n=0), ValueError, r"n: expected an integer >= 1, got 0"),
    (dict(samples=0), ValueError, r"samples: expected an integer >= 1, got 0"),
    (dict(seed=-1), ValueError, r"seed: expected an integer >= 0, got -1"),
    (dict(delta_e=-1.0), ValueError, r"delta_e: expected a number > 0, got -1.0"),
    (dict(delta_f="big"), TypeError, r"delta_f: expected a number, got 'big'"),
    (dict(families=("dense", "bogus")), ValueError, r"families: expected names from .*, got 'bogus'"),
    (dict(families="dense"), ValueError, r"families: expected a non-empty sequence"),
    (dict(families=("dense", "dense")), ValueError, r"families: expected distinct names"),
    (dict(n=1, families=("skew",)), ValueError, r"families: 'skew' needs n >= 2"),
])
def test_sampling_rejects_bad_arguments(kwargs, error, message):
    args = dict(n=2, delta_e=1.0, delta_f=0.5, samples=4, seed=0) | kwargs
    with pytest.raises(error, match=message):
        sample_perturbations(args.pop("n"), **args)


def test_verification_rejects_bad_arguments(seed_design, seed_run):
    spec, K = seed_design.spec, seed_design.K
    with pytest.raises(ValueError, match=r"K: expected shape \(2, 4\) for spec.n_joints = 2, got \(2, 3\)"):
        verify_gain(K[:, :3], spec, samples=4)
    with pytest.raises(ValueError, match=r"K: expected finite entries"):
        verify_gain(np.full((2, 4), np.nan), spec, samples=4)
    with pytest.raises(TypeError, match=r"spec: expected a PoleClusteringSpec, got dict"):
        verify_gain(K, {"n_joints": 2}, samples=4)
    with pytest.raises(TypeError, match=r"progress: expected a callable"):
        verify_gain(K, spec, samples=4, progress="loud")
    with pytest.raises(TypeError, match=r"design: expected a PoleClusteringDesign, got ndarray"):
        verify_design(K)
    with pytest.raises(TypeError, match=r"unexpected keyword arguments \['sample'\]"):
        verify_design(seed_design, sample=4)
    with pytest.raises(ValueError, match=r"objective: expected one of \('rightmost', .*\), got 'worst'"):
        adversarial_search(K, spec, objective="worst")
    with pytest.raises(ValueError, match=r"max_evaluations: expected an integer >= 4, got 2"):
        adversarial_search(K, spec, objective="hinf", starts=4, max_evaluations=2)
    with pytest.raises(ValueError, match=r"initial\[0\]: expected finite E and F of shape \(2, 2\), got \(3, 3\)"):
        adversarial_search(K, spec, objective="hinf", initial=[(np.eye(3), np.eye(3))])
    scenario = seed_run.scenario
    other = CosineReference(amplitude=(1.0, 1.0), omega=(1.0, 1.0), offset=(0.5, 1.0))
    with pytest.raises(ValueError, match=r"reference: expected the reference the run tracked"):
        plant_bound_use(scenario.plant, scenario.nominal, seed_run.result, other, spec)
    with pytest.raises(ValueError, match=r"delta_w: expected a number > 0, got 0.0"):
        plant_bound_use(scenario.plant, scenario.nominal, seed_run.result, scenario.reference, spec, delta_w=0.0)
    with pytest.raises(ValueError, match=r"plant: expected 2 joints \(spec.n_joints\), got 3"):
        plant_bound_use(PlanarArm(masses=(1.0, 1.0, 1.0), lengths=(1.0, 1.0, 1.0)), SeedTwoLinkArm(),
                        seed_run.result, scenario.reference, spec)
    with pytest.raises(TypeError, match=r"result: expected a SimulationResult"):
        plant_bound_use(scenario.plant, scenario.nominal, object(), scenario.reference, spec)
    with pytest.raises(TypeError, match=r"result: expected a VerificationResult"):
        pole_cloud_figure(seed_run.result)
    assert isinstance(verify_gain(K, spec, samples=4, adversarial=False), VerificationResult)

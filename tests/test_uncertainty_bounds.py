"""Perturbation bounds from physical parameter ranges (issue 13 §1-3, §5).

Independent references: the closed forms of the ScaledArm family (F = -m/(1+m) I), the arms' own
``mass_matrix``/``coriolis``/``gravity`` (what the interval enclosures must contain), and dense sampling of
the box and the tube through eq. (4.6)'s one definition, ``_perturbation_terms``.
"""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest

from conftest import EXACT, SCENARIOS, run_cli, write_scenario
from robustarm import progress
from robustarm import (
    ConstantReference,
    CosineReference,
    PlanarArm,
    QuinticReference,
    ScaledArm,
    SeedTwoLinkArm,
    UncertainArm,
    design_pole_clustering,
    load_scenario,
    uncertainty_bounds,
)
from robustarm.analysis.intervals import Ball
from robustarm.analysis.arm_enclosures import planar_terms, seed_terms
from robustarm.analysis.uncertainty import MAX_CELLS, ROUNDING, UNCERTIFIABLE, _Problem, _reference_terms
from robustarm.analysis.verification import _perturbation_terms
from robustarm.errors import InputError, ScenarioError
from robustarm.scenario.arm import BOUNDS_MARGIN

SEED_REFERENCE = CosineReference((1.5, 1.0), (1.0, 1.0), (0.5, 1.0))
FAST = dict(max_cells=6000, samples=200)  # a small budget: the upper bounds stay sound, only looser


def _dense(problem: _Problem, count: int, rng) -> np.ndarray:
    """||F||, ||E||, ||w|` at ``count`` random points of the box x tube, corners of the parameters included."""
    lo, hi = problem.root
    z = lo + (hi - lo) * rng.random((count, len(lo)))
    corner = rng.random((count, len(lo))) < 0.5
    params = slice(1 + 2 * problem.n, None)
    z[::2, params] = np.where(corner, lo, hi)[::2, params]  # half of them at parameter corners
    return np.array([problem.exact(p) for p in z])


# --- §5 closed forms -------------------------------------------------------------------------


@pytest.mark.parametrize("a, b", [(0.0, 0.4), (-0.3, 0.4), (-0.5, 0.1), (0.2, 0.2), (-0.2, -0.1)])
def test_delta_f_over_a_relative_mass_range_is_the_closed_form(a, b):
    family = UncertainArm(SeedTwoLinkArm(), mass=(a, b), coriolis=(-0.1, 0.1))
    bounds = uncertainty_bounds(family, SEED_REFERENCE, 2.0, tube_q=0.1, tube_qdot=0.1, **FAST)
    closed = max(abs(a) / (1 + a), abs(b) / (1 + b))
    # the upper bound is the closed form inflated by ROUNDING (1e-9) against round-off in evaluating (4.6)
    assert closed <= bounds.delta_f.upper <= closed * (1 + ROUNDING) + 1e-15
    # the lower bound is the plant at the worst end, through eq. (4.6)'s own definition: attained, so equal
    assert bounds.delta_f.lower == pytest.approx(closed, rel=1e-12, abs=1e-12)
    assert bounds.worst["delta_f"].parameters["mass"] in (a, b)


def test_the_dissertations_perturbed_plant_has_norm_f_0_4_over_1_4(rng):
    plant = ScaledArm(SeedTwoLinkArm(), mass_error=0.4, coriolis_error=0.2, gravity_error=0.2)
    for _ in range(20):
        q, qdot, qd, qdd = rng.normal(size=(4, 2))
        _, F, _ = _perturbation_terms(plant, SeedTwoLinkArm(), q, qdot, qd, qdd)
        assert F == pytest.approx(0.4 / 1.4, rel=1e-12, abs=1e-12)
    family = UncertainArm(SeedTwoLinkArm(), mass=(0.4, 0.4), coriolis=(0.2, 0.2), gravity=(0.2, 0.2))
    bounds = uncertainty_bounds(family, SEED_REFERENCE, 1.0, tube_q=0.0, tube_qdot=0.0, **FAST)
    assert bounds.delta_f.upper == pytest.approx(0.4 / 1.4, rel=2 * ROUNDING)


def test_a_dh_arm_with_a_mass_range_has_closed_forms():
    nominal = load_scenario(SCENARIOS / "puma560_dh.toml").nominal
    reference = CosineReference((0.3,) * 6, (2.0,) * 6, (0.0,) * 6)
    family = UncertainArm(nominal, mass=(-0.2, 0.3))
    bounds = uncertainty_bounds(family, reference, 3.0, tube_q=0.1, tube_qdot=0.1, samples=50)
    f = max(0.2 / 0.8, 0.3 / 1.3)
    assert bounds.delta_f.upper == pytest.approx(f, rel=2 * ROUNDING)
    assert bounds.delta_e.upper == 0.0 and bounds.delta_e.lower == 0.0    # C = (1 + 0) C0
    # w = m/(1+m) q''_d; sup ||q''_d|| = ||0.3 * 2^2 * 1|| sqrt(6) at t = 0 (cos = 1)
    peak = 0.3 * 4.0 * np.sqrt(6.0)
    assert f * peak <= bounds.delta_w.upper <= f * peak * (1 + 1e-6)
    assert bounds.delta_w.lower <= bounds.delta_w.upper


def test_per_link_masses_need_a_planar_arm():
    with pytest.raises(InputError, match="^masses: .*planar"):
        UncertainArm(SeedTwoLinkArm(), masses=((1.0, 2.0), (9.0, 11.0)))


# --- the enclosures ------------------------------------------------------------------------------


def test_ball_terms_at_a_point_are_the_arms_terms(rng):
    arm = PlanarArm((1.0, 2.0, 0.5), (1.0, 0.7, 0.4))
    q, qdot = rng.normal(size=(2, 6, 3))
    M, C, N = planar_terms(arm, Ball(q), Ball(qdot), Ball(np.broadcast_to(np.array(arm.masses), (6, 3))))
    seed = SeedTwoLinkArm()
    Ms, Cs, Ns = seed_terms(seed, Ball(q[:, :2]), Ball(qdot[:, :2]))
    for i in range(6):
        np.testing.assert_allclose(M.c[i], arm.mass_matrix(q[i]), **EXACT)
        np.testing.assert_allclose(C.c[i], arm.coriolis(q[i], qdot[i]), rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(N.c[i], arm.gravity(q[i]), rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(Ms.c[i], seed.mass_matrix(q[i, :2]), **EXACT)
        np.testing.assert_allclose(Cs.c[i], seed.coriolis(q[i, :2], qdot[i, :2]), rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(Ns.c[i], seed.gravity(q[i, :2]), rtol=1e-12, atol=1e-11)
    assert not (M.r.any() or C.r.any() or N.r.any())


@pytest.mark.parametrize("radius", [0.05, 0.5, 4.0])
def test_ball_terms_contain_every_arm_in_the_box(rng, radius):
    centre, masses = rng.normal(size=(1, 3)), np.array([[1.0, 2.0, 0.5]])
    M, C, N = planar_terms(PlanarArm((1.0, 2.0, 0.5), (1.0, 0.7, 0.4)), Ball(centre, radius),
                            Ball(centre, radius), Ball(masses, 0.2))
    for _ in range(500):
        q, qdot = centre[0] + radius * rng.uniform(-1, 1, size=(2, 3))
        arm = PlanarArm(tuple(masses[0] + 0.2 * rng.uniform(-1, 1, 3)), (1.0, 0.7, 0.4))
        for ball, value in ((M, arm.mass_matrix(q)), (C, arm.coriolis(q, qdot)), (N, arm.gravity(q))):
            assert np.all(np.abs(value - ball.c[0]) <= ball.r[0] * (1 + 1e-12) + 1e-12)


@pytest.mark.parametrize("reference", [SEED_REFERENCE, QuinticReference((0.0, 1.0), (1.0, -0.5), 2.0, 0.5),
                                       ConstantReference((0.3, 1.2))], ids=["cosine", "quintic", "constant"])
def test_reference_enclosures_are_the_reference_and_contain_it(rng, reference):
    t = np.linspace(0.0, 3.0, 13)
    exact = reference.evaluate(t)
    for ball, value in zip(_reference_terms(reference, Ball(t), 2), exact):
        np.testing.assert_allclose(ball.c, value, rtol=1e-12, atol=1e-12)
    centres, radius = rng.uniform(0.0, 3.0, 40), 0.2
    balls = _reference_terms(reference, Ball(centres, radius), 2)
    for _ in range(50):
        inside = centres + radius * rng.uniform(-1, 1, 40)
        for ball, value in zip(balls, reference.evaluate(inside)):
            assert np.all(np.abs(value - ball.c) <= ball.r * (1 + 1e-12) + 1e-12)


# --- §5: dense sampling never exceeds the sound upper bound ---------------------------------------


@pytest.mark.parametrize("tube_q, tube_qdot", [(0.3, 1.0), (4.0, 4.0)])   # a tube and one holding every angle
def test_dense_sampling_of_the_seed_box_never_exceeds_the_upper_bounds(rng, tube_q, tube_qdot):
    family = UncertainArm(SeedTwoLinkArm(), mass=(0.0, 0.4), coriolis=(-0.2, 0.2), gravity=(-0.2, 0.2),
                          viscous=(0.0, 0.5), coulomb=(0.0, 0.3))
    bounds = uncertainty_bounds(family, SEED_REFERENCE, 10.0, tube_q=tube_q, tube_qdot=tube_qdot, samples=200,
                                max_cells=4000)   # finite with the centred form; sound at any budget
    sampled = _dense(_Problem(family, SEED_REFERENCE, 10.0, tube_q, tube_qdot), 3000, rng).max(axis=0)
    for k, name in enumerate(("delta_f", "delta_e", "delta_w")):
        pair = getattr(bounds, name)
        assert np.isfinite(pair.upper), name
        assert sampled[k] <= pair.upper, name
        assert pair.lower <= pair.upper, name
        # the reported worst point is a point of the box and the tube, its value by eq. (4.6)
        worst = bounds.worst[name]
        q_d, qd_d, qdd_d = SEED_REFERENCE.evaluate(worst.t)
        assert np.all(np.abs(np.asarray(worst.q) - q_d) <= tube_q + 1e-12)
        assert np.all(np.abs(np.asarray(worst.qdot) - qd_d) <= tube_qdot + 1e-12)
        plant = family.plant(list(worst.parameters.values()))
        E, F, w = _perturbation_terms(plant, SeedTwoLinkArm(), np.asarray(worst.q), np.asarray(worst.qdot), qd_d,
                                      qdd_d)
        assert {"delta_f": F, "delta_e": E, "delta_w": w}[name] == pytest.approx(pair.lower, rel=1e-12, abs=1e-12)


PLANAR_FAMILY = dict(masses=((1.95, 2.05), (0.97, 1.03)), payload=(0.0, 0.02), mass=(-0.05, 0.05),
                     coriolis=(-0.1, 0.1), gravity=(-0.1, 0.1), viscous=(0.0, 0.1))


def test_dense_sampling_of_a_planar_box_with_masses_and_payload_never_exceeds_the_upper_bounds(rng):
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), **PLANAR_FAMILY)
    reference = ConstantReference((0.3, 1.2))
    bounds = uncertainty_bounds(family, reference, 1.0, tube_q=0.05, tube_qdot=0.2, **FAST)
    sampled = _dense(_Problem(family, reference, 1.0, 0.05, 0.2), 3000, rng).max(axis=0)
    for k, name in enumerate(("delta_f", "delta_e", "delta_w")):
        pair = getattr(bounds, name)
        assert np.isfinite(pair.upper) and sampled[k] <= pair.upper and pair.lower <= pair.upper, name
    assert bounds.certifiable


def test_a_search_out_of_budget_says_so_and_keeps_a_sound_number():
    """Per-link masses on a moving reference: more dimensions than the budget closes. The status says the budget
    ran out; the upper bound stays above everything dense sampling finds. With one cell over the whole motion
    the enclosure of M^-1 fails: the upper bound is inf, never a finite number below the truth."""
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), **PLANAR_FAMILY)
    reference = QuinticReference((0.0, 1.0), (1.0, 1.5), 2.0)
    bounds = uncertainty_bounds(family, reference, 3.0, tube_q=0.05, tube_qdot=0.2, max_cells=2000, samples=100)
    assert bounds.status == "max_evaluations" and "budget ran out" in bounds.verdict
    sampled = _dense(_Problem(family, reference, 3.0, 0.05, 0.2), 400, np.random.default_rng(5)).max(axis=0)
    for k, name in enumerate(("delta_f", "delta_e", "delta_w")):
        pair = getattr(bounds, name)
        assert sampled[k] <= pair.upper and pair.lower <= pair.upper, name
    wide = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), masses=((1.0, 3.0), (0.5, 1.5)))
    coarse = uncertainty_bounds(wide, reference, 3.0, tube_q=0.3, tube_qdot=0.2, max_cells=1, time_cells=1,
                                samples=20)
    assert coarse.delta_f.upper == np.inf and not coarse.certifiable and coarse.status == "max_evaluations"


def test_a_derivation_out_of_time_says_so_and_keeps_sound_upper_bounds():
    """The same box with a budget of cells it would take seconds to spend, stopped by a time limit of 0.3 s: the
    status and the verdict say the time ran out, each bound's method too, and every upper bound is still above
    everything dense sampling finds."""
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), **PLANAR_FAMILY)
    reference = QuinticReference((0.0, 1.0), (1.0, 1.5), 2.0)
    start = time.monotonic()
    bounds = uncertainty_bounds(family, reference, 3.0, tube_q=0.05, tube_qdot=0.2, max_cells=10**6, samples=100,
                                time_limit=0.3)
    assert time.monotonic() - start < 3.0    # the limit, not the million cells, ended it
    assert bounds.status == "time_limit" and "time limit (0.3 s) ran out" in bounds.verdict
    assert bounds.cells < 3 * 10**6
    sampled = _dense(_Problem(family, reference, 3.0, 0.05, 0.2), 400, np.random.default_rng(5)).max(axis=0)
    for k, name in enumerate(("delta_f", "delta_e", "delta_w")):
        pair = getattr(bounds, name)
        assert sampled[k] <= pair.upper and pair.lower <= pair.upper, name
        assert "time limit" in pair.method, pair.method
    with pytest.raises(InputError, match="time_limit"):
        uncertainty_bounds(family, reference, 3.0, tube_q=0.05, tube_qdot=0.2, time_limit=0.0)


def test_the_derivation_reports_through_the_progress_sink_from_the_start(monkeypatch):
    """No callable passed: the lines go to the enclosing ``progress.reporting`` sink (the CLI's, the studio's),
    each naming the bound being derived and its interval, the cells increasing."""
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), **PLANAR_FAMILY)
    lines = []
    with progress.reporting(lines.append):
        uncertainty_bounds(family, QuinticReference((0.0, 1.0), (1.0, 1.5), 2.0), 3.0, tube_q=0.05, tube_qdot=0.2,
                           max_cells=600, samples=20)
    assert lines[0].startswith("bounds: 0 of 1800 cells (0 %); sampling the box"), lines[0]
    cells = [int(m[1]) for m in (re.match(r"bounds: (\d+) of 1800 cells", line) for line in lines) if m]
    assert len(cells) == len(lines) and np.all(np.diff(cells) >= 0) and cells[-1] > 1200
    assert {name for name in ("delta_f", "delta_e", "delta_w") if any(f"; {name} in [" in x for x in lines)} == {
        "delta_f", "delta_e", "delta_w"}


def test_uncertainty_time_limit_is_a_scenario_key(tmp_path, capsys):
    text = _with(SEED, "[uncertainty]\nmass = [0.0, 0.4]\ncoriolis = [-0.2, 0.2]\nviscous = [0.0, 0.5]\n"
                       "state_tube = [0.5, 2.0]\nmax_cells = 10000000\ntime_limit = 0.5\n")
    start = time.monotonic()
    code, out, err = run_cli(capsys, "bounds", write_scenario(tmp_path, text), "--json")
    assert code == 0 and time.monotonic() - start < 10.0, err
    data = json.loads(out)
    assert data["status"] == "time_limit" and "time limit (0.5 s) ran out" in data["verdict"]
    with pytest.raises(ScenarioError, match=r"\[uncertainty\] time_limit: expected a finite number > 0 .*got -1"):
        load_scenario(write_scenario(tmp_path, _with(SEED, "[uncertainty]\nmass = [0.0, 0.4]\ntime_limit = -1\n")))


def test_a_constant_reference_with_no_tube_is_bounded_tightly():
    """At one state (a set-point, no tube) only the parameters vary: the bounds close to the exact sup."""
    family = UncertainArm(SeedTwoLinkArm(), mass=(0.0, 0.4), coriolis=(-0.2, 0.2), gravity=(-0.2, 0.2))
    bounds = uncertainty_bounds(family, ConstantReference((0.3, 1.2)), 1.0, tube_q=0.0, tube_qdot=0.0, **FAST)
    for name in ("delta_e", "delta_w"):
        pair = getattr(bounds, name)
        assert pair.lower <= pair.upper <= pair.lower * (1 + 0.02) + 1e-12, name   # rtol = 0.02


def test_an_uncertifiable_range_is_said_plainly():
    family = UncertainArm(SeedTwoLinkArm(), mass=(-0.6, 0.2))    # ||F|| = 0.6/0.4 = 1.5
    bounds = uncertainty_bounds(family, SEED_REFERENCE, 1.0, tube_q=0.1, tube_qdot=0.1, **FAST)
    assert bounds.delta_f.upper == pytest.approx(1.5, rel=2 * ROUNDING)
    assert not bounds.certifiable and UNCERTIFIABLE in bounds.verdict


def test_bad_arguments_are_input_errors():
    family = UncertainArm(SeedTwoLinkArm(), mass=(0.0, 0.4))
    with pytest.raises(InputError, match="^mass: expected lo <= hi"):
        UncertainArm(SeedTwoLinkArm(), mass=(0.4, 0.0))
    with pytest.raises(InputError, match="^gravity: expected numbers > -1"):
        UncertainArm(SeedTwoLinkArm(), gravity=(-1.0, 0.0))
    with pytest.raises(InputError, match="^state_tube"):
        uncertainty_bounds(family, SEED_REFERENCE, 1.0, tube_q=-1.0, tube_qdot=0.0)
    with pytest.raises(InputError, match="^reference: expected a reference of 2 joints"):
        uncertainty_bounds(family, CosineReference((1.0,), (1.0,), (0.0,)), 1.0, tube_q=0.0, tube_qdot=0.0)


# --- §1: the [uncertainty] table ---------------------------------------------------------------------

SEED = (SCENARIOS / "seed_two_link.toml").read_text()


def _with(text: str, extra: str) -> str:
    return text + "\n" + extra


@pytest.mark.parametrize("table, pattern", [
    ("[uncertainty]\nmas = [0.0, 0.1]\n", r"\[uncertainty\]: unknown key 'mas'"),
    ("[uncertainty]\nmass = [0.3, 0.1]\n", r"\[uncertainty\] mass: expected lo <= hi"),
    ("[uncertainty]\nmass = 0.3\n", r"\[uncertainty\] mass: expected a range"),
    ("[uncertainty]\nmasses = [[1.0, 2.0], [9.0, 11.0]]\n", r"\[uncertainty\] masses: per-link mass ranges need a "
                                                            r"planar arm"),
    ("[uncertainty]\npayload = [0.0, 1.0]\n", r"\[uncertainty\] payload: .*planar arm"),
    ("[uncertainty]\nstate_tube = [0.1]\n", r"\[uncertainty\] state_tube: expected a range"),
    ("[uncertainty]\nstate_tube = [-0.1, 0.2]\n", r"\[uncertainty\] state_tube: expected two numbers >= 0"),
])
def test_uncertainty_table_errors_name_file_table_and_key(tmp_path, table, pattern):
    path = write_scenario(tmp_path, _with(SEED, table))
    with pytest.raises(ScenarioError, match=f"^{tmp_path}.*{pattern}"):
        load_scenario(path)


def test_the_tube_defaults_to_the_initial_errors_size(tmp_path):
    s = load_scenario(write_scenario(tmp_path, _with(SEED, "[uncertainty]\nmass = [0.0, 0.4]\n")))
    # q0 = (-2, -2), q_d(0) = (2, 2): the largest entry of the initial error is 4 (rad, and rad/s for the rate)
    assert (s.uncertainty.tube_q, s.uncertainty.tube_qdot) == (4.0, 4.0)
    assert s.bounds is None and s.spec.delta_e == 40.0


def test_a_true_plant_cannot_be_combined_with_uncertainty(tmp_path):
    text = _with(SEED, '[true_plant]\nmodel = "planar"\nmasses = [2.0, 10.0]\nlengths = [1.0, 1.0]\n'
                       "[uncertainty]\nmass = [0.0, 0.4]\n")
    with pytest.raises(ScenarioError, match=r"\[uncertainty\]: .*\[true_plant\]"):
        load_scenario(write_scenario(tmp_path, text))


# --- §3: bounds = "from_uncertainty" ------------------------------------------------------------------


@pytest.mark.usefixtures("derived_bounds_once")
def test_from_uncertainty_sets_the_specs_bounds_from_the_upper_bounds(tmp_path):
    s = load_scenario(SCENARIOS / "seed_two_link_uncertainty.toml")
    assert s.bounds_margin == BOUNDS_MARGIN == 1.05
    assert s.spec.delta_f == pytest.approx(1.05 * 0.4 / 1.4, rel=2 * ROUNDING)
    assert s.spec.delta_e == pytest.approx(1.05 * s.bounds.delta_e.upper, rel=1e-12, abs=1e-12)
    design = design_pole_clustering(s.spec)
    assert design.certificate.holds


@pytest.mark.parametrize("controller, pattern", [
    ('bounds = "from_uncertainty"\n', r"\[controller\] bounds: .*needs an \[uncertainty\] table"),
    ('bounds = "guessed"\n', r"\[controller\] bounds: expected one of \['given', 'from_uncertainty'\]"),
    ("bounds_margin = 1.2\n", r"\[controller\] bounds_margin: applies only with bounds = 'from_uncertainty'"),
])
def test_controller_bounds_errors(tmp_path, controller, pattern):
    text = SEED.replace('type = "pole_clustering"\n', 'type = "pole_clustering"\n' + controller)
    with pytest.raises(ScenarioError, match=pattern):
        load_scenario(write_scenario(tmp_path, text))


def test_from_uncertainty_refuses_given_deltas_and_an_uncertifiable_range(tmp_path):
    text = SEED.replace('type = "pole_clustering"\n', 'type = "pole_clustering"\nbounds = "from_uncertainty"\n')
    with pytest.raises(ScenarioError, match=r"\[controller\] delta_f: comes from \[uncertainty\]"):
        load_scenario(write_scenario(tmp_path, _with(text, "[uncertainty]\nmass = [0.0, 0.4]\n")))
    text = text.replace("delta_f = 0.5\ndelta_e = 40.0\n", "")
    with pytest.raises(ScenarioError, match=rf"\[controller\] bounds: delta_f .* >= 1: {UNCERTIFIABLE}"):
        load_scenario(write_scenario(tmp_path, _with(text, "[uncertainty]\nmass = [-0.6, 0.4]\nstate_tube = "
                                                           "[0.1, 0.1]\n")))


# --- the command --------------------------------------------------------------------------------------


def test_bounds_json_prints_each_bound_with_upper_lower_and_worst(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "INTERVAL", 0.0)   # every progress update reported
    text = _with(SEED, "[uncertainty]\nmass = [0.0, 0.4]\ncoriolis = [-0.2, 0.2]\nstate_tube = [0.2, 0.5]\n")
    code, out, err = run_cli(capsys, "bounds", write_scenario(tmp_path, text), "--json")
    assert code == 0, err
    data = json.loads(out)
    for name in ("delta_f", "delta_e", "delta_w"):
        assert data[name]["lower"] <= data[name]["upper"]
        assert set(data["worst"][name]) == {"value", "t", "q", "qdot", "parameters"}
    assert data["delta_f"]["upper"] == pytest.approx(0.4 / 1.4, rel=2 * ROUNDING)
    assert data["certifiable"] is True and "provenance" in data
    assert re.search(rf"^robustarm: bounds: \d+ of {3 * MAX_CELLS} cells \(\d+ %\); delta_\w in \[", err, re.M), err


def test_bounds_without_an_uncertainty_table_is_exit_2(tmp_path, capsys):
    code, out, err = run_cli(capsys, "bounds", SCENARIOS / "seed_two_link.toml")
    assert code == 2 and err.count("\n") == 1 and "[uncertainty]: expected a table" in err


@pytest.mark.usefixtures("derived_bounds_once")
def test_design_from_uncertainty_says_whether_a_certified_design_exists(capsys):
    code, out, err = run_cli(capsys, "design", SCENARIOS / "seed_two_link_uncertainty.toml", "--json")
    assert code == 0, err
    block = json.loads(out)["from_uncertainty"]
    assert block["certified"] is True and block["bounds_margin"] == 1.05
    assert block["delta_f"] == pytest.approx(1.05 * block["bounds"]["delta_f"]["upper"], rel=1e-12, abs=1e-12)
    assert all(v >= 0 for v in block["condition_margins"].values())


# --- §5: a campaign over the same box confirms the guarantee on every sample -------------------------


@pytest.mark.usefixtures("derived_bounds_once")
def test_a_campaign_over_the_box_confirms_the_guarantee_on_every_sample(tmp_path, monkeypatch):
    """A campaign over the [uncertainty] box itself (32 samples of the mass, Coriolis and gravity errors drawn in it, on
    the compiled engine) under the design from its bounds: every sample succeeds and stays in the tube the bounds assumed
    (|q - q_d| by the campaign's own max_error; |q' - q'_d| along the same members' trajectories), and each
    plant's own E(t), F(t), w(t) stay inside delta_e, delta_f and the derived delta_w (``plant_bound_use``), so
    the design's guarantee covers every sample."""
    import dataclasses
    import tomllib

    import pyarrow.parquet as pq

    from robustarm import ComputedTorqueLaw, simulate_many

    from robustarm.analysis.verification import plant_bound_use
    from robustarm.scenario.campaign import parse_campaign
    from robustarm.studies.campaign import _samples, run_campaign, sample_parameters

    path = SCENARIOS / "seed_two_link_uncertainty.toml"
    data = tomllib.loads(path.read_text())
    s = load_scenario(path)
    family, u = s.uncertainty.family, s.uncertainty
    data["campaign"] = {"mass": list(family.mass), "coriolis": list(family.coriolis), "gravity": list(family.gravity),
                        "chunk_size": 16, "pass_max_error_after_settle": 1.0}
    samples = 32
    derived = []   # the campaign derives the bounds once (its own read), not again in each chunk's
    real = type(s.uncertainty).bounds
    monkeypatch.setattr(type(s.uncertainty), "bounds", lambda self, *a, **k: derived.append(1) or real(self, *a, **k))
    result = run_campaign(data, samples=samples, seed=3, executor="serial", out_dir=tmp_path / "campaign",
                          simulator="batched")
    table = pq.read_table(tmp_path / "campaign" / "samples.parquet").to_pydict()
    assert len(table["status"]) == samples and set(table["status"]) == {"success"}
    for key, r in (("mass", family.mass), ("coriolis", family.coriolis), ("gravity", family.gravity)):
        assert min(table[key]) >= r[0] and max(table[key]) <= r[1]                 # the samples are the box's
    assert max(table["max_error"]) <= u.tube_q and result.passed_fraction == 1.0
    assert len(derived) == 1
    design = design_pole_clustering(s.spec)
    members = _samples(s, sample_parameters(parse_campaign(data), samples, 3))
    options = dataclasses.replace(s.options, rtol=1e-8, atol=1e-10)
    runs = simulate_many([m.plant for m in members], ComputedTorqueLaw(s.nominal, design.K), s.reference,
                         np.array([m.q0 for m in members]), s.qdot0, options, engine="dopri5")
    q_d, qd_d, _ = s.reference.evaluate(runs.t)
    assert np.abs(runs.q - q_d).max() <= u.tube_q and np.abs(runs.qdot - qd_d).max() <= u.tube_qdot
    for b, member in enumerate(members):
        use = plant_bound_use(member.plant, member.nominal, runs.member(b), member.reference, member.spec,
                              delta_w=s.bounds.delta_w.upper)
        assert use.inside_bounds, (b, use.verdict)


@pytest.mark.usefixtures("derived_bounds_once")
def test_optimize_from_uncertainty_reports_the_bounds_it_designed_for(capsys):
    code, out, err = run_cli(capsys, "optimize", SCENARIOS / "seed_two_link_uncertainty.toml", "--max-evaluations",
                             "2", "--json")
    assert code == 0, err
    data = json.loads(out)
    block = data["from_uncertainty"]
    assert block["certified"] is data["certificate"]["holds"] is True
    assert data["spec"]["delta_e"] == pytest.approx(block["delta_e"], rel=1e-12)
    assert block["delta_e"] == pytest.approx(1.05 * block["bounds"]["delta_e"]["upper"], rel=1e-12)


@pytest.mark.usefixtures("derived_bounds_once")
def test_verify_checks_w_against_the_derived_bound_of_a_from_uncertainty_design(monkeypatch):
    """The real plant's ||w|| is checked against the derived sound bound (the sampled verification and the
    margin, which do not involve w, are stubbed out here: they have their own tests)."""
    from robustarm.studies import verify

    monkeypatch.setattr(verify, "verify_design", lambda *a, **k: None)
    monkeypatch.setattr(verify, "guaranteed_margin", lambda *a, **k: None)
    s = load_scenario(SCENARIOS / "seed_two_link_uncertainty.toml")
    checked = verify.verify_scenario(s, samples=1)
    use = checked.bound_use
    assert use.delta_w == s.bounds.delta_w.upper and use.max_w_ratio is not None
    assert use.max_w_norm <= use.delta_w and use.inside_bounds
    # the run stays in the tube (the initial error 0.2 rad is its largest offset), a tighter one it leaves
    tube, run = checked.tube, checked.run.result
    assert checked.tube_required and tube.inside and tube.max_q_offset == pytest.approx(0.2, abs=1e-12)
    q_d, qd_d, _ = s.reference.evaluate(run.t)
    assert tube.max_qdot_offset == np.abs(run.qdot - qd_d).max() <= s.uncertainty.tube_qdot
    from robustarm.analysis.uncertainty import tube_use
    tight = tube_use(run.t, run.q, run.qdot, s.reference, 0.1, 2.0)
    assert not tight.inside and "OUTSIDE" in tight.verdict and tight.as_dict()["max_q_offset"] == tube.max_q_offset


def test_bounds_shows_an_uncertifiable_from_uncertainty_box_that_design_refuses(capsys, tmp_path):
    """bounds = "from_uncertainty" on a box whose delta_f reaches 1: `design` refuses the file (exit 2, naming
    bounds), while `bounds` still prints the bounds, the worst plant and state, and the verdict (exit 0)."""
    text = (SCENARIOS / "planar_three_link_uncertainty.toml").read_text()
    lines = [line for line in text.splitlines() if not line.startswith(("delta_f", "delta_e", "epsilon", "r ="))]
    text = "\n".join(lines).replace("[controller]", '[controller]\nbounds = "from_uncertainty"')
    text = text.replace("[uncertainty]", "[uncertainty]\nmax_cells = 200")
    path = write_scenario(tmp_path, text)
    code, _, err = run_cli(capsys, "design", path)
    assert code == 2 and "[controller] bounds: delta_f from [uncertainty]" in err and UNCERTIFIABLE in err
    code, out, err = run_cli(capsys, "bounds", path, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["certifiable"] is False and data["delta_f"]["lower"] >= 1 and UNCERTIFIABLE in data["verdict"]
    assert len(data["worst"]["delta_f"]["q"]) == 3 and data["provenance"]["settings"]["scenario"] == str(path)


SEED_FROM_UNCERTAINTY = (SCENARIOS / "seed_two_link_uncertainty.toml").read_text()


def _uncertainty(body: str) -> str:
    """The seed from_uncertainty scenario with its [uncertainty] table's body replaced (small budgets: cheap)."""
    head, rest = SEED_FROM_UNCERTAINTY.split("[uncertainty]\n", 1)
    return head + "[uncertainty]\n" + body + "\n[controller]" + rest.split("\n[controller]", 1)[1]


@pytest.mark.parametrize("body, keys, derived", [
    ("mass = [0.0, 0.0]\nmax_cells = 50\n", "mass", "delta_f derived from them is 0"),
    ("max_cells = 50\n", r"mass, masses, payload \(none given\)", "delta_f derived from them is 0"),
    ("coulomb = [0.0, 1.0]\nmax_cells = 50\n", r"mass, masses, payload \(none given\)", "delta_f derived from them is 0"),
    ("mass = [0.0, 0.4]\ncoriolis = [-0.2, 0.2]\nstate_tube = [0.5, 2.0]\nmax_cells = 1\n",
     "mass, coriolis, state_tube, max_cells", r"delta_e derived from them is inf \(not closed\)"),
])
def test_a_derived_bound_no_design_can_use_names_its_uncertainty_keys(tmp_path, capsys, body, keys, derived):
    """delta_f = 0 (no range of M) and delta_e = inf (a budget of one cell) name the [uncertainty] keys they came
    from and the derived number, not a [controller] key; `bounds` still prints what it derived (exit 0)."""
    path = write_scenario(tmp_path, _uncertainty(body))
    code, _, err = run_cli(capsys, "design", path)
    assert code == 2 and err.count("\n") == 1 and "[controller] delta" not in err, err
    assert re.search(rf"\[uncertainty\] {keys}: {derived}", err), err
    code, out, err = run_cli(capsys, "bounds", path)
    assert code == 0 and "delta_f: upper" in out and "delta_e: upper" in out, err


@pytest.mark.parametrize("line, key", [
    ("masses = [[1e-300, 1e-300], [1e-300, 1e-300], [1e-300, 1e-300]]", r"masses\[0\]"),
    ("payload = [0.0, 1e308]", "payload"),
    ("viscous = [0.0, 1e308]", "viscous"),
    ("state_tube = [1e308, 1e308]", "state_tube"),
])
def test_uncertainty_values_past_the_physical_ranges_are_refused_naming_the_key(tmp_path, capsys, line, key):
    """Past limits.py's physical ranges a value is exit 2 naming the key (once: LinAlgError, SVD did not converge,
    'qdot: expected finite entries' or 'found nan')."""
    text = (SCENARIOS / "planar_three_link_uncertainty.toml").read_text()
    head, rest = text.split("[uncertainty]\n", 1)
    name = line.split(" = ")[0]
    body = [existing for existing in rest.splitlines() if not existing.startswith(name + " ")]
    text = head + f"[uncertainty]\n{line}\nmax_cells = 50\n" + "\n".join(body)
    code, _, err = run_cli(capsys, "bounds", write_scenario(tmp_path, text))
    assert code == 2 and err.count("\n") == 1 and "physical range" in err, err
    assert re.search(rf"\[uncertainty\] {key}: expected a number in \[", err), err


def test_a_bound_pair_is_never_nan():
    """An overflow (inf - inf) is no number: the sound upper bound is then inf and the best found 0."""
    from robustarm.analysis.uncertainty import BoundPair

    pair = BoundPair(float("nan"), float("nan"), "test")
    assert pair.upper == np.inf and pair.lower == 0.0


def test_uncertainty_is_checked_before_a_cartesian_paths_inverse_kinematics(tmp_path, monkeypatch):
    """A bad [uncertainty] value of a Cartesian scenario is refused before any IK runs (the IK would take 15-45 s)."""
    import robustarm.scenario.task as task

    def no_ik(*args, **kwargs):
        raise AssertionError("the inverse kinematics ran before [uncertainty] was checked")

    monkeypatch.setattr(task, "_joint_reference", no_ik)
    text = (SCENARIOS / "ur5_circle_uncertainty.toml").read_text().replace("coulomb = [0.0, 1.0]", "coulomb = [1.0, 0.0]")
    with pytest.raises(ScenarioError, match=r"\[uncertainty\] coulomb: expected lo <= hi"):
        load_scenario(write_scenario(tmp_path, text))
    text = (SCENARIOS / "ur5_circle_uncertainty.toml").read_text().replace("alpha1 = 60.0", "alpha1 = -1.0")
    with pytest.raises(ScenarioError, match=r"\[controller\] alpha1"):
        load_scenario(write_scenario(tmp_path, text))

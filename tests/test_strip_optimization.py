"""The optimal strip (dissertation ch. 5 future work): certified and no worse than the dissertation."""

from __future__ import annotations

import numpy as np
import pytest

from robustarm.errors import NoCertifiedDesign

from conftest import SCENARIOS
from robustarm import load_scenario, run_scenario
from robustarm.studies.strip import optimize_strip


@pytest.fixture(scope="module")
def seed():
    scenario = load_scenario(SCENARIOS / "seed_two_link.toml")
    return scenario, run_scenario(scenario)


def test_min_peak_torque_is_certified_and_beats_the_dissertation(seed):
    scenario, dissertation = seed
    best = optimize_strip(scenario, objective="min_peak_torque", max_evaluations=40)
    assert best.design.certificate.holds
    assert best.design.spec.alpha1 >= scenario.spec.alpha1  # the required decay is kept
    assert np.all(best.design.closed_loop_poles.real > -scenario.spec.alpha2)
    assert max(best.peak_torque) <= max(dissertation.metrics.peak_torque)
    assert best.value == pytest.approx(max(best.run.metrics.peak_torque), rel=1e-12)


def test_max_decay_respects_the_torque_limit(seed):
    scenario, _ = seed
    best = optimize_strip(scenario, objective="max_decay", torque_limit=20000.0, max_evaluations=40)
    assert best.design.certificate.holds
    assert best.value >= scenario.spec.alpha1
    assert max(best.peak_torque) <= 20000.0 * (1 + 1e-6)
    assert np.max(best.design.closed_loop_poles.real) < -best.value  # the guaranteed decay holds nominally


def test_min_delta_keeps_the_strip(seed):
    scenario, _ = seed
    best = optimize_strip(scenario, objective="min_delta", max_evaluations=40)
    assert best.design.certificate.holds
    assert best.value <= scenario.spec.delta
    assert best.design.hinf_norm <= best.value


def test_infeasible_torque_limit_is_a_clear_error(seed):
    scenario, _ = seed
    # The gentlest certified design for these bounds already needs ~8.5e3 N m from q(0) = (-2, -2).
    with pytest.raises(NoCertifiedDesign, match=r"no certified design found for max_decay under the torque limit"):
        optimize_strip(scenario, objective="max_decay", torque_limit=1000.0, max_evaluations=20)


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(objective="fastest"), r"objective: expected one of"),
    (dict(objective="max_decay"), r"torque_limit: the objective 'max_decay' needs a per-joint torque limit"),
    (dict(objective="min_delta", torque_limit=-1.0), r"torque_limit: expected positive numbers"),
])
def test_bad_arguments(seed, kwargs, message):
    with pytest.raises(ValueError, match=message):
        optimize_strip(seed[0], **kwargs)

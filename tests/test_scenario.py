"""Scenario files: the shipped ones load, and the packaged seed matches scenarios/."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from conftest import SCENARIOS
from robustarm import PlanarArm, ScaledArm, SeedTwoLinkArm, load_scenario
from robustarm.studies.reproduction import seed_scenario


@pytest.mark.parametrize("name", ["seed_two_link_campaign.toml", "seed_two_link_compare.toml", "puma560_dh.toml",
                                  "ur5_circle.toml", "planar_two_link_via_points.toml",
                                  "seed_two_link_uncertainty.toml", "ur5_circle_uncertainty.toml",
                                  "seed_two_link_motors.toml"])
def test_packaged_scenarios_are_the_ones_in_scenarios(name):
    packaged = resources.files("robustarm.data").joinpath(name).read_text()
    assert packaged == (SCENARIOS / name).read_text()


def test_packaged_seed_scenario_is_the_one_in_scenarios():
    packaged = resources.files("robustarm.data").joinpath("seed_two_link.toml").read_text()
    assert packaged == (SCENARIOS / "seed_two_link.toml").read_text()
    assert seed_scenario().data == load_scenario(SCENARIOS / "seed_two_link.toml").data


def test_seed_scenario_fields():
    s = load_scenario(SCENARIOS / "seed_two_link.toml")
    assert isinstance(s.nominal, SeedTwoLinkArm)
    assert isinstance(s.plant, ScaledArm) and (s.plant.mass_error, s.plant.coriolis_error, s.plant.gravity_error) == (0.4, 0.2, 0.2)
    assert (s.spec.epsilon1, s.spec.epsilon2, s.spec.r) == (0.012, 0.0015, 0.6)
    np.testing.assert_array_equal(s.q0, [-2.0, -2.0])
    assert s.options.t_final == 10.0 and s.options.output_dt == 0.01
    assert s.settle_time == pytest.approx(8.0)


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
@pytest.mark.usefixtures("derived_bounds_once")
def test_every_shipped_scenario_loads(path):
    assert load_scenario(path).source == str(path)  # a [campaign] table is validated and set aside


def test_true_plant_table_overrides_the_simulated_arm(tmp_path):
    text = (SCENARIOS / "seed_two_link.toml").read_text() + (
        '\n[true_plant]\nmodel = "planar"\nmasses = [2.0, 10.0]\nlengths = [1.0, 1.0]\n')
    path = tmp_path / "s.toml"
    path.write_text(text)
    s = load_scenario(path)
    assert isinstance(s.nominal, SeedTwoLinkArm) and isinstance(s.plant.base, PlanarArm)
    assert s.plant.mass_error == 0.4


def test_initial_state_defaults_to_the_reference(tmp_path):
    text = (SCENARIOS / "seed_two_link.toml").read_text().replace("q = [-2.0, -2.0]\nqdot = [0.0, 0.0]\n", "")
    path = tmp_path / "s.toml"
    path.write_text(text)
    np.testing.assert_allclose(load_scenario(path).q0, [2.0, 2.0])

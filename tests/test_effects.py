"""Real-arm effects from scenario files: friction, payload, zero-order hold, measurement noise."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SCENARIOS, write_scenario
from robustarm import ScenarioError, load_scenario, run_scenario
from robustarm.studies.campaign import run_campaign

SEED = (SCENARIOS / "seed_two_link.toml").read_text()
PLANAR = (SCENARIOS / "planar_three_link.toml").read_text()
EFFECTS = ('t_final = 10.0\noutput_dt = 0.01\ntorque_limit = 1000.0          # N m, each joint; saturates during '
           'the first instants')



def test_effects_run_on_the_engine_and_change_the_result(tmp_path):
    base = run_scenario(load_scenario(SCENARIOS / "planar_three_link.toml"))
    text = PLANAR.replace("gravity = 0.2\n", "gravity = 0.2\npayload = 0.5\nviscous = 2.0\ncoulomb = [1.0, 1.0, 0.5]\n", 1)
    text = text.replace("t_final = 10.0\n", 't_final = 10.0\nengine = "rk4"\ndt = 2.5e-4\ncontrol_period = 1e-3\n'
                        "noise_q = 1e-5\nnoise_qdot = 1e-4\nnoise_seed = 5\n")
    scenario = load_scenario(write_scenario(tmp_path, text))
    assert scenario.effects.active and scenario.effects.payload == 0.5
    first, second = run_scenario(scenario), run_scenario(scenario)
    assert first.result.ok
    np.testing.assert_array_equal(first.result.q, second.result.q)  # seeded noise: reproducible
    assert np.max(np.abs(first.result.q - base.result.q)) > 1e-4   # the effects act
    assert max(first.metrics.max_error_after_settle) < 0.05        # and the robust loop still tracks
    # the command before the limit is recorded: at or beyond the applied torque
    assert np.all(np.abs(first.result.tau_command) >= np.abs(first.result.tau) * (1 - 1e-12))


def test_the_reference_path_honours_every_effect_as_the_engine_does(tmp_path):
    """Friction, payload, zero-order hold and seeded measurement noise on both simulators: one closed loop.

    The adaptive SciPy path (Radau at 1e-10) and Dormand-Prince (rtol 1e-8) agree on the same plant, law, held
    commands and noise to 1e-7 rad, a few hundred times their tolerances; dropping any one effect on either side
    moves the result by far more (checked below for the friction)."""
    text = SEED.replace("gravity = 0.2\n", "gravity = 0.2\nviscous = 40.0\ncoulomb = 20.0\n", 1)
    text = text.replace("t_final = 10.0\n", "t_final = 1.0\nrtol = 1e-10\natol = 1e-12\ncontrol_period = 2e-3\n"
                        "noise_q = 1e-4\nnoise_qdot = 1e-3\nnoise_seed = 3\n")
    reference = run_scenario(load_scenario(write_scenario(tmp_path, text)))
    compiled_text = text.replace("t_final = 1.0\n", 't_final = 1.0\nengine = "dopri5"\n')
    compiled = run_scenario(load_scenario(write_scenario(tmp_path, compiled_text, "c.toml")))
    assert reference.result.ok and compiled.result.ok
    np.testing.assert_allclose(reference.result.q, compiled.result.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(reference.result.tau, compiled.result.tau, rtol=1e-6, atol=1e-6)
    frictionless_text = text.replace("viscous = 40.0\ncoulomb = 20.0\n", "")
    frictionless = run_scenario(load_scenario(write_scenario(tmp_path, frictionless_text, "f.toml")))
    assert np.max(np.abs(frictionless.result.q - reference.result.q)) > 1e-4


@pytest.mark.parametrize(("old", "new", "message"), [
    ("t_final = 10.0\n", 't_final = 10.0\nengine = "euler"\n', r"\[simulation\] engine: expected one of"),
    ("gravity = 0.2\n", "gravity = 0.2\nviscous = -1.0\n", r"\[plant.perturbation\] viscous: expected a finite number >= 0"),
    ("t_final = 10.0\n", 't_final = 10.0\nengine = "rk4"\nnoise_q = -1e-5\n', r"\[simulation\] noise_q: expected"),
])
def test_bad_effects(tmp_path, old, new, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(write_scenario(tmp_path, SEED.replace(old, new, 1)))


def test_campaign_samples_friction_and_payload(tmp_path):
    text = PLANAR.replace("t_final = 10.0\n", "t_final = 2.0\n") + (
        "\n[campaign]\nmass = [0.0, 0.3]\ncoriolis = [0.0, 0.0]\ngravity = [0.0, 0.2]\npayload = [0.0, 1.0]\n"
        "viscous = [0.0, 3.0]\ncoulomb = [0.0, 1.0]\npass_max_error_after_settle = 0.5\n")
    result = run_campaign(write_scenario(tmp_path, text), samples=6, seed=4, executor="serial", out_dir=tmp_path / "c")
    table = result.table
    assert np.all((np.asarray(table["payload"]) >= 0) & (np.asarray(table["payload"]) <= 1.0))
    assert len(set(np.asarray(table["viscous"]).round(12))) == 6  # sampled, not fixed
    assert np.all(np.asarray(table["status"]) == "success")

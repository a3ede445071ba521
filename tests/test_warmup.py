"""robustarm warmup: every combination of kinds a scenario's runs use, compiled into numba's cache ahead of time."""

from __future__ import annotations

from pathlib import Path

import pytest

from robustarm.errors import InputError
from robustarm.pipeline import warmup as w

from conftest import SCENARIOS, run_cli, write_scenario

SEED = SCENARIOS / "seed_two_link.toml"


def test_a_scenario_compiles_its_robust_law_and_the_controllers_of_its_compare_table():
    assert w.combinations([SEED]) == [w.Combination(str(SEED), "robust")]
    compare = SCENARIOS / "seed_two_link_compare.toml"
    assert [c.law for c in w.combinations([compare])] == ["robust", "pid", "pd_gravity", "computed_torque",
                                                          "adaptive", "sliding_mode"]
    assert w.combinations([SEED, SEED]) == w.combinations([SEED])   # each once


def test_a_single_joint_or_an_arm_only_the_scipy_path_runs_compiles_nothing(tmp_path):
    joint = SCENARIOS / "seed_one_link_pid.toml"
    other = write_scenario(tmp_path, SEED.read_text() + '\n[true_plant]\nmodel = "planar"\nmasses = [2.0, 10.0]\n'
                                                        'lengths = [1.0, 1.0]\n')
    assert w.combinations([joint, other]) == []


def test_the_shipped_scenarios_cover_every_kind_of_the_engine():
    """Without arguments warmup compiles the shipped scenarios' combinations: between them every closed loop, arm,
    law and reference kind (the drives, steppers and joint reference shapes are values a unit serves alike)."""
    from robustarm.control.tuning import CONTROLLER_NAMES

    todo = w.combinations(w.shipped_paths())
    assert all(Path(c.source).exists() for c in todo)
    assert {c.law for c in todo} == set(CONTROLLER_NAMES)
    names = {Path(c.source).name for c in todo}
    # the seed's closed form and general loop, a planar (Cartesian path), a DH (joint reference), a URDF arm
    assert {"seed_two_link.toml", "seed_two_link_compare.toml", "planar_two_link_via_points.toml",
            "puma560_dh.toml", "ur5_circle.toml"} <= names


def test_warmup_compiles_once_and_a_second_run_loads_it(capsys):
    first = w.warmup([SEED], jobs=1)
    second = w.warmup([SEED], jobs=1)
    assert [x.kinds for x in first] == [x.kinds for x in second] == ["SeedControl/Seed/Gains/Seed"]
    assert second[0].seconds < 1.0   # loaded (or already in this process): no compile


def test_the_command_reports_each_combination_and_refuses_bad_input(capsys, tmp_path):
    code, out, err = run_cli(capsys, "warmup", SEED)
    assert code == 0 and out.startswith("compiled 1 combination of kinds in "), err
    assert "seed_two_link.toml, robust: SeedControl/Seed/Gains/Seed" in err
    code, _, err = run_cli(capsys, "warmup", tmp_path / "missing.toml")
    assert code == 2 and err.count("\n") == 1 and "missing.toml" in err
    code, _, err = run_cli(capsys, "warmup", SEED, "--jobs", "0")
    assert code == 2 and "--jobs: expected an integer >= 1, got 0" in err
    with pytest.raises(InputError, match="expected at least one scenario file"):
        w.warmup([])

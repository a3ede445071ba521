"""robustarm verify and robustarm optimize."""

from __future__ import annotations

import json

import pytest

from conftest import SCENARIOS, run_cli

SEED = SCENARIOS / "seed_two_link.toml"


def test_verify_json_and_out(capsys, tmp_path):
    code, out, err = run_cli(capsys, "verify", SEED, "--samples", 60, "--seed", 3, "--delta-w", 10, "--json",
                             "--out", tmp_path / "v")
    assert code == 0, err
    data = json.loads(out)
    assert {"inside_strip_fraction", "max_real_part", "min_real_part", "worst_hinf_norm", "plant_bound_use"} <= set(data)
    assert data["inside_strip_fraction"] == 1.0
    assert -2000.0 < data["min_real_part"] and data["max_real_part"] < -0.1  # (4.12), ERRATA.md: -1518 .. -0.89
    assert data["worst_hinf_norm"] <= 0.1
    assert data["plant_bound_use"]["max_F_ratio"] == pytest.approx((0.4 / 1.4) / 0.5, rel=1e-9)
    assert "verification: " not in out and "samples" in err  # progress lines go to stderr (out is JSON)
    for name in ("verification.json", "pole_cloud.png", "bound_use.png", "margin.png"):
        assert (tmp_path / "v" / name).exists()
    # Issue 13 §4: the guaranteed margin, certified above 1 for the dissertation's design, with its breaker.
    margin = data["margin"]
    assert {"lower", "upper", "worst_E", "worst_F"} <= set(margin)
    assert 1.0 <= margin["lower"] <= margin["upper"] <= 2.0  # 1/delta_f = 2: F = -I breaks it beyond
    assert len(margin["worst_E"]) == 2 and len(margin["worst_F"][0]) == 2
    assert json.loads((tmp_path / "v" / "verification.json").read_text())["margin"] == margin
    # the settings reach the file; the same seed gives the same numbers (the sampling and the adversarial search:
    # test_verification.py; the margin's search: test_margin.py), so no second run here
    assert data["samples"] == 60 and data["seed"] == 3


def test_verify_reports_a_plant_outside_the_bounds(capsys, tmp_path):
    scenario = tmp_path / "heavy.toml"
    scenario.write_text(SEED.read_text().replace("mass = 0.4", "mass = 3.0"))
    code, out, _ = run_cli(capsys, "verify", scenario, "--samples", 20)
    assert code == 1
    assert "outside" in out.lower()
    assert "guaranteed margin: certified" in out and "broken (" in out


def test_optimize_riccati_json(capsys):
    code, out, err = run_cli(capsys, "optimize", SEED, "--objective", "min_peak_torque", "--max-evaluations", 25,
                             "--json")
    assert code == 0, err
    data = json.loads(out)
    assert {"K", "closed_loop_poles", "certificate", "objective", "peak_torque", "parameters"} <= set(data)
    assert data["certificate"]["holds"] is True
    assert max(data["peak_torque"]) < 7.4e4  # no worse than the dissertation's 7.4e4 N m


def test_optimize_lmi_json(capsys):
    code, out, err = run_cli(capsys, "optimize", SEED, "--method", "lmi", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["certificate"]["holds"] is True and data["method"] == "lmi"
    assert all(-2000.0 < re < -0.1 for re, _ in data["closed_loop_poles"])


@pytest.mark.parametrize(("argv", "expected"), [
    (["optimize", SEED, "--objective", "max_decay"], "needs a per-joint torque limit"),
    (["optimize", SEED, "--torque-limit", "-5"], "--torque-limit: expected a number > 0"),
    (["verify", SEED, "--samples", "0"], "--samples: expected an integer >= 1"),
    (["verify", SEED, "--samples", "2", "--seed", "-1"], "--seed: expected an integer >= 0"),
    (["verify", SCENARIOS / "seed_one_link_pid.toml"], "needs an arm scenario"),
    (["optimize", SEED, "--objective", "fastest"], "invalid choice"),
])
def test_bad_robustness_input_exits_2(capsys, argv, expected):
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and expected in err, err


def test_a_search_that_finds_nothing_is_a_status_not_bad_input(capsys):
    """No certified design under 100 N m: the search ran and found nothing -- exit 1, the status in the output."""
    code, out, err = run_cli(capsys, "optimize", SEED, "--objective", "max_decay", "--torque-limit", "100",
                             "--max-evaluations", "10", "--json")
    assert code == 1 and err.count("\n") == 1 and "no_certified_design" in err, err
    data = json.loads(out)
    assert data["status"] == "no_certified_design" and "no certified design found" in data["message"]


def test_an_internal_fault_is_exit_1_not_bad_input(capsys, monkeypatch):
    """A LAPACK failure inside the design (the H-infinity norm of the nominal loop) is not the user's input: one 'internal error' line, exit 1; --debug
    adds the traceback."""
    import numpy as np

    import robustarm.design.pole_clustering as pole_clustering

    def broken(*args, **kwargs):
        raise np.linalg.LinAlgError("injected fault")

    monkeypatch.setattr(pole_clustering, "hinf_norm", broken)
    code, _, err = run_cli(capsys, "design", SEED)
    assert code == 1 and err.startswith("robustarm: internal error: LinAlgError") and err.count("\n") == 1, err
    code, _, err = run_cli(capsys, "--debug", "design", SEED)
    assert code == 1 and "Traceback" in err


def test_a_figure_that_fails_to_draw_keeps_the_data_files(capsys, tmp_path, monkeypatch):
    """A figure whose drawing raises (matplotlib on extreme limits) discards nothing: trajectory.csv and
    metrics.json are written, the other figures too, one line names the figure, exit status 1."""
    import robustarm.report.figures as figures

    def broken(result):
        raise ValueError("arange: cannot compute length")

    monkeypatch.setattr(figures, "torque_figure", broken)
    scenario = tmp_path / "s.toml"
    scenario.write_text(SEED.read_text().replace("t_final = 10.0", "t_final = 0.5"))
    code, out, err = run_cli(capsys, "simulate", scenario, "--out", tmp_path / "out")
    assert code == 1 and err.count("\n") == 1 and "torques.png" in err and "internal error" not in err, err
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"trajectory.csv", "metrics.json", "joint_angles.png", "errors.png"} <= written, written
    assert "torques.png" not in written and "wrote" in out

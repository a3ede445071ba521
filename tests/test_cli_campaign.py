"""robustarm campaign: the command around robustarm.studies.campaign.run_campaign."""

from __future__ import annotations

import json

from conftest import SCENARIOS, run_cli

CAMPAIGN = (SCENARIOS / "seed_two_link_campaign.toml").read_text()


def _short(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.replace("t_final = 10.0", "t_final = 1.0"))
    return path


def test_campaign_writes_summary_and_resumes(capsys, tmp_path):
    scenario = _short(tmp_path)
    code, out, err = run_cli(capsys, "campaign", scenario, "--samples", 4, "--seed", 7, "--out", tmp_path / "c")
    assert code == 0, err
    assert "4/4 samples" in err  # the progress bar, on stderr
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert summary["samples"] == 4 and 0.0 <= summary["passed_fraction"] <= 1.0
    assert set(summary["max_error"]) >= {"min", "p5", "p50", "p95", "max"}
    # Re-running into the same DIR needs --resume; resuming a finished campaign recomputes nothing.
    code, _, err = run_cli(capsys, "campaign", scenario, "--samples", 4, "--seed", 7, "--out", tmp_path / "c")
    assert code == 2 and "--resume" in err and err.count("\n") == 1
    code, _, err = run_cli(capsys, "campaign", scenario, "--samples", 4, "--seed", 7, "--out", tmp_path / "c",
                           "--resume")
    assert code == 0, err
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["max_error"] == summary["max_error"]


def test_campaign_bad_input(capsys, tmp_path):
    scenario = _short(tmp_path)
    for argv, expected in (
        (["--samples", 0], "--samples"),
        (["--samples", 2, "--executor", "cloud"], "--executor"),
    ):
        code, _, err = run_cli(capsys, "campaign", scenario, *argv, "--out", tmp_path / "x")
        assert code == 2 and expected in err and err.count("\n") == 1, err
    bad = tmp_path / "bad.toml"
    bad.write_text(CAMPAIGN.replace("mass = [0.0, 0.4]", "mass = [0.4, 0.0]"))
    code, _, err = run_cli(capsys, "campaign", bad, "--samples", 2, "--out", tmp_path / "y")
    assert code == 2 and "[campaign] mass" in err


def test_batched_engine_rows_match_the_reference_path(tmp_path):
    # Same samples through both simulators: the compiled Dormand-Prince engine at rtol 1e-6 against the
    # adaptive Radau path at rtol 1e-7; both are within ~1e-7 rad of a tight solution on this manoeuvre.
    import numpy as np

    from robustarm.studies.campaign import run_campaign

    scenario = _short(tmp_path)
    tables = [run_campaign(scenario, samples=5, seed=11, executor="serial", out_dir=tmp_path / name,
                           simulator=name).table for name in ("reference", "batched")]
    for metric in ("max_error", "final_error", "rms_error", "max_error_after_settle"):
        np.testing.assert_allclose(np.asarray(tables[1][metric]), np.asarray(tables[0][metric]), rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.asarray(tables[1]["peak_torque"]), np.asarray(tables[0]["peak_torque"]), rtol=1e-6)


def test_campaign_shows_progress_from_its_first_chunk(capsys, tmp_path, monkeypatch):
    """Said at once (the chunks to run), then each chunk while it runs (a notice, after progress.INTERVAL: 0 here),
    then the bar after each chunk: a long first chunk is not silent."""
    from robustarm import progress

    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    code, _, err = run_cli(capsys, "campaign", _short(tmp_path), "--samples", 4, "--executor", "serial",
                           "--out", tmp_path / "c")
    assert code == 0, err
    lines = [line.removeprefix("robustarm: ") for line in err.splitlines()]
    assert lines[0].startswith("campaign: 1 of 1 chunks to run (4 samples"), lines
    running = lines.index("campaign: chunk 1/1 running (samples 0..3)")
    bar = next(i for i, line in enumerate(lines) if line.endswith("4/4 samples"))
    assert running < bar, lines

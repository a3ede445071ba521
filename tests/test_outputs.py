"""Output directories: checked before anything is computed, never mixed, swapped in whole, staging cleaned up."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from conftest import ROOT, SCENARIOS, run_cli

from robustarm import outputs
from robustarm.errors import InputError

SEED = SCENARIOS / "seed_two_link.toml"
PID = SCENARIOS / "seed_one_link_pid.toml"
CAMPAIGN = SCENARIOS / "seed_two_link_campaign.toml"


def _staging(parent):
    return [p.name for p in parent.iterdir() if ".robustarm-" in p.name]


# --- the location: one check for every command, before the work -------------------------------------------

def _bad_locations(tmp_path):
    (tmp_path / "file").write_text("mine")
    return {
        "an existing file": (tmp_path / "file", "exists and is not a directory"),
        "a path under a file": (tmp_path / "file" / "out", "is a file, so no directory can be made under it"),
        "the filesystem root": ("/", "a filesystem root or mount point"),
        "a place no directory can be made": ("/proc/robustarm-out", "cannot create a directory in /proc"),
        "the current directory": (".", "is the current directory or contains it"),
    }


@pytest.mark.parametrize("case", ["an existing file", "a path under a file", "the filesystem root",
                                  "a place no directory can be made", "the current directory"])
def test_a_bad_location_is_one_input_error_naming_the_option(tmp_path, case, monkeypatch):
    root, text = _bad_locations(tmp_path)[case]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=text) as info:
        outputs.check_output_dir(root, "simulate")
    assert str(info.value).startswith("--out ") and "\n" not in str(info.value)
    assert (tmp_path / "file").read_text() == "mine"  # an existing file is never touched
    assert not _staging(tmp_path) and not [p for p in tmp_path.iterdir() if "probe" in p.name]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only directory")
def test_a_read_only_parent_is_refused(tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        with pytest.raises(InputError, match="cannot create a directory in"):
            outputs.check_output_dir(parent / "out", "simulate")
    finally:
        parent.chmod(0o700)


# Every command that takes --out refuses a bad one at once: reproduce used to fail only after 432 s.
COMMANDS = {
    "simulate": ["simulate", SEED],
    "verify": ["verify", SEED, "--samples", 1],
    "compare": ["compare", SEED],
    "reproduce": ["reproduce"],
    "campaign": ["campaign", CAMPAIGN, "--samples", 1],
}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_checks_out_before_computing(capsys, tmp_path, command, monkeypatch):
    from robustarm import cli

    def never(args):
        raise AssertionError("the command ran before --out was checked")

    monkeypatch.setitem(cli.COMMANDS, command, never)
    (tmp_path / "file").write_text("mine")
    for out, text in ((tmp_path / "file", "exists and is not a directory"),
                      (tmp_path / "file" / "sub", "is a file"), ("/", "filesystem root"),
                      ("", "expected a directory path, got ''")):
        code, _, err = run_cli(capsys, *COMMANDS[command], "--out", out)
        assert code == 2 and "--out" in err and text in err and err.count("\n") == 1, err
    assert (tmp_path / "file").read_text() == "mine"


def test_a_directory_with_other_files_or_another_commands_output_is_refused(capsys, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    code, _, err = run_cli(capsys, "simulate", SEED, "--out", mine)
    assert code == 2 and "not an earlier 'robustarm simulate' output" in err and err.count("\n") == 1
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]

    sim = tmp_path / "sim"
    assert run_cli(capsys, "simulate", PID, "--out", sim)[0] == 0
    code, _, err = run_cli(capsys, "verify", SEED, "--samples", 1, "--out", sim)
    assert code == 2 and "holds the output of 'robustarm simulate', not of 'robustarm verify'" in err
    (sim / "notes.txt").write_text("added later")
    code, _, err = run_cli(capsys, "simulate", PID, "--out", sim)
    assert code == 2 and "files robustarm did not write (notes.txt)" in err
    assert (sim / "notes.txt").read_text() == "added later"


# --- never mixed ------------------------------------------------------------------------------------------

def test_a_second_run_replaces_the_first_whole(capsys, tmp_path):
    """The 2-link arm's figures and the PID joint's metrics never share a directory."""
    out = tmp_path / "out"
    assert run_cli(capsys, "simulate", SEED, "--out", out)[0] == 0
    arm = {p.name for p in out.iterdir()}
    assert {"joint_angles.png", "torques.png"} <= arm
    assert run_cli(capsys, "simulate", PID, "--out", out)[0] == 0
    joint = {p.name for p in out.iterdir()}
    assert {"response.png", "states.png", "trajectory.csv", "metrics.json"} <= joint
    assert not joint & (arm - {"trajectory.csv", "metrics.json", outputs.MARKER})  # no stale name survives
    marker = json.loads((out / outputs.MARKER).read_text())
    assert marker["command"] == "simulate" and set(marker["files"]) == joint - {outputs.MARKER}
    assert json.loads((out / "metrics.json").read_text())["provenance"]["settings"]["scenario"] == str(PID)
    assert _staging(tmp_path) == []


def test_a_failed_run_leaves_the_old_output_untouched(tmp_path):
    out = tmp_path / "out"
    with outputs.atomic_output(out, "simulate") as o:
        o.write_text("a.txt", "old")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(RuntimeError, match="half-way"):
        with outputs.atomic_output(out, "simulate") as o:
            o.write_text("a.txt", "new")
            o.write_text("b.txt", "new")
            raise RuntimeError("half-way")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before and _staging(tmp_path) == []
    with pytest.raises(RuntimeError):
        with outputs.atomic_output(tmp_path / "new" / "deeper", "simulate"):
            raise RuntimeError("first run fails")
    assert not (tmp_path / "new").exists()  # the folders made for it are removed too


def test_the_swap_keeps_a_directory_mode(tmp_path):
    out = tmp_path / "out"
    out.mkdir(mode=0o750)
    out.chmod(0o750)
    with outputs.atomic_output(out, "simulate") as o:
        o.write_text("a.txt", "x")
    assert out.stat().st_mode & 0o777 == 0o750


_KILLED_WRITER = """
import os, signal, sys
from robustarm import outputs
with outputs.atomic_output(sys.argv[1], "simulate") as out:
    out.write_text("trajectory.csv", "t\\n1.0\\n")
    out.write_text("metrics.json", '{"status": "success"}')
    os.kill(os.getpid(), signal.SIGKILL)  # killed before the swap
"""


def test_a_killed_run_changes_nothing_and_its_staging_is_cleaned_by_the_next(tmp_path):
    out = tmp_path / "out"
    with outputs.atomic_output(out, "simulate") as o:
        o.write_text("old.txt", "old")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.run([sys.executable, "-c", _KILLED_WRITER, str(out)], env=env, timeout=120)
    assert proc.returncode == -9
    assert sorted(p.name for p in out.iterdir()) == [outputs.MARKER, "old.txt"]  # nothing half-swapped inside
    left = _staging(tmp_path)
    assert len(left) == 1 and (tmp_path / left[0] / "metrics.json").exists()  # the killed run's staging, beside
    with outputs.atomic_output(out, "simulate") as o:
        o.write_text("new.txt", "new")
    assert sorted(p.name for p in out.iterdir()) == [outputs.MARKER, "new.txt"] and _staging(tmp_path) == []


def test_a_live_runs_staging_is_not_cleaned(tmp_path):
    out = tmp_path / "out"
    with outputs.atomic_output(out, "simulate") as first:
        first.write_text("a.txt", "first")
        with outputs.atomic_output(out, "simulate") as second:  # another run into the same DIR meanwhile
            second.write_text("b.txt", "second")
        assert (first.staging / "a.txt").exists()  # its lock kept the second run's clean-up away
    assert sorted(p.name for p in out.iterdir()) == [outputs.MARKER, "a.txt"]  # the last to finish wins, whole


# --- campaigns: validate and connect first, one at a time -------------------------------------------------

def _short_campaign(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.read_text().replace("t_final = 10.0", "t_final = 1.0"))
    return path


def test_a_campaign_that_cannot_connect_writes_nothing(capsys, tmp_path, monkeypatch):
    import socket

    from robustarm.studies import campaign

    pytest.importorskip("distributed")
    monkeypatch.setattr(campaign, "DASK_CONNECT_TIMEOUT", 1.0)   # 10 s by default: the wait is not the point
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "c"
    start = time.monotonic()
    code, _, err = run_cli(capsys, "campaign", _short_campaign(tmp_path), "--samples", 2,
                           "--executor", f"dask://127.0.0.1:{port}", "--out", out)
    assert code == 2 and "cannot connect to the scheduler" in err and err.count("\n") == 1
    assert time.monotonic() - start < 30  # the client's connect timeout (1 s here) and its start-up
    assert not out.exists()


def test_a_campaign_whose_chunks_fail_before_one_is_written_leaves_no_manifest(tmp_path, monkeypatch):
    from robustarm.studies import campaign

    def fails(*args):
        raise InputError("[simulation] something the chunk simulator refused")

    monkeypatch.setitem(campaign.SIMULATORS, "reference", fails)
    out = tmp_path / "c"
    with pytest.raises(InputError, match="chunk simulator refused"):
        campaign.run_campaign(_short_campaign(tmp_path), samples=2, executor="serial", out_dir=out,
                              simulator="reference")
    assert not out.exists()
    monkeypatch.undo()
    result = campaign.run_campaign(_short_campaign(tmp_path), samples=2, executor="serial", out_dir=out,
                                   simulator="reference")  # a rerun is not refused as "not empty"
    assert result.samples == 2


def test_two_campaigns_into_one_directory_cannot_both_run(tmp_path):
    from robustarm.studies.campaign import run_campaign

    out = tmp_path / "c"
    out.mkdir()
    with outputs.locked(out, "another campaign"):  # what a running campaign holds (flock on DIR)
        with pytest.raises(InputError, match="another robustarm run is writing there now"):
            run_campaign(_short_campaign(tmp_path), samples=2, executor="serial", out_dir=out,
                         simulator="reference")
    assert list(out.iterdir()) == []


def test_a_killed_campaigns_chunk_temp_file_is_removed_on_resume(tmp_path):
    from robustarm.studies.campaign import run_campaign

    out = tmp_path / "c"
    run_campaign(_short_campaign(tmp_path), samples=2, executor="serial", out_dir=out, simulator="reference")
    (out / "chunks" / ".chunk-00000.parquet.12345.tmp").write_bytes(b"half")  # what SIGKILL mid-write leaves
    result = run_campaign(_short_campaign(tmp_path), samples=2, executor="serial", out_dir=out,
                          simulator="reference", resume=True)
    assert result.chunks_run == 0
    assert [p.name for p in (out / "chunks").iterdir()] == ["chunk-00000.parquet"]
    assert sorted(p.name for p in out.iterdir()) == [outputs.MARKER, "campaign.json", "chunks", "samples.parquet",
                                                      "summary.json"]
    assert _staging(tmp_path) == []

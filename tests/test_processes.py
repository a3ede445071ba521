"""A campaign's processes end with it; a lost dask cluster is one line and exit 1, within a stated time."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, SCENARIOS, alive, children_of, run_cli

from robustarm.errors import ExecutorLost

CAMPAIGN = (SCENARIOS / "seed_two_link_campaign.toml").read_text()
WORKERS_GONE_WITHIN = 10.0  # s: PR_SET_PDEATHSIG acts at once; the margin is for a loaded machine


def _scenario(tmp_path, t_final: float, chunk_size: int) -> Path:
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.replace("t_final = 10.0", f"t_final = {t_final}") + f"chunk_size = {chunk_size}\n")
    return path


def _wait_for(condition, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"no {what} within {timeout} s")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig, code", [(signal.SIGKILL, -signal.SIGKILL), (signal.SIGTERM, 128 + signal.SIGTERM)])
def test_the_pool_workers_and_resource_tracker_end_with_the_campaign(tmp_path, sig, code):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "robustarm", "campaign", str(_scenario(tmp_path, 3.0, 2)),
                             "--samples", "40", "--engine", "reference", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    children = []
    try:
        _wait_for(lambda: list((out / "chunks").glob("chunk-*.parquet")) if out.exists() else None, 240,
                  "first chunk")
        children = children_of(proc.pid)
        assert len(children) >= 2  # the pool's workers (and the resource tracker)
        proc.send_signal(sig)
        assert proc.wait(timeout=60) == code
        start = time.monotonic()
        _wait_for(lambda: not any(alive(c) for c in children), WORKERS_GONE_WITHIN, "exit of the workers")
        assert time.monotonic() - start < WORKERS_GONE_WITHIN
        if sig == signal.SIGTERM:
            err = proc.stderr.read()
            assert err.endswith("robustarm: terminated\n") and "Traceback" not in err, err
    finally:
        proc.kill()
        for child in children:  # never leave them running if the test fails
            if alive(child):
                os.kill(child, signal.SIGKILL)
    assert (out / "campaign.json").exists()  # what was written is kept for --resume


# --- dask: a cluster that goes away --------------------------------------------------------------------

@pytest.fixture
def cluster(tmp_path):
    """A dask scheduler and one worker as separate processes (so the test can kill either)."""
    pytest.importorskip("distributed")
    dask = Path(sys.executable).parent / "dask"
    if not dask.exists():
        pytest.skip("no dask command next to the interpreter")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    scheduler = subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], **quiet)
    procs = {"scheduler": scheduler, "address": f"127.0.0.1:{port}"}

    def add_worker():
        procs["worker"] = subprocess.Popen([str(dask), "worker", f"tcp://127.0.0.1:{port}", "--no-nanny",
                                            "--nthreads", "1", "--no-dashboard"], **quiet)
        from distributed import Client

        _wait_for(lambda: _connectable(port), 60, "scheduler")
        with Client(f"tcp://127.0.0.1:{port}", timeout="20s") as client:
            client.wait_for_workers(1, timeout=60)

    procs["add_worker"] = add_worker
    try:
        _wait_for(lambda: _connectable(port), 60, "scheduler")
        yield procs
    finally:
        for name in ("worker", "scheduler"):
            if name in procs:
                procs[name].kill()
                procs[name].wait()


def _connectable(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.mark.parametrize("victim, text", [("worker", "no dask worker connected to the scheduler"),
                                          ("scheduler", "lost the dask scheduler")])
def test_a_lost_dask_cluster_stops_the_campaign_with_one_line(tmp_path, cluster, monkeypatch, victim, text):
    from robustarm.studies import campaign

    monkeypatch.setattr(campaign, "DASK_TIMEOUT", 3.0)
    cluster["add_worker"]()

    def progress(line):
        if line.startswith("campaign [") and "1/6" in line:
            cluster[victim].kill()  # SIGKILL after the first chunk is written

    start = time.monotonic()
    out = tmp_path / "out"
    with pytest.raises(ExecutorLost, match=text) as info:
        campaign.run_campaign(_scenario(tmp_path, 1.0, 1), samples=6, executor=f"dask://{cluster['address']}",
                              out_dir=out, simulator="reference", progress=progress)
    took = time.monotonic() - start
    assert "--resume continues" in str(info.value) and "\n" not in str(info.value)
    assert took < 120, took  # the chunks before the kill, then DASK_TIMEOUT (3 s) plus a poll
    assert [p.name for p in (out / "chunks").iterdir()] == ["chunk-00000.parquet"]  # kept for --resume


def test_cli_a_cluster_without_workers_is_exit_1_within_the_timeout(capsys, tmp_path, cluster, monkeypatch):
    from robustarm.studies import campaign

    monkeypatch.setattr(campaign, "DASK_TIMEOUT", 2.0)
    start = time.monotonic()
    code, _, err = run_cli(capsys, "campaign", _scenario(tmp_path, 1.0, 1), "--samples", 2, "--engine", "reference",
                           "--executor", f"dask://{cluster['address']}", "--out", tmp_path / "out")
    *said, last = err.splitlines()   # what it set out to do (progress), then the one line of what happened
    assert code == 1 and all(line.startswith("robustarm: campaign: ") for line in said), err
    assert "no dask worker connected" in last and "for 2 s" in last and "--resume continues" in last
    assert "internal error" not in err and "Traceback" not in err and time.monotonic() - start < 30


# --- signals from the first instant of the command ------------------------------------------------------------

def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (/proc's SigCgt mask)."""
    try:
        for row in Path(f"/proc/{pid}/status").read_text().splitlines():
            if row.startswith("SigCgt:"):
                return bool(int(row.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "robustarm: interrupted"),
                                             (signal.SIGTERM, 143, "robustarm: terminated")])
def test_a_signal_at_any_instant_of_start_up_is_one_line_and_its_status(sig, code, line):
    """The console script handles SIGTERM (SIGINT: Python's own) before it imports the CLI: a signal at any
    instant from then on ends the command with its status and one line, never a traceback (the old entry point,
    the CLI module itself, printed a KeyboardInterrupt traceback or died of SIGTERM silently while importing);
    one arriving after the design was printed leaves the command's own status (0). The instants are counted
    from the moment the process catches SIGTERM (its first statement), so a loaded machine shifts nothing."""
    script = Path(sys.executable).with_name("robustarm")   # the venv's console script, the one a user runs
    assert script.exists(), f"no console script {script}: install the package (make venv)"
    outcomes = []
    for delay in (0.0, 0.05, 0.15, 0.3, 0.6):
        proc = subprocess.Popen([str(script), "design", str(SCENARIOS / "seed_two_link.toml")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            _wait_for(lambda: _catches(proc.pid, signal.SIGTERM) or proc.poll() is not None, 60, "SIGTERM handler")
            time.sleep(delay)
            proc.send_signal(sig)
            out, err = proc.communicate(timeout=60)
        finally:
            proc.kill()
        assert "Traceback" not in err, (delay, err)
        if proc.returncode == 0:   # done before the signal came: the design printed, nothing else said
            assert "P =" in out and err == "", (delay, out, err)
        else:
            assert (proc.returncode, err) == (code, line + "\n"), delay
        outcomes.append(proc.returncode)
    assert outcomes[0] == code, outcomes   # at the first instant the CLI is still importing

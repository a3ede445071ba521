"""The design studio without a browser: the session's edits, exports and refusals, and `robustarm studio`."""

from __future__ import annotations

import dataclasses
import json
import signal
import tomllib
import urllib.error
import urllib.request

import numpy as np
import pytest
from conftest import EXACT, GAIN_EXACT, SCENARIOS, StudioProcess, run_cli, write_scenario

from robustarm import design_pole_clustering, limits
from robustarm.scenario import ScenarioError, parse_scenario, read_toml
from robustarm.studio import Control, Session

R = Control("controller", "r")
EPSILON1 = Control("controller", "epsilon1")
MASS = Control("plant.perturbation", "mass")


def _document(name: str) -> dict:
    with open(SCENARIOS / name, "rb") as f:
        return tomllib.load(f)


def _session(name: str = "seed_two_link.toml") -> Session:
    return Session(_document(name), name)


@pytest.fixture
def seed():
    return _session()


def _seed_spec():
    """The file's spec, designed by the library directly (not through the studio)."""
    return parse_scenario(_document("seed_two_link.toml"), source="seed_two_link.toml").spec


def test_the_seed_session_designs_the_dissertations_gain(seed):
    K = seed.results.run.design.K
    np.testing.assert_allclose(K, design_pole_clustering(_seed_spec()).K, **EXACT)
    assert round(K[0, 0], 3) == 950.182 and seed.kind == "arm"


def test_setting_r_scales_K_as_K_equals_r_BtP(seed):
    """P of (4.16) does not involve r, so K = r B'P scales linearly with it: K(0.55) = (0.55/0.6) K(0.6)."""
    K06 = design_pole_clustering(_seed_spec()).K
    outcome = seed.set(R, 0.55)
    assert outcome.ok, outcome.message
    assert seed.document["controller"]["r"] == 0.55 and seed.results.run.design.r == 0.55
    # B = [0; I] selects rows of P exactly: K is r times them, one rounding each side, and 0.55/0.6 another.
    np.testing.assert_allclose(seed.results.run.design.K, (0.55 / 0.6) * K06, **GAIN_EXACT)
    assert seed.results.run.design.K[0, 0] < K06[0, 0]


def test_an_infeasible_epsilon1_is_refused_and_changes_nothing_then_a_valid_one_applies(seed):
    document, results = json.dumps(seed.document), seed.results
    outcome = seed.set(EPSILON1, 0.02)
    assert not outcome.ok and outcome.control == EPSILON1
    assert "(4.15)" in outcome.message and "0.0125" in outcome.message   # (1 - delta_f)/delta_e = 0.5/40
    assert json.dumps(seed.document) == document and seed.results is results
    outcome = seed.set(EPSILON1, 0.011)
    assert outcome.ok, outcome.message
    assert seed.document["controller"]["epsilon1"] == 0.011
    expected = design_pole_clustering(dataclasses.replace(_seed_spec(), epsilon1=0.011)).K
    np.testing.assert_allclose(seed.results.run.design.K, expected, **EXACT)


def test_a_blank_optional_key_goes_back_to_the_rules_value(seed):
    outcome = seed.set(EPSILON1, "")
    assert outcome.ok, outcome.message
    assert "epsilon1" not in seed.document["controller"]
    rule = design_pole_clustering(dataclasses.replace(_seed_spec(), epsilon1=None))
    design = seed.results.run.design
    assert "epsilon1" in design.chosen and rule.epsilon1 != 0.012
    np.testing.assert_allclose(design.epsilon1, rule.epsilon1, **EXACT)   # the same deterministic search
    assert seed.chosen(EPSILON1) == design.epsilon1   # what the page shows as the placeholder
    np.testing.assert_allclose(design.K, rule.K, **EXACT)


def test_a_required_key_cannot_be_blanked(seed):
    document = json.dumps(seed.document)
    outcome = seed.set(Control("controller", "delta"), None)
    assert not outcome.ok and "delta" in outcome.message
    assert json.dumps(seed.document) == document


def test_the_exported_toml_loads_back_to_the_same_design(seed):
    assert seed.set(R, 0.55).ok
    text = seed.to_toml()
    scenario = parse_scenario(tomllib.loads(text), source="export.toml")
    assert scenario.spec.r == 0.55
    np.testing.assert_allclose(design_pole_clustering(scenario.spec).K, seed.results.run.design.K, **EXACT)
    # and it is a scenario the studio opens as it opened the file
    np.testing.assert_allclose(Session.from_text(text, "export.toml").results.run.design.K,
                               seed.results.run.design.K, **EXACT)


def test_results_json_has_the_design_metrics_and_provenance(seed):
    data = json.loads(seed.results_json())
    assert {"design", "metrics", "provenance"} <= data.keys()
    np.testing.assert_allclose(np.asarray(data["design"]["K"]), seed.results.run.design.K, **EXACT)
    assert data["design"]["r"] == 0.6
    assert len(data["metrics"]["peak_torque"]) == 2
    assert data["provenance"]   # what made it: non-empty


def test_from_text_refuses_bad_toml_and_an_oversize_text():
    with pytest.raises(ScenarioError, match="upload.toml: not valid TOML"):
        Session.from_text("[plant\nmodel = 1\n", "upload.toml")
    with pytest.raises(ScenarioError, match="larger than"):
        Session.from_text("#" * (limits.TOML_BYTES + 1), "upload.toml")
    with pytest.raises(ScenarioError):   # valid TOML, not a scenario
        Session.from_text("x = 1\n", "upload.toml")


def test_the_motors_scenario_has_an_actuators_group_and_voltage_in_its_run():
    session = _session("seed_two_link_motors.toml")
    groups = session.controls()
    assert "actuators" in groups
    keys = {c.key for c in groups["actuators"]}
    assert {"resistance", "torque_constant", "gear_ratio", "voltage_limit"} <= keys
    assert session.value(Control("actuators", "voltage_limit")) == 48.0
    run = session.results.run.result
    assert run.voltage is not None and run.voltage.shape == run.q.shape
    assert np.abs(run.voltage).max() <= 48.0   # clipped at the supply: np.clip, exact


@pytest.mark.usefixtures("derived_bounds_once")
def test_the_uncertainty_scenario_has_an_uncertainty_group_and_no_derived_controls():
    session = _session("seed_two_link_uncertainty.toml")
    groups = session.controls()
    assert {c.key for c in groups["uncertainty"]} == {"mass", "coriolis", "gravity", "state_tube"}
    design_keys = {c.key for c in groups["design"]}
    assert not {"delta_f", "delta_e"} & design_keys   # derived from [uncertainty], not edited
    assert {"delta", "alpha1", "alpha2", "r"} <= design_keys
    assert session.results.scenario.bounds is not None
    assert "from_uncertainty" in json.loads(session.results_json())["design"]


def test_an_array_of_body_tables_gets_no_control_of_its_own():
    """[[uncertainty.body]] (an array of tables) is edited in the file, not by one control; the keys beside it are."""
    document = _document("planar_three_link_uncertainty.toml")
    document["uncertainty"].pop("masses", None)
    document["uncertainty"]["body"] = [{"name": 2, "mass": [1.8, 2.2]}]
    controls = {c.key for c in Session(document, "bodies.toml").controls()["uncertainty"]}
    assert "body" not in controls and "state_tube" in controls


def test_the_single_joint_pid_scenario_builds():
    session = _session("seed_one_link_pid.toml")
    assert session.kind == "pid"
    keys = {c.key for c in session.controls()["controller"]}
    assert {"tuning", "derivative_filter", "output_limit", "anti_windup"} <= keys
    assert json.loads(session.results_json())["design"]["Kp"] > 0


def test_editing_the_plant_perturbation_simulates_again(seed):
    q = seed.results.run.result.q.copy()
    K = seed.results.run.design.K.copy()
    assert seed.set(MASS, 0.0).ok
    assert seed.document["plant"]["perturbation"]["mass"] == 0.0
    np.testing.assert_array_equal(seed.results.run.design.K, K)   # the design does not see the true plant
    # The 40 % heavier arm and the nominal one part by 1.5e-3 rad at most (measured); 1e-4 is 20 times the
    # integrator's error (SIMULATION's 5e-6), so a run that was not redone cannot pass.
    assert np.abs(seed.results.run.result.q - q).max() > 1e-4


# --- the command ------------------------------------------------------------------------------------------


@pytest.fixture
def never_serves(monkeypatch):
    """In-process `robustarm studio` that wrongly got as far as serving fails (exit 1) instead of blocking."""
    import panel

    def serve(*args, **kwargs):
        raise AssertionError("the studio started a server")

    monkeypatch.setattr(panel, "serve", serve)


def _one_error_line(err: str) -> str:
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_studio_on_a_missing_file_exits_2_with_one_line(capsys, never_serves):
    code, out, err = run_cli(capsys, "studio", "nonexistent.toml", "--no-browser", "--port", "0")
    assert code == 2 and out == ""
    assert "nonexistent.toml" in _one_error_line(err)


def test_studio_on_a_bad_scenario_exits_2_before_serving(capsys, tmp_path, never_serves):
    text = (SCENARIOS / "seed_two_link.toml").read_text().replace("epsilon1 = 0.012", "epsilon1 = 0.02")
    code, out, err = run_cli(capsys, "studio", write_scenario(tmp_path, text), "--no-browser", "--port", "0")
    assert code == 2 and "serving" not in out
    assert "(4.15)" in _one_error_line(err)
    code, out, err = run_cli(capsys, "studio", write_scenario(tmp_path, "[plant\n", "bad.toml"), "--no-browser")
    assert code == 2 and "not valid TOML" in _one_error_line(err)


def test_studio_refuses_a_port_out_of_range(capsys, never_serves):
    code, _, err = run_cli(capsys, "studio", "--port", "70000", "--no-browser")
    assert code == 2 and "--port" in _one_error_line(err)


def _websocket_status(url: str, origin: str) -> int:
    """The HTTP status of a websocket handshake on the page's live connection from a page at ``origin``."""
    import http.client
    from urllib.parse import urlparse

    parsed = urlparse(url)
    connection = http.client.HTTPConnection(parsed.hostname, parsed.port, timeout=30)
    connection.request("GET", parsed.path + "/ws", headers={
        "Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==", "Origin": origin})
    status = connection.getresponse().status
    connection.close()
    return status


def test_the_installed_command_serves_the_page_and_stops_cleanly_on_sigterm_and_ctrl_c():
    studios = {signal.SIGTERM: StudioProcess(), signal.SIGINT: StudioProcess()}   # start-ups overlap
    try:
        for sig, studio in studios.items():
            url = studio.url()
            assert url.startswith("http://127.0.0.1:") and url.endswith("/studio")
            with urllib.request.urlopen(url, timeout=30) as response:
                assert response.status == 200
                assert "robustarm studio" in response.read().decode("utf-8")   # the page's title
            assert studio.stdout[0].startswith("robustarm studio: serving")   # the only URL printed is the page's
            assert _websocket_status(url, "http://evil.example") == 403   # another site's page may not connect
            assert _status(url + "?bokeh-session-id=forged") == 403   # a session id the server did not sign
            assert studio.stop(sig) == 0, f"{sig!r}: {''.join(studio.stderr)}"
            assert studio.stdout[-1] == "robustarm studio: stopped\n"
            assert "Traceback" not in "".join(studio.stderr)
    finally:
        for studio in studios.values():
            studio.kill()


def test_only_this_machines_pages_may_connect_to_the_default_address():
    """The live connection's allowed origins: this machine's for the default address (--port 0 picks the port
    first, so they name it), the host's own for another; for a wildcard address this machine's names and
    addresses, never every origin."""
    import socket

    from robustarm.studio.serve import allowed_origins

    assert allowed_origins("127.0.0.1", 5006) == ["127.0.0.1:5006", "localhost:5006"]
    assert allowed_origins("studio.lab", 80) == ["studio.lab:80"]   # a name that resolves to nothing here
    wildcard = allowed_origins("0.0.0.0", 5006)
    assert "*" not in wildcard and f"{socket.gethostname()}:5006" in wildcard and "127.0.0.1:5006" in wildcard
    assert all(origin.endswith(":5006") for origin in wildcard)


def test_a_bad_scenario_names_its_file():
    from robustarm.scenario import ScenarioError, read_toml
    from robustarm.studio import Session

    data = read_toml(SCENARIOS / "seed_two_link.toml")
    data["controller"]["epsilon1"] = 0.02
    with pytest.raises(ScenarioError, match=r"^bad\.toml: epsilon1 = 0\.02 violates \(4\.15\)"):
        Session(data, "bad.toml")


def test_an_uploaded_scenario_cannot_name_a_file_of_the_server():
    """The page reads no path typed into it: an upload's [plant] path (a URDF on the server's disk) is refused."""
    from robustarm.scenario import ScenarioError
    from robustarm.studio import Session

    text = (SCENARIOS / "ur5_circle.toml").read_text().replace('robot = "ur5"', 'path = "/etc/hostname"')
    with pytest.raises(ScenarioError, match=r"^up\.toml: \[plant\] path: an uploaded scenario cannot name a file"):
        Session.from_text(text, "up.toml")


def _status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=30) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_off_loopback_every_request_needs_the_token_and_no_forged_session_is_accepted():
    """--host 0.0.0.0: the URL printed carries a random token (as Jupyter's does); without it, or with another,
    403; another site's page may not connect even with it; a session id the server did not sign is refused,
    (on 127.0.0.1 too: test_the_installed_command_serves_the_page_and_stops_cleanly_on_sigterm_and_ctrl_c, which
    asks no token; a token given with --token: test_studio_browser's heavy upload)."""
    import re

    studio = StudioProcess("--host", "0.0.0.0")
    try:
        url = studio.url()
        found = re.fullmatch(r"(http://127\.0\.0\.1:\d+/studio)\?token=([A-Za-z0-9_-]{32})", url)
        assert found, url
        page, token = found.groups()
        assert _status(page) == 403 and _status(page + "?token=" + "x" * 32) == 403
        assert _status(url) == 200
        assert _websocket_status(url, "http://evil.example.com") == 403
        assert _status(url + "&bokeh-session-id=forged") == 403   # signed session ids only
        assert studio.stop(signal.SIGTERM) == 0
    finally:
        studio.kill()


def test_studio_refuses_a_bad_budget_and_token(capsys, never_serves):
    code, _, err = run_cli(capsys, "studio", "--budget", "0", "--no-browser")
    assert code == 2 and _one_error_line(err) == ("robustarm: error: --budget: expected a number of seconds in "
                                                  "(0, 86400], got 0.0\n")
    code, _, err = run_cli(capsys, "studio", "--token", "short", "--no-browser")
    assert code == 2 and "--token: expected 8 to 256 printable ASCII characters" in _one_error_line(err)


def test_a_job_computes_in_a_child_applies_its_outcome_unless_cancelled_and_is_killed_at_its_budget():
    """studio.jobs.Job: the outcome (pickled back from the forked child) delivered once; a cancelled job's never,
    its child killed at once; a job past its budget killed and 'stopped after N s'; a failure said as a
    string; no child left behind."""
    import time

    from robustarm.studio.jobs import Job

    def finish(job, within=30.0):
        job.thread.join(within)
        assert not job.thread.is_alive() and not job.process.is_alive()

    got = []
    deliver = lambda callback: callback()   # noqa: E731 - outside a server: at once, in the waiting thread
    scenario = SCENARIOS / "seed_one_link_pid.toml"   # a python-control system holds lambdas: cloudpickle
    finish(Job(lambda: Session(read_toml(scenario), "pid"), got.append, deliver, budget=60.0))
    assert len(got) == 1 and isinstance(got[0].value, Session) and got[0].value.kind == "pid"

    got.clear()
    job = Job(lambda: time.sleep(60), got.append, deliver, budget=60.0)
    start = time.monotonic()
    job.cancel()
    finish(job, 5.0)
    assert got == [] and time.monotonic() - start < 5.0

    job = Job(lambda: time.sleep(60), got.append, deliver, budget=0.5)
    finish(job, 10.0)
    assert len(got) == 1 and got[0].stopped == "stopped after 0.5 s" and got[0].value is None

    got.clear()
    finish(Job(lambda: 1 / 0, got.append, deliver, budget=30.0))
    assert got[0].error == "ZeroDivisionError: division by zero"

    from robustarm import progress

    got.clear()
    lines = []
    finish(Job(lambda: (progress.note("half way"), 7)[1], got.append, deliver, budget=30.0, report=lines.append))
    assert lines == ["half way"] and got[0].value == 7   # the child's progress lines reach the page's side

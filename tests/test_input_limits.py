"""Nothing a user types can hang robustarm or exhaust it (issue 12, sections 1-3).

Three classes, one mechanism each: input files are read only when they are
regular files within a stated size (``_validate.file_bytes``); every size the
user controls is checked against a limit of :mod:`robustarm.limits` before
anything of that size is allocated (``_validate.sample_count``,
``_validate.integer``, the joint count); a TOML document nested too deeply is
bad input. Each is exit 2 with one line naming the file and the key.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import ROOT, SCENARIOS, run_cli, write_scenario
from robustarm import _validate, limits
from robustarm.errors import InputError
from robustarm.scenario import ScenarioError, load_scenario, read_toml

SEED = (SCENARIOS / "seed_two_link.toml").read_text()
SECRET = "SECRET-9f3c2a"  # in files robustarm is pointed at: no message may echo it


def _urdf_scenario(path: str) -> str:
    return SEED.replace('model = "seed_two_link"', f'model = "urdf"\npath = "{path}"', 1)


def _one_clear_line(code: int, err: str, *needles: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err and "internal error" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)
    assert SECRET not in err


# --- 1. special files -----------------------------------------------------------

def test_file_bytes_reads_a_regular_file_up_to_its_limit_and_no_further(tmp_path):
    path = tmp_path / "f"
    path.write_bytes(b"x" * 100)
    assert _validate.file_bytes(path, 100) == b"x" * 100
    with pytest.raises(InputError, match="at most .* MiB, got 0.0 MiB"):
        _validate.file_bytes(path, 99)
    with pytest.raises(FileNotFoundError):
        _validate.file_bytes(tmp_path / "none", 100)


@pytest.mark.parametrize(("special", "kind"), [("/dev/zero", "a character device"),
                                               ("/dev/urandom", "a character device"),
                                               ("dir", "a directory"), ("link", "a character device"),
                                               ("sparse", "got 17.0 MiB")])
def test_a_scenario_that_is_not_a_sane_regular_file_is_refused_unread(capsys, tmp_path, special, kind):
    if special == "dir":
        special = tmp_path / "dir"
        special.mkdir()
    elif special == "link":  # a symbolic link is followed: what it points at is judged
        special = tmp_path / "link.toml"
        special.symlink_to("/dev/zero")
    elif special == "sparse":  # 17 MiB of st_size and none of data: refused from stat, never read
        special = tmp_path / "sparse.toml"
        with open(special, "wb") as stream:
            stream.truncate(limits.TOML_BYTES + limits.MIB)
    code, _, err = run_cli(capsys, "design", special)
    _one_clear_line(code, err, f"{special}: cannot read scenario", "at most 16 MiB", kind)


@pytest.mark.parametrize(("target", "kind"), [("/dev/zero", "a character device"), ("dir", "a directory"),
                                              ("sparse", "got 65.0 MiB")])
def test_a_urdf_path_that_is_not_a_sane_regular_file_names_the_key(capsys, tmp_path, target, kind):
    if target == "dir":
        (tmp_path / "dir").mkdir()
    elif target == "sparse":
        with open(tmp_path / "sparse", "wb") as stream:
            stream.truncate(limits.URDF_BYTES + limits.MIB)
    scenario = write_scenario(tmp_path, _urdf_scenario(target))
    code, _, err = run_cli(capsys, "design", scenario)
    _one_clear_line(code, err, f"{scenario}: [plant] path", "at most 64 MiB", kind)


def test_a_fifo_as_scenario_or_urdf_path_does_not_block(tmp_path):
    """A real process, since the failure this guards against is a read that never returns."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    urdf = write_scenario(tmp_path, _urdf_scenario("pipe.toml"), "urdf.toml")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    for scenario, where in ((fifo, f"{fifo}: cannot read scenario"), (urdf, f"{urdf}: [plant] path")):
        done = subprocess.run([sys.executable, "-m", "robustarm", "design", str(scenario)], capture_output=True,
                              text=True, timeout=120, env=env)
        _one_clear_line(done.returncode, done.stderr, where, "a FIFO (named pipe)")


def test_no_message_echoes_what_a_named_file_holds(capsys, tmp_path):
    (tmp_path / "secret.txt").write_text(f"{SECRET} is here\n")  # neither TOML nor XML
    (tmp_path / "binary").write_bytes(b"\xff\xfe" + SECRET.encode())
    code, _, err = run_cli(capsys, "design", tmp_path / "secret.txt")
    _one_clear_line(code, err, "not valid TOML", "line 1")
    code, _, err = run_cli(capsys, "design", tmp_path / "binary")
    _one_clear_line(code, err, "not UTF-8 text")
    for target in ("secret.txt", "binary"):
        code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, _urdf_scenario(target)))
        _one_clear_line(code, err, "[plant]")


def test_a_urdf_reads_no_file_the_scenario_did_not_name(capsys, tmp_path):
    """An external entity is not resolved: the file it names is neither read nor shown."""
    (tmp_path / "secret.txt").write_text(SECRET)
    for body in ('<link name="&x;"/>', '<link name="a">&x;</link>'):  # in an attribute, in an element
        (tmp_path / "arm.urdf").write_text(f'<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM '
                                           f'"{tmp_path / "secret.txt"}">]>\n<robot name="r">{body}</robot>\n')
        code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, _urdf_scenario("arm.urdf")))
        _one_clear_line(code, err, "arm.urdf", "entity")


def test_a_scenario_may_name_a_urdf_anywhere(tmp_path):
    """Absolute paths and ``..`` are the user's to give; only what the file is gets judged."""
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    (tmp_path / "arm.urdf").write_text("<robot/>")
    for path in ("../../arm.urdf", str(tmp_path / "arm.urdf")):
        with pytest.raises(ScenarioError, match="Pinocchio could not read it as a URDF"):  # read, then judged
            load_scenario(write_scenario(inner, _urdf_scenario(path)))


# --- 2. sizes checked before allocation --------------------------------------------

def test_sample_count_accepts_its_limit_and_refuses_one_more():
    assert _validate.sample_count("output_dt", 9.0, 0.01, 901, what="samples", advice="") == 901
    with pytest.raises(InputError, match="output_dt: 9 s every 0.01 s is 901 samples, over robustarm's limit of 900"):
        _validate.sample_count("output_dt", 9.0, 0.01, 900, what="samples", advice="")
    with pytest.raises(InputError, match="is inf samples"):  # 1e300 / 1e-300 overflows: still a clear refusal
        _validate.sample_count("output_dt", 1e300, 1e-300, 900, what="samples", advice="")
    assert _validate.integer("n", 5, 1, 5) == 5
    with pytest.raises(InputError, match=r"n: expected an integer <= 5 \(robustarm's limit\), got 6; fewer"):
        _validate.integer("n", 6, 1, 5, advice="fewer")


def _arm(n: int, plant: str) -> str:
    """The seed scenario on an ``n``-joint arm of ``[plant]`` lines ``plant``."""
    row = ", ".join(["1.0"] * n)
    text = SEED.replace('model = "seed_two_link"', plant, 1)
    for old, key in (("[1.5, 1.0]", "amplitude"), ("[1.0, 1.0]", "omega"), ("[0.5, 1.0]", "offset"),
                     ("[-2.0, -2.0]", "q"), ("[0.0, 0.0]", "qdot")):
        text = text.replace(f"{key} = {old}", f"{key} = [{row}]")
    return text


def _planar(n: int) -> str:
    row = ", ".join(["1.0"] * n)
    return _arm(n, f'model = "planar"\nmasses = [{row}]\nlengths = [{row}]')


def _dh(n: int) -> str:
    links = '[[plant.links]]\na = 0.5\nmass = 1.0\ninertia = [0.01, 0.01, 0.01]\n' * n
    return _arm(n, 'model = "dh"').replace("[plant.perturbation]", f"{links}\n[plant.perturbation]")


def _urdf(n: int) -> str:
    links = "".join(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" '
                    'ixy="0" ixz="0" iyz="0"/></inertial></link>' for i in range(n + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     '<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" '
                     'velocity="1"/></joint>' for i in range(n))
    return f'<robot name="chain">{links}{joints}</robot>'


@pytest.mark.parametrize("model", ["planar", "dh", "urdf"])
def test_an_arm_of_more_joints_than_the_limit_is_refused_naming_the_key(tmp_path, model):
    n = limits.JOINTS
    for count in (n, n + 1):
        (tmp_path / "arm.urdf").write_text(_urdf(count))
        text = {"planar": _planar, "dh": _dh, "urdf": lambda k: _arm(k, 'model = "urdf"\npath = "arm.urdf"')}[model](count)
        path = write_scenario(tmp_path, text)
        if count == n:
            assert load_scenario(path).n_joints == n
            continue
        key = {"planar": "masses", "dh": "links", "urdf": "path"}[model]
        with pytest.raises(ScenarioError, match=rf"\[plant\] {key}: an arm of {n + 1} joints, over robustarm's "
                                                rf"limit of {n}"):
            load_scenario(path)


SEED_EDITS = {
    "t_final 1e9": ("t_final = 10.0", "t_final = 1e9", "[simulation] output_dt: 1e+09 s every 0.01 s is 100000000001 "
                    f"output samples, over robustarm's limit of {limits.OUTPUT_SAMPLES}; a larger output_dt"),
    "output_dt 1e-12": ("t_final = 10.0", "t_final = 10.0\noutput_dt = 1e-12",
                        "[simulation] output_dt: 10 s every 1e-12 s is 10000000000001 output samples"),
    "control_period 1e-9": ("t_final = 10.0", "t_final = 10.0\ncontrol_period = 1e-9",
                            f"[simulation] control_period: 10 s every 1e-09 s is 10000000001 controller instants, over "
                            f"robustarm's limit of {limits.CONTROL_INSTANTS}"),
    "rk4 for 1e6 s": ("t_final = 10.0", 't_final = 1e5\noutput_dt = 1.0\nengine = "rk4"',
                      f"[simulation] dt: 100000 s every 0.001 s is 100000001 fixed steps, over robustarm's limit "
                      f"of {limits.FIXED_STEPS}; a larger dt"),
}


@pytest.mark.parametrize("case", sorted(SEED_EDITS))
def test_a_run_too_long_for_its_sampling_is_refused_before_any_array(capsys, tmp_path, case):
    old, new, message = SEED_EDITS[case]
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "simulate", write_scenario(tmp_path, SEED.replace(old, new)), "--out", out)
    _one_clear_line(code, err, message)
    assert not out.exists()


def test_a_single_joint_run_of_a_million_seconds_is_refused(capsys, tmp_path):
    text = (SCENARIOS / "seed_one_link_pid.toml").read_text().replace("t_final = 30.0", "t_final = 1e6")
    code, _, err = run_cli(capsys, "simulate", write_scenario(tmp_path, text), "--out", tmp_path / "out")
    _one_clear_line(code, err, "[simulation] output_dt: 1e+06 s every 0.01 s is 100000001 output samples")


def test_a_cartesian_path_of_too_many_ik_samples_is_refused(tmp_path):
    text = (SCENARIOS / "planar_two_link_via_points.toml").read_text().replace(
        'profile = "stop"', 'profile = "stop"\nsamples_per_second = 1e9')
    with pytest.raises(ScenarioError, match=rf"\[reference\] samples_per_second: 6 s every 1e-09 s is 6000000001 "
                                            rf"inverse-kinematics samples, over robustarm's limit of "
                                            rf"{limits.IK_SAMPLES}; a smaller samples_per_second"):
        load_scenario(write_scenario(tmp_path, text))


def test_verify_and_campaign_samples_are_bounded(capsys, tmp_path):
    code, _, err = run_cli(capsys, "verify", SCENARIOS / "seed_two_link.toml", "--samples", 10**12)
    _one_clear_line(code, err, f"--samples: expected an integer <= {limits.VERIFY_SAMPLES} (robustarm's limit), "
                               "got 1000000000000")
    campaign = SCENARIOS / "seed_two_link_campaign.toml"
    code, _, err = run_cli(capsys, "campaign", campaign, "--samples", 10**12, "--out", tmp_path / "c")
    _one_clear_line(code, err, f"--samples: expected an integer <= {limits.CAMPAIGN_SAMPLES}")
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(("edit", "message"), [
    (("[campaign]", "[campaign]\nchunk_size = 1"),
     f"[campaign] chunk_size: {limits.CAMPAIGN_CHUNKS + 1} samples in chunks of 1 are {limits.CAMPAIGN_CHUNKS + 1} "
     f"chunk files, over robustarm's limit of {limits.CAMPAIGN_CHUNKS}"),
    (("t_final = 10.0", "t_final = 500.0"),
     f"[campaign] chunk_size: 100 members of a batch times their output samples are 5000100, over robustarm's "
     f"limit of {limits.BATCH_OUTPUT_SAMPLES}"),
])
def test_a_campaign_of_too_many_chunks_or_too_large_a_batch_is_refused_before_anything_is_written(
        capsys, tmp_path, edit, message):
    text = (SCENARIOS / "seed_two_link_campaign.toml").read_text()
    assert edit[0] in text
    scenario = write_scenario(tmp_path, text.replace(edit[0], edit[1], 1))
    code, _, err = run_cli(capsys, "campaign", scenario, "--samples", limits.CAMPAIGN_CHUNKS + 1, "--out",
                           tmp_path / "c", "--engine", "batched")
    _one_clear_line(code, err, message)
    assert not (tmp_path / "c").exists()


# --- 3. deeply nested TOML ------------------------------------------------------------

def test_nesting_up_to_the_limit_parses_and_one_more_level_is_refused(tmp_path):
    depth = limits.TOML_DEPTH
    assert read_toml(write_scenario(tmp_path, "a = " + "[" * depth + "]" * depth))["a"] is not None
    with pytest.raises(ScenarioError, match=f"nested deeper than {depth} levels"):
        read_toml(write_scenario(tmp_path, "a = " + "[" * (depth + 1) + "]" * (depth + 1)))


@pytest.mark.parametrize("text", ["a = " + "[" * 5000 + "]" * 5000, "a = " + "{b = " * 3000 + "1" + "}" * 3000])
def test_thousands_of_levels_are_bad_input_not_a_recursion_error(capsys, tmp_path, text):
    scenario = write_scenario(tmp_path, text)
    code, _, err = run_cli(capsys, "design", scenario)
    _one_clear_line(code, err, f"{scenario}: ", f"nested deeper than {limits.TOML_DEPTH} levels")


# --- issue 23: messages about what the user wrote ----------------------------------

URDF_LINKS = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value='{mass}'/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
</robot>
"""


def test_a_bad_urdf_number_is_named_by_element_never_quoted_and_warns_nothing(capsys, tmp_path, recwarn):
    """urdfdom warns (quoting the file) about a mass that is not a number and reads it as 0: robustarm names the
    element and attribute instead, and no Python warning is raised."""
    (tmp_path / "arm.urdf").write_text(URDF_LINKS.format(mass=SECRET))
    code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, _urdf_scenario("arm.urdf")))
    _one_clear_line(code, err, "arm.urdf", "<mass>", "attribute value", "expected a finite number")
    assert not [w for w in recwarn if issubclass(w.category, UserWarning)], [str(w.message) for w in recwarn]


def test_an_echoed_value_is_clipped_to_80_characters(capsys, tmp_path):
    long = "x" * 3000
    for text in (SEED.replace('model = "seed_two_link"', f'model = "{long}"'),
                 SEED.replace("[simulation]", f'[simulation]\nengine = "{long}"'),
                 # a value the library itself refuses (SimulationOptions' method, formatted there): the CLI's
                 # one line clips it too
                 SEED.replace("[simulation]", f'[simulation]\nengine = "reference"\nmethod = "{long}"')):
        code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, text))
        _one_clear_line(code, err, "(3002 characters)")
        assert "x" * (_validate.SHOWN_CHARACTERS + 1) not in err and len(err) < 600, err


@pytest.mark.parametrize("edit, key", [
    (("mass = 0.4", "mass = 0.4\nviscous = 1e308"), r"\[plant.perturbation\] viscous"),
    (('model = "seed_two_link"', 'model = "planar"\nmasses = [1e-300, 1e-300]\nlengths = [1.0, 1.0]'),
     r"\[plant\] masses\[0\]"),
])
def test_values_past_a_physical_range_name_the_key(capsys, tmp_path, edit, key):
    import re

    code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, SEED.replace(*edit, 1)))
    _one_clear_line(code, err, "physical range")
    assert re.search(key, err), err


def test_a_voltage_limit_past_its_physical_range_names_the_key(capsys, tmp_path):
    text = (SCENARIOS / "seed_two_link_motors.toml").read_text()
    text = text.replace("voltage_limit = 48.0", "voltage_limit = 1e308", 1)
    code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, text))
    _one_clear_line(code, err, "[actuators] voltage_limit", "physical range", f"{limits.VOLTAGE:g}] V")


def test_public_functions_refuse_arguments_of_the_wrong_type():
    import robustarm as ra
    from robustarm.errors import InputTypeError

    for call, name, expected in ((lambda: ra.design_pole_clustering({"n_joints": 2}), "spec", "PoleClusteringSpec"),
                                 (lambda: ra.tracking_metrics("run", settle_time=1.0), "result", "SimulationResult"),
                                 (lambda: ra.design_scenario("run"), "scenario", "Scenario"),
                                 (lambda: ra.optimize_strip("run"), "scenario", "Scenario"),
                                 (lambda: ra.riccati_4_16("spec", 1.0, 1.0), "spec", "PoleClusteringSpec"),
                                 (lambda: ra.inverse_dynamics("arm", [0.0], [0.0], [0.0]), "model", "arm model"),
                                 (lambda: ra.hinf_norm("A", "B"), "A", "array"),
                                 (lambda: ra.parse_scenario("text"), "data", "mapping"),
                                 (lambda: ra.load_scenario({"plant": {}}), "path", "path")):
        with pytest.raises(InputTypeError, match=rf"^{name}: expected .*{expected}.*got"):
            call()


def test_the_clip_of_echoes_touches_only_long_quoted_values_and_lists():
    """_validate.clip_echoes (the CLI's last guard): a quoted value or list over 80 characters is clipped with
    its length said; short ones, the text between two quoted values and apostrophes are left as they are."""
    long = "x" * 300
    assert _validate.clip_echoes(f"got '{long}'; expected") == f"got '{long[:79]}... (302 characters); expected"
    assert _validate.clip_echoes(f'got "{long}"').endswith("... (302 characters)")
    listed = "[" + ", ".join(["1.0"] * 100) + "]"
    assert _validate.clip_echoes(f"got {listed}") == f"got {listed[:80]}... ({len(listed)} characters)"
    kept = ("engine = 'dopri5' (the steps " + "y" * 100 + " it can take), use engine = 'reference' (SciPy's "
            "stiff solver); expected one of ['a', 'b']")
    assert _validate.clip_echoes(kept) == kept

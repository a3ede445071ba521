"""The bounds' time budget and what each bound records of it (issue 25 §4): ``robustarm bounds --time-limit``,
per-bound cells, seconds, status and gap, the progress of the gap, and an upper bound the branch and bound could
not close, written as such."""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest

from conftest import SCENARIOS, run_cli, write_scenario
from robustarm import PlanarArm, QuinticReference, UncertainArm, progress, uncertainty_bounds
from robustarm.analysis.uncertainty import NOT_CLOSED

NAMES = ("delta_f", "delta_e", "delta_w")

SEED = (SCENARIOS / "seed_two_link.toml").read_text()
SEED_BOX = "[uncertainty]\nmass = [0.0, 0.4]\ncoriolis = [-0.2, 0.2]\nviscous = [0.0, 0.5]\nstate_tube = [0.5, 2.0]\n"
SLACK = 1.0
"""s past a time limit the bounds' seconds may add up to: each bound stops its search at the first evaluation past
its share (about a millisecond), but its branch and bound encloses its first cells before it checks the clock and
starts a round when the last round's pace says it ends in time, so the round in flight when the pace changes
overruns; and a process's first search imports SciPy's optimiser. Measured on this 2-core machine under load:
0.45 s for the first derivation of a process, at most 0.05 s after it; about twice the first."""

# a planar box whose enclosure of M^-1 over the moving tube is not finite on one cell: delta_f's branch and
# bound, given max_cells = 1, cannot close it, while the largest ||F|| of the box is about 0.84 < 1
UNCLOSED_ARM = PlanarArm((2.0, 1.0), (0.8, 0.6))
UNCLOSED_MASSES = ((1.8, 2.2), (0.8, 1.2))
UNCLOSED_REFERENCE = QuinticReference((0.0, 1.0), (1.0, 1.5), 2.0)
UNCLOSED_SCENARIO = """[plant]
model = "planar"
masses = [2.0, 1.0]
lengths = [0.8, 0.6]

[uncertainty]
masses = [[1.8, 2.2], [0.8, 1.2]]
state_tube = [1.0, 0.2]
max_cells = 1

[controller]
type = "pole_clustering"
delta_f = 0.5
delta_e = 40.0
delta = 0.1
alpha1 = 10.0
alpha2 = 500.0

[reference]
type = "quintic"
start = [0.0, 1.0]
goal = [1.0, 1.5]
duration = 2.0

[initial]
q = [0.0, 1.0]
qdot = [0.0, 0.0]

[simulation]
t_final = 3.0
"""


@pytest.mark.parametrize("value, shown", [("-1", "-1.0"), ("0", "0.0"), ("nan", "nan"), ("inf", "inf")])
def test_a_bad_time_limit_option_is_exit_2_naming_it(tmp_path, capsys, value, shown):
    path = write_scenario(tmp_path, SEED + "\n" + SEED_BOX)
    code, out, err = run_cli(capsys, "bounds", path, "--time-limit", value)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("robustarm: error: --time-limit: expected a") and shown in err, err


def test_a_time_limit_option_that_is_no_number_is_exit_2_naming_it(tmp_path, capsys):
    code, _, err = run_cli(capsys, "bounds", write_scenario(tmp_path, SEED + "\n" + SEED_BOX), "--time-limit", "soon")
    assert code == 2 and err.count("\n") == 1 and "argument --time-limit: invalid float value: 'soon'" in err, err


def test_the_time_limit_option_overrides_the_scenarios_and_the_json_records_each_bounds_budget(tmp_path, capsys):
    """A file allowing 1000 s and ten million cells per bound, run with ``--time-limit 2``: every bound stops at the
    limit (each its share), the seconds add up to the limit within :data:`SLACK`, the cells to the total, and the
    provenance records the limit that ran."""
    path = write_scenario(tmp_path, SEED + "\n" + SEED_BOX + "max_cells = 10000000\ntime_limit = 1000\n")
    start = time.monotonic()
    code, out, err = run_cli(capsys, "bounds", path, "--time-limit", "2", "--json")
    assert code == 0, err
    assert time.monotonic() - start < 2.0 + SLACK + 3.0    # + reading the scenario, the JSON and the imports
    data = json.loads(out)
    assert data["status"] == "time_limit" and "time limit (2 s) ran out" in data["verdict"]
    assert data["provenance"]["settings"]["data"]["uncertainty"]["time_limit"] == 2.0
    pairs = [data[name] for name in NAMES]
    for name, pair in zip(NAMES, pairs):
        assert {"upper", "lower", "gap", "closed", "note", "cells", "seconds", "status", "method"} <= set(pair), name
        assert isinstance(pair["cells"], int) and pair["cells"] >= 0 and pair["seconds"] >= 0.0, name
        # 2 s may not be enough to make an upper bound finite: then it says so (and its gap is 1, the limit)
        assert pair["closed"] is (pair["upper"] is not None) and (pair["note"] is None) is pair["closed"], name
        gap = (pair["upper"] - pair["lower"]) / pair["upper"] if pair["closed"] else 1.0
        assert pair["gap"] == pytest.approx(gap, rel=1e-12), name
    # F = -m/(1+m) I is a closed form here (no per-link mass, no payload): no cells; E and w stopped by the time
    assert pairs[0]["status"] == "success" and pairs[0]["cells"] == 0 and "closed form" in pairs[0]["method"]
    for pair in pairs[1:]:
        assert pair["status"] == "time_limit" and "stopped at the time limit (2 s)" in pair["method"]
        assert 0 < pair["cells"] < 10000000
    assert sum(p["cells"] for p in pairs) == data["cells"]
    assert sum(p["seconds"] for p in pairs) <= 2.0 + SLACK


def test_the_time_limit_option_bounds_a_from_uncertainty_scenarios_derivation_when_it_is_read(tmp_path, capsys):
    """``bounds = "from_uncertainty"`` derives the bounds as the scenario is read: the option applies there too."""
    text = (SCENARIOS / "seed_two_link_uncertainty.toml").read_text().replace(
        "[uncertainty]\n", "[uncertainty]\nmax_cells = 10000000\n")
    start = time.monotonic()
    code, out, err = run_cli(capsys, "bounds", write_scenario(tmp_path, text), "--time-limit", "1", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "time_limit" and "time limit (1 s) ran out" in data["verdict"]
    assert sum(data[name]["seconds"] for name in NAMES) <= 1.0 + SLACK
    assert time.monotonic() - start < 1.0 + SLACK + 3.0


def test_the_text_output_gives_each_bounds_gap_cells_seconds_and_status(tmp_path, capsys):
    path = write_scenario(tmp_path, SEED + "\n" + SEED_BOX + "max_cells = 300\n")
    code, out, err = run_cli(capsys, "bounds", path)
    assert code == 0, err
    line = next(x for x in out.splitlines() if x.startswith("  delta_e:"))
    assert re.search(r"lower [\d.e+-]+ 1/s, gap [\d.e+-]+ % \(\d+ cells, [\d.e+-]+ s, max_evaluations\); worst at",
                     line), line


def test_progress_lines_name_the_bound_its_interval_and_its_gap(monkeypatch):
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), masses=((1.95, 2.05), (0.97, 1.03)), viscous=(0.0, 0.1))
    lines = []
    with progress.reporting(lines.append):
        uncertainty_bounds(family, UNCLOSED_REFERENCE, 3.0, tube_q=0.05, tube_qdot=0.2, max_cells=300, samples=40)
    pattern = re.compile(r"; (delta_\w) in \[([\d.e+-]+), ([\d.e+-]+|inf)\] \(gap ([\d.e+-]+) %\)")
    found = [(m[1], float(m[2]), float(m[3]), float(m[4])) for m in map(pattern.search, lines) if m]
    assert {name for name, *_ in found} == set(NAMES), lines
    for name, lower, upper, gap in found:
        assert lower <= upper and gap == pytest.approx(100 * (upper - lower) / upper, rel=1e-2, abs=1e-3), (name, gap)
    # the search's lines name the bound and the best value so far
    assert any(re.search(r"; delta_w: searching for the worst case, start \d+ of \d+: found ", x) for x in lines)


def test_an_upper_bound_the_branch_and_bound_cannot_close_is_said_so_not_that_no_design_can_be_certified():
    family = UncertainArm(UNCLOSED_ARM, masses=UNCLOSED_MASSES)
    bounds = uncertainty_bounds(family, UNCLOSED_REFERENCE, 3.0, tube_q=1.0, tube_qdot=0.2, max_cells=1, samples=40)
    f = bounds.delta_f
    assert f.upper == np.inf and not f.closed and f.lower < 1.0 and not bounds.certifiable
    assert bounds.verdict.startswith("delta_f's bound could not be closed")
    assert "a finer bound, a smaller tube, or more time" in bounds.verdict
    assert "||F|| <= inf (not closed)" in bounds.verdict
    assert "no design can be certified" not in bounds.verdict and "no design of this family" not in bounds.verdict
    assert f.gap == 1.0 and f.upper_text() == "inf (not closed)"
    data = bounds.as_dict()["delta_f"]
    assert data["upper"] is None and data["closed"] is False and data["note"] == NOT_CLOSED and data["gap"] == 1.0
    assert data["cells"] >= 1 and data["status"] == "max_evaluations"


def test_the_bounds_command_writes_an_unclosed_bound_as_inf_not_closed(tmp_path, capsys):
    path = write_scenario(tmp_path, UNCLOSED_SCENARIO)
    code, out, err = run_cli(capsys, "bounds", path)
    assert code == 0, err
    assert out.startswith("delta_f's bound could not be closed") and "no design can be certified" not in out
    assert re.search(r"^  delta_f: upper inf \(not closed\) \(", out, re.M), out
    code, out, err = run_cli(capsys, "bounds", path, "--json")
    data = json.loads(out)
    assert code == 0 and data["delta_f"]["upper"] is None and data["delta_f"]["closed"] is False
    assert "could not close" in data["delta_f"]["note"] and data["certifiable"] is False


def test_a_finite_upper_bound_reaching_1_keeps_its_verdict():
    """The wording of a finite upper bound >= 1 with a smaller lower one, and of a lower one >= 1, is unchanged."""
    from robustarm.analysis.uncertainty import UNCERTIFIABLE, BoundPair, Status, _verdict

    pairs = {"delta_e": BoundPair(2.0, 1.0, "m"), "delta_w": BoundPair(3.0, 1.0, "m")}
    finite = _verdict(pairs | {"delta_f": BoundPair(1.2, 0.7, "m")}, False, Status.SUCCESS, 0.1, 0.1, 1.0, 60.0)
    assert finite.startswith("delta_f's sound upper bound reaches 1: no design can be certified from these bounds")
    found = _verdict(pairs | {"delta_f": BoundPair(np.inf, 1.5, "m")}, False, Status.SUCCESS, 0.1, 0.1, 1.0, 60.0)
    assert found.startswith(f"delta_f >= 1: {UNCERTIFIABLE}")


def test_a_design_from_an_unclosed_delta_f_says_the_bound_could_not_be_closed(tmp_path, capsys):
    """bounds = "from_uncertainty" whose delta_f bound stays inf (not closed) while the largest ||F|| found is below
    1: `design` refuses the file (exit 2, one line) saying the bound could not be closed, not that no design of
    this family can be certified."""
    text = UNCLOSED_SCENARIO.replace("delta_f = 0.5\ndelta_e = 40.0\n", 'bounds = "from_uncertainty"\n')
    code, _, err = run_cli(capsys, "design", write_scenario(tmp_path, text))
    assert code == 2 and err.count("\n") == 1, err
    assert "could not be closed" in err and "no design of this family" not in err, err

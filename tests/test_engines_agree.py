"""The two simulators give the same campaign rows: one metric definition, one status vocabulary.

A campaign over the dissertation's arm with a torque limit (the start saturates every joint), a 2 ms zero-order
hold and mass errors down to -0.8 (a lighter arm multiplies the loop gain, and the hold then destabilises the fast
pole: the run leaves the divergence bound) is run once on the adaptive SciPy path and once on the compiled engine.
Seed 11 draws masses -0.65, -0.56, -0.62, -0.71 (diverging) and 0.28, 0.36 (tracking), none near the boundary of
stability, where a saturated limit cycle would make the two solvers' trajectories part. Every row must agree: the same status,
and where a run succeeded the same metrics within the solvers' tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SCENARIOS
from robustarm.scenario import read_toml
from robustarm.studies.campaign import METRICS, run_campaign

# Radau at rtol 1e-7 and Dormand-Prince at 1e-6 against each other: errors agree to ~1e-6 rad (global error a few
# times the local tolerance over 2 s), torques to 1e-4 relative; the saturated time is interpolated between 10 ms
# samples, so it moves with the trajectory continuously but is only as good as the torque at the samples.
ERROR_ATOL = 1e-5
TORQUE_RTOL = 1e-4
SATURATION_ATOL = 2e-3


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    data = read_toml(SCENARIOS / "seed_two_link_campaign.toml")
    data["simulation"].update(t_final=2.0, torque_limit=30000.0, control_period=2e-3, settle_time=1.5,
                              divergence_bound=100.0)
    data["campaign"].update(mass=[-0.8, 0.4], pass_max_error_after_settle=1.0)
    out = {}
    for engine in ("reference", "batched"):
        result = run_campaign(data, samples=6, seed=11, executor="serial",
                              out_dir=tmp_path_factory.mktemp(engine), simulator=engine)
        out[engine] = result.table.to_pydict()
    return out


def test_both_engines_give_the_same_statuses_including_divergence(rows):
    statuses = rows["reference"]["status"]
    assert statuses == rows["batched"]["status"]
    assert "diverged" in statuses and "success" in statuses   # the campaign exercises both


def test_both_engines_give_the_same_metrics_including_saturation(rows):
    ref, fast = rows["reference"], rows["batched"]
    ok = np.array(ref["status"]) == "success"
    assert np.all(np.array(ref["saturation_time"])[ok] > 0)   # every successful run saturated at the start
    for name in METRICS:
        a, b = np.array(ref[name], dtype=float), np.array(fast[name], dtype=float)
        assert np.all(np.isnan(a[~ok])) and np.all(np.isnan(b[~ok])), name   # a stopped run has no figures
        if name == "peak_torque":
            np.testing.assert_allclose(b[ok], a[ok], rtol=TORQUE_RTOL, err_msg=name)
        elif name == "saturation_time":
            np.testing.assert_allclose(b[ok], a[ok], rtol=0, atol=SATURATION_ATOL, err_msg=name)
        else:
            np.testing.assert_allclose(b[ok], a[ok], rtol=0, atol=ERROR_ATOL, err_msg=name)
    assert ref["passed"] == fast["passed"]

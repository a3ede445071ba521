"""The compiled batched simulator against the adaptive reference path, seed 10 s manoeuvre.

``run_batched_bench()`` returns one dict per case: ``name``, ``seconds_per_simulation``
(best of a few repeats, warm compilation cache) and ``max_dq`` (rad, against a
Radau run at rtol 1e-12 / atol 1e-14 of the same plant). Run: python bench/batched.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import robustarm as ra
from robustarm.models import ScaledArm
from robustarm.simulate.batched import batch_from_scenario, simulate_batch
from robustarm.simulate.closed_loop import replace_options

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "seed_two_link.toml"
BATCH = 1000
# Settings meeting 1e-5 rad on this manoeuvre (tests/test_batched.py: SEED_RK4_DT, SEED_DOPRI5)
SEED_RK4_DT = 1e-3
SEED_DOPRI5_DEFAULTS = dict(rtol=1e-6, atol=1e-8)
CHECKED_MEMBERS = 3   # members of the batch checked against their own tight reference


def _best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def _tight(scenario, law, plant):
    return ra.simulate(plant, law, scenario.reference, scenario.q0, scenario.qdot0,
                       replace_options(scenario.options, rtol=1e-12, atol=1e-14)).q


def run_batched_bench() -> list[dict]:
    scenario = ra.load_scenario(SCENARIO)
    K = ra.design_scenario(scenario).K
    law = ra.ComputedTorqueLaw(scenario.nominal, K)
    tight = _tight(scenario, law, scenario.plant)
    single = batch_from_scenario(scenario, K=K)
    simulate_batch(single, method="rk4", dt=SEED_RK4_DT)            # warm the cache (loads or compiles)
    rows = []

    t, res = _best(lambda: simulate_batch(single, method="rk4", dt=SEED_RK4_DT), 5)
    rows.append(dict(name=f"batched rk4 single (dt = {SEED_RK4_DT:g} s)", seconds_per_simulation=t,
                     max_dq=float(np.max(np.abs(res.q[0] - tight)))))
    t, res = _best(lambda: simulate_batch(single, method="dopri5", **SEED_DOPRI5_DEFAULTS), 5)
    rows.append(dict(name="batched dopri5 single (rtol {rtol:g}, atol {atol:g})".format(**SEED_DOPRI5_DEFAULTS),
                     seconds_per_simulation=t, max_dq=float(np.max(np.abs(res.q[0] - tight)))))

    rng = np.random.default_rng(0)
    me, ce, ge = rng.uniform(0, 0.4, BATCH), rng.uniform(-0.2, 0.2, BATCH), rng.uniform(-0.2, 0.2, BATCH)
    batch = batch_from_scenario(scenario, K=K, mass_error=me, coriolis_error=ce, gravity_error=ge)
    for method, kwargs in (("rk4", dict(dt=SEED_RK4_DT)), ("dopri5", SEED_DOPRI5_DEFAULTS)):
        t, res = _best(lambda: simulate_batch(batch, method=method, **kwargs), 2)
        dq = max(float(np.max(np.abs(res.q[b] - _tight(scenario, law, ScaledArm(scenario.nominal, me[b], ce[b], ge[b])))))
                 for b in range(CHECKED_MEMBERS))
        rows.append(dict(name=f"batched {method} batch of {BATCH} (per simulation; {int(res.ok.sum())} ok)",
                         seconds_per_simulation=t / BATCH, max_dq=dq))

    t, ref = _best(lambda: ra.simulate(scenario.plant, law, scenario.reference, scenario.q0, scenario.qdot0,
                                       scenario.options), 2)
    rows.append(dict(name=f"reference robustarm.simulate (Radau, rtol {scenario.options.rtol:g})",
                     seconds_per_simulation=t, max_dq=float(np.max(np.abs(ref.q - tight)))))
    return rows


if __name__ == "__main__":
    for row in run_batched_bench():
        print(f"{row['name']:<60} {row['seconds_per_simulation'] * 1e3:10.3f} ms   max|dq| {row['max_dq']:.2e} rad")

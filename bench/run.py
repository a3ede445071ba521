"""Benchmarks, side by side with the peer library in the same run.

1. The robust design: robustarm's full design (Riccati + certificate + H-inf)
   against the bare Riccati solves of SciPy and python-control.
2. The chapter-4 closed loop over 10 s: robustarm.simulate against
   python-control's ``input_output_response`` on the same nonlinear system.

Writes bench/results.md (date, machine, versions) and prints it.
Run: make bench
"""

from __future__ import annotations

import datetime
import os
import platform
import statistics
import time
from pathlib import Path

import control
import numpy as np
import scipy
import scipy.linalg

import robustarm as ra
from robustarm.models import forward_dynamics


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times)


def main() -> None:
    scenario = ra.load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "seed_two_link.toml")
    spec = scenario.spec
    design = ra.design_pole_clustering(spec)
    A, B = ra.error_dynamics(2)
    gamma = 1 - 0.5 - 0.012 * 40 - 0.0015 / 0.1
    Aa, Qt, R = A + 0.1 * np.eye(4), (40 / 0.012 + 1 / 0.00015 + 1) * np.eye(4), np.eye(2) / gamma

    rows = []
    rows.append(("design: robustarm.design_pole_clustering (Riccati + certificate + H-inf)",
                 *best_of(lambda: ra.design_pole_clustering(spec), 30)))
    rows.append(("design: scipy.linalg.solve_continuous_are (Riccati only)",
                 *best_of(lambda: scipy.linalg.solve_continuous_are(Aa, B, Qt, R), 30)))
    rows.append(("design: control.care (Riccati only)", *best_of(lambda: control.care(Aa, B, Qt, R), 30)))

    law = ra.ComputedTorqueLaw(scenario.nominal, design.K)
    plant, ref = scenario.plant, scenario.reference
    options = scenario.options
    t_out = options.output_times()

    def updfcn(t, x, u, params):
        q, qdot = x[:2], x[2:]
        tau = law.torque(t, q, qdot, *ref.evaluate(t))
        return np.concatenate([qdot, forward_dynamics(plant, q, qdot, tau)])

    sys = control.nlsys(updfcn, None, inputs=0, states=4, outputs=4)
    x0 = np.concatenate([scenario.q0, scenario.qdot0])
    ours = ra.simulate(plant, law, ref, scenario.q0, scenario.qdot0, options)
    for method in ("Radau", "LSODA"):
        opts = scenario.options.__class__(**{**options.__dict__, "method": method})
        rows.append((f"simulate 10 s: robustarm.simulate ({method}, rtol 1e-7)",
                     *best_of(lambda: ra.simulate(plant, law, ref, scenario.q0, scenario.qdot0, opts), 3)))
    errs = {}
    for method in ("Radau", "LSODA"):
        def peer(method=method):
            return control.input_output_response(sys, t_out, 0, x0, solve_ivp_method=method,
                                                 solve_ivp_kwargs={"rtol": 1e-7, "atol": 1e-9})
        res = peer()
        errs[method] = float(np.max(np.abs(res.states[:2].T - ours.q)))
        rows.append((f"simulate 10 s: control.input_output_response ({method}, rtol 1e-7)", *best_of(peer, 3)))

    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Benchmarks",
        "",
        f"Run {now} on {platform.machine()} ({os.cpu_count()} cores), {platform.platform()}; "
        f"Python {platform.python_version()}, robustarm {ra.__version__}, NumPy {np.__version__}, "
        f"SciPy {scipy.__version__}, python-control {control.__version__}.",
        "",
        "| case | best (ms) | median (ms) |",
        "| --- | ---: | ---: |",
        *[f"| {name} | {best * 1e3:.2f} | {median * 1e3:.2f} |" for name, best, median in rows],
        "",
        "Both simulators integrate the same right-hand side; max |q difference| against robustarm's Radau run: "
        + ", ".join(f"{k} {v:.1e} rad" for k, v in errs.items()) + ".",
        "",
    ]
    text = "\n".join(lines)
    (Path(__file__).with_name("results.md")).write_text(text)
    print(text)


if __name__ == "__main__":
    main()

"""The LMI alternative to the Riccati design, run on a scenario.

Maps the strip objectives onto :func:`~robustarm.design.lmi_strip.design_lmi_strip`:
``"min_peak_torque"`` minimises the gain bound (small gains, small torques),
``"min_delta"`` minimises the robust H-infinity bound, and ``"max_decay"``
bisects on ``alpha1`` for the largest decay whose min-gain design keeps the
peak torque under the limit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleSpec, InputError, NoCertifiedDesign
from ..analysis.metrics import TrackingMetrics, tracking_metrics
from ..design.lmi_strip import LmiDesign, LmiStripSpec, design_lmi_strip
from ..scenario import Scenario
from ..pipeline.engine import simulate_gain
from ..simulate.closed_loop import SimulationResult

BISECTION_STEPS = 12


@dataclass(frozen=True)
class LmiRun:
    """An LMI design on the scenario's manoeuvre."""

    objective: str
    design: LmiDesign
    result: SimulationResult
    metrics: TrackingMetrics
    torque_limit: tuple[float, ...] | None

    @property
    def peak_torque(self) -> tuple[float, ...]:
        return self.metrics.peak_torque

    @property
    def value(self) -> float:
        return {"min_peak_torque": max(self.peak_torque), "max_decay": self.design.spec.alpha1,
                "min_delta": self.design.gamma}[self.objective]


def _spec(scenario: Scenario, objective: str, alpha1: float) -> LmiStripSpec:
    s = scenario.spec
    return LmiStripSpec(n_joints=s.n_joints, delta_e=s.delta_e, delta_f=s.delta_f, alpha1=alpha1, alpha2=s.alpha2,
                        gamma=None if objective == "min_delta" else max(s.delta, 1e-12),
                        objective="min_hinf" if objective == "min_delta" else "min_gain")


def _run(scenario: Scenario, design: LmiDesign) -> tuple[SimulationResult, TrackingMetrics]:
    options = dataclasses.replace(scenario.options, torque_limit=None)
    result = simulate_gain(dataclasses.replace(scenario, options=options), design.K)
    return result, tracking_metrics(result, settle_time=scenario.settle_time)


def optimize_lmi(scenario: Scenario, *, objective: str = "min_peak_torque", torque_limit=None) -> LmiRun:
    """The LMI design for ``objective`` on ``scenario`` (see the module docstring).

    Raises
    ------
    InputError
        A missing torque limit for ``"max_decay"``.
    NoCertifiedDesign
        An infeasible requirement (the LMIs have no solution), or a limit no LMI design meets.
    """
    limit = torque_limit if torque_limit is not None else scenario.options.torque_limit
    limit = None if limit is None else np.broadcast_to(np.asarray(limit, dtype=float), (scenario.n_joints,))
    if objective == "max_decay":
        if limit is None:
            raise InputError("torque_limit: the objective 'max_decay' needs a per-joint torque limit")
        return _max_decay(scenario, limit)
    try:
        design = design_lmi_strip(_spec(scenario, objective, scenario.spec.alpha1))
    except InfeasibleSpec as exc:
        raise NoCertifiedDesign(f"no LMI design meets the scenario's requirements: {exc}") from None
    result, metrics = _run(scenario, design)
    return LmiRun(objective, design, result, metrics, None if limit is None else tuple(limit.tolist()))


def _max_decay(scenario: Scenario, limit: np.ndarray) -> LmiRun:
    low, high = scenario.spec.alpha1, scenario.spec.alpha2
    best = None
    for _ in range(BISECTION_STEPS):
        alpha1 = low if best is None else np.sqrt(max(low, 1e-6) * high)
        try:
            design = design_lmi_strip(_spec(scenario, "max_decay", alpha1))
            result, metrics = _run(scenario, design)
            ok = result.ok and np.all(np.asarray(metrics.peak_torque) <= limit)
        except InfeasibleSpec:
            ok = False
        if ok:
            best, low = LmiRun("max_decay", design, result, metrics, tuple(limit.tolist())), alpha1
        elif best is None:
            raise NoCertifiedDesign(f"no LMI design with alpha1 >= {low:g} keeps the peak torque under "
                             f"{limit.tolist()} N m")
        else:
            high = alpha1
    return best


def lmi_summary(run: LmiRun) -> dict:
    """Plain data for ``optimize --method lmi --json``, shaped like ``design --json``."""
    d = run.design
    return {
        "P": np.linalg.inv(d.X),
        "K": d.K,
        "hinf_norm": d.nominal_hinf_norm,
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in d.closed_loop_poles],
        "hinf_norm_bound": d.gamma,
        "gain_bound": d.gain_bound,
        "objective": run.objective,
        "value": run.value,
        "peak_torque": run.peak_torque,
        "max_error_after_settle": run.metrics.max_error_after_settle,
        "parameters": {"alpha1": d.spec.alpha1, "alpha2": d.spec.alpha2, "gamma": d.gamma,
                       "gain_bound": d.gain_bound},
        "solver": {"name": d.solver, "status": d.status},
        "certificate": d.certificate.as_dict() if hasattr(d.certificate, "as_dict")
        else dataclasses.asdict(d.certificate) | {"holds": d.certificate.holds},
    }

"""Scenario in, design and simulation out: what the CLI commands run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis.metrics import TrackingMetrics, tracking_metrics
from .control.computed_torque import ComputedTorqueLaw
from .design.pole_clustering import PoleClusteringDesign, design_pole_clustering
from .scenario import Scenario
from .simulate.closed_loop import SimulationResult, simulate


@dataclass(frozen=True)
class ScenarioRun:
    """A scenario's design, its closed-loop run and the run's metrics."""

    scenario: Scenario
    design: PoleClusteringDesign
    result: SimulationResult
    metrics: TrackingMetrics


def design_scenario(scenario):
    """The scenario's controller design: the robust pole-clustering design of an arm,
    or a single joint's PID / state feedback (:func:`robustarm.joint_jobs.design_joint`)."""
    if not isinstance(scenario, Scenario):
        from .joint_jobs import design_joint  # single joints import the PID stack: only when needed

        return design_joint(scenario)
    return design_pole_clustering(scenario.spec)


def run_scenario(scenario, design=None):
    """Design (unless given) and simulate the scenario: a :class:`ScenarioRun` for an arm,
    a :class:`~robustarm.joint_jobs.JointRun` for a single joint."""
    if not isinstance(scenario, Scenario):
        from .joint_jobs import run_joint

        return run_joint(scenario, design)
    design = design_scenario(scenario) if design is None else design
    effects = scenario.effects
    if effects.engine != "reference":
        from .simulate.batched import simulate_one  # the compiled engine only when the scenario asks for it

        result = simulate_one(scenario, method=effects.engine, dt=effects.dt, rtol=scenario.options.rtol,
                              atol=scenario.options.atol, K=design.K, payload=effects.payload,
                              viscous=np.asarray(effects.viscous, dtype=float),
                              coulomb=np.asarray(effects.coulomb, dtype=float), noise_q=effects.noise_q,
                              noise_qdot=effects.noise_qdot, control_period=effects.control_period,
                              seed=effects.noise_seed)
        return ScenarioRun(scenario, design, result, tracking_metrics(result, settle_time=scenario.settle_time))
    law = ComputedTorqueLaw(scenario.nominal, design.K)
    result = simulate(scenario.plant, law, scenario.reference, scenario.q0, scenario.qdot0, scenario.options)
    return ScenarioRun(scenario, design, result, tracking_metrics(result, settle_time=scenario.settle_time))


def design_summary(design: PoleClusteringDesign) -> dict:
    """The design as plain data: gains, poles as [re, im] pairs, certificate."""
    return {
        "P": design.P,
        "K": design.K,
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in design.closed_loop_poles],
        "alpha2_prime": design.alpha2_prime,
        "hinf_norm": design.hinf_norm,
        "epsilon1": design.epsilon1,
        "epsilon2": design.epsilon2,
        "r": design.r,
        "chosen_by_rule": list(design.chosen),
        "spec": {k: getattr(design.spec, k) for k in
                 ("n_joints", "delta_f", "delta_e", "delta", "alpha1", "alpha2")} | {"Q": design.spec.Q_matrix},
        "certificate": design.certificate.as_dict(),
    }


def trajectory_columns(result: SimulationResult) -> tuple[list[str], list[np.ndarray]]:
    """Header and columns of ``trajectory.csv``: t, q1..qn, qdot1..qdotn, qref1..qrefn, tau1..taun."""
    n = result.q.shape[1]
    header = ["t"] + [f"{name}{i + 1}" for name in ("q", "qdot", "qref", "tau") for i in range(n)]
    columns = [result.t, *result.q.T, *result.qdot.T, *result.q_ref.T, *result.tau.T]
    return header, columns

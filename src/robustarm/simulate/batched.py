"""Compiled, batched closed-loop simulation: many perturbed plants under one law.

The closed loop of :mod:`robustarm.simulate.closed_loop` (true arm, computed
torque + error feedback on the nominal model, reference, torque saturation)
run by the compiled engine (:mod:`robustarm.simulate.compiled`) over a batch of
plant members in parallel, with extras the reference path lacks: payload at
the last tip (planar arms), viscous and Coulomb friction in the true plant, a
sampled controller with zero-order hold, and seeded measurement noise.

This module keeps the scenario-facing helpers (:func:`batch_from_scenario`,
:func:`simulate_one`) and re-exports the engine's public names.

The adaptive SciPy path stays the accuracy reference; the tests compare.

Example
-------
>>> import robustarm as ra
>>> from robustarm.simulate.batched import batch_from_scenario, simulate_batch
>>> scenario = ra.load_scenario("scenarios/seed_two_link.toml")   # doctest: +SKIP
>>> result = simulate_batch(batch_from_scenario(scenario), method="rk4", dt=2.5e-4)  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..models.manipulator import ScaledArm
from .closed_loop import SimulationOptions, SimulationResult
from .compiled.batch import (  # noqa: F401  (re-exported: the public names of the engine)
    METHODS,
    STATUS_DIVERGED,
    STATUS_MAX_STEPS,
    STATUS_NAMES,
    STATUS_OK,
    STATUS_STEP_FAILURE,
    STATUS_STEP_UNDERFLOW,
    STEP_CONTROLS,
    BatchResult,
    BatchSpec,
    PlantBatch,
    simulate_batch,
    status_names,
)

SATURATION_RTOL = 1e-12
"""A command counts as saturated at ``|tau*| >= limit (1 - SATURATION_RTOL)`` (as robustarm.analysis.metrics)."""


def batch_from_scenario(scenario, *, K=None, **overrides) -> BatchSpec:
    """A batch from a robustarm arm ``Scenario`` (one member unless ``overrides`` give per-member arrays).

    ``K`` defaults to ``robustarm.design_scenario(scenario).K``; the plant's
    errors come from ``scenario.plant`` (a ScaledArm of the nominal model, or the
    nominal model itself); ``overrides`` replace any :class:`BatchSpec` field.
    """
    from ..jobs import design_scenario

    nominal = scenario.nominal
    plant = scenario.plant
    if isinstance(plant, ScaledArm):
        base, errors = plant.base, (plant.mass_error, plant.coriolis_error, plant.gravity_error)
    else:
        base, errors = plant, (0.0, 0.0, 0.0)
    if base != nominal:
        raise ValueError("scenario: the batched engine needs the true plant to be a ScaledArm of the nominal model "
                         f"(got base {base!r}, nominal {nominal!r})")
    if K is None:
        K = design_scenario(scenario).K
    opts = scenario.options
    fields = dict(nominal=nominal, K=K, reference=scenario.reference, t_final=opts.t_final,
                  q0=np.asarray(scenario.q0, float), qdot0=np.asarray(scenario.qdot0, float),
                  mass_error=errors[0], coriolis_error=errors[1], gravity_error=errors[2], output_dt=opts.output_dt,
                  torque_limit=None if opts.torque_limit is None else np.asarray(opts.torque_limit),
                  settle_time=None if "t_final" in overrides else getattr(scenario, "settle_time", None),
                  divergence_bound=opts.divergence_bound)
    unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(BatchSpec) if f.init})
    if unknown:
        raise ValueError(f"overrides: unknown BatchSpec fields {unknown}")
    fields.update(overrides)
    return BatchSpec(**fields)


def simulate_one(source, member: int = 0, *, method: str = "rk4", dt: float = 1e-3, rtol: float = 1e-8,
                 atol: float = 1e-10, step_control: str = "pi", **overrides) -> SimulationResult:
    """One member as a :class:`~robustarm.simulate.closed_loop.SimulationResult`.

    ``source`` is a :class:`BatchSpec` (``member`` picks the member; ``overrides``
    replace fields) or an arm ``Scenario`` (through :func:`batch_from_scenario`
    with ``overrides``). Arrays are cut at the last valid sample; ``status`` is
    the member's :class:`~robustarm.errors.Status` (:data:`STATUS_NAMES`).
    """
    if isinstance(source, BatchSpec):
        batch = source.member(member)
        if overrides:
            batch = dataclasses.replace(batch, **overrides)
    else:
        batch = batch_from_scenario(source, **overrides)
    res = simulate_batch(batch, method=method, dt=dt, rtol=rtol, atol=atol, step_control=step_control)
    k = int(res.n_valid[0])
    status = status_names(res)[0]
    after = f"after t = {res.t_stop[0]:.6g} s"
    message = {STATUS_OK: "reached t_final",
               STATUS_DIVERGED: f"state left |x| <= {batch.divergence_bound:g} {after}",
               STATUS_MAX_STEPS: f"step budget exhausted {after}",
               STATUS_STEP_UNDERFLOW: f"step size underflow {after}"}[int(res.status[0])]
    t = res.t[:k]
    _, qdot_ref, _ = batch.reference.evaluate(t)
    qdot_ref = np.asarray(qdot_ref).reshape(k, batch.n_joints)
    command = res.tau_command[0, :k]
    if batch.torque_limit is None or k == 0:
        saturated = np.zeros(batch.n_joints)
    else:
        saturated = np.mean(np.abs(command) >= batch.torque_limit * (1 - SATURATION_RTOL), axis=0)
    options = SimulationOptions(t_final=batch.t_final, output_dt=batch.output_dt,
                                torque_limit=None if batch.torque_limit is None else tuple(batch.torque_limit),
                                divergence_bound=batch.divergence_bound,
                                method="RK45")   # the nearest SciPy name: options only describe the run
    return SimulationResult(t=t, q=res.q[0, :k], qdot=res.qdot[0, :k], q_ref=res.q_ref[0, :k], qdot_ref=qdot_ref,
                            tau=res.tau[0, :k], status=status, message=message,
                            rhs_evaluations=int(res.rhs_evaluations[0]), saturated=saturated, options=options,
                            tau_command=command)


__all__ = ["METHODS", "STATUS_DIVERGED", "STATUS_MAX_STEPS", "STATUS_NAMES", "STATUS_OK", "STATUS_STEP_FAILURE",
           "STATUS_STEP_UNDERFLOW", "STEP_CONTROLS", "BatchResult", "BatchSpec", "PlantBatch", "batch_from_scenario",
           "simulate_batch", "simulate_one", "status_names"]

"""Beyond the dissertation, computed: its guarantee verified, and the strip chosen optimally (ch. 5's future work)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...analysis import verification
from ...analysis.margin import GuaranteedMargin
from ...analysis.uncertainty import TubeUse, UncertaintyBounds, uncertainty_bounds
from ...analysis.verification import PlantBoundUse, VerificationResult
from ...design.pole_clustering import design_pole_clustering
from ...pipeline.arm import ScenarioRun, design_summary, run_scenario
from ...scenario import Scenario
from ...scenario.arm import derived_deltas
from ..lmi import LmiRun, lmi_summary, optimize_lmi
from ..strip import OptimizedDesign, optimize_strip
from ..verify import check_run, verify_scenario
from .scenarios import packaged_scenario, seed_scenario, uncertainty_scenario

SAMPLES, SEED = 400, 2016
DELTA_W = 10.0  # the dissertation's delta_N = 10 (sec. 4.2), read as the bound on ||w||
TORQUE_LIMIT = 20000.0  # N m per joint, for the max-decay design
SWEEP_ALPHA1 = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
OPTIMIZE_EVALUATIONS = 150
CHAIN_UNCERTAINTY_SCENARIO = "ur5_circle_uncertainty.toml"
"""A 6-joint arm designed from physical ranges: the UR5 circle with its link masses, payload and friction."""


@dataclass(frozen=True)
class RobustnessResults:
    """Everything the verification and optimisation sections show.

    Attributes
    ----------
    scenario : Scenario
        The dissertation's scenario.
    seed : ScenarioRun
        Its design and run.
    check : VerificationResult
        The seed design verified over :data:`SAMPLES` sampled and adversarial perturbations.
    use : PlantBoundUse
        How much of the assumed bounds the simulated plant uses.
    margin : GuaranteedMargin
        How far beyond its bounds the seed design's guarantee provably holds, and where it breaks.
    bounds : UncertaintyBounds
        delta_f, delta_e, delta_w derived from the physical ranges of ``seed_two_link_uncertainty.toml``
        (mass 0 to +40 %, Coriolis and gravity +-20 %, over its state tube).
    from_bounds : ScenarioRun
        That scenario's design for the derived bounds (``bounds = "from_uncertainty"``) and its run.
    from_bounds_summary : dict
        Its design's summary for ``results.json``.
    first_order, from_first_order, first_order_summary : UncertaintyBounds, ScenarioRun, dict
        The same box's bounds by the first-order enclosure alone (the bounds earlier versions derived, with the
        same budget), the design for them run on the same plant (the tighter bounds' design beside it), and its
        design's summary.
    enclosure_uses : tuple of PlantBoundUse
        How much of its own bounds each of the two designs' plant uses along its run: the first-order's, then
        ``from_bounds``'s.
    chain, chain_summary : ScenarioRun, dict
        :data:`CHAIN_UNCERTAINTY_SCENARIO` (a UR5 with every range of ``[uncertainty]``), designed for the bounds
        derived from it, its run and its design's summary; ``chain.scenario.bounds`` holds the bounds.
    chain_use, chain_tube : PlantBoundUse, TubeUse
        Its plant's use of the derived delta_e, delta_f, delta_w along the run, and whether the run stayed in the
        tube the bounds assume.
    gentle, fast : OptimizedDesign
        The Riccati strip optimised for least peak torque, and for most decay under :data:`TORQUE_LIMIT`.
    lmi : LmiRun
        The LMI (Chilali-Gahinet) design of least gain.
    checks : dict of str to VerificationResult
        Verification of ``gentle``, ``fast`` and ``lmi``.
    points : tuple of (float, float, float)
        The Pareto sweep: (peak torque, max error after settling, alpha1) of each certified design.
    gentle_summary, fast_summary, lmi_summary : dict
        The designs' summaries for ``results.json``.
    """

    scenario: Scenario
    seed: ScenarioRun
    check: VerificationResult
    use: PlantBoundUse
    margin: GuaranteedMargin
    bounds: UncertaintyBounds
    from_bounds: ScenarioRun
    from_bounds_summary: dict
    first_order: UncertaintyBounds
    from_first_order: ScenarioRun
    first_order_summary: dict
    enclosure_uses: tuple[PlantBoundUse, PlantBoundUse]
    chain: ScenarioRun
    chain_summary: dict
    chain_use: PlantBoundUse
    chain_tube: TubeUse
    gentle: OptimizedDesign
    fast: OptimizedDesign
    lmi: LmiRun
    checks: dict[str, VerificationResult]
    points: tuple[tuple[float, float, float], ...]
    gentle_summary: dict
    fast_summary: dict
    lmi_summary: dict


def _pareto_points(scenario: Scenario) -> tuple[tuple[float, float, float], ...]:
    """(peak torque, max error after settling, alpha1) of the rule-chosen design for each alpha1 that exists."""
    points = []
    for alpha1 in SWEEP_ALPHA1:
        spec = dataclasses.replace(scenario.spec, alpha1=alpha1, epsilon1=None, epsilon2=None, r=None)
        try:
            run = run_scenario(scenario, design_pole_clustering(spec))
        except ValueError:  # no certified design for this decay: a gap in the front, not an error
            continue
        points.append((max(run.metrics.peak_torque), max(run.metrics.max_error_after_settle), alpha1))
    return tuple(points)


def _first_order(physical: Scenario) -> tuple[UncertaintyBounds, ScenarioRun]:
    """``physical``'s box bounded by the first-order enclosure alone (its budget, its tube), and the design for
    those bounds (x the scenario's ``bounds_margin``) run on its plant."""
    u = physical.uncertainty
    bounds = uncertainty_bounds(u.family, physical.reference, physical.options.t_final, tube_q=u.tube_q,
                                tube_qdot=u.tube_qdot, max_cells=u.max_cells, time_limit=u.time_limit,
                                enclosure="first_order")
    spec = dataclasses.replace(physical.spec, **derived_deltas(bounds, physical.bounds_margin))
    return bounds, run_scenario(physical, design_pole_clustering(spec))


def robustness(*, progress=print) -> RobustnessResults:
    """Verify the dissertation's design, optimise the strip and the LMI design, and sweep the decay.

    Parameters
    ----------
    progress : callable
        Receives one line per stage.

    Returns
    -------
    RobustnessResults
    """
    scenario = seed_scenario()
    progress("robustness: verifying the dissertation's design")
    verified = verify_scenario(scenario, samples=SAMPLES, seed=SEED, delta_w=DELTA_W, progress=progress)
    seed, check, use = verified.run, verified.check, verified.bound_use
    progress("robustness: perturbation bounds from the physical ranges")
    physical = uncertainty_scenario()   # its bounds are derived as it is read (bounds = "from_uncertainty")
    from_bounds = run_scenario(physical)
    first_order, from_first_order = _first_order(physical)
    progress("robustness: a UR5's bounds from its physical ranges")
    chain = run_scenario(packaged_scenario(CHAIN_UNCERTAINTY_SCENARIO))
    chain_use, chain_tube = check_run(chain.scenario, chain)   # against the derived delta_w, and the tube

    progress("robustness: optimising the strip (Riccati) and the LMI design")
    gentle = optimize_strip(scenario, objective="min_peak_torque", max_evaluations=OPTIMIZE_EVALUATIONS)
    fast = optimize_strip(scenario, objective="max_decay", torque_limit=TORQUE_LIMIT,
                          max_evaluations=OPTIMIZE_EVALUATIONS)
    lmi = optimize_lmi(scenario, objective="min_peak_torque")
    checks = {
        "gentle": verification.verify_design(gentle.design, samples=SAMPLES, seed=SEED),
        "fast": verification.verify_design(fast.design, samples=SAMPLES, seed=SEED),
        # Checked against the scenario's delta, or the LMI's own certified bound when that is larger.
        "lmi": verification.verify_gain(lmi.design.K, dataclasses.replace(
            scenario.spec, delta=max(scenario.spec.delta, lmi.design.gamma if np.isfinite(lmi.design.gamma) else 0.0)),
            samples=SAMPLES, seed=SEED),
    }

    progress("robustness: Pareto sweep")
    points = _pareto_points(scenario)
    return RobustnessResults(scenario=scenario, seed=seed, check=check, use=use, margin=verified.margin,
                             bounds=physical.bounds, from_bounds=from_bounds,
                             from_bounds_summary=design_summary(from_bounds.design),
                             first_order=first_order, from_first_order=from_first_order,
                             first_order_summary=design_summary(from_first_order.design),
                             enclosure_uses=tuple(verification.plant_bound_use(
                                 physical.plant, physical.nominal, run.result, physical.reference, run.design.spec)
                                 for run in (from_first_order, from_bounds)),
                             chain=chain, chain_summary=design_summary(chain.design), chain_use=chain_use,
                             chain_tube=chain_tube,
                             gentle=gentle, fast=fast, lmi=lmi,
                             checks=checks, points=points,
                             gentle_summary=design_summary(gentle.design) | gentle.as_dict(),
                             fast_summary=design_summary(fast.design) | fast.as_dict(), lmi_summary=lmi_summary(lmi))

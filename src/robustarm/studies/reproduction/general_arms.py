"""Beyond the dissertation, computed: the alternatives of its chapter 1 compared, and general serial arms.

Chapter 1 weighs PD/PID, computed torque and adaptive control against robust
control; :func:`alternatives` runs them, each tuned by one stated rule, on the
dissertation's own arm and perturbation. :func:`general_arms` applies the
chapter-4 design unchanged to a Puma 560 built from its DH table and a UR5
loaded from its URDF, both through Pinocchio, and checks the Pinocchio path
against the foundation's planar model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...pipeline.arm import ScenarioRun, run_scenario
from ...scenario import Scenario
from ..compare import ControllerComparison, compare_controllers
from .scenarios import packaged_scenario

COMPARE_SCENARIO = "seed_two_link_compare.toml"
ARM_SCENARIOS = (("Puma 560 from its standard DH table", "puma560_dh.toml"),
                 ("UR5 from its URDF, drawing a circle with the tool held level", "ur5_circle.toml"),
                 ("Planar 2-link arm through Cartesian via-points", "planar_two_link_via_points.toml"))
AGREEMENT_STATES, AGREEMENT_SEED = 200, 2016


@dataclass(frozen=True)
class AlternativesResults:
    """Chapter 1's controllers against the robust law on the 2-link arm.

    Attributes
    ----------
    scenario : Scenario
        ``seed_two_link_compare.toml``.
    comparison : ControllerComparison
        Every controller on the scenario's plant and its sweep.
    """

    scenario: Scenario
    comparison: ControllerComparison


@dataclass(frozen=True)
class ArmRun:
    """One general arm: its title, file, scenario and run."""

    title: str
    name: str
    scenario: Scenario
    run: ScenarioRun


@dataclass(frozen=True)
class GeneralArmsResults:
    """The robust design on a Puma 560, a UR5 and Cartesian paths, and the Pinocchio path checked.

    Attributes
    ----------
    agreement : dict of str to float
        Largest relative difference between the planar model and the same arm through Pinocchio, per quantity.
    arms : tuple of ArmRun
        Each arm of :data:`ARM_SCENARIOS`, in order.
    """

    agreement: dict[str, float]
    arms: tuple[ArmRun, ...]


def alternatives(*, progress=print) -> AlternativesResults:
    """Run chapter 1's controllers against the robust law on the 2-link arm and its perturbation sweep."""
    progress("alternatives: six controllers on the 2-link arm and the perturbation sweep")
    scenario = packaged_scenario(COMPARE_SCENARIO)
    return AlternativesResults(scenario=scenario, comparison=compare_controllers(scenario))


def pinocchio_agreement() -> dict[str, float]:
    """Largest relative differences between the planar model and the same arm through Pinocchio."""
    from ...kinematics import DhChain, DhLink
    from ...models.pinocchio_arm import PinocchioArm  # Pinocchio is heavy: only when the chapter runs
    from ...models.planar import PlanarArm

    masses, lengths = (2.0, 10.0, 3.0), (1.0, 0.8, 0.5)
    planar = PlanarArm(masses=masses, lengths=lengths)
    chain = DhChain(tuple(DhLink(a=l, mass=m) for m, l in zip(masses, lengths)))
    pin_arm = PinocchioArm.from_dh(chain, gravity=(0.0, -planar.gravity_acceleration, 0.0))
    rng = np.random.default_rng(AGREEMENT_SEED)
    worst = {"M": 0.0, "C qdot": 0.0, "g": 0.0, "end-effector position": 0.0}
    for _ in range(AGREEMENT_STATES):
        q, qdot = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-2, 2, 3)
        pairs = {"M": (pin_arm.mass_matrix(q), planar.mass_matrix(q)),
                 "C qdot": (pin_arm.coriolis(q, qdot) @ qdot, planar.coriolis(q, qdot) @ qdot),
                 "g": (pin_arm.gravity(q), planar.gravity(q)),
                 "end-effector position": (pin_arm.link_frames(q)[-1][:2, 3], planar.tip_positions(q)[-1])}
        for key, (a, b) in pairs.items():
            worst[key] = max(worst[key], float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))))
    return worst


def general_arms(*, progress=print) -> GeneralArmsResults:
    """Check Pinocchio against the planar model, then design and run each arm of :data:`ARM_SCENARIOS`."""
    progress("general arms: Pinocchio against the planar model")
    agreement = pinocchio_agreement()
    arms = []
    for title, name in ARM_SCENARIOS:
        progress(f"general arms: {name}")
        scenario = packaged_scenario(name)
        arms.append(ArmRun(title=title, name=name, scenario=scenario, run=run_scenario(scenario)))
    return GeneralArmsResults(agreement=agreement, arms=tuple(arms))

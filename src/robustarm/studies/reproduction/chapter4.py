"""Chapter 4 computed: the robust pole-clustering design on the 2-link arm, its certificate and two variants."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ...design.pole_clustering import R_MIN
from ...models.manipulator import ScaledArm
from ...models.planar import PlanarArm
from ...pipeline.arm import ScenarioRun, design_summary, run_scenario
from ...scenario import Scenario
from .comparison import Comparison
from .scenarios import seed_scenario


@dataclass(frozen=True)
class Chapter4Results:
    """Everything the chapter-4 section shows.

    Attributes
    ----------
    scenario : Scenario
        The dissertation's scenario (``seed_two_link.toml``).
    seed, physical, gentle : ScenarioRun
        The dissertation's design on its plant; the same gains on the physically derived arm; the design whose
        epsilon1, epsilon2 and r are chosen by the rule.
    comparisons : tuple of Comparison
        The printed P, K, poles, alpha2', r and bound against the computed ones.
    seed_summary, gentle_summary : dict
        :func:`robustarm.pipeline.arm.design_summary` of the seed and the gentlest design.
    """

    scenario: Scenario
    seed: ScenarioRun
    physical: ScenarioRun
    gentle: ScenarioRun
    comparisons: tuple[Comparison, ...]
    seed_summary: dict
    gentle_summary: dict


def chapter4_comparisons(run: ScenarioRun) -> list[Comparison]:
    """The chapter's printed numbers against those of ``run``'s design."""
    d = run.design
    P, K = d.P, d.K
    slow, fast = d.closed_loop_poles.real.max(), d.closed_loop_poles.real.min()
    implied_r = 950.1823 / P[2, 0]
    return [
        Comparison("P11 = P22 (block of I2)", "(4.16), sec. 4.2", "12693", P[0, 0]),
        Comparison("P13 = P24 (off-diagonal block)", "(4.16), sec. 4.2", "1584", P[0, 2]),
        Comparison("P33 = P44", "(4.16), sec. 4.2", "1643", P[2, 2]),
        Comparison("K11 = K22 (position gain)", "(4.18), sec. 4.2", "950.1823", K[0, 0],
                   "follows with r = 0.6, not the printed r = 0.2"),
        Comparison("K13 = K24 (velocity gain)", "(4.18), sec. 4.2", "985.7863", K[0, 2],
                   "follows with r = 0.6, not the printed r = 0.2"),
        Comparison("slow pole of A - BK (double)", "sec. 4.2", "-0.9648", slow),
        Comparison("fast pole of A - BK (double)", "sec. 4.2", "-984.8215", fast),
        Comparison("alpha2'", "formula after (4.19), sec. 4.2", "1873", d.alpha2_prime),
        Comparison("r", "sec. 4.2", "0.2", implied_r,
                   f"computed: the r for which r B'P gives the printed K; 0.2 also violates r >= {R_MIN} in (4.19)"),
        Comparison("epsilon1 upper bound (1 - delta_f)/delta_e", "(4.15)", "0.0125", d.certificate.epsilon1_bound,
                   "printed epsilon1 = 0.012 is admissible"),
    ]


def physical_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` on the physically derived arm (m = (2, 10) kg, l = (1, 1) m), with the same perturbation."""
    physical = PlanarArm(masses=(2.0, 10.0), lengths=(1.0, 1.0))
    perturbation = scenario.plant
    return dataclasses.replace(
        scenario, nominal=physical,
        plant=ScaledArm(physical, perturbation.mass_error, perturbation.coriolis_error, perturbation.gravity_error))


def chapter4(*, progress=print) -> Chapter4Results:
    """Design, certify and simulate the seed scenario, the physical arm and the gentlest certified design.

    Parameters
    ----------
    progress : callable
        Receives one line per stage.

    Returns
    -------
    Chapter4Results
    """
    scenario = seed_scenario()
    progress("chapter 4: design and simulation of the seed scenario")
    seed = run_scenario(scenario)

    progress("chapter 4: the physically derived arm and the gentlest certified design")
    physical = run_scenario(physical_scenario(scenario), seed.design)
    gentle_spec = dataclasses.replace(scenario.spec, epsilon1=None, epsilon2=None, r=None)
    gentle = run_scenario(dataclasses.replace(scenario, spec=gentle_spec))
    return Chapter4Results(scenario=scenario, seed=seed, physical=physical, gentle=gentle,
                           comparisons=tuple(chapter4_comparisons(seed)), seed_summary=design_summary(seed.design),
                           gentle_summary=design_summary(gentle.design))

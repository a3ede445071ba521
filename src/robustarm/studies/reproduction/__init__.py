"""The dissertation reproduced, computed: one study per report chapter.

Each module computes everything its chapter shows and returns a frozen
dataclass; :mod:`robustarm.report` renders those results and computes nothing.
:func:`reproduce_all` runs every chapter in report order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .campaign import CampaignResults, campaign
from .chapter2 import Chapter2Results, chapter2
from .chapter3 import Chapter3Results, chapter3
from .chapter4 import Chapter4Results, chapter4
from .comparison import Comparison
from .motors import MotorsResults, motors
from .general_arms import AlternativesResults, GeneralArmsResults, alternatives, general_arms
from .robustness import RobustnessResults, robustness
from .scenarios import packaged_scenario, seed_scenario
from ...scenario.task import kept_paths

__all__ = ["AlternativesResults", "CampaignResults", "Chapter2Results", "Chapter3Results", "Chapter4Results",
           "Comparison", "GeneralArmsResults", "MotorsResults", "ReproductionResults", "RobustnessResults", "STUDIES",
           "packaged_scenario", "reproduce_all", "seed_scenario"]

STUDIES = (("chapter2", chapter2), ("chapter3", chapter3), ("chapter4", chapter4), ("chapter5", robustness),
           ("campaign", campaign), ("motors", motors), ("alternatives", alternatives), ("general_arms", general_arms))
"""Each chapter's ``results.json`` key and its study, in report order."""


@dataclass(frozen=True)
class ReproductionResults:
    """Every chapter's results, one field per key of :data:`STUDIES`."""

    chapter2: Chapter2Results
    chapter3: Chapter3Results
    chapter4: Chapter4Results
    chapter5: RobustnessResults
    campaign: CampaignResults
    motors: MotorsResults
    alternatives: AlternativesResults
    general_arms: GeneralArmsResults


def reproduce_all(progress: Callable[[str], None] = print) -> ReproductionResults:
    """Compute every chapter of the reproduction.

    Parameters
    ----------
    progress : callable
        Receives one line per stage.

    Returns
    -------
    ReproductionResults

    Notes
    -----
    A Cartesian path's inverse kinematics is solved once and kept for the other chapters that read the same
    arm, path and start (:func:`robustarm.scenario.task.kept_paths`): the UR5 circle of the bounds' chapter is
    the one of the general arms.
    """
    with kept_paths({}):
        return ReproductionResults(**{key: study(progress=progress) for key, study in STUDIES})

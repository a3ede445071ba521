"""Beyond the dissertation, presented: the alternatives of its chapter 1 compared, and general serial arms.

The numbers come from :mod:`robustarm.studies.reproduction.general_arms`.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..studies.reproduction.general_arms import (AGREEMENT_SEED, AGREEMENT_STATES, COMPARE_SCENARIO,
                                                  AlternativesResults, GeneralArmsResults)
from . import html
from .controllers_section import controllers_section
from .pictures import picture_figures

ANIMATED = "ur5_circle.toml"
ANIMATION_FRAMES = 100


def alternatives(results: AlternativesResults) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry: chapter 1's controllers against the robust law.

    Parameters
    ----------
    results : AlternativesResults
        The computed comparison.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    scenario, comparison = results.scenario, results.comparison
    robust = comparison.outcome("robust").figures
    best = min((o for o in comparison.outcomes if o.figures is not None),
               key=lambda o: o.figures.max_error_after_settle)
    intro = (
        "Chapter 1 of the dissertation weighs independent-joint PD/PID, model-based computed torque and adaptive "
        "control (Slotine–Li) against robust control without running them. Here each runs on the chapter-4 arm "
        "(printed M0, V0, N0) with 40 % mass and 20 % Coriolis/gravity error, from the reference's own initial "
        f"state (scenarios/{COMPARE_SCENARIO}).",
        f"The robust law keeps max |e| after settling at {robust.max_error_after_settle:.2e} rad with a peak torque "
        f"of {robust.peak_torque:.4g} N m; the smallest error after settling is {best.name.replace('_', ' ')}'s "
        f"({best.figures.max_error_after_settle:.2e} rad). The robust design's promise is a certificate — poles in "
        "the strip and ||T_xw||∞ ≤ δ for every admissible perturbation — not the smallest error on one plant: "
        "controllers with integral action or a switching term can track this reference more tightly. The adaptive "
        "law's regressor is the physical planar arm's, so on the printed V0 (ERRATA.md) it cannot cancel the model "
        "error exactly.",
    )
    section, figs = controllers_section(comparison, title="Beyond the dissertation: chapter 1's alternatives, run",
                                        intro=intro, prefix="fig_alternatives")
    return [section], figs, comparison.as_dict() | {"scenario": scenario.data}


def _animation(scenario, result) -> html.Figure:
    from . import arm_drawing

    model = scenario.nominal
    with tempfile.TemporaryDirectory() as tmp:
        path = arm_drawing.animate_arm(model, result.t, result.q, Path(tmp) / "motion.gif",
                                       reference_path=arm_drawing.tip_path(model, result.q_ref),
                                       max_frames=ANIMATION_FRAMES, dpi=70)
        data = path.read_bytes()
    return html.Figure(data, "The UR5's simulated motion (perturbed plant) with the reference path dashed.",
                       "fig_ur5_motion.gif", mime="image/gif")


def general_arms(results: GeneralArmsResults) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry: the robust design on a Puma 560, a UR5 and Cartesian paths.

    Parameters
    ----------
    results : GeneralArmsResults
        The computed arms.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    agreement = results.agreement
    rows, figs, out = [], [], {"pinocchio_against_planar": agreement, "arms": {}}
    for arm in results.arms:
        title, name, scenario, run = arm.title, arm.name, arm.scenario, arm.run
        m, cert = run.metrics, run.design.certificate
        rows.append((title, str(scenario.n_joints), type(scenario.nominal).__name__, run.result.status,
                     f"{max(m.max_error_after_settle):.2e}", f"{max(m.peak_torque):.4g}", str(cert.holds)))
        stem = name.removesuffix(".toml")
        arm_figs = picture_figures(scenario, run.result, prefix=f"fig_{stem}")
        figs += [html.Figure(f.png, f"{title}: {f.caption}", f.filename) for f in arm_figs]
        if name == ANIMATED:
            figs.append(_animation(scenario, run.result))
        out["arms"][stem] = {"metrics": m.as_dict(), "certificate_holds": cert.holds, "scenario": scenario.data}
    agreement_rows = tuple((key, f"{value:.1e}") for key, value in agreement.items())
    section = html.Section(
        "Beyond the dissertation: general serial arms",
        ("The chapter-4 design is written for n joints; here it runs unchanged on arms built from a DH table and "
         "from a URDF through Pinocchio (CRBA for M, its Coriolis matrix, generalized gravity, ABA for forward "
         "dynamics), with Cartesian references turned into joint references by the inverse kinematics. Each true "
         "plant has 40 % mass and 20 % Coriolis/gravity error.",
         f"The Pinocchio path agrees with the foundation's planar point-mass model (a 3-link arm built both ways, "
         f"{AGREEMENT_STATES} random states, seed {AGREEMENT_SEED}) to the relative differences below: round-off."),
        (html.Table(("quantity", "largest relative difference"), agreement_rows, tuple("ok" for _ in agreement_rows)),
         html.Table(("arm", "joints", "model", "status", "max |e| after settle (rad)", "peak |τ| (N m)",
                     "certificate holds"), tuple(rows)),
         *figs),
    )
    return [section], figs, out

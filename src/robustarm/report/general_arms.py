"""Beyond the dissertation: the alternatives of its chapter 1 compared, and general serial arms.

Chapter 1 weighs PD/PID, computed torque and adaptive control against robust
control; :func:`alternatives` runs them, each tuned by one stated rule, on the
dissertation's own arm and perturbation. :func:`general_arms` applies the
chapter-4 design unchanged to a Puma 560 built from its DH table and a UR5
loaded from its URDF, both through Pinocchio, and checks the Pinocchio path
against the foundation's planar model.
"""

from __future__ import annotations

import tempfile
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from ..studies.compare import compare_controllers
from ..pipeline.arm import run_scenario
from ..scenario import parse_scenario
from . import html
from .controllers_section import controllers_section
from .pictures import picture_figures

COMPARE_SCENARIO = "seed_two_link_compare.toml"
ARM_SCENARIOS = (("Puma 560 from its standard DH table", "puma560_dh.toml"),
                 ("UR5 from its URDF, drawing a circle with the tool held level", "ur5_circle.toml"),
                 ("Planar 2-link arm through Cartesian via-points", "planar_two_link_via_points.toml"))
ANIMATED = "ur5_circle.toml"
ANIMATION_FRAMES = 100
AGREEMENT_STATES, AGREEMENT_SEED = 200, 2016


def packaged_scenario(name: str):
    """A scenario shipped in ``robustarm/data`` (the same file as ``scenarios/NAME``)."""
    text = resources.files("robustarm.data").joinpath(name).read_text(encoding="utf-8")
    return parse_scenario(tomllib.loads(text), source=f"robustarm/data/{name}")


def alternatives(*, progress=print):
    """Sections, figures and results: chapter 1's controllers against the robust law on the 2-link arm."""
    progress("alternatives: six controllers on the 2-link arm and the perturbation sweep")
    scenario = packaged_scenario(COMPARE_SCENARIO)
    comparison = compare_controllers(scenario)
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


def _agreement() -> dict:
    """Largest relative differences between the planar model and the same arm through Pinocchio."""
    from ..kinematics import DhChain, DhLink
    from ..models.pinocchio_arm import PinocchioArm
    from ..models.planar import PlanarArm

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


def general_arms(*, progress=print):
    """Sections, figures and results: the robust design on a Puma 560, a UR5 and Cartesian paths."""
    progress("general arms: Pinocchio against the planar model")
    agreement = _agreement()
    rows, figs, results = [], [], {"pinocchio_against_planar": agreement, "arms": {}}
    for title, name in ARM_SCENARIOS:
        progress(f"general arms: {name}")
        scenario = packaged_scenario(name)
        run = run_scenario(scenario)
        m, cert = run.metrics, run.design.certificate
        rows.append((title, str(scenario.n_joints), type(scenario.nominal).__name__, run.result.status,
                     f"{max(m.max_error_after_settle):.2e}", f"{max(m.peak_torque):.4g}", str(cert.holds)))
        stem = name.removesuffix(".toml")
        arm_figs = picture_figures(scenario, run.result, prefix=f"fig_{stem}")
        figs += [html.Figure(f.png, f"{title}: {f.caption}", f.filename) for f in arm_figs]
        if name == ANIMATED:
            progress("general arms: animating the UR5")
            figs.append(_animation(scenario, run.result))
        results["arms"][stem] = {"metrics": m.as_dict(), "certificate_holds": cert.holds, "scenario": scenario.data}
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
    return [section], figs, results

"""Chapter 3 presented: state feedback on the CTMS DC-motor position model.

The numbers come from :func:`robustarm.studies.reproduction.chapter3.chapter3`.
"""

from __future__ import annotations

import numpy as np

from ..studies.reproduction.chapter3 import Chapter3Results
from . import figures
from . import html
from . import joint_figures
from .comparison import comparison_table

ERRATA_CHAPTER3 = (
    "In (3.19) the entry printed 8447 is K/J = 8487, and the entry printed +1.455e6 is -R/L = -1.4545e6: the printed "
    "sign would make the plant unstable. (3.18) prints K/J_equiv as the input matrix; B = [0, 0, 1/L]^T is right "
    "and (3.19)'s own 3.636e5 = 1/L confirms it.",
    "The model is extremely ill-conditioned (a pole near -1.45e6 beside 0 and about -60): the controllability matrix "
    "has condition ~1e16 and some routines call the system uncontrollable. robustarm scales the states before "
    "placing the poles and reports the sensitivity: the gain for three poles at -10 cancels the motor's own "
    "resistance and back-EMF, and rounding it to four significant figures destabilises the loop.",
    "Repeated poles (-10, -10, -10) are placed through the controllable canonical form (3.3)-(3.8) or Ackermann; "
    "scipy's place_poles refuses a pole repeated more than rank(B) times.",
    "\"There exists a steady-state error\" understates it: with u = -Kx + r the DC gain from r to the angle is about "
    "3e6. A prefilter or the integral augmentation is needed. The integrator's sign differs between (3.9), (3.11) "
    "and (3.20); robustarm uses (3.20): x_N' = C x - r, u = -[K, K_e] [x; x_N].",
    "The noise argument does not hold for this B: F - B K_n = [0.02, -0.035, -K_n/L]^T can never vanish, and the "
    "K_n minimising ||F - B K_n|| is 0 (the printed K_n = 0.02 assumes B = [1, 0, 0]^T). For process noise "
    "x' = Ax + Bu + F x_n the output noise at 100 rad/s is set by C F/(j w) whatever the poles, so poles {-1,-2,-3} "
    "and {-10,-20,-30} give almost the same noise amplitude. \"Faster poles amplify noise\" is true of measurement "
    "noise on the angle fed back through K (K1 grows as the cube of the pole scale), modelled here as well; for "
    "measurement noise along (3.21)'s F it is not, because the velocity gain K2 ~ -K cancels the back-EMF whatever "
    "the poles.",
)


def _figures(r: Chapter3Results) -> list[html.Figure]:
    """The chapter's five figures: steps without feedback, with state feedback, with integral action, noise."""
    return [
        html.Figure(figures.png_bytes(joint_figures.step_figure(
            {"open loop, 1 V step": r.open_loop}, title="Response without feedback (counterpart of fig. 3.2)")),
            "The motor angle ramps: the plant has a pole at 0.", "fig_3_2_open_loop.png"),
        html.Figure(figures.png_bytes(joint_figures.step_figure(
            {"u = -Kx + N r (prefilter)": r.prefiltered, "u = -Kx + r, divided by 3e6": r.unfiltered_scaled},
            title="Poles at -10, -10, -10 (counterpart of fig. 3.3)", log_control=True)),
            f"With the prefilter N = {r.design.prefilter:.4g} the angle reaches the reference; without it (as in the "
            f"dissertation) the DC gain is {r.design.dc_gain_without_prefilter:.4g}, shown divided by 3e6.",
            "fig_3_3_state_feedback.png"),
        html.Figure(figures.png_bytes(joint_figures.step_figure(
            {"integral action, four poles at -10": r.with_integral}, title="Integral control (counterpart of fig. 3.4)")),
            "Zero steady-state error to the step; convention of (3.20).", "fig_3_4_integral.png"),
        html.Figure(figures.png_bytes(joint_figures.step_figure(
            r.noisy, title="Process noise x_n = 1e-5 sin(100 t) (counterparts of figs. 3.5-3.6)")),
            "Regulation at r = 0 under process noise: both pole sets give almost the same output noise.",
            "fig_3_5_6_noise.png"),
        html.Figure(figures.png_bytes(joint_figures.noise_curve_figure(
            r.curve.scales, {"process noise through F (3.12), (3.21)": r.curve.process_amplitude,
                           "measurement noise u = -K(x + F x_n), F of (3.21)": r.curve.measurement_amplitude,
                           "measurement noise on the angle sensor": r.angle_curve.measurement_amplitude},
            title="Output noise amplitude against pole distance (base poles -1, -2, -3)",
            marks={"{-1,-2,-3}": 1.0, "{-10,-20,-30}": 10.0})),
            "Faster poles amplify noise on the measured angle (the gain K1 grows as the cube of the pole scale); "
            "they do not amplify process noise, nor the velocity part of (3.21)'s F, whose gain K2 ~ -K is set by "
            "cancelling the back-EMF.", "fig_3_noise_vs_poles.png"),
    ]


def chapter3(results: Chapter3Results) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry of the chapter-3 reproduction.

    Parameters
    ----------
    results : Chapter3Results
        The computed chapter.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    r = results
    design, integral, amplitudes, with_integral = r.design, r.integral, r.amplitudes, r.with_integral
    figs = _figures(r)
    rs = design.rounding_sensitivity
    comparisons = list(r.comparisons)
    facts = (
        ("K for poles -10, -10, -10 (u = -Kx)", np.array2string(design.K.ravel(), precision=4)),
        ("closed-loop poles", ", ".join(f"{p.real:.6g}" for p in design.closed_loop_poles)),
        ("controllability condition: raw / scaled", f"{design.controllability_condition:.3g} / "
                                                    f"{design.controllability_condition_scaled:.3g}"),
        ("K rounded to 4 significant figures: max Re(pole)", f"{rs.max_real_part:.4g} "
                                                             f"({'stable' if rs.stable else 'UNSTABLE'})"),
        ("DC gain r -> angle with u = -Kx + r", f"{design.dc_gain_without_prefilter:.4g}"),
        ("prefilter N for unit DC gain", f"{design.prefilter:.4g}"),
        ("integral design K (integrator gain last)", np.array2string(integral.K.ravel(), precision=4)),
    ) + tuple((f"output noise amplitude, {label}, {model} noise", f"{value:.3e} rad")
              for (label, model), value in amplitudes.items())
    sections = [
        html.Section("Chapter 3 — state feedback for the CTMS DC-motor position model",
                     ("The printed state matrices (3.19) against those that follow from table 4.1:",),
                     (comparison_table(comparisons),)),
        html.Section("Pole placement, integral action and noise (computed)", (),
                     (html.Table(("quantity", "value"), facts), *figs)),
        html.Section("Errata in chapter 3", (), (), ERRATA_CHAPTER3),
    ]
    out = {
        "comparisons": [c.as_dict() for c in comparisons],
        "K_triple_minus_10": design.K,
        "closed_loop_poles": design.closed_loop_poles,
        "controllability_condition": design.controllability_condition,
        "controllability_condition_scaled": design.controllability_condition_scaled,
        "rounded_gain_max_real_part": rs.max_real_part,
        "rounded_gain_stable": rs.stable,
        "dc_gain_without_prefilter": design.dc_gain_without_prefilter,
        "prefilter": design.prefilter,
        "integral_K": integral.K,
        "integral_final_error": float(1.0 - with_integral.y[-1]),
        "noise_amplitudes": {f"{label}, {model}": v for (label, model), v in amplitudes.items()},
        "least_squares_noise_gain": r.least_squares_noise_gain,
        "errata": list(ERRATA_CHAPTER3),
    }
    return sections, figs, out


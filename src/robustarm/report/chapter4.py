"""Chapter 4 presented: the robust pole-clustering design on the 2-link arm.

The numbers come from :func:`robustarm.studies.reproduction.chapter4.chapter4`.
"""

from __future__ import annotations

from ..pipeline.arm import ScenarioRun
from ..studies.reproduction.chapter4 import Chapter4Results
from . import figures
from . import html
from .comparison import comparison_table, fmt

ERRATA_CHAPTER4 = (
    "r: the printed r = 0.2 does not give the printed K = [950.1823 I, 985.7863 I]; r = 0.6 does "
    "(K = r B'P with the printed P), and r = 0.2 would also violate r >= 0.5 of (4.19). We use r = 0.6.",
    "(4.7) prints ||tau|| < delta_tau where ||F|| < delta_f is meant (F of (4.6)).",
    "The final control law prints (q1', q1') for (q1', q2').",
    "Row 2 of the printed V0 gives the torque -10 sin q2 q1' q2'; the physical centripetal torque of this "
    "point-mass arm is +10 sin q2 q1'^2. The reproduction uses the printed V0; the physically derived "
    "arm (model = \"planar\") is offered for real use and compared below.",
    "The sign of -M0 u in (4.3) is consistent: with u = -Kx the law adds +M0 K x and the loop converges.",
    "(4.15) bounds epsilon2 by (1 - delta_f - epsilon1 delta_e)/delta, but the quadratic coefficient of (4.16), "
    "1 - delta_f - epsilon1 delta_e - epsilon2/delta, is positive only for epsilon2 < delta (1 - delta_f - "
    "epsilon1 delta_e) — tighter whenever delta < 1. We enforce both; the printed epsilon2 = 0.0015 meets both (bound 0.002).",
    "The printed alpha2' formula mixes A'P with P A_alpha1; it lies alpha1/2 above the exact threshold of (4.19) "
    "(1873.0957 against 1873.0457). Both are reported; the certificate uses the exact one.",
    "The design is very aggressive: from the initial error of 4 rad per joint it asks for peak torques of order "
    "7e4 N m. The torque is shown below; real use needs torque limits (simulation option torque_limit).",
)


def _metrics_table(runs: dict[str, ScenarioRun]) -> html.Table:
    rows = []
    for label, run in runs.items():
        m = run.metrics
        rows.append((label, run.result.status,
                     ", ".join(f"{v:.3e}" for v in m.max_error_after_settle),
                     ", ".join(f"{v:.3e}" for v in m.rms_error_after_settle),
                     ", ".join(f"{v:.4g}" for v in m.peak_torque)))
    return html.Table(("run", "status", "max |e| after settle (rad)", "RMS e after settle (rad)",
                       "peak |tau| (N m)"), tuple(rows))


def _figures(seed: ScenarioRun) -> list[html.Figure]:
    """The seed run's joint angles, errors, torques and poles."""
    return [
        html.Figure(figures.png_bytes(figures.tracking_figure(seed.result, title="q1, q2 and their references (figs. 4.3-4.4)")),
                    "Joint angles of the perturbed arm (1.4 M0, 1.2 V0, 1.2 N0) against the cosine references.",
                    "fig_4_3_4_joint_angles.png"),
        html.Figure(figures.png_bytes(figures.error_figure(seed.result, title="Errors e1, e2 (figs. 4.5-4.6)")),
                    "Tracking errors, linear and logarithmic.", "fig_4_5_6_errors.png"),
        html.Figure(figures.png_bytes(figures.torque_figure(seed.result, title="Joint torques (not printed in the dissertation)")),
                    "Torques demanded by the law; note the scale.", "fig_4_torques.png"),
        html.Figure(figures.png_bytes(figures.poles_figure(seed.design)),
                    "Nominal closed-loop poles inside the strip -2000 < Re s < -0.1.", "fig_4_poles.png"),
    ]


def chapter4(results: Chapter4Results) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry of the chapter-4 reproduction.

    Parameters
    ----------
    results : Chapter4Results
        The computed chapter.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    scenario, seed, physical_run, gentle = results.scenario, results.seed, results.physical, results.gentle
    comparisons = list(results.comparisons)
    figs = _figures(seed)
    ok = sum(c.agrees for c in comparisons)
    table = comparison_table(comparisons)
    cert = seed.design.certificate
    cert_rows = (
        ("(4.15) epsilon1 < (1 - delta_f)/delta_e", fmt(cert.epsilon1_bound), fmt(cert.epsilon1_margin)),
        ("(4.15)-(4.16) epsilon2 bound", fmt(cert.epsilon2_bound), fmt(cert.epsilon2_margin)),
        ("(4.16) relative Riccati residual", fmt(cert.riccati_residual), ""),
        ("(4.19) r >= 0.5", fmt(seed.design.r), fmt(cert.r_margin)),
        ("(4.19) smallest eigenvalue of the matrix", fmt(cert.lmi_4_19_min_eigenvalue), ""),
        ("(4.19) smallest certifiable alpha2", fmt(cert.alpha2_min), fmt(cert.alpha2_margin)),
        ("(4.12) nominal poles in strip", str(cert.poles_in_strip), fmt(cert.strip_margin)),
        ("(4.13) nominal ||T_xw||inf <= delta", fmt(cert.hinf_norm), fmt(cert.hinf_margin)),
    )
    m = seed.metrics
    sections = [
        html.Section(
            "Chapter 4 — robust pole clustering on the 2-link arm",
            (f"{ok} of {len(comparisons)} printed numbers agree to their last printed digit; the rest are errata, "
             "explained in the note column and below.",),
            (table,),
        ),
        html.Section(
            "Certificate of the dissertation's design",
            (f"Every condition of the guarantee holds: {cert.holds}. Margins are positive when a condition holds.",),
            (html.Table(("condition", "value", "margin"), cert_rows,
                        tuple("ok" if cert.holds else "fail" for _ in cert_rows)),),
        ),
        html.Section(
            "Simulation with 40 % mass and 20 % Coriolis/gravity error",
            (f"From q(0) = (-2, -2) rad the error after {m.settle_time:g} s stays below "
             f"{max(m.max_error_after_settle):.2e} rad (joint 1: {m.max_error_after_settle[0]:.2e}, joint 2: "
             f"{m.max_error_after_settle[1]:.2e}); peak torques {m.peak_torque[0]:.3g} and {m.peak_torque[1]:.3g} N m. "
             "Solver: Radau, rtol 1e-7, atol 1e-9.",),
            tuple(figs),
        ),
        html.Section(
            "Beyond the dissertation: physical Coriolis terms and the gentlest certified design",
            ("The same gains on the physically derived arm (model = \"planar\", m = (2, 10) kg, l = (1, 1) m, whose "
             "M and N equal M0 and N0 and whose Coriolis terms are physical), and the design whose epsilon1, "
             f"epsilon2 and r are chosen by the rule (epsilon1 = {gentle.design.epsilon1:.4g}, epsilon2 = "
             f"{gentle.design.epsilon2:.4g}, r = {gentle.design.r:g}; poles "
             f"{', '.join(f'{p.real:.4g}' for p in gentle.design.closed_loop_poles[::2])}; smallest certifiable "
             f"alpha2 = {gentle.design.certificate.alpha2_min:.4g}).",),
            (_metrics_table({"dissertation: printed V0": seed, "physical Coriolis terms": physical_run,
                             "gentlest certified design": gentle}),),
        ),
        html.Section("Errata in chapter 4", (), (), ERRATA_CHAPTER4),
    ]
    out = {
        "comparisons": [c.as_dict() for c in comparisons],
        "design": results.seed_summary,
        "metrics": seed.metrics.as_dict(),
        "physical_coriolis_metrics": physical_run.metrics.as_dict(),
        "gentlest_design": results.gentle_summary,
        "gentlest_metrics": gentle.metrics.as_dict(),
        "errata": list(ERRATA_CHAPTER4),
        "scenario": scenario.data,
    }
    return sections, figs, out

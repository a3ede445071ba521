"""Beyond the dissertation: its guarantee verified, and the strip chosen optimally (ch. 5's future work)."""

from __future__ import annotations

import dataclasses

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis import verification  # noqa: E402
from ..design.pole_clustering import design_pole_clustering  # noqa: E402
from ..pipeline.arm import design_summary, run_scenario  # noqa: E402
from ..studies.lmi import lmi_summary, optimize_lmi  # noqa: E402
from ..studies.strip import optimize_strip  # noqa: E402
from . import figures, html, verification_figures  # noqa: E402
from .chapter4 import seed_scenario  # noqa: E402

SAMPLES, SEED = 400, 2016
DELTA_W = 10.0  # the dissertation's delta_N = 10 (sec. 4.2), read as the bound on ||w||
TORQUE_LIMIT = 20000.0  # N m per joint, for the max-decay design
SWEEP_ALPHA1 = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
OPTIMIZE_EVALUATIONS = 150


def _pareto_figure(points, headline):
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    fig.suptitle("Peak torque against tracking error against guaranteed decay", fontsize=11)
    peak, err, decay = (np.array(v) for v in zip(*points))
    sc = ax.scatter(peak, err, c=np.log10(decay), cmap="viridis", s=36, label="Riccati designs, rule-chosen ε")
    fig.colorbar(sc, ax=ax, label="log10 guaranteed decay α1 (1/s)")
    for index, (label, (p, e, _)) in enumerate(headline.items()):
        ax.plot(p, e, marker="*D^s"[index % 4], ms=11, ls="", color=figures.COLOURS[index % len(figures.COLOURS)],
                label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("peak |τ| on the manoeuvre (N m)")
    ax.set_ylabel("max |e| after settling (rad)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def _row(label, K, poles, alpha1, alpha2, run_metrics, check):
    return (label, f"{K[0, 0]:.5g}, {K[0, K.shape[1] // 2]:.5g}",
            ", ".join(f"{p:.4g}" for p in sorted(set(np.round(poles.real, 6)))),
            f"{alpha1:.4g}", f"{alpha2:.5g}", f"{max(run_metrics.peak_torque):.4g}",
            f"{max(run_metrics.max_error_after_settle):.2e}",
            f"{check.inside_strip_fraction:.1%}; Re {check.min_real_part:.4g} .. {check.max_real_part:.4g}; "
            f"H∞ {check.worst_hinf_norm:.3g}")


def robustness(*, progress=print):
    """Sections, figures and results of the verification and optimisation study."""
    scenario = seed_scenario()
    progress("robustness: verifying the dissertation's design")
    seed = run_scenario(scenario)
    check = verification.verify_design(seed.design, samples=SAMPLES, seed=SEED, progress=progress)
    use = verification.plant_bound_use(scenario.plant, scenario.nominal, seed.result, scenario.reference,
                                       scenario.spec, delta_w=DELTA_W)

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
    points = []
    for alpha1 in SWEEP_ALPHA1:
        spec = dataclasses.replace(scenario.spec, alpha1=alpha1, epsilon1=None, epsilon2=None, r=None)
        try:
            run = run_scenario(scenario, design_pole_clustering(spec))
        except ValueError:
            continue
        points.append((max(run.metrics.peak_torque), max(run.metrics.max_error_after_settle), alpha1))
    headline = {
        "dissertation (r = 0.6)": (max(seed.metrics.peak_torque), max(seed.metrics.max_error_after_settle),
                                   scenario.spec.alpha1),
        "optimised: min peak torque": (max(gentle.peak_torque), max(gentle.run.metrics.max_error_after_settle),
                                       gentle.design.spec.alpha1),
        f"optimised: max decay, |τ| ≤ {TORQUE_LIMIT:g}": (max(fast.peak_torque),
                                                          max(fast.run.metrics.max_error_after_settle),
                                                          fast.design.spec.alpha1),
        "LMI, min gain": (max(lmi.peak_torque), max(lmi.metrics.max_error_after_settle), lmi.design.spec.alpha1),
    }
    figs = [
        html.Figure(figures.png_bytes(verification_figures.pole_cloud_figure(check)),
                    f"Poles of A_c for {SAMPLES} sampled admissible perturbations and the adversarial worst cases, "
                    "dissertation's design.", "fig_verify_pole_cloud.png"),
        html.Figure(figures.png_bytes(verification_figures.bound_use_figure(use)),
                    "How much of the assumed bounds the simulated 1.4 M0 / 1.2 V0 / 1.2 N0 plant uses along the "
                    "motion.", "fig_verify_bound_use.png"),
        html.Figure(figures.png_bytes(_pareto_figure(points, headline)),
                    "Each certified design's peak torque and tracking error on the dissertation's manoeuvre; "
                    "colour: the decay it guarantees.", "fig_pareto.png"),
    ]
    rows = (
        _row("dissertation (ε1 = 0.012, ε2 = 0.0015, r = 0.6)", seed.design.K, seed.design.closed_loop_poles,
             scenario.spec.alpha1, seed.design.certificate.alpha2_min, seed.metrics, check),
        _row("Riccati, min peak torque", gentle.design.K, gentle.design.closed_loop_poles,
             gentle.design.spec.alpha1, gentle.design.certificate.alpha2_min, gentle.run.metrics, checks["gentle"]),
        _row(f"Riccati, max decay with |τ| ≤ {TORQUE_LIMIT:g} N m", fast.design.K, fast.design.closed_loop_poles,
             fast.design.spec.alpha1, fast.design.certificate.alpha2_min, fast.run.metrics, checks["fast"]),
        _row("LMI (Chilali-Gahinet strip, robust H∞), min gain", lmi.design.K, lmi.design.closed_loop_poles,
             lmi.design.spec.alpha1, lmi.design.spec.alpha2, lmi.metrics, checks["lmi"]),
    )
    header = ("design", "K (position, velocity)", "nominal poles", "guaranteed α1", "guaranteed α2",
              "peak |τ| (N m)", "max |e| after 8 s (rad)", "verification: inside strip; real parts; worst H∞")
    sections = [
        html.Section(
            "Beyond the dissertation — is the guarantee true?",
            (check.verdict, "Real plant: " + use.verdict),
            (html.Table(("check", "found", "bound"), (
                ("share of samples with every pole in the strip", f"{check.inside_strip_fraction:.2%}", "100 %"),
                ("rightmost real part", f"{check.max_real_part:.6g}", f"< -alpha1 = {-check.alpha1:g}"),
                ("leftmost real part", f"{check.min_real_part:.6g}",
                 f"> -alpha2 = {-check.alpha2:g} (alpha2' = {check.alpha2_prime:.5g})"),
                ("worst ||T_xw||inf", f"{check.worst_hinf_norm:.4g}", f"<= delta = {check.delta:g}"),
                ("real plant: max ||E|| / delta_e", f"{use.max_E_ratio:.4g}", "< 1"),
                ("real plant: max ||F|| / delta_f", f"{use.max_F_ratio:.4g}", "< 1"),
                ("real plant: max ||w|| / delta_w", f"{use.max_w_ratio:.4g}", f"< 1 (delta_w = {DELTA_W:g})"),
            )), figs[0], figs[1]),
        ),
        html.Section(
            "Beyond the dissertation — the optimal strip (its chapter 5)",
            ("Three certified designs for the same uncertainty bounds, side by side with the dissertation's on its "
             "manoeuvre. \"Guaranteed α2\" is the tightest left bound the certificate proves (Riccati: the "
             "smallest α2 meeting (4.19)).", gentle.message + "."),
            (html.Table(header, rows), figs[2]),
        ),
    ]
    results = {
        "verification": check.as_dict(),
        "plant_bound_use": use.as_dict(),
        "optimized_min_peak_torque": design_summary(gentle.design) | gentle.as_dict(),
        "optimized_max_decay": design_summary(fast.design) | fast.as_dict(),
        "lmi": lmi_summary(lmi),
        "verification_of_designs": {k: v.as_dict() for k, v in checks.items()},
        "pareto": [{"peak_torque": p, "max_error_after_settle": e, "alpha1": a} for p, e, a in points],
    }
    return sections, figs, results

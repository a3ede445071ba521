"""Beyond the dissertation, presented: its guarantee verified, and the strip chosen optimally (ch. 5's future work).

The numbers come from :func:`robustarm.studies.reproduction.robustness.robustness`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..studies.reproduction.robustness import DELTA_W, SAMPLES, TORQUE_LIMIT, RobustnessResults  # noqa: E402
from . import figures, html, verification_figures  # noqa: E402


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


def _headline(r: RobustnessResults) -> dict[str, tuple[float, float, float]]:
    """(peak torque, max error after settling, alpha1) of the four designs the Pareto figure marks."""
    seed, gentle, fast, lmi = r.seed, r.gentle, r.fast, r.lmi
    return {
        "dissertation (r = 0.6)": (max(seed.metrics.peak_torque), max(seed.metrics.max_error_after_settle),
                                   r.scenario.spec.alpha1),
        "optimised: min peak torque": (max(gentle.peak_torque), max(gentle.run.metrics.max_error_after_settle),
                                       gentle.design.spec.alpha1),
        f"optimised: max decay, |τ| ≤ {TORQUE_LIMIT:g}": (max(fast.peak_torque),
                                                          max(fast.run.metrics.max_error_after_settle),
                                                          fast.design.spec.alpha1),
        "LMI, min gain": (max(lmi.peak_torque), max(lmi.metrics.max_error_after_settle), lmi.design.spec.alpha1),
    }


def _figures(r: RobustnessResults) -> list[html.Figure]:
    """The pole cloud, the bound use of the simulated plant, and the Pareto figure."""
    return [
        html.Figure(figures.png_bytes(verification_figures.pole_cloud_figure(r.check)),
                    f"Poles of A_c for {SAMPLES} sampled admissible perturbations and the adversarial worst cases, "
                    "dissertation's design.", "fig_verify_pole_cloud.png"),
        html.Figure(figures.png_bytes(verification_figures.bound_use_figure(r.use)),
                    "How much of the assumed bounds the simulated 1.4 M0 / 1.2 V0 / 1.2 N0 plant uses along the "
                    "motion.", "fig_verify_bound_use.png"),
        html.Figure(figures.png_bytes(_pareto_figure(r.points, _headline(r))),
                    "Each certified design's peak torque and tracking error on the dissertation's manoeuvre; "
                    "colour: the decay it guarantees.", "fig_pareto.png"),
        html.Figure(figures.png_bytes(verification_figures.margin_figure(r.margin)),
                    "The dissertation's design under k times its bounds: the worst poles and H∞ norm the search "
                    "found at each k, the certified margin and the scale at which a perturbation breaks the "
                    "guarantee.", "fig_verify_margin.png"),
    ]


def _design_rows(r: RobustnessResults) -> tuple[tuple[str, ...], ...]:
    """One table row per design: the dissertation's, the two optimised Riccati designs and the LMI design."""
    seed, gentle, fast, lmi, checks = r.seed, r.gentle, r.fast, r.lmi, r.checks
    return (
        _row("dissertation (ε1 = 0.012, ε2 = 0.0015, r = 0.6)", seed.design.K, seed.design.closed_loop_poles,
             r.scenario.spec.alpha1, seed.design.certificate.alpha2_min, seed.metrics, r.check),
        _row("Riccati, min peak torque", gentle.design.K, gentle.design.closed_loop_poles,
             gentle.design.spec.alpha1, gentle.design.certificate.alpha2_min, gentle.run.metrics, checks["gentle"]),
        _row(f"Riccati, max decay with |τ| ≤ {TORQUE_LIMIT:g} N m", fast.design.K, fast.design.closed_loop_poles,
             fast.design.spec.alpha1, fast.design.certificate.alpha2_min, fast.run.metrics, checks["fast"]),
        _row("LMI (Chilali-Gahinet strip, robust H∞), min gain", lmi.design.K, lmi.design.closed_loop_poles,
             lmi.design.spec.alpha1, lmi.design.spec.alpha2, lmi.metrics, checks["lmi"]),
    )


def _margin_text(margin) -> str:
    return (f"The guarantee (poles in the strip, ||T_xw||∞ ≤ δ) is proved for every ||E|| < k δ_e, "
            f"||F|| < k δ_f "
            f"up to k = {margin.lower:.4g} (a D-scaled small-gain bound on the loops shifted to the strip edges and "
            f"on ||T_xw||∞; per condition: "
            + ", ".join(f"{name} {value:.4g}" for name, value in margin.lower_conditions.items())
            + (f"), so the dissertation's bounds δ_e = {margin.delta_e:g}, δ_f = {margin.delta_f:g} hold "
               f"{margin.lower:.3g} times over." if margin.lower >= 1.0 else
               f"), below 1: this argument does not certify the bounds δ_e = {margin.delta_e:g}, "
               f"δ_f = {margin.delta_f:g} themselves.")
            + f" Above k = {margin.upper:.4g} the adversarial search found a "
            f"perturbation that breaks it ({margin.broken_condition}: ||E|| = "
            f"{np.linalg.norm(margin.worst_E, 2):.4g}, ||F|| = {np.linalg.norm(margin.worst_F, 2):.4g}); the true "
            "margin lies between the two.")


def _bounds_rows(r: RobustnessResults) -> tuple[tuple[str, ...], ...]:
    """delta_f, delta_e, delta_w: the dissertation's assumption, the sound upper bound, the best found, where."""
    b, spec = r.bounds, r.scenario.spec
    fixed = {k for k, v in b.family.as_dict().items() if v in (None, [0.0, 0.0])}   # no range: not shown
    rows = []
    for name, pair, assumed, unit in (("δ_f = sup ||F||", b.delta_f, f"{spec.delta_f:g}", ""),
                                      ("δ_e = sup ||E||", b.delta_e, f"{spec.delta_e:g}", " 1/s"),
                                      ("δ_w = sup ||w||", b.delta_w, f"{DELTA_W:g} (read from δ_N)", " rad/s²")):
        key = name.split(" ")[0].replace("δ", "delta")
        worst = b.worst.get(key)
        where = "" if worst is None else (f"t = {worst.t:.3g} s, q = ({', '.join(f'{v:.3g}' for v in worst.q)}), "
                                          + ", ".join(f"{k} = {v:.3g}" for k, v in worst.parameters.items()
                                                     if k.split("[")[0] not in fixed))
        rows.append((name, assumed, _upper(pair, unit), f"{pair.lower:.4g}{unit}", pair.method, where))
    return tuple(rows)


def _upper(pair, unit: str = "") -> str:
    """A bound's sound upper end as the tables show it: 4 significant digits, or ``inf (not closed)``."""
    return f"{pair.upper:.4g}{unit}" if pair.closed else "inf (not closed)"


def _enclosure_rows(r: RobustnessResults) -> tuple[tuple[str, ...], ...]:
    """The first-order enclosure's bounds and the centred form's, each with the design it gives, on one plant."""
    rows = []
    for label, bounds, run, use in (("the first-order enclosure alone", r.first_order, r.from_first_order,
                                     r.enclosure_uses[0]),
                                    ("with the centred form (now)", r.bounds, r.from_bounds, r.enclosure_uses[1])):
        design = run.design
        K = np.asarray(design.K)
        n = K.shape[0]
        rows.append((label, _upper(bounds.delta_e), _upper(bounds.delta_w), f"{design.spec.delta_e:.4g}",
                     f"({np.mean(np.diag(K[:, :n])):.4g}, {np.mean(np.diag(K[:, n:])):.4g})",
                     "yes" if design.certificate.holds else "no", f"{max(run.metrics.peak_torque):.4g}",
                     f"{max(run.metrics.max_error_after_settle):.3g}",
                     f"{use.max_E_ratio:.3g}, {use.max_F_ratio:.3g}"))
    return tuple(rows)


def _bounds_text(r: RobustnessResults) -> tuple[str, ...]:
    b, spec, design = r.bounds, r.scenario.spec, r.from_bounds.design
    fam = b.family.as_dict()
    ranges = ", ".join(f"{k} {v}" for k, v in fam.items() if v not in (None, [0.0, 0.0]))
    cert = design.certificate
    return (
        f"The dissertation assumes δ_e = {spec.delta_e:g} and δ_f = {spec.delta_f:g}; a user knows physical ranges "
        f"instead. From the box ({ranges}) and a tube of {b.tube_q:g} rad and {b.tube_qdot:g} rad/s around the "
        f"reference over {b.t_final:g} s, robustarm derives sound upper bounds (a closed form where the structure "
        "gives one, an interval branch and bound otherwise) and the largest values a search of box and tube finds "
        f"({b.cells} cells, status {b.status}). {b.verdict}",
        f"δ_f: the dissertation's {spec.delta_f:g} covers the box's {b.delta_f.upper:.4g} (0.4/1.4 for the 40 % "
        f"heavier arm). δ_e: its {spec.delta_e:g} is {spec.delta_e / b.delta_e.upper:.3g} times the "
        f"{b.delta_e.upper:.4g} 1/s this box needs at most — the assumed bound is far larger than the physics "
        "asks for, which is what the dissertation's high gains pay for.",
        f"Designed for the derived bounds × {r.from_bounds.scenario.bounds_margin:g} (δ_f = "
        f"{design.spec.delta_f:.4g}, δ_e = {design.spec.delta_e:.4g}): the certificate "
        + ("holds" if cert.holds else "does not hold")
        + f"; peak |τ| {max(r.from_bounds.metrics.peak_torque):.4g} N m against the dissertation design's "
        f"{max(r.seed.metrics.peak_torque):.4g} N m on the same manoeuvre and plant, max |e| after settling "
        f"{max(r.from_bounds.metrics.max_error_after_settle):.3g} rad.",
        f"The second table puts the same box's bounds by the first-order enclosure alone (the one earlier versions "
        f"used; with the same budget of {r.first_order.delta_e.cells} cells a bound, δ_e ≤ "
        f"{r.first_order.delta_e.upper:.4g}, δ_w ≤ {r.first_order.delta_w.upper:.4g}) beside the bounds with the "
        f"centred form (δ_e ≤ {r.bounds.delta_e.upper:.4g}, "
        f"δ_w ≤ {r.bounds.delta_w.upper:.4g}): each design, for its bounds × {r.from_bounds.scenario.bounds_margin:g}, "
        "run on the same plant and the same manoeuvre. K is the mean of the position and velocity gains' diagonals.",
    )


def _chain_text(r: RobustnessResults) -> tuple[str, ...]:
    s = r.chain.scenario
    b, design = s.bounds, r.chain.design
    fam = b.family.as_dict()
    ranges = ", ".join(f"{k} {v}" for k, v in fam.items() if v not in (None, [0.0, 0.0]))
    return (
        f"The same for a 6-joint arm: {r.chain.scenario.source.split('/')[-1]}, a UR5 from its URDF drawing a "
        f"circle with the tool held level, with the box {ranges} (payload in kg at the flange, friction per "
        f"joint) and a tube of {b.tube_q:g} rad and {b.tube_qdot:g} rad/s. Its bounds come from an interval branch "
        "and bound through the chain's kinematics (second-order jets with Taylor forms, exact at each cell's "
        f"centre by Pinocchio), {b.cells} cells: {b.verdict}.",
        f"Designed for them × {s.bounds_margin:g} (δ_f = {design.spec.delta_f:.4g}, δ_e = {design.spec.delta_e:.4g}"
        f", strip {-design.spec.alpha2:g} < Re s < {-design.spec.alpha1:g}): the certificate "
        + ("holds" if design.certificate.holds else "does not hold")
        + f"; peak |τ| {max(r.chain.metrics.peak_torque):.4g} N m. Real plant (one member of the box): "
        + r.chain_use.verdict + ". " + r.chain_tube.verdict[0].upper() + r.chain_tube.verdict[1:] + ".",
    )


def _chain_rows(r: RobustnessResults) -> tuple[tuple[str, ...], ...]:
    b = r.chain.scenario.bounds
    rows = []
    for name, key, unit in (("δ_f", "delta_f", ""), ("δ_e", "delta_e", " 1/s"), ("δ_w", "delta_w", " rad/s²")):
        pair = getattr(b, key)
        rows.append((name, _upper(pair, unit), f"{pair.lower:.4g}{unit}", f"{pair.gap:.0%}", pair.method))
    return tuple(rows)


def robustness(results: RobustnessResults) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry of the verification and optimisation study.

    Parameters
    ----------
    results : RobustnessResults
        The computed study.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    r = results
    check, use, checks, points, gentle = r.check, r.use, r.checks, r.points, r.gentle
    figs, rows = _figures(r), _design_rows(r)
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
            "Beyond the dissertation — the bounds from what a user knows",
            _bounds_text(r),
            (html.Table(("bound", "dissertation assumes", "sound upper bound", "largest found", "method",
                         "where found"), _bounds_rows(r)),
             html.Table(("upper bounds by", "δ_e (1/s)", "δ_w (rad/s²)", "design's δ_e", "K (position, velocity)",
                         "certified", "peak |τ| (N m)", "max |e| after settling (rad)",
                         "plant: max ||E|| / δ_e, ||F|| / δ_f"), _enclosure_rows(r))),
        ),
        html.Section(
            "Beyond the dissertation — the bounds of a 6-joint arm from what its user knows",
            _chain_text(r),
            (html.Table(("bound", "sound upper bound", "largest found", "gap", "method"), _chain_rows(r)),),
        ),
        html.Section(
            "Beyond the dissertation — how much more uncertainty the design survives",
            (_margin_text(r.margin),),
            (figs[3],),
        ),
        html.Section(
            "Beyond the dissertation — the optimal strip (its chapter 5)",
            ("Three certified designs for the same uncertainty bounds, side by side with the dissertation's on its "
             "manoeuvre. \"Guaranteed α2\" is the tightest left bound the certificate proves (Riccati: the "
             "smallest α2 meeting (4.19)).", gentle.message + "."),
            (html.Table(header, rows), figs[2]),
        ),
    ]
    out = {
        "verification": check.as_dict(),
        "plant_bound_use": use.as_dict(),
        "margin": r.margin.as_dict(),
        "bounds_from_uncertainty": r.bounds.as_dict() | {"design": r.from_bounds_summary},
        "bounds_from_uncertainty_first_order": r.first_order.as_dict() | {
            "design": r.first_order_summary,
            "peak_torque": list(r.from_first_order.metrics.peak_torque)},
        "bounds_from_uncertainty_ur5": r.chain.scenario.bounds.as_dict() | {
            "design": r.chain_summary, "peak_torque": list(r.chain.metrics.peak_torque),
            "plant_bound_use": r.chain_use.as_dict(), "tube": r.chain_tube.as_dict()},
        "optimized_min_peak_torque": r.gentle_summary,
        "optimized_max_decay": r.fast_summary,
        "lmi": r.lmi_summary,
        "verification_of_designs": {k: v.as_dict() for k, v in checks.items()},
        "pareto": [{"peak_torque": p, "max_error_after_settle": e, "alpha1": a} for p, e, a in points],
    }
    return sections, figs, out

"""The report section of a controller comparison: the rule, a table, the figures."""

from __future__ import annotations

import numpy as np

from . import controller_figures

from . import figures

from . import html
from .controller_figures import LABELS


def _fmt(value: float, spec: str = ".3g") -> str:
    return "—" if not np.isfinite(value) else format(value, spec)


def comparison_table(comparison) -> html.Table:
    """One row per controller: its figures on the scenario's plant and their spread over the sweep."""
    rows, status = [], []
    for outcome in comparison.outcomes:
        if outcome.figures is None:
            rows.append((LABELS[outcome.name], "skipped: " + outcome.skipped, "", "", "", "", "", ""))
            status.append("")
            continue
        f = outcome.figures
        e_lo, e_hi = outcome.spread("max_error_after_settle")
        t_lo, t_hi = outcome.spread("peak_torque")
        rows.append((LABELS[outcome.name], f.status, _fmt(f.max_error_after_settle, ".2e"), _fmt(f.final_error, ".2e"),
                     _fmt(f.rms_error, ".2e"), _fmt(f.peak_torque, ".4g"), _fmt(f.torque_roughness, ".3g"),
                     f"{_fmt(e_lo, '.1e')} .. {_fmt(e_hi, '.1e')} rad; {_fmt(t_lo, '.3g')} .. {_fmt(t_hi, '.3g')} N m"))
        failed = f.status != "success" or any(s.status != "success" for s in outcome.sweep)
        status.append("fail" if failed else ("ok" if outcome.name == "robust" else ""))
    header = ("controller", "status", "max |e| after settle (rad)", "final |e| (rad)", "RMS e (rad)",
              "peak |τ| (N m)", "roughness (N m/s)", "over the sweep: max |e| after settle; peak |τ|")
    return html.Table(header=header, rows=tuple(rows), status=tuple(status))


def rules_bullets(comparison) -> tuple[str, ...]:
    return tuple(f"{LABELS[o.name]}: {o.rule}" + (f" Here: {o.note}." if o.note else "") for o in comparison.outcomes)


def controllers_section(comparison, *, title: str, intro: tuple[str, ...] = (), prefix: str = "compare"):
    """A :class:`~robustarm.report.html.Section` and its figures for ``comparison``."""
    from ..control.tuning import RULE

    sweep = "; ".join(f"({m:+.2g}, {c:+.2g}, {g:+.2g})" for m, c, g in comparison.scenario.compare.sweep)
    paragraphs = intro + (
        "Tuning, by one rule for all: " + RULE,
        "Each controller runs on the scenario's true plant from the same initial state, with the same reference "
        f"and torque limit, and again on each plant of the sweep (mass, Coriolis, gravity errors: {sweep}). "
        "Figures are the worst joint's; roughness is the torque's total variation per second.",
    )
    figs = [
        html.Figure(figures.png_bytes(controller_figures.errors_figure(comparison)),
                    "Tracking error of each controller on the scenario's plant (worst joint).", f"{prefix}_errors.png"),
        html.Figure(figures.png_bytes(controller_figures.torques_figure(comparison)),
                    "Each controller's torque minus the robust law's on the scenario's plant (largest joint): every "
                    "law must supply nearly the same total to move this plant along the reference, so the totals "
                    "overlap; the differences are the transients and the chattering.", f"{prefix}_torques.png"),
        html.Figure(figures.png_bytes(controller_figures.spread_figure(comparison)),
                    "Error after settling against peak torque, every sweep plant.", f"{prefix}_spread.png"),
    ]
    section = html.Section(title=title, paragraphs=paragraphs, bullets=rules_bullets(comparison),
                           items=(comparison_table(comparison), *figs))
    return section, figs

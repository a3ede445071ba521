"""A Monte Carlo campaign over the dissertation's uncertainty, for the report."""

from __future__ import annotations

import tempfile
from importlib import resources

from ..studies.campaign import METRICS, run_campaign
from .campaign_figures import histogram_figure
from . import figures
from . import html

SAMPLES, SEED = 400, 2016


def campaign_section(*, progress=print):
    """Sections, figures and results: the seed campaign (mass in [0, 0.4], Coriolis and gravity in [-0.2, 0.2])."""
    progress(f"campaign: {SAMPLES} perturbed plants on the batched engine")
    path = resources.files("robustarm.data").joinpath("seed_two_link_campaign.toml")
    with tempfile.TemporaryDirectory() as tmp, resources.as_file(path) as scenario:
        result = run_campaign(scenario, samples=SAMPLES, seed=SEED, executor="local", out_dir=f"{tmp}/campaign")
    summary = result.summary
    rows = tuple((name, summary[name]["unit"], *(f"{summary[name][k]:.4g}" for k in ("min", "p5", "p50", "p95", "max")))
                 for name in METRICS)
    figs = [html.Figure(figures.png_bytes(histogram_figure(result.table)),
                        f"Distribution of each metric over {SAMPLES} plants (seed {SEED}).", "fig_campaign_histograms.png")]
    section = html.Section(
        "Monte Carlo campaign over the dissertation's uncertainty",
        (f"{SAMPLES} true plants with the mass error uniform in [0, 0.4] and the Coriolis and gravity errors uniform "
         f"in [-0.2, 0.2] (scenarios/seed_two_link_campaign.toml), the dissertation's controller: "
         f"{summary['passed_fraction']:.1%} pass (max |e| after 8 s <= 5e-3 rad).",),
        (html.Table(("metric", "unit", "min", "p5", "p50", "p95", "max"), rows), *figs),
    )
    return [section], figs, {"summary": summary}

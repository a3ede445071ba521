"""The Monte Carlo campaign over the dissertation's uncertainty, presented.

The numbers come from :func:`robustarm.studies.reproduction.campaign.campaign`.
"""

from __future__ import annotations

from ..studies.reproduction.campaign import CampaignResults
from . import figures
from . import html
from .campaign_figures import histogram_figure


def campaign_section(results: CampaignResults) -> tuple[list[html.Section], list[html.Figure], dict]:
    """Sections, figures and ``results.json`` entry of the seed campaign.

    Parameters
    ----------
    results : CampaignResults
        The computed campaign.

    Returns
    -------
    tuple
        ``(sections, figures, results_json)``.
    """
    summary, samples, seed = results.summary, results.samples, results.seed
    rows = tuple((name, summary[name]["unit"], *(f"{summary[name][k]:.4g}" for k in ("min", "p5", "p50", "p95", "max")))
                 for name in results.columns)
    figs = [html.Figure(figures.png_bytes(histogram_figure(results.columns, results.units, samples=samples)),
                        f"Distribution of each metric over {samples} plants (seed {seed}).",
                        "fig_campaign_histograms.png")]
    section = html.Section(
        "Monte Carlo campaign over the dissertation's uncertainty",
        (f"{samples} true plants with the mass error uniform in [0, 0.4] and the Coriolis and gravity errors uniform "
         f"in [-0.2, 0.2] (scenarios/seed_two_link_campaign.toml), the dissertation's controller: "
         f"{summary['passed_fraction']:.1%} pass (max |e| after 8 s <= 5e-3 rad).",),
        (html.Table(("metric", "unit", "min", "p5", "p50", "p95", "max"), rows), *figs),
    )
    return [section], figs, {"summary": summary}

"""Synthesis: pure functions, spec in, frozen result out."""

from .pole_clustering import (
    PoleClusteringCertificate,
    PoleClusteringDesign,
    PoleClusteringSpec,
    alpha2_min_4_19,
    alpha2_prime,
    design_pole_clustering,
    error_dynamics,
    riccati_4_16,
    riccati_residual,
)

__all__ = [
    "PoleClusteringCertificate",
    "PoleClusteringDesign",
    "PoleClusteringSpec",
    "alpha2_min_4_19",
    "alpha2_prime",
    "design_pole_clustering",
    "error_dynamics",
    "riccati_4_16",
    "riccati_residual",
]

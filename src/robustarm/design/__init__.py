"""Synthesis: pure functions, spec in, frozen result out.

``design.pid_adjust`` (tuning by simulation) is imported on its own: it needs
the simulator, which needs the controllers, which need ``design.pid``.
"""

from typing import TYPE_CHECKING

from .. import _lazy

if TYPE_CHECKING:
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

    from .noise import (
        NoiseAmplificationCurve,
        noise_amplification_curve,
        noise_gain_frequency_weighted,
        noise_gain_least_squares,
        output_noise_amplitude,
    )
    from .pid import (
        PidGains,
        ProportionalStability,
        UltimateGain,
        proportional_stability,
        reaction_curve,
        tune_reaction_curve,
        tune_ultimate,
        ultimate_gain,
    )
    from .pole_placement import StateFeedbackDesign, ackermann_gain, canonical_form_gain, place_state_feedback

__getattr__, __dir__ = _lazy.attach(__name__, {
    ".pole_clustering": ("PoleClusteringCertificate", "PoleClusteringDesign", "PoleClusteringSpec",
                         "alpha2_min_4_19", "alpha2_prime", "design_pole_clustering", "error_dynamics",
                         "riccati_4_16", "riccati_residual"),
    ".noise": ("NoiseAmplificationCurve", "noise_amplification_curve", "noise_gain_frequency_weighted",
               "noise_gain_least_squares", "output_noise_amplitude"),
    ".pid": ("PidGains", "ProportionalStability", "UltimateGain", "proportional_stability", "reaction_curve",
             "tune_reaction_curve", "tune_ultimate", "ultimate_gain"),
    ".pole_placement": ("StateFeedbackDesign", "ackermann_gain", "canonical_form_gain", "place_state_feedback"),
})

__all__ = [
    "NoiseAmplificationCurve",
    "PidGains",
    "PoleClusteringCertificate",
    "PoleClusteringDesign",
    "PoleClusteringSpec",
    "ProportionalStability",
    "StateFeedbackDesign",
    "UltimateGain",
    "ackermann_gain",
    "alpha2_min_4_19",
    "alpha2_prime",
    "canonical_form_gain",
    "design_pole_clustering",
    "error_dynamics",
    "noise_amplification_curve",
    "noise_gain_frequency_weighted",
    "noise_gain_least_squares",
    "output_noise_amplitude",
    "place_state_feedback",
    "proportional_stability",
    "reaction_curve",
    "riccati_4_16",
    "riccati_residual",
    "tune_reaction_curve",
    "tune_ultimate",
    "ultimate_gain",
]

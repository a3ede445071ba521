"""LTI helpers shared by the design and the simulators: H-infinity norms and SISO plants."""

from .hinf import hinf_norm
from .siso import describe_plant, plant_state_space, siso_plant

__all__ = ["describe_plant", "hinf_norm", "plant_state_space", "siso_plant"]

"""LTI helpers shared by the design and the simulators: H-infinity norms and SISO plants."""

from typing import TYPE_CHECKING

from .. import _lazy

if TYPE_CHECKING:
    from .hinf import hinf_norm
    from .siso import describe_plant, plant_state_space, siso_plant

__getattr__, __dir__ = _lazy.attach(__name__, {
    ".hinf": ("hinf_norm",),
    ".siso": ("describe_plant", "plant_state_space", "siso_plant"),
})

__all__ = ["describe_plant", "hinf_norm", "plant_state_space", "siso_plant"]

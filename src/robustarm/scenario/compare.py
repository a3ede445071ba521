"""The ``[compare]`` table: which controllers ``robustarm compare`` runs, and on which plants.

::

    [compare]
    controllers = ["pid", "pd_gravity", "computed_torque", "adaptive", "sliding_mode", "robust"]
    sweep = [[0.0, 0.0, 0.0], [0.4, 0.2, 0.2]]   # (mass, coriolis, gravity) relative errors of the true plant
    boundary_layer = 0.03                          # rad/s, sliding mode (default: the tuning rule's)
    adaptation_gain = 1.0                          # Slotine-Li Gamma = gain * I (default: the tuning rule's)

Every key is optional; the defaults are :data:`CONTROLLERS`, :data:`DEFAULT_SWEEP`
and the rules of :mod:`robustarm.control.tuning`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import shown
from .. import _validate
from ..errors import InputError
from ..control.tuning import CONTROLLER_NAMES
from ._tables import NUMBER, Table

CONTROLLERS = CONTROLLER_NAMES
"""Every controller ``robustarm compare`` knows, in the order the report lists them."""

DEFAULT_SWEEP = ((0.0, 0.0, 0.0), (0.4, 0.2, 0.2), (-0.4, -0.2, -0.2), (0.4, -0.2, -0.2), (-0.4, 0.2, 0.2))
"""The nominal plant and the corners of the dissertation's uncertainty (40 % mass, 20 % Coriolis and gravity)
with the Coriolis and gravity errors of one sign."""


@dataclass(frozen=True)
class CompareSettings:
    """What ``robustarm compare`` runs: controller names, the sweep of true plants, two tuning constants
    (``None``: the tuning rule's)."""

    controllers: tuple[str, ...] = CONTROLLERS
    sweep: tuple[tuple[float, float, float], ...] = DEFAULT_SWEEP
    boundary_layer: float | None = None
    adaptation_gain: float | None = None

    def __post_init__(self) -> None:
        names = tuple(self.controllers)
        if not names:
            raise InputError("controllers: expected at least one controller name, got none")
        for name in names:
            if name not in CONTROLLERS:
                raise InputError(f"controllers: unknown controller {shown(name)}; expected some of {list(CONTROLLERS)}")
        if len(set(names)) != len(names):
            raise InputError(f"controllers: expected each name once, got {list(names)}")
        object.__setattr__(self, "controllers", names)
        sweep = []
        for i, row in enumerate(self.sweep):
            values = _validate.finite_vector(f"sweep[{i}]", row)  # names the entry: sweep[0][0], not NumPy
            if values.shape != (3,) or np.any(values <= -1):
                raise InputError(f"sweep[{i}]: expected [mass, coriolis, gravity] relative errors, each > -1, "
                                 f"got {shown(row)}")
            sweep.append(tuple(values.tolist()))
        if not sweep:
            raise InputError("sweep: expected at least one [mass, coriolis, gravity] row, got none")
        object.__setattr__(self, "sweep", tuple(sweep))
        for key in ("boundary_layer", "adaptation_gain"):
            value = getattr(self, key)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
                raise InputError(f"{key}: expected a number > 0, got {shown(value)}")
            object.__setattr__(self, key, float(value))


def parse_compare(table: Table) -> CompareSettings:
    """A ``[compare]`` table (possibly empty) into :class:`CompareSettings`."""
    defaults = CompareSettings()
    values = {
        "controllers": tuple(table.get("controllers", list(defaults.controllers), kind=list)),
        "sweep": tuple(tuple(row) if isinstance(row, list) else row
                       for row in table.get("sweep", [list(r) for r in defaults.sweep], kind=list)),
        "boundary_layer": table.get("boundary_layer", None, kind=NUMBER),
        "adaptation_gain": table.get("adaptation_gain", None, kind=NUMBER),
    }
    settings = table.build(CompareSettings, **values)
    table.finish()
    return settings

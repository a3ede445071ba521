"""The limits on what an input may ask for: the one place they are stated.

A value past one of these is bad input (:class:`~robustarm.errors.InputError`,
exit status 2) whose message names the key, the value and the limit; it is
checked before anything of that size is read or allocated. README.md's
"Limits" paragraph lists them; change them here.
"""

from __future__ import annotations

MIB = 1 << 20

TOML_BYTES = 16 * MIB
"""Largest scenario file (TOML), bytes."""

URDF_BYTES = 64 * MIB
"""Largest URDF file (``[plant] path``), bytes."""

TOML_DEPTH = 32
"""Deepest nesting of arrays and tables in a scenario file."""

JOINTS = 16
"""Most joints (links) of an arm: the design is O(n^3.5) in them (40 links take ~13 s)."""

OUTPUT_SAMPLES = 1_000_000
"""Most samples of one run's output, ``t_final / output_dt + 1``."""

CONTROL_INSTANTS = 1_000_000
"""Most controller instants of a sampled law, ``t_final / control_period + 1``."""

FIXED_STEPS = 10_000_000
"""Most steps of the fixed-step compiled engine (``engine = "rk4"``), ``t_final / dt``."""

IK_SAMPLES = 100_000
"""Most inverse-kinematics samples of a Cartesian path, ``duration * samples_per_second``."""

VERIFY_SAMPLES = 100_000
"""Most random perturbations of ``verify --samples`` (~3 ms each on two joints)."""

CAMPAIGN_SAMPLES = 10_000_000
"""Most samples of ``campaign --samples``."""

CAMPAIGN_CHUNKS = 100_000
"""Most chunk files of one campaign, ``samples / chunk_size``."""

BOUND_CELLS = 10_000_000
"""Most cells per bound of ``[uncertainty] max_cells`` (the branch and bound's budget)."""

BATCH_OUTPUT_SAMPLES = 4_000_000
"""Most output samples of one compiled batch (a campaign chunk): members times ``t_final / output_dt + 1``."""

# --- physical ranges: past these a number is not an arm's, and floating point overflows (or a matrix is
# singular to working precision) long before it could mean anything

MASS_KG = (1e-6, 1e6)
"""Smallest and largest link mass, kg (``[plant] masses`` of a planar arm, ``[uncertainty] masses``); a
payload (``payload``, ``[uncertainty] payload``) is at most the largest."""

FRICTION = 1e6
"""Largest joint friction coefficient: viscous N m s/rad, Coulomb N m (``[plant.perturbation]``,
``[uncertainty]``)."""

STATE_TUBE = 1e4
"""Largest ``[uncertainty] state_tube`` entry, rad and rad/s (a tube of pi rad already holds every angle)."""

VOLTAGE = 1e6
"""Largest ``[actuators] voltage_limit``, V."""

__all__ = ["BATCH_OUTPUT_SAMPLES", "BOUND_CELLS", "CAMPAIGN_CHUNKS", "CAMPAIGN_SAMPLES", "CONTROL_INSTANTS", "FIXED_STEPS",
           "FRICTION", "IK_SAMPLES", "JOINTS", "MASS_KG", "MIB", "OUTPUT_SAMPLES", "STATE_TUBE", "TOML_BYTES",
           "TOML_DEPTH", "URDF_BYTES", "VERIFY_SAMPLES", "VOLTAGE"]

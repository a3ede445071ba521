"""Shared tolerances and fixtures. Each tolerance says why it is what it is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("robustarm", max_examples=40, deadline=None, derandomize=True)
settings.load_profile("robustarm")

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

# Closed-form algebra evaluated in float64 (a few dozen flops): round-off only.
EXACT = dict(rtol=1e-12, atol=1e-12)
# Central finite differences with h = 1e-5 on O(1)-scaled smooth functions:
# truncation ~h^2 = 1e-10, round-off ~eps/h = 1e-11, times the function scale.
FINITE_DIFFERENCE = dict(rtol=1e-6, atol=1e-6)
FD_STEP = 1e-5
# A Riccati solution from a Schur method on a 2n x 2n problem of condition ~1e4:
# residual relative to the constant term.
RICCATI_RESIDUAL = 1e-10
# Integrator at rtol 1e-7/atol 1e-9 against a closed form or a 1e-12 reference
# over 10 s: global error a few hundred times the local tolerance.
SIMULATION = dict(rtol=0.0, atol=5e-6)
# The convergence requirement for the chapter-4 tracking, rad.
TRACKING_BOUND = 5e-3


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260514)


@pytest.fixture
def seed_spec():
    from robustarm import PoleClusteringSpec

    # Section 4.2 of the dissertation, with r = 0.6 (ERRATA.md).
    return PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1, alpha1=0.1, alpha2=2000.0,
                              epsilon1=0.012, epsilon2=0.0015, r=0.6, Q=1.0)


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last printed digit."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)

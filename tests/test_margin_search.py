"""The guaranteed margin's upper bound on the seed designs (issue 25 §3): within 0.1 % of the certified lower
bound, proved by a scaled-rotation perturbation that is checked here by code independent of margin.py."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import scipy.optimize

from conftest import SCENARIOS, broken_independently
from robustarm import PoleClusteringSpec, design_pole_clustering, guaranteed_margin, load_scenario
from robustarm.pipeline.arm import design_scenario

# Tolerances, and why:
# - TIGHT = 1e-3: what issue 25 §3 requires of upper / lower - 1 (measured: 1.0e-5 on all three designs below, the
#   structured search's first scale above the lower bound).
# - A break must exceed delta by NORM_INFLATION = 1e-6, as the library's own check requires (the norms' bisection
#   tolerance is 1e-9); the independent check below *samples* ||T_xw(jw)||, a lower bound on the norm, so it needs no
#   allowance the other way. (Measured excess of the worst perturbation: 8.7e-4 and 8.7e-6 relative.)
# - NORM_RTOL = 1e-12: ||E||_2 / delta_e recomputed by NumPy's SVD of the same 2 x 2 matrix; rounding is ~1e-16.
TIGHT = 1e-3
NORM_RTOL = 1e-12

# seed_two_link_uncertainty derives delta_e from its [uncertainty] box when it is loaded (a branch and bound stopped
# at its time limit: ~5 s alone, and its result varies run to run). Two derivations on this machine gave these;
# the spec is otherwise the scenario's [controller] (test_uncertainty_spec_is_the_scenario_s below).
UNCERTAINTY_DELTA_E = (3.8583, 3.9871)


def _uncertainty_spec(delta_e: float) -> PoleClusteringSpec:
    return PoleClusteringSpec(n_joints=2, delta_f=1.05 * 0.4 / 1.4, delta_e=delta_e, delta=0.1, alpha1=0.1,
                              alpha2=2000.0, Q=1.0)


DESIGNS = ["seed_two_link"] + [f"seed_two_link_uncertainty, delta_e = {d}" for d in UNCERTAINTY_DELTA_E]


@pytest.fixture(scope="module", params=DESIGNS)
def case(request):
    if request.param == "seed_two_link":
        design = design_scenario(load_scenario("seed_two_link"))  # as `robustarm design` does
    else:
        design = design_pole_clustering(_uncertainty_spec(float(request.param.rsplit("= ", 1)[1])))
    return design, guaranteed_margin(design)


def _rotation_margin(K, spec) -> float:
    """The smallest scale at which scaled rotations break the H-inf bound, in closed form, for ``K = [kp I, kv I]``.

    Every matrix of the loop under ``E = k delta_e R(theta)``, ``F = k delta_f R(phi)`` has the eigenvectors
    ``(1, -+i)``, on which the rotations act as ``e^{+-i theta}``, ``e^{+-i phi}``: two scalar loops
    ``p(s) = s^2 + s ((1 + f) kv - e) + (1 + f) kp`` with ``e = k delta_e e^{i theta}``, ``f = k delta_f e^{i phi}``
    and their conjugates, and ``||T_xw(jw)||_2 = sqrt(1 + w^2) / min |p(jw)|``. Over the phases
    ``min |p(jw)| = |kp - w^2 + j w kv| - k (delta_f |kp + j w kv| + delta_e w)``, so the bound breaks at ``w``
    from ``k = (|kp - w^2 + j w kv| - sqrt(1 + w^2) / delta) / (delta_f |kp + j w kv| + delta_e w)``; the smallest
    over ``w`` is returned (the grid's, refined: every value evaluated is at least that minimum).
    """
    kp, kv = K[0, 0], K[0, 2]

    def scale(w):
        return ((np.abs(kp - w ** 2 + 1j * w * kv) - np.sqrt(1 + w ** 2) / spec.delta)
                / (spec.delta_f * np.abs(kp + 1j * w * kv) + spec.delta_e * w))

    w = np.logspace(-3, 5, 200001)
    i = int(np.argmin(scale(w)))
    out = scipy.optimize.minimize_scalar(scale, bounds=(w[i - 1], w[i + 1]), method="bounded",
                                         options={"xatol": 1e-12})
    return float(min(scale(w[i]), out.fun))


def test_upper_is_within_a_tenth_of_a_percent_of_the_certified_lower_bound(case):
    design, m = case
    assert 1.0 < m.lower <= m.upper < 1.0 / design.spec.delta_f
    assert m.upper / m.lower - 1.0 <= TIGHT
    # the H-inf bound is what binds on all three (its certified scale the least; measured 1.8298, 1.0617, 1.0611)
    assert m.broken_condition == "hinf" and m.lower == m.lower_conditions["hinf"]
    assert not any(p.broken for p in m.points if p.k <= m.lower) and m.points[-1].broken


def test_worst_perturbation_breaks_the_guarantee_independently(case):
    design, m = case
    assert broken_independently(design.K, design.spec, m.worst_E, m.worst_F) == m.broken_condition


def test_worst_perturbation_is_a_scaled_rotation_admitted_from_the_upper_bound(case):
    design, m = case
    spec, E, F = design.spec, m.worst_E, m.worst_F
    ratio_e, ratio_f = np.linalg.norm(E, 2) / spec.delta_e, np.linalg.norm(F, 2) / spec.delta_f
    assert max(ratio_e, ratio_f) == pytest.approx(m.upper, rel=NORM_RTOL)  # upper: the smallest scale admitting it
    assert ratio_e == pytest.approx(ratio_f, rel=NORM_RTOL)  # both on the bound of that scale
    for X, size in ((E, ratio_e * spec.delta_e), (F, ratio_f * spec.delta_f)):
        U = X / size
        assert np.allclose(U @ U.T, np.eye(2), rtol=0.0, atol=NORM_RTOL) and np.linalg.det(U) > 0  # a rotation


def test_both_bounds_agree_with_the_rotation_closed_form(case):
    # The certified lower bound cannot exceed a scale at which rotations break the bound (no tolerance: every
    # value of the closed form evaluated is at least its minimum), and the D-scaled bound is tight on them; the
    # search's upper bound is within TIGHT of that closed form too.
    design, m = case
    K = design.K
    assert np.allclose(K, np.hstack([K[0, 0] * np.eye(2), K[0, 2] * np.eye(2)]), rtol=1e-12, atol=0)
    exact = _rotation_margin(K, design.spec)
    assert m.lower <= exact <= m.lower * (1.0 + TIGHT)
    assert abs(m.upper / exact - 1.0) <= TIGHT


def test_uncertainty_spec_is_the_scenario_s():
    # The pinned spec above is seed_two_link_uncertainty's [controller] with delta_f = bounds_margin * 0.4 / 1.4
    # (the mass range's sound bound, tests/test_uncertainty_bounds.py) and delta_e as derived.
    data = tomllib.loads((SCENARIOS / "seed_two_link_uncertainty.toml").read_text())
    controller, spec = data["controller"], _uncertainty_spec(UNCERTAINTY_DELTA_E[0])
    assert controller["bounds"] == "from_uncertainty" and data["uncertainty"]["mass"] == [0.0, 0.4]
    assert spec.delta_f == pytest.approx(controller["bounds_margin"] * 0.4 / 1.4, rel=1e-15)
    assert {key: controller[key] for key in ("delta", "alpha1", "alpha2", "Q")} == {
        "delta": spec.delta, "alpha1": spec.alpha1, "alpha2": spec.alpha2, "Q": spec.Q}
    assert spec.epsilon1 is None and spec.r is None and "r" not in controller  # the design rule chooses them

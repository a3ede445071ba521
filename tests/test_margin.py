"""The guaranteed margin of a pole-clustering design (issue 13 §4): certified lower bound, found upper bound."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import scipy.linalg

from conftest import broken_independently, closed_loop_by_hand
from robustarm import GuaranteedMargin, PoleClusteringSpec, design_pole_clustering, guaranteed_margin
from robustarm.analysis.margin import lower_bounds
from robustarm.analysis.perturbations import ON_BOUND, default_families, sample_perturbations
from robustarm.errors import InputError, InputTypeError
from robustarm.lti.hinf import hinf_norm
from robustarm.report.figures import png_bytes
from robustarm.report.verification_figures import margin_figure

# The lower bound's H-inf norms are inflated by NORM_INFLATION = 1e-6 over a
# bisection of relative tolerance 1e-9, so the certified k sits at most ~1e-6
# relative below what the exact norms would give; comparisons of it against
# closed forms allow nothing, those of a found perturbation against the bound
# it breaks allow that inflation (the break must exceed the norm's tolerance).


def _seed_spec(**changes) -> PoleClusteringSpec:
    # Section 4.2 of the dissertation, with r = 0.6 (ERRATA.md); as conftest's seed_spec.
    spec = PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1, alpha1=0.1, alpha2=2000.0,
                              epsilon1=0.012, epsilon2=0.0015, r=0.6)
    return dataclasses.replace(spec, **changes)


@pytest.fixture(scope="module")
def seed_design():
    return design_pole_clustering(_seed_spec())


@pytest.fixture(scope="module")
def seed_margin(seed_design):
    return guaranteed_margin(seed_design, seed=0)


def _holds(K, spec, E, F) -> bool:
    Ac, B = closed_loop_by_hand(K, E, F)
    real = np.linalg.eigvals(Ac).real
    return bool(np.all(real < -spec.alpha1) and np.all(real > -spec.alpha2) and hinf_norm(Ac, B) <= spec.delta)


def _scalar_edge_margins(kp, kv, spec) -> dict[str, float]:
    """Exact margins of the strip edges over E = e I, F = f I for K = [kp I, kv I] (also exact for n = 1).

    Each joint's loop is s^2 + a s + b with a = (1 + f) kv - e, b = (1 + f) kp.
    Re s < -alpha1 iff the polynomial in s - alpha1 is Hurwitz: a > 2 alpha1 and
    b - alpha1 a + alpha1^2 > 0; Re s > -alpha2 iff 2 alpha2 - a > 0 and
    alpha2^2 - alpha2 a + b > 0. Each is c0 + c_e e + c_f f > 0 with c0 > 0, broken
    inside the open box |e| < k delta_e, |f| < k delta_f iff k (|c_e| delta_e + |c_f| delta_f) > c0.
    """
    a1, a2 = spec.alpha1, spec.alpha2

    def k(c0, ce, cf):
        return c0 / (abs(ce) * spec.delta_e + abs(cf) * spec.delta_f)

    return {"right edge": min(k(kv - 2 * a1, -1.0, kv), k(kp - a1 * kv + a1 * a1, a1, kp - a1 * kv)),
            "left edge": min(k(2 * a2 - kv, 1.0, -kv), k(a2 * a2 - a2 * kv + kp, a2, kp - a2 * kv))}


# --- the seed design ---------------------------------------------------------------------------


def test_dissertation_design_survives_its_bounds_with_margin(seed_design, seed_margin):
    m = seed_margin
    assert isinstance(m, GuaranteedMargin)
    assert 1.0 <= m.lower <= m.upper <= 1.0 / 0.5
    assert m.lower == min(m.lower_conditions.values())
    # Measured: certified 1.82979 (H-inf), broken at 1.82981 by the scaled rotations E = 73.19 R(-2.5 deg),
    # F = 0.9149 R(180.9 deg): a bracket 1e-5 wide (tests/test_margin_search.py: within 0.1 % on the seed designs).
    assert m.upper - m.lower < 1e-3 * m.lower


def test_strip_edges_are_certified_below_the_scalar_closed_form(seed_design, seed_margin):
    # The seed gain is K = [kp I, kv I]; over E = e I, F = f I the strip margins are a closed form, which
    # bounds the true (all-matrices) margin from above; the certified edges must not exceed it, and the
    # search (which tries the scalar corners) must break the guarantee no later than it, up to the
    # bisection's resolution.
    K = seed_design.K
    assert np.allclose(K, np.hstack([K[0, 0] * np.eye(2), K[0, 2] * np.eye(2)]), rtol=1e-12, atol=0)
    exact = _scalar_edge_margins(K[0, 0], K[0, 2], seed_design.spec)
    assert exact["right edge"] == pytest.approx(1.8495, abs=1e-4)
    for edge in ("right edge", "left edge"):
        assert seed_margin.lower_conditions[edge] <= exact[edge]
    resolution = (2.0 - seed_margin.lower) / 2 ** 4  # default steps = 4 halvings
    assert seed_margin.upper <= min(exact.values()) + resolution
    # And the certified right edge is within 0.1 % of that closed form: the D-scaling is nearly exact here.
    assert seed_margin.lower_conditions["right edge"] >= 0.999 * exact["right edge"]


def test_worst_perturbation_breaks_the_guarantee_at_the_upper_bound(seed_design, seed_margin):
    m, spec = seed_margin, seed_design.spec
    ratio = max(np.linalg.norm(m.worst_E, 2) / spec.delta_e, np.linalg.norm(m.worst_F, 2) / spec.delta_f)
    assert ratio == pytest.approx(m.upper, rel=1e-12)
    assert broken_independently(seed_design.K, spec, m.worst_E, m.worst_F) is not None


def test_nothing_breaks_the_guarantee_at_the_lower_bound(seed_design, seed_margin):
    spec, k = seed_design.spec, seed_margin.lower
    samples = sample_perturbations(2, delta_e=k * spec.delta_e, delta_f=k * spec.delta_f, samples=400, seed=5)
    corners = [(se * ON_BOUND * k * spec.delta_e * np.eye(2), sf * ON_BOUND * k * spec.delta_f * np.eye(2))
               for se in (-1, 1) for sf in (-1, 1)]
    for E, F in corners + [(E, F) for E, F, _ in samples]:
        assert _holds(seed_design.K, spec, E, F)


def test_margin_is_reproducible_json_and_drawn(seed_design, seed_margin):
    data = seed_margin.as_dict()
    json.dumps(data, allow_nan=False)
    assert {"lower", "upper", "worst_E", "worst_F", "method"} <= set(data)
    assert np.array(data["worst_E"]).shape == (2, 2)
    ks = [p["k"] for p in data["points"]]
    assert ks == sorted(ks) and ks[0] == 0.0 and 1.0 in ks
    assert not any(p["broken"] for p in data["points"] if p["k"] <= seed_margin.lower)
    assert png_bytes(margin_figure(seed_margin))[:8] == b"\x89PNG\r\n\x1a\n"


def test_margin_is_deterministic_for_a_seed(seed_design):
    """The margin's adversarial bisection is seeded: the same seed gives the same bracket and breaker (what
    ``robustarm verify --seed`` relies on), and a budget this small still brackets."""
    budget = dict(steps=2, starts=1, max_evaluations=80, hinf_evaluations=20)
    first, second = (guaranteed_margin(seed_design, seed=5, **budget) for _ in range(2))
    assert first.as_dict() == second.as_dict()
    assert first.lower <= first.upper


# --- other designs -----------------------------------------------------------------------------


def _one_joint_design():
    return design_pole_clustering(PoleClusteringSpec(n_joints=1, delta_f=0.3, delta_e=4.0, delta=0.5,
                                                     alpha1=0.5, alpha2=400.0))


def test_one_joint_margin_against_the_closed_form_and_a_dense_grid():
    design = _one_joint_design()
    spec, K = design.spec, design.K
    m = guaranteed_margin(design, seed=3, steps=3)
    exact = _scalar_edge_margins(K[0, 0], K[0, 1], spec)  # exact for one joint: E, F are scalars
    assert m.lower_conditions["right edge"] <= exact["right edge"]
    assert m.lower_conditions["left edge"] <= exact["left edge"]
    assert m.lower <= m.upper <= min(exact.values()) + (1 / spec.delta_f - m.lower) / 2 ** 3
    assert broken_independently(K, spec, m.worst_E, m.worst_F) is not None
    # A 21 x 21 grid of the open box at the certified scale, edges included at ON_BOUND: nothing breaks.
    k = m.lower
    for e in np.linspace(-1, 1, 21) * ON_BOUND * k * spec.delta_e:
        for f in np.linspace(-1, 1, 21) * ON_BOUND * k * spec.delta_f:
            assert _holds(K, spec, np.array([[e]]), np.array([[f]]))
    assert guaranteed_margin(design, seed=3, steps=3).as_dict() == m.as_dict()  # seeded: reproducible


@pytest.mark.parametrize("case", range(3))
def test_random_designs_have_ordered_sound_brackets(case):
    rng = np.random.default_rng(1300 + case)
    n = int(rng.integers(1, 3))
    delta_f, delta_e = rng.uniform(0.1, 0.6), rng.uniform(1.0, 30.0)
    spec = PoleClusteringSpec(n_joints=n, delta_f=delta_f, delta_e=delta_e, delta=rng.uniform(0.05, 1.0),
                              alpha1=rng.uniform(0.0, 2.0), alpha2=rng.uniform(2e3, 5e4), Q=rng.uniform(0.1, 10.0))
    design = design_pole_clustering(spec)
    m = guaranteed_margin(design, seed=case, steps=2, max_evaluations=300, hinf_evaluations=60)
    assert 0.0 < m.lower <= m.upper <= 1.0 / delta_f
    assert broken_independently(design.K, spec, m.worst_E, m.worst_F) is not None
    samples = sample_perturbations(n, delta_e=m.lower * delta_e, delta_f=m.lower * delta_f, samples=100,
                                   seed=case, families=default_families(n))
    assert all(_holds(design.K, spec, E, F) for E, F, _ in samples)


def test_a_loop_already_outside_the_strip_has_no_margin(seed_design):
    # The same gain judged against a strip its slow poles (-0.965) miss: nothing is certified, and the
    # zero perturbation itself breaks the guarantee.
    design = dataclasses.replace(seed_design, spec=_seed_spec(alpha1=2.0))
    m = guaranteed_margin(design)
    assert m.lower == 0.0 and m.upper == 0.0 and m.broken_condition == "right edge"
    assert not np.any(m.worst_E) and not np.any(m.worst_F)
    assert lower_bounds(design.K, design.spec)["right edge"] == 0.0


def test_beyond_one_over_delta_f_the_guarantee_always_breaks(seed_design):
    # F = -I removes all feedback: A_c = A, every pole at 0. With no H-inf requirement to speak of and a
    # strip the gain keeps easily, the search's cap is that perturbation at k = 1/delta_f at the latest.
    m = guaranteed_margin(seed_design, steps=0)
    assert m.upper <= 1.0 / seed_design.spec.delta_f
    Ac, _ = closed_loop_by_hand(seed_design.K, np.zeros((2, 2)), -np.eye(2))
    assert np.allclose(scipy.linalg.eigvals(Ac), 0.0, atol=0.0)


@pytest.mark.parametrize("kwargs, error, message", [
    (dict(design="K"), InputTypeError, "design: expected a PoleClusteringDesign"),
    (dict(seed=-1), InputError, "seed"),
    (dict(steps=1.5), InputError, "steps"),
    (dict(starts=0), InputError, "starts"),
    (dict(max_evaluations=1, starts=2), InputError, "max_evaluations"),
])
def test_margin_rejects_bad_arguments(seed_design, kwargs, error, message):
    design = kwargs.pop("design", seed_design)
    with pytest.raises(error, match=message):
        guaranteed_margin(design, **kwargs)

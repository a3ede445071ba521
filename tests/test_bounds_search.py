"""The bounds' lower values find the worst case (issue 25 §3).

Independent reference: a dense search written here, not the library's: every vertex of the parameter box (each
range at its two ends; viscous and Coulomb friction of each joint independently), the tube's corners (every
angle and rate offset at -tube or +tube), time on a grid, then the best point refined along each angle across the
tube (its faces and inside) and in time on a fine grid; every point evaluated by eq. (4.6)'s one definition,
``_perturbation_terms``, on the :class:`ScaledArm` plant of those parameters. Issue 25's requirement: each
bound's ``lower`` reaches 98 % of the dense search's largest value. ``lower`` is a value attained: its
:class:`WorstPoint` reproduces it (plant, state, reference) to round-off, inside the box and the tube.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import SCENARIOS
from robustarm import ConstantReference, CosineReference, PlanarArm, SeedTwoLinkArm, UncertainArm, uncertainty_bounds
from robustarm.analysis.verification import _perturbation_terms

NAMES = ("delta_f", "delta_e", "delta_w")
REQUIRED = 0.98
"""Issue 25 §3: lower >= 98 % of a dense independent search."""
REPRODUCED = dict(rel=1e-12, abs=1e-12)
"""The worst point evaluated again by the same float64 definition: round-off only."""


class _Dense:
    """The dense search: plants built once per vertex, values by ``_perturbation_terms``."""

    def __init__(self, family: UncertainArm, reference, tube_q: float, tube_qdot: float):
        self.family, self.reference, self.tube_q, self.tube_qdot = family, reference, tube_q, tube_qdot
        self.plants: dict[tuple, object] = {}

    def vertices(self) -> list[np.ndarray]:
        return [np.array(v) for v in itertools.product(*[sorted({lo, hi}) for lo, hi in
                                                         zip(self.family.lower, self.family.upper)])]

    def value(self, t: float, dq, dqd, parameters) -> np.ndarray:
        key = tuple(parameters)
        if key not in self.plants:
            self.plants[key] = self.family.plant(parameters)
        q_d, qd_d, qdd_d = (np.asarray(v, dtype=float) for v in self.reference.evaluate(t))
        E, F, w = _perturbation_terms(self.plants[key], self.family.nominal, q_d + np.asarray(dq),
                                      qd_d + np.asarray(dqd), qd_d, qdd_d)
        return np.array([F, E, w])

    def search(self, times, vertices=None) -> np.ndarray:
        """The largest ``||F||``, ``||E||``, ``||w||`` found: the grid, then each quantity's best refined."""
        n = self.family.n_joints
        vertices = self.vertices() if vertices is None else vertices
        best, where = np.zeros(3), [None] * 3
        corners = list(itertools.product((-1.0, 1.0), repeat=2 * n))
        for t in times:
            for corner in corners:
                dq, dqd = self.tube_q * np.array(corner[:n]), self.tube_qdot * np.array(corner[n:])
                for p in vertices:
                    found = self.value(t, dq, dqd, p)
                    for k in np.flatnonzero(found > best):
                        best[k], where[k] = found[k], (t, dq, dqd, p)
        step = (times[-1] - times[0]) / max(len(times) - 1, 1)
        for k in range(3):   # along each angle across the tube, then in time around the grid's best
            t, dq, dqd, p = where[k]
            for i in range(n):
                for x in np.linspace(-self.tube_q, self.tube_q, 21):
                    trial = dq.copy()
                    trial[i] = x
                    found = self.value(t, trial, dqd, p)[k]
                    if found > best[k]:
                        best[k], dq = found, trial
            for s in np.linspace(max(times[0], t - step), min(times[-1], t + step), 41):
                best[k] = max(best[k], self.value(s, dq, dqd, p)[k])
        return best


def _check(bounds, dense: np.ndarray, family: UncertainArm, reference, tube_q: float, tube_qdot: float):
    for k, name in enumerate(NAMES):
        pair, worst = getattr(bounds, name), bounds.worst[name]
        assert pair.lower >= REQUIRED * dense[k], (name, pair.lower, dense[k])
        assert pair.lower <= pair.upper, name
        q_d, qd_d, qdd_d = (np.asarray(v, dtype=float) for v in reference.evaluate(worst.t))
        assert np.all(np.abs(np.asarray(worst.q) - q_d) <= tube_q * (1 + 1e-12) + 1e-12), name
        assert np.all(np.abs(np.asarray(worst.qdot) - qd_d) <= tube_qdot * (1 + 1e-12) + 1e-12), name
        p = np.array(list(worst.parameters.values()))
        assert np.all(family.lower <= p) and np.all(p <= family.upper), name
        E, F, w = _perturbation_terms(family.plant(p), family.nominal, np.asarray(worst.q), np.asarray(worst.qdot),
                                      qd_d, qdd_d)
        assert (F, E, w)[k] == pytest.approx(pair.lower, **REPRODUCED), name
        # the relative errors the quantity depends on are at their box's ends (the norms are convex in each)
        for key in ("mass", "coriolis", "gravity")[:k + 1]:
            assert worst.parameters[key] in getattr(family, key), (name, key, worst.parameters[key])


SEED_REFERENCE = CosineReference((1.5, 1.0), (1.0, 1.0), (0.5, 1.0))


def test_the_seed_boxs_lower_bounds_reach_the_dense_search():
    """``scenarios/seed_two_link_uncertainty.toml``'s box and tube (the dissertation's arm, 10 s): issue 25 found
    ||E|| 1.29 and ||w|| 5.15 against 1.44 and 6.90 by an independent search."""
    family = UncertainArm(SeedTwoLinkArm(), mass=(0.0, 0.4), coriolis=(-0.2, 0.2), gravity=(-0.2, 0.2))
    bounds = uncertainty_bounds(family, SEED_REFERENCE, 10.0, tube_q=0.5, tube_qdot=2.0, max_cells=50)
    dense = _Dense(family, SEED_REFERENCE, 0.5, 2.0).search(np.linspace(0.0, 10.0, 41))
    assert dense[1] > 1.44 and dense[2] > 6.9     # the independent values, found here too
    _check(bounds, dense, family, SEED_REFERENCE, 0.5, 2.0)


def test_a_planar_box_with_masses_payload_and_friction_reaches_the_dense_search():
    """Per-link masses, a payload (``M^-1`` not affine in them), a Coriolis error, viscous and Coulomb friction on
    each joint, at a set-point held within a tube: every vertex of the box (2^8) at every corner of the tube
    (2^4). The best friction vertex changes with the sign of the rate (the torque's sign): a search flipping one
    coordinate at a time, the rate without its friction, stops short of ||w||'s worst case."""
    family = UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)), masses=((1.9, 2.1), (0.9, 1.1)), payload=(0.0, 0.2),
                          coriolis=(-0.1, 0.1), viscous=(0.0, 0.2), coulomb=(0.0, 0.2))
    reference = ConstantReference((0.3, 1.2))
    bounds = uncertainty_bounds(family, reference, 1.0, tube_q=0.2, tube_qdot=0.5, max_cells=50)
    dense = _Dense(family, reference, 0.2, 0.5).search(np.array([0.0]))
    _check(bounds, dense, family, reference, 0.2, 0.5)
    # a joint's friction torque is extreme with both its coefficients at the same end (both low or both high)
    friction = [bounds.worst["delta_w"].parameters[f"{kind}[{i}]"] for i in range(2) for kind in ("viscous", "coulomb")]
    assert all(v in (0.0, 0.2) for v in friction), friction


def test_the_ur5_circles_lower_bounds_reach_a_dense_search():
    """``scenarios/ur5_circle_uncertainty.toml`` (every range, a Cartesian path; issue 25: ||w|| 79.8 against
    87.8 found independently). 2^15 vertices and 2^12 tube corners are too many to enumerate: the dense search
    takes time on a grid and, at each time, random tube corners and vertices (payload at its ends), then refines
    its best point of each quantity as above and by every single flip of a corner or a parameter's end."""
    import re

    from robustarm.scenario import parse_scenario, read_toml_text

    text = (SCENARIOS / "ur5_circle_uncertainty.toml").read_text()
    text = re.sub(r'(?m)^bounds = "from_uncertainty".*$', "delta_f = 0.5\ndelta_e = 40.0", text)
    text = re.sub(r"(?m)^bounds_margin = .*\n", "", text)
    scenario = parse_scenario(read_toml_text(text, "ur5"), source="ur5")
    u = scenario.uncertainty
    family, reference, t_final = u.family, scenario.reference, scenario.options.t_final
    bounds = uncertainty_bounds(family, reference, t_final, tube_q=u.tube_q, tube_qdot=u.tube_qdot, max_cells=20)
    dense = _Dense(family, reference, u.tube_q, u.tube_qdot)
    rng = np.random.default_rng(7)
    n, lo, hi = family.n_joints, family.lower, family.upper
    best, where = np.zeros(3), [None] * 3
    for t in np.linspace(0.0, t_final, 121):
        for _ in range(6):
            dq = u.tube_q * rng.choice((-1.0, 1.0), n)
            dqd = u.tube_qdot * rng.choice((-1.0, 1.0), n)
            p = np.where(rng.random(len(lo)) < 0.5, lo, hi)
            found = dense.value(t, dq, dqd, p)
            for k in np.flatnonzero(found > best):
                best[k], where[k] = found[k], (t, dq, dqd, p)
    for k in range(3):
        t, dq, dqd, p = where[k]
        for s in np.linspace(max(0.0, t - t_final / 120), min(t_final, t + t_final / 120), 21):
            found = dense.value(s, dq, dqd, p)[k]
            if found > best[k]:
                best[k], t = found, s
        improved = True
        while improved:   # single flips of a tube corner or a parameter's end, while one helps
            improved = False
            for what, i in [("q", i) for i in range(n)] + [("qdot", i) for i in range(n)] + [
                    ("p", i) for i in range(len(lo)) if lo[i] < hi[i]]:
                trial_q, trial_qd, trial_p = dq.copy(), dqd.copy(), p.copy()
                if what == "q":
                    trial_q[i] = -trial_q[i]
                elif what == "qdot":
                    trial_qd[i] = -trial_qd[i]
                else:
                    trial_p[i] = lo[i] + hi[i] - trial_p[i]
                found = dense.value(t, trial_q, trial_qd, trial_p)[k]
                if found > best[k]:
                    best[k], dq, dqd, p, improved = found, trial_q, trial_qd, trial_p, True
    assert best[2] > 87.0      # the independent value, about
    _check(bounds, best, family, reference, u.tube_q, u.tube_qdot)

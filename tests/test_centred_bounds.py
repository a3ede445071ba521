"""The centred form of the perturbation bounds (analysis/centered.py, arm_enclosures' TermJets).

References independent of the enclosure: the arms' own matrices (PlanarArm, SeedTwoLinkArm), central finite
differences of them, and eq. (4.6) evaluated at sampled points by
``verification._perturbation_terms`` on the true plants (``_Problem.exact``).
"""

from __future__ import annotations

import numpy as np
import pytest

import robustarm as ra
from robustarm.analysis import uncertainty as U
from robustarm.analysis.arm_enclosures import planar_jets, seed_jets
from robustarm.analysis.centered import centred_bound
from robustarm.analysis.intervals import Ball
from robustarm.models import PlanarArm, SeedTwoLinkArm
from robustarm.references import CosineReference

H = 1e-6
"""Finite-difference step: central differences of smooth trigonometric terms err by O(H^2) ~ 1e-12 relative,
rounding by O(eps / H) ~ 1e-10; the tolerances below (1e-6 relative) leave a wide margin over both."""


def _fd(f, x, i):
    e = np.zeros_like(x)
    e[i] = H
    return (f(x + e) - f(x - e)) / (2 * H)


def _check_jets_at_points(arm, jets_at, rng):
    n = arm.n_joints
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n)
        T = jets_at(Ball(q[None]), Ball(qd[None]))
        np.testing.assert_allclose(T.M.c[0], arm.mass_matrix(q), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(T.C.c[0], arm.coriolis(q, qd), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(T.N.c[0], arm.gravity(q), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(T.Mc[0], arm.mass_matrix(q), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(T.Cc[0], arm.coriolis(q, qd), rtol=1e-10, atol=1e-10)
        for l in range(n):
            np.testing.assert_allclose(T.Mq.c[0, l], _fd(arm.mass_matrix, q, l), rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(T.Nq.c[0, l], _fd(arm.gravity, q, l), rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(T.Cq.c[0, l], _fd(lambda x: arm.coriolis(x, qd), q, l), rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(T.Cqd.c[0, l], _fd(lambda v: arm.coriolis(q, v), qd, l), rtol=1e-6,
                                       atol=1e-6)


def _check_jets_contain(arm, jets_at, rng, width=0.05):
    """Over small cells every sampled value of the terms and their derivatives lies in the balls."""
    n = arm.n_joints
    for _ in range(3):
        q, qd = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n)
        T = jets_at(Ball(q[None], width), Ball(qd[None], width))
        for _ in range(40):
            x, v = q + rng.uniform(-width, width, n), qd + rng.uniform(-width, width, n)
            pairs = [(T.M, arm.mass_matrix(x)), (T.C, arm.coriolis(x, v)), (T.N, arm.gravity(x))]
            pairs += [(T.Mq[:, l], _fd(arm.mass_matrix, x, l)) for l in range(n)]
            pairs += [(T.Nq[:, l], _fd(arm.gravity, x, l)) for l in range(n)]
            for ball, value in pairs:
                assert np.all(np.abs(value - ball.c[0]) <= ball.r[0] + 1e-6 * (1 + np.abs(value)))


def test_planar_jets_are_the_arms_terms_and_derivatives():
    arm = PlanarArm(masses=(2.0, 10.0, 3.0), lengths=(1.0, 0.8, 0.5)).with_armature((0.1, 0.2, 0.3))
    rng = np.random.default_rng(1)
    at = lambda Q, QD: planar_jets(arm, Q, QD, Ball(np.asarray(arm.masses)[None]), armature=True)  # noqa: E731
    _check_jets_at_points(arm, at, rng)
    _check_jets_contain(arm, at, rng)


def test_seed_jets_are_the_printed_matrices_and_derivatives():
    arm = SeedTwoLinkArm()
    rng = np.random.default_rng(2)
    _check_jets_at_points(arm, lambda Q, QD: seed_jets(arm, Q, QD), rng)
    _check_jets_contain(arm, lambda Q, QD: seed_jets(arm, Q, QD), rng)


def test_centred_bound_is_the_affine_maximum_plus_the_remainder():
    """With D <= VERTICES variables and no remainder the bound is the affine map's exact maximum (at a vertex)."""
    rng = np.random.default_rng(4)
    Gc, J = rng.normal(size=(1, 3, 3)), rng.normal(size=(1, 4, 3, 3))
    radii = rng.uniform(0.1, 1.0, (1, 4))
    bound = centred_bound(Gc, J, np.zeros_like(J), radii)[0]
    signs = np.array(np.meshgrid(*[[-1, 1]] * 4)).reshape(4, -1).T
    exact = max(np.linalg.norm(Gc[0] + np.einsum("d,dab->ab", s * radii[0], J[0]), 2) for s in signs)
    assert bound == pytest.approx(exact, rel=1e-12)
    interior = max(np.linalg.norm(Gc[0] + np.einsum("d,dab->ab", rng.uniform(-1, 1, 4) * radii[0], J[0]), 2)
                   for _ in range(2000))
    assert interior <= bound
    R = np.abs(rng.normal(size=J.shape))
    assert centred_bound(Gc, J, R, radii)[0] == pytest.approx(
        bound + np.linalg.norm((R * radii[0, None, :, None, None]).sum(1)[0], 2), rel=1e-12)


def _problem(family, reference, t_final, tube_q, tube_qdot):
    return U._Problem(family, reference, t_final, tube_q, tube_qdot)


CASES = {
    "seed box": lambda: _problem(U.UncertainArm(SeedTwoLinkArm(), mass=(0.0, 0.4), coriolis=(-0.2, 0.2),
                                                gravity=(-0.2, 0.2)),
                                 CosineReference((1.5, 1.0), (1.0, 1.0), (0.5, 1.0)), 10.0, 0.5, 2.0),
    "planar masses, payload, friction": lambda: _problem(
        U.UncertainArm(PlanarArm(masses=(2.0, 10.0), lengths=(1.0, 0.8)), masses=((1.8, 2.3), (9.0, 11.5)),
                       payload=(0.0, 0.5), viscous=(0.0, 0.3), coulomb=(0.0, 0.5), coriolis=(-0.1, 0.1)),
        CosineReference((1.5, 1.0), (1.0, 1.0), (0.5, 1.0)), 10.0, 0.5, 2.0),
    "planar with rotor inertias, masses and payload": lambda: _problem(
        U.UncertainArm(PlanarArm(masses=(2.0, 1.0), lengths=(0.8, 0.6)).with_armature((0.4, 0.1)),
                       masses=((1.8, 2.2), (0.8, 1.2)), payload=(0.0, 0.3), mass=(0.0, 0.2)),
        CosineReference((0.5, 0.3), (1.0, 2.0), (0.2, 0.9)), 3.0, 0.2, 0.5),
    "seed with rotor inertias": lambda: _problem(
        U.UncertainArm(SeedTwoLinkArm().with_armature((1.0, 0.5)), mass=(0.0, 0.4), coriolis=(-0.2, 0.2)),
        CosineReference((1.5, 1.0), (1.0, 1.0), (0.5, 1.0)), 10.0, 0.5, 2.0),
    "planar three links, wrapping tube": lambda: _problem(
        U.UncertainArm(PlanarArm(masses=(1.0, 2.0, 0.5), lengths=(0.5, 0.4, 0.3)), mass=(-0.1, 0.2),
                       masses=((0.9, 1.1), (1.8, 2.2), (0.4, 0.6))),
        CosineReference((0.3, 0.2, 0.1), (1.0, 2.0, 3.0), (0.0, 0.5, 0.2)), 3.0, 3.5, 1.0),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_centred_bounds_are_never_exceeded_by_dense_sampling(case):
    """Small random cells (each dimension a tenth to a hundredth of the root box's): no sampled point of a cell
    (interior, corners) has a larger ||F||, ||E||, ||w|| than the cell's upper bound."""
    problem = CASES[case]()
    lo, hi = problem.root
    rng = np.random.default_rng(5)
    for w in (0.1, 0.03, 0.01):
        centre = lo + (hi - lo) * rng.random((6, len(lo)))
        a, b = np.maximum(lo, centre - 0.5 * w * (hi - lo)), np.minimum(hi, centre + 0.5 * w * (hi - lo))
        ups = problem.enclose(a, b)[:, :3]
        for i in range(len(a)):
            points = [a[i] + (b[i] - a[i]) * rng.random(len(a[i])) for _ in range(60)]
            points += [np.where(rng.random(len(a[i])) < 0.5, a[i], b[i]) for _ in range(60)]
            found = np.max([problem.exact(z) for z in points], axis=0)
            assert np.all(found <= ups[i]), (case, w, found, ups[i])


def test_centred_form_excess_is_a_fraction_of_the_first_order_enclosures():
    """On the dissertation's box, over cells ever smaller (time, angles, rates; the relative errors kept whole, as
    the branch and bound keeps them), the excess of ||E||'s and ||w||'s upper bounds over the cells' sampled maxima
    is at most a third of the first-order enclosure's (``_inverse_bound``'s alone) and falls by more than 2 per
    halving. (Not by 4: the centred form is taken over the box of the angles and rates a time cell reaches, whose
    corners the tube's sheared cell does not reach: that part of the excess is of the first order.)"""
    problem = CASES["seed box"]()
    lo, hi = problem.root
    n = problem.n
    rng = np.random.default_rng(3)
    centre = lo + (hi - lo) * rng.random(len(lo))
    first_order = lambda a, b, k: U._Problem.enclose(problem, a, b, (k,))  # noqa: E731
    for k in (1, 2):
        excess = []
        for w in (0.0125, 0.00625, 0.003125):
            a, b = np.maximum(lo, centre - 0.5 * w * (hi - lo)), np.minimum(hi, centre + 0.5 * w * (hi - lo))
            first = 1 + 2 * n
            a[first:first + 3], b[first:first + 3] = lo[first:first + 3], hi[first:first + 3]
            up = problem.enclose(a[None], b[None], (k,))[0, k]
            object.__setattr__(problem, "_centred", lambda *x: (np.full((1, 1), np.inf), np.zeros(1)))
            try:
                old = first_order(a[None], b[None], k)[0, k]
            finally:
                object.__delattr__(problem, "_centred")
            points = [np.where(rng.random(len(a)) < 0.5, a, b) for _ in range(400)]
            points += [a + (b - a) * rng.random(len(a)) for _ in range(400)]
            found = max(problem.exact(z)[k] for z in points)
            assert found <= up < old
            assert up - found <= (old - found) / 3.0, (k, w, up, old, found)
            excess.append(up - found)
        assert excess[0] / excess[1] > 2.0 and excess[1] / excess[2] > 2.0, (k, excess)


def test_dissertation_box_bounds_are_tighter_than_the_first_order_enclosure():
    """The dissertation's box over its tube with 20,000 cells per bound: ||E|| <= 2.5 and ||w|| <= 20 (the
    first-order enclosure reached 3.80 and 28.8 with 40,000), and never below the lower bounds found."""
    problem = CASES["seed box"]()
    b = U.uncertainty_bounds(problem.family, problem.reference, 10.0, tube_q=0.5, tube_qdot=2.0, max_cells=20000,
                             time_limit=None, samples=100)
    assert b.delta_e.lower <= b.delta_e.upper <= 2.5
    assert b.delta_w.lower <= b.delta_w.upper <= 20.0


def test_a_planar_plant_with_link_masses_keeps_the_rotor_inertias():
    """The true plant at a point of a per-link mass box is the planar arm of those masses with the nominal's rotor
    inertias (the enclosures put them on M's diagonal: the plant must too)."""
    family = U.UncertainArm(PlanarArm((2.0, 1.0), (0.8, 0.6)).with_armature((0.4, 0.1)),
                            masses=((1.8, 2.2), (0.8, 1.2)))
    q = np.array([0.3, 0.7])
    expected = PlanarArm((1.8, 0.8), (0.8, 0.6)).with_armature((0.4, 0.1)).mass_matrix(q)
    np.testing.assert_allclose(family.plant(family.lower).mass_matrix(q), expected, rtol=1e-12)

"""Inertial-parameter sets of every arm (issue 25 §1): per-body boxes, an ellipsoid, their plants and enclosures.

Independent references: Pinocchio's own URDF parser (a link's inertial data edited in the URDF text, which
Pinocchio merges into its joint's body itself), ``pin.SE3.act`` on ``pin.Inertia``, Pinocchio's ``crba``,
``computeCoriolisMatrix`` and ``computeGeneralizedGravity`` of an arm with the bodies changed, the compiled
engine's lowering (``lower_pinocchio``), SciPy's chi-squared quantile, and dense sampling of the boxes.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import ROOT, run_cli, write_scenario

BODIES_SCENARIO = ROOT / "tests" / "data" / "ur5_circle_bodies.toml"
"""Per-link boxes on the UR5's circle: test data, not shipped, until the bounds enclose a chain's body sets."""
from robustarm import DhChain, DhLink, PinocchioArm, PlanarArm, SeedTwoLinkArm, UncertainArm
from robustarm.analysis.arm_enclosures import SerialTerms, inertial_parameters
from robustarm.analysis.intervals import Ball
from robustarm.errors import InputError
from robustarm.models import inertial
from robustarm.models.inertial import BodyBox, InertialEllipsoid

pin = pytest.importorskip("pinocchio")

EXACT = 1e-12
"""Relative: the same sums evaluated in another order (rotations, parallel axes), a few roundings each."""

BASIS = 1e-10
"""Relative, the basis terms against Pinocchio at points: the Christoffel symbols come from differences of the
regressor (polarisation, a cancellation of ~1e-14 of the terms' size), far below this."""

URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base_link"><inertial><mass value="3.0"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="3"/>
  </joint>
  <link name="link1"><inertial><origin xyz="0.1 0.02 0.0" rpy="0.1 0.2 0.3"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0.0" iyy="0.02" iyz="0.002" izz="0.015"/></inertial></link>
  <joint name="fix1" type="fixed"><parent link="link1"/><child link="link1b"/>
    <origin xyz="0.2 0.05 0.0" rpy="0.3 0.2 0.1"/></joint>
  <link name="link1b"><inertial>LINK1B</inertial></link>
  <joint name="j2" type="revolute"><parent link="link1b"/><child link="link2"/>
    <origin xyz="0.3 0 0" rpy="1.2 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="3"/>
  </joint>
  <link name="link2"><inertial>LINK2</inertial></link>
  <joint name="fix2" type="fixed"><parent link="link2"/><child link="tool"/><origin xyz="0.3 0 0"/></joint>
  <link name="tool"/>
</robot>
"""
"""Two revolute joints; ``link1b`` fixed to ``link1`` at an offset and a turn (merged into joint 1's body)."""

LINK1B = '<origin xyz="0.05 -0.01 0.02" rpy="0.0 0.4 0.0"/><mass value="0.5"/>' \
         '<inertia ixx="0.004" ixy="0.0005" ixz="0.0001" iyy="0.005" iyz="0.0" izz="0.006"/>'
LINK2 = '<origin xyz="0.15 0 0"/><mass value="2.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>'


def _inertial_xml(mass, com, diagonal) -> str:
    return (f'<origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/><mass value="{mass!r}"/><inertia ixx="{diagonal[0]!r}" '
            f'ixy="0" ixz="0" iyy="{diagonal[1]!r}" iyz="0" izz="{diagonal[2]!r}"/>')


def _urdf_arm(link1b: str = LINK1B, link2: str = LINK2) -> PinocchioArm:
    return PinocchioArm._from_urdf_text(URDF.replace("LINK1B", link1b).replace("LINK2", link2), "two.urdf", None,
                                        None, ())


def _dh_arm(inertia=(0.002, 0.01, 0.01)) -> PinocchioArm:
    """A revolute-prismatic-revolute DH chain with an armature: every branch of the lowering."""
    links = (DhLink(a=0.3, alpha=np.pi / 2, d=0.2, mass=3.0, com=(0.1, 0.0, 0.05), inertia=(0.02, 0.03, 0.04),
                    armature=0.01),
             DhLink(a=0.0, alpha=-np.pi / 2, d=0.4, joint="prismatic", mass=2.0, com=(0.0, 0.05, -0.1),
                    inertia=(0.01, 0.01, 0.02)),
             DhLink(a=0.25, alpha=0.3, d=0.0, theta=0.4, mass=1.0, com=(0.12, 0.0, 0.0), inertia=inertia))
    return PinocchioArm.from_dh(DhChain(links))


def _random_body(rng, mass=(0.5, 3.0)) -> np.ndarray:
    """Physical standard parameters: an inertia ``tr(S) E - S`` of a random second moment ``S >= 0``."""
    A = rng.normal(size=(3, 3))
    S = 0.01 * A @ A.T
    return inertial.standard_parameters(rng.uniform(*mass), 0.1 * rng.normal(size=3), np.trace(S) * np.eye(3) - S)


def _terms(arm, q, qdot):
    return arm.mass_matrix(q), arm.coriolis(q, qdot), arm.gravity(q)


# --- the parameters and their frames ---------------------------------------------------------------------------


def test_the_standard_parameters_and_their_transform_are_pinocchios():
    rng = np.random.default_rng(0)
    for _ in range(5):
        pi = _random_body(rng)
        m, c, I_c = inertial.com_form(pi)
        body = pin.Inertia(m, c, I_c)
        np.testing.assert_allclose(body.toDynamicParameters(), pi, rtol=0, atol=EXACT)
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3)), rng.normal(size=3))
        moved = inertial.transform_matrix(placement.rotation, placement.translation) @ pi
        np.testing.assert_allclose(moved, placement.act(body).toDynamicParameters(), rtol=0, atol=EXACT * 10)
        back = inertial.transform_matrix(placement.inverse().rotation, placement.inverse().translation) @ moved
        np.testing.assert_allclose(back, pi, rtol=0, atol=EXACT * 10)
        assert inertial.physical_failure(pi) is None
        assert np.linalg.eigvalsh(inertial.pseudo_inertia(pi))[0] > 0


@pytest.mark.parametrize("pi, says", [
    (inertial.standard_parameters(0.0, (0, 0, 0), np.eye(3)), "mass 0 kg is not > 0"),
    (inertial.standard_parameters(-1.0, (0, 0, 0), np.eye(3)), "mass -1 kg is not > 0"),
    (inertial.standard_parameters(1.0, (0.1, 0, 0), np.diag([1.0, 1.0, -0.1])), "not positive semidefinite"),
    (inertial.standard_parameters(1.0, (0, 0.2, 0), np.diag([0.01, 0.01, 0.05])), "triangle inequality"),
])
def test_a_non_physical_body_says_what_fails(pi, says):
    assert says in inertial.physical_failure(pi)
    assert np.linalg.eigvalsh(inertial.pseudo_inertia(pi))[0] < 0 or pi[0] <= 0


def test_a_urdf_arms_bodies_are_its_links_in_their_own_frames():
    """A moving joint's link is its body less the links fixed to it; a fixed link is its own URDF inertial
    (in the link frame, the inertial origin's rotation applied)."""
    arm = _urdf_arm()
    bodies = {b.name: b for b in arm.bodies()}
    assert list(bodies) == ["link1", "link1b", "link2", "tool"]       # base_link is the base's: no joint moves it
    assert [bodies[k].joint for k in bodies] == [0, 0, 1, 1]
    turn = pin.rpy.rpyToMatrix(0.0, 0.4, 0.0)
    inertia = np.array([[0.004, 0.0005, 0.0001], [0.0005, 0.005, 0.0], [0.0001, 0.0, 0.006]])
    expected = inertial.standard_parameters(0.5, (0.05, -0.01, 0.02), turn @ inertia @ turn.T)
    np.testing.assert_allclose(bodies["link1b"].parameters, expected, rtol=0, atol=EXACT)
    m, c, _ = inertial.com_form(bodies["link1"].parameters)
    assert m == pytest.approx(1.0, abs=EXACT) and np.allclose(c, (0.1, 0.02, 0.0), atol=EXACT)
    assert bodies["tool"].parameters[0] == 0.0
    # the joint's body is its links moved to its frame, what the engine lowers
    total = sum(bodies[k].to_joint @ np.array(bodies[k].parameters) for k in ("link1", "link1b"))
    np.testing.assert_allclose(total, arm.parameters()[:10], rtol=0, atol=EXACT)


def test_a_dh_arms_bodies_are_its_links_by_index():
    arm = _dh_arm()
    bodies = arm.bodies()
    assert [b.name for b in bodies] == ["1", "2", "3"] and [b.joint for b in bodies] == [0, 1, 2]
    m, c, I_c = inertial.com_form(bodies[2].parameters)
    assert m == pytest.approx(1.0) and np.allclose(c, (0.12, 0.0, 0.0), atol=EXACT)
    np.testing.assert_allclose(I_c, np.diag([0.002, 0.01, 0.01]), rtol=0, atol=EXACT)


def test_replacing_a_merged_links_parameters_is_the_urdf_with_those_parameters():
    """The link fixed to joint 1 (``link1b``) and joint 2's own link changed, against Pinocchio's parse of the URDF
    text with those inertials: the transform of a merged link into its parent joint's body."""
    arm = _urdf_arm()
    new = {"link1b": ((0.03, 0.02, -0.01), 0.8, (0.004, 0.005, 0.006)),
           "link2": ((0.12, 0.01, 0.0), 2.6, (0.02, 0.025, 0.03))}
    changed = arm.with_body_parameters({k: inertial.standard_parameters(m, c, np.diag(d)) for k, (c, m, d) in new.items()})
    reference = _urdf_arm(*(_inertial_xml(m, c, d) for c, m, d in new.values()))
    rng = np.random.default_rng(1)
    for _ in range(4):
        q, qdot = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        for ours, theirs in zip(_terms(changed, q, qdot), _terms(reference, q, qdot)):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=EXACT * max(1.0, np.abs(theirs).max()))
    for b, r in zip(changed.bodies(), reference.bodies()):     # the merged link's own inertia is replaced too
        np.testing.assert_allclose(b.parameters, r.parameters, rtol=0, atol=EXACT)
    import pickle

    again = pickle.loads(pickle.dumps(changed))
    np.testing.assert_array_equal(again.mass_matrix(q), changed.mass_matrix(q))
    assert set(changed.provenance()["bodies"]) == {"link1b", "link2"}
    with pytest.raises(InputError, match=r"parameters\['link2'\]: expected a physical body.*mass 0 kg"):
        arm.with_body_parameters({"link2": np.zeros(10)})
    with pytest.raises(InputError, match=r"expected names of the arm's bodies \(link1, link1b, link2, tool\), got 'elbow'"):
        arm.with_body_parameters({"elbow": np.zeros(10)})


# --- per-body boxes on DH and URDF arms ------------------------------------------------------------------------


def test_the_parameters_of_body_boxes_and_their_plant():
    """Names and ranges (omitted keys fixed at the nominal value); the plant at a point is the URDF with that
    member's inertials, payload and friction on top as before."""
    arm = _urdf_arm()
    family = UncertainArm(arm, mass=(-0.1, 0.1), viscous=(0.0, 0.2), bodies=(
        {"name": "link1b", "mass": (0.4, 0.6), "com": ((0.0, 0.1), (-0.02, 0.0), (0.0, 0.05))},
        BodyBox("link2", inertia=(0.9, 1.2))))
    names = family.parameter_names
    assert names[:8] == ("mass", "coriolis", "gravity", "payload", "viscous[0]", "viscous[1]", "coulomb[0]",
                         "coulomb[1]")
    assert names[family.inertial_slice] == tuple(f"{b}.{k}" for b in ("link1b", "link2") for k in inertial.BOX_COORDINATES)
    lo, hi = family.lower[family.inertial_slice], family.upper[family.inertial_slice]
    np.testing.assert_allclose(lo[:5], [0.4, 0.0, -0.02, 0.0, 1.0])
    np.testing.assert_allclose(hi[:5], [0.6, 0.1, 0.0, 0.05, 1.0])
    np.testing.assert_allclose(lo[5:], hi[5:] - [0, 0, 0, 0, 0.3], atol=EXACT)   # link2: its mass and com fixed
    np.testing.assert_allclose(lo[5:9], [2.0, 0.15, 0.0, 0.0], atol=EXACT)
    assert family.inertial.joints == (0, 1) and not family.scaled_only
    p = 0.5 * (family.lower + family.upper)
    p[family.inertial_slice] = [0.55, 0.07, -0.01, 0.03, 1.0, 2.0, 0.15, 0.0, 0.0, 1.1]
    p[0], p[4] = 0.05, 0.1
    plant = family.plant(p)
    assert plant.mass_error == 0.05 and plant.viscous == (0.1, 0.1)
    # link1b: its centre of mass (the URDF's inertial origin) and mass moved, its inertia about the centre of mass
    # (the URDF's, under the inertial origin's rotation) kept; link2: its inertia scaled by 1.1
    expected = _urdf_arm(LINK1B.replace('xyz="0.05 -0.01 0.02"', 'xyz="0.07 -0.01 0.03"').replace(
        'value="0.5"', 'value="0.55"'), _inertial_xml(2.0, (0.15, 0.0, 0.0), (0.022, 0.033, 0.033)))
    q, qdot = np.array([0.4, -1.1]), np.array([0.7, -0.3])
    for ours, theirs in zip(_terms(plant.loaded, q, qdot), _terms(expected, q, qdot)):
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=EXACT * max(1.0, np.abs(theirs).max()))
    np.testing.assert_allclose(plant.mass_matrix(q), 1.05 * expected.mass_matrix(q), rtol=1e-12)
    record = family.as_dict()
    assert record["bodies"][0] == {"name": "link1b", "mass": [0.4, 0.6], "com": [[0.0, 0.1], [-0.02, 0.0], [0.0, 0.05]],
                                   "inertia": None}
    assert record["ellipsoid"] is None and record["note"] is None and record["mass"] == [-0.1, 0.1]


def test_a_dh_arms_boxes_by_index_and_the_joint_bodies_are_the_engines():
    """Integer or string indices name a DH link; the joint bodies of a member are what the compiled engine lowers
    from its plant."""
    from robustarm.simulation.compiled import serial

    arm = _dh_arm()
    family = UncertainArm(arm, bodies=({"name": 3, "mass": (0.8, 1.2), "com": ((0.1, 0.14), (-0.01, 0.01),
                                                                              (-0.01, 0.01)), "inertia": (0.5, 2.0)},
                                       {"name": "1", "mass": (2.5, 3.5)}))
    assert family.parameter_names[family.inertial_slice][:2] == ("3.mass", "3.com_x")
    assert family.inertial.joints == (0, 2)
    rng = np.random.default_rng(2)
    lo, hi = family.lower, family.upper
    for _ in range(3):
        p = lo + (hi - lo) * rng.random(len(lo))
        params, _ = serial.lower_pinocchio(family.plant(p).loaded)
        blocks = params[:3 * serial.BLOCK].reshape(3, serial.BLOCK)
        lowered = np.concatenate([blocks[:, [serial._MASS]], blocks[:, serial._FIRST:serial._FIRST + 3],
                                  inertial.six_entries(blocks[:, serial._INERTIA:serial._INERTIA + 9].reshape(-1, 3, 3))], 1)
        ours = family.inertial.joint_parameters(p[family.inertial_slice])
        np.testing.assert_allclose(ours, lowered[[0, 2]], rtol=0, atol=EXACT)


def test_the_enclosure_of_the_joint_bodies_holds_every_sampled_member():
    """Random sub-boxes of a box set on both joints of the URDF arm (a merged link among them) and of an
    ellipsoid: every member at dense random points and corners is inside the balls; at a point they are exact."""
    arm = _urdf_arm()
    mean = np.concatenate([arm.bodies()[0].parameters])
    cov = np.diag(np.abs(mean) * 1e-3 + 1e-6) ** 2 * 4.0
    family = UncertainArm(arm, bodies=(
        {"name": "link1b", "mass": (0.4, 0.6), "com": ((0.0, 0.1), (-0.02, 0.02), (0.0, 0.05)), "inertia": (0.8, 1.5)},
        {"name": "link2", "mass": (1.5, 2.5), "com": ((0.1, 0.2), (-0.05, 0.05), (-0.05, 0.05))}),
        ellipsoid={"bodies": ["link1"], "mean": mean.tolist(), "covariance": cov.tolist()})
    sets = family.inertial
    assert sets.physical
    lo0, hi0 = sets.lower, sets.upper
    rng = np.random.default_rng(3)
    K = 12
    a, b = lo0 + (hi0 - lo0) * rng.random((K, len(lo0))), lo0 + (hi0 - lo0) * rng.random((K, len(lo0)))
    a[:2], b[:2] = lo0, hi0                                  # the whole box, twice
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ball = inertial_parameters(sets, lo, hi)
    assert ball.shape == (K, 2, 10)
    worst = 0.0
    for k in range(K):
        for j in range(60):
            pick = rng.random(len(lo0)) if j % 2 else (rng.random(len(lo0)) < 0.5).astype(float)
            pi = sets.joint_parameters(lo[k] + (hi[k] - lo[k]) * pick)
            worst = max(worst, float((np.abs(pi - ball.c[k]) - ball.r[k]).max()))
    assert worst <= EXACT
    point = 0.5 * (lo0 + hi0)
    exact = inertial_parameters(sets, point, point)
    assert np.abs(exact.r).max() <= EXACT
    np.testing.assert_allclose(exact.c[0], sets.joint_parameters(point), rtol=0, atol=EXACT)


# --- the ellipsoid --------------------------------------------------------------------------------------------


def _ellipsoid_family(scale: float):
    arm = _dh_arm()
    mean = np.concatenate([arm.bodies()[0].parameters, arm.bodies()[2].parameters])   # link 2 is flat: singular
    rng = np.random.default_rng(4)
    A = rng.normal(size=(20, 20))
    cov = scale * (A @ A.T / 20 + np.eye(20)) * np.outer(np.abs(mean) + 1e-6, np.abs(mean) + 1e-6)
    return arm, UncertainArm(arm, ellipsoid=InertialEllipsoid(("1", 3), tuple(mean), tuple(map(tuple, cov)), 0.9))


def test_the_ellipsoids_coordinates_radius_and_members():
    from scipy.stats import chi2

    arm, family = _ellipsoid_family(1e-5)
    sets, ellipsoid = family.inertial, family.ellipsoid
    r = ellipsoid.radius
    assert r ** 2 == pytest.approx(chi2.ppf(0.9, 20), rel=1e-12) and ellipsoid.bodies == ("1", "3")
    assert family.parameter_names[family.inertial_slice] == tuple(f"ellipsoid.u{k}" for k in range(20))
    np.testing.assert_array_equal(family.upper[family.inertial_slice], r)
    np.testing.assert_array_equal(family.lower[family.inertial_slice], -r)
    assert sets.physical and family.notes == ()
    rng = np.random.default_rng(5)
    pi0, T = sets.affine()
    for _ in range(20):
        u = rng.uniform(-r, r, 20)                              # mostly outside the ball: onto its sphere
        member = sets.body_parameters(u)
        pi = np.concatenate([member["1"], member["3"]])
        assert ellipsoid.contains(pi * (1 - 1e-12) + ellipsoid.mean_vector * 1e-12)
        d = np.linalg.solve(ellipsoid.factor, pi - ellipsoid.mean_vector)
        assert np.linalg.norm(d) == pytest.approx(min(np.linalg.norm(u), r), rel=1e-9)
        moved = u * min(1.0, r / np.linalg.norm(u))
        np.testing.assert_allclose(sets.joint_parameters(u).ravel(), pi0 + T @ moved, rtol=0, atol=EXACT)
    inside = 0.3 * r * np.ones(20) / np.sqrt(20)
    plant = family.plant(np.concatenate([np.zeros(len(family.lower) - 20), inside]))
    pi = ellipsoid.mean_vector + ellipsoid.factor @ inside
    expected = arm.with_body_parameters({"1": pi[:10], "3": pi[10:]})
    q = np.array([0.3, 0.1, -0.5])
    np.testing.assert_allclose(plant.mass_matrix(q), expected.mass_matrix(q), rtol=0, atol=EXACT)
    assert family.as_dict()["ellipsoid"]["radius"] == r


def test_an_ellipsoid_with_non_physical_members_is_kept_with_a_note_and_its_plants_are_physical():
    _, family = _ellipsoid_family(1.0)
    sets = family.inertial
    assert not sets.physical and len(family.notes) == 1
    assert family.notes[0].endswith("the bounds cover all of it, the worst-case search only physical members")
    assert "contains non-physical parameters" in family.notes[0] and family.as_dict()["note"] == family.notes[0]
    rng = np.random.default_rng(6)
    r = sets.radius
    for _ in range(20):
        member = sets.body_parameters(rng.uniform(-r, r, 20))
        assert all(inertial.physical_failure(pi) is None for pi in member.values())
    # the enclosure covers the whole ball's members along every segment from the mean
    lo, hi = np.full((1, 20), -r), np.full((1, 20), r)
    ball = inertial_parameters(sets, lo, hi)
    for _ in range(20):
        pi = sets.joint_parameters(rng.uniform(-r, r, 20))
        assert (np.abs(pi - ball.c[0]) <= ball.r[0] + EXACT).all()


# --- a planar arm's bodies are its masses ----------------------------------------------------------------------


def test_a_planar_arms_body_mass_is_its_masses_entry():
    arm = PlanarArm((2.0, 1.0, 0.5), (0.8, 0.6, 0.4))
    by_body = UncertainArm(arm, mass=(-0.1, 0.1), bodies=({"name": 2, "mass": (0.8, 1.3)}, {"name": "3"}))
    by_masses = UncertainArm(arm, mass=(-0.1, 0.1), masses=((2.0, 2.0), (0.8, 1.3), (0.5, 0.5)))
    assert by_body == by_masses and by_body.bodies == () and by_body.inertial is None
    assert by_body.parameter_names == by_masses.parameter_names
    np.testing.assert_array_equal(by_body.lower, by_masses.lower)
    p = 0.5 * (by_body.lower + by_body.upper)
    np.testing.assert_array_equal(by_body.plant(p).mass_matrix(np.ones(3)), by_masses.plant(p).mass_matrix(np.ones(3)))
    assert by_body.as_dict() == by_masses.as_dict()
    assert UncertainArm(arm, bodies=({"name": 1},)).masses is None    # a body without a mass changes nothing


# --- refusals ---------------------------------------------------------------------------------------------------

PLANAR = PlanarArm((2.0, 1.0), (0.8, 0.6))


@pytest.mark.parametrize("arm, options, message", [
    (lambda: PLANAR, {"bodies": [{"name": 1, "com": [[0, 1]] * 3}]},
     r"body\[0\]\.com: a planar arm's links are point masses at their tips \(no centre of mass to move\)"),
    (lambda: PLANAR, {"bodies": [{"name": 2, "inertia": [0.9, 1.1]}]},
     r"body\[0\]\.inertia: a planar arm's links are point masses .*no rotational inertia to scale"),
    (lambda: PLANAR, {"masses": [[1, 3], [1, 2]], "bodies": [{"name": 1, "mass": [1, 2]}]},
     r"body\[0\]\.mass: link 1's mass range is also given by masses"),
    (lambda: PLANAR, {"bodies": [{"name": 3, "mass": [1, 2]}]},
     r"body\[0\]\.name: expected one of the planar arm's links 1, 2 \(the 1-based .*got '3'"),
    (lambda: PLANAR, {"bodies": [{"name": 1, "mass": [1, 2]}, {"name": "1"}]}, r"body\[1\]\.name: link '1' is listed twice"),
    (lambda: PLANAR, {"ellipsoid": {"bodies": [1], "mean": [1.0] + [0.0] * 9, "covariance": np.eye(10).tolist()}},
     r"ellipsoid: a planar arm's links are point masses"),
    (lambda: SeedTwoLinkArm(), {"bodies": [{"name": 1, "mass": [1, 2]}]},
     r"body: the seed 2-link model has printed matrices.*use a planar arm of its geometry"),
    (lambda: SeedTwoLinkArm(), {"ellipsoid": {"bodies": [1], "mean": [1.0] + [0.0] * 9,
                                             "covariance": np.eye(10).tolist()}}, r"ellipsoid: the seed 2-link model"),
    (_urdf_arm, {"bodies": [{"name": "elbow", "mass": [1, 2]}]},
     r"body\[0\]\.name: expected one of the arm's bodies link1, link1b, link2, tool \(.*got 'elbow'"),
    (_urdf_arm, {"bodies": [{"name": "link2"}, {"name": "link2", "mass": [1, 2]}]},
     r"body\[1\]\.name: body 'link2' is listed twice \(also as body\[0\]\.name\)"),
    (_urdf_arm, {"bodies": [{"name": "link2", "mass": [0.0, 2.0]}]}, r"body\[0\]\.mass: expected numbers > 0"),
    (_urdf_arm, {"bodies": [{"name": "link2", "inertia": [-1.0, 2.0]}]}, r"body\[0\]\.inertia: expected numbers > 0"),
    (_urdf_arm, {"bodies": [{"name": "link2", "mass": [2.0, 1.0]}]}, r"body\[0\]\.mass: expected lo <= hi"),
    (_urdf_arm, {"bodies": [{"name": "link2", "com": [[0, 1], [0, 1]]}]}, r"body\[0\]\.com: expected three ranges"),
    (_urdf_arm, {"bodies": [{"name": "tool", "com": [[0, 0.1]] * 3}]},
     r"body\[0\] \(tool\): its nominal mass 0 kg is not physical \(> 0\): give mass"),
    (_urdf_arm, {"bodies": [{"name": "link2", "masss": [1, 2]}]}, r"body\[0\]: unknown key 'masss'"),
    (lambda: _dh_arm(inertia=(0.01, 0.01, 0.05)), {"bodies": [{"name": 3, "mass": [0.5, 1.0]}]},
     r"body\[0\] \(3\): its nominal body is not physical: the principal moments .* violate the triangle inequality"),
    (_urdf_arm, {"bodies": [{"name": "link2"}], "ellipsoid": {"bodies": ["link2"], "mean": [1.0] + [0.0] * 9,
                                                             "covariance": np.eye(10).tolist()}},
     r"ellipsoid\.bodies\[0\]: body 'link2' is listed twice \(also as body\[0\]\.name\)"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] + [0.0] * 9, "covariance": np.eye(10).tolist()}},
     r"ellipsoid\.mean: body 'link2' \(bodies\[0\]\) is not physical at the mean: its pseudo-inertia is singular"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [-1.0] + [0.1] * 9, "covariance": np.eye(10).tolist()}},
     r"ellipsoid\.mean: body 'link2' \(bodies\[0\]\) is not physical at the mean: mass -1 kg is not > 0"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] * 10, "covariance": np.eye(9).tolist()}},
     r"ellipsoid\.covariance: expected a 10 x 10 matrix \(10 parameters per body\), got shape \(9, 9\)"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] * 10,
                               "covariance": (np.eye(10) + np.triu(np.ones((10, 10)), 1)).tolist()}},
     r"ellipsoid\.covariance: expected a symmetric matrix"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] * 10, "covariance": (-np.eye(10)).tolist()}},
     r"ellipsoid\.covariance: expected a positive definite matrix"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] * 10, "covariance": np.eye(10).tolist(),
                               "confidence": 1.0}}, r"ellipsoid\.confidence: expected a number in \(0, 1\)"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2"], "mean": [1.0] * 9, "covariance": np.eye(10).tolist()}},
     r"ellipsoid\.mean: expected 10 entries"),
    (_urdf_arm, {"ellipsoid": {"bodies": ["link2", "link2"], "mean": [1.0] * 20, "covariance": np.eye(20).tolist()}},
     r"ellipsoid\.bodies: expected distinct bodies, got 'link2' twice"),
])
def test_every_refusal_names_the_key_and_what_fails(arm, options, message):
    with pytest.raises(InputError, match=message):
        UncertainArm(arm(), **options)


def test_an_arm_without_bodies_refuses_a_set():
    from robustarm.models.slotine_li import SlotineLiTwoLinkArm

    with pytest.raises(InputError, match=r"body: inertial-parameter sets need the bodies of a planar, DH or URDF arm"):
        UncertainArm(SlotineLiTwoLinkArm(), bodies=[{"name": 1, "mass": [1, 2]}])


def test_the_bounds_of_a_chains_body_boxes_are_never_exceeded_by_dense_sampling():
    """A URDF arm with one link's mass, centre of mass and inertia in a box: finite bounds, and no sampled plant and
    state of the box and the tube (interior points, corners) exceeds them (eq. 4.6 evaluated on each plant,
    built by ``UncertainArm.plant`` through Pinocchio)."""
    from robustarm import QuinticReference, uncertainty_bounds
    from robustarm.analysis.uncertainty import _Problem

    family = UncertainArm(_urdf_arm(), bodies=[{"name": "link2", "mass": [1.8, 2.2],
                                                 "com": [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]],
                                                 "inertia": [0.9, 1.1]}])
    reference = QuinticReference((0.0, 0.0), (0.3, 0.2), 1.0)
    bounds = uncertainty_bounds(family, reference, 1.0, tube_q=0.02, tube_qdot=0.05, max_cells=400, time_limit=None,
                                samples=50)
    problem = _Problem(family, reference, 1.0, 0.02, 0.05)
    lo, hi = problem.root
    rng = np.random.default_rng(7)
    points = [lo + (hi - lo) * rng.random(len(lo)) for _ in range(150)]
    points += [np.where(rng.random(len(lo)) < 0.5, lo, hi) for _ in range(150)]
    found = np.max([problem.exact(z) for z in points], axis=0)
    for k, name in enumerate(("delta_f", "delta_e", "delta_w")):
        pair = getattr(bounds, name)
        assert np.isfinite(pair.upper), name
        assert found[k] <= pair.upper and pair.lower <= pair.upper, (name, found[k], pair)
    # the body's range is felt: a heavier link's F is not zero
    assert bounds.delta_f.lower > 0.0


# --- the basis terms (part 5 c) ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name, joints", [("ur5", range(6)), ("dh", (0, 2)), ("urdf", (1,))])
def test_the_basis_terms_at_points_are_pinocchios_terms_of_those_bodies(name, joints):
    """``sum_b pi_b basis_b`` of the listed joints plus the other joints' own terms (their basis times the
    nominal's, and the armature) is Pinocchio's M, C, N of the arm whose listed joints' bodies are ``pi``."""
    arm = {"ur5": lambda: PinocchioArm.from_robot("ur5"), "dh": _dh_arm, "urdf": _urdf_arm}[name]()
    n, rng = arm.n_joints, np.random.default_rng(7)
    joints = tuple(joints)
    q, qdot = rng.uniform(-2.0, 2.0, (4, n)), rng.uniform(-1.5, 1.5, (4, n))
    basis = SerialTerms(arm).basis_terms(Ball(q), Ball(qdot), range(n))
    assert basis[0].shape == (10 * n, 4, n, n) and basis[2].shape == (10 * n, 4, n)
    assert all(np.abs(x.r).max() == 0.0 for x in basis)
    nominal = arm.parameters()[:10 * n].reshape(n, 10)
    new = nominal.copy()
    bodies = arm.bodies()
    change = {}
    for j in joints:   # the joint's own (first) body replaced: the joint's whole body becomes pi_j
        pi_j = _random_body(rng)
        body = next(b for b in bodies if b.joint == j)
        own = np.array(body.parameters) + body.from_joint @ (pi_j - nominal[j])
        change[body.name] = own
        new[j] = pi_j
    changed = arm.with_body_parameters(change)
    armature = np.diag(np.asarray(arm.model.armature))
    for k in range(4):
        ours = [np.einsum("b,b...->...", new.ravel(), x.c[:, k]) for x in basis]
        ours[0] = ours[0] + armature
        for mine, theirs in zip(ours, _terms(changed, q[k], qdot[k])):
            assert np.abs(mine - theirs).max() <= BASIS * max(1.0, np.abs(theirs).max())
    subset = SerialTerms(arm).basis_terms(Ball(q), Ball(qdot), joints)
    columns = np.concatenate([np.arange(10 * j, 10 * j + 10) for j in joints])
    for mine, full in zip(subset, basis):
        np.testing.assert_array_equal(mine.c, full.c[columns])


def test_the_basis_terms_over_cells_hold_every_sampled_point():
    """Small cells of the UR5: Pinocchio's terms of a random set of bodies at random points and corners of each
    cell lie in ``sum_b pi_b basis_b`` enclosed (each product of a ball and a number)."""
    arm = PinocchioArm.from_robot("ur5")
    n, rng = 6, np.random.default_rng(8)
    centre_q, centre_qd = rng.uniform(-2.5, 2.5, (4, n)), rng.uniform(-1.0, 1.0, (4, n))
    radius_q = 0.01 * rng.uniform(0.2, 1.0, (4, n))
    basis = SerialTerms(arm).basis_terms(Ball(centre_q, radius_q), Ball(centre_qd, 0.2), range(n))
    pis = np.array([_random_body(rng) for _ in range(n)])
    changed = arm.with_body_parameters({b.name: b.from_joint @ pis[b.joint] for b in arm.bodies()[:n]})
    weights = pis.ravel()
    for k in range(4):
        centres = [np.einsum("b,b...->...", weights, x.c[:, k]) for x in basis]
        radii = [np.einsum("b,b...->...", np.abs(weights), x.r[:, k]) for x in basis]
        for j in range(30):
            pick = rng.random(n) if j % 2 else (rng.random(n) < 0.5).astype(float)
            q = centre_q[k] + radius_q[k] * (2.0 * pick - 1.0)
            qdot = centre_qd[k] + 0.2 * (2.0 * rng.random(n) - 1.0)
            for c, r, exact in zip(centres, radii, _terms(changed, q, qdot)):
                assert (np.abs(exact - c) - r).max() <= 1e-9 * max(1.0, np.abs(exact).max())


def test_the_basis_refuses_joints_the_arm_has_not():
    with pytest.raises(InputError, match=r"joints: expected distinct joint indices in \[0, 3\), got \[0, 3\]"):
        SerialTerms(_dh_arm()).basis_terms(Ball(np.zeros((1, 3))), Ball(np.zeros((1, 3))), (0, 3))


# --- the scenario ------------------------------------------------------------------------------------------------

def _bodies_scenario(tmp_path, change: tuple[str, str] = ("", "")):
    """The shipped ``ur5_circle_bodies.toml`` holding still (a constant reference: no path to solve) with given
    bounds (nothing derived), ``change`` made to its text."""
    text = (BODIES_SCENARIO).read_text()
    text = re.sub(r"(?ms)^\[reference\].*?(?=^\[initial\])",
                  '[reference]\ntype = "constant"\nvalue = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]\n\n', text)
    text = re.sub(r'(?m)^bounds = "from_uncertainty".*$', "delta_f = 0.5\ndelta_e = 40.0", text)
    text = re.sub(r"(?m)^bounds_margin = .*\n", "", text)
    assert change[0] in text
    return write_scenario(tmp_path, text.replace(*change))


def test_a_scenarios_bodies_and_ellipsoid_are_parsed(tmp_path):
    from robustarm import load_scenario

    family = load_scenario(_bodies_scenario(tmp_path)).uncertainty.family
    assert [b.name for b in family.bodies] == [b.name for b in PinocchioArm.from_robot("ur5").bodies()[:6]]
    assert family.bodies[2].com == ((-0.01, 0.01), (-0.01, 0.01), (0.24, 0.26)) and family.bodies[1].inertia is None
    assert family.inertial.joints == tuple(range(6)) and len(family.parameter_names[family.inertial_slice]) == 30
    mean = inertial.standard_parameters(0.2, (0.0, 0.01, 0.0), np.diag([1e-4, 2e-4, 2e-4]))   # a tool on ee_link
    ellipsoid = (f"[uncertainty.ellipsoid]\nbodies = [\"ee_link\"]\nmean = {mean.tolist()}\n"
                 f"covariance = {(np.eye(10) * 1e-12).tolist()}\nconfidence = 0.95\n\n[controller]")
    family = load_scenario(_bodies_scenario(tmp_path, ("[controller]", ellipsoid))).uncertainty.family
    assert family.ellipsoid.confidence == 0.95 and family.ellipsoid.bodies == ("ee_link",)
    assert family.inertial.joints == tuple(range(6)) and family.parameter_names[-1] == "ellipsoid.u9"


@pytest.mark.parametrize("change, message", [
    (('name = "shoulder_link"', 'name = "elbow"'),
     r"\[uncertainty\] body\[0\]\.name: expected one of the arm's bodies shoulder_link, upper_arm_link, "
     r"forearm_link, wrist_1_link, wrist_2_link, wrist_3_link, ee_link, tool0 \(.*\), got 'elbow'$"),
    (("mass = [7.5537, 9.2323]", "mass = [7.5537, 9.2323]\ninertia = 1.1"),
     r"\[uncertainty.body\[1\]\] inertia: expected list, got 1.1"),
    (("mass = [7.5537, 9.2323]", "mass = [7.5537, 9.2323]\nmas = [1, 2]"), r"\[uncertainty.body\[1\]\]: unknown key 'mas'"),
    (("mass = [7.5537, 9.2323]", "mass = [7.5537, 0.9]"), r"\[uncertainty\] body\[1\]\.mass: expected lo <= hi"),
    (('[[uncertainty.body]]\nname = "upper_arm_link"', "[[uncertainty.body]]\ninertia = [1, 2]"),
     r"\[uncertainty.body\[1\]\] name: missing required key"),
    (("[controller]", "[uncertainty.ellipsoid]\nbodies = [\"ee_link\"]\nmean = [1.0]\n\n[controller]"),
     r"\[uncertainty.ellipsoid\] covariance: missing required key"),
])
def test_a_bad_body_is_one_line_naming_the_key_and_exit_2(tmp_path, capsys, change, message):
    code, out, err = run_cli(capsys, "bounds", _bodies_scenario(tmp_path, change))
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and re.search(message, err.strip()), err


def test_the_shipped_bodies_scenario_holds_each_moving_links_box():
    """Its [uncertainty] as parsed (not derived: the bounds of a serial set are refused until they are enclosed)."""
    import tomllib

    from robustarm.scenario._tables import Table
    from robustarm.scenario.uncertainty import parse_uncertainty

    document = tomllib.loads((BODIES_SCENARIO).read_text())
    arm = PinocchioArm.from_robot("ur5")
    settings = parse_uncertainty(Table("ur5_circle_bodies.toml", "uncertainty", document["uncertainty"]), arm)
    family = settings.family
    assert family.inertial.joints == tuple(range(6)) and (settings.tube_q, settings.tube_qdot) == (0.02, 0.1)
    for box, body in zip(family.bodies, arm.bodies()):
        m, c, _ = inertial.com_form(body.parameters)
        assert box.name == body.name and box.mass == pytest.approx((0.9 * m, 1.1 * m), rel=1e-6)
        assert np.allclose(box.com, np.stack([c - 0.01, c + 0.01], 1), atol=1e-12) and box.inertia is None
    assert document["controller"]["bounds"] == "from_uncertainty"

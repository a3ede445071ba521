"""bench/mujoco_peer.py: MuJoCo's UR5 from robustarm's URDF is Pinocchio's arm, and its actuators are joint PD."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from conftest import ROOT

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")
sys.path.insert(0, str(ROOT / "bench"))
import mujoco_peer  # noqa: E402

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])


@pytest.fixture(scope="module")
def ur5():
    from robustarm.models.robots import robot_urdf_path
    from robustarm.models import PinocchioArm

    return PinocchioArm.from_robot("ur5"), mujoco_peer.pd_model(robot_urdf_path("ur5"), 200.0, 20.0)


def test_mujoco_ur5_has_pinocchios_joints_mass_matrix_and_gravity(ur5):
    arm, model = ur5
    assert mujoco_peer.joint_names(model) == list(arm.model.names)[1:]
    assert model.opt.timestep == 1e-3 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    for q in (Q0, np.zeros(6), np.linspace(-1.0, 1.0, 6)):
        np.testing.assert_allclose(mujoco_peer.mass_matrix(model, q), arm.mass_matrix(q), atol=1e-12)
        data = mujoco.MjData(model)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.qfrc_bias, arm.gravity(q), atol=1e-10)   # at rest: gravity only


def test_the_actuators_are_joint_pd_to_the_control(ur5):
    _, model = ur5
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.ctrl[:] = Q0, np.linspace(0.1, 0.6, 6), Q0 + 0.3
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.actuator_force, 200.0 * 0.3 - 20.0 * data.qvel, atol=1e-12)
    state = mujoco_peer.rollout(model, Q0, Q0 + 0.3, 0.01, nbatch=2)
    assert state.shape[:2] == (2, 10) and np.array_equal(state[0], state[1])

"""The MuJoCo peer row: ``mujoco.rollout`` on the same UR5 URDF robustarm loads, under a joint PD law.

The URDF of ``example-robot-data`` (the file :func:`robustarm.models.robots.robot_urdf_path` names) loses its
meshes, collision shapes and ROS tags; MuJoCo compiles the rest (links, joints, inertias) with gravity
9.81 m/s^2 along -z, a 1 ms step, its RK4 integrator and contacts disabled. One ``general`` actuator per joint,
gain ``kp`` on the control and affine bias ``-kp q - kd qdot``, is ``tau = kp (q_d - q) - kd qdot`` with the
set-point ``q_d`` as the (constant) control. Optional: the bench skips the row when ``mujoco`` does not import.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np

DROPPED = ("visual", "collision", "transmission", "gazebo")


def mesh_free_urdf(path: str) -> str:
    """The URDF at ``path`` without meshes, collision shapes or ROS tags, with a ``<mujoco>`` compiler tag."""
    root = ElementTree.parse(path).getroot()
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag in DROPPED:
                parent.remove(child)
    compiler = ElementTree.SubElement(ElementTree.SubElement(root, "mujoco"), "compiler")
    compiler.attrib.update(discardvisual="true", balanceinertia="false", angle="radian")
    return ElementTree.tostring(root, encoding="unicode")


def pd_model(path: str, kp: float, kd: float, *, timestep: float = 1e-3):
    """The MuJoCo model of the URDF at ``path``, one PD actuator per hinge, RK4, no contacts, joint limits or
    actuator-force clamps."""
    import mujoco

    spec = mujoco.MjSpec.from_string(mesh_free_urdf(path))
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, -9.81]
    # no contacts and no joint-limit constraints: the engine's arm has neither
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    for joint in spec.joints:
        # MuJoCo's URDF import turns each <limit effort> into a joint actuator-force clamp (150 / 28 N m on the
        # UR5): the engine's law has no torque limit here, so neither may the peer's
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act = spec.add_actuator()
        act.name, act.target, act.trntype = f"pd_{joint.name}", joint.name, mujoco.mjtTrn.mjTRN_JOINT
        act.gaintype, act.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[0] = kp
        act.biasprm[:3] = [0.0, -kp, -kd]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    return spec.compile()


def joint_names(model) -> list[str]:
    import mujoco

    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]


def mass_matrix(model, q) -> np.ndarray:
    """MuJoCo's joint-space inertia matrix at ``q`` (mj_forward, then mj_fullM)."""
    import mujoco

    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)              # MuJoCo >= 3.3: from mjData
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)           # earlier: from the sparse qM
    return M


def rollout(model, q0, q_goal, t_final: float, *, nbatch: int = 1):
    """``mujoco.rollout.rollout`` from rest at ``q0`` holding the control ``q_goal``; states (nbatch, nstep, nstate)."""
    import mujoco
    from mujoco import rollout as mj_rollout

    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.qvel[:] = 0.0
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    nstep = int(round(t_final / model.opt.timestep))
    control = np.broadcast_to(np.asarray(q_goal, dtype=float), (nbatch, nstep, model.nu))
    state, _ = mj_rollout.rollout(model, data, np.tile(state0, (nbatch, 1)), np.ascontiguousarray(control))
    return state

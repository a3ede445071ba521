"""A UR5 from example-robot-data, a Cartesian circle, and the robust pole-clustering law.

Run: ``python examples/general_arms.py`` (writes nothing; prints what it finds).
"""

import numpy as np

import robustarm as ra

ur5 = ra.PinocchioArm.from_robot("ur5")  # Pinocchio model of the URDF; tool0 is the end effector
q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
pose = ra.forward_kinematics(ur5, q0)
print("tool0 at", pose[:3, 3].round(4), "m")

target = pose[:3, 3] + [0.0, 0.05, 0.0]
ik = ra.inverse_kinematics(ur5, target, q0=q0)
print("IK to 5 cm along y:", ik.status, "position error", f"{ik.position_error:.1e} m")

circle = ra.CirclePath.starting_at(pose[:3, 3], center=pose[:3, 3] + [0.0, 0.0, 0.1], normal=(1.0, 0.0, 0.0),
                                   duration=4.0)
reference = ra.TaskSpaceReference(ur5, circle, q0, orientation="hold")

spec = ra.PoleClusteringSpec(n_joints=6, delta_f=0.5, delta_e=40.0, delta=0.1, alpha1=0.1, alpha2=2000.0,
                             epsilon1=0.012, epsilon2=0.0015, r=0.6)
design = ra.design_pole_clustering(spec)
law = ra.ComputedTorqueLaw(ur5, design.K)
true_arm = ra.ScaledArm(ur5, mass_error=0.4, coriolis_error=0.2, gravity_error=0.2)
run = ra.simulate(true_arm, law, reference, q0, np.zeros(6), ra.SimulationOptions(t_final=5.0))
metrics = ra.tracking_metrics(run, settle_time=1.0)
tip = np.array([ra.forward_kinematics(ur5, q)[:3, 3] for q in run.q])
tip_ref = np.array([ra.forward_kinematics(ur5, q)[:3, 3] for q in run.q_ref])
print("certificate holds:", design.certificate.holds, "| run:", run.status)
print(f"max |e| after 1 s: {max(metrics.max_error_after_settle):.2e} rad; "
      f"max tip deviation {np.max(np.linalg.norm(tip - tip_ref, axis=1)) * 1000:.2f} mm; "
      f"peak torque {max(metrics.peak_torque):.1f} N m")

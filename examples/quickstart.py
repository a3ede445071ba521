"""The README's Python example, run by the test suite (plots off)."""

import robustarm as ra

spec = ra.PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1,
                             alpha1=0.1, alpha2=2000.0,
                             epsilon1=0.012, epsilon2=0.0015, r=0.6)
design = ra.design_pole_clustering(spec)
print("K =", design.K.round(4).tolist())
print("poles =", design.closed_loop_poles.real.round(4).tolist())
print("certified:", design.certificate.holds)
print("python-control:", type(design.closed_loop()).__name__)

nominal = ra.PlanarArm(masses=(2.0, 10.0), lengths=(1.0, 1.0))
true_arm = ra.ScaledArm(nominal, mass_error=0.4, coriolis_error=0.2, gravity_error=0.2)
law = ra.ComputedTorqueLaw(nominal, design.K)
reference = ra.CosineReference(amplitude=(1.5, 1.0), omega=(1.0, 1.0), offset=(0.5, 1.0))
run = ra.simulate(true_arm, law, reference, q0=[-2.0, -2.0], qdot0=[0.0, 0.0],
                  options=ra.SimulationOptions(t_final=10.0, torque_limit=(5e4, 5e4)))
metrics = ra.tracking_metrics(run, settle_time=8.0)
print("status:", run.status, "max |e| after 8 s:", [f"{e:.2e}" for e in metrics.max_error_after_settle])
assert run.ok and max(metrics.max_error_after_settle) < 5e-3

# A single motor-driven joint (chapters 2-3), as in the README.
from robustarm.models import chapter2_printed_plant, ctms_motor  # noqa: E402

gains = ra.tune_ultimate(chapter2_printed_plant(), "ziegler_nichols")
pid = ra.PidController(gains=gains, derivative_filter=100.0, output_limit=12.0, anti_windup="back_calculation")
step = ra.simulate_pid_loop(chapter2_printed_plant(), pid, 3.141592653589793, t_final=30.0)
overshoot = ra.step_metrics(step.t, step.y, step.u, 3.141592653589793).overshoot_percent
print(f"Ku = {gains.Ku:.4g}, Tu = {gains.Tu:.4g} s, overshoot {overshoot:.3g} %")
motor = ctms_motor().state_space()
sf = ra.place_state_feedback(motor.A, motor.B, motor.C, [-10.0, -10.0, -10.0])
print("K =", sf.K.ravel(), "stable after rounding K:", sf.rounding_sensitivity.stable)
assert 15 < overshoot < 25 and not sf.rounding_sensitivity.stable

"""Closed-loop simulation of an arm under a control law, with an adaptive solver.

The integrator is one of SciPy's ``OdeSolver`` classes driven step by step,
so a run that diverges or runs away in cost stops with what it computed and a
status, rather than hanging or filling arrays with NaN. The default, Radau
(implicit, order 5), copes with the robust design's fast pole near -985 rad/s.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.integrate

from .. import _validate
from ..errors import Status
from ..control.computed_torque import ControlLaw, StatefulControlLaw
from ..models.manipulator import ArmModel, forward_dynamics, validate_arm
from ..trajectories import Reference

METHODS = {
    "Radau": scipy.integrate.Radau,
    "BDF": scipy.integrate.BDF,
    "LSODA": scipy.integrate.LSODA,
    "RK45": scipy.integrate.RK45,
    "DOP853": scipy.integrate.DOP853,
}
"""Solvers by name; Radau, BDF and LSODA are stiff-capable."""

SUCCESS, DIVERGED, MAX_EVALUATIONS, SOLVER_FAILED = (Status.SUCCESS, Status.DIVERGED, Status.MAX_EVALUATIONS,
                                                     Status.SOLVER_FAILED)

_TAKES_JACOBIAN = ("Radau", "BDF")
"""Solvers given :func:`_forward_difference_jacobian` instead of SciPy's ``num_jac``."""


def _forward_difference_jacobian(fun, t: float, y: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``d fun / d y`` at ``(t, y)`` by forward differences, ``f = fun(t, y)``.

    Column ``j`` uses the step ``sqrt(eps max(1e-5, |y_j|))`` of Hairer and
    Wanner's RADAU5: fixed by the state, so it never grows. SciPy's
    ``num_jac`` (Radau's and BDF's default) instead multiplies a column's
    step by 10 at every Jacobian evaluation while the column's difference
    stays at round-off level, without bound; a column that is identically
    zero never stops growing. A stateful law has such columns -- e.g. the
    Slotine-Li estimate of a parameter the regressor never sees (a UR5's
    first-body mass: Pinocchio's regressor columns 0-8 are zero) -- and the
    probe ``y_j + step`` then leaves the divergence bound (1e6 after 15
    Jacobians) or overflows, stopping a run whose solution is smooth.
    """
    step = np.sqrt(np.finfo(float).eps * np.maximum(1e-5, np.abs(y)))
    step = (y + step) - y  # the increment actually applied
    jac = np.empty((f.size, y.size))
    for j in range(y.size):
        probe = y.copy()
        probe[j] += step[j]
        jac[:, j] = (fun(t, probe) - f) / step[j]
    return jac


@dataclass(frozen=True)
class SimulationOptions:
    """How to integrate.

    Parameters
    ----------
    t_final : float
        End time, s (> 0).
    output_dt : float
        Sampling interval of the returned arrays, s (> 0, <= t_final).
    rtol, atol : float
        Solver tolerances on the state ``[q; qdot]``.
    method : str
        A key of :data:`METHODS`.
    torque_limit : sequence of float or None
        Per-joint actuator limit, N m (> 0); torques are clipped to +/- limit.
    divergence_bound : float
        The run stops as diverged once any ``|q|`` or ``|qdot|`` exceeds this.
    max_rhs_evaluations : int
        The run stops once the solver has used this many right-hand sides.
    """

    t_final: float
    output_dt: float = 0.01
    rtol: float = 1e-7
    atol: float = 1e-9
    method: str = "Radau"
    torque_limit: tuple[float, ...] | None = None
    divergence_bound: float = 1e6
    max_rhs_evaluations: int = 2_000_000

    def __post_init__(self) -> None:
        t_final = _validate.positive_number("t_final", self.t_final)
        dt = _validate.positive_number("output_dt", self.output_dt)
        if dt > t_final:
            raise ValueError(f"output_dt: expected a number <= t_final = {t_final:g}, got {dt!r}")
        _validate.number_in("rtol", self.rtol, 0.0, 1.0)
        _validate.positive_number("atol", self.atol)
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {sorted(METHODS)}, got {self.method!r}")
        if self.torque_limit is not None:
            object.__setattr__(self, "torque_limit",
                               tuple(_validate.positive_vector("torque_limit", self.torque_limit).tolist()))
        _validate.positive_number("divergence_bound", self.divergence_bound)
        if isinstance(self.max_rhs_evaluations, bool) or not isinstance(self.max_rhs_evaluations, int) \
                or self.max_rhs_evaluations < 1:
            raise ValueError(f"max_rhs_evaluations: expected an integer >= 1, got {self.max_rhs_evaluations!r}")

    def output_times(self) -> np.ndarray:
        count = int(np.floor(self.t_final / self.output_dt + 1e-9)) + 1
        return np.arange(count) * self.output_dt


@dataclass(frozen=True)
class SimulationResult:
    """A closed-loop run sampled every ``output_dt``.

    Arrays have one row per sample (up to where the run stopped). ``status``
    is ``"success"``, ``"diverged"``, ``"max_evaluations"`` or
    ``"solver_failed"`` (a :class:`~robustarm.errors.Status`); ``message`` says
    more. ``tau`` is the applied torque, ``tau_command`` the law's before the
    torque limit; ``saturated`` is, per joint, the fraction of samples at which
    the torque limit was active.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    q_ref: np.ndarray
    qdot_ref: np.ndarray
    tau: np.ndarray
    status: str
    message: str
    rhs_evaluations: int
    saturated: np.ndarray
    options: SimulationOptions
    controller_state: np.ndarray | None = None
    tau_command: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.controller_state is None:
            object.__setattr__(self, "controller_state", np.zeros((len(self.t), 0)))
        if self.tau_command is None:
            object.__setattr__(self, "tau_command", self.tau)

    @property
    def ok(self) -> bool:
        return self.status == SUCCESS

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``e = q_d - q``, rad."""
        return self.q_ref - self.q


def sample_dense(solver, t_out: np.ndarray, states: np.ndarray, filled: int) -> int:
    """Write ``solver``'s dense output at the ``t_out`` it has passed since ``filled``; the new count filled."""
    upto = int(np.searchsorted(t_out, solver.t, side="right"))
    if upto > filled:
        states[filled:upto] = solver.dense_output()(t_out[filled:upto]).T
    return max(filled, upto)


class _Stop(Exception):
    pass


def _check_n(name: str, obj, n: int) -> None:
    if obj.n_joints != n:
        raise ValueError(f"{name}: expected {n} joints (the plant's), got {obj.n_joints}")


def simulate(plant: ArmModel, law: ControlLaw, reference: Reference, q0, qdot0,
             options: SimulationOptions) -> SimulationResult:
    """Simulate ``plant`` driven by ``law`` tracking ``reference``.

    Parameters
    ----------
    plant : ArmModel
        The true arm.
    law : ControlLaw or StatefulControlLaw
        E.g. :class:`~robustarm.control.ComputedTorqueLaw` on a nominal model;
        a stateful law's state is integrated with the arm's (and counted in
        the divergence bound).
    reference : Reference
    q0, qdot0 : array_like, rad and rad/s
        Initial state.
    options : SimulationOptions

    Returns
    -------
    SimulationResult
        With ``status`` other than ``"success"`` if the run stopped early; a
        :class:`RuntimeWarning` is not raised, the status is the report.
    """
    validate_arm("plant", plant)
    n = plant.n_joints
    _check_n("law", law, n)
    _check_n("reference", reference, n)
    q0 = _validate.state_vector("q0", q0, n)
    qdot0 = _validate.state_vector("qdot0", qdot0, n)
    limit = None if options.torque_limit is None else np.asarray(options.torque_limit)
    if limit is not None and limit.shape != (n,):
        raise ValueError(f"torque_limit: expected {n} entries, got {limit.shape[0]}")

    stateful = isinstance(law, StatefulControlLaw)
    z0 = np.asarray(law.initial_state(), dtype=float).reshape(-1) if stateful else np.zeros(0)
    if stateful and z0.shape != (law.n_states,):
        raise ValueError(f"law: initial_state() has {z0.size} entries, expected n_states = {law.n_states}")

    def command_and_rate(t, y):
        q, qdot = y[:n], y[n:2 * n]
        if stateful:
            return law.torque_and_rate(t, q, qdot, *reference.evaluate(t), y[2 * n:])
        return law.torque(t, q, qdot, *reference.evaluate(t)), z0

    def torque_and_rate(t, y):
        tau, zdot = command_and_rate(t, y)
        return (tau if limit is None else np.clip(tau, -limit, limit)), zdot

    evaluations = 0
    last = [None, None, None]  # t, y, rhs(t, y) of the latest evaluation

    def rhs(t, y):
        nonlocal evaluations
        evaluations += 1
        if evaluations > options.max_rhs_evaluations:
            raise _Stop(MAX_EVALUATIONS, f"stopped after {options.max_rhs_evaluations} right-hand-side evaluations")
        if not np.all(np.isfinite(y)) or np.max(np.abs(y)) > options.divergence_bound:
            raise _Stop(DIVERGED, f"state left |x| <= {options.divergence_bound:g} near t = {t:.6g} s")
        tau, zdot = torque_and_rate(t, y)
        value = np.concatenate([y[n:2 * n], forward_dynamics(plant, y[:n], y[n:2 * n], tau), zdot])
        last[:] = t, np.array(y, dtype=float), value.copy()
        return value

    def jacobian(t, y):
        # Radau and BDF ask for J at the state they just evaluated; reuse that value.
        y = np.asarray(y, dtype=float)
        if last[0] == t and np.array_equal(last[1], y):
            f = last[2]
        else:
            f = rhs(t, y)
        return _forward_difference_jacobian(rhs, t, y, f)

    t_out = options.output_times()
    states = np.empty((len(t_out), 2 * n + z0.size))
    states[0] = np.concatenate([q0, qdot0, z0])
    filled, status, message = 1, SUCCESS, "reached t_final"
    try:
        extra = {"jac": jacobian} if options.method in _TAKES_JACOBIAN else {}
        solver = METHODS[options.method](rhs, 0.0, states[0].copy(), options.t_final,
                                         rtol=options.rtol, atol=options.atol, **extra)
        while solver.status == "running":
            failure = solver.step()
            if solver.status == "failed":
                status, message = SOLVER_FAILED, f"{options.method} failed near t = {solver.t:.6g} s: {failure}"
                break
            filled = sample_dense(solver, t_out, states, filled)
            if not np.all(np.isfinite(solver.y)) or np.max(np.abs(solver.y)) > options.divergence_bound:
                raise _Stop(DIVERGED, f"state left |x| <= {options.divergence_bound:g} near t = {solver.t:.6g} s")
    except _Stop as stop:
        status, message = stop.args
    except (ValueError, np.linalg.LinAlgError) as exc:
        status, message = SOLVER_FAILED, f"{type(exc).__name__}: {exc}"
    states = states[:filled]
    t_out = t_out[:filled]
    finite = np.all(np.isfinite(states), axis=1) & (np.max(np.abs(states), axis=1) <= options.divergence_bound)
    if not np.all(finite):
        keep = int(np.argmin(finite))
        states, t_out = states[:keep], t_out[:keep]
    q_ref, qdot_ref, _ = reference.evaluate(t_out)
    q_ref, qdot_ref = q_ref.reshape(len(t_out), n), qdot_ref.reshape(len(t_out), n)
    command = np.array([command_and_rate(t, y)[0] for t, y in zip(t_out, states)]).reshape(len(t_out), n)
    tau = command if limit is None else np.clip(command, -limit, limit)
    if limit is None or len(t_out) == 0:
        saturated = np.zeros(n)
    else:
        saturated = np.mean(np.abs(tau) >= limit * (1 - 1e-12), axis=0)
    return SimulationResult(t=t_out, q=states[:, :n], qdot=states[:, n:2 * n], q_ref=q_ref, qdot_ref=qdot_ref,
                            tau=tau, status=status, message=message, rhs_evaluations=evaluations,
                            saturated=saturated, options=options, controller_state=states[:, 2 * n:],
                            tau_command=command)


def replace_options(options: SimulationOptions, **changes) -> SimulationOptions:
    """``dataclasses.replace`` for options, re-validated."""
    return dataclasses.replace(options, **changes)

"""Compiled, batched closed-loop simulation: many perturbed plants under one law.

The closed loop of :mod:`robustarm.simulate.closed_loop` (true arm, computed
torque + error feedback on the nominal model, reference, torque saturation)
run by numba kernels (:mod:`._kernels`) over a batch of plant members in
parallel, with extras the reference path lacks: payload at the last tip
(planar arms), viscous and Coulomb friction in the true plant, a sampled
controller with zero-order hold, and seeded measurement noise.

The adaptive SciPy path stays the accuracy reference; the tests compare.

Example
-------
>>> import robustarm as ra
>>> from robustarm.simulate.batched import batch_from_scenario, simulate_batch
>>> scenario = ra.load_scenario("scenarios/seed_two_link.toml")   # doctest: +SKIP
>>> result = simulate_batch(batch_from_scenario(scenario), method="rk4", dt=2.5e-4)  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..models.manipulator import ScaledArm
from ..models.planar import PlanarArm
from ..models.seed import SeedTwoLinkArm
from ..references.joint import ConstantReference, CosineReference, QuinticReference
from . import _kernels as _k
from .closed_loop import DIVERGED, MAX_EVALUATIONS, SUCCESS, SimulationOptions, SimulationResult

STATUS_OK, STATUS_DIVERGED, STATUS_STEP_FAILURE = _k.OK, _k.DIVERGED, _k.STEP_FAILURE
"""Member status codes: 0 ok, 1 diverged (|x| > divergence_bound or non-finite), 2 step
size underflow or ``max_steps`` exhausted (dopri5 only)."""

METHODS = ("rk4", "dopri5")
STEP_CONTROLS = ("pi", "standard")

_PER_MEMBER = ("mass_error", "coriolis_error", "gravity_error", "payload")
_PER_JOINT = ("viscous", "coulomb", "noise_q", "noise_qdot")


def _float_array(name, value):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected numbers, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite entries, got {value!r}")
    return arr


def _multiple(name, value, step, step_name):
    """True if ``value`` is an integer multiple of ``step`` (to 1e-9 relative)."""
    ratio = value / step
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
        raise ValueError(f"{name}: {step_name} = {step:g} must divide {name} = {value:g} "
                         f"(ratio {ratio:.12g} is not an integer >= 1)")
    return int(round(ratio))


@dataclass(frozen=True)
class BatchSpec:
    """A batch of closed loops sharing the nominal model, law, reference and timing.

    Per-member fields (normalised to float arrays by the constructor):

    * ``mass_error``, ``coriolis_error``, ``gravity_error`` (> -1), ``payload``
      (kg >= 0 at the last link's tip; planar arms only): scalar or (batch,);
    * ``viscous`` (N m s/rad >= 0), ``coulomb`` (N m >= 0), ``noise_q`` (rad),
      ``noise_qdot`` (rad/s) standard deviations (>= 0): scalar, (batch,) or (batch, n);
    * ``q0``, ``qdot0``: (n,) shared or (batch, n).

    The batch size is the common leading length of the per-member arrays (1 if
    all are scalars or shared). The true plant of member ``b`` is
    ``ScaledArm(base_b, mass_error[b], coriolis_error[b], gravity_error[b])``
    with ``base_b`` the nominal model plus ``payload[b]`` on the last tip,
    minus friction ``viscous qdot + coulomb tanh(qdot / 1e-3)``.

    Shared: ``nominal`` (PlanarArm or SeedTwoLinkArm), ``K`` (n, 2n),
    ``reference`` (Cosine/Constant/QuinticReference), ``t_final``,
    ``output_dt``, ``torque_limit`` (None or (n,)), ``control_period`` (s; 0
    continuous, else the law is sampled at k Ts from the noisy state and held),
    ``seed`` (measurement noise: member b draws from
    ``default_rng([seed, noise_stream[b]])``, ``noise_stream`` defaulting to
    ``arange(batch)``), ``settle_time`` (None: 0.8 t_final), ``divergence_bound``.
    """

    nominal: PlanarArm | SeedTwoLinkArm
    K: np.ndarray
    reference: CosineReference | ConstantReference | QuinticReference
    t_final: float
    q0: np.ndarray
    qdot0: np.ndarray
    mass_error: np.ndarray = 0.0
    coriolis_error: np.ndarray = 0.0
    gravity_error: np.ndarray = 0.0
    payload: np.ndarray = 0.0
    viscous: np.ndarray = 0.0
    coulomb: np.ndarray = 0.0
    noise_q: np.ndarray = 0.0
    noise_qdot: np.ndarray = 0.0
    output_dt: float = 0.01
    torque_limit: np.ndarray | None = None
    control_period: float = 0.0
    seed: int = 0
    noise_stream: np.ndarray | None = None
    settle_time: float | None = None
    divergence_bound: float = 1e6
    size: int = field(init=False, default=1)

    def __post_init__(self) -> None:
        if not isinstance(self.nominal, (PlanarArm, SeedTwoLinkArm)):
            raise ValueError(f"nominal: expected a PlanarArm or SeedTwoLinkArm, got {type(self.nominal).__name__}")
        n = self.nominal.n_joints
        if not isinstance(self.reference, (CosineReference, ConstantReference, QuinticReference)):
            raise ValueError("reference: expected a CosineReference, ConstantReference or QuinticReference, "
                             f"got {type(self.reference).__name__}")
        if self.reference.n_joints != n:
            raise ValueError(f"reference: expected {n} joints (the nominal model's), got {self.reference.n_joints}")
        K = _float_array("K", self.K)
        if K.shape != (n, 2 * n):
            raise ValueError(f"K: expected shape ({n}, {2 * n}) for a {n}-joint model, got {K.shape}")
        for name in ("t_final", "output_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name}: expected a finite number > 0, got {v!r}")
        if self.output_dt > self.t_final:
            raise ValueError(f"output_dt: expected a number <= t_final = {self.t_final:g}, got {self.output_dt!r}")
        cp = self.control_period
        if not (isinstance(cp, (int, float, np.floating, np.integer)) and np.isfinite(cp) and cp >= 0):
            raise ValueError(f"control_period: expected a finite number >= 0 (0 = continuous), got {cp!r}")
        if not (np.isfinite(self.divergence_bound) and self.divergence_bound > 0):
            raise ValueError(f"divergence_bound: expected a number > 0, got {self.divergence_bound!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed!r}")

        # batch size from every per-member array
        sizes = {}
        raw = {}
        for name in _PER_MEMBER + _PER_JOINT + ("q0", "qdot0"):
            arr = _float_array(name, getattr(self, name))
            raw[name] = arr
            if name in ("q0", "qdot0"):
                if arr.ndim == 1 and arr.shape == (n,):
                    continue
                if arr.ndim != 2 or arr.shape[1] != n:
                    raise ValueError(f"{name}: expected shape ({n},) or (batch, {n}), got {arr.shape}")
                sizes[name] = arr.shape[0]
            elif arr.ndim == 0:
                continue
            elif name in _PER_MEMBER and arr.ndim != 1:
                raise ValueError(f"{name}: expected a number or shape (batch,), got {arr.shape}")
            elif name in _PER_JOINT and (arr.ndim > 2 or (arr.ndim == 2 and arr.shape[1] != n)):
                raise ValueError(f"{name}: expected a number, shape (batch,) or (batch, {n}), got {arr.shape}")
            else:
                sizes[name] = arr.shape[0]
        if len(set(sizes.values())) > 1:
            raise ValueError("batch size: per-member arrays disagree on the batch length: "
                             + ", ".join(f"{k} has {v}" for k, v in sizes.items()))
        size = next(iter(sizes.values()), 1)
        if size < 1:
            raise ValueError("batch size: expected at least one member, got 0")
        for name, arr in raw.items():
            if name in ("q0", "qdot0"):
                arr = np.broadcast_to(arr, (size, n))
            elif name in _PER_MEMBER:
                arr = np.broadcast_to(arr, (size,))
            else:
                arr = np.broadcast_to(arr if arr.ndim != 1 else arr[:, None], (size, n))
            arr = np.ascontiguousarray(arr, dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("mass_error", "coriolis_error", "gravity_error"):
            bad = getattr(self, name) <= -1.0
            if np.any(bad):
                raise ValueError(f"{name}: expected relative errors > -1, got {getattr(self, name)[bad][0]!r} "
                                 f"(member {int(np.argmax(bad))})")
        for name in ("payload", "viscous", "coulomb", "noise_q", "noise_qdot"):
            arr = getattr(self, name)
            if np.any(arr < 0):
                raise ValueError(f"{name}: expected values >= 0, got {arr[arr < 0].ravel()[0]!r}")
        if isinstance(self.nominal, SeedTwoLinkArm) and np.any(self.payload != 0):
            raise ValueError("payload: the seed 2-link model has printed matrices; a payload needs a PlanarArm")
        if cp == 0 and (np.any(self.noise_q > 0) or np.any(self.noise_qdot > 0)):
            raise ValueError("noise_q/noise_qdot: measurement noise is sampled at the controller instants; "
                             "set control_period > 0")
        if self.torque_limit is not None:
            lim = _float_array("torque_limit", self.torque_limit)
            lim = np.broadcast_to(lim, (n,)).copy() if lim.ndim == 0 else lim
            if lim.shape != (n,) or np.any(lim <= 0):
                raise ValueError(f"torque_limit: expected None or {n} numbers > 0, got {self.torque_limit!r}")
            lim.setflags(write=False)
            object.__setattr__(self, "torque_limit", lim)
        stream = np.arange(size) if self.noise_stream is None else np.asarray(self.noise_stream)
        if stream.shape != (size,) or stream.dtype.kind not in "iu" or np.any(stream < 0):
            raise ValueError(f"noise_stream: expected None or {size} integers >= 0, got {self.noise_stream!r}")
        stream = stream.astype(np.int64)
        stream.setflags(write=False)
        object.__setattr__(self, "noise_stream", stream)
        if self.settle_time is not None:
            settle = float(self.settle_time)
            if not 0 <= settle <= self.t_final:
                raise ValueError(f"settle_time: expected None or a number in [0, t_final = {self.t_final:g}], "
                                 f"got {settle!r}")
            object.__setattr__(self, "settle_time", settle)
        K.setflags(write=False)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "t_final", float(self.t_final))
        object.__setattr__(self, "output_dt", float(self.output_dt))
        object.__setattr__(self, "control_period", float(cp))
        object.__setattr__(self, "size", int(size))

    @property
    def n_joints(self) -> int:
        return self.nominal.n_joints

    @property
    def settle(self) -> float:
        """The start of the settled window: ``settle_time``, or 0.8 ``t_final`` if None."""
        return 0.8 * self.t_final if self.settle_time is None else self.settle_time

    def output_times(self) -> np.ndarray:
        count = int(np.floor(self.t_final / self.output_dt + 1e-9)) + 1
        return np.arange(count) * self.output_dt

    def member(self, index: int) -> "BatchSpec":
        """Member ``index`` alone (a batch of 1 with the same noise stream)."""
        if not -self.size <= index < self.size:
            raise ValueError(f"index: expected an integer in [0, {self.size}), got {index!r}")
        sl = slice(index, index + 1 if index != -1 else None)
        changes = {name: getattr(self, name)[sl] for name in _PER_MEMBER + _PER_JOINT + ("q0", "qdot0")}
        return dataclasses.replace(self, noise_stream=self.noise_stream[sl], **changes)


PlantBatch = BatchSpec
"""Alias."""


@dataclass(frozen=True)
class BatchResult:
    """Outputs of :func:`simulate_batch`.

    ``t`` (T,); ``q``, ``qdot``, ``q_ref``, ``tau`` (batch, T, n) or None when not
    stored. After a member stops (status != 0) its samples repeat the last valid
    one (``n_valid`` of them are real), so every array is finite. Metrics are per
    member over the valid output samples, in rad (max over joints of the
    per-joint figure) and N m; ``saturation_time`` (s) sums the integration
    steps whose torque (at the step start, or the held one) was clipped.
    """

    t: np.ndarray
    q: np.ndarray | None
    qdot: np.ndarray | None
    q_ref: np.ndarray | None
    tau: np.ndarray | None
    max_error: np.ndarray
    final_error: np.ndarray
    rms_error: np.ndarray
    max_error_after_settle: np.ndarray
    peak_torque: np.ndarray
    saturation_time: np.ndarray
    status: np.ndarray
    n_valid: np.ndarray
    t_stop: np.ndarray
    steps: np.ndarray
    rejected_steps: np.ndarray
    rhs_evaluations: np.ndarray
    method: str
    settle_time: float

    @property
    def ok(self) -> np.ndarray:
        return self.status == STATUS_OK


def _model_arrays(model):
    if isinstance(model, PlanarArm):
        return _k.PLANAR, np.asarray(model.masses, float), np.asarray(model.lengths, float), model.gravity_acceleration
    return _k.SEED, np.zeros(2), np.zeros(2), model.gravity_acceleration


def _reference_arrays(ref, n):
    z = np.zeros(n)
    if isinstance(ref, CosineReference):
        return _k.COSINE, np.asarray(ref.amplitude), np.asarray(ref.omega), np.asarray(ref.offset), np.zeros(2)
    if isinstance(ref, ConstantReference):
        return _k.CONSTANT, np.asarray(ref.value), z, z.copy(), np.zeros(2)
    return (_k.QUINTIC, np.asarray(ref.start), np.asarray(ref.goal), z,
            np.array([ref.duration, ref.t_start], dtype=float))


def _noise(batch: BatchSpec, n_ctrl: int):
    n = batch.n_joints
    noisy = np.any(batch.noise_q > 0, axis=1) | np.any(batch.noise_qdot > 0, axis=1)
    if not np.any(noisy):
        return np.zeros((1, 1, n)), np.zeros((1, 1, n)), False
    nq = np.zeros((batch.size, n_ctrl, n))
    nqd = np.zeros((batch.size, n_ctrl, n))
    for b in np.flatnonzero(noisy):
        z = np.random.default_rng([int(batch.seed), int(batch.noise_stream[b])]).standard_normal((n_ctrl, 2, n))
        nq[b] = z[:, 0, :] * batch.noise_q[b]
        nqd[b] = z[:, 1, :] * batch.noise_qdot[b]
    return nq, nqd, True


def _writable(a) -> np.ndarray:
    return np.array(a, dtype=np.float64, order="C", copy=True)


def simulate_batch(batch: BatchSpec, *, method: str = "rk4", dt: float = 1e-3, rtol: float = 1e-8,
                   atol: float = 1e-10, store_trajectories: bool = True, settle_time: float | None = None,
                   step_control: str = "pi", max_steps: int = 50_000_000) -> BatchResult:
    """Simulate every member of ``batch`` from t = 0 to the last output sample.

    Parameters
    ----------
    method : "rk4" | "dopri5"
        Fixed-step RK4 with step ``dt`` (which must divide ``output_dt`` and a
        non-zero ``control_period``), or Dormand-Prince 5(4) with ``rtol``/``atol``
        and PI ("pi") or standard ("standard") step control; its steps land on
        output and controller instants.
    settle_time : float, optional
        Start of the window of ``max_error_after_settle``; default ``batch.settle``.
    max_steps : int
        Per-member step budget (dopri5 and rk4), past which the member stops with status 2.
    """
    if not isinstance(batch, BatchSpec):
        raise ValueError(f"batch: expected a BatchSpec, got {type(batch).__name__}")
    if method not in METHODS:
        raise ValueError(f"method: expected one of {list(METHODS)}, got {method!r}")
    if step_control not in STEP_CONTROLS:
        raise ValueError(f"step_control: expected one of {list(STEP_CONTROLS)}, got {step_control!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ValueError(f"max_steps: expected an integer >= 1, got {max_steps!r}")
    t_out = batch.output_times()
    n_out = len(t_out)
    if method == "rk4":
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a finite number > 0, got {dt!r}")
        _multiple("output_dt", batch.output_dt, dt, "dt")
        if batch.control_period > 0:
            _multiple("control_period", batch.control_period, dt, "dt")
    else:
        if not (0 < rtol < 1):
            raise ValueError(f"rtol: expected a number in (0, 1), got {rtol!r}")
        if not (np.isfinite(atol) and atol > 0):
            raise ValueError(f"atol: expected a number > 0, got {atol!r}")
    settle = batch.settle if settle_time is None else float(settle_time)
    if not 0 <= settle <= batch.t_final:
        raise ValueError(f"settle_time: expected a number in [0, t_final = {batch.t_final:g}], got {settle!r}")
    n = batch.n_joints
    nb = batch.size
    kind, masses, lengths, g = _model_arrays(batch.nominal)
    plant_m = np.repeat(masses[None, :], nb, axis=0)
    if kind == _k.PLANAR:
        plant_m[:, -1] += batch.payload
    rkind, ra, rb, rc, rs = _reference_arrays(batch.reference, n)
    limit = np.full(n, np.inf) if batch.torque_limit is None else np.asarray(batch.torque_limit, float)
    x0 = np.ascontiguousarray(np.hstack([batch.q0, batch.qdot0]))
    cp = batch.control_period
    n_ctrl = int(np.floor(t_out[-1] / cp + 1e-9)) + 1 if cp > 0 else 0
    nq, nqd, has_noise = _noise(batch, n_ctrl)
    nq, nqd = _writable(nq), _writable(nqd)
    shape = (nb, n_out, n) if store_trajectories else (1, 1, n)
    out = [np.zeros(shape) for _ in range(4)]
    metrics = np.zeros((nb, _k.N_METRICS))
    status = np.zeros(nb, dtype=np.int64)
    w = _writable   # one compiled signature: C-contiguous, writable float64 arrays only
    _k.simulate_batch_kernel(
        kind, w(masses), w(plant_m), w(lengths), float(g), w(1.0 + batch.mass_error), w(1.0 + batch.coriolis_error),
        w(1.0 + batch.gravity_error), w(batch.viscous), w(batch.coulomb), w(batch.K), int(rkind), w(ra), w(rb),
        w(rc), w(rs), w(limit), w(x0),
        n_out, batch.output_dt, cp, _k.RK4 if method == "rk4" else _k.DOPRI5, float(dt), float(rtol),
        float(atol), step_control == "pi", nq, nqd, has_noise, bool(store_trajectories), settle,
        float(batch.divergence_bound), int(max_steps), out[0], out[1], out[2], out[3], metrics, status)
    traj = out if store_trajectories else [None] * 4
    m = metrics
    return BatchResult(
        t=t_out, q=traj[0], qdot=traj[1], q_ref=traj[2], tau=traj[3],
        max_error=m[:, _k.METRIC_MAX_ERROR].copy(), final_error=m[:, _k.METRIC_FINAL_ERROR].copy(),
        rms_error=m[:, _k.METRIC_RMS_ERROR].copy(), max_error_after_settle=m[:, _k.METRIC_MAX_AFTER_SETTLE].copy(),
        peak_torque=m[:, _k.METRIC_PEAK_TORQUE].copy(), saturation_time=m[:, _k.METRIC_SATURATION_TIME].copy(),
        status=status, n_valid=m[:, _k.METRIC_N_VALID].astype(np.int64), t_stop=m[:, _k.METRIC_T_STOP].copy(),
        steps=m[:, _k.METRIC_STEPS].astype(np.int64), rejected_steps=m[:, _k.METRIC_REJECTED].astype(np.int64),
        rhs_evaluations=m[:, _k.METRIC_RHS].astype(np.int64), method=method, settle_time=settle)


def status_names(result: BatchResult) -> list:
    """Each member's status as a :class:`~robustarm.errors.Status` (a step failure is the solver's, not divergence)."""
    names = {STATUS_OK: SUCCESS, STATUS_DIVERGED: DIVERGED, STATUS_STEP_FAILURE: MAX_EVALUATIONS}
    return [names[int(code)] for code in result.status]


def batch_from_scenario(scenario, *, K=None, **overrides) -> BatchSpec:
    """A batch from a robustarm arm ``Scenario`` (one member unless ``overrides`` give per-member arrays).

    ``K`` defaults to ``robustarm.design_scenario(scenario).K``; the plant's
    errors come from ``scenario.plant`` (a ScaledArm of the nominal model, or the
    nominal model itself); ``overrides`` replace any :class:`BatchSpec` field.
    """
    from ..pipeline.arm import design_scenario

    nominal = scenario.nominal
    plant = scenario.plant
    if isinstance(plant, ScaledArm):
        base, errors = plant.base, (plant.mass_error, plant.coriolis_error, plant.gravity_error)
    else:
        base, errors = plant, (0.0, 0.0, 0.0)
    if base != nominal:
        raise ValueError("scenario: the batched engine needs the true plant to be a ScaledArm of the nominal model "
                         f"(got base {base!r}, nominal {nominal!r})")
    if K is None:
        K = design_scenario(scenario).K
    opts = scenario.options
    fields = dict(nominal=nominal, K=K, reference=scenario.reference, t_final=opts.t_final,
                  q0=np.asarray(scenario.q0, float), qdot0=np.asarray(scenario.qdot0, float),
                  mass_error=errors[0], coriolis_error=errors[1], gravity_error=errors[2], output_dt=opts.output_dt,
                  torque_limit=None if opts.torque_limit is None else np.asarray(opts.torque_limit),
                  settle_time=None if "t_final" in overrides else getattr(scenario, "settle_time", None),
                  divergence_bound=opts.divergence_bound)
    unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(BatchSpec) if f.init})
    if unknown:
        raise ValueError(f"overrides: unknown BatchSpec fields {unknown}")
    fields.update(overrides)
    return BatchSpec(**fields)


def simulate_one(source, member: int = 0, *, method: str = "rk4", dt: float = 1e-3, rtol: float = 1e-8,
                 atol: float = 1e-10, step_control: str = "pi", **overrides) -> SimulationResult:
    """One member as a :class:`~robustarm.simulate.closed_loop.SimulationResult`.

    ``source`` is a :class:`BatchSpec` (``member`` picks the member; ``overrides``
    replace fields) or an arm ``Scenario`` (through :func:`batch_from_scenario`
    with ``overrides``). Arrays are cut at the last valid sample; ``status`` is
    "success", "diverged" or "max_evaluations" (step budget / underflow).
    """
    if isinstance(source, BatchSpec):
        batch = source.member(member)
        if overrides:
            batch = dataclasses.replace(batch, **overrides)
    else:
        batch = batch_from_scenario(source, **overrides)
    res = simulate_batch(batch, method=method, dt=dt, rtol=rtol, atol=atol, step_control=step_control)
    k = int(res.n_valid[0])
    st = int(res.status[0])
    status = {STATUS_OK: SUCCESS, STATUS_DIVERGED: DIVERGED}.get(st, MAX_EVALUATIONS)
    message = {SUCCESS: "reached t_final",
               DIVERGED: f"state left |x| <= {batch.divergence_bound:g} after t = {res.t_stop[0]:.6g} s",
               MAX_EVALUATIONS: f"step budget or step-size underflow after t = {res.t_stop[0]:.6g} s"}[status]
    t = res.t[:k]
    _, qdot_ref, _ = batch.reference.evaluate(t)
    qdot_ref = np.asarray(qdot_ref).reshape(k, batch.n_joints)
    tau = res.tau[0, :k]
    if batch.torque_limit is None or k == 0:
        saturated = np.zeros(batch.n_joints)
    else:
        saturated = np.mean(np.abs(tau) >= batch.torque_limit * (1 - 1e-12), axis=0)
    options = SimulationOptions(t_final=batch.t_final, output_dt=batch.output_dt,
                                torque_limit=None if batch.torque_limit is None else tuple(batch.torque_limit),
                                divergence_bound=batch.divergence_bound,
                                method="RK45")   # the nearest SciPy name: options only describe the run
    return SimulationResult(t=t, q=res.q[0, :k], qdot=res.qdot[0, :k], q_ref=res.q_ref[0, :k], qdot_ref=qdot_ref,
                            tau=tau, status=status, message=message, rhs_evaluations=int(res.rhs_evaluations[0]),
                            saturated=saturated, options=options)

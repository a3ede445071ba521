"""Monte Carlo campaigns: one arm scenario, many sampled true plants.

An arm scenario with a ``[campaign]`` table gives uniform ranges for the true
plant's relative errors (``mass``, ``coriolis``, ``gravity``, which replace
``[plant.perturbation]``) and an optional offset of the initial joint angles.
Every sample is simulated under the design of the *nominal* scenario and
reduced to one row of metrics; rows are computed in chunks, each chunk
written to ``DIR/chunks/chunk-NNNNN.parquet`` as soon as it finishes, so an
interrupted campaign resumes where it stopped.

Sample ``i`` is drawn from ``numpy.random.default_rng([seed, i])``: the rows
do not depend on the chunk size, the executor or the order chunks finish in.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import sys
import tomllib
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import threadpoolctl

from .scenario import Scenario, ScenarioError, parse_scenario, read_toml
from .scenario._tables import NUMBER, Table
from .scenario.arm import batched_engine_refuses

PARAMETERS = ("mass", "coriolis", "gravity", "q0_offset", "payload", "viscous", "coulomb", "noise_q")
ENGINE_ONLY = ("payload", "viscous", "coulomb", "noise_q")
"""Parameters only the batched engine simulates."""
METRICS = ("max_error", "final_error", "rms_error", "max_error_after_settle", "peak_torque", "saturation_time")
METRIC_UNITS = {"max_error": "rad", "final_error": "rad", "rms_error": "rad", "max_error_after_settle": "rad",
                "peak_torque": "N m", "saturation_time": "s"}
SCHEMA = pa.schema([("sample", pa.int64())] + [(p, pa.float64()) for p in PARAMETERS]
                   + [(m, pa.float64()) for m in METRICS] + [("status", pa.string()), ("passed", pa.bool_())])
MANIFEST_VERSION = 1
EXECUTORS = "'local', 'serial' or 'dask://HOST:PORT'"


# --- the [campaign] table ---------------------------------------------------

@dataclass(frozen=True)
class CampaignSpec:
    """The ``[campaign]`` table: uniform ranges ``(low, high)`` and pass/fail limits.

    Attributes
    ----------
    mass, coriolis, gravity : (float, float)
        Ranges of the true plant's relative errors (each > -1); equal ends fix the value.
    q0_offset : (float, float)
        Range of the offset added to every joint's initial angle, rad.
    payload, viscous, coulomb, noise_q : (float, float)
        Ranges (each >= 0) of the payload at the last tip (kg, planar arms), the
        viscous (N m s/rad) and Coulomb (N m) friction of every joint, and the
        angle-measurement noise (rad; needs ``[simulation] control_period``).
    pass_max_error_after_settle : float
        A sample passes if its max error after settling is at most this, rad ...
    pass_peak_torque : float or None
        ... and (if given) its peak torque at most this, N m, and the run succeeded.
    chunk_size : int
        Samples per chunk (one task, one parquet file).
    """

    mass: tuple[float, float]
    coriolis: tuple[float, float]
    gravity: tuple[float, float]
    q0_offset: tuple[float, float] = (0.0, 0.0)
    payload: tuple[float, float] = (0.0, 0.0)
    viscous: tuple[float, float] = (0.0, 0.0)
    coulomb: tuple[float, float] = (0.0, 0.0)
    noise_q: tuple[float, float] = (0.0, 0.0)
    pass_max_error_after_settle: float = 5e-3
    pass_peak_torque: float | None = None
    chunk_size: int = 100

    def ranges(self) -> dict[str, tuple[float, float]]:
        return {p: getattr(self, p) for p in PARAMETERS}

    def as_dict(self) -> dict:
        return {p: list(getattr(self, p)) for p in PARAMETERS} | {
            "pass_max_error_after_settle": self.pass_max_error_after_settle,
            "pass_peak_torque": self.pass_peak_torque, "chunk_size": self.chunk_size}


def _range(table: Table, key: str, default: tuple[float, float] | None = None, *,
           above: float | None = None) -> tuple[float, float]:
    value = table.get(key, ... if default is None else None, kind=list)
    if value is None:
        return default
    if len(value) != 2:
        raise table.error(f"expected a two-number list [low, high], got {value!r}", key)
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, NUMBER):
            raise table.error(f"expected a number, got {v!r}", f"{key}[{i}]")
        if not math.isfinite(v):
            raise table.error(f"expected a finite number, got {v!r}", f"{key}[{i}]")
    low, high = float(value[0]), float(value[1])
    if low > high:
        raise table.error(f"expected low <= high, got [{low!r}, {high!r}]", key)
    if above is not None and low <= above:
        what = f"relative errors > {above:g}" if above == -1.0 else "numbers >= 0"
        raise table.error(f"expected {what}, got low = {low!r}", key)
    return low, high


def _positive(table: Table, key: str, default: float | None) -> float | None:
    value = table.get(key, default, kind=NUMBER)
    if value is None:
        return None
    if not (math.isfinite(value) and value > 0):
        raise table.error(f"expected a finite number > 0, got {value!r}", key)
    return float(value)


def parse_campaign(data: Mapping[str, Any], source: str = "<scenario>") -> CampaignSpec:
    """The :class:`CampaignSpec` of a scenario document's ``[campaign]`` table.

    Raises
    ------
    ScenarioError
        (a ``ValueError``) naming the file, ``[campaign]`` and the key.
    """
    if "campaign" not in data:
        raise ScenarioError(f"{source}: [campaign]: missing table; a campaign needs [campaign] with "
                            f"mass, coriolis and gravity ranges")
    table = Table(source, "campaign", data["campaign"])
    ranges = {key: _range(table, key, above=-1.0) for key in ("mass", "coriolis", "gravity")}
    q0_offset = _range(table, "q0_offset", (0.0, 0.0))
    effects = {key: _range(table, key, (0.0, 0.0), above=-1e-300) for key in ENGINE_ONLY}
    pass_error = _positive(table, "pass_max_error_after_settle", 5e-3)
    pass_torque = _positive(table, "pass_peak_torque", None)
    chunk_size = table.get("chunk_size", 100, kind=int)
    if chunk_size < 1:
        raise table.error(f"expected an integer >= 1, got {chunk_size!r}", "chunk_size")
    table.finish()
    return CampaignSpec(q0_offset=q0_offset, pass_max_error_after_settle=pass_error, pass_peak_torque=pass_torque,
                        chunk_size=chunk_size, **ranges, **effects)


def split_scenario(data: Mapping[str, Any], source: str = "<scenario>") -> tuple[Scenario, CampaignSpec]:
    """The arm scenario (parsed without ``[campaign]``) and its campaign.

    ``[plant.perturbation]``, if present, is validated but each sample replaces it.
    """
    spec = parse_campaign(data, source)
    rest = copy.deepcopy({k: v for k, v in data.items() if k != "campaign"})
    scenario = parse_scenario(rest, source=source)
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"{source}: [plant] model: a campaign needs an arm scenario "
                            f"(model = 'seed_two_link', 'planar', 'dh' or 'urdf')")
    return scenario, spec


# --- sampling -----------------------------------------------------------------

def _draw(spec: CampaignSpec, seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
    rows = np.empty((stop - start, len(PARAMETERS)))
    low = np.array([r[0] for r in spec.ranges().values()])
    high = np.array([r[1] for r in spec.ranges().values()])
    for j, i in enumerate(range(start, stop)):
        u = np.random.default_rng([seed, i]).random(len(PARAMETERS))
        rows[j] = np.where(high == low, low, low + (high - low) * u)
    return {"sample": np.arange(start, stop, dtype=np.int64)} | {p: rows[:, k] for k, p in enumerate(PARAMETERS)}


def sample_parameters(spec: CampaignSpec, samples: int, seed: int) -> dict[str, np.ndarray]:
    """Samples ``0 .. samples-1``: ``sample`` and one array per parameter (mass, coriolis, gravity, q0_offset).

    Row ``i`` comes from ``default_rng([seed, i])`` alone, so any slice of it
    equals the same slice of a longer or differently chunked draw.
    """
    samples, seed = _check_int("samples", samples, 1), _check_int("seed", seed, 0)
    return _draw(spec, seed, 0, samples)


def _check_int(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


# --- simulating one chunk -------------------------------------------------------

def _simulate_chunk(scenario: Scenario, design, params: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The reference simulator: ``robustarm.run_scenario`` on each sample's plant.

    Returns one array per metric of :data:`METRICS` (max over joints) and
    ``status``. A sample whose simulation raises gets status ``"error: ..."``
    and NaN metrics instead of failing the chunk.
    """
    from .jobs import run_scenario

    used = [p for p in ENGINE_ONLY if np.any(np.asarray(params[p]) != 0)]
    if used:
        raise ValueError(f"[campaign] {used[0]}: only the batched engine simulates {', '.join(used)}; "
                         "run with the batched engine (--engine batched)")
    n = len(params["sample"])
    out = {m: np.full(n, np.nan) for m in METRICS}
    status = []
    for j in range(n):
        plant = dataclasses.replace(scenario.plant, mass_error=float(params["mass"][j]),
                                    coriolis_error=float(params["coriolis"][j]),
                                    gravity_error=float(params["gravity"][j]))
        sample = dataclasses.replace(scenario, plant=plant, q0=scenario.q0 + float(params["q0_offset"][j]))
        try:
            metrics = run_scenario(sample, design).metrics
        except Exception as exc:  # one bad sample must not lose the chunk
            status.append(f"error: {type(exc).__name__}: {exc}")
            continue
        for name in ("max_error", "final_error", "rms_error", "max_error_after_settle", "peak_torque"):
            values = np.asarray(getattr(metrics, name), dtype=float)
            out[name][j] = np.nan if np.isnan(values).any() else values.max()
        out["saturation_time"][j] = max(metrics.saturated_fraction) * scenario.options.t_final
        status.append(metrics.status)
    out["status"] = np.asarray(status, dtype=object)
    return out


BATCHED_RTOL, BATCHED_ATOL = 1e-6, 1e-8
"""Dormand-Prince tolerances of the batched engine; 1.5e-9 rad from the reference on the seed manoeuvre."""


def _simulate_chunk_batched(scenario: Scenario, design, params: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The compiled engine: the whole chunk as one batch (:func:`robustarm.simulate.batched.simulate_batch`)."""
    from .analysis.metrics import joint_metrics, run_figures
    from .simulate.batched import batch_from_scenario, simulate_batch, status_names

    q0 = scenario.q0[None, :] + np.asarray(params["q0_offset"], dtype=float)[:, None]
    effects = scenario.effects
    n = scenario.n_joints

    def per_member(name, fixed):  # the sampled value added to the scenario's own, one row per member
        return np.asarray(params[name], dtype=float)[:, None] + np.broadcast_to(np.asarray(fixed, dtype=float), (n,))

    batch = batch_from_scenario(scenario, K=design.K, mass_error=np.asarray(params["mass"], dtype=float),
                                coriolis_error=np.asarray(params["coriolis"], dtype=float),
                                gravity_error=np.asarray(params["gravity"], dtype=float), q0=q0,
                                qdot0=np.broadcast_to(scenario.qdot0, q0.shape).copy(),
                                payload=np.asarray(params["payload"], dtype=float) + effects.payload,
                                viscous=per_member("viscous", effects.viscous),
                                coulomb=per_member("coulomb", effects.coulomb),
                                noise_q=np.asarray(params["noise_q"], dtype=float) + effects.noise_q,
                                noise_qdot=effects.noise_qdot, control_period=effects.control_period,
                                seed=effects.noise_seed, noise_stream=np.asarray(params["sample"]))
    method = "rk4" if effects.engine == "rk4" else "dopri5"  # the scenario's engine, Dormand-Prince by default
    result = simulate_batch(batch, method=method, dt=effects.dt, rtol=BATCHED_RTOL, atol=BATCHED_ATOL)
    status = status_names(result)   # a step failure is its own status, not "diverged"
    metrics = joint_metrics(result.t, result.error, result.tau, tau_command=result.tau_command,
                            torque_limit=batch.torque_limit, n_valid=result.n_valid, settle_time=batch.settle)
    figures = run_figures(metrics, status)
    out = {name: np.asarray(figures[name], dtype=float) for name in METRICS}
    out["status"] = np.asarray([str(s) for s in status], dtype=object)
    return out


# name -> f(scenario, design, params) -> dict of metric arrays and "status"
SIMULATORS: dict[str, Callable[..., dict[str, np.ndarray]]] = {"reference": _simulate_chunk,
                                                                "batched": _simulate_chunk_batched}


def _passed(spec: CampaignSpec, metrics: Mapping[str, np.ndarray]) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        ok = (np.asarray(metrics["status"]) == "success") & (metrics["max_error_after_settle"]
                                                             <= spec.pass_max_error_after_settle)
        if spec.pass_peak_torque is not None:
            ok &= metrics["peak_torque"] <= spec.pass_peak_torque
    return ok


def _one_blas_thread():
    """Pin BLAS to one thread for a chunk (threadpoolctl), restoring it after.

    OpenBLAS's results differ in the last bits with its thread count (measured
    5e-15 rad), and dask workers start with ``OPENBLAS_NUM_THREADS=1``; pinning
    makes every executor compute the same rows (the parallelism is across
    chunks anyway).
    """
    return threadpoolctl.threadpool_limits(limits=1, user_api="blas")


def run_chunk(scenario_data: Mapping[str, Any], source: str, spec: CampaignSpec, seed: int, start: int, stop: int,
              simulator: str = "batched") -> pa.Table:
    """Samples ``start .. stop-1`` of a campaign as a table of :data:`SCHEMA`.

    Top level and with plain arguments (the TOML document, not objects) so
    process pools and dask workers can run it.
    """
    from .jobs import design_scenario

    data = {k: v for k, v in scenario_data.items() if k != "campaign"}
    scenario = parse_scenario(data, source=source)
    params = _draw(spec, seed, start, stop)
    with _one_blas_thread():
        metrics = SIMULATORS[simulator](scenario, design_scenario(scenario), params)
    columns = dict(params) | {m: np.asarray(metrics[m], dtype=float) for m in METRICS}
    columns["status"] = [str(s) for s in metrics["status"]]
    columns["passed"] = _passed(spec, metrics)
    return pa.table(columns, schema=SCHEMA)


# --- the output directory ----------------------------------------------------------

def scenario_digest(data: Mapping[str, Any]) -> str:
    """SHA-256 of the scenario document (with its [campaign] table), canonical JSON."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _chunk_path(out_dir: Path, index: int) -> Path:
    return out_dir / "chunks" / f"chunk-{index:05d}.parquet"


def _prepare(out_dir: Path, manifest: dict, resume: bool) -> None:
    """Create DIR and its manifest, or check the manifest of the campaign resumed."""
    manifest_path = out_dir / "campaign.json"
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"{out_dir}: --out: not a directory")
    if out_dir.exists() and any(out_dir.iterdir()):
        if not resume:
            raise ValueError(f"{out_dir}: --out: directory is not empty (an earlier campaign?); "
                             f"pass --resume to continue it or choose another DIR")
        if not manifest_path.exists():
            raise ValueError(f"{out_dir}: --resume: no campaign.json here, so not a campaign directory; "
                             f"choose another DIR")
        try:
            old = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"{manifest_path}: --resume: cannot read the manifest: {exc}") from None
        for key in ("version", "seed", "samples", "chunk_size", "scenario_digest", "simulator", "model"):
            if old.get(key) != manifest[key]:  # "model": a URDF file edited in between has another digest
                raise ValueError(f"{out_dir}: --resume: a different campaign is stored here ({key} "
                                 f"{old.get(key)!r} there, {manifest[key]!r} now); choose another DIR")
        return
    (out_dir / "chunks").mkdir(parents=True, exist_ok=True)
    _write_atomic(manifest_path, lambda p: p.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8"))


def _chunk_done(path: Path, rows: int) -> bool:
    try:
        return pq.read_metadata(path).num_rows == rows
    except (OSError, pa.ArrowException):
        return False


# --- progress -----------------------------------------------------------------------

def progress_bar(done: int, total: int, width: int = 20) -> str:
    """``campaign [#####...............] 25/100 samples``."""
    filled = round(width * done / total) if total else width
    return f"campaign [{'#' * filled}{'.' * (width - filled)}] {done}/{total} samples"


def stderr_progress(line: str) -> None:
    """A ``progress`` callable printing each bar line to stderr."""
    print(line, file=sys.stderr, flush=True)


# --- executors ------------------------------------------------------------------------

def _serial(tasks):
    for index, args in tasks:
        yield index, run_chunk(*args)


def _process_pool(tasks, workers: int):
    # spawn: the parent may hold threads (dask, BLAS), which fork would copy in a broken state
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    try:
        futures = {pool.submit(run_chunk, *args): index for index, args in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask(tasks, address: str):
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ValueError("--executor dask://: the 'distributed' package is not installed") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--executor dask://: cannot connect to the scheduler at {address}: {exc}") from None
    futures: dict = {}
    try:
        for index, args in tasks:
            futures[client.submit(run_chunk, *args, pure=False, key=f"robustarm-chunk-{index:05d}-{os.urandom(4).hex()}")] = index
        for future in dask_completed(list(futures)):
            yield futures[future], future.result()
    finally:
        with contextlib.suppress(Exception):
            client.cancel(list(futures))
        client.close()


def _parse_executor(executor: str) -> tuple[str, str | None]:
    if executor in ("local", "serial"):
        return executor, None
    if isinstance(executor, str) and executor.startswith("dask://"):
        hostport = executor[len("dask://"):]
        host, _, port = hostport.rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"--executor: expected dask://HOST:PORT, got {executor!r}")
        return "dask", f"tcp://{hostport}"
    raise ValueError(f"--executor: expected {EXECUTORS}, got {executor!r}")


# --- the campaign ---------------------------------------------------------------------

@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign: its directory, all rows, and the summary written to summary.json."""

    out_dir: Path
    table: pa.Table
    summary: dict
    chunks_run: int
    chunks_skipped: int

    @property
    def samples(self) -> int:
        return self.table.num_rows

    @property
    def passed_fraction(self) -> float:
        return self.summary["passed_fraction"]


def summarize(table: pa.Table) -> dict:
    """``samples``, ``passed_fraction``, status counts and min/p5/p50/p95/max of each metric (finite values)."""
    passed = np.asarray(table.column("passed").to_numpy(zero_copy_only=False), dtype=bool)
    statuses = table.column("status").to_pylist()
    out: dict[str, Any] = {"samples": table.num_rows, "passed": int(passed.sum()),
                           "passed_fraction": float(passed.mean()) if len(passed) else 0.0,
                           "status_counts": {s: statuses.count(s) for s in sorted(set(statuses))}}
    for name in PARAMETERS + METRICS:
        values = table.column(name).to_numpy()
        finite = values[np.isfinite(values)]
        stats = dict(zip(("min", "p5", "p50", "p95", "max"),
                         np.percentile(finite, [0, 5, 50, 95, 100]).tolist() if len(finite) else [None] * 5))
        stats["finite"] = int(len(finite))
        if name in METRIC_UNITS:
            stats["unit"] = METRIC_UNITS[name]
        out[name] = stats
    return out


def histogram_figure(table: pa.Table, *, title: str = "Monte Carlo campaign"):
    """One histogram panel per metric (finite values)."""
    from .report.figures import plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), constrained_layout=True)
    for ax, name in zip(axes.flat, METRICS):
        values = table.column(name).to_numpy()
        finite = values[np.isfinite(values)]
        if len(finite):
            ax.hist(finite, bins=min(40, max(5, int(np.sqrt(len(finite))))), color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no finite values", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(f"{name} ({METRIC_UNITS[name]})")
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{title}: {table.num_rows} samples")
    return fig


def _choose_simulator(simulator: str, scenario: Scenario, spec: CampaignSpec, source: str) -> str:
    """``auto`` resolved, and every reason the chosen simulator cannot run the campaign — before anything is written."""
    why = batched_engine_refuses(scenario.nominal, scenario.reference, scenario.plant)
    engine_only = [p for p in ENGINE_ONLY if tuple(getattr(spec, p)) != (0.0, 0.0)]
    if simulator == "auto":
        simulator = "reference" if why else "batched"
    if simulator == "batched" and why:
        raise ValueError(f"{source}: --engine batched: {why}; use --engine reference (or auto)")
    if simulator == "reference" and engine_only:
        hint = (f"and the batched engine cannot run this scenario ({why})" if why
                else "run with --engine batched (or auto)")
        raise ValueError(f"{source}: [campaign] {engine_only[0]}: only the batched engine simulates "
                         f"{', '.join(engine_only)}; {hint}")
    return simulator


def run_campaign(scenario_path_or_data: str | os.PathLike | Mapping[str, Any], *, samples: int, seed: int = 0,
                 executor: str = "local", out_dir: str | os.PathLike, resume: bool = False,
                 progress: Callable[[str], None] | None = None, chunk_size: int | None = None,
                 simulator: str = "auto") -> CampaignResult:
    """Run (or resume) a Monte Carlo campaign; write its chunks, samples.parquet, summary.json, histograms.png.

    Parameters
    ----------
    scenario_path_or_data : path or dict
        A TOML arm scenario with a ``[campaign]`` table, or its parsed document.
    samples, seed : int
        Number of samples (>= 1) and the seed (>= 0) of their draw.
    executor : str
        ``"local"`` (a process pool of ``os.cpu_count()`` workers, in-process
        when one worker or one chunk would do), ``"serial"`` (in-process) or
        ``"dask://HOST:PORT"`` (a running dask scheduler).
    out_dir : path
        Must be new or empty, unless ``resume`` continues the campaign stored there.
    progress : callable(str), optional
        Called with a bar line (see :func:`progress_bar`) after each chunk is written;
        :func:`stderr_progress` prints it. An exception it raises stops the campaign,
        keeping the chunks written.
    chunk_size : int, optional
        Overrides ``[campaign] chunk_size``.
    simulator : str
        A key of :data:`SIMULATORS`, or ``"auto"``: the batched engine where it
        applies (planar and seed arms on joint references), the reference path otherwise.

    Raises
    ------
    ValueError
        One line, for a bad scenario, argument, directory or a resume of a different campaign.
    """
    samples, seed = _check_int("--samples", samples, 1), _check_int("--seed", seed, 0)
    kind, address = _parse_executor(executor)
    if simulator not in (*SIMULATORS, "auto"):
        raise ValueError(f"simulator: expected one of {sorted(SIMULATORS) + ['auto']}, got {simulator!r}")
    if isinstance(scenario_path_or_data, Mapping):
        data, source = copy.deepcopy(dict(scenario_path_or_data)), "<scenario>"
    else:
        source = str(scenario_path_or_data)
        data = read_toml(Path(scenario_path_or_data))
    scenario, spec = split_scenario(data, source)
    simulator = _choose_simulator(simulator, scenario, spec, source)
    if chunk_size is not None:
        spec = dataclasses.replace(spec, chunk_size=_check_int("chunk_size", chunk_size, 1))
    out_dir = Path(out_dir)
    model = scenario.nominal.provenance() if hasattr(scenario.nominal, "provenance") else None
    manifest = {"version": MANIFEST_VERSION, "seed": seed, "samples": samples, "chunk_size": spec.chunk_size,
                "scenario_digest": scenario_digest(data), "simulator": simulator, "source": source,
                "campaign": spec.as_dict(), "model": model}
    _prepare(out_dir, manifest, resume)

    bounds = [(k, k * spec.chunk_size, min(samples, (k + 1) * spec.chunk_size))
              for k in range(math.ceil(samples / spec.chunk_size))]
    pending = [(k, a, b) for k, a, b in bounds if not _chunk_done(_chunk_path(out_dir, k), b - a)]
    done = samples - sum(b - a for _, a, b in pending)
    tasks = [(k, (data, source, spec, seed, a, b, simulator)) for k, a, b in pending]
    if kind == "dask":
        results = _dask(tasks, address)
    else:
        workers = min(os.cpu_count() or 1, len(tasks))
        results = _process_pool(tasks, workers) if kind == "local" and workers > 1 else _serial(tasks)
    if progress is not None and done:
        progress(progress_bar(done, samples))
    try:
        for index, chunk in results:
            _write_atomic(_chunk_path(out_dir, index), lambda p, t=chunk: pq.write_table(t, p))
            done += chunk.num_rows
            if progress is not None:
                progress(progress_bar(done, samples))
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()  # runs the executor's cleanup: cancels what has not started

    table = pa.concat_tables([pq.read_table(_chunk_path(out_dir, k), schema=SCHEMA) for k, _, _ in bounds])
    table = table.sort_by("sample")
    return _finish(out_dir, table, manifest, executor, chunks_run=len(pending),
                   chunks_skipped=len(bounds) - len(pending))


def _finish(out_dir: Path, table: pa.Table, manifest: dict, executor: str, *, chunks_run: int,
            chunks_skipped: int) -> CampaignResult:
    from .report import figures, io

    settings = {k: manifest[k] for k in ("source", "seed", "samples", "chunk_size", "scenario_digest",
                                         "simulator", "campaign", "model")} | {"executor": executor}
    summary = {"provenance": io.provenance(settings)} | summarize(table)
    with io.atomic_output(out_dir) as out:
        pq.write_table(table, out.path("samples.parquet"))
        out.write_text("summary.json", io.dumps(summary))
        out.path("histograms.png").write_bytes(figures.png_bytes(histogram_figure(table)))
    return CampaignResult(out_dir=out_dir, table=table, summary=summary, chunks_run=chunks_run,
                          chunks_skipped=chunks_skipped)


__all__ = ["CampaignResult", "CampaignSpec", "METRICS", "PARAMETERS", "SCHEMA", "SIMULATORS", "parse_campaign",
           "progress_bar", "run_campaign", "run_chunk", "sample_parameters", "scenario_digest", "split_scenario",
           "stderr_progress", "summarize"]

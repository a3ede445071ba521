"""Shared tolerances and fixtures. Each tolerance says why it is what it is."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("robustarm", max_examples=40, deadline=None, derandomize=True)
settings.load_profile("robustarm")

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

# Closed-form algebra evaluated in float64 (a few dozen flops): round-off only.
EXACT = dict(rtol=1e-12, atol=1e-12)
# Central finite differences with h = 1e-5 on O(1)-scaled smooth functions:
# truncation ~h^2 = 1e-10, round-off ~eps/h = 1e-11, times the function scale.
FINITE_DIFFERENCE = dict(rtol=1e-6, atol=1e-6)
FD_STEP = 1e-5
# A Riccati solution from a Schur method on a 2n x 2n problem of condition ~1e4:
# residual relative to the constant term.
RICCATI_RESIDUAL = 1e-10
# Integrator at rtol 1e-7/atol 1e-9 against a closed form or a 1e-12 reference
# over 10 s: global error a few hundred times the local tolerance.
SIMULATION = dict(rtol=0.0, atol=5e-6)
# The convergence requirement for the chapter-4 tracking, rad.
TRACKING_BOUND = 5e-3


@dataclass(frozen=True)
class OpaqueArm:
    """An ArmModel with no regressor and of no known family."""

    base: object  # an ArmModel

    @property
    def n_joints(self):
        return self.base.n_joints

    def mass_matrix(self, q):
        return self.base.mass_matrix(q)

    def coriolis(self, q, qdot):
        return self.base.coriolis(q, qdot)

    def gravity(self, q):
        return self.base.gravity(q)


@pytest.fixture(autouse=True)
def _no_progress_unless_asked(monkeypatch):
    """Progress lines (rate-limited, robustarm.progress) only in the tests that ask for them (INTERVAL = 0): a
    test's stderr then holds what it checks, whichever test first met a cold compile of the engine."""
    from robustarm import progress

    monkeypatch.setattr(progress, "INTERVAL", 3600.0)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260514)


@pytest.fixture
def seed_spec():
    from robustarm import PoleClusteringSpec

    # Section 4.2 of the dissertation, with r = 0.6 (ERRATA.md).
    return PoleClusteringSpec(n_joints=2, delta_f=0.5, delta_e=40.0, delta=0.1, alpha1=0.1, alpha2=2000.0,
                              epsilon1=0.012, epsilon2=0.0015, r=0.6, Q=1.0)


def scenario_batch(scenarios, K=None, *, law=None):
    """Scenarios made from one (``robustarm.pipeline.perturbed``'s copies) as one compiled ``BatchSpec``, under the
    robust law with gain ``K`` or under ``law``: what ``simulate_many`` lowers (``robustarm.simulation.run.lower``)."""
    import robustarm as ra
    from robustarm.simulation.run import lower

    first = scenarios[0]
    law = ra.ComputedTorqueLaw(first.nominal, K) if law is None else law
    return lower([s.plant for s in scenarios], law, first.reference, np.array([s.q0 for s in scenarios]),
                 np.array([s.qdot0 for s in scenarios]), [s.options for s in scenarios])


def batch_from_scenario(scenario, *, K, **overrides):
    """One scenario as a compiled ``BatchSpec`` of the robust law with gain ``K``, ``overrides`` replacing its fields
    (the engine's own tests build batches the scenario files do not state)."""
    import dataclasses

    n = scenario.n_joints
    spec = scenario_batch([scenario], np.zeros((n, 2 * n)))   # K itself is checked by BatchSpec, not the law
    # the one member's values shared, so that an override may give per-member arrays of any batch length
    shared = {name: getattr(spec, name)[0] for name in ("q0", "qdot0")}
    shared |= {name: float(getattr(spec, name)[0]) for name in ("mass_error", "coriolis_error", "gravity_error",
                                                                "payload")}
    for name in ("viscous", "coulomb", "noise_q", "noise_qdot"):   # a row (n,) would read as one value a member
        row = getattr(spec, name)[0]
        shared[name] = float(row[0]) if np.all(row == row[0]) else row[None]
    shared |= {"noise_stream": None, "actuators": None if spec.actuators is None else spec.actuators[0]}
    return dataclasses.replace(spec, K=K, law=None, **(shared | overrides))


def write_scenario(tmp_path, text: str, name: str = "s.toml"):
    """``text`` written to ``tmp_path / name``; the path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    """``robustarm ARGV`` in-process: exit status, stdout, stderr."""
    from robustarm.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last printed digit."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


# --- Pole placement and noise (chapter 3, CTMS DC motor) ---------------------
# K against exact rational arithmetic: a few dozen float64 roundings of 1.1e-16
# each; 1e-14 is also what pins the CTMS poles, whose k2 cancels K_b to 1 part
# in 1.5e7 (1e-14 * 1.5e7 = 1.5e-7 relative in the characteristic coefficients).
GAIN_EXACT = dict(rtol=1e-14, atol=0.0)
# Distinct closed-loop poles against the requested ones (eig of the scaled loop,
# and of the physical loop, which LAPACK's geev balances itself): K to a few
# ulps, amplified by that 1.5e7 cancellation and a pole condition <= ~1e2 gives
# <= ~1e-7; measured <= 4e-8 on CTMS.
POLE_RTOL = 1e-6
# Characteristic coefficients of the closed loop (np.poly of its eigenvalues,
# which are exact for a nearby matrix): the float64 K perturbs them by ~2e-9
# relative on CTMS (ulp * 1.5e7); 5x margin.
CHARPOLY_RTOL = 1e-8
# An m-fold pole moves by |p| * delta**(1/m) under a relative coefficient error
# delta, so repeated CTMS poles can only be checked to CHARPOLY_RTOL**(1/m)
# (2e-3 for m = 3, 1e-2 for m = 4; measured 3e-4 and 3e-3). Keyed by m.
REPEATED_POLE_RTOL = {m: CHARPOLY_RTOL ** (1.0 / m) for m in (2, 3, 4)}
# Random well-conditioned systems (cond(W_c) < 1e3), normwise ||K1 - K2|| / ||K||:
# canonical form, Ackermann and control.acker differ by ~cond(W_c) * eps * (Horner
# growth ~1e2), measured <= 4e-14 over 3000 draws; control.place (scipy's YT
# iteration, converged to its own tolerance) by up to 1.1e-9.
GAIN_CROSSCHECK = 1e-12
PLACE_CROSSCHECK = 1e-8
# forced_response (matrix exponential of the sampled system) against a DC gain,
# after the slowest pole has decayed by e^-30: round-off only.
STEADY_STATE = dict(rtol=1e-9, atol=0.0)
# The brief's bound on how much the process-noise amplitude may change between
# the pole sets {-1,-2,-3} and {-10,-20,-30}.
POLE_INDEPENDENCE = 0.05
# |C F| a / omega against the exact amplitude: the next term of the Neumann
# series is |C A_cl F| / (omega |C F|) = 0.035 / (100 * 0.02) = 1.75 %.
HIGH_FREQUENCY_APPROXIMATION = 0.03
# Closed-form amplitude against forced_response from rest, sine fitted over the
# last 20 periods: its linear interpolation of the input between 200 samples a
# period shrinks the sine by (omega dt)^2 / 12 = 8.2e-5 (measured 8.2e-5; the
# transient has decayed by > e^-15). With the frequency-weighted K_n the output
# is a ~20x cancellation, so up to 20x that relatively (measured 2.2e-4).
NOISE_SIMULATION = dict(rtol=1e-3, atol=0.0)

# --- PID (tests/test_pid.py) ---
# Ku, omega_u from np.roots of a degree-<=14 polynomial plus Newton polishing,
# against a closed form: round-off times the root's condition (observed <= 4e-15
# over 1500 random third-order plants; 1e-10 leaves room for worse conditioning).
ROOT_FIND = dict(rtol=1e-10, atol=0.0)
# Ours vs control.stability_margins: two independent root finds of the same
# crossing, each to round-off (observed <= 4e-15).
MARGINS = dict(rtol=1e-10, atol=0.0)
# The reaction-curve tangent from a 1e-4 s sampled step response: central
# differences err by ~dt^2 |y'''| / 6 ~ 1e-9 and the discrete argmax moves the
# steepest point by <= dt, which changes L and R only to second order (observed 1e-9).
DENSE_STEP = dict(rtol=0.0, atol=1e-8)
# LSODA at rtol 1e-8 / atol 1e-10 over 30 s against python-control's exact
# (matrix-exponential) step response of the same linear loop; the state
# reaches ~10 rad and the kick ~600 V, so the global error is ~1e-7.
PID_LOOP = dict(rtol=0.0, atol=1e-6)
# Step metrics from 1 ms samples with linear interpolation of crossings:
# error ~ dt^2 |y''| / (8 |y'|) (observed 4e-7 s); the sampled peak misses the
# true one by up to |y''| (dt/2)^2 / 2, ~1e-7 of the step (observed 1e-5 %).
SAMPLED_TIME = dict(rtol=0.0, atol=2e-6)
SAMPLED_PERCENT = dict(rtol=0.0, atol=1e-4)

# --- Robustness verification (tests/test_verification.py) ---
# The adversarial search must reach the closed-form worst candidates of the
# decoupled seed loop (E = -/+delta_e I, F = -/+delta_f I): eigenvalues of a 4x4
# loop with entries ~1.5e3 carry ~1e-12 relative round-off, each H-inf norm its
# bisection's rtol 1e-9 (observed differences <= 1e-14); 1e-8 covers both.
ADVERSARY_REACHES_CANDIDATE = 1e-8
# The fragile 4-joint gain's designed worst direction puts its weak mode at
# Re s = (delta_e - c (1 - delta_f)) / 2 = 0.375 rad/s, while 200 random samples
# (seed 0) peak at -0.24 rad/s: a gap of 0.61; the search must close most of it.
ADVERSARY_MARGIN = 0.45
# eq. (4.6) against the simulated dynamics: e'' - (I + F) u - E e' computed from
# the plant's forward dynamics cancels terms ~K x ~ 4e3 rad/s^2 down to ||w|| ~ 3,
# so float64 round-off leaves ~1e-16 * 4e3 * cond(M) ~ 1e-11 rad/s^2 (observed 1.6e-13).
EQ_4_6_IDENTITY = dict(rtol=0.0, atol=1e-8)

# --- LMI strip design (tests/test_lmi_strip.py) ---
# hinf_norm of a sampled A_c against the certified robust gamma: python-control's
# Hamiltonian bisection stops at rtol 1e-9, so the computed norm may exceed the true
# one by that much (the worst vertex measured sits 4.5e-4 below gamma).
LMI_HINF_RTOL = 1e-8
# Eigenvalues of a sampled A_c (||A_c|| <~ 3e3, distinct poles) against the strip edges:
# LAPACK's geev errs by ~eps ||A_c|| cond(V) <~ 1e-10; the guarantee itself is strict
# (the closest vertex measured is 6e-3 inside the strip).
LMI_POLE_ATOL = 1e-9
# Multi-input robust placement, eigenvalues of A - B K against the requested
# poles: Bauer-Fike, |lambda - p| <= cond_2(X) ||E|| with E the backward error of
# forming A - B K and of LAPACK's eig, ~ n eps (||A|| + ||B|| ||K||); this factor
# on n eps is the margin (measured <= 0.05 of the bound on SciPy's and
# python-control's cases).
BAUER_FIKE_FACTOR = 10.0


# --- The studio as a user starts it (tests/test_studio*.py) ---
# Start-up imports Panel and Bokeh and designs the scenario: ~5 s alone on this 2-core machine. On a fresh
# clone whose numba cache is still cold the server's first run compiles the engine (minutes, beside the
# workers compiling it too), so 900 s only fails a server that never listens.
STUDIO_STARTUP_SECONDS = 900.0
# The brief's bound on a clean stop after SIGTERM or Ctrl-C.
STUDIO_STOP_SECONDS = 20.0


_DERIVED_BOUNDS: dict = {}


@pytest.fixture
def derived_bounds_once(monkeypatch):
    """The bounds ``[uncertainty]`` implies, derived once per worker for the same box, path and horizon
    (``UncertaintySettings.bounds`` memoised on its pickled arguments): for the tests of what a command does
    with the derived bounds (design, optimize, verify, the studio, the reproduction, the shipped scenarios'
    loads), each of which would otherwise derive the seed box's (~5 s) or the UR5's (~17 s) bounds again. The
    value is the one the first derivation in the worker returned; the derivation itself is
    tested, with its progress, without this fixture."""
    import pickle

    from robustarm.scenario.uncertainty import UncertaintySettings

    derive = UncertaintySettings.bounds

    def bounds(self, reference, t_final, progress=None):
        key = pickle.dumps((self, reference, t_final))
        if key not in _DERIVED_BOUNDS:
            _DERIVED_BOUNDS[key] = derive(self, reference, t_final, progress=progress)
        return _DERIVED_BOUNDS[key]

    monkeypatch.setattr(UncertaintySettings, "bounds", bounds)


def closed_loop_by_hand(K, E, F):
    """``A - B K + B [0 E] - B F K`` (eq. 4.14) and ``B``, built by hand (not through ``closed_loop_matrix``)."""
    n = K.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), np.zeros((n, n))]])
    B = np.vstack([np.zeros((n, n)), np.eye(n)])
    return A - B @ K + B @ np.hstack([np.zeros((n, n)), E]) - B @ F @ K, B


def sampled_hinf_peak(Ac, B) -> float:
    """``max_w ||(jw - Ac)^-1 B||_2`` on a dense grid (0 and 20,000 log-spaced frequencies in [1e-4, 1e5] rad/s),
    refined around the best sample: a lower bound on the H-inf norm, independent of ``robustarm.lti``."""
    import scipy.optimize

    def gain(w: float) -> float:
        return float(np.linalg.norm(np.linalg.solve(1j * w * np.eye(len(Ac)) - Ac, B), 2))

    w = np.concatenate([[0.0], np.logspace(-4, 5, 20000)])
    values = [gain(x) for x in w]
    i = int(np.argmax(values))
    out = scipy.optimize.minimize_scalar(lambda x: -gain(x), bounds=(w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]),
                                         method="bounded", options={"xatol": 1e-10})
    return max(values[i], -out.fun)


def broken_independently(K, spec, E, F) -> str | None:
    """What ``(E, F)`` breaks of the guarantee, checked without the library's check: SciPy's eigenvalues of the
    hand-built closed loop against the strip, then the sampled H-inf peak against ``delta`` (past the library's
    ``NORM_INFLATION``, as its own check requires); None if neither."""
    import scipy.linalg

    from robustarm.analysis.margin import NORM_INFLATION

    Ac, B = closed_loop_by_hand(K, E, F)
    real = scipy.linalg.eigvals(Ac).real
    if np.any(real >= -spec.alpha1):
        return "right edge"
    if np.any(real <= -spec.alpha2):
        return "left edge"
    return "hinf" if sampled_hinf_peak(Ac, B) > spec.delta * (1.0 + NORM_INFLATION) else None


def children_of(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux: /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(entry.name))
            except (OSError, IndexError, ValueError):
                pass
    return found


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (Linux: /proc)."""
    try:
        return (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]) != "Z"
    except OSError:
        return False


class StudioProcess:
    """``robustarm studio ARGV --port 0 --no-browser`` through the installed console script (the one a user
    runs), its stdout and stderr drained by threads so the server never blocks on a full pipe."""

    def __init__(self, *argv):
        import subprocess
        import sys
        import threading

        script = Path(sys.executable).with_name("robustarm")   # the venv's console script, beside its python
        assert script.exists(), f"no console script {script}: install the package (make venv)"
        self.process = subprocess.Popen([str(script), "studio", *map(str, argv), "--port", "0", "--no-browser"],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        self._listening = threading.Event()
        self._threads = [threading.Thread(target=self._drain, args=(stream, lines), daemon=True)
                         for stream, lines in ((self.process.stdout, self.stdout), (self.process.stderr, self.stderr))]
        for thread in self._threads:
            thread.start()

    def _drain(self, stream, lines: list[str]) -> None:
        for line in stream:
            lines.append(line)
            if line.startswith("robustarm studio: serving"):
                self._listening.set()
        self._listening.set()   # the stream closed: the process ended (url() says how)

    def url(self) -> str:
        """The page's URL, from the line announcing it, once the server listens."""
        import re

        assert self._listening.wait(STUDIO_STARTUP_SECONDS), f"no URL after {STUDIO_STARTUP_SECONDS} s"
        for line in self.stdout:
            found = re.fullmatch(r"robustarm studio: serving (.+) at (http://\S+) \(Ctrl-C to stop\)\n", line)
            if found:
                return found.group(2)
        raise AssertionError(f"the studio did not announce a URL (exit {self.process.poll()}): "
                             f"{''.join(self.stdout + self.stderr)[-2000:]}")

    def stop(self, sig) -> int:
        """Send ``sig``; the exit status once the process and its output end (within STUDIO_STOP_SECONDS)."""
        self.process.send_signal(sig)
        code = self.process.wait(STUDIO_STOP_SECONDS)
        for thread in self._threads:
            thread.join(STUDIO_STOP_SECONDS)
        return code

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


# The suite's longest tests, run first. `make test` hands the workers two tests at a time (xdist's
# --maxschedchunk=2), so the first two go to one worker and the next two to the other: the whole reproduction
# (which compiles the seed arm's closed form and the planar and SERIAL gain laws) on one; on the other the
# comparison and every law on the UR5 (the seed arm's and the SERIAL arm's other law kinds), so the two compile
# different code at the same time rather than one waiting on the other's compile lock. The rest follow longest
# first, each to whichever worker is free, so neither sits idle at the end. Only the order changes.
LONG_FIRST = (
    "tests/test_cli.py::test_reproduce_writes_report_and_results",
    "tests/test_actuators.py::test_a_ur5_with_a_motor_at_every_joint_runs_alike_on_both_engines",
    "tests/test_cli.py::test_compare_runs_every_law_compiled_with_the_effects_as_the_reference_path_does",
    "tests/test_compiled_laws.py::test_every_law_runs_compiled_as_on_the_reference_path[ur5_circle]",
    "tests/test_uncertainty_bounds.py::test_a_campaign_over_the_box_confirms_the_guarantee_on_every_sample",
    "tests/test_scenario.py::test_every_shipped_scenario_loads[ur5_circle_uncertainty]",
    "tests/test_cli_robustness.py::test_verify_json_and_out",
    "tests/test_dist.py::test_the_wheel_installed_outside_the_repository_designs_and_simulates_a_shipped_scenario",
)


def pytest_collection_modifyitems(config, items):
    rank = {nodeid: i for i, nodeid in enumerate(LONG_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid, len(rank)))   # stable: the rest in their order

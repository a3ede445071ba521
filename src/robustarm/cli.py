"""The ``robustarm`` command: parse, call the library, write.

Exit status: 0 on success, 2 on bad input (one line on stderr), 1 when a
simulation stopped early (its files are written, with the status) or on an
internal failure.

Each command imports what it needs when it runs (the figures and matplotlib,
the compiled engine and numba, pyarrow, Panel), so ``robustarm design`` loads
no more than the design does.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import traceback
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import _validate, outputs, progress
from ._signals import Terminated, sigterm_as_interrupt
from .errors import ExecutorLost, InputError, NoCertifiedDesign, Status, UncertifiableBounds
from .limits import VERIFY_SAMPLES
from .report import io

if TYPE_CHECKING:
    from .scenario import JointScenario, Scenario


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise _UsageError(message)


def _version() -> str:
    from . import __version__

    return __version__


def _directory(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a directory path, got {text!r}")
    return Path(text)


def _scenario(text: str) -> Path:
    """A command's scenario argument: an existing file, else a shipped scenario's name
    (:func:`robustarm.scenario.shipped.resolve_scenario`, the one resolution of every command)."""
    from .scenario.shipped import resolve_scenario

    try:
        return resolve_scenario(text, argument=None)
    except InputError as exc:  # argparse says "argument scenario: ..." before it
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_out(args) -> None:
    """Every command's ``--out``, checked before anything is computed (:func:`robustarm.outputs.check_output_dir`).

    A campaign's directory may hold the campaign ``--resume`` continues: its
    contents are the campaign's to check.
    """
    if getattr(args, "out", None) is not None:
        outputs.check_output_dir(args.out, args.command, replace=args.command != "campaign")


def _parser() -> argparse.ArgumentParser:
    from .studies.strip import OBJECTIVES  # imports the pipeline, which every command runs anyway

    parser = _Parser(prog="robustarm", description="Design, certify and simulate robust controllers for robot arms.")
    parser.add_argument("--version", action="version", version=f"robustarm {_version()}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    design = sub.add_parser("design", help="gains and certificate of a scenario's controller")
    design.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    design.add_argument("--json", action="store_true", help="print one JSON object")
    simulate = sub.add_parser("simulate", help="simulate a scenario; write trajectory.csv, metrics.json, figures")
    simulate.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    simulate.add_argument("--out", type=_directory, required=True)
    simulate.add_argument("--animate", nargs="?", const="gif", default=None, choices=["gif", "mp4"],
                          help="also write motion.gif (or motion.mp4: needs ffmpeg or the video extra)")
    ver = sub.add_parser("verify", help="check the robust guarantee by sampling, adversarial search and the real plant")
    ver.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    ver.add_argument("--samples", type=int, default=1000)
    ver.add_argument("--seed", type=int, default=0)
    ver.add_argument("--delta-w", type=float, default=None, help="bound on ||w|| to check the real plant against")
    ver.add_argument("--json", action="store_true")
    ver.add_argument("--out", type=_directory, default=None, help="write verification.json and figures here")
    opt = sub.add_parser("optimize", help="the best certified design for an objective (the optimal strip)")
    opt.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    opt.add_argument("--objective", default="min_peak_torque", choices=list(OBJECTIVES))
    opt.add_argument("--method", default="riccati", choices=["riccati", "lmi"])
    opt.add_argument("--torque-limit", type=float, default=None, help="N m per joint (else the scenario's)")
    opt.add_argument("--voltage-limit", type=float, default=None,
                     help="V per joint the motors may need ([actuators]; none unless given)")
    opt.add_argument("--max-evaluations", type=int, default=200)
    opt.add_argument("--json", action="store_true")
    camp = sub.add_parser("campaign", help="Monte Carlo campaign over the scenario's [campaign] uncertainty")
    camp.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    camp.add_argument("--samples", type=int, required=True)
    camp.add_argument("--seed", type=int, default=0)
    camp.add_argument("--executor", default="local", help="local (all cores) or dask://HOST:PORT")
    camp.add_argument("--out", type=_directory, default=Path("out/campaign"))
    camp.add_argument("--resume", action="store_true", help="continue an interrupted campaign in --out")
    camp.add_argument("--engine", default="auto", choices=["auto", "batched", "reference"],
                      help="batched: the compiled engine; reference: the adaptive SciPy path; auto (default): "
                           "batched where it applies (planar, seed, DH and URDF arms; joint references and Cartesian "
                           "paths)")
    comp = sub.add_parser("compare", help="PID, PD+gravity, computed torque, adaptive, sliding mode and the robust "
                                          "law on the same plant, reference and perturbations")
    comp.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    comp.add_argument("--controllers", default=None,
                      help="comma-separated names (default: the scenario's [compare] controllers, else all)")
    comp.add_argument("--json", action="store_true", help="print one JSON object")
    comp.add_argument("--out", type=_directory, default=None,
                      help="write report.html, comparison.json, comparison.csv and figures here")
    comp.add_argument("--animate", nargs="?", const="gif", default=None, choices=["gif", "mp4"],
                      help="with --out: also write motion.gif (or .mp4) of the robust run")
    bnd = sub.add_parser("bounds", help="the perturbation bounds delta_f, delta_e, delta_w the scenario's "
                                        "[uncertainty] implies (sound upper, searched lower)")
    bnd.add_argument("scenario", type=_scenario, help=SCENARIO_HELP)
    bnd.add_argument("--json", action="store_true", help="print one JSON object (per bound: upper, lower, gap, "
                                                         "closed, cells, seconds, status)")
    bnd.add_argument("--time-limit", type=float, default=None, metavar="S",
                     help="s of wall time for the whole derivation, > 0, instead of the scenario's [uncertainty] "
                          "time_limit (default 60): when it runs out each bound's branch and bound stops with a sound, "
                          "looser upper bound (status time_limit); an upper bound it could not close is inf "
                          "(not closed)")
    studio = sub.add_parser("studio", help="a live design page in the browser on a scenario (default: the "
                                           "dissertation's chapter 4)")
    studio.add_argument("scenario", type=_scenario, nargs="?", default=None, help=SCENARIO_HELP)
    studio.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    studio.add_argument("--port", type=int, default=5006, help="port (default 5006; 0 picks a free one)")
    studio.add_argument("--no-browser", action="store_true", help="do not open a browser")
    studio.add_argument("--budget", type=float, default=None,
                        help="seconds a page's computation may take before it is stopped (default 10)")
    studio.add_argument("--token", default=None, help="the token every request needs (default: a random one off "
                                                      "loopback, printed in the URL; none on 127.0.0.1)")
    repro = sub.add_parser("reproduce", help="reproduce the dissertation: report.html, results.json, figures")
    repro.add_argument("--out", type=_directory, required=True)
    warm = sub.add_parser("warmup", help="compile the engine into numba's cache for the scenarios' runs (default: "
                                         "every kind, from the shipped scenarios); share it with NUMBA_CACHE_DIR")
    warm.add_argument("scenarios", type=_scenario, nargs="*", help=SCENARIO_HELP)
    warm.add_argument("--jobs", type=int, default=None, help="processes compiling at once (default: one per core)")
    scen = sub.add_parser("scenarios", help="list the scenarios shipped with robustarm (their names work wherever "
                                            "a command takes a scenario file)")
    scen.add_argument("--json", action="store_true", help="print one JSON object")
    init = sub.add_parser("init", help="copy a shipped scenario into a directory, to edit (never overwrites a file)")
    init.add_argument("name", help="a shipped scenario's name (robustarm scenarios lists them)")
    init.add_argument("directory", type=_directory, nargs="?", default=Path("."),
                      help="where NAME.toml is written (default: the current directory; created if missing)")
    return parser


SCENARIO_HELP = "a scenario file, or the name of a shipped one (robustarm scenarios lists them)"


def _progress(text: str) -> None:
    print(f"robustarm: {text}", file=sys.stderr, flush=True)


def _print_design(summary: dict) -> None:
    np.set_printoptions(precision=6, suppress=False, linewidth=120)
    print("P =\n" + str(np.asarray(summary["P"])))
    print("K =\n" + str(np.asarray(summary["K"])))
    print("closed-loop poles: " + ", ".join(f"{re:.6g}{im:+.6g}j" for re, im in summary["closed_loop_poles"]))
    print(f"epsilon1 = {summary['epsilon1']:.6g}, epsilon2 = {summary['epsilon2']:.6g}, r = {summary['r']:.6g}"
          + (f"  (chosen by rule: {', '.join(summary['chosen_by_rule'])})" if summary["chosen_by_rule"] else ""))
    print(f"alpha2' = {summary['alpha2_prime']:.6g}, ||T_xw||inf = {summary['hinf_norm']:.6g}")
    print("certificate:")
    for key, value in summary["certificate"].items():
        print(f"  {key:26s} {value:.6g}" if isinstance(value, float) else f"  {key:26s} {value}")


def _print_joint_design(summary: dict, indent: str = "") -> None:
    for key, value in summary.items():
        if isinstance(value, dict):
            print(f"{indent}{key}:")
            _print_joint_design(value, indent + "  ")
            continue
        if isinstance(value, (list, np.ndarray)):
            value = " ".join(np.array2string(np.asarray(value), precision=6, separator=", ").split())
        print(f"{indent}{key:32s} {value:.6g}" if isinstance(value, float) else f"{indent}{key:32s} {value}")


def _cmd_design(args) -> int:
    from .pipeline.arm import design_summary
    from .pipeline.bounds import bounds_design_summary
    from .scenario import JointScenario, load_scenario

    scenario = load_scenario(args.scenario)
    joint = isinstance(scenario, JointScenario)
    design = _design(scenario, args.scenario)
    if joint:
        from .pipeline.joint import joint_design_summary  # the PID stack and python-control: single joints only

        summary = joint_design_summary(design)
    else:
        summary = design_summary(design)
    if not joint and scenario.bounds is not None:
        summary["from_uncertainty"] = bounds_design_summary(scenario, design)
    if args.json:
        print(io.dumps(summary | {"provenance": io.provenance(_settings(args.scenario, scenario))}), end="")
    else:
        (_print_joint_design if joint else _print_design)(summary)
        if "from_uncertainty" in summary:
            _print_from_uncertainty(summary["from_uncertainty"])
    return 0


def _print_from_uncertainty(block: dict) -> None:
    print("bounds from [uncertainty]:")
    print(f"  delta_f = {block['delta_f']:.6g}, delta_e = {block['delta_e']:.6g} (sound upper bounds x "
          f"{block['bounds_margin']:g})")
    print("  " + block["verdict"])
    for key, value in block["condition_margins"].items():
        print(f"  {key:26s} {value:.6g}")


def _cmd_bounds(args) -> int:
    from .pipeline.bounds import scenario_bounds
    from .scenario import read_toml
    from .scenario.uncertainty import with_time_limit

    if args.time_limit is not None:
        _validate.positive_number("--time-limit", args.time_limit)
    data = read_toml(args.scenario)
    if args.time_limit is not None:   # before the scenario is read: a from_uncertainty one derives within it too
        data = with_time_limit(data, args.time_limit)
    try:
        scenario = _arm_scenario(args.scenario, data)
    except UncertifiableBounds as exc:   # from_uncertainty, bounds no design can use: the bounds are the answer
        bounds = exc.bounds
        settings = {"scenario": str(args.scenario), "data": data}
        if hasattr(bounds.family.nominal, "provenance"):
            settings["model"] = bounds.family.nominal.provenance()
    else:
        try:
            bounds = scenario_bounds(scenario, progress=_progress)
        except InputError as exc:
            raise InputError(f"{args.scenario}: {exc}") from None
        settings = _settings(args.scenario, scenario)
    summary = bounds.as_dict()
    if args.json:
        print(io.dumps(summary | {"provenance": io.provenance(settings)}), end="")
        return 0
    print(bounds.verdict)
    for name, unit in (("delta_f", ""), ("delta_e", " 1/s"), ("delta_w", " rad/s^2")):
        pair, worst = getattr(bounds, name), bounds.worst[name]
        print(f"  {name}: upper {pair.upper_text(unit)} ({pair.method}), lower {pair.lower:.6g}{unit}, gap "
              f"{100 * pair.gap:.3g} % ({pair.cells} cells, {pair.seconds:.3g} s, {pair.status}); worst at t = "
              f"{worst.t:.4g} s, q = {np.round(worst.q, 4).tolist()}, qdot = {np.round(worst.qdot, 4).tolist()}, "
              + ", ".join(f"{k} = {v:.4g}" for k, v in worst.parameters.items()))
    return 0


def _simulate_joint(args, scenario: JointScenario) -> int:
    from .pipeline import joint as joint_jobs
    from .report import figures, joint_figures

    run = _run(scenario, args.scenario)
    header, columns = joint_jobs.joint_trajectory_columns(run.result)
    metrics = {"metrics": run.summary(),
               "design": joint_jobs.joint_design_summary(run.design), "noise_gain": run.noise_gain,
               "provenance": io.provenance(_settings(args.scenario, scenario))}
    limit = getattr(getattr(run.design, "controller", None), "output_limit", None)
    with io.atomic_output(args.out, "simulate") as out:
        out.write_text("trajectory.csv", io.csv_text(header, columns))
        out.write_text("metrics.json", io.dumps(metrics))
        if len(run.result.t) > 1:
            out.figure("response.png", lambda: figures.png_bytes(joint_figures.step_figure(
                {"y": run.result}, title="Step response", limit=limit)))
            out.figure("states.png", lambda: figures.png_bytes(joint_figures.states_figure(run.result)))
    drawn = _figures_drawn(out.figure_failures())
    m, peaks = run.metrics, metrics["metrics"]
    figures_text = (f"overshoot {m.overshoot_percent:.3g} %, 2 % settling {m.settling_time:.4g} s, "
                    f"steady-state error {m.steady_state_error:.3g}, ") if m is not None else ""
    print(f"{run.result.status}: {figures_text}peak |y| {peaks['peak_abs_output']:.4g}, "
          f"peak |u| {peaks['peak_abs_control']:.4g}; wrote {args.out}/")
    if run.result.status != "success":
        print(f"robustarm: simulation stopped early ({run.result.status}): {run.result.message}", file=sys.stderr)
        return 1
    return 0 if drawn else 1


def _figures_drawn(failures: str) -> bool:
    """False (after one line on stderr) when a figure could not be drawn (``failures``: the output directory's
    :meth:`~robustarm.outputs.OutputDir.figure_failures`); its data files are written."""
    if failures:
        print(f"robustarm: {_one_line(failures)}", file=sys.stderr)
    return not failures


def _cmd_simulate(args) -> int:
    from .pipeline.arm import design_summary, trajectory_columns
    from .report import figures, pictures
    from .scenario import JointScenario, load_scenario

    _check_animation(args.animate)
    scenario = load_scenario(args.scenario)
    if isinstance(scenario, JointScenario):
        if args.animate:  # refused, not ignored: a single joint has no arm to draw
            raise InputError(f"--animate: {args.scenario} is a single-joint scenario ([plant] model = "
                             f"{scenario.data['plant'].get('model')!r}), which has no arm to animate; "
                             "drop --animate (response.png and states.png show its run)")
        return _simulate_joint(args, scenario)
    run = _run(scenario, args.scenario)
    header, columns = trajectory_columns(run.result)
    metrics = {"engine": run.result.engine, "metrics": run.metrics.as_dict(), "design": design_summary(run.design),
               "rhs_evaluations": run.result.rhs_evaluations,
               "provenance": io.provenance(_settings(args.scenario, scenario))}
    with io.atomic_output(args.out, "simulate") as out:
        out.write_text("trajectory.csv", io.csv_text(header, columns))
        out.write_text("metrics.json", io.dumps(metrics))
        if len(run.result.t) > 1:
            out.figure("joint_angles.png", lambda: figures.png_bytes(figures.tracking_figure(run.result)))
            out.figure("errors.png", lambda: figures.png_bytes(figures.error_figure(run.result)))
            out.figure("torques.png", lambda: figures.png_bytes(figures.torque_figure(run.result)))
            if run.result.voltage is not None:
                out.figure("drives.png", lambda: figures.png_bytes(figures.drive_figure(run.result)))
            out.figure("arm.png" + (f", motion.{args.animate}" if args.animate else ""),
                       lambda: pictures.write_pictures(out, scenario, run.result, animate=args.animate))
    drawn = _figures_drawn(out.figure_failures())
    m = run.metrics
    drives = "" if not m.peak_voltage else (
        "; peak |V| = " + ", ".join(f"{v:.4g}" for v in m.peak_voltage) + " V, peak |i| = "
        + ", ".join(f"{v:.4g}" for v in m.peak_current) + " A, energy " + f"{sum(m.energy):.4g} J")
    print(f"{run.result.status}: max |e| after {m.settle_time:g} s = "
          + ", ".join(f"{v:.3e}" for v in m.max_error_after_settle) + " rad; peak |tau| = "
          + ", ".join(f"{v:.4g}" for v in m.peak_torque) + f" N m{drives}; wrote {args.out}/")
    if not run.result.ok:
        print(f"robustarm: simulation stopped early ({run.result.status}): {run.result.message}", file=sys.stderr)
        return 1
    return 0 if drawn else 1


def _check_animation(fmt: str | None) -> None:
    """Fail before simulating when the animation cannot be written (mp4 without ffmpeg)."""
    if fmt is None:
        return
    from .report import arm_drawing

    try:
        arm_drawing.check_writer(fmt)
    except RuntimeError as exc:
        raise InputError(f"--animate {fmt}: {exc}") from None


def _settings(path: Path, scenario) -> dict:
    """The scenario's path and parsed data, the engine it runs on (``[simulation] engine``, ``"auto"`` resolved)
    and what a URDF/DH arm was built from (its file's SHA-256)."""
    out = {"scenario": str(path), "data": scenario.data}
    if hasattr(scenario, "simulator"):
        out["engine"] = scenario.simulator
    model = getattr(scenario, "nominal", None)
    if hasattr(model, "provenance"):
        out["model"] = model.provenance()
    return out


def _design(scenario, path: Path):
    """The scenario's design; a design-time InputError names the file and [controller]."""
    from .pipeline.arm import design_scenario

    try:
        return design_scenario(scenario)
    except InputError as exc:
        raise InputError(f"{path}: [controller] {exc}") from None


def _run(scenario, path: Path, design=None):
    """Design and simulate; an InputError from the engine names the file (its message names the key)."""
    from .pipeline.arm import run_scenario

    design = _design(scenario, path) if design is None else design
    try:
        return run_scenario(scenario, design)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def _arm_scenario(path: Path, data: dict | None = None) -> Scenario:
    """The arm scenario at ``path`` (or of ``data``, its document as read from ``path``, when given)."""
    from .scenario import Scenario, load_scenario, parse_scenario

    scenario = load_scenario(path) if data is None else parse_scenario(data, source=str(path))
    if not isinstance(scenario, Scenario):
        raise InputError(f"{path}: [plant] model: this command needs an arm scenario "
                         f"(model = 'seed_two_link', 'planar', 'dh' or 'urdf')")
    return scenario


def _cmd_verify(args) -> int:
    from .report import figures, verification_figures
    from .studies.verify import verify_scenario

    scenario = _arm_scenario(args.scenario)
    _validate.integer("--samples", args.samples, 1, VERIFY_SAMPLES)
    _validate.integer("--seed", args.seed, 0)
    if args.delta_w is not None and not (np.isfinite(args.delta_w) and args.delta_w > 0):
        raise InputError(f"--delta-w: expected a number > 0, got {args.delta_w}")
    design = _design(scenario, args.scenario)
    try:
        verified = verify_scenario(scenario, samples=args.samples, seed=args.seed, delta_w=args.delta_w,
                                   design=design, progress=_progress)
    except InputError as exc:
        raise InputError(f"{args.scenario}: {exc}") from None
    check, use = verified.check, verified.bound_use
    summary = verified.as_dict()
    if args.out is not None:
        with io.atomic_output(args.out, "verify") as out:
            out.write_text("verification.json", io.dumps(summary | {"provenance": io.provenance(
                _settings(args.scenario, scenario) | {"samples": args.samples, "seed": args.seed})}))
            out.figure("pole_cloud.png", lambda: figures.png_bytes(verification_figures.pole_cloud_figure(check)))
            out.figure("bound_use.png", lambda: figures.png_bytes(verification_figures.bound_use_figure(use)))
            out.figure("margin.png", lambda: figures.png_bytes(verification_figures.margin_figure(verified.margin)))
    drawn = args.out is None or _figures_drawn(out.figure_failures())
    if args.json:
        print(io.dumps(summary | {"provenance": io.provenance(_settings(args.scenario, scenario)
                                                  | {"samples": args.samples, "seed": args.seed})}), end="")
    else:
        print(check.verdict)
        print(f"  inside strip: {check.inside_strip_fraction:.4%} of {check.samples} samples; real parts "
              f"{check.min_real_part:.6g} .. {check.max_real_part:.6g} (strip {-check.alpha2:g} .. {-check.alpha1:g})")
        print(f"  worst ||T_xw||inf {check.worst_hinf_norm:.6g} (delta = {check.delta:g})")
        margin = verified.margin
        print(f"  guaranteed margin: certified for ||E|| < k delta_e, ||F|| < k delta_f up to k = {margin.lower:.4g}; "
              f"broken ({margin.broken_condition}) above k = {margin.upper:.4g}")
        print("  real plant: " + use.verdict)
        if verified.tube is not None:
            print("  tube: " + verified.tube.verdict)
    result = verified.run.result
    if not result.ok:
        print(f"robustarm: simulation stopped early ({result.status}): {result.message}", file=sys.stderr)
    return 0 if verified.confirmed and drawn else 1


def _cmd_optimize(args) -> int:
    from .pipeline.arm import design_summary
    from .pipeline.bounds import bounds_design_summary
    from .studies.lmi import lmi_summary, optimize_lmi
    from .studies.strip import optimize_strip

    scenario = _arm_scenario(args.scenario)
    if args.max_evaluations < 1:
        raise InputError(f"--max-evaluations: expected an integer >= 1, got {args.max_evaluations}")
    for flag, value, unit in (("--torque-limit", args.torque_limit, "N m"),
                              ("--voltage-limit", args.voltage_limit, "V")):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise InputError(f"{flag}: expected a number > 0 ({unit}), got {value}")
    limits = {"torque_limit": args.torque_limit, "voltage_limit": args.voltage_limit}
    try:
        if args.method == "lmi":
            result = optimize_lmi(scenario, objective=args.objective, **limits)
            summary = lmi_summary(result)
        else:
            result = optimize_strip(scenario, objective=args.objective, max_evaluations=args.max_evaluations,
                                    progress=_progress, **limits)
            summary = design_summary(result.design) | result.as_dict()
    except NoCertifiedDesign as exc:  # a search that found nothing: its status, exit 1
        if args.json:
            print(io.dumps({"status": exc.status, "message": str(exc), "run_status": exc.run_status,
                            "method": args.method, "objective": args.objective,
                            "provenance": io.provenance(_settings(args.scenario, scenario))}), end="")
        raise
    run = result.result if args.method == "lmi" else result.run.result  # the design on the scenario's manoeuvre
    summary |= {"method": args.method, "status": Status.SUCCESS if run.ok else run.status}
    if scenario.bounds is not None:  # bounds = "from_uncertainty": the spec's deltas and how they were found
        summary["from_uncertainty"] = (bounds_design_summary(scenario, result.design) if args.method == "riccati"
                                       else {"bounds": scenario.bounds.as_dict(), "bounds_margin": scenario.bounds_margin,
                                             "delta_f": scenario.spec.delta_f, "delta_e": scenario.spec.delta_e,
                                             "certified": bool(summary["certificate"]["holds"])})
    if args.json:
        print(io.dumps(summary | {"provenance": io.provenance(_settings(args.scenario, scenario)
                                                  | {"objective": args.objective})}), end="")
    else:
        print(f"{args.method} design, objective {args.objective}: value {summary['value']:.6g}; peak torque "
              + ", ".join(f"{p:.4g}" for p in summary["peak_torque"]) + " N m"
              + ("" if "peak_voltage" not in summary else
                 "; needed peak voltage " + ", ".join(f"{v:.4g}" for v in summary["peak_voltage"]) + " V"))
        for key, value in summary["parameters"].items():
            print(f"  {key:12s} {value:.6g}")
        print("  certificate holds:", summary["certificate"]["holds"])
        if "condition_margins" in summary.get("from_uncertainty", {}):
            _print_from_uncertainty(summary["from_uncertainty"])
    if not run.ok:  # a certified design whose run on the manoeuvre stopped: its figures are NaN, its status says why
        print(f"robustarm: simulation stopped early ({run.status}): {run.message}", file=sys.stderr)
        return 1
    return 0


def _cmd_campaign(args) -> int:
    from .report.campaign_figures import histogram_png  # pyarrow and the pools only for this command
    from .studies.campaign import run_campaign, stderr_progress

    result = run_campaign(args.scenario, samples=args.samples, seed=args.seed, executor=args.executor,
                          out_dir=args.out, resume=args.resume, progress=stderr_progress, simulator=args.engine,
                          histograms=histogram_png)
    print(f"{result.samples} samples, {result.passed_fraction:.1%} passed; wrote {args.out}/ "
          f"(summary.json, samples.parquet, histograms.png)")
    return 0


def _cmd_compare(args) -> int:
    from .studies.compare import METRICS, compare_controllers
    from .report import compare_report
    from .report.controller_figures import LABELS

    if args.animate and args.out is None:
        raise InputError(f"--animate: expected --out DIR to write motion.{args.animate} into")
    _check_animation(args.animate)
    scenario = _arm_scenario(args.scenario)
    names = None if args.controllers is None else tuple(n.strip() for n in args.controllers.split(",") if n.strip())
    design = _design(scenario, args.scenario)
    comparison = compare_controllers(scenario, names, design=design, progress=_progress)
    settings = _settings(args.scenario, scenario) | {"controllers": [o.name for o in comparison.outcomes]}
    drawn = True
    if args.out is not None:
        _, failures = compare_report.write_comparison(comparison, args.out, settings=settings, animate=args.animate)
        drawn = _figures_drawn(failures)
    if args.json:
        print(io.dumps(comparison.as_dict() | {"provenance": io.provenance(settings)}), end="")
    else:
        print(f"{'controller':24s} {'status':10s} " + " ".join(f"{m:>22s}" for m in METRICS))
        for outcome in comparison.outcomes:
            if outcome.figures is None:
                print(f"{LABELS[outcome.name]:24s} skipped: {outcome.skipped}")
                continue
            print(f"{LABELS[outcome.name]:24s} {outcome.figures.status:10s} "
                  + " ".join(f"{getattr(outcome.figures, m):22.4g}" for m in METRICS))
        for outcome in comparison.outcomes:
            if outcome.note:
                print(f"note, {LABELS[outcome.name]}: {outcome.note}")
        if args.out is not None:
            print(f"wrote {args.out}/")
    failed = [o for o in comparison.outcomes if o.stopped_early]
    if failed:
        first = next(f for f in (failed[0].figures, *failed[0].sweep) if f.status != Status.SUCCESS)
        print(f"robustarm: runs stopped early for: {', '.join(o.name for o in failed)} (on the scenario's plant or a "
              f"sweep plant; each run's status is in the results; the first, {failed[0].name}: {first.status}: "
              f"{first.message})", file=sys.stderr)
        return 1
    return 0 if drawn else 1


def _cmd_reproduce(args) -> int:
    from .report.reproduce import write_reproduction
    from .studies.reproduction import reproduce_all

    path = write_reproduction(reproduce_all(_progress), args.out, progress=_progress)
    print(f"wrote {path}")
    return 0


def _cmd_studio(args) -> int:
    from .scenario import read_toml
    from .scenario.shipped import shipped_path
    from .studio.jobs import DEFAULT_BUDGET
    from .studio.serve import serve_studio

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port: expected an integer in [0, 65535], got {args.port}")
    budget = DEFAULT_BUDGET if args.budget is None else args.budget
    if not (np.isfinite(budget) and 0 < budget <= 86400):
        raise InputError(f"--budget: expected a number of seconds in (0, 86400], got {args.budget!r}")
    if args.token is not None and not (8 <= len(args.token) <= 256 and args.token.isascii()
                                       and args.token.isprintable() and " " not in args.token):
        raise InputError("--token: expected 8 to 256 printable ASCII characters without spaces, got "
                         f"{len(args.token)} characters")
    if args.scenario is None:
        source, data = "robustarm/scenarios/seed_two_link.toml", read_toml(shipped_path("seed_two_link"))
    else:
        source, data = str(args.scenario), read_toml(args.scenario)
    return serve_studio(data, source, host=args.host, port=args.port, open_browser=not args.no_browser,
                        announce=lambda text: print(text, flush=True), budget=budget, token=args.token)


def _cmd_warmup(args) -> int:
    import time

    from .pipeline.warmup import warmup
    from .simulation.compiled.jit import cache_location

    start = time.perf_counter()
    done = warmup(args.scenarios or None, jobs=args.jobs, progress=_progress)
    what = "1 combination" if len(done) == 1 else f"{len(done)} combinations"
    print(f"compiled {what} of kinds in {time.perf_counter() - start:.1f} s into {cache_location()}")
    return 0


def _cmd_scenarios(args) -> int:
    from .scenario.shipped import shipped_scenarios

    shipped = shipped_scenarios()
    if args.json:
        print(io.dumps({"scenarios": [{"name": s.name, "description": s.description, "path": str(s.path)}
                                      for s in shipped]}), end="")
        return 0
    width = max((len(s.name) for s in shipped), default=0)
    for s in shipped:
        print(f"{s.name:<{width}}  {s.description}")
    return 0


def _cmd_init(args) -> int:
    from .scenario.shipped import copy_shipped

    print(f"wrote {copy_shipped(args.name, args.directory)}")
    return 0


COMMANDS = {"design": _cmd_design, "simulate": _cmd_simulate, "verify": _cmd_verify, "optimize": _cmd_optimize,
            "campaign": _cmd_campaign, "compare": _cmd_compare, "reproduce": _cmd_reproduce,
            "bounds": _cmd_bounds, "studio": _cmd_studio, "warmup": _cmd_warmup,
            "scenarios": _cmd_scenarios, "init": _cmd_init}


MESSAGE_CHARACTERS = 2000
"""The longest error line printed: a message echoing a huge value (one 50 MB string) is clipped."""


def _one_line(exc: BaseException) -> str:
    text = _validate.clip_echoes(" ".join(str(exc).split()))
    if len(text) > MESSAGE_CHARACTERS:
        text = f"{text[:MESSAGE_CHARACTERS]}... (clipped: {len(text)} characters)"
    return text


def _quiet():
    """Numerical and plotting warnings off: a run's trouble is its status, not a RuntimeWarning on stderr."""
    stack = contextlib.ExitStack()
    stack.enter_context(np.errstate(all="ignore"))
    stack.enter_context(warnings.catch_warnings())
    warnings.simplefilter("ignore", RuntimeWarning)
    # matplotlib's (legends, layouts), which it attributes to the first caller outside it: the report layer.
    # A URDF parser's warnings are not passed on (models.robots checks what it needs by name).
    for module in (r"matplotlib(\.|$)", r"robustarm\.report(\.|$)"):
        warnings.filterwarnings("ignore", category=UserWarning, module=module)
    return stack


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status.

    2: a usage error or bad input (:class:`~robustarm.errors.InputError`), one
    line; 1: a run that stopped early, a search that found nothing (said in
    the output), a campaign whose executor went away (one line; ``--resume``
    continues), or an internal error (one line ``internal error: ...``;
    ``--debug`` shows the traceback); 130: interrupted (SIGINT); 143: terminated
    (SIGTERM, which cleans up as SIGINT does).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    with sigterm_as_interrupt():
        return _main(argv)


def _main(argv: list[str]) -> int:
    debug = "--debug" in argv
    try:
        args = _parser().parse_args(argv)
        _check_out(args)
        with _quiet() if not debug else contextlib.nullcontext(), progress.reporting(_progress):
            return COMMANDS[args.command](args)
    except SystemExit as exc:  # --help and --version print and exit through argparse
        return int(exc.code or 0)
    except _UsageError as exc:
        print(f"robustarm: error: {exc} (see robustarm --help)", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"robustarm: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except NoCertifiedDesign as exc:
        print(f"robustarm: {exc.status}: {_one_line(exc)}", file=sys.stderr)
        return 1
    except ExecutorLost as exc:
        print(f"robustarm: {_one_line(exc)}", file=sys.stderr)
        return 1
    except Terminated:
        print("robustarm: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("robustarm: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (``robustarm design S | head``): nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:  # not bad input: a numerical library's error or a bug
        if debug:
            traceback.print_exc()
        print(f"robustarm: internal error: {type(exc).__name__}: {_one_line(exc)} (run with --debug for the "
              "traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

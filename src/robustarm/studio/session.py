"""The studio's state, without a page: a scenario document edited key by key, designed and run after each edit.

The document (the scenario's parsed TOML) is the one truth: every control of the page is a key of one of its
tables, an edit writes that key and the whole document is read again by :func:`robustarm.scenario.parse_scenario`
(so a bad value gets the message a file would: the table, the key, the expected and received value), designed
and simulated. An edit that cannot be designed keeps the last valid design in view and says why
(:attr:`Outcome.message`, e.g. "(4.15): need 0 < epsilon1 < 0.0125"). The page (:mod:`.page`) only draws.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import tomli_w

from ..errors import InputError
from ..outputs import dumps, provenance
from ..pipeline.arm import ScenarioRun, design_summary, run_scenario
from ..pipeline.bounds import bounds_design_summary, with_derived_deltas
from ..pipeline.joint import JointRun, joint_design_summary, run_joint
from ..scenario import JointScenario, PidSettings, Scenario, ScenarioError, parse_scenario, read_toml_text
from ..models.actuators import DRIVES
from ..scenario.actuators import MOTOR_KEYS
from ..scenario.joint import ANTI_WINDUP, PID_TUNINGS
from ..scenario.task import kept_paths

DESIGN_KEYS = ("delta_f", "delta_e", "delta", "alpha1", "alpha2", "epsilon1", "epsilon2", "r", "Q")
"""The robust design's parameters: one control each, ``[controller]`` keys."""
PLANT_KEYS = ("mass", "coriolis", "gravity", "payload", "viscous", "coulomb")
"""``[plant.perturbation]``: the true plant's errors, payload and friction."""
DRIVE_KEYS = MOTOR_KEYS + ("gear_ratio", "voltage_limit", "current_limit", "drive")
OPTIONAL = {"epsilon1", "epsilon2", "r", "Q", "payload", "viscous", "coulomb", "torque_limit", "current_limit",
            "back_emf_constant", "rotor_damping"}
"""Keys a blank control removes from the document (the rule, or the default, chooses them)."""


def _tables_array(value) -> bool:
    """True for an array of tables (``[[uncertainty.body]]``): no one control edits it."""
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


@dataclass(frozen=True)
class Control:
    """One editable key: its table (dotted, as in the file), its key, and whether a blank removes it."""

    table: str
    key: str

    @property
    def label(self) -> str:
        """The control's label: the scenario key (``[table] key`` where the key alone is ambiguous)."""
        return self.key

    @property
    def optional(self) -> bool:
        return self.key in OPTIONAL


@dataclass(frozen=True)
class Outcome:
    """What an edit did: ``ok`` (the design and run on screen are the edit's), the message, which control it names."""

    ok: bool
    message: str
    control: Control | None = None
    seconds: float = 0.0


def _get(document: Mapping, table: str) -> dict | None:
    node: Any = document
    for part in table.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node if isinstance(node, dict) else None


def _table(document: dict, table: str) -> dict:
    node = document
    for part in table.split("."):
        node = node.setdefault(part, {})
    return node


@dataclass
class Results:
    """The last valid design and run (a :class:`ScenarioRun` or :class:`JointRun`), with the scenario they came from."""

    scenario: Scenario | JointScenario
    run: ScenarioRun | JointRun
    seconds: float


class Session:
    """A scenario document under edit; :attr:`results` the last valid design and run.

    Parameters
    ----------
    data : dict
        The parsed TOML document.
    source : str
        Where it came from (messages name it).

    Raises
    ------
    ScenarioError
        When the document itself cannot be designed and run (the studio starts from a valid scenario).
    """

    def __init__(self, data: Mapping, source: str = "<scenario>"):
        self.source = source
        self.document = copy.deepcopy(dict(data))
        self.results: Results | None = None
        self._paths: dict = {}
        self._bounds_scenario: Scenario | None = None   # the one that derived the bounds in view
        outcome = self._evaluate(self.document)
        if not outcome.ok:
            message = outcome.message
            raise ScenarioError(message if message.startswith(source) else f"{source}: {message}")

    def copy(self) -> "Session":
        """Another session on the same document and results, without designing again (a new page starts from
        the server's session; an edit is computed on a copy and applied only if it is still wanted)."""
        other = object.__new__(Session)
        other.source, other.document, other.results = self.source, copy.deepcopy(self.document), self.results
        other._paths, other._bounds_scenario = self._paths, self._bounds_scenario   # the IK kept, shared
        return other

    @classmethod
    def from_text(cls, text: str, source: str) -> "Session":
        """A session on an uploaded document's text (checked as a file is: size, nesting, TOML).

        An uploaded document may name robots (``robot = "ur5"``) but no file (``path``): the page reads no file
        of the machine it is served from.
        """
        data = read_toml_text(text, source)
        for table in ("plant", "true_plant"):
            if isinstance(data.get(table), Mapping) and "path" in data[table]:
                raise ScenarioError(f"{source}: [{table}] path: an uploaded scenario cannot name a file of the "
                                    "server; use robot = \"...\" or start the studio on the file "
                                    "(robustarm studio SCENARIO)")
        return cls(data, source)

    # --- what the page shows ----------------------------------------------------------------------

    @property
    def kind(self) -> str:
        """``"arm"``, ``"pid"`` or ``"state_feedback"``."""
        scenario = self.results.scenario
        if isinstance(scenario, Scenario):
            return "arm"
        return "pid" if isinstance(scenario.controller, PidSettings) else "state_feedback"

    def controls(self) -> dict[str, tuple[Control, ...]]:
        """The page's controls, by group: every design parameter, the plant's, and the drives' and ranges' keys
        the document has."""
        doc = self.document
        if self.kind != "arm":
            table = _get(doc, "controller") or {}
            return {"controller": tuple(Control("controller", k) for k, v in table.items()
                                        if k != "type" and isinstance(v, (int, float, str, list)))}
        design = [Control("controller", k) for k in DESIGN_KEYS
                  if not (k in ("delta_f", "delta_e") and (_get(doc, "controller") or {}).get("bounds")
                          == "from_uncertainty")]
        groups = {"design": tuple(design),
                  "plant": tuple(Control("plant.perturbation", k) for k in PLANT_KEYS)
                  + (Control("simulation", "torque_limit"),)}
        for table in ("actuators", "uncertainty"):
            values = _get(doc, table)
            if values is not None:
                keys = DRIVE_KEYS if table == "actuators" else tuple(values)
                groups[table] = tuple(Control(table, k) for k in keys
                                      if (k in values or k in OPTIONAL) and not isinstance(values.get(k), dict)
                                      and not _tables_array(values.get(k))   # [[uncertainty.body]]: edited as a file
                                      and (not isinstance(values.get(k), str) or k == "drive"))
        return groups

    def value(self, control: Control):
        """The document's value of ``control`` (None when absent: the rule's or the default)."""
        table = _get(self.document, control.table)
        return None if table is None else table.get(control.key)

    def chosen(self, control: Control):
        """What the design used for a key the document leaves out (epsilon1, epsilon2, r: the rule's), else None."""
        run = self.results.run
        if control.table == "controller" and isinstance(run, ScenarioRun):
            return {"epsilon1": run.design.epsilon1, "epsilon2": run.design.epsilon2, "r": run.design.r}.get(
                control.key)
        return None

    def admissible(self, control: Control) -> str:
        """The admissible range of a design parameter from (4.15)/(4.19), for the text beside its control."""
        run = self.results.run if self.results else None
        if not isinstance(run, ScenarioRun) or control.table != "controller":
            return ""
        spec, cert = run.design.spec, run.design.certificate
        e1 = run.design.epsilon1
        return {
            "delta_f": "0 < delta_f < 1 (4.15)",
            "delta_e": "delta_e > 0; (4.15): epsilon1 < (1 - delta_f)/delta_e",
            "delta": "delta > 0: the required ||T_xw||inf <= delta (4.13)",
            "alpha1": f"0 <= alpha1 < alpha2 = {spec.alpha2:.6g} (4.12)",
            "alpha2": f"(4.19): alpha2 >= {cert.alpha2_min:.6g} (the smallest certifiable)",
            "epsilon1": f"(4.15): 0 < epsilon1 < {spec.epsilon1_bound:.6g}",
            "epsilon2": f"(4.15)-(4.16): 0 < epsilon2 < {spec.epsilon2_bound(e1):.6g}",
            "r": "(4.19): r >= 0.5",
            "Q": "Q > 0: a number (q I) or 2n diagonal entries",
        }.get(control.key, "")

    def choices(self, control: Control) -> tuple[str, ...]:
        """The values a text key may take (a PID's tuning rule, its anti-windup), or () for a free value."""
        if control.table == "controller" and control.key == "tuning":
            return PID_TUNINGS
        if control.table == "controller" and control.key == "anti_windup":
            return ANTI_WINDUP
        if control.table == "actuators" and control.key == "drive":
            return DRIVES
        return ()

    def rounding(self, digits=(4, 3, 2)) -> list[tuple[int, float]]:
        """A state-feedback design's sensitivity to rounding its gain: the largest real part of the closed-loop
        poles with K rounded to each number of significant figures (chapter 3's rounded gain); [] otherwise."""
        run = self.results.run
        design = getattr(run, "design", None)
        if not isinstance(run, JointRun) or not hasattr(design, "pole_condition") or design.integral:
            return []
        plant = self.results.scenario.plant
        A, B = np.asarray(plant.A), np.asarray(plant.B)
        out = []
        for d in digits:
            K = np.vectorize(lambda v: float(f"{v:.{d}g}"))(design.K)
            out.append((d, float(np.max(np.linalg.eigvals(A - B @ K).real))))
        return out

    # --- edits ----------------------------------------------------------------------------------------

    def set(self, control: Control, value) -> Outcome:
        """Write ``value`` (None or "" removes an optional key) and design and run again.

        A value the scenario refuses, or a design the spec makes infeasible, leaves :attr:`document` and
        :attr:`results` as they were and returns the message.
        """
        document = copy.deepcopy(self.document)
        table = _table(document, control.table)
        if value is None or value == "":
            if not control.optional:
                return Outcome(False, f"[{control.table}] {control.key}: a value is required", control)
            table.pop(control.key, None)
        else:
            table[control.key] = value
        if not _get(document, "plant.perturbation"):
            _get(document, "plant").pop("perturbation", None)
        if control.table == "uncertainty":
            self._bounds_scenario = None
        outcome = self._evaluate(document, control)
        if outcome.ok:
            self.document = document
        return outcome

    def _evaluate(self, document: dict, control: Control | None = None) -> Outcome:
        start = time.perf_counter()
        try:
            data = document
            if self._bounds_scenario is not None and isinstance(self._bounds_scenario, Scenario):
                data = with_derived_deltas(document, self._bounds_scenario)
            with kept_paths(self._paths):   # an edit of the design does not solve the path's IK again
                scenario = parse_scenario(data, source=self.source)
            if isinstance(scenario, Scenario):
                if scenario.bounds is not None:
                    self._bounds_scenario = scenario
                run = run_scenario(self._fast(scenario))
            else:
                run = run_joint(scenario)
        except (ScenarioError, InputError) as exc:   # bad values, infeasible specs, uncertifiable bounds
            return Outcome(False, str(exc), control)
        seconds = time.perf_counter() - start
        if isinstance(scenario, Scenario) and scenario.bounds is None and self._bounds_scenario is not None:
            scenario = dataclasses.replace(scenario, bounds=self._bounds_scenario.bounds,
                                           bounds_margin=self._bounds_scenario.bounds_margin)
        self.results = Results(scenario=scenario, run=run, seconds=seconds)
        status = run.result.status
        text = f"designed and simulated in {1e3 * seconds:.0f} ms ({status})"
        return Outcome(True, text, control, seconds)

    @staticmethod
    def _fast(scenario: Scenario) -> Scenario:
        """The scenario on the compiled engine (Dormand-Prince at its tolerances) when it can run it."""
        if scenario.engine != "reference" or scenario.compiled_refusal:
            return scenario
        return dataclasses.replace(scenario, engine="dopri5")

    # --- export ---------------------------------------------------------------------------------------

    def to_toml(self) -> str:
        """The document on screen as TOML: it loads back to the same design."""
        return tomli_w.dumps(_plain(self.document))

    def results_json(self) -> str:
        """The design, the run's metrics and the document, with provenance."""
        results = self.results
        run = results.run
        if isinstance(run, ScenarioRun):
            design = design_summary(run.design)
            if results.scenario.bounds is not None:
                design |= {"from_uncertainty": bounds_design_summary(results.scenario, run.design)}
            metrics = run.metrics.as_dict()
        else:
            design, metrics = joint_design_summary(run.design), run.summary()
        return dumps({"design": design, "metrics": metrics, "scenario": self.document}
                     | {"provenance": provenance({"source": self.source, "data": self.document})})


def _plain(value):
    """The document with NumPy scalars as Python numbers (TOML writes what JSON would)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise InputError(f"document: a non-finite number {value!r} cannot be written to TOML")
    return value


def parse_value(text: str):
    """A control's text as a TOML value: a number, a list of numbers, or a string; "" for none."""
    text = text.strip()
    if not text:
        return ""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text

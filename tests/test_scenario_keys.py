"""The scenario keys' registry (``robustarm.scenario.keys``): the one table the parser reads and the reference is
generated from, so that no key is accepted without being documented. Parsing only: nothing is simulated."""

from __future__ import annotations

import ast
import dataclasses
import tomllib
from pathlib import Path

import pytest

from conftest import ROOT, SCENARIOS
from robustarm.scenario import keys, load_scenario
from robustarm.scenario._tables import Table
from robustarm.scenario.keys import REGISTRY, UnregisteredKey, key_spec, reference_rst, table_spec

PARSER = ROOT / "src" / "robustarm" / "scenario"


def _kind(document: dict) -> str:
    plant = document.get("plant", {})
    return "joint" if plant.get("model") in keys.JOINT_MODELS else "arm"


def _registered(kind: str, table: str, data: dict, seen: list) -> None:
    """Every key of ``data`` (the TOML table ``table``) registered; sub-tables and arrays of tables walked."""
    spec = table_spec(kind, table)
    for key, value in data.items():
        name = f"{table}.{key}"
        if isinstance(value, dict) and key not in spec.by_name:
            _registered(kind, name, value, seen)   # a sub-table: [plant.perturbation], [compare.adaptive]
            continue
        key_spec(kind, table, key)
        seen.append((kind, table, key))
        if key == "links":
            for i, row in enumerate(value):
                _registered(kind, f"{name}[{i}]", row, seen)
        elif isinstance(value, dict):   # base, tool: a key whose value is a table
            _registered(kind, name, value, seen)


def test_every_key_of_every_shipped_scenario_is_registered():
    """(a) What the shipped files use is documented (``test_scenario.py`` parses each of them through the
    registry-checked parser: ``test_every_shipped_scenario_loads``)."""
    seen: list = []
    files = sorted(SCENARIOS.glob("*.toml"))
    assert files
    for path in files:
        document = tomllib.loads(path.read_text())
        kind = _kind(document)
        for table, data in document.items():
            assert table in keys.top_level(kind), (path.name, table)
            _registered(kind, table, data, seen)
    assert {kind for kind, _, _ in seen} == {"arm", "joint"}


# -- (b) every key the parser's source reads is registered for its table ---------------------------------------------

HELPERS = {"vector": 1, "_non_negative": 1, "_values": 1, "_range": 1, "_positive": 1, "_transform": 1}
"""The helpers that read a key: the table is their first argument, the key the one at this index."""

TABLES = {
    ("arm.py", "_arm", "table"): "plant", ("arm.py", "_slotine_li_arm", "table"): "plant",
    ("arm.py", "_perturbed", "table"): "plant.perturbation", ("arm.py", "_spec", "table"): "controller",
    ("arm.py", "_check_from_uncertainty", "table"): "controller", ("arm.py", "_reference", "table"): "reference",
    ("arm.py", "_options", "table"): "simulation", ("arm.py", "parse_arm_scenario", "initial"): "initial",
    ("robots.py", "_gravity", "table"): "plant", ("robots.py", "_link", "table"): "plant.links",
    ("robots.py", "dh_chain", "table"): "plant", ("robots.py", "_transform", "sub"): "plant.base",
    ("robots.py", "_armature", "table"): "plant", ("robots.py", "urdf_arm", "table"): "plant",
    ("task.py", "task_reference", "table"): "reference",
    ("compare.py", "parse_compare", "table"): "compare",
    ("campaign.py", "parse_campaign", "table"): "campaign",
    ("uncertainty.py", "parse_uncertainty", "table"): "uncertainty",
    ("uncertainty.py", "_bodies", "row"): "uncertainty.body", ("uncertainty.py", "_ellipsoid", "sub"): "uncertainty.ellipsoid",
    ("actuators.py", "_motors", "table"): "actuators", ("actuators.py", "parse_actuators", "table"): "actuators",
    ("joint.py", "_plant", "table"): "plant", ("joint.py", "_pid", "table"): "controller",
    ("joint.py", "_poles", "table"): "controller", ("joint.py", "_state_feedback", "table"): "controller",
    ("joint.py", "_noise", "table"): "noise", ("joint.py", "parse_joint_scenario", "controller"): "controller",
    ("joint.py", "parse_joint_scenario", "ref"): "reference", ("joint.py", "parse_joint_scenario", "sim"): "simulation",
}
"""Which table each reading function's variable is (a new reader must be added here: the test says so)."""

MAPPINGS = {"data", "plant", "gains", "REGISTRY"}
"""Variables that are plain mappings (a parsed document, a dict), not tables: their ``.get`` reads no key."""

LAW_TABLES = {("compare.py", "_gains", "sub")}
"""``[compare.<law>]``: the keys come from ``control.tuning.GAINS`` (checked against the registry below)."""


def _assignments(tree: ast.AST) -> dict:
    out: dict = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            out.setdefault(node.targets[0].id, node.value)
    return out


def _reads(path: Path):
    """``(function, variable, keys or None, line)`` of every key read in ``path``: ``var.get("key")``,
    ``var.mark("key")`` and the helpers; a key given by a name is resolved through the loops, the function's and
    the module's assignments (None: not resolved)."""
    tree = ast.parse(path.read_text())
    module = _assignments(tree)
    for function in [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]:
        local = _assignments(function)
        params = {a.arg for a in function.args.args + function.args.kwonlyargs}
        parents = {child: node for node in ast.walk(function) for child in ast.iter_child_nodes(node)}

        def loop(name: str, at: ast.AST):
            """What the loop binding ``name`` around ``at`` iterates over, and the name's place in a tuple target."""
            while at in parents:
                at = parents[at]
                binders = [at] if isinstance(at, ast.For) else getattr(at, "generators", [])
                for binder in binders:
                    targets = binder.target.elts if isinstance(binder.target, ast.Tuple) else [binder.target]
                    for place, target in enumerate(targets):
                        if isinstance(target, ast.Name) and target.id == name:
                            return binder.iter, place if isinstance(binder.target, ast.Tuple) else None
            return None

        def strings(node, depth=0):
            if depth > 8:
                return None
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                return {node.value}
            if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
                parts = [strings(e.value if isinstance(e, ast.Starred) else e, depth + 1) for e in node.elts]
                return None if None in parts else set().union(*parts)
            if isinstance(node, ast.Dict):
                return strings(ast.Tuple(elts=node.keys), depth + 1)
            if isinstance(node, (ast.BinOp, ast.IfExp)):
                a, b = ((node.left, node.right) if isinstance(node, ast.BinOp) else (node.body, node.orelse))
                a, b = strings(a, depth + 1), strings(b, depth + 1)
                return None if a is None or b is None else a | b
            if isinstance(node, ast.Subscript):
                return strings(node.value, depth + 1)
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in ("items", "keys"):
                return strings(node.func.value, depth + 1)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "keys":
                return set(getattr(keys, node.attr))   # a tuple of the registry's module: keys.MOTOR_KEYS
            bound = loop(node.id, node) if isinstance(node, ast.Name) else None
            if bound is not None:
                over, place = bound
                if place is None or place == 0 and isinstance(over, ast.Call):   # a loop over d.items(): the keys
                    return strings(over, depth + 1)
                if isinstance(over, (ast.Tuple, ast.List)) and all(isinstance(e, ast.Tuple) for e in over.elts):
                    return strings(ast.Tuple(elts=[e.elts[place] for e in over.elts]), depth + 1)
                return None
            if isinstance(node, ast.Name):
                for scope in (local, module):
                    if node.id in scope:
                        return strings(scope[node.id], depth + 1)
            return None

        for node in ast.walk(function):
            if not isinstance(node, ast.Call):
                continue
            if isinstance(node.func, ast.Attribute) and node.func.attr in ("get", "mark") \
                    and isinstance(node.func.value, ast.Name) and node.args:
                var, key = node.func.value.id, node.args[0]
            elif isinstance(node.func, ast.Name) and len(node.args) > HELPERS.get(node.func.id, 99) \
                    and isinstance(node.args[0], ast.Name):
                var, key = node.args[0].id, node.args[HELPERS[node.func.id]]
            else:
                continue
            if isinstance(key, ast.Name) and key.id in params and loop(key.id, key) is None and key.id not in local:
                continue   # a helper's own parameter: its callers pass the literal, and are scanned
            yield function.name, var, strings(key), node.lineno


def test_every_key_the_parser_reads_is_registered_for_its_table():
    """(b) A key no shipped file uses is caught too: every key literal the parser's source passes to ``get``,
    ``mark`` or a helper reading a key is registered for the table that function reads."""
    problems, read = [], 0
    for path in sorted(PARSER.glob("*.py")):
        if path.name in ("keys.py", "_tables.py"):
            continue
        kind = "joint" if path.name == "joint.py" else "arm"
        for function, var, names, line in _reads(path):
            where = f"{path.name}:{line} {function}"
            if var in MAPPINGS or (path.name, function, var) in LAW_TABLES:
                continue
            table = TABLES.get((path.name, function, var))
            if table is None:
                problems.append(f"{where}: which table is {var!r}? add it to TABLES")
            elif names is None:
                problems.append(f"{where}: a key the scan cannot resolve (give it as a literal)")
            else:
                for name in sorted(names):
                    read += 1
                    if name not in table_spec(kind, table).by_name:
                        problems.append(f"{where}: [{table}] {name} is not registered")
    assert not problems, "\n".join(problems)
    assert read > 150


def test_the_compare_law_tables_are_the_tuning_rules_gains():
    from robustarm.control.tuning import GAINS

    for law, names in GAINS.items():
        assert tuple(k.name for k in table_spec("arm", f"compare.{law}").keys) == tuple(names)
    assert "robust" not in GAINS and ("arm", "compare.robust") not in REGISTRY


# -- (c) every entry documented ---------------------------------------------------------------------------------------

def test_every_registry_entry_has_a_type_a_default_and_a_meaning():
    assert {kind for kind, _ in REGISTRY} == set(keys.SCENARIO_KINDS)
    for (kind, name), spec in REGISTRY.items():
        assert spec.summary.strip(), name
        assert spec.keys or spec.same_as, name
        for key in spec.keys:
            where = f"{kind} [{name}] {key.name}"
            assert key.type_text.strip() and key.meaning.strip(), where
            assert key.default_text.strip(), f"{where}: a computed or None default needs its phrase"
            assert key.value is not keys.COMPUTED or key.default, where
            assert not key.choices or key.kind == (str,), where
            if key.value not in (keys.REQUIRED, keys.COMPUTED, None) and key.kind is not None:
                assert isinstance(key.value, key.kind), where


def test_the_registry_defaults_are_the_librarys():
    """The defaults the parser takes from the registry are those of the objects it builds."""
    from robustarm.kinematics.dh import DhLink
    from robustarm.models.dc_motor import DcMotor, DcMotorJoint
    from robustarm.simulation.closed_loop import SimulationOptions

    def check(kind, table, instance, names):
        for name in names:
            value = key_spec(kind, table, name).value
            assert (list(value) if isinstance(value, list) else value) == (
                list(getattr(instance, name)) if isinstance(value, list) else getattr(instance, name)), (table, name)

    check("arm", "simulation", SimulationOptions(t_final=1.0), (
        "output_dt", "rtol", "atol", "method", "divergence_bound", "max_rhs_evaluations", "control_period",
        "noise_seed"))
    check("arm", "plant.links", DhLink(), ("a", "alpha", "d", "theta", "joint", "mass", "com", "armature",
                                           "motor_inertia", "gear_ratio"))
    motor = DcMotor(resistance=1.0, inductance=1e-3, torque_constant=0.1, back_emf_constant=0.1,
                    rotor_inertia=1e-4, rotor_damping=0.0)
    check("joint", "plant", DcMotorJoint(motor), ("gear_ratio", "link_mass", "link_length", "link_damping",
                                                  "link_inertia", "output"))
    assert key_spec("arm", "compare", "controllers").default == "all of them, in that order"


# -- (d) the guard works -----------------------------------------------------------------------------------------------

def _without(monkeypatch, kind: str, table: str, key: str) -> None:
    spec = REGISTRY[(kind, table)]
    assert key in spec.by_name
    monkeypatch.setitem(REGISTRY, (kind, table),
                        dataclasses.replace(spec, keys=tuple(k for k in spec.keys if k.name != key)))


@pytest.mark.parametrize("table, key", [("simulation", "t_final"), ("simulation", "engine"), ("initial", "q"),
                                        ("plant", "model"), ("controller", "bounds_margin"),
                                        ("plant.perturbation", "viscous")])
def test_a_key_removed_from_the_registry_cannot_be_read(monkeypatch, table, key):
    """(d) Parsing a file with the key (or one the parser reads anyway) fails as a programming error, not as the
    user's: the registry is what the parser reads."""
    load_scenario(SCENARIOS / "seed_two_link.toml")
    _without(monkeypatch, "arm", table, key)
    with pytest.raises(UnregisteredKey, match=rf"\[{table}\] {key} .*not in robustarm.scenario.keys.REGISTRY"):
        load_scenario(SCENARIOS / "seed_two_link.toml")
    assert not issubclass(UnregisteredKey, ValueError)   # the CLI's internal error, never exit 2


def test_a_joint_key_removed_from_the_registry_cannot_be_read(monkeypatch):
    load_scenario(SCENARIOS / "seed_one_link_pid.toml")
    _without(monkeypatch, "joint", "controller", "tuning")
    with pytest.raises(UnregisteredKey, match=r"\[controller\] tuning"):
        load_scenario(SCENARIOS / "seed_one_link_pid.toml")


def test_the_parser_cannot_disagree_with_the_registry():
    table = Table("<test>", "simulation", {"engine": "rk4"})
    assert table.get("engine") == "rk4" and Table("<t>", "simulation", {}).get("engine") == "auto"
    with pytest.raises(UnregisteredKey, match="default 'reference' is not the registry's 'auto'"):
        table.get("engine", "reference")
    with pytest.raises(UnregisteredKey, match="reads"):
        table.get("engine", kind=int)
    with pytest.raises(UnregisteredKey, match="computed"):
        table.get("settle_time")
    with pytest.raises(UnregisteredKey, match="not in"):
        Table("<test>", "simulations", {})
    with pytest.raises(UnregisteredKey, match="not in"):
        table.mark("egnine")
    with pytest.raises(UnregisteredKey, match="not in"):
        Table("<test>", "plant", {}).finish(allowed_tables=("perturbations",))
    assert Table("<t>", "true_plant.links[3]", {}).spec is table_spec("arm", "plant.links")
    assert Table("<t>", "plant", {"model": "dc_motor"}, scenario="joint").get("model") == "dc_motor"


# -- (e) the generated reference ----------------------------------------------------------------------------------------

def test_the_reference_holds_every_table_and_key():
    text = reference_rst()
    assert text.startswith("=======================\nScenario file reference\n=======================\n")
    for (kind, name), spec in REGISTRY.items():
        assert f"\n{spec.heading}\n" in text, name
        for key in spec.keys:
            assert f"* - ``{key.name}``" in text, (name, key.name)
            assert key.meaning.split()[0].strip("`\"") in text


def test_the_reference_is_valid_restructuredtext():
    core = pytest.importorskip("docutils.core")
    html = core.publish_string(reference_rst(), writer="html",
                               settings_overrides={"halt_level": 2, "report_level": 2}).decode()
    assert "Scenario file reference" in html and "<table" in html

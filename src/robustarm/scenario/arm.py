"""Arm scenarios: an n-joint arm under the robust pole-clustering controller."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate
from ..design.pole_clustering import PoleClusteringSpec
from .._validate import shown
from ..limits import FIXED_STEPS
from ..models.manipulator import ScaledArm
from ..protocols import ArmModel, Reference
from ..models.payload import Payload
from ..models.planar import STANDARD_GRAVITY, PlanarArm
from ..models.seed import SeedTwoLinkArm
from ..models.slotine_li import SlotineLiTwoLinkArm
from ..simulation.closed_loop import SimulationOptions
from ..simulation.run import choose_engine, compiled_refusal
from ..references.joint import ConstantReference, CosineReference, QuinticReference
from . import robots
from .compare import CompareSettings, parse_compare
from .task import TASK_TYPES, task_reference
from ..errors import UncertifiableBounds
from ._tables import ScenarioError, Table, vector
from . import keys
from .uncertainty import UncertaintySettings, parse_uncertainty
from .actuators import driven_arms, parse_actuators
from ..analysis.uncertainty import UNCERTIFIABLE, UncertaintyBounds


REFERENCE_PATH_KEYS = ("method",)
"""``[simulation]`` keys only the SciPy path reads: setting one asks for it (under ``"auto"``), and is refused with
a compiled engine."""


@dataclass(frozen=True)
class Effects:
    """What a real arm adds to the rigid, continuous loop, as the scenario states it (a view, for the results).

    ``payload`` (kg), ``payload_com`` (m, its centre of mass in the tool frame)
    and ``payload_inertia`` (kg m^2, about that centre in tool-frame axes; a
    :class:`~robustarm.models.Payload`), ``viscous`` (N m s/rad)
    and ``coulomb`` (N m) friction of the true plant come from
    ``[plant.perturbation]`` and live in ``Scenario.plant`` (a
    :class:`~robustarm.models.ScaledArm`); ``control_period`` (s, zero-order
    hold; 0 is continuous), ``noise_q`` (rad) and ``noise_qdot`` (rad/s)
    measurement-noise standard deviations and ``noise_seed`` from
    ``[simulation]`` live in ``Scenario.options``. ``engine`` and ``dt`` choose
    the simulator (``[simulation] engine``). Both simulators honour all of them.
    """

    engine: str = "reference"
    dt: float = 1e-3
    control_period: float = 0.0
    noise_q: float = 0.0
    noise_qdot: float = 0.0
    noise_seed: int = 0
    payload: float = 0.0
    payload_com: tuple[float, ...] = (0.0, 0.0, 0.0)
    payload_inertia: tuple[tuple[float, ...], ...] = ((0.0,) * 3,) * 3
    viscous: tuple[float, ...] | float = 0.0
    coulomb: tuple[float, ...] | float = 0.0

    @property
    def active(self) -> bool:
        """True when anything beyond the rigid, continuous, noise-free loop is asked for."""
        return bool(self.control_period or self.noise_q or self.noise_qdot or self.payload
                    or np.any(self.viscous) or np.any(self.coulomb))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    nominal : ArmModel
        The controller's model of the arm.
    plant : ArmModel
        The true arm simulated (the nominal or ``[true_plant]``, scaled by
        ``[plant.perturbation]``).
    spec : PoleClusteringSpec
    reference : Reference
    q0, qdot0 : ndarray
    options : SimulationOptions
    settle_time : float
        Start of the "after settling" metrics window, s.
    compare : CompareSettings
        The ``[compare]`` table (its defaults when absent).
    source : str
        Where the scenario came from.
    data : dict
        The parsed TOML, kept for the results file.
    uncertainty : UncertaintySettings or None
        The ``[uncertainty]`` table: a box of true plants and the state tube.
    bounds : UncertaintyBounds or None
        With ``[controller] bounds = "from_uncertainty"``: the bounds the spec's ``delta_f``, ``delta_e``
        came from (their upper bounds times ``bounds_margin``).
    bounds_margin : float or None
    """

    nominal: ArmModel
    plant: ArmModel
    spec: PoleClusteringSpec
    reference: Reference
    q0: np.ndarray
    qdot0: np.ndarray
    options: SimulationOptions
    settle_time: float
    source: str
    data: dict
    engine: str = "auto"
    compare: CompareSettings = CompareSettings()
    uncertainty: UncertaintySettings | None = None
    bounds: UncertaintyBounds | None = None
    bounds_margin: float | None = None

    @property
    def n_joints(self) -> int:
        return self.nominal.n_joints

    @property
    def dt(self) -> float:
        """``[simulation] dt``: the fixed step of ``engine = "rk4"``, s (``options.dt``)."""
        return self.options.dt

    @property
    def compiled_refusal(self) -> str:
        """Why the compiled engine cannot run the scenario's robust law ("" when it can;
        :func:`~robustarm.simulation.run.compiled_refusal` of its plant, reference and nominal model)."""
        return compiled_refusal(self.plant, self.reference, nominal=self.nominal)

    @property
    def simulator(self) -> str:
        """The engine that runs the scenario: ``engine`` itself, or for ``"auto"`` the one
        :func:`~robustarm.simulation.run.choose_engine` picks for the scenario as it is now (its arm, reference,
        plant and options) -- what :func:`~robustarm.simulation.run.simulate` runs its robust law on."""
        if self.engine != "auto":
            return self.engine
        return choose_engine(self.compiled_refusal, self.options)

    @property
    def effects(self) -> Effects:
        """The real-arm effects the scenario states (the plant's and the options'), and the engine."""
        plant, o = self.plant, self.options
        scaled = isinstance(plant, ScaledArm)
        payload = plant.payload if scaled else Payload()
        return Effects(engine=self.simulator, dt=self.dt, control_period=o.control_period, noise_q=o.noise_q,
                       noise_qdot=o.noise_qdot, noise_seed=o.noise_seed, payload=payload.mass,
                       payload_com=payload.com, payload_inertia=payload.inertia,
                       viscous=plant.viscous if scaled else 0.0, coulomb=plant.coulomb if scaled else 0.0)


def _arm(table: Table) -> ArmModel:
    """``[plant]``'s arm, of at most :data:`~robustarm.limits.JOINTS` joints (counted before it is built)."""
    model = table.get("model")   # one of ARM_MODELS (the registry's choices)
    if model == "seed_two_link":
        return table.build(SeedTwoLinkArm, rename={"gravity_acceleration": "gravity"},
                           gravity_acceleration=table.get("gravity", STANDARD_GRAVITY))
    if model == "planar":
        masses = robots.within_joint_limit(table, "masses", table.get("masses"))
        return table.build(PlanarArm, rename={"gravity_acceleration": "gravity"},
                           masses=masses, lengths=table.get("lengths"),
                           gravity_acceleration=table.get("gravity", STANDARD_GRAVITY))
    if model == "slotine_li_two_link":
        return _slotine_li_arm(table)
    if model == "dh":
        return robots.dh_arm(table)
    return robots.urdf_arm(table)


SLOTINE_LI_KEYS = ("m1", "l1", "me", "delta_e_deg", "I1", "lc1", "Ie", "lce")
"""``[plant] model = "slotine_li_two_link"``'s required keys (kg, m, kg, degrees, kg m^2, m, kg m^2, m); ``l2`` (m,
link 2's drawn length, default 1) is optional."""


def _slotine_li_arm(table: Table) -> SlotineLiTwoLinkArm:
    """Slotine & Li's 2-link arm with its end-effector load (:class:`~robustarm.models.SlotineLiTwoLinkArm`)."""
    if "gravity" in table.data:
        raise table.error("the slotine_li_two_link arm moves in a horizontal plane (the book's a1..a4 have no "
                          "gravity term); remove it", "gravity")
    values = {key: table.get(key) for key in SLOTINE_LI_KEYS + ("l2",)}
    angle = values.pop("delta_e_deg")
    if not (np.isfinite(angle) and abs(angle) <= 360.0):
        raise table.error(f"expected a finite angle in [-360, 360] degrees, got {shown(angle)}", "delta_e_deg")
    return table.build(SlotineLiTwoLinkArm, delta_e=float(np.radians(angle)), **values)


def _non_negative(table: Table, key: str, n: int):
    """A number >= 0, or one per joint."""
    value = table.get(key)
    values = vector(table, key, n) if isinstance(value, list) else np.array([value], dtype=float)
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise table.error(f"expected a finite number >= 0 (or one per joint), got {shown(value)}", key)
    return tuple(values.tolist()) if isinstance(value, list) else float(value)


def _perturbed(source: str, plant: Table, base: ArmModel) -> ArmModel:
    """The true plant: ``base`` with ``[plant.perturbation]``'s errors, payload and friction.

    The payload is ``payload`` (kg), ``payload_com`` (3 numbers, m, in the tool
    frame; default 0) and ``payload_inertia`` (kg m^2 about the centre of mass
    in tool-frame axes: 3 numbers for the diagonal or a 3x3 list; default 0,
    a point mass). A planar arm (a point-mass model) refuses a non-zero
    ``payload_com`` or ``payload_inertia``, naming the key.
    """
    table = plant.child("perturbation", plant.data.get("perturbation"))
    friction = {key: _non_negative(table, key, base.n_joints) for key in ("viscous", "coulomb")}
    mass = _non_negative(table, "payload", 1)
    com, inertia = table.get("payload_com"), table.get("payload_inertia")
    payload = table.build(Payload, mass=mass if isinstance(mass, float) else mass[0], com=com, inertia=inertia)
    model = table.build(ScaledArm, rename={"mass_error": "mass", "coriolis_error": "coriolis",
                                           "gravity_error": "gravity"},
                        base=base, mass_error=table.get("mass"),
                        coriolis_error=table.get("coriolis"), gravity_error=table.get("gravity"),
                        payload=payload, **friction)
    table.finish()
    return model


BOUNDS = keys.BOUNDS

BOUNDS_MARGIN = keys.key_spec("arm", "controller", "bounds_margin").value
"""``[controller] bounds_margin``'s default: ``delta_f``, ``delta_e`` are the sound upper bounds times this."""

DELTA_E_FLOOR = 1e-6
"""1/s: ``delta_e`` when the family has no Coriolis error (``E = 0``; the spec needs ``delta_e > 0``)."""


def derived_deltas(bounds, margin: float) -> dict[str, float]:
    """The spec's ``delta_f``, ``delta_e`` from sound bounds (:class:`~robustarm.analysis.uncertainty.UncertaintyBounds`):
    their upper bounds times ``margin`` (``bounds_margin``), ``delta_e`` at least :data:`DELTA_E_FLOOR`."""
    return {"delta_f": margin * bounds.delta_f.upper, "delta_e": max(margin * bounds.delta_e.upper, DELTA_E_FLOOR)}


def _spec(table: Table, n: int, deltas: dict | None = None) -> PoleClusteringSpec:
    """``[controller]``; ``deltas`` (``delta_f``, ``delta_e``) given when they come from ``[uncertainty]``."""
    table.get("type")   # "pole_clustering", the one choice
    table.get("bounds")   # one of BOUNDS
    if deltas is None and "bounds_margin" in table.data:
        raise table.error("applies only with bounds = 'from_uncertainty'", "bounds_margin")
    table.mark("bounds_margin")
    given = ("delta", "alpha1", "alpha2") + (() if deltas else ("delta_f", "delta_e"))
    optional = ("epsilon1", "epsilon2", "r")
    values = {k: table.get(k, ...) for k in given} | {k: table.get(k) for k in optional} | (deltas or {})
    spec = table.build(PoleClusteringSpec, n_joints=n, Q=table.get("Q"), **values)
    table.finish()
    return spec


def _check_from_uncertainty(table: Table, n: int, uncertainty: UncertaintySettings | None) -> float:
    """``[controller] bounds = "from_uncertainty"`` checked before anything is derived (or solved): every key but
    the deltas, which come from ``[uncertainty]``; returns ``bounds_margin``."""
    if uncertainty is None:
        raise table.error("bounds = 'from_uncertainty' needs an [uncertainty] table (the plants' ranges)", "bounds")
    for key in ("delta_f", "delta_e"):
        if key in table.data:
            raise table.error("comes from [uncertainty] with bounds = 'from_uncertainty'; remove it", key)
    margin = table.get("bounds_margin")
    if not (np.isfinite(margin) and margin >= 1):
        raise table.error(f"expected a number >= 1 (the factor on the sound upper bounds), got {shown(margin)}",
                          "bounds_margin")
    _spec(table, n, {"delta_f": 0.5, "delta_e": 1.0})   # the other keys (placeholders: their checks are per key)
    return float(margin)


DERIVED_FROM = {"delta_f": ("mass", "masses", "payload"),
                "delta_e": ("mass", "masses", "payload", "coriolis", "state_tube", "max_cells")}
"""The ``[uncertainty]`` keys each derived bound depends on (``E = -M^-1 (C - C0)``, ``F = M^-1 M0 - I``)."""


def _derived_error(table: Table, name: str, given: tuple[str, ...], text: str) -> str:
    """A message on a bound derived from ``[uncertainty]``, naming the keys it came from (those ``given``)."""
    keys = [k for k in DERIVED_FROM[name] if k in given]
    where = ", ".join(keys) if keys else f"{', '.join(DERIVED_FROM[name])} (none given)"
    return f"{table.source}: [uncertainty] {where}: {text}"


def _spec_from_uncertainty(table: Table, n: int, uncertainty: UncertaintySettings, reference: Reference,
                           t_final: float, margin: float) -> tuple[PoleClusteringSpec, UncertaintyBounds]:
    """``[controller] bounds = "from_uncertainty"``: ``delta_f``, ``delta_e`` from the sound bounds of
    ``[uncertainty]`` over the reference's tube, times ``bounds_margin`` (checked by :func:`_check_from_uncertainty`).

    A derived bound no design can use (``delta_f`` 0 or >= 1, ``delta_e`` not finite) raises
    :class:`~robustarm.errors.UncertifiableBounds` holding the bounds, naming the ``[uncertainty]`` keys it came from
    and the derived number.
    """
    uncertain = Table(table.source, "uncertainty", {})   # the derivation's errors name [uncertainty]'s keys
    bounds = uncertain.build(uncertainty.bounds, reference=reference, t_final=t_final)
    deltas = derived_deltas(bounds, margin)
    delta_f = deltas["delta_f"]
    budget = "the default max_cells" if uncertainty.max_cells is None else f"max_cells = {uncertainty.max_cells}"
    if not bounds.delta_f.closed and bounds.delta_f.lower < 1.0:   # the bound could not be made finite, not >= 1
        raise UncertifiableBounds(_derived_error(table, "delta_f", uncertainty.keys, (
            f"delta_f's sound upper bound could not be closed (inf, not closed, within {budget} cells per bound and "
            f"the time limit; the largest ||F|| found is {bounds.delta_f.lower:.6g} < 1); a larger max_cells or "
            "time_limit, a smaller state_tube or narrower ranges may close it")), bounds)
    if delta_f >= 1.0:
        raise UncertifiableBounds(str(table.error(f"delta_f from [uncertainty] is {bounds.delta_f.upper:.6g} (x "
                                                  f"bounds_margin {margin:g} = {delta_f:.6g}) >= 1: {UNCERTIFIABLE}",
                                                  "bounds")), bounds)
    if not delta_f > 0.0:
        raise UncertifiableBounds(_derived_error(table, "delta_f", uncertainty.keys, (
            f"delta_f derived from them is {bounds.delta_f.upper:.6g} (sup ||F||: M is known exactly), and the "
            "design needs 0 < delta_f < 1; give mass = [lo, hi] the range of M's relative error (or masses, "
            "payload), or [controller] bounds = 'given' with delta_f, delta_e")), bounds)
    if not np.isfinite(deltas["delta_e"]):
        raise UncertifiableBounds(_derived_error(table, "delta_e", uncertainty.keys, (
            f"delta_e derived from them is {bounds.delta_e.upper_text(' 1/s')} (sup ||E||: no finite sound bound was "
            f"found within {budget} cells per bound over the tube and the ranges); a larger max_cells, a smaller "
            "state_tube or narrower ranges")), bounds)
    return _spec(table, n, deltas), bounds


def _reference(table: Table) -> Reference:
    kind = table.get("type")   # a joint reference's (a Cartesian path's is read by task_reference)
    builders = {
        "cosine": lambda: table.build(CosineReference, amplitude=table.get("amplitude"),
                                      omega=table.get("omega"), offset=table.get("offset")),
        "constant": lambda: table.build(ConstantReference, value=table.get("value")),
        "quintic": lambda: table.build(QuinticReference, start=table.get("start", ...),
                                       goal=table.get("goal"), duration=table.get("duration"),
                                       t_start=table.get("t_start")),
    }
    reference = builders[kind]()
    table.finish()
    return reference


def _options(table: Table, n: int, actuators=None) -> tuple[SimulationOptions, float, str]:
    """``[simulation]``: the options (with zero-order hold, measurement noise, the drives of ``[actuators]`` and
    the fixed step ``dt``), settle time and engine."""
    limit = table.get("torque_limit")
    if isinstance(limit, (int, float)):
        limit = [limit] * n
    elif isinstance(limit, list) and len(limit) != n:
        raise table.error(f"expected {n} entries (one per joint) or one number, got {len(limit)}", "torque_limit")
    sampled = {}
    for key in ("control_period", "noise_q", "noise_qdot"):
        value = table.get(key)
        if not np.isfinite(value) or value < 0:
            raise table.error(f"expected a finite number >= 0, got {shown(value)}", key)
        sampled[key] = float(value)
    seed = table.get("noise_seed")
    if seed < 0:
        raise table.error(f"expected an integer >= 0, got {shown(seed)}", "noise_seed")
    options = table.build(
        SimulationOptions, t_final=table.get("t_final"), output_dt=table.get("output_dt"),
        rtol=table.get("rtol"), atol=table.get("atol"), method=table.get("method"), torque_limit=limit,
        divergence_bound=table.get("divergence_bound"), max_rhs_evaluations=table.get("max_rhs_evaluations"),
        noise_seed=seed, actuators=actuators, **sampled,
    )
    settle = table.get("settle_time", 0.8 * options.t_final)
    if not 0 <= settle <= options.t_final:
        raise table.error(f"expected a number in [0, t_final = {options.t_final:g}], got {shown(settle)}", "settle_time")
    engine = table.get("engine")   # one of ENGINES
    asked = [key for key in REFERENCE_PATH_KEYS if key in table.data]
    if asked and engine in ("rk4", "dopri5"):
        raise table.error(f"applies to engine = 'reference' (SciPy's solvers) only, not to engine = {shown(engine)}; "
                          "remove it or choose engine = 'reference'", asked[0])
    if engine == "auto" and asked:
        engine = "reference"   # a SciPy solver option asks for the SciPy path
    dt = table.get("dt")
    if not np.isfinite(dt) or dt <= 0:
        raise table.error(f"expected a finite number > 0, got {shown(dt)}", "dt")
    if engine == "rk4":  # the fixed step must divide the output and controller periods: said here, with its table
        table.build(_validate.sample_count, name="dt", span=options.t_final, step=dt, limit=FIXED_STEPS,
                    what="fixed steps", advice='a larger dt, a shorter t_final or engine = "dopri5"')
        for name in ("output_dt", "control_period"):
            value = getattr(options, name)
            if value > 0 and _validate.whole_ratio(value, dt) is None:
                raise table.error(f"expected a step that divides {name} = {value:g} (engine = 'rk4'), got {shown(dt)}",
                                  "dt")
    refusal = "" if actuators is None else actuators.explicit_refusal(
        engine, t_final=options.t_final, dt=dt, max_rhs_evaluations=options.max_rhs_evaluations)
    if refusal:   # the drives too stiff for the explicit engine asked for: said before anything runs
        raise ScenarioError(f"{table.source}: {refusal}")
    table.finish()
    return dataclasses.replace(options, dt=float(dt)), float(settle), engine


ARM_MODELS = keys.choices("arm", "plant", "model")


TOP_LEVEL = tuple(name for name in keys.top_level("arm") if name != "campaign")
"""An arm scenario's tables (``[campaign]``, which only ``robustarm campaign`` reads, is validated apart)."""


def _known_tables(data: Mapping[str, Any], source: str, known: tuple[str, ...]) -> None:
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ScenarioError(f"{source}: unknown table [{unknown[0]}]; expected one of {list(known)}")


def _arms(data: Mapping[str, Any], source: str):
    """The nominal arm of ``[plant]``, the true plant (``[true_plant]`` or ``[plant]``, scaled by
    ``[plant.perturbation]``) and ``[actuators]`` (None without): the drives' reflected inertia on both arms'
    ``M_jj``, their reflected damping on the plant's friction."""
    plant = Table(source, "plant", data.get("plant"))
    nominal = _arm(plant)
    plant.finish(allowed_tables=("perturbation",))
    n = nominal.n_joints
    true_base = nominal
    if "true_plant" in data:
        true_table = Table(source, "true_plant", data["true_plant"])
        true_base = _arm(true_table)
        true_table.finish()
        if true_base.n_joints != n:
            raise true_table.error(f"expected an arm of {n} joints like [plant], got {true_base.n_joints}")
    true_plant = _perturbed(source, plant, true_base)
    if "actuators" not in data:
        return nominal, true_plant, None
    table = Table(source, "actuators", data["actuators"])
    actuators = parse_actuators(table, n)
    nominal, true_plant = driven_arms(table, actuators, nominal, true_plant)
    return nominal, true_plant, actuators


def parse_arm(data: Mapping[str, Any], *, source: str = "<arm>", true_plant: bool = False) -> ArmModel:
    """The arm of a parsed TOML document that has a ``[plant]`` table (and optionally ``[true_plant]``).

    The other tables of a scenario (``[controller]``, ``[reference]``, ...) may
    be there and are neither read nor checked; any other table is an error.

    Parameters
    ----------
    true_plant : bool
        False: ``[plant]``, the controller's model. True: the arm a scenario
        simulates, ``[true_plant]`` (or ``[plant]``) with ``[plant.perturbation]``
        (a :class:`~robustarm.models.ScaledArm`).

    Raises
    ------
    ScenarioError
        Naming the file, table and key of the first problem found.
    """
    _known_tables(data, source, TOP_LEVEL + ("campaign",))
    nominal, plant, _ = _arms(data, source)
    return plant if true_plant else nominal


def parse_arm_scenario(data: Mapping[str, Any], *, source: str = "<scenario>") -> Scenario:
    """Validate a parsed TOML document of an arm scenario into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Naming the file, table and key of the first problem found.
    """
    _known_tables(data, source, TOP_LEVEL)
    nominal, true_plant, actuators = _arms(data, source)
    n = nominal.n_joints
    # every table is checked before a Cartesian path's inverse kinematics runs (seconds on a chain): it is last
    controller = Table(source, "controller", data.get("controller"))
    from_uncertainty = controller.data.get("bounds") == "from_uncertainty"
    spec = None if from_uncertainty else _spec(controller, n)
    ref_table = Table(source, "reference", data.get("reference"))
    initial = Table(source, "initial", data.get("initial"))
    task = ref_table.data.get("type") in TASK_TYPES  # a Cartesian path starts from the arm's initial pose
    given = {key: vector(initial, key, n) if key in initial.data or task and key == "q" else None
             for key in ("q", "qdot")}
    initial.finish()
    reference = None if task else _reference(ref_table)
    if reference is not None and reference.n_joints != n:
        raise ref_table.error(f"expected {n} entries per vector (one per joint), got {reference.n_joints}")
    options, settle, engine = _options(Table(source, "simulation", data.get("simulation")), n, actuators)
    why = compiled_refusal(true_plant, reference, nominal=nominal)
    if engine not in ("auto", "reference") and why:
        raise ScenarioError(f"{source}: [simulation] engine: {why}; use engine = 'reference'")
    compare = parse_compare(Table(source, "compare", data.get("compare"), required=False), nominal)
    uncertainty, bounds, margin = None, None, None
    if "uncertainty" in data:
        if actuators is not None:
            raise ScenarioError(f"{source}: [uncertainty]: its bounds scale the whole M(q), the drives' rotor inertia "
                                "included, which [actuators] keeps exact; the two cannot be combined yet (remove one)")
        if "true_plant" in data:
            raise ScenarioError(f"{source}: [uncertainty]: its ranges are around [plant]; a [true_plant] of "
                                "another arm cannot be combined with it (remove one)")
        uncertainty = parse_uncertainty(Table(source, "uncertainty", data["uncertainty"]), nominal)
    if from_uncertainty:
        margin = _check_from_uncertainty(controller, n, uncertainty)
    if task:
        reference = task_reference(ref_table, nominal, given["q"])
    q_ref, qdot_ref, _ = reference.evaluate(0.0)
    q0 = q_ref if given["q"] is None else given["q"]
    qdot0 = qdot_ref if given["qdot"] is None else given["qdot"]
    if uncertainty is not None:   # the tube's default: the initial error's size
        uncertainty = uncertainty.with_initial_error(*(float(np.max(np.abs(a - b), initial=0.0))
                                                       for a, b in ((q0, q_ref), (qdot0, qdot_ref))))
    if from_uncertainty:
        spec, bounds = _spec_from_uncertainty(controller, n, uncertainty, reference, options.t_final, margin)
    return Scenario(nominal=nominal, plant=true_plant, spec=spec, reference=reference, q0=q0, qdot0=qdot0,
                    options=options, settle_time=settle, source=source, data=dict(data), engine=engine,
                    compare=compare, uncertainty=uncertainty, bounds=bounds, bounds_margin=margin)

"""Every table and key a scenario file may hold: the one registry the parser reads and the reference is made of.

For each kind of scenario (``"arm"``, ``"joint"``) and each table, :data:`REGISTRY` holds a :class:`TableSpec` and
its :class:`Key` entries: the type as a user reads it, the default (or "required"; a phrase for a computed one) and
the meaning. The parser (:class:`~robustarm.scenario._tables.Table`) reads through it:

* :meth:`Table.get <robustarm.scenario._tables.Table.get>` takes a key's accepted Python types (``kind``) and its
  default from here when the caller gives none, checks a string key's allowed values (``choices``), and refuses a
  key that is not registered for its table as a programming error (:class:`UnregisteredKey`), so no key can be
  accepted without being documented;
* a table's ``required`` and the top-level tables each kind of scenario accepts (:func:`top_level`) come from here.

:func:`reference_rst` turns the registry into the documentation's "Scenario file reference" page.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from ..analysis.uncertainty import TIME_LIMIT
from ..control.tuning import CONTROLLER_NAMES, GAINS
from ..models.dc_motor import LINK_INERTIA, MOTORS
from ..models.inertial import DEFAULT_CONFIDENCE
from ..models.robots import ROBOTS
from ..simulation.closed_loop import DIVERGENCE_BOUND, METHODS
from ..simulation.run import ENGINES

NUMBER = (int, float)
"""A TOML integer or float (a boolean is refused even though Python's ``bool`` is an ``int``)."""
PER_JOINT = (int, float, list)
"""One number for every joint, or a list of one per joint."""

REQUIRED = ...
"""A key's default when there is none: the key must be given (in the variant its ``when`` names)."""


class _Computed:
    """A default the parser computes (from other keys, or per variant): the caller of ``get`` passes it."""

    def __repr__(self) -> str:
        return "COMPUTED"


COMPUTED = _Computed()

SCENARIO_KINDS = ("arm", "joint")


class UnregisteredKey(RuntimeError):
    """A programming error: the parser read a key (or table) that :data:`REGISTRY` does not document.

    Not an :class:`~robustarm.errors.InputError`: the file is not at fault, the parser is (register the key, with
    its type, default and meaning, in :mod:`robustarm.scenario.keys`).
    """


@dataclass(frozen=True)
class Key:
    """One key of a table.

    Attributes
    ----------
    name : str
    type : str
        What the user writes, in words ("number", "list of numbers (one per joint)", "string").
    meaning : str
        One or two sentences, units included (reStructuredText: code in double backquotes).
    value : object
        The parser's default: :data:`REQUIRED`, :data:`COMPUTED` (the caller passes it) or a literal, returned by
        ``Table.get`` when the key is absent and the caller gives no default.
    default : str
        The default as the reference prints it; empty: from ``value`` ("required", or the literal in TOML).
    kind : tuple of type or None
        The TOML value types ``Table.get`` accepts when the caller passes none (None: the library constructor
        the value goes to checks it).
    choices : tuple of str or None
        A string key's allowed values, checked by ``Table.get``.
    when : str
        The variant the key belongs to (``model = "dh"``); empty: every variant of the table.
    selects : bool
        The key chooses the variant (``model``, ``type``): an unknown value is "unknown model ...".
    """

    name: str
    type: str
    meaning: str
    value: Any = REQUIRED
    default: str = ""
    kind: tuple[type, ...] | None = None
    choices: tuple[str, ...] | None = None
    when: str = ""
    selects: bool = False

    @property
    def default_text(self) -> str:
        """The default as the reference prints it."""
        if self.default:
            return self.default
        if self.value is REQUIRED:
            return "required"
        if self.value is COMPUTED or self.value is None:
            return ""   # a phrase is needed: the registry's test says which key lacks one
        return toml(self.value)

    @property
    def type_text(self) -> str:
        """The type, with a string key's allowed values."""
        if self.choices:
            return f"{self.type}: one of {', '.join(toml(c) for c in self.choices)}"
        return self.type


@dataclass(frozen=True)
class TableSpec:
    """One table of a kind of scenario.

    ``name`` is the TOML name (``plant.perturbation``); ``array`` an array of tables (``[[plant.links]]``, read as
    ``plant.links[i]``); ``same_as`` a table whose keys it has (``true_plant``: those of ``plant``).
    """

    scenario: str
    name: str
    summary: str
    keys: tuple[Key, ...] = ()
    required: bool = False
    array: bool = False
    same_as: str | None = None
    by_name: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "by_name", {key.name: key for key in self.keys})
        if len(self.by_name) != len(self.keys):
            raise UnregisteredKey(f"[{self.name}] registers a key twice")

    @property
    def heading(self) -> str:
        return f"[[{self.name}]]" if self.array else f"[{self.name}]"


def toml(value: object) -> str:
    """``value`` as TOML writes it (for defaults and choices)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml(v) for v in value) + "]"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e6:
        return repr(value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _k(name: str, type: str, meaning: str, value: Any = REQUIRED, **options: Any) -> Key:
    return Key(name, type, meaning, value, **options)


PLANAR = 'model = "planar"'
SLOTINE = 'model = "slotine_li_two_link"'
DH = 'model = "dh"'
URDF = 'model = "urdf"'
SERIAL = 'model = "dh" or "urdf"'

_ARM_PLANT = (
    _k("model", "string", "The arm: ``\"seed_two_link\"`` (the dissertation's printed M0, V0, N0), ``\"planar\"`` "
       "(point masses at the link tips, any number of links), ``\"slotine_li_two_link\"`` (Slotine & Li's 2-link arm "
       "with its end-effector load, Applied Nonlinear Control, Example 9.1; horizontal, no gravity), ``\"dh\"`` (a DH table, ``[[plant.links]]``) or "
       "``\"urdf\"`` (a URDF file or a named robot), the last two through Pinocchio. A single joint's model "
       "(``\"transfer_function\"``, ``\"dc_motor\"``) makes a single-joint scenario instead.",
       kind=(str,), choices=("seed_two_link", "planar", "slotine_li_two_link", "dh", "urdf"), selects=True),
    _k("masses", "list of numbers (one per link)", "kg, each > 0: the point mass at each link's tip.",
       kind=(list,), when=PLANAR),
    _k("lengths", "list of numbers (one per link)", "m, each > 0: each link's length.", kind=(list,), when=PLANAR),
    *(_k(name, "number", meaning, kind=NUMBER, when=SLOTINE) for name, meaning in (
        ("m1", "kg, > 0: link 1's mass."), ("l1", "m, > 0: link 1's length."),
        ("me", "kg, > 0: the end effector's mass (link 2 with its load)."),
        ("delta_e_deg", "degrees, in [-360, 360]: the angle of the end effector's centre of mass from link 2's "
         "axis, clockwise (the book's 30)."),
        ("I1", "kg m², > 0: link 1's inertia about its centre of mass."),
        ("lc1", "m, >= 0: link 1's centre of mass from joint 1."),
        ("Ie", "kg m², > 0: the end effector's inertia about its centre of mass."),
        ("lce", "m, >= 0: the end effector's centre of mass from joint 2."))),
    _k("l2", "number", "m, > 0: link 2's length to its tip, for its kinematics only (drawings, the tip's path; the "
       "book gives none).", 1.0, kind=NUMBER, when=SLOTINE),
    _k("gravity", "number; for dh and urdf a list of 3 numbers",
       "Gravitational acceleration, m/s²: its magnitude for the seed and planar arms, the vector ``[x, y, z]`` in "
       "world axes for ``dh`` and ``urdf`` arms. A ``slotine_li_two_link`` arm is horizontal and refuses it.",
       COMPUTED,
       default="9.81 (seed_two_link, planar); [0.0, 0.0, -9.81] (dh, urdf)"),
    _k("convention", "string", "The DH convention: standard, or modified (Craig).", "standard", kind=(str,),
       choices=("standard", "modified"), when=DH),
    _k("base", "table { xyz, rpy } or a 4×4 matrix (4 rows of 4 numbers)",
       "Frame 0's pose in the world: ``{ xyz = [x, y, z], rpy = [roll, pitch, yaw] }`` (m, rad; about the fixed x, "
       "y, z axes, as a URDF origin; see ``[plant.base]``) or a rigid 4×4 transform. Gravity stays in world axes.",
       None, default="none (the world frame)", when=DH),
    _k("tool", "table { xyz, rpy } or a 4×4 matrix (4 rows of 4 numbers)",
       "The end effector's pose in frame n, as ``base``; a payload sits at this tool frame.", None,
       default="none (frame n)", when=DH),
    _k("links", "array of tables", "One ``[[plant.links]]`` table per joint, base to tip.", kind=(list,), when=DH),
    _k("robot", "string", "A robot example-robot-data ships (offline); exactly one of ``robot`` and ``path``.",
       None, default="none: give robot or path", kind=(str,), choices=tuple(sorted(ROBOTS)), when=URDF),
    _k("path", "string", "A URDF file, relative to the scenario file's folder (or absolute); exactly one of "
       "``robot`` and ``path``.", None, default="none: give robot or path", kind=(str,), when=URDF),
    _k("end_effector", "string", "The frame whose position (and, for ``orientation = \"hold\"``, orientation) the "
       "arm's tool is.", None, default="the robot's own (tool0 for the URs, panda_hand_tcp for the Panda); a file's "
       "last body", kind=(str,), when=URDF),
    _k("locked_joints", "list of strings", "Joints held at 0 (``[]`` unlocks a robot's default locks).", None,
       default="the robot's own (the Panda's two finger joints); none for a file", kind=(list,), when=URDF),
    _k("armature", "number or list of numbers (one per joint)",
       "Rotor inertias G²J_m of the joints' drives, kg m², added to M_jj (one number for every joint).", None,
       default="none (0)", kind=PER_JOINT, when=URDF),
)

_PERTURBATION = (
    _k("mass", "number", "Relative error of the true arm's inertia: M = (1 + mass) M0; > -1.", 0.0),
    _k("coriolis", "number", "Relative error of the Coriolis and centrifugal terms: C = (1 + coriolis) C0; > -1.",
       0.0),
    _k("gravity", "number", "Relative error of the gravity torques: N = (1 + gravity) N0; > -1.", 0.0),
    _k("payload", "number", "kg, >= 0: a payload at the last tip of a planar arm, at the tool frame of a DH or "
       "URDF arm (not on the printed seed arm).", 0.0, kind=PER_JOINT),
    _k("payload_com", "list of 3 numbers", "m: the payload's centre of mass in the tool frame (DH and URDF arms "
       "only: a planar arm is a point-mass model and refuses it).", [0.0, 0.0, 0.0], kind=(list,)),
    _k("payload_inertia", "list of 3 numbers (the diagonal) or a 3×3 list",
       "kg m²: the payload's rotational inertia about its centre of mass in tool-frame axes (symmetric, positive "
       "semidefinite, principal moments obeying the triangle inequality; needs payload > 0; DH and URDF arms "
       "only).", [0.0, 0.0, 0.0], default="[0.0, 0.0, 0.0] (a point mass)", kind=(list,)),
    _k("viscous", "number or list of numbers (one per joint)", "N m s/rad, >= 0: the true plant's viscous "
       "friction.", 0.0, kind=PER_JOINT),
    _k("coulomb", "number or list of numbers (one per joint)", "N m, >= 0: the true plant's Coulomb friction.",
       0.0, kind=PER_JOINT),
)

_DH_LINK = (
    _k("a", "number", "m: the link length of the DH row.", 0.0, kind=NUMBER),
    _k("alpha", "number", "rad: the link twist.", 0.0, kind=NUMBER),
    _k("d", "number", "m: the link offset (for a prismatic joint, the offset added to q).", 0.0, kind=NUMBER),
    _k("theta", "number", "rad: the joint angle's offset (for a revolute joint, added to q).", 0.0, kind=NUMBER),
    _k("joint", 'string: "revolute" or "prismatic"', "The joint's type.", "revolute", kind=(str,)),
    _k("mass", "number", "kg, >= 0: the link's mass.", 0.0, kind=NUMBER),
    _k("com", "list of 3 numbers", "m: the centre of mass in the link's DH frame.", [0.0, 0.0, 0.0],
       kind=(list,)),
    _k("inertia", "list of 3 (diagonal) or 6 (xx, yy, zz, xy, xz, yz) numbers, or a 3×3 list",
       "kg m²: the inertia about the centre of mass, in link axes.", [0.0, 0.0, 0.0], kind=(list,)),
    _k("limits", "list of 2 numbers", "``[lower, upper]``, rad or m: the joint's range (the inverse kinematics "
       "respects it).", None, default="none (unbounded)", kind=(list,)),
    _k("armature", "number", "kg m², >= 0: the drive's reflected rotor inertia G²J_m, added to M_ii.", 0.0,
       kind=NUMBER),
    _k("motor_inertia", "number", "kg m², >= 0: instead of ``armature``, the drive's rotor inertia J_m; "
       "G²J_m is computed (giving both is an error).", 0.0, kind=NUMBER),
    _k("gear_ratio", "number", "G, motor turns per link turn (> 0; 1 is a direct drive), with "
       "``motor_inertia``.", 1.0, kind=NUMBER),
)

_POSE = (
    _k("xyz", "list of 3 numbers", "m: the translation.", [0.0, 0.0, 0.0], kind=(list,)),
    _k("rpy", "list of 3 numbers", "rad: roll, pitch, yaw about the fixed x, y, z axes (as a URDF origin).",
       [0.0, 0.0, 0.0], kind=(list,)),
)

BOUNDS = ("given", "from_uncertainty")
GIVEN = 'bounds = "given"'

_ARM_CONTROLLER = (
    _k("type", "string", "The law designed: the robust pole-clustering controller.", kind=(str,),
       choices=("pole_clustering",), selects=True),
    _k("bounds", "string", "Where δ_f and δ_e come from: ``\"given\"`` (the keys ``delta_f``, ``delta_e``) or "
       "``\"from_uncertainty\"`` (the sound upper bounds of the ``[uncertainty]`` box over the reference's tube, "
       "times ``bounds_margin``, computed when the file is read).", "given", kind=(str,), choices=BOUNDS),
    _k("bounds_margin", "number", "The factor (>= 1) on the sound upper bounds; only with "
       "``bounds = \"from_uncertainty\"``.", 1.05, kind=NUMBER),
    _k("delta_f", "number", "The bound ‖F‖ < δ_f on the inertia error, in (0, 1).", COMPUTED,
       default="required with bounds = \"given\"; derived (and refused) with \"from_uncertainty\""),
    _k("delta_e", "number", "The bound ‖E‖ < δ_e on the Coriolis error, 1/s, > 0.", COMPUTED,
       default="required with bounds = \"given\"; derived (and refused) with \"from_uncertainty\""),
    _k("delta", "number", "The required bound ‖T_xw‖∞ ≤ δ (4.13), > 0."),
    _k("alpha1", "number", "The strip -α2 < Re s < -α1 the closed-loop poles are placed in: α1 >= 0."),
    _k("alpha2", "number", "The strip's far edge: α2 > α1."),
    _k("epsilon1", "number", "The adjustable scalar ε1 of (4.15).", None, default="chosen by the design's rule"),
    _k("epsilon2", "number", "The adjustable scalar ε2 of (4.15).", None, default="chosen by the design's rule"),
    _k("r", "number", "The gain parameter r of (4.18)-(4.19).", None, default="chosen by the design's rule"),
    _k("Q", "number or list of numbers (2n)", "The weight of (4.16): a number q (q I) or the 2n diagonal "
       "entries.", 1.0, kind=PER_JOINT),
)

TASK_TYPES = ("line", "circle", "via_points")
JOINT_REFERENCES = ("cosine", "constant", "quintic")
CARTESIAN = 'type = "line", "circle" or "via_points"'

_ARM_REFERENCE = (
    _k("type", "string", "What the arm tracks: a joint reference (``\"cosine\"``, ``\"constant\"``, "
       "``\"quintic\"``) or a Cartesian path of the end effector through the inverse kinematics of the "
       "controller's model (``\"line\"``, ``\"circle\"``, ``\"via_points\"``; ``[initial] q`` required). Leaving "
       "the workspace, a singularity or a joint limit is an error naming the time and the point.", kind=(str,),
       choices=JOINT_REFERENCES + TASK_TYPES, selects=True),
    _k("amplitude", "list of numbers (one per joint)", "rad: a_i of q_i = a_i cos(ω_i t) + o_i.", kind=(list,),
       when='type = "cosine"'),
    _k("omega", "list of numbers (one per joint)", "rad/s: ω_i.", kind=(list,), when='type = "cosine"'),
    _k("offset", "list of numbers (one per joint)", "rad: o_i.", kind=(list,), when='type = "cosine"'),
    _k("value", "list of numbers (one per joint)", "rad: the constant q_d.", kind=(list,),
       when='type = "constant"'),
    _k("start", "list of numbers", "quintic: the start, rad (one per joint); line: the start point, m (2 "
       "coordinates for a planar arm's x, y, 3 otherwise).", COMPUTED,
       default="required (quintic); the end effector at [initial] q (line)", kind=(list,),
       when='type = "quintic" or "line"'),
    _k("goal", "list of numbers", "quintic: the goal, rad (one per joint); line: the goal point, m (2 or 3 "
       "coordinates).", kind=(list,), when='type = "quintic" or "line"'),
    _k("duration", "number", "s: the move's duration (a quintic time law, rest to rest, for quintic and line).",
       when='type = "quintic", "line" or "circle"'),
    _k("t_start", "number", "s: when the move starts.", 0.0, when='type = "quintic", "line" or "circle"'),
    _k("center", "list of numbers", "m: the circle's centre (2 or 3 coordinates), moved along the normal into the "
       "plane through the start (the end effector at ``[initial] q``).", kind=(list,), when='type = "circle"'),
    _k("normal", "list of 3 numbers", "The circle's plane normal (3-D paths only).", [0.0, 0.0, 1.0],
       kind=(list,), when='type = "circle"'),
    _k("turns", "number", "How many times the circle is travelled.", 1.0, kind=NUMBER, when='type = "circle"'),
    _k("profile", "string", "circle: ``\"quintic\"`` (rest to rest) or ``\"constant\"`` (constant speed); "
       "via_points: ``\"smooth\"`` (one quintic spline) or ``\"stop\"`` (straight segments resting at each "
       "point).", COMPUTED, default="\"quintic\" (circle); \"smooth\" (via_points)", kind=(str,),
       when='type = "circle" or "via_points"'),
    _k("points", "list of points (lists of 2 or 3 numbers)", "m: the points after the start (the end effector at "
       "``[initial] q`` at t = 0).", kind=(list,), when='type = "via_points"'),
    _k("times", "list of numbers (one per point)", "s: when each point is reached, increasing.", kind=(list,),
       when='type = "via_points"'),
    _k("orientation", "string: \"hold\"", "``\"hold\"`` keeps the end effector's orientation (full-pose IK).",
       None, default="none: position only", kind=(str,), when=CARTESIAN),
    _k("samples_per_second", "number", "The inverse kinematics' samples per second of the path.", 200.0,
       kind=NUMBER, when=CARTESIAN),
)

_INITIAL = (
    _k("q", "list of numbers (one per joint)", "rad (m for a prismatic joint): the initial joint positions.",
       COMPUTED, default="the reference at t = 0 (required for a Cartesian path)", kind=(list,)),
    _k("qdot", "list of numbers (one per joint)", "rad/s: the initial joint rates.", COMPUTED,
       default="the reference's rate at t = 0", kind=(list,)),
)


_ARM_SIMULATION = (
    _k("t_final", "number", "s, > 0: the simulated time."),
    _k("output_dt", "number", "s: the sampling of the outputs (at most t_final).", 0.01),
    _k("rtol", "number", "The relative tolerance of the adaptive solvers (SciPy's and the compiled dopri5).",
       1e-7),
    _k("atol", "number", "The absolute tolerance of the adaptive solvers.", 1e-9),
    _k("method", "string", "The SciPy solver (Radau, BDF and LSODA are stiff-capable); asking for it chooses the "
       "SciPy path under ``engine = \"auto\"``, and a compiled engine refuses it.", "Radau", kind=(str,),
       choices=tuple(METHODS)),
    _k("torque_limit", "number or list of numbers (one per joint)", "N m, > 0: torques are clipped to it and the "
       "metrics say when.", None, default="none (no limit)", kind=PER_JOINT),
    _k("divergence_bound", "number", "A run stops as diverged once a state leaves |x| <= this.", DIVERGENCE_BOUND),
    _k("max_rhs_evaluations", "integer", "A run stops (too costly) after this many right-hand-side evaluations.",
       2_000_000),
    _k("control_period", "number", "s: a discrete-time controller with zero-order hold (0 is continuous; at most "
       "t_final).", 0.0, kind=NUMBER),
    _k("noise_q", "number", "rad, >= 0: the standard deviation of seeded Gaussian measurement noise on q at each "
       "controller sample; needs control_period.", 0.0, kind=NUMBER),
    _k("noise_qdot", "number", "rad/s, >= 0: the same on q̇.", 0.0, kind=NUMBER),
    _k("noise_seed", "integer", "The noise's seed, >= 0.", 0, kind=(int,)),
    _k("settle_time", "number", "s: the start of the \"after settling\" metrics window, in [0, t_final].",
       COMPUTED, default="0.8 t_final", kind=NUMBER),
    _k("engine", "string", "The simulator: ``\"auto\"`` the compiled engine's dopri5 wherever it applies (every "
       "arm, law, reference and effect it has) and the SciPy path otherwise (a ``[true_plant]`` of another "
       "structure, a ``method`` asked for, voltage drives too stiff for it: said on stderr); ``\"reference\"`` "
       "the adaptive SciPy path; ``\"rk4\"`` the compiled engine's fixed step ``dt``; ``\"dopri5\"`` its "
       "Dormand-Prince 5(4) at rtol, atol.", "auto", kind=(str,), choices=ENGINES),
    _k("dt", "number", "s, > 0: the fixed step of ``engine = \"rk4\"`` (it must divide output_dt and "
       "control_period).", 1e-3, kind=NUMBER),
)

_COMPARE = (
    _k("controllers", "list of strings", "Which laws ``robustarm compare`` runs, each once: some of "
       + ", ".join(f"``\"{name}\"``" for name in CONTROLLER_NAMES) + ".", COMPUTED,
       default="all of them, in that order", kind=(list,)),
    _k("sweep", "list of [mass, coriolis, gravity] rows", "The true plants compared on: relative errors of M, C "
       "and N (each > -1), one row per plant.", COMPUTED,
       default="the nominal plant and the dissertation's corners (±0.4, ±0.2, ±0.2, Coriolis and gravity errors "
       "of one sign)", kind=(list,)),
    _k("boundary_layer", "number", "rad/s, > 0: the sliding-mode law's boundary layer φ.", None,
       default="the tuning rule's (ω_i × 1e-3)", kind=NUMBER),
    _k("adaptation_gain", "number", "> 0: the Slotine-Li law's Γ = gain × I.", None,
       default="the tuning rule's (γ S²)", kind=NUMBER),
)

_GAIN = "number or list of numbers (one per joint)"
_PER_PARAMETER = "number or list of numbers (one per parameter of the arm's regressor)"
_GAIN_KEYS = {
    "kp": (_GAIN, "N m/rad (computed torque: 1/s²), > 0: the proportional gain K_P."),
    "kd": (_GAIN, "N m s/rad (computed torque: 1/s), > 0: the derivative gain K_D (sliding mode's and "
           "Slotine-Li's K_D on s)."),
    "ki": (_GAIN, "N m/(rad s), >= 0: the integral gain."),
    "lambda": (_GAIN, "1/s, > 0: Λ of the sliding variable s = ė + Λ e."),
    "k": (_GAIN, "N m, > 0: the switching gain."),
    "boundary_layer": (_GAIN, "rad/s, > 0: the boundary layer φ (not with ``[compare] boundary_layer``)."),
    "gamma": (_PER_PARAMETER, "> 0: Γ's diagonal, the adaptation gains (not with ``[compare] adaptation_gain``)."),
    "theta0": (_PER_PARAMETER, "The initial parameter estimates, any finite numbers, in the regressor's units."),
}
"""``[compare.<law>]``'s keys: each law's own gains, :data:`robustarm.control.tuning.GAINS` (the tuning rule gives
every gain not given; the robust law has none, its gain is the design's K)."""


def _law_table(law: str) -> TableSpec:
    return TableSpec("arm", f"compare.{law}", f"The ``{law}`` law's own gains in ``robustarm compare`` (the tuning "
                     "rule of ``robustarm.control.tuning`` gives every gain not given).",
                     tuple(_k(key, *_GAIN_KEYS[key], None, default="the tuning rule's", kind=PER_JOINT)
                           for key in GAINS[law]))


_RANGE = "list of 2 numbers [low, high]"
DRIVE = "needs [actuators]"

_CAMPAIGN = (
    _k("mass", _RANGE, "Uniform range of the true plant's relative inertia error (each > -1; equal ends fix it).",
       kind=(list,)),
    _k("coriolis", _RANGE, "Uniform range of the relative Coriolis error.", kind=(list,)),
    _k("gravity", _RANGE, "Uniform range of the relative gravity error.", kind=(list,)),
    _k("q0_offset", _RANGE, "rad: range of the offset added to every joint's initial angle.", [0.0, 0.0],
       kind=(list,)),
    _k("payload", _RANGE, "kg, >= 0: range of the payload mass added to the scenario's (its body the "
       "``[plant.perturbation]`` payload_com and payload_inertia, the inertia scaled with the mass).", [0.0, 0.0],
       kind=(list,)),
    _k("viscous", _RANGE, "N m s/rad, >= 0: range of every joint's viscous friction.", [0.0, 0.0], kind=(list,)),
    _k("coulomb", _RANGE, "N m, >= 0: range of every joint's Coulomb friction.", [0.0, 0.0], kind=(list,)),
    _k("noise_q", _RANGE, "rad, >= 0: range of the angle-measurement noise (needs [simulation] control_period).",
       [0.0, 0.0], kind=(list,)),
    *(_k(name, _RANGE, f"{unit}, > 0: range of the drives' {what}; each sampled number replaces the scenario's "
         "[actuators] value on every joint.", None, default="none: not sampled (the scenario's own)", kind=(list,),
         when=DRIVE)
      for name, unit, what in (("resistance", "ohm", "R"), ("inductance", "H", "L"),
                               ("torque_constant", "N m/A", "K_T"),
                               ("back_emf_constant", "V s/rad", "K_b (it does not follow a sampled K_T)"),
                               ("voltage_limit", "V", "supply"), ("current_limit", "A", "current limit"))),
    _k("pass_max_error_after_settle", "number", "rad, > 0: a sample passes if its max error after settling is at "
       "most this (and the run succeeded) ...", 5e-3, kind=NUMBER),
    _k("pass_peak_torque", "number", "N m, > 0: ... and its peak torque at most this ...", None,
       default="none (not checked)", kind=NUMBER),
    _k("pass_peak_voltage", "number", "V, > 0: ... and its drives' peak voltage (the worst joint's) at most this.",
       None, default="none (not checked)", kind=NUMBER, when=DRIVE),
    _k("chunk_size", "integer", "Samples per chunk (one task, one parquet file), >= 1.", 100, kind=(int,)),
)

_UNCERTAINTY = (
    _k("mass", _RANGE, "Range of the relative error of M (> -1).", None, default="none (exact)"),
    _k("coriolis", _RANGE, "Range of the relative error of C (> -1).", None, default="none (exact)"),
    _k("gravity", _RANGE, "Range of the relative error of N (> -1).", None, default="none (exact)"),
    _k("payload", _RANGE, "kg, >= 0: a point mass at the last tip (planar arms).", None, default="none (exact)"),
    _k("viscous", _RANGE, "N m s/rad, >= 0: each joint's viscous friction coefficient.", None,
       default="none (exact)"),
    _k("coulomb", _RANGE, "N m, >= 0: each joint's Coulomb friction coefficient.", None, default="none (exact)"),
    _k("masses", "list of [low, high] (one per link)", "kg, > 0: each link's tip mass (planar arms only).", None,
       default="none (the nominal's)", kind=(list,), when="a planar [plant]"),
    _k("body", "array of tables", "Boxes of single bodies' inertial parameters, one ``[[uncertainty.body]]`` "
       "table per body (planar, DH and URDF arms; not the seed arm, whose matrices are printed: use a planar arm "
       "of its geometry).", None, default="none (the nominal bodies)", kind=(list,)),
    _k("ellipsoid", "table", "An ellipsoid of some bodies' standard parameters, ``[uncertainty.ellipsoid]`` (DH "
       "and URDF arms): what identification gives.", None, default="none", kind=(dict,)),
    _k("state_tube", "list of 2 numbers [rad, rad/s]", "How far each joint's angle and rate may be from the "
       "reference's, >= 0.", None, default="the initial error's size (the largest entry of |q0 - q_d(0)| and "
       "|q̇0 - q̇_d(0)|, both)", kind=(list,)),
    _k("max_cells", "integer", "The branch and bound's budget per bound (cells enclosed); a smaller budget gives "
       "looser upper bounds, never unsound ones.", None, default="15000 (planar, seed); 4000 (DH, URDF)",
       kind=(int,)),
    _k("time_limit", "number", "s of wall time for the whole derivation, > 0: when it runs out the bounds are "
       "sound, only looser (status ``time_limit``); ``robustarm bounds --time-limit`` overrides it.",
       float(TIME_LIMIT), kind=NUMBER),
)

_BODY = (
    _k("name", "string or integer", "The body: a URDF link's name (a link some joint carries; a link fixed to "
       "another is merged into its joint's body by Pinocchio, its own parameters kept apart), or a DH or planar "
       "arm's 1-based link index (an integer, or the same as a string). A refusal lists the arm's bodies.",
       kind=(str, int)),
    _k("mass", _RANGE, "kg, > 0: the body's mass. On a planar arm the link's tip mass: the same as its entry of "
       "``masses`` (not with ``masses``).", None, default="the nominal mass", kind=(list,)),
    _k("com", "list of 3 [low, high]", "m: the centre of mass's x, y, z in the body's own frame (a URDF link's "
       "frame, a DH link's frame i); DH and URDF arms (a planar arm's links are point masses at their tips).", None,
       default="the nominal centre of mass", kind=(list,)),
    _k("inertia", _RANGE, "> 0: the scale of the body's rotational inertia about its centre of mass (1 is the "
       "nominal; a scaling keeps a physical inertia physical); DH and URDF arms.", None,
       default="1 (the nominal inertia)", kind=(list,)),
)

_ELLIPSOID = (
    _k("bodies", "list of strings or integers", "The k bodies whose standard parameters the ellipsoid holds, "
       "distinct, named as ``[[uncertainty.body]]`` names them (not also given a box).", kind=(list,)),
    _k("mean", "list of 10 k numbers", "Per body, in the order of ``bodies``: ``m, m c_x, m c_y, m c_z, I_xx, I_xy, "
       "I_yy, I_xz, I_yz, I_zz`` (kg, kg m, kg m²) in its own frame, the inertia about its origin (Pinocchio's "
       "``toDynamicParameters`` order); each body physical.", kind=(list,)),
    _k("covariance", "10 k rows of 10 k numbers", "Symmetric positive definite: the set is ``(pi - mean)^T "
       "covariance^-1 (pi - mean) <= chi2.ppf(confidence, 10 k)``. One that may hold non-physical parameters is "
       "kept (the bounds cover all of it, the worst-case search its physical members) and the output says so.",
       kind=(list,)),
    _k("confidence", "number", "In (0, 1): the chi-squared quantile of the set.", DEFAULT_CONFIDENCE, kind=NUMBER),
)

MOTOR_KEYS = ("resistance", "inductance", "torque_constant", "back_emf_constant", "rotor_inertia", "rotor_damping")
_NO_MOTOR = "no motor key"

_ACTUATORS = (
    _k("drive", "string", "``\"voltage\"``: V = clip(R i* + K_b N q̇, ± supply), the armature current "
       "integrated; ``\"current\"``: an ideal current loop.", "voltage", kind=(str,), choices=("current", "voltage")),
    _k("motor", "string or list of strings (one per joint)", "A named motor (the single-joint chapters' own) in "
       "place of the six motor keys: one of " + ", ".join(f"``\"{name}\"``" for name in sorted(MOTORS)) + ".",
       None, default="none: the motor keys", kind=(str, list)),
    *(_k(name, "number or list of numbers (one per joint)", f"{meaning}; one number for every joint, or one per "
         "joint (not with ``motor``).", value, default=default, kind=PER_JOINT, when=_NO_MOTOR)
      for name, meaning, value, default in (
          ("resistance", "ohm: the armature resistance R", REQUIRED, "required without motor"),
          ("inductance", "H: the armature inductance L", REQUIRED, "required without motor"),
          ("torque_constant", "N m/A: K_T", REQUIRED, "required without motor"),
          ("back_emf_constant", "V s/rad: K_b", COMPUTED, "torque_constant"),
          ("rotor_inertia", "kg m²: J_m; N²J_m joins M_jj of both the nominal and the true arm", REQUIRED,
           "required without motor"),
          ("rotor_damping", "N m s/rad: b_m; N²b_m joins the true plant's viscous friction (the controller does "
           "not know it)", 0.0, ""))),
    _k("gear_ratio", "number or list of numbers (one per joint)", "N, motor turns per joint turn.", kind=PER_JOINT),
    _k("voltage_limit", "number or list of numbers (one per joint)", "V: the supply.", kind=PER_JOINT),
    _k("current_limit", "number or list of numbers (one per joint)", "A: the drive's current limit.", None,
       default="none (no limit)", kind=PER_JOINT),
)

JOINT_MODELS = ("transfer_function", "dc_motor")
DC = 'model = "dc_motor"'

_JOINT_PLANT = (
    _k("model", "string", "``\"transfer_function\"`` (θ(s)/V(s) as num, den) or ``\"dc_motor\"`` (a motor, "
       "gearbox and link from physical parameters: states θ, ω, i; input V). An arm's model makes an arm "
       "scenario instead.", kind=(str,), choices=JOINT_MODELS, selects=True),
    _k("num", "list of numbers", "The numerator of θ(s)/V(s), highest power first.", kind=(list,),
       when='model = "transfer_function"'),
    _k("den", "list of numbers", "The denominator, highest power first; the plant must be proper.", kind=(list,),
       when='model = "transfer_function"'),
    _k("J", "number", "kg m²: the rotor inertia.", kind=NUMBER, when=DC),
    _k("b", "number", "N m s/rad: the rotor damping.", kind=NUMBER, when=DC),
    _k("K", "number", "N m/A: the torque constant.", kind=NUMBER, when=DC),
    _k("R", "number", "ohm: the armature resistance.", kind=NUMBER, when=DC),
    _k("L", "number", "H: the armature inductance.", kind=NUMBER, when=DC),
    _k("Kb", "number", "V s/rad: the back-EMF constant.", COMPUTED, default="K", kind=NUMBER, when=DC),
    _k("gear_ratio", "number", "Motor turns per link turn, > 0.", 1.0, kind=NUMBER, when=DC),
    _k("link_mass", "number", "kg, >= 0: the link's mass M.", 0.0, kind=NUMBER, when=DC),
    _k("link_length", "number", "m, >= 0: the link's length l.", 0.0, kind=NUMBER, when=DC),
    _k("link_damping", "number", "N m s/rad, >= 0: the link's damping.", 0.0, kind=NUMBER, when=DC),
    _k("link_inertia", "string", "The link's inertia about the joint: ``\"rod\"`` M l²/3, ``\"point_mass\"`` "
       "M l², ``\"none\"``.", "rod", kind=(str,), choices=tuple(sorted(LINK_INERTIA)), when=DC),
    _k("output", "string", "Which angle θ (and ω) is: the link's or the motor shaft's.", "link", kind=(str,),
       choices=("link", "motor"), when=DC),
)

PID_TUNINGS = ("ziegler_nichols", "pessen", "some_overshoot", "no_overshoot", "reaction_curve", "manual")
PID = 'type = "pid"'
SF = 'type = "state_feedback"'

_JOINT_CONTROLLER = (
    _k("type", "string", "A PID or a state-feedback law (pole placement).", kind=(str,),
       choices=("pid", "state_feedback"), selects=True),
    _k("tuning", "string", "The PID's tuning: the ultimate-gain rules (``\"ziegler_nichols\"``, ``\"pessen\"``, "
       "``\"some_overshoot\"``, ``\"no_overshoot\"``), Ziegler-Nichols' step-response method "
       "(``\"reaction_curve\"``) or ``\"manual\"`` (Kp, Ki, Kd).", kind=(str,), choices=PID_TUNINGS,
       selects=True, when=PID),
    _k("Kp", "number", "The proportional gain of u = Kp e + Ki ∫e + Kd ė.", kind=NUMBER, when='tuning = "manual"'),
    _k("Ki", "number", "The integral gain.", kind=NUMBER, when='tuning = "manual"'),
    _k("Kd", "number", "The derivative gain.", kind=NUMBER, when='tuning = "manual"'),
    _k("derivative_filter", "number", "N, > 0: the derivative's filter.", 100.0, when=PID),
    _k("output_limit", "number", "V, > 0: the controller's output is clipped to ± this.", None,
       default="none (no limit)", kind=NUMBER, when=PID),
    _k("anti_windup", "string", "The integrator's anti-windup (with output_limit).", "none", kind=(str,),
       choices=("none", "clamping", "back_calculation"), when=PID),
    _k("derivative_on", "string", "What the derivative acts on.", "error", kind=(str,),
       choices=("error", "measurement"), when=PID),
    _k("adjust", "boolean", "true: the gains refined by Nelder-Mead on the ITAE of the saturated step response "
       "(a penalty on overshoot above 5 %).", False, kind=(bool,), when=PID),
    _k("poles", "list of numbers or [re, im] pairs", "The closed-loop poles (one more with ``integral``).",
       kind=(list,), when=SF),
    _k("integral", "boolean", "Integral action (an integrator state x_N).", False, kind=(bool,), when=SF),
    _k("method", "string", "``\"canonical\"``: the controllable canonical form of (3.3)-(3.8); "
       "``\"ackermann\"``: Ackermann's formula.", "canonical", kind=(str,), choices=("canonical", "ackermann"),
       when=SF),
    _k("scale", "boolean", "Balance the states before the design.", True, kind=(bool,), when=SF),
    _k("prefilter", "boolean", "u = -Kx + N̄r with unit DC gain; false gives the dissertation's u = -Kx + r.",
       True, kind=(bool,), when=SF),
)

NOISE_MODELS = ("process", "measurement")
NOISE_GAINS = ("zero", "least_squares", "frequency_weighted")

_NOISE = (
    _k("F", "list of numbers (one per plant state)", "How x_n = amplitude sin(ω t) enters (3.12).",
       kind=(list,)),
    _k("amplitude", "number", "> 0: the noise's amplitude."),
    _k("omega", "number", "rad/s, > 0: its frequency."),
    _k("model", "string", "``\"process\"``: x' = Ax + Bu + F x_n; ``\"measurement\"``: u = -K(x + F x_n).",
       "process", kind=(str,), choices=NOISE_MODELS),
    _k("gain", "string", "K_n of (3.13): ``\"zero\"``, ``\"least_squares\"`` (argmin ‖F - B K_n‖) or "
       "``\"frequency_weighted\"`` (minimises the output noise at ω).", "zero", kind=(str,), choices=NOISE_GAINS),
)

_JOINT_SIMULATION = (
    _k("t_final", "number", "s, > 0: the simulated time."),
    _k("output_dt", "number", "s: the sampling of the outputs (at most t_final).", COMPUTED,
       default="0.01, or t_final/200 when t_final < 0.5"),
    _k("rtol", "number", "The solver's relative tolerance, in (0, 1).", 1e-8),
    _k("atol", "number", "The solver's absolute tolerance, > 0.", 1e-10),
    _k("divergence_bound", "number", "The run stops as diverged once a state (the plant's, the PID's integral and "
       "filter, the integrator x_N) leaves |x| <= this.", DIVERGENCE_BOUND),
)

_TABLES = (
    TableSpec("arm", "plant", "The controller's model of the arm (and, without ``[true_plant]``, the simulated "
              "arm's base).", _ARM_PLANT, required=True),
    TableSpec("arm", "plant.perturbation", "The true plant's errors, payload and friction: the simulated arm is "
              "``[true_plant]`` (or ``[plant]``) scaled by these.", _PERTURBATION),
    TableSpec("arm", "plant.links", "One row of the DH table per joint, base to tip (``model = \"dh\"``), with the "
              "link's inertial data.", _DH_LINK, array=True),
    TableSpec("arm", "plant.base", "``[plant] base`` as a table: frame 0's pose in the world.", _POSE),
    TableSpec("arm", "plant.tool", "``[plant] tool`` as a table: the end effector's pose in frame n.", _POSE),
    TableSpec("arm", "true_plant", "Another arm as the true plant, of as many joints (``[plant.perturbation]`` "
              "then scales it); the controller keeps ``[plant]`` as its model. Its keys (and sub-tables) are those "
              "of ``[plant]``.", same_as="plant"),
    TableSpec("arm", "controller", "The robust design's specification.", _ARM_CONTROLLER, required=True),
    TableSpec("arm", "reference", "What the arm tracks.", _ARM_REFERENCE, required=True),
    TableSpec("arm", "initial", "The initial state.", _INITIAL),
    TableSpec("arm", "simulation", "The simulation's options and the engine.", _ARM_SIMULATION, required=True),
    TableSpec("arm", "compare", "What ``robustarm compare`` runs, and on which plants.", _COMPARE),
    *(_law_table(law) for law in GAINS),
    TableSpec("arm", "campaign", "``robustarm campaign``'s uniform parameter ranges and pass/fail limits "
              "(required by that command only; ignored by the others).", _CAMPAIGN),
    TableSpec("arm", "uncertainty", "What is known of the true plant: a box of plants and the state tube, from "
              "which ``robustarm bounds`` (and ``[controller] bounds = \"from_uncertainty\"``) derive sound "
              "perturbation bounds. Not combined with ``[actuators]`` or ``[true_plant]`` yet; a key an arm kind "
              "cannot honour is refused naming it.", _UNCERTAINTY),
    TableSpec("arm", "uncertainty.body", "One body's box of inertial parameters (``[uncertainty] body``): each key "
              "omitted keeps the nominal value.", _BODY, array=True),
    TableSpec("arm", "uncertainty.ellipsoid", "An ellipsoid of some bodies' standard parameters "
              "(``[uncertainty] ellipsoid``).", _ELLIPSOID),
    TableSpec("arm", "actuators", "The DC motor and gearbox at every joint (see \"Motors in the loop\").",
              _ACTUATORS),
    TableSpec("joint", "plant", "The motor-driven joint.", _JOINT_PLANT, required=True),
    TableSpec("joint", "controller", "The law: a tuned PID or state feedback.", _JOINT_CONTROLLER, required=True),
    TableSpec("joint", "reference", "The step the joint follows.", (
        _k("type", "string", "A step.", kind=(str,), choices=("step",), selects=True),
        _k("value", "number", "rad: the step's value.", kind=NUMBER)), required=True),
    TableSpec("joint", "simulation", "The simulation's options.", _JOINT_SIMULATION, required=True),
    TableSpec("joint", "noise", "A sinusoidal noise through F (state feedback only).", _NOISE),
)

REGISTRY: dict[tuple[str, str], TableSpec] = {(t.scenario, t.name): t for t in _TABLES}
"""Every table of every kind of scenario, by ``(kind, name)``: the one table the parser reads."""

_INDEX = re.compile(r"\[\d+\]$")


def table_spec(scenario: str, name: str) -> TableSpec:
    """The registered table ``name`` of a ``scenario`` ("arm", "joint"): ``plant.links[2]`` is ``plant.links``,
    and a table ``same_as`` another (``true_plant``, ``true_plant.base``) has that one's keys."""
    if scenario not in SCENARIO_KINDS:
        raise UnregisteredKey(f"no kind of scenario {scenario!r}; expected one of {list(SCENARIO_KINDS)}")
    plain = _INDEX.sub("", name)
    head, dot, tail = plain.partition(".")
    spec = REGISTRY.get((scenario, head))
    if spec is not None and spec.same_as is not None:
        plain = spec.same_as + dot + tail
        if not dot:
            return REGISTRY[(scenario, spec.same_as)]
    found = REGISTRY.get((scenario, plain))
    if found is None:
        raise UnregisteredKey(f"table [{name}] of {scenario} scenarios is not in robustarm.scenario.keys.REGISTRY")
    return found


def key_spec(scenario: str, table: str, key: str) -> Key:
    """The registered key ``key`` of ``table``; :class:`UnregisteredKey` when the registry does not document it."""
    spec = table_spec(scenario, table)
    found = spec.by_name.get(key)
    if found is None:
        raise UnregisteredKey(f"[{table}] {key} of {scenario} scenarios is read by the parser but not in "
                              "robustarm.scenario.keys.REGISTRY: register it with its type, default and meaning")
    return found


def choices(scenario: str, table: str, key: str) -> tuple[str, ...]:
    """A string key's allowed values."""
    return key_spec(scenario, table, key).choices or ()


def top_level(scenario: str) -> tuple[str, ...]:
    """The top-level tables a kind of scenario accepts, in the reference's order."""
    return tuple(name for (kind, name) in REGISTRY if kind == scenario and "." not in name)


def sub_tables(scenario: str, table: str) -> tuple[str, ...]:
    """The registered sub-tables of ``table`` (their last component: ``perturbation``)."""
    spec = table_spec(scenario, table)
    prefix = spec.name + "."
    return tuple(name[len(prefix):] for (kind, name) in REGISTRY if kind == scenario and name.startswith(prefix))


# -- the reference page ----------------------------------------------------------------------------------------------

KIND_TITLES = {"arm": "Arm scenarios", "joint": "Single-joint scenarios"}
KIND_INTROS = {
    "arm": "An arm of any number of joints (``[plant] model`` one of " + ", ".join(
        f"``\"{model}\"``" for model in _ARM_PLANT[0].choices) + ") under the robust pole-clustering controller; "
           "``robustarm design``, ``simulate``, ``verify``, ``compare``, ``optimize``, ``bounds`` and ``campaign`` "
           "read it.",
    "joint": "A single motor-driven joint (``[plant] model`` ``\"transfer_function\"`` or ``\"dc_motor\"``) under "
             "a PID or state feedback, the dissertation's chapters 2 and 3. Its tables share names with an "
             "arm's, not their keys.",
}


def _text(text: str) -> str:
    """Plain text with double-backquoted literals: what reStructuredText would read as markup escaped outside them."""
    parts = text.replace("\n", " ").split("``")
    for i in range(0, len(parts), 2):   # outside the literals
        parts[i] = re.sub(r"([|*`\\])", r"\\\1", parts[i])
    return "``".join(parts).strip()


def _cell(text: str) -> str:
    return _text(text) or "\\-"


def _table_rst(spec: TableSpec) -> list[str]:
    heading = spec.heading
    lines = [heading, "-" * len(heading), "", _text(spec.summary) + (" Required." if spec.required else " Optional."),
             ""]
    if spec.same_as is not None:
        return lines
    lines += [".. list-table::", "   :header-rows: 1", "   :widths: 14 22 18 46", "",
              "   * - key", "     - type", "     - default", "     - meaning"]
    for key in spec.keys:
        meaning = (f"*With* ``{key.when}``. " if key.when else "") + _text(key.meaning)
        lines += [f"   * - ``{key.name}``", f"     - {_cell(key.type_text)}", f"     - {_cell(key.default_text)}",
                  f"     - {meaning}"]
    return lines + [""]


def reference_rst() -> str:
    """The "Scenario file reference" page (reStructuredText): every table and key of both kinds of scenario, its
    type, default and meaning, from :data:`REGISTRY` (the table the parser reads)."""
    title = "Scenario file reference"
    lines = ["=" * len(title), title, "=" * len(title), "",
             "A scenario is a TOML file (``scenarios/`` holds the shipped ones). "
             "There are two kinds, chosen by ``[plant] model``: an **arm** scenario (an arm of any number of joints "
             "under the robust controller) and a **single-joint** scenario (a motor-driven joint under a PID or "
             "state feedback). The two share some table names (``[plant]``, ``[controller]``, ``[reference]``, "
             "``[simulation]``) with different keys.", "",
             "Every file is validated when it is read, before anything runs: an unknown table or key, a value of "
             "the wrong type or outside its range is an error naming the file, the table and the key (the command "
             "line's exit status 2). A key belongs to the variant its table's ``model`` or ``type`` selects "
             "(\"*With* ...\" below); given to another variant it is refused as unknown. Defaults apply when a "
             "key is absent.", "",
             "This page is generated from ``robustarm.scenario.keys.REGISTRY``, the table the parser itself reads "
             "each key's type, default and allowed values from: a key that is not documented here cannot be read.",
             ""]
    for kind in SCENARIO_KINDS:
        section = KIND_TITLES[kind]
        lines += [section, "=" * len(section), "", KIND_INTROS[kind], ""]
        for (scenario, _), spec in REGISTRY.items():
            if scenario == kind:
                lines += _table_rst(spec)
    return "\n".join(lines).rstrip() + "\n"


__all__ = ["COMPUTED", "Key", "REGISTRY", "REQUIRED", "TableSpec", "UnregisteredKey", "choices", "key_spec",
           "reference_rst", "sub_tables", "table_spec", "top_level"]

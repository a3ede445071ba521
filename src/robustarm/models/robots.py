"""Builders of Pinocchio models for :class:`~robustarm.models.pinocchio_arm.PinocchioArm`.

Three sources, all SI (m, rad, kg, kg m^2, m/s^2):

* a :class:`~robustarm.kinematics.DhChain` (:func:`build_dh_model`), one
  Pinocchio joint per DH row, with an operational frame at every DH frame so
  that the arm's ``link_frames`` are exactly the chain's;
* a URDF text (:func:`build_urdf_model`), optionally with joints locked;
* a robot of ``example_robot_data`` by name (:func:`load_robot`).

Pinocchio is imported inside the functions, so importing this module does not
need it.
"""

from __future__ import annotations

import contextlib
import math
import re
import functools
import os
import sys
import tempfile
import threading
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, InputTypeError
from .. import _validate

if TYPE_CHECKING:  # pragma: no cover
    from ..kinematics.dh import DhChain

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
"""m/s^2, world -z: Pinocchio's default and the one used for DH chains."""

DH_EE_FRAME = "end_effector"
"""Name of the end-effector frame a DH-built arm gets unless told otherwise."""


def pinocchio_module():
    """``import pinocchio``, or an ImportError that says how to install it."""
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - exercised only without pinocchio
        raise ImportError("PinocchioArm needs Pinocchio: install it with `pip install pin`") from exc
    return pinocchio


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _native_stderr(lines: list[str]):
    """Collect what C++ code (urdfdom) writes to file descriptor 2 into ``lines`` instead of the terminal.

    File descriptors are process-wide: one thread at a time redirects (the lock), and where there is no
    real stderr or no temporary file, nothing is redirected.
    """
    with _STDERR_LOCK:
        try:
            fd = sys.__stderr__.fileno() if sys.__stderr__ is not None else 2
            saved = os.dup(fd)
            sink = tempfile.TemporaryFile(mode="w+b")
        except (OSError, ValueError):  # no real stderr (embedded interpreters), no writable temp dir
            yield
            return
        with sink:
            try:
                os.dup2(sink.fileno(), fd)
                yield
            finally:
                os.dup2(saved, fd)
                os.close(saved)
                sink.seek(0)
                lines.extend(line.strip() for line in sink.read().decode(errors="replace").splitlines()
                             if line.strip())


def _parser_errors(lines: list[str]) -> str:
    """urdfdom's messages without the C++ source locations, the first cause first, and without what they quote
    of the file (urdfdom puts it in brackets: ``mass [..] is not a float``): no message quotes a file."""
    useful = [re.sub(r"\[[^\]]*\]", "[...]", line) for line in lines if not line.lower().startswith("at line ")]
    return "; ".join(useful[:2])


URDF_NUMBERS = {"mass": ("value",), "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                "limit": ("lower", "upper", "effort", "velocity"), "origin": ("xyz", "rpy"), "axis": ("xyz",)}
"""The numeric attributes of a URDF's elements robustarm reads (``xyz``, ``rpy``: three numbers)."""


def check_urdf_numbers(root, label: str) -> None:
    """Raise naming the element and attribute (never its value) where a number of :data:`URDF_NUMBERS` is not one.

    urdfdom only warns about some of these (and reads them as 0); its warnings quote the file.
    """
    counts: dict[str, int] = {}
    for element in root.iter():
        counts[element.tag] = counts.get(element.tag, 0) + 1
        for attribute in URDF_NUMBERS.get(element.tag, ()):
            text = element.get(attribute)
            if text is None:
                continue
            try:
                values = [float(v) for v in text.split()]
            except ValueError:
                values = []
            wanted = 3 if attribute in ("xyz", "rpy") else 1
            if len(values) != wanted or not all(math.isfinite(v) for v in values):
                what = "three finite numbers" if wanted == 3 else "a finite number"
                raise InputError(f"{label}: <{element.tag}> element {counts[element.tag]} (in file order), attribute "
                                 f"{attribute}: expected {what}, got a value that is not")


@dataclass(frozen=True)
class RobotSpec:
    """What :func:`load_robot` knows about a robot of ``example_robot_data``.

    ``end_effector`` is the default end-effector frame and ``locked_joints``
    the joints locked (at Pinocchio's neutral configuration) by default.
    """

    end_effector: str
    locked_joints: tuple[str, ...] = ()


ROBOTS: dict[str, RobotSpec] = {
    # Universal Robots: "tool0" is the REP-199 tool flange (z out of the flange);
    # "ee_link" is the same point with x along the flange normal.
    "ur3": RobotSpec("tool0"),
    "ur5": RobotSpec("tool0"),
    "ur10": RobotSpec("tool0"),
    # Franka Panda: the two finger joints are locked (closed) -> 7 DoF; the end
    # effector is the tool centre point between the fingers, 0.1034 m beyond
    # the hand flange ("panda_hand").
    "panda": RobotSpec("panda_hand_tcp", ("panda_finger_joint1", "panda_finger_joint2")),
}
"""The robots :func:`load_robot` accepts, by ``example_robot_data`` name."""

KNOWN_END_EFFECTORS = {name: spec.end_effector for name, spec in ROBOTS.items()}
"""Default end effector by the URDF's robot name (``model.name``), also for the URDF route."""


def gravity_vector(name: str, gravity) -> np.ndarray:
    """A finite 3-vector of m/s^2."""
    return _validate.finite_vector(name, gravity, 3)


def build_dh_model(chain: DhChain, gravity=DEFAULT_GRAVITY, end_effector: str = DH_EE_FRAME):
    """A Pinocchio model of ``chain``; returns ``(model, link_frame_names)``.

    Joints are ``joint_1 .. joint_n`` (``JointModelRZ`` for revolute,
    ``JointModelPZ`` for prismatic rows); operational frames ``dh_frame_0``
    (the base) .. ``dh_frame_n`` sit at the DH frames and ``end_effector`` at
    DH frame n @ tool. Link ``i``'s mass, centre of mass and inertia (given in
    DH frame ``i``) are attached at that frame.

    Every DH row is split as ``T_{i-1,i}(q) = P_i J(q_i) B_i`` with ``J`` the
    joint's motion (Rz or Tz):

    * standard: ``P_i = Rz(theta_i) Tz(d_i)``, ``B_i = Tx(a_i) Rx(alpha_i)``
      (Rz and Tz commute, so both joint types fit); Pinocchio's joint ``i``
      frame is DH frame ``i-1`` moved by ``P_i J(q_i)``, so it turns/slides
      about ``z_{i-1}`` as the convention says;
    * modified: ``P_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``,
      ``B_i = I``: joint ``i``'s frame is DH frame ``i``.

    Joint ``i`` is placed at ``B_{i-1} P_i`` in joint ``i-1`` (``B_0`` = the
    chain's base). Position limits come from ``DhLink.limits``; a link
    without limits keeps Pinocchio's unbounded default (+/- the largest double).

    Zero-mass links are accepted (CRBA, RNEA and the Coriolis matrix do not
    care), but forward dynamics (ABA) needs ``M(q)`` positive definite: every
    joint must move some mass or inertia. ``DhLink.reflected_inertia`` (a
    drive's reflected rotor inertia) becomes Pinocchio's ``model.armature``.
    """
    from ..kinematics.dh import DhChain, rot_x, rot_z, translation

    if not isinstance(chain, DhChain):
        raise InputTypeError(f"chain: expected a DhChain, got {type(chain).__name__}")
    if not isinstance(end_effector, str) or not end_effector:
        raise InputTypeError(f"end_effector: expected a non-empty frame name, got {end_effector!r}")
    n = chain.n_joints
    reserved = {f"joint_{i}" for i in range(1, n + 1)} | {f"dh_frame_{i}" for i in range(n + 1)} | {"universe"}
    if end_effector in reserved:
        raise InputError(f"end_effector: expected a name other than the joints' and DH frames' "
                         f"(joint_i, dh_frame_i, universe), got {end_effector!r}")
    pin = pinocchio_module()
    model = pin.Model()
    model.name = "dh_chain"
    model.gravity = pin.Motion(gravity_vector("gravity", gravity), np.zeros(3))

    def add_frame(name: str, joint_id: int, parent_frame: int, placement: np.ndarray) -> None:
        frame = pin.Frame(name, joint_id, parent_frame, pin.SE3(np.asarray(placement, dtype=float)),
                          pin.FrameType.OP_FRAME)
        model.addFrame(frame, False)

    add_frame("dh_frame_0", 0, 0, chain.base)
    previous_post = np.asarray(chain.base)
    joint_id = 0
    for i, link in enumerate(chain.links, start=1):
        if chain.convention == "standard":
            pre = rot_z(link.theta) @ translation(z=link.d)
            post = translation(x=link.a) @ rot_x(link.alpha)
        else:
            pre = rot_x(link.alpha) @ translation(x=link.a) @ rot_z(link.theta) @ translation(z=link.d)
            post = np.eye(4)
        joint_model = pin.JointModelPZ() if link.prismatic else pin.JointModelRZ()
        joint_id = model.addJoint(joint_id, joint_model, pin.SE3(previous_post @ pre), f"joint_{i}")
        joint_frame = model.addJointFrame(joint_id, model.getFrameId(f"dh_frame_{i - 1}"))
        body = pin.Inertia(link.mass, np.asarray(link.com, dtype=float), np.asarray(link.inertia, dtype=float))
        model.appendBodyToJoint(joint_id, body, pin.SE3(post))
        add_frame(f"dh_frame_{i}", joint_id, joint_frame, post)
        previous_post = post
    add_frame(end_effector, joint_id, model.getFrameId(f"dh_frame_{n}"), previous_post @ np.asarray(chain.tool))
    lower = model.lowerPositionLimit.copy()
    upper = model.upperPositionLimit.copy()
    for k, link in enumerate(chain.links):
        if link.limits is not None:
            lower[k], upper[k] = link.limits
    model.lowerPositionLimit = lower
    model.upperPositionLimit = upper
    model.armature = np.array([link.reflected_inertia for link in chain.links], dtype=float)  # CRBA, ABA, RNEA
    return model, tuple(f"dh_frame_{i}" for i in range(n + 1)) + (end_effector,)


def build_urdf_model(text: str, label: str, gravity=None, locked_joints=()):
    """A Pinocchio model from URDF ``text`` (``label`` names its source in errors).

    ``locked_joints`` (joint names) are removed with ``pin.buildReducedModel``
    at Pinocchio's neutral configuration (0 for revolute and prismatic
    joints). ``gravity`` (m/s^2, 3 entries) replaces Pinocchio's default
    ``(0, 0, -9.81)`` when given.

    Raises ValueError naming ``label`` for text that is not XML or not a URDF
    (with the parser's message), for an unknown locked joint, and for a model
    with no moving joint or with a joint whose configuration and velocity
    sizes differ (continuous, spherical, floating ...): lock such joints or
    make them revolute with limits.
    """
    if not isinstance(text, str):
        raise InputTypeError(f"urdf: expected the URDF text as str, got {type(text).__name__}")
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise InputError(f"{label}: not a well-formed XML file ({exc})") from None
    check_urdf_numbers(root, label)
    pin = pinocchio_module()
    said: list[str] = []
    try:
        with _native_stderr(said):
            model = pin.buildModelFromXML(text)
    except (ValueError, RuntimeError) as exc:
        detail = _parser_errors(said) or str(exc)
        raise InputError(f"{label}: Pinocchio could not read it as a URDF model ({detail})") from None
    # what the parser said of a file that did parse is not passed on: its warnings quote the file, and what
    # robustarm needs of it (the numbers, the joints) is checked by name above and below
    model = lock_joints(model, locked_joints, label)
    if gravity is not None:
        model.gravity = pin.Motion(gravity_vector("gravity", gravity), np.zeros(3))
    check_joints(model, label)
    return model


def lock_joints(model, names, label: str):
    """``model`` with the joints ``names`` (a sequence of joint names) locked at Pinocchio's neutral configuration."""
    if isinstance(names, str):
        raise InputTypeError(f"locked_joints: expected a sequence of joint names, got the string {names!r}")
    names = tuple(names)
    if not names:
        return model
    pin = pinocchio_module()
    ids = []
    for name in names:
        if not isinstance(name, str) or not model.existJointName(name):
            raise InputError(f"locked_joints: expected joint names of {label} (one of "
                             f"{list(model.names)[1:]}), got {name!r}")
        ids.append(model.getJointId(name))
    reduced = pin.buildReducedModel(model, ids, pin.neutral(model))
    if reduced.nv == 0:  # the user's key, not the robot's name (check_joints would say only "no moving joint")
        raise InputError(f"locked_joints: expected at least one joint of {label} left free, got every moving joint "
                         f"locked ({list(names)})")
    return reduced


def check_joints(model, label: str) -> None:
    """Raise ValueError unless every joint of ``model`` has as many coordinates as velocities."""
    if model.nv == 0:
        raise InputError(f"{label}: expected at least one moving joint, got none")
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        if joint.nq != joint.nv:
            raise InputError(
                f"{label}: joint {model.names[joint_id]!r} ({joint.shortname()}) has {joint.nq} configuration "
                f"coordinates but {joint.nv} velocities; continuous, spherical and floating joints are not "
                "supported: lock it (locked_joints=) or make it a revolute joint with limits"
            )


def example_robot_data_module():
    """``import example_robot_data``, or an ImportError that says how to install it."""
    try:
        import example_robot_data
    except ImportError as exc:
        raise ImportError("PinocchioArm.from_robot needs example_robot_data: install it with "
                          "`pip install example-robot-data-loaders`") from exc
    return example_robot_data


def load_robot(name: str, gravity=None, locked_joints=None):
    """``(model, spec, urdf_path)`` for robot ``name`` of :data:`ROBOTS`.

    The model is (a copy of) the one ``example_robot_data.load(name)`` builds,
    reduced by ``locked_joints`` (default: the robot's, see
    :class:`RobotSpec`). The loaded robot is cached per process, so only the
    first call per name pays for ``example_robot_data.load`` (~0.4 s, it also
    reads the meshes); later calls, and unpickling, take milliseconds.
    """
    if not isinstance(name, str) or name not in ROBOTS:
        raise InputError(f"name: expected one of {sorted(ROBOTS)}, got {name!r}")
    spec = ROBOTS[name]
    pin = pinocchio_module()
    loaded, urdf_path = _loaded_robot(name)
    model = pin.Model(loaded)
    model = lock_joints(model, spec.locked_joints if locked_joints is None else locked_joints, name)
    if gravity is not None:
        model.gravity = pin.Motion(gravity_vector("gravity", gravity), np.zeros(3))
    check_joints(model, name)
    return model, spec, urdf_path


@functools.lru_cache(maxsize=None)
def _loaded_robot(name: str):
    """``(model, urdf_path)`` of ``example_robot_data.load(name)``; never mutate the cached model."""
    robot = example_robot_data_module().load(name)
    return robot.model, os.path.normpath(robot.urdf)


def robot_urdf_path(name: str) -> str:
    """The URDF file ``example_robot_data`` loads for robot ``name``."""
    return load_robot(name, locked_joints=())[2]

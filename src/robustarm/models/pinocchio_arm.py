"""Arms whose dynamics and kinematics come from Pinocchio.

:class:`PinocchioArm` wraps a ``pinocchio.Model`` and meets both
:class:`~robustarm.models.manipulator.ArmModel` (``M``, ``C``, ``g``, ABA
forward dynamics) and :class:`~robustarm.protocols.KinematicModel` (link
frames, end-effector Jacobian, joint limits). Build one from a DH chain, a
URDF file or a robot of ``example_robot_data`` by name (the builders live in
:mod:`robustarm.models.robots`). SI units throughout: m, rad, kg, kg m^2,
m/s^2, N m.

The Coriolis matrix is Pinocchio's ``computeCoriolisMatrix``. It is the
Christoffel-symbol matrix ``C_kj = sum_i Gamma_kij qdot_i`` with
``Gamma_kij = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)``: ``M' - 2C`` is
skew-symmetric and ``C(q, x) y == C(q, y) x`` (the bilinear form is
symmetric), which, together with ``C(q, x) x = h(q, x)``, pins ``C`` down
uniquely (see :meth:`PinocchioArm.regressor` and the tests).

Pinocchio is imported only when an arm is built, so importing this module
(or :mod:`robustarm`) does not need it.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError, InputTypeError
from .. import _validate
from ..kinematics.protocol import jacobian_frame
from ..limits import URDF_BYTES
from . import inertial, robots
from .inertial import Body
from .payload import Payload

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio

    from ..kinematics.dh import DhChain

UNBOUNDED = 1e10
"""A position limit at least this large in magnitude (rad or m) is reported as +/-inf."""


@dataclass(frozen=True)
class PinocchioArm:
    """A serial arm of revolute/prismatic joints modelled by Pinocchio.

    Parameters
    ----------
    model : pinocchio.Model
        Copied on construction; treat ``arm.model`` as read-only. Every joint
        must have as many configuration coordinates as velocities
        (``nq == nv``: no continuous, spherical or floating joints), so ``q``
        and ``qdot`` both have ``n_joints`` entries.
    end_effector : str or None
        Name of the model frame used as end effector. ``None``: the default
        of a known robot (by ``model.name``: ``tool0`` for UR3/5/10,
        ``panda_hand_tcp`` for the Panda), otherwise the model's last BODY
        frame (its last frame if it has no BODY frame).
    link_frame_names : sequence of str or None
        The ``n + 2`` frames :meth:`link_frames` returns. ``None``:
        ``universe`` (identity), each joint's frame (its pose ``oMi``),
        then the end effector. DH-built arms use their DH frames instead.
    source : tuple or None
        How to rebuild the arm (set by the builders); pickling rebuilds from
        it (URDF text, DH chain or robot name), else pickles the model.

    Notes
    -----
    Each arm owns one ``pinocchio.Data`` workspace that every method
    overwrites: an arm is not safe to use from several threads at once. Give
    each thread its own :meth:`copy`. Process pools are fine: the arm pickles.
    Every method returns fresh numpy arrays.
    """

    model: pinocchio.Model
    end_effector: str | None = None
    link_frame_names: tuple[str, ...] | None = None
    source: tuple | None = field(default=None, repr=False, compare=False)
    _data: Any = field(init=False, repr=False, compare=False)
    _ee_id: int = field(init=False, repr=False, compare=False)
    _frame_ids: tuple[int, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        pin = robots.pinocchio_module()
        if not isinstance(self.model, pin.Model):
            raise InputTypeError(f"model: expected a pinocchio.Model, got {type(self.model).__name__}")
        model = pin.Model(self.model)
        robots.check_joints(model, "model")
        object.__setattr__(self, "model", model)
        ee = self.end_effector if self.end_effector is not None else _default_end_effector(pin, model)
        ee_id = _frame_id("end_effector", model, ee)
        if self.link_frame_names is None:
            names = ("universe", *model.names[1:], ee)
            joint_ids = []
            for joint in model.names[1:]:
                frame = model.getFrameId(joint, pin.FrameType.JOINT)
                if frame >= len(model.frames):
                    raise InputError(f"model: joint {joint!r} has no JOINT frame (model.addJointFrame); "
                                     "add one or pass link_frame_names")
                joint_ids.append(frame)
            frame_ids = (0, *joint_ids, ee_id)
        else:
            if isinstance(self.link_frame_names, str):
                raise InputTypeError(f"link_frame_names: expected a sequence of frame names, got {self.link_frame_names!r}")
            names = tuple(self.link_frame_names)
            if len(names) != model.nv + 2:
                raise InputError(f"link_frame_names: expected {model.nv + 2} names (base, one per joint, "
                                 f"end effector), got {len(names)}")
            frame_ids = tuple(_frame_id(f"link_frame_names[{k}]", model, name) for k, name in enumerate(names))
        object.__setattr__(self, "end_effector", ee)
        object.__setattr__(self, "link_frame_names", names)
        object.__setattr__(self, "_ee_id", ee_id)
        object.__setattr__(self, "_frame_ids", frame_ids)
        object.__setattr__(self, "_data", model.createData())

    def __hash__(self) -> int:
        return hash((self.end_effector, self.link_frame_names, tuple(self.model.names)))

    def __repr__(self) -> str:
        return (f"PinocchioArm(model={self.model.name!r}, n_joints={self.n_joints}, "
                f"end_effector={self.end_effector!r}, joint_names={self.joint_names!r})")

    # -- builders ---------------------------------------------------------

    @classmethod
    def from_dh(cls, chain: DhChain, gravity=robots.DEFAULT_GRAVITY,
                end_effector: str = robots.DH_EE_FRAME) -> PinocchioArm:
        """The arm of a DH chain (see :func:`robustarm.models.robots.build_dh_model`).

        ``gravity`` is the world gravity acceleration, m/s^2 (default
        ``(0, 0, -9.81)``); ``end_effector`` the name given to the frame at
        DH frame n @ tool. ``link_frames(q)`` equals ``chain.link_frames(q)``
        and ``jacobian(q)`` ``chain.jacobian(q)``, for both conventions.
        """
        model, names = robots.build_dh_model(chain, gravity, end_effector)
        source = ("dh", {"chain": chain, "gravity": tuple(model.gravity.linear.tolist()),
                         "end_effector": end_effector})
        return cls(model, end_effector, names, source=source)

    @classmethod
    def from_urdf(cls, path: str | os.PathLike, end_effector: str | None = None, gravity=None,
                  locked_joints=()) -> PinocchioArm:
        """The arm of a URDF file (see :func:`robustarm.models.robots.build_urdf_model`).

        ``gravity`` (m/s^2) replaces Pinocchio's default ``(0, 0, -9.81)``
        when given; ``locked_joints`` names joints fixed at 0 (e.g. gripper
        fingers). Only a regular file of at most
        :data:`~robustarm.limits.URDF_BYTES` is read. Raises FileNotFoundError
        for a missing file and ValueError naming the file when it is not a
        usable URDF (a FIFO, a device, too large, not UTF-8, not a URDF).
        """
        path = os.fspath(path)
        try:
            raw = _validate.file_bytes(path, URDF_BYTES)
            text = raw.decode("utf-8")
        except FileNotFoundError:
            raise FileNotFoundError(2, "URDF file not found", path) from None
        except InputError as exc:
            raise InputError(f"path {path!r}: {exc}") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"path {path!r}: not a text (UTF-8) URDF file ({exc.reason} at byte {exc.start})") \
                from None
        import hashlib

        return cls._from_urdf_text(text, path, end_effector, gravity, locked_joints,
                                   sha256=hashlib.sha256(raw).hexdigest())

    @classmethod
    def _from_urdf_text(cls, text: str, label: str, end_effector, gravity, locked_joints,
                        sha256: str | None = None) -> PinocchioArm:
        if isinstance(locked_joints, str):
            raise InputTypeError(f"locked_joints: expected a sequence of joint names, got the string {locked_joints!r}")
        locked = tuple(locked_joints)
        model = robots.build_urdf_model(text, label, gravity, locked)
        arm = cls(model, end_effector)
        source = ("urdf", {"text": text, "label": label, "end_effector": arm.end_effector,
                           "gravity": tuple(arm.gravity_vector.tolist()), "locked_joints": locked, "sha256": sha256})
        object.__setattr__(arm, "source", source)
        return arm

    @classmethod
    def from_robot(cls, name: str, end_effector: str | None = None, gravity=None,
                   locked_joints=None) -> PinocchioArm:
        """A robot of ``example_robot_data`` by name: one of ``robots.ROBOTS``.

        ``"ur3"``, ``"ur5"``, ``"ur10"`` (6 DoF, end effector ``tool0``) and
        ``"panda"`` (7 DoF: the two finger joints locked closed; end effector
        ``panda_hand_tcp``, the tool centre point). ``locked_joints=None``
        keeps each robot's default; ``gravity`` as in :meth:`from_urdf`.
        """
        model, spec, _ = robots.load_robot(name, gravity, locked_joints)
        ee = spec.end_effector if end_effector is None else end_effector
        arm = cls(model, ee)
        source = ("robot", {"name": name, "end_effector": ee, "gravity": tuple(arm.gravity_vector.tolist()),
                            "locked_joints": None if locked_joints is None else tuple(locked_joints)})
        object.__setattr__(arm, "source", source)
        return arm

    def with_armature(self, armature) -> PinocchioArm:
        """This arm with each joint's reflected rotor inertia ``G^2 J_m`` set (kg m^2; kg for a prismatic
        joint; >= 0, one per joint): Pinocchio's ``armature``, which CRBA, ABA and RNEA add to ``M_ii``."""
        values = _validate.finite_vector("armature", armature, self.n_joints)
        for i, value in enumerate(values.tolist()):
            if value < 0:
                raise InputError(f"armature[{i}]: expected a rotor inertia >= 0, got {value!r}")
        model = self.model.copy()
        model.armature = values
        arm = PinocchioArm(model, self.end_effector, self.link_frame_names)
        if self.source is not None:
            base = self.source[1]["base"] if self.source[0] == "armature" else self.source  # replace, not stack
            object.__setattr__(arm, "source", ("armature", {"base": base, "values": tuple(values.tolist())}))
        return arm

    def with_payload(self, payload: float | Payload) -> PinocchioArm:
        """This arm carrying ``payload`` at its end-effector (tool) frame.

        ``payload`` is a :class:`~robustarm.models.Payload` (mass, centre of
        mass in the tool frame, rotational inertia about it in tool-frame axes)
        or a number: a point mass of that many kg at the tool frame's origin.
        The body, moved to the frame of the joint that carries the end-effector
        frame (``frame.placement.act``), joins that joint's body inertia -- as
        the compiled engine's SERIAL kind adds it
        (:func:`robustarm.simulation.compiled.serial.add_payload`), so both
        simulators see the same loaded arm.
        """
        payload = Payload.of(payload)
        if payload.mass == 0:
            return self
        pin = robots.pinocchio_module()
        model = self.model.copy()
        frame = model.frames[self._ee_id]
        joint = frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent
        if joint < 1:
            raise InputError(f"payload: the end effector {self.end_effector!r} is fixed to the base; nothing "
                             "carries it")
        body = pin.Inertia(payload.mass, payload.com_vector, payload.inertia_matrix)   # in the tool frame
        model.inertias[joint] = model.inertias[joint] + frame.placement.act(body)
        arm = PinocchioArm(model, self.end_effector, self.link_frame_names)
        if self.source is not None:
            object.__setattr__(arm, "source", ("payload", {"base": self.source, "mass": payload.mass,
                                                           "com": payload.com, "inertia": payload.inertia}))
        return arm

    def bodies(self) -> tuple[Body, ...]:
        """The arm's bodies a joint carries, by name (:class:`~robustarm.models.inertial.Body`): what the
        inertial sets of :mod:`robustarm.models.inertial` (``[uncertainty] body``, ``ellipsoid``) name.

        * A URDF arm's: every link a moving joint carries (its BODY frame's parent joint is not the base), in
          the model's frame order, named as the URDF names it; its frame is the link frame. A link fixed to
          another (a fixed joint, a locked joint) is merged by Pinocchio into the moving joint's body; its own
          inertia is the one Pinocchio keeps on the fixed joint's frame. A moving joint's own link is the joint's
          body less the fixed links merged into it.
        * A DH arm's: link ``i`` (``"1"`` .. ``"n"``, the 1-based index), its frame DH frame ``i``.

        Each body's ``parameters`` are its own standard parameters in its frame, about its origin.
        """
        return tuple(body for body, _ in self._body_catalogue)

    @functools.cached_property
    def _body_catalogue(self) -> list[tuple[Body, int | None]]:
        """:func:`_catalogue` of the model, computed once (the model is read-only)."""
        return _catalogue(self.model)

    def with_body_parameters(self, parameters) -> PinocchioArm:
        """This arm with the named bodies' inertial parameters replaced.

        ``parameters`` maps a body's name (:meth:`bodies`) to its new standard parameters (10 numbers,
        :data:`~robustarm.models.inertial.STANDARD`) in its own frame, about its origin; each must be physical
        (:func:`~robustarm.models.inertial.physical_failure`). The change, moved to the carrying joint's frame,
        joins that joint's body (a fixed link's own inertia, on its fixed joint's frame, is replaced too), so
        the compiled engine's lowering and every dynamics method see the new bodies.
        """
        pin = robots.pinocchio_module()
        if not isinstance(parameters, Mapping):
            raise InputTypeError(f"parameters: expected a mapping of body names to 10 standard parameters, got "
                                 f"{_validate.shown(parameters)}")
        catalogue = {body.name: (body, holder) for body, holder in self._body_catalogue}
        model = self.model.copy()
        given = {}
        for name, value in parameters.items():
            if name not in catalogue:
                raise InputError(f"parameters: expected names of the arm's bodies ({', '.join(catalogue)}), got "
                                 f"{name!r}")
            pi = _validate.finite_vector(f"parameters[{name!r}]", value, 10)
            failure = inertial.physical_failure(pi)
            if failure is not None:
                raise InputError(f"parameters[{name!r}]: expected a physical body, got one that is not ({failure})")
            body, holder = catalogue[name]
            joint = body.joint + 1
            change = body.to_joint @ (pi - np.array(body.parameters))
            model.inertias[joint] = pin.Inertia.FromDynamicParameters(
                np.asarray(model.inertias[joint].toDynamicParameters(), dtype=float) + change)
            if holder is not None:   # the fixed link's own inertia, in its fixed joint's frame
                frame = model.frames[holder]
                into = frame.placement.actInv(pin.SE3(*body.placement))
                frame.inertia = pin.Inertia.FromDynamicParameters(
                    inertial.transform_matrix(into.rotation, into.translation) @ pi)
            given[name] = tuple(pi.tolist())
        arm = PinocchioArm(model, self.end_effector, self.link_frame_names)
        if self.source is not None:
            object.__setattr__(arm, "source", ("bodies", {"base": self.source, "parameters": given}))
        return arm

    def copy(self) -> PinocchioArm:
        """An equal arm with its own model and data (e.g. one per thread)."""
        return PinocchioArm(self.model, self.end_effector, self.link_frame_names, source=self.source)

    def __reduce__(self):
        if self.source is not None:
            return (_rebuild, self.source)
        default = ("universe", *self.model.names[1:], self.end_effector)
        names = None if self.link_frame_names == default else self.link_frame_names
        return (PinocchioArm, (self.model, self.end_effector, names))

    # -- properties -------------------------------------------------------

    @property
    def n_joints(self) -> int:
        return self.model.nv

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.model.names[1:])

    @property
    def gravity_vector(self) -> np.ndarray:
        """World gravity acceleration, m/s^2, shape (3,)."""
        return np.array(self.model.gravity.linear, dtype=float)

    @property
    def joint_limits(self) -> np.ndarray:
        """(n, 2) position limits, rad or m; +/-inf where Pinocchio reports none (absolute limit >= 1e10)."""
        lower = np.array(self.model.lowerPositionLimit, dtype=float)
        upper = np.array(self.model.upperPositionLimit, dtype=float)
        lower[lower <= -UNBOUNDED] = -np.inf
        upper[upper >= UNBOUNDED] = np.inf
        return np.column_stack([lower, upper])

    # -- dynamics (ArmModel) ----------------------------------------------

    def _vector(self, name: str, value) -> np.ndarray:
        if (type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (self.n_joints,)
                and value.flags.c_contiguous and np.isfinite(value).all()):
            return value  # the simulator's hot path: already what Pinocchio reads (it does not write to it)
        return np.ascontiguousarray(_validate.state_vector(name, value, self.n_joints))

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)``, kg m^2 (CRBA, symmetrised)."""
        pin = robots.pinocchio_module()
        upper = np.triu(pin.crba(self.model, self._data, self._vector("q", q)))
        return upper + np.triu(upper, 1).T

    def coriolis(self, q, qdot) -> np.ndarray:
        """Christoffel Coriolis matrix ``C(q, qdot)``; ``C @ qdot`` is the Coriolis/centripetal torque, N m."""
        pin = robots.pinocchio_module()
        return np.array(pin.computeCoriolisMatrix(self.model, self._data, self._vector("q", q),
                                                  self._vector("qdot", qdot)))

    def gravity(self, q) -> np.ndarray:
        """Gravity torque ``g(q)``, N m (the torque that holds the arm still)."""
        pin = robots.pinocchio_module()
        return np.array(pin.computeGeneralizedGravity(self.model, self._data, self._vector("q", q)))

    def forward_dynamics(self, q, qdot, tau) -> np.ndarray:
        """Joint acceleration ``M^-1 (tau - C qdot - g)`` by ABA, rad/s^2 or m/s^2 (needs ``M`` > 0)."""
        pin = robots.pinocchio_module()
        return np.array(pin.aba(self.model, self._data, self._vector("q", q), self._vector("qdot", qdot),
                                self._vector("tau", tau)))

    def inverse_dynamics(self, q, qdot, qddot) -> np.ndarray:
        """Torque ``M qddot + C qdot + g`` by RNEA, N m."""
        pin = robots.pinocchio_module()
        return np.array(pin.rnea(self.model, self._data, self._vector("q", q), self._vector("qdot", qdot),
                                 self._vector("qddot", qddot)))

    def parameters(self) -> np.ndarray:
        """The 10 inertial parameters of each joint's body, concatenated, shape (10 n,) — and, when the
        model has rotor inertia, the n armatures after them, shape (11 n,).

        Per joint, Pinocchio's ``Inertia.toDynamicParameters`` order:
        ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` (kg,
        kg m, kg m^2) in the joint's frame, the inertia about the joint
        frame's origin (not the centre of mass). Bodies fixed to one joint
        (and locked joints) are lumped into that joint's entry.
        """
        bodies = [np.array(self.model.inertias[j].toDynamicParameters()) for j in range(1, self.model.njoints)]
        return np.concatenate(bodies + ([self._armature] if self._armature is not None else []))

    @property
    def _armature(self) -> np.ndarray | None:
        armature = np.asarray(self.model.armature, dtype=float)
        return armature.copy() if np.any(armature != 0) else None

    def regressor(self, q, qdot, v, a) -> np.ndarray:
        """Slotine-Li regressor ``Y``, shape (n, 10 n), with ``Y @ parameters() == M a + C(q, qdot) v + g``.

        ``C`` is :meth:`coriolis`'s Christoffel matrix. Pinocchio's
        ``computeJointTorqueRegressor(q, x, a)`` gives ``Y0`` with
        ``Y0 theta = M a + h(q, x) + g`` where ``h(q, x) = C(q, x) x`` is the
        quadratic Coriolis form. The Christoffel ``C`` makes
        ``B(x, y) = C(q, x) y`` symmetric bilinear, so by polarisation
        ``C(q, qdot) v = [h(qdot + v) - h(qdot - v)] / 4``: exact, no finite
        differences. ``qdot`` and ``v`` are first rescaled to equal norms
        (``B(s x, y / s) = B(x, y)``) to keep the difference well conditioned.
        """
        pin = robots.pinocchio_module()
        q = self._vector("q", q)
        qdot = self._vector("qdot", qdot)
        v = self._vector("v", v)
        a = self._vector("a", a)
        zero = np.zeros(self.n_joints)
        norm_x, norm_y = np.linalg.norm(qdot), np.linalg.norm(v)
        shape = (self.n_joints, -1)  # eigenpy returns a 1 x p matrix as a vector
        out = np.array(pin.computeJointTorqueRegressor(self.model, self._data, q, zero, a)).reshape(shape)
        if norm_x == 0.0 or norm_y == 0.0:
            return self._with_armature(out, a)
        scale = np.sqrt(norm_y / norm_x)
        x, y = scale * qdot, v / scale
        plus = np.array(pin.computeJointTorqueRegressor(self.model, self._data, q, x + y, zero)).reshape(shape)
        minus = np.array(pin.computeJointTorqueRegressor(self.model, self._data, q, x - y, zero)).reshape(shape)
        return self._with_armature(out + 0.25 * (plus - minus), a)

    def _with_armature(self, bodies: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The body columns, and ``diag(a)`` for the armatures when the model has them (Pinocchio's
        torque regressor leaves the rotor inertia out)."""
        return bodies if self._armature is None else np.hstack([bodies, np.diag(a)])

    def provenance(self) -> dict:
        """What the arm was built from, for results files: the kind, and the URDF's SHA-256 or the robot's name."""
        import hashlib

        if self.source is None:
            return {"kind": "model", "name": self.model.name}
        kind, options = self.source
        payload = None
        if kind == "payload":
            payload = _payload(options).as_dict()
            kind, options = options["base"]
        bodies = None
        if kind == "bodies":   # standard parameters (kg, kg m, kg m^2) per body, in its frame
            bodies = {name: list(pi) for name, pi in options["parameters"].items()}
            kind, options = options["base"]
        armature = None
        if kind == "armature":
            armature = list(options["values"])
            kind, options = options["base"]
        out = {"kind": kind, "end_effector": self.end_effector, "joints": list(self.joint_names)}
        if armature is not None:
            out["armature"] = armature
        if bodies is not None:
            out["bodies"] = bodies
        if payload is not None:   # payload (kg), payload_com (m), payload_inertia (kg m^2)
            out |= payload
        if kind == "urdf":  # the file's bytes as read (the text's when it came as text)
            digest = options.get("sha256") or hashlib.sha256(options["text"].encode()).hexdigest()
            out |= {"file": options["label"], "sha256": digest}
        elif kind == "robot":
            out["robot"] = options["name"]
        return out

    # -- kinematics (KinematicModel) ---------------------------------------

    def link_frames(self, q) -> np.ndarray:
        """World poses of ``link_frame_names``, shape (n + 2, 4, 4): base, one frame per joint, end effector."""
        pin = robots.pinocchio_module()
        pin.framesForwardKinematics(self.model, self._data, self._vector("q", q))
        return np.stack([np.array(self._data.oMf[i].homogeneous) for i in self._frame_ids])

    def forward_kinematics(self, q) -> np.ndarray:
        """The end effector's 4x4 world pose (only its frame is updated)."""
        pin = robots.pinocchio_module()
        pin.forwardKinematics(self.model, self._data, self._vector("q", q))
        return np.array(pin.updateFramePlacement(self.model, self._data, self._ee_id).homogeneous)

    def jacobian(self, q, frame: str = "world") -> np.ndarray:
        """End-effector geometric Jacobian, (6, n): rows ``[v; omega]`` in world axes (Pinocchio's
        LOCAL_WORLD_ALIGNED) or, ``frame="local"``, in the end effector's axes (LOCAL)."""
        pin = robots.pinocchio_module()
        axes = {"world": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
                "local": pin.ReferenceFrame.LOCAL}[jacobian_frame(frame)]
        return np.array(pin.computeFrameJacobian(self.model, self._data, self._vector("q", q), self._ee_id,
                                                 axes)).reshape(6, self.n_joints)


def _rebuild(kind: str, options: dict) -> PinocchioArm:
    """Unpickle an arm from its source (see :meth:`PinocchioArm.__reduce__`)."""
    if kind == "dh":
        return PinocchioArm.from_dh(options["chain"], options["gravity"], options["end_effector"])
    if kind == "urdf":
        return PinocchioArm._from_urdf_text(options["text"], options["label"], options["end_effector"],
                                            options["gravity"], options["locked_joints"], options.get("sha256"))
    if kind == "robot":
        return PinocchioArm.from_robot(options["name"], options["end_effector"], options["gravity"],
                                       options["locked_joints"])
    if kind == "armature":
        return _rebuild(*options["base"]).with_armature(options["values"])
    if kind == "payload":
        return _rebuild(*options["base"]).with_payload(_payload(options))
    if kind == "bodies":
        return _rebuild(*options["base"]).with_body_parameters(options["parameters"])
    raise InputError(f"source: expected 'dh', 'urdf', 'robot', 'armature', 'payload' or 'bodies', got {kind!r}")


def _standard(inertia) -> np.ndarray:
    """A ``pinocchio.Inertia``'s standard parameters (10,), about its frame's origin."""
    return np.asarray(inertia.toDynamicParameters(), dtype=float)


def _catalogue(model) -> list[tuple[Body, int | None]]:
    """The bodies of :meth:`PinocchioArm.bodies`, each with the frame holding its own inertia (a fixed link's
    fixed-joint frame), or None (a moving joint's own link, or a DH link: the joint's body less its fixed links)."""
    pin = robots.pinocchio_module()
    frames = model.frames

    def placement(se3) -> tuple[tuple, tuple]:
        return tuple(map(tuple, np.asarray(se3.rotation, dtype=float))), tuple(np.asarray(se3.translation, dtype=float))

    def body(name, joint, se3, in_joint_frame) -> Body:
        R, p = placement(se3)
        own = Body(name, joint - 1, R, p, (0.0,) * 10)
        return Body(name, joint - 1, R, p, tuple((own.from_joint @ in_joint_frame).tolist()))

    links = [k for k, f in enumerate(frames) if f.type == pin.FrameType.BODY and f.parentJoint >= 1]
    out = []
    if not links:   # a DH arm: link i is joint i's body, in DH frame i
        for i in range(1, model.njoints):
            name = f"dh_frame_{i}"
            if model.existFrame(name) and frames[model.getFrameId(name)].parentJoint == i:
                out.append((body(str(i), i, frames[model.getFrameId(name)].placement, _standard(model.inertias[i])),
                            None))
        return out if len(out) == model.njoints - 1 else []
    fixed_on = {}   # joint -> the inertia (in its frame) of the fixed links merged into its body
    for f in frames:
        if f.type == pin.FrameType.FIXED_JOINT and f.parentJoint >= 1:
            moved = inertial.transform_matrix(*map(np.array, placement(f.placement))) @ _standard(f.inertia)
            fixed_on[f.parentJoint] = fixed_on.get(f.parentJoint, 0.0) + moved
    for k in links:
        f = frames[k]
        parent = frames[f.parentFrame]
        joint = f.parentJoint
        if parent.type == pin.FrameType.FIXED_JOINT and parent.parentJoint == joint:
            own = inertial.transform_matrix(*map(np.array, placement(parent.placement))) @ _standard(parent.inertia)
            out.append((body(f.name, joint, f.placement, own), f.parentFrame))
        elif parent.type == pin.FrameType.JOINT:
            out.append((body(f.name, joint, f.placement, _standard(model.inertias[joint]) - fixed_on.get(joint, 0.0)),
                        None))
    return out


def _payload(options: dict) -> Payload:
    """The payload of a ``("payload", options)`` source (a point mass when it predates com and inertia)."""
    return Payload(options["mass"], options.get("com", (0.0, 0.0, 0.0)), options.get("inertia", (0.0, 0.0, 0.0)))


def _default_end_effector(pin, model) -> str:
    known = robots.KNOWN_END_EFFECTORS.get(model.name)
    if known is not None and model.existFrame(known):
        return known
    body = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
    return body[-1] if body else model.frames[len(model.frames) - 1].name


def _frame_id(name: str, model, frame: object) -> int:
    if not isinstance(frame, str) or not model.existFrame(frame):
        names = [f.name for f in model.frames]
        shown = names if len(names) <= 40 else names[:20] + ["..."] + names[-20:]
        raise InputError(f"{name}: expected the name of a frame of the model (one of {shown}), got {frame!r}")
    return model.getFrameId(frame)

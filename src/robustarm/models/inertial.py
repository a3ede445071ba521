"""Sets of an arm's inertial parameters: per-body boxes and an ellipsoid (issue 25 §1).

``M(q)``, ``C(q, qdot)`` and ``N(q)`` are linear in each body's *standard parameters* (Pinocchio's
``Inertia.toDynamicParameters`` order, :data:`STANDARD`)::

    pi = (m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz),   h = m c,

``I`` the rotational inertia about the origin of the frame the vector is expressed in (not the centre of mass).
Two kinds of set are described here, both over *bodies* named as :attr:`Body.name` says:

* :class:`BodyBox` -- a body's mass (kg), centre of mass (m, in the body's own frame) and a relative scaling of
  its rotational inertia about the centre of mass, each in a range (omitted: the nominal value);
* :class:`InertialEllipsoid` -- the standard parameters of k bodies (each about its own frame's origin, in its
  axes) in ``(pi - mean)^T covariance^-1 (pi - mean) <= chi2.ppf(confidence, 10 k)``, what identification gives.

A body is *physical* when ``m > 0`` and its inertia about the centre of mass is positive semidefinite with
principal moments satisfying the triangle inequalities -- equivalently, its pseudo-inertia
``J(pi) = [[tr(I)/2 E - I, h], [h^T, m]]`` is positive semidefinite with ``m > 0`` (Wensing, Kim and Slotine,
2017): :func:`physical_failure`. ``J`` is linear in ``pi``, which is what makes the ellipsoid's test sound
(:meth:`InertialSet.__init__`).

:class:`InertialSet` resolves both kinds against an arm's bodies (:meth:`~robustarm.models.PinocchioArm.bodies`):
the coordinates of the set (the parameter box of :class:`~robustarm.analysis.uncertainty.UncertainArm`), the
members they map to (:meth:`InertialSet.body_parameters`) and the joints' bodies those members make, in the
frames the compiled engine's SERIAL arrays use (:meth:`InertialSet.joint_parameters`: mass, first moment and
inertia about the joint frame's origin, each joint's fixed links merged into it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import _validate
from ..errors import InputError, InputTypeError
from ..limits import MASS_KG
from .payload import INERTIA_RTOL

__all__ = ["BOX_COORDINATES", "DEFAULT_CONFIDENCE", "STANDARD", "Body", "BodyBox", "InertialEllipsoid",
           "InertialSet", "body_boxes", "com_form", "inertial_ellipsoid", "physical_failure", "pseudo_inertia",
           "six_entries", "standard_parameters", "symmetric", "transform_matrix"]

STANDARD = ("m", "h_x", "h_y", "h_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
"""A body's standard parameters, in Pinocchio's ``toDynamicParameters`` order (kg, kg m, kg m^2)."""

BOX_COORDINATES = ("mass", "com_x", "com_y", "com_z", "inertia")
"""A :class:`BodyBox`'s coordinates in a parameter vector: kg, m (three), and the inertia's relative scale."""

DEFAULT_CONFIDENCE = 0.99
"""An ellipsoid's default confidence level."""

COM_M = 1e3
"""m: the largest centre-of-mass coordinate of a box (a physical range: no arm's link is a kilometre long)."""

SHRINK = 1e-6
"""Relative step back from the boundary of physical parameters when a member of an ellipsoid that may hold
non-physical ones is moved onto it (:meth:`InertialSet.body_parameters`): the member stays strictly physical
(mass > 0, so Pinocchio's inertia, which divides by it, exists); far below any identification's accuracy."""

_SYMMETRIC = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))
"""The entries of a symmetric 3x3 matrix in :data:`STANDARD`'s order (xx, xy, yy, xz, yz, zz)."""


def symmetric(six) -> np.ndarray:
    """The symmetric 3x3 matrix (..., 3, 3) of six entries (..., 6) ``xx, xy, yy, xz, yz, zz``."""
    six = np.asarray(six, dtype=float)
    out = np.empty(six.shape[:-1] + (3, 3))
    for k, (i, j) in enumerate(_SYMMETRIC):
        out[..., i, j] = out[..., j, i] = six[..., k]
    return out


def six_entries(matrix) -> np.ndarray:
    """The six entries (..., 6) ``xx, xy, yy, xz, yz, zz`` of symmetric 3x3 matrices (..., 3, 3): :func:`symmetric`'s
    inverse."""
    matrix = np.asarray(matrix, dtype=float)
    return np.stack([matrix[..., i, j] for i, j in _SYMMETRIC], -1)


def _parallel(c: np.ndarray) -> np.ndarray:
    """``|c|^2 E - c c^T`` (..., 3, 3): a unit point mass's inertia about a point ``c`` away."""
    c = np.asarray(c, dtype=float)
    return (c * c).sum(-1)[..., None, None] * np.eye(3) - c[..., :, None] * c[..., None, :]


def standard_parameters(mass, com, inertia) -> np.ndarray:
    """The standard parameters (10,) of a body of ``mass`` kg, centre of mass ``com`` (m) and rotational
    ``inertia`` (3x3, kg m^2) about its centre of mass, all in one frame: about that frame's origin."""
    m, c = float(mass), np.asarray(com, dtype=float)
    return np.concatenate([[m], m * c, six_entries(np.asarray(inertia, dtype=float) + m * _parallel(c))])


def com_form(pi) -> tuple[float, np.ndarray, np.ndarray]:
    """``(m, c, I_c)`` of standard parameters: the mass, the centre of mass and the inertia about it (a massless
    body's centre of mass is taken at the origin: ``c = 0``, ``I_c = I``)."""
    pi = np.asarray(pi, dtype=float)
    m = float(pi[0])
    c = pi[1:4] / m if m != 0 else np.zeros(3)
    return m, c, symmetric(pi[4:]) - m * _parallel(c)


def pseudo_inertia(pi) -> np.ndarray:
    """The pseudo-inertia ``J = [[tr(I)/2 E - I, h], [h^T, m]]`` (..., 4, 4) of standard parameters (..., 10):
    linear in them, positive semidefinite with ``m > 0`` exactly for a physical body."""
    pi = np.asarray(pi, dtype=float)
    inertia = symmetric(pi[..., 4:])
    out = np.zeros(pi.shape[:-1] + (4, 4))
    out[..., :3, :3] = 0.5 * np.trace(inertia, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - inertia
    out[..., :3, 3] = out[..., 3, :3] = pi[..., 1:4]
    out[..., 3, 3] = pi[..., 0]
    return out


def physical_failure(pi) -> str | None:
    """What makes standard parameters non-physical (None: physical), in words.

    The mass must be > 0; the inertia about the centre of mass positive semidefinite, its principal moments
    each at most the sum of the other two, up to :data:`~robustarm.models.payload.INERTIA_RTOL` of the largest
    moment (round-off in numbers typed or computed elsewhere, as for a payload's inertia); a massless body with
    any first moment or inertia is no body.
    """
    pi = np.asarray(pi, dtype=float)
    if not pi[0] > 0:
        return f"mass {pi[0]:.6g} kg is not > 0"
    _, _, inertia = com_form(pi)
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    slack = INERTIA_RTOL * max(float(np.max(np.abs(moments))), np.finfo(float).tiny)
    shown = "[" + ", ".join(f"{v:.6g}" for v in moments) + "]"
    if moments[0] < -slack:
        return f"the inertia about the centre of mass is not positive semidefinite (principal moments {shown} kg m^2)"
    if moments[2] > moments[0] + moments[1] + slack:
        return (f"the principal moments about the centre of mass {shown} kg m^2 violate the triangle inequality "
                "(each at most the sum of the other two)")
    return None


def transform_matrix(rotation, translation) -> np.ndarray:
    """``A`` (10, 10) with ``A @ pi_B`` the standard parameters, in frame A, of a body whose parameters in frame B
    are ``pi_B``, B placed at ``(rotation, translation)`` in A: linear in ``pi_B`` (non-physical ones too).

    ``h_A = m p + R h``; ``I_A = R I R^T + m (|p|^2 E - p p^T) + 2 (p . R h) E - p (R h)^T - (R h) p^T``.
    """
    R, p = np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float)
    unit = np.eye(10)                                        # the map applied to each unit parameter at once
    m, h, inertia = unit[:, 0], unit[:, 1:4] @ R.T, symmetric(unit[:, 4:])
    moved = (R @ inertia @ R.T + m[:, None, None] * _parallel(p) + 2.0 * (h @ p)[:, None, None] * np.eye(3)
             - p[:, None] * h[:, None, :] - h[:, :, None] * p)
    return np.concatenate([m[:, None], m[:, None] * p + h, six_entries(moved)], 1).T


def _inverse(rotation, translation) -> tuple[np.ndarray, np.ndarray]:
    R = np.asarray(rotation, dtype=float)
    return R.T, -R.T @ np.asarray(translation, dtype=float)


@dataclass(frozen=True)
class Body:
    """One body of an arm, as :class:`InertialSet` sees it.

    Attributes
    ----------
    name : str
        What a set calls it: a URDF link's name; for a DH or planar arm, the 1-based link index as a string.
    joint : int
        The 0-based index of the moving joint that carries it (its body in the compiled engine's SERIAL arrays).
    rotation, translation : tuple
        The body's own frame in that joint's frame (3x3 and 3 entries, m): a DH link's frame ``i``, a URDF link's
        frame (which Pinocchio merges into its parent joint's body when the link is fixed to it).
    parameters : tuple of float
        Its own nominal standard parameters (10) in its own frame, about its origin.
    """

    name: str
    joint: int
    rotation: tuple[tuple[float, ...], ...]
    translation: tuple[float, ...]
    parameters: tuple[float, ...]

    @property
    def placement(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.rotation, dtype=float), np.array(self.translation, dtype=float)

    @property
    def to_joint(self) -> np.ndarray:
        """``A`` (10, 10): the body's standard parameters in its own frame -> in its joint's frame."""
        return transform_matrix(*self.placement)

    @property
    def from_joint(self) -> np.ndarray:
        """``A^-1`` (10, 10): standard parameters in the joint's frame -> in the body's own frame."""
        return transform_matrix(*_inverse(*self.placement))


# --- the sets -----------------------------------------------------------------------------------------------------


def _interval(name: str, value, above: float | None = None, high: float | None = None,
              unit: str = "") -> tuple[float, float]:
    """``[lo, hi]`` of two finite numbers, ``lo <= hi``, ``lo > above`` and ``|.| <= high`` when given."""
    pair = isinstance(value, (list, tuple, np.ndarray)) and len(value) == 2
    lo, hi = _validate.finite_vector(name, value).tolist() if pair else (None, None)
    problem = ("a range [lo, hi] of two numbers" if not pair else "lo <= hi" if lo > hi
               else f"numbers > {above:g}" if above is not None and lo <= above else None)
    if problem is not None:
        raise InputError(f"{name}: expected {problem}, got {_validate.shown(value if not pair else [lo, hi])}")
    for v in (lo, hi) if high is not None else ():
        _validate.within(name, abs(v), 0.0, high, unit)
    return lo, hi


def _body_name(name: str, value) -> str:
    """A body's name: a non-empty string, or a 1-based link index (an integer >= 1, kept as its string)."""
    if isinstance(value, bool) or not isinstance(value, (str, int, np.integer)):
        raise InputTypeError(f"{name}: expected a body's name (a URDF link's name, or a DH or planar arm's 1-based "
                             f"link index), got {_validate.shown(value)} ({type(value).__name__})")
    if isinstance(value, str):
        if not value.strip():
            raise InputError(f"{name}: expected a non-empty body name, got {value!r}")
        return value
    if value < 1:
        raise InputError(f"{name}: expected a 1-based link index (>= 1), got {int(value)}")
    return str(int(value))


@dataclass(frozen=True)
class BodyBox:
    """A box of one body's inertial parameters (the other bodies keep theirs).

    Parameters
    ----------
    name : str or int
        The body (:attr:`Body.name`): a URDF link's name, or a DH or planar arm's 1-based link index (an
        integer, or the same as a string; stored as the string).
    mass : (float, float) or None
        kg, > 0. None: the nominal mass.
    com : three (float, float) or None
        m: the centre of mass's x, y, z in the body's own frame (a DH link's frame, a URDF link's frame).
        None: the nominal centre of mass.
    inertia : (float, float) or None
        > 0: the rotational inertia about the centre of mass is the nominal's times this (a scaling keeps a
        physical inertia physical). None: 1.
    """

    name: str
    mass: tuple[float, float] | None = None
    com: tuple[tuple[float, float], ...] | None = None
    inertia: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _body_name("name", self.name))
        if self.mass is not None:
            object.__setattr__(self, "mass", _interval("mass", self.mass, above=0.0, high=MASS_KG[1], unit="kg"))
        if self.com is not None:
            com = self.com
            if isinstance(com, (str, bytes)) or not isinstance(com, (list, tuple, np.ndarray)) or len(com) != 3:
                raise InputError(f"com: expected three ranges [[lo, hi], [lo, hi], [lo, hi]] (x, y, z in the body's "
                                 f"frame, m), got {_validate.shown(com)}")
            object.__setattr__(self, "com", tuple(_interval(f"com[{i}]", r, high=COM_M, unit="m")
                                                  for i, r in enumerate(com)))
        if self.inertia is not None:
            object.__setattr__(self, "inertia", _interval("inertia", self.inertia, above=0.0))

    @property
    def keys(self) -> tuple[str, ...]:
        """The ranges given (``mass``, ``com``, ``inertia``)."""
        return tuple(k for k in ("mass", "com", "inertia") if getattr(self, k) is not None)

    def ranges(self, nominal) -> list[tuple[float, float]]:
        """Its five coordinates' ranges (:data:`BOX_COORDINATES`) around a body's ``nominal`` standard
        parameters: an omitted key is its nominal value, ``lo == hi``."""
        m, c, _ = com_form(nominal)
        mass = self.mass or (m, m)
        com = self.com or tuple((float(v), float(v)) for v in c)
        return [mass, *com, self.inertia or (1.0, 1.0)]

    def as_dict(self) -> dict:
        return {"name": self.name, "mass": None if self.mass is None else list(self.mass),
                "com": None if self.com is None else [list(r) for r in self.com],
                "inertia": None if self.inertia is None else list(self.inertia)}


@dataclass(frozen=True)
class InertialEllipsoid:
    """An ellipsoid of k bodies' standard parameters: ``(pi - mean)^T covariance^-1 (pi - mean) <= r^2``,
    ``r^2 = chi2.ppf(confidence, 10 k)``.

    Parameters
    ----------
    bodies : sequence of str or int
        The k bodies (:attr:`Body.name`), distinct.
    mean : sequence of float
        10 k: each body's standard parameters (:data:`STANDARD`) in its own frame, about its origin, in the
        order of ``bodies``.
    covariance : (10 k, 10 k) array
        Symmetric (to :data:`~robustarm.models.payload.INERTIA_RTOL` of its largest entry: round-off) and
        positive definite.
    confidence : float
        In (0, 1), default :data:`DEFAULT_CONFIDENCE`.

    Stored as tuples (hashable, compared by value); :attr:`mean_vector`, :attr:`covariance_matrix` are arrays.
    """

    bodies: tuple[str, ...]
    mean: tuple[float, ...]
    covariance: tuple[tuple[float, ...], ...]
    confidence: float = DEFAULT_CONFIDENCE
    _factor: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        bodies = self.bodies
        if isinstance(bodies, (str, bytes)) or not isinstance(bodies, (Sequence, np.ndarray)) or not len(bodies):
            raise InputError(f"bodies: expected a non-empty list of body names, got {_validate.shown(bodies)}")
        names = tuple(_body_name(f"bodies[{i}]", b) for i, b in enumerate(bodies))
        twice = sorted({b for b in names if names.count(b) > 1})
        if twice:
            raise InputError(f"bodies: expected distinct bodies, got {twice[0]!r} twice")
        p = 10 * len(names)
        mean = _validate.finite_vector("mean", self.mean, p)
        cov = _validate.float_array("covariance", self.covariance)
        if cov.shape != (p, p):
            raise InputError(f"covariance: expected a {p} x {p} matrix (10 parameters per body), got shape "
                             f"{cov.shape}")
        if not np.isfinite(cov).all():
            raise InputError("covariance: expected finite entries")
        if np.max(np.abs(cov - cov.T)) > INERTIA_RTOL * np.max(np.abs(cov)):
            raise InputError("covariance: expected a symmetric matrix")
        cov = 0.5 * (cov + cov.T)
        try:
            factor = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            raise InputError(f"covariance: expected a positive definite matrix, got one with smallest eigenvalue "
                             f"{np.linalg.eigvalsh(cov)[0]:.6g}") from None
        confidence = _validate.number_in("confidence", self.confidence, 0.0, 1.0)
        object.__setattr__(self, "bodies", names)
        object.__setattr__(self, "mean", tuple(mean.tolist()))
        object.__setattr__(self, "covariance", tuple(tuple(row) for row in cov.tolist()))
        object.__setattr__(self, "confidence", confidence)
        object.__setattr__(self, "_factor", factor)

    @property
    def dimension(self) -> int:
        """``10 k``: its whitened coordinates."""
        return len(self.mean)

    @property
    def mean_vector(self) -> np.ndarray:
        return np.array(self.mean)

    @property
    def covariance_matrix(self) -> np.ndarray:
        return np.array(self.covariance)

    @property
    def factor(self) -> np.ndarray:
        """``L`` (lower triangular, ``L L^T = covariance``): the members are ``mean + L u``, ``|u| <= r``."""
        return self._factor.copy()

    @property
    def radius(self) -> float:
        """``r = sqrt(chi2.ppf(confidence, 10 k))``: the whitened coordinates' ball."""
        from scipy.stats import chi2   # here: only an ellipsoid needs SciPy's statistics

        return float(np.sqrt(chi2.ppf(self.confidence, self.dimension)))

    def contains(self, pi) -> bool:
        """True when the standard parameters ``pi`` (10 k) are in the ellipsoid."""
        d = np.linalg.solve(self._factor, _validate.finite_vector("pi", pi, self.dimension) - self.mean_vector)
        return bool(d @ d <= self.radius**2)

    def as_dict(self) -> dict:
        return {"bodies": list(self.bodies), "mean": list(self.mean), "covariance": [list(r) for r in self.covariance],
                "confidence": self.confidence, "radius": self.radius}


def _prefixed(prefix: str, build, *args, **kwargs):
    """``build(...)``, its error naming ``prefix`` + its own key (``body[2].`` + ``mass: ...``)."""
    try:
        return build(*args, **kwargs)
    except InputError as exc:
        raise type(exc)(f"{prefix}{exc}") from None


def body_boxes(bodies) -> tuple[BodyBox, ...]:
    """``bodies`` (a sequence of :class:`BodyBox` or mappings of its fields) as BodyBoxes, an error naming
    ``body[i].key``."""
    if isinstance(bodies, (str, bytes, Mapping)) or not isinstance(bodies, (Sequence, np.ndarray)):
        raise InputTypeError(f"bodies: expected a list of body boxes, got {_validate.shown(bodies)}")
    out = []
    for i, box in enumerate(bodies):
        if isinstance(box, Mapping):
            unknown = sorted(set(box) - {"name", "mass", "com", "inertia"})
            if unknown or "name" not in box:
                what = f"unknown key {unknown[0]!r}" if unknown else "no name"
                raise InputError(f"body[{i}]: {what}; expected name and any of mass, com, inertia")
            box = _prefixed(f"body[{i}].", BodyBox, **box)
        elif not isinstance(box, BodyBox):
            raise InputTypeError(f"body[{i}]: expected a BodyBox, got {_validate.shown(box)}")
        out.append(box)
    return tuple(out)


def inertial_ellipsoid(value) -> InertialEllipsoid | None:
    """``value`` (an :class:`InertialEllipsoid`, a mapping of its fields, or None) as one, an error naming
    ``ellipsoid.key``."""
    if value is None or isinstance(value, InertialEllipsoid):
        return value
    if not isinstance(value, Mapping):
        raise InputTypeError(f"ellipsoid: expected an InertialEllipsoid, got {_validate.shown(value)}")
    missing = sorted({"bodies", "mean", "covariance"} - set(value))
    if missing:
        raise InputError(f"ellipsoid.{missing[0]}: missing (an ellipsoid needs bodies, mean and covariance)")
    return _prefixed("ellipsoid.", InertialEllipsoid, **value)


# --- a set resolved against an arm's bodies ---------------------------------------------------------------------


class InertialSet:
    """Body boxes and an ellipsoid resolved against an arm's bodies: coordinates, members, joint bodies.

    The coordinates (:attr:`names`, :attr:`lower`, :attr:`upper`) are, per box, its five
    :data:`BOX_COORDINATES` (``"{name}.mass"``, ``"{name}.com_x"`` ... ``"{name}.inertia"``; an omitted key
    ``lo == hi`` at the nominal value), then the ellipsoid's whitened coordinates ``"ellipsoid.u{k}"``, each in
    ``[-r, r]``. A point of that box maps to a member of the set (:meth:`body_parameters`): a box body's
    ``standard_parameters(mass, com, inertia * I_c0)``; the ellipsoid's ``mean + L u'`` with ``u' = u`` inside
    the ball ``|u| <= r`` and ``u r / |u|`` outside it, so every point of the box is a member; when the
    ellipsoid may hold non-physical parameters (:attr:`note`), ``u'`` is moved further towards the mean, onto
    the physical members (then every point is a physical member: a worst-case search sees only those).

    The joints' bodies of a member (:meth:`joint_parameters`, shape (J, 10)) are those of :attr:`joints`, the
    0-based joints carrying a listed body, in the frames of the compiled engine's SERIAL arrays: each joint's
    standard parameters in its frame, about its origin, its fixed links merged (every unlisted body nominal).

    Parameters
    ----------
    arm
        An arm with :meth:`~robustarm.models.PinocchioArm.bodies` (a DH or URDF arm).
    bodies : tuple of BodyBox
    ellipsoid : InertialEllipsoid or None

    Raises
    ------
    InputError
        Naming ``body[i].name`` or ``ellipsoid.bodies`` (the arm's bodies listed) for a body the arm has not, or
        listed twice; ``body[i]`` (its name) for a non-physical nominal body; ``ellipsoid.mean`` for a
        non-physical mean (a body's, named).
    """

    def __init__(self, arm, bodies: tuple[BodyBox, ...], ellipsoid: InertialEllipsoid | None):
        catalogue = {b.name: b for b in arm.bodies()}
        valid = list(catalogue)
        self.boxes = tuple(bodies)
        self.ellipsoid = ellipsoid
        listed: dict[str, str] = {}

        def find(name: str, where: str) -> Body:
            if name not in catalogue:
                raise InputError(f"{where}: expected one of the arm's bodies {', '.join(valid)} (a URDF link a "
                                 f"joint carries, or a DH arm's 1-based link index), got {name!r}")
            if name in listed:
                raise InputError(f"{where}: body {name!r} is listed twice (also as {listed[name]})")
            listed[name] = where
            return catalogue[name]

        self.box_bodies = tuple(find(box.name, f"body[{i}].name") for i, box in enumerate(self.boxes))
        self.ellipsoid_bodies = () if ellipsoid is None else tuple(
            find(name, f"ellipsoid.bodies[{i}]") for i, name in enumerate(ellipsoid.bodies))
        for i, (box, body) in enumerate(zip(self.boxes, self.box_bodies)):
            # every member is the nominal inertia about the centre of mass scaled by s > 0, at a mass > 0 and
            # any centre of mass: physical exactly when the nominal's inertia is and the masses are > 0
            m, c, inertia = com_form(body.parameters)
            if box.mass is None and not m > 0:
                raise InputError(f"body[{i}] ({body.name}): its nominal mass {m:.6g} kg is not physical (> 0): "
                                 "give mass = [lo, hi]")
            failure = physical_failure(standard_parameters(box.mass[0] if box.mass else m, c, inertia))
            if failure is not None:
                raise InputError(f"body[{i}] ({body.name}): its nominal body is not physical: {failure}")
        ranges = [r for box, body in zip(self.boxes, self.box_bodies) for r in box.ranges(body.parameters)]
        self.names = tuple(f"{box.name}.{c}" for box in self.boxes for c in BOX_COORDINATES)
        self.radius = 0.0 if ellipsoid is None else ellipsoid.radius
        if ellipsoid is not None:
            ranges += [(-self.radius, self.radius)] * ellipsoid.dimension
            self.names += tuple(f"ellipsoid.u{k}" for k in range(ellipsoid.dimension))
        self.lower = np.array([r[0] for r in ranges])
        self.upper = np.array([r[1] for r in ranges])
        self.joints = tuple(sorted({b.joint for b in self.box_bodies + self.ellipsoid_bodies}))
        row = {j: k for k, j in enumerate(self.joints)}
        # each joint's body from the arm: its own, and without the listed bodies (the part no set varies)
        own = arm.parameters()
        self.nominal = np.array([own[10 * j:10 * j + 10] for j in self.joints]).reshape(-1, 10)
        self.rest = self.nominal.copy()
        for body in self.box_bodies + self.ellipsoid_bodies:
            self.rest[row[body.joint]] -= body.to_joint @ np.array(body.parameters)
        self._rows = tuple(row[b.joint] for b in self.box_bodies + self.ellipsoid_bodies)
        self._to_joint = tuple(b.to_joint for b in self.box_bodies + self.ellipsoid_bodies)
        self.note = None
        self._whitened = None
        if ellipsoid is not None:
            self._check_ellipsoid()

    # -- the ellipsoid's physical members --------------------------------------------------------------------

    def _check_ellipsoid(self) -> None:
        """Refuse a non-physical mean; test soundly whether every member is physical, else set :attr:`note`.

        Per body b, ``J_b(mean_b + L_b u) = J0 + sum_k u_k J_b(L_b e_k)``. With ``W_k = J0^-1/2 J_b(L_b e_k)
        J0^-1/2``, ``||J0^-1/2 J_b(L_b u) J0^-1/2||_2 <= ||sum_k u_k W_k||_F <= r sigma_max([vec W_k])``, so
        ``r sigma_max < 1`` proves ``J_b > 0`` over the whole ball (a sufficient test). When it fails, a witness
        is tried: ``u = -r g / |g|``, ``g_k = x^T J_b(L_b e_k) x`` with ``x`` the eigenvector of ``J0``'s smallest
        eigenvalue: ``lambda_min <= x^T J_b x = lambda_min(J0) - r |g|``.
        """
        ellipsoid = self.ellipsoid
        mean, L, r = ellipsoid.mean_vector, ellipsoid.factor, self.radius
        doubtful, witness = [], []
        self._whitened = []
        for b, body in enumerate(self.ellipsoid_bodies):
            rows = slice(10 * b, 10 * b + 10)
            failure = physical_failure(mean[rows])
            J0 = pseudo_inertia(mean[rows])
            lowest, vectors = np.linalg.eigh(J0)
            if failure is None and not lowest[0] > INERTIA_RTOL * lowest[-1]:
                failure = ("its pseudo-inertia is singular (a body on a plane, a line or a point: an ellipsoid "
                           "around it holds non-physical members in every direction off it)")
            if failure is not None:
                raise InputError(f"ellipsoid.mean: body {body.name!r} (bodies[{b}]) is not physical at the mean: "
                                 f"{failure}")
            directions = pseudo_inertia(L[rows].T)                  # (p, 4, 4): J_b(L_b e_k)
            half = vectors @ np.diag(lowest ** -0.5) @ vectors.T    # J0^-1/2
            W = (half @ directions @ half).reshape(len(directions), 16)
            self._whitened.append((J0, directions))
            if r * np.linalg.norm(W, 2) < 1.0:
                continue
            doubtful.append(body.name)
            x = vectors[:, 0]
            g = np.einsum("i,kij,j->k", x, directions, x)
            if lowest[0] - r * np.linalg.norm(g) < 0.0:
                witness.append(body.name)
        if doubtful:
            self.note = ((f"the ellipsoid contains non-physical parameters (body {witness[0]!r}: a member on its "
                          "boundary has a pseudo-inertia that is not positive semidefinite)" if witness else
                          f"the ellipsoid may contain non-physical parameters (the sufficient test fails for body "
                          f"{doubtful[0]!r})")
                         + "; the bounds cover all of it, the worst-case search only physical members")

    @property
    def physical(self) -> bool:
        """True when every member of the set is physical (the ellipsoid passed the sufficient test, or none)."""
        return self.note is None

    def _coordinates(self, u: np.ndarray) -> np.ndarray:
        """``u'``: ``u`` on the ball ``|u| <= r`` (scaled onto its sphere outside it) and, when the ellipsoid
        may hold non-physical members, towards the mean onto the physical ones (times ``1 -`` :data:`SHRINK`)."""
        norm = float(np.linalg.norm(u))
        scale = 1.0 if norm <= self.radius else self.radius / norm
        if not self.physical:
            for J0, directions in self._whitened:
                D = np.tensordot(u, directions, 1)   # J_b(L_b u)
                # J0 + t D >= 0 for t <= 1 / lambda_max(J0^-1/2 (-D) J0^-1/2)
                from scipy.linalg import eigh   # here: only an ellipsoid that may hold non-physical members

                top = float(eigh(-D, J0, eigvals_only=True)[-1])
                if top > 0:
                    scale = min(scale, (1.0 - SHRINK) / top)
        return scale * u

    # -- members ---------------------------------------------------------------------------------------------

    def body_parameters(self, p) -> dict[str, np.ndarray]:
        """The member at coordinates ``p`` (the order of :attr:`names`): each listed body's standard parameters
        (10) in its own frame, about its origin, by name."""
        p = _validate.finite_vector("parameters", p, len(self.names))
        out = {}
        for i, (box, body) in enumerate(zip(self.boxes, self.box_bodies)):
            mass, cx, cy, cz, scale = p[5 * i:5 * i + 5]
            out[body.name] = standard_parameters(mass, (cx, cy, cz), scale * com_form(body.parameters)[2])
        if self.ellipsoid is not None:
            u = self._coordinates(p[5 * len(self.boxes):])
            pi = self.ellipsoid.mean_vector + self.ellipsoid.factor @ u
            for b, body in enumerate(self.ellipsoid_bodies):
                out[body.name] = pi[10 * b:10 * b + 10]
        return out

    def joint_parameters(self, p) -> np.ndarray:
        """The joints' bodies (J, 10) at coordinates ``p``: :attr:`joints`' standard parameters in their frames,
        about their origins (the compiled engine's SERIAL mass, first moment and inertia)."""
        members = self.body_parameters(p)
        out = self.rest.copy()
        for row, A, body in zip(self._rows, self._to_joint, self.box_bodies + self.ellipsoid_bodies):
            out[row] += A @ members[body.name]
        return out

    def ellipsoid_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """``(E0, T)``: the ellipsoid's bodies add ``E0 + T u'`` to the joints' (E0 of shape (J, 10), their
        means moved to their joints' frames; T of shape (J * 10, 10 k)); zero without an ellipsoid."""
        J = len(self.joints)
        E0, T = np.zeros((J, 10)), np.zeros((J * 10, 0 if self.ellipsoid is None else self.ellipsoid.dimension))
        if self.ellipsoid is not None:
            mean, L = self.ellipsoid.mean_vector, self.ellipsoid.factor
            first = len(self.box_bodies)
            for b in range(len(self.ellipsoid_bodies)):
                row, A = self._rows[first + b], self._to_joint[first + b]
                E0[row] += A @ mean[10 * b:10 * b + 10]
                T[10 * row:10 * row + 10] += A @ L[10 * b:10 * b + 10]
        return E0, T

    def affine(self) -> tuple[np.ndarray, np.ndarray]:
        """``(pi0, T)``: the joints' bodies, flattened (J * 10,), are ``pi0 + T u'`` in the ellipsoid's
        (projected) coordinates ``u'`` (T of shape (J * 10, 10 k)), plus each box body's own change
        ``A_b (pi_b - pi_b0)``; ``pi0`` has every box body nominal and ``u' = 0`` (the ellipsoid at its mean)."""
        E0, T = self.ellipsoid_terms()
        pi0 = self.rest + E0
        for row, A, body in zip(self._rows, self._to_joint, self.box_bodies):
            pi0[row] += A @ np.array(body.parameters)
        return pi0.reshape(-1), T

    def box_geometry(self) -> tuple[tuple[int, int, np.ndarray, np.ndarray, np.ndarray], ...]:
        """Per box body: ``(first coordinate, row of joints, R, p, R I_c0 R^T)``, its frame ``(R, p)`` in its
        joint's and its nominal inertia about the centre of mass in the joint's axes (what an enclosure of
        ``standard_parameters(m, p + R c, s R I_c0 R^T)`` over a box needs)."""
        out = []
        for i, body in enumerate(self.box_bodies):
            R, t = body.placement
            inertia = com_form(body.parameters)[2]
            out.append((5 * i, self._rows[i], R, t, R @ inertia @ R.T))
        return tuple(out)

    def as_dict(self) -> dict:
        return {"bodies": [box.as_dict() for box in self.boxes],
                "ellipsoid": None if self.ellipsoid is None else self.ellipsoid.as_dict(), "note": self.note}

"""From physical parameter ranges to the perturbation bounds of the robust design (eq. 4.6-4.7).

The pole-clustering guarantee holds for ``||E|| < delta_e`` and ``||F|| < delta_f``.
A user knows ranges instead: relative mass, Coriolis and gravity errors (the
:class:`~robustarm.models.ScaledArm` family), per-link masses of a planar arm,
a payload (kg at the tip), viscous and Coulomb friction. :func:`uncertainty_bounds`
turns an :class:`UncertainArm` (the box of plants) and a *state tube* around a
reference (``|q - q_d(t)| <= tube_q``, ``|q' - q'_d(t)| <= tube_qdot`` per joint,
``0 <= t <= t_final``) into the smallest ``delta_f``, ``delta_e`` and bound on
``||w||`` such that every plant of the box satisfies the decomposition (4.6) at
every state of the tube, with the one definition of eq. (4.6),
:func:`robustarm.analysis.verification._perturbation_terms`:

    E = -M^-1 (C - C0),   F = -M^-1 (M - M0) = M^-1 M0 - I,
    w = M^-1 (N - N0 + tau_friction) - F q''_d - E q'_d.

Each bound is a pair. ``upper`` is sound (every plant and state satisfies it):

* closed form where the structure gives one: with no per-link mass or payload
  range ``M = (1 + m) M0``, so ``F = -m/(1+m) I`` and
  ``sup ||F|| = max(|a|/(1+a), |b|/(1+b))`` over ``m in [a, b]``, exact (reported
  times ``1 +`` :data:`ROUNDING`, so that no floating-point evaluation of eq. (4.6) exceeds it); on a
  DH/URDF arm whose only range is ``mass``, ``E = 0`` and ``w = m/(1+m) q''_d``;
* otherwise a branch and bound over the box of time, state offsets and
  parameters: each cell is enclosed in midpoint-radius interval arithmetic
  (balls, :mod:`.intervals`) through the arm's terms (:mod:`.arm_enclosures`):
  the closed-form trigonometry of the planar and seed arms (``M``, ``C``, ``N``
  are linear in the link masses), or a DH/URDF chain's kinematics in
  second-order jets with Taylor forms about the cell's centre (a payload's
  terms are 1 kg's times its mass). The norms are bounded by perturbation of
  the inverse: for ``M = Mc + dM``, ``|dM| <= R_M`` entrywise,
  ``X = Xc + dX``, ``|dX| <= R_X`` and ``Y = Mc^-1 Xc``,
  ``M^-1 X - Y = (I + Mc^-1 dM)^-1 Mc^-1 (dX - dM Y)``, so with
  ``G = |Mc^-1| R_M`` of spectral radius below 1 (the Neumann series)

      ||M^-1 X||_2 <= ||Y||_2 + || (I - G)^-1 |Mc^-1| (R_X + R_M |Y|) ||_2,

  or (Weyl, ``lambda_min(M) >= lambda_min(Mc) - ||R_M||_2``)
  ``||Y|| + (||R_X|| + ||R_M|| ||Y||) / (lambda_min(Mc) - ||R_M||)``, the smaller
  (:func:`_inverse_bound`). The relative errors ``m``, ``c``, ``g`` are taken at
  the corners of their box (at a fixed state and loaded arm the three norms are
  convex in each of ``1/(1+m)``, ``c``, ``g``: multi-affine inside the norm).
  The cell of the largest upper bound is split along the side whose halves have
  the smaller bound until the gap to the lower bound is within ``rtol`` or the
  budget is spent (``max_cells`` per bound, or ``time_limit`` s of wall time for all
  three: the upper bound of every cell is sound at any moment, so stopping early
  only loosens it, and the status says which budget ended it; progress goes to
  :mod:`robustarm.progress` every few seconds; friction's sides are not split: it enters ``w`` through each
  joint's own rate; nor the rates' for ``F``, which does not depend on them); the
  upper bound is the largest over all cells, inflated by
  :data:`ROUNDING` for floating-point rounding (the arithmetic is not
  directed-rounded). A tube of at least pi rad holds every angle, and the
  cells' angles are then absolute (the terms of revolute joints are 2 pi-periodic).

``lower`` is the largest value found by search, each point evaluated by ``_perturbation_terms`` on the plant
itself (a value attained; its parameters and state are ``worst``): a screening of the box (a quarter uniform,
the rest on its boundary: time on a grid, the tube's corners, the parameters' vertices), then, before each
bound's branch and bound, a multi-start ascent from the best screened points (:mod:`.worst_case`): the
relative errors and friction at the vertices of their box (the norms are convex in each), the rates too where
the norm is convex in them, the tube's corners first and then time, the state, payload and tip masses by
L-BFGS-B; a cell centre of the branch and bound that beats it is ascended too. An upper bound the branch and
bound could not make finite is ``inf``, "not closed" (:attr:`BoundPair.closed`). When ``delta_f`` reaches 1
no design of this family can be certified (the certificate needs ``||F|| < 1``).

The state tube's references are the closed-form joint references (cosine,
constant, quintic) and a Cartesian path's joint reference (its piecewise quintics,
enclosed piece by piece). Any other arm model (not planar, seed, DH or URDF) takes
only ``mass``, where ``F``, ``E`` and ``w`` have closed forms.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .. import _validate
from ..errors import InputError, InputTypeError, Status
from ..limits import FRICTION, MASS_KG, STATE_TUBE
from ..progress import Task, reporting, task
from ..models.manipulator import COULOMB_SMOOTHING, ScaledArm, validate_arm
from ..protocols import ArmModel
from ..models.pinocchio_arm import PinocchioArm
from ..models.planar import PlanarArm
from ..models.seed import SeedTwoLinkArm
from ..references.joint import ConstantReference, CosineReference, QuinticReference
from ..references.task_space import TaskSpaceReference
from .arm_enclosures import (SerialTerms, armature_matrix, inertial_parameters, planar_jets, planar_terms, seed_jets,
                             seed_terms)
from .centered import centred_bound, quotient_bound
from .intervals import Ball, cos, matmul, matvec, monotone, product, sin
from .perturbations import _finite
from .verification import _perturbation_terms
from .worst_case import SearchSpace, boundary_points, worst_case

__all__ = ["ROUNDING", "TIME_LIMIT", "BoundPair", "TubeUse", "UncertainArm", "UncertaintyBounds", "WorstPoint", "tube_use",
           "uncertainty_bounds", "UNCERTIFIABLE"]

ROUNDING = 1e-9
"""Relative inflation of every interval upper bound: the ball arithmetic rounds to nearest, not outwards."""

UNCERTIFIABLE = "no design of this family can be certified for that range"
"""The verdict when the sound upper bound of ||F|| reaches 1."""

QUANTITIES = ("delta_f", "delta_e", "delta_w")

PHYSICAL = {"payload": (MASS_KG[1], "kg"), "viscous": (FRICTION, "N m s/rad"), "coulomb": (FRICTION, "N m")}
"""The largest ``payload``, ``viscous``, ``coulomb`` of a box (:mod:`robustarm.limits`), and their units."""

PLANTS = 256
"""True plants a derivation keeps built (by their parameters) for its exact evaluations."""

ENCLOSURES = ("centred", "first_order")
"""The enclosures :func:`uncertainty_bounds` takes (its ``enclosure``)."""

TIME_LIMIT = 60.0
"""s of wall time: the default budget of a whole derivation (all three bounds; ``[uncertainty] time_limit``)."""


def _range(name: str, value, *, above: float | None = None, at_least: float | None = None,
           physical: tuple[float, float, str] | None = None) -> tuple[float, float]:
    """``[lo, hi]``; ``physical = (low, high, unit)``: both within a physical range of :mod:`robustarm.limits`."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise InputError(f"{name}: expected a range [lo, hi] of two numbers, got {_validate.shown(value)}")
    lo, hi = (_validate.finite_number(name, v) for v in value)
    if lo > hi:
        raise InputError(f"{name}: expected lo <= hi, got [{lo!r}, {hi!r}]")
    if above is not None and lo <= above:
        raise InputError(f"{name}: expected numbers > {above:g}, got [{lo!r}, {hi!r}]")
    if at_least is not None and lo < at_least:
        raise InputError(f"{name}: expected numbers >= {at_least:g}, got [{lo!r}, {hi!r}]")
    if physical is not None:
        for v in (lo, hi):
            _validate.within(name, v, *physical)
    return float(lo), float(hi)


@dataclass(frozen=True)
class UncertainArm:
    """A box of true plants around a nominal arm: every :class:`ScaledArm` with parameters in the ranges.

    Parameters
    ----------
    nominal : ArmModel
        The controller's model (``M0``, ``C0``, ``N0``).
    mass, coriolis, gravity : (float, float)
        Ranges of the relative errors of ``M``, ``C``, ``N`` (each > -1).
    payload : (float, float)
        kg at the last tip (a point mass), >= 0; planar arms only.
    viscous, coulomb : (float, float)
        N m s/rad and N m, >= 0: each joint's coefficient anywhere in the range, independently.
    masses : sequence of (float, float) or None
        Planar arms only: each link's tip mass, kg (> 0), replacing the nominal's.
    bodies : sequence of BodyBox (or mappings of its fields)
        Per-body boxes of inertial parameters (:class:`~robustarm.models.inertial.BodyBox`: mass, centre of
        mass in the body's frame, scale of the inertia about it), on a DH or URDF arm (a body is a URDF link, or
        a DH link by its 1-based index) or a planar arm (its 1-based link index; only ``mass``, which is that
        link's entry of ``masses``: the boxes are stored as ``masses``, and ``bodies`` is then empty).
    ellipsoid : InertialEllipsoid (or a mapping of its fields) or None
        DH or URDF arms: an ellipsoid of some bodies' standard parameters
        (:class:`~robustarm.models.inertial.InertialEllipsoid`), its whitened coordinates the parameters.

    The parameters (:attr:`parameter_names`, :attr:`lower`, :attr:`upper`) are ``mass``, ``coriolis``,
    ``gravity``, ``payload``, ``viscous[i]``, ``coulomb[i]``, ``masses[i]`` (planar), then the inertial set's
    (:attr:`inertial`: ``"{body}.mass"``, ``.com_x``, ``.com_y``, ``.com_z``, ``.inertia`` per box, then
    ``"ellipsoid.u{k}"`` in ``[-r, r]``), at :attr:`inertial_slice`.
    """

    nominal: ArmModel
    mass: tuple[float, float] = (0.0, 0.0)
    coriolis: tuple[float, float] = (0.0, 0.0)
    gravity: tuple[float, float] = (0.0, 0.0)
    payload: tuple[float, float] = (0.0, 0.0)
    viscous: tuple[float, float] = (0.0, 0.0)
    coulomb: tuple[float, float] = (0.0, 0.0)
    masses: tuple[tuple[float, float], ...] | None = None
    bodies: tuple = ()
    ellipsoid: object = None
    _lower: np.ndarray = field(init=False, repr=False, compare=False)
    _upper: np.ndarray = field(init=False, repr=False, compare=False)
    _inertial: object = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        validate_arm("nominal", self.nominal)
        n = self.nominal.n_joints
        for key in ("mass", "coriolis", "gravity"):
            object.__setattr__(self, key, _range(key, getattr(self, key), above=-1.0))
        for key, (high, unit) in PHYSICAL.items():
            object.__setattr__(self, key, _range(key, getattr(self, key), at_least=0.0, physical=(0.0, high, unit)))
        planar = isinstance(self.nominal, PlanarArm)
        if self.masses is not None:
            if not planar:
                raise InputError(f"masses: per-link mass ranges need a planar arm (tip masses), not a "
                                 f"{type(self.nominal).__name__}; use mass = [lo, hi] (relative)")
            if isinstance(self.masses, (str, bytes)) or len(self.masses) != n:
                raise InputError(f"masses: expected {n} ranges [lo, hi] (one per link), got {self.masses!r}")
            object.__setattr__(self, "masses", tuple(_range(f"masses[{i}]", r, above=0.0, physical=(*MASS_KG, "kg"))
                                                      for i, r in enumerate(self.masses)))
        serial = isinstance(self.nominal, PinocchioArm)
        if not (planar or serial or isinstance(self.nominal, SeedTwoLinkArm)):
            for key in ("coriolis", "gravity", "payload", "viscous", "coulomb"):
                if getattr(self, key) != (0.0, 0.0):
                    raise InputError(f"{key}: a sound bound over the state tube needs the terms of a planar, "
                                     f"seed_two_link, DH or URDF arm; a {type(self.nominal).__name__} takes only "
                                     "mass = [lo, hi] (F, E and w then have closed forms)")
        if self.payload != (0.0, 0.0) and isinstance(self.nominal, SeedTwoLinkArm):
            raise InputError("payload: the seed 2-link model has printed matrices, no tip to carry a payload; use "
                             "a planar arm of its geometry")
        if self.payload != (0.0, 0.0) and serial:
            from ..simulation.compiled.serial import end_effector_point  # numba: only for a serial arm

            end_effector_point(self.nominal)   # refuses an end effector fixed to the base, naming payload
        inertial = self._inertial_set(planar, serial)
        object.__setattr__(self, "_inertial", inertial)
        ranges = [self.mass, self.coriolis, self.gravity, self.payload] + [self.viscous] * n + [self.coulomb] * n
        ranges += list(self.masses or ())
        lower, upper = [r[0] for r in ranges], [r[1] for r in ranges]
        if inertial is not None:
            lower, upper = lower + inertial.lower.tolist(), upper + inertial.upper.tolist()
        object.__setattr__(self, "_lower", np.array(lower))
        object.__setattr__(self, "_upper", np.array(upper))

    def _inertial_set(self, planar: bool, serial: bool):
        """``bodies`` and ``ellipsoid`` checked against the nominal arm: a planar arm's body masses become its
        ``masses`` (one code path) and None is returned; a DH/URDF arm's set is resolved
        (:class:`~robustarm.models.inertial.InertialSet`); any other arm refuses them, naming the key."""
        from ..models.inertial import InertialSet, body_boxes, inertial_ellipsoid

        bodies, ellipsoid = body_boxes(self.bodies), inertial_ellipsoid(self.ellipsoid)
        object.__setattr__(self, "bodies", bodies)
        object.__setattr__(self, "ellipsoid", ellipsoid)
        if not bodies and ellipsoid is None:
            return None
        key = "body" if bodies else "ellipsoid"
        if isinstance(self.nominal, SeedTwoLinkArm):
            raise InputError(f"{key}: the seed 2-link model has printed matrices, not bodies with inertial "
                             "parameters; use a planar arm of its geometry (model = \"planar\", masses and lengths) "
                             "and its links' mass ranges")
        if planar:
            if ellipsoid is not None:
                raise InputError("ellipsoid: a planar arm's links are point masses at their tips, one parameter each "
                                 "(the mass), not bodies of 10 standard parameters; give the links' mass ranges "
                                 "(masses, or body mass)")
            object.__setattr__(self, "masses", self._planar_masses(bodies))
            object.__setattr__(self, "bodies", ())
            return None
        if not serial:
            raise InputError(f"{key}: inertial-parameter sets need the bodies of a planar, DH or URDF arm; a "
                             f"{type(self.nominal).__name__} takes only mass = [lo, hi] (relative)")
        return InertialSet(self.nominal, bodies, ellipsoid)

    def _planar_masses(self, bodies) -> tuple[tuple[float, float], ...] | None:
        """A planar arm's ``masses`` with its body boxes' masses (link ``i``'s box is ``masses[i - 1]``; the links
        without one keep their nominal mass, ``lo == hi``); ``com`` and ``inertia`` refused (point masses)."""
        names = [str(i + 1) for i in range(self.n_joints)]
        masses = list(self.masses) if self.masses is not None else [(m, m) for m in self.nominal.masses]
        seen: dict[str, int] = {}
        for i, box in enumerate(bodies):
            if box.name not in names:
                raise InputError(f"body[{i}].name: expected one of the planar arm's links {', '.join(names)} (the "
                                 f"1-based link index, as an integer or a string), got {box.name!r}")
            if box.name in seen:
                raise InputError(f"body[{i}].name: link {box.name!r} is listed twice (also as body[{seen[box.name]}])")
            seen[box.name] = i
            for key, what in (("com", "no centre of mass to move"), ("inertia", "no rotational inertia to scale")):
                if getattr(box, key) is not None:
                    raise InputError(f"body[{i}].{key}: a planar arm's links are point masses at their tips ({what}); "
                                     "only mass applies")
            if box.mass is not None:
                if self.masses is not None:
                    raise InputError(f"body[{i}].mass: link {box.name}'s mass range is also given by masses; give it "
                                     "once (masses, or body mass)")
                masses[int(box.name) - 1] = _range(f"body[{i}].mass", box.mass, above=0.0, physical=(*MASS_KG, "kg"))
        given = self.masses is not None or any(box.mass is not None for box in bodies)
        return tuple(masses) if given else None

    @property
    def n_joints(self) -> int:
        return self.nominal.n_joints

    @property
    def parameter_names(self) -> tuple[str, ...]:
        n = self.n_joints
        names = ["mass", "coriolis", "gravity", "payload"] + [f"viscous[{i}]" for i in range(n)]
        names += [f"coulomb[{i}]" for i in range(n)]
        names += [f"masses[{i}]" for i in range(n)] if self.masses is not None else []
        return tuple(names + list(self._inertial.names if self._inertial is not None else ()))

    @property
    def lower(self) -> np.ndarray:
        return self._lower.copy()

    @property
    def upper(self) -> np.ndarray:
        return self._upper.copy()

    @property
    def inertial(self):
        """The DH/URDF arm's inertial set (:class:`~robustarm.models.inertial.InertialSet`: its body boxes and
        ellipsoid resolved against the nominal's bodies), or None (none given, or a planar arm's: ``masses``)."""
        return self._inertial

    @property
    def inertial_slice(self) -> slice:
        """Where :attr:`inertial`'s coordinates are in the parameters (empty without one)."""
        size = 0 if self._inertial is None else len(self._inertial.names)
        return slice(len(self._lower) - size, len(self._lower))

    @property
    def notes(self) -> tuple[str, ...]:
        """What the output of bounds over this box must say: an ellipsoid that may hold non-physical members."""
        return () if self._inertial is None or self._inertial.note is None else (self._inertial.note,)

    @property
    def mass_only(self) -> bool:
        """True when the relative mass is the only range: ``E = 0`` and ``w = m/(1+m) q''_d`` (closed forms)."""
        return self.masses is None and self._inertial is None and all(getattr(self, k) == (0.0, 0.0)
                                           for k in ("coriolis", "gravity", "payload", "viscous", "coulomb"))

    @property
    def scaled_only(self) -> bool:
        """True when ``M = (1 + m) M0`` for every plant (no per-link mass, no payload, no inertial set): F has a
        closed form."""
        return self.masses is None and self.payload == (0.0, 0.0) and self._inertial is None

    def plant(self, parameters) -> ScaledArm:
        """The true plant at ``parameters`` (in the order of :attr:`parameter_names`): a DH/URDF arm's bodies those
        of :attr:`inertial`'s member there (:meth:`~robustarm.models.inertial.InertialSet.body_parameters`)."""
        p = _validate.finite_vector("parameters", parameters, len(self._lower))
        n = self.n_joints
        base = self.nominal
        if self.masses is not None:
            base = PlanarArm(masses=tuple(p[4 + 2 * n:4 + 3 * n].tolist()), lengths=base.lengths,
                             gravity_acceleration=base.gravity_acceleration, armature=base.armature)
        if self._inertial is not None:
            base = base.with_body_parameters(self._inertial.body_parameters(p[self.inertial_slice]))
        return ScaledArm(base, mass_error=p[0], coriolis_error=p[1], gravity_error=p[2], payload=float(p[3]),
                         viscous=tuple(p[4:4 + n].tolist()), coulomb=tuple(p[4 + n:4 + 2 * n].tolist()))

    def as_dict(self) -> dict:
        out = {k: list(getattr(self, k)) for k in ("mass", "coriolis", "gravity", "payload", "viscous", "coulomb")}
        out |= {"masses": None if self.masses is None else [list(r) for r in self.masses]}
        if self._inertial is not None:   # the boxes, the ellipsoid and its note
            out |= self._inertial.as_dict()
        return out


def _reference_terms(reference, T: Ball, n: int) -> tuple[Ball, Ball, Ball]:
    """``q_d``, ``q'_d``, ``q''_d`` over the time balls ``T`` (shape (K,)), enclosed: shapes (K, n)."""
    if isinstance(reference, CosineReference):
        a, w, o = (np.asarray(v) for v in (reference.amplitude, reference.omega, reference.offset))
        phase = Ball(T.c[:, None] * w, T.r[:, None] * np.abs(w))
        c, s = cos(phase), sin(phase)
        return c * a + o, s * (-a * w), c * (-a * w**2)
    if isinstance(reference, ConstantReference):
        q = np.broadcast_to(np.asarray(reference.value), (T.c.shape[0], n))
        return Ball(q), Ball(np.zeros_like(q)), Ball(np.zeros_like(q))
    if isinstance(reference, QuinticReference):
        tau = monotone(lambda x: x, Ball((T.c - reference.t_start) / reference.duration,
                                            T.r / reference.duration), 0.0, 1.0)
        d = reference.duration
        span = np.asarray(reference.goal) - np.asarray(reference.start)
        # s' and s'' vanish at tau = 0 and 1, so the clipped polynomials are the law's derivatives exactly
        one = 1.0
        # s is non-decreasing on [0, 1] (s' >= 0): its range over tau's ball is its values at the ends, exactly
        s = monotone(lambda x: x**3 * (10.0 - 15.0 * x + 6.0 * x * x), tau, 0.0, 1.0)
        ds = 30.0 / d * (tau * tau * (one - tau) * (one - tau))
        dds = 60.0 / d**2 * (tau * (one - tau) * (one - 2.0 * tau))
        col = (lambda b: Ball(b.c[:, None], b.r[:, None]))
        return col(s) * span + np.asarray(reference.start), col(ds) * span, col(dds) * span
    if isinstance(reference, TaskSpaceReference):
        return _piecewise(reference).enclose(T)
    raise InputError(f"reference: the state tube needs a joint reference of closed form (cosine, constant, "
                     f"quintic) or a task-space path's, not a {type(reference).__name__}")


PIECE_SPLITS = 4
"""Sub-intervals per polynomial piece of a task-space reference when enclosing it."""


class _Piecewise:
    """Enclosures of a task-space reference's piecewise quintics over any time ball.

    Each piece's ``q``, ``q'``, ``q''`` is enclosed over :data:`PIECE_SPLITS` sub-intervals by Horner's rule in
    ball arithmetic (sound); a time ball's enclosure is the hull of the pieces it meets (a sparse table of their
    minima and maxima answers each range in two lookups), and of the held end values where it leaves
    ``[t_start, t_end]``.
    """

    def __init__(self, reference: TaskSpaceReference):
        polys = reference.polynomials
        x = np.asarray(polys[0].x, dtype=float)
        h = np.diff(x)
        lo, hi = [], []
        for poly in polys:
            c = np.asarray(poly.c, dtype=float)          # (degree + 1, pieces, n), powers of t - x_p
            piece_lo, piece_hi = np.full(c.shape[1:], np.inf), np.full(c.shape[1:], -np.inf)
            for part in range(PIECE_SPLITS):
                u = Ball((part + 0.5) * h / PIECE_SPLITS, 0.5 * h / PIECE_SPLITS)
                u = Ball(u.c[:, None], u.r[:, None])
                acc = Ball(c[0])
                for coefficient in c[1:]:
                    acc = acc * u + coefficient
                piece_lo, piece_hi = np.minimum(piece_lo, acc.c - acc.r), np.maximum(piece_hi, acc.c + acc.r)
            lo.append(piece_lo)
            hi.append(piece_hi)
        self.x = x
        self.lo, self.hi = [np.stack(lo, 1)], [np.stack(hi, 1)]    # (pieces, 3, n)
        width = 1
        while 2 * width <= len(h):
            self.lo.append(np.minimum(self.lo[-1][:-width], self.lo[-1][width:]))
            self.hi.append(np.maximum(self.hi[-1][:-width], self.hi[-1][width:]))
            width *= 2
        start, end = reference.joint_path[0], reference.joint_path[-1]
        zero = np.zeros_like(start)
        self.before, self.after = np.stack([start, zero, zero]), np.stack([end, zero, zero])

    def enclose(self, T: Ball) -> tuple[Ball, Ball, Ball]:
        t_lo, t_hi = T.c - T.r, T.c + T.r
        pieces = len(self.x) - 1
        first = np.clip(np.searchsorted(self.x, t_lo, side="right") - 1, 0, pieces - 1)
        last = np.clip(np.searchsorted(self.x, t_hi, side="left") - 1, first, pieces - 1)
        level = np.floor(np.log2(last - first + 1)).astype(int)
        lo = np.empty((len(T.c),) + self.lo[0].shape[1:])
        hi = np.empty_like(lo)
        for k in np.unique(level):
            rows = level == k
            a, b = first[rows], last[rows] - 2**k + 1
            lo[rows] = np.minimum(self.lo[k][a], self.lo[k][b])
            hi[rows] = np.maximum(self.hi[k][a], self.hi[k][b])
        for outside, held in ((t_lo < self.x[0], self.before), (t_hi > self.x[-1], self.after)):
            lo[outside] = np.minimum(lo[outside], held)
            hi[outside] = np.maximum(hi[outside], held)
        inside = (t_hi >= self.x[0]) & (t_lo <= self.x[-1])
        lo[~inside], hi[~inside] = (np.where(t_lo[~inside, None, None] > self.x[-1], self.after, self.before),) * 2
        return tuple(Ball(0.5 * (lo[:, j] + hi[:, j]), 0.5 * (hi[:, j] - lo[:, j])) for j in range(3))


@lru_cache(maxsize=8)
def _piecewise(reference: TaskSpaceReference) -> _Piecewise:
    return _Piecewise(reference)


def _inverse_bound(M: Ball, X: Ball) -> tuple[np.ndarray, np.ndarray]:
    """An upper bound of ``||M^-1 X||_2`` for every ``M``, ``X`` in the balls, and ``1 - rho`` (> 0: M regular).

    With ``Y = Mc^-1 Xc``, ``M^-1 X - Y = (I + Mc^-1 dM)^-1 Mc^-1 (dX - dM Y)``. With ``G = |Mc^-1| R_M``
    (entrywise) of spectral radius ``rho < 1`` the Neumann series bounds it entrywise (every term non-negative):

        |M^-1 X - Y| <= Z = (I - G)^-1 |Mc^-1| (R_X + R_M |Y|),   so   ||M^-1 X|| <= ||Y|| + ||Z||

    (the 2-norm is monotone on non-negative matrices); the Weyl form
    ``||Y|| + (||R_X|| + ||R_M|| ||Y||) / (lambda_min(Mc) - ||R_M||)`` (symmetric ``M``) is also sound, and the
    smaller of the two is returned (times ``1 + ROUNDING + 64 n eps cond(Mc)``). ``inf`` where neither applies,
    and wherever ``Mc`` is numerically singular (condition number above 1e12).
    """
    Mc = 0.5 * (M.c + np.swapaxes(M.c, -1, -2))
    Rm = 0.5 * (M.r + np.swapaxes(M.r, -1, -2))
    eig = np.linalg.eigvalsh(Mc)
    regular = np.abs(eig).min(axis=-1) > 1e-12 * np.abs(eig).max(axis=-1)
    eye = np.eye(Mc.shape[-1])
    safe = np.where(regular[..., None, None], Mc, eye)
    inv = np.linalg.inv(safe)
    vector = X.c.ndim == Mc.ndim - 1
    Xc = X.c[..., None] if vector else X.c
    Xr = X.r[..., None] if vector else X.r
    Y = inv @ Xc
    norm = (lambda A: np.linalg.norm(A[..., 0], axis=-1)) if vector else (lambda A: np.linalg.norm(A, 2, axis=(-2, -1)))
    y = norm(Y)
    G = np.abs(inv) @ Rm
    rho = np.max(np.abs(np.linalg.eigvals(G)), axis=-1)
    neumann = regular & (rho < 1.0)
    Z = np.abs(np.linalg.solve(np.where(neumann[..., None, None], eye - G, eye), np.abs(inv) @ (Xr + Rm @ np.abs(Y))))
    r_m = np.linalg.norm(Rm, 2, axis=(-2, -1))
    lam = eig[..., 0] - r_m
    # both forms use Y = Mc^-1 Xc: only where Mc is regular (elsewhere inv is a placeholder); the solve's own
    # error grows with Mc's condition number, so the inflation does too (beyond ROUNDING's 1e-9)
    condition = np.abs(eig).max(axis=-1) / np.where(regular, np.abs(eig).min(axis=-1), 1.0)
    inflation = 1.0 + ROUNDING + 64.0 * Mc.shape[-1] * np.finfo(float).eps * condition
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(neumann, y + norm(Z), np.inf)
        weyl = np.where(regular & (lam > 0), y + (norm(Xr) + r_m * y) / lam, np.inf)
    return np.minimum(first, weyl) * inflation, np.where(regular, 1.0 - rho, -np.inf)


def _vertices(*ranges):
    """The distinct corners of a box of ranges."""
    return sorted({tuple(x) for x in np.array(np.meshgrid(*ranges, indexing="ij")).reshape(len(ranges), -1).T})


LOCAL_STARTS = 8
"""Starts of a bound's worst-case search at most: the best points of the screening (:func:`_search`)."""

VERTEX_PARAMETERS = 3
"""The first parameters (mass, coriolis, gravity) are enumerated at their box's corners, never split."""


# --- the cells: time, state offsets, parameters ---------------------------------------------


@dataclass(frozen=True)
class _Problem:
    family: UncertainArm
    reference: object
    t_final: float
    tube_q: float
    tube_qdot: float
    centred: bool = True
    """Take the centred form beside the first-order one (planar and seed arms), the smaller kept."""
    serial: SerialTerms | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        nominal = self.family.nominal
        chain = isinstance(nominal, PinocchioArm) and not self.family.mass_only   # mass only: closed forms
        object.__setattr__(self, "serial", SerialTerms(nominal) if chain else None)
        object.__setattr__(self, "_plants", {})

    @property
    def n(self) -> int:
        return self.family.n_joints

    @property
    def wraps(self) -> bool:
        """True when the tube holds every angle of every joint (``2 tube_q >= 2 pi``): the terms of a planar or
        seed arm are 2 pi-periodic in each angle, so the cells' angles are absolute, in [-pi, pi], whatever t."""
        return self.tube_q >= np.pi and (self.serial is None or self.serial.all_revolute)

    @property
    def root(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.n
        q = np.pi if self.wraps else self.tube_q
        lo = np.concatenate([[0.0], -q * np.ones(n), -self.tube_qdot * np.ones(n), self.family.lower])
        hi = np.concatenate([[self.t_final], q * np.ones(n), self.tube_qdot * np.ones(n), self.family.upper])
        return lo, hi

    def enclose(self, lo: np.ndarray, hi: np.ndarray, which: tuple[int, ...] = (0, 1, 2)) -> np.ndarray:
        """Upper bounds of ``||F||``, ``||E||``, ``||w||`` over each cell ``[lo, hi]`` and a lower bound of
        the regularity margin ``1 - rho`` of the loaded arm's ``M / (1 + m)`` there, shape (K, 4); the columns
        not in ``which`` are left 0 (not computed)."""
        n, fam = self.n, self.family
        z = Ball(0.5 * (lo + hi), 0.5 * (hi - lo))
        T = z[:, 0]
        q_d, qd_d, qdd_d = _reference_terms(self.reference, T, n)
        Q = z[:, 1:1 + n] if self.wraps else q_d + z[:, 1:1 + n]
        QD = qd_d + z[:, 1 + n:1 + 2 * n]
        p = z[:, 1 + 2 * n:]
        payload = p[:, 3]
        viscous, coulomb = p[:, 4:4 + n], p[:, 4 + n:4 + 2 * n]
        nominal = fam.nominal
        if isinstance(nominal, SeedTwoLinkArm):
            M0, C0, N0 = seed_terms(nominal, Q, QD)
            M0 = M0 + armature_matrix(nominal)
            dML = dCL = dNL = None
        elif self.serial is not None:
            loaded = fam.payload != (0.0, 0.0)
            terms = self.serial.terms(Q, QD, payload=loaded)
            M0, C0, N0 = terms[0]
            dML = dCL = dNL = None
            if loaded:   # the terms are linear in the payload's mass: 1 kg's alone, times the mass
                dML, dCL, dNL = (x * Ball(payload.c.reshape((-1,) + (1,) * (x.c.ndim - 1)),
                                          payload.r.reshape((-1,) + (1,) * (x.c.ndim - 1))) for x in terms[1])
            if fam.inertial is not None:
                # the terms are linear in the bodies' standard parameters: the unit bodies' terms times the
                # parameters' offsets from the nominal's, enclosed over the cell's box of the set's coordinates
                first = 1 + 2 * n + fam.inertial_slice.start
                columns = slice(first, first + len(fam.inertial.names))
                offset = inertial_parameters(fam.inertial, lo[:, columns], hi[:, columns]) - fam.inertial.nominal
                offset = offset.reshape(offset.shape[0], -1)                       # (K, B)
                basis = self.serial.basis_terms(Q, QD, fam.inertial.joints)
                bodies = [product("kb,bk...->k...", offset, x) for x in basis]
                dML, dCL, dNL = bodies if dML is None else (a + b for a, b in zip((dML, dCL, dNL), bodies))
        else:
            theta0 = np.broadcast_to(np.asarray(nominal.masses), (lo.shape[0], n))
            M0, C0, N0 = planar_terms(nominal, Q, QD, Ball(theta0))
            M0 = M0 + armature_matrix(nominal)
            delta = (p[:, 4 + 2 * n:] - theta0) if fam.masses is not None else Ball(np.zeros((lo.shape[0], n)))
            last = np.zeros(n)
            last[-1] = 1.0
            delta = delta + Ball(payload.c[:, None] * last, payload.r[:, None] * last)
            dML, dCL, dNL = planar_terms(nominal, Q, QD, delta)
        ML = M0 if dML is None else M0 + dML          # M = (1 + m) ML
        friction = viscous * QD + coulomb * monotone(np.tanh, Ball(QD.c / COULOMB_SMOOTHING,
                                                                      QD.r / COULOMB_SMOOTHING))
        out = np.zeros((lo.shape[0], 3))
        # ||F||, ||E||, ||w|| are, at a fixed state and loaded arm, convex in each of m (through 1/(1+m)), c, g
        # (multi-affine inside the norm), so over their box the maxima are at its vertices: enumerated, not split
        for m, c, g in _vertices(fam.mass, fam.coriolis, fam.gravity):
            DM = m * M0 if dML is None else (1.0 + m) * dML + m * M0
            DC = c * C0 if dCL is None else (1.0 + c) * dCL + c * C0
            DN = g * N0 if dNL is None else (1.0 + g) * dNL + g * N0
            x_w = (DN + friction + matvec(DM, qdd_d) + matvec(DC, qd_d)) if 2 in which else None
            bounds = np.zeros_like(out)
            for k in which:
                bounds[:, k], margin = _inverse_bound(ML, (DM, DC, x_w)[k])
            out = np.maximum(out, bounds / (1.0 + m))   # M^-1 X = ML^-1 X / (1 + m), the scalar exactly
        # the centred form (its excess shrinks with the cell's square): both are sound, the smaller is kept
        if self.serial is not None or not self.centred:   # a chain's centred form costs more than it saves, so far
            return np.column_stack([out, margin])
        centred, structured = self._centred(z, Q, QD, qd_d, qdd_d, which)
        out[:, list(which)] = np.minimum(out[:, list(which)], centred)
        return np.column_stack([out, np.maximum(margin, structured)])

    def _generators(self, z: Ball, Q: Ball, QD: Ball):
        """A planar or seed arm's nominal :class:`TermJets` over the cells and ``[(TermJets, theta)]`` of each physical
        parameter the terms are linear in (a tip mass's or the payload's kg, ``theta`` its offset from the nominal's,
        a ball of shape (K,)): the loaded arm's terms are the nominal's plus the sum of ``theta`` times these."""
        n, fam, nominal = self.n, self.family, self.family.nominal
        p = z[:, 1 + 2 * n:]
        payload = p[:, 3]
        loaded = fam.payload != (0.0, 0.0)
        if isinstance(nominal, SeedTwoLinkArm):
            return seed_jets(nominal, Q, QD), []
        K = Q.shape[0]
        theta0 = np.asarray(nominal.masses, dtype=float)
        base = planar_jets(nominal, Q, QD, Ball(np.broadcast_to(theta0, (K, n))), armature=True)
        out = []
        eye = np.eye(n)
        unit = {}
        for i in range(n):
            if (fam.masses is not None and fam.masses[i][0] < fam.masses[i][1]) or (i == n - 1 and loaded):
                unit[i] = planar_jets(nominal, Q, QD, Ball(np.broadcast_to(eye[i], (K, n))))
        if fam.masses is not None:
            for i, (a, b) in enumerate(fam.masses):
                offset = p[:, 4 + 2 * n + i] - theta0[i]
                if a < b:
                    out.append((unit[i], offset))
                elif b != theta0[i]:   # a fixed mass other than the nominal's: part of the loaded arm, exactly
                    base = base + planar_jets(nominal, Q, QD, Ball(np.broadcast_to(eye[i] * (b - theta0[i]), (K, n))))
        if loaded:
            out.append((unit[n - 1], payload))
        return base, out

    def _centred(self, z: Ball, Q: Ball, QD: Ball, qd_d: Ball, qdd_d: Ball, which) -> np.ndarray:
        """Upper bounds of the quantities ``which`` over each cell by the centred form (:mod:`.centered`), (K, |which|),
        and ``1 - kappa`` (K,), the structured regularity margin of ``M`` over the cell (> 0: regular)."""
        n, fam = self.n, self.family
        K = Q.shape[0]
        p = z[:, 1 + 2 * n:]
        viscous, coulomb = p[:, 4:4 + n], p[:, 4 + n:4 + 2 * n]
        T0, gens = self._generators(z, Q, QD)
        D = None            # the parameters' part of the loaded arm's terms: TL = T0 + D
        for jets, theta in gens:
            D = jets.scaled(theta) if D is None else D + jets.scaled(theta)
        TL = T0 if D is None else T0 + D

        def delta(name: str, s: float):
            """``(1 + s) TL - T0 = s T0 + (1 + s) D`` of a field: so written, T0's ball is not subtracted from
            itself (ball arithmetic would add the radii, not cancel them)."""
            x = s * getattr(T0, name)
            return x if D is None else x + (1.0 + s) * getattr(D, name)
        # sup ||M_c^-1 (M - M_c)|| over the cell by the same centred form (M's derivatives in q and the parameters)
        inv_c = np.linalg.inv(TL.Mc)
        dM_all = [TL.Mq[:, l] for l in range(n)] + [jets.M for jets, _ in gens]
        kappa = centred_bound(np.zeros_like(TL.Mc), np.stack([inv_c @ d.c for d in dM_all], 1),
                              np.stack([np.abs(inv_c) @ d.r for d in dM_all], 1),
                              np.stack([Q.r[:, l] for l in range(n)] + [theta.r for _, theta in gens], 1))
        kappa = kappa * (1.0 + ROUNDING)
        S = monotone(np.tanh, Ball(QD.c / COULOMB_SMOOTHING, QD.r / COULOMB_SMOOTHING))
        eye = np.eye(n)
        col = (lambda b: Ball(b.c[..., None], b.r[..., None]))            # vector (K, n) -> (K, n, 1)
        e = [Ball(np.broadcast_to(eye[:, i:i + 1], (K, n, 1))) for i in range(n)]
        Mq = [TL.Mq[:, l] for l in range(n)]
        eigs = np.abs(np.linalg.eigvalsh(0.5 * (TL.Mc + np.swapaxes(TL.Mc, -1, -2))))
        condition = eigs.max(axis=-1) / np.maximum(eigs.min(axis=-1), 1e-300)
        inflation = 1.0 + ROUNDING + 64.0 * n * np.finfo(float).eps * condition
        out = np.zeros((K, len(which)))
        vertices = VERTICES if n <= 3 else SERIAL_VERTICES
        # ||F|| depends on the relative mass error only, ||E|| on it and the Coriolis one: their corners alone
        corners = {0: _vertices(fam.mass, [0.0], [0.0]), 1: _vertices(fam.mass, fam.coriolis, [0.0]),
                   2: _vertices(fam.mass, fam.coriolis, fam.gravity)}
        for column, k in enumerate(which):
            for m, c, g in corners[k]:
                dMc = delta("Mc", m)
                if k == 0:
                    Xc = dMc
                    dX = [delta("Mq", m)[:, l] for l in range(n)]
                    dM = list(Mq)
                    radii = [Q.r[:, l] for l in range(n)]
                    for jets, theta in gens:
                        dX.append((1.0 + m) * jets.M)
                        dM.append(jets.M)
                        radii.append(theta.r)
                elif k == 1:
                    Xc = delta("Cc", c)
                    dX = [delta("Cq", c)[:, l] for l in range(n)]
                    dX += [delta("Cqd", c)[:, i] for i in range(n)]
                    dM = list(Mq) + [None] * n
                    radii = [Q.r[:, l] for l in range(n)] + [QD.r[:, i] for i in range(n)]
                    for jets, theta in gens:
                        dX.append((1.0 + c) * jets.C)
                        dM.append(jets.M)
                        radii.append(theta.r)
                else:
                    dC_, dM_ = delta("C", c), delta("M", m)
                    dCc = delta("Cc", c)
                    dNc = delta("Nc", g)
                    Xc = (dNc + np.einsum("kij,kj->ki", dMc, qdd_d.c) + np.einsum("kij,kj->ki", dCc, qd_d.c)
                          + viscous.c * QD.c + coulomb.c * S.c)[..., None]
                    dX, dM, radii = [], [], []
                    for l in range(n):
                        dX.append(col(delta("Nq", g)[:, l])
                                  + matmul(delta("Mq", m)[:, l], col(qdd_d))
                                  + matmul(delta("Cq", c)[:, l], col(qd_d)))
                        dM.append(Mq[l])
                        radii.append(Q.r[:, l])
                    for i in range(n):
                        dX.append(matmul(delta("Cqd", c)[:, i], col(qd_d))
                                  + e[i] * Ball(viscous.c[:, i, None, None], viscous.r[:, i, None, None]))
                        dM.append(None)
                        radii.append(QD.r[:, i])
                    for i in range(n):
                        dX += [dC_[:, :, i:i + 1], dM_[:, :, i:i + 1]]
                        dM += [None, None]
                        radii += [qd_d.r[:, i], qdd_d.r[:, i]]
                    for i in range(n):
                        # coulomb_i s_i (s_i = tanh(qdot_i / eps), a variable of its own) and viscous_i qdot_i (whose
                        # rate part is the rate's variable's): d/ds_i, d/dcoulomb_i, d/dviscous_i
                        dX += [e[i] * Ball(x.c[:, i, None, None], x.r[:, i, None, None]) for x in (coulomb, S, QD)]
                        dM += [None, None, None]
                        radii += [S.r[:, i], coulomb.r[:, i], viscous.r[:, i]]
                    for jets, theta in gens:
                        dX.append(col((1.0 + g) * jets.N) + matmul((1.0 + m) * jets.M, col(qdd_d))
                                  + matmul((1.0 + c) * jets.C, col(qd_d)))
                        dM.append(jets.M)
                        radii.append(theta.r)
                Gc = inv_c @ Xc
                bound = quotient_bound(inv_c, Gc, dX, dM, np.stack(radii, 1), kappa, vertices) * inflation
                out[:, column] = np.maximum(out[:, column], np.where(np.isfinite(bound), bound, np.inf) / (1.0 + m))
        return out, 1.0 - kappa

    def split(self, z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A point ``z`` as ``t``, ``q``, ``qdot``, ``q'_d``, ``q''_d`` and the parameters."""
        n = self.n
        q_d, qd_d, qdd_d = (np.asarray(v, dtype=float) for v in self.reference.evaluate(float(z[0])))
        # with a wrapping tube the cell's angle is absolute: the state reported is its representative in the tube
        q = q_d + (np.mod(z[1:1 + n] - q_d + np.pi, 2 * np.pi) - np.pi) if self.wraps else q_d + z[1:1 + n]
        return float(z[0]), q, qd_d + z[1 + n:1 + 2 * n], qd_d, qdd_d, z[1 + 2 * n:]

    def exact(self, z: np.ndarray) -> np.ndarray:
        """``||F||``, ``||E||``, ``||w||`` at the point ``z``, by eq. (4.6)'s one definition."""
        _, q, qdot, qd_d, qdd_d, p = self.split(z)
        E, F, w = _perturbation_terms(self._plant(p), self.family.nominal, q, qdot, qd_d, qdd_d)
        return np.array([F, E, w])

    def _plant(self, p: np.ndarray):
        """``family.plant(p)``, the last :data:`PLANTS` built kept: a search moves the state far more often than the
        parameters (those at their vertices), and building a plant costs as much as evaluating it."""
        key = p.tobytes()
        cache = self._plants
        plant = cache.get(key)
        if plant is None:
            if len(cache) >= PLANTS:
                cache.pop(next(iter(cache)))
            plant = cache[key] = self.family.plant(p)
        return plant


# --- results ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BoundPair:
    """A sound ``upper`` bound, the best ``lower`` bound found (a value attained), and how they were obtained.

    ``cells`` the branch and bound enclosed for it (0 for a closed form), ``seconds`` of wall time its search and
    branch and bound took (the shared screening of the box before them not counted), ``status`` how its branch and
    bound ended (``success``: the gap within ``rtol``, or a closed form; ``max_evaluations``, ``time_limit``: that
    budget ran out first). An infinite ``upper`` is a bound the branch and bound could not close (:attr:`closed`
    False): no finite number was proved, which says nothing of the quantity itself.
    """

    upper: float
    lower: float
    method: str
    cells: int = 0
    seconds: float = 0.0
    status: Status = Status.SUCCESS

    def __post_init__(self) -> None:
        # an overflow (inf - inf) in an enclosure or an evaluation is no number: an upper bound that proves
        # nothing is inf, a search that found nothing found 0 (every norm is >= 0); never nan
        if np.isnan(self.upper):
            object.__setattr__(self, "upper", np.inf)
        if np.isnan(self.lower):
            object.__setattr__(self, "lower", 0.0)
        object.__setattr__(self, "cells", _validate.integer("cells", self.cells, 0))
        object.__setattr__(self, "seconds", _validate.positive_number("seconds", self.seconds, allow_zero=True))
        if not isinstance(self.status, Status):
            raise InputTypeError(f"status: expected a robustarm.Status, got {_validate.shown(self.status)}")

    @property
    def closed(self) -> bool:
        """True when the upper bound is a finite number (the branch and bound closed it, or a closed form)."""
        return bool(np.isfinite(self.upper))

    @property
    def gap(self) -> float:
        """``(upper - lower) / upper`` (0 for an exact bound; 1, its limit, for a bound not closed)."""
        return _gap(self.lower, self.upper)

    def upper_text(self, unit: str = "") -> str:
        """The upper bound as text: the number (6 significant digits) and ``unit``, or ``inf (not closed)``."""
        return f"{self.upper:.6g}{unit}" if self.closed else "inf (not closed)"

    def as_dict(self) -> dict:
        """The pair as JSON: ``upper`` a number, or null with ``closed`` false and ``note`` saying why."""
        return {"upper": _finite(self.upper), "lower": _finite(self.lower), "method": self.method,
                "gap": _finite(self.gap), "closed": self.closed, "note": None if self.closed else NOT_CLOSED,
                "cells": self.cells, "seconds": self.seconds, "status": str(self.status)}


NOT_CLOSED = "the branch and bound could not close the bound (no finite upper bound: infinite upper)"
"""The note of a bound whose upper bound is infinite."""


def _gap(lower: float, upper: float) -> float:
    """The relative gap ``(upper - lower) / upper`` of a bound: 0 when they agree, 1 for an infinite upper."""
    if upper == lower:
        return 0.0
    return 1.0 if np.isinf(upper) else float((upper - lower) / upper)


def _interval(name: str, lower: float, upper: float) -> str:
    """A bound's progress: its name, ``[lower, upper]`` and the relative gap in %."""
    return f"{name} in [{lower:.6g}, {upper:.6g}] (gap {100.0 * _gap(lower, upper):.3g} %)"


@dataclass(frozen=True)
class WorstPoint:
    """Where a lower bound was found: time (s), state (rad, rad/s) and the plant's parameters."""

    value: float
    t: float
    q: tuple[float, ...]
    qdot: tuple[float, ...]
    parameters: dict

    def as_dict(self) -> dict:
        return {"value": _finite(self.value), "t": self.t, "q": list(self.q), "qdot": list(self.qdot),
                "parameters": dict(self.parameters)}


@dataclass(frozen=True)
class UncertaintyBounds:
    """The perturbation bounds of an uncertain arm over a state tube (see the module docstring).

    Attributes
    ----------
    delta_f, delta_e, delta_w : BoundPair
        ``sup ||F||`` (dimensionless), ``sup ||E||`` (1/s), ``sup ||w||`` (rad/s^2).
    worst : dict of str to WorstPoint
        Per quantity, the parameters and state of its lower bound.
    family : UncertainArm
    t_final, tube_q, tube_qdot : float
        The tube: ``0 <= t <= t_final`` s, per-joint offsets in rad and rad/s.
    cells : int
        Cells the branch and bound enclosed.
    status : Status
        ``success`` (every gap within ``rtol``), ``max_evaluations`` (the cell budget ran out first) or
        ``time_limit`` (the time limit did): the upper bounds are still sound, only less tight.
    certifiable : bool
        ``delta_f.upper < 1``. With ``delta_f.lower >= 1`` a plant of the box proves that no design of this
        family can be certified (:data:`UNCERTIFIABLE`).
    verdict : str
    """

    delta_f: BoundPair
    delta_e: BoundPair
    delta_w: BoundPair
    worst: dict
    family: UncertainArm
    t_final: float
    tube_q: float
    tube_qdot: float
    cells: int
    status: Status
    certifiable: bool
    verdict: str

    def as_dict(self) -> dict:
        return {"delta_f": self.delta_f.as_dict(), "delta_e": self.delta_e.as_dict(),
                "delta_w": self.delta_w.as_dict(), "worst": {k: v.as_dict() for k, v in self.worst.items()},
                "uncertainty": self.family.as_dict(), "state_tube": [self.tube_q, self.tube_qdot],
                "t_final": self.t_final, "cells": self.cells, "status": str(self.status),
                "certifiable": self.certifiable, "verdict": self.verdict}


@dataclass(frozen=True)
class TubeUse:
    """How far a run strayed from its reference against the state tube the bounds were derived for.

    ``max_q_offset`` (rad) and ``max_qdot_offset`` (rad/s) are the largest ``|q - q_d|`` and ``|q' - q'_d|``
    over the run's output samples and joints; ``inside`` when both are within ``tube_q``, ``tube_qdot``: only
    then do the derived bounds cover the run.
    """

    max_q_offset: float
    max_qdot_offset: float
    tube_q: float
    tube_qdot: float
    inside: bool
    verdict: str

    def as_dict(self) -> dict:
        return {"max_q_offset": _finite(self.max_q_offset), "max_qdot_offset": _finite(self.max_qdot_offset),
                "tube_q": self.tube_q, "tube_qdot": self.tube_qdot, "inside": self.inside, "verdict": self.verdict}


def tube_use(t, q, qdot, reference, tube_q: float, tube_qdot: float) -> TubeUse:
    """:class:`TubeUse` of a run's samples ``t`` (T,), ``q``, ``qdot`` (T, n) around ``reference``."""
    q_d, qd_d, _ = (np.asarray(v, dtype=float).reshape(np.shape(q)) for v in reference.evaluate(np.asarray(t)))
    dq = float(np.max(np.abs(np.asarray(q) - q_d), initial=0.0))
    dqd = float(np.max(np.abs(np.asarray(qdot) - qd_d), initial=0.0))
    inside = bool(len(t) > 0 and dq <= tube_q and dqd <= tube_qdot)
    verdict = (f"the run stayed {'inside' if inside else 'OUTSIDE'} the state tube the bounds assume: "
               f"max |q - q_d| = {dq:.4g} rad (tube {tube_q:g}), max |q' - q'_d| = {dqd:.4g} rad/s (tube {tube_qdot:g})"
               + ("" if inside else "; the derived bounds do not cover it (a larger state_tube, or a design that "
                                    "tracks more tightly)"))
    return TubeUse(dq, dqd, float(tube_q), float(tube_qdot), inside, verdict)


def _worst(problem: _Problem, z: np.ndarray, value: float) -> WorstPoint:
    t, q, qdot, _, _, p = problem.split(z)
    names = problem.family.parameter_names
    return WorstPoint(value=float(value), t=t, q=tuple(q.tolist()), qdot=tuple(qdot.tolist()),
                      parameters={k: float(v) for k, v in zip(names, p)})


def _search_space(problem: _Problem, k: int) -> SearchSpace:
    """The shape of quantity ``k`` over the root box (:attr:`_Problem.root`'s layout), for its worst-case search.

    At a fixed state and loaded arm, ``F``, ``E``, ``w`` are affine in ``1/(1+m)``, ``E`` and ``w`` in ``c``, ``w``
    in ``g`` and in each joint's friction torque, whose extremes are its viscous and Coulomb coefficients both
    low or both high (both torques have the sign of the joint's rate): the norms are convex in each, so their
    maxima are at the vertices of those ranges, which the search enumerates. ``C(q, q')`` is linear in the rates,
    so ``||E||`` is convex in the rate offsets, and so is ``||w||`` when no Coulomb friction (``tanh``) enters:
    vertices too. Time, the angle offsets (corners first: the worst state is usually on the tube's boundary,
    unless the tube holds every angle), the payload and the tip masses (``M^-1`` is not affine in them: a
    maximum may be inside their ranges) are ascended; the coordinates the quantity does not depend on (``F``: the
    rates, ``c``, ``g``, friction; ``E``: ``g``, friction) are left as the start has them."""
    n, family = problem.n, problem.family
    lo, hi = problem.root
    first = 1 + 2 * n                                         # the parameters' first index
    angles, rates = list(range(1, 1 + n)), list(range(1 + n, first))
    groups = [(first,)] + ([(first + 1,)] if k >= 1 else [])
    if k == 2:
        groups += [(first + 2,)] + [(first + 4 + i, first + 4 + n + i) for i in range(n)]
    continuous, corners = [0] + angles, ([] if problem.wraps else list(angles))
    if k == 1 or (k == 2 and family.coulomb[1] == 0.0):
        groups += [(i,) for i in rates]
    elif k == 2:
        continuous, corners = continuous + rates, corners + rates
    continuous += [first + 3] + list(range(first + 4 + 2 * n, len(lo)))    # the payload and the tip masses
    return SearchSpace(lo, hi, tuple(groups), tuple(continuous), tuple(corners))


SEARCH_SHARE = 0.3
"""The part of a bound's share of ``time_limit`` its worst-case search may take before its branch and bound (and
the part of a third of ``time_limit`` the shared screening of the box may take)."""

SEARCH_EVALUATIONS = 3000
"""Evaluations of eq. (4.6) a bound's worst-case search may make at most (about a millisecond each: the UR5
circle's bounds take about 100 to 1200, the seed arm's about 100)."""

PATIENCE = 3
"""A bound's search stops after this many starts in a row that did not raise its best value."""


def _search(problem: _Problem, k: int, starts: np.ndarray, deadline: float, evaluations: int,
            report: Callable[[float, int, int], None] | None = None,
            tick: Callable[[], None] | None = None) -> tuple[float, np.ndarray]:
    """The worst case of quantity ``k`` found by :func:`~.worst_case.worst_case` from ``starts`` (best first), each
    point evaluated by :meth:`_Problem.exact`: its value and point. ``tick()`` after every evaluation (a progress
    task's update, which reports only when one is due: a long ascent is not silent)."""
    def evaluate(x):
        value = problem.exact(x)[k]
        if tick is not None:
            tick()
        return value

    value, z, _ = worst_case(evaluate, _search_space(problem, k), starts,
                             evaluations=evaluations, deadline=deadline, patience=PATIENCE, report=report)
    if value == -np.inf:   # no time for a single evaluation: the best start, as it is
        value = float(problem.exact(z)[k])
    return value, z


def _best_split(problem: _Problem, k: int, lo: np.ndarray, hi: np.ndarray, free: np.ndarray, width: np.ndarray,
                report: Callable[[int], None]):
    """Each cell halved along the free side whose halves have the smaller larger bound (every side tried;
    while every split is still unbounded, the relatively widest side whose halving raises the regularity
    margin of M). ``report(cells)`` after every :data:`PIECE` halves enclosed."""
    count, rows = len(lo), np.arange(len(lo))
    mids = 0.5 * (lo + hi)
    halves_lo, halves_hi = [], []
    for dim in free:
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[:, dim], right_lo[:, dim] = mids[:, dim], mids[:, dim]
        halves_lo += [lo, right_lo]
        halves_hi += [left_hi, hi]
    halves_lo, halves_hi = np.concatenate(halves_lo), np.concatenate(halves_hi)
    both = []
    for i in range(0, len(halves_lo), PIECE):   # a cell's enclosure is its own (bit for bit): pieces, to report
        both.append(problem.enclose(halves_lo[i:i + PIECE], halves_hi[i:i + PIECE], (k,)))
        report(i + len(both[-1]))
    both = np.concatenate(both)
    ups = both[:, k].reshape(len(free), 2, count)
    halves = both[:, 3].reshape(len(free), 2, count)
    margin, worse = halves.max(axis=1), halves.min(axis=1)
    whole = problem.enclose(lo, hi, (k,))
    parent, parent_up = whole[:, 3], whole[:, k]
    score = ups.max(axis=1)                                                  # (dims, cells)
    relative = ((hi - lo)[:, free] / width[free]).T
    helps = margin > parent + 1e-9 * np.abs(parent)                         # the sides M depends on
    unbounded = np.argmax(np.where(helps.any(axis=0), np.where(helps, relative, -1.0), relative), axis=0)
    # the side whose halving raises the margin of both halves most, when one does (an ill-conditioned M whose
    # heavy link's mass is uncertain needs the right side split, not merely a wide one)
    gain = worse - parent
    raises = gain > 1e-6 * np.maximum(np.abs(parent), 1e-3)
    unbounded = np.where(raises.any(axis=0), np.argmax(np.where(raises, gain, -np.inf), axis=0), unbounded)
    # a split that barely lowers the larger half (< STALL of the bound) is myopic: the excess then comes from
    # several sides at once, and the relatively widest side the bound depends on is halved instead
    with np.errstate(invalid="ignore"):
        lowered = np.where(np.isfinite(parent_up), parent_up, np.inf) - score
    depends = ups.min(axis=1) < parent_up * (1.0 - 1e-6)                    # (not by rounding alone)
    stalled = np.isfinite(parent_up) & (np.max(np.where(np.isfinite(lowered), lowered, 0.0), axis=0)
                                          < STALL * parent_up)
    widest = np.argmax(np.where(depends, relative, -1.0), axis=0)
    choice = np.where(np.isfinite(score).any(axis=0), np.where(stalled, widest, np.argmin(score, axis=0)),
                      unbounded)
    dim = free[choice]
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[rows, dim], right_lo[rows, dim] = mids[rows, dim], mids[rows, dim]
    new_ups = np.concatenate([ups[choice, 0, rows], ups[choice, 1, rows]])
    return np.concatenate([lo, right_lo]), np.concatenate([left_hi, hi]), new_ups


VERTICES = 7
"""Variables whose vertices the centred form enumerates per cell for a planar or seed arm (2^7 = 128 norms)."""

SERIAL_VERTICES = 4
"""The same for a DH/URDF arm (2^4 = 16 norms of n x n matrices a cell: the rest by norm bounds)."""

STALL = 0.02
"""A split lowering a cell's bound by less than this fraction of it is not taken for its own sake (see _best_split)."""

PIECE = 256
"""Cells enclosed at a time in a round of the branch and bound (its progress is reported between pieces)."""


def _branch_and_bound(problem: _Problem, k: int, *, time_cells: int, batch: int, max_cells: int, rtol: float,
                      samples: np.ndarray, sample_values: np.ndarray, deadline: float, work: Task, offset: int,
                      name: str, clock: Callable[[], str]):
    """Sound sup of quantity ``k`` over the root box, and the best point found; it stops at ``max_cells`` (status
    ``max_evaluations``) or when ``time.monotonic()`` passes ``deadline`` (``time_limit``: a round is not started
    that the last round's time per cell says would end past it). ``work`` reports ``offset`` + its cells."""
    root_lo, root_hi = problem.root
    free = np.flatnonzero(root_hi > root_lo)
    first = 1 + 2 * problem.n                      # the parameters' first index
    free = free[(free < first) | (free >= first + VERTEX_PARAMETERS)]
    # friction enters w only, each joint's coefficient times a function of its own rate (the box of friction
    # torques is enclosed as it is): its sides are not split; F does not depend on the rates at all
    free = free[(free < first + 4) | (free >= first + 4 + 2 * problem.n)]
    if k == 0:
        free = free[(free < 1 + problem.n) | (free >= first)]
    if k in (0, 1):
        # M and C do not depend on the first joint's coordinate (it moves every body rigidly, for any arm on a
        # fixed base): its offset is not split for ||F|| or ||E|| (not splitting a side is always sound)
        free = free[free != 1]
    edges = np.linspace(root_lo[0], root_hi[0], time_cells + 1)
    lo = np.repeat(root_lo[None], time_cells, axis=0)
    hi = np.repeat(root_hi[None], time_cells, axis=0)
    lo[:, 0], hi[:, 0] = edges[:-1], edges[1:]
    started = time.monotonic()
    ups = problem.enclose(lo, hi, (k,))[:, k]
    best_i = int(np.argmax(sample_values[:, k]))
    best, best_z = float(sample_values[best_i, k]), samples[best_i].copy()
    cells = len(lo)
    # the pace of the first enclosures sizes the first round (a chain's cell costs ms: a round, seconds)
    status, per_cell, started = Status.MAX_EVALUATIONS, (time.monotonic() - started) / cells, time.monotonic()
    while True:
        upper = float(ups.max())
        work.update(offset + min(cells, max_cells), lambda: _interval(name, best, upper) + clock())
        if upper <= best * (1.0 + rtol) or upper == 0.0:
            status = Status.SUCCESS
            break
        if cells >= max_cells:
            break
        # a round encloses 2 |free| + 1 cells per cell it splits: no more cells than the budget has left, nor than
        # the time left holds at the last round's pace
        room = max(1, (max_cells - cells) // (2 * len(free) + 1))
        now = time.monotonic()
        if per_cell > 0.0 and deadline < np.inf:
            room = min(room, int((deadline - now) / (per_cell * (2 * len(free) + 1))))
        if now >= deadline or room < 1:
            status = Status.TIME_LIMIT
            break
        take = np.argsort(-ups, kind="stable")[:min(batch, room)]
        new_lo, new_hi, new_ups = _best_split(
            problem, k, lo[take], hi[take], free, root_hi - root_lo,
            lambda halves: work.update(offset + min(cells + halves, max_cells),
                                       lambda: _interval(name, best, upper) + clock()))
        keep = np.ones(len(lo), dtype=bool)
        keep[take] = False
        lo, hi = np.concatenate([lo[keep], new_lo]), np.concatenate([hi[keep], new_hi])
        ups = np.concatenate([ups[keep], new_ups])
        spent = (2 * len(free) + 1) * len(take)
        cells += spent
        per_cell, started = (time.monotonic() - started) / spent, time.monotonic()
        # lower bound: the centres of the loosest new cells, by the exact definition
        for i in np.argsort(-new_ups, kind="stable")[:2]:
            centre = 0.5 * (new_lo[i] + new_hi[i])
            value = float(problem.exact(centre)[k])
            if value > best:
                best, best_z = value, centre
    return upper, best, best_z, cells, status


def uncertainty_bounds(family: UncertainArm, reference, t_final: float, *, tube_q: float, tube_qdot: float,
                       samples: int = 400, seed: int = 0, rtol: float = 0.02, max_cells: int | None = None,
                       time_cells: int | None = None, batch: int = 32, time_limit: float | None = TIME_LIMIT,
                       progress: Callable[[str], None] | None = None,
                       enclosure: str = "centred") -> UncertaintyBounds:
    """Sound and searched bounds on ``||F||``, ``||E||``, ``||w||`` of eq. (4.6) over a box of plants and a tube.

    Parameters
    ----------
    family : UncertainArm
        The box of plants.
    reference : Reference
        The motion: a cosine, constant or quintic joint reference, or a task-space path's
        (:class:`~robustarm.references.TaskSpaceReference`, enclosed piece by piece).
    t_final : float
        s, > 0: the tube covers ``0 <= t <= t_final``.
    tube_q, tube_qdot : float
        rad and rad/s, >= 0: how far each joint's angle and rate may be from the reference's.
    samples, seed : int
        Points of the box screened for the lower bounds' search (a quarter uniform, the rest on its boundary),
        drawn from ``seed``.
    rtol : float
        The branch and bound stops when ``upper <= lower (1 + rtol)``.
    max_cells : int or None
        Cell enclosures per quantity before it stops with the gap it has (status ``max_evaluations``); None:
        :data:`MAX_CELLS` for a planar or seed arm, :data:`SERIAL_MAX_CELLS` for a DH/URDF arm.
    time_cells : int or None
        Initial cells along time. None: :data:`TIME_CELLS` for a planar or seed arm (closed-form enclosures,
        cheap to split); for a DH/URDF arm as many as keep the reference's motion per cell within the tube's
        width (at least :data:`TUBE_FLOOR` rad), at most a quarter of ``max_cells``: a chain's enclosure is
        finite only over small boxes, and splitting time first is what makes them small.
    batch : int
        Cells split per round.
    time_limit : float or None
        s of wall time, > 0 (default :data:`TIME_LIMIT`; None: no limit): the derivation stops splitting when it
        runs out, each bound given an equal share of the time left when it starts (its worst-case search at most
        :data:`SEARCH_SHARE` of it, its branch and bound the rest; status ``time_limit``; the upper bounds are
        sound, only looser, as when ``max_cells`` runs out). Each bound's ``cells``, ``seconds`` and ``status``
        are on its :class:`BoundPair`.
    progress : callable(str) or None
        Where its progress goes (one line every :data:`robustarm.progress.INTERVAL` s: cells enclosed of
        ``3 max_cells``, the current bound's ``[lower, upper]`` and relative gap in %); None: the sink of the enclosing
        :func:`robustarm.progress.reporting` block, if any.

    enclosure : {"centred", "first_order"}
        ``"centred"`` (default): on a planar or seed arm each cell's bound is the smaller of the first-order
        enclosure and the centred form (:mod:`.centered`); ``"first_order"``: the first-order enclosure alone (the
        bounds of earlier versions, for comparison). A DH/URDF arm takes the first-order form either way.

    Returns
    -------
    UncertaintyBounds
    """
    if enclosure not in ENCLOSURES:
        raise InputError(f"enclosure: expected one of {', '.join(ENCLOSURES)}, got {_validate.shown(enclosure)}")
    if not isinstance(family, UncertainArm):
        raise InputTypeError(f"family: expected an UncertainArm, got {type(family).__name__}")
    n = family.n_joints
    if getattr(reference, "n_joints", None) != n:
        raise InputError(f"reference: expected a reference of {n} joints, got {reference!r}")
    t_final = _validate.positive_number("t_final", t_final)
    tube_q = _validate.within("state_tube", _validate.positive_number("state_tube", tube_q, allow_zero=True), 0.0,
                              STATE_TUBE, "rad")
    tube_qdot = _validate.within("state_tube", _validate.positive_number("state_tube", tube_qdot, allow_zero=True),
                                 0.0, STATE_TUBE, "rad/s")
    samples = _validate.integer("samples", samples, 1, 100000)
    rtol = _validate.positive_number("rtol", rtol)
    if max_cells is None:
        max_cells = SERIAL_MAX_CELLS if isinstance(family.nominal, PinocchioArm) else MAX_CELLS
    max_cells = _validate.integer("max_cells", max_cells, 1)
    if time_cells is not None:
        time_cells = _validate.integer("time_cells", time_cells, 1, 100000)
    batch = _validate.integer("batch", batch, 1)
    if time_limit is not None:
        time_limit = _validate.positive_number("time_limit", time_limit)
    if progress is not None and not callable(progress):
        raise InputTypeError(f"progress: expected a callable taking a str, or None, got {progress!r}")
    with reporting(progress) if progress is not None else contextlib.nullcontext():
        return _derive(family, reference, t_final, tube_q, tube_qdot, samples, seed, rtol, max_cells, time_cells,
                       batch, time_limit, enclosure == "centred")


def _derive(family, reference, t_final, tube_q, tube_qdot, samples, seed, rtol, max_cells, time_cells, batch,
            time_limit, centred=True) -> UncertaintyBounds:
    """:func:`uncertainty_bounds` on checked arguments."""
    n = family.n_joints
    start = time.monotonic()
    end = np.inf if time_limit is None else start + time_limit
    work = task("bounds", 3 * max_cells, "cells")

    def clock() -> str:
        return "" if time_limit is None else f" ({time.monotonic() - start:.0f} s of time_limit {time_limit:g} s)"
    problem = _Problem(family, reference, t_final, tube_q, tube_qdot, centred)
    interval = isinstance(family.nominal, (PlanarArm, SeedTwoLinkArm, PinocchioArm))
    if interval:
        _reference_terms(reference, Ball(np.zeros(1)), n)  # refuses a reference with no enclosure, up front
    if time_cells is None:
        time_cells = _time_cells(problem, max_cells)
    lo, hi = problem.root
    rng = np.random.default_rng(seed)
    # the screening, shared by the three bounds: a quarter of the points uniform in the box, the rest on its
    # boundary, where worst cases are (time on a grid, the tube's corners, the parameters' vertices)
    boundary = (3 * samples) // 4
    points = np.concatenate([lo + (hi - lo) * rng.random((samples - boundary, len(lo))),
                             boundary_points(_search_space(problem, 2), boundary, rng)])
    screened = start + SEARCH_SHARE * (end - start) / 3.0
    values = []
    for z in points:
        values.append(problem.exact(z))
        work.update(0, lambda: f"sampling the box for the lower bounds: {len(values)} of {len(points)} points"
                    f"{clock()}")
        if time.monotonic() >= screened:
            break   # out of its share of the time: the starts are the best of fewer points
    points, values = points[:len(values)], np.array(values)
    names = {0: "delta_f", 1: "delta_e", 2: "delta_w"}
    pairs, worst, cells, statuses = {}, {}, 0, []
    a, b = family.mass
    closed_f = max(abs(a) / (1.0 + a), abs(b) / (1.0 + b))
    for k, name in names.items():
        begun = time.monotonic()
        if family.scaled_only and k == 0:   # F = -m/(1+m) I, attained at the end of [a, b] farthest from 0
            m = a if abs(a) / (1.0 + a) >= abs(b) / (1.0 + b) else b
            z = points[int(np.argmax(values[:, 0]))].copy()
            z[1 + 2 * n] = m
            pairs[name] = BoundPair(closed_f * (1.0 + ROUNDING), float(problem.exact(z)[0]),
                                    "closed form max(|a|/(1+a), |b|/(1+b))", seconds=time.monotonic() - begun)
            worst[name] = _worst(problem, z, pairs[name].lower)
            continue
        mass_only = family.mass_only and not isinstance(family.nominal, (PlanarArm, SeedTwoLinkArm))
        if mass_only and k == 1:   # E = 0
            upper, best, z, method = _mass_only_closed_form(problem, k, closed_f, points, values)
            pairs[name] = BoundPair(upper, best, method, seconds=time.monotonic() - begun)
            worst[name] = _worst(problem, z, best)
            continue
        now = time.monotonic()   # this bound's share of the time left: the bounds still to derive get theirs
        deadline = now + (end - now) / (len(names) - k)
        # the worst case first: multi-start ascent from the best screened points (its lower bound may close the
        # gap early, and the branch and bound starts from it)
        best, z = _search(problem, k, points[np.argsort(-values[:, k], kind="stable")[:LOCAL_STARTS]],
                          now + SEARCH_SHARE * (deadline - now), SEARCH_EVALUATIONS,
                          lambda found, i, of: work.update(k * max_cells, lambda: (
                              f"{name}: searching for the worst case, start {i} of {of}: found {found:.6g}{clock()}")),
                          lambda: work.update(k * max_cells, lambda: f"{name}: searching for the worst case{clock()}"))
        if mass_only:   # any other arm with the relative mass its only range: w = m/(1+m) q''_d
            upper, _, _, method = _mass_only_closed_form(problem, k, closed_f, points, values)
            pairs[name] = BoundPair(max(upper, best), best, method, seconds=time.monotonic() - begun)
            worst[name] = _worst(problem, z, best)
            continue
        upper, found, at, used, status = _branch_and_bound(
            problem, k, time_cells=time_cells, batch=batch, max_cells=max_cells, rtol=rtol,
            samples=np.vstack([points, z]), sample_values=np.vstack([values, problem.exact(z)]), deadline=deadline,
            work=work, offset=k * max_cells, name=name, clock=clock)
        if found > best:   # a cell's centre beat the search: ascend from it (to the parameters' vertices)
            polished, point = _search(problem, k, at[None], deadline, SEARCH_EVALUATIONS // LOCAL_STARTS)
            best, z = (polished, point) if polished > found else (found, at)
            work.update(k * max_cells + min(used, max_cells),
                        lambda: "refined the lower bound: " + _interval(name, best, upper) + clock())
        cells += used
        statuses.append(status)
        method = ("interval branch and bound (midpoint-radius balls, Weyl bound of M^-1"
                  + (", and the centred form)" if problem.centred and problem.serial is None else ")"))
        if status == Status.TIME_LIMIT:
            method += f"; stopped at the time limit ({time_limit:g} s) after {used} cells, the gap still open"
        elif status == Status.MAX_EVALUATIONS:
            method += f"; stopped at max_cells = {max_cells}, the gap still open"
        pairs[name] = BoundPair(max(upper, best), best, method, cells=used, seconds=time.monotonic() - begun,
                                status=status)
        worst[name] = _worst(problem, z, best)
    status = next((s for s in (Status.TIME_LIMIT, Status.MAX_EVALUATIONS) if s in statuses), Status.SUCCESS)
    certifiable = pairs["delta_f"].upper < 1.0
    verdict = _verdict(pairs, certifiable, status, tube_q, tube_qdot, t_final, time_limit)
    return UncertaintyBounds(delta_f=pairs["delta_f"], delta_e=pairs["delta_e"], delta_w=pairs["delta_w"],
                             worst=worst, family=family, t_final=t_final, tube_q=tube_q, tube_qdot=tube_qdot,
                             cells=cells, status=status, certifiable=certifiable, verdict=verdict)


TIME_CELLS = 8
"""Initial cells along time for a planar or seed arm."""

MAX_CELLS = 15000
"""Default cell budget per bound of a planar or seed arm."""

SERIAL_MAX_CELLS = 4000
"""Default cell budget per bound of a DH/URDF arm (a cell of a 6-joint chain costs about 2-5 ms)."""

TUBE_FLOOR = 0.01
"""rad: the smallest reference motion per initial time cell of a DH/URDF arm."""


def _time_cells(problem: _Problem, max_cells: int) -> int:
    """Initial time cells of a DH/URDF arm: the reference moves at most ``max(tube_q, TUBE_FLOOR)`` in each."""
    if problem.wraps:
        return TIME_CELLS
    width, (_, qd, _) = _fine_reference(problem)
    sweep = float(np.sum(np.max(np.abs(qd.c) + qd.r, axis=1)) * width)   # >= the largest joint motion
    wanted = int(np.ceil(sweep / max(problem.tube_q, TUBE_FLOOR)))
    return int(np.clip(wanted, TIME_CELLS, max(TIME_CELLS, max_cells // 4)))


FINE_CELLS = 4096
"""Time cells of the fine enclosure of the reference (its sweep, its peak acceleration)."""


def _fine_reference(problem: _Problem) -> tuple[float, tuple[Ball, Ball, Ball]]:
    """The cells' width (s) and the reference's ``q_d``, ``q'_d``, ``q''_d`` enclosed over :data:`FINE_CELLS`
    equal cells of ``[0, t_final]``."""
    edges = np.linspace(0.0, problem.t_final, FINE_CELLS + 1)
    return problem.t_final / FINE_CELLS, _reference_terms(problem.reference, Ball(0.5 * (edges[1:] + edges[:-1]),
                                                                                  0.5 * (edges[1:] - edges[:-1])),
                                                          problem.n)


def _mass_only_closed_form(problem: _Problem, k: int, closed_f: float, points, values):
    """``E = 0`` and ``||w|| = |m|/(1+m) ||q''_d(t)||`` when only the relative mass is uncertain."""
    if k == 1:
        return 0.0, 0.0, points[0], "closed form (E = 0: C = C0)"
    _, (_, _, qdd) = _fine_reference(problem)
    peak = float(np.max(np.linalg.norm(np.abs(qdd.c) + qdd.r, axis=1)))
    i = int(np.argmax(values[:, 2]))
    return (closed_f * peak * (1.0 + ROUNDING), float(values[i, 2]), points[i],
            "closed form |m|/(1+m) sup ||q''_d|| (interval enclosure of the reference)")


def _verdict(pairs, certifiable, status, tube_q, tube_qdot, t_final, time_limit) -> str:
    f, e, w = pairs["delta_f"], pairs["delta_e"], pairs["delta_w"]
    text = (f"over the box and the tube (|q - q_d| <= {tube_q:g} rad, |q' - q'_d| <= {tube_qdot:g} rad/s, "
            f"0 <= t <= {t_final:g} s): ||F|| <= {f.upper_text()} (found {f.lower:.6g}), ||E|| <= "
            f"{e.upper_text(' 1/s')} (found {e.lower:.6g}), ||w|| <= {w.upper_text(' rad/s^2')} (found {w.lower:.6g})")
    if status == Status.TIME_LIMIT:
        text += (f"; the time limit ({time_limit:g} s) ran out before the gaps closed (the upper bounds are sound, "
                 "only looser; [uncertainty] time_limit, or robustarm bounds --time-limit)")
    elif status != Status.SUCCESS:
        text += "; the cell budget ran out before the gaps closed (the upper bounds are sound, only looser)"
    if f.lower >= 1.0:
        return f"delta_f >= 1: {UNCERTIFIABLE} (a plant of the box has ||F|| = {f.lower:.6g}; {text})"
    if not f.closed:
        return (f"delta_f's bound could not be closed: the branch and bound proved no finite upper bound of ||F|| "
                f"(the largest ||F|| found is {f.lower:.6g} < 1; a finer bound, a smaller tube, or more time "
                f"(time_limit, max_cells) may close it; {text})")
    if not certifiable:
        return (f"delta_f's sound upper bound reaches 1: no design can be certified from these bounds (the largest "
                f"||F|| found is {f.lower:.6g} < 1, so a finer bound or a smaller tube may bring it under 1; {text})")
    return text

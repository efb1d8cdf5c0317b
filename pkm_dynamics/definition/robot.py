"""Robot definition: load, validate, and split into *structure* and *values*.

The format is the contract in ``robot-definition.md``. Loading collects every problem with its
key path (``legs[2].base.euler[2]: unknown name at column 1 ...``) and raises one :class:`DefinitionError`.
Expressions go through :mod:`pkm_dynamics.definition.expressions` only (never ``eval``/``sympify``).
"""

from dataclasses import dataclass, field
import hashlib
import json
import math
import struct

import numpy as np

from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.core.rotations import EULER_CONVENTIONS, euler_to_matrix  # noqa: F401 (re-exported)
from pkm_dynamics.definition import expressions

DOF_SETS = {
    ("x", "y", "rz"): "2T1R", ("x", "y", "z"): "3T0R",
    ("x", "y", "z", "rz"): "3T1R", ("x", "y", "z", "rx", "ry", "rz"): "3T3R",
    ("x", "y", "z", "rx", "ry"): "3T2R",      # the rotation about the tool axis is dependent (core.checks)
}
MDH_KEYS = ("gamma", "b", "alpha", "d", "theta", "r")
# optional chain-row bounds of |effort| (N or N*m) and |q_j'| (m/s or rad/s): read by the exports
# (URDF <limit>), never applied by the dynamics
RATE_LIMIT_KEYS = ("effort_limit", "velocity_limit")
# optional per-leg actuator friction tau_a += coulomb*sign(q_a') + viscous*q_a' + offset (N or N*m;
# viscous N*s/m or N*m*s/rad): values, in the values hash only when some leg gives them
FRICTION_KINDS = ("coulomb", "viscous", "offset")


@dataclass(frozen=True)
class Joint:
    type: str                  # 'R' or 'P', the definition's key  # noqa: A003 (a field: shadows nothing)
    mdh: dict                  # key -> Expr for gamma, b, alpha, d, theta, r
    limits: tuple = None       # optional (lo, hi) Expr of the joint variable q_j (rad for R, m for P): a value
    effort_limit: expressions.Expr = None     # optional bound of |effort| (N for P, N*m for R): a value
    velocity_limit: expressions.Expr = None   # optional bound of |q_j'| (m/s for P, rad/s for R): a value


@dataclass(frozen=True)
class Body:
    mass: expressions.Expr
    com: tuple                 # 3 Expr, in the body frame
    inertia: tuple             # 6 Expr [xx, yy, zz, xy, xz, yz] about the CoM


@dataclass(frozen=True)
class Leg:
    base_position: tuple       # 3 Expr, frame A_i origin in frame 0
    base_euler: tuple          # 3 Expr, robot's Euler convention
    coupling: tuple            # 3 Expr, B_i in frame P
    active_joint: int          # 1-based; the first of active_joints when the leg has several
    ik_seed: tuple             # floats, joints 1 .. coupling_joint-1 (full frame: or all chain joints)
    actuator_name: str         # the name of active_joint's actuator
    coupling_euler: tuple = None   # 3 Expr: last chain frame in frame P (full-frame legs), or None
    friction: tuple = None     # 3 Expr (FRICTION_KINDS; 0 for a kind not given) of the leg's actuator, or None
    # asymmetric PKMs: the leg's own chain rows (Joint), coupling joint and link bodies (Body);
    # None: the shared ``chain`` / ``coupling_joint`` / ``links`` of the definition
    chain: tuple = None
    coupling_joint: int = None
    links: tuple = None
    active_joints: tuple = None    # every actuated joint of the leg, 1-based (None: (active_joint,))
    actuator_names: tuple = None   # one name per active joint (None: (actuator_name,))
    actuator_weights: tuple = None  # optional positive weight per active joint (W of τ_aᵀ W τ_a), floats

    def __post_init__(self):
        if self.active_joints is None:
            object.__setattr__(self, "active_joints", (self.active_joint,))     # frozen: set once, here
        if self.actuator_names is None:
            object.__setattr__(self, "actuator_names", (self.actuator_name,))

    def structure(self):
        """The leg's actuation as the structure hash holds it: a plain number for one active joint."""
        aj = self.active_joints
        return {"active_joint": aj[0] if len(aj) == 1 else list(aj)}


@dataclass(frozen=True)
class BodyValues:
    mass: float
    com: np.ndarray            # (3,)
    inertia: np.ndarray        # (3, 3) about the CoM, body frame

    def first_moment(self):
        return self.mass * self.com

    def inertia_about_origin(self):
        """DynPar 2 inertia: about the body frame origin (Steiner)."""
        c = self.com
        return self.inertia + self.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))


@dataclass(frozen=True)
class LegValues:
    base_position: np.ndarray
    base_rotation: np.ndarray
    coupling: np.ndarray
    active_joint: int
    ik_seed: np.ndarray
    actuator_name: str
    coupling_rotation: np.ndarray = None    # (3, 3) last chain frame in frame P (full-frame legs)
    friction: np.ndarray = None             # (3,) coulomb, viscous, offset of the actuator, or None
    # asymmetric PKMs: the leg's own chain rows (dict type + MDH floats), link bodies (BodyValues),
    # joint limits and rate limits per row; None: the shared ones of Values
    chain: list = None
    links: list = None
    limits: tuple = None
    rate_limits: tuple = None


@dataclass(frozen=True)
class Values:
    """All numbers of one dimensioning of a structure (SI)."""

    constants: dict
    chain: list                # per row: dict type + MDH floats
    links: list                # BodyValues
    platform: BodyValues
    legs: list                 # LegValues
    gravity: np.ndarray
    home_position: np.ndarray
    home_rotation: np.ndarray
    limits: tuple = ()         # per chain row: (lo, hi) floats or None (workspace only: not in the hash)
    rate_limits: tuple = ()    # per chain row: {effort_limit/velocity_limit: float} given (exports only: not hashed)

    def canonical(self):
        def arr(a):
            return [float(x) for x in np.ravel(a)]
        return {
            "constants": {k: float(v) for k, v in sorted(self.constants.items())},
            "chain": [{k: (v if k == "type" else float(v)) for k, v in row.items()} for row in self.chain],
            "links": [[b.mass, arr(b.com), arr(b.inertia)] for b in self.links],
            "platform": [self.platform.mass, arr(self.platform.com), arr(self.platform.inertia)],
            "legs": [[arr(leg.base_position), arr(leg.base_rotation), arr(leg.coupling)] for leg in self.legs],
            "gravity": arr(self.gravity),
        } | ({"coupling_rotations": [arr(leg.coupling_rotation) for leg in self.legs]}
             if self.legs and self.legs[0].coupling_rotation is not None else {}) | (
            {"friction": [arr(leg.friction) if leg.friction is not None else None for leg in self.legs]}
            if any(leg.friction is not None for leg in self.legs) else {}) | self._canonical_leg_structures()

    def _canonical_leg_structures(self):
        """The numbers of the legs' own chains and links (asymmetric PKMs); empty without them."""
        own = {str(i): {k: v for k, v in (("chain", [{k: (v if k == "type" else float(v)) for k, v in row.items()}
                                                     for row in leg.chain] if leg.chain is not None else None),
                                          ("links", [[b.mass, [float(x) for x in np.ravel(b.com)],
                                                      [float(x) for x in np.ravel(b.inertia)]] for b in leg.links]
                                           if leg.links is not None else None)) if v is not None}
               for i, leg in enumerate(self.legs) if leg.chain is not None or leg.links is not None}
        return {"leg_structures": own} if own else {}

    def leg_chain(self, i):
        """Chain rows of leg ``i`` (0-based): its own (asymmetric PKMs) or the shared ones."""
        own = self.legs[i].chain
        return self.chain if own is None else own

    def leg_links(self, i):
        own = self.legs[i].links
        return self.links if own is None else own

    def leg_limits(self, i):
        own = self.legs[i].limits
        return self.limits if own is None else own

    def leg_rate_limits(self, i):
        own = self.legs[i].rate_limits
        return self.rate_limits if own is None else own

    def sha256(self):
        """Hash of every number the dynamics depend on. Joint limits only bound the workspace
        (they never change an effort), so they are not part of it."""
        return _sha256(self.canonical())


@dataclass(frozen=True)
class RobotDefinition:
    name: str
    description: str
    platform_dof: tuple
    euler: str
    gravity: tuple
    constants: dict
    chain: tuple
    coupling_joint: int
    links: tuple
    platform: Body
    legs: tuple
    home_position: tuple
    home_euler: tuple
    source: str = field(default="<definition>", compare=False)

    @property
    def dof(self):
        return len(self.platform_dof)

    @property
    def n_leg_joints(self):
        return self.coupling_joint - 1

    @property
    def full_frame(self):
        """True when the legs fix the last chain frame to the platform (``coupling_euler``)."""
        return bool(self.legs) and self.legs[0].coupling_euler is not None

    @property
    def n_chain_joints(self):
        """Joints the leg IK solves: the whole chain for full-frame legs, else the leg joints."""
        return len(self.chain) if self.full_frame else self.n_leg_joints

    @property
    def n_translational(self):
        return sum(1 for c in self.platform_dof if c in ("x", "y", "z"))

    @property
    def actuator_names(self):
        """One name per actuator, in leg order, and within a leg in the order of its active joints."""
        return [name for leg in self.legs for name in leg.actuator_names]

    @property
    def actuators(self):
        """(leg index 0-based, joint index 0-based) of every actuator, in :attr:`actuator_names` order."""
        return [(i, j - 1) for i, leg in enumerate(self.legs) for j in leg.active_joints]

    @property
    def n_actuators(self):
        return sum(len(leg.active_joints) for leg in self.legs)

    @property
    def redundant(self):
        """True when more joints are actuated than the platform has DOF (actuation redundancy)."""
        return self.n_actuators > self.dof

    @property
    def actuator_weights(self):
        """W of the weighted minimum-norm efforts (one positive number per actuator; 1 where the
        definition gives none)."""
        return [w for leg in self.legs
                for w in (leg.actuator_weights or (1.0,) * len(leg.active_joints))]

    def chain_value_entries(self):
        """(row index 0-based, key) of the MDH entries that are expressions of constants."""
        return [(i, k) for i, j in enumerate(self.chain) for k in MDH_KEYS if not j.mdh[k].is_literal]

    def structure(self):
        """Normalized structure: what a generated model depends on (hashed)."""
        return {
            "format": 1,
            "platform_dof": list(self.platform_dof),
            "chain": _structure_rows(self.chain),
            "coupling_joint": self.coupling_joint,
            "legs": [leg.structure() | _own_leg_structure(leg) for leg in self.legs],
        } | ({"coupling_frame": "fixed to the platform"} if self.full_frame else {})

    # ---- asymmetric PKMs: a leg's own chain / coupling_joint / links replace the shared ones
    def leg_chain(self, i):
        """Chain rows (Joint) of leg ``i`` (0-based): its own or the shared ones."""
        return self.chain if self.legs[i].chain is None else self.legs[i].chain

    def leg_coupling_joint(self, i):
        cj = self.legs[i].coupling_joint
        return self.coupling_joint if cj is None else cj

    def leg_links(self, i):
        return self.links if self.legs[i].links is None else self.legs[i].links

    @property
    def asymmetric(self):
        """True when a leg carries its own chain, coupling joint or links."""
        return any(_own_leg_structure(leg) for leg in self.legs)

    def leg_chain_value_entries(self, i):
        """(row, key) of leg ``i``'s own chain entries that are expressions of constants ([] when shared)."""
        own = self.legs[i].chain
        return [] if own is None else [(r, k) for r, j in enumerate(own) for k in MDH_KEYS if not j.mdh[k].is_literal]

    def leg_structure_groups(self):
        """Per leg the index of its leg structure: legs with equal chain structure, coupling joint and
        parameter sources (shared or own chain values and links) share one generated leg model."""
        keys, groups = [], []
        for i, leg in enumerate(self.legs):
            key = json.dumps([_structure_rows(self.leg_chain(i)), self.leg_coupling_joint(i),
                              leg.chain is None, leg.links is None], sort_keys=True)
            if key not in keys:
                keys.append(key)
            groups.append(keys.index(key))
        return tuple(groups)

    @property
    def actuator_types(self):
        """'R' or 'P' per actuator (:attr:`actuators` order): the type of its joint in its leg's own chain."""
        return [self.leg_chain(i)[j].type for i, j in self.actuators]

    @property
    def uses_shared_chain(self):
        return any(leg.chain is None for leg in self.legs) or not self.legs

    @property
    def uses_shared_links(self):
        return any(leg.links is None for leg in self.legs) or not self.legs

    def structure_sha256(self):
        return _sha256(self.structure())

    def derived_cache(self):
        """A dict for what is derived from this definition and kept (see :class:`_ValueGroups`):
        not a field, so never compared, hashed or part of the structure."""
        return self.__dict__.setdefault("_derived_cache", {})   # frozen dataclass: beside the fields

    def values(self, constants=None, platform=None, links=None, gravity=None):
        """Evaluate every value; keyword overrides replace constants/platform/links/gravity.

        ``constants``: {name: number} (names of this definition only); ``platform``: a BodyValues
        or {mass, com, inertia} (any subset; inertia as the 6 numbers [xx, yy, zz, xy, xz, yz] about
        the CoM or a 3x3 matrix); ``links``: a list of such entries (None keeps a link); ``gravity``:
        3 numbers. Every problem is reported at once in a DefinitionError. The arrays of the
        result are read-only: groups of expressions whose constants did not change since the last
        call are not evaluated again (:class:`_ValueGroups`), so results share them.
        """
        consts = self._merged_constants(constants)
        problems = []
        g = _ValueGroups(self, consts, problems)
        chain = [{"type": j.type, **dict(zip(MDH_KEYS, g.numbers(("chain", i), [j.mdh[k] for k in MDH_KEYS],
                                                                 f"chain[{i}].{{}}", MDH_KEYS)))}
                 for i, j in enumerate(self.chain)]
        limits = tuple(_limit_values(j, i, self.coupling_joint, g, problems) for i, j in enumerate(self.chain))
        rates = tuple(_rate_limit_values(j, i, self.coupling_joint, g, problems) for i, j in enumerate(self.chain))
        body_values = [g.body(i, b, f"links[{i}]") for i, b in enumerate(self.links)]
        plat = g.body("platform", self.platform, "platform")
        if links is not None:
            links = list(links) if isinstance(links, (list, tuple)) else None
            if links is None or len(links) > len(body_values):
                problems.append(f"links: expected a list of at most {len(body_values)} overrides")
            else:
                body_values = [_override_body(b, o, f"links[{i}]", problems) if o is not None else b
                               for i, (b, o) in enumerate(zip(body_values, links + [None] * len(body_values)))]
        if platform is not None:
            plat = _override_body(plat, platform, "platform", problems)
        legs = [self._leg_values(i, leg, g) for i, leg in enumerate(self.legs)]
        grav = g.array("gravity", self.gravity, "gravity[{}]")
        if gravity is not None:
            grav = _read_only(_vector(gravity, 3, "gravity", problems, grav))
        home_p = g.array("home.position", self.home_position, "home.position[{}]")
        home_r = g.rotation("home.euler", self.home_euler, "home.euler[{}]")
        if not problems:
            for i, b in enumerate(body_values):
                problems += g.body_problems(b, f"links[{i}]")
            for i, leg in enumerate(legs):
                for k, b in enumerate(leg.links or ()):
                    problems += g.body_problems(b, f"legs[{i}].links[{k}]")
            problems += g.body_problems(plat, "platform")
        if problems:
            raise DefinitionError(problems, self.source)
        return Values(consts, chain, body_values, plat, legs, grav, home_p, home_r, limits, rates)

    def _merged_constants(self, constants):
        """The definition's constants with the overrides (DefinitionError naming each bad one)."""
        consts = dict(self.constants)
        problems = []
        if constants is not None and not isinstance(constants, dict):
            problems.append(f"constants: expected a mapping of names to numbers, got {type(constants).__name__}")
            constants = {}
        for k, v in (constants or {}).items():
            if k not in consts:
                problems.append(f"constants.{k}: unknown constant (known: {', '.join(consts) or 'none'})")
            elif _number(v) is None:
                problems.append(f"constants.{k}: expected a finite number, got {_brief(v)}")
            else:
                consts[k] = _number(v)
        if problems:
            raise DefinitionError(problems, self.source)
        return consts

    def _leg_values(self, i, leg, g):
        p = f"legs[{i}]"
        own = _own_leg_values(i, leg, self.leg_coupling_joint(i), g)
        return LegValues(**own, base_position=g.array((p, "position"), leg.base_position, p + ".base.position[{}]"),
                         base_rotation=g.rotation((p, "euler"), leg.base_euler, p + ".base.euler[{}]"),
                         coupling=g.array((p, "coupling"), leg.coupling, p + ".coupling[{}]"),
                         active_joint=leg.active_joint, ik_seed=g.literal((p, "seed"), leg.ik_seed),
                         actuator_name=leg.actuator_name,
                         coupling_rotation=None if leg.coupling_euler is None else
                         g.rotation((p, "coupling_euler"), leg.coupling_euler, p + ".coupling_euler[{}]"),
                         friction=None if leg.friction is None else
                         g.array((p, "friction"), leg.friction, p + ".friction.{}", FRICTION_KINDS))


class _ValueGroups:
    """The expression groups of one :meth:`RobotDefinition.values` call (a chain row, a body, a leg's
    base position, ...). Each group's last result is kept on the definition with the bits of the
    constants it reads: a group whose constants are unchanged (a design that sweeps other
    constants, the literal parts) is not evaluated, converted or validated again. The kept results
    are the same numbers a fresh evaluation gives (same code, same inputs); groups with a problem
    are never kept. One entry per group bounds the memory; concurrent calls at worst evaluate twice.
    """

    def __init__(self, definition, consts, problems):
        memo = definition.derived_cache()
        self.memo, self.consts, self.problems, self.euler = memo, consts, problems, definition.euler

    def _cached(self, tag, exprs):
        """(key, kept value or None) of group ``tag``: the key packs the bits of the constants it reads."""
        names = self.memo.get(("names", tag))
        if names is None:
            names = sorted(set().union(*(e.names for e in exprs)))
            self.memo[("names", tag)] = names
        key = struct.pack(f"{len(names)}d", *(self.consts.get(n, math.nan) for n in names))
        kept = self.memo.get(tag)
        return key, (kept[1] if kept is not None and kept[0] == key else None)

    def _group(self, tag, exprs, path, build, labels=None):
        key, value = self._cached(tag, exprs)
        if value is None:
            before = len(self.problems)
            value = build([self.ev(e, path.format(labels[k] if labels else k)) for k, e in enumerate(exprs)])
            if len(self.problems) == before:
                self.memo[tag] = (key, value)
        return value

    def ev(self, expr, path):
        try:
            return expr.evaluate(self.consts)
        except expressions.ExpressionError as exc:
            self.problems.append(f"{path}: {exc}")
            return 0.0

    def numbers(self, tag, exprs, path, labels=None):
        return self._group(tag, exprs, path, tuple, labels)

    def array(self, tag, exprs, path, labels=None):
        return self._group(tag, exprs, path, lambda v: _read_only(np.array(v, dtype=float)), labels)

    def literal(self, tag, numbers):
        return self._group(tag, (), "", lambda _: _read_only(np.array(numbers, dtype=float)))

    def rotation(self, tag, exprs, path):
        return self._group((tag, "R"), exprs, path, lambda v: _read_only(euler_to_matrix(v, self.euler)))

    def body(self, tag, body, path):
        exprs = (body.mass,) + tuple(body.com) + tuple(body.inertia)
        return self._group(("body", tag), exprs, path + ".{}", lambda v: BodyValues(
            mass=v[0], com=_read_only(np.array(v[1:4])), inertia=_read_only(_inertia_matrix(v[4:10]))), _BODY_KEYS)

    def body_problems(self, b, path):
        """_check_body of ``b``, kept per path with the bits of its mass and inertia."""
        try:
            key = struct.pack("10d", b.mass, *np.ravel(b.inertia))
        except (struct.error, TypeError):      # a BodyValues given as an override that is not 1 + 3x3 numbers
            return _check_body(b, path)
        kept = self.memo.get(("check", path))
        if kept is not None and kept[0] == key:
            return list(kept[1])
        problems = _check_body(b, path)
        self.memo[("check", path)] = (key, tuple(problems))
        return problems


def _structure_rows(chain):
    """The structure of chain rows: joint types and literal MDH entries (expressions are values)."""
    return [{"type": j.type, **{k: (j.mdh[k].canonical() if j.mdh[k].is_literal else "<value>") for k in MDH_KEYS}}
            for j in chain]


def _own_leg_structure(leg):
    """What a leg's own chain / coupling joint / links add to the structure (empty when it has none)."""
    out = {}
    if leg.chain is not None:
        out["chain"] = _structure_rows(leg.chain)
    if leg.coupling_joint is not None:
        out["coupling_joint"] = leg.coupling_joint
    if leg.links is not None:
        out["links"] = len(leg.links)      # its own link parameters (their numbers are values)
    return out


def _own_leg_values(i, leg, coupling_joint, g):
    """LegValues fields of leg ``i``'s own chain rows, links, limits and rate limits (None when shared)."""
    p = f"legs[{i}]"
    out = {"chain": None, "links": None, "limits": None, "rate_limits": None}
    if leg.chain is not None:
        out["chain"] = [{"type": j.type, **dict(zip(MDH_KEYS, g.numbers((p, "chain", r), [j.mdh[k] for k in MDH_KEYS],
                                                                        f"{p}.chain[{r}].{{}}", MDH_KEYS)))}
                        for r, j in enumerate(leg.chain)]
        out["limits"] = tuple(_limit_values(j, r, coupling_joint, g, g.problems, p + ".")
                              for r, j in enumerate(leg.chain))
        out["rate_limits"] = tuple(_rate_limit_values(j, r, coupling_joint, g, g.problems, p + ".")
                                   for r, j in enumerate(leg.chain))
    if leg.links is not None:
        out["links"] = [g.body((p, k), b, f"{p}.links[{k}]") for k, b in enumerate(leg.links)]
    return out


_BODY_KEYS = ["mass"] + [f"com[{k}]" for k in range(3)] + [f"inertia[{k}]" for k in range(6)]


def _read_only(a):
    a.flags.writeable = False
    return a


def _limit_values(joint, i, coupling_joint, groups, problems, prefix=""):
    """(lo, hi) floats of chain row i's optional ``limits``, or None (``prefix``: ``legs[k].`` of a leg's own chain)."""
    if joint.limits is None:
        return None
    if i >= coupling_joint - 1:
        problems.append(f"{prefix}chain[{i}].limits: limits on the coupling joint and the rows after it are not "
                        f"supported (their angles are not computed); limit the leg joints 1 .. {coupling_joint - 1}")
        return None
    tag = ("limits", i) if not prefix else (prefix, "limits", i)
    lo, hi = groups.numbers(tag, joint.limits, f"{prefix}chain[{i}].limits[{{}}]")
    if not lo < hi:
        problems.append(f"{prefix}chain[{i}].limits: the lower limit {lo:.6g} must be below the upper limit {hi:.6g}")
    return (lo, hi)


def _rate_limit_values(joint, i, coupling_joint, groups, problems, prefix=""):
    """{key: positive float} of chain row i's optional effort_limit / velocity_limit."""
    given = [(k, getattr(joint, k)) for k in RATE_LIMIT_KEYS if getattr(joint, k) is not None]
    if given and i >= coupling_joint - 1:
        problems.append(f"{prefix}chain[{i}].{given[0][0]}: limits on the coupling joint and the rows after it are "
                        f"not supported (they carry no effort); limit the leg joints 1 .. {coupling_joint - 1}")
        return {}
    out = {}
    for k, expr in given:
        (value,) = groups.numbers((k, i) if not prefix else (prefix, k, i), (expr,), f"{prefix}chain[{i}].{k}")
        if not value > 0:
            problems.append(f"{prefix}chain[{i}].{k}: expected a positive bound, got {value:.6g}")
        out[k] = value
    return out


def _sha256(obj):
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _number(v):
    """float(v) for a finite real number (not bool), else None."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating, np.integer)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _brief(v):
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def _vector(v, n, path, problems, default):
    try:
        a = [_number(x) for x in np.asarray(v, dtype=object).ravel()] if np.ndim(v) else [None]
    except Exception:  # noqa: BLE001 - anything that is not a list of numbers
        a = [None]
    if len(a) != n or any(x is None for x in a):
        problems.append(f"{path}: expected {n} finite numbers, got {_brief(v)}")
        return default
    return np.array(a, dtype=float)


def _inertia_matrix(i6):
    xx, yy, zz, xy, xz, yz = i6
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)


def _override_body(b, o, path, problems):
    """Apply a {mass, com, inertia} override (or a whole BodyValues) to ``b``."""
    if isinstance(o, BodyValues):
        return o
    if not isinstance(o, dict):
        problems.append(f"{path}: expected a mapping with mass, com and/or inertia, got {_brief(o)}")
        return b
    for k in sorted(set(o) - {"mass", "com", "inertia"}, key=str):
        problems.append(f"{path}.{k}: unknown key (allowed: mass, com, inertia)")
    mass = b.mass
    if "mass" in o:
        mass = _number(o["mass"])
        if mass is None:
            problems.append(f"{path}.mass: expected a finite number, got {_brief(o['mass'])}")
            mass = b.mass
    com = _vector(o["com"], 3, f"{path}.com", problems, b.com) if "com" in o else b.com
    inertia = b.inertia
    if "inertia" in o:
        if np.shape(o["inertia"]) == (3, 3):
            m = _vector(o["inertia"], 9, f"{path}.inertia", problems, None)
            if m is not None:
                inertia = m.reshape(3, 3)
                if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, abs(inertia).max())):
                    problems.append(f"{path}.inertia: the 3x3 inertia matrix is not symmetric")
                inertia = 0.5 * (inertia + inertia.T)
        else:
            i6 = _vector(o["inertia"], 6, f"{path}.inertia", problems, None)
            inertia = _inertia_matrix(i6) if i6 is not None else b.inertia
    return BodyValues(mass, com, inertia)


def _check_body(b, path):
    problems = []
    if not b.mass > 0:
        problems.append(f"{path}.mass: must be > 0, got {b.mass}")
    eig = np.linalg.eigvalsh(b.inertia)
    if eig[0] <= 0:
        problems.append(f"{path}.inertia: not positive definite (principal moments {np.round(eig, 9).tolist()})")
    else:
        tol = 1e-12 * eig.sum()
        if eig[0] + eig[1] < eig[2] - tol:
            problems.append(f"{path}.inertia: violates the triangle inequality "
                            f"(principal moments {np.round(eig, 9).tolist()}: "
                            f"{eig[0]:.6g} + {eig[1]:.6g} < {eig[2]:.6g})")
    return problems

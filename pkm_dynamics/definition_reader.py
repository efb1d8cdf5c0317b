"""Validation of robot definitions (used by :mod:`pkm_dynamics.definition`; no public API here).

Walks the YAML tree and collects *every* problem as ``key.path: message`` before raising one
:class:`DefinitionError`: unknown/missing keys, wrong types, expressions (safe parser only),
chain/leg consistency, the method restriction, masses and inertias, duplicate YAML keys.
Values are evaluated even when the structure has problems, so one report lists everything.
"""

import keyword
import math
import re
import reprlib

import numpy as np
import yaml

from . import expressions
from .definition import DOF_SETS, MDH_KEYS, Body, Joint, Leg, RobotDefinition
from .errors import DefinitionError
from .rotations import EULER_CONVENTIONS

_TOP_REQUIRED = ("name", "platform_dof", "chain", "coupling_joint", "links", "platform", "legs", "home")
_TOP_OPTIONAL = ("description", "euler", "gravity", "constants")
_NAME = re.compile(r"^[A-Za-z0-9_]+$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_RESERVED = {"pi"} | set(expressions.FUNCTIONS)


_SHOW = reprlib.Repr()
_SHOW.maxstring, _SHOW.maxother, _SHOW.maxlist, _SHOW.maxdict, _SHOW.maxlevel = 40, 40, 6, 4, 2


def _show(v, limit=100):
    """A short repr of a (possibly huge or recursive) YAML value for a message."""
    r = _SHOW.repr(v)
    return r if len(r) <= limit else r[:limit - 3] + "..."


def _is_number(v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


class _Reader:
    """Collects problems while walking the YAML tree."""

    def __init__(self, constants=(), bad_constants=()):
        self.problems = []
        self.constants = set(constants)
        self.bad_constants = set(bad_constants)
        self.tainted = set()        # paths whose expressions use an invalid constant

    def err(self, path, msg):
        self.problems.append(f"{path}: {msg}")

    def keys(self, obj, path, required, optional=()):
        if not isinstance(obj, dict):
            self.err(path or "<top>", f"expected a mapping, got {type(obj).__name__} {_show(obj)}")
            return False
        allowed = tuple(required) + tuple(optional)
        for k in obj:
            if k not in allowed:
                self.err(f"{path}.{k}" if path else str(k), f"unknown key (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in obj:
                self.err(f"{path}.{k}" if path else k, "missing required key")
        return True

    def expr(self, value, path):
        try:
            e = expressions.parse(value, self.constants)
        except expressions.ExpressionError as exc:
            self.err(path, str(exc))
            return expressions.parse(0)
        if e.names & self.bad_constants:
            self.tainted.add(path)
        return e

    def vector(self, value, path, n=3):
        if not isinstance(value, list) or len(value) != n:
            self.err(path, f"expected a list of {n} numbers or expressions, got {_show(value)}")
            return tuple(expressions.parse(0) for _ in range(n))
        return tuple(self.expr(v, f"{path}[{k}]") for k, v in enumerate(value))

    def integer(self, value, path):
        if isinstance(value, bool) or not isinstance(value, int):
            self.err(path, f"expected an integer, got {_show(value)}")
            return None
        return value

    def body(self, obj, path):
        one, zero = expressions.parse(1), expressions.parse(0)
        if not self.keys(obj, path, ("mass", "com", "inertia")):
            return Body(one, (zero,) * 3, (one,) * 3 + (zero,) * 3)
        return Body(self.expr(obj["mass"], f"{path}.mass") if "mass" in obj else one,
                    self.vector(obj.get("com", [0, 0, 0]), f"{path}.com"),
                    self.vector(obj.get("inertia", [1, 1, 1, 0, 0, 0]), f"{path}.inertia", 6))


_FLOAT_12 = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads YAML 1.2 floats such as ``1e-3`` as numbers (PyYAML wants ``1.0e-3``)."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def parse_yaml(text, source):
    """YAML text -> (data, problems found while parsing, e.g. duplicate keys); raises on bad syntax."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        problems = _duplicate_keys(node, "", set(), 0) if node is not None else []
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = getattr(exc, "problem", None) or str(exc)
        context = getattr(exc, "context", None)
        what = f"{what} ({context})" if context else what
        raise DefinitionError([f"not valid YAML{where}: " + " ".join(str(what).split())], source) from None
    except RecursionError:
        raise DefinitionError(["not valid YAML: nested too deeply"], source) from None
    finally:
        loader.dispose()
    if data is None:
        raise DefinitionError(["<top>: the file is empty (expected a mapping with the keys of "
                               "robot-definition.md)"], source)
    return data, problems


def _duplicate_keys(node, path, seen_nodes, depth):
    """'path.key: duplicate key ...' for every key that appears twice in one mapping."""
    if id(node) in seen_nodes or depth > 50:
        return []
    seen_nodes.add(id(node))
    out = []
    if isinstance(node, yaml.MappingNode):
        first = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key, line = (key_node.tag, key_node.value), key_node.start_mark.line + 1
            sub = f"{path}.{key_node.value}" if path else key_node.value
            if key in first:
                out.append(f"{sub}: duplicate key at line {line}, column {key_node.start_mark.column + 1} "
                           f"(first at line {first[key]}; YAML would silently keep the last)")
            else:
                first[key] = line
            out += _duplicate_keys(value_node, sub, seen_nodes, depth + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            out += _duplicate_keys(item, f"{path}[{i}]", seen_nodes, depth + 1)
    return out


def _overlaps(path, reported):
    return any(q == path or q.startswith(path + ".") or q.startswith(path + "[") or
               path.startswith(q + ".") or path.startswith(q + "[") for q in reported)


def read_definition(data, source="<definition>", _preliminary=()):
    """Validate a parsed definition (a dict); raises DefinitionError listing every problem."""
    pre = _Reader()
    pre.problems += list(_preliminary)
    if not pre.keys(data, "", _TOP_REQUIRED, _TOP_OPTIONAL):
        raise DefinitionError(pre.problems, source)
    constants, bad = {}, set()
    raw_consts = data.get("constants", {})
    if raw_consts is None:
        raw_consts = {}
    if not isinstance(raw_consts, dict):
        pre.err("constants", f"expected a mapping of names to numbers, got {_show(raw_consts)}")
        raw_consts = {}
    for k, v in raw_consts.items():
        if not isinstance(k, str) or not _IDENT.match(k) or k in _RESERVED or keyword.iskeyword(k):
            pre.err(f"constants.{k}", "not a valid constant name (an identifier that is not a Python keyword, "
                    "pi or a function name)")
            continue
        if isinstance(v, str):
            pre.err(f"constants.{k}", f"constants are named numbers, got the expression {_show(v)} (write the "
                    f"number, or write the expression where '{k}' is used)")
            bad.add(k)
        elif not _is_number(v):
            pre.err(f"constants.{k}", f"expected a finite number, got {_show(v)}")
            bad.add(k)
        constants[k] = float(v) if k not in bad else 1.0
    r = _Reader(constants, bad)
    r.problems = pre.problems

    name = data.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        r.err("name", f"expected [A-Za-z0-9_]+, got {_show(name)}")
        name = "invalid"
    description = data.get("description", "")
    if not isinstance(description, str):
        r.err("description", f"expected a string, got {_show(description)}")
        description = ""
    dof = data.get("platform_dof")
    dof_t = tuple(dof) if isinstance(dof, list) and all(isinstance(c, str) for c in dof) else None
    dof_ok = dof_t in DOF_SETS
    if not dof_ok and "platform_dof" in data:
        r.err("platform_dof", f"expected one of {[list(k) for k in DOF_SETS]}, got {_show(dof)}")
    if not dof_ok:
        dof_t = ("x", "y", "z", "rx", "ry", "rz")
    euler = data.get("euler", "xyz")
    if not isinstance(euler, str) or euler not in EULER_CONVENTIONS:
        r.err("euler", f"expected one of {', '.join(EULER_CONVENTIONS)}, got {_show(euler)}")
        euler = "xyz"
    gravity = r.vector(data.get("gravity", [0, 0, -9.81]), "gravity")

    chain = []
    raw_chain = data.get("chain")
    if not isinstance(raw_chain, list) or not raw_chain:
        r.err("chain", f"expected a non-empty list of joint rows, got {_show(raw_chain)}")
        raw_chain = []
    for i, row in enumerate(raw_chain):
        p = f"chain[{i}]"
        if not r.keys(row, p, ("type",), MDH_KEYS + ("limits",)):
            chain.append(Joint("R", {k: expressions.parse(0) for k in MDH_KEYS}))
            continue
        jtype = row.get("type", "R")
        if jtype not in ("R", "P"):
            r.err(f"{p}.type", f"expected 'R' or 'P', got {_show(jtype)}")
            jtype = "R"
        limits = r.vector(row["limits"], f"{p}.limits", 2) if "limits" in row else None   # optional (runtime)
        chain.append(Joint(jtype, {k: r.expr(row.get(k, 0), f"{p}.{k}") for k in MDH_KEYS}, limits))

    cj = r.integer(data.get("coupling_joint"), "coupling_joint") if "coupling_joint" in data else None
    if cj is not None and chain and not 2 <= cj <= len(chain):
        r.err("coupling_joint", f"must be between 2 and the number of chain rows ({len(chain)}), got {cj}")
        cj = None
    if cj is not None and chain and chain[cj - 1].type != "R" and isinstance(raw_chain[cj - 1], dict) \
            and raw_chain[cj - 1].get("type") in ("R", "P"):
        r.err(f"chain[{cj - 1}].type", f"the coupling joint (joint {cj}) must be revolute (R; universal and "
              "spherical couplings are written as consecutive R rows)")
    n_t = sum(1 for c in dof_t if c in ("x", "y", "z"))
    if cj is not None and dof_ok and cj - 1 != n_t:
        r.err("coupling_joint", f"method restriction (seed §5.5.1): the leg has {cj - 1} joint(s) before the "
              f"coupling joint but the platform has {n_t} translational DOF ({', '.join(dof_t)}); the leg "
              "Jacobian of the coupling point must be square")

    links = []
    raw_links = data.get("links")
    if not isinstance(raw_links, list):
        r.err("links", f"expected a list of bodies, got {_show(raw_links)}")
        raw_links = None
    if cj is not None and raw_links is not None and len(raw_links) != cj - 1:
        r.err("links", f"expected coupling_joint-1 = {cj - 1} bodies (links 1 .. {cj - 1}), got {len(raw_links)}")
    for i, b in enumerate(raw_links or []):
        links.append(r.body(b, f"links[{i}]"))
    platform = r.body(data.get("platform"), "platform")

    legs = []
    raw_legs = data.get("legs")
    if not isinstance(raw_legs, list):
        r.err("legs", f"expected a list of legs, got {_show(raw_legs)}")
        raw_legs = None
    if dof_ok and raw_legs is not None and len(raw_legs) != len(dof_t):
        r.err("legs", f"the platform has {len(dof_t)} DOF ({', '.join(dof_t)}), so it needs {len(dof_t)} "
              f"actuated legs, got {len(raw_legs)}")
    zero3 = tuple(expressions.parse(0) for _ in range(3))
    for i, leg in enumerate(raw_legs or []):
        p = f"legs[{i}]"
        if not r.keys(leg, p, ("base", "coupling", "active_joint", "ik_seed"), ("actuator_name",)):
            legs.append(Leg(zero3, zero3, zero3, 1, (), f"leg{i + 1}"))
            continue
        bp = be = zero3
        if "base" in leg and r.keys(leg["base"], f"{p}.base", ("position", "euler")):
            bp = r.vector(leg["base"].get("position", [0, 0, 0]), f"{p}.base.position")
            be = r.vector(leg["base"].get("euler", [0, 0, 0]), f"{p}.base.euler")
        coupling = r.vector(leg["coupling"], f"{p}.coupling") if "coupling" in leg else zero3
        aj = r.integer(leg["active_joint"], f"{p}.active_joint") if "active_joint" in leg else None
        if aj is not None and cj is not None and not 1 <= aj < cj:
            r.err(f"{p}.active_joint", f"the actuated joint must be a leg joint before the coupling joint "
                  f"{cj} (1 .. {cj - 1}), got {aj}")
        seed = leg.get("ik_seed", [])
        if not isinstance(seed, list) or not all(_is_number(s) for s in seed):
            r.err(f"{p}.ik_seed", f"expected a list of numbers, got {_show(seed)}")
            seed = []
        elif cj is not None and "ik_seed" in leg and len(seed) != cj - 1:
            r.err(f"{p}.ik_seed", f"expected coupling_joint-1 = {cj - 1} numbers (joints 1 .. {cj - 1}), "
                  f"got {len(seed)}")
        aname = leg.get("actuator_name", f"leg{i + 1}_q{aj}" if aj is not None else f"leg{i + 1}")
        if not isinstance(aname, str) or not _IDENT.match(aname):
            r.err(f"{p}.actuator_name", f"expected a name [A-Za-z_][A-Za-z0-9_]*, got {_show(aname)}")
            aname = f"leg{i + 1}"
        legs.append(Leg(bp, be, coupling, aj or 1, tuple(float(s) for s in seed), aname))
    first = {}
    for i, leg in enumerate(legs):
        if leg.actuator_name in first:
            r.err(f"legs[{i}].actuator_name", f"duplicate actuator name '{leg.actuator_name}' (already used by "
                  f"legs[{first[leg.actuator_name]}])")
        first.setdefault(leg.actuator_name, i)

    hp = he = zero3
    home = data.get("home")
    if "home" in data and r.keys(home, "home", ("position", "euler")):
        hp = r.vector(home.get("position", [0, 0, 0]), "home.position")
        he = r.vector(home.get("euler", [0, 0, 0]), "home.euler")

    d = RobotDefinition(name, description, dof_t, euler, gravity, constants, tuple(chain), cj or len(chain),
                        tuple(links), platform, tuple(legs), hp, he, source)
    # Evaluate every value (expressions, masses, inertias) even when the structure has problems, so
    # that one report lists everything; skip findings at paths already reported or built on a bad constant.
    reported = {q.split(": ", 1)[0] for q in r.problems} | r.tainted
    try:
        values = d.values()
    except DefinitionError as exc:
        r.problems += [q for q in exc.problems if not _overlaps(q.split(": ", 1)[0], reported)]
    else:
        if not _overlaps("home.euler", reported):
            r.problems += _check_home(dof_t, values.home_rotation)
    if r.problems:
        raise DefinitionError(r.problems, source)
    return d


def _check_home(dof, rotation):
    """The reduced-DOF rule for ``home``: no rotation about the axes that are not free."""
    free = {c for c in dof if c.startswith("r")}
    if free == {"rx", "ry", "rz"}:
        return []
    if not free:
        bad = np.abs(rotation - np.eye(3)).max()
        what = "cannot rotate, so home must be without rotation"
    else:
        bad = np.abs(rotation[2] - [0.0, 0.0, 1.0]).max()
        what = "can only rotate about z, but home also rotates about x/y"
    if bad > 1e-9:
        return [f"home.euler: the platform ({', '.join(dof)}) {what} (deviation {bad:.3g})"]
    return []

"""Validation of robot definitions (used by :mod:`pkm_dynamics.definition.robot`; no public API here).

Walks the YAML tree and collects *every* problem as ``key.path: message (line L, column C)``
before raising one :class:`DefinitionError`: unknown/missing keys, wrong types, expressions (safe
parser only), chain/leg consistency, the method restriction, masses and inertias, duplicate keys.
Values are evaluated even when the structure has problems, so one report lists everything.

Messages never quote the file's text (it may be any file a user or a request points at): values
are described by their type and size, keys are shown as short escaped excerpts. The YAML dialect
(docs/robot-definition.md, "YAML dialect") is plain YAML 1.2: no tags, no YAML 1.1 octal,
sexagesimal, yes/no booleans or timestamps, bounded size, nesting and node count.
"""

import keyword
import math
import os
import re
import stat

import numpy as np
import yaml

from pkm_dynamics.core.checks import actuation_problem, dependent_torsion
from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.core.rotations import EULER_CONVENTIONS
from pkm_dynamics.definition import expressions
from pkm_dynamics.definition.robot import (Body, DOF_SETS, FRICTION_KINDS, Joint, Leg, MDH_KEYS, RATE_LIMIT_KEYS,
                                           RobotDefinition)

MAX_DEFINITION_BYTES = 1_000_000   # refused before parsing (file or text)
MAX_YAML_NODES = 5_000            # scalars, lists, mappings and aliases (a shipped robot has < 500)
MAX_YAML_DEPTH = 32               # nesting of lists/mappings (the format needs 4)
MAX_INT_DIGITS = 30               # longer integer literals are a mistake (and slow to convert)

_TOP_REQUIRED = ("name", "platform_dof", "chain", "coupling_joint", "links", "platform", "legs", "home")
_TOP_OPTIONAL = ("description", "euler", "gravity", "constants")
_NAME = re.compile(r"^[A-Za-z0-9_]+$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_]{1,20}$")
_RESERVED = {"pi"} | set(expressions.FUNCTIONS)


def _kind(v, numbers=True):
    """What a YAML value is, without its text: 'a string (12 characters)', 'a list of 3 items', 0.5."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        text = repr(v) if not isinstance(v, int) or abs(v) < 10 ** 20 else ""
        return text if numbers and text and len(text) <= 24 else f"a number ({type(v).__name__})"
    if isinstance(v, str):
        return f"a string ({len(v)} character{'s' if len(v) != 1 else ''})"
    if isinstance(v, list):
        return f"a list of {len(v)} item{'s' if len(v) != 1 else ''}"
    if isinstance(v, dict):
        return f"a mapping of {len(v)} key{'s' if len(v) != 1 else ''}"
    return f"a {type(v).__name__}"


def _key(k):
    """A key as a key-path component: itself if short and plain (a typo of a key name), else only
    its length (a long or odd key is file text, e.g. a token in a config file)."""
    k = k if isinstance(k, str) else str(k) if isinstance(k, (int, float, bool)) or k is None else type(k).__name__
    return k if _PLAIN_KEY.match(k) else f"<key of {len(k)} characters>"


def _sub(path, k):
    return f"{path}.{_key(k)}" if path else _key(k)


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
        # the shared chain (rows, raw rows, coupling joint, DOF, DOF valid, full frame) and number of
        # shared links: the defaults of a leg's own keys (asymmetric PKMs)
        self.shared_structure, self.n_shared_links = ((), [], None, (), False, False), None

    def err(self, path, msg):
        if f"{path}: missing required key" not in self.problems:    # one finding per missing key
            self.problems.append(f"{path}: {msg}")

    def keys(self, obj, path, required, optional=()):
        if not isinstance(obj, dict):
            self.err(path or "<top>", f"expected a mapping, got {_kind(obj, numbers=bool(path))}")
            return False
        allowed = tuple(required) + tuple(optional)
        unknown = [k for k in obj if k not in allowed]
        if not path and unknown and not any(k in obj for k in required):
            self.err("<top>", f"not a robot definition: none of the required keys ({', '.join(required)}) is "
                     f"there, {len(unknown)} other key(s)")
            return False
        for n, k in enumerate(unknown):
            self.err(_sub(path, k), "unknown key" + (f" (allowed: {', '.join(allowed)})" if n == 0 else ""))
        for k in required:
            if k not in obj:
                self.err(_sub(path, k), "missing required key")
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
            self.err(path, f"expected a list of {n} numbers or expressions, got {_kind(value)}")
            return tuple(expressions.parse(0) for _ in range(n))
        return tuple(self.expr(v, f"{path}[{k}]") for k, v in enumerate(value))

    def integer(self, value, path):
        if isinstance(value, bool) or not isinstance(value, int):
            self.err(path, f"expected an integer, got {_kind(value)}")
            return None
        return value

    def body(self, obj, path):
        one, zero = expressions.parse(1), expressions.parse(0)
        if not self.keys(obj, path, ("mass", "com", "inertia")):
            return Body(one, (zero,) * 3, (one,) * 3 + (zero,) * 3)
        return Body(self.expr(obj["mass"], f"{path}.mass") if "mass" in obj else one,
                    self.vector(obj.get("com", [0, 0, 0]), f"{path}.com"),
                    self.vector(obj.get("inertia", [1, 1, 1, 0, 0, 0]), f"{path}.inertia", 6))


_INT_12 = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$")
_FLOAT_12 = re.compile(r"""^(?:[-+]?(?:(?:\.[0-9]+|[0-9]+\.[0-9]*)(?:[eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+)
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)
_BOOL_12 = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL_12 = re.compile(r"^(?:~|null|Null|NULL|)$")
_TAG = "tag:yaml.org,2002:"
_SCALAR_FORMS = {_TAG + "int": (_INT_12, "an integer"), _TAG + "float": (_FLOAT_12, "a number"),
                 _TAG + "bool": (_BOOL_12, "true or false"), _TAG + "null": (_NULL_12, "null")}
_ALLOWED_TAGS = {_TAG + "str", _TAG + "seq", _TAG + "map"} | set(_SCALAR_FORMS)


class _Loader(yaml.SafeLoader):
    """SafeLoader reading the YAML 1.2 core schema (no 1.1 octal, sexagesimal, yes/no, timestamps:
    those stay strings), with a bound on the number of nodes and on their nesting."""

    yaml_implicit_resolvers = {}

    def __init__(self, text, source):
        super().__init__(text)
        self.source, self.node_count, self.depth = source, 0, 0

    def compose_node(self, parent, index):
        self.node_count += 1
        self.depth += 1
        try:
            if self.node_count > MAX_YAML_NODES or self.depth > MAX_YAML_DEPTH:
                mark = self.peek_event().start_mark
                what = (f"more than {MAX_YAML_NODES} YAML nodes" if self.node_count > MAX_YAML_NODES
                        else f"nested more than {MAX_YAML_DEPTH} levels deep")
                raise DefinitionError([f"too large: {what} (line {mark.line + 1}, column {mark.column + 1})"],
                                      self.source)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


for _tag, _pattern, _first in ((_TAG + "bool", _BOOL_12, "tTfF"), (_TAG + "null", _NULL_12, ["~", "n", "N", ""]),
                               (_TAG + "int", _INT_12, "-+0123456789"), (_TAG + "float", _FLOAT_12, "-+0123456789."),
                               (_TAG + "merge", re.compile(r"^(?:<<)$"), "<")):
    _Loader.add_implicit_resolver(_tag, _pattern, list(_first))


def _yaml_problem(exc, text):
    """A PyYAML error as 'not valid YAML at line L, column C: what' without the file's text."""
    mark = getattr(exc, "problem_mark", None)
    if isinstance(exc, yaml.reader.ReaderError):
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        return (f"not valid YAML at line {line}, column {column}: control or non-printable character "
                f"U+{exc.character:04X} (YAML allows tab, newline and printable text)"
                if isinstance(exc.character, int) else f"not valid YAML at line {line}, column {column}")
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    what = getattr(exc, "problem", None) or "syntax error"
    context = getattr(exc, "context", None)
    what = f"{what} ({context})" if context else what
    # PyYAML quotes anchors, tag handles and characters of the file: keep token names ('<block end>')
    # and single characters only
    what = re.sub(r"'(?!<)[^']{3,}'|\"[^\"]{3,}\"", "'...'", " ".join(str(what).split()))
    return f"not valid YAML{where}: {what}"


def parse_yaml(text, source):
    """YAML text -> (data, problems found while parsing, {key path: (line, column)}).

    Raises DefinitionError on bad syntax, tags, YAML 1.1-only scalars and size limits."""
    try:
        loader = _Loader(text, source)
    except yaml.YAMLError as exc:                    # the reader checks every character first
        raise DefinitionError([_yaml_problem(exc, text)], source) from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise DefinitionError(["<top>: the file is empty (expected a mapping with the keys of "
                                   "robot-definition.md)"], source)
        marks, problems, fatal = {}, [], []
        _walk(node, "", set(), marks, problems, fatal)
        if fatal:
            raise DefinitionError(fatal + problems, source)
        data = loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise DefinitionError([_yaml_problem(exc, text)], source) from None
    except RecursionError:
        raise DefinitionError(["not valid YAML: nested too deeply"], source) from None
    finally:
        loader.dispose()
    return data, problems, marks


def _at(node):
    return f"line {node.start_mark.line + 1}, column {node.start_mark.column + 1}"


def _walk(node, path, seen_nodes, marks, problems, fatal):
    """Record key-path positions; duplicate keys into ``problems``; bad tags/scalars into ``fatal``."""
    if id(node) in seen_nodes:
        return
    seen_nodes.add(id(node))
    marks.setdefault(path or "<top>", (node.start_mark.line + 1, node.start_mark.column + 1))
    if node.tag not in _ALLOWED_TAGS and not (node.tag == _TAG + "merge" and isinstance(node, yaml.ScalarNode)):
        fatal.append(f"{path or '<top>'}: YAML tag not supported at {_at(node)} (plain YAML only: numbers, "
                     "strings, lists, mappings)")
        return
    if isinstance(node, yaml.ScalarNode):
        form = _SCALAR_FORMS.get(node.tag)
        if form and not form[0].match(node.value):
            fatal.append(f"{path or '<top>'}: a value tagged as {form[1]} is not {form[1]} at {_at(node)}")
        elif node.tag == _TAG + "int" and len(node.value.lstrip("+-")) > MAX_INT_DIGITS:
            fatal.append(f"{path or '<top>'}: integer of {len(node.value.lstrip('+-'))} digits at {_at(node)} "
                         f"(at most {MAX_INT_DIGITS})")
    elif isinstance(node, yaml.MappingNode):
        first = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                fatal.append(f"{path or '<top>'}: a key that is a list or mapping at {_at(key_node)}")
                continue
            _walk(key_node, path, seen_nodes, {}, problems, fatal)     # tags and scalar forms of the key
            if key_node.tag == _TAG + "merge":
                _walk(value_node, path, seen_nodes, {}, problems, fatal)
                continue
            key, sub = (key_node.tag, key_node.value), _sub(path, key_node.value)
            if key in first:
                problems.append(f"{sub}: duplicate key at {_at(key_node)} (first at line {first[key]}; YAML "
                                "would silently keep the last)")
            else:
                first[key] = key_node.start_mark.line + 1
            marks.setdefault(sub, (key_node.start_mark.line + 1, key_node.start_mark.column + 1))
            _walk(value_node, sub, seen_nodes, marks, problems, fatal)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, f"{path}[{i}]", seen_nodes, marks, problems, fatal)


def _located(problems, marks):
    """Append '(line L, column C)' of the nearest key path to every problem that has none."""
    out = []
    for p in problems:
        path, _, msg = p.partition(": ")
        where = path
        while where and where not in marks:
            cut = max(where.rfind("."), where.rfind("["))
            where = where[:cut] if cut > 0 else ""
        if where and " at line " not in msg and "(line " not in msg:
            p = f"{path}: {msg[:150]} (line {marks[where][0]}, column {marks[where][1]})"
        out.append(p)
    return out


def check_size(n_bytes, source):
    if n_bytes > MAX_DEFINITION_BYTES:
        raise DefinitionError([f"too large: {n_bytes} bytes (a definition may have at most "
                               f"{MAX_DEFINITION_BYTES} bytes)"], source)


def load_text(text, source="<definition>"):
    """YAML text (str, or UTF-8 bytes) -> RobotDefinition; over MAX_DEFINITION_BYTES is refused
    before parsing. Every problem in one DefinitionError."""
    if isinstance(text, (bytes, bytearray)):
        check_size(len(text), source)
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DefinitionError([f"not UTF-8 text (byte {exc.start})"], source) from None
    if not isinstance(text, str):
        raise DefinitionError([f"expected YAML text, got {_kind(text, numbers=False)}"], source)
    check_size(len(text), source)
    if len(text) * 4 > MAX_DEFINITION_BYTES:           # characters <= bytes <= 4 * characters
        check_size(len(text.encode("utf-8", "surrogatepass")), source)
    data, problems, marks = parse_yaml(text, source)
    return read_definition(data, source, problems, marks)


def load_file(path):
    """A definition file -> RobotDefinition; only regular files of at most MAX_DEFINITION_BYTES."""
    return load_text(read_file_bytes(path), os.fspath(path))


def parse_yaml_bytes(raw, source):
    """UTF-8 YAML bytes of this package's dialect (a definition, a values file) -> (data, problems
    found while parsing, {key path: (line, column)}), with the limits of a definition
    (MAX_DEFINITION_BYTES, UTF-8, nodes, nesting, no tags); DefinitionError naming ``source``."""
    check_size(len(raw), source)
    try:
        text = bytes(raw).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DefinitionError([f"not UTF-8 text (byte {exc.start})"], source) from None
    return parse_yaml(text, source)


def locate_problems(problems, marks):
    """Append '(line L, column C)' of the nearest key path to every problem that has none."""
    return _located(problems, marks)


def describe_value(value):
    """What a YAML value is, without quoting text: 'a string (12 characters)', 'a list of 3 items', 0.5."""
    return _kind(value)


def short_key(key):
    """A key as a key-path component: itself if short and plain, else only its length."""
    return _key(key)


def read_file_bytes(path):
    """The bytes of a regular file of at most MAX_DEFINITION_BYTES (DefinitionError naming it)."""
    source = os.fspath(path)
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise DefinitionError(["not a regular file"], source)
        check_size(st.st_size, source)
        with open(path, "rb") as f:
            raw = f.read(MAX_DEFINITION_BYTES + 1)
    except OSError as exc:
        raise DefinitionError([f"cannot read ({exc.strerror or type(exc).__name__})"], source) from None
    return raw


def _overlaps(path, reported):
    return any(q == path or q.startswith(path + ".") or q.startswith(path + "[") or
               path.startswith(q + ".") or path.startswith(q + "[") for q in reported)


def _read_constants(raw_consts, pre):
    """({name: value}, {names of invalid constants}) of the ``constants`` mapping."""
    constants, bad = {}, set()
    if raw_consts is None:
        raw_consts = {}
    if not isinstance(raw_consts, dict):
        pre.err("constants", f"expected a mapping of names to numbers, got {_kind(raw_consts)}")
        raw_consts = {}
    for k, v in raw_consts.items():
        if not isinstance(k, str) or not _IDENT.match(k) or k in _RESERVED or keyword.iskeyword(k):
            pre.err(_sub("constants", k), "not a valid constant name (an identifier that is not a Python keyword, "
                    "pi or a function name)")
            continue
        if isinstance(v, str):
            pre.err(f"constants.{k}", f"constants are named numbers, got {_kind(v)} (write the number, or "
                    "write the expression where the constant is used)")
            bad.add(k)
        elif not _is_number(v):
            pre.err(f"constants.{k}", f"expected a finite number, got {_kind(v)}")
            bad.add(k)
        constants[k] = float(v) if k not in bad else 1.0
    return constants, bad


def _read_legs(r, raw_legs, dof_t, cj, zero3, n_rows=None):
    """The Leg list of ``legs`` (``dof_t``: the platform DOF when valid; ``cj``: coupling joint or None;
    ``n_rows``: the number of chain rows)."""
    legs = []
    if not isinstance(raw_legs, list):
        r.err("legs", f"expected a list of legs, got {_kind(raw_legs)}")
        raw_legs = None
    for i, leg in enumerate(raw_legs or []):
        p = f"legs[{i}]"
        if not r.keys(leg, p, ("base", "coupling", "active_joint", "ik_seed"),
                      ("actuator_name", "coupling_euler", "friction", "actuator_weights") + _OWN_STRUCTURE_KEYS):
            legs.append(Leg(zero3, zero3, zero3, 1, (), f"leg{i + 1}"))
            continue
        own, n_rows_leg, cj_leg = _read_own_structure(r, leg, p) if set(_OWN_STRUCTURE_KEYS) & set(leg) \
            else ({}, n_rows, cj)
        bp = be = zero3
        if "base" in leg and r.keys(leg["base"], f"{p}.base", ("position", "euler")):
            bp = r.vector(leg["base"].get("position", [0, 0, 0]), f"{p}.base.position")
            be = r.vector(leg["base"].get("euler", [0, 0, 0]), f"{p}.base.euler")
        coupling = r.vector(leg["coupling"], f"{p}.coupling") if "coupling" in leg else zero3
        actives = _read_active_joints(r, leg, p, cj_leg)
        frame = r.vector(leg["coupling_euler"], f"{p}.coupling_euler") if "coupling_euler" in leg else None
        seed = leg.get("ik_seed", [])
        if not isinstance(seed, list) or not all(_is_number(s) for s in seed):
            r.err(f"{p}.ik_seed", f"expected a list of numbers, got {_kind(seed)}")
            seed = []
        elif cj_leg is not None and "ik_seed" in leg and len(seed) != cj_leg - 1 \
                and not (frame and len(seed) == n_rows_leg):
            also = f" or all {n_rows_leg} chain joints" if frame else ""
            r.err(f"{p}.ik_seed", f"expected coupling_joint-1 = {cj_leg - 1} numbers (joints 1 .. {cj_leg - 1}){also}, "
                  f"got {len(seed)}")
        names = _read_actuator_names(r, leg, p, i, actives)
        weights = _read_actuator_weights(r, leg, p, len(actives))
        friction = _read_friction(r, leg["friction"], f"{p}.friction") \
            if "friction" in leg and not (not actives and _passive_refuses(r, leg, p, "friction")) else None
        legs.append(Leg(bp, be, coupling, actives[0] if actives else None, tuple(float(s) for s in seed),
                        names[0] if names else None, frame, friction,
                        active_joints=actives, actuator_names=names, actuator_weights=weights, **own))
    with_frame = [i for i, leg in enumerate(raw_legs or []) if isinstance(leg, dict) and "coupling_euler" in leg]
    if with_frame and len(with_frame) != len(legs):
        k = next(i for i in range(len(legs)) if i not in with_frame)
        r.err(f"legs[{k}].coupling_euler", f"missing: coupling_euler is given on every leg or on none "
              f"(legs[{with_frame[0]}] has it)")
    problem = dof_t and raw_legs is not None and actuation_problem(
        dof_t, len(raw_legs), sum(len(leg.active_joints) for leg in legs))
    if problem:
        r.err("legs", problem)
    first = {}
    for i, leg in enumerate(legs):
        for name in leg.actuator_names:
            if name in first:
                r.err(f"legs[{i}].actuator_name", f"duplicate actuator name (already used by legs[{first[name]}])")
            first.setdefault(name, i)

    return legs


def _read_friction(r, obj, path):
    """The 3 expressions (FRICTION_KINDS, 0 for a kind not given) of a leg's ``friction`` mapping."""
    if not r.keys(obj, path, (), FRICTION_KINDS):
        return None
    return tuple(r.expr(obj[k], f"{path}.{k}") if k in obj else expressions.parse(0) for k in FRICTION_KINDS)


# asymmetric PKMs: keys of a leg that replace the shared ones for that leg
_OWN_STRUCTURE_KEYS = ("chain", "coupling_joint", "links")


def _check_full_frame_legs(r, legs):
    """Full-frame legs of an asymmetric PKM: one chain length and coupling joint (one joint layout)."""
    if not legs or legs[0].coupling_euler is None:
        return
    shapes = [(len(leg.chain) if leg.chain is not None else None, leg.coupling_joint) for leg in legs]
    for i, (n, cj) in enumerate(shapes):
        if (n is not None and n != len(r.shared_structure[0])) or (cj is not None and cj != r.shared_structure[2]):
            r.err(f"legs[{i}].chain", "with coupling_euler every leg has the shared number of chain rows "
                  f"({len(r.shared_structure[0])}) and coupling joint ({r.shared_structure[2]})")


def _read_active_joints(r, leg, p, cj):
    """The leg's actuated joints (1-based): ``active_joint`` as one integer or a list of distinct
    integers (actuation redundancy), each a leg joint before the coupling joint; an empty list is a
    passive leg (no actuator), which only full-frame legs allow (its frame constrains the platform)."""
    if "active_joint" not in leg:
        return (1,)
    raw = leg["active_joint"]
    many = isinstance(raw, list)
    if many and not raw:
        if "coupling_euler" not in leg:
            r.err(f"{p}.active_joint", "an empty list (a passive leg) needs full-frame legs (coupling_euler): "
                  "a coupling-point leg constrains nothing and adds only its mass")
        return ()
    actives = [r.integer(v, f"{p}.active_joint" + (f"[{k}]" if many else "")) for k, v in
               enumerate(raw if many else [raw])]
    if len(set(actives)) != len(actives):
        r.err(f"{p}.active_joint", "each joint is actuated at most once (the list repeats a joint)")
    for k, aj in enumerate(actives):
        if aj is not None and cj is not None and not 1 <= aj < cj:
            r.err(f"{p}.active_joint" + (f"[{k}]" if many else ""), f"the actuated joint must be a leg joint "
                  f"before the coupling joint {cj} (1 .. {cj - 1}), got {aj}")
    return tuple(aj or 1 for aj in actives)


def _read_actuator_names(r, leg, p, i, actives):
    """One name per active joint: ``actuator_name`` (a name, or a list when the leg has several
    active joints), default leg<i>_q<j>; none for a passive leg."""
    if not actives:
        _passive_refuses(r, leg, p, "actuator_name")
        return ()
    default = tuple(f"leg{i + 1}_q{aj}" for aj in actives)
    raw = leg.get("actuator_name", list(default) if len(actives) > 1 else default[0])
    names = raw if isinstance(raw, list) and len(actives) > 1 else [raw]
    if len(names) != len(actives):
        r.err(f"{p}.actuator_name", f"expected {len(actives)} names, one per active joint, got {_kind(raw)}")
        return default
    for k, name in enumerate(names):
        if not isinstance(name, str) or not _IDENT.match(name):
            r.err(f"{p}.actuator_name" + (f"[{k}]" if len(actives) > 1 else ""),
                  f"expected a name [A-Za-z_][A-Za-z0-9_]*, got {_kind(name)}")
            return default
    return tuple(names)


def _passive_refuses(r, leg, p, key):
    """A passive leg (``active_joint: []``) has no actuator: ``key`` (its name, weights, friction)
    there is an error. True when the leg gives it."""
    if key in leg:
        r.err(f"{p}.{key}", "the leg is passive (active_joint: []): it has no actuator to give this to")
    return key in leg


def _read_actuator_weights(r, leg, p, n_active):
    """``actuator_weights``: one positive number for every actuator of the leg, or a list with one per
    active joint (the weights W of the minimum of τ_aᵀ W τ_a, docs/robot-definition.md); None if absent."""
    if "actuator_weights" not in leg or not n_active and _passive_refuses(r, leg, p, "actuator_weights"):
        return None
    raw = leg["actuator_weights"]
    weights = raw if isinstance(raw, list) else [raw] * n_active
    if len(weights) != n_active or not all(_is_number(w) and w > 0 for w in weights):
        r.err(f"{p}.actuator_weights", f"expected a positive number or a list of {n_active} positive numbers "
              f"(one per active joint), got {_kind(raw)}")
        return None
    return tuple(float(w) for w in weights)


def _full_frame(data):
    """True when a leg gives ``coupling_euler`` (the extension beyond the method restriction)."""
    legs = data.get("legs")
    return isinstance(legs, list) and any(isinstance(leg, dict) and "coupling_euler" in leg for leg in legs)


def _check_coupling_rows(r, raw_chain, chain, cj, prefix=""):
    """Full-frame legs: the rows from the coupling joint on are revolute and pass through B_i."""
    if len(chain) > 6:
        r.err(f"{prefix}chain", f"with coupling_euler the leg IK has 6 equations, so at most 6 chain rows, "
              f"got {len(chain)}")
    for k in range(cj - 1, len(chain)):
        raw = raw_chain[k] if isinstance(raw_chain[k], dict) else {}
        if raw.get("type", "R") != "R":
            r.err(f"{prefix}chain[{k}].type", f"with coupling_euler the rows from the coupling joint ({cj}) on must "
                  "be revolute (R)")
        for key in ("b", "d", "r"):
            e = chain[k].mdh[key]
            if not (e.is_literal and e.evaluate({}) == 0):
                r.err(f"{prefix}chain[{k}].{key}", f"with coupling_euler the rows from the coupling joint ({cj}) on "
                      "must have b = d = r = 0 (they pass through B_i)")


def _read_chain_rows(r, raw_chain, prefix=""):
    """Joint rows of a ``chain`` list (``prefix``: ``legs[k].`` for a leg's own chain)."""
    chain = []
    if not isinstance(raw_chain, list) or not raw_chain:
        r.err(f"{prefix}chain", f"expected a non-empty list of joint rows, got {_kind(raw_chain)}")
        raw_chain = []
    for i, row in enumerate(raw_chain):
        p = f"{prefix}chain[{i}]"
        if not r.keys(row, p, ("type",), MDH_KEYS + ("limits",) + RATE_LIMIT_KEYS):
            chain.append(Joint("R", {k: expressions.parse(0) for k in MDH_KEYS}))
            continue
        jtype = row.get("type", "R")
        if jtype not in ("R", "P"):
            r.err(f"{p}.type", f"expected 'R' or 'P', got {_kind(jtype)}")
            jtype = "R"
        limits = r.vector(row["limits"], f"{p}.limits", 2) if "limits" in row else None   # optional (runtime)
        rates = {k: r.expr(row[k], f"{p}.{k}") for k in RATE_LIMIT_KEYS if k in row}   # optional (exports)
        chain.append(Joint(jtype, {k: r.expr(row.get(k, 0), f"{p}.{k}") for k in MDH_KEYS}, limits, **rates))
    return chain, raw_chain


def _check_coupling_joint(r, cj, chain, raw_chain, dof_t, dof_ok, full_frame, prefix="", cj_path=None):
    """The coupling joint ``cj`` of ``chain``: its range, its type and the method restriction (or, for
    full-frame legs, the rows from the coupling joint on); returns it, or None when out of range."""
    cj_path = cj_path or f"{prefix}coupling_joint"
    if cj is not None and chain and not 2 <= cj <= len(chain):
        r.err(cj_path, f"must be between 2 and the number of chain rows ({len(chain)}), got {cj}")
        return None
    if cj is not None and chain and chain[cj - 1].type != "R" and isinstance(raw_chain[cj - 1], dict) \
            and raw_chain[cj - 1].get("type") in ("R", "P"):
        r.err(f"{prefix}chain[{cj - 1}].type", f"the coupling joint (joint {cj}) must be revolute (R; universal and "
              "spherical couplings are written as consecutive R rows)")
    n_t = sum(1 for c in dof_t if c in ("x", "y", "z"))
    if dof_ok and dependent_torsion(dof_t) and not full_frame:
        if not prefix:      # said once, for the shared chain (a leg's own chain adds nothing to it)
            r.err("platform_dof", "3T2R (dependent rotation about the tool axis) needs full-frame legs "
                  "(coupling_euler on every leg): their frames fix that rotation")
    elif cj is not None and full_frame:
        _check_coupling_rows(r, raw_chain, chain, cj, prefix)
    elif cj is not None and dof_ok and cj - 1 != n_t:
        r.err(cj_path, f"method restriction (Job 2018, §5.5.1): the leg has {cj - 1} joint(s) before the "
              f"coupling joint but the platform has {n_t} translational DOF ({', '.join(dof_t)}); the leg "
              "Jacobian of the coupling point must be square")
    return cj


def _read_chain(r, data, dof_t, dof_ok):
    """(Joint rows of ``chain``, the coupling joint or None) with the method restriction checked
    (or, for full-frame legs, the rows from the coupling joint on)."""
    chain, raw_chain = _read_chain_rows(r, data.get("chain"))
    cj = r.integer(data.get("coupling_joint"), "coupling_joint") if "coupling_joint" in data else None
    cj = _check_coupling_joint(r, cj, chain, raw_chain, dof_t, dof_ok, _full_frame(data))
    r.shared_structure = (chain, raw_chain, cj, dof_t, dof_ok, _full_frame(data))
    return chain, cj


def _read_own_structure(r, leg, p):
    """A leg's own ``chain`` / ``coupling_joint`` / ``links`` (asymmetric PKMs), checked as the shared
    keys are: {field: value} of the given keys, and the leg's (chain, coupling joint or None)."""
    chain, raw_chain, cj, dof_t, dof_ok, full_frame = r.shared_structure
    own = {}
    if "chain" in leg:
        chain, raw_chain = _read_chain_rows(r, leg["chain"], p + ".")
        own["chain"] = tuple(chain)
    if "coupling_joint" in leg:
        cj = r.integer(leg["coupling_joint"], f"{p}.coupling_joint")
    if own or "coupling_joint" in leg:
        where = f"{p}.coupling_joint" if "coupling_joint" in leg else f"{p}.chain"
        cj = _check_coupling_joint(r, cj, chain, raw_chain, dof_t, dof_ok, full_frame, p + ".", where)
        if "coupling_joint" in leg and cj is not None:
            own["coupling_joint"] = cj
    if "links" in leg:
        raw_links = leg["links"]
        if not isinstance(raw_links, list):
            r.err(f"{p}.links", f"expected a list of bodies, got {_kind(raw_links)}")
            raw_links = []
        own["links"] = tuple(r.body(b, f"{p}.links[{k}]") for k, b in enumerate(raw_links))
        n_links, links_path = len(raw_links), f"{p}.links"
    else:
        n_links, links_path = r.n_shared_links, "links"
    if cj is not None and n_links is not None and n_links != cj - 1 and (own or "links" in leg):
        r.err(f"{p}.links" if "links" in leg else links_path, f"the leg's coupling joint is {cj}, so it needs "
              f"coupling_joint-1 = {cj - 1} bodies (links 1 .. {cj - 1}), got {n_links}"
              + ("" if "links" in leg else f" shared ones (give {p}.links)"))
    return own, len(chain), cj


def read_definition(data, source="<definition>", _preliminary=(), marks=None):
    """Validate a parsed definition (a dict); raises DefinitionError listing every problem
    (located by ``marks``, {key path: (line, column)}, when it comes from YAML text)."""
    pre = _Reader()
    pre.problems += list(_preliminary)
    if not pre.keys(data, "", _TOP_REQUIRED, _TOP_OPTIONAL):
        raise DefinitionError(_located(pre.problems, marks or {}), source)
    constants, bad = _read_constants(data.get("constants", {}), pre)
    r = _Reader(constants, bad)
    r.problems = pre.problems

    name = data.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        r.err("name", f"expected [A-Za-z0-9_]+, got {_kind(name)}")
        name = "invalid"
    description = data.get("description", "")
    if not isinstance(description, str):
        r.err("description", f"expected a string, got {_kind(description)}")
        description = ""
    dof = data.get("platform_dof")
    dof_t = tuple(dof) if isinstance(dof, list) and all(isinstance(c, str) for c in dof) else None
    dof_ok = dof_t in DOF_SETS
    if not dof_ok and "platform_dof" in data:
        r.err("platform_dof", f"expected one of {[list(k) for k in DOF_SETS]}, got {_kind(dof)}")
    if not dof_ok:
        dof_t = ("x", "y", "z", "rx", "ry", "rz")
    euler = data.get("euler", "xyz")
    if not isinstance(euler, str) or euler not in EULER_CONVENTIONS:
        r.err("euler", f"expected one of {', '.join(EULER_CONVENTIONS)}, got {_kind(euler)}")
        euler = "xyz"
    gravity = r.vector(data.get("gravity", [0, 0, -9.81]), "gravity")

    chain, cj = _read_chain(r, data, dof_t, dof_ok)

    links = []
    raw_links = data.get("links")
    if not isinstance(raw_links, list):
        r.err("links", f"expected a list of bodies, got {_kind(raw_links)}")
        raw_links = None
    r.n_shared_links = None if raw_links is None else len(raw_links)
    if cj is not None and raw_links is not None and len(raw_links) != cj - 1:
        r.err("links", f"expected coupling_joint-1 = {cj - 1} bodies (links 1 .. {cj - 1}), got {len(raw_links)}")
    for i, b in enumerate(raw_links or []):
        links.append(r.body(b, f"links[{i}]"))
    platform = r.body(data.get("platform"), "platform")

    zero3 = tuple(expressions.parse(0) for _ in range(3))
    legs = _read_legs(r, data.get("legs"), dof_t if dof_ok else None, cj, zero3, len(chain))
    _check_full_frame_legs(r, legs)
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
        raise DefinitionError(_located(r.problems, marks or {}), source)
    return d


def _check_home(dof, rotation):
    """The reduced-DOF rule for ``home``: no rotation about the axes that are not free."""
    free = {c for c in dof if c.startswith("r")}
    if free == {"rx", "ry", "rz"} or dependent_torsion(dof):     # 3T2R: home gives the tool axis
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

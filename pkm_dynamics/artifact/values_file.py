"""Values files: identified dynamics parameters (and actuator friction) of one robot structure.

A values file holds new numbers for a structure whose model is already generated, so a model
takes them without regeneration (``load_model(robot, values=path)``, ``Model.with_values_file``,
the CLI's ``--values``, the node's ``values_file``). Its format (docs/values-file.md)::

    format: pkm_dynamics.values/1
    robot: 6UPS                  # the definition's name
    structure_sha256: <64 hex>   # the definition's structure hash: another structure is refused
    parameter_form: 3            # 2: DynPar 2 regressor parameters; 3: base parameters
    parameters: {name: float}    # SI; every name of that form, no more, no fewer
    friction: {actuator_name: {coulomb: f, viscous: f, offset: f}}   # optional, any subset
    sigma: {name: float}         # optional, informational (σ of each identified value)
    source: {key: text, number, true/false or a list of texts}       # optional, informational

Reading goes through the definitions' safe YAML reader (same size, node and nesting limits, no
tags, YAML 1.2 scalars); every problem is collected into one :class:`ValuesFileError` that names
the file and the key path with line and column and never quotes the file's text. Writing is
deterministic (the same arguments give the same bytes: fixed key order, shortest round-trip
floats) and atomic (a temporary file in the same folder renamed over the target).
"""

from dataclasses import dataclass, field
import hashlib
import math
import numbers
import os
import re
from types import MappingProxyType

from pkm_dynamics.artifact.format import regressor_names
from pkm_dynamics.core.errors import DefinitionError, ValuesFileError
from pkm_dynamics.definition import reader

FORMAT = "pkm_dynamics.values/1"
PARAMETER_FORMS = (2, 3)
FRICTION_KINDS = ("coulomb", "viscous", "offset")
_REQUIRED = ("format", "robot", "structure_sha256", "parameter_form", "parameters")
_OPTIONAL = ("friction", "sigma", "source")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,99}")
MAX_SOURCE_TEXT = 2000          # characters of one informational text of ``source``
MAX_SOURCE_ITEMS = 100          # entries of ``source`` and items of one of its lists
_LISTED = 6                     # names listed in a 'missing' finding


@dataclass(frozen=True)
class ValuesFile:
    """A checked values file: ``parameters`` {name: float} of ``parameter_form`` (2 or 3),
    ``friction`` {actuator name: {kind: float}} (empty without), ``sigma`` {name: float} and
    ``source`` (informational), ``path`` and ``sha256`` (of the file's bytes; None when not read
    from a file). The mappings are read-only."""

    parameter_form: int
    parameters: MappingProxyType
    friction: MappingProxyType
    sigma: MappingProxyType
    source: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    path: str = None
    sha256: str = None


def form_parameter_names(definition, parameter_form, base_parameters=None):
    """The names a values file of ``parameter_form`` gives: DynPar 2 the regressor parameters
    (links shared by all legs, then the platform); DynPar 3 the base parameters of the model
    (``base_parameters``; None: any subset of the regressor parameters, checked by the model)."""
    if parameter_form == 2:
        return list(regressor_names(definition))
    if base_parameters is not None:
        return list(base_parameters)
    return None


def read_values_file(path, definition, base_parameters=None):
    """The :class:`ValuesFile` at ``path`` checked against ``definition`` (its name, its structure
    hash, the parameter names of the form, the actuator names); ``base_parameters``: the names of
    a DynPar 3 model's base parameters, when known. Raises ValuesFileError (every problem, the file
    named, its text never quoted)."""
    source = os.fspath(path)
    try:
        raw = reader.read_file_bytes(path)
        data, problems, marks = reader.parse_yaml_bytes(raw, source)
    except DefinitionError as exc:
        raise ValuesFileError(exc.problems, source) from None
    fields, found = check_values(data, definition, base_parameters)
    problems = list(problems) + found
    if problems:
        raise ValuesFileError(reader.locate_problems(problems, marks), source)
    return ValuesFile(**fields, path=source, sha256=hashlib.sha256(raw).hexdigest())


def write_values_file(path, definition, parameter_form, parameters, friction=None, sigma=None, source=None,
                      base_parameters=None):
    """Write a values file for ``definition``; returns its bytes (the same arguments give the same
    bytes). The content is checked as :func:`read_values_file` checks it (ValuesFileError naming
    ``path``), then written to a temporary file in the same folder and renamed over ``path``."""
    target = os.fspath(path)
    data = {"format": FORMAT, "robot": definition.name, "structure_sha256": definition.structure_sha256(),
            "parameter_form": parameter_form, "parameters": parameters}
    data.update({k: v for k, v in (("friction", friction), ("sigma", sigma), ("source", source)) if v})
    fields, problems = check_values(data, definition, base_parameters)
    if problems:
        raise ValuesFileError(problems, target)
    raw = values_text(definition, fields).encode("utf-8")
    _write_atomically(target, raw)
    return raw


# ------------------------------------------------------------------------------ checks
def check_values(data, definition, base_parameters=None):
    """(the fields of a ValuesFile, problems) of parsed values-file ``data``."""
    problems = []
    empty = MappingProxyType({})
    fields = {"parameter_form": 2, "parameters": empty, "friction": empty, "sigma": empty, "source": empty}
    if not isinstance(data, dict):
        return fields, [f"<top>: expected a mapping (a values file, {FORMAT}), got {reader.describe_value(data)}"]
    unknown = [k for k in data if k not in _REQUIRED + _OPTIONAL]
    problems += [f"{reader.short_key(k)}: unknown key (allowed: {', '.join(_REQUIRED + _OPTIONAL)})" for k in unknown]
    problems += [f"{k}: missing required key" for k in _REQUIRED if k not in data]
    if "format" in data and data["format"] != FORMAT:
        problems.append(f"format: not {FORMAT} (another format, or not a values file of pkm_dynamics)")
    if "robot" in data and data["robot"] != definition.name:
        problems.append(f"robot: made for another robot than {definition.name}"
                        if isinstance(data["robot"], str) else f"robot: expected the robot's name, got "
                        f"{reader.describe_value(data['robot'])}")
    want = definition.structure_sha256()
    if "structure_sha256" in data and data["structure_sha256"] != want:
        problems.append(f"structure_sha256: made for another structure than this definition's ({want[:16]}...); "
                        "identify again for this structure")
    form = data.get("parameter_form")
    if "parameter_form" in data and (isinstance(form, bool) or form not in PARAMETER_FORMS):
        problems.append(f"parameter_form: expected 2 (DynPar 2) or 3 (base parameters), got "
                        f"{reader.describe_value(form)}")
        form = None
    if form is not None:
        fields["parameter_form"] = form
    if "parameters" in data and form is not None:
        fields["parameters"] = _parameters(data["parameters"], definition, form, base_parameters, problems)
    if "friction" in data:
        fields["friction"] = _friction(data["friction"], definition, problems)
    if "sigma" in data:
        fields["sigma"] = _numbers(data["sigma"], "sigma", problems, non_negative=True)
    if "source" in data:
        fields["source"] = _source(data["source"], problems)
    return fields, problems


def _finite(value):
    """float(value) of a finite real number (not a bool), else None."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    try:
        f = float(value)
    except (OverflowError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _numbers(obj, path, problems, non_negative=False):
    """{name: float} of a mapping of identifiers to finite numbers."""
    if not isinstance(obj, dict):
        problems.append(f"{path}: expected a mapping of names to numbers, got {reader.describe_value(obj)}")
        return MappingProxyType({})
    out = {}
    for k, v in obj.items():
        sub = f"{path}.{reader.short_key(k)}"
        if not isinstance(k, str) or not _NAME.fullmatch(k):
            problems.append(f"{sub}: not a parameter name")
            continue
        f = _finite(v)
        if f is None or (non_negative and f < 0):
            problems.append(f"{sub}: expected a finite number{' >= 0' if non_negative else ''}, got "
                            f"{reader.describe_value(v)}")
            continue
        out[k] = f
    return MappingProxyType(out)


def _parameters(obj, definition, form, base_parameters, problems):
    """{name: float} of ``parameters``: every name of the form, no more, no fewer."""
    before = len(problems)
    values = _numbers(obj, "parameters", problems)
    if len(problems) > before and not values:
        return values
    names = form_parameter_names(definition, form, base_parameters)
    allowed = set(names) if names is not None else set(regressor_names(definition))
    what = "DynPar 2 regressor parameter" if form == 2 else "base parameter"
    for k in (obj if isinstance(obj, dict) else ()):
        if isinstance(k, str) and _NAME.fullmatch(k) and k not in allowed:
            problems.append(f"parameters.{reader.short_key(k)}: not a {what} of this model")
    if names is None and not values and isinstance(obj, dict):
        problems.append("parameters: no base parameters given")
    missing = [n for n in names or () if n not in (obj if isinstance(obj, dict) else {})]
    if missing:
        more = f" and {len(missing) - _LISTED} more" if len(missing) > _LISTED else ""
        problems.append(f"parameters: missing {len(missing)} {what}(s) of this model: "
                        f"{', '.join(missing[:_LISTED])}{more}")
    return values


def _friction(obj, definition, problems):
    """{actuator name: {kind: float}} of ``friction`` (actuator names of the definition)."""
    if not isinstance(obj, dict):
        problems.append(f"friction: expected a mapping of actuator names to {{coulomb, viscous, offset}}, got "
                        f"{reader.describe_value(obj)}")
        return MappingProxyType({})
    actuators = definition.actuator_names
    out = {}
    for name, kinds in obj.items():
        sub = f"friction.{reader.short_key(name)}"
        if name not in actuators:
            problems.append(f"{sub}: not an actuator of {definition.name} (actuators: {', '.join(actuators)})")
            continue
        if not isinstance(kinds, dict):
            problems.append(f"{sub}: expected a mapping with coulomb, viscous and/or offset, got "
                            f"{reader.describe_value(kinds)}")
            continue
        entry = {}
        for kind, v in kinds.items():
            if kind not in FRICTION_KINDS:
                problems.append(f"{sub}.{reader.short_key(kind)}: unknown key (allowed: {', '.join(FRICTION_KINDS)})")
            elif _finite(v) is None:
                problems.append(f"{sub}.{kind}: expected a finite number, got {reader.describe_value(v)}")
            else:
                entry[kind] = _finite(v)
        out[name] = MappingProxyType({k: entry[k] for k in FRICTION_KINDS if k in entry})
    return MappingProxyType({n: out[n] for n in actuators if n in out})


def _source_value(v):
    """True for an informational value: a short text, a finite number, true/false, a list of texts."""
    if isinstance(v, str):
        return len(v) <= MAX_SOURCE_TEXT
    if isinstance(v, bool) or _finite(v) is not None:
        return True
    return isinstance(v, list) and len(v) <= MAX_SOURCE_ITEMS and all(
        isinstance(x, str) and len(x) <= MAX_SOURCE_TEXT for x in v)


def _source(obj, problems):
    if not isinstance(obj, dict) or len(obj) > MAX_SOURCE_ITEMS:
        problems.append(f"source: expected a mapping of at most {MAX_SOURCE_ITEMS} keys, got "
                        f"{reader.describe_value(obj)}")
        return MappingProxyType({})
    out = {}
    for k, v in obj.items():
        sub = f"source.{reader.short_key(k)}"
        if not isinstance(k, str) or not _NAME.fullmatch(k):
            problems.append(f"{sub}: not a plain key ([A-Za-z_][A-Za-z0-9_]*)")
        elif not _source_value(v):
            problems.append(f"{sub}: expected a text of at most {MAX_SOURCE_TEXT} characters, a number, true/false "
                            f"or a list of at most {MAX_SOURCE_ITEMS} texts, got {reader.describe_value(v)}")
        else:
            out[k] = tuple(v) if isinstance(v, list) else (v if isinstance(v, (str, bool)) else _finite(v))
    return MappingProxyType(out)


# ------------------------------------------------------------------------------ writing
def values_text(definition, fields):
    """The deterministic YAML text of checked ``fields``: fixed key order (parameters in the order of
    the regressor columns, friction in the order of the actuators), shortest round-trip floats."""
    order = {n: i for i, n in enumerate(regressor_names(definition))}
    params = sorted(fields["parameters"].items(), key=lambda kv: order.get(kv[0], len(order)))
    lines = [f"format: {FORMAT}", f"robot: {_quoted(definition.name)}",
             f"structure_sha256: {_quoted(definition.structure_sha256())}",
             f"parameter_form: {fields['parameter_form']}", "parameters:"]
    lines += [f"  {_key_text(k)}: {_float(v)}" for k, v in params]
    if fields["friction"]:
        lines.append("friction:")
        for name, kinds in fields["friction"].items():
            lines.append(f"  {_key_text(name)}: {{{', '.join(f'{k}: {_float(v)}' for k, v in kinds.items())}}}")
    if fields["sigma"]:
        lines.append("sigma:")
        ranked = sorted(fields["sigma"].items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0]))
        lines += [f"  {_key_text(k)}: {_float(v)}" for k, v in ranked]
    if fields["source"]:
        lines.append("source:")
        for k, v in sorted(fields["source"].items()):
            text = "[" + ", ".join(_quoted(x) for x in v) + "]" if isinstance(v, tuple) else (
                _quoted(v) if isinstance(v, str) else ("true" if v is True else "false" if v is False else _float(v)))
            lines.append(f"  {_key_text(k)}: {text}")
    return "\n".join(lines) + "\n"


def _key_text(name):
    """An identifier as a YAML key: quoted when YAML would read it as true/false/null."""
    return _quoted(name) if name.lower() in ("true", "false", "null") else name


def _float(v):
    """A float as YAML 1.2 text that reads back as the same float ('1.0', '-2.5e-07')."""
    return repr(float(v))


def _quoted(text):
    """A YAML double-quoted scalar of ``text``: printable ASCII as is, everything else escaped."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 0x20 <= code < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}")
    return '"' + "".join(out) + '"'


def _write_atomically(target, raw):
    """``raw`` into ``target``: a temporary file in its folder, flushed, renamed over it."""
    folder = os.path.dirname(os.path.abspath(target))
    tmp = os.path.join(folder, f".{os.path.basename(target)}.{os.getpid()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(raw)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except BaseException:
            if os.path.lexists(tmp):
                os.unlink(tmp)
            raise
    except OSError as exc:
        raise ValuesFileError([f"cannot write ({exc.strerror or type(exc).__name__})"], target) from None

"""The precompiled model artifact on disk: its format, and loading it from verified bytes only.

Stage "artifact" of the pipeline (README, "Stages"): it imports neither the generator nor the
runtime. A folder holds

- ``model.json``: the manifest. Every field is covered by ``manifest_sha256`` (sha256 of the
  canonical JSON of all other fields), so a swapped parameter name or an edited layout is refused;
  the layout is also re-derived from the definition and compared.
- ``model_functions.py``: the generated Python functions (checksum ``module_sha256``).
- ``model_functions.c`` / ``.so``: the C evaluator (checksums in ``c_library``).
- ``provenance.json``: what differs run to run (creation time, seconds taken). Not covered by the
  byte-identity promise (same definition -> same bytes of every other file), not trusted: only
  well-typed short fields are shown by ``info``; nothing else reads it.

Loading reads each file once (no symlinks, size-limited, inside the folder), checks its sha256
and compiles *those bytes* into a fresh module: no import system, no ``__pycache__`` read or
written, so a planted ``.pyc`` never runs. Every problem is an :class:`ArtifactError` with one
bounded line that names the folder and the field, never the file's contents.
"""

import ctypes
import hashlib
import json
import os
from pathlib import Path
import re
import stat
import types

from pkm_dynamics.core.errors import ArtifactError, MAX_MESSAGE, one_line
from pkm_dynamics.definition.parameters import body_names, link_suffixes, parameter_names

MODULE_FILE = "model_functions.py"
MODEL_FILE = "model.json"
PROVENANCE_FILE = "provenance.json"
# Bumped whenever the generated functions or model.json change shape (the history of the numbers is
# in CHANGELOG.rst): an artifact of another format is regenerated on load (or refused when
# generation is not allowed), never read with the wrong layout.
ARTIFACT_FORMAT = 8
MAX_MANIFEST_BYTES = 4 << 20
MAX_CODE_BYTES = 256 << 20
REQUIRED_FUNCTIONS = ("leg_ik", "platform_wrench", "inverse_jacobian", "dynamics_terms", "regressor")
_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
_HEX64 = re.compile(r"[0-9a-f]{64}")
_MAX_PATH_TEXT = 160


def cache_dir():
    env = os.environ.get("PKM_DYNAMICS_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "pkm_dynamics" / "models"


def artifact_dir(definition, model_dir=None, folded_values_sha=None, parameters=2):
    base = Path(model_dir) if model_dir else cache_dir()
    name = f"{definition.name}-{definition.structure_sha256()[:16]}"
    if parameters != 2:
        name += f"-dynpar{parameters}"
    if parameters == 3:     # its regrouping function is written in the constants (geometry_sha256)
        name += f"-g{geometry_sha256(definition)[:8]}"
    if folded_values_sha:
        name += f"-folded-{folded_values_sha[:12]}"
    return base / name


def regressor_names(definition):
    """Columns of the regressor Y: DynPar 2 parameters of links 1..n (shared by the legs that use the
    shared links), of each leg's own links (asymmetric PKMs), then the platform."""
    names = []
    for k in link_suffixes(definition):
        names += body_names(k)
    return names + body_names("P")


def geometry_sha256(definition):
    """Hash of how the geometry is written in the constants (chain expressions, leg frames and
    coupling points, constant names). The generated base-parameter regrouping is a function of the
    constants, so it holds only for definitions that write the geometry the same way; the
    structure hash (which treats every expression as a value) does not see this."""
    text = {
        "chain": [{k: j.mdh[k].canonical() for k in sorted(j.mdh)} for j in definition.chain],
        "legs": [[[e.canonical() for e in part] for part in (leg.base_position, leg.base_euler, leg.coupling)]
                 for leg in definition.legs],
        "euler": definition.euler,
        "constants": sorted(definition.constants),
    }
    if definition.asymmetric:       # the legs' own chains are written in the constants too
        text["leg_chains"] = [[{k: j.mdh[k].canonical() for k in sorted(j.mdh)} for j in leg.chain or ()]
                              for leg in definition.legs]
    return hashlib.sha256(canonical_json(text)).hexdigest()


# ------------------------------------------------------------------------------ manifest checksum
def canonical_json(info):
    """The bytes a manifest checksum is taken over (sorted keys, no whitespace, no NaN)."""
    return json.dumps(info, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False).encode()


def manifest_sha256(info):
    return hashlib.sha256(canonical_json({k: v for k, v in info.items() if k != "manifest_sha256"})).hexdigest()


def seal(info):
    """``info`` with its ``manifest_sha256`` (the generator calls this last)."""
    return {**info, "manifest_sha256": manifest_sha256(info)}


def manifest_text(info):
    """The exact model.json text of a sealed manifest (deterministic: sorted keys)."""
    return json.dumps(info, indent=2, sort_keys=True, allow_nan=False) + "\n"


# ------------------------------------------------------------------------------ reading
def short_path(path):
    """A path as one line of at most 160 characters (its end kept, control characters escaped)."""
    text = str(path)
    if not text.isprintable():
        text = text.encode("unicode_escape", "backslashreplace").decode("ascii")
    return text if len(text) <= _MAX_PATH_TEXT else "..." + text[-(_MAX_PATH_TEXT - 3):]


def _fail(path, what, regen):
    text = f"{short_path(path)}: {what}; {regen}"
    return ArtifactError(one_line(text, MAX_MESSAGE))


def read_verified(folder, name, limit, regen):
    """Bytes of the regular file ``name`` directly inside ``folder`` (no symlink, no path)."""
    if not isinstance(name, str) or not _FILE_NAME.fullmatch(name) or name in (".", ".."):
        raise _fail(folder, "a file named in model.json is not a plain file name inside the model folder", regen)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(Path(folder) / name, flags)      # O_NONBLOCK: a planted FIFO does not hang us
    except OSError as exc:
        raise _fail(folder, f"cannot read {name} ({exc.strerror or type(exc).__name__})", regen) from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode) or st.st_size > limit:
        os.close(fd)
        raise _fail(folder, f"{name} is not a regular file" if not stat.S_ISREG(st.st_mode)
                    else f"{name} is larger than {limit >> 20} MB", regen)
    with os.fdopen(fd, "rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise _fail(folder, f"{name} is larger than {limit >> 20} MB", regen)
    return data


def read_manifest(path, regen="regenerate the model with: pkm-dynamics generate ROBOT"):
    """The checked manifest dict of the artifact at ``path`` (checksum and field types)."""
    raw = read_verified(path, MODEL_FILE, MAX_MANIFEST_BYTES, regen)
    try:
        info = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise _fail(path, f"{MODEL_FILE} is not valid JSON (truncated or damaged)", regen) from None
    if not isinstance(info, dict):
        raise _fail(path, f"{MODEL_FILE} is a JSON {type(info).__name__}, expected an object", regen)
    fmt = info.get("artifact_format")
    if fmt != ARTIFACT_FORMAT:
        fmt_text = fmt if isinstance(fmt, int) and not isinstance(fmt, bool) else "unknown"
        ver = info.get("generator_version")
        ver = ver if isinstance(ver, str) and len(ver) <= 20 else "?"
        raise _fail(path, f"model of format {fmt_text} (pkm_dynamics {ver}), this version reads format "
                          f"{ARTIFACT_FORMAT}", regen)
    _check_fields(path, info, regen)
    if manifest_sha256(info) != info["manifest_sha256"]:
        raise _fail(path, f"{MODEL_FILE} does not match its manifest checksum (edited or damaged)", regen)
    return info


def _no_constant(name):
    raise ValueError(f"{name} is not JSON")


def artifact_state(path):
    """'missing' (no model.json), 'other_format' (a manifest of an older/newer artifact format:
    regenerate) or 'present' (everything else; read_artifact decides whether it is usable)."""
    file = Path(path) / MODEL_FILE
    if not file.exists() and not file.is_symlink():
        return "missing"
    try:
        info = json.loads(read_verified(path, MODEL_FILE, MAX_MANIFEST_BYTES, "").decode("utf-8"),
                          parse_constant=_no_constant)
    except (ArtifactError, UnicodeDecodeError, ValueError, RecursionError):
        return "present"
    fmt = info.get("artifact_format") if isinstance(info, dict) else None
    if _is_int(fmt) and fmt != ARTIFACT_FORMAT:
        return "other_format"
    return "present"


def is_current(path):
    """True if ``path`` holds a manifest that verifies in this package's format."""
    try:
        read_manifest(path)
        return True
    except ArtifactError:
        return False


def read_artifact(path, definition):
    """(info dict, module) of the artifact at ``path``, checked against ``definition``."""
    path = Path(path)
    regen = f"regenerate with: pkm-dynamics generate {short_path(definition.source)}"
    if not (path / MODEL_FILE).exists() and not (path / MODEL_FILE).is_symlink():
        raise _fail(path, f"no readable model ({MODEL_FILE} missing)", regen)
    info = read_manifest(path, regen)
    want = definition.structure_sha256()
    if info["structure_sha256"] != want:
        raise _fail(path, f"model is stale: generated for structure {info['structure_sha256'][:16]}, definition "
                          f"{short_path(definition.source)} has {want[:16]}", regen)
    _check_against_definition(path, info, definition, regen)
    source = read_verified(path, info["module"], MAX_CODE_BYTES, regen)
    if hashlib.sha256(source).hexdigest() != info["module_sha256"]:
        raise _fail(path, f"{info['module']} does not match its checksum in {MODEL_FILE} (edited or damaged)", regen)
    lib = info["c_library"]
    if lib.get("available"):
        for key in ("file", "source"):
            # confined, regular, readable; a deleted library is rebuilt by the runtime from the
            # verified source (native.load_library), so only a library that is there is read here
            if key == "source" or (path / lib[key]).exists() or (path / lib[key]).is_symlink():
                read_verified(path, lib[key], MAX_CODE_BYTES, regen)
    module = exec_verified(source, f"pkm_model_{definition.name}_{want[:12]}", path / info["module"])
    missing = [f for f in REQUIRED_FUNCTIONS + (("base_regressor",) if info["parameter_form"] == 3 else ())
               if not callable(getattr(module, f, None))]
    if missing:
        raise _fail(path, f"{info['module']} lacks the functions {', '.join(missing)}", regen)
    return {**info, **read_provenance(path)}, module


# Compiled code of recently loaded modules, by the sha256 of their bytes and their file name:
# a node configures its model anew after every lifecycle cleanup, and compiling the same 6UPS
# module again each time grew the process by about 50 kB per configure (glibc and the Python
# allocator keep the compiler's peak fragmented; test/ros/lifecycle_cycles.py, bench/soak.py).
# Code objects are immutable; every load still execs them into a fresh module.
_CODE_CACHE = {}
CODE_CACHE_SIZE = 8


def _compiled(source, filename):
    key = (hashlib.sha256(source).hexdigest(), str(filename))
    code = _CODE_CACHE.pop(key, None)
    if code is None:
        code = compile(source, str(filename), "exec", dont_inherit=True)
    _CODE_CACHE[key] = code                       # the most recent last
    while len(_CODE_CACHE) > CODE_CACHE_SIZE:
        del _CODE_CACHE[next(iter(_CODE_CACHE))]
    return code


def exec_verified(source, name, filename="<generated>"):
    """A fresh module made by executing the given (already verified) bytes, compiled once per
    content (_CODE_CACHE): no import system, no bytecode cache read or written."""
    try:
        code = _compiled(source, filename)
        module = types.ModuleType(name)
        module.__file__ = str(filename)
        exec(code, module.__dict__)     # noqa: S102 - bytes whose sha256 the manifest vouches for
    except (Exception, SystemExit) as exc:   # noqa: BLE001 - any failure of generated code: a bad artifact
        raise ArtifactError(f"{short_path(filename)}: generated code does not load ({type(exc).__name__}); "
                            "regenerate the model") from None
    return module


def read_provenance(path):
    """The well-typed, short fields of provenance.json (informative only; {} if absent/bad)."""
    try:
        raw = read_verified(path, PROVENANCE_FILE, 1 << 16, "")
        data = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except (ArtifactError, UnicodeDecodeError, ValueError, RecursionError):
        return {}
    if not isinstance(data, dict):
        return {}
    out = {}
    if isinstance(data.get("created"), str) and re.fullmatch(r"[0-9T:+.\-Z]{10,40}", data["created"]):
        out["created"] = data["created"]
    for key in ("generation_seconds", "compile_seconds"):
        v = data.get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < 1e7:
            out[key] = v
    return out


# ------------------------------------------------------------------------------ field checks
def _is_int(v, lo=0, hi=10 ** 6):
    return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi


def _str_list(v, pattern=None):
    return isinstance(v, list) and all(isinstance(x, str) and len(x) <= 100 and (
        pattern is None or re.fullmatch(pattern, x)) for x in v)


_FIELDS = {
    "artifact_format": lambda v: _is_int(v),
    "robot": lambda v: isinstance(v, str) and re.fullmatch(r"[A-Za-z0-9_]{1,100}", v),
    "description": lambda v: isinstance(v, str) and len(v) <= 10000,
    "structure_sha256": lambda v: isinstance(v, str) and _HEX64.fullmatch(v),
    "values_sha256": lambda v: isinstance(v, str) and _HEX64.fullmatch(v),
    "module_sha256": lambda v: isinstance(v, str) and _HEX64.fullmatch(v),
    "manifest_sha256": lambda v: isinstance(v, str) and _HEX64.fullmatch(v),
    "folded_values": lambda v: isinstance(v, bool),
    "generator_version": lambda v: isinstance(v, str) and len(v) <= 40,
    "sympy_version": lambda v: isinstance(v, str) and len(v) <= 40,
    "dof": lambda v: _is_int(v, 1, 6),
    "platform_dof": lambda v: _str_list(v, r"x|y|z|rx|ry|rz"),
    "n_legs": lambda v: _is_int(v, 1, 100),
    "n_leg_joints": lambda v: _is_int(v, 1, 100),
    "active_joints": lambda v: isinstance(v, list) and all(
        _is_int(x, 1, 100) or (isinstance(x, list) and all(_is_int(y, 1, 100) for y in x)) for x in v),   # []: passive
    "actuator_names": lambda v: _str_list(v),
    "actuator_types": lambda v: _str_list(v, r"R|P"),
    "parameters": lambda v: _str_list(v, r"[A-Za-z0-9_]+") and len(set(v)) == len(v),
    "parameter_form": lambda v: _is_int(v, 1, 3),
    "regressor_parameters": lambda v: _str_list(v, r"[A-Za-z0-9_]+") and len(set(v)) == len(v),
    "base_parameters": lambda v: v is None or (isinstance(v, dict) and _str_list(v.get("independent"))
                                               and _str_list(v.get("dependent"))),
    "module": lambda v: isinstance(v, str) and _FILE_NAME.fullmatch(v),
    "operation_counts": lambda v: isinstance(v, dict) and all(
        _is_int(v.get(k), 0, 10 ** 9) for k in ("platform_wrench", "inverse_jacobian", "dynamics_terms", "leg_ik")),
    "c_library": lambda v: isinstance(v, dict) and isinstance(v.get("available"), bool) and (
        not v["available"] or (isinstance(v.get("file"), str) and _FILE_NAME.fullmatch(v["file"])
                               and isinstance(v.get("source"), str) and _FILE_NAME.fullmatch(v["source"])
                               and isinstance(v.get("sha256"), str) and _HEX64.fullmatch(v["sha256"]))),
}


def _check_fields(path, info, regen):
    missing = [k for k in _FIELDS if k not in info]
    if missing:
        raise _fail(path, f"{MODEL_FILE} lacks the field(s) {', '.join(missing[:8])}"
                          + (f" and {len(missing) - 8} more" if len(missing) > 8 else ""), regen)
    bad = [k for k, ok in _FIELDS.items() if not ok(info[k])]
    if bad:
        raise _fail(path, f"{MODEL_FILE} field(s) {', '.join(bad[:8])} malformed (wrong type or value)", regen)
    n, n_a = info["n_legs"], sum(len(x) if isinstance(x, list) else 1 for x in info["active_joints"])
    if len(info["active_joints"]) != n or any(len(info[k]) != n_a for k in ("actuator_names", "actuator_types")):
        raise _fail(path, f"{MODEL_FILE}: active_joints needs one entry per leg ({n}), actuator_names and "
                          "actuator_types one per active joint", regen)
    if len(info["platform_dof"]) != info["dof"]:
        raise _fail(path, f"{MODEL_FILE}: platform_dof does not have dof ({info['dof']}) entries", regen)
    if info["parameter_form"] == 3 and info["base_parameters"] is None:
        raise _fail(path, f"{MODEL_FILE}: a DynPar 3 model without base_parameters", regen)


def _check_against_definition(path, info, definition, regen):
    """The layout and actuation the definition implies: an artifact for another layout is refused
    even with a re-computed manifest checksum."""
    form = info["parameter_form"]
    expected = {
        "parameters": parameter_names(definition, 1 if form == 1 else 2),
        "regressor_parameters": regressor_names(definition),
        "dof": definition.dof,
        "platform_dof": list(definition.platform_dof),
        "n_legs": len(definition.legs),
        "n_leg_joints": definition.n_leg_joints,
    } | actuation_fields(definition)
    wrong = [k for k, v in expected.items() if info[k] != v]
    if wrong:
        raise _fail(path, f"{MODEL_FILE} field(s) {', '.join(wrong)} do not match the definition", regen)
    base = info["base_parameters"]
    if form == 3:
        ind, dep = base["independent"], base["dependent"]
        if sorted(ind + dep) != sorted(expected["regressor_parameters"]) or set(ind) & set(dep):
            raise _fail(path, f"{MODEL_FILE}: base_parameters do not partition the regressor parameters", regen)
        if base.get("function") is not None and (
                base.get("function") != "base_parameters" or base.get("constants") != sorted(definition.constants)
                or base.get("geometry_sha256") != geometry_sha256(definition)):
            raise _fail(path, "the generated base-parameter regrouping was made for a definition that writes the "
                              "geometry in other expressions of the constants", regen)


def actuation_fields(definition):
    """The manifest's actuation: per leg its active joint (a list for several), per actuator its type."""
    return {"active_joints": [leg.structure()["active_joint"] for leg in definition.legs],
            "actuator_types": definition.actuator_types}


def load_verified_library(folder, lib_info):
    """The CDLL of the artifact's C library, loaded from the very bytes whose sha256 was checked
    (a private memory file: a library swapped on disk after the check is never mapped)."""
    regen = "regenerate the model with pkm-dynamics generate"
    data = read_verified(folder, lib_info.get("file"), MAX_CODE_BYTES, regen)
    if hashlib.sha256(data).hexdigest() != lib_info.get("sha256"):
        raise _fail(folder, f"{lib_info['file']} does not match its checksum in {MODEL_FILE} (edited or damaged)",
                    regen)
    if not hasattr(os, "memfd_create"):
        return ctypes.CDLL(str(Path(folder) / lib_info["file"]))
    fd = os.memfd_create("pkm_model_library", getattr(os, "MFD_CLOEXEC", 0))
    try:
        os.write(fd, data)
        lib = ctypes.CDLL(f"/proc/self/fd/{fd}")
    except OSError:
        os.close(fd)
        raise _fail(folder, f"{lib_info['file']} is not a loadable library for this machine", regen) from None
    # kept open for the life of the process: the dynamic loader knows a library by its path, and a
    # closed descriptor's number (hence "/proc/self/fd/N") would be reused by the next library
    _LIBRARY_FDS.append(fd)
    return lib


_LIBRARY_FDS = []

"""Finding and loading definition files: robot names, YAML text, parsed dicts -> a validated
:class:`~pkm_dynamics.definition.robot.RobotDefinition` (every problem in one DefinitionError)."""

import os
from pathlib import Path
import re

from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.definition.reader import load_file, load_text, read_definition


def load_definition(path):
    """Load and validate a definition file (at most 1 MB, refused before parsing); raises
    DefinitionError naming the file, never quoting its text."""
    return load_file(path)


def load_definition_text(text, source="<definition>"):
    """Parse YAML text (str or UTF-8 bytes, at most 1 MB, refused before parsing; safe loader only)
    and validate it; every problem in one DefinitionError (bounded, never quoting the text)."""
    return load_text(text, source)


def definition_from_dict(data, source="<definition>", _preliminary=()):
    """Validate a parsed definition (a dict); raises DefinitionError listing every problem."""
    return read_definition(data, source, _preliminary)


def robots_dirs():
    """Where robot names are looked up: $PKM_DYNAMICS_ROBOTS_PATH, the source tree, the ament share."""
    dirs = [Path(p) for p in os.environ.get("PKM_DYNAMICS_ROBOTS_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(__file__).resolve().parents[2] / "config" / "robots")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share" / "pkm_dynamics" / "config" / "robots")
    return dirs


def resolve_robot(robot):
    """A robot name ('6UPS') or a path to a YAML file -> the file's Path."""
    p = Path(robot)
    if p.suffix in (".yaml", ".yml") or os.sep in str(robot):
        try:
            found = p.is_file()
        except OSError as exc:               # e.g. a name too long for the file system
            raise DefinitionError([f"cannot read ({exc.strerror})"], str(robot)) from None
        if not found:
            raise DefinitionError(["file not found"], str(robot))
        return p
    if not re.fullmatch(r"[A-Za-z0-9_.-]{1,100}", str(robot)):
        raise DefinitionError(["not a robot name (letters, digits, _ . -) or a definition file path"], str(robot))
    for d in robots_dirs():
        f = d / f"{robot}.yaml"
        if f.is_file():
            return f
    known = sorted({f.stem for d in robots_dirs() if d.is_dir() for f in d.glob("*.yaml")})
    raise DefinitionError([f"unknown robot (known: {', '.join(known) or 'none'})"], str(robot))

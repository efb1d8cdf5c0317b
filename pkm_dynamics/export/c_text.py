"""The fixed files of the exported C project, filled with the robot-specific parts.

The templates are package data in ``pkm_dynamics/export/c/``: the header (``pkm_X.h``), the source
frame and API (``pkm_X.c``), the line-protocol tool (``pkm_X_eval.c``), the CMake files and the
README. In them ``pkm_X`` / ``PKM_X`` stand for ``pkm_<name>`` / ``PKM_<NAME>``, and a marker
``@NAME@`` for a piece that c_project.py generates. Markers are replaced in one pass, so the text
of a piece (a description, generated code) is never scanned for markers itself.
"""

from importlib import resources
import re


def prefix(definition):
    """``pkm_<name>``: the prefix of every exported file, type and function."""
    return f"pkm_{definition.name}"


def substitute(text, definition):
    """``text`` with the placeholder prefix ``pkm_X`` / ``PKM_X`` replaced by the robot's."""
    return text.replace("pkm_X", prefix(definition)).replace("PKM_X", prefix(definition).upper())


def template(name):
    """The text of ``pkm_dynamics/export/c/<name>`` (package data)."""
    return (resources.files("pkm_dynamics.export") / "c" / name).read_text(encoding="utf-8")


def fill(name, definition, pieces=None):
    """Template ``name`` with the robot's prefix and every ``@KEY@`` of ``pieces`` replaced.

    Each key must occur in the template (a piece without a place is a mismatch between the
    template and c_project.py); markers of other tools (CMake's ``@PACKAGE_INIT@``) stay.
    """
    text = substitute(template(name), definition)
    pieces = pieces or {}
    unplaced = sorted(k for k in pieces if f"@{k}@" not in text)
    if unplaced:
        raise RuntimeError(f"template export/c/{name} has no marker for {', '.join(unplaced)}")
    if not pieces:
        return text
    markers = re.compile("@(" + "|".join(map(re.escape, pieces)) + ")@")
    return markers.sub(lambda m: pieces[m.group(1)], text)


def status_names():
    """The exported API's status names in code order (0 = OK), read from the ``pkm_X_status`` enum
    of the header template: the one list of them (the kernel's statuses c_kernel.STATUS come first,
    then the API's own)."""
    text = template("pkm_X.h")
    enum = text[text.index("typedef enum pkm_X_status {"):text.index("} pkm_X_status;")]
    codes = [(int(code), name) for name, code in re.findall(r"PKM_X_(\w+) = (\d+)", enum)]
    if [code for code, _ in codes] != list(range(len(codes))):
        raise RuntimeError("export/c/pkm_X.h: the pkm_X_status codes are not 0, 1, 2, ...")
    return tuple(name for _, name in codes)


def readme(definition, info):
    """README.md of the exported project."""
    return fill("README.md.in", definition, {
        "ROBOT": definition.name, "DOF": str(definition.dof), "ACTUATORS": ", ".join(definition.actuator_names),
        "PLATFORM_DOF": " ".join(definition.platform_dof), "FORM": str(info["parameter_form"])})

"""Exports of a generated model for use outside Python (a later stage than the runtime).

- ``c``: a self-contained C99 project (c_project.py) with the one evaluator kernel (artifact/c/pkm_kernel.c,
  and pkm_frame.c for full-frame legs, pkm_asym.c for asymmetric PKMs);
- ``matlab``: MATLAB/Octave functions (matlab.py);
- ``mjcf``: a MuJoCo model, written by :func:`pkm_dynamics.export.mjcf.export_mjcf`.

Every exporter writes through :func:`pkm_dynamics.export.output.write_files` (never through a
link planted in the output folder, never into the current folder for an empty ``--out``).
"""

from pathlib import Path

from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.export.c_project import write_project
from pkm_dynamics.export.errors import ExportError
from pkm_dynamics.export.matlab import write_functions
from pkm_dynamics.export.model_source import load_source
from pkm_dynamics.export.output import checked_out_dir

LANGUAGES = ("c", "matlab", "mjcf")


def export(robot, lang, out_dir, model_dir=None, parameters=2):
    """Write the export of ``robot`` (name or YAML path) in ``lang`` into ``out_dir``; returns the Path."""
    if lang not in LANGUAGES:
        raise ExportError(f"unknown export language {lang!r} (known: {', '.join(LANGUAGES)})")
    out = Path(checked_out_dir(out_dir))        # refuses an empty --out before any work
    if lang == "mjcf":
        return _export_mjcf(robot, out)

    definition = load_definition(resolve_robot(robot))
    if definition.asymmetric and definition.full_frame:
        raise ExportError(f"{definition.name}: --lang {lang} of asymmetric PKMs with full-frame legs (a leg's own "
                          "chain or links with coupling_euler) is not implemented; the Python model and the node "
                          "evaluate them, and --lang mjcf exports them")
    src = load_source(robot, model_dir=model_dir, parameters=parameters)
    if lang == "c":
        return write_project(src, out)

    return write_functions(src, out)


def _export_mjcf(robot, out):
    try:
        from pkm_dynamics.export.mjcf import export_mjcf   # MuJoCo: optional
    except ImportError as exc:
        raise ExportError("--lang mjcf needs pkm_dynamics.export.mjcf.export_mjcf, which is not available here "
                          f"({exc})") from None
    definition = load_definition(resolve_robot(robot))
    return Path(export_mjcf(definition, definition.values(), out))

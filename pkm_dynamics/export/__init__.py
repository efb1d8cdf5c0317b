"""Exports of a generated model for use outside Python (a later stage than the runtime).

- ``c``: a self-contained C99 project (c_project.py) with the one evaluator kernel (generator/c_kernel.py);
- ``matlab``: MATLAB/Octave functions (matlab.py);
- ``mjcf``: a MuJoCo model, written by :func:`pkm_dynamics.export.mjcf.export_mjcf`.
"""

from pathlib import Path

from pkm_dynamics.core.errors import PkmDynamicsError

LANGUAGES = ("c", "matlab", "mjcf")


class ExportError(PkmDynamicsError):
    """An export could not be written (unknown language, missing exporter, unsupported model)."""

    reason = "export"


def export(robot, lang, out_dir, model_dir=None, parameters=2):
    """Write the export of ``robot`` (name or YAML path) in ``lang`` into ``out_dir``; returns the Path."""
    if lang not in LANGUAGES:
        raise ExportError(f"unknown export language {lang!r} (known: {', '.join(LANGUAGES)})")
    out = Path(out_dir)
    if lang == "mjcf":
        return _export_mjcf(robot, out)
    from pkm_dynamics.export.model_source import load_source

    src = load_source(robot, model_dir=model_dir, parameters=parameters)
    if lang == "c":
        from pkm_dynamics.export.c_project import write_project

        return write_project(src, out)
    from pkm_dynamics.export.matlab import write_functions

    return write_functions(src, out)


def _export_mjcf(robot, out):
    from pkm_dynamics.definition.load import load_definition, resolve_robot

    try:
        from pkm_dynamics.export.mjcf import export_mjcf
    except ImportError as exc:
        raise ExportError(f"--lang mjcf needs pkm_dynamics.export.mjcf.export_mjcf, which is not available here ({exc})") \
            from None
    definition = load_definition(resolve_robot(robot))
    return Path(export_mjcf(definition, definition.values(), out))

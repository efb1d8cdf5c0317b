"""Load or generate: ``load_model``, the one layer that knows both the generator and the runtime.

The generator and the runtime are independent siblings above the artifact format (README,
"Layout"; the import contract in ``.importlinter``): neither imports the other. This module reads
an artifact into a runtime Model and calls the generator only when the model folder is missing
or holds another artifact format, and ``generate`` is true (a function-local import: SymPy is
loaded only then).
"""

from pkm_dynamics.artifact import format as artifact
from pkm_dynamics.artifact.values_file import read_values_file
from pkm_dynamics.core.errors import ArtifactError, ValuesFileError
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.runtime.model import MAX_CONDITION, Model


def load_model(robot, model_dir=None, fold_values=False, generate=True, max_condition=None, backend="auto",
               parameters=None, values=None):
    """The :class:`~pkm_dynamics.runtime.model.Model` of ``robot`` (a name in config/robots or a path).

    ``parameters``: the parameter form of the artifact (1, 2 or 3; None: 2, or the values file's).
    ``values``: a values file (artifact/values_file.py) whose dynamics parameters and friction the
    model uses (:meth:`~pkm_dynamics.runtime.model.Model.with_values_file`); its form picks the
    artifact (DynPar 3: the base-parameter model), no regeneration for another file.

    The artifact is generated when its folder has no model.json or holds a model of another
    artifact format (an older pkm_dynamics), if ``generate``; any other problem (stale structure,
    edited or damaged files) is an :class:`ArtifactError` and never silently overwritten.
    Concurrent first uses in several processes are safe: each generates, the first one's folder
    is moved in and the others use it.
    """
    path = resolve_robot(robot)
    definition = load_definition(path)
    values_file = read_values_file(values, definition) if values is not None else None
    if values_file is not None and parameters is not None and parameters != values_file.parameter_form:
        raise ValuesFileError([f"parameter_form: a DynPar {values_file.parameter_form} values file, but parameters="
                               f"{parameters} was asked for"], values_file.path)
    parameters = parameters or (values_file.parameter_form if values_file else 2)
    values = definition.values()
    target = artifact.artifact_dir(definition, model_dir, values.sha256() if fold_values else None, parameters)
    state = artifact.artifact_state(target)
    if state == "missing" and not generate:
        option = f" --parameters {parameters}" if parameters != 2 else ""
        raise ArtifactError(f"no precompiled model for {definition.name} in {artifact.short_path(target.parent)}; "
                            f"generate it with: pkm-dynamics generate {artifact.short_path(path)}{option}")
    if state != "present":
        if not generate:
            artifact.read_artifact(target, definition)      # raises: says which format it found
        from pkm_dynamics.generator.generate import generate_model  # SymPy only when generating

        generate_model(definition, model_dir, fold_values=fold_values, values=values, parameters=parameters)
    info, module = artifact.read_artifact(target, definition)
    model = Model(definition, info, module, values, target, MAX_CONDITION if max_condition is None else max_condition,
                  backend)
    return model if values_file is None else model.with_values_file(values_file)

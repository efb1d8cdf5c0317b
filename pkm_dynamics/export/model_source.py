"""What an export starts from: the definition, its values and the artifact's generated code.

The generated straight-line code is taken from the model artifact (generated on first use by the
generator, checked by the loader), never derived again: the exported C is the same text as the
artifact's ``model_functions.c``, the MATLAB functions a translation of ``model_functions.py``.
"""

from dataclasses import dataclass
from pathlib import Path

from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.errors import ArtifactError, DefinitionError
from pkm_dynamics.definition.parameters import parameter_values, parameter_vector
from pkm_dynamics.loading import load_model


@dataclass
class ModelSource:
    definition: object
    values: object
    info: dict              # model.json
    parameters: tuple       # the runtime's parameter vector (names: info["parameters"])
    c_functions: list       # generated C functions, file order
    python_source: str      # model_functions.py (checked against its checksum by the loader)
    model: object           # the runtime Model (for its home IK and defaults)


def load_source(robot, model_dir=None, parameters=2):
    """The export inputs of ``robot`` (name or YAML path); DynPar 1 or 2 only."""
    if parameters not in (1, 2):
        raise DefinitionError([f"--parameters {parameters}: the export supports the parameter forms 1 and 2 (the "
                               "base parameters of form 3 are fitted per value set, which a C setter cannot redo)"],
                              str(robot))
    model = load_model(robot, model_dir=model_dir, parameters=parameters)
    folder = Path(model.model_path)
    info = model.info
    try:
        c_text = (folder / info["c_library"]["source"]).read_text() if info.get("c_library", {}).get("source") \
            else (folder / "model_functions.c").read_text()
        py_text = (folder / info["module"]).read_text()
    except (OSError, KeyError) as exc:
        raise ArtifactError(f"{folder}: cannot read the generated code ({exc}); regenerate with pkm-dynamics "
                            "generate") from None
    functions = c_kernel.generated_functions(c_text)
    names = {f.split("(", 1)[0].split()[-1] for f in functions}
    missing = [n for n in ("leg_ik", "platform_wrench", "inverse_jacobian", "dynamics_terms", "regressor")
               if n not in names]
    if missing:
        raise ArtifactError(f"{folder}: generated C code lacks {', '.join(missing)}; regenerate the model")
    definition, values = model.definition, model.values
    vector = parameter_vector(info["parameters"], parameter_values(definition, values))
    return ModelSource(definition, values, info, vector, functions, py_text, model)

"""A values file applied to a Model: which entries of its parameter vector the file sets (runtime).

``Model.with_values_file`` (model.py) gives a new Model, the same compiled code, whose dynamics
parameters come from a values file (artifact/values_file.py): DynPar 2 files set the regressor
parameters of a DynPar 2 model, DynPar 3 files the base parameters of a DynPar 3 model (the
entries the model already takes, see ``Model._build``), and the file's friction overrides the
definition's per actuator and kind. The file's parameters hold for the values they were applied
at; a later payload or gravity (``with_payload``, ``with_values``) adds what it changes: DynPar 2
is linear in the bodies' mass properties and p_base = p_b + β p_d linear in p, so the change of p
(mapped through the model's regrouping for DynPar 3) is added to the file's numbers. Other
constants or links would change the geometry or the bodies the file was identified for: refused.
"""

import os

from pkm_dynamics.artifact.base_parameters import base_parameter_values
from pkm_dynamics.artifact.values_file import read_values_file, ValuesFile
from pkm_dynamics.core.errors import ValuesFileError
from pkm_dynamics.definition.parameters import parameter_values


def checked_values_file(values_file, definition, info):
    """The ValuesFile of ``values_file`` (a path or a ValuesFile) checked against the model's
    definition and artifact (``info``: model.json): its form is the model's, DynPar 3 names are the
    model's base parameters, a model with folded values takes none."""
    base = info.get("base_parameters") or {}
    independent = list(base.get("independent") or ()) if info.get("parameter_form") == 3 else None
    if isinstance(values_file, ValuesFile):
        vf, source = values_file, values_file.path or "<values file>"
    elif isinstance(values_file, (str, os.PathLike)):
        vf = read_values_file(values_file, definition, base_parameters=independent)
        source = vf.path
    else:
        raise ValuesFileError([f"expected a values file path or a ValuesFile, got {type(values_file).__name__}"],
                              "<values file>")
    form = info.get("parameter_form")
    if info.get("folded_values"):
        raise ValuesFileError(["<top>: this model has its values folded into the code (--fold-values); a values "
                               "file needs the regular model"], source)
    if vf.parameter_form != form:
        raise ValuesFileError([f"parameter_form: a DynPar {vf.parameter_form} values file needs a model generated "
                               f"with --parameters {vf.parameter_form} (this model: DynPar {form})"], source)
    if form == 3 and set(vf.parameters) != set(independent):
        missing = [n for n in independent if n not in vf.parameters]
        raise ValuesFileError([f"parameters: not the base parameters of this model ({len(missing)} missing: "
                               f"{', '.join(missing[:6])})"], source)
    return vf


def reference_parameters(definition, info, values):
    """The DynPar 2 regressor vector of ``values``: what a file's parameters are applied at."""
    vals = parameter_values(definition, values)
    return tuple(vals[n] for n in info["regressor_parameters"])


def applied_parameters(definition, info, module, values, values_file, reference):
    """{name: value} the values file sets in the parameter vector of a model with ``values``:
    the file's numbers plus what the bodies' DynPar 2 parameters changed since ``reference``
    (exactly the file's numbers when nothing changed)."""
    reg = info["regressor_parameters"]
    now = reference_parameters(definition, info, values)
    delta = [a - b for a, b in zip(now, reference)]
    file_p = values_file.parameters
    if values_file.parameter_form == 2:
        return {n: file_p[n] + d if d else file_p[n] for n, d in zip(reg, delta)}
    independent = info["base_parameters"]["independent"]
    if not any(delta):
        return {n: file_p[n] for n in independent}
    shift = base_parameter_values(module, definition, values, info, delta)
    return {n: file_p[n] + shift[n] for n in independent}


def check_overrides(values_file, constants, links):
    """Other constants or links under a values file: refused (its numbers hold for its geometry and bodies)."""
    if constants or links is not None:
        what = "constants" if constants else "links"
        raise ValuesFileError([f"{what}: a model whose dynamics parameters come from this values file takes another "
                               "payload or gravity only (the file holds for its geometry and bodies); apply other "
                               "values to the model without the file"], values_file.path or "<values file>")

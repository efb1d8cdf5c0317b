"""Edited copies of a robot definition for the definition tests: a YAML file as plain data, that
data loaded back through the package's own reader under a label (the file name its errors name),
and the problems a refused edit reports (DefinitionError.problems: key path and reason each)."""
import pytest
import yaml

from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.definition.load import load_definition_text


def read_data(path):
    """The definition file at ``path`` as plain YAML data, to edit."""
    return yaml.safe_load(path.read_text())


def load_data(data, label):
    """The RobotDefinition of the (edited) ``data``; its errors name the file ``label``."""
    return load_definition_text(yaml.safe_dump(data, sort_keys=False), label)


def problems_of(data, label):
    """The problems of ``data``, which the reader must refuse."""
    with pytest.raises(DefinitionError) as exc:
        load_data(data, label)
    return exc.value.problems

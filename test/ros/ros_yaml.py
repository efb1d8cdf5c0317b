"""YAML -> ROS message, the way `ros2 service call` / `ros2 topic pub` fill a request.

rosidl_runtime_py (whose set_message_fields the ros2 CLI uses) has no wheel for this venv, so this
is a tiny equivalent of it: yaml.safe_load, then every key must be a field of the message, nested
messages are filled recursively, numbers are converted to the field's type (an int for a float64
field, as the CLI accepts), a missing field keeps its default. An unknown field is an error, as in
the CLI."""
import importlib

import yaml


def _element_type(kind):
    """The message class of a 'sequence<pkg/Type>' / 'pkg/Type[N]' field, else None."""
    inner = kind[len('sequence<'):-1] if kind.startswith('sequence<') else kind.split('[')[0]
    inner = inner.split(',')[0]
    if '/' not in inner:
        return None
    pkg, name = inner.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def set_message_fields(msg, values):
    fields = msg.get_fields_and_field_types()
    for name, value in (values or {}).items():
        if name not in fields:
            raise AttributeError(f'{type(msg).__name__} has no field {name!r}')
        current = getattr(msg, name)
        if hasattr(current, 'get_fields_and_field_types'):
            set_message_fields(current, value)
            continue
        kind = fields[name]
        element = _element_type(kind) if isinstance(value, list) else None
        if element is not None:
            setattr(msg, name, [set_message_fields(element(), v) for v in value])
            continue
        if kind in ('double', 'float'):
            value = float(value)
        elif kind.startswith(('int', 'uint')) or kind == 'octet':
            value = int(value)
        setattr(msg, name, value)
    return msg


def message_from_yaml(msg_type, text):
    return set_message_fields(msg_type(), yaml.safe_load(text))

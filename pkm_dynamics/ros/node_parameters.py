"""The node's parameters declared on rclpy from params.PARAMETERS (descriptions, ranges,
read_only), each with a value: a parameter without one would empty ``ros2 param dump``
(its get_parameters request is refused as a whole)."""
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from pkm_dynamics.ros.params import PARAMETERS, validate

ARRAY_TYPES = {'string_array': Parameter.Type.STRING_ARRAY, 'double_array': Parameter.Type.DOUBLE_ARRAY}


def _descriptor(name, spec):
    d = ParameterDescriptor(name=name, description=spec.description,
                            read_only=spec.read_only and name != 'robot')   # robot: own refusal
    if spec.range is not None:
        lo, hi = spec.range
        if isinstance(lo, int):
            d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    return d


def declare_parameters(node):
    """Declare every parameter on ``node``; return {name: validated value}."""
    for name, spec in PARAMETERS.items():
        d = _descriptor(name, spec)
        if spec.type in ARRAY_TYPES:
            # typed STRING_ARRAY / DOUBLE_ARRAY (an empty default cannot carry the type), the
            # empty list unless the user gave one
            declared = node.declare_parameter(name, ARRAY_TYPES[spec.type], d)
            if declared.type_ == Parameter.Type.NOT_SET:
                node.set_parameters([Parameter(name, ARRAY_TYPES[spec.type], [])])
        else:
            node.declare_parameter(name, spec.default, d)
    return {name: validate(name, node.get_parameter(name).value) for name in PARAMETERS}

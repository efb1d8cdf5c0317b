"""Declare a node's parameters from its table of ``params.Spec`` entries, each with a
ParameterDescriptor: the description, ``read_only`` (rclpy refuses a run-time change with "read
only", for a parameter whose change needs a reconfigure or a restart) and, for a ranged number,
its integer or floating-point range (rclpy refuses a value outside it with the range; ``ros2 param
describe`` shows it). The node's own on-set-parameters callback then checks what a range cannot
say, and applies the value.
"""
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter


def descriptor(name, spec, read_only=None):
    """The ParameterDescriptor of ``spec``; ``read_only`` overrides ``spec.read_only``."""
    d = ParameterDescriptor(name=name, description=spec.description,
                            read_only=spec.read_only if read_only is None else read_only)
    if spec.range is not None:
        lo, hi = spec.range
        if isinstance(lo, int) and isinstance(hi, int):
            d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                         step=0.0)]
    return d


def declare_parameters(node, specs, set_internally=()):
    """Declare every parameter of ``specs`` on ``node``. Names in ``set_internally`` are read-only
    for users but set by the node itself (its callback refuses a user's change instead, since a
    read-only descriptor would refuse the node's own ``set_parameters`` too). A start-up override
    outside a range raises rclpy's InvalidParameterValueException, which names the range."""
    for name, spec in specs.items():
        d = descriptor(name, spec, read_only=spec.read_only and name not in set_internally)
        default = {'string_array': Parameter.Type.STRING_ARRAY,
                   'double_array': Parameter.Type.DOUBLE_ARRAY}.get(spec.type, spec.default)
        node.declare_parameter(name, default, d)

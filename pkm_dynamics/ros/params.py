"""Node parameters: defaults, descriptions and validation (pure Python, no rclpy import).

``validate(name, value)`` returns the normalised value or raises ``ValueError`` with a reason;
the node uses it in its on-set-parameters callback so that a bad value is refused.
"""
import math
import re

_TOPIC_RE = re.compile(r'^~?/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$')
_FRAME_RE = re.compile(r'^[A-Za-z_][A-Za-z0-9_/]*$')
_JOINT_RE = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')


def _finite_float(name, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f'{name}: expected a number, got {type(v).__name__}')
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f'{name}: must be finite')
    return v


def _vector(name, v, n):
    if isinstance(v, (str, bytes)) or not hasattr(v, '__len__'):
        raise ValueError(f'{name}: expected a list of {n} numbers')
    if len(v) != n:
        raise ValueError(f'{name}: expected {n} numbers, got {len(v)}')
    return [_finite_float(f'{name}[{i}]', x) for i, x in enumerate(v)]


def _robot(v):
    if not isinstance(v, str) or not v.strip():
        raise ValueError('robot: must be a non-empty robot name or definition path')
    if any(c in v for c in '\n\r\0'):
        raise ValueError('robot: control characters are not allowed')
    return v.strip()


def _model_dir(v):
    if not isinstance(v, str) or any(c in v for c in '\n\r\0'):
        raise ValueError('model_dir: must be a path string ("" = default cache)')
    return v


def _base_frame(v):
    if not isinstance(v, str) or not _FRAME_RE.match(v) or v.startswith('/'):
        raise ValueError(f'base_frame: {v!r} is not a valid frame id (REP-105/TF2: no leading "/")')
    return v


def _input_qos(v):
    if v not in ('reliable', 'sensor_data'):
        raise ValueError(f"input_qos: must be 'reliable' or 'sensor_data', got {v!r}")
    return v


def _sync_tolerance(v):
    v = _finite_float('sync_tolerance', v)
    if v < 0.0 or v > 1.0:
        raise ValueError('sync_tolerance: must be in [0, 1] s')
    return v


def _topic(v):
    if not isinstance(v, str):
        raise ValueError('effort_command_topic: must be a string')
    if v and not _TOPIC_RE.match(v):
        raise ValueError(f'effort_command_topic: {v!r} is not a valid topic name')
    return v


def _record_path(v):
    if not isinstance(v, str) or any(c in v for c in '\n\r\0'):
        raise ValueError('record_path: must be a file path string ("" = no recording)')
    return v


def _joint_names(v):
    if isinstance(v, str) or not hasattr(v, '__iter__'):
        raise ValueError('joint_names: expected a list of strings')
    v = list(v)
    if v == ['']:
        v = []
    for n in v:
        if not isinstance(n, str) or not _JOINT_RE.match(n):
            raise ValueError(f'joint_names: {n!r} is not a valid joint name')
    if len(set(v)) != len(v):
        raise ValueError('joint_names: names must be unique')
    return v


def _bool(name):
    def check(v):
        if not isinstance(v, bool):
            raise ValueError(f'{name}: expected a bool')
        return v
    return check


def _payload_mass(v):
    v = _finite_float('payload_mass', v)
    if v < 0.0:
        raise ValueError('payload_mass: must be >= 0 kg')
    return v


def _payload_inertia(v):
    v = _vector('payload_inertia', v, 6)
    xx, yy, zz, xy, xz, yz = v
    if min(xx, yy, zz) < 0.0:
        raise ValueError('payload_inertia: principal moments must be >= 0')
    tol = 1e-12
    if xx + yy < zz - tol or yy + zz < xx - tol or xx + zz < yy - tol:
        raise ValueError('payload_inertia: violates the triangle inequality of a rigid body')
    # positive semi-definite check of [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    m2 = [xx * yy - xy * xy, yy * zz - yz * yz, xx * zz - xz * xz]
    det = (xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz))
    scale = max(abs(x) for x in v) or 1.0
    if min(m2) < -tol * scale ** 2 or det < -tol * scale ** 3:
        raise ValueError('payload_inertia: the inertia tensor is not positive semi-definite')
    return v


# name -> (default, description, validator, read_only)
PARAMETERS = {
    'robot': ('3RRR', 'robot name in config/robots or path to a definition YAML (switch at run '
              'time with ~/regenerate_model)', _robot, True),
    'model_dir': ('', 'directory of generated models ("" = PKM_DYNAMICS_CACHE or default)',
                  _model_dir, True),
    'base_frame': ('base', 'expected header.frame_id of every input (robot base frame)',
                   _base_frame, False),
    'input_qos': ('reliable', "QoS of the input topics: 'reliable' or 'sensor_data'", _input_qos,
                  True),
    'sync_tolerance': (0.0, 'max stamp difference (s) when matching pose/twist/accel; 0 = equal',
                       _sync_tolerance, False),
    'effort_command_topic': ('', 'if set, also publish std_msgs/Float64MultiArray efforts there '
                             '(JointGroupEffortController)', _topic, True),
    'joint_names': (['', ], 'override of the actuator names (empty = from the definition)',
                    _joint_names, False),
    'zero_on_shutdown': (False, 'publish zero efforts once when the node stops',
                         _bool('zero_on_shutdown'), False),
    'payload_mass': (0.0, 'payload mass (kg) rigidly attached to the platform', _payload_mass,
                     False),
    'payload_com': ([0.0, 0.0, 0.0], 'payload centre of mass in frame P (m)',
                    lambda v: _vector('payload_com', v, 3), False),
    'record_path': ('', 'if set, record the node inputs and outputs to this MCAP file while it runs '
                    '(rosbag2 layout; pkm-dynamics replay/plot read it)', _record_path, True),
    'payload_inertia': ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                        'payload inertia [xx, yy, zz, xy, xz, yz] about its CoM in frame P',
                        _payload_inertia, False),
}

PAYLOAD_PARAMS = ('payload_mass', 'payload_com', 'payload_inertia')


def validate(name, value):
    """Return the normalised value of parameter ``name`` or raise ValueError(reason)."""
    if name not in PARAMETERS:
        raise ValueError(f'unknown parameter {name!r}')
    return PARAMETERS[name][2](value)


def defaults():
    return {k: v[0] for k, v in PARAMETERS.items()}

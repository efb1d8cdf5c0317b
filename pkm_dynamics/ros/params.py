"""Node parameters: defaults, descriptions, ranges and validation (pure Python, no rclpy import).

``validate(name, value)`` returns the normalised value or raises ``ValueError`` with a reason;
the node uses it in its on-set-parameters callback so that a bad value is refused.
``PARAMETERS[name]`` is a ``Spec``: default,
description, check, read_only (refused at run time), range (lo, hi) for the descriptor, and the
type name for defaults that cannot carry one ('string_array').
"""
from collections import namedtuple
import math
from pathlib import Path
import re

from pkm_dynamics.definition.load import robots_dirs

Spec = namedtuple('Spec', 'default description check read_only range type', defaults=(None, None))
INPUT_QOS = ('reliable', 'sensor_data', 'latest')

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
    if v not in INPUT_QOS:
        raise ValueError(f"input_qos: must be one of {', '.join(INPUT_QOS)}, got {v!r}")
    return v


def _ranged(name, lo, hi, kind=float):
    def check(v):
        if kind is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f'{name}: expected an integer')
        else:
            v = _finite_float(name, v)
        if not lo <= v <= hi:
            raise ValueError(f'{name}: must be in [{lo}, {hi}]')
        return v
    return check


def _definition_dirs(v):
    if isinstance(v, str) or not hasattr(v, '__iter__'):
        raise ValueError('definition_dirs: expected a list of folder paths')
    v = [str(x) for x in v]
    if not v or any(not x.strip() or any(c in x for c in '\n\r\0') for x in v):
        raise ValueError('definition_dirs: at least one folder path, no empty or control characters')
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


def _values_file(v):
    if not isinstance(v, str) or any(c in v for c in '\n\r\0'):
        raise ValueError('values_file: must be a file path string ("" = the definition\'s values)')
    return v.strip()


def _joint_names(v):
    if v is None:               # not set: the names of the definition
        return []
    if isinstance(v, str) or not hasattr(v, '__iter__'):
        raise ValueError('joint_names: expected a list of strings')
    v = list(v)
    if v == ['']:               # the old sentinel, still accepted
        v = []
    for n in v:
        if not isinstance(n, str) or not _JOINT_RE.match(n):
            raise ValueError(f'joint_names: {n!r} is not a valid joint name')
    if len(set(v)) != len(v):
        raise ValueError('joint_names: names must be unique')
    return v


def _actuator_preload(v):
    if v is None:               # not set: no preload
        return []
    if isinstance(v, (str, bytes)) or not hasattr(v, '__len__'):
        raise ValueError('actuator_preload: expected a list of numbers (one per actuator) or []')
    if len(v) > 1000:
        raise ValueError(f'actuator_preload: expected one number per actuator, got {len(v)}')
    return [_finite_float(f'actuator_preload[{i}]', x) for i, x in enumerate(v)]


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


def _package_robot_dirs():
    """The package's robots folders (source tree and/or ament share), as the library finds them."""
    found = [str(d.resolve()) for d in robots_dirs() if d.is_dir()]
    return list(dict.fromkeys(found)) or [str(Path(__file__).resolve().parents[2] / 'config' / 'robots')]


MIB = 1 << 20

# the defaults here are the ones of config/pkm_dynamics.yaml and the README (a test checks)
PARAMETERS = {
    'robot': Spec('3RRR', 'robot name in config/robots or path to a definition YAML; read-only at '
                  'run time (switch with ~/regenerate_model), shows the active model', _robot, True),
    'model_dir': Spec('', 'directory of generated models ("" = PKM_DYNAMICS_CACHE or default)',
                      _model_dir, True),
    'autostart': Spec(True, 'configure and activate at startup (no lifecycle manager needed)',
                      _bool('autostart'), True),
    'base_frame': Spec('base', 'expected header.frame_id of every input (robot base frame)',
                       _base_frame, False),
    'input_qos': Spec('reliable', "QoS of the stream inputs: 'reliable' (KEEP_LAST 1000), "
                      "'sensor_data' (best effort) or 'latest' (reliable, KEEP_LAST 1)",
                      _input_qos, True),
    'sync_tolerance': Spec(0.0, 'max stamp difference (s) when matching pose/twist/accel; 0 = equal',
                           _sync_tolerance, False, (0.0, 1.0)),
    'effort_command_topic': Spec('', 'if set, also publish std_msgs/Float64MultiArray efforts there '
                                 '(JointGroupEffortController)', _topic, True),
    'joint_names': Spec([], 'override of the actuator names (empty = from the definition)',
                        _joint_names, False, None, 'string_array'),
    'actuator_preload': Spec([], 'null-space preload of a redundantly actuated robot, one number per '
                             'actuator (N*m or N; [] = none): the efforts closest to it that give the '
                             'same platform wrench', _actuator_preload, False, None, 'double_array'),
    'zero_on_shutdown': Spec(False, 'publish zero efforts once on deactivate/shutdown (a Delta or '
                             'hexapod then drops under gravity)', _bool('zero_on_shutdown'), False),
    'payload_mass': Spec(0.0, 'payload mass (kg) rigidly attached to the platform', _payload_mass,
                         False, (0.0, 1.0e6)),
    'payload_com': Spec([0.0, 0.0, 0.0], 'payload centre of mass in frame P (m)',
                        lambda v: _vector('payload_com', v, 3), False),
    'payload_inertia': Spec([0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                            'payload inertia [xx, yy, zz, xy, xz, yz] about its CoM in frame P',
                            _payload_inertia, False),
    'values_file': Spec('', 'values file (pkm_dynamics.values/1, e.g. from pkm-dynamics identify) '
                        'whose dynamics parameters and friction the model uses ("" = the '
                        "definition's); settable at run time: applies between two samples, a bad "
                        'file is refused with the reason and the old values stay', _values_file,
                        False),
    'record_path': Spec('', 'if set, record the node inputs and outputs to this new MCAP file '
                        '(an existing file is refused; rosbag2 layout)', _record_path, True),
    'allow_regeneration': Spec(False, 'serve ~/regenerate_model (off by default)',
                               _bool('allow_regeneration'), True),
    'definition_dirs': Spec(_package_robot_dirs(), 'folders ~/regenerate_model may read definitions '
                            "from (default: the package's config/robots)",
                            _definition_dirs, True),
    'realtime_priority': Spec(0, 'SCHED_FIFO priority (1-99) of the stream threads; 0 = normal '
                              'scheduling (needs CAP_SYS_NICE or an rtprio limit, else a warning)',
                              _ranged('realtime_priority', 0, 99, int), True, (0, 99)),
    'cpu_dma_latency_us': Spec(-1, 'PM QoS CPU wake-up latency (us) requested while active, as '
                               'cyclictest does; 0 = idle CPUs poll; -1 = no request',
                               _ranged('cpu_dma_latency_us', -1, 10_000_000, int), True,
                               (-1, 10_000_000)),
    'regeneration_timeout': Spec(300.0, 'wall-clock limit (s) of one regeneration child process',
                                 _ranged('regeneration_timeout', 1.0, 86400.0), True, (1.0, 86400.0)),
    'regeneration_memory_mib': Spec(1024, 'address-space limit (MiB) of the regeneration child',
                                    _ranged('regeneration_memory_mib', 64, 1 << 20, int), True,
                                    (64, 1 << 20)),
}

PAYLOAD_PARAMS = ('payload_mass', 'payload_com', 'payload_inertia')


def validate(name, value):
    """Return the normalised value of parameter ``name`` or raise ValueError(reason)."""
    if name not in PARAMETERS:
        raise ValueError(f'unknown parameter {name!r}')
    return PARAMETERS[name][2](value)


def defaults():
    return {k: v[0] for k, v in PARAMETERS.items()}

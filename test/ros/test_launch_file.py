"""launch/pkm_dynamics.launch.py without launch_ros (no wheel here): the declared arguments and
their defaults, read from the file's syntax tree, and the overrides it builds, run with stand-ins
for the launch classes."""
import ast
import sys
import types
from pathlib import Path

LAUNCH = Path(__file__).resolve().parents[2] / 'launch' / 'pkm_dynamics.launch.py'


def _declared():
    tree = ast.parse(LAUNCH.read_text())
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'DeclareLaunchArgument':
            kw = {k.arg: k.value for k in node.keywords}
            default = kw.get('default_value')
            out[node.args[0].value] = default.value if isinstance(default, ast.Constant) else '<expr>'
    return out


def test_arguments():
    d = _declared()
    assert set(d) == {'params_file', 'robot', 'namespace', 'use_sim_time', 'log_level', 'autostart',
                      'launch_prefix'}
    assert d['launch_prefix'] == '' and d['robot'] == '' and d['use_sim_time'] == 'false' and d['autostart'] == 'true'


def _load_with_stubs(monkeypatch):
    made = {}

    class Stub:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs
            made.setdefault(type(self).__name__, []).append(self)

    mods = {'launch': ['LaunchDescription'], 'launch.actions': ['DeclareLaunchArgument', 'OpaqueFunction'],
            'launch.substitutions': ['LaunchConfiguration'], 'launch_ros.actions': ['LifecycleNode'],
            'ament_index_python.packages': []}
    for name, classes in mods.items():
        m = types.ModuleType(name)
        for c in classes:
            setattr(m, c, type(c, (Stub,), {}))
        if name == 'ament_index_python.packages':
            m.get_package_share_directory = lambda pkg: '/share'
        monkeypatch.setitem(sys.modules, name, m)
    ns = {'__file__': str(LAUNCH)}
    exec(compile(LAUNCH.read_text(), str(LAUNCH), 'exec'), ns)   # our own launch file
    return ns, made


def _node_for(ns, values):
    class Context:
        pass

    class Config:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return values[self.name]
    ns['LaunchConfiguration'] = Config
    return ns['_node'](Context())[0]


def test_robot_passed_only_when_given(monkeypatch):
    ns, _ = _load_with_stubs(monkeypatch)
    base = dict(params_file='p.yaml', robot='', namespace='arm1', use_sim_time='true',
                log_level='debug', autostart='false', launch_prefix='')
    node = _node_for(ns, base)
    assert 'prefix' not in node.kwargs
    params = node.kwargs['parameters']
    assert params[0] == 'p.yaml' and 'robot' not in params[1]
    assert params[1]['use_sim_time'] is True and params[1]['autostart'] is False
    assert node.kwargs['namespace'] == 'arm1' and 'debug' in node.kwargs['arguments']
    node = _node_for(ns, dict(base, robot='6UPS', launch_prefix='taskset -c 1'))
    assert node.kwargs['parameters'][1]['robot'] == '6UPS'
    assert node.kwargs['prefix'] == 'taskset -c 1'

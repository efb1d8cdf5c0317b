"""Packaging (issue 9): one ament_cmake package that a plain `colcon build` in any workspace builds.

The workspace test is what a ROS user does: src/ holds this repository and another package, a
plain `colcon build` (no flags, the ROS 2 wheels of .venv as the underlay), source
install/setup.sh, run the installed node the way `ros2 run` finds it (ament index -> prefix ->
lib/pkm_dynamics/pkm_dynamics_node), stream states to it and call ~/evaluate.
"""
import ast
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
ROBOT = '3RRR'

# Every key package.xml may use, with where rosdep resolves it (checked against rosdistro at the
# time of writing: jazzy/distribution.yaml release packages, rosdep/python.yaml, rosdep/base.yaml).
KNOWN_ROSDEP_KEYS = {
    # jazzy/distribution.yaml: repository -> released package
    'ament_cmake': 'ament_cmake', 'ament_cmake_python': 'ament_cmake',
    'rosidl_default_generators': 'rosidl_defaults', 'rosidl_default_runtime': 'rosidl_defaults',
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces', 'lifecycle_msgs': 'rcl_interfaces',
    'ament_index_python': 'ament_index', 'std_msgs': 'common_interfaces',
    'geometry_msgs': 'common_interfaces', 'sensor_msgs': 'common_interfaces',
    'trajectory_msgs': 'common_interfaces', 'diagnostic_msgs': 'common_interfaces',
    'launch': 'launch', 'launch_ros': 'launch_ros', 'pinocchio': 'pinocchio',
    'rosgraph_msgs': 'rcl_interfaces', 'std_srvs': 'common_interfaces',
    # rosdep/python.yaml
    'python3-numpy': 'python.yaml', 'python3-sympy': 'python.yaml', 'python3-yaml': 'python.yaml',
    'python3-matplotlib': 'python.yaml', 'python3-pil': 'python.yaml',
    'python3-pytest': 'python.yaml', 'python3-scipy': 'python.yaml',
    'python3-hypothesis': 'python.yaml', 'python3-pandas': 'python.yaml',
    'python3-rosbags-pip': 'python.yaml (pip: rosbags)', 'python3-mujoco-pip': 'python.yaml (pip: mujoco)',
    'mcap-ros2-support': 'python.yaml (pip: mcap-ros2-support, which requires mcap)',
    'python3-yourdfpy-pip': 'python.yaml (pip: yourdfpy)',
    # rosdep/base.yaml: no plain gcc key; g++-static -> g++ (Debian/Ubuntu), gcc (Arch), gcc-c++
    'g++-static': 'base.yaml',
}
REQUIRED_RUN = ('rclpy', 'rcl_interfaces', 'lifecycle_msgs', 'ament_index_python', 'std_msgs',
                'geometry_msgs', 'sensor_msgs', 'trajectory_msgs', 'diagnostic_msgs',
                'python3-numpy', 'python3-sympy', 'python3-yaml', 'mcap-ros2-support',
                'g++-static', 'rosidl_default_runtime')
DEP_TAGS = ('depend', 'build_depend', 'build_export_depend', 'buildtool_depend', 'exec_depend',
            'test_depend', 'doc_depend')


def _package_xml():
    return ET.parse(os.path.join(ROOT, 'package.xml')).getroot()


def test_interfaces_fields():
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, RegenerateModel
    assert set(PlatformState.get_fields_and_field_types()) == {'header', 'pose', 'twist', 'accel'}
    assert PlatformState.get_fields_and_field_types()['accel'] == 'geometry_msgs/Accel'
    req = EvaluateInverseDynamics.Request()
    assert isinstance(req.state, PlatformState)
    assert list(EvaluateInverseDynamics.Response.get_fields_and_field_types()) == [   # issue 9
        'status', 'message', 'actuators', 'leg_joints', 'platform_wrench', 'platform_wrench_rows']
    assert RegenerateModel.Request.get_fields_and_field_types() == {
        'robot': 'string', 'definition_yaml': 'string', 'activate': 'boolean'}
    assert list(RegenerateModel.Response.get_fields_and_field_types()) == [
        'status', 'success', 'active', 'message', 'model_path', 'definition_sha256',
        'generation_seconds', 'weighted_operations']
    assert RegenerateModel.Response.get_fields_and_field_types()['weighted_operations'] == 'int64'


def test_package_xml_keys_are_known_rosdep_keys():
    root = _package_xml()
    assert root.get('format') == '3' and root.findtext('name') == 'pkm_dynamics'
    assert root.find('export').findtext('build_type') == 'ament_cmake'
    assert root.findtext('member_of_group') == 'rosidl_interface_packages'
    deps = [(e.tag, e.text.strip()) for e in root if e.tag in DEP_TAGS]
    unknown = sorted({k for _, k in deps if k not in KNOWN_ROSDEP_KEYS})
    assert not unknown, f'not a known rosdep key: {unknown}'
    run = {k for t, k in deps if t in ('depend', 'exec_depend')}
    assert set(REQUIRED_RUN) <= run, set(REQUIRED_RUN) - run
    assert ('test_depend', 'pinocchio') in deps
    build = {k for t, k in deps if t in ('depend', 'build_depend', 'buildtool_depend')}
    assert {'ament_cmake', 'rosidl_default_generators', 'std_msgs', 'geometry_msgs'} <= build
    assert len(deps) == len(set(k for _, k in deps)), 'a key listed twice'


def _setup_kwargs(monkeypatch):
    """What setup.py passes to setuptools.setup (the `pip install .` path)."""
    import runpy
    import setuptools
    captured = {}
    monkeypatch.setattr(setuptools, 'setup', lambda **kw: captured.update(kw))
    monkeypatch.chdir(ROOT)
    runpy.run_path(os.path.join(ROOT, 'setup.py'), run_name='__main__')
    return captured


def test_package_metadata_license_urls_changelog(monkeypatch):
    root = _package_xml()
    assert root.findtext('license') == 'Apache-2.0'
    with open(os.path.join(ROOT, 'LICENSE')) as f:
        text = f.read()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    urls = {u.get('type'): u.text for u in root.findall('url')}
    assert set(urls) == {'website', 'repository', 'bugtracker'}
    assert all(u.startswith('https://') for u in urls.values())
    version = root.findtext('version')
    with open(os.path.join(ROOT, 'CHANGELOG.rst')) as f:
        log = f.read()
    assert log.startswith('^^^') and f'\n{version} (' in log
    import pkm_dynamics
    assert pkm_dynamics.__version__ == version
    captured = _setup_kwargs(monkeypatch)
    assert captured['version'] == version and captured['license'] == 'Apache-2.0'


def test_interface_package_named_once():
    """interfaces.py, the bag schemas, the bag reader and package.xml agree on the package."""
    from pkm_dynamics.bags import reader, schemas
    from pkm_dynamics.ros import interfaces
    assert interfaces.INTERFACE_PACKAGE == schemas.OWN_PACKAGE == _package_xml().findtext('name')
    assert reader.STATE_TYPE == f'{interfaces.INTERFACE_PACKAGE}/msg/PlatformState'
    assert interfaces.PlatformState.__module__.startswith(interfaces.INTERFACE_PACKAGE + '.msg')
    assert interfaces.EvaluateInverseDynamics.__module__.startswith(
        interfaces.INTERFACE_PACKAGE + '.srv')


def test_interfaces_fields():
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, PlatformState, RegenerateModel
    assert set(PlatformState.get_fields_and_field_types()) == {'header', 'pose', 'twist', 'accel'}
    assert PlatformState.get_fields_and_field_types()['accel'] == 'geometry_msgs/Accel'
    assert isinstance(EvaluateInverseDynamics.Request().state, PlatformState)
    assert set(RegenerateModel.Request.get_fields_and_field_types()) >= {
        'robot', 'definition_yaml', 'activate'}


def test_setup_py_installs_library_without_ros(monkeypatch):
    """`pip install .` (setup.py) installs the library, the CLI and the share files."""
    captured = _setup_kwargs(monkeypatch)
    files = dict(captured['data_files'])
    assert 'launch/pkm_dynamics.launch.py' in files['share/pkm_dynamics/launch']
    assert 'config/pkm_dynamics.yaml' in files['share/pkm_dynamics/config']
    assert 'config/robots/3RRR.yaml' in files['share/pkm_dynamics/config/robots']
    assert 'config/ros2_control/6UPS/controllers.yaml' in files['share/pkm_dynamics/config/ros2_control/6UPS']
    assert 'pkm_dynamics.ros' in captured['packages']
    assert not any(p.startswith(('test', 'msg', 'srv')) for p in captured['packages'])
    scripts = captured['entry_points']['console_scripts']
    assert 'pkm_dynamics_node = pkm_dynamics.ros.node:main' in scripts
    assert 'pkm-dynamics = pkm_dynamics.cli.main:main' in scripts


def test_default_config_yaml_matches_node_parameters():
    import yaml
    with open(os.path.join(ROOT, 'config', 'pkm_dynamics.yaml')) as f:
        cfg = yaml.safe_load(f)
    params = cfg['/**']['ros__parameters']       # keyed /** (issue 9; line changed by the node helper)
    from pkm_dynamics.ros.params import PARAMETERS
    assert set(params) <= set(PARAMETERS), set(params) - set(PARAMETERS)


# ---------------------------------------------------------------------------------------------
# the real workspace


DUMMY_SETUP = textwrap.dedent('''\
    from setuptools import setup
    setup(name='other_pkg', version='0.0.1', packages=['other_pkg'],
          data_files=[('share/ament_index/resource_index/packages', ['resource/other_pkg']),
                      ('share/other_pkg', ['package.xml'])])
''')
DUMMY_XML = textwrap.dedent('''\
    <?xml version="1.0"?>
    <package format="3">
      <name>other_pkg</name><version>0.0.1</version><description>a neighbour</description>
      <maintainer email="x@example.com">x</maintainer><license>Apache-2.0</license>
      <exec_depend>pkm_dynamics</exec_depend>
      <export><build_type>ament_python</build_type></export>
    </package>
''')


def _user_env(ws):
    """A ROS user's shell before sourcing the workspace: the ROS underlay (the venv with the
    wheels), nothing of this repository's dev build (.ros_ws) and no PYTHONPATH."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(('COLCON', 'AMENT', 'CMAKE_PREFIX', 'PYTHONPATH', 'PKM_'))}
    dev_ws = os.environ.get('PKM_ROS_WS', os.path.join(ROOT, '.ros_ws'))
    env['LD_LIBRARY_PATH'] = os.pathsep.join(
        p for p in os.environ.get('LD_LIBRARY_PATH', '').split(os.pathsep)
        if p and not p.startswith(dev_ws))
    env['AMENT_PREFIX_PATH'] = env['CMAKE_PREFIX_PATH'] = sys.prefix
    env['PKM_DYNAMICS_CACHE'] = str(ws / 'models')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def _sourced(ws, command):
    """`sh -c` with install/setup.sh sourced (POSIX sh: colcon-bash adds setup.bash)."""
    return ['sh', '-c', f'. "{ws}/install/setup.sh" && {command}']


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if shutil.which('colcon') is None or shutil.which('cmake') is None:
        pytest.skip('colcon/cmake not installed (make venv)')
    ws = tmp_path_factory.mktemp('ws')
    src = ws / 'src'
    other = src / 'other_pkg'
    (other / 'other_pkg').mkdir(parents=True)
    (other / 'resource').mkdir()
    (other / 'resource' / 'other_pkg').write_text('')
    (other / 'other_pkg' / '__init__.py').write_text('')
    (other / 'setup.py').write_text(DUMMY_SETUP)
    (other / 'package.xml').write_text(DUMMY_XML)
    os.symlink(ROOT, src / 'pkm_dynamics')
    env = _user_env(ws)
    listed = subprocess.run(['colcon', 'list', '--names-only'], cwd=ws, env=env,
                            capture_output=True, text=True, timeout=60)
    t0 = time.monotonic()
    out = subprocess.run(['colcon', 'build'], cwd=ws, env=env, capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return ws, env, listed.stdout.split(), time.monotonic() - t0


def test_plain_colcon_build_finds_and_installs_everything(workspace):
    ws, env, listed, seconds = workspace
    assert sorted(listed) == ['other_pkg', 'pkm_dynamics']
    inst = ws / 'install'
    assert (inst / 'other_pkg').is_dir()
    import importlib.util
    if importlib.util.find_spec('colcon_bash'):          # requirements-ros.txt: `source install/setup.bash`
        assert (inst / 'setup.bash').is_file()
    probe = textwrap.dedent('''\
        import json, os, pkm_dynamics, pkm_dynamics.msg, pkm_dynamics.srv, pkm_dynamics.ros.node
        from ament_index_python.packages import get_package_prefix, get_package_share_directory
        from ament_index_python.resources import get_resource
        print(json.dumps({
            'lib': pkm_dynamics.ros.node.__file__, 'msg': pkm_dynamics.msg.__file__,
            'prefix': get_package_prefix('pkm_dynamics'),
            'share': get_package_share_directory('pkm_dynamics'),
            'interfaces': get_resource('rosidl_interfaces', 'pkm_dynamics')[0].split()}))
    ''')
    (ws / 'probe.py').write_text(probe)
    out = subprocess.run(_sourced(ws, f'"{sys.executable}" "{ws}/probe.py"'), env=env,
                         cwd=ws, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    import json
    info = json.loads(out.stdout.strip().splitlines()[-1])
    prefix = str(inst / 'pkm_dynamics')
    assert info['prefix'] == prefix
    assert info['lib'].startswith(prefix) and info['msg'].startswith(prefix), info
    sources = {f'{sub}/{name}' for sub in ('msg', 'srv')
               for name in os.listdir(os.path.join(ROOT, 'msg_schemas', sub))}
    assert {'msg/PlatformState.msg', 'srv/EvaluateInverseDynamics.srv',
            'srv/RegenerateModel.srv'} <= sources          # every msg_schemas file is generated
    assert sources <= set(info['interfaces']), sources - set(info['interfaces'])
    share = info['share']
    for f in ('launch/pkm_dynamics.launch.py', 'config/pkm_dynamics.yaml',
              'config/robots/3RRR.yaml', 'package.xml', 'LICENSE'):
        assert os.path.isfile(os.path.join(share, f)), f
    # `ros2 launch pkm_dynamics pkm_dynamics.launch.py`: its Node action names an installed exe
    with open(os.path.join(share, 'launch', 'pkm_dynamics.launch.py')) as f:
        tree = ast.parse(f.read())
    calls = [{k.arg: k.value.value for k in c.keywords if isinstance(k.value, ast.Constant)}
             for c in ast.walk(tree) if isinstance(c, ast.Call)]
    nodes = [c for c in calls if {'package', 'executable'} <= set(c)]   # Node, LifecycleNode, ...
    assert nodes and all(os.access(os.path.join(info['prefix'], 'lib', n['package'], n['executable']),
                                   os.X_OK) for n in nodes), nodes
    for exe in ('pkm_dynamics_node', 'pkm-dynamics'):
        assert os.access(os.path.join(prefix, 'lib', 'pkm_dynamics', exe), os.X_OK), exe


def _start_installed_node(ws, env, domain):
    """`ros2 run pkm_dynamics pkm_dynamics_node`: the executable under the ament prefix."""
    env = dict(env, ROS_DOMAIN_ID=str(domain))
    gen = subprocess.run(_sourced(ws, f'pkm-dynamics generate {ROBOT} --model-dir "{ws}/models"'),
                         env=env, cwd=ws, capture_output=True, text=True, timeout=300)
    assert gen.returncode == 0, gen.stderr[-2000:]
    exe = ws / 'install' / 'pkm_dynamics' / 'lib' / 'pkm_dynamics' / 'pkm_dynamics_node'
    cmd = f'exec "{exe}" --ros-args -p robot:={ROBOT} -p model_dir:="{ws}/models"'
    return subprocess.Popen(_sourced(ws, cmd), env=env, cwd=ws, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def _evaluate_efforts(res):
    """Efforts of an ~/evaluate response (flat `effort` or `actuators` JointState layouts)."""
    actuators = getattr(res, 'actuators', None)
    return list(actuators.effort) if actuators is not None else list(res.effort)


def _evaluate_ok(res):
    if hasattr(res, 'success'):
        return res.success
    return res.status == type(res).OK


def test_installed_node_streams_and_evaluates(workspace, ros_context, ros_domain):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from pkm_dynamics import load_model
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, PlatformState
    from ros_helpers import state_msg, trajectory, wait_for
    import rclpy
    ws, env, _, _ = workspace
    proc = _start_installed_node(ws, env, ros_domain)
    node = rclpy.create_node('packaging_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    import threading
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    try:
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        got = []
        node.create_subscription(JointState, '/pkm_dynamics/joint_efforts', got.append, qos)
        pub = node.create_publisher(PlatformState, '/platform/state', qos)
        cli = node.create_client(EvaluateInverseDynamics, '/pkm_dynamics/evaluate')
        ready = cli.wait_for_service(timeout_sec=60.0)
        assert ready, _drain(proc)
        assert wait_for(lambda: pub.get_subscription_count() > 0, 30), _drain(proc)
        model = load_model(ROBOT, model_dir=str(ws / 'models'), generate=False)
        states = trajectory(model, 21)
        t0 = 1_700_000_000_000_000_000
        # the first state until the node answers (a lifecycle node may still be activating)
        assert wait_for(lambda: pub.publish(state_msg(states[0], t0)) or got, 30, 0.2), _drain(proc)
        for k, s in enumerate(states[1:], start=1):
            pub.publish(state_msg(s, t0 + k * 5_000_000))
        stamp = lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec  # noqa: E731
        assert wait_for(lambda: {stamp(m) for m in got} >= {t0 + k * 5_000_000 for k in range(21)}, 30), \
            (len(got), _drain(proc))
        data = model.create_data()
        want = [model.inverse_dynamics(*s, data=data).actuator_efforts for s in states]
        by_stamp = {stamp(m): list(m.effort) for m in got}
        np.testing.assert_allclose([by_stamp[t0 + k * 5_000_000] for k in range(21)], want,
                                   rtol=1e-9, atol=1e-9)
        assert list(got[0].name) == list(model.actuator_names)
        req = EvaluateInverseDynamics.Request()
        req.state = state_msg(states[7], 1_700_000_000_000_000_000)
        fut = cli.call_async(req)
        assert wait_for(fut.done, 30), _drain(proc)
        res = fut.result()
        assert _evaluate_ok(res), res
        np.testing.assert_allclose(_evaluate_efforts(res), want[7], rtol=1e-9, atol=1e-9)
    finally:
        ex.shutdown()
        spin.join(timeout=10)
        node.destroy_node()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, _drain(proc)


def _drain(proc):
    if proc.poll() is None:
        return 'node still running'
    return proc.stdout.read()[-3000:]


def test_constraints_pin_every_requirement():
    """constraints.txt pins (==) every package requirements*.txt name, within their ranges, and
    rclpy is bounded to Jazzy's series."""
    from packaging.requirements import Requirement
    from packaging.version import Version
    sys.path.insert(0, os.path.join(ROOT, 'tools'))
    try:
        from make_constraints import _canonical, _requirements_of
    finally:
        sys.path.pop(0)
    pins = {}
    with open(os.path.join(ROOT, 'constraints.txt')) as f:
        for line in f:
            line = line.split('#', 1)[0].strip()
            if line:
                req = Requirement(line)
                (spec,) = req.specifier
                assert spec.operator == '==', line
                pins[_canonical(req.name)] = Version(spec.version)
    reqs = [r for f in ('requirements.txt', 'requirements-ros.txt')
            for r in _requirements_of(os.path.join(ROOT, f))]
    for r in reqs:
        name = _canonical(r.name)
        assert name in pins, f'{r.name} is not pinned in constraints.txt (make constraints)'
        assert r.specifier.contains(pins[name], prereleases=True), (str(r), pins[name])
    (rclpy,) = [r for r in reqs if _canonical(r.name) == 'ros-jazzy-rclpy']
    assert not rclpy.specifier.contains('7.2.0') and not rclpy.specifier.contains('7.0.0')
    with open(os.path.join(ROOT, 'Makefile')) as f:
        make = f.read()
    assert make.count('$(CONSTRAINTS) -r requirements') == 2 and 'CONSTRAINTS := -c constraints.txt' in make

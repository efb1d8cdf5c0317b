"""Packaging: one ament_cmake package that a plain `colcon build` in any workspace builds.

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
    'ament_cmake': 'ament_cmake', 'ament_cmake_python': 'ament_cmake', 'ament_cmake_pytest': 'ament_cmake',
    'ament_cmake_flake8': 'ament_lint', 'ament_cmake_pep257': 'ament_lint',
    'rosidl_default_generators': 'rosidl_defaults', 'rosidl_default_runtime': 'rosidl_defaults',
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces', 'lifecycle_msgs': 'rcl_interfaces',
    'ament_index_python': 'ament_index', 'std_msgs': 'common_interfaces',
    'geometry_msgs': 'common_interfaces', 'sensor_msgs': 'common_interfaces',
    'trajectory_msgs': 'common_interfaces', 'diagnostic_msgs': 'common_interfaces',
    'launch': 'launch', 'launch_ros': 'launch_ros', 'pinocchio': 'pinocchio',
    'rosgraph_msgs': 'rcl_interfaces', 'std_srvs': 'common_interfaces',
    'builtin_interfaces': 'rcl_interfaces',
    # rosdep/python.yaml, each a system package (debian: python3-...), none a pip one
    'python3-numpy': 'python.yaml', 'python3-sympy': 'python.yaml', 'python3-yaml': 'python.yaml',
    'python3-matplotlib': 'python.yaml', 'python3-pil': 'python.yaml',
    'python3-pytest': 'python.yaml', 'python3-scipy': 'python.yaml',
    'python3-hypothesis': 'python.yaml', 'python3-pandas': 'python.yaml', 'python3-tqdm': 'python.yaml',
    # rosdep/base.yaml: no plain gcc key; g++-static -> g++ (Debian/Ubuntu), gcc (Arch), gcc-c++
    'g++-static': 'base.yaml',
}
# rosdep keys that install by pip (rosdistro rosdep/python.yaml `pip:` entries): bloom's debian
# generator refuses them, so package.xml must not name them
PIP_ROSDEP_KEYS = {'mcap-ros2-support', 'python3-rosbags-pip', 'python3-mujoco-pip', 'python3-yourdfpy-pip'}
REQUIRED_RUN = ('rclpy', 'rcl_interfaces', 'lifecycle_msgs', 'ament_index_python', 'std_msgs',
                'geometry_msgs', 'sensor_msgs', 'trajectory_msgs', 'diagnostic_msgs',
                'python3-numpy', 'python3-sympy', 'python3-yaml', 'python3-pandas', 'python3-tqdm',
                'g++-static', 'rosidl_default_runtime')
# what the library imports -> its rosdep key (the optional ones: pkm_dynamics.core.optional)
IMPORT_KEYS = {'numpy': 'python3-numpy', 'sympy': 'python3-sympy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib', 'PIL': 'python3-pil', 'pandas': 'python3-pandas',
               'tqdm': 'python3-tqdm', 'rclpy': 'rclpy', 'launch': 'launch', 'launch_ros': 'launch_ros',
               'ament_index_python': 'ament_index_python', 'std_msgs': 'std_msgs',
               'geometry_msgs': 'geometry_msgs', 'sensor_msgs': 'sensor_msgs',
               'trajectory_msgs': 'trajectory_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
               'lifecycle_msgs': 'lifecycle_msgs', 'rcl_interfaces': 'rcl_interfaces',
               'rosgraph_msgs': 'rosgraph_msgs', 'std_srvs': 'std_srvs',
               'builtin_interfaces': 'builtin_interfaces', 'scipy': 'python3-scipy'}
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
    assert list(EvaluateInverseDynamics.Response.get_fields_and_field_types()) == [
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
    assert not PIP_ROSDEP_KEYS & {k for _, k in deps}, 'a pip rosdep key (bloom refuses it)'
    run = {k for t, k in deps if t in ('depend', 'exec_depend')}
    assert set(REQUIRED_RUN) <= run, set(REQUIRED_RUN) - run
    assert ('test_depend', 'pinocchio') in deps
    build = {k for t, k in deps if t in ('depend', 'build_depend', 'buildtool_depend')}
    assert {'ament_cmake', 'rosidl_default_generators', 'std_msgs', 'geometry_msgs'} <= build
    assert len(deps) == len(set(k for _, k in deps)), 'a key listed twice'


def _library_imports():
    """{top-level module: guarded} of every import in pkm_dynamics/ (module level or in a
    function); guarded: every import of it sits in a try whose handler catches ImportError (or a
    base class of it), i.e. the code has a fallback without it."""
    catches = {'ImportError', 'ModuleNotFoundError', 'Exception', 'BaseException'}
    found = {}

    def visit(node, guarded):
        if isinstance(node, ast.Try):
            names = set()
            for h in node.handlers:
                types = h.type.elts if isinstance(h.type, ast.Tuple) else [h.type]
                names |= {getattr(t, 'id', None) for t in types} if h.type is not None else {'BaseException'}
            for child in node.body:
                visit(child, guarded or bool(names & catches))
            for child in node.handlers + node.orelse + node.finalbody:
                visit(child, guarded)
            return
        mods = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            mods = [node.module]
        for m in mods:
            top = m.split('.')[0]
            found[top] = found.get(top, True) and guarded
        for child in ast.iter_child_nodes(node):
            visit(child, guarded)

    for dirpath, _, files in os.walk(os.path.join(ROOT, 'pkm_dynamics')):
        for name in files:
            if name.endswith('.py'):
                with open(os.path.join(dirpath, name)) as f:
                    visit(ast.parse(f.read()), False)
    return found


def test_package_xml_declares_what_the_library_imports():
    """Every third-party package the installed library imports is an exec depend, or an optional
    feature (pkm_dynamics.core.optional: a one-line error without it), or imported only where the
    code falls back without it (zstd/lz4 compression, the rosbags type hash)."""
    from pkm_dynamics.core.optional import OPTIONAL
    own = {'pkm_dynamics'} | {d for d in os.listdir(os.path.join(ROOT, 'test'))
                              if os.path.isdir(os.path.join(ROOT, 'test', d))}    # the tests' packages
    imports = _library_imports()
    third_party = {m: g for m, g in imports.items() if m not in sys.stdlib_module_names and m not in own}
    run = {e.text.strip() for e in _package_xml() if e.tag in ('depend', 'exec_depend')}
    undeclared = sorted(m for m, guarded in third_party.items()
                        if not guarded and m not in OPTIONAL and IMPORT_KEYS.get(m) not in run)
    assert not undeclared, f'imported but neither an exec depend nor optional: {undeclared}'
    assert {'numpy', 'sympy', 'yaml', 'rclpy', 'mcap_ros2', 'distributed'} <= set(third_party)
    assert not third_party['numpy'] and third_party['zstandard']       # the guard detection works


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
    assert 'data/*.yaml' in captured['package_data']['pkm_dynamics.generator']   # Job 2018 Table 5.7


def test_default_config_yaml_matches_node_parameters():
    import yaml
    with open(os.path.join(ROOT, 'config', 'pkm_dynamics.yaml')) as f:
        cfg = yaml.safe_load(f)
    params = cfg['/**']['ros__parameters']       # keyed /**
    from pkm_dynamics.ros.params import PARAMETERS
    assert set(params) <= set(PARAMETERS), set(params) - set(PARAMETERS)


def test_venv_console_scripts_run_with_the_ros_env_sourced(monkeypatch):
    """The dev setup (README): `. tools/ros_env.sh`, then the venv's console scripts. Such a script
    finds its function through the distribution metadata (importlib.metadata: the first
    `pkm-dynamics` distribution on sys.path), which must be one that has the entry points: the
    interface build in $PKM_ROS_WS comes first on sys.path and must not bring a second one."""
    scripts = [line.split('=')[0].strip() for line in
               _setup_kwargs(monkeypatch)['entry_points']['console_scripts']]
    bindir = os.path.dirname(sys.executable)
    missing = [n for n in scripts if not os.path.isfile(os.path.join(bindir, n))]
    if missing:
        pytest.skip(f'not a dev venv with the editable install (make venv): no {missing}')
    env = dict(os.environ)
    env.setdefault('PKM_ROS_WS', os.path.join(ROOT, '.ros_ws'))
    setup = f'. "{ROOT}/tools/ros_env.sh" && '
    probe = ("from importlib.metadata import distribution; "
             "eps = [e for e in distribution('pkm-dynamics').entry_points if e.group == 'console_scripts']; "
             "[e.load() for e in eps]; print(sorted(e.name for e in eps))")
    out = subprocess.run(['sh', '-c', setup + f'"{bindir}/python" -c "{probe}"'], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == str(sorted(scripts))
    out = subprocess.run(['sh', '-c', setup + 'pkm-dynamics info 3RRR'], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0 and 'Traceback' not in out.stderr, out.stderr[-2000:]
    assert out.stdout.startswith('robot        3RRR'), out.stdout[:500]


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


def _build_workspace(tmp_path_factory, name, *build_args):
    """src/ with this repository and a neighbour package, `colcon build <build_args>`."""
    if shutil.which('colcon') is None or shutil.which('cmake') is None:
        pytest.skip('colcon/cmake not installed (make venv)')
    ws = tmp_path_factory.mktemp(name)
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
    out = subprocess.run(['colcon', 'build', *build_args], cwd=ws, env=env, capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return ws, env, listed.stdout.split(), time.monotonic() - t0


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    return _build_workspace(tmp_path_factory, 'ws')


@pytest.fixture(scope='module')
def symlink_workspace(tmp_path_factory):
    """`colcon build --symlink-install`: the installed files are symlinks into src/ and build/."""
    return _build_workspace(tmp_path_factory, 'ws_symlink', '--symlink-install')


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
        from importlib import resources
        from ament_index_python.packages import get_package_prefix, get_package_share_directory
        from ament_index_python.resources import get_resource
        from pkm_dynamics.artifact import c_kernel
        c_root = resources.files('pkm_dynamics')
        print(json.dumps({
            'lib': pkm_dynamics.ros.node.__file__, 'msg': pkm_dynamics.msg.__file__,
            'c_root': str(c_root), 'kernel': len(c_kernel.KERNEL),
            'c_files': sorted(f'{d}/{p.name}' for d in ('artifact/c', 'export/c') for p in (c_root / d).iterdir()),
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
    # the C evaluator and the export's templates (package data) are installed next to the modules
    c_files = {f'{d}/{name}' for d in ('artifact/c', 'export/c')
               for name in os.listdir(os.path.join(ROOT, 'pkm_dynamics', *d.split('/')))}
    assert info['c_root'].startswith(prefix) and c_files <= set(info['c_files']), info['c_files']
    assert 'artifact/c/pkm_kernel.c' in c_files and info['kernel'] > 1000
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


def ros2_run_executables(prefix, package):
    """{name: path} of what `ros2 run <package> <name>` can start under an install prefix.

    The ros2 CLI has no wheel here; this is its lookup as read in ros2/ros2cli (ros2run/api
    get_executable_path -> ros2pkg/api get_executable_paths): os.walk over <prefix>/lib/<package>,
    folders starting with '.' skipped, files for which os.access(path, os.X_OK) holds (a symlink
    counts by its target's mode), matched by their basename."""
    found = {}
    for dirpath, dirnames, filenames in os.walk(os.path.join(prefix, 'lib', package)):
        dirnames[:] = sorted(d for d in dirnames if d[0] != '.')
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.access(path, os.X_OK):
                found.setdefault(filename, []).append(path)
    return found


def _documented_ros2_run_names():
    """Every X of a `ros2 run pkm_dynamics X` in README.md and docs/."""
    import glob
    import re
    names = set()
    for path in [os.path.join(ROOT, 'README.md')] + sorted(
            glob.glob(os.path.join(ROOT, 'docs', '**', '*.md'), recursive=True)):
        with open(path) as f:
            names |= set(re.findall(r'ros2 run pkm_dynamics ([A-Za-z0-9_.-]+)', f.read()))
    return names


def _cmake_executables():
    """The executables CMakeLists.txt installs into lib/pkm_dynamics ("name:module" entries)."""
    import re
    with open(os.path.join(ROOT, 'CMakeLists.txt')) as f:
        return dict(re.findall(r'"([A-Za-z0-9_-]+):(pkm_dynamics[A-Za-z0-9_.]*)"', f.read()))


def test_cmake_installs_every_console_script_and_documented_executable(monkeypatch):
    scripts = dict(tuple(x.strip() for x in line.split('=')) for line in
                   _setup_kwargs(monkeypatch)['entry_points']['console_scripts'])
    assert {name: target.split(':')[0] for name, target in scripts.items()} == _cmake_executables()
    documented = _documented_ros2_run_names()
    assert {'pkm_dynamics_node', 'pkm_dynamics_sim'} <= documented
    assert documented <= set(scripts), documented - set(scripts)


@pytest.mark.parametrize('build', ['workspace', 'symlink_workspace'])
def test_documented_ros2_run_names_are_installed_executables(request, build):
    """Every `ros2 run pkm_dynamics X` of the docs finds exactly one executable X, also after
    `colcon build --symlink-install`, whose scripts are links to the build tree; the CLI on PATH
    (bin/pkm-dynamics) runs."""
    ws, env, _, _ = request.getfixturevalue(build)
    prefix = str(ws / 'install' / 'pkm_dynamics')
    found = ros2_run_executables(prefix, 'pkm_dynamics')
    assert set(found) == set(_cmake_executables()), found
    for name in _documented_ros2_run_names():
        assert len(found.get(name, ())) == 1, f'ros2 run pkm_dynamics {name}: No executable found'
    for name, module in _cmake_executables().items():
        (path,) = found[name]
        with open(path) as f:
            shebang = f.readline()[2:].strip()
        assert os.access(shebang, os.X_OK), (name, shebang)
        out = subprocess.run(_sourced(ws, f'"{shebang}" -c "import {module}"'), env=env, cwd=ws,
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, (name, out.stderr[-2000:])
    out = subprocess.run(_sourced(ws, 'pkm-dynamics --help'), env=env, cwd=ws,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and 'usage' in out.stdout, out.stderr[-2000:]
    assert shutil.which('pkm-dynamics', path=str(ws / 'install' / 'pkm_dynamics' / 'bin'))


def _ctest(ws, env, *args):
    return subprocess.run(['ctest', *args], cwd=ws / 'build' / 'pkm_dynamics', env=env,
                          capture_output=True, text=True, timeout=1200)


def test_build_registers_tests_with_ctest(workspace):
    """`colcon test` runs what ctest lists: the fast pytest subset, and the ament linters where
    their wheels are installed (requirements-ros.txt)."""
    ws, env, _, _ = workspace
    out = _ctest(ws, env, '-N')
    assert out.returncode == 0, out.stdout + out.stderr
    import re
    names = re.findall(r'Test +#\d+: (\S+)', out.stdout)
    assert {'test_expressions', 'test_definition', 'test_structure'} <= set(names), out.stdout
    if shutil.which('ament_flake8') and shutil.which('ament_pep257'):
        assert {'flake8', 'pep257'} <= set(names), out.stdout
    assert f'Total Tests: {len(names)}' in out.stdout


@pytest.mark.slow
def test_colcon_test_passes_the_fast_subset(workspace):
    """`colcon test` as a buildfarm runs it: the fast pytest subset and the ament linters."""
    ws, env, _, _ = workspace
    out = subprocess.run(['colcon', 'test'],
                         cwd=ws, env=env, capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    res = subprocess.run(['colcon', 'test-result', '--verbose', '--test-result-base', 'build/pkm_dynamics'],
                         cwd=ws, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout[-3000:]
    import re
    (summary,) = re.findall(r'Summary: (\d+) tests, (\d+) errors, (\d+) failures', res.stdout)
    tests, errors, failures = map(int, summary)
    assert tests > 100 and errors == failures == 0, res.stdout[-3000:]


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

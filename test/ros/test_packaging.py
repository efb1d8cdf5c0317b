"""Packaging: the interfaces are importable, colcon finds both packages, launch/config install."""
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))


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


def test_package_xml_deps():
    root = ET.parse(os.path.join(ROOT, 'package.xml')).getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == 'pkm_dynamics'
    assert root.find('export').findtext('build_type') == 'ament_python'
    deps = {e.text for e in root if e.tag in ('depend', 'exec_depend')}
    for d in ('rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'trajectory_msgs',
              'diagnostic_msgs', 'pkm_dynamics_interfaces', 'python3-numpy', 'python3-sympy',
              'python3-yaml'):
        assert d in deps, d


@pytest.mark.skipif(shutil.which('colcon') is None, reason='colcon not installed')
def test_colcon_finds_both_packages(tmp_path):
    src = tmp_path / 'src'
    src.mkdir()
    os.symlink(ROOT, src / 'pkm_dynamics')
    env = dict(os.environ)
    out = subprocess.run(
        ['colcon', '--log-base', str(tmp_path / 'log'), 'list', '--names-only',
         '--base-paths', 'src/pkm_dynamics', 'src/pkm_dynamics/msg_schemas'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert sorted(out.stdout.split()) == ['pkm_dynamics', 'pkm_dynamics_interfaces']
    # without naming the nested base path, colcon finds only the outer package
    out = subprocess.run(
        ['colcon', '--log-base', str(tmp_path / 'log'), 'list', '--names-only',
         '--base-paths', 'src'], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ['pkm_dynamics']


def test_setup_installs_launch_and_config(monkeypatch):
    import runpy
    import setuptools
    captured = {}
    monkeypatch.setattr(setuptools, 'setup', lambda **kw: captured.update(kw))
    monkeypatch.chdir(ROOT)
    runpy.run_path(os.path.join(ROOT, 'setup.py'), run_name='__main__')
    files = dict(captured['data_files'])
    assert files['share/ament_index/resource_index/packages'] == ['resource/pkm_dynamics']
    assert 'launch/pkm_dynamics.launch.py' in files['share/pkm_dynamics/launch']
    assert 'config/pkm_dynamics.yaml' in files['share/pkm_dynamics/config']
    assert 'config/robots/3RRR.yaml' in files['share/pkm_dynamics/config/robots']
    assert 'pkm_dynamics.ros' in captured['packages']
    assert not any(p.startswith('test') for p in captured['packages'])
    scripts = captured['entry_points']['console_scripts']
    assert 'pkm_dynamics_node = pkm_dynamics.ros.node:main' in scripts
    assert 'pkm-dynamics = pkm_dynamics.cli:main' in scripts


def test_launch_file_describes_node():
    pytest.importorskip('launch')
    pytest.importorskip('launch_ros')
    import runpy
    mod = runpy.run_path(os.path.join(ROOT, 'launch', 'pkm_dynamics.launch.py'))
    ld = mod['generate_launch_description']()
    assert ld.entities


def test_default_config_yaml_matches_node_parameters():
    import yaml
    with open(os.path.join(ROOT, 'config', 'pkm_dynamics.yaml')) as f:
        cfg = yaml.safe_load(f)
    params = cfg['/**']['ros__parameters']       # keyed /** (issue 9; line changed by the node helper)
    from pkm_dynamics.ros.params import PARAMETERS
    assert set(params) <= set(PARAMETERS), set(params) - set(PARAMETERS)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which('colcon') is None, reason='colcon not installed')
def test_colcon_workspace_build_and_run(tmp_path):
    """A ROS user's workspace: both packages build with colcon, the node runs from install/."""
    import signal
    import time
    src = tmp_path / 'src'
    src.mkdir()
    os.symlink(ROOT, src / 'pkm_dynamics')
    out = subprocess.run(
        ['colcon', 'build', '--base-paths', 'src/pkm_dynamics', 'src/pkm_dynamics/msg_schemas'],
        cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    inst = tmp_path / 'install'
    exe = inst / 'pkm_dynamics' / 'lib' / 'pkm_dynamics' / 'pkm_dynamics_node'
    share = inst / 'pkm_dynamics' / 'share' / 'pkm_dynamics'
    assert exe.is_file()
    assert (share / 'launch' / 'pkm_dynamics.launch.py').is_file()
    assert (share / 'config' / 'pkm_dynamics.yaml').is_file()
    assert (share / 'config' / 'robots' / '3RRR.yaml').is_file()
    assert (inst / 'pkm_dynamics' / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'pkm_dynamics').is_file()
    # run the installed node from outside the source tree
    script = (f'COLCON_CURRENT_PREFIX={inst}; export COLCON_CURRENT_PREFIX; . {inst}/setup.sh; '
              f'exec {sys.executable} {exe} --ros-args -p robot:=3RRR')
    env = dict(os.environ)
    env['PYTHONPATH'] = ''
    proc = subprocess.Popen(['sh', '-c', script], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        time.sleep(8)
        proc.send_signal(signal.SIGINT)
        text = proc.communicate(timeout=20)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, text
    assert 'model 3RRR' in text and str(share / 'config' / 'robots') in text, text

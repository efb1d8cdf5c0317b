"""Launch pkm_dynamics_node with config/pkm_dynamics.yaml.

    ros2 launch pkm_dynamics pkm_dynamics.launch.py [robot:=6UPS] [namespace:=arm1]
        [use_sim_time:=true] [log_level:=debug] [autostart:=false] [params_file:=...]
        [launch_prefix:='taskset -c 1']
``robot`` is passed only when given (else the YAML's value holds); the YAML is keyed ``/**`` so it
also applies under a namespace. With autostart:=false the node waits in the lifecycle state
unconfigured for a lifecycle manager (or ``ros2 lifecycle set``). ``launch_prefix`` goes in front
of the executable (launch_ros ``prefix``), e.g. ``taskset -c 1`` to keep the node on a CPU of its
own (README "Threads and performance").
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode


def _share():
    try:
        return get_package_share_directory('pkm_dynamics')
    except Exception:  # running from the source tree
        return os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')


def _node(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    overrides = {'use_sim_time': arg('use_sim_time').lower() in ('true', '1'),
                 'autostart': arg('autostart').lower() in ('true', '1')}
    if arg('robot'):
        overrides['robot'] = arg('robot')
    prefix = {'prefix': arg('launch_prefix')} if arg('launch_prefix') else {}
    return [LifecycleNode(
        package='pkm_dynamics', executable='pkm_dynamics_node', name='pkm_dynamics',
        namespace=arg('namespace'), output='screen',
        parameters=[arg('params_file'), overrides],
        arguments=['--ros-args', '--log-level', arg('log_level')], **prefix)]


def generate_launch_description():
    default_params = os.path.join(_share(), 'config', 'pkm_dynamics.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='parameter file of the node'),
        DeclareLaunchArgument('robot', default_value='',
                              description='robot name or definition path ("" = the YAML value)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node and its relative topics'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='use /clock (simulation or bag playback)'),
        DeclareLaunchArgument('log_level', default_value='info',
                              description='debug, info, warn, error or fatal'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='configure and activate at startup'),
        DeclareLaunchArgument('launch_prefix', default_value='',
                              description="command in front of the node, e.g. 'taskset -c 1'"),
        OpaqueFunction(function=_node),
    ])

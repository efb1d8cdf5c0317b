"""Launch pkm_dynamics_node with config/pkm_dynamics.yaml (override: params_file:=..., robot:=...)."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    try:
        share = get_package_share_directory('pkm_dynamics')
    except Exception:  # running from the source tree
        share = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
    default_params = os.path.join(share, 'config', 'pkm_dynamics.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='parameter file of the node'),
        DeclareLaunchArgument('robot', default_value='3RRR',
                              description='robot name in config/robots or definition path'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node and its relative topics'),
        Node(
            package='pkm_dynamics',
            executable='pkm_dynamics_node',
            name='pkm_dynamics',
            namespace=LaunchConfiguration('namespace'),
            output='screen',
            parameters=[LaunchConfiguration('params_file'),
                        {'robot': LaunchConfiguration('robot')}],
        ),
    ])

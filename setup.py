"""ament_python packaging of pkm_dynamics (also used for `pip install -e .` in the dev venv)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'pkm_dynamics'
share = 'share/' + package_name

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'tools']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        (share, ['package.xml']),
        (share + '/launch', sorted(glob('launch/*.launch.py'))),
        (share + '/config', sorted(glob('config/*.yaml'))),
        (share + '/config/robots', sorted(glob('config/robots/*.yaml'))),
        *[(share + '/' + d, sorted(glob(d + '/*'))) for d in sorted(glob('config/ros2_control/*'))],
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='pkm_dynamics developers',
    maintainer_email='dev@example.com',
    description='Symbolic inverse dynamics of parallel kinematic machines, with a ROS 2 node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'pkm-dynamics = pkm_dynamics.cli.main:main',
            'pkm_dynamics_node = pkm_dynamics.ros.node:main',
            'pkm_dynamics_sim = pkm_dynamics.ros.sim_node:main',
        ],
    },
)

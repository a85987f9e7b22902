"""ament_python package definition for dronetune_ros."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'dronetune_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*')),
    ],
    python_requires='>=3.10',
    # pymoo (>= 0.6.2: seeded Generators throughout) and cmaes are registry algorithms' run-time needs.
    install_requires=['numpy', 'scipy', 'pyyaml', 'numba', 'moocore', 'matplotlib', 'rosbags', 'control', 'pymoo>=0.6.2',
                      'cmaes'],
    extras_require={
        # The PyPI ROS 2 Jazzy wheels, for machines without a ROS install; a colcon build in a
        # real ROS workspace never pulls them.
        'ros': ['ros-jazzy-rclpy[fastrtps]', 'ros-jazzy-common-interfaces'],
        'dev': ['pytest', 'pytest-xdist', 'colcon-common-extensions'],
    },
    zip_safe=True,
    maintainer='dronetune_ros developers',
    maintainer_email='dev@dronetune.invalid',
    description='Multi-objective evolutionary tuning of a quadrotor PD/PID controller over ROS 2.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'dronetune = dronetune_ros.cli:main',
            'simulator = dronetune_ros.nodes.simulator:main',
            'controller = dronetune_ros.nodes.controller:main',
            'optimiser = dronetune_ros.nodes.optimiser:main',
        ],
    },
)

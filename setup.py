"""Install adaptive_friction_ros (ament_python): modules, executables, ament index, configs."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'adaptive_friction_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'), sorted(glob('config/*.yaml'))),
        (os.path.join('share', package_name, 'config', 'scenarios'),
         sorted(glob('config/scenarios/*.yaml'))),
        (os.path.join('share', package_name, 'config', 'models'),
         sorted(glob('config/models/*.xml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='adaptive_friction_ros maintainers',
    maintainer_email='maintainer@example.com',
    description='Adaptive Coulomb-friction compensation (Lyapunov-based estimator) for ROS 2.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'plant = sim_plant.plant_node:main',
            'reference = adaptive_friction_ros.nodes.reference:main',
            'estimator = adaptive_friction_ros.nodes.estimator:main',
            'controller = adaptive_friction_ros.nodes.controller:main',
            'recorder = adaptive_friction_ros.nodes.recorder:main',
            'launcher = adaptive_friction_ros.launch.cli:main',
            'container = adaptive_friction_ros.launch.container:main',
            'simulate = adaptive_friction_ros.cli.simulate:main',
            'analyze = adaptive_friction_ros.cli.analyze:main',
            'reproduce = adaptive_friction_ros.cli.reproduce:main',
            'sweep = adaptive_friction_ros.cli.sweep:main',
        ],
    },
)

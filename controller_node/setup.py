"""controller_node: ament_python package, installable by pip and by colcon.

setup.cfg routes scripts to lib/controller_node for colcon (so `ros2 run` finds them);
pip puts the console scripts into the venv's bin/.
"""
from setuptools import find_packages, setup

PACKAGE_NAME = 'controller_node'

setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='cable_transport developers',
    maintainer_email='dev@cable-transport.invalid',
    description='rclpy adapters: task-space controller, tension distributor, anchor-reference node and per-UAV controller.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'task_space_controller = controller_node.task_space_node:main',
            'tension_distributor = controller_node.tension_node:main',
            'anchor_reference = controller_node.anchor_reference_node:main',
            'uav_controller = controller_node.uav_controller_node:main',
            'controller_container = controller_node.container:main',
            'ground_controller = controller_node.ground_controller_node:main',
        ],
    },
)

"""teleop_node: ament_python package, installable by pip and by colcon.

setup.cfg routes scripts to lib/teleop_node for colcon (so `ros2 run` finds them);
pip puts the console scripts into the venv's bin/.
"""
from setuptools import find_packages, setup

PACKAGE_NAME = 'teleop_node'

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
    description='rclpy adapters: joystick filter producing payload references; keyboard and scripted sensor_msgs/Joy publishers.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'teleop_node = teleop_node.teleop_node:main',
            'teleop_keyboard = teleop_node.keyboard:main',
            'joy_player = teleop_node.joy_player:main',
            'joy_reader = teleop_node.joy_reader:main',
            'plan_follower = teleop_node.plan_follower:main',
        ],
    },
)

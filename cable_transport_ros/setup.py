"""cable_transport_ros: ament_python package of rclpy helpers shared by the node packages."""
from setuptools import find_packages, setup

PACKAGE_NAME = 'cable_transport_ros'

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
    description='rclpy helpers shared by the cable_transport nodes: a lean executor, CDR codecs, light messages.',
    license='Apache-2.0',
    python_requires='>=3.10',
)

"""cable_transport_tools: ament_python package, installable by pip and by colcon.

setup.cfg routes scripts to lib/cable_transport_tools for colcon (so `ros2 run` finds them);
pip puts the console scripts into the venv's bin/.
"""
from setuptools import find_packages, setup

PACKAGE_NAME = 'cable_transport_tools'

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
    description='Record every topic to MCAP, repair, inspect, replay and export recordings, live view in Foxglove, report/animate/compare runs, regress the controllers, run or fly the demo.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'ct_record = cable_transport_tools.recorder:main',
            'ct_repair = cable_transport_tools.repair:main',
            'ct_report = cable_transport_tools.report:main',
            'ct_demo = cable_transport_tools.demo:main',
            'ct_info = cable_transport_tools.info:main',
            'ct_play = cable_transport_tools.play:main',
            'ct_regress = cable_transport_tools.regress:main',
            'ct_plan = cable_transport_tools.plan:main',
            'ct_export = cable_transport_tools.export:main',
            'ct_foxglove = cable_transport_tools.foxglove_view:main',
        ],
    },
)

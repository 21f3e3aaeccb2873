# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
from setuptools import find_packages, setup

package_name = 'mmr_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mmr engineers',
    maintainer_email='eng@mmr.local',
    description='ROS plumbing of the mmr nodes: QoS, node main, message conversions.',
    license='Apache-2.0',
)

# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
from glob import glob

from setuptools import find_packages, setup

package_name = 'mmr_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the nodes' parameter specs (<node>_params.yaml) beside their modules
    package_data={package_name: ['*_params.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
        ('share/' + package_name + '/urdf', glob('urdf/*')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mmr engineers',
    maintainer_email='eng@mmr.local',
    description='PyBullet simulation of N mobile manipulators carrying one object; the sim node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': ['sim = mmr_sim.sim_node:main', 'twin = mmr_sim.twin:main'],
    },
)

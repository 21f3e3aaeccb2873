# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
from glob import glob

from setuptools import Extension, find_packages, setup

package_name = 'mmr_control'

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
    # The compiled VDC evaluation (mmr_control.vdc_fast): plain C against Python.h, no numpy
    # headers (it reads arrays through the buffer protocol). Built in place by colcon's
    # --symlink-install (setup.py develop), into build/ otherwise.
    ext_modules=[
        Extension(
            f'{package_name}._vdc_core',
            sources=[f'{package_name}/_vdc_core.c'],
            extra_compile_args=['-O2', '-std=c99', '-fno-fast-math'],
        )
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='mmr engineers',
    maintainer_email='eng@mmr.local',
    description='VDC control library (numpy/pinocchio) and the coordinator and controller nodes.',
    license='Apache-2.0',
    entry_points={
        # An executable appears here when its node works (no placeholders).
        'console_scripts': [
            'coordinator = mmr_control.coordinator_node:main',
            'controller = mmr_control.controller_node:main',
            'leader = mmr_control.formation_leader_node:main',
            'follower = mmr_control.formation_follower_node:main',
        ],
    },
)

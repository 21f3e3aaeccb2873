# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The Dockerfile (not buildable in CI: no Docker engine) stays in step with the requirements."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCKERFILE = (ROOT / 'docker' / 'Dockerfile').read_text()


def _reqs(name: str) -> dict[str, str]:
    out = {}
    for line in (ROOT / 'requirements' / name).read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            pkg, _, version = line.partition('==')
            assert version, f'{name}: {line!r} is not pinned with =='
            out[pkg.lower()] = version
    return out


def test_dockerfile_installs_the_one_python_list():
    assert re.search(r'^FROM ros:jazzy-ros-base\s*$', DOCKERFILE, re.M)
    assert 'COPY requirements/python.txt requirements/python.txt' in DOCKERFILE
    # Exactly one pip install in the image, and it takes that list (plus the numpy hold).
    flat = DOCKERFILE.replace('\\\n', ' ')  # join continuation lines
    installs = [c for c in re.split(r'&&|\n', flat) if re.search(r'\bpip3? install\b', c)]
    assert len(installs) == 1, installs
    assert installs[0].split()[-2:] == ['-r', 'requirements/python.txt'], installs[0]
    assert '-c /tmp/numpy-constraint.txt' in installs[0]


def test_lists_are_pinned_and_disjoint():
    python, wheels = _reqs('python.txt'), _reqs('ros-wheels.txt')
    assert not set(python) & set(wheels)
    # ROS itself and numpy come from the image in Docker, from ros-wheels.txt elsewhere.
    assert not any(p.startswith('ros-') or p == 'numpy' for p in python)
    assert 'ros-jazzy-rclpy' in wheels and 'numpy' in wheels


def test_dockerfile_installs_the_package_xml_dependencies_with_rosdep():
    """rosdep installs what package.xml lists (tests/test_package_deps.py checks that list
    against the imports), with our keys, before the pinned list fixes the versions."""
    flat = DOCKERFILE.replace('\\\n', ' ')
    assert 'COPY ros2_ws/rosdep.yaml ros2_ws/rosdep.yaml' in DOCKERFILE
    assert 'yaml file:///mmr/ros2_ws/rosdep.yaml' in DOCKERFILE
    m = re.search(r'rosdep install --from-paths ros2_ws/src --ignore-src -y', flat)
    assert m, flat
    assert flat.index('COPY ros2_ws/src ros2_ws/src') < m.start()
    assert m.start() < flat.index('-r requirements/python.txt') < flat.index('colcon build')


def test_dockerfile_builds_the_workspace_and_sources_it():
    assert 'COPY ros2_ws/src ros2_ws/src' in DOCKERFILE
    assert 'colcon build' in DOCKERFILE
    entry = (ROOT / 'docker' / 'entrypoint.sh').read_text()
    assert 'source /opt/ros/jazzy/setup.bash' in entry
    assert 'source /mmr/ros2_ws/install/setup.bash' in entry
    assert entry.rstrip().endswith('exec "$@"')

# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The colcon workspace builds from clean, and its install space works once sourced."""

import os
import pathlib
import subprocess

import pytest

# colcon builds and sourced shells in subprocesses.
pytestmark = pytest.mark.system

ROOT = pathlib.Path(__file__).resolve().parent.parent
SRC = ROOT / 'ros2_ws' / 'src'
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml'))
# Variables that would let the main workspace leak into the clean one.
_WS_VARS = (
    'PYTHONPATH',
    'AMENT_PREFIX_PATH',
    'CMAKE_PREFIX_PATH',
    'COLCON_PREFIX_PATH',
    'LD_LIBRARY_PATH',
    'PATH',
    'VIRTUAL_ENV',
    '_ROS_WHEELS_BOOTSTRAP_COMPLETE',
)


def _clean_env(ros_env: dict) -> dict:
    env = {k: v for k, v in ros_env.items() if k not in _WS_VARS}
    env['PATH'] = '/usr/local/bin:/usr/bin:/bin'
    return env


@pytest.fixture(scope='module')
def clean_build(tmp_path_factory):
    base = tmp_path_factory.mktemp('ws')
    script = (
        f'source {ROOT}/scripts/env.sh --no-workspace && '
        f'colcon --log-base {base}/log build --base-paths {SRC} '
        f'--build-base {base}/build --install-base {base}/install '
        f'--event-handlers console_direct- '
        f'--cmake-args -DPython3_EXECUTABLE="$(which python)" -DBUILD_TESTING=OFF'
    )
    env = {k: v for k, v in os.environ.items() if k not in _WS_VARS}
    env['PATH'] = '/usr/local/bin:/usr/bin:/bin'
    proc = subprocess.run(
        ['bash', '-c', script], env=env, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    return base / 'install', proc.stdout


def test_every_package_builds_from_clean(clean_build):
    install, out = clean_build
    for pkg in PACKAGES:
        assert (install / pkg / 'share' / pkg / 'package.xml').is_file(), pkg
    assert f'{len(PACKAGES)} packages finished' in out


def test_messages_import_from_sourced_install_space(clean_build, ros_env):
    install, _ = clean_build
    probe = (
        'import mmr_msgs.msg as m, ament_index_python as a; '
        'print(m.__file__); print(a.get_package_prefix("mmr_msgs")); '
        'c = m.JointEffortCommand(step=3, name=["j"], effort=[1.5]); print(c.step, c.effort[0])'
    )
    script = (
        f'source {ROOT}/scripts/env.sh --no-workspace && source {install}/setup.bash && '
        f"python -c '{probe}'"
    )
    proc = subprocess.run(
        ['bash', '-c', script], env=_clean_env(ros_env), capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    module_file, prefix, values = proc.stdout.strip().splitlines()[-3:]
    # The module and the package prefix come from the clean install space, not the main one.
    assert module_file.startswith(str(install)), module_file
    assert prefix == str(install / 'mmr_msgs')
    assert values == '3 1.5'

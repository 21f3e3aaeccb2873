# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""scripts/setup.sh: missing prerequisites stop it with one clear sentence; a rerun does nothing."""

import os
import pathlib
import shutil
import subprocess

import pytest

# Runs scripts/setup.sh in subprocesses.
pytestmark = pytest.mark.system

ROOT = pathlib.Path(__file__).resolve().parent.parent
SETUP = ROOT / 'scripts' / 'setup.sh'
PYTHON311 = shutil.which('python3.11') or shutil.which('python3')


def _path_without(tmp_path: pathlib.Path, *missing: str) -> str:
    """A PATH holding every command of the current PATH except ``missing``."""
    bindir = tmp_path / 'bin'
    bindir.mkdir()
    for d in os.environ['PATH'].split(os.pathsep):
        if not os.path.isdir(d) or '.venv' in d:
            continue
        for name in os.listdir(d):
            target = bindir / name
            if name in missing or target.exists():
                continue
            src = os.path.join(d, name)
            if os.path.isfile(src) and os.access(src, os.X_OK):
                target.symlink_to(src)
    return str(bindir)


def _run(env_extra: dict, path: str, tmp_path: pathlib.Path) -> subprocess.CompletedProcess:
    env = {
        'HOME': os.environ.get('HOME', '/root'),
        'PATH': path,
        'MMR_VENV': str(tmp_path / 'never-created-venv'),
        **env_extra,
    }
    return subprocess.run(['bash', str(SETUP)], env=env, capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize(
    ('missing', 'expected'),
    [
        (('cmake',), 'cmake not found: install cmake'),
        (('cc', 'gcc', 'x86_64-linux-gnu-gcc-12', 'gcc-12'), 'no C compiler found: install gcc'),
    ],
)
def test_missing_tool_is_one_clear_sentence(tmp_path, missing, expected):
    proc = _run({'PYTHON': PYTHON311}, _path_without(tmp_path, *missing), tmp_path)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], proc.stderr
    assert not (tmp_path / 'never-created-venv').exists()


def test_wrong_python_is_refused(tmp_path):
    fake = tmp_path / 'python3.9'
    fake.write_text('#!/bin/sh\necho 3.9\n')
    fake.chmod(0o755)
    proc = _run({'PYTHON': str(fake)}, os.environ['PATH'], tmp_path)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and 'is Python 3.9' in lines[0] and '3.11 or 3.12' in lines[0]


def test_rerun_installs_and_builds_nothing():
    # make test has just run setup; nothing has changed since, so a rerun is a no-op.
    proc = subprocess.run(
        ['bash', str(SETUP)],
        capture_output=True,
        text=True,
        timeout=300,
        env={k: v for k, v in os.environ.items() if k != 'MMR_VENV'},
    )
    assert proc.returncode == 0, proc.stderr
    assert 'requirements unchanged, nothing to install' in proc.stdout
    assert 'workspace up to date, nothing to build' in proc.stdout


def test_env_sets_ros_distro_as_a_ros_install_does():
    """scripts/env.sh sets ROS_DISTRO=jazzy (ros2 bag writes it into a bag's metadata; before,
    `ros2 bag` wrote `ROS Distro: unknown`) and keeps a value the user set."""
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DISTRO'}
    cmd = f'source {ROOT / "scripts" / "env.sh"} --no-workspace && echo "$ROS_DISTRO"'
    out = subprocess.run(['bash', '-c', cmd], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == 'jazzy'
    env['ROS_DISTRO'] = 'rolling'
    out = subprocess.run(['bash', '-c', cmd], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == 'rolling'

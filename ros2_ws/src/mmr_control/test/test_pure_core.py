# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The control library is pure: its core modules import no rclpy, and they form no import cycle."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / 'mmr_control'
#: The ROS nodes of the package (thin layers): the only modules allowed to import rclpy.
NODES = {p.stem for p in PKG.glob('*_node.py')}
CORE = sorted(
    '.'.join(p.relative_to(PKG.parent).with_suffix('').parts).removesuffix('.__init__')
    for p in PKG.rglob('*.py')
    if p.stem not in NODES
)


@pytest.mark.system
@pytest.mark.parametrize('module', ['mmr_control.vdc', 'mmr_control.laws', *CORE])
def test_core_module_imports_no_rclpy(module):
    code = (
        f'import sys, {module}\n'
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces'))\n"
        'print(bad)\n'
        'sys.exit(1 if bad else 0)\n'
    )
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f'{module} pulls in ROS: {r.stdout.strip()} {r.stderr[-2000:]}'


def _imports(path: Path) -> set[str]:
    """mmr_control modules ``path`` imports, at module level or inside a function."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith('mmr_control'):
                out.add(node.module)
                out |= {f'{node.module}.{a.name}' for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith('mmr_control')}
    return out


_FILES = {
    '.'.join(p.relative_to(PKG.parent).with_suffix('').parts).removesuffix('.__init__'): p
    for p in PKG.rglob('*.py')
}
_MODULES = set(_FILES)


def test_no_import_cycles():
    graph = {m: {d for d in _imports(p) if d in _MODULES and d != m} for m, p in _FILES.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                cycle = stack[stack.index(d) :] + [d]
                pytest.fail('import cycle: ' + ' -> '.join(cycle))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)

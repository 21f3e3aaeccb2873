# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``mmr`` command: run a scenario's whole graph, list the scenarios, report on runs.

    mmr list
    mmr run SCENARIO [--law L] [--robots N] [--duration S] [--out DIR] [--backend sim|hw]
                     [--hw-config FILE] [--wrench-source measured|observer] [--realtime]
                     [--rt-priority P] [--gui] [--truth-frames] [--no-record] [--report]
                     [--live] [--live-port N]
    mmr report DIR_OR_BAG... [--out OUT]
    mmr param dump NODE | mmr param set NODE NAME VALUE   [--domain-id N]
    mmr estop [--domain-id N]        # the emergency stop without ros2cli (docs/safety.md)
    mmr bag recover BAG              # a bag cut short by a crash (docs/recording.md)

``mmr run`` resolves the scenario once into ``DIR/params.yaml`` (every node's parameters) and
``DIR/world.yaml`` (the sim's world), starts the backend (sim or hw), the coordinator and one
controller per robot as separate processes with those parameters (the launch file starts the
same graph), shows progress, stops everything cleanly at the end or on Ctrl-C, and writes
``DIR/metrics.json``, computed from the run's bag once the graph has stopped (the function
``mmr report`` uses: :func:`write_metrics`). Each process's output goes to
``DIR/logs/<node>.log``.

A formation scenario (``kind: formation``, thesis Ch. 3, docs/formation.md) runs the same way:
the sim, the virtual leader and one follower per robot, supervised on ``/leader/status``; the
options of the transport graph (``--law``, ``--robots``, ``--wrench-source``, ``--backend hw``)
are refused. Testing options, not shown by ``--help``: ``--kill NODE@T`` SIGKILLs the node
``NODE`` (its label, e.g. ``mmr2/follower``, or its namespace, ``mmr2``) once the run's time
reaches T [s] (a robot lost mid-run; its exit is then not a failure), ``--freeze NODE@T``
SIGSTOPs it instead (a node that hangs: it is killed when the run stops), and ``--command-timeout
S`` sets the sim's lockstep wait for a step's commands [wall s] (short with a killed robot).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from mmr_bringup.formation_report import FORMATION_METRIC_KEYS, formation_summary
from mmr_bringup.graph import (
    BACKENDS,
    OBSERVERS,
    RT_PRIORITY,
    STARTUP_TIMEOUT,
    NodeSpec,
    loop_priority,
    node_specs,
    scenario_path,
    write_run_files,
)
from mmr_bringup.metrics import METRIC_KEYS, run_health, summary_table
from mmr_bringup.param_tool import add_arguments as add_param_arguments
from mmr_bringup.param_tool import domain_id_arg, run_param
from mmr_bringup.report import add_arguments as add_report_arguments
from mmr_bringup.report import report_run, run_report
from mmr_bringup.report_data import ReportError, read_run, run_metrics
from mmr_bringup.scenarios import load_scenario, scenario_kind, shipped_scenarios
from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_control.scenario import LAWS, WRENCH_SOURCES, Scenario, ScenarioError
from mmr_ros.conversions import stamp_ns
from mmr_ros.estop import ESTOP_FAULT
from mmr_ros.node_main import (
    FINISHED_EXIT_CODES,
    PARENT_ENV,
    RT_PRIORITY_ENV,
    STACKS_SIGNAL,
    TEARDOWN_EXIT_CODE,
    TEARDOWN_LIMIT_S,
    TEARDOWN_SIGNAL,
)
from mmr_sim.config import rt_priority_error

__all__ = ['main', 'executable_path', 'write_metrics']

#: Seconds a node gets after SIGINT before SIGTERM, and after SIGTERM before SIGKILL.
_STOP_GRACE = 10.0
#: Wall seconds without progress of the coordinator's scenario time, while running, after which
#: the run has stalled.
_STALL_TIMEOUT = 15.0


class RunError(RuntimeError):
    """A run that cannot go on; the message says why, in one sentence."""


def executable_path(package: str, executable: str) -> Path:
    """Where ``ros2 run <package> <executable>`` would find the executable."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError:
        raise RunError(
            f'package {package} is not installed: build the workspace (make setup) and source it '
            f'(source scripts/env.sh)'
        ) from None
    path = prefix / 'lib' / package / executable
    if not path.is_file():
        raise RunError(f'{package} has no executable {executable!r} (looked for {path})')
    return path


def _run_env(domain_id: int | None) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    elif 'ROS_DOMAIN_ID' not in env:
        # A run of its own: parallel runs on one machine never hear each other.
        env['ROS_DOMAIN_ID'] = str(random.randint(101, 200))
    env['PYTHONUNBUFFERED'] = '1'
    env[PARENT_ENV] = str(os.getpid())  # the nodes stop if this process dies (node_main)
    return env


class _Graph:
    """The child processes of one run; stops all of them, whatever happens."""

    def __init__(
        self,
        specs: list[NodeSpec],
        params_file: Path,
        env: dict,
        logs: Path,
        layout=None,
        rt_priority: int = 0,
    ):
        self.procs: list[tuple[NodeSpec, subprocess.Popen, Path]] = []
        # The control loop's nodes take the real-time class themselves (mmr_ros.node_main),
        # before their DDS threads start; the observers do not.
        loop_env = {**env, RT_PRIORITY_ENV: str(rt_priority)} if rt_priority else env
        logs.mkdir(parents=True, exist_ok=True)
        try:
            for spec in specs:
                exe = executable_path(spec.package, spec.executable)
                log = logs / f'{spec.label().replace("/", "_")}.log'
                with open(log, 'wb') as fh:
                    # On its host of the layout (mmr run --hosts): the host's prefix first.
                    prefix = [] if layout is None else layout.prefix(spec.label())
                    proc = subprocess.Popen(
                        [*prefix, str(exe), *spec.ros_args(params_file.resolve())],
                        env=env if spec.executable in OBSERVERS else loop_env,
                        stdout=fh,
                        stderr=subprocess.STDOUT,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,  # our Ctrl-C is forwarded, not broadcast
                    )
                self.procs.append((spec, proc, log))
        except BaseException:
            self.stop()
            raise

    def kill(self, label: str, freeze: bool = False) -> None:
        """SIGKILL the node ``label`` (``mmr run --kill``: a robot lost mid-run), or SIGSTOP it
        (``--freeze``: a node that hangs)."""
        for spec, proc, _ in self.procs:
            if spec.label() == label and proc.poll() is None:
                if freeze:
                    proc.send_signal(signal.SIGSTOP)
                else:
                    proc.kill()
                    proc.wait()

    def _label(self, proc: subprocess.Popen) -> str:
        return next((s.label() for s, p, _ in self.procs if p is proc), f'pid {proc.pid}')

    def exited(self) -> list[tuple[NodeSpec, int, Path]]:
        return [(s, p.returncode, log) for s, p, log in self.procs if p.poll() is not None]

    def stop(self) -> dict[str, int]:
        """SIGINT every node, then SIGTERM, then SIGKILL; return each exit code.

        The recorder and the live view stop last, so the bag holds the last messages of the
        others (the final statuses and deadline-miss counts the metrics read), and so that no
        reliable writer is destroyed while they, its readers, are torn down beside it: the
        state publisher hung for 20 s in ``Publisher.destroy`` with the live view stopping
        beside it (its stacks, CI17)."""
        last = ('recorder', 'live_view')
        recorder = [x for x in self.procs if x[0].executable in last]
        others = [x for x in self.procs if x[0].executable not in last]
        for group in (others, recorder):
            self._stop([p for _, p, _ in group])
        return {s.label(): p.returncode for s, p, _ in self.procs}

    def _stop(self, procs: list[subprocess.Popen]) -> None:
        for sig, grace in ((signal.SIGINT, _STOP_GRACE), (signal.SIGTERM, _STOP_GRACE)):
            for p in procs:
                if p.poll() is None:
                    try:
                        if sig == signal.SIGTERM:
                            # Still up after SIGINT: its stacks into its log (faulthandler,
                            # mmr_ros.node_main) for whoever reads why it hung, and say so.
                            p.send_signal(STACKS_SIGNAL)
                            print(
                                f'mmr run: {self._label(p)} did not stop within {_STOP_GRACE:g} s '
                                f'of SIGINT: SIGTERM (its threads\' stacks are in its log)',
                                file=sys.stderr,
                            )
                        p.send_signal(sig)
                        p.send_signal(signal.SIGCONT)  # a frozen node (--freeze) handles it too
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(p.poll() is None for p in procs):
                time.sleep(0.05)
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def _tail(path: Path, lines: int = 1) -> str:
    try:
        text = path.read_text(errors='replace').strip().splitlines()
    except OSError:
        return ''
    return ' | '.join(text[-lines:])


class _Progress:
    """One status line, rewritten in place on a terminal, printed every few seconds otherwise."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self._last = 0.0

    def show(self, text: str, force: bool = False) -> None:
        now = time.monotonic()
        if self.tty:
            self.stream.write('\r' + text[:120].ljust(120))
            self.stream.flush()
        elif force or now - self._last >= 5.0:
            self.stream.write(text + '\n')
            self.stream.flush()
            self._last = now

    def done(self) -> None:
        if self.tty:
            self.stream.write('\n')
            self.stream.flush()


def _default_out(scenario: Scenario | FormationScenario) -> Path:
    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    law = 'formation' if isinstance(scenario, FormationScenario) else scenario.law
    return Path('runs') / f'{scenario.name}-{law}-{stamp}'


def _formation_refusals(args: argparse.Namespace) -> list[str]:
    """The ``mmr run`` options a formation scenario does not take."""
    out = []
    for flag, attr in (
        ('--law', 'law'),
        ('--robots', 'robots'),
        ('--wrench-source', 'wrench_source'),
        ('--hw-config', 'hw_config'),
    ):
        if getattr(args, attr, None) is not None:
            out.append(flag)
    if getattr(args, 'twin', False):
        out.append('--twin')
    if args.backend != 'sim':
        out.append(f'--backend {args.backend}')
    return out


def _kill_target(
    kill: str | None, specs: list[NodeSpec], option: str = '--kill'
) -> tuple[str, float] | None:
    """``NODE@T`` of ``--kill`` (or ``--freeze``): the label of the node and the time [s];
    ValueError."""
    if not kill:
        return None
    name, _, at = kill.partition('@')
    labels = [s.label() for s in specs if s.executable not in ('sim', 'hw', 'recorder')]
    match = [x for x in labels if x == name or x.split('/')[0] == name]
    try:
        t = float(at)
    except ValueError:
        t = float('nan')
    if len(match) != 1 or not math.isfinite(t):
        raise ValueError(
            f'{option} {kill!r}: expected NODE@T, NODE one of {", ".join(labels)} (or its '
            f'namespace) and T a time [s]'
        )
    return match[0], t


#: Port of ``mmr run --live`` (the Foxglove WebSocket default).
LIVE_PORT = 8765
#: ``mmr run``'s exit code when the run was stopped through the coordinator's (or the formation
#: leader's) ``~/stop`` service: not a failure of the stack, not a finished run either.
STOPPED_EXIT_CODE = 4
#: ... and after an emergency stop (``/estop``, a backend's ``~/estop``; mmr_ros.estop).
ESTOP_EXIT_CODE = 5
#: ... and when every node ran to the end but the run was unhealthy (rejected commands or
#: inputs, no metrics: :func:`mmr_bringup.metrics.run_health`); a fault during the run is 1.
UNHEALTHY_EXIT_CODE = 6
#: After a coordinator error, how long the run waits for the backend to report its robots in
#: their safe state before it stops the graph anyway [s, wall].
SAFE_STATE_WAIT_S = 2.0
#: ... and how long it records once they are [s, wall].
SAFE_STATE_RECORD_S = 0.3


def exit_code_after_metrics(result: int, failure: str | None, metrics: dict) -> int:
    """``mmr run``'s exit code once metrics.json is written: ``result`` (what the run ended
    with) unless it ended well (0) and the metrics say the run failed: then
    :data:`UNHEALTHY_EXIT_CODE`."""
    if result == 0 and failure is None and metrics.get('failure'):
        return UNHEALTHY_EXIT_CODE
    return result


def run_estop(args: argparse.Namespace) -> int:
    """``mmr estop``: 0 sent to every backend listening, 1 none listened within the timeout."""
    import rclpy
    from rclpy.node import Node

    from mmr_ros.estop import TOPIC, send

    if args.domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    domain = os.environ.get('ROS_DOMAIN_ID', '0')
    rclpy.init(args=None)
    node = Node(f'mmr_estop_{os.getpid()}')
    try:
        n = send(node, args.timeout)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if not n:
        print(
            f'mmr estop: no backend listens on {TOPIC} in ROS_DOMAIN_ID={domain} within '
            f'{args.timeout:g} s: nothing stopped',
            file=sys.stderr,
        )
        return 1
    print(f'mmr estop: {TOPIC} data: true sent to {n} subscriber(s) in ROS_DOMAIN_ID={domain}')
    return 0


def run_twin(args: argparse.Namespace) -> int:
    """``mmr twin``: the lab twin of a scenario on its own until Ctrl-C, its ports linked as
    ``OUT/base`` and ``OUT/dxl_<robot>`` and ``OUT/twin_hw.yaml`` for a hw node (docs/hw.md)."""
    from mmr_bringup.graph import placements, sim_world
    from mmr_bringup.twin_run import twin_command

    try:
        scenario = Scenario.load(scenario_path(args.scenario))
        world = sim_world(scenario, placements(scenario))
    except (ScenarioError, FileNotFoundError, ValueError) as exc:
        print(f'mmr twin: {exc}', file=sys.stderr)
        return 2
    out = Path(args.out)
    if (out / 'twin.json').exists() or (out / 'metrics.json').exists():
        print(f'mmr twin: {out} holds a run already; choose another --out', file=sys.stderr)
        return 2
    try:
        out.mkdir(parents=True, exist_ok=True)
        import yaml

        (out / 'world.yaml').write_text(yaml.safe_dump(world, sort_keys=False), encoding='utf-8')
    except OSError as exc:
        print(f'mmr twin: --out {out}: {exc}', file=sys.stderr)
        return 2
    options = ['--links', str(out)]
    for flag in ('physics_rate', 'radio_latency', 'radio_loss', 'rt_priority'):
        v = getattr(args, flag)
        if v is not None:
            options += [f'--{flag.replace("_", "-")}', repr(v)]
    for spec in args.fault:
        options += ['--fault', spec]
    lab = Path(args.hw_config).resolve() if args.hw_config else None
    cmd = twin_command(
        executable_path('mmr_sim', 'twin'), out, scenario.control_period, lab, options
    )
    print(
        f'mmr twin: {scenario.name}: ports {out}/base (host radio) and '
        f'{", ".join(f"{out}/dxl_{r}" for r in scenario.robot_names)}; hw config '
        f'{out}/twin_hw.yaml (ros2 run mmr_hw hw --ros-args -p config_file:=... with the run\'s '
        'robots, params and control_rate); Ctrl-C to stop',
        flush=True,
    )
    proc = subprocess.Popen(cmd)

    def forward(signum, frame):  # Ctrl-C or a kill of this process: the twin stops and reports
        proc.send_signal(signal.SIGINT)

    previous = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return proc.wait()
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def run(args: argparse.Namespace) -> int:
    """``mmr run``: returns the process exit code (0 finished and healthy, 1 a fault: a node
    died or faulted, a stall, the backend stopped the robots; 2 refused before start,
    :data:`STOPPED_EXIT_CODE` stopped by ``~/stop``, :data:`ESTOP_EXIT_CODE` emergency stop,
    :data:`UNHEALTHY_EXIT_CODE` ran to the end but unhealthy, 130 Ctrl-C)."""
    try:
        path = scenario_path(args.scenario)
        if scenario_kind(path) == 'formation':
            refused = _formation_refusals(args)
            if refused:
                print(
                    f'mmr run: {args.scenario} is a formation scenario (thesis Ch. 3): '
                    f'{", ".join(refused)} does not apply (sim only; its followers and laws '
                    f'are the scenario\'s)',
                    file=sys.stderr,
                )
                return 2
            scenario = load_scenario(path, duration=args.duration)
        else:
            scenario = Scenario.load(
                path,
                law=args.law,
                robots=args.robots,
                duration=args.duration,
                wrench_source=args.wrench_source,
            )
    except (ScenarioError, FormationConfigError, FileNotFoundError, ValueError) as exc:
        print(f'mmr run: {exc}', file=sys.stderr)
        return 2
    formation = isinstance(scenario, FormationScenario)
    out = Path(args.out) if args.out else _default_out(scenario)
    if (out / 'metrics.json').exists():
        print(
            f'mmr run: {out} already holds a run (metrics.json); choose another --out',
            file=sys.stderr,
        )
        return 2
    # The metrics come from the bag: --no-record records only the topics they read into a
    # temporary folder, removed once the metrics are written.
    scratch = Path(tempfile.mkdtemp(prefix='mmr-run-')) if args.no_record else None
    bag = out / 'bag' if scratch is None else scratch / 'bag'
    if bag.exists():
        print(f'mmr run: {bag} exists already; choose another --out', file=sys.stderr)
        return 2
    twin = getattr(args, 'twin', False)
    twin_options = []
    for flag, attr in (
        ('--radio-latency', 'radio_latency'),
        ('--radio-loss', 'radio_loss'),
        ('--twin-physics-rate', 'twin_physics_rate'),
        ('--twin-rt-priority', 'twin_rt_priority'),
    ):
        v = getattr(args, attr, None)
        if v is not None:
            if not twin:
                print(f'mmr run: {flag} is an option of --twin', file=sys.stderr)
                return 2
            bad = rt_priority_error(v) if attr == 'twin_rt_priority' else None
            if bad is not None:
                print(f'mmr run: {flag} {bad}', file=sys.stderr)
                return 2
            twin_options += [flag.replace('--twin-', '--'), repr(v)]
    for spec in getattr(args, 'twin_fault', None) or []:
        if not twin:
            print('mmr run: --twin-fault is an option of --twin', file=sys.stderr)
            return 2
        twin_options += ['--fault', spec]
    if twin and args.backend != 'hw':
        print(
            'mmr run: --twin stands in for the lab hardware: use it with --backend hw',
            file=sys.stderr,
        )
        return 2
    try:
        rt_priority = loop_priority(args.realtime, args.backend, getattr(args, 'rt_priority', None))
    except ValueError as exc:
        print(f'mmr run: --rt-priority {exc}', file=sys.stderr)
        return 2
    env = _run_env(args.domain_id)
    layout = None
    if getattr(args, 'hosts', None):
        from mmr_bringup.hosts import Layout, LayoutError

        try:
            layout = Layout.load(args.hosts)
        except LayoutError as exc:
            print(f'mmr run: {exc}', file=sys.stderr)
            return 2
        env.update(layout.env)  # e.g. discovery on the lab's subnet instead of loopback
    live = args.live_port if args.live_port is not None else (LIVE_PORT if args.live else None)
    # mmr run starts the trajectory itself (auto_start off) once the whole graph, this watcher
    # and the recorder included, has discovered itself, so no sample is lost to discovery.
    try:
        specs, params_file = write_run_files(
            scenario,
            out,
            lambda world_file: node_specs(
                scenario,
                args.backend,
                bag,
                out / 'twin_hw.yaml' if twin else args.hw_config,
                realtime=args.realtime,
                gui=args.gui,
                auto_start=False,
                world_file=world_file,
                command_timeout=getattr(args, 'command_timeout', None),
                metrics_only=args.no_record,
                truth_frames=args.truth_frames,
                live=live,
            ),
            world=twin,
        )
        kill = _kill_target(getattr(args, 'kill', None), specs)
        freeze = _kill_target(getattr(args, 'freeze', None), specs, '--freeze')
        if kill is not None and freeze is not None:
            raise ValueError('--kill and --freeze: one node at a time')
        kill, freeze = (freeze, True) if freeze is not None else (kill, False)
        if layout is not None:
            layout.check_labels([s.label() for s in specs])
    except ValueError as exc:  # e.g. a grasp that cannot be reached at the start
        print(f'mmr run: {exc}', file=sys.stderr)
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        return 2
    except OSError as exc:  # --out is a file, or a place this user cannot write
        print(f'mmr run: --out {out}: cannot write the run files: {exc}', file=sys.stderr)
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        return 2

    import threading

    import rclpy
    import rclpy.signals
    from rclpy.executors import SingleThreadedExecutor

    from mmr_bringup.monitor import RunMonitor
    from mmr_bringup.twin_run import SAFE_STATE_S as TWIN_SAFE_STATE_S
    from mmr_bringup.twin_run import TwinError, TwinProcess, twin_failure
    from mmr_bringup.twin_run import summary_lines as twin_summary_lines
    from mmr_bringup.twin_run import truth_errors as twin_truth_errors

    if formation:
        what = (
            f'formation ({scenario.description or scenario.name}), virtual leader and '
            f'{len(scenario.followers)} followers'
        )
    else:
        what = f'({scenario.description}) with law {scenario.law}, {len(scenario.robots)} robots'
    print(
        f'mmr run: {scenario.name} {what}, {scenario.duration:g} s, backend {args.backend}, '
        f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}\n         output: {out}'
    )
    if rt_priority:
        print(
            f'         control loop: SCHED_RR priority {rt_priority} where this user may '
            '(--rt-priority; 0: none; each node logs what it got)'
        )
    if live is not None:
        url = f'ws://127.0.0.1:{live}' if live else f'a free port (see {out}/logs/live_view.log)'
        print(f'         live view: {url} (Foxglove layout docs/foxglove/mmr.json)')
    head = 'leader' if formation else 'coordinator'
    killed: str | None = None
    stopped: str | None = None  # why an operator stopped the run (~/stop, or an e-stop)
    result_code = 0  # its exit code then
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    if layout is not None:
        os.environ.update(layout.env)  # the run monitor is a participant on that network too
    progress = _Progress(sys.stdout)
    interrupted = False
    failure: str | None = None
    graph = None
    rclpy.init(args=None, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    monitor = RunMonitor(scenario)
    executor = SingleThreadedExecutor()
    executor.add_node(monitor)
    # The monitor follows the status topics in a thread of its own; this thread supervises.
    spinner = threading.Thread(target=executor.spin, name='monitor', daemon=True)
    spinner.start()
    previous = signal.getsignal(signal.SIGINT)

    def on_sigint(signum, frame):
        nonlocal interrupted
        interrupted = True

    signal.signal(signal.SIGINT, on_sigint)
    signal.signal(signal.SIGTERM, on_sigint)
    started = time.monotonic()
    start_future = None
    run_start = _RunStart()  # the /sim/status the real-time rules count from
    safe_state_by = None  # after a coordinator error: wait for the backend's stop until then
    twin_proc = None
    twin_summary = None
    try:
        if twin:
            twin_proc = TwinProcess(
                executable_path('mmr_sim', 'twin'),
                out,
                scenario.control_period,
                Path(args.hw_config) if args.hw_config else None,
                env,
                twin_options,
            )
            twin_proc.wait_ready()
        graph = _Graph(specs, params_file, env, out / 'logs', layout, rt_priority)
        while not interrupted:
            time.sleep(0.05)
            if (
                kill is not None
                and killed is None
                and monitor.phase == 'running'
                and monitor.elapsed >= kill[1]
            ):
                graph.kill(kill[0], freeze)
                killed = kill[0]
            if twin_proc is not None and twin_proc.exited() is not None:
                failure = (
                    f'the twin exited with code {twin_proc.exited()}: {twin_proc.tail()} '
                    f'(see {twin_proc.log})'
                )
                break
            dead = [d for d in graph.exited() if d[0].label() != killed]
            if dead:
                spec, code, log = dead[0]
                if monitor.phase in ('finished',) and code == 0:
                    break
                failure = f'{spec.label()} exited with code {code}: {_tail(log) or "(no output)"}'
                break
            if monitor.coordinator_errors and monitor.phase == 'error':
                failure = f'{head}: ' + '; '.join(monitor.coordinator_errors)
                # The coordinator's divergence guard sends the emergency stop with its error:
                # the graph is stopped SAFE_STATE_RECORD_S after the backend reports its robots
                # in their safe state (so that the bag holds it), or after SAFE_STATE_WAIT_S,
                # so that the teardown does not race the stop.
                now = time.monotonic()
                if safe_state_by is None:
                    safe_state_by = now + SAFE_STATE_WAIT_S
                sim = monitor.sim_status
                if (sim is not None and sim.stopped) or monitor.backend_error is not None:
                    safe_state_by = min(safe_state_by, now + SAFE_STATE_RECORD_S)
                if now > safe_state_by:
                    break
                continue
            if monitor.phase == 'finished':
                break
            if monitor.phase == 'stopped':
                stopped = f'stopped by /{head}/stop at t = {monitor.elapsed:.3f} s'
                result_code = STOPPED_EXIT_CODE
                break
            sim = monitor.sim_status
            why = sim.stopped if sim is not None else ''
            if why.startswith(ESTOP_FAULT):
                stopped, result_code = why, ESTOP_EXIT_CODE
                break
            if why:
                failure = f'the sim stopped every robot: {why}'
                break
            if monitor.backend_error is not None:
                if ESTOP_FAULT in monitor.backend_error:
                    stopped, result_code = monitor.backend_error, ESTOP_EXIT_CODE
                    break
                failure = f'the backend reports a fault: {monitor.backend_error}'
                break
            first = run_start.update(monitor.phase == 'running', monitor.sim_status)
            behind = _behind_real_time(first, monitor.sim_status)
            if behind is not None:
                failure = behind
                break
            last = monitor.last_progress_wall
            if monitor.phase == 'running' and last is not None:
                if time.monotonic() - last > _STALL_TIMEOUT:
                    failure = (
                        f'the run stalled: the scenario time on /{head}/status did not '
                        f'advance for {_STALL_TIMEOUT:g} s (see {out / "logs"})'
                    )
                    break
            wall = time.monotonic() - started
            if monitor.phase == 'waiting' and start_future is None and monitor.graph_ready():
                start_future = monitor.request_start()
            if (
                start_future is not None
                and start_future.done()
                and not start_future.result().success
            ):
                failure = f'the {head} refused to start: {start_future.result().message}'
                break
            if monitor.phase == 'waiting' and wall > STARTUP_TIMEOUT:
                failure = (
                    f'the graph did not come up within {STARTUP_TIMEOUT:g} s (robots seen: '
                    f'{", ".join(monitor.robots_seen) or "none"}); see {out / "logs"}'
                )
                break
            s = monitor.sim_status
            rtf = f' | RTF {s.real_time_factor:.2f}x' if s is not None else ''
            pct = 100.0 * monitor.elapsed / scenario.duration if scenario.duration else 0.0
            progress.show(
                f'  [{monitor.phase:>8}] t = {monitor.elapsed:6.2f} / {scenario.duration:g} s '
                f'({pct:5.1f} %){rtf} | wall {wall:6.1f} s'
            )
    except TwinError as exc:
        failure = f'{exc} (see {out / "logs" / "twin.log"})'
    finally:
        progress.done()
        ended = time.monotonic()
        codes = graph.stop() if graph is not None else {}
        if twin_proc is not None:
            twin_summary = twin_proc.stop(not_before=ended + TWIN_SAFE_STATE_S)
            if failure is None:
                failure = twin_failure(twin_summary, twin_proc)
        executor.shutdown()
        spinner.join(timeout=5.0)
        signal.signal(signal.SIGINT, previous)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    result = 0
    if failure:
        print(f'mmr run: {failure}', file=sys.stderr)
        result = 1
    elif stopped:
        print(f'mmr run: {stopped}; every node stopped', file=sys.stderr)
        failure, result = stopped, result_code
    elif interrupted:
        print('mmr run: interrupted (Ctrl-C); every node stopped', file=sys.stderr)
        result = 130
    stuck = sorted(k for k, v in codes.items() if v in (TEARDOWN_EXIT_CODE, TEARDOWN_SIGNAL))
    if stuck:
        print(
            f'mmr run: warning: {", ".join(stuck)} did its work but not its DDS teardown within '
            f'{TEARDOWN_LIMIT_S:g} s, and was ended (its log has the stacks)',
            file=sys.stderr,
        )
    ok = (*FINISHED_EXIT_CODES, -signal.SIGINT)
    bad = {k: v for k, v in codes.items() if v not in ok and k != killed}
    if bad and not failure:
        print(f'mmr run: nodes ended with errors: {bad}; see {out / "logs"}', file=sys.stderr)
        result = result or 1
    monitor.destroy_node()
    rclpy.try_shutdown()
    if failure is None and result == 130:
        failure = 'interrupted (Ctrl-C)'
    elif failure is None and result:
        failure = f'nodes ended with errors: {bad}'
    try:
        if graph is not None:
            if formation:
                info = {
                    'scenario': scenario.name,
                    'robots': len(scenario.followers),
                    'exit_codes': codes,
                    'killed': killed,
                }
            else:
                info = {
                    'scenario': scenario.name,
                    'law': scenario.law,
                    'robots': len(scenario.robots),
                    'rt_priority': rt_priority,
                    'since_start': since_start(
                        run_start.status, monitor.sim_status, run_start.first
                    ),
                    'exit_codes': codes,
                    **({'twin': twin_summary} if twin else {}),
                }
                if args.backend == 'hw':  # the hw node's own link figures (docs/hw.md)
                    from mmr_hw.diagnostics import link_figures

                    info['hw_link'] = link_figures(monitor.diagnostics, scenario.robot_names)
            if twin and twin_summary is not None:
                try:
                    twin_summary['truth'] = twin_truth_errors(bag, out / 'twin_record.json')
                except Exception as exc:  # the run's metrics still come (the bag may be cut)
                    twin_summary['truth'] = None
                    print(f'mmr run: the twin truth errors: {exc}', file=sys.stderr)
            metrics = write_metrics(out, bag, info, failure)
            if metrics.get('failure') and not failure:
                print(f'mmr run: {metrics["failure"]}', file=sys.stderr)
            result = exit_code_after_metrics(result, failure, metrics)
            if formation:
                print(f'\n{scenario.name} / formation:\n{formation_summary(metrics)}')
            else:
                print(f'\n{scenario.name} / {scenario.law}:\n{summary_table(metrics)}')
                if args.backend == 'hw':
                    from mmr_hw.diagnostics import link_lines

                    print(link_lines(metrics.get('hw_link')))
                if twin:
                    print(twin_summary_lines(twin_summary))
            outputs = 'metrics.json, scenario.yaml, logs/' + ('' if scratch else ', bag/')
            print(f'\n  outputs: {out}/ ({outputs})')
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    if getattr(args, 'report', False) and (out / 'metrics.json').exists():
        result = report_run(out) or result
    return result


#: A real-time sim fails the run once more than this share of its periods since the start of
#: the trajectory started late [-], counted once there are LATE_MIN_STEPS of them (the graph's
#: start-up, when every node loads at once, does not count).
LATE_SHARE = 0.05
LATE_MIN_STEPS = 200
#: ... or once a robot's command missed more than this share of the periods since the start
#: [-], counted from MISS_MIN_STEPS of them on (0.2 s at the lab's 200 Hz): a graph that cannot
#: compute its commands in time says so before the object's error trips the divergence guard.
MISS_SHARE = 0.10
MISS_MIN_STEPS = 40
#: ... both counted from this long [s of sim time] after the trajectory's start (_RunStart).
START_GRACE_S = 1.5


class _RunStart:
    """The sim's /sim/status the real-time rules count from: the first one published
    :data:`START_GRACE_S` of sim time or more after the first one published after the trajectory
    started. The one in hand when it starts is up to a status period (0.1 s) older: counting
    from it charged the run with up to that long of the held start before the trajectory, every
    period a miss (every robot waits for its first reference): at 200 Hz up to 20 of the 40
    periods the rule first judges (MISS_MIN_STEPS). The grace leaves out the start's transient
    (the world held until every robot has commanded, the first references on their way, the
    nodes' first periods): ch4_exp_lab in real time across the network test bed (1 ms a hop,
    recorded) missed 13 and 8 commands in the first 1.6 s after the coordinator started running
    and none in the 4 s after; without a grace such runs failed the rule 3 of 3 times at 2 ms
    +- 1 ms (7-13 of the first 42 periods at 15 ms), with half a second still often
    (docs/network.md). The misses in the grace are kept apart (:func:`since_start`)."""

    def __init__(self) -> None:
        self.armed = False
        self.stale = None  # the status in hand when the trajectory started
        self.first = None  # the first one sent after it
        self.status = None

    def update(self, running: bool, status):
        """The baseline (None until there is one), given whether the trajectory is running and
        the latest status received (a new object per message)."""
        if self.status is None and running:
            if not self.armed:
                self.armed, self.stale = True, status
            elif status is not None and status is not self.stale:
                if self.first is None:
                    self.first = status
                elapsed = stamp_ns(status.header) - stamp_ns(self.first.header)
                if elapsed >= START_GRACE_S * 1e9 - 1:
                    self.status = status
        return self.status


def _missed(a, b) -> dict[str, int]:
    return {
        r: int(y - x)
        for r, x, y in zip(b.robot_names, a.missed_commands, b.missed_commands, strict=True)
    }


def since_start(first, last, grace=None) -> dict[str, Any] | None:
    """What a real-time sim counted from the start of the trajectory on (``first``, the
    :class:`_RunStart` baseline) to ``last``: its periods, those that began late and, per robot,
    those without a fresh command; with ``grace`` (the first status after the start) also each
    robot's misses in the grace before ``first``. ``missed_commands_sim`` counts from the sim's
    start, the held start before the trajectory included (every period a miss until the first
    references: 2.4 s, 320 of them, in a 5 s ch4_exp_lab run that missed 4 after its start)."""
    if first is None or last is None or len(first.missed_commands) != len(last.missed_commands):
        return None
    out = {
        'periods': int(last.step - first.step),
        'late_periods': int(last.late_periods - first.late_periods),
        'missed_commands': _missed(first, last),
    }
    if grace is not None and len(grace.missed_commands) == len(first.missed_commands):
        out['grace_s'] = START_GRACE_S
        out['grace_missed_commands'] = _missed(grace, first)
    return out


def _behind_real_time(first, last) -> str | None:
    """Why a real-time sim cannot keep real time, from its /sim/status at the start of the
    trajectory (``first``) and now (``last``), or None: too many of its periods started late,
    or a robot's commands did not arrive in time for too many of them (the graph needs more
    CPU per period than the machine gives it; docs/sim.md)."""
    if first is None or last is None or last.mode != 'realtime':
        return None
    steps, late = last.step - first.step, last.late_periods - first.late_periods
    if steps >= LATE_MIN_STEPS and late > LATE_SHARE * steps:
        return (
            f'the sim cannot keep real time: {late} of {steps} control periods since the start '
            f'began more than one period ({last.control_period:g} s) late (limit '
            f'{LATE_SHARE:.0%}); real-time factor {last.real_time_factor:.2f}'
        )
    if steps < MISS_MIN_STEPS or len(first.missed_commands) != len(last.missed_commands):
        return None
    missed = [b - a for a, b in zip(first.missed_commands, last.missed_commands, strict=True)]
    worst = max(range(len(missed)), key=missed.__getitem__, default=None)
    if worst is None or missed[worst] <= MISS_SHARE * steps:
        return None
    return (
        f'real time not held: {last.robot_names[worst]} had no fresh command in '
        f'{missed[worst]} of {steps} control periods since the start (limit {MISS_SHARE:.0%}; '
        f'{last.control_period:g} s period, {late} periods late, real-time factor '
        f'{last.real_time_factor:.2f}): its commands came after the period they answer had '
        'ended (the round trip state -> coordinator -> controller -> sim took longer than the '
        'period on this machine; docs/sim.md: run lockstep, or a longer control_period)'
    )


def write_metrics(
    out: Path, bag: Path, run: dict[str, Any], failure: str | None = None
) -> dict[str, Any]:
    """Compute a run's metrics from its bag and write them to ``out/metrics.json``.

    Parameters
    ----------
    out : Path
        The run folder (``scenario.yaml`` inside; the bag may be elsewhere).
    bag : Path
        The run's bag; one left without ``metadata.yaml`` by a killed recorder is recovered
        first (:func:`mmr_bringup.recorder.recover_bag`).
    run : dict
        What only the run knows (scenario, law, robots, exit codes), added to the metrics.
    failure : str, optional
        Why the run failed, if it did.

    Returns
    -------
    dict
        ``run_metrics(read_run(bag))`` (the function and the bag ``mmr report`` uses, so the two
        are equal) with ``run``, ``complete`` (no failure) and ``failure`` (the reason, or
        None; a run that ended with rejected commands or inputs fails with
        :func:`mmr_bringup.metrics.run_health`'s reason). A bag without object samples gives
        NaN metrics (``null``), and ``failure`` says why if the run had not failed already.
        NaN is written as ``null``.
    """
    from mmr_bringup.recorder import RecorderError, recover_bag

    formation = (out / 'scenario.yaml').is_file() and scenario_kind(
        out / 'scenario.yaml'
    ) == 'formation'
    try:
        if bag.is_dir() and not (bag / 'metadata.yaml').is_file():
            recover_bag(bag)
        data = read_run(bag, run_dir=out, allow_empty=True)
        metrics = run_metrics(data)
        if failure is None:
            failure = run_health(metrics)
        if not data.t.size and failure is None:
            failure = (
                f'no metrics: no /leader/odom sample in {bag}'
                if formation
                else f'no metrics: no /object/reference and /object/state with matching '
                f'stamps in {bag}'
            )
    except (ReportError, RecorderError, OSError, ValueError) as exc:
        # A bag the metrics cannot be read from: the run's metrics.json still says why.
        metrics = {key: None for key in (FORMATION_METRIC_KEYS if formation else METRIC_KEYS)}
        failure = failure or f'no metrics: {exc}'
    metrics.update(run)
    metrics['complete'] = failure is None
    metrics['failure'] = failure
    metrics = _jsonable(metrics)
    (out / 'metrics.json').write_text(json.dumps(metrics, indent=2) + '\n')
    return metrics


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def list_scenarios(_: argparse.Namespace) -> int:
    """``mmr list``: the shipped scenarios, one line each, with their kind."""
    for name, path in shipped_scenarios().items():
        try:
            s = load_scenario(path)
            kind = s.kind if isinstance(s, FormationScenario) else 'transport'
            n = len(s.followers) if isinstance(s, FormationScenario) else len(s.robots)
            print(
                f'{name:<20} {kind:<10} {s.params:<11} {n} robots  {s.duration:5.1f} s  '
                f'{s.thesis:<28} {s.description}'
            )
        except (ScenarioError, FormationConfigError, ValueError) as exc:
            print(f'{name:<20} INVALID: {exc}')
    return 0


def run_bag(args: argparse.Namespace) -> int:
    """``mmr bag recover BAG``: :func:`mmr_bringup.recorder.main` (one implementation)."""
    from mmr_bringup.recorder import main as recorder_main

    return recorder_main([args.bag_command, args.bag])


def main(argv: list[str] | None = None) -> int:
    # `mmr list | head` ends quietly, as a shell tool should.
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    parser = argparse.ArgumentParser(
        prog='mmr', description='mmr: cooperative transport and formation runs'
    )
    sub = parser.add_subparsers(dest='command', required=True)
    p_run = sub.add_parser(
        'run', help='run a scenario (sim, coordinator, controllers; or a formation)'
    )
    p_run.add_argument('scenario', help='a scenario name (mmr list) or a YAML file')
    p_run.add_argument('--law', choices=LAWS, help='control law (default: the scenario\'s)')
    p_run.add_argument('--robots', type=int, help='number of robots (ring-layout scenarios)')
    p_run.add_argument('--duration', type=float, help='run length [s] (default: the scenario\'s)')
    p_run.add_argument('--out', help='output folder (default: runs/<scenario>-<law>-<time>)')
    p_run.add_argument('--backend', choices=BACKENDS, default='sim')
    p_run.add_argument(
        '--wrench-source',
        choices=WRENCH_SOURCES,
        help="contact wrenches: the backend's ee_wrench or the force observer's estimate "
        "(default: the scenario's; docs/observer.md)",
    )
    p_run.add_argument('--realtime', action='store_true', help='pace the sim by the wall clock')
    p_run.add_argument(
        '--rt-priority',
        type=int,
        metavar='P',
        help='SCHED_RR priority 1..99 of the control loop (sim, coordinator, controllers, hw '
        f'node) where this user may, 0 for none (default: {RT_PRIORITY} with --realtime, 0 on '
        '--backend hw; docs/sim.md)',
    )
    p_run.add_argument('--gui', action='store_true', help='PyBullet GUI (needs a display)')
    p_run.add_argument(
        '--truth-frames',
        action='store_true',
        help="sim: also publish the simulator's own frames on /sim/truth (recorded), to check "
        '/tf against (docs/viewing.md)',
    )
    p_run.add_argument(
        '--domain-id', type=domain_id_arg, help='ROS_DOMAIN_ID 0..232 (default: a fresh one)'
    )
    p_run.add_argument(
        '--no-record',
        action='store_true',
        help='keep no bag (the metrics topics are recorded into a temporary one)',
    )
    p_run.add_argument(
        '--live',
        action='store_true',
        help='serve every topic live to Foxglove on ws://127.0.0.1:8765 (docs/foxglove/mmr.json)',
    )
    p_run.add_argument(
        '--live-port',
        type=int,
        metavar='N',
        help='the live view on port N instead (implies --live; 0: any free port, logged)',
    )
    p_run.add_argument(
        '--hosts',
        metavar='LAYOUT',
        help='run each node on a host of this layout YAML (docs/network.md)',
    )
    p_run.add_argument('--hw-config', help='hardware YAML for --backend hw (docs/hw.md)')
    p_run.add_argument(
        '--twin',
        action='store_true',
        help='with --backend hw: the lab twin behind the real protocols instead of the robots '
        '(a PyBullet world on pseudo-terminals; --hw-config is then the lab config it copies; '
        'docs/hw.md)',
    )
    p_run.add_argument(
        '--radio-latency', type=float, help='--twin: the radio latency [s] (default 0.01)'
    )
    p_run.add_argument('--radio-loss', type=float, help='--twin: radio frame loss 0..1 (default 0)')
    p_run.add_argument(
        '--twin-physics-rate',
        type=float,
        help="--twin: the twin's physics rate [Hz] (default 500)",
    )
    p_run.add_argument(
        '--twin-rt-priority',
        type=int,
        help="--twin: the twin's SCHED_RR priority 1..99, 0 for a nice of -10 only (default 10, "
        'where allowed; it preempts every normal process of the machine)',
    )
    p_run.add_argument(
        '--twin-fault',
        action='append',
        help='--twin: a fault T s after the physics starts: radio_silent@T:D, '
        'servo_overload@T:ROBOT:ID, supply@T:MV, corrupt@T:N (repeatable; docs/hw.md)',
    )
    p_run.add_argument('--report', action='store_true', help='mmr report on the run at the end')
    # Testing options (module docstring), not shown by --help.
    p_run.add_argument('--kill', help=argparse.SUPPRESS)
    p_run.add_argument('--freeze', help=argparse.SUPPRESS)
    p_run.add_argument('--command-timeout', type=float, help=argparse.SUPPRESS)
    p_run.set_defaults(func=run)
    p_twin = sub.add_parser(
        'twin',
        help='the lab twin of a scenario on its own, until Ctrl-C: its ports for a hw node '
        '(docs/hw.md "Twin"; mmr run --twin starts it for a run)',
    )
    p_twin.add_argument('scenario', help='a scenario name (mmr list) or a YAML file')
    p_twin.add_argument('--out', required=True, help='folder: world, ports (links), hw config')
    p_twin.add_argument('--hw-config', help="the lab's hardware config (default hw_lab.yaml)")
    for flag, kind, what in (
        ('--physics-rate', float, 'physics rate [Hz] (default 500)'),
        ('--radio-latency', float, 'radio latency [s] (default 0.01)'),
        ('--radio-loss', float, 'radio frame loss 0..1 (default 0)'),
        ('--rt-priority', int, 'SCHED_RR priority 1..99, 0 for nice -10 only (default 10)'),
    ):
        p_twin.add_argument(flag, type=kind, help=what)
    p_twin.add_argument(
        '--fault', action='append', default=[], help='as mmr run --twin-fault (repeatable)'
    )
    p_twin.set_defaults(func=run_twin)
    p_list = sub.add_parser('list', help='list the shipped scenarios')
    p_list.set_defaults(func=list_scenarios)
    p_param = sub.add_parser('param', help="a running node's parameters (dump, set)")
    add_param_arguments(p_param)
    p_param.set_defaults(func=run_param)
    p_estop = sub.add_parser(
        'estop', help='emergency stop: /estop data: true to every backend (docs/safety.md)'
    )
    p_estop.add_argument('--domain-id', type=domain_id_arg, help='ROS_DOMAIN_ID of the run')
    p_estop.add_argument(
        '--timeout', type=float, default=5.0, help='wait this long for a backend [s]'
    )
    p_estop.set_defaults(func=run_estop)
    p_bag = sub.add_parser('bag', help='bags of runs: recover one cut short by a crash')
    bag_sub = p_bag.add_subparsers(dest='bag_command', required=True)
    p_recover = bag_sub.add_parser(
        'recover', help='rebuild a bag cut short by a crash, in place (docs/recording.md)'
    )
    p_recover.add_argument('bag', help='bag directory')
    p_recover.set_defaults(func=run_bag)
    p_report = sub.add_parser('report', help='figures and report.md of recorded runs')
    add_report_arguments(p_report)
    p_report.set_defaults(func=run_report)
    args = parser.parse_args(argv)
    if getattr(args, 'robots', None) is not None and args.robots < 2:
        parser.error('--robots: a team needs at least 2 robots')
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())

"""Benchmark of opening_node against a bare rclpy publisher timer (the floor). Not a test.

For each rate (100 Hz and 1000 Hz) and each repeat, four publishers run one after the other in
the same run, each as its own process:

- ``node``: the installed ``opening_node`` (``-p update_rate_hz:=R``), the validation drop at
  real time (11.49 s simulated);
- ``node_rigid``: the same drop with ``-p descent_model:=rigid_body``: the rigid body flies
  the 10 s after full opening (docs/rigid_body.md); its CPU against ``node``'s is the rigid
  body's cost in the node (target at most 1.3 times);
- ``node_guided``: the same, with the installed ``homing_guidance`` beside it (10 Hz, a
  target 360 m away) steering the drop from full open: the node's CPU with its brake
  commands coming in, and the guidance node's own;
- ``bare``: this file in ``--role bare``: an rclpy node whose timer (steady clock, the same
  spin loop and the same EventsExecutor as the node) publishes the same four messages per
  tick with fixed content (odometry and three Float64) for the same wall time, behind the
  same ``deploy`` Trigger service and latched ``phase`` topic, and nothing else. This is the
  floor the targets compare against;
- ``bare_single``: the same bare publisher on rclpy's default SingleThreadedExecutor (what
  ``rclpy.spin`` uses), for reference.

A separate subscriber process (``--role subscriber``, on the EventsExecutor so that it is not
the bottleneck at 1000 Hz) subscribes to ``odometry`` only (one
message per tick), calls ``deploy``, and records the arrival time of every message until
``phase`` reports the end of the drop. It reports the achieved rate ((n - 1) / (last - first
arrival)) and the median and 99th percentile of the inter-arrival gaps. The publisher's CPU
seconds (user + system, from ``/proc/<pid>/stat``) are read by this process from the moment
the subscriber is ready to call deploy until it has seen the end. Figures are medians over the
repeats.

Run: ``make bench`` (all bench/bench_*.py) or ``.venv/bin/python bench/bench_node.py
[--repeats N] [--rates 100,1000] [--kinds node,node_rigid,...] [--json FILE]``.

``--role ticks`` measures instead, in this process and without ROS, the CPU of one tick of
the node's drop (``DropSession.tick`` and ``TickMessages.fill``: the plant, the sensors, the
messages' fields) for each descent model at each rate, a 30 s glide from 2000 m, the median
of ``--repeats`` drops: the part of the node's tick the descent model changes (publishing the
messages costs both models the same).
"""

import argparse
import json
import os
from pathlib import Path
import random
import signal
import statistics
import subprocess
import sys
import threading
import time

NS_PREFIX = '/bench'
CLK_TCK = os.sysconf('SC_CLK_TCK')
KINDS = ('node', 'node_rigid', 'node_guided', 'bare', 'bare_single')
#: The kinds that run the installed opening_node, and the parameters each adds.
NODE_KINDS = {
    'node': [],
    'node_rigid': ['-p', 'descent_model:=rigid_body'],
    'node_guided': [],
}
#: Where node_guided's homing_guidance steers: 300 m east, 200 m north of the deploy point.
GUIDED_TARGET_EN_M = (300.0, 200.0)
TARGET = {
    'rate_100': 0.99,
    'rate_1000': 0.95,
    'p99_ratio': 1.5,
    'cpu_ratio': 1.5,
    'rigid_cpu_ratio': 1.3,
}


# ---------------------------------------------------------------------------------- roles
def run_bare(namespace: str, rate_hz: float, duration_s: float, executor_kind: str) -> int:
    """The floor: a timer publishing the node's four messages per tick, nothing else."""
    from nav_msgs.msg import Odometry
    from rclpy.clock import Clock, ClockType
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64, String
    from std_srvs.srv import Trigger

    from parafoil_sim.ros_compat import ros_context

    data_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    phase_qos = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )

    class BarePublisher(Node):
        def __init__(self) -> None:
            super().__init__('bare_publisher', namespace=namespace)
            self.pubs = [self.create_publisher(Float64, n, data_qos) for n in ('a', 'b', 'c')]
            self.odometry_pub = self.create_publisher(Odometry, 'odometry', data_qos)
            self.phase_pub = self.create_publisher(String, 'phase', phase_qos)
            self.create_service(Trigger, 'deploy', self.on_deploy)
            self.odometry = Odometry()
            self.odometry.header.frame_id = 'map'
            self.timer = None
            self.end = 0.0
            self.phase_pub.publish(String(data='idle'))

        def on_deploy(self, request, response):
            self.end = time.monotonic() + duration_s
            clock = Clock(clock_type=ClockType.STEADY_TIME)
            self.timer = self.create_timer(1.0 / rate_hz, self.on_timer, clock=clock)
            self.phase_pub.publish(String(data='initial_inflation'))
            self.on_timer()
            response.success = True
            return response

        def on_timer(self) -> None:
            now = time.time_ns()
            self.odometry.header.stamp.sec, self.odometry.header.stamp.nanosec = divmod(
                now, 1_000_000_000
            )
            self.odometry_pub.publish(self.odometry)
            for pub in self.pubs:
                pub.publish(Float64(data=1.0))
            if time.monotonic() >= self.end:
                self.timer.cancel()
                self.phase_pub.publish(String(data='idle'))

    stop = threading.Event()
    with ros_context(signal_handler_options=SignalHandlerOptions.NO):
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_: stop.set())
        node = BarePublisher()
        executor = EventsExecutor() if executor_kind == 'events' else SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown()
        node.destroy_node()
    return 0


def run_subscriber(namespace: str, timeout_s: float) -> int:
    """Wait for the publisher, say ready, on 'go' call deploy; time odometry to the end."""
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    from parafoil_sim.ros_compat import ros_context

    arrivals: list[float] = []
    phases: list[str] = []
    with ros_context():
        node = rclpy.create_node(f'bench_subscriber_{os.getpid()}')
        executor = EventsExecutor()
        executor.add_node(node)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        odometry = node.create_subscription(
            Odometry, f'{namespace}/odometry', lambda m: arrivals.append(time.monotonic()), qos
        )
        node.create_subscription(
            String,
            f'{namespace}/phase',
            lambda m: phases.append(m.data),
            QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        )
        client = node.create_client(Trigger, f'{namespace}/deploy')
        deadline = time.monotonic() + timeout_s
        while not (phases and odometry.get_publisher_count() and client.service_is_ready()):
            if time.monotonic() > deadline:
                print(json.dumps({'error': 'publisher not found'}), flush=True)
                return 1
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        phases.clear()
        print('ready', flush=True)
        sys.stdin.readline()
        future = client.call_async(Trigger.Request())
        executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        deadline = time.monotonic() + timeout_s
        while 'idle' not in phases and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
    gaps = [b - a for a, b in zip(arrivals, arrivals[1:], strict=False)]
    result = {
        'messages': len(arrivals),
        'rate_hz': (len(arrivals) - 1) / (arrivals[-1] - arrivals[0]),
        'gap_median_ms': 1e3 * statistics.median(gaps),
        'gap_p99_ms': 1e3 * statistics.quantiles(gaps, n=100, method='inclusive')[98],
        'gap_max_ms': 1e3 * max(gaps),
        'ended': 'idle' in phases,
    }
    print(json.dumps(result), flush=True)
    return 0


# ---------------------------------------------------------------------------- orchestrator
def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a process, s, from /proc/<pid>/stat."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK  # utime, stime (fields 14 and 15)


def guidance_command(bin_dir: Path, namespace: str) -> list:
    """homing_guidance in ``namespace`` with a target near the node's default deploy point."""
    from parafoil_sim.model.geodesy import LocalTangentPlane
    from parafoil_sim.sensors.settings import TelemetrySettings

    home = TelemetrySettings()
    plane = LocalTangentPlane(home.deploy_latitude_deg, home.deploy_longitude_deg)
    lat, lon = plane.geodetic_deg(*GUIDED_TARGET_EN_M, 0.0)
    target = ['-p', f'target_latitude_deg:={lat!r}', '-p', f'target_longitude_deg:={lon!r}']
    return [str(bin_dir / 'homing_guidance'), '--ros-args', '-r', f'__ns:={namespace}', *target]


def measure(kind: str, rate_hz: float, duration_s: float, bin_dir: Path) -> dict:
    """One drop of one publisher, timed by a separate subscriber process.

    ``node_guided``: the node with ``homing_guidance`` beside it (10 Hz, a target 360 m from
    the deploy point), reading the sensor topics and publishing ``brake_command``; the CPU
    is the node's, the guidance node's apart as ``guidance_cpu_s``.
    """
    namespace = f'{NS_PREFIX}_{kind}_{int(rate_hz)}_{os.getpid()}'
    companion = guidance_command(bin_dir, namespace) if kind == 'node_guided' else None
    if kind in NODE_KINDS:
        command = [
            str(bin_dir / 'opening_node'),
            '--ros-args',
            '-r',
            f'__ns:={namespace}',
            '-p',
            f'update_rate_hz:={rate_hz}',
            *NODE_KINDS[kind],
        ]
    else:
        executor = 'single' if kind == 'bare_single' else 'events'
        command = [sys.executable, __file__, '--role', 'bare', '--ns', namespace]
        command += ['--rate', str(rate_hz), '--duration', str(duration_s)]
        command += ['--executor', executor]
    subscriber = [sys.executable, __file__, '--role', 'subscriber', '--ns', namespace]
    return time_drop(kind, rate_hz, command, subscriber, companion)


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGINT, then SIGKILL if it has not exited within ``timeout_s``."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def time_drop(
    kind: str, rate_hz: float, publisher_cmd: list, subscriber_cmd: list, companion_cmd=None
) -> dict:
    """Start a publisher and its timing subscriber; the subscriber's figures and the CPU.

    The subscriber says ``ready`` once matched, starts timing on ``go`` and prints one JSON
    line of figures; the publisher's CPU seconds over that span are added as ``cpu_s``, a
    companion's (``companion_cmd``, started first) as ``guidance_cpu_s``.
    """
    companion = None
    if companion_cmd is not None:
        companion = subprocess.Popen(
            companion_cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    publisher = subprocess.Popen(
        publisher_cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    subscriber = subprocess.Popen(
        subscriber_cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        line = subscriber.stdout.readline().strip()
        if line != 'ready':
            raise RuntimeError(f'{kind} at {rate_hz} Hz: subscriber said {line!r}')
        cpu_start = cpu_seconds(publisher.pid)
        companion_start = cpu_seconds(companion.pid) if companion else 0.0
        subscriber.stdin.write('go\n')
        subscriber.stdin.flush()
        result = json.loads(subscriber.stdout.readline())
        result['cpu_s'] = cpu_seconds(publisher.pid) - cpu_start
        if companion is not None:
            result['guidance_cpu_s'] = cpu_seconds(companion.pid) - companion_start
        subscriber.wait(timeout=10.0)
    finally:
        stop_process(subscriber)
        stop_process(publisher)
        if companion is not None:
            stop_process(companion)
    result.update(kind=kind, setpoint_hz=rate_hz)
    return result


def report_targets(summary: dict, rates) -> None:
    """Print the node against the bare publisher for each rate, and each target met or not.

    ``summary`` holds the medians ``node_<rate>`` and ``bare_<rate>`` (rate_hz, gap_p99_ms,
    cpu_s) of one run, so every figure is a ratio measured side by side; each comparison is
    printed when both of its kinds ran (``--kinds``).
    """
    print('\nagainst the targets:')
    for rate in rates:
        node = summary.get(f'node_{int(rate)}')
        rigid = summary.get(f'node_rigid_{int(rate)}')
        if node is not None and rigid is not None:
            share, cpu = rigid['rate_hz'] / rate, rigid['cpu_s'] / node['cpu_s']
            need = TARGET['rate_100'] if rate <= 100 else TARGET['rate_1000']
            per_tick = rigid['cpu_ms_per_tick'] / node['cpu_ms_per_tick']
            print(
                f'  {rate:.0f} Hz, rigid body vs point mass: rate {100 * share:.1f} % (need >='
                f' {100 * need:.0f} %: {"met" if share >= need else "NOT met"}); CPU'
                f' {rigid["cpu_s"]:.2f} s vs {node["cpu_s"]:.2f} s per drop, {cpu:.2f} x'
                f' (target <= {TARGET["rigid_cpu_ratio"]:g}:'
                f' {"met" if cpu <= TARGET["rigid_cpu_ratio"] else "NOT met"}); per tick'
                f' {rigid["cpu_ms_per_tick"]:.3f} ms vs {node["cpu_ms_per_tick"]:.3f} ms,'
                f' {per_tick:.2f} x (a node short of its rate ticks less per drop)'
            )
        bare = summary.get(f'bare_{int(rate)}')
        if node is None or bare is None:
            continue
        need = TARGET['rate_100'] if rate <= 100 else TARGET['rate_1000']
        share = node['rate_hz'] / rate
        p99 = node['gap_p99_ms'] / bare['gap_p99_ms']
        cpu = node['cpu_s'] / bare['cpu_s']
        print(
            f'  {rate:.0f} Hz, node vs bare: rate {100 * share:.1f} % (need >= {100 * need:.0f} %:'
            f' {"met" if share >= need else "NOT met"}); p99 gap {p99:.2f} x bare'
            f' ({"met" if p99 <= TARGET["p99_ratio"] else "NOT met"}); CPU {cpu:.2f} x bare'
            f' ({"met" if cpu <= TARGET["cpu_ratio"] else "NOT met"})'
        )
        guided = summary.get(f'node_guided_{int(rate)}')
        if guided is None:
            continue
        print(
            f'  {rate:.0f} Hz, node steered by homing_guidance: rate'
            f' {100 * guided["rate_hz"] / rate:.1f} %, p99 gap'
            f' {guided["gap_p99_ms"] / bare["gap_p99_ms"]:.2f} x bare, CPU'
            f' {guided["cpu_s"] / bare["cpu_s"]:.2f} x bare ({guided["cpu_s"] / node["cpu_s"]:.2f}'
            f' x the unsteered node); homing_guidance itself {guided["guidance_cpu_s"]:.2f} s'
        )


def run_ticks(rates, repeats: int) -> int:
    """CPU per tick of the node's drop without ROS, each descent model (``--role ticks``)."""
    from parafoil_sim.model.warm_up import warm_up
    from parafoil_sim.node.drop_session import DropSession
    from parafoil_sim.node.drop_settings import DropSettings
    from parafoil_sim.node.telemetry_messages import TickMessages

    warm_up()

    def drop_us_per_tick(model: str, rate_hz: float) -> float:
        values = {'descent_model': model, 'update_rate_hz': rate_hz}
        settings = DropSettings.from_values(
            {**values, 'deploy_altitude_m': 2000.0, 'glide_duration_s': 30.0}
        )
        session, messages = DropSession(settings, 0.0, 0), TickMessages('bench')
        wall_s, ticks = 0.0, 0
        start = time.process_time()
        while not session.finished:
            messages.fill(session.tick(wall_s), settings)
            ticks += 1
            wall_s += 1.0 / rate_hz
        return 1e6 * (time.process_time() - start) / ticks

    print('| rate | point mass us/tick | rigid body us/tick | rigid / point mass |')
    print('| --- | --- | --- | --- |')
    for rate in rates:
        point, rigid = (
            statistics.median(drop_us_per_tick(model, rate) for _ in range(repeats))
            for model in ('point_mass', 'rigid_body')
        )
        print(f'| {rate:.0f} Hz | {point:.1f} | {rigid:.1f} | {rigid / point:.2f} |')
    return 0


def median_of(runs: list, key: str) -> float:
    return statistics.median(run[key] for run in runs)


def orchestrate(options: argparse.Namespace) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from parafoil_sim.model.parameters import OpeningInputs

    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    duration_s = OpeningInputs().t_f2_s + 10.0  # the validation drop at real time
    bin_dir = Path(sys.executable).parent
    rates = [float(r) for r in options.rates.split(',')]
    kinds = [k for k in KINDS if k in options.kinds.split(',')]
    runs = {(kind, rate): [] for rate in rates for kind in kinds}
    for repeat in range(options.repeats):
        for rate in rates:
            for kind in kinds:
                run = measure(kind, rate, duration_s, bin_dir)
                runs[kind, rate].append(run)
                print(
                    f'  repeat {repeat + 1} {kind:11s} {rate:6.0f} Hz: {run["rate_hz"]:8.2f} Hz,'
                    f' gaps median {run["gap_median_ms"]:.3f} ms p99 {run["gap_p99_ms"]:.3f} ms,'
                    f' CPU {run["cpu_s"]:.2f} s',
                    flush=True,
                )
    print(
        f'\nopening_node vs bare rclpy publisher, {duration_s:.2f} s drop at real time, medians of'
        f' {options.repeats} repeats ({os.cpu_count()} cores, load {os.getloadavg()[0]:.2f})'
    )
    print(
        '| rate | publisher | achieved Hz | % of setpoint | gap median ms | gap p99 ms'
        ' | CPU s per drop |'
    )
    print('| --- | --- | --- | --- | --- | --- | --- |')
    summary = {}
    for rate in rates:
        for kind in kinds:
            r = runs[kind, rate]
            figures = {k: median_of(r, k) for k in ('rate_hz', 'gap_median_ms', 'gap_p99_ms')}
            figures['cpu_s'] = median_of(r, 'cpu_s')
            figures['cpu_ms_per_tick'] = statistics.median(
                1e3 * run['cpu_s'] / run['messages'] for run in r
            )
            if kind == 'node_guided':
                figures['guidance_cpu_s'] = median_of(r, 'guidance_cpu_s')
            summary[f'{kind}_{int(rate)}'] = figures
            print(
                f'| {rate:.0f} Hz | {kind} | {figures["rate_hz"]:.2f} |'
                f' {100 * figures["rate_hz"] / rate:.1f} | {figures["gap_median_ms"]:.3f} |'
                f' {figures["gap_p99_ms"]:.3f} | {figures["cpu_s"]:.2f} |'
            )
    report_targets(summary, rates)
    if options.json:
        Path(options.json).write_text(
            json.dumps({'summary': summary, 'runs': [r for v in runs.values() for r in v]})
        )
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=('orchestrator', 'bare', 'subscriber', 'ticks'))
    parser.add_argument('--ns', default=NS_PREFIX)
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--duration', type=float, default=11.49)
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--rates', default='100,1000')
    parser.add_argument('--executor', choices=('events', 'single'), default='events')
    parser.add_argument(
        '--kinds', default=','.join(KINDS), help='the publishers to run (default: all)'
    )
    parser.add_argument('--json', help='write every run and the summary to this file')
    options = parser.parse_args()
    if options.role == 'bare':
        return run_bare(options.ns, options.rate, options.duration, options.executor)
    if options.role == 'ticks':
        return run_ticks([float(r) for r in options.rates.split(',')], options.repeats)
    if options.role == 'subscriber':
        return run_subscriber(options.ns, timeout_s=options.duration + 60.0)
    return orchestrate(options)


if __name__ == '__main__':
    sys.exit(main())

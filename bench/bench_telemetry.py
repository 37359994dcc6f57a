"""Benchmark of the node's messages of a tick, and of recording them. Not a test.

Part 1, node vs floor. ``opening_node`` with ``publish_clock`` true publishes the messages of a
tick (``topics.TICK_TOPICS``: odometry, velocity, trajectory_angle, opening_force, imu,
riser_force, static_pressure, fix, fix_velocity, mag, brake_state; and /clock). The floor
is this file in ``--role bare``: an rclpy node on the same EventsExecutor and spin loop
whose steady-clock timer publishes the same message types (built once, stamp refreshed) and
nothing else, behind the same ``deploy`` service and
latched ``phase``. Each is timed by bench_node.py's subscriber process (odometry arrivals,
achieved rate, gap median and p99) and its CPU seconds per drop are read from /proc, for the
validation drop at real time, node and floor alternating in one run.

Part 2, recorder at 1 kHz. One node drop at 1000 Hz (the tick topics, phase and
/diagnostics) recorded by the installed ``recorder`` (its defaults, the whole contract) while
a bare raw subscriber (``--role raw``: the same topics, QoS depth, SingleThreadedExecutor loop,
raw callbacks and queue taking as the recorder, counting only) receives the same messages side
by side. Lossless: the file holds, for every tick topic, as many messages as the raw subscriber
counted and as many as odometry. Capacity: messages per CPU second of each subscriber over the
same drop; the ratio recorder / raw is what the recorder keeps of the floor.

``python bench/bench_telemetry.py [--repeats 3] [--rates 100,1000]``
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
import tempfile
import threading
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from bench_node import (  # noqa: E402
    cpu_seconds,
    report_targets,
    run_subscriber,
    stop_process,
    time_drop,
)

CAPACITY_TARGET = 0.8


def run_bare(namespace: str, rate_hz: float, duration_s: float) -> int:
    """The floor: a timer publishing the message types of a tick, nothing else."""
    import rclpy
    from rclpy.clock import Clock, ClockType
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    from parafoil_sim import topics

    published = (*topics.TICK_TOPICS, topics.CLOCK)

    class BarePublisher(Node):
        def __init__(self) -> None:
            super().__init__('bare_publisher', namespace=namespace)
            self.pubs = []
            for topic in published:
                cls = topic.message_class()
                qos = topics.qos_profile(topic.qos)
                self.pubs.append((self.create_publisher(cls, topic.name, qos), cls()))
            self.phase_pub = self.create_publisher(
                String, 'phase', topics.qos_profile(topics.PHASE.qos)
            )
            self.stamped = [m for _, m in self.pubs if hasattr(m, 'header')]
            self.create_service(Trigger, 'deploy', self.on_deploy)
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
            sec, nanosec = divmod(time.time_ns(), 1_000_000_000)
            for message in self.stamped:
                message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
            for publisher, message in self.pubs:
                publisher.publish(message)
            if time.monotonic() >= self.end:
                self.timer.cancel()
                self.phase_pub.publish(String(data='idle'))

    stop = threading.Event()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    node = BarePublisher()
    executor = EventsExecutor()
    executor.add_node(node)
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.1)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def run_raw(namespace: str, depth: int) -> int:
    """The recorder's floor: raw subscriptions to every recorded topic that only count."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    from parafoil_sim import topics

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node('bench_raw_subscriber', namespace=namespace)
    counts: dict[str, int] = {}

    def subscribe(topic) -> None:
        cls = topic.message_class()
        holder = []
        counts[topic.name] = 0

        def on_message(data: bytes, info: dict) -> None:
            counts[topic.name] += 1
            handle = holder[0].handle
            with handle:  # the recorder's path: take the queued rest
                for _ in range(256):
                    if handle.take_message(cls, True) is None:
                        return
                    counts[topic.name] += 1

        durability = (
            DurabilityPolicy.TRANSIENT_LOCAL
            if topic.qos.transient_local
            else DurabilityPolicy.VOLATILE
        )
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=durability,
        )
        holder.append(node.create_subscription(cls, topic.name, on_message, qos, raw=True))

    for topic in topics.recorded():
        subscribe(topic)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print('ready', flush=True)
    while not stop:
        executor.spin_once(timeout_sec=0.1)
    print('RECEIVED ' + json.dumps(counts), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def measure(kind: str, rate_hz: float, duration_s: float, bin_dir: Path) -> dict:
    """One drop of the node or the floor, timed by bench_node's subscriber process."""
    namespace = f'/bench_tel_{kind}_{int(rate_hz)}_{os.getpid()}'
    if kind == 'node':
        command = [str(bin_dir / 'opening_node'), '--ros-args', '-r', f'__ns:={namespace}']
        command += ['-p', f'update_rate_hz:={rate_hz}', '-p', 'publish_clock:=true']
    else:
        command = [sys.executable, __file__, '--role', 'bare', '--ns', namespace]
        command += ['--rate', str(rate_hz), '--duration', str(duration_s)]
    subscriber = [sys.executable, __file__, '--role', 'subscriber', '--ns', namespace]
    subscriber += ['--duration', str(duration_s)]
    return time_drop(kind, rate_hz, command, subscriber)


def record_drop(bin_dir: Path, workdir: Path, depth: int) -> dict:
    """One 1 kHz node drop recorded by the recorder and counted by the raw floor."""
    from mcap.reader import make_reader

    namespace = f'/bench_rec_{os.getpid()}_{time.monotonic_ns()}'
    out = workdir / namespace.strip('/')
    out.mkdir()
    ns = ['--ros-args', '-r', f'__ns:={namespace}']
    node = subprocess.Popen(
        [str(bin_dir / 'opening_node'), *ns, '-p', 'update_rate_hz:=1000.0'],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    log = open(out / 'recorder.log', 'w')
    recorder = subprocess.Popen(
        [str(bin_dir / 'recorder'), *ns, '-p', f'output_dir:={out}']
        + ['-p', f'history_depth:={depth}'],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    raw = subprocess.Popen(
        [sys.executable, __file__, '--role', 'raw', '--ns', namespace, '--depth', str(depth)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert raw.stdout.readline().strip() == 'ready'
        # the recorder says ready: once every topic it records has a matched publisher (it
        # logs one 'subscribed to N topics' line, which the count of such lines here missed)
        deadline = time.monotonic() + 30.0
        while not any(
            line.startswith('ready:') for line in (out / 'recorder.log').read_text().splitlines()
        ):
            if time.monotonic() > deadline:
                raise RuntimeError('the recorder did not subscribe to every topic')
            time.sleep(0.1)  # a poll of the log file
        time.sleep(1.0)  # the raw floor's subscriptions matched too
        cpu = {'recorder': cpu_seconds(recorder.pid), 'raw': cpu_seconds(raw.pid)}
        deploy = subprocess.run(
            [str(bin_dir / 'deploy'), '--node', f'{namespace}/parafoil_opening', '--wait']
            + ['--timeout-s', '60'],
            capture_output=True,
            text=True,
            timeout=120,
        )
        if deploy.returncode != 0:
            raise RuntimeError(f'deploy failed: {deploy.stderr.strip()}')
        time.sleep(1.0)  # the last messages in, both subscribers idle
        cpu = {
            'recorder': cpu_seconds(recorder.pid) - cpu['recorder'],
            'raw': cpu_seconds(raw.pid) - cpu['raw'],
        }
        stop_process(raw)
        stop_process(recorder)
    finally:
        for process in (raw, recorder, node):
            stop_process(process)
        log.close()
    received = json.loads(raw.stdout.read().split('RECEIVED ', 1)[1])
    (path,) = out.glob('*.mcap')
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    recorded_counts = {
        summary.channels[cid].topic.removeprefix(namespace + '/'): n
        for cid, n in summary.statistics.channel_message_counts.items()
    }
    from parafoil_sim.topics import TICK_TOPICS

    ticks = recorded_counts.get('odometry', 0)
    tick_counts = [recorded_counts.get(t.name, 0) for t in TICK_TOPICS]
    during = sum(v for k, v in received.items() if k != '/diagnostics')
    return {
        'recorded': recorded_counts,
        'received': received,
        'ticks': ticks,
        'lossless': all(n == ticks for n in tick_counts)
        and all(recorded_counts.get(t.name, 0) == received[t.name] for t in TICK_TOPICS),
        'messages': during,
        'recorder_cpu_s': cpu['recorder'],
        'raw_cpu_s': cpu['raw'],
        'capacity_ratio': cpu['raw'] / cpu['recorder'] if cpu['recorder'] > 0 else float('nan'),
    }


def orchestrate(options: argparse.Namespace) -> int:
    from parafoil_sim.model.parameters import OpeningInputs

    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    duration_s = OpeningInputs().t_f2_s + 10.0
    bin_dir = Path(sys.executable).parent
    rates = [] if options.skip_node else [float(r) for r in options.rates.split(',')]
    runs = {(k, r): [] for r in rates for k in ('node', 'bare')}
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(options.repeats):
            for rate in rates:
                for kind in ('node', 'bare'):
                    run = measure(kind, rate, duration_s, bin_dir)
                    runs[kind, rate].append(run)
                    print(
                        f'  repeat {repeat + 1} {kind:4s} {rate:6.0f} Hz:'
                        f' {run["rate_hz"]:8.2f} Hz, gap median {run["gap_median_ms"]:.3f} ms'
                        f' p99 {run["gap_p99_ms"]:.3f} ms, CPU {run["cpu_s"]:.2f} s',
                        flush=True,
                    )
            if not options.skip_recorder:
                record = record_drop(bin_dir, Path(tmp), depth=20000)
                records.append(record)
                if not record['lossless']:
                    print(f'    recorded {record["recorded"]}\n    raw floor {record["received"]}')
                print(
                    f'  repeat {repeat + 1} recorder 1000 Hz: {record["ticks"]} ticks,'
                    f' lossless {record["lossless"]}, CPU recorder {record["recorder_cpu_s"]:.2f}'
                    f' s vs raw floor {record["raw_cpu_s"]:.2f} s: capacity ratio'
                    f' {record["capacity_ratio"]:.2f}',
                    flush=True,
                )
    print(
        f'\nthe messages of a tick, node vs bare publisher, {duration_s:.2f} s drop at real time,'
        f' medians of {options.repeats} ({os.cpu_count()} cores, load'
        f' {os.getloadavg()[0]:.2f}, machine shared with other sessions)'
    )
    print('| rate | publisher | achieved Hz | % of setpoint | gap p99 ms | CPU s per drop |')
    print('| --- | --- | --- | --- | --- | --- |')
    summary = {}
    for rate in rates:
        for kind in ('node', 'bare'):
            r = runs[kind, rate]
            fig = {
                k: statistics.median(x[k] for x in r) for k in ('rate_hz', 'gap_p99_ms', 'cpu_s')
            }
            summary[f'{kind}_{int(rate)}'] = fig
            print(
                f'| {rate:.0f} Hz | {kind} | {fig["rate_hz"]:.2f} |'
                f' {100 * fig["rate_hz"] / rate:.1f} | {fig["gap_p99_ms"]:.3f} |'
                f' {fig["cpu_s"]:.2f} |'
            )
    report_targets(summary, rates)
    if records:
        ratio = statistics.median(r['capacity_ratio'] for r in records)
        lossless = all(r['lossless'] for r in records)
        print(
            f'  recorder at 1000 Hz: lossless in {sum(r["lossless"] for r in records)} of'
            f' {len(records)} drops ({"met" if lossless else "NOT met"}); capacity'
            f' {ratio:.2f} of the raw floor (need >= {CAPACITY_TARGET}:'
            f' {"met" if ratio >= CAPACITY_TARGET else "NOT met"})'
        )
    if options.json:
        Path(options.json).write_text(json.dumps({'summary': summary, 'records': records}))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=('orchestrator', 'bare', 'raw', 'subscriber'))
    parser.add_argument('--ns', default='/bench_tel')
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--duration', type=float, default=11.49)
    parser.add_argument('--depth', type=int, default=20000)
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--rates', default='100,1000')
    parser.add_argument('--skip-recorder', action='store_true')
    parser.add_argument('--skip-node', action='store_true', help='the recorder part only')
    parser.add_argument('--json', help='write the runs and the summary to this file')
    options = parser.parse_args()
    if options.role == 'bare':
        return run_bare(options.ns, options.rate, options.duration)
    if options.role == 'subscriber':
        return run_subscriber(options.ns, timeout_s=options.duration + 60.0)
    if options.role == 'raw':
        return run_raw(options.ns, options.depth)
    return orchestrate(options)


if __name__ == '__main__':
    sys.exit(main())

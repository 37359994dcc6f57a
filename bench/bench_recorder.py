"""Recorder throughput without loss, against a bare raw subscriber that writes nothing (the floor).

Each trial starts a subscriber process (the installed ``recorder``, or a bare rclpy raw
subscriber with the same QoS, executor loop and callback signature that only counts), then a
publisher process that publishes ``rate x duration`` std_msgs/Float64 messages on one topic at
that rate (1 ms batches, reliable, synchronous publication so the publisher is not the limit).
A trial is lossless when the subscriber got every message. For each subscriber the highest
lossless rate is found by geometric bisection; the two searches advance in turns, so both see
the same machine load, and the whole comparison is repeated. Printed: each repeat's rates and
ratio, then medians.

``python bench/bench_recorder.py [--repeats 3] [--iterations 5] [--duration 1.5]``
"""

import argparse
import os
from pathlib import Path
import random
import signal
import statistics
import struct
import subprocess
import sys
import tempfile
import time

TOPIC = 'bench_velocity'
LOW, HIGH = 4000.0, 64000.0


def publisher(rate: float, count: int) -> int:
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    rclpy.init()
    node = Node('bench_publisher')
    pub = node.create_publisher(
        Float64, TOPIC, QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    )
    deadline = time.monotonic() + 15
    while pub.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            print('NOSUB', flush=True)
            return 1
        time.sleep(0.02)
    time.sleep(0.3)
    # Pre-serialised CDR (encapsulation header, then the float64): publishing bytes skips the
    # Python to C message conversion, so one publisher can outpace the subscribers.
    header = b'\x00\x01\x00\x00'
    pack = struct.Struct('<d').pack
    start = time.monotonic()
    sent = retries = 0
    while sent < count:
        due = min(count, int((time.monotonic() - start) * rate) + 1)
        while sent < due:
            data = header + pack(float(sent))
            while True:
                try:
                    pub.publish(data)
                    break
                except RuntimeError:  # the writer could not take it yet: back off, retry
                    retries += 1
                    time.sleep(0.0005)
            sent += 1
        time.sleep(0.001)
    elapsed = time.monotonic() - start
    print(f'ACHIEVED {sent / elapsed:.0f} {retries}', flush=True)
    time.sleep(0.3)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def bare(depth: int, drain: bool) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node('bench_bare_subscriber')
    count = [0]

    subscription = []

    def on_message(data: bytes, info: dict) -> None:
        count[0] += 1
        if drain:  # the recorder's receive path: take the queued rest in the callback
            handle = subscription[0].handle
            with handle:
                for _ in range(256):
                    if handle.take_message(Float64, True) is None:
                        return
                    count[0] += 1

    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    subscription.append(node.create_subscription(Float64, TOPIC, on_message, qos, raw=True))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stop:
        executor.spin_once(timeout_sec=0.1)
    print(f'RECEIVED {count[0]}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def recorded_count(directory: Path) -> int:
    from mcap.reader import make_reader

    files = list(directory.glob('*.mcap'))
    if len(files) != 1:
        return -1
    with open(files[0], 'rb') as f:
        summary = make_reader(f).get_summary()
    return summary.statistics.message_count if summary and summary.statistics else -1


def trial(
    kind: str, rate: float, duration: float, workdir: Path, depth: int
) -> tuple[bool, float]:
    count = int(rate * duration)
    out = workdir / f'{kind}_{rate:.0f}_{time.monotonic_ns()}'
    out.mkdir()
    if kind == 'recorder':
        cmd = [
            os.path.join(os.path.dirname(sys.executable), 'recorder'),
            '--ros-args',
            '-p',
            f'output_dir:={out}',
            '-p',
            f'topics:=[{TOPIC}]',
            '-p',
            'types:=[std_msgs/msg/Float64]',
            '-p',
            f'history_depth:={depth}',
        ]
    else:
        cmd = [sys.executable, __file__, '--role', kind, '--depth', str(depth)]
    sub_log = open(out / 'subscriber.log', 'w')
    sub = subprocess.Popen(cmd, stdout=sub_log, stderr=subprocess.STDOUT)
    try:
        env = dict(os.environ, RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')
        pub = subprocess.run(
            [sys.executable, __file__, '--role', 'publisher', '--rate', str(rate)]
            + ['--count', str(count)],
            capture_output=True,
            text=True,
            timeout=60,
            env=env,
        )
        achieved = next(
            (float(line.split()[1]) for line in pub.stdout.splitlines() if 'ACHIEVED' in line),
            0.0,
        )  # 0: the publisher did not run to the end
        time.sleep(0.5)  # let the subscriber drain its queue (at most depth messages)
        sub.send_signal(signal.SIGINT)
        sub.wait(timeout=20)
    finally:
        if sub.poll() is None:
            sub.kill()
            sub.wait(timeout=10)
        sub_log.close()
    if kind == 'recorder':
        got = recorded_count(out)
    else:
        text = (out / 'subscriber.log').read_text()
        got = next((int(line.split()[1]) for line in text.splitlines() if 'RECEIVED' in line), -1)
    return got == count, achieved


class Search:
    """Geometric bisection for one subscriber kind's highest lossless rate in [LOW, HIGH].

    A lossless trial counts at the rate the publisher achieved; ``limited`` tells whether the
    publisher fell short of the asked rate there (the subscriber may then be faster).
    """

    def __init__(self, kind: str) -> None:
        self.kind, self.lo, self.hi, self.limited = kind, LOW, HIGH, False

    def step(self, args: argparse.Namespace, workdir: Path) -> None:
        if self.limited:
            return
        rate = (self.lo * self.hi) ** 0.5
        for _ in range(2):  # a trial whose publisher never ran says nothing: run it again
            ok, achieved = trial(self.kind, rate, args.duration, workdir, args.depth)
            if achieved > 0:
                break
        print(
            f'  {self.kind:8s} {rate:8.0f} msg/s (publisher achieved {achieved:8.0f}): '
            f'{"lossless" if ok else "LOSS"}',
            flush=True,
        )
        if ok:
            self.lo = max(self.lo, min(rate, achieved))
            self.limited = achieved < 0.97 * rate
        else:
            self.hi = rate


def orchestrate(args: argparse.Namespace) -> int:
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    os.environ['ROS_DOMAIN_ID'] = os.environ.get(
        'BENCH_ROS_DOMAIN_ID', str(random.SystemRandom().randint(141, 230))
    )
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    print(
        f'recorder vs bare raw subscriber: highest lossless rate, one Float64 topic, '
        f'{args.duration:g} s per trial, queue depth {args.depth}, {args.repeats} repeats, '
        f'domain {os.environ["ROS_DOMAIN_ID"]}, {os.cpu_count()} CPUs',
        flush=True,
    )
    rows = []
    with tempfile.TemporaryDirectory(prefix='bench_recorder_') as tmp:
        for repeat in range(args.repeats):
            order = ['bare', 'recorder'] if repeat % 2 == 0 else ['recorder', 'bare']
            order += ['naive'] if args.naive else []
            # The searches advance in turns, so that both see the same machine load.
            searches = [Search(kind) for kind in order]
            for _ in range(args.iterations):
                for search in searches:
                    search.step(args, Path(tmp))
            found = {s.kind: s.lo for s in searches}
            limited = [s.kind for s in searches if s.limited]
            rows.append((found['bare'], found['recorder']))
            naive = f', naive subscriber {found["naive"]:.0f} msg/s' if args.naive else ''
            print(
                f'repeat {repeat + 1}: bare {found["bare"]:.0f} msg/s, recorder '
                f'{found["recorder"]:.0f} msg/s, ratio {found["recorder"] / found["bare"]:.2f}'
                f'{naive}' + (f' (publisher-limited: {", ".join(limited)})' if limited else ''),
                flush=True,
            )
    bare_median = statistics.median(r[0] for r in rows)
    recorder_median = statistics.median(r[1] for r in rows)
    ratio_median = statistics.median(r[1] / r[0] for r in rows)
    print(
        f'median lossless throughput: bare {bare_median:.0f} msg/s, recorder '
        f'{recorder_median:.0f} msg/s; median of the per-repeat ratios {ratio_median:.2f} '
        f'(target >= 0.80)',
        flush=True,
    )
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=['bare', 'naive', 'publisher'], help=argparse.SUPPRESS)
    parser.add_argument('--rate', type=float, default=1000.0, help=argparse.SUPPRESS)
    parser.add_argument('--count', type=int, default=1000, help=argparse.SUPPRESS)
    parser.add_argument('--depth', type=int, default=1000, help='subscription queue depth')
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--iterations', type=int, default=5, help='bisection steps per search')
    parser.add_argument('--duration', type=float, default=1.5, help='seconds per trial')
    parser.add_argument(
        '--naive',
        action='store_true',
        help='also measure a bare subscriber with one executor callback per message',
    )
    args = parser.parse_args()
    if args.role == 'publisher':
        return publisher(args.rate, args.count)
    if args.role in ('bare', 'naive'):
        return bare(args.depth, drain=args.role == 'bare')
    return orchestrate(args)


if __name__ == '__main__':
    sys.exit(main())

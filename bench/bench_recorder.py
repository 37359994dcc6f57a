"""Recorder throughput without loss, against a bare raw subscriber that writes nothing (the floor).

Each trial starts a subscriber process (the installed ``recorder``, or a bare rclpy raw
subscriber with the same QoS, executor loop, callback signature and queue taking, that only
counts), then a publisher process that sends ``--messages`` std_msgs/Float64 messages on one
topic at ``--rate`` in bursts of ``--burst`` (pre-serialised CDR, reliable, synchronous
publication). The queues are deeper than the whole trial, so nothing may be lost, and the trial
checks that nothing was: the subscriber got every message (the recorder's file holds every
message). Measured from the publisher's start until the subscriber has drained its queue (its
CPU time stops growing):

- throughput: messages / wall time, the rate sustained with no loss (the asked rate if the
  subscriber keeps up, less if the publisher or the subscriber falls behind);
- capacity: messages / subscriber CPU time, the rate at which one free core records without
  loss. Bursts give both subscribers the same batches (one wake-up, then the burst taken from
  the queue), so the two capacities differ by the cost of writing, not by how the messages
  happened to be batched; a flood would batch the slower subscriber more and flatter it.

The two kinds alternate, each in its own process, for ``--repeats`` repeats; printed are each
repeat's figures and the recorder / floor ratios of the same repeat, then medians.

Then, with ``--kills`` repeats (the timings the recorder tests do not assert): the time from
the recorder's start to its ``ready:`` line, with a 1000 Hz publisher already up; and the data
a SIGKILL costs, in seconds: a publisher sends its wall clock as the value of every message,
the recorder is killed at a random moment 1 to 2 s after ``ready:``, the file is recovered,
and the loss is the kill time minus the last recovered value (against ``flush_period_s``).

``python bench/bench_recorder.py [--repeats 5] [--messages 30000] [--rate 10000] [--burst 256]
[--kills 5]``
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
TICKS = os.sysconf('SC_CLK_TCK')


def publisher(count: int, rate: float, burst: int) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    rclpy.init()
    node = Node('bench_publisher')
    pub = node.create_publisher(
        Float64, TOPIC, QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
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
    print('START', flush=True)
    start = time.monotonic()
    retries = 0
    for i in range(count):
        if i % burst == 0:
            delay = start + i / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        data = header + pack(float(i))
        while True:
            try:
                pub.publish(data)
                break
            except RuntimeError:  # the writer could not take it yet: back off, retry
                retries += 1
                time.sleep(0.0005)
    elapsed = time.monotonic() - start
    print(f'SENT {count / elapsed:.0f} {retries}', flush=True)
    pub.wait_for_all_acked(Duration(seconds=20))  # repairs of lost packets, before leaving
    node.destroy_node()
    rclpy.shutdown()
    return 0


def clock_publisher(rate: float) -> int:
    """Publish the wall clock (s since the epoch) at ``rate`` until SIGTERM."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node('bench_clock_publisher')
    pub = node.create_publisher(
        Float64, TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    )
    message, period, target = Float64(), 1.0 / rate, time.monotonic()
    while not stop:
        target = max(target + period, time.monotonic())
        delay = target - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        message.data = time.time()
        pub.publish(message)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def kill_trial(workdir: Path, flush_period_s: float) -> dict:
    """Recorder start to ``ready:``, and the seconds of data a SIGKILL costs."""
    out = workdir / f'kill_{time.monotonic_ns()}'
    out.mkdir()
    recorder_bin = os.path.join(os.path.dirname(sys.executable), 'recorder')
    env = dict(os.environ, RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')
    pub = subprocess.Popen(
        [sys.executable, __file__, '--role', 'clock', '--rate', '1000'], env=env
    )
    try:
        time.sleep(1.0)  # the publisher up first, as a node already running
        started = time.monotonic()
        rec = subprocess.Popen(
            [recorder_bin, '--ros-args', '-p', f'output_dir:={out}']
            + ['-p', f'topics:=[{TOPIC}]', '-p', 'types:=[std_msgs/msg/Float64]']
            + ['-p', f'flush_period_s:={flush_period_s}'],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        for line in rec.stdout:
            if line.startswith('ready:'):
                break
        ready_s = time.monotonic() - started
        time.sleep(random.uniform(1.0, 2.0))
        killed = time.time()
        rec.kill()
        rec.wait(timeout=10)
    finally:
        pub.send_signal(signal.SIGTERM)
        pub.wait(timeout=10)
    cut = next(out.glob('*.mcap'))
    fixed = out / 'recovered.mcap'
    subprocess.run(
        [recorder_bin, '--recover', str(cut), str(fixed)], check=True, capture_output=True
    )
    from mcap.reader import make_reader

    last = 0.0
    with open(fixed, 'rb') as f:
        for _, _, message in make_reader(f).iter_messages():
            last = max(last, struct.unpack_from('<d', message.data, 4)[0])
    return {'ready_s': ready_s, 'lost_s': killed - last}


def bare(depth: int) -> int:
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
        # the recorder's receive path: take the queued rest in the callback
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


def cpu_seconds(pid: int) -> float:
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS  # utime + stime


def recorded_count(directory: Path) -> int:
    from mcap.reader import make_reader

    files = list(directory.glob('*.mcap'))
    if len(files) != 1:
        return -1
    with open(files[0], 'rb') as f:
        summary = make_reader(f).get_summary()
    return summary.statistics.message_count if summary and summary.statistics else -1


def trial(kind: str, args: argparse.Namespace, workdir: Path) -> dict:
    count = args.messages
    out = workdir / f'{kind}_{time.monotonic_ns()}'
    out.mkdir()
    depth = 2 * count
    if kind == 'recorder':
        cmd = [os.path.join(os.path.dirname(sys.executable), 'recorder'), '--ros-args']
        for param in (
            f'output_dir:={out}',
            f'topics:=[{TOPIC}]',
            'types:=[std_msgs/msg/Float64]',
            f'history_depth:={depth}',
        ):
            cmd += ['-p', param]
    else:
        cmd = [sys.executable, __file__, '--role', 'bare', '--depth', str(depth)]
    env = dict(os.environ, RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')
    with open(out / 'subscriber.log', 'w') as log:
        sub = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        pub = subprocess.Popen(
            [sys.executable, __file__, '--role', 'publisher', '--messages', str(count)]
            + ['--rate', str(args.rate), '--burst', str(args.burst)],
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        try:
            line = pub.stdout.readline()
            if not line.startswith('START'):
                raise RuntimeError(f'publisher did not start: {line!r}')
            t0, cpu0 = time.monotonic(), cpu_seconds(sub.pid)
            sent_line = pub.stdout.readline()
            pub.wait(timeout=60)
            # Drained when the subscriber's CPU time stops growing (it idles between flushes).
            last, t_end, still = cpu_seconds(sub.pid), time.monotonic(), 0
            while still < 4:
                time.sleep(0.05)
                now = cpu_seconds(sub.pid)
                if now - last > 0.011:
                    last, t_end, still = now, time.monotonic(), 0
                else:
                    still += 1
            busy = last - cpu0
            sub.send_signal(signal.SIGINT)
            sub.wait(timeout=20)
        finally:
            for proc in (sub, pub):
                if proc.poll() is None:
                    proc.kill()
                    proc.wait(timeout=10)
    if kind == 'recorder':
        got = recorded_count(out)
    else:
        text = (out / 'subscriber.log').read_text()
        got = next((int(x.split()[1]) for x in text.splitlines() if 'RECEIVED' in x), -1)
    return {
        'lossless': got == count,
        'received': got,
        'throughput': count / (t_end - t0),
        'capacity': count / busy if busy > 0 else float('nan'),
        'publisher': float(sent_line.split()[1]) if sent_line.startswith('SENT') else 0.0,
    }


def orchestrate(args: argparse.Namespace) -> int:
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    os.environ['ROS_DOMAIN_ID'] = os.environ.get(
        'BENCH_ROS_DOMAIN_ID', str(random.SystemRandom().randint(141, 230))
    )
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    print(
        f'recorder vs bare raw subscriber (the floor): {args.messages} Float64 messages on one '
        f'topic at {args.rate:.0f} msg/s in bursts of {args.burst}; {args.repeats} repeats; '
        f'{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}',
        flush=True,
    )
    rows = []
    with tempfile.TemporaryDirectory(prefix='bench_recorder_') as tmp:
        for repeat in range(args.repeats):
            order = ['bare', 'recorder'] if repeat % 2 == 0 else ['recorder', 'bare']
            result = {kind: trial(kind, args, Path(tmp)) for kind in order}
            bare, rec = result['bare'], result['recorder']
            rows.append(result)
            throughput_ratio = rec['throughput'] / bare['throughput']
            print(
                f'repeat {repeat + 1}: throughput bare {bare["throughput"]:7.0f}, recorder '
                f'{rec["throughput"]:7.0f} msg/s (ratio {throughput_ratio:.2f});'
                f' capacity bare {bare["capacity"]:7.0f}, recorder {rec["capacity"]:7.0f} '
                f'msg/CPU-s (ratio {rec["capacity"] / bare["capacity"]:.2f}); publisher '
                f'{min(bare["publisher"], rec["publisher"]):.0f} msg/s; lossless: '
                f'bare {bare["lossless"]}, recorder {rec["lossless"]} '
                f'({rec["received"]}/{args.messages})',
                flush=True,
            )
    for key, unit in (('throughput', 'msg/s'), ('capacity', 'msg/CPU-s')) if rows else ():
        b = statistics.median(r['bare'][key] for r in rows)
        r_ = statistics.median(r['recorder'][key] for r in rows)
        ratio = statistics.median(r['recorder'][key] / r['bare'][key] for r in rows)
        print(
            f'median {key}: bare {b:.0f} {unit}, recorder {r_:.0f} {unit}; median of the '
            f'same-repeat ratios {ratio:.2f} (target >= 0.80)',
            flush=True,
        )
    if args.kills:
        flush_period_s = 0.5
        with tempfile.TemporaryDirectory(prefix='bench_recorder_') as tmp:
            kills = []
            for n in range(args.kills):
                kills.append(kill_trial(Path(tmp), flush_period_s))
                print(
                    f'kill {n + 1}: ready: {kills[-1]["ready_s"]:.2f} s after the recorder '
                    f'started; SIGKILL cost {kills[-1]["lost_s"]:.3f} s of data',
                    flush=True,
                )
        ready = [k['ready_s'] for k in kills]
        lost = [k['lost_s'] for k in kills]
        print(
            f'start to ready: median {statistics.median(ready):.2f} s, max {max(ready):.2f} s; '
            f'data lost at SIGKILL: median {statistics.median(lost):.3f} s, max '
            f'{max(lost):.3f} s (flush_period_s {flush_period_s} s)',
            flush=True,
        )
    lossless = all(r['bare']['lossless'] and r['recorder']['lossless'] for r in rows)
    if rows:
        print(f'every trial lossless: {lossless}', flush=True)
    if not lossless:  # reported, not fatal: `make bench` goes on to the other benchmarks
        print('WARNING: a trial lost messages; its figures are not "without loss"', flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=['bare', 'publisher', 'clock'], help=argparse.SUPPRESS)
    parser.add_argument('--depth', type=int, default=1000, help=argparse.SUPPRESS)
    parser.add_argument('--messages', type=int, default=30000, help='messages per trial')
    parser.add_argument('--rate', type=float, default=10000.0, help='publishing rate, msg/s')
    parser.add_argument('--burst', type=int, default=256, help='messages per burst')
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--kills', type=int, default=5, help='SIGKILL trials (0: none)')
    args = parser.parse_args()
    if args.role == 'publisher':
        return publisher(args.messages, args.rate, args.burst)
    if args.role == 'clock':
        return clock_publisher(args.rate)
    if args.role == 'bare':
        return bare(args.depth)
    return orchestrate(args)


if __name__ == '__main__':
    sys.exit(main())

"""Brake commands against ``opening_node``: the cost of one, the flood it withstands. Not a test.

Two parts (issue 28, items 1 and 2):

- ``--part cost``: in this process, an :class:`~parafoil_sim.node.opening_node.OpeningNode`
  (``guard=False``: no prediction worker, discovery off) has its brake-command callback called
  ``--calls`` times with each kind of message (``valid`` [0.2, 0.3], ``nan`` [nan, 0.5],
  ``short`` [0.5], ``range`` [1.5, 0], ``long`` 10 000 elements), at the default log level and
  at ``--log-level fatal``. It prints the mean cost of a call in microseconds, and beside it
  the cost of rclpy's conversion of the same message from its serialized form (what the
  executor does before the callback; not the node's to change).
- ``--part flood``: the installed ``opening_node`` (``-p update_rate_hz:=R``, a long glide),
  one drop per flood; ``--processes`` copies of test/brake_flood.py send ``--kinds`` at
  ``--rates`` (total, commands a second) for ``--duration-s`` once the drop is gliding. It
  prints, per rate, what the sources achieved, the lowest and median ``achieved_rate_hz`` of
  /diagnostics over the flood, the time ``abort`` took to answer when called in the middle of
  the flood, the node's RSS before and after, and the counts the node reports against the
  counts sent.

Run: ``.venv/bin/python bench/bench_brake_flood.py --part cost`` and ``.venv/bin/python
bench/bench_brake_flood.py --part flood --update-rate-hz 100 --rates 5000,20000,40000``.
"""

import argparse
import json
import math
import os
from pathlib import Path
import random
import signal
import statistics
import subprocess
import sys
import time

FLOOD_SOURCE = Path(__file__).resolve().parents[1] / 'test' / 'brake_flood.py'
KINDS = {
    'valid': [0.2, 0.3],
    'nan': [math.nan, 0.5],
    'short': [0.5],
    'range': [1.5, 0.0],
    'long': [0.5] * 10_000,
}


def cost(calls: int, level: str) -> dict:
    """Mean microseconds per callback, per kind, at log level ``level``."""
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Float64MultiArray

    from parafoil_sim.node.opening_node import OpeningNode
    from parafoil_sim.ros_compat import isolate_from_graph, ros_context

    isolate_from_graph()
    result = {}
    argv = ['bench', '--ros-args', '--log-level', level, '--disable-rosout-logs']
    with ros_context(argv):
        node = OpeningNode(guard=False)
        try:
            for kind, data in KINDS.items():
                message = Float64MultiArray(data=data)
                callback = node._on_brake_command
                start = time.perf_counter()
                for _ in range(calls):
                    callback(message)
                callback_us = (time.perf_counter() - start) / calls * 1e6
                raw = serialize_message(message)
                start = time.perf_counter()
                for _ in range(calls):
                    deserialize_message(raw, Float64MultiArray)
                convert_us = (time.perf_counter() - start) / calls * 1e6
                result[kind] = {'callback_us': callback_us, 'conversion_us': convert_us}
        finally:
            node.destroy_node()
    return result


def run_cost(options: argparse.Namespace) -> int:
    # each level in its own process: rclpy's logging level is per process
    for level in ('info', 'fatal'):
        out = subprocess.run(
            [sys.executable, __file__, '--part', 'cost-one', '--level', level,
             '--calls', str(options.calls)],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        table = json.loads(out.stdout.strip().splitlines()[-1])
        print(f'log level {level}: mean cost of one call, us ({options.calls} calls each)')
        for kind, row in table.items():
            print(
                f'  {kind:6s} callback {row["callback_us"]:8.2f}'
                f'   (rclpy conversion {row["conversion_us"]:7.2f})'
            )
    return 0


def rss_kb(pid: int) -> int:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise RuntimeError('no VmRSS')


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process so far."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def diagnostic(message, key: str) -> str:
    for status in message.status:
        if status.hardware_id == 'parafoil_opening':
            for kv in status.values:
                if kv.key == key:
                    return kv.value
    return ''


def flood_once(options, rate_hz: float, bin_dir: str, log_dir: Path) -> dict:
    """One drop of the node with one flood at ``rate_hz``; returns the figures."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    from parafoil_sim import topics

    ns = f'/flood{os.getpid()}_{int(rate_hz)}'
    err = open(log_dir / f'node_{int(rate_hz)}.log', 'w')
    node = subprocess.Popen(
        [os.path.join(bin_dir, 'opening_node'), '--ros-args', '-r', f'__ns:={ns}',
         '-p', f'update_rate_hz:={options.update_rate_hz}', '-p', 'glide_duration_s:=300.0',
         '-p', 'deploy_altitude_m:=3000.0'],
        stdout=err, stderr=err,
    )  # fmt: skip
    rclpy.init()
    graph = rclpy.create_node(f'flood_bench_{os.getpid()}')
    executor = SingleThreadedExecutor()
    executor.add_node(graph)
    diagnostics: list = []
    phases: list = []
    graph.create_subscription(
        topics.DIAGNOSTICS.message_class(),
        '/diagnostics',
        lambda m: diagnostics.append((time.monotonic(), m)),
        topics.qos_profile(topics.DIAGNOSTICS.qos),
    )
    graph.create_subscription(
        topics.PHASE.message_class(),
        f'{ns}/phase',
        lambda m: phases.append(m.data),
        topics.qos_profile(topics.PHASE.qos),
    )
    sources = []

    def spin_until(done, timeout_s):
        end = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > end:
                return False
            executor.spin_once(timeout_sec=0.01)
        return True

    def call(name):
        client = graph.create_client(Trigger, f'{ns}/{name}')
        assert client.wait_for_service(timeout_sec=30.0), name
        start = time.monotonic()
        future = client.call_async(Trigger.Request())
        executor.spin_until_future_complete(future, timeout_sec=30.0)
        graph.destroy_client(client)
        return future.result(), time.monotonic() - start

    def mine():
        return [(t, m) for t, m in diagnostics if diagnostic(m, 'phase')]

    try:
        assert spin_until(lambda: 'ready:' in (log_dir / f'node_{int(rate_hz)}.log').read_text(),
                          120.0)  # fmt: skip
        reply, _ = call('deploy')
        assert reply.success, reply.message
        assert spin_until(lambda: 'gliding' in phases, 60.0), phases
        spin_until(lambda: len(mine()) >= 2, 5.0)
        rss_before = rss_kb(node.pid)
        for _ in range(options.processes):
            sources.append(subprocess.Popen(
                [sys.executable, str(FLOOD_SOURCE), '--ns', ns,
                 '--rate', str(rate_hz / options.processes), '--duration-s',
                 str(options.duration_s), '--kinds', options.kinds],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            ))  # fmt: skip
        for source in sources:
            assert source.stdout.readline().strip() == 'MATCHED'
        before = mine()[-1][1]
        cpu_before = cpu_seconds(node.pid)
        start = time.monotonic()
        for source in sources:
            source.stdin.write('go\n')
            source.stdin.flush()
        spin_until(lambda: time.monotonic() - start > options.duration_s / 2, 60.0)
        abort_reply, abort_s = call('abort')
        # the drop was aborted mid-flood: a second drop carries the rest of it
        reply, _ = call('deploy')
        mid = time.monotonic()
        spin_until(lambda: all(s.poll() is not None for s in sources), 60.0 + options.duration_s)
        flood_end = time.monotonic()
        cpu_flood = cpu_seconds(node.pid) - cpu_before
        results = [json.loads(s.stdout.read().strip().splitlines()[-1]) for s in sources]
        # counts settle within two diagnostics periods once the sources are done
        spin_until(lambda: len([d for d in mine() if d[0] > flood_end + 1.5]) >= 1, 10.0)
        after = mine()[-1][1]
        rates = [
            float(diagnostic(m, 'achieved_rate_hz'))
            for t, m in mine()
            if (start + 1.2 < t < start + options.duration_s / 2 - 0.1)
            or (mid + 1.6 < t < flood_end)
        ]
        rss_peak = rss_kb(node.pid)
        call('abort')
        spin_until(lambda: False, 2.0)
        rss_after = rss_kb(node.pid)
        sent: dict = {}
        for r in results:
            for kind, count in r['sent'].items():
                sent[kind] = sent.get(kind, 0) + count
        keys = ('brake_commands_accepted', 'brake_commands_ignored')
        counted = {k: int(diagnostic(after, k)) - int(diagnostic(before, k) or 0) for k in keys}
        return {
            'rate_asked_hz': rate_hz,
            'rate_sent_hz': sum(r['rate_hz'] for r in results),
            'sent': sent,
            'counted': counted,
            'tick_rate_min_hz': min(rates) if rates else math.nan,
            'tick_rate_median_hz': statistics.median(rates) if rates else math.nan,
            'node_cpu_fraction': cpu_flood / (flood_end - start),
            'abort_s': abort_s,
            'abort_ok': abort_reply.success,
            'rss_before_mb': rss_before / 1024,
            'rss_peak_mb': rss_peak / 1024,
            'rss_after_mb': rss_after / 1024,
        }
    finally:
        for source in sources:
            source.kill()
        graph.destroy_node()
        rclpy.shutdown()
        node.send_signal(signal.SIGINT)
        node.wait(timeout=30)


def run_flood(options: argparse.Namespace) -> int:
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 232)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    log_dir = Path(f'/tmp/bench_brake_flood_{os.getpid()}')
    log_dir.mkdir()
    rows = []
    for rate in options.rates.split(','):
        row = flood_once(options, float(rate), options.bin, log_dir)
        rows.append(row)
        print(json.dumps(row), flush=True)
    print(
        f'update_rate_hz {options.update_rate_hz}, kinds {options.kinds}, '
        f'{options.processes} source processes, {options.duration_s} s each'
    )
    print('asked/s  sent/s  tick min  median  node CPU  abort_s  RSS before/peak/after MB'
          '  counted/sent')  # fmt: skip
    for r in rows:
        sent = sum(r['sent'].values())
        counted = sum(r['counted'].values())
        print(
            f'{r["rate_asked_hz"]:7.0f} {r["rate_sent_hz"]:7.0f} {r["tick_rate_min_hz"]:8.1f}'
            f' {r["tick_rate_median_hz"]:7.1f} {r["node_cpu_fraction"]:8.2f} {r["abort_s"]:8.3f}'
            f'   {r["rss_before_mb"]:6.1f} {r["rss_peak_mb"]:6.1f} {r["rss_after_mb"]:6.1f}'
            f'        {counted}/{sent}'
        )
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--part', choices=('cost', 'cost-one', 'flood'), required=True)
    parser.add_argument('--calls', type=int, default=20_000)
    parser.add_argument('--level', default='info')
    parser.add_argument('--update-rate-hz', type=float, default=100.0)
    parser.add_argument('--rates', default='5000,20000')
    parser.add_argument('--processes', type=int, default=2)
    parser.add_argument('--duration-s', type=float, default=10.0)
    parser.add_argument('--kinds', default='nan,short,long')
    parser.add_argument('--bin', default=os.path.dirname(sys.executable))
    options = parser.parse_args()
    if options.part == 'cost-one':
        print(json.dumps(cost(options.calls, options.level)))
        return 0
    if options.part == 'cost':
        return run_cost(options)
    return run_flood(options)


if __name__ == '__main__':
    sys.exit(main())

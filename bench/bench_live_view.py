"""The node's rate and the recorder, without and with live_view serving two clients.

One installed ``opening_node`` runs throughout; each trial starts the installed ``recorder``
(and, for ``with``, the installed ``live_view`` and two clients: test/live_client/client.js,
Foxglove's protocol client decoding every message, and the same client stuck: it subscribes
and never reads its socket again), deploys the validation case at ``--rate`` Hz and real time
(``deploy --wait``), stops everything and reads the recording. The kinds alternate, each
``--repeats`` times, at each rate. Printed per trial and as medians:

- ticks: odometry messages in the recording; rate: ticks / wall time of the drop (its
  simulated time, since the node's clock follows the wall), against ``update_rate_hz``;
- achieved: the median ``achieved_rate_hz`` of the node's own /diagnostics during the drop;
- recorded: whether the recording holds one message of every tick topic per tick;
- for ``with``: what the reading client decoded (all ticks?), what the stuck one read, the
  peak resident memory of live_view (VmHWM: bounded, since the SDK queues at most
  ``client_backlog_messages`` per client) and its CPU seconds;
- ``idle``, between the two: live_view with no client, which tells the cost of its DDS
  subscriptions (the floor of any rclpy subscriber) from that of the clients.

Then the SDK's bound on its own (``--flood`` messages, no ROS): a :class:`LiveServer` in this
process with one std_msgs/String channel, a stuck client subscribed, and ``--flood`` messages
of 1 kB logged as fast as this process can: the time per ``forward`` call (median, largest)
and this process's resident memory before and after, with no client and with the stuck one.

``python bench/bench_live_view.py [--rates 100,1000] [--repeats 3] [--glide-s 5]
[--flood 200000]``
(``make bench`` installs the Node.js clients first.)
"""

import argparse
import json
import os
from pathlib import Path
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / 'test' / 'live_client' / 'client.js'
NS = '/bench_live'
TICK_TOPICS = [
    'odometry',
    'velocity',
    'trajectory_angle',
    'opening_force',
    'imu',
    'riser_force',
    'static_pressure',
    'fix',
]
TICKS = os.sysconf('SC_CLK_TCK')
#: without: node and recorder; idle: and live_view, no client; with: and its two clients.
KINDS = ('without', 'idle', 'with')


def wait_for(condition, timeout_s: float, what: str):
    end = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > end:
            raise RuntimeError(f'timed out waiting for {what}')
        time.sleep(0.02)


def spawn(cmd: list[str], log: Path) -> subprocess.Popen:
    with open(log, 'wb') as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.PIPE)


def stop(process: subprocess.Popen, sig: int = signal.SIGINT) -> None:
    if process.poll() is None:
        process.send_signal(sig)
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def cpu_s(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def peak_rss_mb(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def events(log: Path, kind: str) -> list[dict]:
    lines = [line for line in log.read_text(errors='replace').splitlines() if line.startswith('{')]
    return [e for e in map(json.loads, lines) if e['event'] == kind]


def read_recording(directory: Path) -> dict:
    (path,) = directory.glob('*.mcap')
    counts = {name: 0 for name in TICK_TOPICS}
    stamps, achieved = [], []
    from mcap_ros2.decoder import DecoderFactory

    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, message in reader.iter_decoded_messages():
            name = channel.topic.rsplit('/', 1)[-1]
            if name in counts:
                counts[name] += 1
            if name == 'odometry':
                stamps.append(message.header.stamp.sec + message.header.stamp.nanosec * 1e-9)
            if channel.topic == '/diagnostics':
                values = {kv.key: kv.value for kv in message.status[0].values}
                if values.get('phase') not in ('idle', 'landed', 'aborted'):
                    achieved.append(float(values['achieved_rate_hz']))
    return {'counts': counts, 'span_s': stamps[-1] - stamps[0], 'achieved': achieved}


def trial(kind: str, rate_hz: float, glide_s: float, bin_dir: Path, work: Path) -> dict:
    out = work / f'{kind}_{rate_hz:g}_{time.monotonic_ns()}'
    out.mkdir()
    ros = ['--ros-args', '-r', f'__ns:={NS}']
    recorder = spawn(
        [str(bin_dir / 'recorder'), *ros, '-p', f'output_dir:={out}'], out / 'recorder.log'
    )
    others: list[subprocess.Popen] = []
    result: dict = {'kind': kind, 'rate_hz': rate_hz}
    try:
        wait_for(lambda: 'ready:' in (out / 'recorder.log').read_text(), 30, 'the recorder')
        if kind in ('idle', 'with'):
            live = spawn([str(bin_dir / 'live_view'), *ros, '-p', 'port:=0'], out / 'live.log')
            others.append(live)
            text = wait_for(
                lambda: (
                    'ready:' in (out / 'live.log').read_text() and (out / 'live.log').read_text()
                ),
                30,
                'live_view',
            )
            url = re.search(r'ws://[0-9.]+:[0-9]+', text).group(0)
            if kind == 'with':
                reader = spawn(['node', str(CLIENT), url], out / 'reader.log')
                stuck = spawn(['node', str(CLIENT), url, '--stall'], out / 'stuck.log')
                others += [reader, stuck]
                for log in ('reader.log', 'stuck.log'):
                    wait_for(lambda log=log: events(out / log, 'subscribed'), 20, log)
            cpu_before = cpu_s(live.pid)
        done = subprocess.run(
            [
                str(bin_dir / 'deploy'),
                '--node',
                f'{NS}/parafoil_opening',
                '--update-rate-hz',
                f'{rate_hz:g}',
                '--real-time-factor',
                '1',
                '--glide-duration-s',
                f'{glide_s:g}',
                '--wait',
                '--timeout-s',
                '120',
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        if done.returncode != 0:
            raise RuntimeError(f'deploy failed: {done.stderr}')
        if kind in ('idle', 'with'):
            result['live_cpu_s'] = cpu_s(live.pid) - cpu_before
            result['live_peak_rss_mb'] = peak_rss_mb(live.pid)
        if kind == 'with':
            summaries = {}
            for name, client in (('reader', reader), ('stuck', stuck)):
                client.stdin.write(b'stop\n')
                client.stdin.flush()
                client.wait(timeout=20)
                summaries[name] = events(out / f'{name}.log', 'summary')[-1]['counts']
            result['reader'] = summaries['reader'].get(f'{NS}/odometry', 0)
            result['stuck'] = summaries['stuck'].get(f'{NS}/odometry', 0)
    finally:
        for process in others:
            stop(process)
        stop(recorder)
    recording = read_recording(out)
    ticks = recording['counts']['odometry']
    result['ticks'] = ticks
    result['rate'] = (ticks - 1) / recording['span_s'] if recording['span_s'] > 0 else 0.0
    result['achieved'] = statistics.median(recording['achieved'] or [0.0])
    result['recorded'] = set(recording['counts'].values()) == {ticks}
    return result


def rss_mb() -> float:
    for text in Path('/proc/self/status').read_text().splitlines():
        if text.startswith('VmRSS:'):
            return int(text.split()[1]) / 1024
    return float('nan')


def flood(count: int, stuck: bool, work: Path) -> dict:
    """``count`` messages of 1 kB through a LiveServer, with a stuck client or none."""
    from parafoil_sim.live.channels import live_topics
    from parafoil_sim.live.server import LiveServer

    (topic,) = live_topics(['/flood'], ['std_msgs/msg/String'], [])
    server = LiveServer([topic], port=0)
    client = None
    try:
        if stuck:
            log = work / f'flood_{time.monotonic_ns()}.log'
            client = spawn(['node', str(CLIENT), server.url, '--stall'], log)
            wait_for(lambda: events(log, 'subscribed'), 20, 'the stuck client')
        data = b'\x00\x01\x00\x00' + (1000).to_bytes(4, 'little') + b'x' * 999 + b'\x00'
        before = rss_mb()
        times = []
        for _ in range(count):
            start = time.perf_counter()
            server.forward('/flood', data)
            times.append(time.perf_counter() - start)
        after = rss_mb()
    finally:
        server.stop()  # first: a client killed first makes the SDK log every failed send
        if client is not None:
            stop(client, signal.SIGKILL)
    times.sort()
    return {
        'median_us': times[len(times) // 2] * 1e6,
        'max_ms': times[-1] * 1e3,
        'rss_before_mb': before,
        'rss_after_mb': after,
    }


def line(r: dict) -> str:
    text = (
        f'{r["kind"]:>7} {r["rate_hz"]:6g} Hz: {r["ticks"]:6d} ticks, rate {r["rate"]:7.1f} Hz '
        f'({r["rate"] / r["rate_hz"]:.3f} of target), node says {r["achieved"]:7.1f} Hz, '
        f'recording {"complete" if r["recorded"] else "INCOMPLETE"}'
    )
    if r['kind'] == 'with':
        text += f'; reader {r["reader"]}/{r["ticks"]} odometry, stuck {r["stuck"]}'
    if r['kind'] in ('idle', 'with'):
        text += f'; live_view {r["live_cpu_s"]:.2f} CPU s, peak RSS {r["live_peak_rss_mb"]:.0f} MB'
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rates', default='100,1000')
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--glide-s', type=float, default=5.0)
    parser.add_argument('--flood', type=int, default=200_000)
    options = parser.parse_args()
    if not (ROOT / 'test' / 'live_client' / 'node_modules').is_dir():
        print('test/live_client/node_modules is missing: run `make bench` (npm ci)')
        return 1
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 232)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)  # the wheels' ament index
    bin_dir = Path(sys.executable).parent
    rates = [float(r) for r in options.rates.split(',')]
    results: list[dict] = []
    with tempfile.TemporaryDirectory(prefix='bench_live_view_') as tmp:
        work = Path(tmp)
        node = spawn(
            [str(bin_dir / 'opening_node'), '--ros-args', '-r', f'__ns:={NS}'], work / 'node.log'
        )
        try:
            wait_for(lambda: 'ready' in (work / 'node.log').read_text().lower(), 60, 'the node')
            for rate in rates:
                for _ in range(options.repeats):
                    for kind in KINDS:
                        result = trial(kind, rate, options.glide_s, bin_dir, work)
                        results.append(result)
                        print(line(result), flush=True)
        finally:
            stop(node)
    print('medians:')
    for rate in rates:
        for kind in KINDS:
            runs = [r for r in results if r['kind'] == kind and r['rate_hz'] == rate]
            rate_med = statistics.median(r['rate'] for r in runs)
            achieved = statistics.median(r['achieved'] for r in runs)
            complete = all(r['recorded'] for r in runs)
            text = (
                f'{kind:>7} {rate:6g} Hz: rate {rate_med:7.1f} Hz, node says {achieved:7.1f} Hz,'
                f' recordings {"complete" if complete else "INCOMPLETE"}'
            )
            if kind == 'with':
                every = all(r['reader'] == r['ticks'] for r in runs)
                text += (
                    f', reader got every tick: {every}, stuck read (median) '
                    f'{statistics.median(r["stuck"] for r in runs):g}'
                )
            if kind in ('idle', 'with'):
                text += (
                    f', live_view peak RSS '
                    f'{statistics.median(r["live_peak_rss_mb"] for r in runs):.0f} MB, CPU '
                    f'{statistics.median(r["live_cpu_s"] for r in runs):.2f} s'
                )
            print(text)
        median = {
            kind: statistics.median(
                r['rate'] for r in results if r['kind'] == kind and r['rate_hz'] == rate
            )
            for kind in KINDS
        }
        print(
            f'   ratios {rate:6g} Hz: rate with live_view and two clients / without = '
            f'{median["with"] / median["without"]:.3f}; live_view without clients / without = '
            f'{median["idle"] / median["without"]:.3f}'
        )
    if options.flood:
        with tempfile.TemporaryDirectory(prefix='bench_live_view_') as tmp:
            for stuck in (False, True, False, True):
                r = flood(options.flood, stuck, Path(tmp))
                print(
                    f'flood of {options.flood} x 1 kB, '
                    f'{"a stuck client" if stuck else "no client"}:'
                    f' forward {r["median_us"]:.1f} us median, {r["max_ms"]:.2f} ms largest; '
                    f'RSS {r["rss_before_mb"]:.0f} -> {r["rss_after_mb"]:.0f} MB',
                    flush=True,
                )
    return 0


if __name__ == '__main__':
    sys.exit(main())

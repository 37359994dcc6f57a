"""Benchmark: the installed ``opening_node``'s start, from exec to its ``ready:`` line. Not a test.

Two starts, interleaved round by round (a drift of the machine falls on both alike): the
default (``twin_watch_s`` 5 s: the watch of the graph for a twin) and ``-p twin_watch_s:=0.0``
(no watch: what the test suite does, each module in a namespace of its own). Each start has
a namespace of its own, in a domain of its own (``ROS_DOMAIN_ID`` random,
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``). Prints every time, the medians and their
difference.

Run: ``make bench`` or ``.venv/bin/python bench/bench_node_start.py [--rounds N]``.
"""

import argparse
import os
from pathlib import Path
import random
import signal
import statistics
import subprocess
import sys
import time

NODE = Path(sys.executable).parent / 'opening_node'
CASES = {'default (twin_watch_s 5 s)': (), 'twin_watch_s:=0.0': ('-p', 'twin_watch_s:=0.0')}


def time_to_ready(namespace: str, extra: tuple[str, ...]) -> float:
    """Wall seconds from the start of the process to its line holding ``ready:``."""
    command = [str(NODE), '--ros-args', '-r', f'__ns:={namespace}', *extra]
    start = time.monotonic()
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        for line in process.stdout:
            if 'ready:' in line:
                return time.monotonic() - start
        raise RuntimeError(f'{command} ended without ready: (status {process.wait()})')
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=30.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=5)
    args = parser.parse_args()
    os.environ['ROS_DOMAIN_ID'] = str(random.randint(1, 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for round_ in range(args.rounds):
        for k, (name, extra) in enumerate(CASES.items()):
            times[name].append(time_to_ready(f'/start_{os.getpid()}_{round_}_{k}', extra))
        print(f'round {round_ + 1} of {args.rounds} done', file=sys.stderr)
    print(f'opening_node, exec to ready: (s), {args.rounds} rounds interleaved; cpu count '
          f'{os.cpu_count()}, load average {os.getloadavg()[0]:.1f} at the end')  # fmt: skip
    medians = {}
    for name, values in times.items():
        medians[name] = statistics.median(values)
        print(f'  {name:<28} median {medians[name]:5.2f}  ' + ' '.join(f'{v:.2f}' for v in values))
    first, second = medians.values()
    print(f'  the watch costs {first - second:.2f} s of each start (median difference)')
    return 0


if __name__ == '__main__':
    sys.exit(main())

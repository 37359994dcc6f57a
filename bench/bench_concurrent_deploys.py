"""Waves of 16 concurrent ``deploy`` commands against one node: what reaches it. Not a test.

What the middleware does when 16 participants start at once and call one service, the race of
``test/node/test_deploy_hardening.py``: per wave, how many commands were accepted (exit 0),
refused because a drop was active (1), found no service within ``--timeout-s`` (3), or were
still running ``--stuck-after-s`` after their start (killed; "stuck"). Between waves the drop
is aborted by one ``deploy --abort`` (its exit status printed: 0 aborted, 3 no node found in
30 s, which leaves the drop running and the next wave all refused). ``--load N`` keeps N
busy processes running beside it (the suite's other xdist worker); ``--udp`` limits Fast DDS
to UDPv4 (``FASTDDS_BUILTIN_TRANSPORTS``, no shared memory) for the node and the commands,
to tell the transport's part.

Run: ``.venv/bin/python bench/bench_concurrent_deploys.py [--waves 6] [--load 2] [--udp]``
(``.venv-kilted/bin/python`` for Kilted).
"""

import argparse
from collections import Counter
import multiprocessing
import os
from pathlib import Path
import random
import subprocess
import sys
import time

NS = f'/concurrent{os.getpid()}'
NODE = f'{NS}/parafoil_opening'
COMMANDS = 16


def busy() -> None:
    while True:
        pass


def wave(bin_dir: Path, env: dict[str, str], timeout_s: float, stuck_after_s: float) -> Counter:
    """One wave of concurrent commands; the count of each outcome."""
    commands = [
        subprocess.Popen(
            [str(bin_dir / 'deploy'), '--node', NODE, '--load-mass-kg', f'{201 + i}']
            + ['--timeout-s', f'{timeout_s:g}'],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for i in range(COMMANDS)
    ]
    outcomes = Counter()
    deadline = time.monotonic() + stuck_after_s
    for command in commands:
        try:
            outcomes[f'exit {command.wait(timeout=max(deadline - time.monotonic(), 0.0))}'] += 1
        except subprocess.TimeoutExpired:
            command.kill()
            command.wait()
            outcomes['stuck'] += 1
    return outcomes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--waves', type=int, default=6)
    parser.add_argument('--load', type=int, default=2, help='busy processes beside it')
    parser.add_argument('--udp', action='store_true', help='FASTDDS_BUILTIN_TRANSPORTS=UDPv4')
    parser.add_argument('--timeout-s', type=float, default=20.0, help="each command's")
    parser.add_argument('--stuck-after-s', type=float, default=90.0)
    args = parser.parse_args()
    bin_dir = Path(sys.executable).parent
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 232)),
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
    )
    if args.udp:
        env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    loads = [multiprocessing.Process(target=busy, daemon=True) for _ in range(args.load)]
    for load in loads:
        load.start()
    node = subprocess.Popen(
        [str(bin_dir / 'opening_node'), '--ros-args', '-r', f'__ns:={NS}']
        + ['-p', 'glide_duration_s:=100.0', '-p', 'twin_watch_s:=0.0'],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def abort() -> int:
        command = [str(bin_dir / 'deploy'), '--node', NODE, '--abort', '--timeout-s', '30']
        return subprocess.run(command, env=env, capture_output=True, timeout=60).returncode

    totals = Counter()
    try:
        if abort() == 3:  # exit 3: no node within 30 s (1: found, no drop to abort)
            print('the node was not found within 30 s', file=sys.stderr)
            return 1
        print(
            f'{COMMANDS} commands a wave, --timeout-s {args.timeout_s:g}, load {args.load}, '
            f'transport {"UDPv4" if args.udp else "default (shared memory and UDPv4)"}'
        )
        for index in range(args.waves):
            start = time.monotonic()
            outcomes = wave(bin_dir, env, args.timeout_s, args.stuck_after_s)
            totals += outcomes
            took_s = time.monotonic() - start
            aborted = abort()
            print(
                f'wave {index + 1}: {dict(sorted(outcomes.items()))} in {took_s:.1f} s; '
                f'abort: exit {aborted}',
                flush=True,
            )
        print(f'all {args.waves} waves: {dict(sorted(totals.items()))}')
    finally:
        node.terminate()
        node.wait(timeout=30)
        for load in loads:
            load.terminate()
    return 0


if __name__ == '__main__':
    sys.exit(main())

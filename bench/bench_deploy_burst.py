"""Benchmark of bursts of deploy calls against the installed opening_node. Not a test.

One client process (this one) sends N requests at once on one service client, before it
spins, then spins until every request is answered or ``--timeout-s`` passes. For each burst
size and each service (``deploy``, a Trigger; ``deploy_with_parameters``, the atomic
SetParametersAtomically) it reports how many requests were answered, how many were accepted
(exactly one should be: the others find a drop active) and the time from the send of the
burst to the first reply, to the accepted reply, to the median reply and to the last one. The
client uses the node's service QoS (``parafoil_sim.node.services.service_qos``) and, with
``--client-qos default``, rclpy's default service profile instead (keep last 10: the
client's own writer may then drop requests of its burst before the node sees them).

Between bursts the accepted drop is aborted. Figures are medians over ``--repeats``.

Run: ``.venv/bin/python bench/bench_deploy_burst.py [--sizes 32,256] [--repeats 3]
[--client-qos node|default] [--json FILE]``.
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
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sizes', default='32,256')
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--client-qos', choices=('node', 'default'), default='node')
    parser.add_argument('--timeout-s', type=float, default=30.0)
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(',')]

    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 232)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    namespace = f'/burst{os.getpid()}'
    bin_dir = os.path.dirname(sys.executable)
    log = tempfile.TemporaryFile()
    node = subprocess.Popen(
        [os.path.join(bin_dir, 'opening_node'), '--ros-args', '-r', f'__ns:={namespace}'],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    try:
        rows = run_bursts(namespace, sizes, args.repeats, args.client_qos, args.timeout_s)
    finally:
        node.send_signal(signal.SIGINT)
        node.wait(timeout=20)
    print(
        f'{"service":<24} {"N":>5} {"answered":>9} {"accepted":>9} {"first s":>8}'
        f' {"accepted s":>10} {"median s":>9} {"last s":>8}'
    )
    for row in rows:
        print(
            f'{row["service"]:<24} {row["size"]:>5} {row["answered"]:>9} {row["accepted"]:>9}'
            f' {row["first_s"]:>8.3f} {row["accepted_s"]:>10.3f} {row["median_s"]:>9.3f}'
            f' {row["last_s"]:>8.3f}'
        )
    print(f'(medians over {args.repeats} repeats; client QoS: {args.client_qos})')
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + '\n')
    return 0


def run_bursts(namespace, sizes, repeats, client_qos, timeout_s):
    from rcl_interfaces.srv import SetParametersAtomically
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_services_default
    from std_srvs.srv import Trigger

    from parafoil_sim.node.services import ABORT, DEPLOY, DEPLOY_WITH_PARAMETERS, service_qos

    rclpy.init()
    node = rclpy.create_node(f'burst_client_{os.getpid()}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    qos = service_qos() if client_qos == 'node' else qos_profile_services_default
    abort = node.create_client(Trigger, f'{namespace}/{ABORT}', qos_profile=service_qos())
    services = [
        (DEPLOY, Trigger, lambda reply: reply.success),
        (DEPLOY_WITH_PARAMETERS, SetParametersAtomically, lambda reply: reply.result.successful),
    ]
    rows = []
    try:
        for name, srv_type, accepted_of in services:
            for size in sizes:
                runs = []
                for _ in range(repeats):
                    # A fresh client per burst: nothing of an earlier burst is in its history.
                    client = node.create_client(srv_type, f'{namespace}/{name}', qos_profile=qos)
                    if not client.wait_for_service(timeout_sec=30.0):
                        raise SystemExit(f'no service {client.srv_name}')
                    runs.append(burst(executor, client, srv_type, size, accepted_of, timeout_s))
                    node.destroy_client(client)
                    future = abort.call_async(Trigger.Request())
                    executor.spin_until_future_complete(future, timeout_sec=10.0)
                rows.append(
                    {
                        'service': name,
                        'size': size,
                        'client_qos': client_qos,
                        **{key: statistics.median(run[key] for run in runs) for key in runs[0]},
                    }
                )
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return rows


def burst(executor, client, srv_type, size, accepted_of, timeout_s):
    """Send ``size`` requests at once, then spin; return the counts and the reply times."""
    replies = {}
    start = time.perf_counter()
    futures = [client.call_async(srv_type.Request()) for _ in range(size)]
    for i, future in enumerate(futures):
        future.add_done_callback(lambda f, i=i: replies.setdefault(i, time.perf_counter()))
    end = start + timeout_s
    while len(replies) < size and time.perf_counter() < end:
        executor.spin_once(timeout_sec=0.05)
    times = sorted(t - start for t in replies.values())
    accepted = [i for i, f in enumerate(futures) if f.done() and accepted_of(f.result())]
    nan = float('nan')
    return {
        'answered': len(replies),
        'accepted': len(accepted),
        'first_s': times[0] if times else nan,
        'accepted_s': replies[accepted[0]] - start if accepted else nan,
        'median_s': statistics.median(times) if times else nan,
        'last_s': times[-1] if times else nan,
    }


if __name__ == '__main__':
    sys.exit(main())

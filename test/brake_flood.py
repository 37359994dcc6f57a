"""Test and benchmark flood source: brake commands to ``opening_node`` as fast as asked.

``python brake_flood.py --ns /flood --rate 20000 --duration-s 10 --kinds nan,short,long``

Builds and serializes one message per kind beforehand (``nan`` [nan, 0.5], ``short``
[0.5], ``long`` 10 000 elements, ``range`` [1.5, 0], ``valid`` [0.2, 0.3], ``valid2`` [0.3,
0.2]) and publishes the bytes in turn (no conversion per message) with the node's QoS
(reliable, keep last 10), paced to ``--rate`` a second (sent in batches of one millisecond's
worth, a late batch not caught up by a burst). Waits for a matched subscription on
``<ns>/brake_command``, prints ``MATCHED``, waits for a line on stdin, floods for
``--duration-s``, waits (bounded) until the subscription acknowledged every message still
held, and prints one line of JSON: ``{"sent": {kind: count}, "seconds": s, "rate_hz":
achieved}``. No wait here is a fixed sleep but the pacing.
"""

import argparse
import json
import math
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray

from parafoil_sim import topics

KINDS = {
    'nan': [math.nan, 0.5],
    'short': [0.5],
    'long': [0.5] * 10_000,
    'range': [1.5, 0.0],
    'valid': [0.2, 0.3],
    'valid2': [0.3, 0.2],
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ns', required=True)
    parser.add_argument('--rate', type=float, required=True, help='messages a second')
    parser.add_argument('--duration-s', type=float, required=True)
    parser.add_argument('--kinds', default='nan,short,long')
    args = parser.parse_args()
    kinds = args.kinds.split(',')
    # serialized once: publishing the bytes skips rclpy's conversion of the message
    messages = [serialize_message(Float64MultiArray(data=KINDS[k])) for k in kinds]
    rclpy.init()
    node = rclpy.create_node('brake_flood')
    command = topics.BRAKE_COMMAND
    publisher = node.create_publisher(
        command.message_class(),
        f'{args.ns}/{command.name}',
        topics.qos_profile(command.qos),
    )
    deadline = time.monotonic() + 30.0
    while publisher.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            print('NOT MATCHED', flush=True)
            return 1
        time.sleep(0.01)  # a poll of the match, bounded
    print('MATCHED', flush=True)
    sys.stdin.readline()
    sent = [0] * len(messages)
    batch = max(1, round(args.rate / 1000.0))
    n = len(messages)
    start = time.monotonic()
    end = start + args.duration_s
    total = 0
    publish = publisher.publish
    while True:
        now = time.monotonic()
        if now >= end:
            break
        due = int((now - start) * args.rate)
        if total >= due:
            time.sleep(min(0.0005, end - now))  # pacing: the next batch is not due yet
            continue
        for _ in range(min(batch, due - total)):
            k = total % n
            publish(messages[k])
            sent[k] += 1
            total += 1
    seconds = time.monotonic() - start
    publisher.wait_for_all_acked(Duration(seconds=10.0))
    counts: dict[str, int] = {}
    for kind, count in zip(kinds, sent, strict=True):
        counts[kind] = counts.get(kind, 0) + count
    print(json.dumps({'sent': counts, 'seconds': seconds, 'rate_hz': total / seconds}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

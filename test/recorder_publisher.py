"""Test and benchmark publisher: the opening node's topics at a fixed rate, values known.

``python recorder_publisher.py --rate 1000 --count 2000 [--wait-subscribers N]``

Publishes, for i in 0..count-1: velocity = i, trajectory_angle = i / 1000, opening_force =
2 i, odometry with pose.position.x = i and header.stamp = i ms, and phase = 'p<k>' every 100
messages (transient local, depth 1), with the node's QoS (reliable, keep last 10), paced like
the node (a late tick is not followed by a catch-up burst). Like the node's phase, the latched
topics' first message ('p0') is published at start, before any subscriber is known (with
``--latched-on-go``: with the others, after the go). Waits for ``--wait-subscribers``
matched subscriptions on every topic (its side of the match), prints ``MATCHED``, and with
``--go-on-stdin`` waits for a line on stdin (the test sends it when the recorder says
``ready:``, its side of the match); then prints ``START <ns>``, ``SENT <i> <ns>`` every 100
ticks, waits until every subscriber acknowledged every message (reliable), prints one line
``PUBLISHED <topic> <count>`` per topic and ``DONE <ns>``, and stays until SIGTERM/SIGINT (or
``--linger`` s). With ``--count 0`` it publishes until SIGTERM/SIGINT. Only the topics named
by ``--topics`` are published. No wait here is a fixed sleep: each is on a condition, bounded.
"""

import argparse
import signal
import sys
import time

from nav_msgs.msg import Odometry
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64, String

from parafoil_sim import topics as contract

#: Every topic the recorder records by default: the state topics carry known values, the
#: telemetry topics default messages of their types (stamped where they have a header).
ALL = [t.name for t in contract.recorded()]
TYPES = {t.name: t.message_class() for t in contract.recorded()}
LATCHED = {t.name for t in contract.recorded() if t.qos.transient_local}


def values(topic: str, i: int):
    if topic == 'velocity':
        return Float64(data=float(i))
    if topic == 'trajectory_angle':
        return Float64(data=i / 1000.0)
    if topic == 'opening_force':
        return Float64(data=2.0 * i)
    if topic == 'odometry':
        msg = Odometry()
        msg.header.frame_id = 'map'
        msg.header.stamp.sec = i // 1000
        msg.header.stamp.nanosec = (i % 1000) * 1_000_000
        msg.child_frame_id = 'parafoil'
        msg.pose.pose.position.x = float(i)
        msg.twist.twist.linear.x = 0.5 * i
        return msg
    if topic == 'phase':
        return String(data=f'p{i // 100}')
    msg = TYPES[topic]()
    if hasattr(msg, 'header'):
        msg.header.stamp.sec = i // 1000
        msg.header.stamp.nanosec = (i % 1000) * 1_000_000
    return msg


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--count', type=int, default=1000)
    parser.add_argument('--topics', default=','.join(ALL))
    parser.add_argument('--wait-subscribers', type=int, default=1)
    parser.add_argument('--wait-timeout', type=float, default=10.0)
    parser.add_argument('--linger', type=float, default=-1.0, help='s; < 0: until a signal')
    parser.add_argument('--go-on-stdin', action='store_true')
    parser.add_argument('--latched-on-go', action='store_true', help="'p0' after the go")
    parser.add_argument('--best-effort', action='store_true', help='offer best effort')
    parser.add_argument('--ack-timeout', type=float, default=20.0)
    args = parser.parse_args(remove_ros_args(sys.argv)[1:])
    topics = [t for t in args.topics.split(',') if t]

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    rclpy.init(args=sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('recorder_test_publisher')
    reliable = QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.BEST_EFFORT
        if args.best_effort
        else ReliabilityPolicy.RELIABLE,
    )
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    pubs = {
        t: node.create_publisher(TYPES[t], t, latched if t in LATCHED else reliable)
        for t in topics
    }
    counts = dict.fromkeys(topics, 0)
    early = [] if args.latched_on_go else [t for t in topics if t in LATCHED]
    for topic in early:
        pubs[topic].publish(values(topic, 0))
        counts[topic] += 1
    deadline = time.monotonic() + args.wait_timeout
    while any(p.get_subscription_count() < args.wait_subscribers for p in pubs.values()):
        if time.monotonic() > deadline or stop:
            print('TIMEOUT waiting for subscribers', flush=True)
            return 1
        time.sleep(0.02)
    print('MATCHED', flush=True)
    if args.go_on_stdin and not sys.stdin.readline():
        print('NO GO: stdin closed', flush=True)
        return 1

    period = 1.0 / args.rate
    print(f'START {time.time_ns()}', flush=True)
    target = time.monotonic()
    i = 0
    while not stop and (args.count == 0 or i < args.count):
        # Like the node: a late tick is published late, never as a catch-up burst.
        target = max(target + period, time.monotonic()) if i else target
        delay = target - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        for topic, pub in pubs.items():
            if topic in LATCHED and (i % 100 or (i == 0 and topic in early)):
                continue
            pub.publish(values(topic, i))
            counts[topic] += 1
        i += 1
        if i % 100 == 0:
            print(f'SENT {i} {time.time_ns()}', flush=True)
    # Reliable: every matched subscriber has every message once it acknowledged them all.
    # (Stopped by a signal, a subscriber may be gone: no wait then.)
    acked = bool(stop) or all(
        p.wait_for_all_acked(Duration(seconds=args.ack_timeout)) for p in pubs.values()
    )
    for topic, n in counts.items():
        print(f'PUBLISHED {topic} {n}', flush=True)
    print(f'DONE {time.time_ns()}' + ('' if acked else ' NOT ACKED'), flush=True)
    end = time.monotonic() + args.linger
    while (args.linger < 0 or time.monotonic() < end) and not stop:
        time.sleep(0.02)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

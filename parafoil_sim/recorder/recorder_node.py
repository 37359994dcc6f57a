"""The ``recorder`` executable: records topics, unchanged, to a new MCAP file under output_dir.

``recorder [--ros-args ...]`` records; ``recorder --recover IN OUT`` turns a file cut by
SIGKILL or power loss into a complete, indexed one (see :mod:`.recover`).
"""

import argparse
from dataclasses import dataclass
from datetime import datetime, timezone
import os
import signal
import sys
import threading
import time
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo

from ..cli import UsageError
from ..ros_compat import ensure_environment, own_arguments, ros_distro
from . import message_definitions
from .mcap_file import compression_type, McapRecording, qos_dict
from .recover import recover_main

DEFAULT_TOPICS = ['velocity', 'trajectory_angle', 'opening_force', 'odometry', 'phase']
DEFAULT_TYPES = [
    'std_msgs/msg/Float64',
    'std_msgs/msg/Float64',
    'std_msgs/msg/Float64',
    'nav_msgs/msg/Odometry',
    'std_msgs/msg/String',
]
EXIT_BAD_INPUT = 2
# Messages taken per callback beyond the one the executor delivered.
DRAIN_LIMIT = 256


class RecorderConfigError(ValueError):
    """A parameter the recorder cannot start with; the message names it."""


@dataclass
class _Topic:
    name: str
    type_name: str
    definition: str
    type_hash: str
    msg_class: Any
    channel_id: int | None = None
    warned_type: bool = False


def new_recording_path(output_dir: str, prefix: str, now: datetime | None = None) -> str:
    """Return a timestamped ``.mcap`` path under output_dir that does not exist yet."""
    stamp = (now or datetime.now(timezone.utc)).strftime('%Y%m%dT%H%M%SZ')
    base = os.path.join(output_dir, f'{prefix}_{stamp}')
    path, n = base + '.mcap', 1
    while os.path.exists(path):
        path, n = f'{base}_{n}.mcap', n + 1
    return path


def offered_qos(endpoint: TopicEndpointInfo) -> dict[str, Any]:
    """Return a publisher's offered QoS in rosbag2's YAML form."""
    qos = endpoint.qos_profile
    return qos_dict(
        history=qos.history.short_key,
        depth=qos.depth,
        reliability=qos.reliability.short_key,
        durability=qos.durability.short_key,
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=qos.liveliness.short_key,
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions,
    )


def request_qos(endpoints: list[TopicEndpointInfo], depth: int) -> QoSProfile:
    """Return a subscription QoS that matches every publisher and loses nothing it can keep.

    Reliable when all publishers are, transient local when all are (so the latched ``phase``
    arrives), keep last ``depth``: a deep queue between DDS and the executor.
    """
    reliable = all(e.qos_profile.reliability == ReliabilityPolicy.RELIABLE for e in endpoints)
    latched = all(e.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for e in endpoints)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class Recorder(Node):
    """Subscribes to its topics with raw=True and writes what arrives to one MCAP file.

    A subscription is made when a topic's first publisher is discovered, with a QoS adapted to
    the publishers' offers (as rosbag2 does), and the channel carries those offers. The file is
    flushed every ``flush_period_s`` and finished by :meth:`close`.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('recorder', **kwargs)
        try:
            self._declare_parameters()
        except ParameterException as error:  # a value of the wrong type or out of range
            raise RecorderConfigError(f'bad parameter: {error}') from None
        p = self.get_parameter
        names = list(p('topics').value)
        types = list(p('types').value)
        output_dir = str(p('output_dir').value)
        compression = str(p('compression').value)
        self._depth = int(p('history_depth').value)
        flush_period = float(p('flush_period_s').value)

        if not names:
            raise RecorderConfigError("parameter 'topics' is empty: nothing to record")
        if len(types) != len(names):
            raise RecorderConfigError(
                f"parameters 'topics' ({len(names)} entries) and 'types' ({len(types)} entries) "
                'must have the same length'
            )
        try:
            compression_type(compression)
        except ValueError as error:
            raise RecorderConfigError(f"parameter 'compression': {error}") from None
        self._topics: dict[str, _Topic] = {}
        self._take_all: list[Callable[[], None]] = []
        for name, type_name in zip(names, types, strict=True):
            try:
                resolved = self.resolve_topic_name(name)
            except Exception as error:  # rclpy raises several kinds for invalid names
                raise RecorderConfigError(
                    f"parameter 'topics': invalid topic name '{name}': {error}"
                ) from None
            try:
                parsed = message_definitions.parse_type_name(type_name).full
                self._topics[resolved] = _Topic(
                    resolved,
                    parsed,
                    message_definitions.message_definition(parsed),
                    message_definitions.type_hash(parsed),
                    message_definitions.message_class(parsed),
                )
            except message_definitions.UnknownMessageType as error:
                raise RecorderConfigError(f"parameter 'types' (topic '{name}'): {error}") from None
        try:
            os.makedirs(output_dir, exist_ok=True)
            if not os.access(output_dir, os.W_OK | os.X_OK):
                raise PermissionError('permission denied')
            path = new_recording_path(output_dir, str(p('file_prefix').value))
            self._recording = McapRecording(
                path,
                compression=compression,
                chunk_size=int(p('chunk_size_bytes').value),
                fsync=bool(p('fsync').value),
                ros_distro=ros_distro(),
            )
        except OSError as error:
            raise RecorderConfigError(
                f"parameter 'output_dir': '{output_dir}' cannot be written: "
                f'{error.strerror or error}'
            ) from None
        for topic in self._topics.values():
            self._recording.add_schema(topic.type_name, topic.definition)

        self._flush_timer = self.create_timer(flush_period, self._recording.flush)
        self._discovery_timer = self.create_timer(0.1, self._discover)
        self.get_logger().info(
            f'recording {len(self._topics)} topics ({", ".join(self._topics)}) to {path}, '
            f'{compression} chunks, flushed every {flush_period:g} s'
        )
        self._discover()

    @property
    def path(self) -> str:
        """The file being written."""
        return self._recording.path

    def _declare_parameters(self) -> None:
        def describe(text: str, **kwargs: Any) -> ParameterDescriptor:
            return ParameterDescriptor(description=text, read_only=True, **kwargs)

        self.declare_parameter(
            'topics',
            DEFAULT_TOPICS,
            describe('topics to record, resolved in the node namespace'),
        )
        self.declare_parameter(
            'types',
            DEFAULT_TYPES,
            describe("message type of each entry of 'topics', pkg/msg/Type"),
        )
        self.declare_parameter(
            'output_dir', 'logs', describe('directory of the recordings, created if missing')
        )
        self.declare_parameter(
            'file_prefix', 'parafoil', describe('file name prefix, before the UTC time stamp')
        )
        self.declare_parameter(
            'compression', 'zstd', describe('chunk compression: zstd, lz4 or none')
        )
        self.declare_parameter(
            'flush_period_s',
            0.5,
            describe(
                'period of the flush to disk, s: the most data a SIGKILL or power loss costs',
                floating_point_range=[FloatingPointRange(from_value=0.01, to_value=1.0, step=0.0)],
            ),
        )
        self.declare_parameter(
            'fsync', True, describe('fsync at every flush, so data survives power loss')
        )
        self.declare_parameter(
            'chunk_size_bytes',
            1024 * 1024,
            describe(
                'uncompressed chunk size, bytes, after which a chunk closes between flushes',
                integer_range=[IntegerRange(from_value=1024, to_value=1 << 30, step=0)],
            ),
        )
        self.declare_parameter(
            'history_depth',
            1000,
            describe(
                'subscription queue depth, messages per topic, between DDS and the executor',
                integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=0)],
            ),
        )

    def _discover(self) -> None:
        pending = [t for t in self._topics.values() if t.channel_id is None]
        for topic in pending:
            endpoints = self.get_publishers_info_by_topic(topic.name)
            matching = [e for e in endpoints if e.topic_type == topic.type_name]
            if len(matching) < len(endpoints) and not topic.warned_type:
                topic.warned_type = True
                others = sorted({e.topic_type for e in endpoints} - {topic.type_name})
                self.get_logger().warning(
                    f"'{topic.name}' has publishers of type {', '.join(others)}, "
                    f'not {topic.type_name}: those are not recorded'
                )
            if matching:
                self._subscribe(topic, matching)
        if all(t.channel_id is not None for t in self._topics.values()):
            self._discovery_timer.cancel()

    def _subscribe(self, topic: _Topic, endpoints: list[TopicEndpointInfo]) -> None:
        channel_id = self._recording.add_channel(
            topic.name,
            topic.type_name,
            topic.definition,
            [offered_qos(e) for e in endpoints],
            topic.type_hash,
        )
        topic.channel_id = channel_id
        qos = request_qos(endpoints, self._depth)
        subscription: list[Subscription] = []
        subscription.append(
            self.create_subscription(
                topic.msg_class,
                topic.name,
                self._writer_for(channel_id, topic.msg_class, subscription),
                qos,
                raw=True,
            )
        )
        self.get_logger().info(
            f'subscribed to {topic.name} ({topic.type_name}, {qos.reliability.short_key}, '
            f'{qos.durability.short_key})'
        )

    def _writer_for(
        self, channel_id: int, msg_class: Any, subscription: list[Subscription]
    ) -> Callable[[bytes, Any], None]:
        write = self._recording.write

        def record(data: bytes, info: Any) -> None:
            received = info['received_timestamp'] or time.time_ns()
            write(
                channel_id,
                received,
                info['source_timestamp'] or received,
                data,
                info.get('publication_sequence_number') or 0,
            )

        def take_queued(limit: int | None) -> None:
            handle = subscription[0].handle
            with handle:
                n = 0
                while limit is None or n < limit:
                    taken = handle.take_message(msg_class, True)
                    if taken is None:
                        return
                    record(*taken)
                    n += 1

        def on_message(data: bytes, info: Any) -> None:
            record(data, info)
            # Take what else is queued right here (as rclpy's wait_for_message does), rather
            # than one executor round trip per message: the executor's overhead per callback
            # is most of the cost of a raw subscription. Bounded, so a flooded topic cannot
            # starve the other topics or the flush timer.
            take_queued(DRAIN_LIMIT)

        self._take_all.append(lambda: take_queued(None))
        return on_message

    def close(self) -> None:
        """Finish the file: last chunk, rosbag2 metadata, summary and indexes."""
        if self._recording.closed:
            return
        self._flush_timer.cancel()
        self._discovery_timer.cancel()
        for take_all in self._take_all:  # what arrived before the signal is kept
            try:
                take_all()
            except RuntimeError as error:  # InvalidHandle, RCLError: the context is gone
                self.get_logger().warning(f'could not take the last queued messages: {error}')
        for topic in self._topics.values():
            if topic.channel_id is None:
                self.get_logger().warning(f'no publisher of {topic.name} was seen')
        self._recording.close()
        self.get_logger().info(
            f'wrote {self._recording.message_count} messages to {self._recording.path}'
        )


def _parse_cli(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog='recorder',
        description='Record ROS 2 topics to MCAP (parameters via --ros-args -p name:=value), '
        'or repair a recording that was cut short.',
    )
    parser.add_argument(
        '--recover',
        nargs=2,
        metavar=('IN', 'OUT'),
        help='rewrite the readable part of the cut recording IN as a complete file OUT',
    )
    return parser.parse_args(argv)


def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT or SIGTERM, or recover a file with --recover."""
    argv = list(sys.argv if args is None else args)
    try:
        own = own_arguments(argv)  # a params file or -p / -r rule rcl cannot parse: one line
    except UsageError as error:
        print(f'recorder: {error}', file=sys.stderr)
        return EXIT_BAD_INPUT
    options = _parse_cli(own)
    if options.recover:
        return recover_main(*options.recover)

    ensure_environment()
    stop = threading.Event()
    previous = {
        s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        try:
            try:
                node = Recorder()
            except RecorderConfigError as error:
                print(f'recorder: {error}', file=sys.stderr)
                return EXIT_BAD_INPUT
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            try:
                while not stop.is_set() and rclpy.ok():
                    executor.spin_once(timeout_sec=0.1)
            finally:
                node.close()
                executor.shutdown()
                node.destroy_node()
        finally:
            rclpy.try_shutdown()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""The ``recorder`` executable: records topics, unchanged, to a new MCAP file under output_dir.

``recorder [--ros-args ...]`` records; ``recorder --recover IN OUT`` turns a file cut by
SIGKILL or power loss into a complete, indexed one (see :mod:`.recover`).

It subscribes to every configured topic at start, with the configured type and QoS, so a
publisher is recorded from the moment DDS matches it; a line beginning ``ready:`` on stdout
says that every topic has a matched publisher and every latched topic's message has arrived,
so a message published after it is recorded (again after a topic lost its publishers and a
late one matched). Everything else it says goes to the log (stderr).

Exit statuses (:class:`parafoil_sim.cli.ExitStatus`): 0 after SIGINT or SIGTERM with the file
finished; 2 for a bad parameter, before any file is created; 4 when the disk is full, at start
(no file is left) or while recording (the file ends with its last complete chunk, summary
written when there was room); 1 when writing failed otherwise.
"""

import argparse
from dataclasses import dataclass, field
from datetime import datetime, timezone
import errno
import os
import sys
import threading
import time
from typing import Any, Callable, Optional

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo

from .. import message_definitions
from ..cli import ExitStatus, UsageError
from ..ros_compat import publisher_count, reader_qos, rewrite_overrides, ros_distro
from ..ros_parameters import Declaration, declare_parameters, parameter_value
from ..ros_runner import NodeExit, Program, ReadyLine, run
from . import settings
from .mcap_file import McapRecording, RecordingWriteError
from .recover import recover_main
from .rosbag2_metadata import qos_dict

# Messages taken per callback beyond the one the executor delivered.
DRAIN_LIMIT = 256
# Period of the check of matched publishers and their offered QoS, s.
GRAPH_PERIOD_S = 0.1
DISK_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT)


class RecorderConfigError(UsageError):
    """A parameter the recorder cannot start with; the message names it."""


class DiskFullAtStart(OSError):
    """The output directory has no room for one chunk: refused before anything is recorded."""


@dataclass
class _Topic:
    name: str
    type_name: str
    definition: str
    type_hash: str
    msg_class: Any
    qos: QoSProfile
    subscription: Subscription | None = None
    channel_id: int | None = None
    matched: int = 0
    known: int = 0  # publishers in the graph, of any type
    warned: set[str] = field(default_factory=set)
    take_all: Callable[[], None] | None = None  # takes what the subscription has queued
    heard: bool = False  # a message arrived since the topic last had no matched publisher

    @property
    def latched(self) -> bool:
        """Subscribed transient local now (a relaxed subscription is volatile)."""
        return self.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def parameter_type(setting: settings.Setting) -> ParameterType:
    """The ROS parameter type of a setting, from the type of its default."""
    if setting.is_list:
        return ParameterType.PARAMETER_STRING_ARRAY
    if isinstance(setting.default, bool):  # before int: a bool is an int in Python
        return ParameterType.PARAMETER_BOOL
    if isinstance(setting.default, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(setting.default, float):
        return ParameterType.PARAMETER_DOUBLE
    return ParameterType.PARAMETER_STRING


def floats_from_integers(parameters: list[Parameter]) -> list[Parameter]:
    """``parameters`` with an integer given for a floating-point setting as that float.

    ``-p flush_period_s:=1`` means 1.0, as for the node's parameters.
    """
    floats = {s.name for s in settings.SETTINGS if isinstance(s.default, float)}
    return [
        Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        if p.name in floats and p.type_ == Parameter.Type.INTEGER
        else p
        for p in parameters
    ]


def ros_default(setting: settings.Setting) -> Any:
    """A setting's default as rclpy declares it (a list for a string array)."""
    return list(setting.default) if setting.is_list else setting.default


def declarations() -> list[Declaration]:
    """The recorder's parameters, one per entry of :data:`.settings.SETTINGS`."""
    return [Declaration(s.name, ros_default(s), descriptor(s)) for s in settings.SETTINGS]


def descriptor(setting: settings.Setting) -> ParameterDescriptor:
    """The descriptor of one recorder parameter: description with unit, the allowed values.

    Read only (the recorder reads its settings at start). The bound is text, as for the
    node's parameters (:func:`parafoil_sim.node.parameters.numeric_descriptor`), and checked
    by :meth:`.settings.Setting.check`, so a refusal has the table's words.
    """
    unit = f', {setting.unit}' if setting.unit else ''
    allowed = setting.bound_text()
    return ParameterDescriptor(
        name=setting.name,
        type=parameter_type(setting),
        description=f'{setting.description}{unit}',
        additional_constraints=f'allowed {allowed}' if allowed else '',
        read_only=True,
    )


def make_output_dir(output_dir: str) -> list[str]:
    """Create ``output_dir`` (and missing parents); return the directories made, top first.

    Raises
    ------
    RecorderConfigError
        When it cannot be created or written; what was made of it is removed again.

    """
    missing, path = [], os.path.abspath(output_dir)
    while not os.path.lexists(path):
        missing.append(path)
        parent = os.path.dirname(path)
        if parent == path:
            break
        path = parent
    missing.reverse()
    try:
        os.makedirs(output_dir, exist_ok=True)
        if not os.access(output_dir, os.W_OK | os.X_OK):
            raise PermissionError('permission denied')
    except OSError as error:
        remove_empty_dirs([path for path in missing if os.path.isdir(path)])  # what was made
        raise RecorderConfigError(
            f"parameter 'output_dir': '{output_dir}' cannot be written: {error.strerror or error}"
        ) from None
    return missing


def remove_empty_dirs(created: list[str]) -> None:
    """Remove the directories a refused start made (deepest first), if they are empty."""
    for path in reversed(created):
        try:
            os.rmdir(path)
        except OSError:
            return  # not made by us after all, or no longer empty: leave it and its parents


def open_recording(
    path: str, output_dir: str, compression: str, chunk_size: int, fsync: bool
) -> McapRecording:
    """Create the recording's file, or raise why not (:class:`DiskFullAtStart`, config)."""
    try:
        return McapRecording(
            path,
            compression=compression,
            chunk_size=chunk_size,
            fsync=fsync,
            ros_distro=ros_distro(),
        )
    except OSError as error:
        if error.errno in DISK_FULL_ERRNOS:
            raise DiskFullAtStart(error.errno, error.strerror, path) from None
        if error.errno == errno.ENAMETOOLONG:
            raise RecorderConfigError(
                f"parameters 'output_dir' and 'file_prefix': the file name "
                f"'{os.path.basename(path)}' is too long for '{output_dir}'"
            ) from None
        raise RecorderConfigError(
            f"parameter 'output_dir': '{output_dir}' cannot be written: {error.strerror or error}"
        ) from None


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
    return qos_yaml(endpoint.qos_profile)


def qos_yaml(qos: QoSProfile) -> dict[str, Any]:
    """Return a QoS profile in rosbag2's YAML form."""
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


def compatible_qos(requested: QoSProfile, offers: list[QoSProfile]) -> QoSProfile:
    """The request relaxed just enough to match every offer (as rosbag2 adapts its request).

    Best effort if a publisher is, volatile if a publisher is; otherwise ``requested``.
    """
    reliable = requested.reliability == ReliabilityPolicy.RELIABLE and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offers
    )
    latched = requested.durability == DurabilityPolicy.TRANSIENT_LOCAL and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=requested.depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def check_free_space(output_dir: str, needed_bytes: int) -> None:
    """Raise :class:`DiskFullAtStart` when ``output_dir`` has less than ``needed_bytes`` free."""
    stat = os.statvfs(output_dir)
    free = stat.f_bavail * stat.f_frsize
    if free < needed_bytes:
        raise DiskFullAtStart(
            errno.ENOSPC,
            f'{free} bytes free, less than one chunk ({needed_bytes} bytes)',
            output_dir,
        )


class Recorder(Node):
    """Subscribes to its topics at start with raw=True and writes what arrives to one MCAP file.

    Every configured topic is subscribed at start with its configured type and QoS
    (:func:`.ros_compat.reader_qos`); a check every :data:`GRAPH_PERIOD_S` then confirms what DDS
    matched: it counts each subscription's matched publishers, prints ``ready:`` on stdout when
    every topic has one and every latched topic's message has arrived, and relaxes a
    subscription whose request a publisher cannot match (:func:`compatible_qos`), with a
    warning. A topic's channel is made at its first message and carries the publishers'
    offered QoS. The file is flushed every ``flush_period_s`` and finished by :meth:`close`.
    """

    def __init__(self, **kwargs: Any) -> None:
        try:  # rclpy declares use_sim_time here: -p use_sim_time:=maybe fails already
            super().__init__('recorder', **kwargs)
        except ParameterException as error:
            raise RecorderConfigError(f'bad parameter: {error}') from None
        rewrite_overrides(self, floats_from_integers)  # -p and params files
        try:  # a misspelled name is refused (it would be ignored: the default would record)
            declare_parameters(self, declarations(), 'recorder')
        except ParameterException as error:  # a value of the wrong type
            raise RecorderConfigError(f'bad parameter: {error}') from None
        get = self._setting_value
        names = list(get(settings.TOPICS))
        types = list(get(settings.TYPES))
        latched = list(get(settings.TRANSIENT_LOCAL_TOPICS))
        output_dir = os.path.expanduser(get(settings.OUTPUT_DIR))  # a params file's ~/logs
        prefix = get(settings.FILE_PREFIX)
        compression = get(settings.COMPRESSION)
        self._depth = get(settings.HISTORY_DEPTH)
        chunk_size = get(settings.CHUNK_SIZE_BYTES)
        flush_period = get(settings.FLUSH_PERIOD_S)
        fsync = get(settings.FSYNC)

        if not names:
            raise RecorderConfigError("parameter 'topics' is empty: nothing to record")
        if os.sep in prefix:
            raise RecorderConfigError(
                f"parameter 'file_prefix' = {prefix!r}: a file name, without '{os.sep}'"
            )
        if len(types) != len(names):
            raise RecorderConfigError(
                f"parameters 'topics' ({len(names)} entries) and 'types' ({len(types)} entries) "
                'must have the same length'
            )
        unknown = sorted(set(latched) - set(names))
        if unknown and tuple(latched) != settings.TRANSIENT_LOCAL_TOPICS.default:
            # the default applies to the topics given
            raise RecorderConfigError(
                f"parameter 'transient_local_topics': {', '.join(unknown)} not in 'topics'"
            )
        self._topics: dict[str, _Topic] = {}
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
                    reader_qos(name in latched, self._depth),
                )
            except message_definitions.UnknownMessageType as error:
                raise RecorderConfigError(f"parameter 'types' (topic '{name}'): {error}") from None
        created = make_output_dir(output_dir)
        try:  # a refused start leaves no directory it made
            check_free_space(output_dir, chunk_size)
            path = new_recording_path(output_dir, prefix)
            self._recording = open_recording(path, output_dir, compression, chunk_size, fsync)
        except BaseException:
            remove_empty_dirs(created)
            raise
        for topic in self._topics.values():
            self._recording.add_schema(topic.type_name, topic.definition)
        # The latched topics last: their message proves the others matched (_check_graph).
        for topic in sorted(self._topics.values(), key=lambda t: t.latched):
            self._subscribe(topic, topic.qos)
        self._ready = ReadyLine(self)
        self._flush_timer = self.create_timer(flush_period, self._recording.flush)
        self._graph_timer = self.create_timer(GRAPH_PERIOD_S, self._check_graph)
        self.get_logger().info(
            f'subscribed to {len(self._topics)} topics ({", ".join(self._topics)}), recording '
            f'to {path}, {compression} chunks, flushed every {flush_period:g} s; a line beginning '
            "'ready' on stdout follows when every topic has a matched publisher"
        )
        self._check_graph()

    @property
    def path(self) -> str:
        """The file being written."""
        return self._recording.path

    @property
    def recording(self) -> McapRecording:
        """The file's writer."""
        return self._recording

    def _setting_value(self, setting: settings.Setting) -> settings.Value:
        """The value of a setting as given, checked against the table.

        ``-p topics:=[]`` (or ``[]`` in a params file) is the empty list (:func:`parameter_value`).
        """
        value = parameter_value(self, setting.name)
        if value is None:
            if not setting.is_list:
                raise RecorderConfigError(f"parameter '{setting.name}' has no value")
            value = ()
        if setting.is_list:
            value = tuple(value)
        try:
            return setting.check(value)
        except settings.SettingError as error:
            raise RecorderConfigError(str(error)) from None

    def _subscribe(self, topic: _Topic, qos: QoSProfile) -> None:
        holder: list[Subscription] = []
        holder.append(
            self.create_subscription(
                topic.msg_class, topic.name, self._writer_for(topic, holder), qos, raw=True
            )
        )
        topic.subscription, topic.qos = holder[0], qos

    def _check_graph(self) -> None:
        """Confirm what DDS matched: readiness, offered types and QoS.

        A subscription's matched count is this side of the match only: a publisher that has
        not yet matched the subscription does not send to it (seen 1.7 s after it). The latched
        subscriptions are made last, and DDS announces a participant's readers in order on a
        reliable channel; so when a latched topic's message has arrived, its publisher matched
        that reader, and its process matched every reader announced before it. ``ready:``
        waits for that message on each latched topic (none configured: for the counts only).

        The publishers' types and QoS (a graph query of about 0.1 ms per topic) are read only
        when the number of publishers in the graph or of matched ones changed.
        """
        for topic in self._topics.values():
            known = self.count_publishers(topic.name)
            if (known, publisher_count(self, topic.subscription)) != (topic.known, topic.matched):
                topic.known = known
                self._confirm_offers(topic)
                matched = publisher_count(self, topic.subscription)
                if matched != topic.matched:
                    self.get_logger().info(f'{topic.name}: {matched} matched publisher(s)')
                topic.matched = matched
                if not matched:
                    topic.heard = False
        missing = [t.name for t in self._topics.values() if not t.matched]
        awaiting = [t.name for t in self._topics.values() if t.latched and not t.heard]
        self._ready.update(missing, len(self._topics), f'recording to {self.path}', awaiting)

    def _confirm_offers(self, topic: _Topic) -> None:
        """Warn of publishers of another type; relax a request that an offer cannot match."""
        endpoints = self.get_publishers_info_by_topic(topic.name)
        matching = [e for e in endpoints if e.topic_type == topic.type_name]
        others = sorted({e.topic_type for e in endpoints} - {topic.type_name})
        if others:
            self._warn_once(
                topic,
                'type:' + ','.join(others),
                f"'{topic.name}' has publishers of type {', '.join(others)}, "
                f'not {topic.type_name}: those are not recorded',
            )
        offers = [e.qos_profile for e in matching]
        relaxed = compatible_qos(topic.qos, offers)
        if relaxed != topic.qos:
            self.get_logger().warning(
                f"'{topic.name}': a publisher offers {relaxed.reliability.short_key}, "
                f'{relaxed.durability.short_key}, which the request '
                f'({topic.qos.reliability.short_key}, {topic.qos.durability.short_key}) '
                'does not match: subscribed again with that QoS'
            )
            old = topic.subscription
            self._subscribe(topic, relaxed)  # the new one first: nothing is missed
            self.destroy_subscription(old)
        if topic.qos.durability == DurabilityPolicy.VOLATILE and any(
            q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers
        ):
            self._warn_once(
                topic,
                'latched',
                f"'{topic.name}' is offered transient local but subscribed volatile: a "
                'message published before the recorder matched is not recorded (list it in '
                "'transient_local_topics')",
            )

    def _warn_once(self, topic: _Topic, key: str, text: str) -> None:
        if key not in topic.warned:
            topic.warned.add(key)
            self.get_logger().warning(text)

    def _channel(self, topic: _Topic) -> int:
        """The topic's channel, made at its first message with the offers known then."""
        if topic.channel_id is None:
            offers = [
                offered_qos(e)
                for e in self.get_publishers_info_by_topic(topic.name)
                if e.topic_type == topic.type_name
            ]
            topic.channel_id = self._recording.add_channel(
                topic.name,
                topic.type_name,
                topic.definition,
                offers or [qos_yaml(topic.qos)],  # not yet in the graph: the QoS it matched
                topic.type_hash,
            )
        return topic.channel_id

    def _writer_for(
        self, topic: _Topic, holder: list[Subscription]
    ) -> Callable[[bytes, Any], None]:
        write = self._recording.write
        msg_class = topic.msg_class
        channel: list[int] = []

        def record(data: bytes, info: Any) -> None:
            if not channel:
                channel.append(self._channel(topic))
            topic.heard = True
            received = info['received_timestamp'] or time.time_ns()
            write(
                channel[0],
                received,
                info['source_timestamp'] or received,
                data,
                info.get('publication_sequence_number') or 0,
            )

        def take_queued(limit: int | None) -> None:
            handle = holder[0].handle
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

        topic.take_all = lambda: take_queued(None)
        return on_message

    def close(self) -> bool:
        """Finish the file: last chunk, rosbag2 metadata, summary and indexes.

        Returns whether the file was finished. After a write error nothing more is taken from
        the queues; the summary is still tried after the last complete chunk.
        """
        if self._recording.closed:
            return False
        self._flush_timer.cancel()
        self._graph_timer.cancel()
        if self._recording.failed is None:
            for topic in self._topics.values():  # what arrived before the signal is kept
                try:
                    topic.take_all()
                except RecordingWriteError:
                    break
                except RuntimeError as error:  # InvalidHandle, RCLError: the context is gone
                    self.get_logger().warning(f'could not take the last queued messages: {error}')
        for topic in self._topics.values():
            if topic.channel_id is None:
                self.get_logger().warning(f'no message of {topic.name} was recorded')
        finished = self._recording.close()
        if self._recording.failed is None:
            self.get_logger().info(
                f'wrote {self._recording.message_count} messages to {self._recording.path}'
            )
        return finished


def _parse_cli(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog='recorder',
        description='Record ROS 2 topics to MCAP (parameters via --ros-args -p name:=value), '
        'or repair a recording that was cut short.',
        epilog='parameters: '
        + ', '.join(s.name for s in settings.SETTINGS)
        + ' (docs/recorder.md)',
    )
    parser.add_argument(
        '--recover',
        nargs=2,
        metavar=('IN', 'OUT'),
        help='rewrite the readable part of the cut recording IN as a complete file OUT',
    )
    return parser.parse_args(argv)


def write_failure_line(
    error: RecordingWriteError, recording: McapRecording, finished: bool
) -> str:
    """The one line that reports a failed write, and what the file holds."""
    what = 'disk full' if error.errno in DISK_FULL_ERRNOS else 'write failed'
    kept = (
        'summary written: the file is complete'
        if finished
        else f"no room for the summary: 'recorder --recover {recording.path} OUT' completes it"
    )
    return (
        f'{what} ({error.strerror}) writing {recording.path}: stopped; '
        f'{recording.message_count} messages up to its last complete chunk are in the file, '
        f'{error.lost} of the chunk in progress lost; {kept}'
    )


def parse(own: list[str]) -> Optional[int]:
    """``--recover IN OUT`` runs (its exit status); no option: None, the recorder runs."""
    options = _parse_cli(own)
    if options.recover:
        return recover_main(*options.recover)
    return None


def build(stop: threading.Event) -> Recorder:
    """The recorder, or why it cannot start (a full disk: exit 4, nothing recorded)."""
    try:
        return Recorder()
    except DiskFullAtStart as error:  # nothing was recorded, no file is left
        raise NodeExit(
            f'disk full at start, nothing recorded: {error.filename}: {error.strerror}',
            ExitStatus.DISK_FULL,
        ) from None


def end(node: Recorder, failure: Optional[Exception]) -> None:
    """Finish the file; after a failed write, say what it holds (exit 4 disk full, else 1)."""
    finished = node.close()
    if isinstance(failure, RecordingWriteError):
        status = ExitStatus.DISK_FULL if failure.errno in DISK_FULL_ERRNOS else ExitStatus.FAILED
        raise NodeExit(write_failure_line(failure, node.recording, finished), status)


#: The executable: the SingleThreadedExecutor (a raw subscription's callback takes what else is
#: queued from its handle, :data:`DRAIN_LIMIT`); a failed write ends the spin loop.
PROGRAM = Program(
    'recorder',
    build=build,
    help_text=lambda: '',
    parse=parse,
    executor=SingleThreadedExecutor,
    spin_failures=(RecordingWriteError,),
    end=end,
)


def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT or SIGTERM, or recover a file with --recover."""
    return run(PROGRAM, args)


if __name__ == '__main__':
    sys.exit(main())
